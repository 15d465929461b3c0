//! SPMHD: the hook interface, the direct-induction and the vector-potential formulations.

pub mod scheme;
pub use scheme::{LoopCtx, MhdPair, MhdScheme, NoMhd, SmoothPair};

pub mod dedner;
pub mod diagnostics;
pub mod direct_induction;
pub mod operators;
pub mod resistivity;
pub mod tensile;
pub mod vector_potential;

pub use dedner::{CleaningEvolution, Dedner, NoCleaning};
pub use direct_induction::{DiForce, DiGrad, DirectInduction, MhdParams};
pub use operators::{AntiSymmetric, Symmetric};
pub use resistivity::{Hopkins2016, NoResistivity, Price2018, ResistivityForm};
pub use vector_potential::{VectorPotential, VpDivergence, VpResistivity};

#[cfg(test)]
mod testkit;
#[cfg(test)]
mod validation;
