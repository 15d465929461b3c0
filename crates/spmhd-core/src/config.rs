//! Run configuration: SWIFT-compatible YAML parameter files read through `figment`.
//!
//! Sections and keys follow SWIFT (`MetaData`, `InternalUnitSystem`, `TimeIntegration`,
//! `Snapshots`, `Statistics`, `SPH`, `MHD`, `InitialConditions`, `Scheduler`, `Restarts`,
//! `PhysicalConstants`, …) plus a `Schemes` section naming the implementation of each trait.
//! YAML is parsed with `serde-saphyr` (figment's own YAML feature pulls the deprecated
//! `serde_yaml`). Environment variables `SPMHD_<Section>__<key>=value` override the file.
//! Unknown keys are errors with a "did you mean" hint; missing mandatory keys name `Section:key`.

use crate::error::{closest, ConfigError};
use crate::units::UnitSystem;
use figment::providers::Serialized;
use figment::value::{Dict, Value};
use figment::Figment;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

fn yes() -> bool {
    true
}

/// Accepts SWIFT's `0`/`1` as well as `true`/`false` for flags.
fn flag<'de, D: serde::Deserializer<'de>>(d: D) -> Result<bool, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Flag {
        B(bool),
        I(i64),
        S(String),
    }
    match Flag::deserialize(d)? {
        Flag::B(b) => Ok(b),
        Flag::I(0) => Ok(false),
        Flag::I(1) => Ok(true),
        Flag::S(s) if s == "0" || s.eq_ignore_ascii_case("false") => Ok(false),
        Flag::S(s) if s == "1" || s.eq_ignore_ascii_case("true") => Ok(true),
        _ => Err(serde::de::Error::custom("expected a flag: 0, 1, true or false")),
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetaData {
    pub run_name: String,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeIntegration {
    pub time_begin: f64,
    pub time_end: f64,
    pub dt_min: f64,
    pub dt_max: f64,
    /// Largest allowed ratio of neighbouring time steps is 2^max_delta_bin (SWIFT: 2, i.e. 4×).
    #[serde(default = "default_delta_bin")]
    pub max_delta_bin: u8,
    /// Wake up inactive neighbours whose step is too long (time-step limiter).
    #[serde(default = "yes", deserialize_with = "flag")]
    pub limiter: bool,
}
fn default_delta_bin() -> u8 {
    2
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Snapshots {
    pub basename: String,
    #[serde(default)]
    pub subdir: Option<String>,
    #[serde(default)]
    pub time_first: f64,
    #[serde(default)]
    pub scale_factor_first: Option<f64>,
    pub delta_time: f64,
    /// gzip level 0–9 of the datasets (0: contiguous, uncompressed).
    #[serde(default)]
    pub compression: u8,
    /// Extra diagnostic fields (∇·B, R0…R3, time steps).
    #[serde(default = "yes", deserialize_with = "flag")]
    pub diagnostics: bool,
    /// Run friends-of-friends on every snapshot (SWIFT `Snapshots:invoke_fof`; `FOF:` keys).
    #[serde(default, deserialize_with = "flag")]
    pub invoke_fof: bool,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Statistics {
    pub delta_time: f64,
    #[serde(default)]
    pub time_first: f64,
    #[serde(default)]
    pub scale_factor_first: Option<f64>,
    #[serde(default = "default_stats_name")]
    pub energy_file_name: String,
    /// Per-step log `<name>.txt` (SWIFT's `timesteps` file): step, time, Δt, updates and the
    /// wall-clock time of the step with its split by phase.
    #[serde(default = "default_timestep_name")]
    pub timestep_file_name: String,
}
fn default_stats_name() -> String {
    "statistics".into()
}
fn default_timestep_name() -> String {
    "timesteps".into()
}

/// `SPH:` section, SPHENIX parameters with SWIFT's code defaults (swift-mhd-notes §2.2).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sph {
    pub resolution_eta: f64,
    #[serde(rename = "CFL_condition")]
    pub cfl_condition: f64,
    #[serde(default = "d_h_tol")]
    pub h_tolerance: f64,
    #[serde(default = "d_h_max")]
    pub h_max: f64,
    #[serde(default)]
    pub h_min_ratio: f64,
    #[serde(default = "d_ghost")]
    pub max_ghost_iterations: u32,
    #[serde(default = "d_vol")]
    pub max_volume_change: f64,
    #[serde(default)]
    pub minimal_temperature: f64,
    #[serde(default)]
    pub initial_temperature: Option<f64>,
    #[serde(rename = "H_mass_fraction", default = "d_xh")]
    pub h_mass_fraction: f64,
    #[serde(rename = "H_ionization_temperature", default = "d_tion")]
    pub h_ionization_temperature: f64,
    #[serde(default = "d_alpha")]
    pub viscosity_alpha: f64,
    #[serde(default = "d_alpha_max")]
    pub viscosity_alpha_max: f64,
    #[serde(default)]
    pub viscosity_alpha_min: f64,
    #[serde(default = "d_visc_len")]
    pub viscosity_length: f64,
    #[serde(default)]
    pub diffusion_alpha: f64,
    #[serde(default = "d_one")]
    pub diffusion_beta: f64,
    #[serde(default = "d_one")]
    pub diffusion_alpha_max: f64,
    #[serde(default)]
    pub diffusion_alpha_min: f64,
    /// Adiabatic index (compile-time in SWIFT; a parameter here).
    #[serde(default = "d_gamma")]
    pub adiabatic_index: f64,
    /// Viscosity β in the signal velocity (SWIFT const_viscosity_beta = 3).
    #[serde(default = "d_beta")]
    pub viscosity_beta: f64,
    /// Speed in the denominator of the viscosity switch α_loc = α_max S/(v² + S) (not a
    /// SWIFT key): `sphenix` (SWIFT's SPHENIX, v = c_s; default), `cullen-dehnen`
    /// (Cullen & Dehnen 2010 eq. 13, v = their signal speed) or `cullen-dehnen-swift-vsig`
    /// (eq. 13 with SWIFT's signal velocity).
    #[serde(default)]
    pub viscosity_switch: ViscositySwitch,
    /// Balsara (1995) shear limiter B = |∇·v|/(|∇·v| + |∇×v|) in the viscosity switch and the
    /// viscous force (not a SWIFT key; `true` is SWIFT's SPHENIX). `false` sets B = 1: in MHD
    /// shocks with a tangential velocity jump (the Brio–Wu slow shock, Δv_y > Δv_x) the limiter
    /// takes most of the viscosity away, and the under-dissipated jump is where the
    /// non-conservative tensile correction breaks the Rankine–Hugoniot conditions
    /// (docs/validation.md, Brio–Wu).
    #[serde(default = "d_true")]
    pub balsara_limiter: bool,
}

/// Which speed limits the viscosity switch (`SPH:viscosity_switch`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscositySwitch {
    /// SWIFT's SPHENIX (Borrow et al. 2022): α_loc = α_max S/(c_s² + S), decay on H/(ℓ c_s).
    /// Saturates at α_max in cold converging flows (c_s → 0).
    #[default]
    Sphenix,
    /// Cullen & Dehnen (2010, MNRAS 408, 669) eq. 13: α_loc = α_max S/(v_sig² + S), with the
    /// particle's signal speed v_sig = max_j [c̄_ij − min(0, v_ij·x̂_ij)], decay on H/(ℓ v_sig).
    CullenDehnen,
    /// Eq. 13 of Cullen & Dehnen with SWIFT's signal velocity instead of theirs,
    /// v_sig = max_j (c_i + c_j − β μ_ij) (β = `SPH:viscosity_beta`, 3): a larger speed, so a
    /// lower α_loc in a cold converging flow (≈ α_max·2/11 in the Noh inflow against ⅔ α_max).
    CullenDehnenSwiftVsig,
}
fn d_h_tol() -> f64 {
    1e-4
}
fn d_h_max() -> f64 {
    f64::MAX
}
fn d_ghost() -> u32 {
    30
}
fn d_vol() -> f64 {
    1.4
}
fn d_xh() -> f64 {
    0.755
}
fn d_tion() -> f64 {
    1e4
}
fn d_alpha() -> f64 {
    0.1
}
fn d_alpha_max() -> f64 {
    2.0
}
fn d_visc_len() -> f64 {
    0.05
}
fn d_true() -> bool {
    true
}
fn d_one() -> f64 {
    1.0
}
fn d_gamma() -> f64 {
    5.0 / 3.0
}
fn d_beta() -> f64 {
    3.0
}

/// Which plasma β enters the tensile-correction taper (thesis eq. 2.37).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TensileBeta {
    /// Neighbour-RMS β (SWIFT since Nov 2025).
    Rms,
    /// Local β = 2μ0 P/B².
    Local,
}
fn d_tensile_beta() -> TensileBeta {
    TensileBeta::Rms
}

/// `MHD:` section (SWIFT names; the first six are mandatory as in SWIFT).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mhd {
    pub monopole_subtraction: f64,
    pub artificial_diffusion: f64,
    pub hyperbolic_dedner: f64,
    pub hyperbolic_dedner_divv: f64,
    pub parabolic_dedner: f64,
    pub resistive_eta: f64,
    #[serde(rename = "maxRelChangeBoverRho", default)]
    pub max_rel_change_b_over_rho: Option<f64>,
    #[serde(rename = "maxRelChangePsiOverCh", default)]
    pub max_rel_change_psi_over_ch: Option<f64>,
    #[serde(rename = "R_ePsi_to_eB", default)]
    pub r_epsi_to_eb: Option<f64>,
    #[serde(default = "d_tensile_beta")]
    pub tensile_beta: TensileBeta,
    /// Vector potential only: replace B = B_ext + ∇×A by its kernel average
    /// B̄_i = Σ_j m_j W_ij(h_i) B_j / Σ_j m_j W_ij(h_i) before the force loop (SWIFT VPotential's
    /// `BSmooth`, Stasyszyn & Elstner 2015). Not a SWIFT key (SWIFT always smooths). Default
    /// off: on every validation run it made B less accurate and energy conservation worse
    /// (docs/validation-vp.md).
    #[serde(default)]
    pub vp_smooth_b: bool,
}

