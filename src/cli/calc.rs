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
                    out.write_all(fmt_g(v, 9).as_bytes())?;
                }
            }
            out.write_all(b"\n")?;
        }
    }
    Ok(records)
}

pub fn run(args: &[String]) -> anyhow::Result<()> {
    let opts = parse_args(args)?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    run_records(opts, std::io::stdin().lock(), &mut out)?;
    out.flush()?;
    Ok(())
}
