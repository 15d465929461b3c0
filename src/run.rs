//! The run driver: configuration → scene → monomorphised engine → snapshots, statistics and
//! restart files.

use crate::dispatch::{dispatch, select, SchemeVisitor};
use spmhd_core::config::Config;
use spmhd_core::error::ConfigError;
use spmhd_core::kernel::Kernel;
use spmhd_core::neighbours::Domain;
use spmhd_core::particles::Vec3;
use spmhd_io::snapshot::{write_snapshot, Field, SnapshotMeta};
use spmhd_core::cosmology::Cosmology;
use spmhd_io::snapshot::CosmologyMeta;
use spmhd_physics::engine::{Engine, IntegratorParams, Phase, SelfGravity, State, StepReport};
use spmhd_physics::expansion::Comoving;
use spmhd_physics::gravity::{GravityParams, GravitySolver};
use spmhd_physics::hydro::HydroParams;
use spmhd_physics::mhd::MhdScheme;
use spmhd_physics::scene::Scene;
use spmhd_physics::stats::{totals, Totals};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Io(#[from] spmhd_io::error::IoError),
    #[error(transparent)]
    Engine(#[from] spmhd_physics::engine::EngineError),
    #[error("{0}")]
    Other(String),
}

/// How a run reports progress and where it writes.
pub struct RunOptions<'a> {
    pub output_dir: PathBuf,
    pub resume: bool,
    /// Called after every step with (report, t_end).
    pub progress: Option<&'a mut dyn FnMut(&StepReport, f64)>,
}

/// What a finished (or stopped) run did.
#[derive(Clone, Debug, Default)]
pub struct RunSummary {
    pub steps: u64,
    pub wall_seconds: f64,
    /// Σ over steps of the number of active particles.
    pub particle_updates: u64,
    pub n_gas: usize,
    pub final_time: f64,
    pub snapshots: Vec<PathBuf>,
    /// FoF catalogues written at snapshot times (`Snapshots:invoke_fof`).
    pub fof_catalogues: Vec<PathBuf>,
    pub statistics_file: PathBuf,
    pub restart_file: Option<PathBuf>,
    /// `true` if the run stopped early to write a restart (`Restarts:stop_steps`).
    pub stopped_for_restart: bool,
    pub first: Totals,
    pub last: Totals,
    pub wakeups: u64,
    /// Re-sorts of the gas store into cell order (`Scheduler:cell_sort_interval`).
    pub cell_sorts: u64,
    /// Wall time per engine phase (`spmhd_physics::engine::PhaseTimers::summary`).
    pub phase_timers: String,
}

/// Builds the initial scene named by `InitialConditions:` (built-in problem or IC file).
pub fn build_scene(cfg: &Config) -> Result<Scene, RunError> {
    if cfg.ics.problem.as_deref() == Some("cosmo-box") {
        return cosmo_box_scene(cfg);
    }
    if let Some(name) = &cfg.ics.problem {
        let info = spmhd_physics::problems::info(name);
        let res = cfg.ics.resolution.or(info.map(|i| i.default_resolution)).unwrap_or(32);
        // `InitialConditions:tube_lattice` and `InitialConditions:lattice` take the same words.
        let parse_lattice = |value: Option<&str>, key: &str| match value {
            None => Ok(spmhd_physics::problems::Lattice::Bcc),
            Some(s) => spmhd_physics::problems::Lattice::parse(s).map_err(|e| ConfigError::Invalid { key: format!("InitialConditions:{key}"), reason: e }),
        };
        let tube_lattice = parse_lattice(cfg.ics.tube_lattice.as_deref(), "tube_lattice")?;
        let lattice = parse_lattice(cfg.ics.lattice.as_deref(), "lattice")?;
        let opts = spmhd_physics::problems::ProblemOptions { tube_width: cfg.ics.tube_width, tube_lattice, lattice_jitter: cfg.ics.lattice_jitter.unwrap_or(0.0), lattice };
        let mut scene = spmhd_physics::problems::try_build(name, res, &opts).map_err(|e| ConfigError::Invalid { key: format!("InitialConditions:{}", e.key), reason: e.reason })?;
        if let Some(mu0) = cfg.constants.mu_0 {
            scene.mu_0 = mu0;
        }
        if (scene.gamma - cfg.sph.adiabatic_index).abs() > 1e-6 * scene.gamma {
            return Err(ConfigError::Invalid {
                key: "SPH:adiabatic_index".into(),
                reason: format!("problem `{name}` is set up for γ = {}; set `SPH: {{ adiabatic_index: {} }}`", scene.gamma, scene.gamma),
            }
            .into());
        }
        return Ok(scene);
    }
    let file = cfg.ics.file_name.clone().unwrap_or_default();
    if cfg.ics.lattice.is_some() {
        return Err(ConfigError::Invalid {
            key: "InitialConditions:lattice".into(),
            reason: format!("lattice chooses the particle arrangement of a built-in problem, not of the IC file `{file}`; remove it (the file's positions are used as they are)"),
        }
        .into());
    }
    if cfg.ics.lattice_jitter.is_some_and(|j| j != 0.0) {
        return Err(ConfigError::Invalid {
            key: "InitialConditions:lattice_jitter".into(),
            reason: format!("lattice_jitter moves the particles of a built-in problem, not those read from the IC file `{file}`; remove it, or displace the particles in the IC file"),
        }
        .into());
    }
    // Cosmological runs read comoving positions, peculiar velocities and physical u and B at
    // `Cosmology:a_begin` (the IC file's Redshift is checked against it).
    let cosmo = cfg.cosmology.map(|c| spmhd_io::ics::IcCosmology { a_begin: c.a_begin, h: c.h });
    let opts = spmhd_io::ics::IcOptions::from_config(cfg, cosmo);
    let ic = spmhd_io::ics::read_ics(Path::new(&file), &opts)?;
    let b_initial = ic.b_initial.map(|b| b.into_iter().map(Vec3::from).collect());
    Ok(Scene {
        name: cfg.meta.run_name.clone(),
        particles: ic.particles,
        domain: Domain { size: Vec3::from(ic.box_size), periodic: cfg.ics.periodic },
        gamma: cfg.sph.adiabatic_index,
        b_initial,
        t_end: cfg.time.time_end,
        mu_0: cfg.mu_0(),
    })
}

