//! Discrete ∇·B operators and their conjugate ∇ψ (Tricco & Price 2012, J. Comput. Phys. 231,
//! 7214, §3; Price 2012 J. Comput. Phys. 231, 759, §4.1.5).
//!
//! Notation (all comoving): x_ij = x_i − x_j, ∇_i W_ij = W'(r, h_i) x_ij / r, and the grad-h
//! corrected pair factors of [`PairTerms`]: `fwi_r` = f_i W'(r, h_i)/r, g_i = fwi_r/ρ_i².
//!
//! * [`Symmetric`] — thesis eq. 2.17 (sign fixed so that it estimates +∇·B, see below):
//!   (∇·B)_i = ρ_i Σ_j m_j [f_i B_i/ρ_i² · ∇_iW_ij(h_i) + f_j B_j/ρ_j² · ∇_iW_ij(h_j)]
//!           = ρ_i Σ_j m_j (g_i B_i + g_j B_j)·x_ij,
//!   paired with the *difference* gradient
//!   (∇ψ)_i/ρ_i = Σ_j m_j g_i (ψ_j − ψ_i) x_ij.
//! * [`AntiSymmetric`] — thesis eq. 2.18, the difference operator:
//!   (∇·B)_i = −(1/ρ_i) Σ_j m_j f_i (B_i − B_j)·∇_iW_ij = −(1/ρ_i) Σ_j m_j fwi_r (B_i − B_j)·x_ij,
//!   paired with the *symmetric* gradient
//!   (∇ψ)_i/ρ_i = Σ_j m_j (g_i ψ_i + g_j ψ_j) x_ij.
//!
//! Each pairing satisfies the discrete integration by parts
//! Σ_i (m_i/ρ_i) ψ_i (∇·B)_i = −Σ_i (m_i/ρ_i) B_i·(∇ψ)_i
//! identically for any particle distribution (swap i ↔ j in the double sum, x_ji = −x_ij), so
//! that the hyperbolic Dedner exchange between magnetic and ψ energy is conservative
//! (Tricco & Price 2012 eqs. 25–27). This needs a symmetric neighbour set (the force loop
//! visits every j with r_ij < max(H_i, H_j)).
//!
//! Sign of eq. 2.17: as printed in the thesis (and eq. 4.16) it carries an overall minus sign;
//! with ∇_iW_ij = W' x_ij/r and W' ≤ 0 that would estimate −∇·B (the sign analysis of thesis
//! §4.2.1 itself assumes the plus sign). We implement the plus sign, i.e. Price 2012 eq. 80;
//! the lattice tests check both operators against the analytic divergence.

use spmhd_core::particles::Vec3;
use spmhd_core::traits::{DivergenceOperator, PairTerms};

/// Symmetric ("conservative") ∇·B of thesis eq. 2.17 with the conjugate difference ∇ψ.
#[derive(Copy, Clone, Debug, Default)]
pub struct Symmetric;

/// Anti-symmetric (difference) ∇·B of thesis eq. 2.18 with the conjugate symmetric ∇ψ
/// (SWIFT's choice since June 2025, swift-mhd-notes §1.4 items 1 and 7).
#[derive(Copy, Clone, Debug, Default)]
pub struct AntiSymmetric;

/// Contribution of j to the symmetric estimate (∇·B)_i/ρ_i = Σ_j m_j (g_i B_i + g_j B_j)·x_ij
/// (thesis eq. 2.17 divided by ρ_i). It is also the discretisation of ∇·B implied by the
/// momentum-conserving Maxwell stress, so the tensile correction (thesis eq. 2.36) uses it.
#[inline(always)]
pub fn div_b_symmetric_over_rho(p: &PairTerms, b_i: &Vec3, b_j: &Vec3) -> f64 {
    p.m_j * (p.g_i() * b_i.dot(&p.dx) + p.g_j() * b_j.dot(&p.dx))
}

