//! Shared set-up of the engine-level tests with the real EAGLE subgrid models
//! (`eagle_star_formation.rs`, `eagle_feedback_blast.rs`): units, a uniform periodic lattice of
//! gas at a given hydrogen density and temperature, SPHENIX parameters and the model bundle.
#![allow(dead_code)]

use spmhd_core::neighbours::Domain;
use spmhd_core::particles::{Gas, Particles, Vec3};
use spmhd_core::traits::{Cooling, EntropyFloor, Feedback, StarFormation};
use spmhd_core::units::{cgs, UnitSystem};
use spmhd_physics::engine::{FieldOnStarFormation, IntegratorParams, SubgridModels};
use spmhd_physics::hydro::HydroParams;
use spmhd_physics::scene::Scene;

/// Primordial hydrogen mass fraction (EAGLE).
pub const X_H: f64 = 0.752;
pub const GAMMA: f64 = 5.0 / 3.0;
pub const ETA: f64 = 1.2348;

/// 1 kpc, 10¹⁰ M⊙, 1 km/s (time unit 0.978 Gyr).
pub fn units() -> UnitSystem {
    UnitSystem { mass: 1.98841e43, length: 3.08567758149e21, velocity: 1e5, current: 1.0, temperature: 1.0 }
}

/// Internal density of gas with hydrogen number density n_H [cm⁻³] (ρ = n_H m_p/X_H, the
/// convention of the EAGLE star-formation and floor models).
pub fn rho_internal(n_h: f64) -> f64 {
    let u = units();
    n_h * cgs::PROTON_MASS / X_H / (u.mass / u.length.powi(3))
}

/// Specific energy [erg g⁻¹] of neutral primordial gas (μ = 4/(1+3X_H)) at temperature T.
pub fn u_neutral_cgs(t: f64) -> f64 {
    cgs::BOLTZMANN_K * t / ((GAMMA - 1.0) * 4.0 / (1.0 + 3.0 * X_H) * cgs::PROTON_MASS)
}

/// A periodic cube of side `l` (internal units) with n³ particles on a cubic lattice, density
/// `rho` and specific energy `u` (internal units), at rest.
pub fn lattice_box(n: usize, l: f64, rho: f64, u: f64) -> Scene {
    let np = n * n * n;
    let mut p = Particles::default();
    p.gas = Gas::new(np, false);
    let dx = l / n as f64;
    for i in 0..np {
        let (a, b, c) = (i % n, (i / n) % n, i / (n * n));
        p.gas.x[i] = Vec3::new((a as f64 + 0.5) * dx, (b as f64 + 0.5) * dx, (c as f64 + 0.5) * dx);
        p.gas.mass[i] = rho * l * l * l / np as f64;
        p.gas.h[i] = ETA * dx;
        p.gas.u[i] = u;
    }
    Scene { name: "eagle-box".into(), particles: p, domain: Domain::periodic(Vec3::new(l, l, l)), gamma: GAMMA, b_initial: None, t_end: 1.0, mu_0: 1.0 }
}

/// SPHENIX with the project's defaults (CFL 0.1, η = 1.2348).
pub fn hydro() -> HydroParams {
    let yaml = "MetaData: {run_name: t}\nTimeIntegration: {time_begin: 0, time_end: 1, dt_min: 1e-12, dt_max: 1}\nSnapshots: {basename: s, delta_time: 1}\nStatistics: {delta_time: 1}\nSPH: {resolution_eta: 1.2348, CFL_condition: 0.1}\nInitialConditions: {problem: sod}\n";
    let sph = spmhd_core::config::Config::from_yaml(yaml, "test", &[]).unwrap().sph;
    HydroParams::from_config(&sph, 0.0)
}

pub fn integ(t_end: f64, dt_max: f64, fixed_dt: Option<f64>) -> IntegratorParams {
    IntegratorParams { t_begin: 0.0, t_end, dt_min: 1e-30, dt_max, cfl: 0.1, max_delta_bin: 2, limiter: true, fixed_dt }
}

pub fn models(cooling: Box<dyn Cooling>, floor: Box<dyn EntropyFloor>, sf: Box<dyn StarFormation>, fb: Box<dyn Feedback>, z_init: f64) -> SubgridModels {
    SubgridModels {
        thermal: cooling.name() != "none" || floor.name() != "none",
        forms_stars: sf.name() != "none",
        has_feedback: fb.name() != "none",
        cooling,
        floor,
        star_formation: sf,
        feedback: fb,
        units: units(),
        x_h: X_H,
        z_init,
        rho_mean_baryon_comoving: 0.0,
        field_on_sf: FieldOnStarFormation::Remove,
        seed: 11,
    }
}