impl Default for Mhd {
    /// SWIFT's documented values (mhd_parameters.h defines).
    fn default() -> Self {
        Self {
            monopole_subtraction: 1.0,
            artificial_diffusion: 1.0,
            hyperbolic_dedner: 1.0,
            hyperbolic_dedner_divv: 0.5,
            parabolic_dedner: 1.0,
            resistive_eta: 0.0,
            max_rel_change_b_over_rho: None,
            max_rel_change_psi_over_ch: None,
            r_epsi_to_eb: None,
            tensile_beta: TensileBeta::Rms,
            vp_smooth_b: false,
        }
    }
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicalConstants {
    /// Newton's constant in internal units (default: from the unit system).
    #[serde(rename = "G", default)]
    pub g: Option<f64>,
    /// μ0 in internal units (default: 4π·10⁻⁷ SI in the unit system).
    #[serde(default)]
    pub mu_0: Option<f64>,
}

/// `CosmoBox:` — the built-in cosmological initial conditions (`InitialConditions:problem:
/// cosmo-box`, particles per side from `InitialConditions:resolution`; the start redshift is
/// `Cosmology:a_begin`). Not a SWIFT section: SWIFT reads such ICs from a file, which works
/// here too (`spmhd ic cosmo` writes one).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CosmoBox {
    /// Comoving box side in Mpc.
    #[serde(default = "d_cb_box")]
    pub box_size: f64,
    #[serde(default = "d_cb_seed")]
    pub seed: u64,
    #[serde(default = "d_cb_sigma8")]
    pub sigma_8: f64,
    #[serde(default = "d_cb_ns")]
    pub n_s: f64,
    /// Add 2LPT displacements.
    #[serde(default, deserialize_with = "flag")]
    pub second_order: bool,
    /// `beltrami` (thesis eq. 3.1, λ = L/10), `constant` (B₀ x̂, §3.4) or `none`.
    #[serde(default = "d_cb_field")]
    pub field: String,
    /// Comoving field strength a² B_phys in µG.
    #[serde(rename = "B0", default = "d_cb_b0")]
    pub b0: f64,
    /// Initial gas temperature in K (default: T_CMB (1+z)²/151, adiabatic after decoupling).
    #[serde(default)]
    pub temperature: Option<f64>,
    /// Gas on a glass instead of the offset grid.
    #[serde(default, deserialize_with = "flag")]
    pub glass: bool,
}
impl Default for CosmoBox {
    fn default() -> Self {
        Self { box_size: d_cb_box(), seed: d_cb_seed(), sigma_8: d_cb_sigma8(), n_s: d_cb_ns(), second_order: false, field: d_cb_field(), b0: d_cb_b0(), temperature: None, glass: false }
    }
}
fn d_cb_box() -> f64 {
    50.0
}
fn d_cb_seed() -> u64 {
    42
}
fn d_cb_sigma8() -> f64 {
    0.807
}
fn d_cb_ns() -> f64 {
    0.967
}
fn d_cb_field() -> String {
    "beltrami".into()
}
fn d_cb_b0() -> f64 {
    1e-6
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialConditions {
    /// SWIFT-format HDF5 IC file. Either this or `problem` must be given.
    #[serde(default)]
    pub file_name: Option<String>,
    /// A built-in scene (`spmhd validate --list` names them), generated in memory.
    #[serde(default)]
    pub problem: Option<String>,
    /// Resolution of the built-in scene (particles per unit length along x).
    #[serde(default)]
    pub resolution: Option<usize>,
    /// Section of the built-in shock tubes (`sod`, `brio-wu`) in sparse BCC cells (default
    /// ≈ 1/8 of the tube length, at least 4). A fixed 4 makes the cost linear in
    /// `resolution`, for convergence ladders in the 1-D spacing.
    #[serde(default)]
    pub tube_width: Option<usize>,
    /// Particle arrangement of the built-in shock tubes: `bcc` (default, lattices) or `glass`
    /// (a relaxed periodic glass, shrunk and tiled 2 × 2 × 2 for the dense state).
    #[serde(default)]
    pub tube_lattice: Option<String>,
    /// Random displacement of the particles of the built-in uniform-lattice MHD problems
    /// (`orszag-tang`, `mhd-blast`, `alfven`, `current-loop`, `monopole` and their `-vp`
    /// forms), as a fraction of the mean interparticle spacing: each coordinate moves by a
    /// uniform deviate in [−j, j] times the spacing (fixed seed, so runs repeat bit for bit),
    /// and the fields are set at the moved positions. Default 0, the exact BCC lattice. A slab
    /// made of aligned z-columns is a degenerate state of a 2-D flow that round-off alone
    /// breaks (docs/validation.md, Orszag–Tang "Session 16"); a small seed makes that explicit.
    /// Not a SWIFT key.
    #[serde(default)]
    pub lattice_jitter: Option<f64>,
    /// Particle arrangement of the same uniform-box MHD problems: `bcc` (default, the BCC
    /// lattice) or `glass` (a relaxed periodic glass with the lattice's number density, as
    /// SWIFT's `OrszagTangVortex`, `Monopole` and other MHD examples start from glass cubes).
    /// The shock tubes take `tube_lattice` instead. Not a SWIFT key.
    #[serde(default)]
    pub lattice: Option<String>,
    #[serde(default = "yes", deserialize_with = "flag")]
    pub periodic: bool,
    #[serde(default, deserialize_with = "flag")]
    pub cleanup_h_factors: bool,
    #[serde(default, deserialize_with = "flag")]
    pub cleanup_velocity_factors: bool,
    #[serde(default)]
    pub smoothing_length_scaling: Option<f64>,
    #[serde(default)]
    pub shift: Option<[f64; 3]>,
    #[serde(default)]
    pub replicate: Option<u32>,
    /// Renumber particle IDs 1..N (SWIFT `InitialConditions:remap_ids`).
    #[serde(default, deserialize_with = "flag")]
    pub remap_ids: bool,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scheduler {
    #[serde(default)]
    pub max_top_level_cells: Option<usize>,
    #[serde(default)]
    pub cell_split_size: Option<usize>,
    #[serde(default)]
    pub tasks_per_cell: Option<f64>,
    #[serde(default)]
    pub links_per_tasks: Option<f64>,
    /// Worker threads (0 = all cores); the CLI's `--threads` wins.
    #[serde(default)]
    pub threads: Option<usize>,
    /// Gas particle-updates per particle between re-sorts of the particle store into cell
    /// order (memory locality of the neighbour loops as particles mix); 0 never re-sorts.
    /// Default 4 (`spmhd_physics::engine::DEFAULT_CELL_SORT_INTERVAL`).
    #[serde(default)]
    pub cell_sort_interval: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Restarts {
    #[serde(default = "yes", deserialize_with = "flag")]
    pub enable: bool,
    #[serde(default = "yes", deserialize_with = "flag")]
    pub save: bool,
    #[serde(default = "yes", deserialize_with = "flag")]
    pub onexit: bool,
    #[serde(default = "d_restart_dir")]
    pub subdir: String,
    #[serde(default = "d_restart_base")]
    pub basename: String,
    /// Wall-clock interval between restart dumps, hours.
    #[serde(default = "d_restart_hours")]
    pub delta_hours: f64,
    /// Stop (writing a restart) after this many steps; 0 = never (for tests of resuming).
    #[serde(default)]
    pub stop_steps: u64,
}
fn d_restart_dir() -> String {
    "restart".into()
}
fn d_restart_base() -> String {
    "swift".into()
}
fn d_restart_hours() -> f64 {
    6.0
}
impl Default for Restarts {
    fn default() -> Self {
        Self { enable: true, save: true, onexit: true, subdir: d_restart_dir(), basename: d_restart_base(), delta_hours: 6.0, stop_steps: 0 }
    }
}

/// `Schemes:` section: the implementation chosen for each trait (names from `spmhd features`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schemes {
    #[serde(default = "d_kernel")]
    pub kernel: String,
    #[serde(default = "d_hydro")]
    pub hydro: String,
    #[serde(default = "d_none")]
    pub mhd: String,
    #[serde(default = "d_divop")]
    pub divergence_operator: String,
    #[serde(default = "d_clean")]
    pub cleaning: String,
    #[serde(default = "d_res")]
    pub resistivity: String,
    #[serde(default = "d_none")]
    pub gravity: String,
    #[serde(default = "d_none")]
    pub cooling: String,
    #[serde(default = "d_none")]
    pub entropy_floor: String,
    #[serde(default = "d_none")]
    pub star_formation: String,
    #[serde(default = "d_none")]
    pub feedback: String,
}
fn d_kernel() -> String {
    "cubic-spline".into()
}
fn d_hydro() -> String {
    "sphenix".into()
}
fn d_none() -> String {
    "none".into()
}
fn d_divop() -> String {
    "symmetric".into()
}
fn d_clean() -> String {
    "dedner".into()
}
fn d_res() -> String {
    "hopkins2016".into()
}
impl Default for Schemes {
    fn default() -> Self {
        Self {
            kernel: d_kernel(),
            hydro: d_hydro(),
            mhd: d_none(),
            divergence_operator: d_divop(),
            cleaning: d_clean(),
            resistivity: d_res(),
            gravity: d_none(),
            cooling: d_none(),
            entropy_floor: d_none(),
            star_formation: d_none(),
            feedback: d_none(),
        }
    }
}

/// A fully parsed, typed parameter file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Config {
    #[serde(rename = "MetaData")]
    pub meta: MetaData,
    #[serde(rename = "InternalUnitSystem", default)]
    pub units: UnitSystem,
    #[serde(rename = "TimeIntegration")]
    pub time: TimeIntegration,
    #[serde(rename = "Snapshots")]
    pub snapshots: Snapshots,
    #[serde(rename = "Statistics")]
    pub statistics: Statistics,
    #[serde(rename = "SPH")]
    pub sph: Sph,
    #[serde(rename = "MHD", default)]
    pub mhd: Option<Mhd>,
    #[serde(rename = "PhysicalConstants", default)]
    pub constants: PhysicalConstants,
    #[serde(rename = "InitialConditions")]
    pub ics: InitialConditions,
    /// A comoving run: the time-line is ln a (SWIFT `Cosmology:` keys; SWIFT's `--cosmology`
    /// flag is the presence of this section).
    #[serde(rename = "Cosmology", default)]
    pub cosmology: Option<crate::cosmology::CosmologyParams>,
    #[serde(rename = "CosmoBox", default)]
    pub cosmo_box: Option<CosmoBox>,
    #[serde(rename = "Scheduler", default)]
    pub scheduler: Scheduler,
    #[serde(rename = "Restarts", default)]
    pub restarts: Restarts,
    #[serde(rename = "Schemes", default)]
    pub schemes: Schemes,
    /// Every parameter as given (after overrides), flattened to `Section:key` → text, for the
    /// snapshot's `/Parameters` group.
    #[serde(skip)]
    pub flat: BTreeMap<String, String>,
    /// The source, for models that read their own section.
    #[serde(skip)]
    pub figment: Option<Figment>,
}

/// Sections this crate knows; registered models add their own (`Registration::section`).
pub const KNOWN_SECTIONS: &[&str] = &[
    "MetaData",
    "InternalUnitSystem",
    "TimeIntegration",
    "Snapshots",
    "Statistics",
    "SPH",
    "MHD",
    "PhysicalConstants",
    "InitialConditions",
    "Cosmology",
    "CosmoBox",
    "Gravity",
    "FOF",
    "Scheduler",
    "Restarts",
    "Schemes",
    "Subgrid",
    "EAGLEChemistry",
];

/// What a model factory sees: the whole parameter tree and the unit system.
pub struct ModelContext<'a> {
    pub config: &'a Config,
}

