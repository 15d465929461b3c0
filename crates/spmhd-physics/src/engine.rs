//! The time integrator: kick–drift–kick leapfrog on hierarchical power-of-two time bins with
//! a neighbour time-step limiter, driving the density → gradient → (smoothing) → force loops.
//!
//! A step at tick `ti` (SWIFT's order): drift every particle to `ti`; for the particles whose
//! step ends at `ti` ("active"): density, gradient, switches, smoothing (MHD schemes with
//! `NEEDS_SMOOTHING` only), force, closing half-kick, new time step, opening half-kick; then
//! wake up inactive neighbours whose step is more than 2^`max_delta_bin` times longer than an
//! active neighbour's. Kicks always integrate from the tick the "full" quantities were last
//! kicked to (`ti_kick`). A step shortened by the limiter or by the feedback synchronisation
//! is cut *now* ([`Engine::cut_step`], SWIFT's `timestep_limiter` / `timestep_sync`): the old
//! half-kick is undone back to the current tick with the forces it was given with, and the new
//! step starts here.

use crate::expansion::{Expansion, Factors, StaticBox};
use crate::hydro::{density::{density_with_candidates, Candidates}, force::force, gradient::gradient, pair_cache::PairCache, smooth::smooth, switches, HydroParams};
use crate::mhd::{LoopCtx, MhdScheme};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use spmhd_core::kernel::Kernel;
use spmhd_core::neighbours::{CellGrid, Domain};
use spmhd_core::particles::{MhdFields, Particles, Vec3};
use spmhd_core::timeline::{TimeLine, MAX_BIN};
use rayon::prelude::*;
use std::marker::PhantomData;
use std::time::Instant;

/// Cell size of the neighbour grid in units of the median kernel support.
pub const CELL_OVER_SUPPORT: f64 = 0.75;

mod store;
mod subgrid;
pub use subgrid::{hashed_uniform, FieldOnStarFormation, SubgridModels, SubgridTotals};

/// The collisionless species (gravity-only particles on their own time bins).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Species {
    Dm,
    Stars,
}

/// Integration settings (from `TimeIntegration:` and `SPH:`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct IntegratorParams {
    pub t_begin: f64,
    pub t_end: f64,
    pub dt_min: f64,
    pub dt_max: f64,
    pub cfl: f64,
    pub max_delta_bin: u8,
    pub limiter: bool,
    /// Force every particle onto one global step (for tests of exact conservation).
    pub fixed_dt: Option<f64>,
}

/// Self-gravity as the integrator sees it: one call per step for the active particles of
/// every species (gas first, then dark matter, then stars in the concatenated arrays).
pub trait SelfGravity: Send + Sync {
    /// Comoving accelerations (kicked with ∫dt/a) of `targets` from all particles, given
    /// comoving positions, masses and comoving (Plummer-equivalent) softenings.
    fn accelerations(&self, x: &[Vec3], m: &[f64], softening: &[f64], targets: &[usize], a: f64) -> Vec<Vec3>;
    /// As [`Self::accelerations`], given |a| of every particle from its previous step (the
    /// adaptive opening criterion's estimate, so no extra estimate pass is needed).
    fn accelerations_from_previous(&self, x: &[Vec3], m: &[f64], softening: &[f64], targets: &[usize], a: f64, _a_old: &[f64]) -> Vec<Vec3> {
        self.accelerations(x, m, softening, targets, a)
    }
    /// Comoving softening of a gas (`true`) or collisionless particle at scale factor `a`
    /// (comoving value capped by the physical maximum, SWIFT `Gravity:` keys).
    fn softening(&self, gas: bool, a: f64) -> f64;
    /// SWIFT's `Gravity:eta` in Δt = √(2η ε_phys / |a_phys|).
    fn eta(&self) -> f64;
    /// Seconds spent so far in (tree build, tree walk, mesh), for solvers that split them.
    fn treepm_seconds(&self) -> Option<[f64; 3]> {
        None
    }
}

/// Everything needed to resume a run bit-identically (written to restart files).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct State {
    pub particles: Particles,
    pub domain: Domain,
    pub timeline: TimeLine,
    /// Current tick; every particle is drifted to it.
    pub ti_current: u64,
    /// Explicit end of each gas particle's current step (the limiter may shorten steps).
    pub ti_end: Vec<u64>,
    /// Explicit end of each dark-matter particle's current step.
    #[serde(default)]
    pub ti_end_dm: Vec<u64>,
    /// Explicit end of each star particle's current step.
    #[serde(default)]
    pub ti_end_stars: Vec<u64>,
    /// Cumulative subgrid bookkeeping (radiated and injected energy, stars formed).
    #[serde(default)]
    pub subgrid: SubgridTotals,
    pub step: u64,
    pub initialised: bool,
    pub b_initial: Option<Vec<Vec3>>,
    /// Output ticks still to come, sorted (snapshots and statistics).
    pub snapshot_ticks: Vec<u64>,
    pub stats_ticks: Vec<u64>,
    pub snapshot_count: usize,
    /// Counters for diagnostics.
    pub wakeups: u64,
    pub h_failures: u64,
    /// Gas particle-updates since the store was last put into cell order.
    #[serde(default)]
    pub updates_since_sort: u64,
    /// Re-sorts into cell order so far.
    #[serde(default)]
    pub cell_sorts: u64,
    pub name: String,
    pub mu_0: f64,
}

/// What happened in one call to [`Engine::step`].
#[derive(Clone, Debug, Default)]
pub struct StepReport {
    pub step: u64,
    pub time: f64,
    pub dt: f64,
    pub active: usize,
    pub snapshot_due: bool,
    pub stats_due: bool,
    pub finished: bool,
}

/// Phases of a step timed by [`PhaseTimers`] (SWIFT's per-task timers, coarse-grained).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Drift of every particle, EoS update, predicted signal speeds.
    Drift,
    /// Cell-grid builds (neighbour search set-up).
    Grid,
    Density,
    /// Gradient loop, switches and the smoothing pass.
    Gradient,
    Force,
    /// Tree + mesh gravity for the active particles.
    Gravity,
    /// Cooling solves (closing and opening half-steps).
    Cooling,
    /// Time-step assignment, kicks and the limiter's wake-ups (excluding their grid builds).
    Timestep,
    /// Star formation and feedback.
    Subgrid,
}

impl Phase {
    pub const ALL: [Phase; 9] = [Phase::Drift, Phase::Grid, Phase::Density, Phase::Gradient, Phase::Force, Phase::Gravity, Phase::Cooling, Phase::Timestep, Phase::Subgrid];
    pub fn name(self) -> &'static str {
        match self {
            Phase::Drift => "drift",
            Phase::Grid => "grid",
            Phase::Density => "density",
            Phase::Gradient => "gradient",
            Phase::Force => "force",
            Phase::Gravity => "gravity",
            Phase::Cooling => "cooling",
            Phase::Timestep => "timestep",
            Phase::Subgrid => "subgrid",
        }
    }
}

