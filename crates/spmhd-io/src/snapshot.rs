//! SWIFT-compatible HDF5 snapshots: the writer of `shared/snapshot-format.md` (contract
//! version 1), so that swiftsimio 12.x, yt 4.4 (SWIFT frontend) and pynbody 2.x load our
//! output correctly.
//!
//! Layout written (section numbers refer to the contract):
//!
//! * one file per snapshot (§1), written to a temporary file and renamed (crash-safe);
//! * `/Header` (§3), `/Units` + `/InternalCodeUnits` (§4, exactly five attributes each),
//!   `/Cosmology` (§5, every attribute also for non-cosmological runs, with
//!   `Cosmological run` = 0), `/Policy` (§6), `/Parameters` + `/UnusedParameters` (§7),
//!   `/Code`, `/HydroScheme`, `/SubgridScheme/NamedColumns`, `/GravityScheme` (§8);
//! * `/PartType0` gas, `/PartType1` dark matter, `/PartType4` stars (§9), each particle type
//!   sorted by top-level cell, with the full `/Cells` index (§10); empty groups for types
//!   the run can have but has none of (§2, `CanHaveTypes`);
//! * on every dataset the §9.1 attributes: five unit exponents, `a-scale exponent`,
//!   `h-scale exponent` = 0, conversion factors, description.
//!
//! Variables are the code's comoving ones (§1 "Comoving values + a-exponent"):
//! positions comoving and wrapped into [0, L) (§9.5), velocities peculiar `a dx/dt = v/a`
//! (the internal velocity is `v = a² dx/dt`, swift-mhd-notes §6), `h` not `H` (§9.5),
//! `u_c = a^{3(γ−1)} u`, `ρ_c = a³ ρ`, `P_c = a^{3γ} P`, and the magnetic field in SWIFT's
//! DirectInduction convention `B_c = a^{3γ/2} B_phys`, i.e. a-exponent −1.5γ (§9.3, stated in
//! `HydroScheme/MHD Flavour`).

// Index loops over the structure-of-arrays particle store read better than zipped iterators.
#![allow(clippy::needless_range_loop)]

use crate::atomic::TempFile;
use crate::error::{h5, IoError};
use crate::h5util::{attr_num, attr_str, set_cloexec, to_ascii, write_dataset};
use hdf5::types::FixedAscii;
use hdf5::Group;
use spmhd_core::config::Config;
use spmhd_core::kernel::KernelChoice;
use spmhd_core::particles::{Collisionless, Particles, Vec3};
use spmhd_core::units::{cgs, dims, UnitSystem};
use std::collections::BTreeMap;
use std::path::Path;

/// Number of SWIFT particle types; every per-type header array has this length (§1).
pub const N_TYPES: usize = 7;

/// `Header/PartTypeNames` (§3).
pub const PART_TYPE_NAMES: [&str; N_TYPES] = ["Gas", "DM", "DMBackground", "Sink", "Stars", "BH", "Neutrino"];

/// SWIFT's engine-policy names, in SWIFT's order (§6). Each is written as an i32 (1,) flag.
pub const POLICY_NAMES: [&str; 28] = [
    "rand",
    "steal",
    "keep",
    "block",
    "cpu tight",
    "mpi",
    "numa affinity",
    "hydro",
    "self gravity",
    "external gravity",
    "cosmological integration",
    "drift everything",
    "reconstruct multi-poles",
    "temperature",
    "cooling",
    "stars",
    "structure finding",
    "star formation",
    "feedback",
    "black holes",
    "fof search",
    "time-step limiter",
    "time-step sync",
    "csds",
    "line of sight",
    "sink",
    "rt",
    "power spectra",
];

// ---------------------------------------------------------------------------------------------
// metadata
// ---------------------------------------------------------------------------------------------

/// Values of an extra per-particle field, in the gas particles' in-memory order.
#[derive(Clone, Debug, PartialEq)]
pub enum FieldData {
    /// One value per particle: dataset shape `(N,)`.
    Scalar(Vec<f64>),
    /// Three values per particle: dataset shape `(N, 3)`.
    Vector(Vec<[f64; 3]>),
}

