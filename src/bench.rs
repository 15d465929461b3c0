//! `spmhd bench`: times the density, gradient and force loops and a whole engine step on a
//! uniform periodic glass, at several rayon thread counts, and reports SWIFT-comparable rates.
//!
//! Set-up: `n³` particles of a relaxed glass ([`spmhd_physics::ics::glass`], fixed seed
//! [`GLASS_SEED`]; relaxed once and cached on disk, see [`cache_dir`]) in the periodic unit box,
//! ρ = 1, P = 1, γ = 5/3, Gaussian velocities of σ = 1 % of c_s per component. With `mhd`, a
//! uniform field at plasma β = 1 along (1, ½, ¼)/|·| with a 1 % Gaussian perturbation and the
//! default direct-induction scheme (symmetric ∇·B operator, Dedner cleaning, Hopkins 2016
//! switch). Resolution η = 1.2348 (48 neighbours with the cubic spline, SWIFT convention).
//!
//! For each thread count a dedicated rayon pool is built and every measurement runs inside
//! `pool.install`. Rows:
//! * `grid`: the cell-grid build the engine does before each loop (serial);
//! * `density`: h iteration to `SPH:h_tolerance` from the IC guess h = η Δ (what the first step
//!   does); `density-warm`: the same from the converged h at unchanged positions (the worst case
//!   of a static region: it exposes the strict-bracket bisection of the h iteration, see
//!   docs/performance.md);
//! * `neighbour-list`: the mutual neighbour list (r < max(H_i, H_j)) the engine builds once per
//!   step from the density loop's final candidates; `list-search`: the same list from a cell
//!   search (the engine's path where the candidates do not reach past every support);
//! * `gradient`, `force`: the loops on the converged state and its neighbour list, all
//!   particles active;
//! * `step-first`: `Engine::step()` on a fresh engine (density + gradient + force for every
//!   particle, plus EOS, grids, time steps); `step`: a later step with every particle active
//!   (`fixed_dt`), which adds drift and kicks.
//!
//! Metrics: particle-updates per second N / wall; neighbour interactions per second per core
//! N ⟨N_ngb⟩ / (wall × threads), with ⟨N_ngb⟩ the mean number of neighbours j ≠ i the loop
//! visits inside the support (density, gradient: r < H_i; force: r < max(H_i, H_j); a step: the
//! sum of the three); CPU µs per particle-update wall × threads / N (SWIFT's figure of merit).
//! Wall times are the best of `repeat` runs; the median is reported alongside, and the process
//! CPU time of the best run (robust against waiting for a core on a shared machine).
//!
//! Environment: `SPMHD_BENCH_JSON` (JSON output path), `SPMHD_BENCH_CACHE` (glass cache
//! directory), `SPMHD_BENCH_ICS=lattice` (jittered lattice instead of the glass),
//! `SPMHD_BENCH_ONLY=density,force,...` (time only these rows and skip the neighbour census:
//! for `perf record` of a single loop).

use crate::dispatch::{dispatch, select, SchemeVisitor};
use crate::run::{hydro_params, RunError};
use rayon::prelude::*;
use spmhd_core::config::Config;
use spmhd_core::kernel::Kernel;
use spmhd_core::neighbours::{CellGrid, Domain, NeighbourList};
use spmhd_core::particles::{Gas, MhdFields, Particles, Vec3};
use spmhd_physics::engine::{Engine, IntegratorParams, Phase};
use spmhd_physics::hydro::density::{density, density_with_candidates, Candidates, DensityOut};
use spmhd_physics::hydro::force::{force, ForceOut};
use spmhd_physics::hydro::gradient::{gradient, GradientOut};
use spmhd_physics::hydro::pair_cache::PairCache;
use spmhd_physics::hydro::HydroParams;
use spmhd_physics::ics::{glass_with, GlassOptions, Rng};
use spmhd_physics::mhd::MhdScheme;
use spmhd_physics::scene::Scene;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// What `spmhd bench` measures (from the command line).
pub struct BenchRequest {
    pub n_side: usize,
    pub repeat: usize,
    pub threads: Vec<usize>,
    pub kernel: String,
    pub mhd: bool,
}

/// Seed of the benchmark glass.
pub const GLASS_SEED: u64 = 0x5EED_BE4C;
/// Resolution η (48 cubic-spline neighbours).
pub const ETA: f64 = 1.2348;
/// Adiabatic index, pressure and density of the benchmark gas.
pub const GAMMA: f64 = 5.0 / 3.0;
pub const PRESSURE: f64 = 1.0;
/// Relative velocity and field noise.
pub const NOISE: f64 = 0.01;

/// Where relaxed glasses are cached: `$SPMHD_BENCH_CACHE`, else `target/spmhd-bench` below the
/// current directory.
pub fn cache_dir() -> PathBuf {
    std::env::var_os("SPMHD_BENCH_CACHE").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("target").join("spmhd-bench"))
}