/// The built-in cosmological box (`InitialConditions:problem: cosmo-box`): Zel'dovich (or
/// 2LPT) gas and dark matter at `Cosmology:a_begin`, configured by `CosmoBox:`.
fn cosmo_box_scene(cfg: &Config) -> Result<Scene, RunError> {
    use spmhd_physics::ics::cosmo::{cosmo_box_with_info, CosmoBoxParams, FieldKind, GasLayout};
    let Some(c) = cfg.cosmology else {
        return Err(ConfigError::Invalid { key: "InitialConditions:problem".into(), reason: "`cosmo-box` is a cosmological scene: add a `Cosmology:` section (e.g. the one of configs/cosmo-box.yml)".into() }.into());
    };
    let cb = cfg.cosmo_box.clone().unwrap_or_default();
    let field = match cb.field.as_str() {
        "beltrami" => FieldKind::Beltrami,
        "constant" => FieldKind::Constant,
        "none" => FieldKind::None,
        other => return Err(ConfigError::Invalid { key: "CosmoBox:field".into(), reason: format!("`{other}`: choose beltrami, constant or none") }.into()),
    };
    let mhd = cfg.schemes.mhd != "none";
    let field = if mhd { field } else { FieldKind::None };
    let p = CosmoBoxParams {
        box_size_mpc: cb.box_size,
        n: cfg.ics.resolution.unwrap_or(16),
        seed: cb.seed,
        z_start: 1.0 / c.a_begin - 1.0,
        cosmology: c,
        n_s: cb.n_s,
        sigma_8: cb.sigma_8,
        second_order: cb.second_order,
        field,
        b0_microgauss: cb.b0,
        temperature: cb.temperature,
        gamma: cfg.sph.adiabatic_index,
        units: cfg.units,
        gas_layout: if cb.glass { GasLayout::Glass } else { GasLayout::OffsetGrid },
        ..Default::default()
    };
    let (mut scene, info) = cosmo_box_with_info(&p).map_err(|reason| ConfigError::Invalid { key: "CosmoBox".into(), reason })?;
    tracing::info!("cosmo-box: {info:?}");
    if let Some(mu0) = cfg.constants.mu_0 {
        scene.mu_0 = mu0;
    }
    Ok(scene)
}

/// Output times `first, first + Δ, …` up to `end`, plus `end` itself.
pub fn output_times(first: f64, delta: f64, end: f64) -> Vec<f64> {
    let mut v = Vec::new();
    if delta > 0.0 {
        let mut k = 0u64;
        loop {
            let t = first + k as f64 * delta;
            if t > end * (1.0 + 1e-12) {
                break;
            }
            v.push(t.min(end));
            k += 1;
        }
    }
    if v.last().is_none_or(|&t| t < end) {
        v.push(end);
    }
    v
}

/// The background cosmology of a run with a `Cosmology:` section (`None`: static box).
pub fn cosmology(cfg: &Config) -> Result<Option<Cosmology>, RunError> {
    let Some(p) = cfg.cosmology else { return Ok(None) };
    Cosmology::new(p, &cfg.units, cfg.sph.adiabatic_index).map(Some).map_err(|reason| ConfigError::Invalid { key: "Cosmology".into(), reason }.into())
}

/// The integrator's tabulated view of the background (drift and kick factors on ln a).
pub fn expansion_of(c: &Cosmology) -> Comoving {
    Comoving::new(|a| c.e(a), c.h0, c.gamma, c.params.a_begin, c.params.a_end, 1 << 14)
}

