//! Vector-potential SPMHD (Stasyszyn & Elstner 2015, J. Comput. Phys. 282, 148 — "SE15"; SWIFT
//! `VPotential`, swift-mhd-notes §1.10): evolves the comoving vector potential A and a gauge
//! scalar G (SWIFT `Gau`) instead of B/ρ, and obtains B = ∇×A by SPH in the gradient loop, so
//! that the discrete field is the curl of a potential at every step. The momentum equation is
//! the direct-induction one (Maxwell stress, Børve tensile correction, fast magnetosonic signal
//! speed: shared helpers of `direct_induction.rs`), as in SE15 §2 and SWIFT (Price 2010's
//! "hybrid" approach: A-evolution with the standard B-force).
//!
//! # Variables and a-factors (notes §1.3, §1.4, §6)
//!
//! B_c = a^{3γ/2} B_phys (SWIFT's comoving field) and ∇_c = a ∇_phys give
//! **A_c = a^{3γ/2−1} A_phys** (SWIFT `mhd_convert_quantities` multiplies IC potentials by
//! a^{−mhd_comoving_factor−1}); rates are per dt_therm = ∫dt/a² ("τ"), velocities v = a²ẋ.
//! In these variables the comoving direct-induction equation (notes §1.4: d(B/ρ)/dτ =
//! induction + a²H(3γ/2 − 2) B/ρ) is the curl of
//!
//! ∂A/∂τ = v × B − ∇φ + a²H(3γ/2 − 2) A,
//!
//! the uncurled induction equation (SE15 eq. for ∂A/∂t with E = −v×B + ηJ) with the comoving
//! Hubble term of SWIFT's `mhd_end_force` (−(2 + mhd_comoving_factor) a²H A).
//!
//! # Gauge (SWIFT VPotential "normal gauge" + SE15's Coulomb-gauge driving)
//!
//! Along a particle path, with φ = a² G,
//!
//! dA_i/dτ = v_i × B_ext + (∇A)_iᵀ v_i − a² (∇G)_i + a²H(3γ/2 − 2) A_i,
//!
//! i.e. v×B + (v·∇)A = (∇A)ᵀv (the identity ∇(v·A) = (∇A)ᵀv + (∇v)ᵀA, v held at i), exactly
//! SWIFT's active "normal gauge" source −(A_i − A_j)·v_i plus a²(G_i − G_j) under the kernel
//! gradient (`runner_iact_mhd_force`; SWIFT's extra −a²H (A_i − A_j)·x_i term depends on the
//! coordinate origin — it is a gradient, i.e. a gauge term, and is not translation invariant in
//! a periodic box, so it is left out). G is driven towards the Coulomb gauge ∇·A = 0 that SE15
//! evolve in, by a damped wave equation of the Dedner type (SWIFT `mhd_get_dGau_dt`):
//!
//! dG_i/dτ = − C_hyp a_c² c_h² (∇·A)_i − C_par a a_c c_h G_i / h_i,
//!
//! c_h = ½ v_sig,i (comoving), a_c = a^{−3(γ−1)/2}. Together with the −a²∇G term this is a
//! wave in ∇·A with speed √C_hyp a a_c c_h in (x_c, τ), i.e. √C_hyp c_h in physical units (the
//! Dedner cleaning speed), damped at the Dedner parabolic rate C_par c_h/h. C_hyp =
//! `MHD:hyperbolic_dedner`, C_par = `MHD:parabolic_dedner` (SWIFT hard-codes its own numbers
//! here; this scheme reuses the Dedner keys, which play the same role for ∇·A). The gauge is
//! selected by `Schemes:cleaning`: `dedner` drives G as above, `none` keeps G = 0 (the pure
//! normal gauge). In the continuum the gauge has no effect on B.
//!
//! B_ext is the volume-weighted mean field of the initial conditions. The curl of a periodic A
//! has zero mean, so in a periodic box a uniform field (the Alfvén wave's B∥, the thesis'
//! constant cosmological field) cannot come from A; it is carried separately, scaled with the
//! Hubble term (B_ext,c ∝ a^{3γ/2−2}: flux freezing of a uniform field), and its induction
//! v × B_ext enters dA/dτ. Supplied potentials must describe B − B_ext (every built-in scene
//! does; the periodic-box convention).
//!
//! # Discrete operators (all difference form, grad-h factors f_i; `direct_induction::curl_grad_pair`)
//!
//! * gradient loop: B_i = B_ext + (1/ρ_i) Σ_j m_j f_i W'_i/r (A_i − A_j) × x_ij (the SPH curl
//!   of SE15 §2 / SWIFT `runner_iact_mhd_density`), (∇A)_i[k][l] = −(1/ρ_i) Σ_j m_j f_i W'_i/r
//!   (A_i − A_j)_k x_ij,l, (∇·A)_i = tr(∇A)_i, −(∇G)_i = (1/ρ_i) Σ_j m_j f_i W'_i/r (G_i − G_j) x_ij,
//!   the neighbour-RMS β and ⟨1⟩, ⟨∇1⟩ (`NgbStats`); dA/dτ (ideal + gauge) and dG/dτ at its end;
//! * force loop: the Maxwell stress (thesis eq. 2.24) and the tensile correction (eqs.
//!   2.36–2.37) on the B of the gradient loop (or its smoothed B̄, eq. S below), ∇·B with the `Schemes:divergence_operator`
//!   (diagnostic: B = ∇×A is solenoidal only to discretisation error, SPH ∇·∇× ≠ 0), ∇×B and
//!   ∇B (diagnostics, and the Hopkins switch α_AR,i = min(α_max, h‖∇B‖/|B|), used from the
//!   next force loop on — one step lag, since the gradient loop has no B of its neighbours
//!   yet), and dissipation on A: every resistive pair coefficient K_ij of `resistivity.rs`
//!   (artificial: `Schemes:resistivity`; physical: `MHD:resistive_eta`) diffuses A,
//!   dA_i/dτ += ρ_i Σ_j m_j K_ij (A_i − A_j) ≈ η∇²A = −η∇×B + η∇(∇·A) (the uncurled resistive
//!   term of SE15, up to a gauge gradient), with the Joule/artificial heating of the same
//!   pair, −½ m_j K_ij |B_i − B_j|²/μ0, as in direct induction (SWIFT VPotential diffuses A
//!   with its Brookshaw Laplacian, `mhd_iact.h` "DISSIPATION").
//!
//! # Storage in `MhdFields` (one field of its own, the rest shared with direct induction)
//!
//! `a_vec` holds 2N vectors, predicted A in `[0, N)` and the kicked ("full") A in `[N, 2N)`;
//! `b_over_rho` holds B/ρ = (B_ext + ∇×A)/ρ from the last gradient loop, smoothed (B̄/ρ, eq. S)
//! with `MHD:vp_smooth_b: true` (so snapshots, statistics and the signal speed read B as
//! for direct induction); `b_raw_over_rho` holds the unsmoothed (B_ext + ∇×A)/ρ the smoothing
//! pass reads (empty without smoothing); `b_over_rho_full` holds
//! B_ext,c/a^{3γ/2−2} (the same for every particle; per particle so that it survives
//! restarts); `db_over_rho_dt` holds dA/dτ; `psi_over_ch`, `psi_over_ch_full` and
//! `dpsi_over_ch_dt` hold G, its full value and dG/dτ.
//!
//! # Smoothing of B before the force (`MHD:vp_smooth_b`, default off)
//!
//! As SE15 and SWIFT VPotential (`BSmooth`, normalised by `Q0` = Σ m W, with the self term;
//! the smoothed field replaces the predicted B at the end of SWIFT's gradient loop), the curl
//! of the gradient loop is kernel-averaged in an extra neighbour pass before the force
//! (`MhdScheme::NEEDS_SMOOTHING`, the engine's smoothing pass):
//!
//! B̄_i = Σ_j m_j W(r_ij, h_i) B_j / Σ_j m_j W(r_ij, h_i)   (self term j = i included),   (S)
//!
//! with B_j = B_ext + (∇×A)_j the unsmoothed field of the gradient loop (kept in
//! `MhdFields::b_raw_over_rho`, so a B̄ is never smoothed again). The weights m_j W_ij / Σ m W
//! are dimensionless and the same in comoving and physical variables, so (S) holds for the
//! comoving B_c as it stands, with no a-factor; B_ext is uniform and the weights sum to one, so
//! B̄ = B_ext + (∇×A)‾ exactly. On a uniform lattice (S) multiplies a Fourier mode e^{ik·x}
//! by the lattice symbol S(k) = Σ_y W(|y|) cos(k·y)/Σ_y W(|y|) (sum over the lattice offsets,
//! y = 0 included), the discrete form of the kernel's Fourier transform Ŵ(k) (`tests.rs`). A
//! mode resolved by λ/h_c particles per wavelength is damped by 1 − S ≈ k²σ²/2 (σ² the
//! kernel's second moment per axis): the scheme's B is smoothed twice over (curl, then S)
//! against direct induction's once.
//!
//! B̄ replaces B everywhere after the pass (`b_over_rho` = B̄/ρ): the Maxwell stress (thesis
//! eq. 2.24) and the tensile correction (eqs. 2.36–2.37; its B_i and ∇·B are both of B̄, so the
//! correction removes the monopole force of the field the stress is made of), ∇·B, ∇×B, ∇B and
//! the Hopkins switch, the resistive heating −½ m_j K |B̄_i − B̄_j|²/μ0, the fast magnetosonic
//! signal speed (from the next step's c_ms on, which is computed before the gradient loop),
//! statistics and snapshots. It does **not** enter dA/dτ: in the normal gauge the induction is
//! v × B_ext + (∇A)ᵀv (above), with no B of the particles, and the resistive dA/dτ diffuses A
//! itself. The neighbour-RMS β of the tensile taper, finished in the gradient loop, uses the
//! unsmoothed B_i with the neighbours' last B̄_j.
//!
//! Individual time steps: the pass runs over the active particles after all their gradient
//! loops (their B_j are fresh, an inactive neighbour's is that of its last gradient loop), and
//! an inactive particle keeps the B̄ of its own last step — the same staleness as its B without
//! smoothing. `MHD:vp_smooth_b: false` (the default) skips the pass (B̄ = B).
//!
//! Measured (docs/validation-vp.md, same ICs, smoothing on vs off): it costs one more gather
//! loop (+18 % CPU on the 12³ TreePM pancake) and, on every test run, it makes B less
//! accurate, not more — Alfvén wave res 8 L1(B⊥) 6.49e-2 vs 4.80e-2; Zel'dovich pancake
//! L1(B_y) 0.446/0.382 vs 0.345/0.260 at 12³/16³ (there the flow is kinematic, so the
//! difference is the second kernel average of the reported field); Orszag–Tang res 24
//! ΔE/E(t = 1) −3.1e-2 vs −1.6e-2 and a mean h|∇·B̄|/|B̄| of 0.108 at its worst, above
//! Phantom's abort limit 0.1. Hence off by default, although SWIFT always smooths.
//!
//! Left out: SWIFT's Q0 renormalisation of the tensile term (the shared direct-induction
//! correction is used instead).