/// Benchmark positions and how they were made.
#[derive(Clone, Debug)]
pub struct BenchIcs {
    pub n_side: usize,
    pub positions: Vec<Vec3>,
    /// Human-readable provenance ("glass, 0.48 % scatter, 120 steps (cached …)").
    pub description: String,
    pub density_scatter: f64,
    /// Seconds spent making them (0 when read from the cache).
    pub make_seconds: f64,
}

const CACHE_MAGIC: &[u8; 8] = b"SPMHDGL1";

fn cache_path(n_side: usize) -> PathBuf {
    cache_dir().join(format!("glass-n{n_side}-seed{GLASS_SEED:x}.bin"))
}

fn read_cache(n_side: usize) -> Option<(Vec<Vec3>, f64, u64)> {
    let bytes = std::fs::read(cache_path(n_side)).ok()?;
    let u = |k: usize| -> Option<u64> { Some(u64::from_le_bytes(bytes.get(8 + 8 * k..16 + 8 * k)?.try_into().ok()?)) };
    if bytes.get(..8)? != CACHE_MAGIC || u(0)? != n_side as u64 || u(1)? != GLASS_SEED {
        return None;
    }
    let count = u(2)? as usize;
    let scatter = f64::from_bits(u(3)?);
    let iterations = u(4)?;
    if count != n_side.pow(3) || bytes.len() != 8 + 8 * (5 + 3 * count) {
        return None;
    }
    let x = (0..count).map(|i| Vec3::new(f64::from_bits(u(5 + 3 * i).unwrap()), f64::from_bits(u(6 + 3 * i).unwrap()), f64::from_bits(u(7 + 3 * i).unwrap()))).collect();
    Some((x, scatter, iterations))
}

fn write_cache(n_side: usize, x: &[Vec3], scatter: f64, iterations: u64) -> std::io::Result<()> {
    let mut b = Vec::with_capacity(8 + 8 * (5 + 3 * x.len()));
    b.extend_from_slice(CACHE_MAGIC);
    for v in [n_side as u64, GLASS_SEED, x.len() as u64, scatter.to_bits(), iterations] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for p in x {
        for k in 0..3 {
            b.extend_from_slice(&p[k].to_bits().to_le_bytes());
        }
    }
    let path = cache_path(n_side);
    std::fs::create_dir_all(cache_dir())?;
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, b)?;
    std::fs::rename(tmp, path)
}

/// The `n_side³` glass of the benchmark: read from the cache, else relaxed (at most 400
/// relaxation steps; it need not reach the 0.5 % target to be representative) and cached.
/// `SPMHD_BENCH_ICS=lattice` gives a cubic lattice jittered by ±10 % of the spacing instead.
pub fn bench_ics(n_side: usize) -> BenchIcs {
    let size = Vec3::new(1.0, 1.0, 1.0);
    if std::env::var("SPMHD_BENCH_ICS").is_ok_and(|v| v == "lattice") {
        let mut rng = Rng::new(GLASS_SEED);
        let d = 1.0 / n_side as f64;
        let domain = Domain::periodic(size);
        let mut x = spmhd_physics::ics::cubic_lattice(n_side, size);
        for p in &mut x {
            for k in 0..3 {
                p[k] += rng.range(-0.1, 0.1) * d;
            }
            domain.wrap(p);
        }
        let s = spmhd_physics::ics::density_scatter(&x, size, ETA);
        return BenchIcs { n_side, positions: x, description: format!("cubic lattice jittered by ±0.1 Δ ({:.2} % density scatter)", 100.0 * s), density_scatter: s, make_seconds: 0.0 };
    }
    if let Some((x, s, it)) = read_cache(n_side) {
        return BenchIcs {
            n_side,
            positions: x,
            description: format!("glass, seed {GLASS_SEED:#x}, {:.2} % density scatter after {it} relaxation steps (cached in {})", 100.0 * s, cache_path(n_side).display()),
            density_scatter: s,
            make_seconds: 0.0,
        };
    }
    let t0 = Instant::now();
    let opt = GlassOptions { max_iterations: 400, ..Default::default() };
    let g = glass_with(n_side, size, GLASS_SEED, &opt);
    let dt = t0.elapsed().as_secs_f64();
    let cached = match write_cache(n_side, &g.positions, g.density_scatter, g.iterations as u64) {
        Ok(()) => format!("cached in {}", cache_path(n_side).display()),
        Err(e) => format!("not cached: {e}"),
    };
    BenchIcs {
        n_side,
        description: format!("glass, seed {GLASS_SEED:#x}, {:.2} % density scatter after {} relaxation steps (made in {dt:.1} s, {cached})", 100.0 * g.density_scatter, g.iterations),
        density_scatter: g.density_scatter,
        positions: g.positions,
        make_seconds: dt,
    }
}

