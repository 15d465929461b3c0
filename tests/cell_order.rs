//! Re-sorting the gas store into cell order (`Scheduler:cell_sort_interval`) changes where
//! particles sit in memory, not the physics: the same run with and without re-sorts ends
//! with the same particles (matched by ID) in the same state, up to the round-off of summing
//! neighbours in another order.

mod common;
use common::*;
use std::collections::HashMap;

/// Particle ID → (x, y, z, u) from a snapshot's `PartType0`.
fn by_id(path: &std::path::Path) -> (Vec<u64>, HashMap<u64, [f64; 4]>) {
    let d = datasets(path);
    let ids = d["/PartType0/ParticleIDs"].1.clone();
    let x: Vec<f64> = d["/PartType0/Coordinates"].1.iter().map(|&b| f64::from_bits(b)).collect();
    let u: Vec<f64> = d["/PartType0/InternalEnergies"].1.iter().map(|&b| f64::from_bits(b)).collect();
    let m = ids.iter().enumerate().map(|(k, &id)| (id, [x[3 * k], x[3 * k + 1], x[3 * k + 2], u[k]])).collect();
    (ids, m)
}

#[test]
fn cell_order_changes_memory_layout_not_physics() {
    // Sedov blast, 1,024 particles, to t = 0.05 (32 steps over several time bins): strong
    // shock, limiter wake-ups, so every per-particle array must travel with its particle.
    // Re-sorted after every 0.1 particle-updates per particle (most particles sit on long
    // steps here), i.e. many times along the run.
    let tmp = tempfile::tempdir().unwrap();
    let off = problem("sedov", 10, 0.05, 0.05, &["Scheduler:cell_sort_interval=0"]);
    let on = problem("sedov", 10, 0.05, 0.05, &["Scheduler:cell_sort_interval=0.1"]);
    let a = run_on(2, &off, &tmp.path().join("off"), false);
    let b = run_on(2, &on, &tmp.path().join("on"), false);
    assert_eq!(a.cell_sorts, 0);
    assert!(b.cell_sorts >= 5, "only {} re-sorts", b.cell_sorts);
    assert_eq!(a.steps, b.steps, "the time-step hierarchy differs");
    let (ids_a, pa) = by_id(a.snapshots.last().unwrap());
    let (ids_b, pb) = by_id(b.snapshots.last().unwrap());
    assert_ne!(ids_a, ids_b, "re-sorting left the particles in their initial order");
    assert_eq!(pa.len(), pb.len());
    // Round-off only: the summation order of the neighbour sums differs, nothing else. A field
    // left behind by the permutation would put another particle's value here (O(1) errors).
    let (mut dx, mut du) = (0.0f64, 0.0f64);
    for (id, qa) in &pa {
        let qb = pb.get(id).unwrap_or_else(|| panic!("particle {id} lost"));
        for k in 0..3 {
            dx = dx.max((qa[k] - qb[k]).abs());
        }
        du = du.max((qa[3] - qb[3]).abs() / qa[3].abs().max(1e-300));
    }
    eprintln!("  {} re-sorts; max |Δx| {dx:.2e} (box 1), max |Δu|/u {du:.2e}; E_tot {:.15e} vs {:.15e}", b.cell_sorts, a.last.e_tot, b.last.e_tot);
    assert!(dx < 1e-9 && du < 1e-7, "sorted and unsorted runs differ beyond round-off: |Δx| {dx:e}, |Δu|/u {du:e}");
    assert!(((a.last.e_tot - b.last.e_tot) / a.last.e_tot).abs() < 1e-10);
}