use super::direct_induction::{curl_grad_pair, fast_magnetosonic_speed, magnetic_acceleration, maxwell_stress_pair, MhdParams, NgbStats};
use super::operators::{div_b_symmetric_over_rho, AntiSymmetric, Symmetric};
use super::resistivity::{physical_coefficient, resistive_heating, resistive_pair, Hopkins2016, Price2018, ResistivityForm};
use super::scheme::{LoopCtx, MhdPair, MhdScheme, SmoothPair};
use spmhd_core::config::Mhd;
use spmhd_core::kernel::Kernel;
use spmhd_core::particles::{Gas, Mat3, MhdFields, Vec3};
use spmhd_core::traits::DivergenceOperator;

#[cfg(test)]
mod tests;

/// Artificial resistivity on A, chosen at run time (one monomorphised scheme type; the forms
/// and switches are those of `resistivity.rs`).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum VpResistivity {
    None,
    Price2018,
    Hopkins2016,
}

impl VpResistivity {
    /// From a `Schemes:resistivity` name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "none" => Some(Self::None),
            "price2018" => Some(Self::Price2018),
            "hopkins2016" => Some(Self::Hopkins2016),
            _ => None,
        }
    }
    #[inline(always)]
    fn switch(self, prm: &MhdParams, h: f64, grad_b: &Mat3, b_abs: f64) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Price2018 => Price2018::switch(prm, h, grad_b, b_abs),
            Self::Hopkins2016 => Hopkins2016::switch(prm, h, grad_b, b_abs),
        }
    }
    #[inline(always)]
    fn pair_coefficient(self, prm: &MhdParams, m: &MhdFields, p: &MhdPair, b_i: &Vec3, b_j: &Vec3, ctx: &LoopCtx) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Price2018 => Price2018::pair_coefficient(prm, m, p, b_i, b_j, ctx),
            Self::Hopkins2016 => Hopkins2016::pair_coefficient(prm, m, p, b_i, b_j, ctx),
        }
    }
}

