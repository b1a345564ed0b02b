//! Maps built out of core (`mkpmap --mem`, `map::external`) and read in
//! place (`map::paged`): the same photons and estimates as the in-core map,
//! the same bytes at any thread count, damage named by file and block, and
//! a budget too small for a query refused with what it needs.

use glam::Vec3;
use slowlight::geometry::Backend;
use slowlight::map::build::MapSettings;
use slowlight::map::external::{build_external_with, Limits};
use slowlight::map::paged::{held_bytes, layout, open_paged, open_within};
use slowlight::map::{load_tpm, PhotonMap};
use slowlight::pipeline::{EstimateConfig, Passes, Renderer, World};
use slowlight::scene::parser::LoadOptions;
use std::path::{Path, PathBuf};
use std::sync::Arc;

const C_MM: f64 = 2.99792458e11;
const PHOTONS: u64 = 300_000;
/// Ranges of at most 40k photons are built in memory (300k photons are
/// split on disk three levels deep), blocks of at most 20k (16 blocks).
const LIMITS: Limits = Limits { leaf: 40_000, block: 20_000 };
const MEM: u64 = 64 << 20;

fn world() -> Arc<World> {
    let rad = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/cornell/cornell.rad");
    Arc::new(World::load(&[rad], &LoadOptions::default(), Backend::Bvh).unwrap())
}

fn settings() -> MapSettings {
    let mut s = MapSettings::new(PHOTONS, C_MM);
    s.trace.seed = 3;
    s
}

fn build_ooc(world: &World, path: &Path) {
    build_external_with(&world.scene, world.accel.as_ref(), &settings(), MEM, LIMITS, path, false).unwrap();
}

/// Points on the floor, walls, ceiling and blocks of the box (mm), with normals.
fn points() -> Vec<(Vec3, Vec3)> {
    vec![
        (Vec3::new(278.0, 0.5, 278.0), Vec3::Y),
        (Vec3::new(100.0, 0.5, 400.0), Vec3::Y),
        (Vec3::new(450.0, 0.5, 100.0), Vec3::Y),
        (Vec3::new(1.0, 300.0, 300.0), Vec3::X),
        (Vec3::new(278.0, 300.0, 558.0), -Vec3::Z),
        (Vec3::new(278.0, 548.0, 278.0), -Vec3::Y),
    ]
}

fn estimates(world: &Arc<World>, map: PhotonMap, cfg: &EstimateConfig, time: Option<f64>) -> anyhow::Result<Vec<[f32; 3]>> {
    let p = Passes::single(Renderer::new(world.clone(), Arc::new(map)));
    p.irradiance(&points(), cfg, time)
}

fn key(p: &slowlight::map::Photon) -> ([u32; 3], u32, u16, u8) {
    (p.pos().to_array().map(f32::to_bits), p.s().to_bits(), p.source(), p.bounce())
}

#[test]
fn out_of_core_map_has_the_photons_and_estimates_of_the_in_core_map() {
    let world = world();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ooc.tpm");
    build_ooc(&world, &path);
    let incore = PhotonMap::build(&world, &settings()).unwrap();

    // The same photons, and a valid kd-tree order (checked as `info` does).
    let whole = load_tpm(&path, true).unwrap();
    let info = whole.header.paged.clone().expect("a paged header");
    assert!(info.depth >= 1 && info.block_crcs.len() == 1 << info.depth);
    let mut a: Vec<_> = incore.tree.photons().iter().map(key).collect();
    let mut b: Vec<_> = whole.tree.photons().iter().map(key).collect();
    a.sort_unstable();
    b.sort_unstable();
    assert!(a == b, "the out-of-core map holds other photons");
    let (h0, h1) = (&incore.header, &whole.header);
    assert_eq!((h0.emitted, h0.stored, h0.total_power, h0.bbox_min, h0.s_max), (h1.emitted, h1.stored, h1.total_power, h1.bbox_min, h1.s_max));

    // Estimates: every kNN query finds the same neighbours; only the order
    // they are summed in and tied keys may differ, a few float roundings.
    // The time width is fixed so that it is not sampled from the photons
    // (the in-core map samples every k-th photon of its own order).
    let cfg = EstimateConfig { n: 100, time_scale: Some(2.0), ..EstimateConfig::default() };
    for time in [None, Some(2.5e-9), Some(4e-9)] {
        let want = estimates(&world, PhotonMap::build(&world, &settings()).unwrap(), &cfg, time).unwrap();
        let got_whole = estimates(&world, load_tpm(&path, false).unwrap(), &cfg, time).unwrap();
        // A budget of three blocks: blocks are dropped and mapped in again.
        let block_bytes = (PHOTONS as usize / (1 << info.depth) + 1) as u64 * 28;
        let got_paged = estimates(&world, open_paged(&path, 3 * block_bytes).unwrap(), &cfg, time).unwrap();
        assert_eq!(got_whole, got_paged, "paged and whole reads of one file differ at {time:?}");
        let mut nonzero = 0;
        for (w, g) in want.iter().zip(&got_whole) {
            for c in 0..3 {
                let tol = 1e-5 * w[c].abs().max(1e-30);
                assert!((w[c] - g[c]).abs() <= tol, "t {time:?}: in-core {w:?}, out of core {g:?}");
                nonzero += usize::from(w[c] > 0.0);
            }
        }
        assert!(nonzero >= 9, "too few lit points to compare at {time:?}: {want:?}");
    }
}

