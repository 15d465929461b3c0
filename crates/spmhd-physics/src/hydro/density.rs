//! Density loop: smoothing lengths by Newton–Raphson on h³ n(h) = η³ with a bisection
//! fallback (SWIFT `runner_ghost.c`), mass density and the grad-h term
//! f_i = [1 + h_i/(3ρ_i) ∂ρ_i/∂h_i]⁻¹ (Springel & Hernquist 2002; Price 2012 eq. 27).

use super::HydroParams;
use rayon::prelude::*;
use spmhd_core::kernel::Kernel;
use spmhd_core::neighbours::{CellGrid, ListChunk, NeighbourList, LIST_CHUNK};
use spmhd_core::particles::Vec3;

/// Result of the density calculation for one particle.
#[derive(Copy, Clone, Debug, Default)]
pub struct DensityOut {
    pub h: f64,
    pub rho: f64,
    pub f_gradh: f64,
    /// h³ Σ W, to compare with η³.
    pub n_ngb: f64,
    pub converged: bool,
    pub iterations: u32,
    /// Neighbours inside the support.
    pub neighbours: u32,
}

/// Sums over neighbours at fixed h: (n, dn/dh, ρ, dρ/dh, count).
#[inline(always)]
fn sums<K: Kernel>(r2s: &[(f64, f64)], h: f64) -> (f64, f64, f64, f64, u32) {
    let hh = K::GAMMA[2] * h;
    let hh2 = hh * hh;
    let (mut n, mut dn, mut rho, mut drho, mut cnt) = (0.0, 0.0, 0.0, 0.0, 0u32);
    let hinv = 1.0 / h;
    // 1/H once per sum (what `K::eval3(r, h)` would form for every neighbour).
    let inv_support = K::inv_support3(h);
    for &(r2, m) in r2s {
        if r2 < hh2 {
            let r = r2.sqrt();
            let (w, dw) = K::eval3_inv(r, inv_support);
            // ∂W/∂h = −(3W + r ∂W/∂r)/h in 3-D.
            let dwdh = -(3.0 * w + r * dw) * hinv;
            n += w;
            dn += dwdh;
            rho += m * w;
            drho += m * dwdh;
            cnt += 1;
        }
    }
    (n, dn, rho, drho, cnt)
}

/// Reach of the density gather in units of the particle's current support. 1.1 instead of the
/// earlier 1.3 halves the candidates walked per iteration (105 → about 65 for 47 neighbours;
/// docs/performance.md, hotspot 2) at the cost of a regather when h grows by more than 10 %.
pub const GATHER_REACH: f64 = 1.1;

/// Solves for h_i and computes ρ_i and f_i for every particle in `active`.
///
/// Each particle iterates independently (in parallel) on a list of candidate neighbours
/// gathered once within [`GATHER_REACH`]× its current support; the list is regathered if h
/// outgrows it. The sums over r < H visit the same neighbours for any reach ≥ 1; only their
/// order, and so the round-off of h, ρ and f (1e-15 relative in the Sod quick norms), depends on it.
pub fn density<K: Kernel>(
    grid: &CellGrid,
    x: &[Vec3],
    mass: &[f64],
    h_guess: &[f64],
    active: &[usize],
    p: &HydroParams,
) -> Vec<DensityOut> {
    density_impl::<K, false>(grid, x, mass, h_guess, active, p).0
}

/// The final gather of [`density_with_candidates`]: for the k-th active particle, every j
/// (including i itself) with |x_i − x_j| < `reach[k]`, in the cell search's order.
#[derive(Clone, Debug, Default)]
pub struct Candidates {
    pub list: NeighbourList,
    pub reach: Vec<f64>,
}

/// [`density`], also returning each particle's final candidate list, from which
/// [`CellGrid::mutual_list_from_candidates`] makes the gradient and force loops' neighbour
/// list without searching the grid again.
pub fn density_with_candidates<K: Kernel>(
    grid: &CellGrid,
    x: &[Vec3],
    mass: &[f64],
    h_guess: &[f64],
    active: &[usize],
    p: &HydroParams,
) -> (Vec<DensityOut>, Candidates) {
    density_impl::<K, true>(grid, x, mass, h_guess, active, p)
}

