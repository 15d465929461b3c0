//! The hook interface through which an MHD formulation plugs into the hydro loops.
//!
//! The hydro engine is generic over `M: MhdScheme`; every hook is inlined into the density →
//! gradient → force loops (SWIFT's `IACT_MHD` slots), so a pure-hydro run (`NoMhd`, with
//! `ACTIVE = false`) compiles the MHD code away entirely and allocates no MHD field.
//!
//! A scheme with `NEEDS_SMOOTHING = true` gets one more neighbour pass between the gradient and
//! the force loop (`smooth_pair`/`end_smooth`, gather over W(r, h_i) including the self pair),
//! for the active particles, after every `end_gradient` has run (so it reads the gradient
//! loop's results of all active neighbours). With the default `false` the engine does not run
//! the pass at all (a compile-time branch; direct induction and pure hydro pay nothing).

use spmhd_core::particles::{Gas, MhdFields, Vec3};
use spmhd_core::traits::PairTerms;

/// Run-wide constants the loops need (comoving runs: SWIFT's a-factors, swift-mhd-notes §6).
#[derive(Copy, Clone, Debug)]
pub struct LoopCtx {
    pub gamma: f64,
    /// μ0 in internal units.
    pub mu_0: f64,
    /// Scale factor (1 without cosmology).
    pub a: f64,
    /// Hubble rate H(a) in internal units (0 without cosmology).
    pub hubble: f64,
    /// a^{(3γ−5)/2} (SWIFT `a_factor_mu`).
    pub a_factor_mu: f64,
    /// a^{−3(γ−1)/2} (SWIFT `a_factor_sound_speed`).
    pub a_factor_sound_speed: f64,
    /// Kernel γ_K (support H = γ_K h).
    pub kernel_gamma: f64,
    /// Viscosity β in v_sig = c_i + c_j − β μ_ij.
    pub visc_beta: f64,
    pub cfl: f64,
}

impl LoopCtx {
    pub fn static_box(gamma: f64, mu_0: f64, kernel_gamma: f64, visc_beta: f64, cfl: f64) -> Self {
        Self { gamma, mu_0, a: 1.0, hubble: 0.0, a_factor_mu: 1.0, a_factor_sound_speed: 1.0, kernel_gamma, visc_beta, cfl }
    }
}

/// One neighbour pair as the MHD hooks see it: kernel/geometry terms plus velocities.
#[derive(Copy, Clone, Debug)]
pub struct MhdPair {
    pub i: usize,
    pub j: usize,
    pub terms: PairTerms,
    /// v_i − v_j.
    pub dv: Vec3,
    /// W(r, h_i) (for the ⟨1⟩ error estimate).
    pub w_i: f64,
}

/// One neighbour pair of the smoothing pass (gather over H_i = γ_K h_i, self pair included).
#[derive(Copy, Clone, Debug)]
pub struct SmoothPair {
    pub i: usize,
    pub j: usize,
    pub m_j: f64,
    /// W(r_ij, h_i) (W(0, h_i) for the self pair j = i).
    pub w_i: f64,
}

