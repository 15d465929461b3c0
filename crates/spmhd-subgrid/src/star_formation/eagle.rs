//! EAGLE star formation (Schaye & Dalla Vecchia 2008; Schaye et al. 2015 §4.3; SWIFT
//! `star_formation/EAGLE`, notes §7.4) as a per-particle [`StarFormation`] model.
//!
//! # YAML section `EAGLEStarFormation:` (SWIFT keys; defaults = EAGLE values)
//! | key | default | meaning |
//! |---|---|---|
//! | `SF_model` | `PressureLaw` | or `SchmidtLaw` |
//! | `SF_threshold` | `Zdep` | or `Subgrid` |
//! | `KS_normalisation` | 1.515e-4 | A [M⊙ kpc⁻² yr⁻¹] |
//! | `KS_exponent` | 1.4 | n |
//! | `gas_fraction` | 1.0 | f_g |
//! | `KS_high_density_threshold_H_p_cm3` | 1e3 | above: slope `KS_high_density_exponent` |
//! | `KS_high_density_exponent` | 2.0 | |
//! | `min_over_density` | 100 | ρ ≥ this × ρ̄_b |
//! | `EOS_entropy_margin_dex` | 0.3 | star forming if A < A_floor 10^margin |
//! | `threshold_norm_H_p_cm3` | 0.1 | n₀ of the Schaye (2004) threshold |
//! | `threshold_Z0` | 0.002 | Z₀ |
//! | `threshold_slope` | −0.64 | |
//! | `threshold_max_density_H_p_cm3` | 10 | n_max |
//! | `threshold_temperature1_K` | 1000 | Subgrid threshold |
//! | `threshold_temperature2_K` | 31622 | Subgrid threshold |
//! | `threshold_number_density_H_p_cm3` | 10 | Subgrid threshold |
//! | `density_direct_H_p_cm3` | ∞ | above: immediate conversion (rate = ∞) |
//! | `star_formation_efficiency` | 0.01 | ε per free-fall time (Schmidt law) |
//! | `num_of_stars_per_gas_particle` | 1 | only 1 is supported |
//!
//! # Criterion (`is_star_forming`)
//! ρ ≥ `min_over_density` ρ̄_b (ρ̄_b = `GasState::rho_mean_baryon`, 0 → satisfied), then
//! * `Zdep`: n_H = X_H ρ/m_p ≥ min(n₀ (Z/Z₀)^slope, n_max) (n_max if Z = 0) with the run's
//!   primordial X_H, and the entropy margin A < A_floor 10^margin, which at fixed ρ is
//!   u < u_floor 10^margin (`GasState::u_floor` from the entropy floor; no floor → not star
//!   forming, as in SWIFT where the floor is always active above the threshold);
//! * `Subgrid`: T < T₁ or (T < T₂ and n_H > n_sub). The model has no subgrid (cold-phase)
//!   state: T is computed from u with the neutral (below `SPH:H_ionization_temperature`) or
//!   ionised primordial μ and ρ_sub = ρ. (SWIFT refuses `Subgrid` with EAGLE cooling.)
//!
//! # Rate (`rate`, g s⁻¹)
//! Pressure law (SD08 eq. 12): ṁ_* = m A (1 M⊙ pc⁻²)^(−n) (γ f_g P/G)^((n−1)/2), with
//! P = max(`GasState::pressure`, (γ−1) ρ u_floor) (SWIFT uses the particle pressure, which
//! includes the floor). For n_H ≥ n_high the exponent is n_high and the normalisation
//! A_high = A (M⊙ pc⁻²)^(n_high−n) (γ f_g P_floor(n_high)/G)^((n−n_high)/2) makes the law
//! continuous at the floor pressure of that density (`EAGLEEntropyFloor:` of the run, EAGLE
//! values if absent). Schmidt law: ṁ_* = ε m/t_ff, t_ff = √(3π/(32 G ρ)). Above
//! `density_direct_H_p_cm3` (ρ > n_direct m_p, as SWIFT) the rate is +∞ (probability 1).
//!
//! The engine converts the particle with probability min(1, ṁ_* Δt/m) (SD08 eq. 21).