#[test]
fn out_of_core_bytes_do_not_depend_on_the_thread_count() {
    let world = world();
    let dir = tempfile::tempdir().unwrap();
    let bytes = |threads: usize| {
        let path = dir.path().join(format!("t{threads}.tpm"));
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| build_ooc(&world, &path));
        std::fs::read(&path).unwrap()
    };
    let one = bytes(1);
    assert!(one == bytes(2), "1 and 2 threads wrote different maps");
    assert!(one == bytes(3), "1 and 3 threads wrote different maps");
}

/// Byte offset of the photons in a `.tpm` file (after the 64-byte-aligned header).
fn data_offset(bytes: &[u8]) -> usize {
    let hl = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    (20 + hl).next_multiple_of(64)
}

#[test]
fn damage_is_an_error_naming_the_file_and_the_block() {
    let world = world();
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.tpm");
    build_ooc(&world, &good);
    let bytes = std::fs::read(&good).unwrap();
    let whole = load_tpm(&good, false).unwrap();
    let info = whole.header.paged.clone().unwrap();
    let (blocks, top) = layout(whole.tree.len(), info.depth);
    let cfg = EstimateConfig { n: 50, ..EstimateConfig::default() };

    // A flipped byte in the middle of block 2: the block is read by a query
    // at one of its photons, and the result is refused.
    let (lo, hi) = blocks[2];
    let victim = (lo + hi) / 2;
    let at = whole.tree.photons()[victim].pos();
    let bad = dir.path().join("bad.tpm");
    let mut b = bytes.clone();
    b[data_offset(&bytes) + victim * 28 + 5] ^= 0x10;
    std::fs::write(&bad, &b).unwrap();
    let map = open_paged(&bad, u64::MAX).unwrap();
    let p = Passes::single(Renderer::new(world.clone(), Arc::new(map)));
    let e = p.irradiance(&[(at, Vec3::Y)], &cfg, None).unwrap_err().to_string();
    assert!(e.contains("bad.tpm") && e.contains(&format!("block 2 (photons {lo}..{hi}) checksum mismatch")), "{e}");
    // Loaded whole, the plain block table catches it too.
    assert!(load_tpm(&bad, false).unwrap_err().to_string().contains("checksum mismatch"));

    // A flipped byte in a node above the blocks: refused on opening.
    let mut b = bytes.clone();
    b[data_offset(&bytes) + top[0] * 28 + 3] ^= 0x01;
    std::fs::write(&bad, &b).unwrap();
    let e = open_paged(&bad, u64::MAX).unwrap_err().to_string();
    assert!(e.starts_with(&bad.display().to_string()) && e.contains("nodes above the blocks"), "{e}");

    // Truncated anywhere in the photons: refused on opening.
    for cut in [data_offset(&bytes) + 28 * lo, bytes.len() - 9] {
        std::fs::write(&bad, &bytes[..cut]).unwrap();
        let e = open_paged(&bad, u64::MAX).unwrap_err().to_string();
        assert!(e.contains("truncated: expected"), "cut {cut}: {e}");
    }

    // An undamaged map reads only the blocks near a query.
    let map = open_paged(&good, u64::MAX).unwrap();
    let pager = map.tree.paging().unwrap().pager.clone();
    let p = Passes::single(Renderer::new(world.clone(), Arc::new(map)));
    p.irradiance(&[(at, Vec3::Y)], &EstimateConfig { n: 50, direct: slowlight::pipeline::DirectMode::Photons, ..EstimateConfig::default() }, None).unwrap();
    let (verified, all) = pager.verified();
    assert!(verified >= 1 && verified < all, "one query verified {verified} of {all} blocks");
}

