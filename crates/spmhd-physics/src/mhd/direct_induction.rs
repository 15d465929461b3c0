//! Direct-induction SPMHD (Price et al. 2018 PASA 35, e031; SWIFT `DirectInduction`,
//! swift-mhd-notes §1.3–§1.6; thesis eqs. 2.19–2.26): evolves comoving B/ρ and the Dedner
//! scalar ψ/c_h.
//!
//! Conventions (notes §1.3, §6). All loop quantities are comoving: x, h, ρ_c = a³ρ,
//! P_c = a^{3γ}P, c_c = a^{3(γ−1)/2}c, v = a²ẋ, and **B_c = a^{3γ/2} B_phys**, so the magnetic
//! pressure B_c²/(2μ0) scales like P_c and the Maxwell stress needs no explicit a-factor (it is
//! kicked with the hydro kick factor, like the pressure force). d(B/ρ)/dt, d(ψ/c_h)/dt and
//! du/dt are rates per dt_therm = ∫dt/a² (the drift/thermal-kick integral); `timestep` returns
//! a physical Δt.
//!
//! Per particle i, with g_i = f_i W'_i/(ρ_i² r), x_ij = x_i − x_j, v_ij = v_i − v_j, B = (B/ρ)ρ:
//!
//! * gradient loop: (∇×B)_i = Σ_j m_j f_i W'_i/(ρ_i r) (B_i − B_j) × x_ij,
//!   (∇B)_i[k][l] = −Σ_j m_j f_i W'_i/(ρ_i r) (B_i − B_j)_k x_ij,l (Price 2012 eqs. 78–79
//!   in difference form), the neighbour-RMS plasma β, ⟨1⟩_i = Σ_j (m_j/ρ_j) W_ij + (m_i/ρ_i)W(0),
//!   ⟨∇1⟩_i = Σ_j (m_j/ρ_j) f_i ∇_iW_ij, and the resistivity switch α_AR,i;
//! * force loop: the Maxwell-stress acceleration (thesis eq. 2.24)
//!   a_i = −Σ_j m_j (M_i g_i + M_j g_j)·x_ij, M = (B²/2 I − B⊗B)/μ0, exactly antisymmetric in
//!   (i, j) (momentum conserving); the Børve correction (thesis eq. 2.36–2.37, `tensile.rs`);
//!   induction (thesis eq. 2.25) d(B/ρ)_i/dt = −Σ_j m_j g_i (B_i·x_ij) v_ij; the cleaning term
//!   −(∇ψ)_i/ρ_i with the conjugate gradient of the operator D (`operators.rs`); the resistive
//!   terms of R plus physical η (`resistivity.rs`); (∇·B)_i with D;
//! * after the force loop: the Hubble term d(B/ρ)/dt += a²H(3γ/2 − 2) B/ρ (notes §1.4) and
//!   d(ψ/c_h)/dt of C (`dedner.rs`, thesis eqs. 2.34–2.35).

use super::dedner::CleaningEvolution;
use super::operators::div_b_symmetric_over_rho;
use super::resistivity::{physical_coefficient, resistive_heating, resistive_pair, ResistivityForm};
use super::scheme::{LoopCtx, MhdPair, MhdScheme};
use super::tensile::{plasma_beta, taper_for, tensile_acceleration};
use spmhd_core::config::{Mhd, TensileBeta};
use spmhd_core::kernel::Kernel;
use spmhd_core::particles::{Gas, Mat3, MhdFields, Vec3};
use spmhd_core::traits::{CleaningScheme, DivergenceOperator, PairTerms, Resistivity};
use std::marker::PhantomData;

/// A `Copy` mirror of [`spmhd_core::config::Mhd`] (the `MhdScheme: Copy` bound forbids holding
/// the config struct itself, which is only `Clone`). Same field names and meaning.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct MhdParams {
    /// β̂ of the tensile correction (thesis eq. 2.36).
    pub monopole_subtraction: f64,
    /// α_B (Price2018) or α_max (Hopkins2016).
    pub artificial_diffusion: f64,
    pub hyperbolic_dedner: f64,
    pub hyperbolic_dedner_divv: f64,
    pub parabolic_dedner: f64,
    /// Physical resistivity η (physical L²/t).
    pub resistive_eta: f64,
    pub max_rel_change_b_over_rho: Option<f64>,
    pub max_rel_change_psi_over_ch: Option<f64>,
    pub r_epsi_to_eb: Option<f64>,
    pub tensile_beta: TensileBeta,
}

