//! EAGLE entropy floor (Schaye et al. 2015 §4.3; SWIFT `entropy_floor/EAGLE`, notes §7.3): a
//! minimum pressure on two density branches, imposed as a minimum specific energy.
//!
//! # YAML section `EAGLEEntropyFloor:` (SWIFT keys; SWIFT makes them mandatory, the defaults
//! here are the EAGLE values)
//! | key | default |
//! |---|---|
//! | `Jeans_density_threshold_H_p_cm3` | 0.1 |
//! | `Jeans_over_density_threshold` | 10 |
//! | `Jeans_temperature_norm_K` | 8000 |
//! | `Jeans_gamma_effective` | 4/3 |
//! | `Cool_density_threshold_H_p_cm3` | 1e-5 |
//! | `Cool_over_density_threshold` | 10 |
//! | `Cool_temperature_norm_K` | 8000 |
//! | `Cool_gamma_effective` | 1 |
//!
//! # Floor
//! ρ_th = n_th m_p/X_H with the run's primordial X_H (`SPH:H_mass_fraction`), P_norm = ρ_th k_B
//! T_norm/(μ_neutral m_p) with μ_neutral = 4/(1 + 3X_H). A branch is active where
//! ρ ≥ ρ_th **and** ρ ≥ (over-density threshold) ρ̄_b, with ρ̄_b = `GasState::rho_mean_baryon`
//! the physical mean baryon density (0 in a static box: the over-density condition holds).
//! P_floor = max over active branches of P_norm (ρ/ρ_th)^γ_eff, and
//! u_floor = P_floor/((γ − 1) ρ) with γ = 5/3 (0 where no branch is active).

use serde::Deserialize;
use spmhd_core::config::ModelContext;
use spmhd_core::error::ConfigError;
use spmhd_core::traits::{EntropyFloor, GasState};
use spmhd_core::units::cgs;

/// Adiabatic index of the gas the floor is converted with.
pub const GAMMA: f64 = 5.0 / 3.0;

/// `EAGLEEntropyFloor:` parameters.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EagleEntropyFloorParams {
    #[serde(rename = "Jeans_density_threshold_H_p_cm3", default = "d_jeans_n")]
    pub jeans_density_threshold_h_p_cm3: f64,
    #[serde(rename = "Jeans_over_density_threshold", default = "d_over")]
    pub jeans_over_density_threshold: f64,
    #[serde(rename = "Jeans_temperature_norm_K", default = "d_t")]
    pub jeans_temperature_norm_k: f64,
    #[serde(rename = "Jeans_gamma_effective", default = "d_jeans_gamma")]
    pub jeans_gamma_effective: f64,
    #[serde(rename = "Cool_density_threshold_H_p_cm3", default = "d_cool_n")]
    pub cool_density_threshold_h_p_cm3: f64,
    #[serde(rename = "Cool_over_density_threshold", default = "d_over")]
    pub cool_over_density_threshold: f64,
    #[serde(rename = "Cool_temperature_norm_K", default = "d_t")]
    pub cool_temperature_norm_k: f64,
    #[serde(rename = "Cool_gamma_effective", default = "d_cool_gamma")]
    pub cool_gamma_effective: f64,
}

fn d_jeans_n() -> f64 {
    0.1
}
fn d_over() -> f64 {
    10.0
}
fn d_t() -> f64 {
    8000.0
}
fn d_jeans_gamma() -> f64 {
    4.0 / 3.0
}
fn d_cool_n() -> f64 {
    1e-5
}
fn d_cool_gamma() -> f64 {
    1.0
}

impl Default for EagleEntropyFloorParams {
    fn default() -> Self {
        Self {
            jeans_density_threshold_h_p_cm3: d_jeans_n(),
            jeans_over_density_threshold: d_over(),
            jeans_temperature_norm_k: d_t(),
            jeans_gamma_effective: d_jeans_gamma(),
            cool_density_threshold_h_p_cm3: d_cool_n(),
            cool_over_density_threshold: d_over(),
            cool_temperature_norm_k: d_t(),
            cool_gamma_effective: d_cool_gamma(),
        }
    }
}