/// Output times on the run's time-line: `first, first + Δ, …` in a static box; in a
/// cosmological run (SWIFT convention) scale factors `a_first · Δ^k` (Δ > 1 the ratio of
/// consecutive outputs), returned as ln a. The end of the run is always included.
pub fn output_schedule(cfg: &Config, time_first: f64, scale_factor_first: Option<f64>, delta: f64, what: &str) -> Result<Vec<f64>, RunError> {
    let Some(c) = cfg.cosmology else { return Ok(output_times(time_first, delta, cfg.time.time_end)) };
    if !(delta > 1.0) {
        return Err(ConfigError::Invalid { key: format!("{what}:delta_time"), reason: format!("{delta} — in a cosmological run it is the ratio a_(n+1)/a_n of consecutive outputs and must be > 1 (e.g. 1.05)") }.into());
    }
    let mut a = scale_factor_first.unwrap_or(c.a_begin);
    let mut v = Vec::new();
    while a < c.a_end * (1.0 - 1e-12) {
        if a >= c.a_begin {
            v.push(a.ln());
        }
        a *= delta;
    }
    v.push(c.a_end.ln());
    Ok(v)
}

/// Self-gravity for `Schemes:gravity` = `treepm` (periodic: TreePM) or `tree` (open
/// boundaries), configured by the `Gravity:` section.
struct TreeGravity {
    solver: GravitySolver,
    box_size: Option<[f64; 3]>,
    g_newton: f64,
}

impl SelfGravity for TreeGravity {
    fn accelerations(&self, x: &[Vec3], m: &[f64], eps: &[f64], targets: &[usize], _a: f64) -> Vec<Vec3> {
        self.solver.accelerations(x, m, eps, self.box_size, targets, self.g_newton).acc
    }
    fn accelerations_from_previous(&self, x: &[Vec3], m: &[f64], eps: &[f64], targets: &[usize], _a: f64, a_old: &[f64]) -> Vec<Vec3> {
        // A particle without a previous acceleration (0) would open every node: fall back to
        // the estimate pass then.
        if a_old.iter().any(|&v| !(v > 0.0)) {
            return self.solver.accelerations(x, m, eps, self.box_size, targets, self.g_newton).acc;
        }
        self.solver.accelerations_with_estimate(x, m, eps, self.box_size, targets, self.g_newton, Some(a_old)).acc
    }
    fn softening(&self, gas: bool, a: f64) -> f64 {
        let p = self.solver.params();
        // Validated when the solver was built (`gravity`).
        if gas { p.baryon_softening(a) } else { p.dm_softening(a) }.unwrap_or(0.0)
    }
    fn eta(&self) -> f64 {
        self.solver.params().eta
    }
    fn treepm_seconds(&self) -> Option<[f64; 3]> {
        self.box_size.map(|_| self.solver.treepm_seconds())
    }
}

/// The gravity solver the configuration selects (`None` for `Schemes:gravity: none`).
pub fn gravity(cfg: &Config, domain: &Domain) -> Result<Option<Box<dyn SelfGravity>>, RunError> {
    let name = cfg.schemes.gravity.as_str();
    if name == "none" {
        return Ok(None);
    }
    let params: GravityParams = match cfg.section("Gravity")? {
        Some(p) => p,
        None => return Err(ConfigError::Invalid { key: "Gravity".into(), reason: format!("`Schemes:gravity: {name}` needs a `Gravity:` section with at least the softenings (`max_physical_DM_softening`, `max_physical_baryon_softening`, and `comoving_*` in cosmological runs)") }.into()),
    };
    let bad = |e: spmhd_physics::gravity::GravityError| RunError::Config(ConfigError::Other(e.to_string()));
    params.dm_softening(1.0).map_err(bad)?;
    params.baryon_softening(1.0).map_err(bad)?;
    let box_size = match name {
        "treepm" => {
            if !domain.periodic {
                return Err(ConfigError::Invalid { key: "Schemes:gravity".into(), reason: "`treepm` needs a periodic box (InitialConditions:periodic: 1); use `tree` for open boundaries".into() }.into());
            }
            Some([domain.size.x, domain.size.y, domain.size.z])
        }
        _ => None,
    };
    let solver = GravitySolver::new(params).map_err(bad)?;
    let g_newton = cfg.constants.g.unwrap_or_else(|| cfg.units.newton_g());
    Ok(Some(Box::new(TreeGravity { solver, box_size, g_newton })))
}

/// SWIFT's `FOF:` section (the keys this implementation uses, plus SWIFT's scheduling and
/// black-hole keys, accepted and ignored: FoF runs at snapshot times here).
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FofSection {
    #[serde(default = "d_fof_basename")]
    pub basename: String,
    #[serde(default = "d_fof_b")]
    pub linking_length_ratio: f64,
    /// Comoving; SWIFT's "unset" is −1.
    #[serde(default)]
    pub absolute_linking_length: Option<f64>,
    #[serde(default = "d_fof_min")]
    pub min_group_size: usize,
    #[serde(default)]
    #[serde(rename = "black_hole_seed_halo_mass_Msun")]
    pub black_hole_seed_halo_mass_msun: Option<f64>,
    #[serde(default)]
    pub scale_factor_first: Option<f64>,
    #[serde(default)]
    pub time_first: Option<f64>,
    #[serde(default)]
    pub delta_time: Option<f64>,
}
fn d_fof_basename() -> String {
    "fof_output".into()
}
fn d_fof_b() -> f64 {
    0.2
}
fn d_fof_min() -> usize {
    32
}