fn density_impl<K: Kernel, const KEEP: bool>(
    grid: &CellGrid,
    x: &[Vec3],
    mass: &[f64],
    h_guess: &[f64],
    active: &[usize],
    p: &HydroParams,
) -> (Vec<DensityOut>, Candidates) {
    let eta3 = p.eta.powi(3);
    let one = |buf: &mut Vec<(f64, f64)>, js: &mut Vec<u32>, i: usize| -> (DensityOut, f64) {
        let xi = x[i];
        let mut h = h_guess[i].max(p.h_min).min(p.h_max);
        if !(h > 0.0) || !h.is_finite() {
            h = p.h_max.min(1.0);
        }
        let mut reach = GATHER_REACH * K::GAMMA[2] * h;
        let gather = |buf: &mut Vec<(f64, f64)>, js: &mut Vec<u32>, reach: f64| {
            buf.clear();
            js.clear();
            grid.for_each_within(x, &xi, reach, |j, _, r2| {
                buf.push((r2, mass[j]));
                if KEEP {
                    js.push(j as u32);
                }
            });
        };
        gather(buf, js, reach);
        let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
        let mut out = DensityOut::default();
        let mut converged = false;
        // The sums at the accepted h, when the iteration ends on the tolerance test.
        let mut at_h = None;
        let mut it = 0;
        while it < p.max_iterations {
            it += 1;
            if K::GAMMA[2] * h > reach {
                reach = GATHER_REACH * K::GAMMA[2] * h;
                gather(buf, js, reach);
            }
            let (n, dn, rho_h, drho_h, cnt_h) = sums::<K>(buf, h);
            let h3 = h * h * h;
            let f = h3 * n - eta3;
            let df = 3.0 * h * h * n + h3 * dn;
            if f < 0.0 {
                lo = lo.max(h);
            } else {
                hi = hi.min(h);
            }
            let mut h_new = if df > 0.0 { h - f / df } else { f64::NAN };
            // Newton may leave the bracket or the [h/2, 2h] trust region: bisect instead.
            let bracket_ok = h_new >= lo && h_new <= hi;
            if !(h_new.is_finite() && bracket_ok) {
                h_new = if hi.is_finite() { 0.5 * (lo + hi) } else { 2.0 * h };
            }
            h_new = h_new.clamp(0.5 * h, 2.0 * h);
            if h_new >= p.h_max {
                h = p.h_max;
                converged = true;
                break;
            }
            if h_new <= p.h_min {
                h = p.h_min;
                converged = true;
                break;
            }
            let rel = ((h_new - h) / h).abs();
            if rel < p.h_tolerance {
                // Newton's next step is within the tolerance: accept the h just summed, with its
                // sums, as SWIFT's ghost does (it keeps h_old and its density), instead of
                // moving to h_new and summing once more: a particle whose drifted h is already
                // within the tolerance sums over its candidates once.
                at_h = Some((n, rho_h, drho_h, cnt_h));
                converged = true;
                break;
            }
            h = h_new;
        }
        let (n, rho, drho, cnt) = match at_h {
            Some(s) => s,
            None => {
                if K::GAMMA[2] * h > reach {
                    reach = GATHER_REACH * K::GAMMA[2] * h;
                    gather(buf, js, reach);
                }
                let (n, _, rho, drho, cnt) = sums::<K>(buf, h);
                (n, rho, drho, cnt)
            }
        };
        let omega = 1.0 + h / (3.0 * rho) * drho;
        out.h = h;
        out.rho = rho;
        out.f_gradh = if omega > 1e-3 { 1.0 / omega } else { 1.0 };
        out.n_ngb = h * h * h * n;
        out.converged = converged;
        out.iterations = it;
        out.neighbours = cnt;
        (out, reach)
    };
    if !KEEP {
        let out = active
            .par_iter()
            .map_init(|| (Vec::<(f64, f64)>::new(), Vec::<u32>::new()), |(buf, js), &i| one(buf, js, i).0)
            .collect();
        return (out, Candidates::default());
    }
    // Chunks of consecutive particles, each keeping its final candidate lists; the results
    // are written in place (no serial concatenation of per-chunk vectors).
    let mut out: Vec<DensityOut> = (0..active.len()).into_par_iter().map(|_| DensityOut::default()).collect();
    let mut reach = vec![0.0; active.len()];
    let lists: Vec<ListChunk> = out
        .par_chunks_mut(LIST_CHUNK)
        .zip(reach.par_chunks_mut(LIST_CHUNK))
        .zip(active.par_chunks(LIST_CHUNK))
        .map(|((outs, reach), chunk)| {
            let (mut buf, mut js) = (Vec::new(), Vec::new());
            let mut list = ListChunk::with_capacity(chunk.len(), chunk.len() * 112);
            for (k, &i) in chunk.iter().enumerate() {
                let (o, r) = one(&mut buf, &mut js, i);
                outs[k] = o;
                reach[k] = r;
                list.j.extend_from_slice(&js);
                list.end_query();
            }
            list
        })
        .collect();
    (out, Candidates { list: NeighbourList::from_chunks(lists), reach })
}

#[cfg(test)]
mod tests {
    use super::*;
    use spmhd_core::kernel::{CubicSpline, QuinticSpline, WendlandC2};
    use spmhd_core::neighbours::Domain;