impl Config {
    /// Extracts a model's own section (e.g. `Gravity:`) as a typed struct; errors name
    /// `Section:key`. `None` if the file has no such section.
    pub fn section<T: DeserializeOwned>(&self, name: &str) -> Result<Option<T>, ConfigError> {
        let fig = self.figment.clone().unwrap_or_default();
        if !fig.contains(name) {
            return Ok(None);
        }
        fig.extract_inner::<T>(name).map(Some).map_err(|e| convert_error(e, "parameter file"))
    }
}

impl ModelContext<'_> {
    /// Extracts the model's own section as a typed struct (errors name `Section:key`).
    pub fn section<T: DeserializeOwned>(&self, name: &str) -> Result<T, ConfigError> {
        let fig = self.config.figment.clone().unwrap_or_default();
        fig.extract_inner::<T>(name).map_err(|e| convert_error(e, "parameter file"))
    }
}

/// Parses a YAML text into a figment value tree.
pub fn parse_yaml(text: &str, origin: &str) -> Result<Dict, ConfigError> {
    let v: Value = serde_saphyr::from_str(text).map_err(|e| ConfigError::File { path: origin.into(), reason: e.to_string() })?;
    match v {
        Value::Dict(_, d) => Ok(d),
        Value::Empty(..) => Ok(Dict::new()),
        _ => Err(ConfigError::File { path: origin.into(), reason: "the top level must be a map of sections".into() }),
    }
}

