//! The complementary error function, to double precision, and a fast tabulated version for
//! the short-range force loop.
//!
//! `erfc` uses two classical expansions (Abramowitz & Stegun 1964, §7.1):
//! * x < 2: the positive-term series erf(x) = (2/√π) e^{−x²} Σ_n 2ⁿ x^{2n+1} / (1·3·…·(2n+1))
//!   (A&S 7.1.6), which has no cancellation, then erfc = 1 − erf (absolute error ~1e-16, so
//!   relative error ≲ 1e-13 for x < 2 where erfc > 4.6e-3);
//! * x ≥ 2: the continued fraction erfc(x) = (e^{−x²}/√π) · 1/(x + (1/2)/(x + 1/(x + (3/2)/(x + …))))
//!   (A&S 7.1.14), evaluated with the modified Lentz algorithm (Press et al., Numerical
//!   Recipes §5.2), relative error ~1e-15.
//!
//! [`ErfcTable`] interpolates erfc with cubic Hermite polynomials using the exact derivative
//! −(2/√π) e^{−x²}; with spacing 1/256 the interpolation error is below
//! h⁴/384 · max|erfc⁗| ≈ 4e-12 (absolute), far below the tree's truncation errors.

use std::f64::consts::PI;

/// 2/√π.
pub const TWO_OVER_SQRT_PI: f64 = std::f64::consts::FRAC_2_SQRT_PI;

/// Complementary error function erfc(x) to ~1e-15 relative accuracy for x ≥ 0 (and via
/// erfc(−x) = 2 − erfc(x) for negative x).
pub fn erfc(x: f64) -> f64 {
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x < 2.0 {
        1.0 - erf_series(x)
    } else if x > 27.0 {
        0.0
    } else {
        erfc_continued_fraction(x)
    }
}

/// Error function erf(x).
pub fn erf(x: f64) -> f64 {
    if x.abs() < 2.0 {
        if x < 0.0 {
            -erf_series(-x)
        } else {
            erf_series(x)
        }
    } else {
        1.0 - erfc(x)
    }
}

/// A&S 7.1.6 for 0 ≤ x < 2 (all terms positive).
fn erf_series(x: f64) -> f64 {
    let x2 = x * x;
    let mut term = x;
    let mut sum = x;
    let mut n = 0.0;
    loop {
        n += 1.0;
        term *= 2.0 * x2 / (2.0 * n + 1.0);
        sum += term;
        if term <= 1e-17 * sum {
            break;
        }
    }
    TWO_OVER_SQRT_PI * (-x2).exp() * sum
}

/// A&S 7.1.14 by modified Lentz: erfc(x) = e^{−x²}/√π · 1/(x + a₁/(x + a₂/(x + …))), a_k = k/2.
fn erfc_continued_fraction(x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut f = x;
    let mut c = x;
    let mut d = 0.0;
    for k in 1..500 {
        let a = 0.5 * k as f64;
        d = x + a * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = x + a / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    (-x * x).exp() / (PI.sqrt() * f)
}

/// erfc on [0, x_max] by cubic Hermite interpolation (zero beyond x_max).
#[derive(Clone, Debug)]
pub struct ErfcTable {
    inv_h: f64,
    h: f64,
    /// (erfc(x_k), h · erfc'(x_k)) at x_k = k h.
    nodes: Vec<(f64, f64)>,
}

impl ErfcTable {
    /// Table on [0, 6] (erfc(6) ≈ 2e-17) with 256 points per unit.
    pub fn new() -> Self {
        let per_unit = 256usize;
        let x_max = 6.0;
        let n = (x_max * per_unit as f64) as usize + 2;
        let h = 1.0 / per_unit as f64;
        let nodes = (0..n)
            .map(|k| {
                let x = k as f64 * h;
                (erfc(x), -h * TWO_OVER_SQRT_PI * (-x * x).exp())
            })
            .collect();
        Self { inv_h: per_unit as f64, h, nodes }
    }

    /// Interpolated erfc(x) for x ≥ 0.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> f64 {
        let s = x * self.inv_h;
        let k = s as usize;
        if k + 1 >= self.nodes.len() {
            return 0.0;
        }
        let t = s - k as f64;
        let (y0, m0) = self.nodes[k];
        let (y1, m1) = self.nodes[k + 1];
        // Cubic Hermite basis in t ∈ [0, 1].
        let t2 = t * t;
        let t3 = t2 * t;
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        h00 * y0 + h10 * m0 + h01 * y1 + h11 * m1
    }

    /// Grid spacing of the table.
    pub fn spacing(&self) -> f64 {
        self.h
    }
}

impl Default for ErfcTable {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_matches_reference_values() {
        // Reference values from an independent double-precision implementation (C99 erfc).
        let refs = [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_13),
            (2.0, 0.004_677_734_981_047_265),
            (3.0, 2.209_049_699_858_543_8e-5),
            (5.0, 1.537_459_794_428_035_1e-12),
        ];
        for (x, want) in refs {
            let got = erfc(x);
            assert!((got / want - 1.0).abs() < 1e-13, "erfc({x}) = {got}, want {want}");
        }
        // Continuity across the switch between the series and the continued fraction.
        let (a, b) = (erfc(2.0 - 1e-12), erfc(2.0 + 1e-12));
        assert!(((a - b) / a).abs() < 1e-10);
        assert!((erf(0.3) + erf(-0.3)).abs() < 1e-16);
        assert!((erfc(-1.0) - (2.0 - 0.157_299_207_050_285_13)).abs() < 1e-15);
    }

    #[test]
    fn table_is_accurate() {
        let t = ErfcTable::new();
        let mut worst: f64 = 0.0;
        for i in 0..20_000 {
            let x = 6.2 * i as f64 / 20_000.0;
            worst = worst.max((t.eval(x) - erfc(x)).abs());
        }
        // Hermite bound h⁴/384·max|erfc⁗| ≈ 4e-12 (see module docs).
        assert!(worst < 5e-12, "max table error {worst:e}");
    }
}
