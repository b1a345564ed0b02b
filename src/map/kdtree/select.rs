//! Median selection for the build: a sampled band (Floyd and Rivest) around
//! the median, a median-of-3 quickselect inside it, and a branch-free block
//! partition that moves each misplaced photon once.

use crate::base::photon::Photon;

/// Subranges shorter than this go straight to [`quickselect`].
const SAMPLE_SELECT_MIN: usize = 1024;
/// Most keys [`select_median`] samples.
const SAMPLE_MAX: usize = 4096;

/// Puts the photon of rank `mid` on axis `A` (constant, so the key lookup
/// compiles away) at `mid`, keys `<=` its own before it and `>=` after. Two
/// keys sampled just below and above the median bound a thin band (Floyd
/// and Rivest): two partition passes and a selection inside the band
/// replace the several passes of a plain quickselect.
pub(super) fn select_median<const A: usize>(p: &mut [Photon], mid: usize) {
    let n = p.len();
    if n < SAMPLE_SELECT_MIN {
        quickselect::<A>(p, mid);
        return;
    }
    let m = (n / 16).min(SAMPLE_MAX);
    let mut sample = [0f32; SAMPLE_MAX];
    let sample = &mut sample[..m];
    for (i, k) in sample.iter_mut().enumerate() {
        *k = p[i * n / m].key(A);
    }
    // The median's rank in the sample has a spread of sqrt(m)/2: three of
    // them on either side.
    let r = mid * m / n;
    let d = 3 * (m as f64).sqrt() as usize / 2 + 1;
    let (lo, hi) = (r.saturating_sub(d), (r + d).min(m - 1));
    let (_, &mut a, rest) = sample.select_nth_unstable_by(lo, f32::total_cmp);
    let b = *rest.select_nth_unstable_by(hi - lo - 1, f32::total_cmp).1;
    let i = partition(p, |k| k.key(A).total_cmp(&a).is_lt());
    let j = i + partition(&mut p[i..], |k| k.key(A).total_cmp(&b).is_le());
    // Unlucky samples leave the median outside the band: still exact.
    if mid < i {
        quickselect::<A>(&mut p[..i], mid);
    } else if mid >= j {
        quickselect::<A>(&mut p[j..], mid - j);
    } else {
        quickselect::<A>(&mut p[i..j], mid - i);
    }
}

/// Quickselect on axis `A` with a median-of-3 pivot and [`partition`],
/// falling back to the standard library's introselect on long runs of bad
/// pivots.
fn quickselect<const A: usize>(mut p: &mut [Photon], mut k: usize) {
    let mut rounds = 0;
    while p.len() > 1 {
        let n = p.len();
        rounds += 1;
        if rounds > 64 {
            p.select_nth_unstable_by(k, |a, b| a.key(A).total_cmp(&b.key(A)));
            return;
        }
        let (x, y, z) = (p[n / 4].key(A), p[n / 2].key(A), p[3 * n / 4].key(A));
        let v = if x.total_cmp(&y).is_lt() {
            if y.total_cmp(&z).is_lt() { y } else if x.total_cmp(&z).is_lt() { z } else { x }
        } else if x.total_cmp(&z).is_lt() {
            x
        } else if y.total_cmp(&z).is_lt() {
            z
        } else {
            y
        };
        let i = partition(p, |ph| ph.key(A).total_cmp(&v).is_lt());
        if k < i {
            p = &mut p[..i];
            continue;
        }
        if i > 0 {
            p = &mut p[i..];
            k -= i;
            continue;
        }
        // v is the least key: split off the keys equal to it.
        let j = partition(p, |ph| ph.key(A).total_cmp(&v).is_le());
        if k < j {
            return;
        }
        p = &mut p[j..];
        k -= j;
    }
}

/// Photons per block of [`partition`].
const BLOCK: usize = 128;