impl DivergenceOperator for Symmetric {
    const NAME: &'static str = "symmetric";
    /// ρ_i m_j (g_i B_i + g_j B_j)·x_ij (thesis eq. 2.17).
    #[inline(always)]
    fn div_b(p: &PairTerms, b_i: &Vec3, b_j: &Vec3) -> f64 {
        p.rho_i * div_b_symmetric_over_rho(p, b_i, b_j)
    }
    /// m_j g_i (ψ_j − ψ_i) x_ij: the difference gradient, conjugate of eq. 2.17.
    #[inline(always)]
    fn grad_psi_over_rho(p: &PairTerms, psi_i: f64, psi_j: f64) -> Vec3 {
        p.dx * (p.m_j * p.g_i() * (psi_j - psi_i))
    }
}

impl DivergenceOperator for AntiSymmetric {
    const NAME: &'static str = "anti-symmetric";
    /// −(m_j/ρ_i) f_i W'_i/r (B_i − B_j)·x_ij (thesis eq. 2.18).
    #[inline(always)]
    fn div_b(p: &PairTerms, b_i: &Vec3, b_j: &Vec3) -> f64 {
        -p.m_j * p.fwi_r * p.inv_rho_i * (b_i - b_j).dot(&p.dx)
    }
    /// m_j (g_i ψ_i + g_j ψ_j) x_ij: the symmetric gradient, conjugate of eq. 2.18.
    #[inline(always)]
    fn grad_psi_over_rho(p: &PairTerms, psi_i: f64, psi_j: f64) -> Vec3 {
        p.dx * (p.m_j * (p.g_i() * psi_i + p.g_j() * psi_j))
    }
}

#[cfg(feature = "mhd-direct-induction")]
inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::DivergenceOperator,
        name: "symmetric",
        feature: "mhd-direct-induction",
        krate: "spmhd-physics",
        summary: "symmetric ∇·B (thesis eq. 2.17) with the conjugate difference ∇ψ (Tricco & Price 2012)",
        section: None,
        factory: spmhd_core::registry::Factory::Static,
    }
}

#[cfg(feature = "mhd-direct-induction")]
inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::DivergenceOperator,
        name: "anti-symmetric",
        feature: "mhd-direct-induction",
        krate: "spmhd-physics",
        summary: "difference ∇·B (thesis eq. 2.18) with the conjugate symmetric ∇ψ (Tricco & Price 2012)",
        section: None,
        factory: spmhd_core::registry::Factory::Static,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mhd::testkit::{random_set, RandomSet};

    /// Σ_i (m_i/ρ_i) [ψ_i (∇·B)_i + B_i·(∇ψ)_i] over a random, variable-h, variable-ρ periodic
    /// set; returns (residual, Σ of the absolute values of the two terms).
    fn conjugacy_residual<D: DivergenceOperator>(s: &RandomSet) -> (f64, f64) {
        let n = s.x.len();
        let mut div = vec![0.0; n];
        let mut grad = vec![Vec3::zeros(); n];
        s.for_each_force_pair(|i, j, p| {
            div[i] += D::div_b(p, &s.b[i], &s.b[j]);
            grad[i] += D::grad_psi_over_rho(p, s.psi[i], s.psi[j]);
        });
        let (mut a, mut b) = (0.0, 0.0);
        for i in 0..n {
            a += s.m[i] / s.rho[i] * s.psi[i] * div[i];
            // (m_i/ρ_i) B_i·(∇ψ)_i = m_i B_i·[(∇ψ)_i/ρ_i]
            b += s.m[i] * s.b[i].dot(&grad[i]);
        }
        (a + b, a.abs() + b.abs())
    }

    #[test]
    fn mhd_conjugacy_discrete_integration_by_parts() {
        let s = random_set(1500, 11);
        for (name, (res, scale)) in [
            ("symmetric", conjugacy_residual::<Symmetric>(&s)),
            ("anti-symmetric", conjugacy_residual::<AntiSymmetric>(&s)),
        ] {
            println!("conjugacy {name}: residual {res:.3e} of scale {scale:.3e} (rel {:.2e})", res / scale);
            // Both sums are O(N·N_ngb) terms of one sign pattern; double round-off gives
            // ~1e-16·sqrt(N·N_ngb) relative. 1e-12 leaves ample margin and catches any
            // wrong pairing (which would give O(1) residuals).
            assert!(res.abs() < 1e-12 * scale, "{name}: {res} vs {scale}");
            assert!(scale > 1e-6, "degenerate test");
        }
    }
}
