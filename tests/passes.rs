//! Progressive passes (`mkpmap --pass i`, `-ap p0.tpm,p1.tpm,… N`) on the
//! Cornell box: one pass is the plain estimate, the order of the maps does
//! not matter, and 8 passes of 150k photons, each with its bandwidth shrunk
//! by the progressive rule, beat 4 passes, which beat the median pass alone, against
//! Radiance's converged irradiance at the 14 points of
//! scripts/compare_radiance_cornell.py.

use glam::Vec3;
use slowlight::geometry::Backend;
use slowlight::map::build::MapSettings;
use slowlight::map::PhotonMap;
use slowlight::pipeline::{EstimateConfig, Passes, Renderer, World};
use std::path::Path;
use std::sync::{Arc, OnceLock};

const C_MM: f64 = 2.99792458e11;
const PASSES: u64 = 8;

/// The 14 points, 0.1 mm in front of their surfaces, and their normals
/// (printed by the comparison script's geometry).
const POINTS: [[f32; 6]; 14] = [
    [447.30144, 0.1, 100.656, 0.0, 1.0, 0.0],
    [148.63392, 0.1, 402.624, 0.0, 1.0, 0.0],
    [500.33984, 0.1, 520.056, 0.0, 1.0, 0.0],
    [55.264, 0.1, 27.96, 0.0, 1.0, 0.0],
    [444.8, 548.7, 111.84, 0.0, -1.0, 0.0],
    [111.2, 548.7, 447.36, 0.0, -1.0, 0.0],
    [386.96, 274.4, 559.1, 0.0, 0.0, -1.0],
    [166.416, 439.04, 559.1, 0.0, 0.0, -1.0],
    [0.1, 274.4, 279.6, 1.0, 0.0, 0.0],
    [553.5, 274.4009, 279.5997, -0.99995766, 0.008745985, -0.002861109],
    [185.5, 165.1, 169.0, 0.0, 1.0, 0.0],
    [368.5, 330.1, 351.25, 0.0, 1.0, 0.0],
    [265.09534, 82.5, 193.03017, 0.9534001, 0.0, 0.3017089],
    [393.03017, 165.0, 431.09534, 0.3017089, 0.0, 0.9534001],
];

/// Radiance's converged irradiance there, W/m² (mean of R, G, B):
/// `rtrace -I -ab 30 -aa 0 -ad 65536 -as 32768 -lr -10 -lw 1e-9`, from
/// docs/radiance-comparison.md (its convergence check agrees within 0.15 %).
const REFERENCE: [f64; 14] = [3.8789, 5.5732, 0.9407, 1.5514, 1.6786, 2.5398, 5.4849, 5.8148, 6.4537, 5.6939, 8.2158, 19.0103, 2.2623, 1.9567];

fn world() -> Arc<World> {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell/cornell.rad");
    Arc::new(World::load(&[scene], &Default::default(), Backend::Bvh).unwrap())
}

/// Pass `i`'s 150k-photon map, each built once.
fn maps() -> &'static (Arc<World>, Vec<Arc<PhotonMap>>) {
    static M: OnceLock<(Arc<World>, Vec<Arc<PhotonMap>>)> = OnceLock::new();
    M.get_or_init(|| {
        let w = world();
        let maps = (0..PASSES)
            .map(|i| {
                let mut s = MapSettings::new(150_000, C_MM);
                s.trace.pass = i;
                Arc::new(PhotonMap::build(&w, &s).unwrap())
            })
            .collect();
        (w, maps)
    })
}

fn passes(which: &[usize]) -> anyhow::Result<Passes> {
    let (w, maps) = maps();
    Passes::new(Some(w.clone()), which.iter().map(|&i| (format!("p{i}.tpm"), maps[i].clone())).collect())
}

fn points() -> Vec<(Vec3, Vec3)> {
    POINTS.iter().map(|p| (Vec3::new(p[0], p[1], p[2]), Vec3::new(p[3], p[4], p[5]))).collect()
}

