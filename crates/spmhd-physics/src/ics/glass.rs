//! Relaxed particle "glass" in a periodic box.
//!
//! A glass is a disordered particle distribution whose SPH density is uniform to well below a
//! per cent, with no preferred directions (unlike a lattice) and without the Poisson noise of
//! random positions. SWIFT downloads pre-made `glassCube_N` files (swift-mhd-notes §3); we make
//! our own:
//!
//! 1. Start from a *stratified random* set: one uniformly random point inside each cell of an
//!    `n_x × n_y × n_z` cubic grid (seeded [`Rng`], so no lattice remains visible but the
//!    large-scale Poisson fluctuations of fully random points are already absent).
//! 2. Relax by repeated small displacements down the gradient of a short-range repulsive
//!    energy `E = Σ_pairs (1 − r/r_c)³`, r_c = 2 × mean spacing: each particle moves by
//!    `δx_i = κ Δ Σ_j (1 − r_ij/r_c)² r̂_ij` (away from its neighbours; minimum-image
//!    separations, neighbours from [`CellGrid`]). This is the SPH pressure force of a P ∝ ρ²
//!    gas for a kernel whose gradient stays finite at r → 0: the cubic spline's own gradient
//!    vanishes there and would leave close pairs together. The step `κ` is adapted (grown by
//!    10 % after an accepted step, halved and the step undone when E rises), and every
//!    displacement is capped at 0.1 of the mean spacing Δ.
//! 3. Stop when the relative rms scatter of the SPH density `Σ_j W(r_ij, h)` with the cubic
//!    spline (M4) at `h = η Δ`, η = 1.2348 (≈ 48 neighbours, SWIFT convention,
//!    swift-mhd-notes §2.3), is below the target (default 0.5 %, safely under 1 %), after at
//!    least 50 steps (the smoothed density flattens before the closest pairs have separated).
//!    Typical result: 16³ particles reach 0.4 % scatter and a minimum pair separation of
//!    0.85 Δ in 50 steps (≈ 0.3–0.8 s in the opt-level-2 test profile).
//!
//! Every per-particle sum runs over the neighbours in the grid's fixed order, so the result is
//! bit-for-bit deterministic for a given seed regardless of the number of rayon threads.

use super::rng::Rng;
use rayon::prelude::*;
use spmhd_core::kernel::{CubicSpline, Kernel};
use spmhd_core::neighbours::{CellGrid, Domain};
use spmhd_core::particles::Vec3;

/// Resolution parameter η used for the glass density estimate (≈ 48 cubic-spline neighbours).
pub const GLASS_ETA: f64 = 1.2348;

/// Tuning of the glass relaxation.
#[derive(Clone, Debug)]
pub struct GlassOptions {
    /// Stop once the relative rms density scatter is below this.
    pub target_scatter: f64,
    /// Give up after this many relaxation steps (the result then has `converged == false`).
    pub max_iterations: usize,
    /// η of the density estimate (h = η × mean spacing).
    pub eta: f64,
    /// Largest displacement per step, in units of the mean inter-particle spacing.
    pub max_step: f64,
    /// Range r_c of the soft-sphere repulsion, in units of the mean inter-particle spacing.
    pub repulsion_range: f64,
    /// Relax at least this many steps even if the density target is met earlier (the
    /// kernel-smoothed density becomes flat before close pairs have separated).
    pub min_iterations: usize,
}

impl Default for GlassOptions {
    fn default() -> Self {
        Self { target_scatter: 5e-3, max_iterations: 2000, eta: GLASS_ETA, max_step: 0.1, repulsion_range: 2.0, min_iterations: 50 }
    }
}

/// A relaxed glass.
#[derive(Clone, Debug)]
pub struct Glass {
    /// Particle positions in [0, L) (periodic).
    pub positions: Vec<Vec3>,
    /// Box side lengths.
    pub size: Vec3,
    /// Relative rms scatter of the 48-neighbour cubic-spline density of the returned positions.
    pub density_scatter: f64,
    /// Scatter of the initial (stratified random) distribution, for reference.
    pub initial_scatter: f64,
    /// Relaxation steps taken.
    pub iterations: usize,
    /// Whether `density_scatter < target_scatter` was reached.
    pub converged: bool,
}

