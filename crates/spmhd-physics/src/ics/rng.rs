//! A small, reproducible pseudo-random number generator for initial conditions.
//!
//! The core generator is xoshiro256** (Blackman & Vigna 2018, "Scrambled linear pseudorandom
//! number generators"); its 256-bit state is seeded from a single `u64` with splitmix64
//! (Steele, Lea & Flood 2014), as the xoshiro authors recommend. The sequence depends only on
//! the seed, so a set-up built from a seed is bit-for-bit reproducible on every platform.

/// One step of splitmix64: advances `state` and returns the next output.
#[inline]
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    mix64(*state)
}

/// The splitmix64 output finaliser (a bijective 64-bit mixer), shared with the counter-based
/// deviates of the subgrid models (`engine::subgrid::hashed_uniform`).
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256** generator seeded through splitmix64.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator whose whole sequence is determined by `seed`.
    pub fn new(seed: u64) -> Self {
        let mut sm = seed;
        let mut s = [0u64; 4];
        for w in &mut s {
            *w = splitmix64(&mut sm);
        }
        // splitmix64 never yields four zero words in a row from a single stream, but keep the
        // generator out of its (only) fixed point anyway.
        if s == [0; 4] {
            s[0] = 1;
        }
        Self { s }
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform deviate in [0, 1) with 53 random bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform deviate in [lo, hi).
    #[inline]
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in [0, n) (Lemire's multiply-shift; negligible bias for n ≪ 2⁶⁴).
    #[inline]
    pub fn below(&mut self, n: u64) -> u64 {
        ((self.next_u64() as u128 * n as u128) >> 64) as u64
    }

    /// Standard normal deviate (Box–Muller; one of the pair is discarded for simplicity).
    pub fn normal(&mut self) -> f64 {
        // 1 − u ∈ (0, 1] keeps the logarithm finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// An independent generator for sub-stream `k` (e.g. one per particle block), derived
    /// deterministically from this generator's current state without advancing it.
    pub fn fork(&self, k: u64) -> Rng {
        let mut sm = self.s[0] ^ self.s[1].rotate_left(13) ^ self.s[2].rotate_left(29) ^ self.s[3].rotate_left(47);
        sm ^= k.wrapping_mul(0xD1B5_4A32_D192_ED03);
        Rng::new(splitmix64(&mut sm))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        // First outputs of splitmix64 seeded with 1234567 (reference C implementation).
        let mut s = 1234567u64;
        let want = [6457827717110365317u64, 3203168211198807973, 9817491932198370423, 4593380528125082431, 16408922859458223821];
        for w in want {
            assert_eq!(splitmix64(&mut s), w);
        }
    }

    #[test]
    fn reproducible_and_seed_dependent() {
        let mut a = Rng::new(42);
        let mut b = Rng::new(42);
        let mut c = Rng::new(43);
        let va: Vec<u64> = (0..100).map(|_| a.next_u64()).collect();
        let vb: Vec<u64> = (0..100).map(|_| b.next_u64()).collect();
        let vc: Vec<u64> = (0..100).map(|_| c.next_u64()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
        // Forked sub-streams: reproducible, distinct per index, and do not advance the parent.
        let p = Rng::new(5);
        let (mut f1, mut f1b, mut f2) = (p.fork(1), p.fork(1), p.fork(2));
        assert_eq!(p, Rng::new(5));
        let x1: Vec<u64> = (0..8).map(|_| f1.next_u64()).collect();
        assert_eq!(x1, (0..8).map(|_| f1b.next_u64()).collect::<Vec<_>>());
        assert_ne!(x1, (0..8).map(|_| f2.next_u64()).collect::<Vec<_>>());
    }

    #[test]
    fn uniform_moments() {
        let mut r = Rng::new(7);
        let n = 200_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            s1 += u;
            s2 += u * u;
        }
        let mean = s1 / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // Standard error of the mean is sqrt(1/12/n) ≈ 6.5e-4: 5σ bounds.
        assert!((mean - 0.5).abs() < 3.3e-3, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 2e-3, "var {var}");
        let mut g = Rng::new(9);
        let (mut m1, mut m2) = (0.0, 0.0);
        for _ in 0..n {
            let x = g.normal();
            m1 += x;
            m2 += x * x;
        }
        assert!((m1 / n as f64).abs() < 0.012);
        assert!((m2 / n as f64 - 1.0).abs() < 0.02);
        for _ in 0..1000 {
            assert!(g.below(10) < 10);
        }
    }
}