/// Wall-clock time spent in each [`Phase`] since the engine was built (not part of the
/// restart state). Printed at the end of `spmhd run` so that cost claims can name the phase.
/// Atomic nanosecond counters, so that `&self` helpers (grid builds) can book their time.
#[derive(Debug, Default)]
pub struct PhaseTimers {
    nanos: [std::sync::atomic::AtomicU64; 9],
}

impl PhaseTimers {
    #[inline]
    pub fn add(&self, p: Phase, since: Instant) {
        self.nanos[p as usize].fetch_add(since.elapsed().as_nanos() as u64, std::sync::atomic::Ordering::Relaxed);
    }
    /// Seconds booked to `p`.
    pub fn get(&self, p: Phase) -> f64 {
        self.nanos[p as usize].load(std::sync::atomic::Ordering::Relaxed) as f64 * 1e-9
    }
    /// Seconds booked to every phase, in the order of [`Phase::ALL`].
    pub fn snapshot(&self) -> [f64; Phase::ALL.len()] {
        Phase::ALL.map(|p| self.get(p))
    }
    pub fn total(&self) -> f64 {
        Phase::ALL.iter().map(|&p| self.get(p)).sum()
    }
    /// One line: `drift 1.20 s (3 %), grid …`.
    pub fn summary(&self) -> String {
        let tot = self.total().max(1e-300);
        Phase::ALL.iter().map(|&p| format!("{} {:.2} s ({:.0} %)", p.name(), self.get(p), 100.0 * self.get(p) / tot)).collect::<Vec<_>>().join(", ")
    }
}

#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error("numerical failure at step {step}, t = {time}: {field} of gas particle ID {id} is {value}; reduce SPH:CFL_condition or check the initial conditions")]
    NonFinite { step: u64, time: f64, field: &'static str, id: u64, value: f64 },
    #[error("time step {dt:e} of gas particle ID {id} is below TimeIntegration:dt_min = {dt_min:e} at t = {time}; lower dt_min or inspect the particle (v_sig = {v_sig:e}, h = {h:e})")]
    DtTooSmall { dt: f64, dt_min: f64, id: u64, time: f64, v_sig: f64, h: f64 },
}

/// Default of `Scheduler:cell_sort_interval`: re-sort the gas into cell order after every
/// 4 particle-updates per particle (≈ 4 all-active steps). One re-sort costs about as much as
/// a tenth of an all-active step (every array is gathered once), so this is ≲ 3 % overhead.
pub const DEFAULT_CELL_SORT_INTERVAL: f64 = 4.0;

/// The engine, monomorphised over the kernel and the MHD scheme.
pub struct Engine<K: Kernel, M: MhdScheme> {
    pub state: State,
    pub hydro: HydroParams,
    pub integ: IntegratorParams,
    pub scheme: M,
    pub ctx: LoopCtx,
    /// Static box or expanding background (selected once per run).
    pub expansion: Box<dyn Expansion>,
    pub gravity: Option<Box<dyn SelfGravity>>,
    /// Cooling, entropy floor, star formation and feedback (None: adiabatic).
    pub subgrid: Option<SubgridModels>,
    empty_mhd: MhdFields,
    /// Wall time per phase (diagnostics only).
    pub timers: PhaseTimers,
    /// Walk the neighbours of *every* active particle in the limiter's wake-up, not only of
    /// those that can wake someone (the reference behaviour; for the test that the skip
    /// changes nothing). Default false.
    pub limiter_walk_all: bool,
    /// The cell grid and supports of this step's gradient and force loops, kept for the
    /// time-step limiter of the same step (positions and h are unchanged until the next
    /// drift, and the limiter's results do not depend on the order it visits neighbours in).
    /// Cleared by every drift, re-sort and force computation, and taken by the limiter.
    step_grid: Option<(CellGrid, Vec<f64>)>,
    /// Gas particle-updates per particle between re-sorts of the store into cell order
    /// (`Scheduler:cell_sort_interval`; 0 = never). See [`Engine::sort_by_cell`].
    pub cell_sort_interval: f64,
    _k: PhantomData<K>,
}

