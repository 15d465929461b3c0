//! SPHENIX density–energy SPH (Borrow et al. 2022), as SWIFT pairs it with MHD
//! (`swift-mhd-notes.md` §2.2): density with grad-h terms, a gradient loop for the switches,
//! and the force loop with artificial viscosity and conduction.

pub mod density;
pub mod force;
pub mod geometry;
pub mod gradient;
pub mod pair_cache;
pub mod smooth;
pub mod switches;

use spmhd_core::config::{Sph, ViscositySwitch};

/// Hydro parameters resolved from the `SPH:` section.
#[derive(Clone, Debug)]
pub struct HydroParams {
    pub eta: f64,
    pub h_tolerance: f64,
    pub h_max: f64,
    pub h_min: f64,
    pub max_iterations: u32,
    pub log_max_h_change: f64,
    pub gamma: f64,
    pub alpha_visc: f64,
    pub alpha_visc_max: f64,
    pub alpha_visc_min: f64,
    pub visc_length: f64,
    pub visc_beta: f64,
    pub alpha_diff: f64,
    pub diff_beta: f64,
    pub alpha_diff_max: f64,
    pub alpha_diff_min: f64,
    /// Speed in the viscosity switch's denominator (`SPH:viscosity_switch`).
    pub visc_switch: ViscositySwitch,
    /// Whether the Balsara limiter multiplies the viscosity (`SPH:balsara_limiter`).
    pub balsara: bool,
    /// Minimal specific internal energy (from `SPH:minimal_temperature`).
    pub u_min: f64,
}

impl HydroParams {
    pub fn from_config(s: &Sph, u_min: f64) -> Self {
        Self {
            eta: s.resolution_eta,
            h_tolerance: s.h_tolerance,
            h_max: s.h_max,
            h_min: 0.0,
            max_iterations: s.max_ghost_iterations,
            log_max_h_change: s.max_volume_change.ln() / 3.0,
            gamma: s.adiabatic_index,
            alpha_visc: s.viscosity_alpha,
            alpha_visc_max: s.viscosity_alpha_max,
            alpha_visc_min: s.viscosity_alpha_min,
            visc_length: s.viscosity_length,
            visc_beta: s.viscosity_beta,
            alpha_diff: s.diffusion_alpha,
            diff_beta: s.diffusion_beta,
            alpha_diff_max: s.diffusion_alpha_max,
            alpha_diff_min: s.diffusion_alpha_min,
            visc_switch: s.viscosity_switch,
            balsara: s.balsara_limiter,
            u_min,
        }
    }
    /// Ideal-gas pressure P = (γ − 1) ρ u.
    #[inline(always)]
    pub fn pressure(&self, rho: f64, u: f64) -> f64 {
        (self.gamma - 1.0) * rho * u
    }
    /// Sound speed c = sqrt(γ (γ−1) u).
    #[inline(always)]
    pub fn sound_speed(&self, u: f64) -> f64 {
        (self.gamma * (self.gamma - 1.0) * u.max(0.0)).sqrt()
    }
}

#[cfg(feature = "hydro-sphenix")]
inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::Hydro,
        name: "sphenix",
        feature: "hydro-sphenix",
        krate: "spmhd-physics",
        summary: "SPHENIX density-energy SPH (Borrow et al. 2022) with viscosity and conduction switches",
        section: Some("SPH"),
        factory: spmhd_core::registry::Factory::Static,
    }
}
