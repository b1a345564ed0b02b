//! End-to-end tests of the `slowlight` binary: the commands a user types,
//! their outputs, and clear errors with a non-zero exit on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_slowlight"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn cornell() -> PathBuf {
    root().join("examples/cornell/cornell.rad")
}

fn run(args: &[&str], dir: &Path) -> Output {
    bin().args(args).current_dir(dir).stdin(Stdio::null()).output().expect("run slowlight")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// A small map of the Cornell box shared by several tests.
fn small_map(dir: &Path) -> PathBuf {
    let map = dir.join("cornell.tpm");
    let o = run(&["mkpmap", "-apt", map.to_str().unwrap(), "100k", "2.99792458e11", cornell().to_str().unwrap()], dir);
    assert!(o.status.success(), "{}", text(&o));
    map
}

#[test]
fn check_reports_the_cornell_box() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&["check", "--units", "mm", cornell().to_str().unwrap()], dir.path());
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("16 polygons"), "{t}");
    assert!(t.contains("light sources: 1"), "{t}");
    // 100 W/sr/m² × 0.130 m × 0.105 m × π = 4.2883 W per channel.
    assert!(t.contains("4.2883 4.2883 4.2883 W"), "{t}");
    assert!(t.contains("(556, 548.8, 559.2) mm"), "{t}");
}

#[test]
fn check_reads_the_cornell_box_through_xform() {
    let dir = tempfile::tempdir().unwrap();
    let inc = dir.path().join("moved.rad");
    std::fs::write(&inc, format!("!xform -t 1000 0 0 {}\n", cornell().display())).unwrap();
    let o = run(&["check", "--units", "mm", inc.to_str().unwrap()], dir.path());
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("16 polygons") && t.contains("(1000, 0, 0)"), "{t}");
}

#[test]
fn shell_commands_are_refused_and_not_run() {
    let dir = tempfile::tempdir().unwrap();
    let marker = dir.path().join("ran");
    let scene = dir.path().join("evil.rad");
    std::fs::write(&scene, format!("# a scene\n!touch {}\n", marker.display())).unwrap();
    let o = run(&["check", scene.to_str().unwrap()], dir.path());
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(t.contains("evil.rad:2:") && t.contains("--allow-shell"), "{t}");
    assert!(!marker.exists(), "the shell command ran");
}

#[test]
fn malformed_scenes_fail_with_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    for (name, body, want) in [
        ("unknown.rad", "void plastic w\n0\n0\n5 .5 .5 .5 0 0\nw blob b\n0\n0\n0\n", "unknown.rad:5:"),
        ("count.rad", "void plastic w\n0\n0\n4 .5 .5 .5 0\n", "count.rad:"),
        ("nan.rad", "void plastic w\n0\n0\n5 .5 nan .5 0 0\n", "nan.rad:4:"),
        ("undef.rad", "nothing polygon p\n0\n0\n9 0 0 0 1 0 0 0 1 0\n", "undef.rad:1:"),
        ("missing.rad", "!xform -t 1 0 0 no-such-file.rad\n", "missing.rad:1:"),
        ("huge.rad", "void plastic w\n0\n0\n99999999999 1 2 3\n", "huge.rad:"),
    ] {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        let o = run(&["check", p.to_str().unwrap()], dir.path());
        let t = text(&o);
        assert_eq!(o.status.code(), Some(1), "{name}: {t}");
        assert!(t.contains(want), "{name}: {t}");
        assert!(!t.contains("panicked"), "{name}: {t}");
    }
    let p = dir.path().join("binary.rad");
    std::fs::write(&p, [0u8, 159, 146, 150, 0, 1, 2, 255]).unwrap();
    let o = run(&["check", p.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(!text(&o).contains("panicked"));
}

#[test]
fn preview_writes_a_png_of_the_cornell_box() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.png");
    let vf = root().join("examples/cornell/cornell.vf");
    let o = run(
        &["preview", cornell().to_str().unwrap(), "-vf", vf.to_str().unwrap(), "-x", "64", "-y", "64", "-o", out.to_str().unwrap()],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 64));
    // Red wall on the left, green wall on the right (Cornell's camera looks along +z).
    let left = img.get_pixel(3, 32);
    let right = img.get_pixel(60, 32);
    assert!(left[0] > 2 * left[1].max(1) && right[1] > 2 * right[0].max(1), "left {left:?} right {right:?}");
}

