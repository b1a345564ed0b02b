//! Radiance's noise functions (src/rt/noise3.c): Perlin's improved noise
//! (2002) `noise3`, its gradient `noise3x/y/z` by a backward difference of
//! step 0.0005, and the fractal `fnoise3`. Same integer arithmetic, same
//! permutation, same order of floating-point operations, so the values are
//! Radiance's to the last bit.
//!
//! Radiance keeps the last point and its values in statics: `noise3x(p)`
//! gives the derivative only when the previous noise call was at the same
//! point p; at a new point it gives `noise3(p)`. [`NoiseCache`] is that
//! state, one per evaluator, so that the quirk is reproduced.

const EPSILON: f64 = 0.0005;

#[rustfmt::skip]
const PERM: [u8; 256] = [151,160,137,91,90,15,
    131,13,201,95,96,53,194,233,7,225,140,36,103,30,69,142,8,99,37,240,21,10,23,
    190,6,148,247,120,234,75,0,26,197,62,94,252,219,203,117,35,11,32,57,177,33,
    88,237,149,56,87,174,20,125,136,171,168,68,175,74,165,71,134,139,48,27,166,
    77,146,158,231,83,111,229,122,60,211,133,230,220,105,92,41,55,46,245,40,244,
    102,143,54,65,25,63,161,1,216,80,73,209,76,132,187,208,89,18,169,200,196,
    135,130,116,188,159,86,164,100,109,198,173,186,3,64,52,217,226,250,124,123,
    5,202,38,147,118,126,255,82,85,212,207,206,59,227,47,16,58,17,182,189,28,42,
    223,183,170,213,119,248,152,2,44,154,163,70,221,153,101,155,167,43,172,9,
    129,22,39,253,19,98,108,110,79,113,224,232,178,185,112,104,218,246,97,228,
    251,34,242,193,238,210,144,12,191,179,162,241,81,51,145,235,249,14,239,107,
    49,192,214,31,181,199,106,157,184,84,204,176,115,121,50,45,127,4,150,254,
    138,236,205,93,222,114,67,29,24,72,243,141,128,195,78,66,215,61,156,180];

fn p(i: i32) -> i32 {
    i32::from(PERM[(i & 0xff) as usize])
}

fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6. - 15.) + 10.)
}

fn lerp(t: f64, a: f64, b: f64) -> f64 {
    a + t * (b - a)
}

/// Perlin's gradient: which of x, y, z are u and v for each of the 16
/// hashes (`h < 8 ? x : y`; `h < 4 ? y : h == 12 || h == 14 ? x : z`).
const GRAD_U: [u8; 16] = [0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1];
const GRAD_V: [u8; 16] = [1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 2, 2, 0, 2, 0, 2];

/// Per corner of the cell (bit 0: x - 1, bit 1: y - 1, bit 2: z - 1) and
/// hash: where u and v are in `[x, y, z, x - 1, y - 1, z - 1]`.
const GRAD_AT: [[[u8; 2]; 16]; 8] = {
    let mut t = [[[0u8; 2]; 16]; 8];
    let mut corner = 0;
    while corner < 8 {
        let mut h = 0;
        while h < 16 {
            let (u, v) = (GRAD_U[h] as usize, GRAD_V[h] as usize);
            t[corner][h] = [(u + 3 * (corner >> u & 1)) as u8, (v + 3 * (corner >> v & 1)) as u8];
            h += 1;
        }
        corner += 1;
    }
    t
};

/// `(h&1 ? -u : u) + (h&2 ? -v : v)` at a corner of the cell, `c` the
/// corners' coordinates (as [`GRAD_AT`]), the signs by flipping the sign
/// bit (what negation does) instead of branching on the hash.
#[inline(always)]
fn grad(c: &[f64; 8], corner: usize, hash: i32) -> f64 {
    let h = (hash & 15) as usize;
    let [iu, iv] = GRAD_AT[corner & 7][h];
    let u = f64::from_bits(c[usize::from(iu) & 7].to_bits() ^ ((h as u64 & 1) << 63));
    let v = f64::from_bits(c[usize::from(iv) & 7].to_bits() ^ ((h as u64 >> 1 & 1) << 63));
    u + v
}

/// C's `(int)x - (x<0)`, saturating where C is undefined.
fn cell(x: f64) -> i32 {
    (x as i32).wrapping_sub(i32::from(x < 0.0))
}

/// Perlin's improved noise at (x, y, z).
pub fn perlin_noise(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    let (cx, cy, cz) = (cell(x), cell(y), cell(z));
    x -= f64::from(cx);
    y -= f64::from(cy);
    z -= f64::from(cz);
    let (cx, cy, cz) = (cx & 0xff, cy & 0xff, cz & 0xff);
    let (u, v, w) = (fade(x), fade(y), fade(z));
    let a = p(cx) + cy;
    let aa = p(a) + cz;
    let ab = p(a + 1) + cz;
    let b = p(cx + 1) + cy;
    let ba = p(b) + cz;
    let bb = p(b + 1) + cz;
    let c = [x, y, z, x - 1., y - 1., z - 1., 0.0, 0.0];
    lerp(
        w,
        lerp(v, lerp(u, grad(&c, 0, p(aa)), grad(&c, 1, p(ba))), lerp(u, grad(&c, 2, p(ab)), grad(&c, 3, p(bb)))),
        lerp(
            v,
            lerp(u, grad(&c, 4, p(aa + 1)), grad(&c, 5, p(ba + 1))),
            lerp(u, grad(&c, 6, p(ab + 1)), grad(&c, 7, p(bb + 1))),
        ),
    )
}