impl FieldData {
    pub fn len(&self) -> usize {
        match self {
            Self::Scalar(v) => v.len(),
            Self::Vector(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// An extra gas dataset (diagnostics such as `R0`–`R3`, `Timestep_CFL`, …; §9.2 last row).
///
/// Use SWIFT's dataset names (CamelCase; swiftsimio turns them into snake_case attributes)
/// and the field's true unit exponents and a-exponent (swift-mhd-notes §1.8 lists SWIFT's).
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// Dataset name in `/PartType0`, e.g. `"R0"`. No `/`, not one of the standard names.
    pub name: String,
    pub data: FieldData,
    /// Exponents (M, L, t, I, T) of the internal unit system (`spmhd_core::units::dims`).
    pub units: [f64; 5],
    /// α in x_phys = a^α x_stored.
    pub a_exponent: f64,
    pub description: String,
}

impl Field {
    pub fn scalar(name: &str, data: Vec<f64>, units: [f64; 5], a_exponent: f64, description: &str) -> Self {
        Self { name: name.into(), data: FieldData::Scalar(data), units, a_exponent, description: description.into() }
    }
    pub fn vector(name: &str, data: Vec<[f64; 3]>, units: [f64; 5], a_exponent: f64, description: &str) -> Self {
        Self { name: name.into(), data: FieldData::Vector(data), units, a_exponent, description: description.into() }
    }
}

/// The cosmological model and the current scale factor (§5; swift-mhd-notes §6).
///
/// Flat or curved w0–wa CDM without massive neutrinos (SWIFT `cosmology.c`):
/// E(a)² = Ω_r a⁻⁴ + Ω_m a⁻³ + Ω_k a⁻² + Ω_Λ exp(3 w̃(a)), with
/// w̃ = (a−1) w_a − (1 + w_0 + w_a) ln a, Ω_m = Ω_cdm + Ω_b and Ω_k = 1 − Ω_m − Ω_r − Ω_Λ.
#[derive(Clone, Debug, PartialEq)]
pub struct CosmologyMeta {
    /// Scale factor of this snapshot.
    pub a: f64,
    /// Reduced Hubble constant h (H0 = 100 h km/s/Mpc).
    pub h: f64,
    pub omega_cdm: f64,
    pub omega_b: f64,
    pub omega_lambda: f64,
    pub omega_r: f64,
    pub w_0: f64,
    pub w_a: f64,
    /// `Cosmology:a_begin` and `Cosmology:a_end` of the run.
    pub a_begin: f64,
    pub a_end: f64,
}

impl CosmologyMeta {
    /// The FLAMINGO-like ΛCDM of the reference snapshot (h = 0.681, Ω_cdm = 0.2574,
    /// Ω_b = 0.0486, Ω_Λ = 0.694, Ω_r = 0), at scale factor `a`, run from a = 1/64 to 1.
    pub fn flamingo(a: f64) -> Self {
        Self { a, h: 0.681, omega_cdm: 0.2574, omega_b: 0.0486, omega_lambda: 0.694, omega_r: 0.0, w_0: -1.0, w_a: 0.0, a_begin: 1.0 / 64.0, a_end: 1.0 }
    }
    pub fn omega_m(&self) -> f64 {
        self.omega_cdm + self.omega_b
    }
    pub fn omega_k(&self) -> f64 {
        1.0 - self.omega_m() - self.omega_r - self.omega_lambda
    }
    pub fn redshift(&self) -> f64 {
        1.0 / self.a - 1.0
    }
    /// Dark-energy equation of state w(a) = w_0 + w_a (1 − a).
    pub fn w(&self, a: f64) -> f64 {
        self.w_0 + self.w_a * (1.0 - a)
    }
    /// E(a) = H(a)/H0.
    pub fn e_of_a(&self, a: f64) -> f64 {
        let wt = (a - 1.0) * self.w_a - (1.0 + self.w_0 + self.w_a) * a.ln();
        (self.omega_r / a.powi(4) + self.omega_m() / a.powi(3) + self.omega_k() / (a * a) + self.omega_lambda * (3.0 * wt).exp()).sqrt()
    }
    /// H0 in internal units (1/U_t).
    pub fn h0_internal(&self, units: &UnitSystem) -> f64 {
        self.h * 100.0 * 1.0e5 / cgs::MEGAPARSEC * units.time()
    }
    /// Cosmic time (age of the Universe) at scale factor `a`, in internal time units:
    /// t(a) = ∫₀ᵃ da'/(a' H(a')), Simpson's rule in ln a (relative error < 1e-9).
    pub fn age(&self, a: f64, units: &UnitSystem) -> f64 {
        let (x0, x1) = (1e-12f64.ln(), a.ln());
        let n = 8192usize;
        let dx = (x1 - x0) / n as f64;
        let f = |x: f64| 1.0 / self.e_of_a(x.exp());
        let mut s = f(x0) + f(x1);
        for i in 1..n {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(x0 + i as f64 * dx);
        }
        s * dx / 3.0 / self.h0_internal(units)
    }
}

/// Engine policies written to `/Policy` (§6). `cosmological integration` is not a field: it
/// is 1 exactly when [`SnapshotMeta::cosmology`] is `Some`, so it always agrees with
/// `Cosmology/Cosmological run` (a MUST of §6).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Policy {
    pub hydro: bool,
    pub self_gravity: bool,
    pub external_gravity: bool,
    pub cooling: bool,
    pub stars: bool,
    pub star_formation: bool,
    pub feedback: bool,
    pub black_holes: bool,
    pub fof_search: bool,
    pub time_step_limiter: bool,
    pub time_step_sync: bool,
}

/// SPH scheme parameters for `/HydroScheme` (§8; SPHENIX names, swift-mhd-notes §2.2).
#[derive(Clone, Debug, PartialEq)]
pub struct SphSchemeMeta {
    /// `HydroScheme/Scheme`.
    pub scheme: String,
    pub delta_neighbours: f64,
    pub h_tolerance: f64,
    pub h_max: f64,
    pub cfl: f64,
    pub max_ghost_iterations: u32,
    pub max_volume_change: f64,
    pub viscosity_model: String,
    pub viscosity_alpha: f64,
    pub viscosity_alpha_min: f64,
    pub viscosity_alpha_max: f64,
    pub viscosity_length: f64,
    pub viscosity_beta: f64,
    pub conductivity_model: String,
    pub diffusion_alpha: f64,
    pub diffusion_alpha_min: f64,
    pub diffusion_alpha_max: f64,
    pub diffusion_beta: f64,
    pub minimal_temperature: f64,
    pub initial_temperature: Option<f64>,
    /// Hydrogen ionisation temperature of the neutral/ionised mean molecular weight switch
    /// used for `Temperatures`.
    pub h_ionization_temperature: f64,
}

impl Default for SphSchemeMeta {
    /// SWIFT's SPHENIX code defaults (swift-mhd-notes §2.2).
    fn default() -> Self {
        Self {
            scheme: "SPHENIX (Borrow+ 2020)".into(),
            delta_neighbours: 0.0,
            h_tolerance: 1e-4,
            h_max: f64::MAX,
            cfl: 0.1,
            max_ghost_iterations: 30,
            max_volume_change: 1.4,
            viscosity_model: "Simplified version of Cullen & Denhen (2011)".into(),
            viscosity_alpha: 0.1,
            viscosity_alpha_min: 0.0,
            viscosity_alpha_max: 2.0,
            viscosity_length: 0.05,
            viscosity_beta: 3.0,
            conductivity_model: "Simple treatment as in Price (2008)".into(),
            diffusion_alpha: 0.0,
            diffusion_alpha_min: 0.0,
            diffusion_alpha_max: 1.0,
            diffusion_beta: 1.0,
            minimal_temperature: 0.0,
            initial_temperature: None,
            h_ionization_temperature: 1e4,
        }
    }
}

/// MHD scheme description and parameters for `/HydroScheme` (§8, swift-mhd-notes §1.7).
#[derive(Clone, Debug, PartialEq)]
pub struct MhdSchemeMeta {
    /// `HydroScheme/MHD Scheme`.
    pub scheme: String,
    /// Start of `HydroScheme/MHD Flavour`; the writer appends the a-exponent convention of
    /// the magnetic datasets (§9.3 requires it to be stated there).
    pub flavour: String,
    pub monopole_subtraction: f64,
    pub artificial_diffusion: f64,
    pub hyperbolic_dedner: f64,
    pub hyperbolic_dedner_divv: f64,
    pub parabolic_dedner: f64,
    pub resistive_eta: f64,
    pub max_rel_change_b_over_rho: Option<f64>,
    pub max_rel_change_psi_over_ch: Option<f64>,
    pub r_epsi_to_eb: Option<f64>,
    /// μ0 in internal units.
    pub mu_0: f64,
}

impl MhdSchemeMeta {
    /// From the `MHD:` section and μ0 (`Config::mu_0()`).
    pub fn from_config(m: &spmhd_core::config::Mhd, mu_0: f64) -> Self {
        Self {
            scheme: "MHD scheme using direct induction".into(),
            flavour: "Direct Induction, divB Subtraction, Artificial Resistivity & Dedner Cleaning (Price et al. 2018), as SWIFT DirectInduction".into(),
            monopole_subtraction: m.monopole_subtraction,
            artificial_diffusion: m.artificial_diffusion,
            hyperbolic_dedner: m.hyperbolic_dedner,
            hyperbolic_dedner_divv: m.hyperbolic_dedner_divv,
            parabolic_dedner: m.parabolic_dedner,
            resistive_eta: m.resistive_eta,
            max_rel_change_b_over_rho: m.max_rel_change_b_over_rho,
            max_rel_change_psi_over_ch: m.max_rel_change_psi_over_ch,
            r_epsi_to_eb: m.r_epsi_to_eb,
            mu_0,
        }
    }
}

/// `HydroScheme/MHD Scheme` of the vector-potential formulation (SWIFT's VPotential
/// `MHD_IMPLEMENTATION`, swift-mhd-notes §1.1); snapshots then carry `MagneticVectorPotentials`
/// and `VectorPotentialScalarGauges` instead of `DednerScalarsOverCleaningSpeeds` (§1.10).
pub const VECTOR_POTENTIAL_SCHEME: &str = "Vector potentials";

/// Code identification for `/Code` (§8).
#[derive(Clone, Debug, PartialEq)]
pub struct CodeMeta {
    /// `Code Version`, e.g. `"spmhd 0.1.0"`.
    pub version: String,
    pub git_branch: String,
    pub git_revision: String,
    pub git_date: String,
    pub compiler_version: String,
}

impl Default for CodeMeta {
    fn default() -> Self {
        Self {
            version: format!("spmhd {}", env!("CARGO_PKG_VERSION")),
            git_branch: "unknown".into(),
            git_revision: "unknown".into(),
            git_date: "unknown".into(),
            compiler_version: "unknown".into(),
        }
    }
}

/// Floating-point width of the particle datasets other than `Coordinates` (always f64).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Precision {
    /// f32 as in SWIFT and the contract tables (§9.2); a dataset whose finite non-zero values
    /// do not fit into f32's normal range is written as f64 instead, so nothing overflows
    /// to inf or underflows to 0.
    #[default]
    Single,
    /// Every float dataset as f64.
    Double,
}

/// Everything a snapshot holds besides the particles.
#[derive(Clone, Debug)]
pub struct SnapshotMeta {
    /// `Header/RunName` (from `MetaData:run_name`).
    pub run_name: String,
    /// Comoving box side per axis, internal length units (`Header/BoxSize`).
    pub box_size: [f64; 3],
    /// Periodic box: positions are wrapped into [0, L) and `InitialConditions:periodic` = 1.
    pub periodic: bool,
    /// Simulation time in internal units, used for `Header/Time` in non-cosmological runs.
    /// In cosmological runs `Header/Time` is the cosmic time at `a`, computed from
    /// [`CosmologyMeta::age`] (§3), and this field is not used.
    pub time: f64,
    /// `Some` for comoving runs (then `Cosmological run` = 1, a from here); `None` writes
    /// `Cosmological run` = 0 and a = 1.
    pub cosmology: Option<CosmologyMeta>,
    /// Internal unit system; snapshots are written in it (`/Units` = `/InternalCodeUnits`, §4).
    pub units: UnitSystem,
    /// Adiabatic index γ (`HydroScheme/Adiabatic index`; enters the a-exponents).
    pub gamma: f64,
    /// Kernel name (`Schemes:kernel`), kernel γ_K = H/h in 3-D, resolution η and target
    /// neighbour number (4π/3)(γ_K η)³.
    pub kernel_name: String,
    pub kernel_gamma: f64,
    pub eta: f64,
    pub target_neighbours: f64,
    /// Hydrogen mass fraction X, for `Temperatures` (μ = 4/(1+3X) neutral, 4/(8−5(1−X)) ionised).
    pub h_mass_fraction: f64,
    pub sph: SphSchemeMeta,
    /// `None` for pure hydrodynamics (`MHD Flavour` = "No MHD").
    pub mhd: Option<MhdSchemeMeta>,
    /// `Section:key` → raw text, written to `/Parameters` (§7); `Config::flat`.
    /// `InitialConditions:periodic` and, in cosmological runs, the `Cosmology:` keys yt reads
    /// are set from `periodic` and `cosmology` so that they always agree with them.
    pub parameters: BTreeMap<String, String>,
    /// Parameters present in the file but not used (`/UnusedParameters`).
    pub unused_parameters: BTreeMap<String, String>,
    pub policy: Policy,
    /// `GravityScheme/Scheme`.
    pub gravity_scheme: String,
    pub code: CodeMeta,
    /// Extra gas datasets (diagnostics), in the gas particles' in-memory order.
    pub extra_gas_fields: Vec<Field>,
    /// Extra star datasets (`/PartType4`: birth times, initial masses, metallicities, …).
    pub extra_star_fields: Vec<Field>,
    /// Gas temperatures [internal temperature units] from the cooling model's ionisation
    /// state; `None` uses the neutral/ionised mean-molecular-weight rule.
    pub gas_temperatures: Option<Vec<f64>>,
    /// Top-level cells per axis for the sort and `/Cells`; `None` picks about 100 particles
    /// per cell (at most 64 per axis).
    pub top_level_cells: Option<[usize; 3]>,
    /// gzip level 0–9 (`Snapshots:compression`); 0 writes contiguous datasets.
    pub compression: u8,
    pub precision: Precision,
}

impl SnapshotMeta {
    /// A non-cosmological, pure-hydro description with SWIFT's defaults (cubic spline,
    /// η = 1.2348, γ = 5/3, X = 0.755); adjust the fields as needed.
    pub fn new(run_name: &str, box_size: [f64; 3], periodic: bool, time: f64, units: UnitSystem) -> Self {
        let kernel = KernelChoice::CubicSpline;
        let eta = 1.2348;
        Self {
            run_name: run_name.into(),
            box_size,
            periodic,
            time,
            cosmology: None,
            units,
            gamma: 5.0 / 3.0,
            kernel_name: kernel.name().into(),
            kernel_gamma: kernel.gamma3(),
            eta,
            target_neighbours: target_neighbours(kernel.gamma3(), eta),
            h_mass_fraction: 0.755,
            sph: SphSchemeMeta::default(),
            mhd: None,
            parameters: BTreeMap::new(),
            unused_parameters: BTreeMap::new(),
            policy: Policy { hydro: true, ..Policy::default() },
            gravity_scheme: "No gravity".into(),
            code: CodeMeta::default(),
            extra_gas_fields: Vec::new(),
            extra_star_fields: Vec::new(),
            gas_temperatures: None,
            top_level_cells: None,
            compression: 0,
            precision: Precision::Single,
        }
    }

