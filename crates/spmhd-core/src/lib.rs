//! spmhd-core: the traits, particle store, neighbour search, time-line, units, configuration
//! and model registry that every other spmhd crate builds on.

pub mod config;
pub mod cosmology;
pub mod error;
pub mod fft;
pub mod kernel;
pub mod neighbours;
pub mod particles;
pub mod registry;
pub mod scatter;
pub mod timeline;
pub mod traits;
pub mod units;

pub use inventory;
pub use kernel::{Kernel, KernelChoice};
pub use particles::{Mat3, Vec3};

// The always-available kernels register themselves so `spmhd features` lists them.
macro_rules! register_kernel {
    ($($t:ty),*) => {$(
        inventory::submit! {
            registry::Registration {
                axis: registry::Axis::Kernel,
                name: <$t as Kernel>::NAME,
                feature: "(always)",
                krate: "spmhd-core",
                summary: "SWIFT-normalised SPH kernel",
                section: None,
                factory: registry::Factory::Static,
            }
        }
    )*};
}
register_kernel!(kernel::CubicSpline, kernel::QuarticSpline, kernel::QuinticSpline, kernel::WendlandC2, kernel::WendlandC4, kernel::WendlandC6);

inventory::submit! {
    registry::Registration { axis: registry::Axis::MhdScheme, name: "none", feature: "(always)", krate: "spmhd-core", summary: "pure hydrodynamics: no MHD fields allocated, no MHD loop code", section: None, factory: registry::Factory::Static }
}
inventory::submit! {
    registry::Registration { axis: registry::Axis::Gravity, name: "none", feature: "(always)", krate: "spmhd-core", summary: "no self-gravity", section: None, factory: registry::Factory::Static }
}