fn grey(v: [f32; 3]) -> f64 {
    (v[0] as f64 + v[1] as f64 + v[2] as f64) / 3.0
}

/// Relative RMS error against the reference.
fn rms(values: &[[f32; 3]]) -> f64 {
    let sq: f64 = values.iter().zip(REFERENCE).map(|(v, r)| (grey(*v) / r - 1.0).powi(2)).sum();
    (sq / values.len() as f64).sqrt()
}

fn est() -> EstimateConfig {
    EstimateConfig { n: 200, ..EstimateConfig::default() }
}

#[test]
fn one_pass_is_the_plain_estimate_and_order_does_not_matter() {
    let (w, maps) = maps();
    let plain = Renderer::new(w.clone(), maps[0].clone()).irradiance(&points(), &est(), None).unwrap();
    assert_eq!(passes(&[0]).unwrap().irradiance(&points(), &est(), None).unwrap(), plain);
    let ab = passes(&[0, 1, 2]).unwrap().irradiance(&points(), &est(), Some(3e-9)).unwrap();
    let ba = passes(&[2, 0, 1]).unwrap().irradiance(&points(), &est(), Some(3e-9)).unwrap();
    assert_eq!(ab, ba);
}

#[test]
fn passes_converge_past_the_median_pass() {
    let (w, maps) = maps();
    let single: Vec<f64> = maps.iter().map(|m| rms(&Renderer::new(w.clone(), m.clone()).irradiance(&points(), &est(), None).unwrap())).collect();
    let all: Vec<usize> = (0..PASSES as usize).collect();
    let mean = rms(&passes(&all).unwrap().irradiance(&points(), &est(), None).unwrap());
    // Against the median pass: one pass can be lucky at 14 points (with
    // these random numbers pass 0 is, at 1.87 % against the median 2.3 %).
    let mut sorted = single.clone();
    sorted.sort_by(f64::total_cmp);
    let median = 0.5 * (sorted[3] + sorted[4]);
    let four = rms(&passes(&all[..4]).unwrap().irradiance(&points(), &est(), None).unwrap());
    assert!(mean < four && four < median, "RMS of the median pass, 4 and 8 passes: {:.2} %, {:.2} %, {:.2} % (all: {single:.4?})", 100.0 * median, 100.0 * four, 100.0 * mean);
}

#[test]
fn passes_of_other_maps_or_twice_the_same_are_refused() {
    let (w, maps) = maps();
    let e = passes(&[1, 0, 1]).err().unwrap().to_string();
    assert!(e.contains("are both pass 1"), "{e}");
    let other = Arc::new(PhotonMap::build(w, &MapSettings::new(20_000, C_MM / 1000.0)).unwrap());
    let e = Passes::new(Some(w.clone()), vec![("a.tpm".into(), maps[0].clone()), ("m.tpm".into(), other)]).err().unwrap().to_string();
    assert!(e.contains("m.tpm: not a pass of the same map as a.tpm"), "{e}");
}

/// The `slowlight` binary, run in `dir` with `stdin` as its input.
fn cli(args: &[&str], dir: &Path, stdin: &str) -> (bool, Vec<u8>, String) {
    use std::io::Write;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_slowlight"))
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run slowlight");
    // A command that refuses its options exits before reading stdin.
    let _ = child.stdin.take().unwrap().write_all(stdin.as_bytes());
    let o = child.wait_with_output().unwrap();
    (o.status.success(), o.stdout.clone(), format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)))
}

fn ok(args: &[&str], dir: &Path) -> Vec<u8> {
    let (success, out, text) = cli(args, dir, "");
    assert!(success, "slowlight {}: {text}", args.join(" "));
    out
}

/// Refused, with `want` in the message.
fn refused(args: &[&str], dir: &Path, want: &str) {
    let (success, _, text) = cli(args, dir, "");
    assert!(!success && text.contains(want), "slowlight {}: expected an error with '{want}': {text}", args.join(" "));
}