/// Moves the photons satisfying `left` to the front, returning how many.
/// Block partition (Edelkamp and Weiß's BlockQuicksort): the tests fill
/// offset buffers without branches, and only misplaced photons move, once
/// each, along a cycle.
#[inline(always)]
fn partition(p: &mut [Photon], left: impl Fn(&Photon) -> bool) -> usize {
    let base = p.as_mut_ptr();
    let (mut l, mut r) = (0, p.len());
    let mut offs_l = [0u8; BLOCK];
    let mut offs_r = [0u8; BLOCK];
    let (mut start_l, mut end_l, mut start_r, mut end_r) = (0, 0, 0, 0);
    // SAFETY: the blocks [l, l + BLOCK) and [r - BLOCK, r) lie inside p and
    // do not overlap, and the offsets index into them.
    unsafe {
        while r - l >= 2 * BLOCK {
            if start_l == end_l {
                (start_l, end_l) = (0, 0);
                for i in 0..BLOCK {
                    offs_l[end_l] = i as u8;
                    end_l += !left(&*base.add(l + i)) as usize;
                }
            }
            if start_r == end_r {
                (start_r, end_r) = (0, 0);
                for i in 0..BLOCK {
                    offs_r[end_r] = i as u8;
                    end_r += left(&*base.add(r - 1 - i)) as usize;
                }
            }
            let k = (end_l - start_l).min(end_r - start_r);
            if k > 0 {
                let at_l = |t: usize| base.add(l + offs_l[start_l + t] as usize);
                let at_r = |t: usize| base.add(r - 1 - offs_r[start_r + t] as usize);
                // Swaps k pairs as one cycle: one move per photon.
                let tmp = std::ptr::read(at_l(0));
                move_photon(at_r(0), at_l(0));
                for t in 1..k {
                    move_photon(at_l(t), at_r(t - 1));
                    move_photon(at_r(t), at_l(t));
                }
                std::ptr::write(at_r(k - 1), tmp);
                start_l += k;
                start_r += k;
            }
            if start_l == end_l {
                l += BLOCK;
            }
            if start_r == end_r {
                r -= BLOCK;
            }
        }
    }
    // The rest, with partly sorted blocks, from scratch.
    l + partition_lomuto(&mut p[l..r], left)
}

/// [`partition`] for short slices: branch-free Lomuto with a moving gap
/// (as in the standard library's quickselect).
#[inline(always)]
fn partition_lomuto(p: &mut [Photon], left: impl Fn(&Photon) -> bool) -> usize {
    let n = p.len();
    if n == 0 {
        return 0;
    }
    let base = p.as_mut_ptr();
    // SAFETY: every pointer is below base + n; `gap` is the one slot whose
    // photon is held in `first` or was moved elsewhere, so each photon
    // stays in exactly one slot, and the last step fills the gap.
    unsafe {
        let first = std::ptr::read(base);
        let mut gap = base;
        let mut count = 0;
        for j in 1..=n {
            let r = if j < n { base.add(j) } else { &first as *const Photon as *mut Photon };
            let is_left = left(&*r);
            let l = base.add(count);
            move_photon(l, gap);
            move_photon(r, l);
            count += is_left as usize;
            gap = r;
        }
        count
    }
}

/// Copies a photon as 16 + 8 + 4 bytes, always the same pieces: the
/// compiler's own copies mix overlapping 16-byte stores with other widths,
/// and a load that straddles two earlier stores stalls (no store
/// forwarding) on nearly every step of [`partition`].
///
/// # Safety
/// Both pointers must be valid for a photon; they may be equal.
#[inline(always)]
unsafe fn move_photon(src: *const Photon, dst: *mut Photon) {
    let (s, d) = (src as *const u8, dst as *mut u8);
    let a = (s as *const [u8; 16]).read_unaligned();
    let b = (s.add(16) as *const u64).read_unaligned();
    let c = (s.add(24) as *const u32).read_unaligned();
    (d as *mut [u8; 16]).write_unaligned(a);
    (d.add(16) as *mut u64).write_unaligned(b);
    (d.add(24) as *mut u32).write_unaligned(c);
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn select_median_splits_at_the_median(
            keys in prop::collection::vec(coord(), 1..5000),
            stride in 1usize..4,
        ) {
            // Short lattices of keys make long runs of ties; stride > 1
            // leaves the sampled positions correlated with the values.
            let mut p: Vec<Photon> = keys.iter().enumerate()
                .map(|(i, &k)| photon([k, (i % stride) as f32, 0.0, 0.0], (i % 7) as u16)).collect();
            let mut want: Vec<u32> = p.iter().map(|ph| ph.key(0).to_bits()).collect();
            let mid = p.len() / 2;
            select_median::<0>(&mut p, mid);
            let m = p[mid].key(0);
            prop_assert!(p[..mid].iter().all(|ph| ph.key(0) <= m));
            prop_assert!(p[mid + 1..].iter().all(|ph| ph.key(0) >= m));
            let mut got: Vec<u32> = p.iter().map(|ph| ph.key(0).to_bits()).collect();
            got.sort_unstable();
            want.sort_unstable();
            prop_assert_eq!(got, want);
        }

        #[test]
        fn partition_keeps_the_photons(
            keys in prop::collection::vec(-3.0f32..3.0, 0..2000), v in -3.0f32..3.0,
        ) {
            let mut p: Vec<Photon> = keys.iter().enumerate().map(|(i, &k)| photon([k, 0.0, 0.0, 0.0], i as u16)).collect();
            let i = partition(&mut p, |ph| ph.key(0) < v);
            prop_assert_eq!(i, keys.iter().filter(|&&k| k < v).count());
            prop_assert!(p[..i].iter().all(|ph| ph.key(0) < v) && p[i..].iter().all(|ph| ph.key(0) >= v));
            let mut ids: Vec<u16> = p.iter().map(|ph| ph.source()).collect();
            ids.sort_unstable();
            prop_assert!(ids.iter().enumerate().all(|(j, &id)| id as usize == j));
        }
    }
}
