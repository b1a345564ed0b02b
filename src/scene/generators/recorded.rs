//! The native generators against Radiance's recorded output
//! (`tests/data/generators/`, made by `scripts/record_generators.sh`):
//! every command there is run natively and compared primitive by
//! primitive, words exactly and numbers to 1e-9 relative (to the largest
//! number of the primitive, so that rounding noise around zero, 1e-16 for
//! 0, passes), and the whole text byte for byte except for the runs
//! listed in [`NOT_EXACT`].
//!
//! genrev, gensurf and genworm run with slowlight's function language
//! ([`Cal`]), among them the cabin's, office's and renders' `!gen*` lines
//! as written there (with `-e` and `-f noise2.cal`).

use super::language::Cal;
use super::{run, Env};
use crate::scene::lexer::split_command;
use std::path::{Path, PathBuf};

/// Runs that differ from Radiance in the last printed digits only. gensurf's
/// smoothed normal matrices have entries of rounding noise (2e-16 where
/// Radiance has -7e-17 or 0). The others come from how the recording
/// binaries were compiled: they compute genrev's t = i/nseg and gensurf's
/// s = i/m as i·(1/m) (`gensurf m n 'rand(s)' 'rand(t)' 0 7 7` gives
/// rand(3·(1/7)), not rand(3/7); rand turns the last bit into the 11th
/// digit), where slowlight divides as the C source does. That moves
/// surf_noise_valid's rand, office_deskedge's 5.6e-17 (Radiance: 2.2e-16)
/// in a smoothing line, and most of the 202 of 7651 lines of cabin_ground
/// (smoothed noise) that differ in their last digits; computed as i·(1/m),
/// these two are exact and cabin_ground still differs in a few lines.
const NOT_EXACT: [&str; 5] = ["surf_sphere_smooth", "surf_valid_smooth", "cabin_ground", "surf_noise_valid", "office_deskedge"];

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/generators")
}

/// `id: command` lines of a commands.txt.
fn commands(dir: &Path) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(dir.join("commands.txt")).unwrap();
    text.lines()
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (id, cmd) = l.split_once(": ").unwrap();
            (id.to_string(), cmd.to_string())
        })
        .collect()
}

fn is_number(w: &str) -> Option<f64> {
    w.parse::<f64>().ok()
}

/// Compares two generator outputs primitive by primitive (blank-line
/// separated), words exactly and numbers to 1e-9 relative.
fn compare(ours: &str, theirs: &str) -> Result<(), String> {
    let (a, b): (Vec<&str>, Vec<&str>) = (ours.split("\n\n").collect(), theirs.split("\n\n").collect());
    if a.len() != b.len() {
        return Err(format!("{} primitives, Radiance has {}", a.len(), b.len()));
    }
    for (k, (pa, pb)) in a.iter().zip(&b).enumerate() {
        let (wa, wb): (Vec<&str>, Vec<&str>) = (pa.split_whitespace().collect(), pb.split_whitespace().collect());
        let scale = wb.iter().filter_map(|w| is_number(w)).fold(0.0, |m: f64, x| m.max(x.abs()));
        let same = wa.len() == wb.len()
            && wa.iter().zip(&wb).all(|(x, y)| match (is_number(x), is_number(y)) {
                (Some(u), Some(v)) => (u - v).abs() <= 1e-9 * scale,
                _ => x == y,
            });
        if !same {
            return Err(format!("primitive {k} differs:\n{pa}\n--- Radiance:\n{pb}"));
        }
    }
    Ok(())
}

#[test]
fn generators_match_recorded_radiance_output() {
    let dir = data_dir();
    let env = Env { dir: &dir, lang: Some(&Cal) };
    let cmds = commands(&dir);
    assert!(cmds.len() >= 40, "the recorded set is there");
    let mut exact = 0;
    let mut failures = Vec::new();
    for (id, cmd) in &cmds {
        let words = split_command(cmd).unwrap();
        let ours = run(&words, &env).unwrap_or_else(|| panic!("{id}: not native")).unwrap_or_else(|e| panic!("{id}: {e}"));
        let theirs = std::fs::read_to_string(dir.join(format!("{id}.rad"))).unwrap();
        assert!(theirs.len() > 20, "{id}: recorded output is there");
        if ours == theirs {
            exact += 1;
        } else if let Err(e) = compare(&ours, &theirs) {
            failures.push(format!("{id}: {e}"));
        } else if !NOT_EXACT.contains(&id.as_str()) {
            failures.push(format!("{id}: within 1e-9 but not byte for byte"));
        }
    }
    assert!(failures.is_empty(), "{} of {} byte-exact; failures:\n{}", exact, cmds.len(), failures.join("\n\n"));
    assert_eq!(exact, cmds.len() - NOT_EXACT.len(), "byte-exact runs");
}

#[test]
fn comparison_can_fail() {
    assert!(compare("\nm polygon a\n0\n0\n3\n1 2 3\n", "\nm polygon a\n0\n0\n3\n1 2 3.0000000001\n").is_ok());
    assert!(compare("\nm polygon a\n0\n0\n3\n1 2 3\n", "\nm polygon a\n0\n0\n3\n1 2 3.00001\n").is_err());
    assert!(compare("\nm polygon a\n0\n0\n3\n1 2 1e-16\n", "\nm polygon a\n0\n0\n3\n1 2 0\n").is_ok());
    assert!(compare("\nm polygon a\n0\n0\n3\n1 2 1e-8\n", "\nm polygon a\n0\n0\n3\n1 2 0\n").is_err());
    assert!(compare("\nm polygon a\n", "\nm polygon b\n").is_err());
    assert!(compare("\nm polygon a\n", "\nm polygon a\n\nm polygon b\n").is_err());
}

#[test]
fn language_errors_and_options_reach_the_caller() {
    let dir = data_dir();
    let env = Env { dir: &dir, lang: Some(&Cal) };
    let err = |cmd: &str| run(&split_command(cmd).unwrap(), &env).unwrap().unwrap_err();
    assert!(err("genrev m r t 1+t 0").contains("'0' is not a positive count"));
    assert!(err("genworm m w t 0 0 .1 -3").contains("not a positive count"));
    assert!(err("gensurf m s s t 0 0 3").contains("not a positive count"));
    assert_eq!(err("genrev m r t 'q(t)' 8"), "-e:1:11: undefined function `q`");
    assert_eq!(err("genrev m r t 'q(t' 8"), "in 'R`SYS`(t)=q(t;': -e:1:14: ')' expected");
    assert!(err("genrev m r t 1+t 'n+' -e n=2").starts_with("in 'n+': count:1:3: "));
    assert!(err("genrev m r t 1+t 8 -x").contains("unknown option '-x'"));
    assert!(err("genrev m r t 1+t 8 -e").contains("'-e' needs an argument"));
    assert!(err("gensurf m d s t zdata6.txt 3 3").contains("bad number of data points"));
    // `-f` reads the file found (here by its ./ name): not a .cal file.
    let e = err("genrev m r t 1+t 8 -f ./verts.txt -s");
    assert!(e.ends_with("verts.txt:1:1: illegal variable name"), "{e}");
}

