//! Parsers for the CLI's values with units: photon counts (`2m`, `100k`),
//! times (`5ns`, `5e-9`, `250ps`) and scene length units (`mm`, `m`, …).

pub use crate::base::units::fmt_time;

/// A count with an optional Radiance-style suffix: `k` = 10³, `m` = 10⁶, `g` = 10⁹.
pub fn parse_count(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (num, mul) = match t.chars().last().map(|c| c.to_ascii_lowercase()) {
        Some('k') => (&t[..t.len() - 1], 1e3),
        Some('m') => (&t[..t.len() - 1], 1e6),
        Some('g') => (&t[..t.len() - 1], 1e9),
        _ => (t, 1.0),
    };
    let v: f64 = num.parse().map_err(|_| format!("expected a count such as 100000, 100k or 2m, found '{s}'"))?;
    let v = v * mul;
    if !v.is_finite() || v < 1.0 || v > 1e13 {
        return Err(format!("count '{s}' is out of range (1 to 1e13)"));
    }
    Ok(v.round() as u64)
}

/// A time in seconds; accepts a plain number (seconds) or a unit suffix
/// `s`, `ms`, `us`/`µs`, `ns`, `ps`, `fs`.
pub fn parse_time(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let units = [("fs", 1e-15), ("ps", 1e-12), ("ns", 1e-9), ("us", 1e-6), ("µs", 1e-6), ("ms", 1e-3), ("s", 1.0)];
    let (num, mul) = units
        .iter()
        .find_map(|(u, m)| t.strip_suffix(u).map(|n| (n, *m)))
        .unwrap_or((t, 1.0));
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("expected a time such as 5e-9, 5ns or 250ps, found '{s}'"))?;
    if !v.is_finite() {
        return Err(format!("time '{s}' is not finite"));
    }
    Ok(v * mul)
}

/// Metres per scene unit for a unit name, or a plain number of metres.
pub fn parse_units(s: &str) -> Result<f64, String> {
    let v = match s.trim().to_ascii_lowercase().as_str() {
        "m" | "metre" | "meter" | "metres" | "meters" => 1.0,
        "mm" => 1e-3,
        "cm" => 1e-2,
        "km" => 1e3,
        "in" | "inch" | "inches" => 0.0254,
        "ft" | "foot" | "feet" => 0.3048,
        other => other
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| format!("expected a length unit (mm, cm, m, in, ft) or metres per unit, found '{s}'"))?,
    };
    Ok(v)
}



/// The global `--mem` budget in bytes, when given.
pub static MEM: std::sync::OnceLock<u64> = std::sync::OnceLock::new();

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts() {
        assert_eq!(parse_count("2m"), Ok(2_000_000));
        assert_eq!(parse_count("100k"), Ok(100_000));
        assert_eq!(parse_count("1.5M"), Ok(1_500_000));
        assert_eq!(parse_count("12345"), Ok(12345));
        assert!(parse_count("abc").is_err());
        assert!(parse_count("0").is_err());
        assert!(parse_count("-5").is_err());
        assert!(parse_count("1e30").is_err());
    }

    #[test]
    fn times() {
        assert_eq!(parse_time("5e-9"), Ok(5e-9));
        assert!((parse_time("5ns").unwrap() - 5e-9).abs() < 1e-21);
        assert!((parse_time("250ps").unwrap() - 2.5e-10).abs() < 1e-22);
        assert!((parse_time("1.5 us").unwrap() - 1.5e-6).abs() < 1e-18);
        assert!(parse_time("fast").is_err());
        assert!(parse_time("nan").is_err());
    }

    #[test]
    fn units() {
        assert_eq!(parse_units("mm"), Ok(1e-3));
        assert_eq!(parse_units("0.5"), Ok(0.5));
        assert!(parse_units("parsec?").is_err());
        assert!(parse_units("-1").is_err());
    }

    #[test]
    fn time_format() {
        assert_eq!(fmt_time(5e-9), "5.000 ns");
        assert_eq!(fmt_time(2.5e-10), "250.000 ps");
    }
}