    /// Fills everything that a parsed parameter file determines: run name, periodicity,
    /// units, SPH and MHD parameters, kernel, policies and `/Parameters` (= `cfg.flat`).
    /// `cosmology` and `extra_gas_fields` are left for the caller.
    pub fn from_config(cfg: &Config, box_size: [f64; 3], time: f64) -> Self {
        let mut m = Self::new(&cfg.meta.run_name, box_size, cfg.ics.periodic, time, cfg.units);
        m.gamma = cfg.sph.adiabatic_index;
        m.kernel_name = cfg.schemes.kernel.clone();
        m.kernel_gamma = KernelChoice::from_name(&cfg.schemes.kernel).map_or(0.0, |k| k.gamma3());
        m.eta = cfg.sph.resolution_eta;
        m.target_neighbours = target_neighbours(m.kernel_gamma, m.eta);
        m.h_mass_fraction = cfg.sph.h_mass_fraction;
        let s = &cfg.sph;
        m.sph = SphSchemeMeta {
            scheme: if cfg.schemes.hydro == "sphenix" { "SPHENIX (Borrow+ 2020)".into() } else { cfg.schemes.hydro.clone() },
            h_tolerance: s.h_tolerance,
            h_max: s.h_max,
            cfl: s.cfl_condition,
            max_ghost_iterations: s.max_ghost_iterations,
            max_volume_change: s.max_volume_change,
            viscosity_alpha: s.viscosity_alpha,
            viscosity_alpha_min: s.viscosity_alpha_min,
            viscosity_alpha_max: s.viscosity_alpha_max,
            viscosity_length: s.viscosity_length,
            viscosity_beta: s.viscosity_beta,
            diffusion_alpha: s.diffusion_alpha,
            diffusion_alpha_min: s.diffusion_alpha_min,
            diffusion_alpha_max: s.diffusion_alpha_max,
            diffusion_beta: s.diffusion_beta,
            minimal_temperature: s.minimal_temperature,
            initial_temperature: s.initial_temperature,
            h_ionization_temperature: s.h_ionization_temperature,
            ..SphSchemeMeta::default()
        };
        if cfg.schemes.mhd != "none" {
            let mhd = cfg.mhd.clone().unwrap_or_default();
            let mut mm = MhdSchemeMeta::from_config(&mhd, cfg.mu_0());
            if cfg.schemes.mhd == "vector-potential" {
                mm.scheme = VECTOR_POTENTIAL_SCHEME.into();
                mm.flavour = "Vector Potential (Stasyszyn & Elstner 2015), B = curl A with a Coulomb-gauge-driven gauge scalar, as SWIFT VPotential; direct-induction Maxwell stress and divB subtraction".into();
            } else if cfg.schemes.mhd != "direct-induction" {
                mm.scheme = cfg.schemes.mhd.clone();
            }
            m.mhd = Some(mm);
        }
        m.parameters = cfg.flat.clone();
        m.policy = Policy {
            hydro: cfg.schemes.hydro != "none",
            self_gravity: cfg.schemes.gravity != "none",
            cooling: cfg.schemes.cooling != "none",
            star_formation: cfg.schemes.star_formation != "none",
            stars: cfg.schemes.star_formation != "none",
            feedback: cfg.schemes.feedback != "none",
            time_step_limiter: cfg.time.limiter,
            ..Policy::default()
        };
        m.gravity_scheme = if cfg.schemes.gravity == "none" { "No gravity".into() } else { cfg.schemes.gravity.clone() };
        m
    }

    /// Scale factor of the snapshot (1 without cosmology).
    pub fn scale_factor(&self) -> f64 {
        self.cosmology.as_ref().map_or(1.0, |c| c.a)
    }

