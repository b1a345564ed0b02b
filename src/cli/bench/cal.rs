//! `bench cal`: the function language against Radiance's rcalc on the same
//! definitions and the same input records, in the same run. rcalc reads the
//! records from a file and writes to a file (a process: start, read, parse,
//! evaluate, format); slowlight does the same work in process (parse the
//! same text, evaluate, format `%.9g` into a buffer), on one thread.
//! `--records N` (default 200k), `--repeat N` keeps the fastest.

use super::*;
use crate::cli::calc::{parse_args, run_records};

#[derive(Args, Debug)]
pub(super) struct CalBenchArgs {
    /// Input records (suffixes k and m).
    #[arg(long, default_value = "200k", value_parser = parse_count)]
    pub(super) records: u64,
    /// Runs of each measurement; the fastest is kept.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub(super) repeat: u32,
    #[command(flatten)]
    pub(super) radiance: RadianceOpts,
}

/// Definitions typical of .cal files: user functions, lazy `if`, library
/// calls, rayinit-style helpers, a recursive function.
const DEFS: &str = "sq(x) : x*x; r = sqrt(sq($1) + sq($2)); \
    theta = atan2($2, $1)/PI*180; bound(a,x,b) : if(a-x, a, if(x-b, b, x)); \
    hermite(p0,p1,r0,r1,t) : p0*((2*t-3)*t*t+1) + p1*(-2*t+3)*t*t + r0*(((t-2)*t+1)*t) + r1*((t-1)*t*t); \
    sum(n, x) = if(n - .5, x^n/n + sum(n-1, x), 0); \
    $1 = r; $2 = theta; $3 = bound(0, $3*r, 1); $4 = hermite($1, $2, .3, -.2, frac($3)); \
    $5 = if($3 - .5, exp(-r)*cos($1), log(1 + r)*sin($2)); $6 = sum(4, $3/10); \
    frac(x) : x - floor(x);";

pub(super) fn bench_cal(a: CalBenchArgs) -> anyhow::Result<()> {
    let machine = Machine::now();
    machine.print();
    let dir = tempfile::tempdir()?;
    let input = dir.path().join("records.txt");
    let mut rng = Rng::new(14, 0);
    let mut text = String::new();
    for _ in 0..a.records {
        let v: Vec<f64> = (0..3).map(|_| f64::from(rng.next_f32()) * 8.0 - 4.0).collect();
        text.push_str(&format!("{:.6} {:.6} {:.6}\n", v[0], v[1], v[2]));
    }
    std::fs::write(&input, &text)?;
    let args = vec!["-e".to_string(), DEFS.to_string()];
    let ours = best_of(a.repeat, |t: &(f64, Vec<u8>)| t.0, || {
        let opts = parse_args(&args)?;
        let mut out = Vec::with_capacity(text.len() * 3);
        let t0 = Instant::now();
        let n = run_records(opts, text.as_bytes(), &mut out)?;
        anyhow::ensure!(n == a.records, "slowlight read {n} records");
        Ok((t0.elapsed().as_secs_f64(), out))
    })?;
    let rate = a.records as f64 / ours.0;
    println!("slowlight calc (in process, 1 thread): {:.3} s, {:.0} records/s", ours.0, rate);
    if let Some(rad) = find_radiance(&a.radiance)? {
        let out = dir.path().join("rcalc.out");
        let err = dir.path().join("rcalc.err");
        let m = best_of(a.repeat, |m: &Measured| m.seconds, || {
            measure(rad.command("rcalc").arg("-e").arg(DEFS).arg(&input), "rcalc", &out, &err)
        })?;
        let theirs = a.records as f64 / m.seconds;
        println!("rcalc ({}): {:.3} s, {:.0} records/s", rad.version, m.seconds, theirs);
        let same = std::fs::read(&out)? == ours.1;
        println!("slowlight / rcalc records per second: {:.2}x (output identical to rcalc's: {same})", rate / theirs);
    }
    Ok(())
}
