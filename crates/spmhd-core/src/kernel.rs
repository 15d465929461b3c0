//! SPH kernels with SWIFT's conventions (`../shared/reference/swift-mhd-notes.md` §2.3).
//!
//! `W(r, h) = C_d / H^d · w(r/H)` with the compact support `H = γ_K h`, where `h` is the
//! smoothing length defined through the kernel's second moment (Dehnen & Aly 2012) and
//! `w(q)` is a polynomial on `q ∈ [0, 1]`. The target neighbour number in 3-D is
//! `N_ngb = 4π/3 (γ_K η)³`.
//!
//! Each kernel is a zero-sized type: the pair loops are generic over `K: Kernel`, so the
//! polynomial is inlined into the loop (no dynamic dispatch per pair).

/// A compactly supported SPH kernel shape.
pub trait Kernel: Copy + Clone + Send + Sync + Default + 'static {
    /// Name used in configs (`Schemes:kernel`).
    const NAME: &'static str;
    /// γ_K = H/h in 1, 2 and 3 dimensions (index `dim - 1`); 0 where undefined.
    const GAMMA: [f64; 3];
    /// Normalisation C_d in 1, 2, 3 dimensions (index `dim - 1`); 0 where undefined.
    const NORM: [f64; 3];
    /// Dimensionless shape w(q) for q = r/H in [0, 1]; zero beyond.
    fn w(q: f64) -> f64;
    /// dw/dq.
    fn dw(q: f64) -> f64;

    /// 3-D kernel value and radial derivative: `(W, dW/dr)` at distance `r` for smoothing length `h`.
    #[inline(always)]
    fn eval3(r: f64, h: f64) -> (f64, f64) {
        Self::eval3_inv(r, Self::inv_support3(h))
    }

    /// [`Kernel::eval3`] from the reciprocal support 1/H = 1/(γ_K h) instead of h: the pair
    /// loops precompute 1/H once per particle, so no division is left per pair.
    #[inline(always)]
    fn eval3_inv(r: f64, inv_support: f64) -> (f64, f64) {
        let q = r * inv_support;
        if q >= 1.0 {
            return (0.0, 0.0);
        }
        let c = Self::NORM[2] * inv_support * inv_support * inv_support;
        (c * Self::w(q), c * inv_support * Self::dw(q))
    }

    /// 1/H = 1/(γ_K h) in 3-D, the argument of [`Kernel::eval3_inv`].
    #[inline(always)]
    fn inv_support3(h: f64) -> f64 {
        1.0 / (Self::GAMMA[2] * h)
    }

    /// Kernel value and derivative in `dim` dimensions.
    #[inline]
    fn eval(r: f64, h: f64, dim: usize) -> (f64, f64) {
        let hh = Self::GAMMA[dim - 1] * h;
        let q = r / hh;
        if q >= 1.0 {
            return (0.0, 0.0);
        }
        let c = Self::NORM[dim - 1] / hh.powi(dim as i32);
        (c * Self::w(q), c / hh * Self::dw(q))
    }

    /// Self contribution W(0, h) in 3-D.
    #[inline(always)]
    fn w0_3(h: f64) -> f64 {
        let hh = Self::GAMMA[2] * h;
        Self::NORM[2] / (hh * hh * hh) * Self::w(0.0)
    }

    /// Target neighbour number in 3-D for resolution η (SWIFT `kernel_norm · (γ_K η)³`).
    fn target_neighbours(eta: f64) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * (Self::GAMMA[2] * eta).powi(3)
    }
}

const PI: f64 = std::f64::consts::PI;

#[inline(always)]
fn pos(x: f64) -> f64 {
    if x > 0.0 { x } else { 0.0 }
}