use serde::Deserialize;
use spmhd_core::config::ModelContext;
use spmhd_core::error::ConfigError;
use spmhd_core::traits::{GasState, StarFormation};
use spmhd_core::units::cgs;

use crate::entropy_floor::{EagleEntropyFloor, EagleEntropyFloorParams};

/// Adiabatic index γ of SD08 eq. 12.
pub const GAMMA: f64 = 5.0 / 3.0;

/// M⊙ pc⁻² [g cm⁻²].
pub fn msun_per_pc2() -> f64 {
    cgs::SOLAR_MASS / (cgs::PARSEC * cgs::PARSEC)
}

/// M⊙ kpc⁻² yr⁻¹ [g cm⁻² s⁻¹].
pub fn msun_per_kpc2_per_yr() -> f64 {
    cgs::SOLAR_MASS / (1e6 * cgs::PARSEC * cgs::PARSEC) / cgs::YEAR
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
pub enum SfModel {
    PressureLaw,
    SchmidtLaw,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
pub enum SfThreshold {
    Zdep,
    Subgrid,
}

/// `EAGLEStarFormation:` parameters (module docs).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct EagleStarFormationParams {
    #[serde(rename = "SF_model")]
    pub sf_model: SfModel,
    #[serde(rename = "SF_threshold")]
    pub sf_threshold: SfThreshold,
    #[serde(rename = "KS_normalisation")]
    pub ks_normalisation: f64,
    #[serde(rename = "KS_exponent")]
    pub ks_exponent: f64,
    pub gas_fraction: f64,
    #[serde(rename = "KS_high_density_threshold_H_p_cm3")]
    pub ks_high_density_threshold_h_p_cm3: f64,
    #[serde(rename = "KS_high_density_exponent")]
    pub ks_high_density_exponent: f64,
    pub min_over_density: f64,
    #[serde(rename = "EOS_entropy_margin_dex")]
    pub eos_entropy_margin_dex: f64,
    #[serde(rename = "threshold_norm_H_p_cm3")]
    pub threshold_norm_h_p_cm3: f64,
    #[serde(rename = "threshold_Z0")]
    pub threshold_z0: f64,
    pub threshold_slope: f64,
    #[serde(rename = "threshold_max_density_H_p_cm3")]
    pub threshold_max_density_h_p_cm3: f64,
    #[serde(rename = "threshold_temperature1_K")]
    pub threshold_temperature1_k: f64,
    #[serde(rename = "threshold_temperature2_K")]
    pub threshold_temperature2_k: f64,
    #[serde(rename = "threshold_number_density_H_p_cm3")]
    pub threshold_number_density_h_p_cm3: f64,
    #[serde(rename = "density_direct_H_p_cm3")]
    pub density_direct_h_p_cm3: Option<f64>,
    pub star_formation_efficiency: f64,
    pub num_of_stars_per_gas_particle: u32,
}

impl Default for EagleStarFormationParams {
    fn default() -> Self {
        Self {
            sf_model: SfModel::PressureLaw,
            sf_threshold: SfThreshold::Zdep,
            ks_normalisation: 1.515e-4,
            ks_exponent: 1.4,
            gas_fraction: 1.0,
            ks_high_density_threshold_h_p_cm3: 1e3,
            ks_high_density_exponent: 2.0,
            min_over_density: 100.0,
            eos_entropy_margin_dex: 0.3,
            threshold_norm_h_p_cm3: 0.1,
            threshold_z0: 0.002,
            threshold_slope: -0.64,
            threshold_max_density_h_p_cm3: 10.0,
            threshold_temperature1_k: 1000.0,
            threshold_temperature2_k: 31622.0,
            threshold_number_density_h_p_cm3: 10.0,
            density_direct_h_p_cm3: None,
            star_formation_efficiency: 0.01,
            num_of_stars_per_gas_particle: 1,
        }
    }
}

impl EagleStarFormationParams {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |k: &str, r: String| Err(ConfigError::Invalid { key: format!("EAGLEStarFormation:{k}"), reason: r });
        let pos = [
            ("KS_normalisation", self.ks_normalisation, "1.515e-4 M⊙ kpc⁻² yr⁻¹"),
            ("KS_exponent", self.ks_exponent, "1.4"),
            ("gas_fraction", self.gas_fraction, "1"),
            ("KS_high_density_threshold_H_p_cm3", self.ks_high_density_threshold_h_p_cm3, "1e3"),
            ("KS_high_density_exponent", self.ks_high_density_exponent, "2"),
            ("threshold_norm_H_p_cm3", self.threshold_norm_h_p_cm3, "0.1"),
            ("threshold_Z0", self.threshold_z0, "0.002"),
            ("threshold_max_density_H_p_cm3", self.threshold_max_density_h_p_cm3, "10"),
            ("threshold_temperature1_K", self.threshold_temperature1_k, "1000"),
            ("threshold_temperature2_K", self.threshold_temperature2_k, "31622"),
            ("threshold_number_density_H_p_cm3", self.threshold_number_density_h_p_cm3, "10"),
            ("star_formation_efficiency", self.star_formation_efficiency, "0.01"),
        ];
        for (k, v, eagle) in pos {
            if !(v > 0.0 && v.is_finite()) {
                return bad(k, format!("must be positive (EAGLE: {eagle}; got {v})"));
            }
        }
        if !(self.min_over_density >= 0.0) {
            return bad("min_over_density", format!("must be ≥ 0 (EAGLE: 100; got {})", self.min_over_density));
        }
        if !self.eos_entropy_margin_dex.is_finite() || !self.threshold_slope.is_finite() {
            return bad("EOS_entropy_margin_dex", "EOS_entropy_margin_dex and threshold_slope must be finite (EAGLE: 0.3, −0.64)".into());
        }
        if let Some(d) = self.density_direct_h_p_cm3 {
            if !(d > 0.0) {
                return bad("density_direct_H_p_cm3", format!("must be positive (omit it for no direct conversion; got {d})"));
            }
        }
        if self.num_of_stars_per_gas_particle != 1 {
            return bad(
                "num_of_stars_per_gas_particle",
                format!("only 1 is supported (whole-particle conversion; got {})", self.num_of_stars_per_gas_particle),
            );
        }
        Ok(())
    }
}