/// The benchmark scene on `ics`: uniform ρ = 1, P = 1, small random velocities (and field).
pub fn bench_scene(ics: &BenchIcs, mhd: bool) -> Scene {
    let n = ics.positions.len();
    let size = Vec3::new(1.0, 1.0, 1.0);
    let rho = 1.0;
    let u = PRESSURE / ((GAMMA - 1.0) * rho);
    let cs = (GAMMA * PRESSURE / rho).sqrt();
    let m = rho / n as f64;
    let h = ETA * (m / rho).cbrt();
    let mut rng = Rng::new(GLASS_SEED ^ 0xF00D);
    let mut gas = Gas::new(n, mhd);
    // β = 2 μ0 P / B² = 1 with μ0 = 1.
    let b_dir = Vec3::new(1.0, 0.5, 0.25).normalize();
    let b0 = (2.0 * PRESSURE).sqrt();
    let mut b = Vec::with_capacity(if mhd { n } else { 0 });
    for i in 0..n {
        gas.x[i] = ics.positions[i];
        let v = Vec3::new(rng.normal(), rng.normal(), rng.normal()) * (NOISE * cs);
        gas.v[i] = v;
        gas.v_full[i] = v;
        gas.mass[i] = m;
        gas.rho[i] = rho;
        gas.h[i] = h;
        gas.u[i] = u;
        gas.u_full[i] = u;
        if mhd {
            b.push(b0 * (b_dir + Vec3::new(rng.normal(), rng.normal(), rng.normal()) * NOISE));
        }
    }
    Scene {
        name: format!("bench-{}", ics.n_side),
        particles: Particles { gas, ..Default::default() },
        domain: Domain::periodic(size),
        gamma: GAMMA,
        b_initial: mhd.then_some(b),
        t_end: 1.0,
        mu_0: 1.0,
    }
}

/// The configuration the benchmark dispatches on (kernel, and direct induction with `mhd`).
pub fn bench_config(kernel: &str, mhd: bool) -> Result<Config, RunError> {
    let mut y = format!(
        "MetaData: {{ run_name: bench }}
InternalUnitSystem: {{ UnitMass_in_cgs: 1, UnitLength_in_cgs: 1, UnitVelocity_in_cgs: 1, UnitCurrent_in_cgs: 1, UnitTemp_in_cgs: 1 }}
TimeIntegration: {{ time_begin: 0, time_end: 1, dt_min: 1e-12, dt_max: 1e-2 }}
Snapshots: {{ basename: bench, delta_time: 1 }}
Statistics: {{ delta_time: 1 }}
SPH: {{ resolution_eta: {ETA}, CFL_condition: 0.1, adiabatic_index: {GAMMA} }}
InitialConditions: {{ problem: bench-glass }}
PhysicalConstants: {{ mu_0: 1.0 }}
"
    );
    if mhd {
        y.push_str("MHD: { monopole_subtraction: 1.0, artificial_diffusion: 1.0, hyperbolic_dedner: 1.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0 }\n");
        let _ = writeln!(y, "Schemes: {{ kernel: {kernel}, mhd: direct-induction, divergence_operator: symmetric, cleaning: dedner, resistivity: hopkins2016 }}");
    } else {
        let _ = writeln!(y, "Schemes: {{ kernel: {kernel} }}");
    }
    Ok(Config::from_yaml(&y, "bench", &[])?)
}

/// Integrator settings of the benchmark: one global fixed step, so every step is all-active.
pub fn bench_integrator() -> IntegratorParams {
    IntegratorParams { t_begin: 0.0, t_end: 1.0, dt_min: 1e-12, dt_max: 1e-2, cfl: 0.1, max_delta_bin: 2, limiter: true, fixed_dt: Some(1e-5) }
}

/// Cell grid over `x` with supports `γ_K h`, built exactly as `Engine` builds it.
pub fn engine_grid<K: Kernel>(domain: Domain, x: &[Vec3], h: &[f64]) -> (CellGrid, Vec<f64>) {
    let support: Vec<f64> = h.iter().map(|h| K::GAMMA[2] * h).collect();
    let n = x.len().max(1) as f64;
    let l = domain.size;
    let mean_sep = (l[0] * l[1] * l[2] / n).cbrt();
    let mut s = support.clone();
    let mid = s.len() / 2;
    let med = if s.is_empty() { mean_sep } else { *s.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1 };
    let cell = (spmhd_physics::engine::CELL_OVER_SUPPORT * med).max(mean_sep);
    let mut grid = CellGrid::build(domain, x, cell, 256);
    grid.set_radii(&support);
    (grid, support)
}

/// Mean neighbour counts of a state (j ≠ i).
#[derive(Clone, Copy, Debug, Default)]
pub struct NeighbourStats {
    /// r < H_i (density and gradient kernel sums).
    pub gather: f64,
    /// r < max(H_i, H_j) (the pairs the gradient and force loops visit).
    pub mutual: f64,
    /// Candidates the density loop gathers once, within GATHER_REACH × H_guess (incl. self).
    pub density_candidates: f64,
    /// Σ_i of the counts, for exact interaction totals.
    pub total_gather: u64,
    pub total_mutual: u64,
}