    /// a-exponent of `MagneticFluxDensities`: −1.5γ (SWIFT DirectInduction, §9.3).
    pub fn b_a_exponent(&self) -> f64 {
        -1.5 * self.gamma
    }
}

/// Target neighbour number (4π/3)(γ_K η)³ (swift-mhd-notes §2.3).
pub fn target_neighbours(kernel_gamma: f64, eta: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * (kernel_gamma * eta).powi(3)
}

/// Gas temperature in K from the *physical* specific internal energy in cgs (erg/g), with
/// SWIFT's no-cooling rule (`cooling/none`): T/μ = (γ−1) u m_H / k_B; μ = 4/(8−5(1−X)) above
/// the ionisation temperature, 4/(1+3X) below, and T = T_ion in the transition.
pub fn gas_temperature_cgs(u_phys_cgs: f64, gamma: f64, h_mass_fraction: f64, t_ion: f64) -> f64 {
    let x = h_mass_fraction;
    let mu_neutral = 4.0 / (1.0 + 3.0 * x);
    let mu_ionised = 4.0 / (8.0 - 5.0 * (1.0 - x));
    let t_over_mu = (gamma - 1.0) * u_phys_cgs * cgs::PROTON_MASS / cgs::BOLTZMANN_K;
    if t_over_mu > (t_ion + 1.0) / mu_ionised {
        t_over_mu * mu_ionised
    } else if t_over_mu < (t_ion - 1.0) / mu_neutral {
        t_over_mu * mu_neutral
    } else {
        t_ion
    }
}

// ---------------------------------------------------------------------------------------------
// writer
// ---------------------------------------------------------------------------------------------

/// Writes a snapshot that meets `shared/snapshot-format.md` (every MUST and SHOULD).
///
/// The file is written to a temporary name in the same directory and renamed to `path` once
/// complete (a crash never leaves a partial file under `path`). Particles of each type are
/// written sorted by top-level cell (§9.5, §10); `p` itself is not modified.
///
/// Errors name the file and the offending field: inconsistent particle array lengths,
/// invalid metadata (box, γ, a, units), extra fields of the wrong length or with a reserved
/// name, a missing output directory, or an HDF5 failure (with the object being written).
pub fn write_snapshot(path: &Path, p: &Particles, meta: &SnapshotMeta) -> Result<(), IoError> {
    validate(path, p, meta)?;
    let tmp = TempFile::new(path)?;
    let file = hdf5::File::create(&tmp.tmp).map_err(|e| IoError::Hdf5 {
        path: tmp.tmp.clone(),
        object: "/".into(),
        reason: e.to_string(),
        hint: "; check that the directory is writable and the disk is not full".into(),
    })?;
    set_cloexec(&file);
    write_all(path, &file, p, meta)?;
    file.close().map_err(h5(path, "/ (closing the file)"))?;
    tmp.commit()
}

fn check_len(path: &Path, what: &str, len: usize, n: usize) -> Result<(), IoError> {
    if len != n {
        return Err(IoError::input(path, what, format!("has {len} entries but there are {n} particles of this type (x has {n}); particle arrays must all have the same length")));
    }
    Ok(())
}

fn validate(path: &Path, p: &Particles, meta: &SnapshotMeta) -> Result<(), IoError> {
    let bad = |field: &str, problem: String| Err(IoError::input(path, field, problem));
    if !meta.box_size.iter().all(|l| l.is_finite() && *l > 0.0) {
        return bad("SnapshotMeta::box_size", format!("is {:?}; every side must be positive and finite", meta.box_size));
    }
    if !(meta.gamma > 1.0 && meta.gamma.is_finite()) {
        return bad("SnapshotMeta::gamma", format!("is {}; the adiabatic index must be > 1", meta.gamma));
    }
    let u = &meta.units;
    if ![u.mass, u.length, u.velocity, u.current, u.temperature].iter().all(|x| x.is_finite() && *x > 0.0) {
        return bad("SnapshotMeta::units", format!("is {u:?}; every unit must be positive and finite"));
    }
    if !meta.time.is_finite() && meta.cosmology.is_none() {
        return bad("SnapshotMeta::time", format!("is {}; it must be finite", meta.time));
    }
    if let Some(c) = &meta.cosmology {
        if !(c.a > 0.0 && c.a.is_finite()) {
            return bad("SnapshotMeta::cosmology.a", format!("is {}; the scale factor must be positive and finite", c.a));
        }
        if !(c.h > 0.0 && c.h.is_finite()) {
            return bad("SnapshotMeta::cosmology.h", format!("is {}; h must be positive (H0 = 100 h km/s/Mpc)", c.h));
        }
        let age = c.age(c.a, &meta.units);
        if !age.is_finite() {
            return bad("SnapshotMeta::cosmology", format!("{c:?} gives E(a)^2 <= 0 somewhere in (0, a]; check the Omega values"));
        }
    }
    let g = &p.gas;
    let n = g.x.len();
    check_len(path, "gas.id", g.id.len(), n)?;
    check_len(path, "gas.v", g.v.len(), n)?;
    check_len(path, "gas.mass", g.mass.len(), n)?;
    check_len(path, "gas.h", g.h.len(), n)?;
    check_len(path, "gas.u", g.u.len(), n)?;
    check_len(path, "gas.rho", g.rho.len(), n)?;
    if let Some(m) = &g.mhd {
        check_len(path, "gas.mhd.b_over_rho", m.b_over_rho.len(), n)?;
        check_len(path, "gas.mhd.psi_over_ch", m.psi_over_ch.len(), n)?;
        for (what, len) in [("gas.mhd.div_b", m.div_b.len()), ("gas.mhd.curl_b", m.curl_b.len()), ("gas.mhd.alpha_ar", m.alpha_ar.len())] {
            if len != 0 {
                check_len(path, what, len, n)?;
            }
        }
    }
    for (name, c) in [("dm", &p.dm), ("stars", &p.stars)] {
        let n = c.x.len();
        check_len(path, &format!("{name}.id"), c.id.len(), n)?;
        check_len(path, &format!("{name}.v_full"), c.v_full.len(), n)?;
        check_len(path, &format!("{name}.mass"), c.mass.len(), n)?;
    }
    for (i, f) in meta.extra_star_fields.iter().enumerate() {
        if f.data.len() != p.stars.x.len() {
            return bad(&format!("extra_star_fields[{i}] (`{}`)", f.name), format!("has {} values but there are {} star particles", f.data.len(), p.stars.x.len()));
        }
    }
    if let Some(t) = &meta.gas_temperatures {
        if t.len() != n {
            return bad("gas_temperatures", format!("has {} values but there are {n} gas particles", t.len()));
        }
    }
    let reserved = gas_dataset_names();
    let mut seen = std::collections::BTreeSet::new();
    for (i, f) in meta.extra_gas_fields.iter().enumerate() {
        let what = format!("extra_gas_fields[{i}] (`{}`)", f.name);
        if f.name.is_empty() || f.name.contains('/') || f.name.contains('.') || !f.name.is_ascii() {
            return bad(&what, "needs a non-empty ASCII dataset name without `/` or `.` (use SWIFT's CamelCase names, e.g. `R0`)".into());
        }
        if reserved.contains(&f.name.as_str()) {
            return bad(&what, "clashes with a standard gas dataset the writer produces itself; choose another name".into());
        }
        if !seen.insert(f.name.clone()) {
            return bad(&what, "appears twice in extra_gas_fields; dataset names must be unique".into());
        }
        if f.data.len() != n {
            return bad(&what, format!("has {} values but there are {n} gas particles", f.data.len()));
        }
        if !f.units.iter().all(|e| e.is_finite()) || !f.a_exponent.is_finite() {
            return bad(&what, "has non-finite unit or a-scale exponents".into());
        }
    }
    Ok(())
}

/// Every dataset name the writer may put into `/PartType0` itself.
fn gas_dataset_names() -> [&'static str; 15] {
    [
        "Coordinates",
        "Velocities",
        "Masses",
        "SmoothingLengths",
        "Densities",
        "InternalEnergies",
        "ParticleIDs",
        "Pressures",
        "Entropies",
        "Temperatures",
        "MagneticFluxDensities",
        "MagneticDivergences",
        "DednerScalarsOverCleaningSpeeds",
        "MagneticFluxCurl",
        "AlphaAR",
    ]
}

/// Top-level cell grid used to sort the particles and for `/Cells` (§10).
struct TopCells {
    cdim: [usize; 3],
    width: [f64; 3],
}

impl TopCells {
    fn new(meta: &SnapshotMeta, n_max: usize) -> Self {
        let l = meta.box_size;
        let cdim = match meta.top_level_cells {
            Some(c) => [c[0].clamp(1, 1024), c[1].clamp(1, 1024), c[2].clamp(1, 1024)],
            None => {
                // about 100 particles of the most numerous type per cell, cells roughly cubic
                let n_cells = (n_max as f64 / 100.0).max(1.0);
                let w = (l[0] * l[1] * l[2] / n_cells).cbrt();
                [0, 1, 2].map(|k| ((l[k] / w).round() as usize).clamp(1, 64))
            }
        };
        let width = [0, 1, 2].map(|k| l[k] / cdim[k] as f64);
        Self { cdim, width }
    }
    fn ncells(&self) -> usize {
        self.cdim[0] * self.cdim[1] * self.cdim[2]
    }
    /// Cell index `(i·cdim_y + j)·cdim_z + k` (§10); positions outside the box go to the edge cell.
    fn cell_of(&self, x: &[f64; 3]) -> usize {
        let ijk = [0, 1, 2].map(|k| {
            let f = (x[k] / self.width[k]).floor();
            if f.is_nan() || f < 0.0 {
                0
            } else {
                (f as usize).min(self.cdim[k] - 1)
            }
        });
        (ijk[0] * self.cdim[1] + ijk[1]) * self.cdim[2] + ijk[2]
    }
    fn centre(&self, c: usize) -> [f64; 3] {
        let k = c % self.cdim[2];
        let j = (c / self.cdim[2]) % self.cdim[1];
        let i = c / (self.cdim[1] * self.cdim[2]);
        [(i as f64 + 0.5) * self.width[0], (j as f64 + 0.5) * self.width[1], (k as f64 + 0.5) * self.width[2]]
    }
}

/// One particle type's output order: positions (wrapped), permutation and per-cell counts.
struct Sorted {
    ptype: usize,
    /// `order[i]` = in-memory index of the i-th particle written.
    order: Vec<usize>,
    /// Output positions, in output order.
    pos: Vec<[f64; 3]>,
    counts: Vec<i64>,
    offsets: Vec<i64>,
}

fn wrap(x: &Vec3, meta: &SnapshotMeta) -> [f64; 3] {
    let mut out = [x[0], x[1], x[2]];
    if meta.periodic {
        for k in 0..3 {
            let l = meta.box_size[k];
            // rem_euclid can round up to exactly L for tiny negative x; non-finite x stays
            // non-finite (and is reported by the dataset writer)
            let mut v = x[k].rem_euclid(l);
            if v >= l {
                v = 0.0;
            }
            out[k] = v;
        }
    }
    out
}

fn sort_type(ptype: usize, x: &[Vec3], cells: &TopCells, meta: &SnapshotMeta) -> Sorted {
    let wrapped: Vec<[f64; 3]> = x.iter().map(|p| wrap(p, meta)).collect();
    let cid: Vec<usize> = wrapped.iter().map(|p| cells.cell_of(p)).collect();
    let nc = cells.ncells();
    let mut counts = vec![0i64; nc];
    for &c in &cid {
        counts[c] += 1;
    }
    let mut offsets = vec![0i64; nc];
    for c in 1..nc {
        offsets[c] = offsets[c - 1] + counts[c - 1];
    }
    // counting sort: stable, O(N)
    let mut fill: Vec<usize> = offsets.iter().map(|&o| o as usize).collect();
    let mut order = vec![0usize; x.len()];
    for (i, &c) in cid.iter().enumerate() {
        order[fill[c]] = i;
        fill[c] += 1;
    }
    let pos = order.iter().map(|&i| wrapped[i]).collect();
    Sorted { ptype, order, pos, counts, offsets }
}

/// Description of one dataset's units (§9.1).
struct Spec<'a> {
    name: &'a str,
    units: [f64; 5],
    a_exp: f64,
    desc: &'a str,
    /// `Value stored as physical` (IDs).
    physical: bool,
}

const fn spec<'a>(name: &'a str, units: [f64; 5], a_exp: f64, desc: &'a str) -> Spec<'a> {
    Spec { name, units, a_exp, desc, physical: false }
}

/// SWIFT's "Expression for physical CGS units", e.g. `a U_L  [ cm ]` (SWIFT `units.c`).
fn unit_expression(e: &[f64; 5], a_exp: f64) -> String {
    if e.iter().all(|x| *x == 0.0) {
        return "[ - ] ".into();
    }
    let pow = |sym: &str, x: f64| -> String {
        if x == 1.0 {
            format!("{sym} ")
        } else if x.fract() == 0.0 {
            format!("{sym}^{} ", x as i64)
        } else {
            format!("{sym}^{x:.4} ")
        }
    };
    let mut s = if a_exp == 0.0 { " ".to_string() } else { pow("a", a_exp) };
    for (sym, x) in ["U_M", "U_L", "U_t", "U_I", "U_T"].iter().zip(e) {
        if *x != 0.0 {
            s += &pow(sym, *x);
        }
    }
    s += " [ ";
    for (sym, x) in ["g", "cm", "s", "A", "K"].iter().zip(e) {
        if *x != 0.0 {
            s += &pow(sym, *x);
        }
    }
    s + "]"
}

struct Ctx<'a> {
    path: &'a Path,
    meta: &'a SnapshotMeta,
    a: f64,
}

impl Ctx<'_> {
    /// The §9.1 attributes on a freshly written dataset.
    fn dataset_attrs(&self, ds: &hdf5::Dataset, s: &Spec, object: &str) -> Result<(), IoError> {
        let e = h5(self.path, object.to_string());
        let res: hdf5::Result<()> = (|| {
            for (sym, x) in ["M", "L", "t", "I", "T"].iter().zip(&s.units) {
                attr_num(ds, &format!("U_{sym} exponent"), &[*x as f32])?;
            }
            attr_num(ds, "h-scale exponent", &[0f32])?;
            attr_num(ds, "a-scale exponent", &[s.a_exp as f32])?;
            attr_str(ds, "Expression for physical CGS units", &unit_expression(&s.units, s.a_exp))?;
            attr_str(ds, "Lossy compression filter", "None")?;
            attr_num(ds, "Value stored as physical", &[s.physical as u8])?;
            attr_num(ds, "Property can be converted to comoving", &[(!s.physical) as u8])?;
            let fac = self.meta.units.conversion(s.units);
            attr_num(ds, "Conversion factor to CGS (not including cosmological corrections)", &[fac])?;
            attr_num(ds, "Conversion factor to physical CGS (including cosmological corrections)", &[fac * self.a.powf(s.a_exp)])?;
            attr_str(ds, "Description", s.desc)?;
            Ok(())
        })();
        res.map_err(e)
    }

    /// Writes a float dataset (`ncomp` = 1 or 3) with its attributes. Precision per
    /// [`Precision`]; `force_f64` for coordinates.
    fn float_ds(&self, g: &Group, gname: &str, s: &Spec, data: &[f64], ncomp: usize, force_f64: bool) -> Result<(), IoError> {
        let object = format!("/{gname}/{}", s.name);
        let as_f64 = force_f64 || self.meta.precision == Precision::Double || !fits_f32(data);
        if as_f64 && !force_f64 && self.meta.precision == Precision::Single {
            tracing::debug!("{object}: values outside the f32 range, written as f64");
        }
        if let Some(i) = data.iter().position(|x| !x.is_finite()) {
            tracing::warn!("{}: {object} has a non-finite value at output row {} (the contract checker will FAIL this file)", self.path.display(), i / ncomp);
        }
        let ds = if as_f64 {
            write_dataset(g, s.name, data, ncomp, self.meta.compression)
        } else {
            let v: Vec<f32> = data.iter().map(|&x| x as f32).collect();
            write_dataset(g, s.name, &v, ncomp, self.meta.compression)
        }
        .map_err(h5(self.path, object.clone()))?;
        self.dataset_attrs(&ds, s, &object)
    }

    fn id_ds(&self, g: &Group, gname: &str, ids: &[u64]) -> Result<(), IoError> {
        let object = format!("/{gname}/ParticleIDs");
        let ds = write_dataset(g, "ParticleIDs", ids, 1, self.meta.compression).map_err(h5(self.path, object.clone()))?;
        let s = Spec { physical: true, ..spec("ParticleIDs", dims::NONE, 0.0, "Unique IDs of the particles") };
        self.dataset_attrs(&ds, &s, &object)
    }
}