/// EAGLE star formation (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct EagleStarFormation {
    pub params: EagleStarFormationParams,
    /// Primordial X_H of the run.
    pub x_h: f64,
    /// ṁ_*/m = sf_norm P^sf_pow (low-density branch) [cgs].
    pub sf_norm: f64,
    pub sf_pow: f64,
    pub sf_norm_high: f64,
    pub sf_pow_high: f64,
    /// A_high [g cm⁻² s⁻¹].
    pub ks_norm_high: f64,
    /// n_H of the high-density branch [cm⁻³].
    pub n_high: f64,
    /// Floor pressure at n_high [dyn cm⁻²].
    pub p_floor_high: f64,
    /// ε/√(3π/(32G)) [cm^{3/2} g^{−1/2} s⁻¹].
    pub schmidt_const: f64,
    /// ρ above which conversion is immediate [g cm⁻³].
    pub rho_direct: f64,
    pub ten_to_margin: f64,
    /// SPH:H_ionization_temperature (Subgrid threshold μ choice).
    pub t_ionisation: f64,
}

impl EagleStarFormation {
    /// `floor`: the run's entropy floor (for the high-density normalisation); `x_h`: the run's
    /// primordial hydrogen mass fraction; `t_ionisation`: `SPH:H_ionization_temperature`.
    pub fn new(params: EagleStarFormationParams, floor: &EagleEntropyFloor, x_h: f64, t_ionisation: f64) -> Self {
        let g = cgs::NEWTON_G;
        let a = params.ks_normalisation * msun_per_kpc2_per_yr();
        let n = params.ks_exponent;
        let nh = params.ks_high_density_exponent;
        let fg = params.gas_fraction;
        let sf_pow = 0.5 * (n - 1.0);
        let sf_pow_high = 0.5 * (nh - 1.0);
        let sf_norm = a * msun_per_pc2().powf(-n) * (GAMMA * fg / g).powf(sf_pow);
        let n_high = params.ks_high_density_threshold_h_p_cm3;
        // The floor at the threshold, over-density condition forced (SWIFT passes FLT_MAX).
        let p_floor_high = floor.pressure(n_high * cgs::PROTON_MASS / x_h, 0.0);
        let ks_norm_high = a * msun_per_pc2().powf(nh - n) * (GAMMA * p_floor_high * fg / g).powf(0.5 * (n - nh));
        let sf_norm_high = ks_norm_high * msun_per_pc2().powf(-nh) * (GAMMA * fg / g).powf(sf_pow_high);
        let schmidt_const = params.star_formation_efficiency / (3.0 * std::f64::consts::PI / (32.0 * g)).sqrt();
        let rho_direct = params.density_direct_h_p_cm3.map(|d| d * cgs::PROTON_MASS).unwrap_or(f64::INFINITY);
        let ten_to_margin = 10f64.powf(params.eos_entropy_margin_dex);
        Self {
            params,
            x_h,
            sf_norm,
            sf_pow,
            sf_norm_high,
            sf_pow_high,
            ks_norm_high,
            n_high,
            p_floor_high,
            schmidt_const,
            rho_direct,
            ten_to_margin,
            t_ionisation,
        }
    }