/// Cubic spline (M4, Schoenberg 1946), two branches.
#[derive(Copy, Clone, Debug, Default)]
pub struct CubicSpline;
impl Kernel for CubicSpline {
    const NAME: &'static str = "cubic-spline";
    const GAMMA: [f64; 3] = [1.732051, 1.778002, 1.825742];
    const NORM: [f64; 3] = [8.0 / 3.0, 80.0 / (7.0 * PI), 16.0 / PI];
    #[inline(always)]
    fn w(q: f64) -> f64 {
        if q < 0.5 {
            3.0 * q * q * q - 3.0 * q * q + 0.5
        } else if q < 1.0 {
            let t = 1.0 - q;
            t * t * t
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn dw(q: f64) -> f64 {
        if q < 0.5 {
            9.0 * q * q - 6.0 * q
        } else if q < 1.0 {
            let t = 1.0 - q;
            -3.0 * t * t
        } else {
            0.0
        }
    }
}

/// Quartic spline (M5): `f(s) = (5/2−s)⁴ − 5(3/2−s)⁴ + 10(1/2−s)⁴`, s = 5q/2.
#[derive(Copy, Clone, Debug, Default)]
pub struct QuarticSpline;
impl Kernel for QuarticSpline {
    const NAME: &'static str = "quartic-spline";
    const GAMMA: [f64; 3] = [1.936492, 1.977173, 2.018932];
    const NORM: [f64; 3] = [2.5 / 24.0, 96.0 * 6.25 / (1199.0 * PI), 15.625 / (20.0 * PI)];
    #[inline(always)]
    fn w(q: f64) -> f64 {
        let s = 2.5 * q;
        let a = pos(2.5 - s);
        let b = pos(1.5 - s);
        let c = pos(0.5 - s);
        a.powi(4) - 5.0 * b.powi(4) + 10.0 * c.powi(4)
    }
    #[inline(always)]
    fn dw(q: f64) -> f64 {
        let s = 2.5 * q;
        let a = pos(2.5 - s);
        let b = pos(1.5 - s);
        let c = pos(0.5 - s);
        -2.5 * 4.0 * (a.powi(3) - 5.0 * b.powi(3) + 10.0 * c.powi(3))
    }
}

/// Quintic spline (M6): `f(s) = (3−s)⁵ − 6(2−s)⁵ + 15(1−s)⁵`, s = 3q.
#[derive(Copy, Clone, Debug, Default)]
pub struct QuinticSpline;
impl Kernel for QuinticSpline {
    const NAME: &'static str = "quintic-spline";
    const GAMMA: [f64; 3] = [2.121321, 2.158131, 2.195775];
    const NORM: [f64; 3] = [3.0 / 120.0, 7.0 * 9.0 / (478.0 * PI), 27.0 / (120.0 * PI)];
    #[inline(always)]
    fn w(q: f64) -> f64 {
        let s = 3.0 * q;
        let a = pos(3.0 - s);
        let b = pos(2.0 - s);
        let c = pos(1.0 - s);
        a.powi(5) - 6.0 * b.powi(5) + 15.0 * c.powi(5)
    }
    #[inline(always)]
    fn dw(q: f64) -> f64 {
        let s = 3.0 * q;
        let a = pos(3.0 - s);
        let b = pos(2.0 - s);
        let c = pos(1.0 - s);
        -3.0 * 5.0 * (a.powi(4) - 6.0 * b.powi(4) + 15.0 * c.powi(4))
    }
}

/// Wendland C2: `(1−q)⁴(1+4q)` in 2-D/3-D (`(1−q)³(1+3q)` in 1-D).
#[derive(Copy, Clone, Debug, Default)]
pub struct WendlandC2;
impl Kernel for WendlandC2 {
    const NAME: &'static str = "wendland-C2";
    const GAMMA: [f64; 3] = [1.620185, 1.897367, 1.936492];
    const NORM: [f64; 3] = [0.0, 7.0 / PI, 21.0 / (2.0 * PI)];
    #[inline(always)]
    fn w(q: f64) -> f64 {
        let t = pos(1.0 - q);
        t * t * t * t * (1.0 + 4.0 * q)
    }
    #[inline(always)]
    fn dw(q: f64) -> f64 {
        let t = pos(1.0 - q);
        -20.0 * q * t * t * t
    }
}

/// Wendland C4: `(1−q)⁶(1+6q+35q²/3)` (2-D/3-D only).
#[derive(Copy, Clone, Debug, Default)]
pub struct WendlandC4;
impl Kernel for WendlandC4 {
    const NAME: &'static str = "wendland-C4";
    const GAMMA: [f64; 3] = [0.0, 2.171239, 2.207940];
    const NORM: [f64; 3] = [0.0, 9.0 / PI, 495.0 / (32.0 * PI)];
    #[inline(always)]
    fn w(q: f64) -> f64 {
        let t = pos(1.0 - q);
        t.powi(6) * (1.0 + 6.0 * q + 35.0 / 3.0 * q * q)
    }
    #[inline(always)]
    fn dw(q: f64) -> f64 {
        let t = pos(1.0 - q);
        // d/dq[(1-q)^6 (1+6q+35/3 q^2)] = -(56/3) q (1+5q) (1-q)^5
        -56.0 / 3.0 * q * (1.0 + 5.0 * q) * t.powi(5)
    }
}

/// Wendland C6: `(1−q)⁸(1+8q+25q²+32q³)` (2-D/3-D only).
#[derive(Copy, Clone, Debug, Default)]
pub struct WendlandC6;
impl Kernel for WendlandC6 {
    const NAME: &'static str = "wendland-C6";
    const GAMMA: [f64; 3] = [0.0, 2.415230, 2.449490];
    const NORM: [f64; 3] = [0.0, 78.0 / (7.0 * PI), 1365.0 / (64.0 * PI)];
    #[inline(always)]
    fn w(q: f64) -> f64 {
        let t = pos(1.0 - q);
        t.powi(8) * (1.0 + 8.0 * q + 25.0 * q * q + 32.0 * q * q * q)
    }
    #[inline(always)]
    fn dw(q: f64) -> f64 {
        let t = pos(1.0 - q);
        // d/dq = -22 q (1-q)^7 (16 q^2 + 7 q + 1)
        -22.0 * q * t.powi(7) * (16.0 * q * q + 7.0 * q + 1.0)
    }
}

/// Names of every kernel, in the order of [`KernelChoice`].
pub const KERNEL_NAMES: [&str; 6] = [
    CubicSpline::NAME,
    QuarticSpline::NAME,
    QuinticSpline::NAME,
    WendlandC2::NAME,
    WendlandC4::NAME,
    WendlandC6::NAME,
];

/// Run-time kernel choice, resolved once per run into a generic call.
#[derive(Copy, Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum KernelChoice {
    CubicSpline,
    QuarticSpline,
    QuinticSpline,
    WendlandC2,
    WendlandC4,
    WendlandC6,
}

impl KernelChoice {
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "cubic-spline" => Self::CubicSpline,
            "quartic-spline" => Self::QuarticSpline,
            "quintic-spline" => Self::QuinticSpline,
            "wendland-C2" => Self::WendlandC2,
            "wendland-C4" => Self::WendlandC4,
            "wendland-C6" => Self::WendlandC6,
            _ => return None,
        })
    }
    pub fn name(self) -> &'static str {
        KERNEL_NAMES[self as usize]
    }
    pub fn gamma3(self) -> f64 {
        match self {
            Self::CubicSpline => CubicSpline::GAMMA[2],
            Self::QuarticSpline => QuarticSpline::GAMMA[2],
            Self::QuinticSpline => QuinticSpline::GAMMA[2],
            Self::WendlandC2 => WendlandC2::GAMMA[2],
            Self::WendlandC4 => WendlandC4::GAMMA[2],
            Self::WendlandC6 => WendlandC6::GAMMA[2],
        }
    }
}