/// True if every finite non-zero value lies within f32's normal range.
fn fits_f32(v: &[f64]) -> bool {
    v.iter().all(|&x| !x.is_finite() || x == 0.0 || (x.abs() <= f32::MAX as f64 && x.abs() >= f32::MIN_POSITIVE as f64))
}

fn gather(v: &[f64], order: &[usize]) -> Vec<f64> {
    order.iter().map(|&i| v[i]).collect()
}

fn gather3(v: &[Vec3], order: &[usize], scale: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(3 * order.len());
    for &i in order {
        out.extend_from_slice(&[v[i][0] * scale, v[i][1] * scale, v[i][2] * scale]);
    }
    out
}

fn flat3(v: &[[f64; 3]]) -> Vec<f64> {
    v.iter().flat_map(|p| p.iter().copied()).collect()
}

fn write_all(path: &Path, file: &hdf5::File, p: &Particles, meta: &SnapshotMeta) -> Result<(), IoError> {
    let a = meta.scale_factor();
    let ctx = Ctx { path, meta, a };
    let n_gas = p.gas.x.len();
    let (n_dm, n_stars) = (p.dm.x.len(), p.stars.x.len());
    let mut numpart = [0i64; N_TYPES];
    numpart[0] = n_gas as i64;
    numpart[1] = n_dm as i64;
    numpart[4] = n_stars as i64;
    // §2: a group for every type present or possible (CanHaveTypes)
    let mut can_have = [0i32; N_TYPES];
    can_have[0] = (n_gas > 0 || meta.policy.hydro) as i32;
    can_have[1] = (n_dm > 0) as i32;
    can_have[4] = (n_stars > 0 || meta.policy.stars || meta.policy.star_formation) as i32;

    let cells = TopCells::new(meta, n_gas.max(n_dm).max(n_stars));
    let mut sorted = Vec::new();
    if can_have[0] == 1 {
        sorted.push(sort_type(0, &p.gas.x, &cells, meta));
    }
    if can_have[1] == 1 {
        sorted.push(sort_type(1, &p.dm.x, &cells, meta));
    }
    if can_have[4] == 1 {
        sorted.push(sort_type(4, &p.stars.x, &cells, meta));
    }

    write_header(&ctx, file, &numpart, &can_have, p)?;
    write_units(&ctx, file)?;
    write_cosmology(&ctx, file)?;
    write_policy(&ctx, file)?;
    write_parameters(&ctx, file)?;
    write_code(&ctx, file)?;
    write_schemes(&ctx, file)?;
    write_cells(&ctx, file, &cells, &sorted)?;
    for s in &sorted {
        match s.ptype {
            0 => write_gas(&ctx, file, p, s)?,
            1 => write_collisionless(&ctx, file, &p.dm, s, "PartType1")?,
            _ => write_collisionless(&ctx, file, &p.stars, s, "PartType4")?,
        }
    }
    // convenience aliases, as SWIFT writes them (§2, MAY)
    for (s, alias) in sorted.iter().map(|s| (s.ptype, ["GasParticles", "DMParticles", "", "", "StarsParticles", "", ""][s.ptype])) {
        file.link_soft(&format!("/PartType{s}"), alias).map_err(h5(path, format!("/{alias}")))?;
    }
    Ok(())
}

fn group(ctx: &Ctx, parent: &Group, name: &str) -> Result<Group, IoError> {
    parent.create_group(name).map_err(h5(ctx.path, format!("/{name}")))
}

fn write_header(ctx: &Ctx, file: &hdf5::File, numpart: &[i64; N_TYPES], can_have: &[i32; N_TYPES], p: &Particles) -> Result<(), IoError> {
    let meta = ctx.meta;
    let hdr = group(ctx, file, "Header")?;
    let (a, z) = match &meta.cosmology {
        Some(c) => (c.a, c.redshift()),
        None => (1.0, 0.0),
    };
    let time = match &meta.cosmology {
        Some(c) => c.age(c.a, &meta.units),
        None => meta.time,
    };
    let mean = |m: &[f64]| if m.is_empty() { 0.0 } else { m.iter().sum::<f64>() / m.len() as f64 };
    let mut init_mass = [0f64; N_TYPES];
    init_mass[0] = mean(&p.gas.mass);
    init_mass[1] = mean(&p.dm.mass);
    init_mass[4] = mean(&p.stars.mass);
    let low: Vec<u32> = numpart.iter().map(|&n| (n as u64 & 0xFFFF_FFFF) as u32).collect();
    let high: Vec<u32> = numpart.iter().map(|&n| ((n as u64) >> 32) as u32).collect();
    let res: hdf5::Result<()> = (|| {
        attr_num(&hdr, "BoxSize", &meta.box_size)?;
        attr_num(&hdr, "NumPart_ThisFile", numpart)?;
        attr_num(&hdr, "NumPart_Total", &low)?;
        attr_num(&hdr, "NumPart_Total_HighWord", &high)?;
        attr_num(&hdr, "TotalNumberOfParticles", numpart)?;
        attr_num(&hdr, "CanHaveTypes", can_have)?;
        attr_num(&hdr, "Scale-factor", &[a])?;
        attr_num(&hdr, "Redshift", &[z])?;
        attr_num(&hdr, "Time", &[time])?;
        attr_num(&hdr, "Dimension", &[3i32])?;
        attr_num(&hdr, "NumFilesPerSnapshot", &[1i32])?;
        attr_num(&hdr, "ThisFile", &[0i32])?;
        attr_num(&hdr, "Virtual", &[0i32])?;
        attr_num(&hdr, "NumPartTypes", &[N_TYPES as i32])?;
        attr_num(&hdr, "MassTable", &[0f64; N_TYPES])?;
        attr_num(&hdr, "InitialMassTable", &init_mass)?;
        attr_num(&hdr, "Flag_Entropy_ICs", &[0u32; N_TYPES])?;
        attr_str(&hdr, "Code", "SWIFT")?;
        attr_str(&hdr, "OutputType", "FullVolume")?;
        attr_str(&hdr, "RunName", &meta.run_name)?;
        attr_str(&hdr, "System", &hostname())?;
        attr_str(&hdr, "SelectOutput", "Default")?;
        attr_str(&hdr, "SnapshotDate", &utc_date_string(std::time::SystemTime::now()))?;
        let names: Vec<FixedAscii<128>> = PART_TYPE_NAMES.iter().filter_map(|n| FixedAscii::<128>::from_ascii(n.as_bytes()).ok()).collect();
        write_dataset(&hdr, "PartTypeNames", &names, 1, 0)?;
        Ok(())
    })();
    res.map_err(h5(ctx.path, "/Header"))
}

fn write_units(ctx: &Ctx, file: &hdf5::File) -> Result<(), IoError> {
    let u = &ctx.meta.units;
    for name in ["Units", "InternalCodeUnits"] {
        let g = group(ctx, file, name)?;
        // exactly these five attributes (§4): swiftsimio fails on any other
        let res: hdf5::Result<()> = (|| {
            attr_num(&g, "Unit mass in cgs (U_M)", &[u.mass])?;
            attr_num(&g, "Unit length in cgs (U_L)", &[u.length])?;
            attr_num(&g, "Unit time in cgs (U_t)", &[u.time()])?;
            attr_num(&g, "Unit current in cgs (U_I)", &[u.current])?;
            attr_num(&g, "Unit temperature in cgs (U_T)", &[u.temperature])?;
            Ok(())
        })();
        res.map_err(h5(ctx.path, format!("/{name}")))?;
    }
    Ok(())
}

