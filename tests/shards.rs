//! Shards of frames and cubes (rows on row-pair edges) put back together
//! are the whole picture, bit for bit, for steady (interpolated) and
//! transient frames and for cubes, whatever the number of shards.

use slowlight::base::TimeBins;
use slowlight::geometry::Backend;
use slowlight::map::build::MapSettings;
use slowlight::map::PhotonMap;
use slowlight::pipeline::{CubeConfig, FrameConfig, Renderer, World};
use slowlight::render::frame::shard_rows;
use slowlight::scene::view::View;
use std::path::Path;
use std::sync::Arc;

fn renderer() -> Renderer {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell");
    let world = Arc::new(World::load(&[dir.join("cornell.rad")], &Default::default(), Backend::Bvh).unwrap());
    let map = Arc::new(PhotonMap::build(&world, &MapSettings::new(100_000, 2.99792458e11)).unwrap());
    Renderer::new(world, map)
}

fn view() -> View {
    View::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell/cornell.vf")).unwrap()
}

#[test]
fn shard_rows_tile_the_image_on_row_pairs() {
    for h in [1, 2, 7, 48, 301] {
        for of in [1, 2, 3, 5, 8] {
            let mut next = 0;
            for k in 0..of {
                let (a, b) = shard_rows(h, k, of);
                assert!(a == next && a % 2 == 0 && a <= b, "h {h}, shard {k}/{of}: {a}..{b}");
                next = b;
            }
            assert_eq!(next, h);
        }
    }
}

#[test]
fn frame_and_cube_shards_join_into_the_whole() {
    let r = renderer();
    let (w, h) = (40, 31);
    for time in [None, Some(3e-9)] {
        for interpolate in [true, false] {
            let cfg = FrameConfig { time, interpolate, ..FrameConfig::new(view(), w, h) };
            let whole = r.frame(&cfg).unwrap();
            for of in [2, 3, 5] {
                let mut joined = Vec::new();
                for k in 0..of {
                    let part = r.frame(&FrameConfig { rows: shard_rows(h, k, of), ..cfg.clone() }).unwrap();
                    assert_eq!(part.rows, shard_rows(h, k, of));
                    joined.extend_from_slice(&part.pixels);
                }
                assert!(joined == whole.pixels, "{of} shards of the {time:?} frame (interpolate {interpolate}) differ from the whole");
            }
        }
    }
    let cfg = CubeConfig { estimate: slowlight::pipeline::EstimateConfig { n: 100, ..Default::default() }, ..CubeConfig::new(view(), 24, 17, TimeBins::new(0.0, 6e-9, 12).unwrap()) };
    let whole = r.cube(&cfg).unwrap();
    let mut joined = Vec::new();
    for k in 0..3 {
        let part = r.cube(&CubeConfig { rows: shard_rows(17, k, 3), ..cfg.clone() }).unwrap();
        assert_eq!(part.exposure, whole.exposure);
        joined.extend_from_slice(&part.cube.data);
    }
    assert!(joined == whole.cube.data, "3 shards of the cube differ from the whole");
}
