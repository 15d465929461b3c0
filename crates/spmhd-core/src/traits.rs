//! The pluggable physics interfaces of the design card.
//!
//! Per-pair interfaces (`DivergenceOperator`, `CleaningScheme`, `Resistivity`, and
//! [`crate::kernel::Kernel`]) are used as generic parameters of the neighbour loops: the run's
//! config picks the implementation once and the engine calls a monomorphised driver, so no
//! virtual call happens per pair. Per-particle subgrid interfaces (`Cooling`, `StarFormation`,
//! `Feedback`) are trait objects built from the registry, so third-party crates can add them
//! with one `inventory::submit!`; they are called once per particle per step, never per pair.

use crate::particles::Vec3;

/// Geometry and kernel data of one interacting pair (i, j), all comoving.
#[derive(Copy, Clone, Debug)]
pub struct PairTerms {
    /// x_i − x_j (minimum image).
    pub dx: Vec3,
    pub r: f64,
    pub m_i: f64,
    pub m_j: f64,
    pub rho_i: f64,
    pub rho_j: f64,
    /// 1/ρ_i and 1/ρ_j: the pair functions multiply by these instead of dividing by ρ (a
    /// division costs several multiplications' throughput, and the loops hoist or
    /// precompute the reciprocals once per particle; docs/performance.md, session 14).
    pub inv_rho_i: f64,
    pub inv_rho_j: f64,
    /// 1/(ρ_i + ρ_j), which the force loop forms for the viscosity anyway and the Hopkins-2016
    /// resistivity reuses. The gradient loop's pair terms do not use it and set it to NaN, so
    /// a use there would show as NaN in every test.
    pub inv_rho_sum: f64,
    /// f_ij W'(r, h_i)/r, the grad-h corrected kernel derivative of i over r.
    pub fwi_r: f64,
    /// f_ji W'(r, h_j)/r.
    pub fwj_r: f64,
}

impl PairTerms {
    /// g_i = f_ij W'_i/(ρ_i² r).
    #[inline(always)]
    pub fn g_i(&self) -> f64 {
        self.fwi_r * (self.inv_rho_i * self.inv_rho_i)
    }
    #[inline(always)]
    pub fn g_j(&self) -> f64 {
        self.fwj_r * (self.inv_rho_j * self.inv_rho_j)
    }
}

/// A discrete ∇·B operator with its conjugate ∇ψ (Tricco & Price 2012): the pair is chosen
/// together so that hyperbolic cleaning conserves energy.
pub trait DivergenceOperator: Copy + Default + Send + Sync + 'static {
    const NAME: &'static str;
    /// Contribution of neighbour j to (∇·B)_i.
    fn div_b(p: &PairTerms, b_i: &Vec3, b_j: &Vec3) -> f64;
    /// Contribution of neighbour j to (∇ψ)_i/ρ_i (the cleaning term of d(B/ρ)_i/dt is minus this).
    fn grad_psi_over_rho(p: &PairTerms, psi_i: f64, psi_j: f64) -> Vec3;
}

/// A divergence-cleaning scheme: the evolution of the cleaning scalar ψ/c_h.
pub trait CleaningScheme: Copy + Default + Send + Sync + 'static {
    const NAME: &'static str;
    /// Whether ψ is evolved at all (`false` removes the cleaning terms from the loops).
    const ENABLED: bool;
}

/// A resistivity form acting on B/ρ and heating the gas.
pub trait Resistivity: Copy + Default + Send + Sync + 'static {
    const NAME: &'static str;
}

/// Local gas state handed to subgrid models, in physical cgs units (the engine converts from
/// its internal comoving units once per particle and step).
#[derive(Copy, Clone, Debug, Default)]
pub struct GasState {
    /// Physical density [g cm⁻³].
    pub rho: f64,
    /// Physical specific internal energy [erg g⁻¹] at the start of the step.
    pub u: f64,
    /// Hydrodynamical du/dt [erg g⁻¹ s⁻¹] (PdV work, viscous and resistive heating), held
    /// constant over the cooling step as SWIFT does (`u_0 = u + du/dt_hydro Δt`).
    pub du_dt_hydro: f64,
    /// Physical pressure [dyn cm⁻²].
    pub pressure: f64,
    /// Metal mass fraction.
    pub metallicity: f64,
    /// Hydrogen mass fraction.
    pub x_h: f64,
    pub redshift: f64,
    /// Physical cosmic mean baryon density Ω_b ρ_crit(z) [g cm⁻³] (0 in a static box: every
    /// over-density criterion is then satisfied).
    pub rho_mean_baryon: f64,
    /// Specific energy of the entropy floor at this density [erg g⁻¹] (0 without a floor).
    pub u_floor: f64,
}