/// Particles along each axis of a glass with `n_side` particles along x.
pub fn glass_counts(n_side: usize, size: Vec3) -> [usize; 3] {
    super::lattice::lattice_cells(n_side, size)
}

/// Relaxed glass with `n_side` particles along x (and `round(n_side L_k/L_x)` along the other
/// axes) in the periodic box `[0, size)`, from `seed`. See the module docs.
pub fn glass(n_side: usize, size: Vec3, seed: u64) -> Glass {
    glass_with(n_side, size, seed, &GlassOptions::default())
}

/// [`glass`] with explicit options.
pub fn glass_with(n_side: usize, size: Vec3, seed: u64, opt: &GlassOptions) -> Glass {
    glass_of_counts(glass_counts(n_side, size), size, seed, opt)
}

/// Relaxed glass of `cells[0] × cells[1] × cells[2]` particles (one stratified random start
/// point per cell of that grid) in the periodic box `[0, size)`: [`glass_with`] with the
/// per-axis counts given instead of derived from the count along x.
pub fn glass_of_counts(cells: [usize; 3], size: Vec3, seed: u64, opt: &GlassOptions) -> Glass {
    let n = cells[0] * cells[1] * cells[2];
    let domain = Domain::periodic(size);
    let volume = size[0] * size[1] * size[2];
    let nbar = n as f64 / volume;
    let spacing = nbar.powf(-1.0 / 3.0);
    let h = opt.eta * spacing;
    let support = CubicSpline::GAMMA[2] * h;
    assert!(
        2.0 * support < size.min(),
        "glass: kernel support {support} too large for the box {size:?} (use more particles)"
    );

    // 1. Stratified random start.
    let mut rng = Rng::new(seed);
    let d = Vec3::new(size[0] / cells[0] as f64, size[1] / cells[1] as f64, size[2] / cells[2] as f64);
    let mut x = Vec::with_capacity(n);
    for i in 0..cells[0] {
        for j in 0..cells[1] {
            for k in 0..cells[2] {
                let mut p = Vec3::new(
                    (i as f64 + rng.uniform()) * d[0],
                    (j as f64 + rng.uniform()) * d[1],
                    (k as f64 + rng.uniform()) * d[2],
                );
                domain.wrap(&mut p);
                x.push(p);
            }
        }
    }

    // 2. Relaxation: descend the soft-sphere energy E = Σ_pairs (1 − r/r_c)³ with r_c = 2 × mean
    //    spacing, whose force (1 − r/r_c)² stays finite as r → 0 and so separates close pairs
    //    (the cubic-spline gradient vanishes at r = 0 and would leave them together).
    let r_c = opt.repulsion_range * spacing;
    let max_disp = opt.max_step * spacing;
    let mut kappa = 0.1;
    let (kappa_min, kappa_max) = (1e-3, 1.0);
    let mut st = relax_state(&domain, &x, h, support, r_c, nbar);
    let initial_scatter = st.scatter;
    let mut iterations = 0;
    let mut prev_x = x.clone();
    while (st.scatter >= opt.target_scatter || iterations < opt.min_iterations) && iterations < opt.max_iterations {
        iterations += 1;
        prev_x.clone_from(&x);
        let step = kappa * spacing;
        x.par_iter_mut().zip(st.force.par_iter()).for_each(|(p, f)| {
            let mut dx = step * f;
            let len = dx.norm();
            if len > max_disp {
                dx *= max_disp / len;
            }
            *p += dx;
            domain.wrap(p);
        });
        let next = relax_state(&domain, &x, h, support, r_c, nbar);
        if next.energy > st.energy && kappa > kappa_min {
            // Overshoot: undo the step and retry with a smaller one.
            x.clone_from(&prev_x);
            kappa = (kappa * 0.5).max(kappa_min);
            continue;
        }
        kappa = (kappa * 1.1).min(kappa_max);
        st = next;
    }
    Glass {
        positions: x,
        size,
        density_scatter: st.scatter,
        initial_scatter,
        iterations,
        converged: st.scatter < opt.target_scatter,
    }
}