impl EagleEntropyFloorParams {
    /// The run's `EAGLEEntropyFloor:` section, EAGLE values if absent.
    pub fn from_config(ctx: &ModelContext) -> Result<Self, ConfigError> {
        let p: Self = ctx.config.section("EAGLEEntropyFloor")?.unwrap_or_default();
        p.validate()?;
        Ok(p)
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |k: &str, r: String| Err(ConfigError::Invalid { key: format!("EAGLEEntropyFloor:{k}"), reason: r });
        for (k, v) in [
            ("Jeans_density_threshold_H_p_cm3", self.jeans_density_threshold_h_p_cm3),
            ("Cool_density_threshold_H_p_cm3", self.cool_density_threshold_h_p_cm3),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(k, format!("must be a positive number density in H cm⁻³ (got {v})"));
            }
        }
        for (k, v) in [
            ("Jeans_over_density_threshold", self.jeans_over_density_threshold),
            ("Cool_over_density_threshold", self.cool_over_density_threshold),
            ("Jeans_temperature_norm_K", self.jeans_temperature_norm_k),
            ("Cool_temperature_norm_K", self.cool_temperature_norm_k),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(k, format!("must be ≥ 0 (got {v})"));
            }
        }
        for (k, v) in [("Jeans_gamma_effective", self.jeans_gamma_effective), ("Cool_gamma_effective", self.cool_gamma_effective)] {
            if !v.is_finite() {
                return bad(k, format!("must be finite (EAGLE: 4/3 and 1; got {v})"));
            }
        }
        if self.cool_density_threshold_h_p_cm3 >= self.jeans_density_threshold_h_p_cm3 {
            return bad(
                "Cool_density_threshold_H_p_cm3",
                format!(
                    "must be below Jeans_density_threshold_H_p_cm3 ({} ≥ {}; EAGLE: 1e-5 and 0.1)",
                    self.cool_density_threshold_h_p_cm3, self.jeans_density_threshold_h_p_cm3
                ),
            );
        }
        Ok(())
    }
}

/// One branch of the floor in cgs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorBranch {
    /// Density threshold ρ_th [g cm⁻³].
    pub rho_th: f64,
    pub over_density: f64,
    /// P_norm [dyn cm⁻²].
    pub p_norm: f64,
    pub gamma_eff: f64,
    /// Temperature norm [K].
    pub t_norm: f64,
}

impl FloorBranch {
    fn new(n_th: f64, over: f64, t_norm: f64, gamma_eff: f64, x_h: f64) -> Self {
        let mu = 4.0 / (1.0 + 3.0 * x_h);
        let rho_th = n_th * cgs::PROTON_MASS / x_h;
        Self { rho_th, over_density: over, p_norm: rho_th * cgs::BOLTZMANN_K * t_norm / (mu * cgs::PROTON_MASS), gamma_eff, t_norm }
    }
    #[inline]
    fn active(&self, rho: f64, rho_mean_b: f64) -> bool {
        rho >= self.rho_th && rho >= self.over_density * rho_mean_b
    }
    #[inline]
    fn pressure(&self, rho: f64) -> f64 {
        self.p_norm * (rho / self.rho_th).powf(self.gamma_eff)
    }
}

/// EAGLE entropy floor (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct EagleEntropyFloor {
    pub params: EagleEntropyFloorParams,
    pub jeans: FloorBranch,
    pub cool: FloorBranch,
}

impl EagleEntropyFloor {
    /// `x_h`: the run's primordial hydrogen mass fraction (`SPH:H_mass_fraction`).
    pub fn new(params: EagleEntropyFloorParams, x_h: f64) -> Self {
        let p = &params;
        let jeans =
            FloorBranch::new(p.jeans_density_threshold_h_p_cm3, p.jeans_over_density_threshold, p.jeans_temperature_norm_k, p.jeans_gamma_effective, x_h);
        let cool =
            FloorBranch::new(p.cool_density_threshold_h_p_cm3, p.cool_over_density_threshold, p.cool_temperature_norm_k, p.cool_gamma_effective, x_h);
        Self { params, jeans, cool }
    }

    /// Floor pressure [dyn cm⁻²] at physical density ρ with mean baryon density ρ̄_b.
    #[inline]
    pub fn pressure(&self, rho: f64, rho_mean_b: f64) -> f64 {
        let mut p: f64 = 0.0;
        if self.jeans.active(rho, rho_mean_b) {
            p = p.max(self.jeans.pressure(rho));
        }
        if self.cool.active(rho, rho_mean_b) {
            p = p.max(self.cool.pressure(rho));
        }
        p
    }

    /// Temperature of the imposed EoS [K] (SWIFT `entropy_floor_gas_temperature`; matches the
    /// energy floor for neutral primordial gas).
    pub fn temperature(&self, rho: f64, rho_mean_b: f64) -> f64 {
        let mut t: f64 = 0.0;
        for b in [&self.jeans, &self.cool] {
            if b.active(rho, rho_mean_b) {
                t = t.max(b.t_norm * (rho / b.rho_th).powf(b.gamma_eff - 1.0));
            }
        }
        t
    }
}

