//! The "none" models: adiabatic gas, no star formation, no feedback.

use spmhd_core::traits::{Cooling, EntropyFloor, Feedback, GasState, StarFormation, StarState};

/// No radiative cooling: `cool` returns the adiabatic update u + Δt du/dt_hydro (never below
/// the entropy floor), as the [`Cooling::cool`] contract asks. The engine calls it only when an
/// entropy floor is active (`cooling: none` with `entropy_floor: eagle`); returning u unchanged
/// there would cancel the hydrodynamical (adiabatic and viscous) heating of every particle.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoCooling;
impl Cooling for NoCooling {
    fn name(&self) -> &'static str {
        "none"
    }
    fn cool(&self, state: &GasState, dt: f64) -> f64 {
        (state.u + state.du_dt_hydro * dt).max(state.u_floor)
    }
    fn du_dt(&self, _state: &GasState) -> f64 {
        0.0
    }
}

#[derive(Debug, Default, Clone, Copy)]
pub struct NoStarFormation;
impl StarFormation for NoStarFormation {
    fn name(&self) -> &'static str {
        "none"
    }
    fn is_star_forming(&self, _: &GasState) -> bool {
        false
    }
    fn rate(&self, _: &GasState, _: f64) -> f64 {
        0.0
    }
}

#[derive(Debug, Default, Clone, Copy)]
pub struct NoFeedback;
impl Feedback for NoFeedback {
    fn name(&self) -> &'static str {
        "none"
    }
    fn energy(&self, _: &StarState, _: f64, _: f64) -> f64 {
        0.0
    }
}

/// No entropy floor.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoEntropyFloor;
impl EntropyFloor for NoEntropyFloor {
    fn name(&self) -> &'static str {
        "none"
    }
    fn u_floor(&self, _: &GasState) -> f64 {
        0.0
    }
}

#[cfg(feature = "subgrid-none")]
spmhd_core::inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::EntropyFloor,
        name: "none",
        feature: "subgrid-none",
        krate: "spmhd-subgrid",
        summary: "no entropy floor",
        section: None,
        factory: spmhd_core::registry::Factory::EntropyFloor(|_| Ok(Box::new(NoEntropyFloor))),
    }
}

#[cfg(feature = "cooling-none")]
spmhd_core::inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::Cooling,
        name: "none",
        feature: "cooling-none",
        krate: "spmhd-subgrid",
        summary: "adiabatic gas (no radiative cooling)",
        section: None,
        factory: spmhd_core::registry::Factory::Cooling(|_| Ok(Box::new(NoCooling))),
    }
}

#[cfg(feature = "subgrid-none")]
spmhd_core::inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::StarFormation,
        name: "none",
        feature: "subgrid-none",
        krate: "spmhd-subgrid",
        summary: "no star formation",
        section: None,
        factory: spmhd_core::registry::Factory::StarFormation(|_| Ok(Box::new(NoStarFormation))),
    }
}

#[cfg(feature = "subgrid-none")]
spmhd_core::inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::Feedback,
        name: "none",
        feature: "subgrid-none",
        krate: "spmhd-subgrid",
        summary: "no stellar feedback",
        section: None,
        factory: spmhd_core::registry::Factory::Feedback(|_| Ok(Box::new(NoFeedback))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `cool` keeps the hydro change (the engine subtracts it to get du/dt_cool = 0) and the floor.
    #[test]
    fn no_cooling_is_the_adiabatic_update() {
        let s = GasState { u: 2.0, du_dt_hydro: 0.5, u_floor: 0.0, ..Default::default() };
        assert_eq!(NoCooling.cool(&s, 2.0), 3.0);
        assert_eq!(NoCooling.cool(&GasState { u_floor: 4.0, ..s }, 2.0), 4.0);
    }
}
