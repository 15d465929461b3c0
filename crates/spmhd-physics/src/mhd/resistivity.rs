//! Resistivity: artificial (shock-capturing) forms and physical Ohmic resistivity.
//!
//! Every resistive term is written as a pair coefficient K_ij that is symmetric under i ↔ j:
//!
//!   d(B/ρ)_i/dt += Σ_j m_j K_ij (B_i − B_j),     du_i/dt −= ½ Σ_j m_j K_ij |B_i − B_j|²/μ0.
//!
//! Then Σ_i m_i [du_i/dt + B_i·d(B/ρ)_i/dt/μ0] = Σ_ij m_i m_j K_ij [B_i·ΔB_ij − ½|ΔB_ij|²]/μ0 = 0
//! exactly (symmetrise the first sum over i ↔ j): the magnetic energy removed by the
//! dissipative part of d(B/ρ)/dt is returned to the gas as heat, to round-off, for any particle
//! distribution (with all pairs visited from both sides). K_ij ≤ 0 since W' ≤ 0, so every
//! form is dissipative.
//!
//! * Physical resistivity (swift-mhd-notes §1.4 item 5; thesis eq. 2.25, third line; Price 2012
//!   eq. 126 with the variable-h symmetrised kernel gradient):
//!   K_ij = η (f_i W'_i + f_j W'_j)/(r ρ_i ρ_j), η = `MHD:resistive_eta`, applied in every
//!   variant when η > 0. Heating: Joule, notes item 5.
//! * [`Price2018`] (thesis eq. 2.38; Price et al. 2018 PASA 35, e031, eq. 36):
//!   K_ij = ½ α_B v_sig^B r (g_i + g_j), v_sig^B = |v_ij × r̂_ij|, α_B = `MHD:artificial_diffusion`.
//! * [`Hopkins2016`] (Hopkins & Raives 2016 MNRAS 455, 51 style; notes §1.4 item 6 and the
//!   switch of "Before the force loop"): α_AR,i = min(α_max, h_i ‖∇B‖_F,i/|B_i|) (0 if B = 0),
//!   K_ij = ½(α_i + α_j) · ½(v_A,i + v_A,j) · ½(f_i W'_i + f_j W'_j) / [½(ρ_i + ρ_j)]², with
//!   α_max = `MHD:artificial_diffusion` and no 1/r.
//! * [`NoResistivity`]: no artificial term (physical η still applies when set).
//!
//! Comoving a-factors (rates per dt_therm = ∫dt/a², comoving B_c = a^{3γ/2}B, ρ_c = a³ρ,
//! x_c = x/a): a physical diffusivity η_phys acting on B gives d(B_c/ρ_c)/dt_therm =
//! η_phys ∇_c²B_c/ρ_c, i.e. **no** factor, so the physical-η term and the resistive time step
//! C a²h_c²/η (physical Δt) follow. The velocity-based Price signal speed is also factor-free
//! (v = a²ẋ: |Δv_pec| h_phys = |Δv| h_c; the Hubble flow is radial and drops out of v × r̂).
//! The Alfvén-speed-based Hopkins diffusivity α v_A h is a·a_c times its comoving value
//! (v_A,phys = a_c v_A,c, h_phys = a h_c), the same factor as the parabolic Dedner term; we
//! apply it (it is 1 without cosmology). Comoving B_c²/ρ_c scales like u_c, so the heating
//! needs no further factor and the energy identity above holds in comoving variables.

use super::direct_induction::MhdParams;
use super::scheme::{LoopCtx, MhdPair};
use spmhd_core::particles::{Mat3, MhdFields, Vec3};
use spmhd_core::traits::{PairTerms, Resistivity};

/// No artificial resistivity.
#[derive(Copy, Clone, Debug, Default)]
pub struct NoResistivity;

/// Price et al. (2018) artificial resistivity, thesis eq. 2.38.
#[derive(Copy, Clone, Debug, Default)]
pub struct Price2018;

