//! A third-party cooling model for spmhd, in a crate the core does not depend on.
//!
//! Constant cooling function Λ: the volumetric rate is n_H² Λ, so
//! du/dt = −Λ n_H²/ρ = −Λ X_H² ρ/m_H². The model reads its own YAML section
//! `ConstantLambdaCooling:` and registers itself with one `inventory::submit!`; a run selects
//! it with `Schemes: { cooling: constant-lambda }`.

use serde::Deserialize;
use spmhd_core::config::ModelContext;
use spmhd_core::error::ConfigError;
use spmhd_core::registry::{Axis, Factory, Registration};
use spmhd_core::traits::{Cooling, GasState};
use spmhd_core::units::cgs;

/// `ConstantLambdaCooling:` parameters.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Λ in erg cm³ s⁻¹.
    pub lambda_cgs: f64,
    /// Temperature floor in K (converted with μ = 0.59, γ = 5/3).
    #[serde(default = "floor")]
    pub minimal_temperature: f64,
}
fn floor() -> f64 {
    1e4
}

#[derive(Debug, Clone)]
pub struct ConstantLambda {
    pub lambda: f64,
    pub u_floor: f64,
}

impl Cooling for ConstantLambda {
    fn name(&self) -> &'static str {
        "constant-lambda"
    }
    fn du_dt(&self, s: &GasState) -> f64 {
        let n_h = s.n_h();
        -self.lambda * n_h * n_h / s.rho
    }
    /// The rate does not depend on u, so the implicit update is exact:
    /// u + (du/dt_hydro − Λ n_H²/ρ) Δt, stopped at the floors.
    fn cool(&self, s: &GasState, dt: f64) -> f64 {
        (s.u + (s.du_dt_hydro + self.du_dt(s)) * dt).max(self.u_floor).max(s.u_floor)
    }
    fn u_floor(&self) -> f64 {
        self.u_floor
    }
}

fn build(ctx: &ModelContext) -> Result<Box<dyn Cooling>, ConfigError> {
    let p: Params = ctx.section("ConstantLambdaCooling")?;
    if !(p.lambda_cgs >= 0.0) {
        return Err(ConfigError::Invalid { key: "ConstantLambdaCooling:lambda_cgs".into(), reason: "must be ≥ 0 (erg cm³ s⁻¹)".into() });
    }
    let u_floor = cgs::BOLTZMANN_K * p.minimal_temperature / ((5.0 / 3.0 - 1.0) * 0.59 * cgs::PROTON_MASS);
    Ok(Box::new(ConstantLambda { lambda: p.lambda_cgs, u_floor }))
}

spmhd_core::inventory::submit! {
    Registration {
        axis: Axis::Cooling,
        name: "constant-lambda",
        feature: "(third-party crate constant-lambda-cooling)",
        krate: "constant-lambda-cooling",
        summary: "constant cooling function Λ n_H² (example third-party model)",
        section: Some("ConstantLambdaCooling"),
        factory: Factory::Cooling(build),
    }
}