/// An MHD formulation (direct induction, vector potential) and its lifecycle hooks.
///
/// Loops are gather-type: particle i accumulates the contributions of all its neighbours j
/// into `Self::Grad` / `Self::Force` (one accumulator per active particle, so no data races);
/// `end_*` hooks run once per active particle after the loop.
pub trait MhdScheme: Copy + Send + Sync + 'static {
    /// `false` for pure hydro: the engine skips every MHD hook and allocates no MHD field.
    const ACTIVE: bool;
    const NAME: &'static str;
    /// The scheme has a smoothing pass between the gradient and the force loop (see the module
    /// docs); `false` compiles it away.
    const NEEDS_SMOOTHING: bool = false;
    type Grad: Default + Copy + Send + Sync;
    type Force: Default + Copy + Send + Sync;
    /// Smoothing-pass accumulator (`()` for schemes without the pass).
    type Smooth: Default + Copy + Send + Sync;

    /// Called once after the first density loop: turn the scene's comoving B_c (= a^{3γ/2}
    /// B_phys) into the evolved variables (B_c/ρ_c, SWIFT `mhd_convert_quantities`).
    fn init_from_b(&self, gas: &Gas, m: &mut MhdFields, b_c: &[Vec3], ctx: &LoopCtx);

    /// Fast magnetosonic speed c_ms,i = sqrt(c_s² + v_A²) (comoving); replaces c_s in v_sig.
    fn fast_speed(&self, gas: &Gas, m: &MhdFields, i: usize, ctx: &LoopCtx) -> f64;

    /// Gradient-loop contribution of neighbour j to particle i (curl B, ∇B, β_rms, ⟨1⟩ …).
    fn gradient_pair(&self, gas: &Gas, m: &MhdFields, p: &MhdPair, ctx: &LoopCtx, acc: &mut Self::Grad);
    /// Finishes the gradient loop for particle i (self terms, normalisations, switches).
    fn end_gradient(&self, gas: &Gas, m: &mut MhdFields, i: usize, acc: Self::Grad, ctx: &LoopCtx);

    /// Run-time switch of the smoothing pass (only consulted when `NEEDS_SMOOTHING`).
    #[inline(always)]
    fn smoothing_on(&self) -> bool {
        Self::NEEDS_SMOOTHING
    }
    /// Smoothing-pass contribution of neighbour j (or of i itself) to particle i.
    #[inline(always)]
    fn smooth_pair(&self, _gas: &Gas, _m: &MhdFields, _p: &SmoothPair, _acc: &mut Self::Smooth) {}
    /// Finishes the smoothing pass for particle i.
    #[inline(always)]
    fn end_smooth(&self, _gas: &Gas, _m: &mut MhdFields, _i: usize, _acc: Self::Smooth, _ctx: &LoopCtx) {}

    /// Force-loop contribution of neighbour j to particle i: Maxwell stress, tensile
    /// correction, induction, cleaning, resistivity.
    fn force_pair(&self, gas: &Gas, m: &MhdFields, p: &MhdPair, ctx: &LoopCtx, acc: &mut Self::Force);
    /// Finishes the force loop for particle i: writes d(B/ρ)/dt, d(ψ/c_h)/dt, ∇·B … into `m` and
    /// returns the magnetic acceleration and du/dt to add to the hydro ones.
    fn end_force(&self, gas: &Gas, m: &mut MhdFields, i: usize, acc: Self::Force, ctx: &LoopCtx) -> (Vec3, f64);

    /// MHD time-step limit of particle i (resistive, ΔB/ρ, Δψ limiters); `f64::INFINITY` if none.
    fn timestep(&self, gas: &Gas, m: &MhdFields, i: usize, ctx: &LoopCtx) -> f64;

    /// Drift the predicted MHD variables of i by `dt_therm` (∫dt/a²).
    fn drift(&self, m: &mut MhdFields, i: usize, dt_therm: f64);
    /// Kick the full MHD variables of i by `dt_therm`.
    fn kick(&self, m: &mut MhdFields, i: usize, dt_therm: f64);
    /// Copy the full values into the predicted ones (at the end of i's step).
    fn reset_predicted(&self, m: &mut MhdFields, i: usize);
}

/// Pure hydrodynamics: every hook is a no-op and is compiled out by `ACTIVE = false`.
#[derive(Copy, Clone, Debug, Default)]
pub struct NoMhd;

impl MhdScheme for NoMhd {
    const ACTIVE: bool = false;
    const NAME: &'static str = "none";
    type Grad = ();
    type Force = ();
    type Smooth = ();
    #[inline(always)]
    fn init_from_b(&self, _: &Gas, _: &mut MhdFields, _: &[Vec3], _: &LoopCtx) {}
    #[inline(always)]
    fn fast_speed(&self, gas: &Gas, _: &MhdFields, i: usize, _: &LoopCtx) -> f64 {
        gas.sound_speed[i]
    }
    #[inline(always)]
    fn gradient_pair(&self, _: &Gas, _: &MhdFields, _: &MhdPair, _: &LoopCtx, _: &mut ()) {}
    #[inline(always)]
    fn end_gradient(&self, _: &Gas, _: &mut MhdFields, _: usize, _: (), _: &LoopCtx) {}
    #[inline(always)]
    fn force_pair(&self, _: &Gas, _: &MhdFields, _: &MhdPair, _: &LoopCtx, _: &mut ()) {}
    #[inline(always)]
    fn end_force(&self, _: &Gas, _: &mut MhdFields, _: usize, _: (), _: &LoopCtx) -> (Vec3, f64) {
        (Vec3::zeros(), 0.0)
    }
    #[inline(always)]
    fn timestep(&self, _: &Gas, _: &MhdFields, _: usize, _: &LoopCtx) -> f64 {
        f64::INFINITY
    }
    #[inline(always)]
    fn drift(&self, _: &mut MhdFields, _: usize, _: f64) {}
    #[inline(always)]
    fn kick(&self, _: &mut MhdFields, _: usize, _: f64) {}
    #[inline(always)]
    fn reset_predicted(&self, _: &mut MhdFields, _: usize) {}
}