/// Radiance's static noise state: the last point, which of its values are
/// known (bit 3: the noise, bits 0-2: the partial derivatives) and the values.
#[derive(Clone, Debug, Default)]
pub struct NoiseCache {
    got: u8,
    x: [f64; 3],
    f: [f64; 4],
}

impl NoiseCache {
    /// `i` = 0, 1, 2 for noise3x/y/z, 3 for noise3.
    pub fn noise3(&mut self, xn: [f64; 3], i: usize) -> f64 {
        if self.got != 0 && self.x == xn {
            if self.got >> i & 1 == 0 {
                self.f[i] = self.partial(i);
                self.got |= 1 << i;
            }
            return self.f[i];
        }
        self.got = 0x8;
        self.x = xn;
        self.f[3] = perlin_noise(xn[0], xn[1], xn[2]);
        self.f[3]
    }

    fn partial(&self, i: usize) -> f64 {
        let [x, y, z] = self.x;
        let fc = match i {
            0 => perlin_noise(x - EPSILON, y, z),
            1 => perlin_noise(x, y - EPSILON, z),
            2 => perlin_noise(x, y, z - EPSILON),
            _ => return 0.0,
        };
        (self.f[3] - fc) / EPSILON
    }
}

/// noise3.c's `frand`: a hash of a 64-bit `long` seed to [-1, 1).
fn frand(s: i64) -> f64 {
    let s = (s << 13) ^ s;
    let h = s.wrapping_mul(s.wrapping_mul(s).wrapping_mul(15731).wrapping_add(789_221)).wrapping_add(1_376_312_589);
    1.0 - (h & 0x7fff_ffff) as f64 / 1_073_741_824.0
}

fn frand3(x: i64, y: i64, z: i64) -> f64 {
    frand(17i64.wrapping_mul(x).wrapping_add(23i64.wrapping_mul(y)).wrapping_add(29i64.wrapping_mul(z)))
}

/// Radiance's fractal noise: midpoint subdivision of a cube of side 1 down
/// to EPSILON, following the point.
pub fn fnoise3(x: [f64; 3]) -> f64 {
    let mut s: i64 = (1.0 / EPSILON) as i64;
    let mut t = [0i64; 3];
    let mut beg = [0i64; 3];
    let mut v = [0i64; 3];
    for i in 0..3 {
        t[i] = (s as f64 * x[i]) as i64;
        beg[i] = (s as f64 * x[i].floor()) as i64;
    }
    let mut fval = [0.0f64; 8];
    for (j, fv) in fval.iter_mut().enumerate() {
        for i in 0..3 {
            v[i] = beg[i] + if j & 1 << i != 0 { s } else { 0 };
        }
        *fv = frand3(v[0], v[1], v[2]);
    }
    loop {
        let mut fc: f64 = fval.iter().sum::<f64>() * 0.125;
        s >>= 1;
        if s == 0 {
            return fc;
        }
        let mut branch = 0usize;
        for i in 0..3 {
            v[i] = beg[i] + s;
            if t[i] > v[i] {
                branch |= 1 << i;
            }
        }
        fc += s as f64 * EPSILON * frand3(v[0], v[1], v[2]);
        fval[!branch & 7] = fc;
        for i in 0..3 {
            // faces
            if branch & 1 << i != 0 {
                v[i] += s;
            } else {
                v[i] -= s;
            }
            let mut fc = 0.0;
            for (j, fv) in fval.iter().enumerate() {
                if !(j ^ branch) & 1 << i != 0 {
                    fc += fv;
                }
            }
            fc = 0.25 * fc + s as f64 * EPSILON * frand3(v[0], v[1], v[2]);
            fval[!(branch ^ 1 << i) & 7] = fc;
            v[i] = beg[i] + s;
        }
        for i in 0..3 {
            // edges
            let j1 = (i + 1) % 3;
            let j2 = (j1 + 1) % 3;
            for j in [j1, j2] {
                if branch & 1 << j != 0 {
                    v[j] += s;
                } else {
                    v[j] -= s;
                }
            }
            let fc = 0.5 * (fval[branch & !(1 << i)] + fval[branch | 1 << i]) + s as f64 * EPSILON * frand3(v[0], v[1], v[2]);
            fval[branch ^ 1 << i] = fc;
            v[j1] = beg[j1] + s;
            v[j2] = beg[j2] + s;
        }
        for (i, b) in beg.iter_mut().enumerate() {
            if branch & 1 << i != 0 {
                *b += s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::grad;

    /// The table form against Perlin's branching definition, every corner and hash.
    #[test]
    fn grad_is_perlins() {
        let (x0, y0, z0) = (0.3, 0.7, 0.25);
        let c = [x0, y0, z0, x0 - 1., y0 - 1., z0 - 1., 0.0, 0.0];
        for corner in 0..8 {
            let at = |bit: usize, t: f64| if corner & bit != 0 { t - 1. } else { t };
            let (x, y, z) = (at(1, x0), at(2, y0), at(4, z0));
            for hash in 0..64 {
                let h = hash & 15;
                let u = if h < 8 { x } else { y };
                let v = if h < 4 {
                    y
                } else if h == 12 || h == 14 {
                    x
                } else {
                    z
                };
                let want: f64 = (if h & 1 == 0 { u } else { -u }) + (if h & 2 == 0 { v } else { -v });
                assert_eq!(grad(&c, corner, hash).to_bits(), want.to_bits(), "corner {corner}, hash {hash}");
            }
        }
    }
}