    /// Schaye (2004) metallicity-dependent threshold n_H,th [cm⁻³].
    pub fn density_threshold(&self, z: f64) -> f64 {
        let p = &self.params;
        if z > 0.0 {
            (p.threshold_norm_h_p_cm3 * (z / p.threshold_z0).powf(p.threshold_slope)).min(p.threshold_max_density_h_p_cm3)
        } else {
            p.threshold_max_density_h_p_cm3
        }
    }

    /// Pressure used by the pressure law [dyn cm⁻²].
    pub fn pressure(&self, s: &GasState) -> f64 {
        let p_floor = (GAMMA - 1.0) * s.rho * s.u_floor;
        let p = if s.pressure > 0.0 { s.pressure } else { (GAMMA - 1.0) * s.rho * s.u };
        p.max(p_floor)
    }

    /// Specific star formation rate ṁ_*/m [s⁻¹] of a star-forming state.
    pub fn specific_rate(&self, s: &GasState) -> f64 {
        if s.rho > self.rho_direct {
            return f64::INFINITY;
        }
        match self.params.sf_model {
            SfModel::SchmidtLaw => self.schmidt_const * s.rho.sqrt(),
            SfModel::PressureLaw => {
                let p = self.pressure(s);
                let n_h = self.x_h * s.rho / cgs::PROTON_MASS;
                if n_h < self.n_high {
                    self.sf_norm * p.powf(self.sf_pow)
                } else {
                    self.sf_norm_high * p.powf(self.sf_pow_high)
                }
            }
        }
    }

    /// Temperature from u with a primordial neutral/ionised μ (Subgrid threshold).
    fn temperature(&self, u: f64) -> f64 {
        let x = self.x_h;
        let t = |mu: f64| (GAMMA - 1.0) * mu * cgs::PROTON_MASS * u / cgs::BOLTZMANN_K;
        let t_neutral = t(4.0 / (1.0 + 3.0 * x));
        if t_neutral < self.t_ionisation {
            t_neutral
        } else {
            t(4.0 / (8.0 - 5.0 * (1.0 - x))).max(self.t_ionisation)
        }
    }
}