/// The operator of the reported ∇·B (`Schemes:divergence_operator`).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum VpDivergence {
    Symmetric,
    AntiSymmetric,
}

/// Vector-potential SPMHD (see the module docs). Build it with [`VectorPotential::new`].
#[derive(Copy, Clone, Debug)]
pub struct VectorPotential {
    pub params: MhdParams,
    /// h³ W(0, h) of the run's kernel, for the self term of ⟨1⟩.
    pub kernel_w0: f64,
    pub resistivity: VpResistivity,
    pub divergence: VpDivergence,
    /// Drive the gauge scalar towards the Coulomb gauge (`Schemes:cleaning: dedner`).
    pub gauge_driving: bool,
    /// Wavenumber of a Beltrami initial field (∇×B = kB ⇒ A = B/k), used when the initial
    /// conditions carry no vector potential.
    pub beltrami_k: Option<f64>,
    /// Smooth B before the force (`MHD:vp_smooth_b`, module docs eq. S).
    pub smooth_b: bool,
}

impl VectorPotential {
    /// The scheme for the run's `MHD:` parameters, kernel `K` and the `Schemes:` names of the
    /// divergence operator, cleaning (gauge) and resistivity.
    pub fn new<K: Kernel>(params: &Mhd, divergence_operator: &str, cleaning: &str, resistivity: &str) -> Result<Self, String> {
        let divergence = match divergence_operator {
            "symmetric" => VpDivergence::Symmetric,
            "anti-symmetric" => VpDivergence::AntiSymmetric,
            other => return Err(format!("Schemes:divergence_operator `{other}` (symmetric or anti-symmetric)")),
        };
        let gauge_driving = match cleaning {
            "dedner" => true,
            "none" => false,
            other => return Err(format!("Schemes:cleaning `{other}` (dedner: Coulomb-gauge driving of the gauge scalar, none: fixed gauge)")),
        };
        let resistivity = VpResistivity::from_name(resistivity).ok_or_else(|| format!("Schemes:resistivity `{resistivity}` (none, price2018 or hopkins2016)"))?;
        Ok(Self::from_params(params.into(), K::w0_3(1.0), divergence, gauge_driving, resistivity).with_smoothing(params.vp_smooth_b))
    }