/// Expands `$body` once per kernel with `$K` bound to the kernel type matching `$choice`.
#[macro_export]
macro_rules! with_kernel {
    ($choice:expr, $K:ident => $body:expr) => {
        match $choice {
            $crate::kernel::KernelChoice::CubicSpline => { type $K = $crate::kernel::CubicSpline; $body }
            $crate::kernel::KernelChoice::QuarticSpline => { type $K = $crate::kernel::QuarticSpline; $body }
            $crate::kernel::KernelChoice::QuinticSpline => { type $K = $crate::kernel::QuinticSpline; $body }
            $crate::kernel::KernelChoice::WendlandC2 => { type $K = $crate::kernel::WendlandC2; $body }
            $crate::kernel::KernelChoice::WendlandC4 => { type $K = $crate::kernel::WendlandC4; $body }
            $crate::kernel::KernelChoice::WendlandC6 => { type $K = $crate::kernel::WendlandC6; $body }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ W dV over the support in `dim` dimensions by the midpoint rule on 20000 radial shells.
    fn norm_integral<K: Kernel>(dim: usize) -> f64 {
        let h = 0.7;
        let hh = K::GAMMA[dim - 1] * h;
        let n = 20000;
        let dr = hh / n as f64;
        (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                let (w, _) = K::eval(r, h, dim);
                let shell = match dim {
                    1 => 2.0,
                    2 => 2.0 * PI * r,
                    _ => 4.0 * PI * r * r,
                };
                w * shell * dr
            })
            .sum()
    }

    /// Second moment σ² = ∫ r² W dV / d; SWIFT's h satisfies h = 2σ (Dehnen & Aly 2012 eq. 5).
    fn sigma<K: Kernel>(dim: usize) -> f64 {
        let h = 1.0;
        let hh = K::GAMMA[dim - 1] * h;
        let n = 20000;
        let dr = hh / n as f64;
        let m2: f64 = (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                let (w, _) = K::eval(r, h, dim);
                let shell = match dim {
                    1 => 2.0,
                    2 => 2.0 * PI * r,
                    _ => 4.0 * PI * r * r,
                };
                r * r * w * shell * dr
            })
            .sum();
        (m2 / dim as f64).sqrt()
    }

    fn check<K: Kernel>() {
        for dim in 1..=3 {
            if K::NORM[dim - 1] == 0.0 || K::GAMMA[dim - 1] == 0.0 {
                continue;
            }
            let n = norm_integral::<K>(dim);
            // Midpoint rule with 2e4 shells on a C^1 (or smoother) integrand: error ≪ 1e-6.
            assert!((n - 1.0).abs() < 1e-6, "{} {}D normalisation {}", K::NAME, dim, n);
            // SWIFT's γ_K is tabulated to 7 digits: h = 2σ must hold to that precision.
            let s = sigma::<K>(dim);
            assert!((2.0 * s - 1.0).abs() < 2e-6, "{} {}D: 2σ/h = {}", K::NAME, dim, 2.0 * s);
        }
        // Gradient consistency: dw against a centred finite difference (error O(δ²) ≈ 1e-10).
        for i in 1..200 {
            let q = i as f64 / 200.0;
            let d = 1e-6;
            let fd = (K::w(q + d) - K::w(q - d)) / (2.0 * d);
            assert!((fd - K::dw(q)).abs() < 1e-6 * (1.0 + fd.abs()), "{} dw at q={q}: {fd} vs {}", K::NAME, K::dw(q));
        }
        assert!(K::w(1.0).abs() < 1e-14 && K::dw(1.0).abs() < 1e-14);
        // eval3 (through the reciprocal support 1/H) against the definition W = C/H³ w(r/H),
        // dW/dr = C/H⁴ w'(r/H) written with divisions: equal to a few ulp, and zero from the
        // support on.
        let h = 0.37;
        let hh = K::GAMMA[2] * h;
        // Round-off scales: the largest |w| and |dw| on [0, 1] (the polynomials cancel terms of
        // up to 10× their value, so a few ulp of those).
        let w_max = (0..=200).map(|i| K::w(i as f64 / 200.0).abs()).fold(0.0, f64::max);
        let dw_max = (0..=200).map(|i| K::dw(i as f64 / 200.0).abs()).fold(0.0, f64::max);
        for i in 0..=240 {
            let r = i as f64 / 200.0 * hh;
            let (w, dw) = K::eval3(r, h);
            let q = r / hh;
            let (w_def, dw_def) = if q < 1.0 { (K::NORM[2] / (hh * hh * hh) * K::w(q), K::NORM[2] / (hh * hh * hh * hh) * K::dw(q)) } else { (0.0, 0.0) };
            let scale = K::NORM[2] / (hh * hh * hh);
            assert!((w - w_def).abs() <= 1e-13 * w_max * scale && (dw - dw_def).abs() <= 1e-13 * dw_max * scale / hh, "{} eval3 at r = {r}: {w} vs {w_def}, {dw} vs {dw_def}", K::NAME);
            if i > 200 {
                assert_eq!((w, dw), (0.0, 0.0));
            }
        }
    }

    #[test]
    fn normalisation_moments_and_gradients() {
        check::<CubicSpline>();
        check::<QuarticSpline>();
        check::<QuinticSpline>();
        check::<WendlandC2>();
        check::<WendlandC4>();
        check::<WendlandC6>();
    }

    #[test]
    fn neighbour_numbers_match_swift_table() {
        // swift-mhd-notes §2.3 table, N_ngb at η = 1.2348.
        let cases = [
            (CubicSpline::target_neighbours(1.2348), 48.0),
            (QuarticSpline::target_neighbours(1.2348), 64.9),
            (QuinticSpline::target_neighbours(1.2348), 83.5),
            (WendlandC2::target_neighbours(1.2348), 57.3),
            (WendlandC4::target_neighbours(1.2348), 84.9),
            (WendlandC6::target_neighbours(1.2348), 115.9),
        ];
        for (got, want) in cases {
            assert!((got - want).abs() < 0.1, "{got} vs {want}");
        }
    }
}