impl From<&Mhd> for MhdParams {
    fn from(p: &Mhd) -> Self {
        Self {
            monopole_subtraction: p.monopole_subtraction,
            artificial_diffusion: p.artificial_diffusion,
            hyperbolic_dedner: p.hyperbolic_dedner,
            hyperbolic_dedner_divv: p.hyperbolic_dedner_divv,
            parabolic_dedner: p.parabolic_dedner,
            resistive_eta: p.resistive_eta,
            max_rel_change_b_over_rho: p.max_rel_change_b_over_rho,
            max_rel_change_psi_over_ch: p.max_rel_change_psi_over_ch,
            r_epsi_to_eb: p.r_epsi_to_eb,
            tensile_beta: p.tensile_beta,
        }
    }
}

impl Default for MhdParams {
    /// SWIFT's documented values (`Mhd::default()`).
    fn default() -> Self {
        (&Mhd::default()).into()
    }
}

// ---------------------------------------------------------------------------------------------
// Pair and particle helpers shared with the vector-potential formulation
// (`vector_potential/`), which uses the same Maxwell stress, tensile correction, signal speed
// and neighbour statistics on its B = ∇×A.

/// Difference-form SPH curl and gradient contributions of neighbour j to particle i for a
/// vector field F (Price 2012 eqs. 78–79 in difference form): with w = m_j f_i W'_i/(ρ_i r)
/// and ΔF = F_i − F_j, returns (ΔF × x_ij w, −ΔF x_ijᵀ w), summing to (∇×F)_i and
/// (∇F)_i[k][l] = ∂_l F_k.
#[inline(always)]
pub fn curl_grad_pair(t: &PairTerms, df: &Vec3) -> (Vec3, Mat3) {
    let w = t.m_j * t.fwi_r * t.inv_rho_i;
    (df.cross(&t.dx) * w, -(df * t.dx.transpose()) * w)
}

/// Maxwell-stress acceleration of i due to j (thesis eq. 2.24):
/// −m_j (M_i g_i + M_j g_j)·x_ij with M = (B²/2 I − B⊗B)/μ0; exactly antisymmetric in (i, j).
#[inline(always)]
pub fn maxwell_stress_pair(t: &PairTerms, b_i: &Vec3, b_j: &Vec3, mu_0: f64) -> Vec3 {
    let (gi, gj) = (t.g_i(), t.g_j());
    let bdi = b_i.dot(&t.dx);
    let bdj = b_j.dot(&t.dx);
    let iso = 0.5 * (b_i.norm_squared() * gi + b_j.norm_squared() * gj);
    -(t.dx * iso - b_i * (gi * bdi) - b_j * (gj * bdj)) * (t.m_j * (1.0 / mu_0))
}

/// Total magnetic acceleration of i: the Maxwell stress sum plus the Børve tensile correction
/// with the taper of the chosen β (thesis eqs. 2.36–2.37, `tensile.rs`).
#[inline(always)]
pub fn magnetic_acceleration(prm: &MhdParams, beta_rms: f64, pressure: f64, b_i: &Vec3, a_maxwell: Vec3, div_b_sym_over_rho: f64, mu_0: f64) -> Vec3 {
    let tau = taper_for(prm.tensile_beta, beta_rms, pressure, b_i.norm_squared(), mu_0);
    a_maxwell + tensile_acceleration(prm.monopole_subtraction, tau, b_i, div_b_sym_over_rho, mu_0)
}

/// c_ms = sqrt(c_s² + v_A²), v_A² = B²/(μ0 ρ), comoving (notes §1.5), from the stored B/ρ.
#[inline(always)]
pub fn fast_magnetosonic_speed(gas: &Gas, m: &MhdFields, i: usize, ctx: &LoopCtx) -> f64 {
    let rho = gas.rho[i];
    let b2 = (m.b_over_rho[i] * rho).norm_squared();
    let cs = gas.sound_speed[i];
    (cs * cs + b2 / (ctx.mu_0 * rho)).sqrt()
}