fn same_files(a: &Path, b: &Path, names: &[&str]) {
    for n in names {
        let (x, y) = (std::fs::read(a.join(n)).unwrap_or_else(|e| panic!("{}: {e}", a.join(n).display())), std::fs::read(b.join(n)).unwrap_or_else(|e| panic!("{}: {e}", b.join(n).display())));
        assert!(x == y, "{n}: {} and {} differ ({} vs {} bytes)", a.display(), b.display(), x.len(), y.len());
    }
}

const PROBE_POINTS: &str = "278 0.1 279 0 1 0 floor\n278 548.7 279 0 -1 0 ceiling\n0.1 274 280 1 0 0 left\n553.5 274 280 -1 0 0 right\n278 274 559.1 0 0 -1 back\n";

/// Three pass maps of 20k photons, made by `mkpmap --pass i` in `dir`.
fn pass_maps(dir: &Path) -> String {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell/cornell.rad");
    for i in ["0", "1", "2"] {
        ok(&["mkpmap", "-apt", &format!("p{i}.tpm"), "20k", "2.99792458e11", "-apr", "5", "-lr", "12", "--pass", i, scene.to_str().unwrap()], dir);
    }
    std::fs::write(dir.join("pts.txt"), PROBE_POINTS).unwrap();
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::create_dir_all(dir.join("b")).unwrap();
    scene.to_str().unwrap().to_string()
}

fn view_file() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell/cornell.vf").to_str().unwrap().to_string()
}

#[test]
fn passes_flag_gives_the_bytes_of_the_explicit_list() {
    let dir = tempfile::tempdir().unwrap();
    let scene = pass_maps(dir.path());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let (vf, list) = (view_file(), "../p0.tpm,../p1.tpm,../p2.tpm");
    // A steady frame (interpolated), a frame at a time and a cube.
    for (map, extra, d) in [(list, None, &a), ("../p0.tpm", Some("3"), &b)] {
        let with = |args: &[&str]| {
            let mut v: Vec<&str> = args.to_vec();
            if let Some(p) = extra {
                v.extend(["--passes", p]);
            }
            ok(&v, d)
        };
        with(&["render", map, &scene, "-vf", &vf, "-x", "24", "-y", "20", "-N", "40", "-o", "steady.hdr"]);
        with(&["render", map, &scene, "-vf", &vf, "-x", "24", "-y", "20", "-N", "60", "--time", "2.5ns", "-o", "t.exr"]);
        with(&["render", map, &scene, "-vf", &vf, "-x", "20", "-y", "16", "-N", "60", "--times", "0..8ns:16", "-o", "cube.npy"]);
        with(&["rpict", "-ap", map, "40", "2ns", "-vf", &vf, "-x", "16", "-y", "16", "-o", "rpict.hdr", &scene]);
        with(&["probe", map, &scene, "--points", "../pts.txt", "--times", "0..12ns:24", "-N", "80", "-o", "probe.csv"]);
    }
    same_files(&a, &b, &["steady.hdr", "t.exr", "cube.npy", "cube.json", "rpict.hdr", "probe.csv", "probe-summary.csv"]);
    // rtrace, values at points; and a template map that is not pass 0.
    let points = "278 0.1 279 0 1 0\n100 0.1 100 0 1 0\n278 548.7 279 0 -1 0\n";
    let rtrace = |map: &str, extra: &[&str]| {
        let mut v = vec!["rtrace", "-I", "-ap", map, "40", "1.5ns"];
        v.extend_from_slice(extra);
        v.push(&scene);
        let (success, out, text) = cli(&v, dir.path(), points);
        assert!(success, "{text}");
        out
    };
    let explicit = rtrace("p0.tpm,p1.tpm,p2.tpm", &[]);
    assert!(String::from_utf8_lossy(&explicit).contains("PASSES=3 passes 0..2"));
    assert_eq!(String::from_utf8_lossy(&rtrace("p0.tpm", &["--passes", "3"])), String::from_utf8_lossy(&explicit));
    assert_eq!(String::from_utf8_lossy(&rtrace("p2.tpm", &["--passes", "3"])), String::from_utf8_lossy(&explicit));
    assert_eq!(String::from_utf8_lossy(&rtrace("p1.tpm,p0.tpm", &["--passes", "3"])), String::from_utf8_lossy(&explicit));
    // A map of the `photons` form traces its passes with its own options too.
    for i in ["0", "1"] {
        ok(&["photons", &scene, "-n", "15k", "-u", "mm", "--seed", "2", "--pass", i, "-o", &format!("r{i}.tpm")], dir.path());
    }
    assert_eq!(String::from_utf8_lossy(&rtrace("r1.tpm", &["--passes", "2"])), String::from_utf8_lossy(&rtrace("r0.tpm,r1.tpm", &[])));
    // A pass the average does not hold, and both flags at once, are refused.
    refused(&["rtrace", "-I", "-ap", "p2.tpm", "40", "--passes", "2", &scene], dir.path(), "p2.tpm is pass 2, but --passes 2 averages passes 0..1");
    refused(&["render", "p0.tpm", &scene, "-vf", &vf, "-x", "8", "-y", "8", "-o", "x.hdr", "--passes", "2", "--pass-of", "0/2"], dir.path(), "not both");
}