/// On-the-fly friends-of-friends at a snapshot (`Snapshots:invoke_fof: 1`): links the dark
/// matter of the file just written (so the group ids match its particle order), attaches gas
/// and stars, computes R200crit/M200crit and shrinking-sphere centres, writes the catalogue
/// `FOF:basename_NNNN.hdf5` next to it and the `FOFGroupIDs` datasets into the snapshot.
pub fn fof_at_snapshot(cfg: &Config, snapshot: &Path, index: usize) -> Result<PathBuf, RunError> {
    use spmhd_analysis::{catalogue, fof, halo, snapshot::Snapshot};
    let s: FofSection = cfg.section("FOF")?.unwrap_or_else(|| FofSection {
        basename: d_fof_basename(),
        linking_length_ratio: d_fof_b(),
        absolute_linking_length: None,
        min_group_size: d_fof_min(),
        black_hole_seed_halo_mass_msun: None,
        scale_factor_first: None,
        time_first: None,
        delta_time: None,
    });
    let params = fof::FofParams { linking_length_ratio: s.linking_length_ratio, absolute_linking_length: s.absolute_linking_length.filter(|&l| l > 0.0), min_group_size: s.min_group_size, attach: true };
    let err = |e: spmhd_analysis::error::AnalysisError| RunError::Other(format!("FoF on {}: {e}", snapshot.display()));
    let cat = snapshot.with_file_name(format!("{}_{index:04}.hdf5", s.basename));
    let res = {
        let snap = Snapshot::open(snapshot).map_err(err)?;
        let res = fof::find_groups(&snap, &params).map_err(err)?;
        let halos = halo::compute_halos(&snap, &res.gas_group, &res.dm_group, &res.star_group, res.n_groups, &halo::HaloParams::default()).map_err(err)?;
        catalogue::write_catalogue(&cat, &snap, &res, &halos).map_err(err)?;
        tracing::info!("FoF: {} groups of ≥ {} DM particles in {}", res.n_groups, s.min_group_size, snapshot.display());
        res
    };
    catalogue::write_group_ids(snapshot, &res).map_err(err)?;
    Ok(cat)
}

/// Attaches the background and gravity the configuration asks for.
pub fn configure<K: Kernel, M: MhdScheme>(cfg: &Config, mut e: Engine<K, M>) -> Result<Engine<K, M>, RunError> {
    e.cell_sort_interval = cfg.scheduler.cell_sort_interval.unwrap_or(spmhd_physics::engine::DEFAULT_CELL_SORT_INTERVAL);
    if let Some(c) = cosmology(cfg)? {
        e = e.with_expansion(Box::new(expansion_of(&c)));
    }
    if let Some(g) = gravity(cfg, &e.state.domain)? {
        e = e.with_gravity(g);
    }
    if let Some(s) = subgrid_models(cfg)? {
        e = e.with_subgrid(s);
    }
    Ok(e)
}

/// `EAGLEChemistry:` — SWIFT's initial abundances (mass fractions) of the gas. Only the total
/// metallicity and hydrogen are used (the element keys are accepted so SWIFT files carry over).
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case, dead_code)]
struct ChemistrySection {
    #[serde(default)]
    init_abundance_metal: f64,
    init_abundance_Hydrogen: Option<f64>,
    init_abundance_Helium: Option<f64>,
    init_abundance_Carbon: Option<f64>,
    init_abundance_Nitrogen: Option<f64>,
    init_abundance_Oxygen: Option<f64>,
    init_abundance_Neon: Option<f64>,
    init_abundance_Magnesium: Option<f64>,
    init_abundance_Silicon: Option<f64>,
    init_abundance_Iron: Option<f64>,
}

/// `Subgrid:` — the engine's choices around the models: what star formation does with the
/// magnetic field (`remove`, the thesis' choice, or `redistribute` the flux to the gas
/// neighbours) and the seed of the hashed random numbers (star formation, feedback).
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SubgridSection {
    #[serde(default)]
    magnetic_field_of_star_forming_gas: spmhd_physics::engine::FieldOnStarFormation,
    #[serde(default)]
    random_seed: u64,
}