fn write_cosmology(ctx: &Ctx, file: &hdf5::File) -> Result<(), IoError> {
    let g = group(ctx, file, "Cosmology")?;
    let u = &ctx.meta.units;
    let mut f: Vec<(&str, f64)> = Vec::new();
    let run: i32 = match &ctx.meta.cosmology {
        Some(c) => {
            let h0 = c.h0_internal(u);
            let e = c.e_of_a(c.a);
            let rho_crit0 = 3.0 * h0 * h0 / (8.0 * std::f64::consts::PI * u.newton_g());
            let age = c.age(c.a, u);
            let age_end = c.age(c.a_end, u);
            f.extend([
                ("a_beg", c.a_begin),
                ("a_end", c.a_end),
                ("time_beg [internal units]", c.age(c.a_begin, u)),
                ("time_end [internal units]", age_end),
                ("Universe age [internal units]", age),
                ("Lookback time [internal units]", c.age(1.0, u) - age),
                ("h", c.h),
                ("H0 [internal units]", h0),
                ("H [internal units]", h0 * e),
                ("Hubble time [internal units]", 1.0 / h0),
                ("Omega_m", c.omega_m()),
                ("Omega_r", c.omega_r),
                ("Omega_b", c.omega_b),
                ("Omega_k", c.omega_k()),
                ("Omega_lambda", c.omega_lambda),
                ("Omega_cdm", c.omega_cdm),
                ("Omega_g", c.omega_r),
                ("w_0", c.w_0),
                ("w_a", c.w_a),
                ("w", c.w(c.a)),
                ("Redshift", c.redshift()),
                ("Scale-factor", c.a),
                ("Critical density [internal units]", rho_crit0 * e * e),
                ("Critical density at redshift zero [internal units]", rho_crit0),
                ("Mean matter density [internal units]", c.omega_m() * rho_crit0),
                ("Mean baryonic density [internal units]", c.omega_b * rho_crit0),
            ]);
            1
        }
        None => {
            // SWIFT's cosmology_init_no_cosmo values: a = 1, no expansion
            f.extend([
                ("a_beg", 1.0),
                ("a_end", 1.0),
                ("time_beg [internal units]", 0.0),
                ("time_end [internal units]", 0.0),
                ("Universe age [internal units]", 0.0),
                ("Lookback time [internal units]", 0.0),
                ("h", 1.0),
                ("H0 [internal units]", 0.0),
                ("H [internal units]", 0.0),
                ("Hubble time [internal units]", 0.0),
                ("Omega_m", 0.0),
                ("Omega_r", 0.0),
                ("Omega_b", 0.0),
                ("Omega_k", 0.0),
                ("Omega_lambda", 0.0),
                ("Omega_cdm", 0.0),
                ("Omega_g", 0.0),
                ("w_0", -1.0),
                ("w_a", 0.0),
                ("w", -1.0),
                ("Redshift", 0.0),
                ("Scale-factor", 1.0),
                ("Critical density [internal units]", 0.0),
                ("Critical density at redshift zero [internal units]", 0.0),
                ("Mean matter density [internal units]", 0.0),
                ("Mean baryonic density [internal units]", 0.0),
            ]);
            0
        }
    };
    // no neutrinos, no separate ultra-relativistic species: N_eff = N_ur = 0 (both or
    // neither, §5), T_CMB_0 = 0 (swiftsimio then derives it from Omega_r)
    f.extend([
        ("Omega_nu", 0.0),
        ("Omega_nu_0", 0.0),
        ("Omega_ur", 0.0),
        ("N_eff", 0.0),
        ("N_ur", 0.0),
        ("deg_nu_tot", 0.0),
        ("T_nu_0 [internal units]", 0.0),
        ("T_nu_0 [eV]", 0.0),
        ("T_CMB_0 [internal units]", 0.0),
        ("T_CMB_0 [K]", 0.0),
    ]);
    let res: hdf5::Result<()> = (|| {
        attr_num(&g, "Cosmological run", &[run])?;
        attr_num(&g, "N_nu", &[0i32])?;
        for (k, v) in &f {
            attr_num(&g, k, &[*v])?;
        }
        Ok(())
    })();
    res.map_err(h5(ctx.path, "/Cosmology"))
}

fn write_policy(ctx: &Ctx, file: &hdf5::File) -> Result<(), IoError> {
    let g = group(ctx, file, "Policy")?;
    let p = &ctx.meta.policy;
    let on = |name: &str| -> bool {
        match name {
            "hydro" => p.hydro,
            "self gravity" => p.self_gravity,
            "external gravity" => p.external_gravity,
            "cosmological integration" => ctx.meta.cosmology.is_some(),
            "cooling" => p.cooling,
            "stars" => p.stars,
            "star formation" => p.star_formation,
            "feedback" => p.feedback,
            "black holes" => p.black_holes,
            "fof search" => p.fof_search,
            "time-step limiter" => p.time_step_limiter,
            "time-step sync" => p.time_step_sync,
            _ => false,
        }
    };
    let res: hdf5::Result<()> = POLICY_NAMES.iter().try_for_each(|n| attr_num(&g, n, &[on(n) as i32]));
    res.map_err(h5(ctx.path, "/Policy"))
}