fn flatten(prefix: &str, v: &Value, out: &mut BTreeMap<String, String>) {
    match v {
        Value::Dict(_, d) => {
            for (k, v) in d {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}:{k}") };
                flatten(&key, v, out);
            }
        }
        Value::Array(_, a) => {
            let parts: Vec<String> = a.iter().map(value_text).collect();
            out.insert(prefix.to_string(), format!("[{}]", parts.join(",")));
        }
        other => {
            out.insert(prefix.to_string(), value_text(other));
        }
    }
}

fn value_text(v: &Value) -> String {
    match v {
        Value::String(_, s) => s.clone(),
        Value::Char(_, c) => c.to_string(),
        Value::Bool(_, b) => if *b { "1".into() } else { "0".into() },
        Value::Num(_, n) => {
            if let Some(i) = n.to_i128() {
                i.to_string()
            } else if let Some(u) = n.to_u128() {
                u.to_string()
            } else {
                n.to_f64().map(|f| format!("{f}")).unwrap_or_default()
            }
        }
        Value::Empty(..) => String::new(),
        Value::Dict(..) | Value::Array(..) => String::new(),
    }
}

/// Converts a figment extraction error into one naming `Section:key` and the fix.
pub fn convert_error(e: figment::Error, file: &str) -> ConfigError {
    use figment::error::Kind;
    let path = e.path.join(":");
    match &e.kind {
        Kind::UnknownField(field, expected) => {
            // Depending on the figment version the path may already end with the field.
            let key = if path.is_empty() || e.path.last().map(|p| p == field).unwrap_or(false) { if path.is_empty() { field.clone() } else { path.clone() } } else { format!("{path}:{field}") };
            let sugg = closest(field, expected.iter().copied());
            let hint = if sugg.is_empty() {
                format!("; known keys here: {}", expected.join(", "))
            } else {
                sugg
            };
            ConfigError::UnknownKey { key, file: file.into(), hint }
        }
        Kind::MissingField(field) => {
            let key = if path.is_empty() { field.to_string() } else if e.path.last().map(|p| p.as_str() == &**field).unwrap_or(false) { path.clone() } else { format!("{path}:{field}") };
            let (sec, k) = key.split_once(':').unwrap_or((&key, ""));
            let example = if k.is_empty() { format!("{sec}: {{...}}") } else { format!("{sec}: {{ {k}: ... }}") };
            ConfigError::Missing { key, example }
        }
        _ => ConfigError::Invalid { key: if path.is_empty() { "(top level)".into() } else { path }, reason: e.kind.to_string() },
    }
}