    /// From already converted parameters and h³W(0,h) of the kernel (B smoothing off, the
    /// `MHD:vp_smooth_b` default).
    pub fn from_params(params: MhdParams, kernel_w0: f64, divergence: VpDivergence, gauge_driving: bool, resistivity: VpResistivity) -> Self {
        Self { params, kernel_w0, resistivity, divergence, gauge_driving, beltrami_k: None, smooth_b: false }
    }

    /// Switches the smoothing of B before the force (module docs eq. S) on or off.
    pub fn with_smoothing(mut self, on: bool) -> Self {
        self.smooth_b = on;
        self
    }

    /// Initial A = (B − B_ext)/k for a Beltrami field ∇×B = kB (thesis §3, eq. 3.1), when the
    /// initial conditions carry no `MagneticVectorPotentials`.
    pub fn with_beltrami_k(mut self, k: f64) -> Self {
        self.beltrami_k = Some(k);
        self
    }

    /// B_ext,c at the current scale factor.
    #[inline]
    fn external_field(m: &MhdFields, i: usize, ctx: &LoopCtx) -> Vec3 {
        let f = if ctx.a == 1.0 { 1.0 } else { ctx.a.powf(1.5 * ctx.gamma - 2.0) };
        m.b_over_rho_full[i] * f
    }

