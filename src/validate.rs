//! `spmhd validate`: run a validation problem at several resolutions and report its error
//! norm against the exact (or reference) solution versus wall time, as text, CSV, JSON and PNG.

use crate::dispatch::{dispatch, select, SchemeVisitor};
use crate::run::{build_scene, check_scene, hydro_params, integrator_params, RunError};
use spmhd_core::config::Config;
use spmhd_core::kernel::Kernel;
use spmhd_core::particles::{Particles, Vec3};
use spmhd_io::plot::{plot_error_vs_time, plot_profiles, Series};
use spmhd_io::table::{Table, Value};
use spmhd_physics::analytic;
use spmhd_physics::engine::Engine;
use spmhd_physics::mhd::MhdScheme;
use spmhd_physics::scene::Scene;
use spmhd_physics::stats::{totals, Totals};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// A validation request from the command line.
pub struct Request {
    pub problem: String,
    pub resolutions: Vec<usize>,
    pub quick: bool,
    pub output: PathBuf,
    pub params: Vec<String>,
}

/// What a validation produced.
pub struct Report {
    pub text: String,
    pub table: Table,
    /// Error norms per resolution: (resolution, name, value).
    pub norms: Vec<(usize, String, f64)>,
    pub pass: bool,
}

/// Result of one in-memory simulation.
pub struct Outcome {
    pub particles: Particles,
    pub domain: spmhd_core::neighbours::Domain,
    pub time: f64,
    pub wall: f64,
    pub steps: u64,
    pub updates: u64,
    pub first: Totals,
    pub last: Totals,
    pub wakeups: u64,
    pub h_failures: u64,
    pub mu_0: f64,
    /// Totals at every step (for histories: energy, R0, magnetic energy).
    pub history: Vec<Totals>,
}

struct Simulate<'a> {
    cfg: &'a Config,
    keep_history: bool,
    /// Stop after the initialising step (density, gradient and force of every particle on
    /// the initial state): the t_end = 0 operator tests.
    initial_only: bool,
    /// Run this scene instead of the one `InitialConditions:` names (e.g. a density-contrast
    /// ratio the catalogue does not build).
    scene: Option<Scene>,
}

impl SchemeVisitor for Simulate<'_> {
    type Out = Result<Outcome, RunError>;
    fn visit<K: Kernel, M: MhdScheme>(self, scheme: M) -> Self::Out {
        let scene = match self.scene {
            Some(s) => s,
            None => build_scene(self.cfg)?,
        };
        check_scene(&scene)?;
        let domain = scene.domain;
        let mu_0 = scene.mu_0;
        let mut e = crate::run::configure(self.cfg, Engine::<K, M>::new(scene, hydro_params(self.cfg), integrator_params(self.cfg), scheme, &[], &[]))?;
        let t0 = Instant::now();
        let mut updates = 0u64;
        let mut history = Vec::new();
        let r = e.step()?;
        updates += r.active as u64;
        let mut first = totals(&e.state.particles, mu_0);
        first.time = e.time();
        if self.keep_history {
            history.push(first.clone());
        }
        // `initial_only` is fixed: the loop runs to the `finished` break below, or not at all.
        #[allow(clippy::while_immutable_condition)]
        while !self.initial_only {
            let r = e.step()?;
            updates += r.active as u64;
            if self.keep_history && r.active > 0 {
                let mut t = totals(&e.state.particles, mu_0);
                t.time = r.time;
                t.step = r.step;
                history.push(t);
            }
            if r.finished {
                break;
            }
        }
        let wall = t0.elapsed().as_secs_f64();
        let mut last = totals(&e.state.particles, mu_0);
        last.time = e.time();
        Ok(Outcome {
            time: e.time(),
            particles: e.state.particles,
            domain,
            wall,
            steps: e.state.step,
            updates,
            first,
            last,
            wakeups: e.state.wakeups,
            h_failures: e.state.h_failures,
            mu_0,
            history,
        })
    }
}

/// Runs a parsed config in memory (no files written).
pub fn simulate(cfg: &Config, keep_history: bool) -> Result<Outcome, RunError> {
    let sel = select(cfg)?;
    dispatch(cfg, &sel, Simulate { cfg, keep_history, initial_only: false, scene: None })?
}

/// Builds the engine and performs only the initialising step (density with h iteration,
/// gradient and force loops for every particle on the initial state): the MHD fields
/// (∇·B, ∇×B, …) of the returned particles are those of the initial conditions. For the
/// t_end = 0 operator tests; `time` is 0 and `steps` 0.
pub fn simulate_initial(cfg: &Config) -> Result<Outcome, RunError> {
    let sel = select(cfg)?;
    dispatch(cfg, &sel, Simulate { cfg, keep_history: false, initial_only: true, scene: None })?
}