/// Neighbour statistics of the gradient loop: Σ_j β_j² and the neighbour count (for β_rms),
/// ⟨1⟩ = Σ_j (m_j/ρ_j) W_ij and ⟨∇1⟩ = Σ_j (m_j/ρ_j) f_i ∇_iW_ij (notes §1.4, gradient loop).
#[derive(Copy, Clone, Debug, Default)]
pub struct NgbStats {
    pub beta2: f64,
    pub n_ngb: f64,
    pub one: f64,
    pub grad_one: Vec3,
}

impl NgbStats {
    /// Adds neighbour j of the pair.
    #[inline(always)]
    pub fn add(&mut self, m: &MhdFields, p: &MhdPair) {
        let t = &p.terms;
        // β_j = 2μ0 P_j/B_j² from `MhdFields::plasma_beta` (filled before the gradient loop).
        let beta_j = m.plasma_beta[p.j];
        self.beta2 += beta_j * beta_j;
        self.n_ngb += 1.0;
        let v_j = t.m_j * t.inv_rho_j;
        self.one += v_j * p.w_i;
        self.grad_one += t.dx * (v_j * t.fwi_r);
    }

    /// Stores β_rms (with the self term), ⟨1⟩ (with the self term m_i W(0)/ρ_i) and ⟨∇1⟩ of i.
    #[inline]
    pub fn finish(&self, gas: &Gas, m: &mut MhdFields, i: usize, b_i: &Vec3, kernel_w0: f64, ctx: &LoopCtx) {
        let rho = gas.rho[i];
        let h = gas.h[i];
        let beta_i = plasma_beta(gas.pressure[i], b_i.norm_squared(), ctx.mu_0);
        m.beta_rms[i] = ((self.beta2 + beta_i * beta_i) / (self.n_ngb + 1.0)).sqrt();
        m.sph_err[i] = self.one + gas.mass[i] / rho * kernel_w0 / (h * h * h);
        m.sph_grad_err[i] = self.grad_one;
    }
}

/// Direct-induction SPMHD with divergence operator `D`, cleaning `C` and resistivity `R`.
///
/// Build it with [`DirectInduction::new`] (the kernel fixes the self term W(0,h) of ⟨1⟩).
pub struct DirectInduction<D: DivergenceOperator, C: CleaningScheme, R: Resistivity> {
    pub params: MhdParams,
    /// h³ W(0, h) of the run's kernel, for the self term of ⟨1⟩.
    pub kernel_w0: f64,
    _ops: PhantomData<(D, C, R)>,
}

impl<D: DivergenceOperator, C: CleaningScheme, R: Resistivity> Clone for DirectInduction<D, C, R> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<D: DivergenceOperator, C: CleaningScheme, R: Resistivity> Copy for DirectInduction<D, C, R> {}

impl<D: DivergenceOperator, C: CleaningScheme, R: Resistivity> std::fmt::Debug for DirectInduction<D, C, R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DirectInduction")
            .field("divergence_operator", &D::NAME)
            .field("cleaning", &C::NAME)
            .field("resistivity", &R::NAME)
            .field("params", &self.params)
            .finish()
    }
}

impl<D: DivergenceOperator, C: CleaningScheme, R: Resistivity> DirectInduction<D, C, R> {
    /// The scheme for the run's `MHD:` parameters and kernel `K`.
    pub fn new<K: Kernel>(params: &Mhd) -> Self {
        Self::from_params(params.into(), K::w0_3(1.0))
    }
    /// From already converted parameters and h³W(0,h) of the kernel.
    pub fn from_params(params: MhdParams, kernel_w0: f64) -> Self {
        Self { params, kernel_w0, _ops: PhantomData }
    }
}

/// Gradient-loop accumulator of one particle.
#[derive(Copy, Clone, Debug, Default)]
pub struct DiGrad {
    pub curl_b: Vec3,
    pub grad_b: Mat3,
    /// β², neighbour count, ⟨1⟩ and ⟨∇1⟩ sums.
    pub stats: NgbStats,
}

