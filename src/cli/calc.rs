//! `slowlight calc`: Radiance's rcalc for the common cases. Arguments, in
//! rcalc's order of reading: `-e 'defs'` and `-f file.cal` (found on
//! RAYPATH), any number; `-n` (no input: one record, evaluated once);
//! `-od` (binary doubles out). Input: one record per line of stdin, fields
//! separated by white space, read into `$1 $2 …`; output: the channels
//! `$1 … $N` defined by `$N = e;`, tab-separated, `%.9g` as rcalc (an
//! undefined channel below N is empty).

use crate::scene::cal::{Compiler, Dialect, Evaluator, Program};
use crate::scene::cformat::fmt_g;
use anyhow::{bail, Context};
use std::io::{BufRead, Write};
use std::sync::Arc;

pub struct CalcOptions {
    pub program: Program,
    pub no_input: bool,
    pub binary_out: bool,
}

/// Reads rcalc's arguments (`-e`, `-f`, `-n`, `-od`) into a program.
pub fn parse_args(args: &[String]) -> anyhow::Result<CalcOptions> {
    let mut c = Compiler::new(Dialect::Rcalc);
    let (mut no_input, mut binary_out) = (false, false);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-e" => {
                let e = it.next().context("-e needs an expression")?;
                c.source(e, "-e", "")?;
            }
            "-f" => {
                let f = it.next().context("-f needs a file name")?;
                c.file(f, None, "")?;
            }
            "-n" => no_input = true,
            "-od" => binary_out = true,
            _ => bail!("calc: unknown argument {a:?} (expected -e EXPR, -f FILE, -n or -od)"),
        }
    }
    let program = c.finish();
    if program.output_channels().next().is_none() {
        bail!("calc: no output channels: define at least one with -e '$1=…'");
    }
    Ok(CalcOptions { program, no_input, binary_out })
}

/// Evaluates the program over the records of `input`, writing to `out`.
pub fn run_records(opts: CalcOptions, input: impl BufRead, out: &mut impl Write) -> anyhow::Result<u64> {
    let prog = Arc::new(opts.program);
    let max = prog.output_channels().max().unwrap_or(0);
    let mut ev = Evaluator::new(prog);
    let mut fields = Vec::new();
    let mut vals = Vec::new();
    let mut line = String::new();
    let mut records = 0u64;
    let mut input = input;
    let mut lineno = 0u64;
    let mut text = String::new();
    loop {
        if opts.no_input {
            if records == 1 {
                break;
            }
            ev.set_inputs(&[]);
        } else {
            line.clear();
            if input.read_line(&mut line)? == 0 {
                break;
            }
            lineno += 1;
            fields.clear();
            for w in line.split_ascii_whitespace() {
                fields.push(w.parse::<f64>().with_context(|| format!("stdin:{lineno}: {w:?} is not a number"))?);
            }
            if fields.is_empty() {
                continue;
            }
            ev.set_inputs(&fields);
        }
        ev.outputs(&mut vals).with_context(|| format!("record {}", records + 1))?;
        records += 1;
        if opts.binary_out {
            for &(_, v) in &vals {
                out.write_all(&v.to_ne_bytes())?;
            }
        } else {
            let mut next = vals.iter().peekable();
            for ch in 1..=max {
                if ch > 1 {
                    out.write_all(b"\t")?;
                }
                if let Some(&(_, v)) = next.next_if(|o| o.0 == ch) {
                    write_g9(&mut text, v);
                    out.write_all(text.as_bytes())?;
                }
            }
            out.write_all(b"\n")?;
        }
    }
    Ok(records)
}

/// C's `%.9g` of `v` into `s` (reused, so that output allocates nothing):
/// the digits of `%.8e`, laid out as `%g` does. Same as `cformat::fmt_g(v, 9)`.
fn write_g9(s: &mut String, v: f64) {
    use std::fmt::Write;
    s.clear();
    if !v.is_finite() || v == 0.0 {
        s.push_str(&fmt_g(v, 9));
        return;
    }
    let _ = write!(s, "{:.8e}", v);
    // "-d.dddddddde-7": keep the digits on the stack, then lay them out.
    let b = s.as_bytes();
    let epos = b.iter().position(|&c| c == b'e').unwrap_or(b.len());
    let mut exp: i32 = 0;
    let (eneg, edig) = match b.get(epos + 1) {
        Some(b'-') => (true, &b[epos + 2..]),
        _ => (false, &b[(epos + 1).min(b.len())..]),
    };
    for &c in edig {
        exp = exp * 10 + i32::from(c - b'0');
    }
    if eneg {
        exp = -exp;
    }
    let neg = b[0] == b'-';
    let mut d = [0u8; 20];
    let mut n = 0;
    for &c in &b[..epos] {
        if c.is_ascii_digit() && n < d.len() {
            d[n] = c;
            n += 1;
        }
    }
    while n > 1 && d[n - 1] == b'0' {
        n -= 1;
    }
    let digits = std::str::from_utf8(&d[..n]).unwrap_or("0");
    let mut o = [0u8; 40];
    let mut k = 0;
    let mut put = |bytes: &[u8]| {
        o[k..k + bytes.len()].copy_from_slice(bytes);
        k += bytes.len();
    };
    if neg {
        put(b"-");
    }
    if !(-4..9).contains(&exp) {
        put(&digits.as_bytes()[..1]);
        if n > 1 {
            put(b".");
            put(&digits.as_bytes()[1..]);
        }
        put(if exp < 0 { b"e-" } else { b"e+" });
        let a = exp.unsigned_abs();
        if a >= 100 {
            put(&[b'0' + (a / 100) as u8]);
        }
        put(&[b'0' + (a / 10 % 10) as u8, b'0' + (a % 10) as u8]);
    } else if exp < 0 {
        put(b"0.");
        for _ in 0..(-exp - 1) {
            put(b"0");
        }
        put(digits.as_bytes());
    } else {
        let e = exp as usize;
        if n > e + 1 {
            put(&digits.as_bytes()[..e + 1]);
            put(b".");
            put(&digits.as_bytes()[e + 1..]);
        } else {
            put(digits.as_bytes());
            for _ in 0..(e + 1 - n) {
                put(b"0");
            }
        }
    }
    s.clear();
    s.push_str(std::str::from_utf8(&o[..k]).unwrap_or(""));
}

pub fn run(args: &[String]) -> anyhow::Result<()> {
    let opts = parse_args(args)?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    run_records(opts, std::io::stdin().lock(), &mut out)?;
    out.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g9_is_c_printf() {
        // C's printf("%.9g"): values printed by glibc
        let cases = [(std::f64::consts::PI, "3.14159265"), (1.0 / 3.0, "0.333333333"), (1e-5, "1e-05"), (123456789.0, "123456789"),
            (1234567890.0, "1.23456789e+09"), (-0.000123, "-0.000123"), (100.0, "100"), (2.5e300, "2.5e+300"), (0.5, "0.5"), (999999999.6, "1e+09")];
        let mut s = String::new();
        for (v, want) in cases {
            write_g9(&mut s, v);
            assert_eq!(s, want);
        }
        let mut x = 1.234567891e-7;
        for _ in 0..400 {
            write_g9(&mut s, x);
            assert_eq!(s, fmt_g(x, 9), "{x}");
            x *= -3.7;
        }
    }
}