impl StarFormation for EagleStarFormation {
    fn name(&self) -> &'static str {
        "eagle"
    }

    fn is_star_forming(&self, s: &GasState) -> bool {
        if !(s.rho > 0.0) || s.rho < self.params.min_over_density * s.rho_mean_baryon {
            return false;
        }
        match self.params.sf_threshold {
            SfThreshold::Zdep => {
                let n_h = self.x_h * s.rho / cgs::PROTON_MASS;
                if n_h < self.density_threshold(s.metallicity) {
                    return false;
                }
                s.u < s.u_floor * self.ten_to_margin
            }
            SfThreshold::Subgrid => {
                let t = self.temperature(s.u);
                let n_h = s.x_h * s.rho / cgs::PROTON_MASS;
                let p = &self.params;
                t < p.threshold_temperature1_k || (t < p.threshold_temperature2_k && n_h > p.threshold_number_density_h_p_cm3)
            }
        }
    }

    fn rate(&self, s: &GasState, mass: f64) -> f64 {
        if !self.is_star_forming(s) {
            return 0.0;
        }
        self.specific_rate(s) * mass
    }
}

/// Registry builder: `EAGLEStarFormation:`, `EAGLEEntropyFloor:` (for the high-density
/// normalisation), `SPH:H_mass_fraction` and `SPH:H_ionization_temperature`.
pub fn build(ctx: &ModelContext) -> Result<Box<dyn StarFormation>, ConfigError> {
    let p: EagleStarFormationParams = ctx.config.section("EAGLEStarFormation")?.unwrap_or_default();
    p.validate()?;
    let x_h = ctx.config.sph.h_mass_fraction;
    let floor = EagleEntropyFloor::new(EagleEntropyFloorParams::from_config(ctx)?, x_h);
    Ok(Box::new(EagleStarFormation::new(p, &floor, x_h, ctx.config.sph.h_ionization_temperature)))
}