/// Force-loop accumulator of one particle.
#[derive(Copy, Clone, Debug, Default)]
pub struct DiForce {
    /// (∇·B)_i with the operator D.
    pub div_b: f64,
    /// Σ_j m_j (g_i B_i + g_j B_j)·x_ij = (∇·B)^sym_i/ρ_i, for the tensile correction.
    pub div_b_sym_over_rho: f64,
    /// Maxwell-stress acceleration.
    pub a_maxwell: Vec3,
    /// Induction part of d(B/ρ)/dt.
    pub db_induction: Vec3,
    /// (∇ψ)_i/ρ_i with D's conjugate gradient (enters d(B/ρ)/dt with a minus sign).
    pub grad_psi_over_rho: Vec3,
    /// Resistive (artificial + physical) part of d(B/ρ)/dt and the matching heating.
    pub db_resistive: Vec3,
    pub du_resistive: f64,
    /// Heating by the artificial resistivity only (diagnostic `du_dt_ar`).
    pub du_artificial: f64,
}

impl<D, C, R> MhdScheme for DirectInduction<D, C, R>
where
    D: DivergenceOperator,
    C: CleaningEvolution,
    R: ResistivityForm,
{
    const ACTIVE: bool = true;
    const NAME: &'static str = "direct-induction";
    type Grad = DiGrad;
    type Force = DiForce;
    type Smooth = ();

    /// B_c/ρ_c from the scene's field, which is already SWIFT's internal comoving
    /// B_c = a^{3γ/2} B_phys (notes §1.3; `read_ics` and the cosmological IC generator convert
    /// physical IC values, the idealised problems have a = 1). Needs the density of the first
    /// density loop. ψ/c_h is kept (zero unless set) and copied to the full value.
    fn init_from_b(&self, gas: &Gas, m: &mut MhdFields, b_c: &[Vec3], _ctx: &LoopCtx) {
        for i in 0..gas.len() {
            let b = b_c[i] * gas.rho[i].recip();
            m.b_over_rho[i] = b;
            m.b_over_rho_full[i] = b;
            m.psi_over_ch_full[i] = m.psi_over_ch[i];
        }
    }

    /// c_ms = sqrt(c_s² + v_A²), v_A² = B²/(μ0 ρ), comoving (notes §1.5).
    #[inline(always)]
    fn fast_speed(&self, gas: &Gas, m: &MhdFields, i: usize, ctx: &LoopCtx) -> f64 {
        fast_magnetosonic_speed(gas, m, i, ctx)
    }

    #[inline(always)]
    fn gradient_pair(&self, _: &Gas, m: &MhdFields, p: &MhdPair, _: &LoopCtx, acc: &mut DiGrad) {
        let t = &p.terms;
        let b_i = m.b_over_rho[p.i] * t.rho_i;
        let b_j = m.b_over_rho[p.j] * t.rho_j;
        let (curl, grad) = curl_grad_pair(t, &(b_i - b_j));
        acc.curl_b += curl;
        acc.grad_b += grad;
        acc.stats.add(m, p);
    }

    fn end_gradient(&self, gas: &Gas, m: &mut MhdFields, i: usize, acc: DiGrad, ctx: &LoopCtx) {
        let b_i = m.b_over_rho[i] * gas.rho[i];
        m.curl_b[i] = acc.curl_b;
        m.grad_b[i] = acc.grad_b;
        acc.stats.finish(gas, m, i, &b_i, self.kernel_w0, ctx);
        m.alpha_ar[i] = R::switch(&self.params, gas.h[i], &acc.grad_b, b_i.norm());
    }

    #[inline(always)]
    fn force_pair(&self, gas: &Gas, m: &MhdFields, p: &MhdPair, ctx: &LoopCtx, acc: &mut DiForce) {
        let t = &p.terms;
        let (i, j) = (p.i, p.j);
        let mu0 = ctx.mu_0;
        let b_i = m.b_over_rho[i] * t.rho_i;
        let b_j = m.b_over_rho[j] * t.rho_j;
        let gi = t.g_i();
        let bdi = b_i.dot(&t.dx);

        // ∇·B with the run's operator, and the symmetric one for the tensile correction.
        acc.div_b += D::div_b(t, &b_i, &b_j);
        acc.div_b_sym_over_rho += div_b_symmetric_over_rho(t, &b_i, &b_j);

        // Maxwell stress, thesis eq. 2.24: −m_j (M_i g_i + M_j g_j)·x_ij.
        acc.a_maxwell += maxwell_stress_pair(t, &b_i, &b_j, mu0);

        // Induction, thesis eq. 2.25: −m_j g_i (B_i·x_ij) v_ij.
        acc.db_induction -= p.dv * (t.m_j * gi * bdi);

        // Cleaning: ψ = (ψ/c_h) c_h with c_h = ½ v_sig.
        if C::ENABLED {
            let psi_i = m.psi_over_ch[i] * 0.5 * gas.v_sig[i];
            let psi_j = m.psi_over_ch[j] * 0.5 * gas.v_sig[j];
            acc.grad_psi_over_rho += D::grad_psi_over_rho(t, psi_i, psi_j);
        }

        // Resistivity: artificial (R) and physical η, one symmetric coefficient.
        let db = b_i - b_j;
        let mut k = 0.0;
        if R::ARTIFICIAL {
            let ka = R::pair_coefficient(&self.params, m, p, &b_i, &b_j, ctx);
            acc.du_artificial += resistive_heating(ka, t.m_j, &db, mu0);
            k += ka;
        }
        if self.params.resistive_eta > 0.0 {
            k += physical_coefficient(self.params.resistive_eta, t);
        }
        if k != 0.0 {
            let (d, du) = resistive_pair(k, t.m_j, &db, mu0);
            acc.db_resistive += d;
            acc.du_resistive += du;
        }
    }

    fn end_force(&self, gas: &Gas, m: &mut MhdFields, i: usize, acc: DiForce, ctx: &LoopCtx) -> (Vec3, f64) {
        let prm = &self.params;
        let rho = gas.rho[i];
        let b_i = m.b_over_rho[i] * rho;
        m.div_b[i] = acc.div_b;

        let a_mag = magnetic_acceleration(prm, m.beta_rms[i], gas.pressure[i], &b_i, acc.a_maxwell, acc.div_b_sym_over_rho, ctx.mu_0);
        m.f_mag[i] = a_mag;

        let hubble = m.b_over_rho[i] * (ctx.a * ctx.a * ctx.hubble * (1.5 * ctx.gamma - 2.0));
        m.db_over_rho_dt[i] = acc.db_induction - acc.grad_psi_over_rho + acc.db_resistive + hubble;
        m.dpsi_over_ch_dt[i] = C::dpsi_over_ch_dt(prm, m.psi_over_ch[i], 0.5 * gas.v_sig[i], acc.div_b, gas.div_v[i], gas.h[i], ctx);
        m.du_dt_ar[i] = acc.du_artificial;
        (a_mag, acc.du_resistive)
    }

    /// min(resistive C a²h²/η, ΔB/ρ limiter, Δψ limiter), physical Δt (notes §1.6 items 2–4).
    fn timestep(&self, gas: &Gas, m: &MhdFields, i: usize, ctx: &LoopCtx) -> f64 {
        let prm = &self.params;
        let a2 = ctx.a * ctx.a;
        let mut dt = f64::INFINITY;
        if prm.resistive_eta > 0.0 {
            let h = gas.h[i];
            dt = dt.min(ctx.cfl * a2 * h * h / prm.resistive_eta);
        }
        if let Some(f) = prm.max_rel_change_b_over_rho {
            let (x, d) = (m.b_over_rho[i].norm(), m.db_over_rho_dt[i].norm());
            if x > 0.0 && d > 0.0 {
                dt = dt.min(f * a2 * x / d);
            }
        }
        if let Some(f) = prm.max_rel_change_psi_over_ch {
            let (x, d) = (m.psi_over_ch[i].abs(), m.dpsi_over_ch_dt[i].abs());
            // Only where ψ is dynamically significant, |ψ/c_h| > R |B| (R_ePsi_to_eB; unset = 0).
            let b = (m.b_over_rho[i] * gas.rho[i]).norm();
            if x > 0.0 && d > 0.0 && x > prm.r_epsi_to_eb.unwrap_or(0.0) * b {
                dt = dt.min(f * a2 * x / d);
            }
        }
        dt
    }

    #[inline(always)]
    fn drift(&self, m: &mut MhdFields, i: usize, dt_therm: f64) {
        m.b_over_rho[i] += m.db_over_rho_dt[i] * dt_therm;
        if C::ENABLED {
            m.psi_over_ch[i] += m.dpsi_over_ch_dt[i] * dt_therm;
        }
    }

    #[inline(always)]
    fn kick(&self, m: &mut MhdFields, i: usize, dt_therm: f64) {
        m.b_over_rho_full[i] += m.db_over_rho_dt[i] * dt_therm;
        if C::ENABLED {
            m.psi_over_ch_full[i] += m.dpsi_over_ch_dt[i] * dt_therm;
        }
    }

    #[inline(always)]
    fn reset_predicted(&self, m: &mut MhdFields, i: usize) {
        m.b_over_rho[i] = m.b_over_rho_full[i];
        m.psi_over_ch[i] = m.psi_over_ch_full[i];
    }
}