#[test]
fn map_info_points_and_corruption() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path());
    // Existing file is not overwritten without -fo+.
    let o = run(&["mkpmap", "-apt", map.to_str().unwrap(), "10k", "2.99792458e11", cornell().to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("-fo+"), "{}", text(&o));

    let o = run(&["info", map.to_str().unwrap()], dir.path());
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("28 B per photon") && t.contains("checksums:          OK"), "{t}");
    assert!(t.contains("W (R G B)") && t.contains("scene units/s"), "{t}");
    assert!(t.contains("3D index:           stored for the ") && t.contains("order verified"), "{t}");

    let ply = dir.path().join("cloud.ply");
    let o = run(&["points", map.to_str().unwrap(), "-o", ply.to_str().unwrap(), "--max", "5000"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let bytes = std::fs::read(&ply).unwrap();
    let head = String::from_utf8_lossy(&bytes[..400.min(bytes.len())]).to_string();
    assert!(head.contains("binary_little_endian") && head.contains("property float time"), "{head}");

    // A truncated copy and a flipped byte are rejected clearly.
    let data = std::fs::read(&map).unwrap();
    let cut = dir.path().join("cut.tpm");
    std::fs::write(&cut, &data[..data.len() / 2]).unwrap();
    let o = run(&["info", cut.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("truncated"), "{}", text(&o));
    let mut flipped = data.clone();
    let k = data.len() / 2;
    flipped[k] ^= 0x40;
    let bad = dir.path().join("bad.tpm");
    std::fs::write(&bad, &flipped).unwrap();
    let o = run(&["info", bad.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("checksum"), "{}", text(&o));
    assert!(!text(&o).contains("panicked"));
    // Every command that loads the map checks the blocks, not only `info`.
    let o = run(&["rtrace", "-ap", bad.to_str().unwrap(), "50", cornell().to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("bad.tpm") && text(&o).contains("checksum mismatch"), "{}", text(&o));
    // The stored 3D index: a flipped word, and a forged one whose checksum was mended.
    let at = data.windows(8).rposition(|w| w == b"SLIDX3D\0").expect("the map stores its 3D index");
    let entries = u32::from_le_bytes(data[at + 8..at + 12].try_into().unwrap()) as usize;
    let mut flipped = data.clone();
    flipped[at + 16] ^= 0x01;
    std::fs::write(&bad, &flipped).unwrap();
    let o = run(&["rtrace", "-ap", bad.to_str().unwrap(), "50", cornell().to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("bad.tpm: 3D index (bytes ") && text(&o).contains("checksum mismatch"), "{}", text(&o));
    let mut forged = data.clone();
    forged[at + 16..at + 20].copy_from_slice(&0x3fff_ffffu32.to_le_bytes());
    let crc = crc32fast::hash(&forged[at + 16..at + 16 + 4 * entries]);
    forged[at + 12..at + 16].copy_from_slice(&crc.to_le_bytes());
    std::fs::write(&bad, &forged).unwrap();
    for cmd in [vec!["info", bad.to_str().unwrap()], vec!["rtrace", "-ap", bad.to_str().unwrap(), "50", cornell().to_str().unwrap()]] {
        let o = run(&cmd, dir.path());
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains("bad.tpm: 3D index: entry 0 names photon 1073741823"), "{}", text(&o));
        assert!(!text(&o).contains("panicked"));
    }
}

#[test]
fn rpict_seed_form_writes_a_radiance_picture_and_rtrace_gives_units() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path());
    let vf = root().join("examples/cornell/cornell.vf");
    let hdr = dir.path().join("frame.hdr");
    let o = run(
        &["rpict", "-ap", map.to_str().unwrap(), "50", "5e-9", "-vf", vf.to_str().unwrap(), "-x", "32", "-y", "32", "-o", hdr.to_str().unwrap(), cornell().to_str().unwrap()],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let head = String::from_utf8_lossy(&std::fs::read(&hdr).unwrap()[..600]).to_string();
    for want in ["#?RADIANCE", "VIEW=", "EXPOSURE=", "TIME=5e-9 s", "QUANTITY=density", "UNIT=W/sr/m^2/s", "CLOCK=world", "-Y 32 +X 32"] {
        assert!(head.contains(want), "missing {want} in {head}");
    }

    // rtrace -I at a floor point in full view of the lamp: all four quantities.
    let point = "450 0.5 100 0 1 0\n";
    let mut values = Vec::new();
    for args in [vec!["-h", "-I"], vec!["-I"], vec!["-h", "-I", "--quantity", "step"], vec!["-h", "-I", "--pulse", "1ns"]] {
        let mut cmd = bin();
        cmd.arg("rtrace").args(&args).args(["-ap", map.to_str().unwrap(), "50"]);
        if args.len() > 2 || args == vec!["-I"] {
            cmd.arg("5ns");
        }
        let mut child = cmd.arg(cornell()).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        use std::io::Write;
        child.stdin.take().unwrap().write_all(point.as_bytes()).unwrap();
        let o = child.wait_with_output().unwrap();
        let t = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(o.status.success(), "{args:?}: {}", text(&o));
        if args == vec!["-I"] {
            assert!(t.contains("UNIT=W/m^2/s") && t.contains("QUANTITY=density"), "{t}");
        }
        let last = t.lines().last().unwrap();
        let v: Vec<f64> = last.split_whitespace().map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), 3, "{t}");
        values.push(v[0]);
    }
    // Direct light alone, integrated over the lamp, is 3.11 W/m² there; the
    // walls add indirect light. 50-photon estimates carry about 15 % noise.
    assert!(values[0] > 0.85 * 3.11 && values[0] < 8.0, "steady {}", values[0]);
    // By 5 ns most light has arrived: step is a large share of steady.
    assert!(values[2] > 0.5 * values[0] && values[2] <= values[0] * 1.2, "step {} vs steady {}", values[2], values[0]);
}

#[test]
fn bad_options_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (args, want) in [
        (vec!["mkpmap", "-apt", "m.tpm", "2m", "fast", "x.rad"], "speed of light"),
        (vec!["mkpmap", "-apt", "m.tpm", "2m", "3e8", "x.oct"], "x.oct: cannot open"),
        (vec!["photons", "x.rad", "-o", "m.tpm", "-n", "lots"], "count"),
        (vec!["info", "nonexistent.tpm"], "nonexistent.tpm"),
        (vec!["render", "nonexistent.tpm", "x.rad", "-o", "a.png", "--time", "soon"], "time"),
        (vec!["rpict", "-ap", "m.tpm", "50", "-x", "0", "x.rad"], "-x"),
        (vec!["rpict", "-ap", "m.tpm", "50", "--shadow-samples", "0", "x.rad"], "--shadow-samples needs a whole number from 1 to 4096"),
        (vec!["render", "m.tpm", "x.rad", "-o", "a.png", "--shadow-samples", "lots"], "--shadow-samples"),
        (vec!["render", "m.tpm", "x.rad", "-o", "c.npy", "--times", "0..1ns:8", "--shadow-samples", "0"], "0 is not in 1..=4096"),
        (vec!["rpict", "-ap", "m.tpm", "50", "--late-bandwidth", "0", "x.rad"], "rpict: --late-bandwidth needs a whole number of at least 1 (times N), found '0'"),
        (vec!["render", "m.tpm", "x.rad", "-o", "c.npy", "--late-bandwidth", "many"], "invalid value 'many' for '--late-bandwidth"),
        (vec!["merge", "--band", "nonexistent.npy.pass-0-of-2.shard-0-of-2"], "nonexistent.npy.pass-0-of-2.shard-0-of-2"),
    ] {
        let o = run(&args, dir.path());
        let t = text(&o);
        assert_ne!(o.status.code(), Some(0), "{args:?}: {t}");
        assert!(t.contains(want), "{args:?}: {t}");
        assert!(!t.contains("panicked"), "{args:?}: {t}");
    }
    // A late bandwidth of 0 (through the library's resolve, as probes and cubes take it).
    let map = small_map(dir.path());
    let (vf, scene) = (root().join("examples/cornell/cornell.vf"), cornell());
    let args = ["render", map.to_str().unwrap(), scene.to_str().unwrap(), "-vf", vf.to_str().unwrap(), "-x", "8", "-y", "8", "--times", "0..1ns:4", "--late-bandwidth", "0", "-o", "c.npy"];
    let o = run(&args, dir.path());
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(t.contains("--late-bandwidth must be a whole number of at least 1 (times N), found 0") && !t.contains("panicked"), "{t}");
    assert!(!dir.path().join("c.npy").exists(), "a refused render wrote its output");
    // Asking for more photons than memory can hold is refused up front.
    let o = run(&["mkpmap", "-apt", "m.tpm", "9000g", "2.99792458e11", cornell().to_str().unwrap()], dir.path());
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(t.contains("memory"), "{t}");
}