    /// dG/dτ of the Coulomb-gauge driver (module docs).
    #[inline]
    pub fn gauge_rate(&self, div_a: f64, gauge: f64, c_h: f64, h: f64, ctx: &LoopCtx) -> f64 {
        if !self.gauge_driving {
            return 0.0;
        }
        let ac = ctx.a_factor_sound_speed;
        -self.params.hyperbolic_dedner * ac * ac * c_h * c_h * div_a - self.params.parabolic_dedner * ctx.a * ac * c_h * gauge / h
    }
}

/// Gradient-loop accumulator of one particle.
#[derive(Copy, Clone, Debug, Default)]
pub struct VpGrad {
    /// (∇×A)_i.
    pub curl_a: Vec3,
    /// (∇A)_i[k][l] = ∂_l A_k.
    pub grad_a: Mat3,
    /// −(∇G)_i.
    pub minus_grad_gauge: Vec3,
    pub stats: NgbStats,
}

/// Smoothing-pass accumulator of one particle: Σ m_j W_ij B_j and Σ m_j W_ij (eq. S).
#[derive(Copy, Clone, Debug, Default)]
pub struct VpSmooth {
    pub mwb: Vec3,
    pub mw: f64,
}

/// Force-loop accumulator of one particle.
#[derive(Copy, Clone, Debug, Default)]
pub struct VpForce {
    pub div_b: f64,
    pub div_b_sym_over_rho: f64,
    pub a_maxwell: Vec3,
    pub curl_b: Vec3,
    pub grad_b: Mat3,
    /// Resistive (artificial + physical) part of dA/dτ and the matching heating.
    pub da_resistive: Vec3,
    pub du_resistive: f64,
    pub du_artificial: f64,
}

impl MhdScheme for VectorPotential {
    const ACTIVE: bool = true;
    const NAME: &'static str = "vector-potential";
    const NEEDS_SMOOTHING: bool = true;
    type Grad = VpGrad;
    type Force = VpForce;
    type Smooth = VpSmooth;

    /// B_ext = Σ V_i B_i / Σ V_i (V = m/ρ after the first density loop); A from, in order:
    /// `a_vec` as supplied (scene or IC `MagneticVectorPotentials`, comoving A_c, describing
    /// B − B_ext), A = (B − B_ext)/k for a Beltrami field ([`VectorPotential::with_beltrami_k`]),
    /// or A = 0 if B is uniform. B/ρ is set from the scene's B (signal speeds of the first
    /// step); the gradient loop replaces it by (B_ext + ∇×A)/ρ.
    ///
    /// # Panics
    /// If none of the three applies (a non-uniform field without a potential): there is no
    /// local inversion of B = ∇×A.
    fn init_from_b(&self, gas: &Gas, m: &mut MhdFields, b_c: &[Vec3], ctx: &LoopCtx) {
        let n = gas.len();
        let (mut vb, mut vol) = (Vec3::zeros(), 0.0);
        for i in 0..n {
            let v = gas.mass[i] / gas.rho[i];
            vb += b_c[i] * v;
            vol += v;
        }
        let b_ext = if vol > 0.0 { vb / vol } else { Vec3::zeros() };
        if m.a_vec.len() != n && m.a_vec.len() != 2 * n {
            let scale = b_c.iter().map(|b| b.amax()).fold(0.0, f64::max);
            let uniform = b_c.iter().all(|b| (b - b_ext).amax() <= 1e-12 * scale);
            m.a_vec = if let Some(k) = self.beltrami_k {
                b_c.iter().map(|b| (b - b_ext) / k).collect()
            } else if uniform {
                vec![Vec3::zeros(); n]
            } else {
                panic!(
                    "Schemes:mhd: vector-potential needs the initial vector potential: give PartType0/MagneticVectorPotentials \
                     in the initial conditions (comoving A of B minus its mean), or a Beltrami or uniform field"
                );
            };
        }
        m.a_vec.truncate(n);
        let full = m.a_vec.clone();
        m.a_vec.extend(full);
        let to_ref = if ctx.a == 1.0 { 1.0 } else { ctx.a.powf(-(1.5 * ctx.gamma - 2.0)) };
        for i in 0..n {
            m.b_over_rho[i] = b_c[i] / gas.rho[i];
            m.b_over_rho_full[i] = b_ext * to_ref;
            m.psi_over_ch_full[i] = m.psi_over_ch[i];
        }
    }

