//! A small deterministic PRNG (SplitMix64) and stateless hash noise, so a seed gives the same sequence on every
//! run and machine without the `rand` crate.
//!
//! SplitMix64 is Steele, Lea & Flood, "Fast splittable pseudorandom number generators" (OOPSLA 2014); the
//! constants below are theirs (the golden-ratio increment and the finaliser of `java.util.SplittableRandom`).

/// The golden-ratio increment of SplitMix64.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A SplitMix64 generator.
#[derive(Clone, Debug)]
pub(crate) struct Rng {
    state: u64,
}

impl Rng {
    /// A generator for `seed`.
    pub(crate) fn new(seed: u64) -> Self {
        Self {
            state: mix64(seed ^ GOLDEN),
        }
    }

    /// An independent generator for a named sub-stream, so adding draws to one part of the generator does not
    /// change what another part draws.
    pub(crate) fn stream(seed: u64, stream: u64) -> Self {
        Self::new(mix64(seed).wrapping_add(mix64(stream ^ 0x5EED)))
    }

    /// The next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix64(self.state)
    }

    /// Uniform in [0, 1), 53 bits.
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in [-a, a).
    pub(crate) fn sym(&mut self, a: f64) -> f64 {
        self.range(-a, a)
    }

    /// Uniform index in 0..n (n > 0).
    pub(crate) fn index(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }

    /// True with probability `p`.
    pub(crate) fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// Stateless hash of a key and integer coordinates to uniform [0, 1).
pub(crate) fn hash01(key: u64, x: i64, y: i64) -> f32 {
    let h = mix64(
        key ^ (x as u64).wrapping_mul(0x8CB9_2BA7_2F3D_8DD7)
            ^ (y as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93),
    );
    (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// Smooth value noise in about [-1, 1]: random values on the integer lattice, interpolated with smoothstep.
/// `x`, `y` are in lattice cells.
pub(crate) fn value_noise(key: u64, x: f64, y: f64) -> f32 {
    let (fx, fy) = (x.floor(), y.floor());
    let (ix, iy) = (fx as i64, fy as i64);
    let s = |t: f64| (t * t * (3.0 - 2.0 * t)) as f32;
    let (tx, ty) = (s(x - fx), s(y - fy));
    let v = |dx: i64, dy: i64| hash01(key, ix + dx, iy + dy) * 2.0 - 1.0;
    let top = v(0, 0) + (v(1, 0) - v(0, 0)) * tx;
    let bottom = v(0, 1) + (v(1, 1) - v(0, 1)) * tx;
    top + (bottom - top) * ty
}

/// Two octaves of value noise (the second at twice the frequency, half the weight), about [-1, 1].
pub(crate) fn fractal_noise(key: u64, x: f64, y: f64) -> f32 {
    (value_noise(key, x, y) * 2.0 + value_noise(key ^ 0xA5A5, 2.0 * x, 2.0 * y)) / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_deterministic_and_uniform_enough() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        let xs: Vec<f64> = (0..1000).map(|_| a.unit()).collect();
        let ys: Vec<f64> = (0..1000).map(|_| b.unit()).collect();
        assert_eq!(xs, ys);
        let mean = xs.iter().sum::<f64>() / 1000.0;
        assert!((mean - 0.5).abs() < 0.05, "{mean}");
        assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
        assert_ne!(Rng::new(8).next_u64(), Rng::new(7).next_u64());
        assert_ne!(Rng::stream(7, 1).next_u64(), Rng::stream(7, 2).next_u64());
    }

    #[test]
    fn noise_is_bounded_and_continuous() {
        for i in 0..500 {
            let x = i as f64 * 0.037;
            let v = value_noise(3, x, 1.3 * x);
            assert!((-1.0..=1.0).contains(&v));
            let dv = (value_noise(3, x + 1e-4, 1.3 * x) - v).abs();
            assert!(dv < 1e-2);
            assert!((0.0..1.0).contains(&hash01(1, i, -i)));
        }
    }
}