/// slowlight with `args` and the Cornell box, its standard streams piped.
fn piped_on_cornell(args: &[&str]) -> std::process::Child {
    bin().args(args).arg(cornell()).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
}

fn rtrace_steady(map: &Path, point: &str, n: &str) -> f64 {
    let mut child = piped_on_cornell(&["rtrace", "-h", "-I", "-ap", map.to_str().unwrap(), n]);
    use std::io::Write;
    child.stdin.take().unwrap().write_all(point.as_bytes()).unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let v: Vec<f64> = String::from_utf8_lossy(&o.stdout).split_whitespace().map(|x| x.parse().unwrap()).collect();
    // Radiance's luminance weights, as the probe uses.
    0.265 * v[0] + 0.670 * v[1] + 0.065 * v[2]
}

#[test]
fn probe_profiles_integrate_to_steady_and_summarise() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path());
    let pts = dir.path().join("pts.txt");
    std::fs::write(&pts, "450 0.5 100 0 1 0 floor\n0.5 300 300 1 0 0 green_wall\n").unwrap();
    let csv = dir.path().join("profile.csv");
    let png = dir.path().join("profile.png");
    let o = run(
        &["probe", map.to_str().unwrap(), cornell().to_str().unwrap(), "--points", pts.to_str().unwrap(), "--times", "0..60ns:600", "-o", csv.to_str().unwrap(), "--plot", png.to_str().unwrap()],
        dir.path(),
    );
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("rise 90%") && t.contains("decay"), "{t}");
    let body = std::fs::read_to_string(&csv).unwrap();
    let mut lines = body.lines();
    assert_eq!(lines.next().unwrap(), "time_s,floor [W/m^2/s],green_wall [W/m^2/s]");
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 600);
    let dt = rows[1][0] - rows[0][0];
    assert!((dt - 1e-10).abs() < 1e-15);
    for (col, point) in [(1, "450 0.5 100 0 1 0\n"), (2, "0.5 300 300 1 0 0\n")] {
        let integral: f64 = rows.iter().map(|r| r[col]).sum::<f64>() * dt;
        // An independent steady estimate with another bandwidth: both carry a
        // few % of noise at 100k photons.
        let steady = rtrace_steady(&map, point, "400");
        assert!((integral - steady).abs() < 0.12 * steady, "column {col}: ∫h dt = {integral}, steady = {steady}");
    }
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    assert!(dir.path().join("profile-summary.csv").exists());
    // A time box wider than the photon's own time of flight is refused.
    for blur in ["1.5", "NaN"] {
        let bad = dir.path().join("bad.csv");
        let o = run(
            &["probe", map.to_str().unwrap(), cornell().to_str().unwrap(), "--points", pts.to_str().unwrap(), "--times", "0..60ns:600", "--time-blur", blur, "-o", bad.to_str().unwrap()],
            dir.path(),
        );
        let t = text(&o);
        assert_ne!(o.status.code(), Some(0), "{blur}: {t}");
        assert!(t.contains("--time-blur must be between 0 and 1") && !t.contains("panicked"), "{blur}: {t}");
        assert!(!bad.exists(), "{blur}");
    }
}

/// Mean over the pixels and the R, G, B channels of an EXR picture.
fn exr_mean(path: &Path) -> f64 {
    let img = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |res, _| (res.width(), vec![0.0f32; res.width() * res.height()]),
        |(w, px): &mut (usize, Vec<f32>), pos, (r, g, b, _a): (f32, f32, f32, f32)| px[pos.y() * *w + pos.x()] = (r + g + b) / 3.0,
    )
    .unwrap();
    let px = &img.layer_data.channel_data.pixels.1;
    px.iter().map(|&v| v as f64).sum::<f64>() / px.len() as f64
}