#[test]
fn a_budget_too_small_says_what_a_query_needs() {
    let world = world();
    let dir = tempfile::tempdir().unwrap();
    let ooc = dir.path().join("ooc.tpm");
    build_ooc(&world, &ooc);
    let e = open_within(&ooc, 1 << 20).unwrap_err().to_string();
    assert!(e.contains("a query of this map needs at least") && e.contains("--mem 1 MiB is below that"), "{e}");
    // Within the budget (beside what the process holds) it opens block by
    // block; with room for all, whole.
    let paged = open_within(&ooc, held_bytes() + (8 << 20)).unwrap();
    assert!(paged.tree.paging().is_some());
    assert!(open_within(&ooc, held_bytes() + (1 << 30)).unwrap().tree.paging().is_none());
    // The budget does not count what the process holds: 4 MiB alone is too little now.
    let e = open_within(&ooc, 4 << 20).unwrap_err().to_string();
    assert!(e.contains("the process holds"), "{e}");
    // A cube's buffers are taken from the blocks' budget, and given back;
    // what would leave less than a query needs is refused.
    let map = open_paged(&ooc, 64 << 20).unwrap();
    assert!(!map.reserve(64 << 20), "the whole budget cannot be reserved");
    assert!(map.reserve(32 << 20));
    assert!(!map.reserve(32 << 20), "what is left after a reservation counts");
    map.release(32 << 20);
    assert!(map.reserve(32 << 20));
    // A map held whole is not budgeted.
    let whole = open_within(&ooc, held_bytes() + (1 << 30)).unwrap();
    assert!(whole.reserve(u64::MAX));
    // A map built in memory cannot be read in blocks.
    let incore = dir.path().join("in.tpm");
    PhotonMap::build(&world, &settings()).unwrap().save(&incore, false).unwrap();
    let e = open_within(&incore, 4 << 20).unwrap_err().to_string();
    assert!(e.contains("needs") && e.contains("rebuild it with `mkpmap --mem`"), "{e}");
}

#[test]
fn cli_refuses_a_budget_too_small_with_a_non_zero_exit() {
    let dir = tempfile::tempdir().unwrap();
    let rad = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/cornell/cornell.rad");
    let run = |args: &[&str], stdin: &str| {
        use std::io::Write;
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_slowlight"))
            .args(args)
            .current_dir(dir.path())
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // A command that refuses its options exits before reading stdin.
        let _ = child.stdin.take().unwrap().write_all(stdin.as_bytes());
        let o = child.wait_with_output().unwrap();
        (o.status.success(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let rad = rad.to_str().unwrap();
    let (ok, err) = run(&["mkpmap", "-apt", "m.tpm", "2m", "2.99792458e11", "--mem", "1M", rad], "");
    assert!(!ok && err.contains("--mem 1 MiB: the out-of-core build needs at least 64 MiB"), "{err}");
    assert!(!dir.path().join("m.tpm").exists());
    let (ok, err) = run(&["mkpmap", "-apt", "m.tpm", "20k", "2.99792458e11", rad], "");
    assert!(ok, "{err}");
    let (ok, err) = run(&["--mem", "64k", "rtrace", "-h", "-I", "-ap", "m.tpm", "50", rad], "278 1 278 0 1 0\n");
    assert!(!ok && err.contains("m.tpm: this map needs") && err.contains("--mem 64 KiB is below that"), "{err}");
    let (ok, err) = run(&["--mem", "lots", "rtrace", "-h", "-I", "-ap", "m.tpm", "50", rad], "");
    assert!(!ok && err.contains("a memory size is a number"), "{err}");
}

#[test]
fn a_cube_larger_than_the_budget_leaves_is_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let rad = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/cornell");
    let (scene, view) = (rad.join("cornell.rad"), rad.join("cornell.vf"));
    let run = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_slowlight")).args(args).current_dir(dir.path()).output().unwrap();
        (o.status.success(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    // 3M photons (84 MB) built within 64 MiB: read block by block.
    let (ok, err) = run(&["--mem", "64M", "mkpmap", "-apt", "m.tpm", "3m", "2.99792458e11", scene.to_str().unwrap()]);
    assert!(ok, "{err}");
    // The map fits whole in 300 MiB; a 256² × 1000-bin cube (786 MB) beside it does not.
    let cube = ["--mem", "300M", "render", "m.tpm", scene.to_str().unwrap(), "-vf", view.to_str().unwrap(), "-x", "256", "-y", "256", "--times", "0..15ns:1000", "-o", "c.npy"];
    let (ok, err) = run(&cube);
    assert!(!ok && err.contains("a 256x256x1000 cube needs 0.79 GB, more than the --mem budget leaves beside the photon map"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.path().join("c.npy").exists());
}