impl GasState {
    /// Hydrogen number density n_H = X_H ρ/m_H [cm⁻³].
    pub fn n_h(&self) -> f64 {
        self.x_h * self.rho / crate::units::cgs::HYDROGEN_MASS
    }
}

/// Radiative cooling and heating.
pub trait Cooling: Send + Sync {
    fn name(&self) -> &'static str;
    /// New physical specific energy after `dt` seconds: the implicit (stiff-stable) solution of
    /// u_new = u + Δt (du/dt_hydro + Λ_net(u_new)/ρ), never below `state.u_floor` nor the
    /// model's own minimum.
    fn cool(&self, state: &GasState, dt: f64) -> f64;
    /// Net radiative du/dt [erg g⁻¹ s⁻¹] at `state.u` (negative for cooling).
    fn du_dt(&self, state: &GasState) -> f64;
    /// Free-electron number density [cm⁻³], where the model knows the ionisation state.
    fn electron_density(&self, _state: &GasState) -> Option<f64> {
        None
    }
    /// Gas temperature [K], where the model knows the ionisation state (otherwise the engine
    /// uses a fixed mean molecular weight).
    fn temperature(&self, _state: &GasState) -> Option<f64> {
        None
    }
    /// Minimal allowed specific energy [erg g⁻¹].
    fn u_floor(&self) -> f64 {
        0.0
    }
    /// One-off specific energy [erg g⁻¹] to add to every gas particle for the global step that
    /// takes the box from redshift `z_old` to `z_new` (EAGLE: hydrogen reionisation, non-zero
    /// only for the step that crosses `EAGLECooling:H_reion_z`). The engine calls it once per
    /// step; models without such an injection keep the default 0.
    fn reionisation_energy(&self, _z_old: f64, _z_new: f64) -> f64 {
        0.0
    }
}

/// An effective equation of state imposed as a minimum energy (EAGLE entropy floor).
pub trait EntropyFloor: Send + Sync {
    fn name(&self) -> &'static str;
    /// Physical specific energy of the floor [erg g⁻¹] at the state's density (0 where no
    /// branch is active).
    fn u_floor(&self, state: &GasState) -> f64;
}

/// Conversion of gas into stars.
pub trait StarFormation: Send + Sync {
    fn name(&self) -> &'static str;
    /// Whether the gas element is star forming (density threshold, over-density, entropy
    /// margin above the floor).
    fn is_star_forming(&self, state: &GasState) -> bool;
    /// Star formation rate [g s⁻¹] of a gas element of mass `mass` [g] (0 if not star forming).
    fn rate(&self, state: &GasState, mass: f64) -> f64;
}

/// A star particle as the feedback model sees it (physical cgs).
#[derive(Copy, Clone, Debug, Default)]
pub struct StarState {
    /// Initial stellar mass [g].
    pub birth_mass: f64,
    /// Metal mass fraction at birth.
    pub metallicity: f64,
    /// Physical density of the parent gas at birth [g cm⁻³].
    pub birth_density: f64,
    pub x_h: f64,
}

/// Stellar feedback: energy and mass return of a simple stellar population.
pub trait Feedback: Send + Sync {
    fn name(&self) -> &'static str;
    /// Energy [erg] to inject for the population between ages `age0` and `age1` [s].
    fn energy(&self, star: &StarState, age0: f64, age1: f64) -> f64;
    /// Specific energy [erg g⁻¹] of one stochastic heating event (EAGLE: Δu for ΔT); `None`
    /// deposits the energy deterministically, kernel-weighted.
    fn heating_delta_u(&self) -> Option<f64> {
        None
    }
    /// Mass and metal mass [g] returned to the gas between ages `age0` and `age1` [s].
    fn mass_return(&self, _star: &StarState, _age0: f64, _age1: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
    /// Energy [erg] to deposit deterministically (kernel-weighted) between ages `age0` and
    /// `age1` [s], in addition to [`Feedback::energy`] (EAGLE: SNIa, whose energy SWIFT's
    /// EAGLE_thermal model injects in every step rather than stochastically). 0 by default.
    fn deterministic_energy(&self, _star: &StarState, _age0: f64, _age1: f64) -> f64 {
        0.0
    }
}