/// As [`simulate`] / [`simulate_initial`] (`initial_only`) for an explicitly built scene (the
/// config supplies the schemes, parameters and times; its `InitialConditions:` is ignored).
pub fn simulate_scene(cfg: &Config, scene: Scene, initial_only: bool, keep_history: bool) -> Result<Outcome, RunError> {
    let sel = select(cfg)?;
    dispatch(cfg, &sel, Simulate { cfg, keep_history, initial_only, scene: Some(scene) })?
}

/// The default parameter file of a validation problem.
pub fn problem_yaml(name: &str, resolution: usize) -> Result<String, RunError> {
    let info = spmhd_physics::problems::info(name).ok_or_else(|| {
        let hint = spmhd_physics::problems::closest_name(name).map(|n| format!(", did you mean `{n}`?")).unwrap_or_default();
        RunError::Other(format!("unknown validation problem `{name}`{hint} (see `spmhd validate --list`)"))
    })?;
    let scene = spmhd_physics::problems::build(name, info.quick_resolution.min(resolution).max(2)).map_err(RunError::Other)?;
    let (kernel, eta) = problem_kernel(name).unwrap_or(if info.mhd { ("quintic-spline", 1.3663) } else { ("cubic-spline", 1.2348) });
    // The operator tests have t_end = 0 (evaluate the operators on the initial state); a
    // config needs time_end > time_begin, so give them a nominal end time of 1. Their
    // validators stop after the initialising step (`simulate_initial`).
    let t_end = if scene.t_end > 0.0 { scene.t_end } else { 1.0 };
    let mut y = format!(
        "MetaData: {{ run_name: {name} }}
InternalUnitSystem: {{ UnitMass_in_cgs: 1, UnitLength_in_cgs: 1, UnitVelocity_in_cgs: 1, UnitCurrent_in_cgs: 1, UnitTemp_in_cgs: 1 }}
TimeIntegration: {{ time_begin: 0, time_end: {t_end}, dt_min: 1e-12, dt_max: 1e-2 }}
Snapshots: {{ basename: {name}, delta_time: {t_end} }}
Statistics: {{ delta_time: {t_end} }}
SPH: {{ resolution_eta: {eta}, CFL_condition: {cfl}, adiabatic_index: {g}{sph_extra} }}
InitialConditions: {{ problem: {name}, resolution: {resolution} }}
PhysicalConstants: {{ mu_0: 1.0 }}
",
        g = scene.gamma,
        cfl = problem_cfl(name),
        sph_extra = problem_sph_extra(name),
    );
    if info.mhd {
        y.push_str(
            "MHD: { monopole_subtraction: 1.0, artificial_diffusion: 1.0, hyperbolic_dedner: 1.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0 }\n",
        );
        let _ = writeln!(y, "Schemes: {{ kernel: {kernel}, mhd: direct-induction, divergence_operator: anti-symmetric, cleaning: dedner, resistivity: hopkins2016 }}");
    } else {
        let _ = writeln!(y, "Schemes: {{ kernel: {kernel} }}");
    }
    Ok(y)
}

/// Problem-specific kernel and η of the default parameter file, where SWIFT's own example of
/// the problem uses another than the MHD default (quintic, η = 1.3663).
///
/// `alfven` runs as SWIFT's `CircularlyPolarisedAlfvenWave` example does: quartic spline,
/// η = 1.2 (≈ 52 neighbours; swift-mhd-notes §3). Against the quintic at η = 1.3663 (≈ 88)
/// the wave's phase error, which dominates L1(B⊥), is 24–36 % smaller at equal N, and the cost
/// per particle-update is half: res 8 / 12 / 16 give L1(B⊥) 3.44e-2 / 1.78e-2 / 9.08e-3
/// against 4.53e-2 / 2.51e-2 / 1.42e-2 (Phantom at these N: 4.31e-2 / 2.30e-2 / 1.27e-2;
/// docs/validation.md, Alfvén wave). `-P Schemes:kernel=quintic-spline -P
/// SPH:resolution_eta=1.3663` gives the old default back.
///
/// `gresho` runs the quintic at η = 1.3663 (≈ 113 neighbours). The steady vortex is decided by
/// the zeroth-order (E0) error of the SPH pressure gradient in a shearing particle distribution,
/// which a wider, smoother kernel lowers (Dehnen & Aly 2012). At t = 1 the cubic spline at
/// η = 1.2348 gives L1(v_φ) 0.260 / 0.215 / 0.202 / 0.173 at res 16 / 24 / 32 / 48 (order
/// 0.4); the quintic gives 0.137 / 0.119 / 0.095 / 0.067, and 0.053 at res 64 (order 0.72).
/// Viscosity and conduction are not the cause (off: 0.188 and 0.203 at res 32).
/// `-P Schemes:kernel=cubic-spline -P SPH:resolution_eta=1.2348` gives the hydro default back.
fn problem_kernel(name: &str) -> Option<(&'static str, f64)> {
    match name {
        "alfven" => Some(("quartic-spline", 1.2)),
        "gresho" => Some(("quintic-spline", 1.3663)),
        _ => None,
    }
}