    #[inline(always)]
    fn fast_speed(&self, gas: &Gas, m: &MhdFields, i: usize, ctx: &LoopCtx) -> f64 {
        fast_magnetosonic_speed(gas, m, i, ctx)
    }

    #[inline(always)]
    fn gradient_pair(&self, _: &Gas, m: &MhdFields, p: &MhdPair, _: &LoopCtx, acc: &mut VpGrad) {
        let t = &p.terms;
        if m.a_vec.is_empty() {
            // No initial field at all (`init_from_b` not called): A ≡ 0, allocated below.
            return;
        }
        let (curl, grad) = curl_grad_pair(t, &(m.a_vec[p.i] - m.a_vec[p.j]));
        acc.curl_a += curl;
        acc.grad_a += grad;
        if self.gauge_driving {
            acc.minus_grad_gauge += t.dx * (t.m_j * t.fwi_r * t.inv_rho_i * (m.psi_over_ch[p.i] - m.psi_over_ch[p.j]));
        }
        // β of the neighbour from its last B (`MhdFields::plasma_beta`, filled before this loop;
        // its own gradient loop runs concurrently).
        acc.stats.add(m, p);
    }

    fn end_gradient(&self, gas: &Gas, m: &mut MhdFields, i: usize, acc: VpGrad, ctx: &LoopCtx) {
        if m.a_vec.is_empty() {
            m.a_vec = vec![Vec3::zeros(); 2 * gas.len()];
        }
        let b_ext = Self::external_field(m, i, ctx);
        let b_i = b_ext + acc.curl_a;
        m.b_over_rho[i] = b_i / gas.rho[i];
        if self.smooth_b {
            if m.b_raw_over_rho.len() != gas.len() {
                // First gradient loop (or a restart without it): B̄ stands in for the inactive.
                m.b_raw_over_rho = m.b_over_rho.clone();
            }
            m.b_raw_over_rho[i] = m.b_over_rho[i];
        }
        acc.stats.finish(gas, m, i, &b_i, self.kernel_w0, ctx);
        let a2 = ctx.a * ctx.a;
        let v = gas.v[i];
        let hubble = a2 * ctx.hubble * (1.5 * ctx.gamma - 2.0);
        m.db_over_rho_dt[i] = v.cross(&b_ext) + acc.grad_a.transpose() * v + acc.minus_grad_gauge * a2 + m.a_vec[i] * hubble;
        m.dpsi_over_ch_dt[i] = self.gauge_rate(acc.grad_a.trace(), m.psi_over_ch[i], 0.5 * gas.v_sig[i], gas.h[i], ctx);
    }

    #[inline(always)]
    fn smoothing_on(&self) -> bool {
        self.smooth_b
    }

    /// m_j W_ij B_j of eq. S, with the unsmoothed B_j of the last gradient loop.
    #[inline(always)]
    fn smooth_pair(&self, gas: &Gas, m: &MhdFields, p: &SmoothPair, acc: &mut VpSmooth) {
        let mw = p.m_j * p.w_i;
        acc.mwb += m.b_raw_over_rho[p.j] * (gas.rho[p.j] * mw);
        acc.mw += mw;
    }

    /// B̄_i/ρ_i of eq. S into `b_over_rho`.
    fn end_smooth(&self, gas: &Gas, m: &mut MhdFields, i: usize, acc: VpSmooth, _ctx: &LoopCtx) {
        if acc.mw > 0.0 {
            m.b_over_rho[i] = acc.mwb / (acc.mw * gas.rho[i]);
        }
    }

