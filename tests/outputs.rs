//! Cross-checks against Radiance's own tools: `getinfo` and `pvalue` read
//! our RGBE pictures, we read `pvalue -r`'s, `vwrays` generates the same
//! eye rays as our camera and `vwrays -d` the same resolutions.
//!
//! These tests are ignored by default because they need Radiance binaries;
//! `scripts/check_hdr_with_radiance.sh` installs them (pyradiance) and runs
//! them. `RADIANCE_BIN` names the directory holding the binaries (else PATH).

use slowlight::output::hdr::{read_hdr, write_hdr, HdrHeader};
use slowlight::output::{write_image, ImageMeta};
use slowlight::render::camera::Camera;
use slowlight::scene::view::View;
use std::path::PathBuf;
use std::process::{Command, Stdio};

const NEEDS: &str = "needs Radiance binaries: run scripts/check_hdr_with_radiance.sh";

fn tool(name: &str) -> Command {
    let path = match std::env::var_os("RADIANCE_BIN") {
        Some(dir) => PathBuf::from(dir).join(name),
        None => PathBuf::from(name),
    };
    Command::new(path)
}

/// Runs a Radiance tool and returns its standard output.
fn run(name: &str, args: &[&str], stdin: Option<&[u8]>) -> Vec<u8> {
    let mut cmd = tool(name);
    cmd.args(args).stdout(Stdio::piped()).stderr(Stdio::piped());
    cmd.stdin(if stdin.is_some() {
        Stdio::piped()
    } else {
        Stdio::null()
    });
    let mut child = cmd
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {name} ({e}); {NEEDS}"));
    if let Some(data) = stdin {
        use std::io::Write;
        child.stdin.take().unwrap().write_all(data).unwrap();
    }
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{name} {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn numbers(text: &[u8]) -> Vec<f64> {
    String::from_utf8_lossy(text)
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect()
}

fn test_image(w: usize, h: usize) -> Vec<[f32; 3]> {
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            if x < 12.0 {
                [1.5, 1.5, 0.25] // runs for the RLE coder
            } else {
                [
                    x * 0.1,
                    (y + 1.0) * 1e-3,
                    ((i * 37) % 101) as f32 * 10.0 + 1e-6,
                ]
            }
        })
        .collect()
}

fn assert_close(ours: &[[f32; 3]], theirs: &[f64]) {
    assert_eq!(ours.len() * 3, theirs.len());
    for (i, p) in ours.iter().enumerate() {
        let max = p[0].max(p[1]).max(p[2]) as f64;
        for k in 0..3 {
            let t = theirs[3 * i + k];
            assert!(
                (p[k] as f64 - t).abs() <= 0.01 * max,
                "pixel {i}: {p:?} vs {:?}",
                &theirs[3 * i..3 * i + 3]
            );
        }
    }
}

#[test]
#[ignore = "needs Radiance binaries: run scripts/check_hdr_with_radiance.sh"]
fn radiance_reads_our_pictures() {
    let dir = tempfile::tempdir().unwrap();
    for (w, h) in [(37usize, 5usize), (5, 3)] {
        let p = dir.path().join(format!("img{w}.hdr"));
        let px = test_image(w, h);
        let view = View {
            vh: 39.3,
            vv: 30.0,
            ..View::default()
        };
        let meta = ImageMeta {
            view: Some(view.to_radiance()),
            exposure: 1.0,
            attrs: vec![
                ("TIME".into(), "5e-09".into()),
                ("QUANTITY".into(), "radiance".into()),
            ],
        };
        write_image(&p, w as u32, h as u32, &px, &meta).unwrap();
        let ps = p.to_str().unwrap();
        let info = String::from_utf8(run("getinfo", &[ps], None)).unwrap();
        assert!(
            info.contains(&format!("VIEW={}", view.to_radiance())),
            "{info}"
        );
        assert!(
            info.contains("TIME=5e-09") && info.contains("FORMAT=32-bit_rle_rgbe"),
            "{info}"
        );
        let res = String::from_utf8(run("getinfo", &["-d", ps], None)).unwrap();
        assert_eq!(
            res.split_whitespace().skip(1).collect::<Vec<_>>(),
            ["-Y", &h.to_string(), "+X", &w.to_string()]
        );
        assert_close(
            &px,
            &numbers(&run("pvalue", &["-h", "-H", "-d", "-o", ps], None)),
        );
    }

    // EXPOSURE: pvalue shows stored (exposed) values, pvalue -o the originals.
    let px = test_image(20, 2);
    let header = HdrHeader {
        exposure: Some(2.0),
        software: "test".into(),
        ..HdrHeader::default()
    };
    let mut bytes = Vec::new();
    write_hdr(&mut bytes, 20, 2, &px, &header).unwrap();
    let p = dir.path().join("exposed.hdr");
    std::fs::write(&p, bytes).unwrap();
    let ps = p.to_str().unwrap();
    assert_close(
        &px,
        &numbers(&run("pvalue", &["-h", "-H", "-d", "-o", ps], None)),
    );
    let doubled: Vec<[f32; 3]> = px
        .iter()
        .map(|p| [p[0] * 2.0, p[1] * 2.0, p[2] * 2.0])
        .collect();
    assert_close(
        &doubled,
        &numbers(&run("pvalue", &["-h", "-H", "-d", ps], None)),
    );
}