/// Cube sampling options change the noise, not the light:
/// `--shadow-samples` (the direct arrivals differ pixel by pixel, the total
/// does not), and `--direct-side 1`, one stratified eye ray per pixel for
/// direct light against the default 4 × 4 (each early bin's total agrees,
/// the sidecar states the rays, none with direct photons, out-of-range
/// sides are refused).
#[test]
fn cube_sampling_options_change_the_noise_not_the_light() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path());
    let vf = root().join("examples/cornell/cornell.vf");
    let scene = cornell();
    let cube = |extra: &[&str], name: &str, size: &str, times: &str| {
        let npy = dir.path().join(name);
        let mut args = vec!["render", map.to_str().unwrap(), scene.to_str().unwrap(), "-vf", vf.to_str().unwrap(), "-x", size, "-y", size];
        args.extend(["--times", times, "-o", npy.to_str().unwrap()]);
        args.extend(extra);
        let o = run(&args, dir.path());
        assert!(o.status.success(), "{}", text(&o));
        let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(npy.with_extension("json")).unwrap()).unwrap();
        (slowlight::output::npy::read_npy_f32(&npy).unwrap().1, json["direct_light_eye_rays_per_pixel"].as_u64())
    };
    let ((a, _), (b, _)) = (cube(&[], "a.npy", "24", "0..6ns:30"), cube(&["--shadow-samples", "1"], "b.npy", "24", "0..6ns:30"));
    assert_ne!(a, b, "--shadow-samples 1 gave the default cube");
    let (sa, sb): (f64, f64) = (a.iter().map(|&v| v as f64).sum(), b.iter().map(|&v| v as f64).sum());
    assert!(sa > 0.0 && (sb / sa - 1.0).abs() < 0.05, "total {sb:.4e} vs {sa:.4e}");

    // Totals per bin of 1 ns over a 48² image.
    let per_bin = |data: &[f32]| -> Vec<f64> { (0..4).map(|b| data.chunks(12).map(|px| (px[3 * b] + px[3 * b + 1] + px[3 * b + 2]) as f64).sum()).collect() };
    let (four, rays4) = cube(&[], "four.npy", "48", "0..4ns:4");
    let (one, rays1) = cube(&["--direct-side", "1"], "one.npy", "48", "0..4ns:4");
    assert_eq!((rays4, rays1), (Some(16), Some(1)));
    // With direct light from photons no direct eye rays are traced, and the sidecar says so.
    assert_eq!(cube(&["--direct", "photons"], "photons.npy", "24", "0..4ns:4").1, None);
    let (four, one) = (per_bin(&four), per_bin(&one));
    // From 1 ns: light on the surfaces, not the lamp itself, which covers a
    // few pixels and is all silhouette.
    let total: f64 = four[1..].iter().sum();
    assert!(total > 0.0);
    for b in 1..4 {
        // Bins holding at least a tenth of that light: within 3 %.
        if four[b] > 0.1 * total {
            assert!((one[b] / four[b] - 1.0).abs() < 0.03, "bin {b}: {} against {}", one[b], four[b]);
        }
    }
    for bad in ["0", "9"] {
        let o = run(&["render", map.to_str().unwrap(), scene.to_str().unwrap(), "-vf", vf.to_str().unwrap(), "--times", "0..4ns:4", "--direct-side", bad, "-o", "x.npy"], dir.path());
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains("--direct-side"), "{}", text(&o));
        assert!(!dir.path().join("x.npy").exists());
    }
}

#[test]
fn a_cube_of_data_alone_is_the_cube_written_beside_pictures() {
    // Without a picture among the outputs no exposure is chosen (a steady
    // frame saved); the data must not depend on it.
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path());
    let vf = root().join("examples/cornell/cornell.vf");
    let scene = cornell();
    let cube = |outs: &[&str]| {
        let mut args = vec!["render", map.to_str().unwrap(), scene.to_str().unwrap(), "-vf", vf.to_str().unwrap(), "-x", "24", "-y", "24", "--times", "0..6ns:30"];
        for o in outs {
            args.extend(["-o", o]);
        }
        let o = run(&args, dir.path());
        assert!(o.status.success(), "{}", text(&o));
    };
    cube(&["alone.npy"]);
    cube(&["beside.npy", "sheet.png"]);
    let read = |f: &str| std::fs::read(dir.path().join(f)).unwrap();
    assert!(read("sheet.png").len() > 1000);
    assert_eq!(read("alone.npy"), read("beside.npy"));
}