#[test]
fn pass_outputs_merge_into_the_mean_in_any_order() {
    let dir = tempfile::tempdir().unwrap();
    let scene = pass_maps(dir.path());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let (vf, list) = (view_file(), "../p0.tpm,../p1.tpm,../p2.tpm");
    let frame = ["-vf", vf.as_str(), "-x", "24", "-y", "20", "-N", "60", "--time", "2ns", "-o", "f.hdr", "-o", "f.png"];
    let cube = ["-vf", vf.as_str(), "-x", "20", "-y", "15", "-N", "60", "--times", "0..8ns:16", "-o", "cube.npy", "--streak", "row=7"];
    let probe = ["--points", "../pts.txt", "--times", "0..12ns:24", "-N", "80", "-o", "probe.csv"];
    let args = |cmd: &str, map: &str, opts: &[&str], extra: &[&str], d: &Path| {
        let mut v = vec![cmd, map, scene.as_str()];
        v.extend_from_slice(opts);
        v.extend_from_slice(extra);
        ok(&v, d);
    };
    args("render", list, &frame, &[], &a);
    args("render", list, &cube, &[], &a);
    args("probe", list, &probe, &[], &a);
    // Each pass from its own map or traced from pass 0's; the cube's passes also in 2 shards each.
    for k in ["0", "1", "2"] {
        let own = format!("../p{k}.tpm");
        let of = format!("{k}/3");
        args("render", &own, &frame, &["--pass-of", &of], &b);
        args("probe", "../p0.tpm", &probe, &["--pass-of", &of], &b);
        for s in ["0/2", "1/2"] {
            args("render", "../p0.tpm", &cube, &["--pass-of", &of, "--shard", s], &b);
        }
    }
    ok(&["merge", "f.hdr.pass-2-of-3", "f.hdr.pass-0-of-3", "f.hdr.pass-1-of-3"], &b);
    let cubes = ["cube.npy.pass-1-of-3.shard-1-of-2", "cube.npy.pass-0-of-3.shard-0-of-2", "cube.npy.pass-2-of-3.shard-0-of-2", "cube.npy.pass-0-of-3.shard-1-of-2", "cube.npy.pass-2-of-3.shard-1-of-2", "cube.npy.pass-1-of-3.shard-0-of-2"];
    ok(&[&["merge"][..], &cubes].concat(), &b);
    ok(&["merge", "probe.csv.pass-1-of-3", "probe.csv.pass-2-of-3", "probe.csv.pass-0-of-3"], &b);
    same_files(&a, &b, &["f.hdr", "f.png", "cube.npy", "cube.json", "streak-row7.png", "streak-row7.exr", "probe.csv", "probe-summary.csv"]);
    // By row band: each shard's passes joined on their own, then the bands: the same bytes.
    for f in ["cube.npy", "cube.json", "streak-row7.png", "streak-row7.exr"] {
        std::fs::remove_file(b.join(f)).unwrap();
    }
    refused(&["merge", "--band", cubes[0], cubes[1]], &b, "--band joins the passes of one shard");
    refused(&["merge", "--band", cubes[0], cubes[3]], &b, "pass 2/3, shard 1/2 of cube.npy.pass-1-of-3.shard-1-of-2 missing");
    refused(&["merge", "--band", "f.hdr.pass-0-of-3", "f.hdr.pass-1-of-3", "f.hdr.pass-2-of-3"], &b, "not a pass of a sharded job");
    ok(&["merge", "--band", cubes[0], cubes[3], cubes[4]], &b);
    ok(&["merge", "--band", cubes[2], cubes[5], cubes[1]], &b);
    assert!(!b.join("cube.npy").exists(), "a band merge wrote the job's output");
    refused(&["merge", "cube.npy.shard-1-of-2"], &b, "shard 0/2 of cube.npy.shard-1-of-2 missing");
    refused(&["merge", "cube.npy.shard-1-of-2", cubes[1], cubes[2]], &b, "is not part of the same render");
    ok(&["merge", "cube.npy.shard-1-of-2", "cube.npy.shard-0-of-2"], &b);
    same_files(&a, &b, &["cube.npy", "cube.json", "streak-row7.png", "streak-row7.exr"]);

    // Missing, duplicated and foreign passes are named, and nothing is written.
    std::fs::remove_file(b.join("f.hdr")).unwrap();
    refused(&["merge", "f.hdr.pass-2-of-3", "f.hdr.pass-0-of-3"], &b, "pass 1/3 of f.hdr.pass-2-of-3 missing");
    refused(&["merge", "f.hdr.pass-2-of-3", "f.hdr.pass-0-of-3", "f.hdr.pass-2-of-3"], &b, "are both pass 2/3");
    refused(&["merge", "f.hdr.pass-0-of-3", "f.hdr.pass-1-of-3", "cube.npy.pass-2-of-3.shard-0-of-2"], &b, "is not part of the same render");
    let mut other = frame.to_vec();
    other[7] = "61";
    args("render", "../p2.tpm", &other, &["--pass-of", "2/3"], &dir.path().join("a"));
    refused(&["merge", "f.hdr.pass-0-of-3", "f.hdr.pass-1-of-3", "../a/f.hdr.pass-2-of-3"], &b, "../a/f.hdr.pass-2-of-3: pass 2/3 is not part of the same render");
    args("render", "../p1.tpm", &frame, &["--pass-of", "1/4"], &dir.path().join("a"));
    refused(&["merge", "f.hdr.pass-0-of-3", "../a/f.hdr.pass-1-of-4", "f.hdr.pass-2-of-3"], &b, "pass 1/4 is not part of the same render");
    // Another map (another seed) traced for pass 1.
    ok(&["mkpmap", "-apt", "q1.tpm", "20k", "2.99792458e11", "-apr", "6", "-lr", "12", "--pass", "1", &scene], dir.path());
    args("render", "../q1.tpm", &frame, &["--pass-of", "1/3"], &dir.path().join("a"));
    refused(&["merge", "f.hdr.pass-0-of-3", "../a/f.hdr.pass-1-of-3", "f.hdr.pass-2-of-3"], &b, "is not part of the same render");
    assert!(!b.join("f.hdr").exists(), "a refused merge wrote its output");
}