struct RelaxState {
    /// Relative rms scatter of the normalised cubic-spline density.
    scatter: f64,
    /// Soft-sphere energy Σ_i Σ_{j≠i} (1 − r/r_c)³ (twice the pair sum).
    energy: f64,
    /// Repulsive force Σ_j (1 − r_ij/r_c)² r̂_ij on each particle.
    force: Vec<Vec3>,
}

fn relax_state(domain: &Domain, x: &[Vec3], h: f64, support: f64, r_c: f64, nbar: f64) -> RelaxState {
    let reach = support.max(r_c);
    let grid = CellGrid::build(*domain, x, 0.5 * reach, 256);
    let res: Vec<(f64, f64, Vec3)> = x
        .par_iter()
        .map(|xi| {
            let mut rho = 0.0;
            let mut e = 0.0;
            let mut f = Vec3::zeros();
            grid.for_each_within(x, xi, reach, |_, dx, r2| {
                let r = r2.sqrt();
                rho += CubicSpline::eval3(r, h).0;
                if r > 0.0 && r < r_c {
                    let t = 1.0 - r / r_c;
                    e += t * t * t;
                    f += dx * (t * t / r);
                }
            });
            (rho / nbar, e, f)
        })
        .collect();
    let n = res.len() as f64;
    let mean = res.iter().map(|r| r.0).sum::<f64>() / n;
    let var = res.iter().map(|r| (r.0 / mean - 1.0).powi(2)).sum::<f64>() / n;
    RelaxState {
        scatter: var.sqrt(),
        energy: res.iter().map(|r| r.1).sum(),
        force: res.into_iter().map(|r| r.2).collect(),
    }
}

/// Relative rms scatter of the cubic-spline density (h = η × mean spacing) of any periodic
/// particle set — the diagnostic the glass is relaxed against.
pub fn density_scatter(x: &[Vec3], size: Vec3, eta: f64) -> f64 {
    let domain = Domain::periodic(size);
    let nbar = x.len() as f64 / (size[0] * size[1] * size[2]);
    let h = eta * nbar.powf(-1.0 / 3.0);
    relax_state(&domain, x, h, CubicSpline::GAMMA[2] * h, 2.0 / nbar.cbrt(), nbar).scatter
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ics::lattice::tests::min_periodic_spacing;
    use std::time::Instant;

    #[test]
    fn glass_16_cubed_relaxes_below_one_percent() {
        let size = Vec3::new(1.0, 1.0, 1.0);
        let t0 = Instant::now();
        let g = glass(16, size, 12345);
        let dt = t0.elapsed().as_secs_f64();
        eprintln!(
            "glass 16^3: scatter {:.3e} (initial {:.3e}) after {} iterations in {:.2} s",
            g.density_scatter, g.initial_scatter, g.iterations, dt
        );
        assert_eq!(g.positions.len(), 4096);
        assert!(g.converged);
        assert!(g.density_scatter < 0.01, "scatter {}", g.density_scatter);
        assert!(g.initial_scatter > 0.03, "the start should be noisy: {}", g.initial_scatter);
        // Independent re-evaluation of the diagnostic.
        let s = density_scatter(&g.positions, size, GLASS_ETA);
        assert!((s - g.density_scatter).abs() < 1e-12);
        for p in &g.positions {
            for k in 0..3 {
                assert!(p[k] >= 0.0 && p[k] < size[k]);
            }
        }
        // A glass has no close pairs: minimum separation a sizeable fraction of the spacing.
        let spacing = 1.0 / 16.0;
        let smin = min_periodic_spacing(&g.positions, size, spacing);
        eprintln!("glass 16^3 min spacing / mean spacing = {:.3}", smin / spacing);
        assert!(smin > 0.6 * spacing, "min spacing {smin}");
        assert!(dt < 20.0, "glass took {dt} s");
    }

    #[test]
    fn glass_is_deterministic_and_seed_dependent() {
        let size = Vec3::new(1.0, 0.5, 0.5);
        let a = glass(12, size, 7);
        let b = glass(12, size, 7);
        let c = glass(12, size, 8);
        assert_eq!(a.positions.len(), 12 * 6 * 6);
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.iterations, b.iterations);
        assert_ne!(a.positions, c.positions);
        assert!(a.converged && c.converged, "{} {}", a.density_scatter, c.density_scatter);
    }
}
