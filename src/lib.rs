//! `spmhd`: the aggregator crate. It links every compiled-in model crate and drives runs.
//!
//! `inventory` registrations live in link sections of the crate that submits them; a crate
//! that is only listed in `Cargo.toml` but never referenced is not linked, and its
//! registrations silently vanish. This crate therefore names every model crate below with
//! `extern crate … as _` (gated by the feature that brings it), and every binary, test and
//! bench depends on this crate. `tests/registry.rs` checks that each compiled-in catalogue
//! entry is really registered.

pub mod dispatch;
pub mod run;
pub mod validate;
pub mod validate_mhd;
pub mod validate_cosmo;
pub mod bench;

pub extern crate spmhd_core;
pub extern crate spmhd_io;
pub extern crate spmhd_physics;
pub extern crate spmhd_subgrid;

#[cfg(any(feature = "hydro-sphenix", feature = "mhd-direct-induction", feature = "mhd-vector-potential", feature = "gravity-treepm"))]
#[allow(unused_imports)]
use spmhd_physics as _;
#[cfg(any(feature = "cooling-none", feature = "subgrid-none", feature = "cooling-eagle", feature = "subgrid-eagle"))]
#[allow(unused_imports)]
use spmhd_subgrid as _;

/// Cargo features of this crate and whether each is enabled in this build.
pub const FEATURES: &[(&str, bool)] = &[
    ("hydro-sphenix", cfg!(feature = "hydro-sphenix")),
    ("mhd-direct-induction", cfg!(feature = "mhd-direct-induction")),
    ("mhd-vector-potential", cfg!(feature = "mhd-vector-potential")),
    ("gravity-treepm", cfg!(feature = "gravity-treepm")),
    ("cooling-none", cfg!(feature = "cooling-none")),
    ("subgrid-none", cfg!(feature = "subgrid-none")),
    ("cooling-eagle", cfg!(feature = "cooling-eagle")),
    ("subgrid-eagle", cfg!(feature = "subgrid-eagle")),
];

/// Whether a catalogue feature string ("(always)" or a cargo feature) is enabled.
pub fn feature_enabled(feature: &str) -> bool {
    feature == "(always)" || FEATURES.iter().any(|(f, on)| *f == feature && *on)
}

/// Forces the linker to keep the registrations of every linked model crate. Call once at
/// start-up (the CLI does); it also checks for duplicate names.
pub fn registry() -> Result<std::collections::BTreeMap<(spmhd_core::registry::Axis, &'static str), &'static spmhd_core::registry::Registration>, spmhd_core::error::ConfigError> {
    spmhd_core::registry::registry()
}