#[test]
fn probe_shards_join_into_the_whole() {
    let dir = tempfile::tempdir().unwrap();
    let scene = pass_maps(dir.path());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let probe = |d: &Path, extra: &[&str]| {
        let mut v = vec!["probe", "../p0.tpm,../p1.tpm", scene.as_str(), "--points", "../pts.txt", "--times", "0..12ns:24", "-N", "80", "-o", "probe.csv", "--plot", "probe.png"];
        v.extend_from_slice(extra);
        ok(&v, d);
    };
    probe(&a, &[]);
    for s in ["0/3", "1/3", "2/3"] {
        probe(&b, &["--shard", s]);
    }
    ok(&["merge", "probe.csv.shard-2-of-3", "probe.csv.shard-0-of-3", "probe.csv.shard-1-of-3"], &b);
    same_files(&a, &b, &["probe.csv", "probe-summary.csv", "probe.png"]);
    // Each point has its own random stream: a shard's values are the whole file's.
    let whole = std::fs::read_to_string(a.join("probe-summary.csv")).unwrap();
    assert_eq!(whole.lines().count(), 6, "{whole}");
    refused(&["merge", "probe.csv.shard-2-of-3", "probe.csv.shard-0-of-3"], &b, "shard 1/3 of probe.csv.shard-2-of-3 missing");
    refused(&["merge", "probe.csv.shard-2-of-3", "probe.csv.shard-0-of-3", "probe.csv.shard-0-of-3"], &b, "are both shard 0/3");
}