/// CFL number of the default parameter file: 0.1, or SWIFT's example value where the
/// comparison with SWIFT needs it.
///
/// `brio-wu` runs at SWIFT's `BrioWuShock` value, 0.075. At SWIFT's 124,416 particles the
/// whole-tube mean h|∇·B|/|B| (SWIFT's statistics measure) is then 1.11e-4 against SWIFT's
/// 1.2e-4; at 0.1 it is 1.20e-4. The L1 errors are the same to three digits, and the run
/// costs 5 % more wall time: the dense side sets the step count in both (docs/validation.md,
/// Brio–Wu, session 13).
fn problem_cfl(name: &str) -> f64 {
    match name {
        "brio-wu" => 0.075,
        _ => 0.1,
    }
}

/// Problem-specific `SPH:` keys of the default parameter file.
///
/// `brio-wu` runs without the Balsara limiter, as Phantom runs its MHD shock tubes: the slow
/// shock carries a tangential velocity jump (Δv_y ≈ 1.6 Δv_x), so |∇×v| > |∇·v| there and the
/// limiter removes most of the viscosity. The under-dissipated jump is then only ~2 h wide, and
/// across it the non-conservative tensile correction −B(∇·B)_sym injects y-momentum at a rate
/// that does not shrink with h: the post-slow-shock v_x converges to −0.274 instead of −0.240
/// (docs/validation.md, Brio–Wu). `-P SPH:balsara_limiter=true` gives SWIFT's SPHENIX again.
///
/// `brio-wu` also floors the artificial conduction at α_D = 0.5 (`diffusion_alpha: 0.5`,
/// `diffusion_alpha_min: 0.5`; the SPHENIX switch still raises it up to its cap). With the
/// switch alone α_D decays behind the slow shock, the fast rarefaction is too shallow, and
/// v_x, v_y there converge 2–3 % off (28 of 30 plateau values within 2 % at res 1024 on the
/// thin tube). Phantom holds α_u = 1; that meets the plateaus but widens the contact, and the
/// wide tube's L1 ρ at SWIFT's 124,416 particles rises from 0.92 to 1.01 of SWIFT's. The floor
/// of 0.5 keeps both: L1 ρ / B_y 0.97 / 0.96 of SWIFT's there, and the slow-shock state within
/// 1.4 % at res 512 (docs/validation.md, Brio–Wu, session 20). `-P SPH:diffusion_alpha=0
/// -P SPH:diffusion_alpha_min=0` gives the switch alone again.
///
/// `noh` runs with the Cullen & Dehnen (2010, eq. 13) viscosity-switch denominator and SWIFT's
/// signal velocity (`viscosity_switch: cullen-dehnen-swift-vsig`). SPHENIX's switch divides the
/// shock indicator by c_s², which is ≈ 1e-6 in the cold converging inflow, so α saturates at
/// α_max there and the inflow is heated long before the shock; the plateau then grows only
/// linearly with resolution (median ρ 7.6, 9.1 at res 10, 12 against 64). With v_sig² in the
/// denominator the plateau is within the issue's 20 % from res 24 (110 k particles: 53.3,
/// docs/validation.md, Noh). `-P SPH:viscosity_switch=sphenix` gives SWIFT's SPHENIX again.
fn problem_sph_extra(name: &str) -> &'static str {
    match name {
        "brio-wu" => ", balsara_limiter: false, diffusion_alpha: 0.5, diffusion_alpha_min: 0.5",
        "noh" => ", viscosity_switch: cullen-dehnen-swift-vsig",
        _ => "",
    }
}

/// Problems with a validator, and their descriptions.
pub fn list() -> Vec<(&'static str, &'static str)> {
    let mut v: Vec<_> = spmhd_physics::problems::PROBLEMS.iter().filter(|p| has_validator(p.name)).map(|p| (p.name, p.description)).collect();
    v.extend(crate::validate_cosmo::list());
    v
}