/// Gradient-switched artificial resistivity with a mean-Alfvén signal speed (SWIFT since June
/// 2025; Hopkins & Raives 2016).
#[derive(Copy, Clone, Debug, Default)]
pub struct Hopkins2016;

impl Resistivity for NoResistivity {
    const NAME: &'static str = "none";
}
impl Resistivity for Price2018 {
    const NAME: &'static str = "price2018";
}
impl Resistivity for Hopkins2016 {
    const NAME: &'static str = "hopkins2016";
}

/// The per-pair behaviour of a [`Resistivity`] (extension of the core trait).
pub trait ResistivityForm: Resistivity {
    /// Whether the form has an artificial term at all (`false` skips it in the force loop).
    const ARTIFICIAL: bool;
    /// α_AR,i stored at the end of the gradient loop from h_i, ∂_lB_k and |B_i|.
    fn switch(prm: &MhdParams, h: f64, grad_b: &Mat3, b_abs: f64) -> f64;
    /// The artificial pair coefficient K_ij (symmetric in i ↔ j). `m.alpha_ar` must hold the
    /// switch of both particles, and `m.v_alfven` their Alfvén speeds
    /// ([`refresh_alfven_speed`]).
    fn pair_coefficient(prm: &MhdParams, m: &MhdFields, p: &MhdPair, b_i: &Vec3, b_j: &Vec3, ctx: &LoopCtx) -> f64;
}

impl ResistivityForm for NoResistivity {
    const ARTIFICIAL: bool = false;
    #[inline(always)]
    fn switch(_: &MhdParams, _: f64, _: &Mat3, _: f64) -> f64 {
        0.0
    }
    #[inline(always)]
    fn pair_coefficient(_: &MhdParams, _: &MhdFields, _: &MhdPair, _: &Vec3, _: &Vec3, _: &LoopCtx) -> f64 {
        0.0
    }
}

impl ResistivityForm for Price2018 {
    const ARTIFICIAL: bool = true;
    /// Constant α_B = `artificial_diffusion` (stored for output).
    #[inline(always)]
    fn switch(prm: &MhdParams, _: f64, _: &Mat3, _: f64) -> f64 {
        prm.artificial_diffusion
    }
    /// ½ α_B |v_ij × r̂_ij| (f_i W'_i/ρ_i² + f_j W'_j/ρ_j²) (thesis eq. 2.38 divided by ρ_i).
    #[inline(always)]
    fn pair_coefficient(prm: &MhdParams, _: &MhdFields, p: &MhdPair, _: &Vec3, _: &Vec3, _: &LoopCtx) -> f64 {
        let t = &p.terms;
        // v_sig^B r = |v_ij × r̂_ij| r = |v_ij × x_ij| (no division).
        let v_sig_b_r = p.dv.cross(&t.dx).norm();
        0.5 * prm.artificial_diffusion * v_sig_b_r * (t.g_i() + t.g_j())
    }
}

impl ResistivityForm for Hopkins2016 {
    const ARTIFICIAL: bool = true;
    /// α_AR = min(α_max, h ‖∇B‖_F/|B|), 0 for B = 0 (swift-mhd-notes §1.4, "before the force loop").
    #[inline(always)]
    fn switch(prm: &MhdParams, h: f64, grad_b: &Mat3, b_abs: f64) -> f64 {
        if b_abs > 0.0 { (h * grad_b.norm() / b_abs).min(prm.artificial_diffusion) } else { 0.0 }
    }
    /// a a_c · ᾱ v̄_A F̄/ρ̄² (notes §1.4 item 6, with the comoving factor a a_c derived above).
    #[inline(always)]
    fn pair_coefficient(_: &MhdParams, m: &MhdFields, p: &MhdPair, _: &Vec3, _: &Vec3, ctx: &LoopCtx) -> f64 {
        let t = &p.terms;
        let alpha = 0.5 * (m.alpha_ar[p.i] + m.alpha_ar[p.j]);
        // v̄_A from the per-particle v_A = sqrt(B²/(μ0 ρ)) (`MhdFields::v_alfven`, filled before
        // the force loop from the B it reads) and 1/ρ̄ = 2/(ρ_i + ρ_j) from the force loop's
        // 1/(ρ_i + ρ_j): no root or division per pair.
        let v_a = 0.5 * (m.v_alfven[p.i] + m.v_alfven[p.j]);
        let inv_rho_mean = 2.0 * t.inv_rho_sum;
        let f = 0.5 * (t.fwi_r + t.fwj_r) * t.r;
        ctx.a * ctx.a_factor_sound_speed * alpha * v_a * f * (inv_rho_mean * inv_rho_mean)
    }
}