#[test]
fn rtrace_passes_and_shards_merge_into_one_process_output() {
    let dir = tempfile::tempdir().unwrap();
    let scene = pass_maps(dir.path());
    let points: String = PROBE_POINTS.lines().map(|l| l.split_whitespace().take(6).collect::<Vec<_>>().join(" ") + "\n").collect();
    let run = |extra: &[&str], d: &Path| {
        let mut v = vec!["rtrace", "-I", "-ap", "../p0.tpm", "80", scene.as_str(), "--gather", "16"];
        v.extend_from_slice(extra);
        let (success, out, text) = cli(&v, d, &points);
        assert!(success, "slowlight {}: {text}", v.join(" "));
        out
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    // One process averaging 3 passes (pass 0 from its map, 1 and 2 traced), to standard output and with -o.
    let whole = run(&["--passes", "3"], &a);
    run(&["--passes", "3", "-o", "values.txt"], &a);
    assert_eq!(std::fs::read(a.join("values.txt")).unwrap(), whole);
    assert_eq!(String::from_utf8_lossy(&whole).lines().filter(|l| l.split('\t').count() == 3).count(), 5);
    // Each pass of each of two shards, merged in any order: the same bytes.
    for k in ["2/3", "0/3", "1/3"] {
        for s in ["1/2", "0/2"] {
            run(&["--pass-of", k, "--shard", s, "-o", "values.txt"], &b);
        }
    }
    let parts: Vec<String> = ["2", "0", "1"].iter().flat_map(|k| ["1", "0"].map(|s| format!("values.txt.pass-{k}-of-3.shard-{s}-of-2"))).collect();
    let names: Vec<&str> = parts.iter().map(String::as_str).collect();
    refused(&[&["merge"], &names[..5]].concat(), &b, "missing");
    assert!(!b.join("values.txt").exists(), "a refused merge wrote its output");
    ok(&[&["merge"], &names[..]].concat(), &b);
    same_files(&a, &b, &["values.txt"]);
    // By band: shard 1's and shard 0's passes, then the two bands (f64 sums, divided once).
    std::fs::remove_file(b.join("values.txt")).unwrap();
    ok(&["merge", "--band", names[0], names[2], names[4]], &b);
    ok(&["merge", "--band", names[5], names[3], names[1]], &b);
    ok(&["merge", "values.txt.shard-0-of-2", "values.txt.shard-1-of-2"], &b);
    same_files(&a, &b, &["values.txt"]);
    // A partial output needs a file to merge into.
    let (success, _, text) = cli(&["rtrace", "-I", "-ap", "../p0.tpm", "80", scene.as_str(), "--shard", "0/2"], &b, &points);
    assert!(!success && text.contains("give -o FILE"), "{text}");
}