/// Builds the selected cooling, entropy-floor, star-formation and feedback models (each reads
/// its own section); `None` when all four are `none` (adiabatic runs pay nothing).
pub fn subgrid_models(cfg: &Config) -> Result<Option<spmhd_physics::engine::SubgridModels>, RunError> {
    use spmhd_core::config::ModelContext;
    use spmhd_core::registry::{lookup, Axis, Factory};
    let s = &cfg.schemes;
    if [&s.cooling, &s.entropy_floor, &s.star_formation, &s.feedback].iter().all(|n| n.as_str() == "none") {
        return Ok(None);
    }
    let ctx = ModelContext { config: cfg };
    let wrong = |axis: Axis, name: &str| RunError::from(ConfigError::Invalid { key: axis.config_key().into(), reason: format!("`{name}` is not a {} model", axis.trait_name()) });
    // One registry lookup per subgrid axis; the `Axis` and `Factory` variants share names.
    macro_rules! build {
        ($axis:ident, $name:expr) => {
            match lookup(Axis::$axis, $name)?.factory {
                Factory::$axis(b) => b(&ctx)?,
                _ => return Err(wrong(Axis::$axis, $name)),
            }
        };
    }
    let cooling = build!(Cooling, &s.cooling);
    let floor = build!(EntropyFloor, &s.entropy_floor);
    let star_formation = build!(StarFormation, &s.star_formation);
    let feedback = build!(Feedback, &s.feedback);
    let chem: Option<ChemistrySection> = cfg.section("EAGLEChemistry")?;
    let sub: Option<SubgridSection> = cfg.section("Subgrid")?;
    let (z_init, x_h) = match &chem {
        Some(c) => (c.init_abundance_metal, c.init_abundance_Hydrogen.unwrap_or(cfg.sph.h_mass_fraction)),
        None => (0.0, cfg.sph.h_mass_fraction),
    };
    if !(0.0..1.0).contains(&z_init) {
        return Err(ConfigError::Invalid { key: "EAGLEChemistry:init_abundance_metal".into(), reason: format!("{z_init} is not a mass fraction in [0, 1)") }.into());
    }
    // Ω_b ρ_crit,0 (comoving mean baryon density) for the over-density criteria.
    let rho_mean_baryon_comoving = match cosmology(cfg)? {
        Some(c) => c.params.omega_b * 3.0 * c.h0 * c.h0 / (8.0 * std::f64::consts::PI * cfg.units.newton_g()),
        None => 0.0,
    };
    Ok(Some(spmhd_physics::engine::SubgridModels {
        cooling,
        floor,
        star_formation,
        feedback,
        units: cfg.units,
        x_h,
        z_init,
        rho_mean_baryon_comoving,
        field_on_sf: sub.as_ref().map(|s| s.magnetic_field_of_star_forming_gas).unwrap_or_default(),
        seed: sub.map_or(0, |s| s.random_seed),
        thermal: s.cooling != "none" || s.entropy_floor != "none",
        forms_stars: s.star_formation != "none",
        has_feedback: s.feedback != "none",
    }))
}

pub fn hydro_params(cfg: &Config) -> HydroParams {
    let s = &cfg.sph;
    // u_min = k T_min / ((γ−1) μ m_H) with the neutral μ (SWIFT SPH:minimal_temperature).
    let u_min = if s.minimal_temperature > 0.0 {
        let mu = 4.0 / (1.0 + 3.0 * s.h_mass_fraction);
        cfg.units.boltzmann_k() * s.minimal_temperature / ((s.adiabatic_index - 1.0) * mu * cfg.units.proton_mass())
    } else {
        0.0
    };
    let mut hp = HydroParams::from_config(s, u_min);
    if s.h_min_ratio > 0.0 {
        hp.h_min = 0.0;
    }
    hp
}

pub fn integrator_params(cfg: &Config) -> IntegratorParams {
    // Cosmological runs integrate in ln a (SWIFT), with dt_min/dt_max in Δln a.
    let (t_begin, t_end) = match cfg.cosmology {
        Some(c) => (c.a_begin.ln(), c.a_end.ln()),
        None => (cfg.time.time_begin, cfg.time.time_end),
    };
    IntegratorParams {
        t_begin,
        t_end,
        dt_min: cfg.time.dt_min,
        dt_max: cfg.time.dt_max,
        cfl: cfg.sph.cfl_condition,
        max_delta_bin: cfg.time.max_delta_bin,
        limiter: cfg.time.limiter,
        fixed_dt: None,
    }
}

/// Runs the simulation a parameter file describes.
pub fn run(cfg: &Config, opts: RunOptions) -> Result<RunSummary, RunError> {
    let sel = select(cfg)?;
    std::fs::create_dir_all(&opts.output_dir).map_err(|e| RunError::Other(format!("cannot create output directory {}: {e}", opts.output_dir.display())))?;
    dispatch(cfg, &sel, Driver { cfg, opts })?
}

struct Driver<'a, 'b> {
    cfg: &'a Config,
    opts: RunOptions<'b>,
}

impl SchemeVisitor for Driver<'_, '_> {
    type Out = Result<RunSummary, RunError>;
    fn visit<K: Kernel, M: MhdScheme>(self, scheme: M) -> Self::Out {
        drive::<K, M>(self.cfg, self.opts, scheme)
    }
}