#[test]
fn cube_bin_agrees_with_a_single_frame() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path());
    let vf = root().join("examples/cornell/cornell.vf");
    let npy = dir.path().join("cube.npy");
    let sheet = dir.path().join("sheet.png");
    let frame = dir.path().join("frame.exr");
    let scene = cornell();
    let common = ["-vf", vf.to_str().unwrap(), "-x", "48", "-y", "48"];
    let mut args = vec!["render", map.to_str().unwrap(), scene.to_str().unwrap()];
    args.extend(common);
    args.extend(["--times", "4.5ns..5.5ns:10", "--time-blur", "0", "-o", npy.to_str().unwrap(), "-o", sheet.to_str().unwrap()]);
    let o = run(&args, dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let (shape, cube) = slowlight::output::npy::read_npy_f32(&npy).unwrap();
    assert_eq!(shape, vec![48, 48, 10, 3]);
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("cube.json")).unwrap()).unwrap();
    assert_eq!(json["unit"], "W/sr/m^2/s");
    assert_eq!(json["bins"], 10);
    assert!((json["dt_s"].as_f64().unwrap() - 1e-10).abs() < 1e-16);
    // The automatic bound: twice the radius of N photons at the stored
    // photons' mean density over the bounding box's surface.
    let h = slowlight::map::file::load_tpm(&map, false).unwrap().header;
    let e: Vec<f64> = (0..3).map(|a| (h.bbox_max[a] - h.bbox_min[a]) as f64).collect();
    let area = 2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0]);
    let n = json["photons_per_estimate"].as_f64().unwrap();
    let expected = 2.0 * (n / (std::f64::consts::PI * h.stored as f64 / area)).sqrt();
    let bound = json["search_radius_bound_scene_units"].as_f64().unwrap();
    assert!((bound / expected - 1.0).abs() < 1e-4, "radius bound {bound} against {expected}");

    let mut args = vec!["render", map.to_str().unwrap(), scene.to_str().unwrap()];
    args.extend(common);
    args.extend(["--time", "5ns", "-o", frame.to_str().unwrap()]);
    let o = run(&args, dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let frame_mean = exr_mean(&frame);
    // The cube's bins around 5 ns, averaged over the image and the middle bins.
    let mut cube_mean = 0.0f64;
    for p in 0..48 * 48 {
        for b in 3..7 {
            let o = (p * 10 + b) * 3;
            cube_mean += (cube[o] + cube[o + 1] + cube[o + 2]) as f64 / 3.0;
        }
    }
    cube_mean /= 48.0 * 48.0 * 4.0;
    assert!(frame_mean > 0.0);
    // Both estimate the same smooth late-time density; different kernels and
    // 100k photons leave about 10 % between them.
    assert!((cube_mean - frame_mean).abs() < 0.2 * frame_mean, "cube {cube_mean:e} vs frame {frame_mean:e}");
}

/// Steady frames interpolate photon estimates between neighbouring pixels
/// by default: the picture must match one search per pixel (`--no-interp`) to
/// within the estimates' own noise, and both must read the same mean.
#[test]
fn interpolated_steady_frame_matches_one_search_per_pixel() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path());
    let vf = root().join("examples/cornell/cornell.vf");
    let scene = cornell();
    let mut means = Vec::new();
    for extra in [&[][..], &["--no-interp"], &["--shadow-samples", "16"]] {
        let out = dir.path().join(format!("f{}.exr", means.len()));
        let mut args = vec!["render", map.to_str().unwrap(), scene.to_str().unwrap(), "-vf", vf.to_str().unwrap()];
        args.extend(["-x", "96", "-y", "96", "-N", "50", "-o", out.to_str().unwrap()]);
        args.extend(extra);
        let o = run(&args, dir.path());
        assert!(o.status.success(), "{}", text(&o));
        means.push(exr_mean(&out));
    }
    // About 3/4 of the pixels are interpolated; a wrong or missing value there
    // would move the mean by tens of %. The photon part (about a third of
    // the light here) has ~14 % noise per pixel at N = 50.
    assert!((means[0] / means[1] - 1.0).abs() < 0.01, "interpolated {} vs per pixel {}", means[0], means[1]);
    // Four times the shadow rays: the same direct light, less noise in the
    // penumbrae (a wrong weight per ray would scale two thirds of the light).
    assert!((means[2] / means[0] - 1.0).abs() < 0.01, "16 shadow rays {} vs 4 {}", means[2], means[0]);
}

/// A cube over the whole response, direct light by shadow rays (the
/// default) or by direct photons, holds the steady frame's energy, and
/// nothing arrives before light can cross the gap from the lamp.
#[test]
fn cube_integrates_to_the_steady_frame_with_either_direct_light() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path());
    let vf = root().join("examples/cornell/cornell.vf");
    let scene = cornell();
    let common = ["-vf", vf.to_str().unwrap(), "-x", "32", "-y", "32", "-N", "200"];
    let steady = dir.path().join("steady.exr");
    let mut args = vec!["render", map.to_str().unwrap(), scene.to_str().unwrap()];
    args.extend(common);
    args.extend(["-o", steady.to_str().unwrap()]);
    let o = run(&args, dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let steady_mean = exr_mean(&steady);
    // The default time boxes (0.05) keep every photon's energy and start
    // no earlier than light can reach the point.
    for (direct, blur) in [("shadow", "0"), ("photons", "0"), ("shadow", "0.05")] {
        let npy = dir.path().join(format!("cube-{direct}-{blur}.npy"));
        let mut args = vec!["render", map.to_str().unwrap(), scene.to_str().unwrap()];
        args.extend(common);
        args.extend(["--times", "0..60ns:600", "--time-blur", blur, "--direct", direct, "-o", npy.to_str().unwrap()]);
        let o = run(&args, dir.path());
        assert!(o.status.success(), "{}", text(&o));
        let (_, cube) = slowlight::output::npy::read_npy_f32(&npy).unwrap();
        let dt = 1e-10;
        let total: f64 = cube.iter().map(|&v| v as f64).sum::<f64>() / 3.0 * dt / 1024.0;
        // The lamp (0.55 m up) cannot light the floor or walls before ~0.1 m
        // of path; bins 1 to 3 (0.1–0.4 ns, 30–120 mm) must be empty but
        // for the lamp itself, which is drawn at t = 0 in bin 0.
        let early: f64 = (0..1024).map(|p| (3..12).map(|k| cube[p * 600 * 3 + 3 + k] as f64).sum::<f64>()).sum();
        assert_eq!(early, 0.0, "{direct}, blur {blur}: light in bins 1 to 3");
        // The steady frame takes direct light by shadow rays; with direct
        // photons the cube's direct part is a density estimate of 100k
        // photons (measured 0.9987 and 0.9877 of steady).
        assert!((total / steady_mean - 1.0).abs() < 0.04, "{direct}, blur {blur}: cube ∫ dt {total:e} vs steady {steady_mean:e}");
    }
}

