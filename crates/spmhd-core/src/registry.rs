//! Compile-time registration of implementations through `inventory`.
//!
//! Every implementation crate submits one [`Registration`] per model, guarded by its cargo
//! feature. The aggregator crate `spmhd` names each model crate with a feature-gated
//! `extern crate`, so a registration can never be dropped by the linker (see its `src/lib.rs`).
//! [`CATALOGUE`] lists every first-party model with the cargo feature that brings it, so a
//! config asking for a model that is not compiled in gets an error naming that feature.

use crate::error::ConfigError;
use crate::traits::{Cooling, EntropyFloor, Feedback, StarFormation};
use std::collections::BTreeMap;

/// The pluggable axes of the design card.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Axis {
    Kernel,
    Hydro,
    MhdScheme,
    DivergenceOperator,
    CleaningScheme,
    Resistivity,
    Gravity,
    Cooling,
    EntropyFloor,
    StarFormation,
    Feedback,
}

impl Axis {
    pub const ALL: [Axis; 11] = [
        Axis::Kernel,
        Axis::Hydro,
        Axis::MhdScheme,
        Axis::DivergenceOperator,
        Axis::CleaningScheme,
        Axis::Resistivity,
        Axis::Gravity,
        Axis::Cooling,
        Axis::EntropyFloor,
        Axis::StarFormation,
        Axis::Feedback,
    ];
    /// Trait name, as printed by `spmhd features`.
    pub fn trait_name(self) -> &'static str {
        match self {
            Axis::Kernel => "Kernel",
            Axis::Hydro => "HydroScheme",
            Axis::MhdScheme => "MhdScheme",
            Axis::DivergenceOperator => "DivergenceOperator",
            Axis::CleaningScheme => "CleaningScheme",
            Axis::Resistivity => "Resistivity",
            Axis::Gravity => "GravitySolver",
            Axis::Cooling => "Cooling",
            Axis::EntropyFloor => "EntropyFloor",
            Axis::StarFormation => "StarFormation",
            Axis::Feedback => "Feedback",
        }
    }
    /// Config key (in the `Schemes:` section) that selects this axis.
    pub fn config_key(self) -> &'static str {
        match self {
            Axis::Kernel => "Schemes:kernel",
            Axis::Hydro => "Schemes:hydro",
            Axis::MhdScheme => "Schemes:mhd",
            Axis::DivergenceOperator => "Schemes:divergence_operator",
            Axis::CleaningScheme => "Schemes:cleaning",
            Axis::Resistivity => "Schemes:resistivity",
            Axis::Gravity => "Schemes:gravity",
            Axis::Cooling => "Schemes:cooling",
            Axis::EntropyFloor => "Schemes:entropy_floor",
            Axis::StarFormation => "Schemes:star_formation",
            Axis::Feedback => "Schemes:feedback",
        }
    }
}

/// Builds a model from the run's configuration (its own YAML section included).
pub type CoolingBuilder = fn(&crate::config::ModelContext) -> Result<Box<dyn Cooling>, ConfigError>;
pub type EntropyFloorBuilder = fn(&crate::config::ModelContext) -> Result<Box<dyn EntropyFloor>, ConfigError>;
pub type StarFormationBuilder = fn(&crate::config::ModelContext) -> Result<Box<dyn StarFormation>, ConfigError>;
pub type FeedbackBuilder = fn(&crate::config::ModelContext) -> Result<Box<dyn Feedback>, ConfigError>;

/// How a registered model is instantiated.
#[derive(Copy, Clone)]
pub enum Factory {
    /// Statically dispatched: the engine resolves the name once per run into a generic
    /// (monomorphised) driver; nothing is built at run time.
    Static,
    Cooling(CoolingBuilder),
    EntropyFloor(EntropyFloorBuilder),
    StarFormation(StarFormationBuilder),
    Feedback(FeedbackBuilder),
}

/// One registered implementation.
pub struct Registration {
    pub axis: Axis,
    pub name: &'static str,
    /// Cargo feature (of the crate named in `krate`) that compiles this model in.
    pub feature: &'static str,
    pub krate: &'static str,
    pub summary: &'static str,
    /// YAML section the model reads its parameters from, if any (accepted by the config check).
    pub section: Option<&'static str>,
    pub factory: Factory,
}