fn restart_path(cfg: &Config, out: &Path) -> PathBuf {
    out.join(&cfg.restarts.subdir).join(format!("{}.rst", cfg.restarts.basename))
}

/// Snapshot metadata plus the MHD diagnostics the thesis analyses (R0–R3).
fn snapshot_meta<K: Kernel, M: MhdScheme>(cfg: &Config, e: &Engine<K, M>) -> SnapshotMeta {
    let s = &e.state;
    let size = s.domain.size;
    let mut meta = SnapshotMeta::from_config(cfg, [size.x, size.y, size.z], e.time());
    meta.periodic = s.domain.periodic;
    if let Some(c) = cfg.cosmology {
        meta.cosmology = Some(CosmologyMeta { a: e.scale_factor(), h: c.h, omega_cdm: c.omega_cdm, omega_b: c.omega_b, omega_lambda: c.omega_lambda, omega_r: c.omega_r, w_0: c.w_0, w_a: c.w_a, a_begin: c.a_begin, a_end: c.a_end });
    }
    if cfg.schemes.gravity != "none" {
        meta.gravity_scheme = format!("{} (spmhd)", cfg.schemes.gravity);
    }
    meta.compression = cfg.snapshots.compression;
    subgrid_fields(&mut meta, e);
    if let Some(m) = s.particles.gas.mhd.as_ref() {
        use spmhd_core::units::dims;
        use spmhd_physics::mhd::diagnostics as d;
        let g = &s.particles.gas;
        meta.extra_gas_fields.push(Field::scalar("R0", d::r0(g, m), dims::NONE, 0.0, "Divergence error metric h|div B|/|B| (thesis 3.1.1), masked by SPH signal-to-noise"));
        meta.extra_gas_fields.push(Field::scalar("R1", d::r1(g, m, &g.a_hydro, e.ctx.mu_0), dims::NONE, 0.0, "Error metric R1: |F_mag.B|/(|F_mag||B|)"));
        meta.extra_gas_fields.push(Field::scalar("R2", d::r2(g, m), dims::NONE, 0.0, "Error metric R2: |div B|/|curl B|"));
        meta.extra_gas_fields.push(Field::scalar("R3", d::r3(g, m), dims::NONE, 0.0, "Error metric R3: h|curl B|/|B|"));
        meta.extra_gas_fields.push(Field::scalar("AlfvenSpeeds", (0..g.len()).map(|i| (m.b_over_rho[i] * g.rho[i]).norm() / (e.ctx.mu_0 * g.rho[i]).sqrt()).collect(), dims::VELOCITY, 0.0, "Alfven speed |B|/sqrt(mu_0 rho)"));
    }
    meta
}

/// Snapshot fields of the subgrid physics (SWIFT EAGLE names): gas metallicities, star
/// formation rates, temperatures and electron densities from the cooling model; star birth
/// properties.
fn subgrid_fields<K: Kernel, M: MhdScheme>(meta: &mut SnapshotMeta, e: &Engine<K, M>) {
    use spmhd_core::units::dims;
    let g = &e.state.particles.gas;
    if e.subgrid.is_none() {
        return;
    }
    if g.metallicity.len() == g.len() {
        meta.extra_gas_fields.push(Field::scalar("MetalMassFractions", g.metallicity.clone(), dims::NONE, 0.0, "Fractions of the particles' masses that are in metals"));
    }
    if g.sfr.len() == g.len() {
        meta.extra_gas_fields.push(Field::scalar("StarFormationRates", g.sfr.clone(), [1.0, 0.0, -1.0, 0.0, 0.0], 0.0, "Star formation rates of the particles (0 if not star forming)"));
    }
    if let Some((t, ne)) = e.gas_thermo() {
        if t.iter().all(|x| x.is_some()) {
            meta.gas_temperatures = Some(t.into_iter().map(|x| x.unwrap() / meta.units.temperature).collect());
        }
        if ne.iter().all(|x| x.is_some()) {
            let l3 = meta.units.length.powi(3);
            meta.extra_gas_fields.push(Field::scalar("ElectronNumberDensities", ne.into_iter().map(|x| x.unwrap() * l3).collect(), [0.0, -3.0, 0.0, 0.0, 0.0], 0.0, "Physical free-electron number densities from the cooling model"));
        }
    }
    let st = &e.state.particles.stars;
    if let Some(sf) = st.star.as_ref() {
        let birth = if meta.cosmology.is_some() { ("BirthScaleFactors", sf.birth_scale_factor.clone(), dims::NONE, "Scale factors at which the stars were born") } else { ("BirthTimes", sf.birth_time.clone(), [0.0, 0.0, 1.0, 0.0, 0.0], "Times at which the stars were born") };
        meta.extra_star_fields.push(Field::scalar(birth.0, birth.1, birth.2, 0.0, birth.3));
        meta.extra_star_fields.push(Field::scalar("InitialMasses", sf.initial_mass.clone(), dims::MASS, 0.0, "Masses of the star particles at birth"));
        meta.extra_star_fields.push(Field::scalar("MetalMassFractions", sf.metallicity.clone(), dims::NONE, 0.0, "Metal mass fractions of the stars at birth"));
        meta.extra_star_fields.push(Field::scalar("BirthDensities", sf.birth_density.clone(), dims::DENSITY, -3.0, "Co-moving densities of the parent gas particles at birth"));
        meta.extra_star_fields.push(Field::scalar("SmoothingLengths", sf.h.clone(), dims::LENGTH, 1.0, "Co-moving smoothing lengths of the star particles (the feedback neighbourhood)"));
    }
}