#[test]
fn bad_cube_and_estimator_options_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path());
    let vf = root().join("examples/cornell/cornell.vf");
    let base = |extra: &[&str]| {
        let mut a = vec!["render".to_string(), map.to_str().unwrap().to_string(), cornell().to_str().unwrap().to_string()];
        a.extend(["-vf", vf.to_str().unwrap(), "-x", "16", "-y", "16"].iter().map(|s| s.to_string()));
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let out = dir.path().join("c.npy");
    let o = out.to_str().unwrap();
    for (extra, want) in [
        (vec!["--times", "5ns..1ns:10", "-o", o], "must be after"),
        (vec!["--times", "0..1ns:3", "--streak", "col=3", "-o", o], "row=Y"),
        (vec!["--times", "0..1ns:3", "--streak", "row=99", "-o", o], "rows 0 to 15"),
        (vec!["--times", "0..1ns:3", "--tof", "fast", "-o", o], "frequency"),
        (vec!["--times", "0..1ns:3", "-o", dir.path().join("c.xyz").to_str().unwrap()], "unknown output type"),
        (vec!["--times", "0..1ns:3", "-o", dir.path().join("c.exr").to_str().unwrap()], "%04d"),
        (vec!["--streak", "row=3", "-o", dir.path().join("f.png").to_str().unwrap()], "need --times"),
        (vec!["--quantity", "fuzzy", "-o", dir.path().join("f.png").to_str().unwrap()], "--quantity"),
        (vec!["--quantity", "step", "-o", dir.path().join("f.png").to_str().unwrap()], "needs a time"),
        (vec!["--direct", "shadow", "--quantity", "seed", "--time", "1ns", "-o", dir.path().join("f.png").to_str().unwrap()], "does not apply to --quantity seed"),
        (vec!["--times", "0..1ns:3", "--direct", "sideways", "-o", o], "[possible values: auto, shadow, photons]"),
        (vec!["--times", "0..1ns:3", "--time-blur", "1.5", "-o", o], "--time-blur must be between 0 and 1"),
        (vec!["--times", "0..1ns:3", "--time-blur", "NaN", "-o", o], "--time-blur must be between 0 and 1"),
        (vec!["--times", "0..1ns:3", "--direct", "shadow", "--bounces", "1..", "-o", o], "cannot be combined with --bounces"),
        (vec!["--source", "nosuchlamp", "-o", dir.path().join("f.png").to_str().unwrap()], "no such light source"),
        (vec!["--bounces", "3..1", "-o", dir.path().join("f.png").to_str().unwrap()], "empty range"),
        (vec!["-N", "1", "-o", dir.path().join("f.png").to_str().unwrap()], "at least 2"),
        (vec!["--times", "0..1ns:3", "--late-block", "3", "-o", o], "invalid value '3' for '--late-block <B>': 3 is not in 1..=2"),
        (vec!["--times", "0..1ns:3", "--late-block", "0", "-o", o], "0 is not in 1..=2"),
        (vec!["--times", "0..1ns:3", "--late-block", "two", "-o", o], "invalid value 'two' for '--late-block <B>'"),
    ] {
        let args = base(&extra.iter().map(|s| &**s).collect::<Vec<_>>());
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let r = run(&refs, dir.path());
        let t = text(&r);
        assert_ne!(r.status.code(), Some(0), "{extra:?}: {t}");
        assert!(t.contains(want), "{extra:?}: expected '{want}' in {t}");
        assert!(!t.contains("panicked"), "{extra:?}: {t}");
    }
    // Nothing half-written is left behind by the failed runs.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).filter(|n| n.ends_with(".tmp")).collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn shards_merge_into_the_same_bytes_and_bad_sets_are_refused() {
    let (one, many) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let scene = cornell();
    let mkpmap = |dir: &Path, extra: &[&str]| {
        let mut a = vec!["mkpmap", "-apt", "m.tpm", "40k", "2.99792458e11", "-apr", "3"];
        a.extend_from_slice(extra);
        a.push(scene.to_str().unwrap());
        let o = run(&a, dir);
        assert!(o.status.success(), "{}", text(&o));
    };
    mkpmap(one.path(), &[]);
    for k in ["0/3", "1/3", "2/3"] {
        mkpmap(many.path(), &["--shard", k]);
    }
    let shard = |k: u32| format!("m.tpm.shard-{k}-of-3");
    // Any order; the output name comes from the shards'.
    let o = run(&["merge-maps", &shard(2), &shard(0), &shard(1)], many.path());
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) = (std::fs::read(one.path().join("m.tpm")).unwrap(), std::fs::read(many.path().join("m.tpm")).unwrap());
    assert!(a == b, "3 shards joined differ from one process ({} vs {} bytes)", b.len(), a.len());

    // A shard is not a map, a missing or duplicated shard is named, and so is a foreign one.
    let o = run(&["info", &shard(1)], many.path());
    assert!(!o.status.success() && text(&o).contains("shard 1/3") && text(&o).contains("merge-maps"), "{}", text(&o));
    let o = run(&["merge-maps", "-o", "x.tpm", &shard(0), &shard(2)], many.path());
    assert!(!o.status.success() && text(&o).contains("shard 1/3 of") && text(&o).contains("missing"), "{}", text(&o));
    let o = run(&["merge-maps", "-o", "x.tpm", &shard(0), &shard(1), &shard(1), &shard(2)], many.path());
    assert!(!o.status.success() && text(&o).contains("are both shard 1/3"), "{}", text(&o));
    let other = tempfile::tempdir().unwrap();
    let o = run(&["mkpmap", "-apt", "m.tpm", "40k", "2.99792458e11", "-apr", "4", "--shard", "1/3", scene.to_str().unwrap()], other.path());
    assert!(o.status.success(), "{}", text(&o));
    let foreign = other.path().join(shard(1));
    let o = run(&["merge-maps", "-o", "x.tpm", &shard(0), foreign.to_str().unwrap(), &shard(2)], many.path());
    assert!(!o.status.success() && text(&o).contains("from another map") && text(&o).contains("seed"), "{}", text(&o));
    let o = run(&["merge-maps", "-o", "x.tpm", "m.tpm"], many.path());
    assert!(!o.status.success() && text(&o).contains("not a shard"), "{}", text(&o));
    assert!(!many.path().join("x.tpm").exists(), "a refused merge wrote its output");
    let o = run(&["mkpmap", "-apt", "m.tpm", "40k", "2.99792458e11", "--shard", "3/3", scene.to_str().unwrap()], many.path());
    assert!(!o.status.success() && text(&o).contains("0 <= K < N"), "{}", text(&o));
}