impl EntropyFloor for EagleEntropyFloor {
    fn name(&self) -> &'static str {
        "eagle"
    }
    fn u_floor(&self, s: &GasState) -> f64 {
        if !(s.rho > 0.0) {
            return 0.0;
        }
        self.pressure(s.rho, s.rho_mean_baryon) / ((GAMMA - 1.0) * s.rho)
    }
}

/// Registry builder: `EAGLEEntropyFloor:` and `SPH:H_mass_fraction`.
pub fn build(ctx: &ModelContext) -> Result<Box<dyn EntropyFloor>, ConfigError> {
    let p = EagleEntropyFloorParams::from_config(ctx)?;
    Ok(Box::new(EagleEntropyFloor::new(p, ctx.config.sph.h_mass_fraction)))
}

#[cfg(feature = "subgrid-eagle")]
spmhd_core::inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::EntropyFloor,
        name: "eagle",
        feature: "subgrid-eagle",
        krate: "spmhd-subgrid",
        summary: "EAGLE entropy floor: Jeans (γ_eff = 4/3) and Cool (γ_eff = 1) branches with over-density conditions",
        section: Some("EAGLEEntropyFloor"),
        factory: spmhd_core::registry::Factory::EntropyFloor(build),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(n_h: f64, x_h: f64, rho_mean_b: f64) -> GasState {
        GasState { rho: n_h * cgs::PROTON_MASS / x_h, x_h, rho_mean_baryon: rho_mean_b, ..Default::default() }
    }

    /// Both branches against hand-computed values: u = k T_norm (ρ/ρ_th)^(γ_eff−1)/(μ m_p (γ−1))
    /// (relative 1e-12, round-off of a few products/powers).
    #[test]
    fn branches_and_over_density() {
        let x = 0.755;
        let f = EagleEntropyFloor::new(EagleEntropyFloorParams::default(), x);
        let mu = 4.0 / (1.0 + 3.0 * x);
        let u_t = |t: f64| cgs::BOLTZMANN_K * t / (mu * cgs::PROTON_MASS * (GAMMA - 1.0));
        // Below both thresholds.
        assert_eq!(f.u_floor(&state(1e-6, x, 0.0)), 0.0);
        // Cool branch (isothermal at 8000 K) between 1e-5 and 0.1 cm⁻³.
        for n in [1e-5, 1e-3, 0.05] {
            let u = f.u_floor(&state(n, x, 0.0));
            assert!((u / u_t(8000.0) - 1.0).abs() < 1e-12, "n={n}: {u}");
        }
        // Jeans branch: T = 8000 (n/0.1)^(1/3) above 0.1 cm⁻³ (there it exceeds the Cool one).
        for n in [0.1, 1.0, 100.0] {
            let u = f.u_floor(&state(n, x, 0.0));
            let t = 8000.0 * (n / 0.1f64).powf(1.0 / 3.0);
            assert!((u / u_t(t) - 1.0).abs() < 1e-12, "n={n}: {u}");
            assert!((f.temperature(state(n, x, 0.0).rho, 0.0) / t - 1.0).abs() < 1e-12);
        }
        // Over-density: with ρ̄_b such that 10 ρ̄_b > ρ no branch is active.
        let s = state(1e-3, x, 0.0);
        assert_eq!(f.u_floor(&GasState { rho_mean_baryon: s.rho / 5.0, ..s }), 0.0);
        assert!(f.u_floor(&GasState { rho_mean_baryon: s.rho / 20.0, ..s }) > 0.0);
        // Pressure ↔ energy with γ = 5/3.
        let s = state(3.0, x, 1e-31);
        assert!((f.pressure(s.rho, 1e-31) - (GAMMA - 1.0) * s.rho * f.u_floor(&s)).abs() < 1e-12 * f.pressure(s.rho, 1e-31));
    }

    #[test]
    fn parameter_checks() {
        let p = EagleEntropyFloorParams { cool_density_threshold_h_p_cm3: 1.0, ..Default::default() };
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("EAGLEEntropyFloor:Cool_density_threshold_H_p_cm3"), "{e}");
        let cfg = crate::test_support::config_with("EAGLEEntropyFloor: { Jeans_gamma_efective: 1.3 }");
        let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
        assert!(e.contains("EAGLEEntropyFloor:Jeans_gamma_efective") && e.contains("Jeans_gamma_effective"), "{e}");
        let cfg = crate::test_support::config_with("EAGLEEntropyFloor: { Jeans_temperature_norm_K: 1.0e4 }");
        let f = build(&ModelContext { config: &cfg }).unwrap();
        assert_eq!(f.name(), "eagle");
    }
}