fn write_stats_header(path: &Path) -> std::io::Result<()> {
    let mut f = std::fs::File::create(path)?;
    writeln!(f, "# spmhd statistics: conserved quantities and magnetic diagnostics (internal units)")?;
    writeln!(f, "# {}", Totals::COLUMNS.join(" "))?;
    Ok(())
}

fn append_stats(path: &Path, t: &Totals) -> std::io::Result<()> {
    let mut f = std::fs::OpenOptions::new().append(true).open(path)?;
    let row: Vec<String> = t.row().iter().map(|v| format!("{v:.10e}")).collect();
    writeln!(f, "{}", row.join(" "))
}

/// The per-step log (SWIFT's `timesteps` file): one row per step that updated particles, with
/// the step's wall-clock time and its split by [`Phase`]. Created with its header on a new run,
/// appended to on a resumed one. Buffered; flushed before every restart dump and at the end.
struct StepLog {
    path: PathBuf,
    w: std::io::BufWriter<std::fs::File>,
}

impl StepLog {
    fn open(path: &Path, resume: bool) -> Result<Self, RunError> {
        let err = |e: std::io::Error| RunError::Other(format!("cannot write {}: {e}", path.display()));
        let exists = path.exists();
        let f = std::fs::OpenOptions::new().create(true).append(resume).write(true).truncate(!resume).open(path).map_err(err)?;
        let mut w = std::io::BufWriter::new(f);
        if !(resume && exists) {
            writeln!(w, "# spmhd time steps: one row per step; wall-clock times in ms, on {} threads", rayon::current_num_threads()).map_err(err)?;
            let phases: Vec<&str> = Phase::ALL.iter().map(|p| p.name()).collect();
            writeln!(w, "# Step Time Dt Updates WallClock {}", phases.join(" ")).map_err(err)?;
        }
        Ok(Self { path: path.to_path_buf(), w })
    }
    fn row(&mut self, r: &StepReport, wall: f64, before: &[f64; Phase::ALL.len()], after: &[f64; Phase::ALL.len()]) -> Result<(), RunError> {
        let phases: Vec<String> = before.iter().zip(after).map(|(b, a)| format!("{:.3}", 1e3 * (a - b))).collect();
        writeln!(self.w, "{} {:.10e} {:.6e} {} {:.3} {}", r.step, r.time, r.dt, r.active, 1e3 * wall, phases.join(" ")).map_err(|e| RunError::Other(format!("cannot append to {}: {e}", self.path.display())))
    }
    fn flush(&mut self) -> Result<(), RunError> {
        self.w.flush().map_err(|e| RunError::Other(format!("cannot write {}: {e}", self.path.display())))
    }
}