/// A number with at most six decimals, trailing zeros removed (`-2.5`).
fn short(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// Text of a number that Python's `float()` parses back to the same value.
fn num_text(x: f64) -> String {
    format!("{x:?}")
}

/// The `/Parameters` map with the keys yt needs forced to agree with the metadata (§7).
fn effective_parameters(meta: &SnapshotMeta) -> BTreeMap<String, String> {
    let mut prm = meta.parameters.clone();
    let force = |prm: &mut BTreeMap<String, String>, key: &str, value: String, numeric: Option<f64>| {
        match prm.get(key) {
            Some(old) => {
                let agrees = match (numeric, old.trim().parse::<f64>()) {
                    (Some(v), Ok(o)) => (o - v).abs() <= 1e-9 * v.abs().max(1.0),
                    _ => old.trim() == value,
                };
                if !agrees {
                    tracing::warn!("/Parameters `{key}` = `{old}` disagrees with the run's value {value}; writing {value}");
                    prm.insert(key.to_string(), value);
                }
            }
            None => {
                prm.insert(key.to_string(), value);
            }
        }
    };
    force(&mut prm, "InitialConditions:periodic", if meta.periodic { "1" } else { "0" }.into(), Some(meta.periodic as i32 as f64));
    if let Some(c) = &meta.cosmology {
        for (k, v) in [
            ("Cosmology:h", c.h),
            ("Cosmology:Omega_cdm", c.omega_cdm),
            ("Cosmology:Omega_b", c.omega_b),
            ("Cosmology:Omega_lambda", c.omega_lambda),
            ("Cosmology:a_begin", c.a_begin),
            ("Cosmology:a_end", c.a_end),
        ] {
            force(&mut prm, k, num_text(v), Some(v));
        }
        // a legacy Omega_m entry would be read by yt instead of Omega_cdm: keep it consistent
        if prm.contains_key("Cosmology:Omega_m") {
            force(&mut prm, "Cosmology:Omega_m", num_text(c.omega_m()), Some(c.omega_m()));
        }
    }
    if !prm.contains_key("MetaData:run_name") {
        prm.insert("MetaData:run_name".into(), meta.run_name.clone());
    }
    prm
}

fn write_parameters(ctx: &Ctx, file: &hdf5::File) -> Result<(), IoError> {
    for (gname, map) in [("Parameters", effective_parameters(ctx.meta)), ("UnusedParameters", ctx.meta.unused_parameters.clone())] {
        let g = group(ctx, file, gname)?;
        for (k, v) in &map {
            let (key, _) = to_ascii(k);
            let key = String::from_utf8_lossy(&key).into_owned();
            if key.is_empty() {
                continue;
            }
            attr_str(&g, &key, v).map_err(h5(ctx.path, format!("/{gname}:{key}")))?;
        }
    }
    Ok(())
}

fn write_code(ctx: &Ctx, file: &hdf5::File) -> Result<(), IoError> {
    let g = group(ctx, file, "Code")?;
    let c = &ctx.meta.code;
    let (maj, min, rel) = hdf5::library_version();
    let entries = [
        ("Code", "SWIFT".to_string()),
        ("Code Version", c.version.clone()),
        ("Git Branch", c.git_branch.clone()),
        ("Git Revision", c.git_revision.clone()),
        ("Git Date", c.git_date.clone()),
        ("Compiler Name", "rustc".into()),
        ("Compiler Version", c.compiler_version.clone()),
        ("MPI library", "Non-MPI version".into()),
        ("HDF5 library version", format!("{maj}.{min}.{rel}")),
        ("FFTW library version", "n/a".into()),
        ("GSL library version", "n/a".into()),
    ];
    let res: hdf5::Result<()> = entries.iter().try_for_each(|(k, v)| attr_str(&g, k, v));
    res.map_err(h5(ctx.path, "/Code"))
}

fn write_schemes(ctx: &Ctx, file: &hdf5::File) -> Result<(), IoError> {
    let m = ctx.meta;
    let s = &m.sph;
    let hs = group(ctx, file, "HydroScheme")?;
    let f32c = |x: f64| x.clamp(-(f32::MAX as f64), f32::MAX as f64) as f32;
    let res: hdf5::Result<()> = (|| {
        attr_num(&hs, "Adiabatic index", &[m.gamma as f32])?;
        attr_num(&hs, "Dimension", &[3i32])?;
        attr_str(&hs, "Equation of state", "Ideal gas")?;
        attr_str(&hs, "Scheme", &s.scheme)?;
        attr_str(&hs, "Kernel function", &m.kernel_name)?;
        attr_num(&hs, "Kernel target N_ngb", &[m.target_neighbours as f32])?;
        attr_num(&hs, "Kernel delta N_ngb", &[s.delta_neighbours as f32])?;
        attr_num(&hs, "Kernel eta", &[m.eta as f32])?;
        attr_num(&hs, "Kernel gamma", &[m.kernel_gamma as f32])?;
        attr_str(&hs, "Neighbour number definition", "unweighted")?;
        attr_num(&hs, "Smoothing length tolerance", &[s.h_tolerance as f32])?;
        attr_num(&hs, "Maximal smoothing length [internal units]", &[f32c(s.h_max)])?;
        attr_num(&hs, "CFL parameter", &[s.cfl as f32])?;
        attr_num(&hs, "Volume log(max(delta h))", &[s.max_volume_change.powf(1.0 / 3.0).ln() as f32])?;
        attr_num(&hs, "Volume max change time-step", &[s.max_volume_change as f32])?;
        attr_num(&hs, "Max ghost iterations", &[s.max_ghost_iterations.min(i32::MAX as u32) as i32])?;
        attr_num(&hs, "Minimal temperature", &[s.minimal_temperature as f32])?;
        attr_num(&hs, "Initial temperature", &[s.initial_temperature.unwrap_or(0.0) as f32])?;
        attr_num(&hs, "Hydrogen mass fraction", &[m.h_mass_fraction as f32])?;
        attr_num(&hs, "Hydrogen ionization transition temperature", &[s.h_ionization_temperature as f32])?;
        attr_str(&hs, "Viscosity Model", &s.viscosity_model)?;
        attr_num(&hs, "Alpha viscosity", &[s.viscosity_alpha as f32])?;
        attr_num(&hs, "Alpha viscosity (max)", &[s.viscosity_alpha_max as f32])?;
        attr_num(&hs, "Alpha viscosity (min)", &[s.viscosity_alpha_min as f32])?;
        attr_num(&hs, "Viscosity decay length [internal units]", &[s.viscosity_length as f32])?;
        attr_num(&hs, "Beta viscosity", &[s.viscosity_beta as f32])?;
        attr_str(&hs, "Thermal Conductivity Model", &s.conductivity_model)?;
        attr_num(&hs, "Diffusion alpha", &[s.diffusion_alpha as f32])?;
        attr_num(&hs, "Diffusion alpha (max)", &[s.diffusion_alpha_max as f32])?;
        attr_num(&hs, "Diffusion alpha (min)", &[s.diffusion_alpha_min as f32])?;
        attr_num(&hs, "Diffusion beta", &[s.diffusion_beta as f32])?;
        match &m.mhd {
            Some(mh) => {
                let g = m.gamma;
                let flavour = format!(
                    "{}. Snapshot convention: MagneticFluxDensities = comoving B_c = (B/rho)_c * rho_c, \
                     B_phys = a^(-3 gamma/2) B_c, a-scale exponent -1.5*gamma = {}; MagneticDivergences, \
                     MagneticFluxCurl and DednerScalarsOverCleaningSpeeds a-scale exponent -1.5*gamma-1 = {}; \
                     units M t^-2 I^-1 (current is a base unit)",
                    mh.flavour.trim_end_matches('.'),
                    short(-1.5 * g),
                    short(-1.5 * g - 1.0)
                );
                attr_str(&hs, "MHD Scheme", &mh.scheme)?;
                attr_str(&hs, "MHD Flavour", &flavour)?;
                attr_num(&hs, "MHD Tensile Instability Correction Prefactor", &[mh.monopole_subtraction as f32])?;
                attr_num(&hs, "Artificial Diffusion Constant", &[mh.artificial_diffusion as f32])?;
                attr_num(&hs, "Dedner Hyperbolic Constant", &[mh.hyperbolic_dedner as f32])?;
                attr_num(&hs, "Dedner Hyperbolic div(v) Constant", &[mh.hyperbolic_dedner_divv as f32])?;
                attr_num(&hs, "Dedner Parabolic Constant", &[mh.parabolic_dedner as f32])?;
                attr_num(&hs, "Resistive Eta", &[mh.resistive_eta as f32])?;
                let opt = |x: Option<f64>| f32c(x.unwrap_or(f64::MAX));
                attr_num(&hs, "Maximal per time-step relative change in co-moving B over rho", &[opt(mh.max_rel_change_b_over_rho)])?;
                attr_num(&hs, "Maximal per time-step relative change in co-moving psi over ch", &[opt(mh.max_rel_change_psi_over_ch)])?;
                attr_num(&hs, "Threshold of application of relative change in psi constraint", &[opt(mh.r_epsi_to_eb)])?;
                attr_num(&hs, "Vacuum permeability [internal units]", &[mh.mu_0])?;
            }
            None => {
                attr_str(&hs, "MHD Scheme", "No MHD scheme")?;
                attr_str(&hs, "MHD Flavour", "No MHD")?;
            }
        }
        Ok(())
    })();
    res.map_err(h5(ctx.path, "/HydroScheme"))?;
    let sg = group(ctx, file, "SubgridScheme")?;
    sg.create_group("NamedColumns").map_err(h5(ctx.path, "/SubgridScheme/NamedColumns"))?;
    let gs = group(ctx, file, "GravityScheme")?;
    attr_str(&gs, "Scheme", &m.gravity_scheme).map_err(h5(ctx.path, "/GravityScheme"))?;
    Ok(())
}

fn write_cells(ctx: &Ctx, file: &hdf5::File, cells: &TopCells, sorted: &[Sorted]) -> Result<(), IoError> {
    let nc = cells.ncells();
    let g = group(ctx, file, "Cells")?;
    let e = |o: &str| h5(ctx.path, format!("/Cells/{o}"));
    let md = g.create_group("Meta-data").map_err(e("Meta-data"))?;
    let res: hdf5::Result<()> = (|| {
        attr_num(&md, "nr_cells", &[nc as i32])?;
        attr_num(&md, "size", &cells.width)?;
        attr_num(&md, "dimension", &cells.cdim.map(|c| c as i32))?;
        Ok(())
    })();
    res.map_err(e("Meta-data"))?;
    let centres: Vec<[f64; 3]> = (0..nc).map(|c| cells.centre(c)).collect();
    write_dataset(&g, "Centres", &flat3(&centres), 3, 0).map_err(e("Centres"))?;
    let subs: Vec<Group> = ["Counts", "OffsetsInFile", "Files", "MinPositions", "MaxPositions"]
        .iter()
        .map(|n| g.create_group(n).map_err(e(n)))
        .collect::<Result<_, _>>()?;
    for s in sorted {
        let name = format!("PartType{}", s.ptype);
        let mut minp = Vec::with_capacity(3 * nc);
        let mut maxp = Vec::with_capacity(3 * nc);
        for c in 0..nc {
            let (o, n) = (s.offsets[c] as usize, s.counts[c] as usize);
            let cen = centres[c];
            let (mut lo, mut hi) = if n == 0 {
                ([0, 1, 2].map(|k| cen[k] - 0.5 * cells.width[k]), [0, 1, 2].map(|k| cen[k] + 0.5 * cells.width[k]))
            } else {
                ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3])
            };
            for p in &s.pos[o..o + n] {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            minp.extend_from_slice(&lo);
            maxp.extend_from_slice(&hi);
        }
        let res: hdf5::Result<()> = (|| {
            write_dataset(&subs[0], &name, &s.counts, 1, 0)?;
            write_dataset(&subs[1], &name, &s.offsets, 1, 0)?;
            write_dataset(&subs[2], &name, &vec![0i32; nc], 1, 0)?;
            write_dataset(&subs[3], &name, &minp, 3, 0)?;
            write_dataset(&subs[4], &name, &maxp, 3, 0)?;
            Ok(())
        })();
        res.map_err(e(&format!("*/{name}")))?;
    }
    Ok(())
}

fn type_group(ctx: &Ctx, file: &hdf5::File, gname: &str, n: usize, nfields: usize) -> Result<Group, IoError> {
    let g = group(ctx, file, gname)?;
    let res: hdf5::Result<()> = (|| {
        attr_num(&g, "NumberOfParticles", &[n as i64])?;
        attr_num(&g, "TotalNumberOfParticles", &[n as i64])?;
        attr_num(&g, "NumberOfFields", &[nfields as i32])?;
        Ok(())
    })();
    res.map_err(h5(ctx.path, format!("/{gname}")))?;
    Ok(g)
}