/// A converged benchmark state and the inputs of each loop, ready to be timed.
pub struct Fixture<K: Kernel, M: MhdScheme> {
    pub engine: Engine<K, M>,
    /// The IC smoothing lengths (the density loop's guess in the first step).
    pub h_guess: Vec<f64>,
    /// Grid over the IC supports (density loop input).
    pub grid_guess: CellGrid,
    /// Grid, supports and signal speeds of the converged state (gradient and force inputs).
    pub grid: CellGrid,
    pub support: Vec<f64>,
    /// Mutual neighbour list of every particle (gradient and force input).
    pub ngb: NeighbourList,
    /// The density loop's final candidate lists on the converged state (the list's input).
    pub candidates: Candidates,
    /// Signal speeds and reciprocals of the converged state ([`PairCache`]).
    pub pair_cache: PairCache,
    pub all: Vec<usize>,
    pub empty_mhd: MhdFields,
}

impl<K: Kernel, M: MhdScheme> Fixture<K, M> {
    /// Builds an engine on `scene`, takes its first step (every particle active) and prepares
    /// the loop inputs. Runs on the current rayon pool.
    pub fn new(scene: Scene, hp: HydroParams, scheme: M) -> Result<Self, RunError> {
        let h_guess = scene.particles.gas.h.clone();
        let grid_guess = CellGrid::build(scene.domain, &[], 1.0, 1);
        let mut engine = Engine::<K, M>::new(scene, hp, bench_integrator(), scheme, &[], &[]);
        engine.step()?;
        let mut f = Self { engine, h_guess, grid_guess, grid: CellGrid::build(Domain::periodic(Vec3::new(1.0, 1.0, 1.0)), &[], 1.0, 1), support: Vec::new(), ngb: NeighbourList::default(), candidates: Candidates::default(), pair_cache: PairCache::default(), all: Vec::new(), empty_mhd: MhdFields::default() };
        f.refresh();
        Ok(f)
    }

    /// Recomputes grid, supports and signal speeds from the engine's current state.
    pub fn refresh(&mut self) {
        {
            let gas = &mut self.engine.state.particles.gas;
            if let Some(m) = gas.mhd.as_mut() {
                spmhd_physics::mhd::tensile::refresh_plasma_beta(m, &gas.rho, &gas.pressure, self.engine.ctx.mu_0);
                spmhd_physics::mhd::resistivity::refresh_alfven_speed(m, &gas.rho, self.engine.ctx.mu_0);
            }
        }
        let gas = &self.engine.state.particles.gas;
        let (grid, support) = engine_grid::<K>(self.engine.state.domain, &gas.x, &gas.h);
        self.grid_guess = engine_grid::<K>(self.engine.state.domain, &gas.x, &self.h_guess).0;
        let m = gas.mhd.as_ref().unwrap_or(&self.empty_mhd);
        let c_fast = (0..gas.len()).map(|i| self.engine.scheme.fast_speed(gas, m, i, &self.engine.ctx)).collect();
        self.pair_cache = PairCache::new::<K>(gas, c_fast);
        self.all = (0..gas.len()).collect();
        self.candidates = density_with_candidates::<K>(&grid, &gas.x, &gas.mass, &gas.h, &self.all, &self.engine.hydro).1;
        self.ngb = grid.mutual_list_from_candidates(&gas.x, &support, &self.all, &self.candidates.list, &self.candidates.reach);
        self.grid = grid;
        self.support = support;
    }

    /// The mutual neighbour list the engine builds once per step for gradient and force, from
    /// the density loop's candidates.
    pub fn neighbour_list(&self) -> NeighbourList {
        let gas = &self.engine.state.particles.gas;
        self.grid.mutual_list_from_candidates(&gas.x, &self.support, &self.all, &self.candidates.list, &self.candidates.reach)
    }

    /// The same list from a fresh cell search (what a step costs where the candidates do not
    /// reach past every support, e.g. in clustered boxes).
    pub fn neighbour_search_list(&self) -> NeighbourList {
        let gas = &self.engine.state.particles.gas;
        self.grid.mutual_list(&gas.x, &self.support, &self.all)
    }

    pub fn n(&self) -> usize {
        self.all.len()
    }

    /// The grid build the engine performs before a loop.
    pub fn build_grid(&self) -> (CellGrid, Vec<f64>) {
        let gas = &self.engine.state.particles.gas;
        engine_grid::<K>(self.engine.state.domain, &gas.x, &gas.h)
    }

    /// Density loop from the IC guess (as in the first step).
    pub fn density_cold(&self) -> Vec<DensityOut> {
        let gas = &self.engine.state.particles.gas;
        density::<K>(&self.grid_guess, &gas.x, &gas.mass, &self.h_guess, &self.all, &self.engine.hydro)
    }

    /// Density loop from the converged h (a steady-state step).
    pub fn density_warm(&self) -> Vec<DensityOut> {
        let gas = &self.engine.state.particles.gas;
        density::<K>(&self.grid, &gas.x, &gas.mass, &gas.h, &self.all, &self.engine.hydro)
    }

