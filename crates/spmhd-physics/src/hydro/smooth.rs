//! The smoothing pass between the gradient and the force loop, for MHD schemes with
//! `MhdScheme::NEEDS_SMOOTHING` (the vector potential's B̄ = Σ m W B / Σ m W). A pure gather
//! over the support H_i = γ_K h_i of each active particle, self pair included; the scheme's
//! `smooth_pair` accumulates and its `end_smooth` (called by the engine) finishes.

use crate::mhd::{MhdScheme, SmoothPair};
use rayon::prelude::*;
use spmhd_core::kernel::Kernel;
use spmhd_core::neighbours::CellGrid;
use spmhd_core::particles::{Gas, MhdFields};

/// Runs the smoothing pass for the `active` particles; one accumulator per active particle,
/// in the order of `active`.
pub fn smooth<K: Kernel, M: MhdScheme>(grid: &CellGrid, gas: &Gas, mhd_fields: &MhdFields, active: &[usize], scheme: &M) -> Vec<M::Smooth> {
    let gk = K::GAMMA[2];
    active
        .par_iter()
        .map(|&i| {
            let hi = gas.h[i];
            let mut acc = M::Smooth::default();
            grid.for_each_within(&gas.x, &gas.x[i], gk * hi, |j, _dx, r2| {
                let (w_i, _) = K::eval3(r2.sqrt(), hi);
                scheme.smooth_pair(gas, mhd_fields, &SmoothPair { i, j, m_j: gas.mass[j], w_i }, &mut acc);
            });
            acc
        })
        .collect()
}