    fn lattice(n: usize) -> Vec<Vec3> {
        let dx = 1.0 / n as f64;
        let mut x = Vec::new();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    x.push(Vec3::new((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx, (k as f64 + 0.5) * dx));
                }
            }
        }
        x
    }

    fn params(eta: f64) -> HydroParams {
        let s: spmhd_core::config::Sph = sph_section(eta);
        HydroParams::from_config(&s, 0.0)
    }

    fn sph_section(eta: f64) -> spmhd_core::config::Sph {
        // Build the SPH section through the real config path so defaults stay in one place.
        let yaml = format!(
            "MetaData: {{run_name: t}}\nTimeIntegration: {{time_begin: 0, time_end: 1, dt_min: 1e-9, dt_max: 1}}\nSnapshots: {{basename: s, delta_time: 1}}\nStatistics: {{delta_time: 1}}\nSPH: {{resolution_eta: {eta}, CFL_condition: 0.1}}\nInitialConditions: {{problem: sod}}\n"
        );
        spmhd_core::config::Config::from_yaml(&yaml, "test", &[]).unwrap().sph
    }

    fn check<K: Kernel>(eta: f64, rho_tol: f64) {
        let n = 12;
        let x = lattice(n);
        let m = vec![1.0 / x.len() as f64; x.len()];
        let d = Domain::periodic(Vec3::new(1.0, 1.0, 1.0));
        let grid = CellGrid::build(d, &x, 0.1, 64);
        // Start far from the answer to exercise the bracketing.
        let h0 = vec![0.3 / n as f64; x.len()];
        let act: Vec<usize> = (0..x.len()).collect();
        let p = params(eta);
        let out = density::<K>(&grid, &x, &m, &h0, &act, &p);
        for o in &out {
            assert!(o.converged, "{} not converged", K::NAME);
            // The iteration stops when |Δh|/h < 1e-4, so h³n matches η³ to ~3e-4.
            assert!((o.n_ngb / eta.powi(3) - 1.0).abs() < 1e-3, "{}: {}", K::NAME, o.n_ngb);
            // Uniform lattice, unit mean density: the SPH estimate is biased by the kernel's
            // finite-N error, < 1 % for the B-splines but ≈ +2 % for Wendland C2 at 57
            // neighbours (its self-contribution bias, Dehnen & Aly 2012 §5).
            assert!((o.rho - 1.0).abs() < rho_tol, "{}: rho {}", K::NAME, o.rho);
        }
    }

    #[test]
    fn smoothing_lengths_converge_on_lattice() {
        check::<CubicSpline>(1.2348, 1e-2);
        check::<WendlandC2>(1.2348, 2.5e-2);
        check::<QuinticSpline>(1.2, 1e-2);
    }

    /// A guess that already solves h³n = η³ within `SPH:h_tolerance` is kept, with the sums at
    /// it: one pass over the candidates (SWIFT's ghost keeps h_old and its density), and ρ, f
    /// and the neighbour count are those of a direct sum at that h.
    #[test]
    fn converged_guess_is_accepted_after_one_pass() {
        let n = 10;
        let dx = 1.0 / n as f64;
        // A perturbed lattice, so that ρ depends on h at each particle.
        let x: Vec<Vec3> = lattice(n)
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let s = k as f64;
                p + Vec3::new((1.3 * s).sin(), (2.1 * s).cos(), (0.7 * s).sin()) * (0.2 * dx)
            })
            .collect();
        let m = vec![1.0 / x.len() as f64; x.len()];
        let d = Domain::periodic(Vec3::new(1.0, 1.0, 1.0));
        let grid = CellGrid::build(d, &x, 0.1, 64);
        let act: Vec<usize> = (0..x.len()).collect();
        let p = params(1.2348);
        let first = density::<CubicSpline>(&grid, &x, &m, &vec![0.5 * dx; x.len()], &act, &p);
        assert!(first.iter().all(|o| o.converged && o.iterations > 1), "the cold start must iterate");
        let h1: Vec<f64> = first.iter().map(|o| o.h).collect();
        let second = density::<CubicSpline>(&grid, &x, &m, &h1, &act, &p);
        for (i, o) in second.iter().enumerate() {
            assert!(o.converged);
            assert_eq!(o.iterations, 1, "particle {i} re-iterated from its own converged h");
            assert_eq!(o.h, h1[i], "particle {i}: the accepted h moved");
            // Direct sum at that h, in another order: equal to round-off.
            let (mut rho, mut cnt) = (0.0, 0u32);
            for j in 0..x.len() {
                let r = d.separation(&x[i], &x[j]).norm();
                let (w, _) = CubicSpline::eval3(r, o.h);
                if w > 0.0 {
                    rho += m[j] * w;
                    cnt += 1;
                }
            }
            assert!((o.rho - rho).abs() < 1e-13 * rho, "particle {i}: rho {} vs direct {rho}", o.rho);
            assert_eq!(o.neighbours, cnt);
            assert!(o.f_gradh > 0.5 && o.f_gradh < 1.5);
        }
    }
}