fn drive<K: Kernel, M: MhdScheme>(cfg: &Config, mut opts: RunOptions, scheme: M) -> Result<RunSummary, RunError> {
    let out = opts.output_dir.clone();
    let hp = hydro_params(cfg);
    let integ = integrator_params(cfg);
    let rst = restart_path(cfg, &out);
    let stats_path = out.join(format!("{}.txt", cfg.statistics.energy_file_name));
    let mut engine = if opts.resume {
        let (state, from) = spmhd_io::restart::read_restart_or_prev::<State>(&rst)?;
        tracing::info!("resuming from {} at t = {}", from.display(), state.timeline.time(state.ti_current));
        configure(cfg, Engine::<K, M>::from_state(state, hp, integ, scheme))?
    } else {
        let scene = build_scene(cfg)?;
        check_scene(&scene)?;
        let snaps = output_schedule(cfg, cfg.snapshots.time_first, cfg.snapshots.scale_factor_first, cfg.snapshots.delta_time, "Snapshots")?;
        let stats = output_schedule(cfg, cfg.statistics.time_first, cfg.statistics.scale_factor_first, cfg.statistics.delta_time, "Statistics")?;
        write_stats_header(&stats_path).map_err(|e| RunError::Other(format!("cannot write {}: {e}", stats_path.display())))?;
        configure(cfg, Engine::<K, M>::new(scene, hp, integ, scheme, &snaps, &stats))?
    };
    let t_end_line = engine.state.timeline.time(spmhd_core::timeline::MAX_TICKS);
    let mut summary = RunSummary { n_gas: engine.state.particles.gas.len(), statistics_file: stats_path.clone(), ..Default::default() };
    let t0 = Instant::now();
    let mut last_restart = Instant::now();
    let snap_dir = match &cfg.snapshots.subdir {
        Some(d) => out.join(d),
        None => out.clone(),
    };
    std::fs::create_dir_all(&snap_dir).map_err(|e| RunError::Other(format!("cannot create {}: {e}", snap_dir.display())))?;
    let mut steps_this_session = 0u64;
    let mut step_log = StepLog::open(&out.join(format!("{}.txt", cfg.statistics.timestep_file_name)), opts.resume)?;
    loop {
        let step_start = Instant::now();
        let before = engine.timers.snapshot();
        let r = engine.step()?;
        summary.particle_updates += r.active as u64;
        if r.active > 0 {
            steps_this_session += 1;
            step_log.row(&r, step_start.elapsed().as_secs_f64(), &before, &engine.timers.snapshot())?;
        }
        if r.stats_due {
            let mut t = totals(&engine.state.particles, engine.ctx.mu_0);
            t.e_radiated = engine.state.subgrid.e_radiated;
            t.e_feedback = engine.state.subgrid.e_feedback;
            let mut t = t;
            t.time = r.time;
            t.step = r.step;
            if summary.first.mass == 0.0 {
                summary.first = t.clone();
            }
            append_stats(&stats_path, &t).map_err(|e| RunError::Other(format!("cannot append to {}: {e}", stats_path.display())))?;
            summary.last = t;
        }
        if r.snapshot_due {
            let idx = engine.state.snapshot_count;
            let path = snap_dir.join(format!("{}_{:04}.hdf5", cfg.snapshots.basename, idx));
            write_snapshot(&path, &engine.state.particles, &snapshot_meta(cfg, &engine))?;
            engine.state.snapshot_count += 1;
            if cfg.snapshots.invoke_fof {
                summary.fof_catalogues.push(fof_at_snapshot(cfg, &path, idx)?);
            }
            summary.snapshots.push(path);
        }
        if let Some(p) = opts.progress.as_mut() {
            p(&r, t_end_line);
        }
        if r.finished {
            break;
        }
        let stop = cfg.restarts.stop_steps > 0 && steps_this_session >= cfg.restarts.stop_steps;
        let due = cfg.restarts.enable && cfg.restarts.save && last_restart.elapsed().as_secs_f64() > cfg.restarts.delta_hours * 3600.0;
        if stop || due {
            step_log.flush()?;
            std::fs::create_dir_all(rst.parent().unwrap_or(&out)).map_err(|e| RunError::Other(format!("cannot create restart directory: {e}")))?;
            spmhd_io::restart::write_restart(&rst, &engine.state)?;
            summary.restart_file = Some(rst.clone());
            last_restart = Instant::now();
            if stop {
                summary.stopped_for_restart = true;
                break;
            }
        }
    }
    summary.wall_seconds = t0.elapsed().as_secs_f64();
    step_log.flush()?;
    summary.steps = engine.state.step;
    summary.final_time = engine.time();
    summary.wakeups = engine.state.wakeups;
    summary.cell_sorts = engine.state.cell_sorts;
    summary.phase_timers = format!("{}; {} re-sorts into cell order", engine.timers.summary(), engine.state.cell_sorts);
    if let Some([b, w, m]) = engine.gravity.as_ref().and_then(|g| g.treepm_seconds()) {
        summary.phase_timers += &format!(" [gravity: tree build {b:.2} s, tree walk {w:.2} s, mesh {m:.2} s]");
    }
    Ok(summary)
}

/// Rejects non-finite or non-positive masses and smoothing lengths, and particles outside
/// a periodic box, naming the particle and the fix.
pub fn check_scene(scene: &Scene) -> Result<(), RunError> {
    let g = &scene.particles.gas;
    for i in 0..g.len() {
        let bad = |field: &'static str, v: f64, fix: &'static str| {
            RunError::Config(ConfigError::Other(format!("gas particle {i} (ID {}): {field} = {v} — {fix}", g.id[i])))
        };
        if !(g.mass[i] > 0.0 && g.mass[i].is_finite()) {
            return Err(bad("mass", g.mass[i], "masses must be positive and finite; fix the initial conditions"));
        }
        if !(g.h[i] > 0.0 && g.h[i].is_finite()) {
            return Err(bad("smoothing length", g.h[i], "smoothing lengths must be positive and finite; fix the ICs or set InitialConditions:smoothing_length_scaling"));
        }
        if !(g.u[i] >= 0.0 && g.u[i].is_finite()) {
            return Err(bad("internal energy", g.u[i], "internal energies must be non-negative and finite"));
        }
        for k in 0..3 {
            let x = g.x[i][k];
            if !x.is_finite() || (scene.domain.periodic && (x < 0.0 || x >= scene.domain.size[k])) {
                return Err(bad("coordinate", x, "positions must be finite and inside [0, BoxSize) of a periodic box"));
            }
        }
    }
    Ok(())
}