impl Config {
    /// Loads a YAML parameter file, applies `SPMHD_Section__key` environment overrides and
    /// `Section:key=value` command-line overrides, and checks every key.
    pub fn load(path: &str, overrides: &[String]) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::File { path: path.into(), reason: e.to_string() })?;
        Self::from_yaml(&text, path, overrides)
    }

    pub fn from_yaml(text: &str, origin: &str, overrides: &[String]) -> Result<Self, ConfigError> {
        Self::from_yaml_env(text, origin, overrides, "SPMHD_")
    }

    /// As [`Config::from_yaml`], reading overrides from `<prefix><Section>__<key>` variables
    /// (other variables with the prefix are ignored).
    pub fn from_yaml_env(text: &str, origin: &str, overrides: &[String], prefix: &str) -> Result<Self, ConfigError> {
        let dict = parse_yaml(text, origin)?;
        let mut fig = Figment::from(Serialized::defaults(dict));
        // Environment overrides, keys kept case-sensitive (SWIFT's names are mixed case).
        let mut env_overrides: Vec<String> = std::env::vars()
            .filter_map(|(k, v)| {
                let rest = k.strip_prefix(prefix)?;
                let (sec, key) = rest.split_once("__")?;
                Some(format!("{sec}:{key}={v}"))
            })
            .collect();
        env_overrides.sort();
        for o in env_overrides.iter().chain(overrides.iter()) {
            let (k, v) = o.split_once('=').ok_or_else(|| ConfigError::Invalid {
                key: o.clone(),
                reason: "overrides are written `Section:key=value`".into(),
            })?;
            let (sec, key) = k.split_once(':').ok_or_else(|| ConfigError::Invalid {
                key: k.into(),
                reason: "overrides are written `Section:key=value`".into(),
            })?;
            let val: Value = serde_saphyr::from_str(v).unwrap_or_else(|_| Value::from(v.to_string()));
            let mut inner = Dict::new();
            inner.insert(key.to_string(), val);
            let mut outer = Dict::new();
            outer.insert(sec.to_string(), Value::from(inner));
            fig = fig.merge(Serialized::defaults(outer));
        }
        Self::from_figment(fig, origin)
    }

    pub fn from_figment(fig: Figment, origin: &str) -> Result<Self, ConfigError> {
        let root: Dict = fig.extract().map_err(|e| convert_error(e, origin))?;
        let model_sections = crate::registry::model_sections();
        for sec in root.keys() {
            if !KNOWN_SECTIONS.contains(&sec.as_str()) && !model_sections.contains(&sec.as_str()) {
                let hint = closest(sec, KNOWN_SECTIONS.iter().copied().chain(model_sections.iter().copied()));
                let hint = if hint.is_empty() { format!("; known sections: {}", KNOWN_SECTIONS.join(", ")) } else { hint };
                return Err(ConfigError::UnknownKey { key: sec.clone(), file: origin.into(), hint });
            }
        }
        let mut cfg: Config = fig.extract().map_err(|e| convert_error(e, origin))?;
        let mut flat = BTreeMap::new();
        flatten("", &Value::from(root), &mut flat);
        cfg.flat = flat;
        cfg.figment = Some(fig);
        cfg.validate()?;
        Ok(cfg)
    }

    /// Range checks that serde cannot express. The negated comparisons (`!(x > 0.0)`) are
    /// deliberate: they also reject NaN.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |key: &str, reason: &str| Err(ConfigError::Invalid { key: key.into(), reason: reason.into() });
        if !(self.sph.resolution_eta > 0.0) {
            return bad("SPH:resolution_eta", "must be positive (1.2348 gives 48 neighbours with the cubic spline)");
        }
        if !(self.sph.cfl_condition > 0.0 && self.sph.cfl_condition <= 1.0) {
            return bad("SPH:CFL_condition", "must lie in (0, 1]; 0.1 is usual");
        }
        if !(self.time.time_end > self.time.time_begin) {
            return bad("TimeIntegration:time_end", "must be larger than TimeIntegration:time_begin");
        }
        if !(self.time.dt_min > 0.0 && self.time.dt_max >= self.time.dt_min) {
            return bad("TimeIntegration:dt_min", "need 0 < dt_min <= dt_max");
        }
        if !(self.sph.adiabatic_index > 1.0) {
            return bad("SPH:adiabatic_index", "must be > 1");
        }
        if let Some(s) = self.scheduler.cell_sort_interval {
            if !(s >= 0.0 && s.is_finite()) {
                return bad("Scheduler:cell_sort_interval", "must be a finite number ≥ 0 (particle-updates per particle between re-sorts; 0 = never, default 4)");
            }
        }
        if self.ics.file_name.is_none() && self.ics.problem.is_none() {
            return Err(ConfigError::Missing {
                key: "InitialConditions:file_name".into(),
                example: "InitialConditions: { file_name: ics.hdf5 } (or `problem: sod`)".into(),
            });
        }
        if crate::kernel::KernelChoice::from_name(&self.schemes.kernel).is_none() {
            crate::registry::lookup(crate::registry::Axis::Kernel, &self.schemes.kernel)?;
        }
        if self.schemes.mhd != "none" && self.mhd.is_none() {
            return Err(ConfigError::Missing {
                key: "MHD".into(),
                example: "MHD: { monopole_subtraction: 1.0, artificial_diffusion: 1.0, hyperbolic_dedner: 1.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0 }".into(),
            });
        }
        Ok(())
    }

    /// μ0 in internal units.
    pub fn mu_0(&self) -> f64 {
        self.constants.mu_0.unwrap_or_else(|| self.units.mu_0())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "
MetaData: { run_name: t }
TimeIntegration: { time_begin: 0, time_end: 0.2, dt_min: 1e-9, dt_max: 1e-2 }
Snapshots: { basename: snap, delta_time: 0.1 }
Statistics: { delta_time: 0.01 }
SPH: { resolution_eta: 1.2348, CFL_condition: 0.1 }
InitialConditions: { problem: sod }
";

    #[test]
    fn parses_swift_sections() {
        let c = Config::from_yaml(BASE, "t.yml", &[]).unwrap();
        assert_eq!(c.sph.h_tolerance, 1e-4);
        assert_eq!(c.flat["SPH:CFL_condition"], "0.1");
        assert_eq!(c.schemes.kernel, "cubic-spline");
    }

    #[test]
    fn typo_gets_did_you_mean() {
        let t = BASE.replace("CFL_condition", "CFL_conditon");
        let e = Config::from_yaml(&t, "t.yml", &[]).unwrap_err().to_string();
        assert!(e.contains("SPH:CFL_conditon") && e.contains("did you mean `CFL_condition`"), "{e}");
    }

    #[test]
    fn vp_smooth_b_default_override_and_typo() {
        let mhd = "MHD: { monopole_subtraction: 1.0, artificial_diffusion: 1.0, hyperbolic_dedner: 1.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0 }\n";
        let t = format!("{BASE}{mhd}");
        assert!(!Config::from_yaml(&t, "t.yml", &[]).unwrap().mhd.unwrap().vp_smooth_b);
        let c = Config::from_yaml(&t, "t.yml", &["MHD:vp_smooth_b=true".into()]).unwrap();
        assert!(c.mhd.unwrap().vp_smooth_b);
        let e = Config::from_yaml(&t, "t.yml", &["MHD:vp_smooth=true".into()]).unwrap_err().to_string();
        assert!(e.contains("did you mean `vp_smooth_b`"), "{e}");
    }

    #[test]
    fn balsara_limiter_defaults_on_and_switches_off() {
        assert!(Config::from_yaml(BASE, "t.yml", &[]).unwrap().sph.balsara_limiter);
        let c = Config::from_yaml(BASE, "t.yml", &["SPH:balsara_limiter=false".into()]).unwrap();
        assert!(!c.sph.balsara_limiter);
        let e = Config::from_yaml(BASE, "t.yml", &["SPH:balsara_limiter=nope".into()]).unwrap_err().to_string();
        assert!(e.contains("balsara_limiter"), "{e}");
        let e = Config::from_yaml(BASE, "t.yml", &["SPH:balsara_limitr=false".into()]).unwrap_err().to_string();
        assert!(e.contains("balsara_limiter"), "did-you-mean hint missing: {e}");
    }

    #[test]
    fn viscosity_switch_default_override_and_typo() {
        assert_eq!(Config::from_yaml(BASE, "t.yml", &[]).unwrap().sph.viscosity_switch, ViscositySwitch::Sphenix);
        let c = Config::from_yaml(BASE, "t.yml", &["SPH:viscosity_switch=cullen-dehnen".into()]).unwrap();
        assert_eq!(c.sph.viscosity_switch, ViscositySwitch::CullenDehnen);
        let t = BASE.replace("CFL_condition: 0.1", "CFL_condition: 0.1, viscosity_switch: sphenix");
        assert_eq!(Config::from_yaml(&t, "t.yml", &[]).unwrap().sph.viscosity_switch, ViscositySwitch::Sphenix);
        let e = Config::from_yaml(BASE, "t.yml", &["SPH:viscosity_switch=cullen-dehen".into()]).unwrap_err().to_string();
        assert!(e.contains("SPH:viscosity_switch") && e.contains("cullen-dehen") && e.contains("`sphenix`") && e.contains("`cullen-dehnen`") && e.contains("`cullen-dehnen-swift-vsig`"), "{e}");
        let c = Config::from_yaml(BASE, "t.yml", &["SPH:viscosity_switch=cullen-dehnen-swift-vsig".into()]).unwrap();
        assert_eq!(c.sph.viscosity_switch, ViscositySwitch::CullenDehnenSwiftVsig);
    }

    #[test]
    fn unknown_section_and_missing_key() {
        let t = format!("{BASE}\nSPHH: {{ a: 1 }}\n");
        let e = Config::from_yaml(&t, "t.yml", &[]).unwrap_err().to_string();
        assert!(e.contains("SPHH") && e.contains("did you mean `SPH`"), "{e}");
        let t = BASE.replace("dt_min: 1e-9, ", "");
        let e = Config::from_yaml(&t, "t.yml", &[]).unwrap_err().to_string();
        assert!(e.contains("TimeIntegration:dt_min"), "{e}");
    }

    #[test]
    fn swift_flags_and_env_overrides() {
        let t = BASE.replace("problem: sod", "problem: sod, periodic: 0");
        let c = Config::from_yaml(&t, "t.yml", &[]).unwrap();
        assert!(!c.ics.periodic);
        // Unrelated SPMHD_* variables are ignored; Section__key ones override.
        // (A private prefix: the process environment is shared with the other tests.)
        std::env::set_var("SPMHDTEST_CHECKER", "/x");
        std::env::set_var("SPMHDTEST_SPH__CFL_condition", "0.3");
        let c = Config::from_yaml_env(BASE, "t.yml", &[], "SPMHDTEST_").unwrap();
        assert_eq!(c.sph.cfl_condition, 0.3);
    }

    #[test]
    fn overrides_win() {
        let c = Config::from_yaml(BASE, "t.yml", &["SPH:CFL_condition=0.2".into()]).unwrap();
        assert_eq!(c.sph.cfl_condition, 0.2);
        assert_eq!(c.flat["SPH:CFL_condition"], "0.2");
    }

    #[test]
    fn unknown_scheme_name_is_reported() {
        let t = format!("{BASE}\nSchemes: {{ kernel: cubic-splin }}\n");
        let e = Config::from_yaml(&t, "t.yml", &[]).unwrap_err().to_string();
        assert!(e.contains("Schemes:kernel") && e.contains("cubic-spline"), "{e}");
    }
}
