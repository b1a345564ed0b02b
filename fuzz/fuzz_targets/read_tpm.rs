//! Fuzz target for the photon-map reader: any bytes, as a `.tpm` file, must
//! load or give an error naming the file, never a panic; a map that loads
//! answers spatial searches (its stored 3D index read on first use), also
//! after `info`'s order checks. Each input is tried as it is and with its
//! checksums mended, so that forged photons and index words reach the
//! checks behind the checksums. Run with `cargo fuzz run read_tpm`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slowlight::map::kdtree::{Budget, IndirectSearch, Neighbours};
use slowlight::map::{load_tpm, TpmHeader};

/// `data` with its header, block and index checksums recomputed, where its
/// layout can be followed that far.
fn mended(data: &[u8]) -> Option<Vec<u8>> {
    let mut b = data.to_vec();
    let word = |b: &[u8], at: usize| Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?) as usize);
    let hl = word(&b, 12)?;
    let crc = crc32fast::hash(b.get(20..20usize.checked_add(hl)?)?);
    b[16..20].copy_from_slice(&crc.to_le_bytes());
    let h: TpmHeader = serde_json::from_slice(&b[20..20 + hl]).ok()?;
    let (d, n, bs) = ((20 + hl).next_multiple_of(64), usize::try_from(h.stored).ok()?, h.block_size as usize);
    let end = d.checked_add(n.checked_mul(28)?)?;
    let table = end.checked_add(4 * n.checked_div(bs)?.checked_add(1)?)?;
    if bs == 0 || table > b.len() {
        return None;
    }
    for (k, at) in (d..end).step_by(bs * 28).enumerate() {
        let crc = crc32fast::hash(&b[at..(at + bs * 28).min(end)]);
        b[end + 4 * k..end + 4 * k + 4].copy_from_slice(&crc.to_le_bytes());
    }
    let index = end + 4 * n.div_ceil(bs);
    if b.get(index..index + 8) == Some(b"SLIDX3D\0") {
        let words = index + 16 + 4 * word(&b, index + 8)?;
        if words <= b.len() {
            let crc = crc32fast::hash(&b[index + 16..words]);
            b[index + 12..index + 16].copy_from_slice(&crc.to_le_bytes());
        }
    }
    Some(b)
}

fuzz_target!(|data: &[u8]| {
    // The reader maps a file: one per process, rewritten for each input.
    let path = std::env::temp_dir().join(format!("slowlight-fuzz-{}.tpm", std::process::id()));
    for bytes in [Some(data.to_vec()), mended(data)].into_iter().flatten() {
        std::fs::write(&path, &bytes).unwrap();
        for check in [false, true] {
            if let Ok(map) = load_tpm(&path, check) {
                let mut nb = Neighbours::with_capacity(8);
                let budget = Budget { k: 8, max_dist2: f32::INFINITY };
                for p in map.tree.photons().iter().take(4) {
                    for (lo, hi) in [(0u8, u8::MAX), (1, u8::MAX), (2, 2)] {
                        for how in [IndirectSearch::Together, IndirectSearch::ByBounce] {
                            map.tree.knn_spatial(p.pos(), (lo, hi), how, budget, |q| (lo..=hi).contains(&q.bounce()), &mut nb);
                        }
                    }
                }
            }
        }
    }
});