    pub fn gradient(&self) -> Vec<GradientOut<M::Grad>> {
        let gas = &self.engine.state.particles.gas;
        let m = gas.mhd.as_ref().unwrap_or(&self.empty_mhd);
        gradient::<K, M>(&self.engine.state.domain, &self.ngb, gas, m, &self.pair_cache, &self.all, &self.engine.scheme, &self.engine.ctx)
    }

    pub fn force(&self) -> Vec<ForceOut<M::Force>> {
        let gas = &self.engine.state.particles.gas;
        let m = gas.mhd.as_ref().unwrap_or(&self.empty_mhd);
        force::<K, M>(&self.engine.state.domain, &self.ngb, gas, m, &self.pair_cache, &self.all, &self.engine.scheme, &self.engine.ctx)
    }

    /// Neighbour counts of the current state (not timed).
    pub fn neighbour_stats(&self) -> NeighbourStats {
        let gas = &self.engine.state.particles.gas;
        let x = &gas.x;
        let counts: Vec<(u64, u64, u64)> = self
            .all
            .par_iter()
            .map(|&i| {
                let (mut g, mut m) = (0u64, 0u64);
                let hi = self.support[i];
                self.grid.for_each_mutual(x, &self.support, &x[i], hi, |j, _, r2| {
                    if j != i {
                        m += 1;
                        g += (r2 < hi * hi) as u64;
                    }
                });
                let mut c = 0u64;
                self.grid_guess.for_each_within(x, &x[i], spmhd_physics::hydro::density::GATHER_REACH * K::GAMMA[2] * self.h_guess[i], |_, _, _| c += 1);
                (g, m, c)
            })
            .collect();
        let n = counts.len().max(1) as f64;
        let (tg, tm, tc) = counts.iter().fold((0, 0, 0), |a, c| (a.0 + c.0, a.1 + c.1, a.2 + c.2));
        NeighbourStats { gather: tg as f64 / n, mutual: tm as f64 / n, density_candidates: tc as f64 / n, total_gather: tg, total_mutual: tm }
    }
}

/// One row of the result table.
#[derive(Clone, Debug)]
struct Row {
    what: &'static str,
    threads: usize,
    /// Wall seconds of each repetition.
    walls: Vec<f64>,
    /// Process CPU seconds (all threads) of each repetition.
    cpus: Vec<f64>,
    /// Mean neighbours per particle-update the rate is computed from.
    ngb: f64,
    note: String,
}

impl Row {
    fn best(&self) -> f64 {
        self.walls.iter().cloned().fold(f64::INFINITY, f64::min)
    }
    /// CPU seconds of the repetition with the best wall time.
    fn cpu_of_best(&self) -> f64 {
        let k = (0..self.walls.len()).min_by(|&a, &b| self.walls[a].total_cmp(&self.walls[b])).unwrap_or(0);
        self.cpus.get(k).cloned().unwrap_or(f64::NAN)
    }
    fn min_cpu(&self) -> f64 {
        self.cpus.iter().cloned().fold(f64::INFINITY, f64::min)
    }
    fn median(&self) -> f64 {
        let mut w = self.walls.clone();
        w.sort_by(f64::total_cmp);
        let k = w.len();
        if k % 2 == 1 {
            w[k / 2]
        } else {
            0.5 * (w[k / 2 - 1] + w[k / 2])
        }
    }
}

/// CPU time of this process (all threads), seconds; NaN where unavailable.
pub fn process_cpu_seconds() -> f64 {
    #[cfg(all(target_os = "linux", target_pointer_width = "64"))]
    {
        #[repr(C)]
        struct Timespec {
            tv_sec: i64,
            tv_nsec: i64,
        }
        extern "C" {
            fn clock_gettime(clk: i32, tp: *mut Timespec) -> i32;
        }
        const CLOCK_PROCESS_CPUTIME_ID: i32 = 2;
        let mut t = Timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: clock_gettime only writes the timespec we pass; std links libc on Linux.
        if unsafe { clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &mut t) } == 0 {
            return t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64;
        }
    }
    f64::NAN
}

/// Wall and process-CPU seconds of one call.
fn timed<R>(f: impl FnOnce() -> R) -> (R, f64, f64) {
    let c0 = process_cpu_seconds();
    let t0 = Instant::now();
    let r = f();
    let dt = t0.elapsed().as_secs_f64();
    (r, dt, process_cpu_seconds() - c0)
}

fn time_it<R>(repeat: usize, mut f: impl FnMut() -> R) -> (Vec<f64>, Vec<f64>) {
    (0..repeat)
        .map(|_| {
            let (r, w, c) = timed(&mut f);
            std::hint::black_box(r);
            (w, c)
        })
        .unzip()
}

/// CPU pressure (PSI "some avg10", % of time some runnable task waited for a CPU).
fn cpu_pressure() -> String {
    std::fs::read_to_string("/proc/pressure/cpu")
        .ok()
        .and_then(|s| s.lines().next().and_then(|l| l.split_whitespace().find(|w| w.starts_with("avg10=")).map(|w| w[6..].to_string())))
        .unwrap_or_else(|| "?".into())
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg").map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" ")).unwrap_or_else(|_| "?".into())
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split(':').nth(1)).map(|m| m.trim().to_string()))
        .unwrap_or_else(|| "unknown CPU".into())
}