fn write_gas(ctx: &Ctx, file: &hdf5::File, p: &Particles, s: &Sorted) -> Result<(), IoError> {
    let meta = ctx.meta;
    let gas = &p.gas;
    let o = &s.order;
    let (a, gamma) = (ctx.a, meta.gamma);
    let mhd = gas.mhd.as_ref();
    let vp = meta.mhd.as_ref().is_some_and(|mh| mh.scheme == VECTOR_POTENTIAL_SCHEME) && mhd.is_some_and(|m| m.a_vec.len() >= gas.len());
    let n_mhd = mhd.map_or(0, |m| 2 + vp as usize + (!m.div_b.is_empty()) as usize + (!m.curl_b.is_empty()) as usize + (!m.alpha_ar.is_empty()) as usize);
    let g = type_group(ctx, file, "PartType0", o.len(), 10 + n_mhd + meta.extra_gas_fields.len())?;
    let gn = "PartType0";

    let rho = gather(&gas.rho, o);
    let u = gather(&gas.u, o);
    ctx.float_ds(&g, gn, &spec("Coordinates", dims::LENGTH, 1.0, "Co-moving positions of the particles"), &flat3(&s.pos), 3, true)?;
    ctx.float_ds(
        &g,
        gn,
        &spec("Velocities", dims::VELOCITY, 0.0, "Peculiar velocities of the particles. This is a * dx/dt where x is the co-moving position of the particles."),
        &gather3(&gas.v, o, 1.0 / a),
        3,
        false,
    )?;
    ctx.float_ds(&g, gn, &spec("Masses", dims::MASS, 0.0, "Masses of the particles"), &gather(&gas.mass, o), 1, false)?;
    ctx.float_ds(&g, gn, &spec("SmoothingLengths", dims::LENGTH, 1.0, "Co-moving smoothing lengths (FWHM of the kernel) of the particles"), &gather(&gas.h, o), 1, false)?;
    ctx.float_ds(&g, gn, &spec("Densities", dims::DENSITY, -3.0, "Co-moving mass densities of the particles"), &rho, 1, false)?;
    ctx.float_ds(
        &g,
        gn,
        &spec("InternalEnergies", dims::ENERGY_PER_MASS, -3.0 * (gamma - 1.0), "Co-moving thermal energies per unit mass of the particles"),
        &u,
        1,
        false,
    )?;
    ctx.id_ds(&g, gn, &o.iter().map(|&i| gas.id[i]).collect::<Vec<_>>())?;
    // ideal gas, comoving: P_c = (γ−1) ρ_c u_c, A = P_c/ρ_c^γ (SWIFT hydro_get_comoving_pressure/entropy)
    let pressure: Vec<f64> = rho.iter().zip(&u).map(|(r, u)| (gamma - 1.0) * r * u).collect();
    let entropy: Vec<f64> = pressure.iter().zip(&rho).map(|(p, r)| p / r.powf(gamma)).collect();
    ctx.float_ds(&g, gn, &spec("Pressures", dims::PRESSURE, -3.0 * gamma, "Co-moving pressures of the particles"), &pressure, 1, false)?;
    ctx.float_ds(
        &g,
        gn,
        &spec("Entropies", [1.0 - gamma, 3.0 * gamma - 1.0, -2.0, 0.0, 0.0], 0.0, "Co-moving entropies per unit mass of the particles"),
        &entropy,
        1,
        false,
    )?;
    let u_cgs = meta.units.conversion(dims::ENERGY_PER_MASS);
    let a_u = a.powf(-3.0 * (gamma - 1.0));
    let temp: Vec<f64> = match &meta.gas_temperatures {
        Some(t) => gather(t, o),
        None => u.iter().map(|&uc| gas_temperature_cgs(uc * a_u * u_cgs, gamma, meta.h_mass_fraction, meta.sph.h_ionization_temperature) / meta.units.temperature).collect(),
    };
    ctx.float_ds(&g, gn, &spec("Temperatures", dims::TEMPERATURE, 0.0, "Temperatures of the gas particles"), &temp, 1, false)?;

    if let Some(m) = mhd {
        // SWIFT DirectInduction (swift-mhd-notes §1.8): B = (B/ρ) ρ with a^(-1.5γ); ∇·B, ∇×B and
        // ψ/c_h with a^(-1.5γ-1)
        let ab = meta.b_a_exponent();
        let b: Vec<f64> = o.iter().flat_map(|&i| { let b = m.b_over_rho[i] * gas.rho[i]; [b[0], b[1], b[2]] }).collect();
        ctx.float_ds(&g, gn, &spec("MagneticFluxDensities", dims::MAGNETIC_FIELD, ab, "Co-moving magnetic flux densities of the particles"), &b, 3, false)?;
        if vp {
            // Vector-potential scheme (swift-mhd-notes §1.10): comoving A_c = a^{3γ/2−1} A_phys
            // (a-exponent 1 − 1.5γ, units B·L) and the gauge scalar G (dA/dτ ∋ −a²∇G, so
            // G_c = a^{3γ/2−2} φ_phys: a-exponent 2 − 1.5γ, units B·L²/t).
            ctx.float_ds(
                &g,
                gn,
                &spec("MagneticVectorPotentials", [1.0, 1.0, -2.0, -1.0, 0.0], ab + 1.0, "Co-moving magnetic vector potentials of the particles"),
                &gather3(&m.a_vec, o, 1.0),
                3,
                false,
            )?;
            ctx.float_ds(
                &g,
                gn,
                &spec("VectorPotentialScalarGauges", [1.0, 2.0, -3.0, -1.0, 0.0], ab + 2.0, "Co-moving gauge scalars of the vector potential of the particles"),
                &gather(&m.psi_over_ch, o),
                1,
                false,
            )?;
        } else {
            ctx.float_ds(
                &g,
                gn,
                &spec("DednerScalarsOverCleaningSpeeds", dims::MAGNETIC_FIELD, ab - 1.0, "Dedner scalars over cleaning speeds of the particles"),
                &gather(&m.psi_over_ch, o),
                1,
                false,
            )?;
        }
        if !m.div_b.is_empty() {
            ctx.float_ds(&g, gn, &spec("MagneticDivergences", dims::MAGNETIC_DIVERGENCE, ab - 1.0, "Co-moving divergences of the magnetic flux density of the particles"), &gather(&m.div_b, o), 1, false)?;
        }
        if !m.curl_b.is_empty() {
            ctx.float_ds(&g, gn, &spec("MagneticFluxCurl", dims::MAGNETIC_DIVERGENCE, ab - 1.0, "Co-moving curls of the magnetic flux density of the particles"), &gather3(&m.curl_b, o, 1.0), 3, false)?;
        }
        if !m.alpha_ar.is_empty() {
            // dimensionless: a-exponent 0 (SWIFT writes 1 here, which is a typo, swift-mhd-notes §1.8)
            ctx.float_ds(&g, gn, &spec("AlphaAR", dims::NONE, 0.0, "Artificial resistivity switches of the particles"), &gather(&m.alpha_ar, o), 1, false)?;
        }
    }
    for f in &meta.extra_gas_fields {
        let sp = Spec { name: &f.name, units: f.units, a_exp: f.a_exponent, desc: &f.description, physical: false };
        match &f.data {
            FieldData::Scalar(v) => ctx.float_ds(&g, gn, &sp, &gather(v, o), 1, false)?,
            FieldData::Vector(v) => ctx.float_ds(&g, gn, &sp, &o.iter().flat_map(|&i| v[i]).collect::<Vec<_>>(), 3, false)?,
        }
    }
    Ok(())
}

fn write_collisionless(ctx: &Ctx, file: &hdf5::File, c: &Collisionless, s: &Sorted, gn: &str) -> Result<(), IoError> {
    let o = &s.order;
    let extra: &[Field] = if gn == "PartType4" { &ctx.meta.extra_star_fields } else { &[] };
    let g = type_group(ctx, file, gn, o.len(), 4 + extra.len())?;
    for f in extra {
        let sp = Spec { name: &f.name, units: f.units, a_exp: f.a_exponent, desc: &f.description, physical: false };
        match &f.data {
            FieldData::Scalar(v) => ctx.float_ds(&g, gn, &sp, &gather(v, o), 1, false)?,
            FieldData::Vector(v) => ctx.float_ds(&g, gn, &sp, &o.iter().flat_map(|&i| v[i]).collect::<Vec<_>>(), 3, false)?,
        }
    }
    ctx.float_ds(&g, gn, &spec("Coordinates", dims::LENGTH, 1.0, "Co-moving positions of the particles"), &flat3(&s.pos), 3, true)?;
    // Collisionless particles carry only the kicked velocity v_full (internal a² dx/dt)
    ctx.float_ds(
        &g,
        gn,
        &spec("Velocities", dims::VELOCITY, 0.0, "Peculiar velocities of the particles. This is a * dx/dt where x is the co-moving position of the particles."),
        &gather3(&c.v_full, o, 1.0 / ctx.a),
        3,
        false,
    )?;
    ctx.float_ds(&g, gn, &spec("Masses", dims::MASS, 0.0, "Masses of the particles"), &gather(&c.mass, o), 1, false)?;
    ctx.id_ds(&g, gn, &o.iter().map(|&i| c.id[i]).collect::<Vec<_>>())
}

fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// `strftime("%H:%M:%S %Y-%m-%d %Z")` in UTC (§3 `SnapshotDate`; swiftsimio parses it).
pub(crate) fn utc_date_string(t: std::time::SystemTime) -> String {
    let secs = t.duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86400), secs.rem_euclid(86400));
    // days since 1970-01-01 to civil date (H. Hinnant's algorithm)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + (m <= 2) as i64;
    format!("{:02}:{:02}:{:02} {y:04}-{m:02}-{d:02} UTC", rem / 3600, rem % 3600 / 60, rem % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn date_format() {
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_798_761_599); // 2026-12-31 23:59:59
        assert_eq!(utc_date_string(t), "23:59:59 2026-12-31 UTC");
        assert_eq!(utc_date_string(std::time::UNIX_EPOCH), "00:00:00 1970-01-01 UTC");
    }

    #[test]
    fn unit_expression_like_swift() {
        assert_eq!(unit_expression(&dims::NONE, 0.0), "[ - ] ");
        assert_eq!(unit_expression(&dims::LENGTH, 1.0), "a U_L  [ cm ]");
        assert_eq!(unit_expression(&dims::DENSITY, -3.0), "a^-3 U_M U_L^-3  [ g cm^-3 ]");
    }

    #[test]
    fn cosmic_time_matches_reference() {
        // snapshot-format.md §5: the reference cosmology has age(z=1) = 5.8605 Gyr
        let c = CosmologyMeta::flamingo(0.5);
        let u = UnitSystem::default();
        let gyr = 1e9 * cgs::YEAR;
        let age = c.age(0.5, &u) * u.time() / gyr;
        assert!((age - 5.8605).abs() < 2e-3, "{age}");
        // Einstein-de Sitter: t = 2/(3 H0) a^1.5
        let eds = CosmologyMeta { omega_cdm: 1.0, omega_b: 0.0, omega_lambda: 0.0, ..c };
        let t = eds.age(0.25, &u) * eds.h0_internal(&u);
        assert!((t - 2.0 / 3.0 * 0.125).abs() < 1e-9, "{t}");
    }

    #[test]
    fn temperature_rule() {
        // ionised gas at 1e6 K round-trips through u
        let x = 0.755;
        let mu = 4.0 / (8.0 - 5.0 * (1.0 - x));
        let u = 1e6 * cgs::BOLTZMANN_K / ((5.0 / 3.0 - 1.0) * mu * cgs::PROTON_MASS);
        assert!((gas_temperature_cgs(u, 5.0 / 3.0, x, 1e4) / 1e6 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn f32_range() {
        assert!(fits_f32(&[0.0, 1e-30, 3e38, f64::NAN]));
        assert!(!fits_f32(&[1e39]));
        assert!(!fits_f32(&[1e-40]));
    }
}