pub(crate) fn has_validator(name: &str) -> bool {
    matches!(name, "sod" | "sedov" | "noh" | "gresho") || crate::validate_mhd::has_validator(name) || crate::validate_cosmo::has_validator(name)
}

/// Error norms and a profile of one finished run.
pub(crate) struct Evaluation {
    pub norms: Vec<(String, f64)>,
    /// (x label, y label, particle x, particle q, exact x, exact q), drawn as `profile_<res>.png`.
    pub profile: Option<(String, String, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>)>,
    /// Further profiles, drawn as `<stem>_<res>.png`.
    pub extra_profiles: Vec<ProfilePlot>,
    /// Acceptance (problem-specific, documented in docs/validation.md).
    pub pass: bool,
    pub note: String,
}

/// A particle profile (scatter) with an optional exact/reference curve.
pub(crate) struct ProfilePlot {
    pub stem: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub px: Vec<f64>,
    pub pq: Vec<f64>,
    pub exact: Option<(Vec<f64>, Vec<f64>)>,
}

/// One rung of a ladder: the cost of everything run for it (several simulations for the MHD
/// comparisons) and its evaluation.
pub(crate) struct Rung {
    pub n_gas: usize,
    pub steps: u64,
    pub wall: f64,
    pub updates: u64,
    pub time: f64,
    pub ev: Evaluation,
    /// Extra report lines (indented under the rung's summary line).
    pub lines: Vec<String>,
}

/// Number density of the dense state of a shock tube (`problems::hydro::tube`: equal masses,
/// 8:1 density, so the dense half of the volume holds 8/9 of the particles). Its cube root is
/// the dense particles per unit length; sod and brio-wu bin by it.
pub(crate) fn tube_dense_number_density(o: &Outcome) -> f64 {
    let n = o.particles.gas.len().max(1) as f64;
    let v = o.domain.size.x * o.domain.size.y * o.domain.size.z;
    8.0 / 9.0 * n / (0.5 * v)
}

fn radial(o: &Outcome, centre: Vec3) -> Vec<f64> {
    o.particles.gas.x.iter().map(|x| o.domain.separation(x, &centre).norm()).collect()
}