/// Fills `m.v_alfven` (pair-loop scratch) with every particle's Alfvén speed
/// v_A = sqrt(B²/(μ0 ρ)) from the B/ρ the force loop will read, for the Hopkins-2016
/// coefficient: called after the gradient loop, where the vector potential sets B = ∇×A
/// (docs/performance.md, session 15).
pub fn refresh_alfven_speed(m: &mut MhdFields, rho: &[f64], mu_0: f64) {
    use rayon::prelude::*;
    m.v_alfven.resize(rho.len(), 0.0);
    let inv_mu_0 = 1.0 / mu_0;
    let b_over_rho = &m.b_over_rho;
    m.v_alfven.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, va)| {
        let b2 = (b_over_rho[i] * rho[i]).norm_squared();
        *va = (b2 * (1.0 / rho[i]) * inv_mu_0).sqrt();
    });
}

/// Physical-resistivity pair coefficient η (f_iW'_i + f_jW'_j)/(r ρ_i ρ_j) (notes §1.4 item 5).
#[inline(always)]
pub fn physical_coefficient(eta: f64, t: &PairTerms) -> f64 {
    eta * (t.fwi_r + t.fwj_r) * (t.inv_rho_i * t.inv_rho_j)
}

/// The contribution of one pair with coefficient K: (Δd(B/ρ)_i/dt, Δdu_i/dt).
#[inline(always)]
pub fn resistive_pair(k: f64, m_j: f64, db: &Vec3, mu_0: f64) -> (Vec3, f64) {
    (db * (m_j * k), resistive_heating(k, m_j, db, mu_0))
}

/// The heating −½ m_j K |B_i − B_j|²/μ0 of one pair with coefficient K (≥ 0, as K ≤ 0).
#[inline(always)]
pub fn resistive_heating(k: f64, m_j: f64, db: &Vec3, mu_0: f64) -> f64 {
    -0.5 * m_j * k * db.norm_squared() * (1.0 / mu_0)
}

#[cfg(feature = "mhd-direct-induction")]
inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::Resistivity,
        name: "none",
        feature: "mhd-direct-induction",
        krate: "spmhd-physics",
        summary: "no artificial resistivity (MHD:resistive_eta still applies)",
        section: None,
        factory: spmhd_core::registry::Factory::Static,
    }
}

#[cfg(feature = "mhd-direct-induction")]
inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::Resistivity,
        name: "price2018",
        feature: "mhd-direct-induction",
        krate: "spmhd-physics",
        summary: "Price et al. 2018 artificial resistivity, v_sig = |v_ij × r̂_ij| (thesis eq. 2.38)",
        section: None,
        factory: spmhd_core::registry::Factory::Static,
    }
}

#[cfg(feature = "mhd-direct-induction")]
inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::Resistivity,
        name: "hopkins2016",
        feature: "mhd-direct-induction",
        krate: "spmhd-physics",
        summary: "gradient-switched artificial resistivity α = min(α_max, h|∇B|/|B|), mean v_A (Hopkins & Raives 2016)",
        section: None,
        factory: spmhd_core::registry::Factory::Static,
    }
}
