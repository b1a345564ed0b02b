//! Native sky generators and sky brightness functions, so that scenes with
//! `!gensky ...` / `!gendaylit ...` load without a shell or a Radiance
//! install.
//!
//! * [`gensky`]: Radiance's `gensky` (CIE clear, intermediate, overcast and
//!   uniform skies, with or without sun). Arguments as Radiance's:
//!   `month day time [-y year] [-a lat] [-o lon] [-m mer]` or
//!   `-ang altitude azimuth`, then `-s|+s|-i|+i|-c|-u`, `-g rfl`,
//!   `-b|-B zenith`, `-r|-R solar`, `-t turbidity`; or `-defaults`.
//! * [`gendaylit`]: Radiance's `gendaylit` (Perez all-weather sky) with
//!   `-P eps delta | -W dirnorm diffhor | -G dirhor diffhor | -L dirnorm_lux
//!   diffhor_lux | -E globhor`, `-O 0|1|2`, `-s|+s`, `-g`, `-d dewpoint`,
//!   `-i minutes`, `-y year`, `-w`.
//! * [`SkyFunc`]: evaluates the `brightfunc` these write (`skybright.cal`,
//!   `perezlum.cal`) natively, per direction.
//!
//! Both generators take the arguments *after* the program name and return
//! the Radiance text Radiance's program prints on stdout: same primitives,
//! same numbers, same `printf` formats. Radiance's stderr-only warnings are
//! not reproduced. Sites use Radiance's conventions: latitude north-positive,
//! longitude and meridian in degrees **west**-positive; default site 0.66
//! rad N, 2.13 rad W (122.04 deg), meridian 120 W.

mod gendaylit;
mod gensky;
mod skyfunc;
pub mod solar;

pub use gendaylit::gendaylit;
pub use gensky::gensky;
pub use skyfunc::SkyFunc;

/// C's `printf("%.*e")`: mantissa, `e`, sign and at least two exponent digits.
fn fmt_e(x: f64, prec: usize) -> String {
    if !x.is_finite() {
        return fmt_f(x, 0);
    }
    let s = format!("{x:.prec$e}");
    match s.split_once('e') {
        Some((mant, exp)) => {
            let e: i32 = exp.parse().unwrap_or(0);
            let sign = if e < 0 { '-' } else { '+' };
            format!("{mant}e{sign}{:02}", e.abs())
        }
        None => s,
    }
}

/// C's `printf("%.*f")`, including its spelling of non-finite values.
fn fmt_f(x: f64, prec: usize) -> String {
    if x.is_nan() {
        if x.is_sign_negative() { "-nan" } else { "nan" }.to_string()
    } else if x.is_infinite() {
        if x < 0.0 { "-inf" } else { "inf" }.to_string()
    } else {
        format!("{x:.prec$}")
    }
}

/// Walks a generator's argument list, turning missing or malformed values
/// into messages that name the program and the option.
struct ArgCursor<'a> {
    prog: &'static str,
    args: &'a [String],
    i: usize,
}

impl<'a> ArgCursor<'a> {
    fn new(prog: &'static str, args: &'a [String], start: usize) -> Self {
        ArgCursor {
            prog,
            args,
            i: start,
        }
    }

    /// The next option word, or `None` at the end.
    fn next_opt(&mut self) -> Option<&'a str> {
        let a = self.args.get(self.i)?;
        self.i += 1;
        Some(a.as_str())
    }

    /// The value after option `opt`, as a number.
    fn value(&mut self, opt: &str) -> Result<f64, String> {
        let Some(a) = self.args.get(self.i) else {
            return Err(format!("{}: option {opt} needs a value", self.prog));
        };
        self.i += 1;
        parse_num(self.prog, opt, a)
    }
}

/// A finite number, or an error naming the program and what it was for.
fn parse_num(prog: &str, what: &str, s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{prog}: bad number '{s}' for {what}")),
    }
}

/// The `# prog args...` header line both generators start with.
fn header(prog: &str, args: &[String]) -> String {
    let mut h = format!("# {prog}");
    for a in args {
        h.push(' ');
        if a.is_empty() || a.contains(char::is_whitespace) {
            h.push('"');
            h.push_str(a);
            h.push('"');
        } else {
            h.push_str(a);
        }
    }
    h.push('\n');
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c_style_exponent_format() {
        assert_eq!(fmt_e(32.85, 3), "3.285e+01");
        assert_eq!(fmt_e(7.096e6, 3), "7.096e+06");
        assert_eq!(fmt_e(0.0, 3), "0.000e+00");
        assert_eq!(fmt_e(-0.000123456, 2), "-1.23e-04");
        assert_eq!(fmt_e(1e123, 1), "1.0e+123");
        assert_eq!(fmt_f(-0.0441, 6), "-0.044100");
        assert_eq!(fmt_f(f64::NAN, 6), "nan");
    }

    #[test]
    fn header_quotes_words_with_spaces() {
        let a: Vec<String> = ["3", "a b"].iter().map(|s| s.to_string()).collect();
        assert_eq!(header("gensky", &a), "# gensky 3 \"a b\"\n");
    }
}