pub(crate) fn evaluate(problem: &str, o: &Outcome, gamma: f64) -> Evaluation {
    if crate::validate_mhd::has_validator(problem) {
        return crate::validate_mhd::evaluate(problem, o, gamma);
    }
    let g = &o.particles.gas;
    let t = o.time;
    match problem {
        "sod" => {
            // Exact Riemann solution at the standard interface x = 1.5 (left = dense state).
            let sol = analytic::riemann::solve(analytic::riemann::RiemannState::new(1.0, 0.0, 1.0), analytic::riemann::RiemannState::new(0.125, 0.0, 0.1), gamma);
            let x: Vec<f64> = g.x.iter().map(|x| x.x).collect();
            let range = (1.1, 1.95);
            let bins = 64;
            let rho: Vec<f64> = g.rho.clone();
            let vx: Vec<f64> = g.v.iter().map(|v| v.x).collect();
            let p: Vec<f64> = g.pressure.clone();
            let ex = |k: usize| move |xx: f64| {
                let s = sol.at(xx, t, 1.5);
                [s.0, s.1, s.2][k]
            };
            let l1_rho = analytic::l1_binned(&x, &rho, ex(0), bins, range);
            let l1_v = analytic::l1_binned(&x, &vx, ex(1), bins, range);
            let l1_p = analytic::l1_binned(&x, &p, ex(2), bins, range);
            // Per-particle L1 (Price 2012; the measure of Phantom's shock-tube convergence
            // plots): no bin-width floor, so the order is not capped at high resolution by
            // the fixed 64 bins above (a bin straddling a jump of Δq errs by ~Δq/2 whatever
            // the resolution: ≈ 2e-3 in ρ from the contact and shock together).
            let l1p_rho = analytic::l1_particles_in_range(&x, &rho, ex(0), range);
            let l1p_v = analytic::l1_particles_in_range(&x, &vx, ex(1), range);
            let l1p_p = analytic::l1_particles_in_range(&x, &p, ex(2), range);
            // Layer-binned L1: bins one dense BCC cell wide (the cell count inferred from N and
            // the volume, as for Brio–Wu), so each bin averages a lattice layer of the section
            // (the transverse particle noise) and the bin-width floor falls with h like the
            // error itself: the measure of the 1-D solution's convergence.
            let n_dense = tube_dense_number_density(o);
            let layers = (((range.1 - range.0) * (0.5 * n_dense).cbrt()).round() as usize).max(8);
            // The lattice's SPH density differs from the nominal one by a resolution-independent
            // factor s (cubic spline, η = 1.2348, BCC: s = 0.9931): both states start at
            // (sρ, sP), whose exact solution is the nominal one with ρ, P × s and v unchanged
            // (the Riemann problem is invariant under ρ, P → sρ, sP). Measured in the dense
            // gas the waves have not reached, x ∈ (0.8, 1.2).
            let s_lat = analytic::median_in_range(&x, &rho, (0.8, 1.2)).unwrap_or(f64::NAN);
            let l1l_rho = analytic::l1_binned(&x, &rho, ex(0), layers, range);
            let l1l_v = analytic::l1_binned(&x, &vx, ex(1), layers, range);
            let l1l_p = analytic::l1_binned(&x, &p, ex(2), layers, range);
            let l1l_rho_s = analytic::l1_binned(&x, &rho, |xx| s_lat * ex(0)(xx), layers, range);
            let l1l_p_s = analytic::l1_binned(&x, &p, |xx| s_lat * ex(2)(xx), layers, range);
            // Cell-averaged L1 (the convergence measure): the 64 bins against the bin average
            // of the exact solution (no floor from bins that hold a jump, see
            // `analytic::l1_binned_averaged`), ρ and P against the states the particles carry
            // (× s, as above). Glass tubes (`tube_lattice: glass`): order 0.93 in ρ over res
            // 48 → 384 (docs/validation.md, Sod on glass tubes).
            let l1c_rho = analytic::l1_binned_averaged(&x, &rho, |xx| s_lat * ex(0)(xx), bins, range, 32);
            let l1c_v = analytic::l1_binned_averaged(&x, &vx, ex(1), bins, range, 32);
            let l1c_p = analytic::l1_binned_averaged(&x, &p, |xx| s_lat * ex(2)(xx), bins, range, 32);
            let de = (o.last.e_tot - o.first.e_tot).abs() / o.first.e_tot;
            let xs: Vec<f64> = (0..400).map(|i| range.0 + (range.1 - range.0) * i as f64 / 399.0).collect();
            let exq: Vec<f64> = xs.iter().map(|&xx| ex(0)(xx)).collect();
            let sel: Vec<usize> = (0..x.len()).filter(|&i| x[i] > range.0 && x[i] < range.1).collect();
            Evaluation {
                norms: vec![
                    ("L1_rho".into(), l1_rho),
                    ("L1_vx".into(), l1_v),
                    ("L1_P".into(), l1_p),
                    ("L1_rho_particles".into(), l1p_rho),
                    ("L1_vx_particles".into(), l1p_v),
                    ("L1_P_particles".into(), l1p_p),
                    ("L1_rho_layers".into(), l1l_rho),
                    ("L1_vx_layers".into(), l1l_v),
                    ("L1_P_layers".into(), l1l_p),
                    ("L1_rho_layers_lattice_states".into(), l1l_rho_s),
                    ("L1_P_layers_lattice_states".into(), l1l_p_s),
                    ("L1_rho_cells".into(), l1c_rho),
                    ("L1_vx_cells".into(), l1c_v),
                    ("L1_P_cells".into(), l1c_p),
                    ("lattice_density_bias".into(), (1.0 - s_lat).abs()),
                    ("energy_rel_error".into(), de),
                ],
                profile: Some(("x".into(), "density".into(), sel.iter().map(|&i| x[i]).collect(), sel.iter().map(|&i| rho[i]).collect(), xs, exq)),
                extra_profiles: vec![],
                pass: de < 1e-3 && l1_rho < 0.05,
                note: format!("energy conserved to {de:.1e} (limiter wake-ups {})", o.wakeups),
            }
        }
        "sedov" => {
            let c = Vec3::from(spmhd_physics::problems::hydro::SEDOV_CENTRE);
            let sed = analytic::sedov::Sedov::new(gamma, spmhd_physics::problems::hydro::SEDOV_RHO, spmhd_physics::problems::hydro::SEDOV_ENERGY);
            let r = radial(o, c);
            let r_s = sed.shock_radius(t);
            // Shock position: radius of the peak of the binned density profile (the usual
            // measure in SPH Sedov tests). The half-height point of the outer flank is
            // reported too; at low resolution it sits ahead of the analytic front because
            // SPH spreads the jump over ~2h.
            let bins = 60;
            let (centres, means) = analytic::binned_means(&r, &g.rho, bins, (0.0, 1.5 * r_s));
            let mut best = (0.0, 0.0, 0usize);
            for (k, (cx, m)) in centres.iter().zip(&means).enumerate() {
                if let Some(m) = m {
                    if *m > best.1 {
                        best = (*cx, *m, k);
                    }
                }
            }
            let rho0 = spmhd_physics::problems::hydro::SEDOV_RHO;
            let half = rho0 + 0.5 * (best.1 - rho0);
            let mut front = best.0;
            let mut prev = (best.0, best.1);
            for k in best.2 + 1..centres.len() {
                if let Some(m) = means[k] {
                    if m < half {
                        front = prev.0 + (centres[k] - prev.0) * (prev.1 - half) / (prev.1 - m);
                        break;
                    }
                    prev = (centres[k], m);
                }
            }
            let err = (best.0 / r_s - 1.0).abs();
            let l1 = analytic::l1_binned(&r, &g.rho, |rr| sed.density(rr, t), bins, (0.0, 1.5 * r_s));
            let xs: Vec<f64> = (0..400).map(|i| 1.5 * r_s * i as f64 / 399.0).collect();
            let exq: Vec<f64> = xs.iter().map(|&rr| sed.density(rr, t)).collect();
            let sel: Vec<usize> = (0..r.len()).filter(|&i| r[i] < 1.5 * r_s).collect();
            Evaluation {
                norms: vec![("shock_radius_rel_error".into(), err), ("L1_rho".into(), l1)],
                profile: Some(("r".into(), "density".into(), sel.iter().map(|&i| r[i]).collect(), sel.iter().map(|&i| g.rho[i]).collect(), xs, exq)),
                extra_profiles: vec![],
                pass: err < 0.02,
                note: format!("density peak {:.2} at r = {:.4}, analytic shock {r_s:.4}; half-height of the outer flank at r = {front:.4}", best.1, best.0),
            }
        }
        "noh" => {
            let c = Vec3::new(1.0, 1.0, 1.0);
            let noh = analytic::noh::Noh::standard(gamma);
            let r = radial(o, c);
            let rs = noh.shock_radius(t);
            // Post-shock plateau outside the wall-heating core: 0.25 r_s < r < 0.75 r_s.
            let plateau = analytic::median_in_range(&r, &g.rho, (0.25 * rs, 0.75 * rs)).unwrap_or(f64::NAN);
            let err = (plateau / noh.post_shock_density() - 1.0).abs();
            let l1 = analytic::l1_binned(&r, &g.rho, |rr| noh.density(rr, t), 40, (0.0, 0.4));
            let xs: Vec<f64> = (1..400).map(|i| 0.4 * i as f64 / 399.0).collect();
            let exq: Vec<f64> = xs.iter().map(|&rr| noh.density(rr, t)).collect();
            let sel: Vec<usize> = (0..r.len()).filter(|&i| r[i] < 0.4).collect();
            let finite = g.rho.iter().chain(g.u.iter()).all(|v| v.is_finite());
            // Shock position: the innermost 0.01-wide radial bin whose median v_r is below
            // −1/2 (the inflow has v_r = −1, the shocked gas 0), scanning outwards from the
            // first bin with particles.
            let vr: Vec<f64> = (0..g.len()).map(|i| {
                let d = o.domain.separation(&g.x[i], &c);
                if r[i] > 0.0 { g.v[i].dot(&d) / r[i] } else { 0.0 }
            }).collect();
            let mut r_shock = f64::NAN;
            for k in 0..50 {
                let (lo, hi) = (0.01 * k as f64, 0.01 * (k + 1) as f64);
                if let Some(m) = analytic::median_in_range(&r, &vr, (lo, hi)) {
                    if m < -0.5 {
                        r_shock = lo;
                        break;
                    }
                }
            }
            // Pre-shock heating: median u just inside r = 0.45 (the exact inflow is cold, u → 0).
            let u_pre = analytic::median_in_range(&r, &g.u, (0.40, 0.45)).unwrap_or(f64::NAN);
            let de = (o.last.e_tot - o.first.e_tot).abs() / o.first.e_tot;
            Evaluation {
                norms: vec![("plateau_rel_error".into(), err), ("L1_rho".into(), l1), ("energy_rel_error".into(), de)],
                profile: Some(("r".into(), "density".into(), sel.iter().map(|&i| r[i]).collect(), sel.iter().map(|&i| g.rho[i]).collect(), xs, exq)),
                extra_profiles: vec![],
                pass: finite && err < 0.2,
                note: format!("post-shock plateau median ρ = {plateau:.2} (analytic {:.0}), shock at r ≈ {r_shock:.2} (analytic {rs:.2}), pre-shock u(0.40–0.45) = {u_pre:.3e} (analytic 0), energy conserved to {de:.1e}", noh.post_shock_density()),
            }
        }
        "gresho" => {
            let gr = analytic::gresho::Gresho::default();
            let c = Vec3::new(0.5, 0.5, 0.0);
            let mut r = Vec::with_capacity(g.len());
            let mut vphi = Vec::with_capacity(g.len());
            for i in 0..g.len() {
                let mut d = o.domain.separation(&g.x[i], &c);
                d.z = 0.0;
                let rr = d.norm();
                let e_phi = if rr > 0.0 { Vec3::new(-d.y / rr, d.x / rr, 0.0) } else { Vec3::zeros() };
                r.push(rr);
                vphi.push(g.v[i].dot(&e_phi));
            }
            let l1 = analytic::l1_binned(&r, &vphi, |rr| gr.v_phi(rr), 40, (0.0, 0.5));
            let xs: Vec<f64> = (0..400).map(|i| 0.5 * i as f64 / 399.0).collect();
            let exq: Vec<f64> = xs.iter().map(|&rr| gr.v_phi(rr)).collect();
            let sel: Vec<usize> = (0..r.len()).filter(|&i| r[i] < 0.5).collect();
            Evaluation {
                norms: vec![("L1_vphi".into(), l1)],
                profile: Some(("r".into(), "v_phi".into(), sel.iter().map(|&i| r[i]).collect(), sel.iter().map(|&i| vphi[i]).collect(), xs, exq)),
                extra_profiles: vec![],
                pass: l1 < 0.1,
                note: String::new(),
            }
        }
        _ => Evaluation { norms: vec![], profile: None, extra_profiles: vec![], pass: false, note: "no validator".into() },
    }
}