#[test]
fn progressive_passes_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let scene = cornell();
    for i in ["0", "1"] {
        let o = run(&["mkpmap", "-apt", &format!("p{i}.tpm"), "30k", "2.99792458e11", "--pass", i, scene.to_str().unwrap()], dir.path());
        assert!(o.status.success(), "{}", text(&o));
    }
    let o = run(&["info", "p1.tpm"], dir.path());
    assert!(text(&o).contains("progressive pass:   1"), "{}", text(&o));
    let pts = dir.path().join("pts.txt");
    std::fs::write(&pts, "278 0.1 279 0 1 0 floor\n").unwrap();
    let o = run(&["rtrace", "-I", "-ap", "p0.tpm,p1.tpm", "50", scene.to_str().unwrap()], dir.path());
    assert!(o.status.success() && text(&o).contains("PASSES=2 passes 0..1, alpha 0.5714, N 50 to 37"), "{}", text(&o));
    let o = run(&["probe", "p1.tpm,p0.tpm", scene.to_str().unwrap(), "--points", "pts.txt", "--times", "0..20ns:40", "-o", "p.csv"], dir.path());
    assert!(o.status.success() && dir.path().join("p.csv").exists(), "{}", text(&o));
    let o = run(&["rtrace", "-I", "-ap", "p0.tpm,p0.tpm", "50", scene.to_str().unwrap()], dir.path());
    assert!(!o.status.success() && text(&o).contains("are both pass 0"), "{}", text(&o));
    let o = run(&["rtrace", "-I", "-ap", "p0.tpm", "50", "--alpha", "1.5", scene.to_str().unwrap()], dir.path());
    assert!(!o.status.success() && text(&o).contains("(0, 1]"), "{}", text(&o));
    let o = run(&["mkpmap", "-apt", "px.tpm", "30k", "2.99792458e11", "--pass", "two", scene.to_str().unwrap()], dir.path());
    assert!(o.status.code() == Some(1) && text(&o).contains("--pass needs a pass index") && !text(&o).contains("panicked"), "{}", text(&o));
}

#[test]
fn render_shards_merge_into_the_same_files() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path());
    let vf = root().join("examples/cornell/cornell.vf");
    let (m, v, s) = (map.to_str().unwrap().to_string(), vf.to_str().unwrap().to_string(), cornell().to_str().unwrap().to_string());
    let render = |sub: &str, extra: &[&str]| {
        let d = dir.path().join(sub);
        std::fs::create_dir_all(&d).unwrap();
        let mut a = vec!["render", &m, &s, "-vf", &v, "-x", "48", "-y", "37"];
        a.extend_from_slice(extra);
        let o = run(&a, &d);
        assert!(o.status.success(), "{}", text(&o));
        d
    };
    let frame = ["--time", "3ns", "-o", "f.png", "-o", "f.hdr", "-o", "f.exr"];
    let cube = ["--times", "0..8ns:16", "-N", "100", "-o", "c.npy", "-o", "sheet.png", "--streak", "row=20"];
    for (job, files) in [(&frame[..], &["f.png", "f.hdr", "f.exr"][..]), (&cube[..], &["c.npy", "sheet.png", "streak-row20.png"][..])] {
        let one = render("one", job);
        for k in ["2/3", "0/3", "1/3"] {
            render("many", &[job, &["--shard", k]].concat());
        }
        let first = job[job.iter().position(|&a| a == "-o").unwrap() + 1];
        let shards: Vec<String> = (0..3).map(|k| format!("{first}.shard-{k}-of-3")).collect();
        let many = dir.path().join("many");
        let o = run(&["merge", &shards[1], &shards[2], &shards[0]], &many);
        assert!(o.status.success(), "{}", text(&o));
        for f in files {
            let (a, b) = (std::fs::read(one.join(f)), std::fs::read(many.join(f)));
            assert!(a.is_ok() && a.ok() == b.ok(), "{f}: 3 shards merged differ from one render");
        }
        let o = run(&["merge", &shards[0], &shards[2]], &many);
        assert!(!o.status.success() && text(&o).contains("shard 1/3 of") && text(&o).contains("missing"), "{}", text(&o));
        let o = run(&["merge", &shards[0], &shards[1], &shards[1], &shards[2]], &many);
        assert!(!o.status.success() && text(&o).contains("are both shard 1/3"), "{}", text(&o));
        std::fs::remove_dir_all(&one).unwrap();
    }
    // A shard of another job is refused by name.
    render("other", &["--time", "4ns", "-o", "f.png", "--shard", "1/3"]);
    let other = dir.path().join("other/f.png.shard-1-of-3");
    let many = dir.path().join("many");
    let o = run(&["merge", "f.png.shard-0-of-3", other.to_str().unwrap(), "f.png.shard-2-of-3"], &many);
    assert!(!o.status.success() && text(&o).contains("not part of the same render"), "{}", text(&o));
    let o = run(&["merge", map.to_str().unwrap()], &many);
    assert!(!o.status.success() && text(&o).contains("not a slowlight partial output"), "{}", text(&o));
}

