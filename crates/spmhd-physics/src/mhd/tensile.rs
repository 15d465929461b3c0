//! Tensile-instability correction (Børve, Omang & Trulsen 2001; variable-h form of Price 2012
//! §4.1.5): subtract the monopole force B(∇·B)/(μ0ρ) computed with the same symmetric ∇·B
//! that the Maxwell-stress force implies (thesis eq. 2.36),
//!
//! f_divB,i = − β̂ τ_i B_i Σ_j m_j [g_i B_i + g_j B_j]·x_ij / μ0,
//!
//! with the prefactor β̂ = `MHD:monopole_subtraction` and the taper of thesis eq. 2.37
//! (Price et al. 2018 §2.10.4): τ = 1 for β < 2, (10 − β)/8 for 2 ≤ β < 10, 0 for β ≥ 10.
//! β is either the neighbour-RMS plasma β of the gradient loop ([`TensileBeta::Rms`],
//! SWIFT since Nov 2025) or the local β_i = 2μ0 P_i/B_i² ([`TensileBeta::Local`], Phantom and
//! SWIFT before Nov 2025). The correction is deliberately not momentum conserving.
//!
//! a-factors: P_c = a^{3γ}P and B_c²/(2μ0) = a^{3γ}B²/(2μ0), so β is the same in comoving and
//! physical variables and the correction, like the Maxwell stress, needs no explicit factor.

use spmhd_core::config::TensileBeta;
use spmhd_core::particles::{MhdFields, Vec3};

/// Plasma β = 2μ0 P/B² (`f64::INFINITY` for B = 0: no correction where there is no field).
#[inline(always)]
pub fn plasma_beta(pressure: f64, b2: f64, mu_0: f64) -> f64 {
    if b2 > 0.0 { 2.0 * mu_0 * pressure / b2 } else { f64::INFINITY }
}

/// Fills `m.plasma_beta` (pair-loop scratch) with every particle's [`plasma_beta`] from the
/// predicted B/ρ, ρ and P, once per step before the gradient loop, whose β_rms sum reads it
/// for every neighbour instead of dividing per pair (docs/performance.md, session 15).
pub fn refresh_plasma_beta(m: &mut MhdFields, rho: &[f64], pressure: &[f64], mu_0: f64) {
    use rayon::prelude::*;
    m.plasma_beta.resize(rho.len(), 0.0);
    let b_over_rho = &m.b_over_rho;
    m.plasma_beta.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, beta)| {
        *beta = plasma_beta(pressure[i], (b_over_rho[i] * rho[i]).norm_squared(), mu_0);
    });
}

/// The taper τ(β) of thesis eq. 2.37.
#[inline(always)]
pub fn taper(beta: f64) -> f64 {
    ((10.0 - beta) / 8.0).clamp(0.0, 1.0)
}

/// τ_i for the chosen β: the neighbour RMS (`beta_rms`) or the local value from P_i and B_i².
#[inline(always)]
pub fn taper_for(which: TensileBeta, beta_rms: f64, pressure: f64, b2: f64, mu_0: f64) -> f64 {
    match which {
        TensileBeta::Rms => taper(beta_rms),
        TensileBeta::Local => taper(plasma_beta(pressure, b2, mu_0)),
    }
}

/// Correction to the acceleration of i (thesis eq. 2.36): −β̂ τ_i B_i (∇·B)^sym_i/(ρ_i μ0), with
/// `div_b_sym_over_rho` = Σ_j m_j (g_i B_i + g_j B_j)·x_ij (`operators::div_b_symmetric_over_rho`).
#[inline(always)]
pub fn tensile_acceleration(prefactor: f64, tau: f64, b_i: &Vec3, div_b_sym_over_rho: f64, mu_0: f64) -> Vec3 {
    b_i * (-prefactor * tau * div_b_sym_over_rho / mu_0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mhd_tensile_taper_eq_2_37() {
        assert_eq!(taper(0.0), 1.0);
        assert_eq!(taper(1.999), 1.0);
        assert_eq!(taper(2.0), 1.0);
        assert!((taper(6.0) - 0.5).abs() < 1e-15);
        assert_eq!(taper(10.0), 0.0);
        assert_eq!(taper(f64::INFINITY), 0.0);
        assert_eq!(plasma_beta(1.0, 0.0, 1.0), f64::INFINITY);
        // β = 2μ0P/B²: P = 1, B² = 0.5, μ0 = 1 → β = 4 → τ = 0.75.
        assert!((taper_for(TensileBeta::Local, 100.0, 1.0, 0.5, 1.0) - 0.75).abs() < 1e-15);
        assert!((taper_for(TensileBeta::Rms, 4.0, 1.0, 1e-9, 1.0) - 0.75).abs() < 1e-15);
        let a = tensile_acceleration(1.0, 0.5, &Vec3::new(1.0, 2.0, 0.0), 3.0, 2.0);
        assert!((a - Vec3::new(-0.75, -1.5, 0.0)).norm() < 1e-15);
    }
}