/// Least-squares slope of log(err) against log(Δx ∝ 1/resolution).
pub fn convergence_order(points: &[(usize, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points.iter().filter(|(_, e)| *e > 0.0 && e.is_finite()).map(|&(r, e)| ((1.0 / r as f64).ln(), e.ln())).collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / n, sy / n);
    let (mut num, mut den) = (0.0, 0.0);
    for p in &pts {
        num += (p.0 - mx) * (p.1 - my);
        den += (p.0 - mx) * (p.0 - mx);
    }
    (den > 0.0).then(|| num / den)
}

/// Runs the validation ladder of one problem.
pub fn run(req: &Request) -> Result<Report, RunError> {
    let name = req.problem.as_str();
    // Cosmology and gravity problems (issue 4) have their own ladder runner.
    if crate::validate_cosmo::has_validator(name) {
        return crate::validate_cosmo::run(req);
    }
    let info = spmhd_physics::problems::info(name).ok_or_else(|| RunError::Other(format!("unknown problem `{name}`; `spmhd validate --list` names them")))?;
    if !has_validator(name) {
        return Err(RunError::Other(format!("problem `{name}` has no validator yet; validated problems: {}", list().iter().map(|p| p.0).collect::<Vec<_>>().join(", "))));
    }
    let mhd = crate::validate_mhd::has_validator(name);
    let resolutions: Vec<usize> = if !req.resolutions.is_empty() {
        req.resolutions.clone()
    } else if mhd {
        // MHD ladders are sized for the shared 2-core machine (validate_mhd::ladder).
        crate::validate_mhd::ladder(name, req.quick)
    } else if req.quick {
        vec![info.quick_resolution]
    } else {
        vec![info.quick_resolution, (info.quick_resolution + info.default_resolution) / 2, info.default_resolution]
    };
    let dir = req.output.join(name);
    std::fs::create_dir_all(&dir).map_err(|e| RunError::Other(format!("cannot create {}: {e}", dir.display())))?;
    let threads = rayon::current_num_threads();
    let mut text = String::new();
    let _ = writeln!(text, "{name}: {}", info.description.split(". ").next().unwrap_or(""));
    let mut table = Table::new(["problem", "resolution", "n_gas", "threads", "steps", "wall_s", "cpu_us_per_update", "norm", "value", "pass"]);
    let mut norms = Vec::new();
    let mut pass = true;
    let mut series: std::collections::BTreeMap<String, Vec<(f64, f64)>> = Default::default();
    let mut by_norm: std::collections::BTreeMap<String, Vec<(usize, f64)>> = Default::default();
    for &res in &resolutions {
        let rung = if mhd {
            crate::validate_mhd::rung(name, res, req, &dir)?
        } else {
            let yaml = problem_yaml(name, res)?;
            let cfg = Config::from_yaml(&yaml, &format!("validate:{name}"), &req.params)?;
            let o = simulate(&cfg, false)?;
            let ev = evaluate(name, &o, cfg.sph.adiabatic_index);
            Rung { n_gas: o.particles.gas.len(), steps: o.steps, wall: o.wall, updates: o.updates, time: o.time, ev, lines: vec![] }
        };
        let ev = &rung.ev;
        let cpu_us = rung.wall * threads as f64 * 1e6 / rung.updates.max(1) as f64;
        // MHD rungs carry many norms (variants × quantities): one per line below the summary.
        let inline = if mhd { format!("{}: ", if ev.pass { "pass" } else { "FAIL" }) } else { ev.norms.iter().map(|(k, v)| format!("{k} = {v:.4e}")).collect::<Vec<_>>().join(", ") };
        let _ = writeln!(
            text,
            "  res {res:>4}: N = {:>8}, {:>5} steps, wall {:>8.2} s ({threads} threads, {cpu_us:.2} CPU µs/update) {}{}",
            rung.n_gas,
            rung.steps,
            rung.wall,
            inline,
            if ev.note.is_empty() { String::new() } else if mhd { ev.note.clone() } else { format!("; {}", ev.note) }
        );
        for l in &rung.lines {
            let _ = writeln!(text, "      {l}");
        }
        if mhd {
            for (k, v) in &ev.norms {
                let _ = writeln!(text, "      {k} = {v:.4e}");
            }
        }
        pass &= ev.pass;
        for (k, v) in &ev.norms {
            table
                .push_row(vec![
                    Value::from(name),
                    Value::from(res),
                    Value::from(rung.n_gas),
                    Value::from(threads),
                    Value::from(rung.steps),
                    Value::F64(rung.wall),
                    Value::F64(cpu_us),
                    Value::from(k.as_str()),
                    Value::F64(*v),
                    Value::from(ev.pass),
                ])
                .map_err(|e| RunError::Other(e.to_string()))?;
            norms.push((res, k.clone(), *v));
            if !mhd || crate::validate_mhd::plot_vs_time(name, k) {
                series.entry(k.clone()).or_default().push((rung.wall, *v));
            }
            by_norm.entry(k.clone()).or_default().push((res, *v));
        }
        if let Some((xl, yl, px, pq, ex, eq)) = &ev.profile {
            let path = dir.join(format!("profile_{res}.png"));
            plot_profiles(&path, &format!("{name}, resolution {res}, t = {:.3}", rung.time), xl, yl, (px, pq), Some((ex, eq))).map_err(|e| RunError::Other(e.to_string()))?;
        }
        for p in &ev.extra_profiles {
            let path = dir.join(format!("{}_{res}.png", p.stem));
            let exact = p.exact.as_ref().map(|(x, q)| (x.as_slice(), q.as_slice()));
            plot_profiles(&path, &p.title, &p.x_label, &p.y_label, (&p.px, &p.pq), exact).map_err(|e| RunError::Other(format!("{}: {e}", path.display())))?;
        }
    }
    for (k, pts) in &by_norm {
        if mhd && !crate::validate_mhd::report_order(name, k) {
            continue;
        }
        if let Some(order) = convergence_order(pts) {
            let _ = writeln!(text, "  convergence order of {k}: {order:.2}");
        }
    }
    if mhd {
        // Ladder-level acceptance (e.g. the Alfvén-wave convergence order).
        let (lines, ok) = crate::validate_mhd::ladder_checks(name, &by_norm);
        for l in lines {
            let _ = writeln!(text, "  {l}");
        }
        pass &= ok;
    }
    let s: Vec<Series> = series.into_iter().filter(|(k, _)| !k.contains("energy")).map(|(k, v)| Series::new(k, v)).collect();
    // Operator tests can have only zero (machine-precision) norms, which a log axis cannot show.
    let plottable = s.iter().any(|x| x.points.iter().any(|&(t, e)| t > 0.0 && e > 0.0 && t.is_finite() && e.is_finite()));
    if plottable {
        plot_error_vs_time(dir.join("error_vs_time.png"), &format!("{name}: error vs wall time ({threads} threads)"), &s, "error").map_err(|e| RunError::Other(e.to_string()))?;
    }
    table.write_csv(dir.join("results.csv")).map_err(|e| RunError::Other(e.to_string()))?;
    table.write_json(dir.join("results.json")).map_err(|e| RunError::Other(e.to_string()))?;
    let _ = writeln!(text, "  {}: wrote {}/results.{{csv,json}}, error_vs_time.png, profile_*.png{}", if pass { "PASS" } else { "FAIL" }, dir.display(), if mhd { " and the MHD histories/curves (*.csv, *.png)" } else { "" });
    Ok(Report { text, table, norms, pass })
}
