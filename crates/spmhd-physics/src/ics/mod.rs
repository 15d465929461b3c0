//! Initial-condition building blocks: lattices, glasses and a reproducible RNG.
//!
//! * [`cubic_lattice`], [`bcc_lattice`] (and the general [`lattice::fill_box`]) tile a
//!   periodic box `[0, Lx) × [0, Ly) × [0, Lz)` with a given number of cells along x;
//! * [`glass`] relaxes a seeded stratified-random start into a glass with < 1 % density
//!   scatter (48-neighbour cubic-spline estimate);
//! * [`Rng`] is xoshiro256** seeded by splitmix64 (no external `rand` dependency);
//! * [`power_spectrum`]: Eisenstein & Hu (1998) linear P(k), σ₈-normalised;
//! * [`cosmo`]: Gaussian random fields, Zel'dovich/2LPT displacements, the Beltrami and
//!   constant seed fields and the [`cosmo_box`] scene (dark matter + gas at z_start).

pub mod cosmo;
pub mod glass;
pub mod lattice;
pub mod power_spectrum;
pub mod rng;

pub use glass::{density_scatter, glass, glass_of_counts, glass_with, Glass, GlassOptions, GLASS_ETA};
pub use lattice::{bcc_cell_for_resolution, bcc_lattice, cubic_lattice, fill_box, lattice_cells, LatticeKind};
pub use rng::Rng;
pub use cosmo::{cosmo_box, cosmo_box_with_info, CosmoBoxInfo, CosmoBoxParams, FieldKind, GasLayout, LinearField};
pub use power_spectrum::{EisensteinHu, LinearPower, PowerSpectrumParams, TransferKind};