#[cfg(feature = "subgrid-eagle")]
spmhd_core::inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::StarFormation,
        name: "eagle",
        feature: "subgrid-eagle",
        krate: "spmhd-subgrid",
        summary: "EAGLE star formation: Schaye & Dalla Vecchia (2008) pressure law (or Schmidt law), Schaye (2004) Z-dependent threshold",
        section: Some("EAGLEStarFormation"),
        factory: spmhd_core::registry::Factory::StarFormation(build),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use spmhd_core::traits::EntropyFloor;

    const X: f64 = 0.755;

    fn model(p: EagleStarFormationParams) -> (EagleStarFormation, EagleEntropyFloor) {
        let floor = EagleEntropyFloor::new(EagleEntropyFloorParams::default(), X);
        (EagleStarFormation::new(p, &floor, X, 1e4), floor)
    }

    /// A uniform-density gas element on the entropy floor at n_H.
    fn on_floor(floor: &EagleEntropyFloor, n_h: f64, z: f64) -> GasState {
        let rho = n_h * cgs::PROTON_MASS / X;
        let mut s = GasState { rho, x_h: X, metallicity: z, ..Default::default() };
        s.u_floor = floor.u_floor(&s);
        s.u = s.u_floor;
        s.pressure = (GAMMA - 1.0) * rho * s.u;
        s
    }

    /// SD08 identity: for Σ_g = √(γ f_g P/G) the local Σ̇_* = (ṁ_*/m) Σ_g equals the input
    /// A (Σ_g/1 M⊙ pc⁻²)^n. The two sides are the same algebra evaluated differently (powers
    /// of the pressure vs of Σ_g): 1e-10 relative bounds the round-off of the powf calls.
    /// Also holds on the high-density branch with A_high, n_high, and the law is continuous at
    /// n_high (same 1e-10).
    #[test]
    fn pressure_law_recovers_the_kennicutt_schmidt_law() {
        for (n, fg) in [(1.4, 1.0), (1.4, 0.5), (1.0, 1.0), (2.0, 0.3)] {
            let p = EagleStarFormationParams { ks_exponent: n, gas_fraction: fg, ..Default::default() };
            let (m, floor) = model(p);
            let a = m.params.ks_normalisation * msun_per_kpc2_per_yr();
            for n_h in [0.1, 1.0, 30.0, 999.0, 1.001e3, 1e4] {
                for boost in [1.0, 1.5] {
                    let mut s = on_floor(&floor, n_h, 0.01);
                    s.u *= boost;
                    s.pressure *= boost;
                    assert!(m.is_star_forming(&s), "n_H = {n_h}, u/u_floor = {boost}");
                    let sigma_g = (GAMMA * fg * s.pressure / cgs::NEWTON_G).sqrt();
                    let mass = 1e6 * cgs::SOLAR_MASS;
                    let sigma_sfr = m.rate(&s, mass) / mass * sigma_g;
                    let (aa, nn) = if n_h < 1e3 { (a, n) } else { (m.ks_norm_high, m.params.ks_high_density_exponent) };
                    let want = aa * (sigma_g / msun_per_pc2()).powf(nn);
                    assert!((sigma_sfr / want - 1.0).abs() < 1e-10, "n={n} n_H={n_h}: {sigma_sfr:e} vs {want:e}");
                }
            }
            // Continuity at the high-density threshold on the floor.
            let s_at = on_floor(&floor, 1e3, 0.01);
            let s_hi = GasState { rho: s_at.rho * (1.0 + 1e-12), ..s_at };
            let s_lo = GasState { rho: s_at.rho * (1.0 - 1e-12), ..s_at };
            let (r_hi, r_lo) = (m.specific_rate(&s_hi), m.specific_rate(&s_lo));
            assert!((r_hi / r_lo - 1.0).abs() < 1e-10, "discontinuous: {r_hi:e} vs {r_lo:e}");
        }
        // EAGLE numbers: at n_H = 0.1 cm⁻³ on the Jeans floor (8000 K) the gas consumption time
        // m/ṁ_* is a few Gyr (SD08 fig. 1: ~2–3 Gyr at the threshold); loose sanity range.
        let (m, floor) = model(Default::default());
        let t_gas = 1.0 / m.specific_rate(&on_floor(&floor, 0.1, 0.01)) / (1e9 * cgs::YEAR);
        eprintln!("EAGLE pressure law: gas consumption time at n_H = 0.1 cm⁻³ on the floor: {t_gas:.2} Gyr");
        assert!((0.5..20.0).contains(&t_gas), "gas consumption time {t_gas} Gyr");
    }

    #[test]
    fn thresholds_and_entropy_margin() {
        let (m, floor) = model(Default::default());
        // Schaye (2004) threshold.
        assert_eq!(m.density_threshold(0.0), 10.0);
        assert!((m.density_threshold(0.002) - 0.1).abs() < 1e-14);
        assert!((m.density_threshold(0.02) - 0.1 * 10f64.powf(-0.64)).abs() < 1e-14);
        assert_eq!(m.density_threshold(1e-6), 10.0);
        let z = 0.002;
        assert!(!m.is_star_forming(&on_floor(&floor, 0.099, z)));
        assert!(m.is_star_forming(&on_floor(&floor, 0.101, z)));
        assert!(!m.is_star_forming(&on_floor(&floor, 9.0, 0.0)));
        assert!(m.is_star_forming(&on_floor(&floor, 11.0, 0.0)));
        // Entropy margin: 0.3 dex above the floor at fixed ρ.
        let s = on_floor(&floor, 1.0, z);
        let at = |f: f64| GasState { u: s.u_floor * f, ..s };
        assert!(m.is_star_forming(&at(10f64.powf(0.299))));
        assert!(!m.is_star_forming(&at(10f64.powf(0.301))));
        assert_eq!(m.rate(&at(2.5), 1.0), 0.0);
        // No floor → not star forming.
        assert!(!m.is_star_forming(&GasState { u_floor: 0.0, ..s }));
        // Over-density: ρ ≥ 100 ρ̄_b.
        assert!(!m.is_star_forming(&GasState { rho_mean_baryon: s.rho / 99.0, ..s }));
        assert!(m.is_star_forming(&GasState { rho_mean_baryon: s.rho / 101.0, ..s }));
        // The pressure used is at least the floor pressure.
        let cold = GasState { u: 0.1 * s.u_floor, pressure: 0.1 * s.pressure, ..s };
        assert!((m.specific_rate(&cold) / m.specific_rate(&s) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn schmidt_law_subgrid_threshold_and_direct_conversion() {
        let p = EagleStarFormationParams {
            sf_model: SfModel::SchmidtLaw,
            sf_threshold: SfThreshold::Subgrid,
            density_direct_h_p_cm3: Some(1e5),
            ..Default::default()
        };
        let (m, _) = model(p);
        let rho = 1.0 * cgs::PROTON_MASS / X;
        let t_ff = (3.0 * std::f64::consts::PI / (32.0 * cgs::NEWTON_G * rho)).sqrt();
        // T = 500 K (< T₁) at n_H = 1: star forming.
        let u = |t: f64| cgs::BOLTZMANN_K * t / ((GAMMA - 1.0) * 4.0 / (1.0 + 3.0 * X) * cgs::PROTON_MASS);
        let s = GasState { rho, u: u(500.0), x_h: X, ..Default::default() };
        assert!(m.is_star_forming(&s));
        assert!((m.rate(&s, 2.0) / (2.0 * 0.01 / t_ff) - 1.0).abs() < 1e-12);
        // 5000 K: only above n_H = 10.
        assert!(!m.is_star_forming(&GasState { u: u(5000.0), ..s }));
        assert!(m.is_star_forming(&GasState { u: u(5000.0), rho: 20.0 * rho, ..s }));
        // Hot: never.
        assert!(!m.is_star_forming(&GasState { u: 100.0 * u(1e5), rho: 1e3 * rho, ..s }));
        // Direct conversion above 1e5 cm⁻³ (ρ > n m_p).
        let dense = GasState { rho: 2e5 * cgs::PROTON_MASS, ..s };
        assert!(m.rate(&dense, 1.0).is_infinite());
    }

    #[test]
    fn config_keys_and_errors() {
        use crate::test_support::config_with;
        let cfg = config_with("EAGLEStarFormation: { SF_model: SchmidtLaw, star_formation_efficiency: 0.02, KS_exponent: 1.4 }");
        let m = build(&ModelContext { config: &cfg }).unwrap();
        assert_eq!(m.name(), "eagle");
        let cfg = config_with("EAGLEStarFormation: { SF_model: PressureLow }");
        let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
        assert!(e.contains("EAGLEStarFormation:SF_model") || e.contains("PressureLow"), "{e}");
        let cfg = config_with("EAGLEStarFormation: { KS_exponant: 1.4 }");
        let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
        assert!(e.contains("EAGLEStarFormation:KS_exponant") && e.contains("KS_exponent"), "{e}");
        let cfg = config_with("EAGLEStarFormation: { threshold_Z0: 0 }");
        let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
        assert!(e.contains("EAGLEStarFormation:threshold_Z0"), "{e}");
        let cfg = config_with("EAGLEStarFormation: { num_of_stars_per_gas_particle: 2 }");
        let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
        assert!(e.contains("num_of_stars_per_gas_particle"), "{e}");
    }
}