impl std::fmt::Debug for Registration {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{} ({}, feature {})", self.axis.trait_name(), self.name, self.krate, self.feature)
    }
}

inventory::collect!(Registration);

/// Every first-party model: (axis, name, cargo feature of the `spmhd` crate).
pub const CATALOGUE: &[(Axis, &str, &str)] = &[
    (Axis::Kernel, "cubic-spline", "(always)"),
    (Axis::Kernel, "quartic-spline", "(always)"),
    (Axis::Kernel, "quintic-spline", "(always)"),
    (Axis::Kernel, "wendland-C2", "(always)"),
    (Axis::Kernel, "wendland-C4", "(always)"),
    (Axis::Kernel, "wendland-C6", "(always)"),
    (Axis::Hydro, "sphenix", "hydro-sphenix"),
    (Axis::MhdScheme, "none", "(always)"),
    (Axis::MhdScheme, "direct-induction", "mhd-direct-induction"),
    (Axis::MhdScheme, "vector-potential", "mhd-vector-potential"),
    (Axis::DivergenceOperator, "symmetric", "mhd-direct-induction"),
    (Axis::DivergenceOperator, "anti-symmetric", "mhd-direct-induction"),
    (Axis::CleaningScheme, "none", "mhd-direct-induction"),
    (Axis::CleaningScheme, "dedner", "mhd-direct-induction"),
    (Axis::Resistivity, "none", "mhd-direct-induction"),
    (Axis::Resistivity, "price2018", "mhd-direct-induction"),
    (Axis::Resistivity, "hopkins2016", "mhd-direct-induction"),
    (Axis::Gravity, "none", "(always)"),
    (Axis::Gravity, "treepm", "gravity-treepm"),
    (Axis::Gravity, "tree", "gravity-treepm"),
    (Axis::Cooling, "none", "cooling-none"),
    (Axis::Cooling, "eagle", "cooling-eagle"),
    (Axis::EntropyFloor, "none", "subgrid-none"),
    (Axis::EntropyFloor, "eagle", "subgrid-eagle"),
    (Axis::StarFormation, "none", "subgrid-none"),
    (Axis::StarFormation, "eagle", "subgrid-eagle"),
    (Axis::Feedback, "none", "subgrid-none"),
    (Axis::Feedback, "eagle-thermal", "subgrid-eagle"),
];

/// All compiled-in registrations, by axis then name. Fails on duplicate names.
pub fn registry() -> Result<BTreeMap<(Axis, &'static str), &'static Registration>, ConfigError> {
    let mut map = BTreeMap::new();
    for r in inventory::iter::<Registration> {
        if let Some(prev) = map.insert((r.axis, r.name), r) {
            return Err(ConfigError::DuplicateRegistration {
                axis: r.axis.trait_name(),
                name: r.name.to_string(),
                first: prev.krate.to_string(),
                second: r.krate.to_string(),
            });
        }
    }
    Ok(map)
}

/// Looks a model up by name, with an error that names the missing feature or the closest name.
pub fn lookup(axis: Axis, name: &str) -> Result<&'static Registration, ConfigError> {
    let reg = registry()?;
    if let Some(r) = reg.get(&(axis, name)) {
        return Ok(r);
    }
    if let Some((_, _, feature)) = CATALOGUE.iter().find(|(a, n, _)| *a == axis && *n == name) {
        return Err(ConfigError::NotCompiledIn {
            key: axis.config_key().to_string(),
            name: name.to_string(),
            feature: feature.to_string(),
        });
    }
    let mut known: Vec<&str> = reg.keys().filter(|(a, _)| *a == axis).map(|(_, n)| *n).collect();
    for (a, n, _) in CATALOGUE {
        if *a == axis && !known.contains(n) {
            known.push(n);
        }
    }
    Err(ConfigError::UnknownName {
        key: axis.config_key().to_string(),
        name: name.to_string(),
        suggestion: crate::error::closest(name, known.iter().copied()),
        known: known.join(", "),
    })
}

/// YAML sections claimed by registered models (accepted by the unknown-section check).
pub fn model_sections() -> Vec<&'static str> {
    inventory::iter::<Registration>.into_iter().filter_map(|r| r.section).collect()
}