impl<K: Kernel, M: MhdScheme> Engine<K, M> {
    /// Builds an engine from a scene. `snapshot_times`/`stats_times` are simulation times.
    pub fn new(scene: Scene, hydro: HydroParams, integ: IntegratorParams, scheme: M, snapshot_times: &[f64], stats_times: &[f64]) -> Self {
        let timeline = TimeLine::new(integ.t_begin, integ.t_end);
        let mut particles = scene.particles;
        let n = particles.gas.len();
        if M::ACTIVE && particles.gas.mhd.is_none() {
            particles.gas.mhd = Some(MhdFields::new(n));
        }
        if !M::ACTIVE {
            particles.gas.mhd = None;
        }
        for i in 0..n {
            particles.gas.alpha_visc[i] = hydro.alpha_visc;
            particles.gas.alpha_diff[i] = hydro.alpha_diff;
            particles.gas.u_full[i] = particles.gas.u[i];
            particles.gas.v_full[i] = particles.gas.v[i];
        }
        let to_ticks = |ts: &[f64]| -> Vec<u64> {
            let mut v: Vec<u64> = ts
                .iter()
                .filter(|&&t| t >= integ.t_begin && t <= integ.t_end)
                .map(|&t| (((t - integ.t_begin) / timeline.time_base).round() as u64).min(spmhd_core::timeline::MAX_TICKS))
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        let ctx = LoopCtx::static_box(hydro.gamma, scene.mu_0, K::GAMMA[2], hydro.visc_beta, integ.cfl);
        let n_dm = particles.dm.len();
        let n_stars = particles.stars.len();
        let state = State {
            particles,
            domain: scene.domain,
            timeline,
            ti_current: 0,
            ti_end: vec![0; n],
            ti_end_dm: vec![0; n_dm],
            ti_end_stars: vec![0; n_stars],
            subgrid: SubgridTotals::default(),
            step: 0,
            initialised: false,
            b_initial: if M::ACTIVE { scene.b_initial } else { None },
            snapshot_ticks: to_ticks(snapshot_times),
            stats_ticks: to_ticks(stats_times),
            snapshot_count: 0,
            wakeups: 0,
            h_failures: 0,
            updates_since_sort: 0,
            cell_sorts: 0,
            name: scene.name,
            mu_0: scene.mu_0,
        };
        Self { state, hydro, integ, scheme, ctx, expansion: Box::new(StaticBox), gravity: None, subgrid: None, empty_mhd: MhdFields::default(), timers: PhaseTimers::default(), limiter_walk_all: false, step_grid: None, cell_sort_interval: DEFAULT_CELL_SORT_INTERVAL, _k: PhantomData }
    }

    /// Uses an expanding background (the time-line coordinate becomes ln a: `IntegratorParams`
    /// `t_begin`/`t_end` must then be ln a_begin / ln a_end, `dt_min`/`dt_max` in Δln a).
    pub fn with_expansion(mut self, e: Box<dyn Expansion>) -> Self {
        self.expansion = e;
        self.update_ctx();
        self
    }

    /// Adds self-gravity for every species.
    pub fn with_gravity(mut self, g: Box<dyn SelfGravity>) -> Self {
        self.gravity = Some(g);
        self
    }

    /// Scale factor now (1 in a static box).
    pub fn scale_factor(&self) -> f64 {
        self.expansion.a(self.time())
    }

    /// Refreshes the loop context's a-factors for the current time (SWIFT `cosmology_update`).
    fn update_ctx(&mut self) {
        let a = self.expansion.a(self.time());
        let g = self.ctx.gamma;
        self.ctx.a = a;
        self.ctx.hubble = self.expansion.hubble(a);
        self.ctx.a_factor_mu = a.powf(0.5 * (3.0 * g - 5.0));
        self.ctx.a_factor_sound_speed = a.powf(-1.5 * (g - 1.0));
    }

    fn factors(&self, ti0: u64, ti1: u64) -> Factors {
        let tl = self.state.timeline;
        self.expansion.factors(tl.time(ti0), tl.time(ti1))
    }

    /// Resumes from a restart state.
    pub fn from_state(state: State, hydro: HydroParams, integ: IntegratorParams, scheme: M) -> Self {
        let ctx = LoopCtx::static_box(hydro.gamma, state.mu_0, K::GAMMA[2], hydro.visc_beta, integ.cfl);
        Self { state, hydro, integ, scheme, ctx, expansion: Box::new(StaticBox), gravity: None, subgrid: None, empty_mhd: MhdFields::default(), timers: PhaseTimers::default(), limiter_walk_all: false, step_grid: None, cell_sort_interval: DEFAULT_CELL_SORT_INTERVAL, _k: PhantomData }
    }

    pub fn time(&self) -> f64 {
        self.state.timeline.time(self.state.ti_current)
    }

    pub fn finished(&self) -> bool {
        self.state.ti_current >= spmhd_core::timeline::MAX_TICKS
    }

    /// The kernel support H = γ_K h of every gas particle.
    fn supports(&self) -> Vec<f64> {
        self.state.particles.gas.h.par_iter().map(|h| K::GAMMA[2] * h).collect()
    }

    /// Cell grid over the gas with each particle's kernel support H = γ_K h recorded.
    fn build_grid(&self) -> (CellGrid, Vec<f64>) {
        let t0 = Instant::now();
        let gas = &self.state.particles.gas;
        let support = self.supports();
        let n = gas.len().max(1) as f64;
        let l = self.state.domain.size;
        let mean_sep = (l[0] * l[1] * l[2] / n).cbrt();
        // Cells of 0.75 × the median support (docs/performance.md hotspot 1b: the per-cell search
        // overhead dominates at 0.5 H, 1.4 particles per cell; 0.75 H measured 18–25 % faster).
        let mut s = support.clone();
        let mid = s.len() / 2;
        let med = if s.is_empty() { mean_sep } else { *s.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1 };
        let cell = (CELL_OVER_SUPPORT * med).max(mean_sep);
        let mut grid = CellGrid::build(self.state.domain, &gas.x, cell, 256);
        grid.set_radii(&support);
        self.timers.add(Phase::Grid, t0);
        (grid, support)
    }

    /// Drifts every gas particle from the current tick to `ti`.
    fn drift_to(&mut self, ti: u64) {
        if ti == self.state.ti_current {
            return;
        }
        self.step_grid = None;
        let f = self.factors(self.state.ti_current, ti);
        self.state.ti_current = ti;
        self.update_ctx();
        let dt = f.drift;
        {
            let domain = self.state.domain;
            let p = &mut self.state.particles;
            for c in [&mut p.dm, &mut p.stars] {
                for i in 0..c.len() {
                    let mut x = c.x[i] + c.v_full[i] * f.drift;
                    domain.wrap(&mut x);
                    c.x[i] = x;
                }
            }
        }
        let hp = &self.hydro;
        let gas = &mut self.state.particles.gas;
        let domain = self.state.domain;
        // Element-wise updates, in parallel (each particle's arithmetic as in a serial loop).
        gas.x.par_iter_mut().zip(gas.v_full.par_iter()).for_each(|(x, vf)| {
            let mut xn = *x + vf * f.drift;
            domain.wrap(&mut xn);
            *x = xn;
        });
        gas.v.par_iter_mut().zip(gas.a_hydro.par_iter().zip(gas.a_grav.par_iter())).for_each(|(v, (ah, ag))| {
            *v += ah * f.kick_hydro + ag * f.kick_grav;
        });
        let cool = &gas.du_dt_cool;
        gas.u.par_iter_mut().zip(gas.du_dt.par_iter()).enumerate().for_each(|(i, (u, dudt))| {
            let du = dudt * f.therm;
            let du_cool = cool.get(i).map_or(0.0, |d| d * f.therm);
            *u = ((*u + du).max(0.5 * *u) + du_cool).max(hp.u_min);
        });
        gas.h.par_iter_mut().zip(gas.rho.par_iter_mut().zip(gas.dh_dt.par_iter())).for_each(|(h, (rho, dhdt))| {
            let w = (dhdt / *h * dt).clamp(-hp.log_max_h_change * 3.0, hp.log_max_h_change * 3.0);
            *h = (*h * w.exp()).min(hp.h_max);
            *rho *= (-3.0 * w).exp();
        });
        if let Some(m) = gas.mhd.as_mut() {
            for i in 0..gas.time.len() {
                self.scheme.drift(m, i, f.therm);
            }
        }
        self.update_eos_all();
        // The drifted state may carry faster signals than the last force loop saw (SWIFT
        // predict_extra): v_sig ≥ 2 c (c_ms with MHD) keeps the time-step criterion safe.
        let gas = &mut self.state.particles.gas;
        let m = gas.mhd.take();
        let mref = m.as_ref().unwrap_or(&self.empty_mhd);
        let c: Vec<f64> = (0..gas.len()).into_par_iter().map(|i| self.scheme.fast_speed(gas, mref, i, &self.ctx)).collect();
        gas.v_sig.par_iter_mut().zip(c.par_iter()).for_each(|(v, c)| *v = v.max(2.0 * c));
        gas.mhd = m;
    }

    fn update_eos_all(&mut self) {
        let hp = &self.hydro;
        let gas = &mut self.state.particles.gas;
        gas.pressure.par_iter_mut().zip(gas.rho.par_iter().zip(gas.u.par_iter())).for_each(|(p, (rho, u))| *p = hp.pressure(*rho, *u));
        gas.sound_speed.par_iter_mut().zip(gas.u.par_iter()).for_each(|(c, u)| *c = hp.sound_speed(*u));
    }

    /// Kicks the full quantities of particle i up to tick `ti`.
    fn kick_to(&mut self, i: usize, ti: u64) {
        let t0 = self.state.particles.gas.time.ti_kick[i];
        if t0 == ti {
            return;
        }
        let f = self.factors(t0, ti);
        let gas = &mut self.state.particles.gas;
        gas.v_full[i] += gas.a_hydro[i] * f.kick_hydro + gas.a_grav[i] * f.kick_grav;
        let (u, radiated) = store::kick_energy(gas.u_full[i], gas.du_dt[i], gas.du_dt_cool.get(i).copied(), f.therm, self.hydro.u_min, gas.mass[i]);
        gas.u_full[i] = u;
        if radiated != 0.0 {
            self.state.subgrid.e_radiated -= radiated;
        }
        if let Some(m) = gas.mhd.as_mut() {
            self.scheme.kick(m, i, f.therm);
        }
        gas.time.ti_kick[i] = ti;
    }

    /// [`Self::kick_to`] for every active gas particle (each to its end tick in `to`), the hydro part
    /// in parallel; with `reset`, the predicted quantities (v, u and the scheme's) are then
    /// set to the full ones, as at the end of SWIFT's kick.
    fn kick_gas(&mut self, active: &[usize], to: store::KickTo, reset: bool) {
        let mhd = self.state.particles.gas.mhd.is_some();
        let therm = store::kick(self.expansion.as_ref(), &self.state.timeline, &mut self.state.particles.gas, active, to, self.hydro.u_min, reset, &mut self.state.subgrid.e_radiated, mhd);
        if let Some(m) = self.state.particles.gas.mhd.as_mut() {
            for (k, &i) in active.iter().enumerate() {
                // (A particle already at its end tick has therm = 0: no change, as no kick.)
                if therm[k] != 0.0 {
                    self.scheme.kick(m, i, therm[k]);
                }
                if reset {
                    self.scheme.reset_predicted(m, i);
                }
            }
        }
    }

    /// Kicks collisionless particle i of species `s` up to tick `ti` (gravity only).
    fn kick_collisionless_to(&mut self, s: Species, i: usize, ti: u64) {
        let t0 = self.collisionless(s).time.ti_kick[i];
        if t0 == ti {
            return;
        }
        let f = self.factors(t0, ti);
        let c = self.collisionless_mut(s);
        c.v_full[i] += c.a_grav[i] * f.kick_grav;
        c.time.ti_kick[i] = ti;
    }

    fn collisionless(&self, s: Species) -> &spmhd_core::particles::Collisionless {
        match s {
            Species::Dm => &self.state.particles.dm,
            Species::Stars => &self.state.particles.stars,
        }
    }

    fn collisionless_mut(&mut self, s: Species) -> &mut spmhd_core::particles::Collisionless {
        match s {
            Species::Dm => &mut self.state.particles.dm,
            Species::Stars => &mut self.state.particles.stars,
        }
    }

    fn ti_end_of(&mut self, s: Species) -> &mut Vec<u64> {
        match s {
            Species::Dm => &mut self.state.ti_end_dm,
            Species::Stars => &mut self.state.ti_end_stars,
        }
    }

    /// Gravitational accelerations of the active gas and dark-matter particles.
    /// Gravitational accelerations of the active gas, dark-matter and star particles (stars
    /// are baryons: they take the gas softening, as in SWIFT).
    fn compute_gravity(&mut self, gas_active: &[usize], dm_active: &[usize], star_active: &[usize]) -> Result<(), EngineError> {
        let Some(g) = self.gravity.as_ref() else { return Ok(()) };
        let a = self.ctx.a;
        let p = &self.state.particles;
        let (ng, nd) = (p.gas.len(), p.dm.len());
        let x: Vec<Vec3> = p.gas.x.iter().chain(&p.dm.x).chain(&p.stars.x).cloned().collect();
        let m: Vec<f64> = p.gas.mass.iter().chain(&p.dm.mass).chain(&p.stars.mass).cloned().collect();
        let (eg, ed) = (g.softening(true, a), g.softening(false, a));
        let eps: Vec<f64> = (0..x.len()).map(|k| if k < ng || k >= ng + nd { eg } else { ed }).collect();
        let targets: Vec<usize> = gas_active.iter().cloned().chain(dm_active.iter().map(|&i| i + ng)).chain(star_active.iter().map(|&i| i + ng + nd)).collect();
        if targets.is_empty() {
            return Ok(());
        }
        // After the first step every particle carries its previous acceleration: hand it to the
        // adaptive MAC as its estimate (SWIFT keeps `old_a_grav` for the same purpose).
        let acc = if self.state.initialised {
            let a_old: Vec<f64> = p.gas.a_grav.iter().chain(&p.dm.a_grav).chain(&p.stars.a_grav).map(|v| v.norm()).collect();
            g.accelerations_from_previous(&x, &m, &eps, &targets, a, &a_old)
        } else {
            g.accelerations(&x, &m, &eps, &targets, a)
        };
        let (step, time) = (self.state.step, self.time());
        for (k, &t) in targets.iter().enumerate() {
            let v = acc[k];
            let p = &mut self.state.particles;
            let (slot, id) = if t < ng {
                (&mut p.gas.a_grav[t], p.gas.id[t])
            } else if t < ng + nd {
                (&mut p.dm.a_grav[t - ng], p.dm.id[t - ng])
            } else {
                (&mut p.stars.a_grav[t - ng - nd], p.stars.id[t - ng - nd])
            };
            if !v.iter().all(|c| c.is_finite()) {
                return Err(EngineError::NonFinite { step, time, field: "gravitational acceleration", id, value: v.norm() });
            }
            *slot = v;
        }
        Ok(())
    }

    /// Physical CFL time-step of gas particle `i` (SWIFT `hydro_compute_timestep`):
    /// Δt = 2 γ_K C_CFL a h / (a_c v_sig), with the physical h = a h_c and signal speed
    /// a_c v_sig,c (a_c = a^{−3(γ−1)/2}).
    pub(crate) fn dt_cfl(&self, gas: &spmhd_core::particles::Gas, i: usize) -> f64 {
        2.0 * K::GAMMA[2] * self.integ.cfl * self.ctx.a * gas.h[i] / (self.ctx.a_factor_sound_speed * gas.v_sig[i]).max(1e-300)
    }

    /// Physical gravity time-step of a particle with comoving acceleration `acc` and comoving
    /// softening `eps` (SWIFT `gravity_compute_timestep_self`).
    fn grav_dt(&self, acc: &Vec3, gas: bool) -> f64 {
        let Some(g) = self.gravity.as_ref() else { return f64::INFINITY };
        let a = self.ctx.a;
        let a_phys = acc.norm() / (a * a);
        if a_phys <= 0.0 {
            return f64::INFINITY;
        }
        (2.0 * g.eta() * g.softening(gas, a) * a / a_phys).sqrt()
    }

    /// New steps for the active collisionless particles of species `s` and their opening
    /// half-kick.
    fn assign_steps_collisionless(&mut self, s: Species, active: &[usize]) -> Result<(), EngineError> {
        let tl = self.state.timeline;
        let ti = self.state.ti_current;
        let max_here = TimeLine::max_bin_at(ti);
        let time = self.time();
        for &i in active {
            let dt_phys = self.grav_dt(&self.collisionless(s).a_grav[i], s == Species::Stars);
            let dt = match self.integ.fixed_dt {
                Some(dt) => dt,
                None => self.expansion.timeline_step(dt_phys, time).min(self.integ.dt_max),
            };
            if dt < self.integ.dt_min {
                let id = self.collisionless(s).id[i];
                return Err(EngineError::DtTooSmall { dt, dt_min: self.integ.dt_min, id, time, v_sig: 0.0, h: 0.0 });
            }
            let b = tl.bin_for(dt).min(max_here).max(1).min(MAX_BIN);
            let c = self.collisionless_mut(s);
            c.time.bin[i] = b;
            c.time.ti_begin[i] = ti;
            self.ti_end_of(s)[i] = ti + (1u64 << b);
            self.kick_collisionless_to(s, i, ti + (1u64 << (b - 1)));
        }
        Ok(())
    }

    /// Performs one step of the hierarchical integrator.
    pub fn step(&mut self) -> Result<StepReport, EngineError> {
        let ti_max = spmhd_core::timeline::MAX_TICKS;
        let mut report = StepReport::default();
        if !self.state.initialised {
            let all: Vec<usize> = (0..self.state.particles.gas.len()).collect();
            let all_dm: Vec<usize> = (0..self.state.particles.dm.len()).collect();
            let all_stars: Vec<usize> = (0..self.state.particles.stars.len()).collect();
            self.state.ti_end_dm.resize(all_dm.len(), 0);
            self.state.ti_end_stars.resize(all_stars.len(), 0);
            self.update_ctx();
            self.update_eos_all();
            if !all.is_empty() {
                self.compute_forces(&all, true)?;
            }
            let t0 = Instant::now();
            self.compute_gravity(&all, &all_dm, &all_stars)?;
            self.timers.add(Phase::Gravity, t0);
            if !all.is_empty() {
                self.assign_steps(&all)?;
            }
            self.assign_steps_collisionless(Species::Dm, &all_dm)?;
            self.assign_steps_collisionless(Species::Stars, &all_stars)?;
            self.subgrid_end_of_step(&all);
            self.state.initialised = true;
            report.active = all.len();
            report.stats_due = self.take_output(true);
            report.snapshot_due = self.take_output(false);
            report.time = self.time();
            return Ok(report);
        }
        // Next event: the earliest step end, or an output tick before it.
        let mut ti_next = self.state.ti_end.iter().chain(&self.state.ti_end_dm).chain(&self.state.ti_end_stars).cloned().min().unwrap_or(ti_max).min(ti_max);
        if let Some(&t) = self.state.snapshot_ticks.first() {
            ti_next = ti_next.min(t);
        }
        if let Some(&t) = self.state.stats_ticks.first() {
            ti_next = ti_next.min(t);
        }
        let t_prev = self.time();
        let t0 = Instant::now();
        self.drift_to(ti_next);
        self.timers.add(Phase::Drift, t0);
        self.reionisation(t_prev);
        if self.cell_sort_interval > 0.0 && self.state.updates_since_sort as f64 >= self.cell_sort_interval * self.state.particles.gas.len() as f64 {
            self.sort_by_cell();
        }
        let active: Vec<usize> = (0..self.state.ti_end.len()).filter(|&i| self.state.ti_end[i] == ti_next).collect();
        let active_dm: Vec<usize> = (0..self.state.ti_end_dm.len()).filter(|&i| self.state.ti_end_dm[i] == ti_next).collect();
        let active_stars: Vec<usize> = (0..self.state.ti_end_stars.len()).filter(|&i| self.state.ti_end_stars[i] == ti_next).collect();
        if !active.is_empty() || !active_dm.is_empty() || !active_stars.is_empty() {
            if !active.is_empty() {
                self.compute_forces(&active, false)?;
            }
            let t0 = Instant::now();
            self.compute_gravity(&active, &active_dm, &active_stars)?;
            self.timers.add(Phase::Gravity, t0);
            let t0 = Instant::now();
            self.apply_cooling_closing(&active, ti_next);
            self.timers.add(Phase::Cooling, t0);
            let t0 = Instant::now();
            self.kick_gas(&active, store::KickTo::All(ti_next), true);
            for &i in &active_dm {
                self.kick_collisionless_to(Species::Dm, i, ti_next);
            }
            for &i in &active_stars {
                self.kick_collisionless_to(Species::Stars, i, ti_next);
            }
            self.timers.add(Phase::Timestep, t0);
            if ti_next < ti_max {
                if !active.is_empty() {
                    self.assign_steps(&active)?;
                }
                let t0 = Instant::now();
                self.assign_steps_collisionless(Species::Dm, &active_dm)?;
                self.assign_steps_collisionless(Species::Stars, &active_stars)?;
                self.timers.add(Phase::Timestep, t0);
                // Star formation and feedback change the particle set: last, after the limiter.
                let t0 = Instant::now();
                self.subgrid_end_of_step(&active);
                self.timers.add(Phase::Subgrid, t0);
            }
            self.state.step += 1;
            self.state.updates_since_sort += active.len() as u64;
        }
        report.step = self.state.step;
        report.active = active.len() + active_dm.len() + active_stars.len();
        report.time = self.time();
        report.dt = report.time - t_prev;
        report.stats_due = self.take_output(true);
        report.snapshot_due = self.take_output(false);
        report.finished = ti_next >= ti_max;
        Ok(report)
    }

    /// Puts the gas store into cell order (the order of the cell grid's particle lists;
    /// particles of one cell keep their relative order). Particles that mix (turbulence,
    /// clustering) otherwise scatter each cell's neighbours across memory: the loops were
    /// measured 2–4× slower in random order than in cell order (docs/performance.md,
    /// hotspot 4). SWIFT sorts its particles into cells at every rebuild for the same reason.
    /// Every per-particle array moves with its particle ([`spmhd_core::particles::Gas::permute`]), with the step ends
    /// and the initial B; IDs are unchanged, so outputs are the same particles in another
    /// order. Deterministic, and called at the same steps after a restart (the update count
    /// is part of the restart state), so resumed runs stay bit-identical.
    pub fn sort_by_cell(&mut self) {
        self.state.updates_since_sort = 0;
        if self.state.particles.gas.len() < 2 {
            return;
        }
        let (grid, _) = self.build_grid();
        let t0 = Instant::now();
        let perm: Vec<usize> = grid.indices.iter().map(|&i| i as usize).collect();
        drop(grid);
        if perm.iter().enumerate().all(|(k, &p)| k == p) {
            return;
        }
        self.step_grid = None;
        self.state.particles.gas.permute(&perm);
        spmhd_core::particles::permute_vec(&mut self.state.ti_end, &perm);
        if let Some(b) = self.state.b_initial.as_mut() {
            spmhd_core::particles::permute_vec(b, &perm);
        }
        self.state.cell_sorts += 1;
        self.timers.add(Phase::Grid, t0);
    }

    fn take_output(&mut self, stats: bool) -> bool {
        let ti = self.state.ti_current;
        let list = if stats { &mut self.state.stats_ticks } else { &mut self.state.snapshot_ticks };
        let mut due = false;
        while list.first().is_some_and(|&t| t <= ti) {
            list.remove(0);
            due = true;
        }
        due
    }

    /// Density, gradient, switches and force for the `active` particles.
    fn compute_forces(&mut self, active: &[usize], first: bool) -> Result<(), EngineError> {
        self.step_grid = None;
        let (mut grid, _) = self.build_grid();
        let hp = self.hydro.clone();
        let t0 = Instant::now();
        // Density.
        let candidates: Candidates;
        {
            let gas = &self.state.particles.gas;
            let (out, cand) = density_with_candidates::<K>(&grid, &gas.x, &gas.mass, &gas.h, active, &hp);
            candidates = cand;
            self.state.h_failures += store::density(&mut self.state.particles.gas, active, &out, &hp);
        }
        if first {
            if let (Some(b), Some(mut m)) = (self.state.b_initial.take(), self.state.particles.gas.mhd.take()) {
                self.scheme.init_from_b(&self.state.particles.gas, &mut m, &b, &self.ctx);
                self.state.particles.gas.mhd = Some(m);
            }
        }
        self.timers.add(Phase::Density, t0);
        // The gradient and force loops need the supports of the new h. After the first step
        // the density grid is kept (same positions; its cells were sized from the drifted h,
        // which differs from the new h by the step's small change) and only its per-cell radii
        // are renewed; the first step rebuilds, as its initial h may be far off.
        let (grid, support) = if first {
            self.build_grid()
        } else {
            let t0 = Instant::now();
            let support = self.supports();
            grid.set_radii(&support);
            self.timers.add(Phase::Grid, t0);
            (grid, support)
        };
        let t0 = Instant::now();
        // One mutual neighbour list (r < max(H_i, H_j)) for the gradient and force loops, the
        // density loop's final candidates filtered where they reach past every support: the
        // positions and smoothing lengths do not change between the loops.
        let ngb = grid.mutual_list_from_candidates(&self.state.particles.gas.x, &support, active, &candidates.list, &candidates.reach);
        drop(candidates);
        let domain = self.state.domain;
        // Signal speeds (c_ms with MHD) and the reciprocals of every particle: ρ, h, f and P
        // are fixed from here to the end of the force loop.
        {
            let gas = &mut self.state.particles.gas;
            if let Some(m) = gas.mhd.as_mut() {
                crate::mhd::tensile::refresh_plasma_beta(m, &gas.rho, &gas.pressure, self.ctx.mu_0);
            }
        }
        let pair_cache = {
            let gas = &self.state.particles.gas;
            let m = gas.mhd.as_ref().unwrap_or(&self.empty_mhd);
            let c_fast: Vec<f64> = (0..gas.len()).into_par_iter().map(|i| self.scheme.fast_speed(gas, m, i, &self.ctx)).collect();
            PairCache::new::<K>(gas, c_fast)
        };
        // Gradient.
        {
            let gas = &self.state.particles.gas;
            let m = gas.mhd.as_ref().unwrap_or(&self.empty_mhd);
            let out = gradient::<K, M>(&domain, &ngb, gas, m, &pair_cache, active, &self.scheme, &self.ctx);
            let mut mhd = self.state.particles.gas.mhd.take();
            let tl = self.state.timeline;
            // Time-line length per unit physical time (1, or H with ln a): the switches evolve
            // in physical time.
            let per_unit_time = self.expansion.timeline_step(1.0, self.time());
            // The switches of each active particle from its own fields only: evaluated in
            // parallel, stored serially below.
            let switches_of = |k: usize, i: usize| -> store::GradientStore {
                let o = &out[k];
                let gas = &self.state.particles.gas;
                let dt_alpha = if first { 0.0 } else { (tl.time(self.state.ti_end[i]) - tl.time(gas.time.ti_begin[i])) / per_unit_time };
                let hsup = K::GAMMA[2] * gas.h[i];
                let div_v_prev = if first { o.div_v } else { gas.div_v[i] };
                // The switches work in physical units, as SWIFT's SPHENIX `hydro_prepare_force`
                // does: ∇·v (with the Hubble flow), ∇×v and dt_alpha are physical already; the
                // smoothing length and support become a h, the sound and signal speeds
                // a^{−3(γ−1)/2} c (`a_factor_sound_speed`), and the conduction source
                // β H ∇²u/√u of the comoving u and ∇² takes a^{−1} a^{−3(γ−1)/2}. In a static
                // box every factor is exactly 1. (Before session 6 the comoving H and internal c
                // entered with the physical d(∇·v)/dt: S/c² was a⁻⁴ too large for γ = 5/3 and
                // α saturated at α_max in every converging cosmological flow.)
                let (a_c, fss) = (self.ctx.a, self.ctx.a_factor_sound_speed);
                let (h_p, hsup_p, c_p) = (a_c * gas.h[i], a_c * hsup, fss * gas.sound_speed[i]);
                let (v_sig_p, v_sig_cd_p, lap_u_p) = (fss * o.v_sig, fss * o.v_sig_cd, o.lap_u * fss / a_c);
                let balsara = switches::balsara_factor(&hp, o.div_v, o.curl_v, c_p, h_p);
                let alpha_visc = switches::viscosity_alpha(&hp, gas.alpha_visc[i], o.div_v, div_v_prev, o.curl_v, c_p, v_sig_p, v_sig_cd_p, hsup_p, h_p, dt_alpha);
                let alpha_diff = switches::diffusion_alpha(&hp, gas.alpha_diff[i], lap_u_p, gas.u[i], v_sig_p, hsup_p, o.alpha_visc_max_ngb, dt_alpha);
                store::GradientStore { div_v_prev, div_v: o.div_v, curl_v: o.curl_v, lap_u: o.lap_u, v_sig: o.v_sig, alpha_visc_max_ngb: o.alpha_visc_max_ngb, balsara, alpha_visc, alpha_diff }
            };
            let sw: Vec<store::GradientStore> = active.par_iter().enumerate().map(|(k, &i)| switches_of(k, i)).collect();
            let gas = &mut self.state.particles.gas;
            store::gradient(gas, active, &sw);
            // The scheme's per-particle end of the gradient loop reads the fields just stored.
            if let Some(m) = mhd.as_mut() {
                for (k, &i) in active.iter().enumerate() {
                    self.scheme.end_gradient(gas, m, i, out[k].mhd, &self.ctx);
                }
            }
            self.state.particles.gas.mhd = mhd;
        }
        // Smoothing pass (vector potential's B̄; compiled out unless the scheme has one). The
        // active set is the one the gradient loop just updated: an inactive neighbour keeps the
        // B̄ of its own last step, as it keeps the B of its last gradient loop.
        if M::NEEDS_SMOOTHING && self.scheme.smoothing_on() {
            if let Some(mut m) = self.state.particles.gas.mhd.take() {
                let gas = &self.state.particles.gas;
                let out = smooth::<K, M>(&grid, gas, &m, active, &self.scheme);
                for (k, &i) in active.iter().enumerate() {
                    self.scheme.end_smooth(gas, &mut m, i, out[k], &self.ctx);
                }
                self.state.particles.gas.mhd = Some(m);
            }
        }
        self.timers.add(Phase::Gradient, t0);
        let t0 = Instant::now();
        // Force. The Alfvén speeds from the B the force loop reads (the vector potential sets
        // B = ∇×A in its gradient loop).
        {
            let gas = &mut self.state.particles.gas;
            if let Some(m) = gas.mhd.as_mut() {
                crate::mhd::resistivity::refresh_alfven_speed(m, &gas.rho, self.ctx.mu_0);
            }
        }
        {
            let gas = &self.state.particles.gas;
            let m = gas.mhd.as_ref().unwrap_or(&self.empty_mhd);
            let out = force::<K, M>(&domain, &ngb, gas, m, &pair_cache, active, &self.scheme, &self.ctx);
            let mut mhd = self.state.particles.gas.mhd.take();
            let time = self.time();
            let step = self.state.step;
            let gas = &mut self.state.particles.gas;
            // The scheme's per-particle end of the force loop (before the hydro fields of the
            // particle are overwritten, as it always ran).
            let mag: Vec<(Vec3, f64)> = match mhd.as_mut() {
                Some(m) => active.iter().enumerate().map(|(k, &i)| self.scheme.end_force(gas, m, i, out[k].mhd, &self.ctx)).collect(),
                None => Vec::new(),
            };
            let res: Vec<store::ForceStore> = out
                .par_iter()
                .enumerate()
                .map(|(k, o)| {
                    let (a, du_dt) = mag.get(k).map_or((o.a, o.du_dt), |&(am, dum)| (o.a + am, o.du_dt + dum));
                    store::ForceStore { a, du_dt, dh_dt: o.dh_dt, v_sig: o.v_sig, min_ngb_bin: o.min_ngb_bin, max_ngb_bin: o.max_ngb_bin, mhd: () }
                })
                .collect();
            gas.mhd = mhd;
            if let Err(e) = store::force(gas, active, &res) {
                return Err(EngineError::NonFinite { step, time, field: e.field, id: gas.id[e.i], value: e.value });
            }
        }
        self.timers.add(Phase::Force, t0);
        self.step_grid = Some((grid, support));
        Ok(())
    }

    /// New time steps for the active particles, the opening half-kick, and the limiter.
    fn assign_steps(&mut self, active: &[usize]) -> Result<(), EngineError> {
        let tl = self.state.timeline;
        let ti = self.state.ti_current;
        let max_here = TimeLine::max_bin_at(ti);
        let time = self.time();
        let delta = self.integ.max_delta_bin;
        let t0 = Instant::now();
        // Bin 0 is the placeholder of a particle that never had a step: its neighbours' bins
        // say nothing yet, so the first assignment is limited against the *new* bins instead
        // (see `limit_initial_bins`).
        let initial = active.iter().any(|&i| self.state.particles.gas.time.bin[i] == 0);
        // Each particle's step from its own fields, in parallel; the first failure in the
        // order of the active list is reported, as by a serial loop.
        let mut new_bins: Vec<u8> = {
            let gas = &self.state.particles.gas;
            let m = gas.mhd.as_ref().unwrap_or(&self.empty_mhd);
            let bin_of = |&i: &usize| -> Result<u8, EngineError> {
                let dt = match self.integ.fixed_dt {
                    Some(dt) => dt,
                    None => {
                        // Physical time steps: the CFL ([`Self::dt_cfl`]); dh/dt is per
                        // unit drift factor, so a physical Δt corresponds to a² × that.
                        let a = self.ctx.a;
                        let dt_cfl = self.dt_cfl(gas, i);
                        let dt_h = if gas.dh_dt[i] != 0.0 { (self.hydro.log_max_h_change * gas.h[i] / gas.dh_dt[i]).abs() * a * a } else { f64::INFINITY };
                        let dt_mhd = self.scheme.timestep(gas, m, i, &self.ctx);
                        let dt_grav = self.grav_dt(&gas.a_grav[i], true);
                        let dt_phys = dt_cfl.min(dt_h).min(dt_mhd).min(dt_grav);
                        self.expansion.timeline_step(dt_phys, time).min(self.integ.dt_max)
                    }
                };
                if dt < self.integ.dt_min {
                    return Err(EngineError::DtTooSmall { dt, dt_min: self.integ.dt_min, id: gas.id[i], time, v_sig: gas.v_sig[i], h: gas.h[i] });
                }
                let mut b = tl.bin_for(dt).min(max_here);
                if self.integ.limiter && self.integ.fixed_dt.is_none() && !initial {
                    b = b.min(gas.min_ngb_bin[i].saturating_add(delta)).max(1);
                }
                Ok(b.max(1).min(MAX_BIN))
            };
            // Bin 0 marks a failure (every valid bin is ≥ 1); the first is re-evaluated for its error.
            let bins: Vec<u8> = active.par_iter().with_min_len(1024).map(|i| bin_of(i).unwrap_or(0)).collect();
            if let Some(k) = bins.par_iter().position_first(|&b| b == 0) {
                bin_of(&active[k])?;
            }
            bins
        };
        if initial && self.integ.limiter && self.integ.fixed_dt.is_none() {
            self.limit_initial_bins(active, &mut new_bins);
        }
        self.timers.add(Phase::Timestep, t0);
        let t0 = Instant::now();
        self.apply_cooling(active, &new_bins);
        self.timers.add(Phase::Cooling, t0);
        let t0 = Instant::now();
        // Particles whose neighbour walk in `wake_neighbours` can find someone to wake: an
        // inactive neighbour j is woken if bin_j > b_i + Δ, and bin_j ≤ max_ngb_bin_i (its bin
        // at this step's force loop; wake-ups only lower bins). An active neighbour's new bin
        // is ≤ its min_ngb_bin + Δ ≤ (old bin of i) + Δ, so it can only be too large if i's bin
        // went down. Everyone else is skipped: the same wake-ups, without the walk.
        let limiting = self.integ.limiter && self.integ.fixed_dt.is_none();
        let walkers: Vec<usize> = if limiting {
            let gas = &self.state.particles.gas;
            active
                .iter()
                .zip(&new_bins)
                .filter(|&(&i, &b)| self.limiter_walk_all || b < gas.time.bin[i] || b.saturating_add(self.integ.max_delta_bin) < gas.max_ngb_bin[i])
                .map(|(&i, _)| i)
                .collect()
        } else {
            Vec::new()
        };
        {
            let gas = &mut self.state.particles.gas;
            let set = store::active_set(active, gas);
            set.scatter(&mut gas.time.bin, |k, _| new_bins[k]);
            set.scatter(&mut gas.time.ti_begin, |_, _| ti);
            set.scatter(&mut self.state.ti_end, |k, _| ti + (1u64 << new_bins[k]));
        }
        // The opening half-kick of the new step.
        self.kick_gas(active, store::KickTo::HalfStep { ti, bins: &new_bins }, false);
        self.timers.add(Phase::Timestep, t0);
        if limiting && !walkers.is_empty() {
            self.wake_neighbours(&walkers);
        }
        self.step_grid = None;
        Ok(())
    }

    /// First assignment of the time-step limiter: relaxes the freshly computed bins until no
    /// particle's bin exceeds its smallest neighbour's by more than `max_delta_bin` (a few
    /// sweeps; each can only lower bins, so it terminates). Particles that are not being
    /// assigned keep their current bins as fixed constraints.
    fn limit_initial_bins(&self, active: &[usize], new_bins: &mut [u8]) {
        use rayon::prelude::*;
        let delta = self.integ.max_delta_bin;
        let built;
        let (grid, support) = match self.step_grid.as_ref() {
            Some((g, s)) => (g, s),
            None => {
                built = self.build_grid();
                (&built.0, &built.1)
            }
        };
        let gas = &self.state.particles.gas;
        let mut bins: Vec<u8> = gas.time.bin.clone();
        for (k, &i) in active.iter().enumerate() {
            bins[i] = new_bins[k];
        }
        for _sweep in 0..64 {
            let lowered: Vec<(usize, u8)> = active
                .par_iter()
                .filter_map(|&i| {
                    let mut lo = u8::MAX;
                    grid.for_each_mutual(&gas.x, &support, &gas.x[i], support[i], |j, _, _| {
                        if bins[j] > 0 {
                            lo = lo.min(bins[j]);
                        }
                    });
                    let cap = lo.saturating_add(delta);
                    (bins[i] > cap).then_some((i, cap.max(1)))
                })
                .collect();
            if lowered.is_empty() {
                break;
            }
            for (i, b) in lowered {
                bins[i] = b;
            }
        }
        for (k, &i) in active.iter().enumerate() {
            new_bins[k] = bins[i];
        }
    }

    /// Time-step limiter (Saitoh & Makino 2009; Durier & Dalla Vecchia 2012; SWIFT
    /// `timestep_limiter`): an inactive particle within the support of an active one whose new
    /// bin is more than `max_delta_bin` smaller has its step cut now onto the allowed bin
    /// ([`Self::cut_step`]).
    fn wake_neighbours(&mut self, active: &[usize]) {
        let delta = self.integ.max_delta_bin;
        let (grid, support) = match self.step_grid.take() {
            Some(g) => g,
            None => self.build_grid(),
        };
        let t0 = Instant::now();
        let gas = &self.state.particles.gas;
        let ti = self.state.ti_current;
        let ti_end = &self.state.ti_end;
        use rayon::prelude::*;
        let mut wake: Vec<(usize, u8)> = active
            .par_iter()
            .flat_map_iter(|&i| {
                let mut v = Vec::new();
                let bi = gas.time.bin[i];
                grid.for_each_mutual(&gas.x, &support, &gas.x[i], support[i], |j, _, _| {
                    if ti_end[j] > ti && gas.time.bin[j] > bi + delta {
                        v.push((j, bi + delta));
                    }
                });
                v
            })
            .collect();
        wake.sort_unstable();
        let mut count = 0;
        for (j, nb) in wake {
            if self.cut_step(j, nb) {
                count += 1;
            }
        }
        self.state.wakeups += count;
        self.timers.add(Phase::Timestep, t0);
    }

    /// Ends the current step of gas particle j early (limiter wake-up, feedback
    /// synchronisation): its new step starts now on bin ≤ `nb`, at most the largest bin that
    /// starts at the current tick (SWIFT's `max_active_bin`). As SWIFT's
    /// `timestep_process_sync_part` and the limiter's wake-up do, the kick of the step being
    /// cut is undone back to now with the rates (a, du/dt, cooling) that it was given with —
    /// the particle is then integrated to now as if its step had ended here — and the first
    /// half-kick of the new step is given with the same rates (no force loop has run for it).
    /// Only moving the step end, as before, left the half-kick of the old, long step in place,
    /// and the next activation integrated from the old mid-step (possibly *backwards*, when the
    /// new end is before it) with the new rates: a spurious kick of (rate_old − rate_new) ×
    /// (remaining half-step). Returns whether the step was cut (not if it already ends no later
    /// than the new one would).
    pub(crate) fn cut_step(&mut self, j: usize, nb: u8) -> bool {
        let ti = self.state.ti_current;
        let end_now = self.state.ti_end[j];
        if end_now <= ti {
            return false;
        }
        let nb = nb.min(TimeLine::max_bin_at(ti)).max(1);
        let new_end = ti + (1u64 << nb);
        if new_end >= end_now {
            return false;
        }
        self.kick_to(j, ti);
        self.state.ti_end[j] = new_end;
        let gas = &mut self.state.particles.gas;
        gas.time.bin[j] = nb;
        gas.time.ti_begin[j] = ti;
        self.kick_to(j, ti + (1u64 << (nb - 1)));
        true
    }
}