/// `bench rays --scene` with a missing or malformed scene names the file
/// and exits non-zero before timing anything.
#[test]
fn bench_rays_refuses_a_bad_scene() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&["bench", "rays", "--rays", "1k", "--repeat", "1", "--no-radiance", "--scene", "missing.rad"], dir.path());
    assert!(!o.status.success());
    assert!(text(&o).contains("missing.rad"), "{}", text(&o));
    std::fs::write(dir.path().join("bad.rad"), "void plastic grey 0 0 5 .5 .5\n").unwrap();
    let o = run(&["bench", "rays", "--rays", "1k", "--repeat", "1", "--no-radiance", "--scene", "bad.rad"], dir.path());
    assert!(!o.status.success());
    let t = text(&o);
    assert!(t.contains("bad.rad") && !t.contains("panicked"), "{t}");
}

#[test]
fn radiance_form_commands_list_their_options_on_help() {
    let dir = tempfile::tempdir().unwrap();
    for (cmd, must) in [("rpict", ["-ap MAP N [T]", "-vf FILE", "--shadow-samples"]), ("rtrace", ["-ap MAP N [T]", "-I, -i", "-h "]), ("mkpmap", ["-apt MAP COUNT C", "-apo MOD", "--mem SIZE"])] {
        // After other arguments too, and without running anything.
        let o = run(&[cmd, "-ap", "missing.tpm", "--help"], dir.path());
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{cmd}: {}", text(&o));
        assert!(out.contains(&format!("Usage: slowlight {cmd}")), "{cmd}: {out}");
        for m in must {
            assert!(out.contains(m), "{cmd} --help lacks {m}: {out}");
        }
    }
}

/// `rtrace` with `chunks` written to its input one after the other, a pause between them.
fn rtrace_fed(threads: &str, map: &Path, chunks: &[&str]) -> Output {
    let mut child = piped_on_cornell(&["--threads", threads, "rtrace", "-h", "-I", "-ab", "1", "-ad", "64", "-ap", map.to_str().unwrap(), "50"]);
    use std::io::Write;
    let mut input = child.stdin.take().unwrap();
    for c in chunks {
        // After a bad line rtrace has exited: the rest meets a closed pipe.
        if input.write_all(c.as_bytes()).and_then(|_| input.flush()).is_err() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(150));
    }
    drop(input);
    child.wait_with_output().unwrap()
}

/// rtrace computes the lines already waiting on all threads, each with the
/// random stream of its index: the bytes depend neither on the thread count
/// nor on how the input arrives, and a bad line ends the output after the
/// values of the lines before it.
#[test]
fn rtrace_values_depend_neither_on_threads_nor_on_how_input_arrives() {
    let dir = tempfile::tempdir().unwrap();
    let map = small_map(dir.path());
    let lines = ["278 0.1 278 0 1 0\n", "100 0.1 400 0 1 0\n", "\n", "100 548.7 100 0 -1 0\n", "0.1 274 279 1 0 0\n"];
    let all = lines.concat();
    let one = rtrace_fed("1", &map, &[&all]);
    assert!(one.status.success(), "{}", text(&one));
    let values = String::from_utf8_lossy(&one.stdout).to_string();
    assert_eq!(values.lines().count(), 4, "{values}");
    assert!(values.lines().all(|l| l.split('\t').filter_map(|v| v.parse::<f64>().ok()).filter(|v| *v > 0.0).count() == 3), "{values}");
    for (threads, chunks) in [("2", vec![all.as_str()]), ("2", lines.to_vec()), ("1", lines.to_vec())] {
        let o = rtrace_fed(threads, &map, &chunks);
        assert!(o.status.success(), "{}", text(&o));
        assert_eq!(String::from_utf8_lossy(&o.stdout), values, "{threads} threads, {} chunks", chunks.len());
    }
    let bad = rtrace_fed("2", &map, &[&lines[..2].concat(), "1 2 three 0 1 0\n", lines[3]]);
    assert_eq!(bad.status.code(), Some(1), "{}", text(&bad));
    assert!(text(&bad).contains("standard input:3: 'three' is not a finite number"), "{}", text(&bad));
    let first_two: String = values.lines().take(2).map(|l| format!("{l}\n")).collect();
    assert_eq!(String::from_utf8_lossy(&bad.stdout), first_two);
}

#[test]
fn demo_refuses_a_cube_of_no_passes() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["0", "1025", "two"] {
        let o = run(&["demo", "-o", "out", "--cube-passes", bad], dir.path());
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains("--cube-passes"), "{}", text(&o));
        assert!(!dir.path().join("out").exists(), "an output folder for a refused demo");
    }
}