#[test]
#[ignore = "needs Radiance binaries: run scripts/check_hdr_with_radiance.sh"]
fn we_read_radiance_pictures() {
    for (w, h) in [(40usize, 3usize), (6, 2)] {
        let px = test_image(w, h);
        let text: String = px
            .iter()
            .map(|p| format!("{} {} {}\n", p[0], p[1], p[2]))
            .collect();
        let (ws, hs) = (w.to_string(), h.to_string());
        let pic = run(
            "pvalue",
            &["-r", "-d", "-h", "-y", &hs, "+x", &ws],
            Some(text.as_bytes()),
        );
        let (rw, rh, back, lines) = read_hdr(&mut &pic[..]).unwrap();
        assert_eq!((rw as usize, rh as usize), (w, h));
        assert!(lines[0].starts_with("#?"));
        let flat: Vec<f64> = back.iter().flatten().map(|&v| v as f64).collect();
        assert_close(&px, &flat);
    }
}

fn view_args(v: &View) -> Vec<String> {
    v.to_radiance()
        .split_whitespace()
        .map(String::from)
        .collect()
}

fn parse_view(s: &str) -> View {
    let args: Vec<String> = s.split_whitespace().map(String::from).collect();
    let mut v = View::default();
    let mut i = 0;
    while i < args.len() {
        i += v.apply_args(&args[i..], "test").unwrap();
    }
    v
}

const VIEWS: [&str; 9] = [
    "-vtv -vp 1 2 3 -vd 0.3 1 -0.2 -vu 0 0 1 -vh 60 -vv 40",
    "-vtv -vp 0 0 0 -vd 1 1 1 -vu 0 1 0 -vh 90 -vv 70 -vs 0.3 -vl -0.2 -vo 1.5",
    "-vtl -vp 5 0 1 -vd 0 -1 0 -vh 10 -vv 6 -vs 0.1 -vo 2",
    "-vta -vh 180 -vv 180 -vd 0 0 1 -vu 0 1 0",
    "-vta -vh 360 -vv 360 -vo 0.5",
    "-vth -vh 180 -vv 150 -vl 0.1",
    "-vtc -vh 360 -vv 90 -vd 1 0 0",
    "-vtc -vh 120 -vv 60 -vo 1 -vs 0.25",
    "-vts -vh 200 -vv 200",
];

#[test]
#[ignore = "needs Radiance binaries: run scripts/check_hdr_with_radiance.sh"]
fn camera_matches_vwrays() {
    let (w, h) = (11u32, 7u32);
    for s in VIEWS {
        let view = parse_view(s);
        let cam = Camera::new(&view, w, h).unwrap();
        let mut args: Vec<String> = [
            "-fa",
            "-pa",
            "0",
            "-x",
            &w.to_string(),
            "-y",
            &h.to_string(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        args.extend(view_args(&view)); // also checks Radiance parses our VIEW string
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let rays = numbers(&run("vwrays", &args, None));
        assert_eq!(rays.len(), (w * h * 6) as usize, "{s}");
        for (i, r) in rays.chunks_exact(6).enumerate() {
            let (x, y) = ((i as u32 % w) as f64 + 0.5, (i as u32 / w) as f64 + 0.5);
            let ours = cam.ray(x, y);
            if r[3..].iter().all(|&d| d == 0.0) {
                assert!(
                    ours.is_none(),
                    "{s}: vwrays has no ray at pixel {x},{y}, we do"
                );
                continue;
            }
            let (ray, _) = ours.unwrap_or_else(|| panic!("{s}: no ray at pixel {x},{y}"));
            let (o, d) = (ray.o.to_array(), ray.d.to_array());
            for k in 0..3 {
                assert!(
                    (o[k] as f64 - r[k]).abs() < 1e-4 * (1.0 + r[k].abs()),
                    "{s} origin at {x},{y}: {o:?} vs {r:?}"
                );
                assert!(
                    (d[k] as f64 - r[3 + k]).abs() < 1e-4,
                    "{s} direction at {x},{y}: {d:?} vs {r:?}"
                );
            }
        }
    }
}

#[test]
#[ignore = "needs Radiance binaries: run scripts/check_hdr_with_radiance.sh"]
fn resolution_matches_vwrays_and_view_files_are_shared() {
    let dir = tempfile::tempdir().unwrap();
    for s in VIEWS {
        let view = parse_view(s);
        for (x, y, pa) in [
            (512u32, 512u32, 1.0f64),
            (640, 480, 1.0),
            (1000, 300, 2.0),
            (333, 777, 0.5),
        ] {
            let (xs, ys, pas) = (x.to_string(), y.to_string(), pa.to_string());
            let mut args = vec!["-d", "-x", &xs, "-y", &ys, "-pa", &pas];
            let vargs = view_args(&view);
            args.extend(vargs.iter().map(String::as_str));
            let got = numbers(
                &String::from_utf8(run("vwrays", &args, None))
                    .unwrap()
                    .replace("-x", "")
                    .replace("-y", "")
                    .into_bytes(),
            );
            let ours = view.resolution(x, y, pa);
            assert_eq!(
                (ours.0 as f64, ours.1 as f64),
                (got[0], got[1]),
                "{s} at {x}x{y} -pa {pa}"
            );
        }
        // A view file holding our VIEW string gives Radiance the same rays as
        // the options, and reads back into the same view here.
        let vf = dir.path().join("v.vf");
        std::fs::write(&vf, format!("rview{}\n", view.to_radiance())).unwrap();
        let a = run(
            "vwrays",
            &[
                "-fa",
                "-x",
                "4",
                "-y",
                "4",
                "-pa",
                "0",
                "-vf",
                vf.to_str().unwrap(),
            ],
            None,
        );
        let mut args = vec![
            "-fa".to_string(),
            "-x".into(),
            "4".into(),
            "-y".into(),
            "4".into(),
            "-pa".into(),
            "0".into(),
        ];
        args.extend(view_args(&view));
        let b = run(
            "vwrays",
            &args.iter().map(String::as_str).collect::<Vec<_>>(),
            None,
        );
        assert_eq!(a, b, "{s}");
        assert_eq!(View::from_file(&vf).unwrap(), view);
    }
}