struct Bench<'a> {
    cfg: &'a Config,
    req: &'a BenchRequest,
    ics: &'a BenchIcs,
}

struct Measured {
    rows: Vec<Row>,
    ngb: NeighbourStats,
    scheme: String,
    n: usize,
    mean_iterations: (f64, f64),
    h_failures: u64,
    load: Vec<(usize, String, String)>,
}

impl SchemeVisitor for Bench<'_> {
    type Out = Result<Measured, RunError>;
    fn visit<K: Kernel, M: MhdScheme>(self, scheme: M) -> Self::Out {
        let hp = hydro_params(self.cfg);
        let scene = bench_scene(self.ics, M::ACTIVE);
        let n = scene.particles.gas.len();
        let repeat = self.req.repeat.max(1);
        let mut rows = Vec::new();
        let mut load = Vec::new();
        let mut ngb = NeighbourStats::default();
        let mut iters = (0.0, 0.0);
        let mut slow_h = (0usize, 0usize);
        // `SPMHD_BENCH_ONLY=force,step` restricts the timed rows (for profiling one loop).
        let only: Option<Vec<String>> = std::env::var("SPMHD_BENCH_ONLY").ok().map(|v| v.split(',').map(|s| s.trim().to_string()).collect());
        let want = |what: &str| only.as_ref().is_none_or(|o| o.iter().any(|w| w == what));
        let reps = |what: &str| if want(what) { repeat } else { 0 };
        let mut h_failures = 0;
        for &t in &self.req.threads {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build().map_err(|e| RunError::Other(format!("cannot build a {t}-thread pool: {e}")))?;
            let load_before = format!("{} (CPU PSI {} %)", loadavg(), cpu_pressure());
            let r: Result<(), RunError> = pool.install(|| {
                // Whole first step on fresh engines (construction not timed).
                let (mut walls, mut cpus) = (Vec::new(), Vec::new());
                for _ in 0..reps("step-first") {
                    let mut e = Engine::<K, M>::new(scene.clone(), hp.clone(), bench_integrator(), scheme, &[], &[]);
                    let (rep, w, c) = timed(|| e.step());
                    rep?;
                    walls.push(w);
                    cpus.push(c);
                }
                let first = (walls, cpus);
                let mut fx = Fixture::<K, M>::new(scene.clone(), hp.clone(), scheme)?;
                // Later all-active steps (drift, kicks, time steps included).
                let (mut walls, mut cpus) = (Vec::new(), Vec::new());
                let mut active_ok = true;
                let phases_before: Vec<f64> = Phase::ALL.iter().map(|&p| fx.engine.timers.get(p)).collect();
                for _ in 0..reps("step") {
                    let (rep, w, c) = timed(|| fx.engine.step());
                    active_ok &= rep?.active == n;
                    walls.push(w);
                    cpus.push(c);
                }
                // Where a step's wall time goes (the engine's phase timers, mean per step).
                let nsteps = reps("step").max(1) as f64;
                let phases: String = Phase::ALL
                    .iter()
                    .zip(&phases_before)
                    .map(|(&p, b)| (p, (fx.engine.timers.get(p) - b) / nsteps))
                    .filter(|&(_, s)| s > 0.0)
                    .map(|(p, s)| format!("{} {:.3}", p.name(), s))
                    .collect::<Vec<_>>()
                    .join(", ");
                fx.refresh();
                // Neighbour and h-iteration statistics of the state the loops are timed on.
                // (Skipped in profiling mode, `SPMHD_BENCH_ONLY`, so that it does not pollute the profile.)
                if ngb.total_mutual == 0 && only.is_none() {
                    ngb = fx.neighbour_stats();
                    let cold = fx.density_cold();
                    let warm = fx.density_warm();
                    let mean_it = |o: &[DensityOut]| o.iter().map(|d| d.iterations as f64).sum::<f64>() / o.len().max(1) as f64;
                    let slow = |o: &[DensityOut]| o.iter().filter(|d| d.iterations > 5).count();
                    iters = (mean_it(&cold), mean_it(&warm));
                    slow_h = (slow(&cold), slow(&warm));
                    h_failures = fx.engine.state.h_failures;
                }
                let step_ngb = ngb.gather + 2.0 * ngb.mutual;
                rows.push(Row { what: "step-first", threads: t, walls: first.0, cpus: first.1, ngb: step_ngb, note: "fresh engine: density+gradient+force, EOS, 2 grids, time steps".into() });
                rows.push(Row { what: "step", threads: t, walls, cpus, ngb: step_ngb, note: if active_ok { format!("later step, all active (fixed dt); s per step: {phases}") } else { "later step: NOT all active".into() } });
                let (walls, cpus) = time_it(reps("grid"), || fx.build_grid()); rows.push(Row { what: "grid", threads: t, walls, cpus, ngb: 0.0, note: "cell grid + radii (one per step)".into() });
                let (walls, cpus) = time_it(reps("density"), || fx.density_cold()); rows.push(Row { what: "density", threads: t, walls, cpus, ngb: ngb.gather, note: format!("from IC h guess, {:.2} iterations ({} particles > 5)", iters.0, slow_h.0) });
                let (walls, cpus) = time_it(reps("density-warm"), || fx.density_warm()); rows.push(Row { what: "density-warm", threads: t, walls, cpus, ngb: ngb.gather, note: format!("from converged h, static positions, {:.2} iterations ({} particles > 5)", iters.1, slow_h.1) });
                let (walls, cpus) = time_it(reps("neighbour-list"), || fx.neighbour_list()); rows.push(Row { what: "neighbour-list", threads: t, walls, cpus, ngb: ngb.mutual, note: format!("mutual list for gradient + force from the density candidates ({:.0} MB)", fx.ngb.bytes() as f64 / 1e6) });
                let (walls, cpus) = time_it(reps("list-search"), || fx.neighbour_search_list()); rows.push(Row { what: "list-search", threads: t, walls, cpus, ngb: ngb.mutual, note: "the same list from a cell search (clustered boxes)".into() });
                let (walls, cpus) = time_it(reps("gradient"), || fx.gradient()); rows.push(Row { what: "gradient", threads: t, walls, cpus, ngb: ngb.mutual, note: String::new() });
                let (walls, cpus) = time_it(reps("force"), || fx.force()); rows.push(Row { what: "force", threads: t, walls, cpus, ngb: ngb.mutual, note: String::new() });
                Ok(())
            });
            r?;
            load.push((t, load_before, format!("{} (CPU PSI {} %)", loadavg(), cpu_pressure())));
        }
        Ok(Measured { rows, ngb, scheme: if M::ACTIVE { "direct-induction (symmetric, dedner, hopkins2016)".into() } else { "hydro only (SPHENIX)".into() }, n, mean_iterations: iters, h_failures, load })
    }
}