    #[inline(always)]
    fn force_pair(&self, _gas: &Gas, m: &MhdFields, p: &MhdPair, ctx: &LoopCtx, acc: &mut VpForce) {
        let t = &p.terms;
        let (i, j) = (p.i, p.j);
        let mu0 = ctx.mu_0;
        let b_i = m.b_over_rho[i] * t.rho_i;
        let b_j = m.b_over_rho[j] * t.rho_j;
        acc.div_b += match self.divergence {
            VpDivergence::Symmetric => Symmetric::div_b(t, &b_i, &b_j),
            VpDivergence::AntiSymmetric => AntiSymmetric::div_b(t, &b_i, &b_j),
        };
        acc.div_b_sym_over_rho += div_b_symmetric_over_rho(t, &b_i, &b_j);
        acc.a_maxwell += maxwell_stress_pair(t, &b_i, &b_j, mu0);
        let db = b_i - b_j;
        let (curl, grad) = curl_grad_pair(t, &db);
        acc.curl_b += curl;
        acc.grad_b += grad;

        let mut k = 0.0;
        if self.resistivity != VpResistivity::None {
            let ka = self.resistivity.pair_coefficient(&self.params, m, p, &b_i, &b_j, ctx);
            acc.du_artificial += resistive_heating(ka, t.m_j, &db, mu0);
            k += ka;
        }
        if self.params.resistive_eta > 0.0 {
            k += physical_coefficient(self.params.resistive_eta, t);
        }
        if k != 0.0 {
            // dA_i/dτ += ρ_i m_j K (A_i − A_j); heating of the B dissipation it implies, in the
            // direct-induction pair form −½ m_j K |B_i − B_j|²/μ0.
            let (da, _) = resistive_pair(k, t.m_j, &(m.a_vec[i] - m.a_vec[j]), mu0);
            let (_, du) = resistive_pair(k, t.m_j, &db, mu0);
            acc.da_resistive += da * t.rho_i;
            acc.du_resistive += du;
        }
    }

    fn end_force(&self, gas: &Gas, m: &mut MhdFields, i: usize, acc: VpForce, ctx: &LoopCtx) -> (Vec3, f64) {
        let prm = &self.params;
        let b_i = m.b_over_rho[i] * gas.rho[i];
        m.div_b[i] = acc.div_b;
        m.curl_b[i] = acc.curl_b;
        m.grad_b[i] = acc.grad_b;
        m.alpha_ar[i] = self.resistivity.switch(prm, gas.h[i], &acc.grad_b, b_i.norm());
        let a_mag = magnetic_acceleration(prm, m.beta_rms[i], gas.pressure[i], &b_i, acc.a_maxwell, acc.div_b_sym_over_rho, ctx.mu_0);
        m.f_mag[i] = a_mag;
        m.db_over_rho_dt[i] += acc.da_resistive;
        m.du_dt_ar[i] = acc.du_artificial;
        (a_mag, acc.du_resistive)
    }

    /// Resistive limit C a²h²/η (physical Δt, notes §1.6 item 4); A and G have no relative-
    /// change limiter (A passes through zero; the gauge wave is slower than v_sig).
    fn timestep(&self, gas: &Gas, _m: &MhdFields, i: usize, ctx: &LoopCtx) -> f64 {
        let eta = self.params.resistive_eta;
        if eta > 0.0 {
            let h = gas.h[i];
            ctx.cfl * ctx.a * ctx.a * h * h / eta
        } else {
            f64::INFINITY
        }
    }

    #[inline(always)]
    fn drift(&self, m: &mut MhdFields, i: usize, dt_therm: f64) {
        m.a_vec[i] += m.db_over_rho_dt[i] * dt_therm;
        if self.gauge_driving {
            m.psi_over_ch[i] += m.dpsi_over_ch_dt[i] * dt_therm;
        }
    }

    #[inline(always)]
    fn kick(&self, m: &mut MhdFields, i: usize, dt_therm: f64) {
        let n = m.div_b.len();
        m.a_vec[n + i] += m.db_over_rho_dt[i] * dt_therm;
        if self.gauge_driving {
            m.psi_over_ch_full[i] += m.dpsi_over_ch_dt[i] * dt_therm;
        }
    }

    #[inline(always)]
    fn reset_predicted(&self, m: &mut MhdFields, i: usize) {
        let n = m.div_b.len();
        m.a_vec[i] = m.a_vec[n + i];
        m.psi_over_ch[i] = m.psi_over_ch_full[i];
    }
}

#[cfg(feature = "mhd-vector-potential")]
inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::MhdScheme,
        name: "vector-potential",
        feature: "mhd-vector-potential",
        krate: "spmhd-physics",
        summary: "vector potential A with B = ∇×A, Coulomb-gauge-driven gauge scalar, direct-induction Maxwell stress and tensile correction (Stasyszyn & Elstner 2015; SWIFT VPotential)",
        section: Some("MHD"),
        factory: spmhd_core::registry::Factory::Static,
    }
}
