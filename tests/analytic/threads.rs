//! The map must not depend on the number of threads: photon streams are
//! per index and chunks are joined in index order.

use crate::support::*;

#[test]
fn same_photons_on_one_and_two_threads() {
    let text = integrating_sphere();
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        pool.install(|| map(&scene(&text), 100_000, 8))
    };
    let (one, two) = (build(1), build(2));
    assert_eq!(one.header.emitted, two.header.emitted);
    let bytes = |m: &slowlight::map::PhotonMap| bytemuck::cast_slice::<_, u8>(m.tree.photons()).to_vec();
    let (a, b) = (bytes(&one), bytes(&two));
    assert!(a.len() > 28 * 90_000, "only {} bytes of photons", a.len());
    assert!(a == b, "photon bytes differ between 1 and 2 threads");
}