/// Expands `$body` with `$S` bound to the `DirectInduction` type named by the three
/// `Schemes:` strings (`divergence_operator`, `cleaning`, `resistivity`; registry names), or
/// evaluates `$otherwise` for an unknown combination. Like `spmhd_core::with_kernel!`, this
/// resolves the run's choice once into a monomorphised driver:
///
/// ```ignore
/// spmhd_physics::with_direct_induction!(op.as_str(), clean.as_str(), res.as_str(), S => {
///     run::<K, S>(S::new::<K>(&mhd_params))
/// }, else return Err(...))
/// ```
#[macro_export]
macro_rules! with_direct_induction {
    ($op:expr, $clean:expr, $res:expr, $S:ident => $body:expr, else $otherwise:expr) => {
        match ($op, $clean, $res) {
            ("symmetric", "none", "none") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::Symmetric, $crate::mhd::dedner::NoCleaning, $crate::mhd::resistivity::NoResistivity>;
                $body
            }
            ("symmetric", "none", "price2018") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::Symmetric, $crate::mhd::dedner::NoCleaning, $crate::mhd::resistivity::Price2018>;
                $body
            }
            ("symmetric", "none", "hopkins2016") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::Symmetric, $crate::mhd::dedner::NoCleaning, $crate::mhd::resistivity::Hopkins2016>;
                $body
            }
            ("symmetric", "dedner", "none") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::Symmetric, $crate::mhd::dedner::Dedner, $crate::mhd::resistivity::NoResistivity>;
                $body
            }
            ("symmetric", "dedner", "price2018") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::Symmetric, $crate::mhd::dedner::Dedner, $crate::mhd::resistivity::Price2018>;
                $body
            }
            ("symmetric", "dedner", "hopkins2016") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::Symmetric, $crate::mhd::dedner::Dedner, $crate::mhd::resistivity::Hopkins2016>;
                $body
            }
            ("anti-symmetric", "none", "none") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::AntiSymmetric, $crate::mhd::dedner::NoCleaning, $crate::mhd::resistivity::NoResistivity>;
                $body
            }
            ("anti-symmetric", "none", "price2018") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::AntiSymmetric, $crate::mhd::dedner::NoCleaning, $crate::mhd::resistivity::Price2018>;
                $body
            }
            ("anti-symmetric", "none", "hopkins2016") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::AntiSymmetric, $crate::mhd::dedner::NoCleaning, $crate::mhd::resistivity::Hopkins2016>;
                $body
            }
            ("anti-symmetric", "dedner", "none") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::AntiSymmetric, $crate::mhd::dedner::Dedner, $crate::mhd::resistivity::NoResistivity>;
                $body
            }
            ("anti-symmetric", "dedner", "price2018") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::AntiSymmetric, $crate::mhd::dedner::Dedner, $crate::mhd::resistivity::Price2018>;
                $body
            }
            ("anti-symmetric", "dedner", "hopkins2016") => {
                type $S = $crate::mhd::direct_induction::DirectInduction<$crate::mhd::operators::AntiSymmetric, $crate::mhd::dedner::Dedner, $crate::mhd::resistivity::Hopkins2016>;
                $body
            }
            _ => $otherwise,
        }
    };
}

#[cfg(feature = "mhd-direct-induction")]
inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::MhdScheme,
        name: "direct-induction",
        feature: "mhd-direct-induction",
        krate: "spmhd-physics",
        summary: "direct induction of B/ρ with Børve tensile correction, artificial resistivity and Dedner cleaning (Price et al. 2018)",
        section: Some("MHD"),
        factory: spmhd_core::registry::Factory::Static,
    }
}