/// Runs the benchmark and returns the printed report; also writes it as JSON to
/// `$SPMHD_BENCH_JSON` or `target/spmhd-bench/bench-n{n}-{hydro|mhd}-{kernel}.json`.
pub fn run(r: &BenchRequest) -> Result<String, RunError> {
    if r.n_side < 8 {
        return Err(RunError::Other(format!("bench: -n {} is too small (need at least 8 particles per side)", r.n_side)));
    }
    if r.threads.is_empty() || r.threads.contains(&0) {
        return Err(RunError::Other("bench: --threads needs positive thread counts, e.g. --threads 1,2".into()));
    }
    let cfg = bench_config(&r.kernel, r.mhd)?;
    let sel = select(&cfg)?;
    let ics = bench_ics(r.n_side);
    let m = dispatch(&cfg, &sel, Bench { cfg: &cfg, req: r, ics: &ics })??;
    let kernel = sel.kernel.name();
    let target = target_neighbours(sel.kernel.gamma3());
    let variant = if r.mhd { "mhd" } else { "hydro" };

    let mut text = String::new();
    let _ = writeln!(text, "spmhd bench: {} particles ({}³), {kernel}, η = {ETA} (target {target:.1} neighbours), {}", m.n, r.n_side, m.scheme);
    let _ = writeln!(text, "  ICs: {}; ρ = 1, P = 1, γ = 5/3, σ_v = {NOISE} c_s{}", ics.description, if r.mhd { ", B at β = 1 ± 1 %" } else { "" });
    let _ = writeln!(
        text,
        "  neighbours (j ≠ i): {:.2} inside H_i, {:.2} inside max(H_i, H_j); density gathers {:.1} candidates once; h iterations {:.2} (IC guess) / {:.2} (converged); h failures {}",
        m.ngb.gather, m.ngb.mutual, m.ngb.density_candidates, m.mean_iterations.0, m.mean_iterations.1, m.h_failures
    );
    let _ = writeln!(text, "  machine: {} ({} logical CPUs); repeat {}; best (median) of the repeats", cpu_model(), std::thread::available_parallelism().map(|p| p.get()).unwrap_or(0), r.repeat.max(1));
    for (t, a, b) in &m.load {
        let _ = writeln!(text, "  load average (1/5/15 min) around the {t}-thread run: {a} → {b}");
    }
    let _ = writeln!(text, "  CPU_µs/up = wall × threads / N (SWIFT's definition); cpu_t_µs/up = process CPU time / N of the same repetition (not inflated by waiting for a core)");
    let _ = writeln!(text, "{:<14} {:>3} {:>9} {:>9} {:>11} {:>14} {:>10} {:>11} {:>7}  {}", "loop", "thr", "wall_s", "median_s", "updates/s", "ngb-int/s/core", "CPU_µs/up", "cpu_t_µs/up", "speedup", "note");
    let base: std::collections::BTreeMap<&str, f64> = m.rows.iter().filter(|x| x.threads == r.threads[0] && !x.walls.is_empty()).map(|x| (x.what, x.best() * x.threads as f64)).collect();
    let mut json_rows = Vec::new();
    for row in m.rows.iter().filter(|r| !r.walls.is_empty()) {
        let best = row.best();
        let n = m.n as f64;
        let ups = n / best;
        let ips = n * row.ngb / (best * row.threads as f64);
        let cpu_us = best * row.threads as f64 / n * 1e6;
        // Speed-up relative to the first thread count, scaled to its thread number.
        let speedup = base.get(row.what).map(|b| b / best / r.threads[0] as f64).unwrap_or(f64::NAN);
        let cpu_t_us = row.cpu_of_best() / n * 1e6;
        let _ = writeln!(
            text,
            "{:<14} {:>3} {:>9.4} {:>9.4} {:>11.4e} {:>14} {:>10.3} {:>11.3} {:>7.2}  {}",
            row.what,
            row.threads,
            best,
            row.median(),
            ups,
            if row.ngb > 0.0 { format!("{ips:.4e}") } else { "-".into() },
            cpu_us,
            cpu_t_us,
            speedup,
            row.note
        );
        json_rows.push(serde_json::json!({
            "loop": row.what, "threads": row.threads, "wall_s_best": best, "wall_s_median": row.median(), "wall_s": row.walls,
            "updates_per_s": ups, "neighbours": row.ngb, "interactions_per_s_per_core": if row.ngb > 0.0 { serde_json::json!(ips) } else { serde_json::Value::Null },
            "cpu_us_per_update": cpu_us, "cpu_time_us_per_update": cpu_t_us, "cpu_s": row.cpus, "cpu_s_min": row.min_cpu(), "speedup": speedup, "note": row.note,
        }));
    }
    let json = serde_json::json!({
        "n_side": r.n_side, "n": m.n, "kernel": kernel, "eta": ETA, "target_neighbours": target, "scheme": m.scheme, "mhd": r.mhd,
        "ics": ics.description, "density_scatter": ics.density_scatter,
        "neighbours": { "inside_h_i": m.ngb.gather, "inside_max_h": m.ngb.mutual, "density_candidates": m.ngb.density_candidates },
        "h_iterations": { "ic_guess": m.mean_iterations.0, "converged": m.mean_iterations.1 },
        "machine": { "cpu": cpu_model(), "logical_cpus": std::thread::available_parallelism().map(|p| p.get()).unwrap_or(0) },
        "load_average": m.load.iter().map(|(t, a, b)| serde_json::json!({"threads": t, "before": a, "after": b})).collect::<Vec<_>>(),
        "repeat": r.repeat.max(1), "rows": json_rows,
    });
    let path = std::env::var_os("SPMHD_BENCH_JSON").map(PathBuf::from).unwrap_or_else(|| cache_dir().join(format!("bench-n{}-{variant}-{kernel}.json", r.n_side)));
    if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).map_err(|e| RunError::Other(format!("cannot create {}: {e}", d.display())))?;
    }
    std::fs::write(&path, serde_json::to_string_pretty(&json).unwrap_or_default()).map_err(|e| RunError::Other(format!("cannot write {}: {e}", path.display())))?;
    let _ = writeln!(text, "JSON written to {}", path.display());
    Ok(text)
}

fn target_neighbours(gamma3: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * (gamma3 * ETA).powi(3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_runs_on_a_small_glass_and_writes_json() {
        for mhd in [false, true] {
            let req = BenchRequest { n_side: 8, repeat: 1, threads: vec![1, 2], kernel: "cubic-spline".into(), mhd };
            let text = run(&req).expect("bench runs");
            for row in ["step-first", "step ", "grid", "density ", "density-warm", "neighbour-list", "list-search", "gradient", "force"] {
                assert_eq!(text.lines().filter(|l| l.starts_with(row)).count(), 2, "row {row} missing:\n{text}");
            }
            let path = text.lines().find_map(|l| l.strip_prefix("JSON written to ")).expect("json path");
            let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
            assert_eq!(v["n"], 512);
            let rows = v["rows"].as_array().unwrap();
            assert_eq!(rows.len(), 18);
            for r in rows {
                assert!(r["cpu_us_per_update"].as_f64().unwrap() > 0.0);
            }
            // ~48 neighbours on the glass.
            let ngb = v["neighbours"]["inside_h_i"].as_f64().unwrap();
            assert!((40.0..56.0).contains(&ngb), "neighbours {ngb}");
        }
    }

    #[test]
    fn bad_requests_are_rejected() {
        let mut req = BenchRequest { n_side: 4, repeat: 1, threads: vec![1], kernel: "cubic-spline".into(), mhd: false };
        assert!(run(&req).is_err());
        req.n_side = 8;
        req.threads = vec![0];
        assert!(run(&req).is_err());
        req.threads = vec![1];
        req.kernel = "no-such-kernel".into();
        assert!(run(&req).is_err());
    }
}
