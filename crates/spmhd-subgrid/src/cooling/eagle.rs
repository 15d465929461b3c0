//! EAGLE-like radiative cooling (Wiersma, Schaye & Smith 2009) as a per-particle
//! [`Cooling`] model: element-by-element net rates from per-redshift tables, the
//! redshift-invariant tables above hydrogen reionisation, analytic Compton cooling above the
//! last table, the hydrogen-reionisation one-off energy, the He II reionisation extra heat and
//! SWIFT's implicit integrator (`swift-mhd-notes.md` §7.1).
//!
//! # YAML section `EAGLECooling:` (SWIFT key names; all optional here)
//! | key | default | meaning |
//! |---|---|---|
//! | `dir_name` | `generate` | directory of the Wiersma tables (`redshifts.dat`, `z_X.XXX.hdf5`, `z_photodis.hdf5`, `z_<last>nocompton.hdf5`); absent or `generate` = use the crate's generated tables (below) |
//! | `H_reion_z` | 11.5 | redshift of hydrogen reionisation |
//! | `H_reion_eV_p_H` | 2.0 | one-off energy injected at `H_reion_z` [eV per proton mass] |
//! | `He_reion_z_centre` | 3.5 | centre of the Gaussian He II reionisation history |
//! | `He_reion_z_sigma` | 0.5 | its width in redshift |
//! | `He_reion_eV_p_H` | 2.0 | total He II reionisation energy [eV per proton mass] |
//! | `Ca_over_Si_in_solar` | 1.0 | Ca/Si relative to solar (Ca is not tracked; scaled from Si) |
//! | `S_over_Si_in_solar` | 1.0 | S/Si relative to solar |
//!
//! (SWIFT requires `dir_name` and the reionisation keys; the defaults above are SWIFT's EAGLE
//! example values.) The model minimum energy is the larger of `SPH:minimal_temperature`
//! (converted as SWIFT does, neutral or ionised μ depending on `SPH:H_ionization_temperature`)
//! and the lowest energy bin of the tables.
//!
//! # Rate
//! With the metal-free helium fraction Y/(X+Y) and n_H = X_H ρ/m_H,
//! Λ_heat/n_H² = −Λ_H+He(z, n_H, He, T(u)) − (n_e/n_e,⊙) (Z/Z_⊙)(X_H,⊙/X_H) Σ_el w_el Λ_el,⊙(z, n_H, T)
//! [− Λ_Compton]. The gas carries only a total metallicity Z, so the elements are taken
//! solar-scaled (the table's own solar mass fractions; Z_⊙ = their sum over the nine metals),
//! with w_S = `S_over_Si_in_solar`, w_Ca = `Ca_over_Si_in_solar`, w = 1 otherwise. The
//! abundance ratio is the number ratio relative to hydrogen (Wiersma eq. 3); SWIFT uses the
//! mass-fraction ratio, which differs by X_H,⊙/X_H ≈ 1 %. Tables are interpolated linearly in
//! (z, log n_H, He, log T) and, for T(u), in (z, log n_H, He, log u) on log T; queries outside
//! a grid are clamped to its edge, as SWIFT does.
//!
//! Redshift selection (SWIFT `get_redshift_index`): z > `H_reion_z` → `z_photodis` table (no
//! ionising background); last table z < z ≤ `H_reion_z` → `z_<last>nocompton`; z ≤ first table
//! → first table; otherwise the two bracketing tables. In the first two cases Compton cooling
//! off the CMB, C (T − T_CMB,0(1+z)) (1+z)⁴ x_e/n_H with C = 4σ_T a_rad k_B T_CMB,0⁴/(m_e c), is
//! added analytically (the per-redshift tables include it).
//!
//! # Integration (SWIFT `cooling_cool_part`)
//! u₀ = max(u + du/dt_hydro Δt, u_min); Λ₀ = Λ_heat(u₀) n_H²/ρ. If |Λ₀ Δt| < 0.05 u₀ the explicit
//! u₀ + Λ₀ Δt is taken; otherwise u_new = u₀ + Δt Λ_heat(u_new) n_H²/ρ is solved by bisection:
//! bracket by factors of 1.5, then halve until the relative bracket width is below 10⁻⁶ (at most
//! 150 iterations each; SWIFT aborts if that fails, here the last upper bound is returned). The
//! result is max(u_new, u_min, `state.u_floor`). One addition to SWIFT: an explicit step whose
//! end point has Λ of the opposite sign (it crossed an equilibrium; SWIFT can overshoot it by up
//! to 5 %) is redone by bisection, at the cost of one more rate evaluation per explicit call.
//! SWIFT's later limits on Δu (the 1.5 Δu / 2.5 Δu checks tied to its kick/drift structure) are
//! left to the engine.
//!
//! # Reionisation
//! * He II: the energy ½ E_He [erf((z + |Δz| − z_c)/(√2σ)) − erf((z − z_c)/(√2σ))] with
//!   |Δz| = Δt H(z)(1+z) is added inside [`Cooling::cool`] as a constant rate over the step
//!   (as SWIFT), using the run's `Cosmology:` section for H(z); without cosmology it is zero.
//! * H: [`Cooling::reionisation_energy`]`(z_old, z_new)` returns `H_reion_eV_p_H` eV/m_p once,
//!   for the global step that crosses `H_reion_z`; the engine adds it to every gas particle.
//!
//! # Generated tables (`dir_name: generate` or absent)
//! Produced by [`super::tables`] (KWH96 primordial equilibrium with a power-law UV background,
//! Wiersma's CIE metal curve split over the elements, see that module) on the Wiersma grid:
//! 176 T × 41 n_H × 7 He × 176 u, the 49 redshifts z_i = 10^(0.020823 i) − 1 (i = 0…48, the
//! spacing of the Wiersma release, z = 0…8.989; 2–4 s to generate on a loaded 2-core
//! machine), plus the two invariant tables: `z_photodis` (no UV background, no Compton) and
//! `z_8.989nocompton` (the z = 8.989
//! background without Compton). The background is on at every table redshift (the KWH96
//! evolution 4/(1+z) above z = 3). They are cached in `$SPMHD_CACHE/` or, if unset,
//! `<tmp>/spmhd-cache/`, under `eagle-cooling-generated-v<N>/`, generated into a temporary
//! directory and renamed into place (atomic; concurrent runs are safe). Differences from the
//! real CLOUDY tables: a power-law HM-type background instead of HM01, a T-only CIE metal
//! curve (no photo-ionisation of metals), primordial rates from KWH96 fits.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use spmhd_core::config::ModelContext;
use spmhd_core::cosmology::{Cosmology, CosmologyParams};
use spmhd_core::error::ConfigError;
use spmhd_core::traits::{Cooling, GasState};
use spmhd_core::units::cgs;

use super::rates::{self, UvBackground};
use super::tables::{self, TableError, TableGrid, TableSlice};

/// `dir_name` value that asks for the generated tables.
pub const GENERATE: &str = "generate";
/// Bumped whenever the generator or its grid changes (names the cache directory).
pub const GENERATOR_VERSION: u32 = 1;
/// SWIFT's integrator constants.
pub const EXPLICIT_TOLERANCE: f64 = 0.05;
pub const BISECTION_TOLERANCE: f64 = 1.0e-6;
pub const BISECTION_MAX_ITERATIONS: usize = 150;
pub const BRACKET_FACTOR: f64 = 1.5;
/// 1 eV [erg].
pub const ELECTRON_VOLT: f64 = 1.602176634e-12;

/// `EAGLECooling:` parameters (module docs).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EagleCoolingParams {
    #[serde(default)]
    pub dir_name: Option<String>,
    #[serde(rename = "H_reion_z", default = "d_h_reion_z")]
    pub h_reion_z: f64,
    #[serde(rename = "H_reion_eV_p_H", default = "d_two")]
    pub h_reion_ev_p_h: f64,
    #[serde(rename = "He_reion_z_centre", default = "d_he_zc")]
    pub he_reion_z_centre: f64,
    #[serde(rename = "He_reion_z_sigma", default = "d_half")]
    pub he_reion_z_sigma: f64,
    #[serde(rename = "He_reion_eV_p_H", default = "d_two")]
    pub he_reion_ev_p_h: f64,
    #[serde(rename = "Ca_over_Si_in_solar", default = "d_one")]
    pub ca_over_si_in_solar: f64,
    #[serde(rename = "S_over_Si_in_solar", default = "d_one")]
    pub s_over_si_in_solar: f64,
}

fn d_h_reion_z() -> f64 {
    11.5
}
fn d_two() -> f64 {
    2.0
}
fn d_he_zc() -> f64 {
    3.5
}
fn d_half() -> f64 {
    0.5
}
fn d_one() -> f64 {
    1.0
}

impl Default for EagleCoolingParams {
    fn default() -> Self {
        Self {
            dir_name: None,
            h_reion_z: 11.5,
            h_reion_ev_p_h: 2.0,
            he_reion_z_centre: 3.5,
            he_reion_z_sigma: 0.5,
            he_reion_ev_p_h: 2.0,
            ca_over_si_in_solar: 1.0,
            s_over_si_in_solar: 1.0,
        }
    }
}

impl EagleCoolingParams {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |k: &str, r: &str| Err(ConfigError::Invalid { key: format!("EAGLECooling:{k}"), reason: r.into() });
        if !(self.h_reion_z >= 0.0) {
            return bad("H_reion_z", "must be ≥ 0 (EAGLE: 11.5)");
        }
        if !(self.h_reion_ev_p_h >= 0.0) {
            return bad("H_reion_eV_p_H", "must be ≥ 0 eV per proton mass (EAGLE: 2.0)");
        }
        if !(self.he_reion_z_sigma > 0.0) {
            return bad("He_reion_z_sigma", "must be > 0 (EAGLE: 0.5)");
        }
        if !self.he_reion_z_centre.is_finite() {
            return bad("He_reion_z_centre", "must be a finite redshift (EAGLE: 3.5)");
        }
        if !(self.he_reion_ev_p_h >= 0.0) {
            return bad("He_reion_eV_p_H", "must be ≥ 0 eV per proton mass (EAGLE: 2.0)");
        }
        if !(self.ca_over_si_in_solar >= 0.0) {
            return bad("Ca_over_Si_in_solar", "must be ≥ 0 (1 = solar ratio)");
        }
        if !(self.s_over_si_in_solar >= 0.0) {
            return bad("S_over_Si_in_solar", "must be ≥ 0 (1 = solar ratio)");
        }
        Ok(())
    }

    /// Whether the generated tables are requested.
    pub fn generate(&self) -> bool {
        match &self.dir_name {
            None => true,
            Some(d) => d.trim().is_empty() || d.trim() == GENERATE,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Tables in the model's layout.
// ---------------------------------------------------------------------------------------------

/// A grid axis with O(1) location for (nearly) uniform spacing and exact brackets otherwise.
#[derive(Debug, Clone)]
struct Axis {
    v: Vec<f64>,
    x0: f64,
    inv_dx: f64,
}

impl Axis {
    fn new(v: Vec<f64>) -> Self {
        let n = v.len();
        let x0 = v[0];
        let inv_dx = if n > 1 && v[n - 1] > v[0] { (n - 1) as f64 / (v[n - 1] - v[0]) } else { 0.0 };
        Self { v, x0, inv_dx }
    }
    fn len(&self) -> usize {
        self.v.len()
    }
    /// (i, f) with x ≈ (1−f) v[i] + f v[i+1], clamped to the grid (f ∈ [0, 1]).
    #[inline(always)]
    fn locate(&self, x: f64) -> (usize, f64) {
        let v = &self.v;
        let n = v.len();
        if n < 2 || !(x > v[0]) {
            return (0, 0.0);
        }
        if x >= v[n - 1] {
            return (n - 2, 1.0);
        }
        let mut i = (((x - self.x0) * self.inv_dx) as usize).min(n - 2);
        while i > 0 && x < v[i] {
            i -= 1;
        }
        while i < n - 2 && x >= v[i + 1] {
            i += 1;
        }
        (i, (x - v[i]) / (v[i + 1] - v[i]))
    }
}

/// All table slices in the integrator's layout: slot s = 0…N−1 the per-redshift tables, N the
/// photo-dissociation table (above H reionisation), N+1 the no-Compton table (between the last
/// table and H reionisation). Arrays are [slot][n_H][He][T or u] / [slot][n_H][T], T fastest,
/// float32 as in the files, signs flipped to *heating*.
#[derive(Debug, Clone)]
pub struct EagleTables {
    redshifts: Vec<f64>,
    log_t: Axis,
    log_u: Axis,
    log_nh: Axis,
    he: Axis,
    /// Interleaved pairs (−Λ_H+He/n_H² [erg cm³ s⁻¹], metal-free n_e/n_H), [slot][n_H][He][T][2].
    free: Vec<f32>,
    /// log10 T(u) [K].
    log_temp: Vec<f32>,
    /// Interleaved pairs (solar n_e/n_H, −Σ_el w_el Λ_el,⊙/n_H²), [slot][n_H][T][2].
    metal: Vec<f32>,
    /// Solar mass fractions H, He, C, N, O, Ne, Mg, Si, S, Ca, Fe of the tables.
    pub solar: [f64; 11],
    /// Σ of the nine solar metal mass fractions.
    pub z_solar: f64,
}

fn grid_error(what: &str) -> TableError {
    TableError::Format(PathBuf::from("(cooling tables)"), what.to_string())
}

impl EagleTables {
    /// Builds the model layout from per-redshift slices (any order) and the two invariant tables.
    pub fn from_slices(
        mut slices: Vec<TableSlice>,
        photodis: TableSlice,
        nocompton: TableSlice,
        s_over_si: f64,
        ca_over_si: f64,
    ) -> Result<Self, TableError> {
        if slices.is_empty() {
            return Err(grid_error("no redshift tables"));
        }
        slices.sort_by(|a, b| a.redshift.total_cmp(&b.redshift));
        let first = &slices[0];
        for s in slices.iter().chain([&photodis, &nocompton]) {
            if s.log_t != first.log_t || s.log_nh != first.log_nh || s.he_fractions != first.he_fractions || s.log_u != first.log_u
            {
                return Err(grid_error("the tables do not share one (T, n_H, He, u) grid"));
            }
        }
        for w in slices.windows(2) {
            if !(w[1].redshift > w[0].redshift) {
                return Err(grid_error("repeated redshift in the table list"));
            }
        }
        let (nt, nu, nn, nhe) = (first.log_t.len(), first.log_u.len(), first.log_nh.len(), first.he_fractions.len());
        if nt < 2 || nu < 2 || nn < 1 || nhe < 1 {
            return Err(grid_error("degenerate table grid"));
        }
        let mut solar = [0.0; 11];
        solar.copy_from_slice(&first.solar_mass_fractions[..11]);
        let z_solar: f64 = solar[2..].iter().sum();
        let weights = {
            let mut w = [1.0; 9];
            w[6] = s_over_si; // Sulphur
            w[7] = ca_over_si; // Calcium
            w
        };
        let nslot = slices.len() + 2;
        let mut t = Self {
            redshifts: slices.iter().map(|s| s.redshift).collect(),
            log_t: Axis::new(first.log_t.clone()),
            log_u: Axis::new(first.log_u.clone()),
            log_nh: Axis::new(first.log_nh.clone()),
            he: Axis::new(first.he_fractions.clone()),
            free: vec![0.0; 2 * nslot * nn * nhe * nt],
            log_temp: vec![0.0; nslot * nn * nhe * nu],
            metal: vec![0.0; 2 * nslot * nn * nt],
            solar,
            z_solar,
        };
        for (slot, s) in slices.iter().chain([&photodis, &nocompton]).enumerate() {
            for jn in 0..nn {
                for ih in 0..nhe {
                    let base = ((slot * nn + jn) * nhe + ih) * nt;
                    for it in 0..nt {
                        let k = (ih * nt + it) * nn + jn;
                        t.free[2 * (base + it)] = -s.metal_free_net[k] as f32;
                        t.free[2 * (base + it) + 1] = s.metal_free_ne[k] as f32;
                    }
                    let base_u = ((slot * nn + jn) * nhe + ih) * nu;
                    for iu in 0..nu {
                        let temp = s.metal_free_temperature[(ih * nu + iu) * nn + jn];
                        t.log_temp[base_u + iu] = temp.max(1e-30).log10() as f32;
                    }
                }
                let base = (slot * nn + jn) * nt;
                for it in 0..nt {
                    let k = it * nn + jn;
                    t.metal[2 * (base + it)] = s.solar_ne[k] as f32;
                    let m: f64 = s.element_net.iter().zip(weights).map(|(e, w)| w * e[k]).sum();
                    t.metal[2 * (base + it) + 1] = -m as f32;
                }
            }
        }
        Ok(t)
    }

    /// Reads a table directory: `redshifts.dat`, its `z_%.3f.hdf5` files, `z_photodis.hdf5` and
    /// `z_<last>nocompton.hdf5`. Errors name the file (and the dataset).
    pub fn read_dir(dir: &Path, s_over_si: f64, ca_over_si: f64) -> Result<Self, TableError> {
        let all = tables::CoolingTables::read_dir(dir)?;
        let last = all.slices.last().map(|s| s.redshift).unwrap_or(0.0);
        let first = all.slices.first();
        let photodis = tables::read_slice_like(&dir.join(PHOTODIS_FILE), first)?;
        let nocompton = tables::read_slice_like(&dir.join(nocompton_file_name(last)), first)?;
        Self::from_slices(all.slices, photodis, nocompton, s_over_si, ca_over_si)
    }

    pub fn redshifts(&self) -> &[f64] {
        &self.redshifts
    }
    /// log10 T bins [K].
    pub fn log_t(&self) -> &[f64] {
        &self.log_t.v
    }
    /// log10 u bins [erg g⁻¹].
    pub fn log_u(&self) -> &[f64] {
        &self.log_u.v
    }
    pub fn log_nh(&self) -> &[f64] {
        &self.log_nh.v
    }
    pub fn he_fractions(&self) -> &[f64] {
        &self.he.v
    }
}

/// File name of the table above H reionisation.
pub const PHOTODIS_FILE: &str = "z_photodis.hdf5";

/// File name of the no-Compton table for the last redshift (`z_8.989nocompton.hdf5` for the
/// Wiersma release).
pub fn nocompton_file_name(z_last: f64) -> String {
    format!("z_{z_last:.3}nocompton.hdf5")
}

/// The 49 redshifts of the generated set: z_i = 10^(0.020823 i) − 1 rounded to 3 decimals, the
/// spacing of the Wiersma et al. release (0, 0.049, 0.101, …, 8.989).
pub fn generated_redshifts() -> Vec<f64> {
    (0..49).map(|i| ((10f64.powf(0.020823 * i as f64) - 1.0) * 1000.0).round() / 1000.0).collect()
}

/// The UV background of the generated tables: the default power law of [`rates`], switched on at
/// every table redshift.
pub fn generated_uv_background() -> UvBackground {
    UvBackground { z_reion: 1.0e3, ..UvBackground::default() }
}

/// Generates a full table set (per-redshift files, `redshifts.dat` and the two invariant
/// tables) into `dir`.
pub fn generate_table_set(dir: &Path, grid: &TableGrid, uvb: &UvBackground) -> Result<(), TableError> {
    std::fs::create_dir_all(dir).map_err(|e| TableError::Io(dir.to_path_buf(), e))?;
    let last = *grid.redshifts.last().ok_or_else(|| grid_error("empty redshift list"))?;
    let mut photodis = tables::generate_slice_opts(grid, last, &UvBackground::none(), false);
    photodis.redshift = f64::NAN;
    tables::write_slice_as(&dir.join(PHOTODIS_FILE), &photodis)?;
    let nocompton = tables::generate_slice_opts(grid, last, uvb, false);
    tables::write_slice_as(&dir.join(nocompton_file_name(last)), &nocompton)?;
    // redshifts.dat is written last by generate_tables.
    tables::generate_tables(dir, grid, uvb)
}

/// In-memory version of [`generate_table_set`] (no files): (slices, photodis, nocompton).
pub fn generate_slices(grid: &TableGrid, uvb: &UvBackground) -> (Vec<TableSlice>, TableSlice, TableSlice) {
    let last = *grid.redshifts.last().expect("empty redshift list");
    let slices = grid.redshifts.iter().map(|&z| tables::generate_slice(grid, z, uvb)).collect();
    let photodis = tables::generate_slice_opts(grid, last, &UvBackground::none(), false);
    let nocompton = tables::generate_slice_opts(grid, last, uvb, false);
    (slices, photodis, nocompton)
}

/// Cache root: `$SPMHD_CACHE`, else `<system tmp>/spmhd-cache`.
pub fn cache_root() -> PathBuf {
    match std::env::var_os("SPMHD_CACHE") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => std::env::temp_dir().join("spmhd-cache"),
    }
}

/// Directory of the generated tables under `root`, generated (atomically) if absent.
pub fn generated_tables_dir(root: &Path) -> Result<PathBuf, TableError> {
    let dir = root.join(format!("eagle-cooling-generated-v{GENERATOR_VERSION}"));
    if dir.join("redshifts.dat").is_file() {
        return Ok(dir);
    }
    std::fs::create_dir_all(root).map_err(|e| TableError::Io(root.to_path_buf(), e))?;
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
    let tmp = root.join(format!(".eagle-cooling-tmp-{}-{nanos}", std::process::id()));
    let grid = TableGrid::wiersma(generated_redshifts());
    let res = generate_table_set(&tmp, &grid, &generated_uv_background());
    if let Err(e) = res {
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(e);
    }
    match std::fs::rename(&tmp, &dir) {
        Ok(()) => Ok(dir),
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            // Another process may have won the race.
            if dir.join("redshifts.dat").is_file() {
                Ok(dir)
            } else {
                Err(TableError::Io(dir, e))
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The model.
// ---------------------------------------------------------------------------------------------

/// Per-particle interpolation state: everything fixed while u varies.
#[derive(Clone, Copy)]
struct Point {
    /// Corner offsets into the [slot][n_H][He] planes and their weights (z × n_H × He).
    c3: [usize; 8],
    w3: [f64; 8],
    /// Corner offsets into the [slot][n_H] planes and weights (z × n_H).
    c2: [usize; 4],
    w2: [f64; 4],
    n3: usize,
    n2: usize,
    /// Add analytic Compton.
    compton: bool,
    z: f64,
    n_h: f64,
    /// n_H²/ρ [cm⁻³ g⁻¹ … so that du/dt = Λ/n_H² · ratefact].
    ratefact: f64,
    /// (Z/Z_⊙)(X_H,⊙/X_H): abundance ratio of the solar-scaled metals.
    metal_ratio: f64,
}

/// EAGLE cooling (module docs).
#[derive(Debug, Clone)]
pub struct EagleCooling {
    pub params: EagleCoolingParams,
    pub tables: EagleTables,
    /// Model minimum energy [erg g⁻¹].
    pub u_min: f64,
    /// H₀ [s⁻¹] and the background for the He reionisation Δz (None: static box).
    cosmology: Option<(f64, Cosmology)>,
    /// C T_CMB,0⁴ [erg cm³ s⁻¹ K⁻¹ … as in the module docs].
    compton_rate: f64,
    h_reion_heat: f64,
    he_reion_heat: f64,
}

/// Error function (|error| < 1e-13 for |x| < 3 by the Taylor series; for |x| ≥ 3 erfc < 2.3e-5
/// and the Numerical Recipes Chebyshev-type fit with fractional error < 1.2e-7 is used).
pub fn erf(x: f64) -> f64 {
    let ax = x.abs();
    if ax < 3.0 {
        // erf(x) = 2/√π Σ (−1)ⁿ x^(2n+1)/(n!(2n+1))
        let x2 = x * x;
        let mut term = x;
        let mut sum = x;
        let mut n = 0.0;
        loop {
            n += 1.0;
            term *= -x2 / n;
            let add = term / (2.0 * n + 1.0);
            sum += add;
            if add.abs() < 1e-17 * sum.abs() || n > 200.0 {
                break;
            }
        }
        sum * std::f64::consts::FRAC_2_SQRT_PI
    } else {
        let t = 1.0 / (1.0 + 0.5 * ax);
        let poly = -ax * ax - 1.26551223
            + t * (1.00002368
                + t * (0.37409196
                    + t * (0.09678418
                        + t * (-0.18628806
                            + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
        let erfc = t * poly.exp();
        (1.0 - erfc).copysign(x)
    }
}

/// erf(a) − erf(b). For |a − b| ≤ 0.1 the integral (2/√π)∫_b^a e^(−t²) dt by 4-point
/// Gauss–Legendre (error (a−b)⁹ (4!)⁴/(9 (8!)³) max|f⁽⁸⁾| ≲ 1e-15 absolute at the largest width,
/// far below for typical steps Δz ~ 1e-3; four exponentials instead of two series), otherwise
/// two calls of [`erf`].
#[inline]
pub fn erf_difference(a: f64, b: f64) -> f64 {
    let h = a - b;
    if h.abs() > 0.1 {
        return erf(a) - erf(b);
    }
    const X: [f64; 2] = [0.3399810435848563, 0.8611363115940526];
    const W: [f64; 2] = [0.6521451548625461, 0.3478548451374538];
    let (m, r) = (0.5 * (a + b), 0.5 * h);
    let mut acc = 0.0;
    for k in 0..2 {
        let (t1, t2) = (m + r * X[k], m - r * X[k]);
        acc += W[k] * ((-t1 * t1).exp() + (-t2 * t2).exp());
    }
    acc * r * std::f64::consts::FRAC_2_SQRT_PI
}

impl EagleCooling {
    /// Builds the model from tables. `cosmology`: the run's background (for the He II
    /// reionisation Δz); `u_min_config`: the hydro minimal energy [erg g⁻¹] (0 for none).
    pub fn new(
        params: EagleCoolingParams,
        tables: EagleTables,
        cosmology: Option<Cosmology>,
        u_min_config: f64,
    ) -> Self {
        let u_min = u_min_config.max(10f64.powf(tables.log_u.v[0]));
        let compton_coefficient = 4.0 * rates::RADIATION_A * rates::SIGMA_THOMSON * cgs::BOLTZMANN_K
            / (cgs::ELECTRON_MASS * cgs::SPEED_OF_LIGHT);
        let compton_rate = compton_coefficient * rates::T_CMB0.powi(4);
        let ev_per_mp = ELECTRON_VOLT / cgs::PROTON_MASS;
        let cosmology = cosmology.map(|c| (c.params.h * 1.0e7 / cgs::MEGAPARSEC, c));
        Self {
            h_reion_heat: params.h_reion_ev_p_h * ev_per_mp,
            he_reion_heat: params.he_reion_ev_p_h * ev_per_mp,
            params,
            tables,
            u_min,
            cosmology,
            compton_rate,
        }
    }

    /// Loads (or generates) the tables named by `params.dir_name`; errors name
    /// `EAGLECooling:dir_name` and the file.
    pub fn from_params(params: EagleCoolingParams, cosmology: Option<Cosmology>, u_min_config: f64) -> Result<Self, ConfigError> {
        params.validate()?;
        let key = "EAGLECooling:dir_name".to_string();
        let (dir, generated) = if params.generate() {
            let root = cache_root();
            let d = generated_tables_dir(&root).map_err(|e| ConfigError::Invalid {
                key: key.clone(),
                reason: format!(
                    "could not generate the cooling tables ({e}); set SPMHD_CACHE to a writable directory or point dir_name at the Wiersma et al. (2009) tables"
                ),
            })?;
            (d, true)
        } else {
            (PathBuf::from(params.dir_name.as_deref().unwrap_or_default().trim()), false)
        };
        let tables = EagleTables::read_dir(&dir, params.s_over_si_in_solar, params.ca_over_si_in_solar).map_err(|e| {
            ConfigError::Invalid {
                key: key.clone(),
                reason: if generated {
                    format!("cached generated tables unreadable ({e}); delete {} to regenerate them", dir.display())
                } else {
                    format!(
                        "{e}; dir_name must be a directory with redshifts.dat, the z_X.XXX.hdf5 files, {PHOTODIS_FILE} and z_<last>nocompton.hdf5 (the Wiersma et al. 2009 tables, coolingtables.tar.gz), or `{GENERATE}` for the generated tables"
                    )
                },
            }
        })?;
        Ok(Self::new(params, tables, cosmology, u_min_config))
    }

    /// Hubble rate H(z) [s⁻¹] (0 without cosmology).
    fn hubble(&self, z: f64) -> f64 {
        match &self.cosmology {
            Some((h0, c)) => h0 * c.e(1.0 / (1.0 + z)),
            None => 0.0,
        }
    }

    /// He II reionisation energy [erg g⁻¹] for the redshift interval [z, z + dz_abs] (SWIFT's
    /// Gaussian history).
    pub fn he_reionisation_energy(&self, z: f64, dz_abs: f64) -> f64 {
        if dz_abs <= 0.0 || self.he_reion_heat == 0.0 {
            return 0.0;
        }
        let (zc, s) = (self.params.he_reion_z_centre, self.params.he_reion_z_sigma * std::f64::consts::SQRT_2);
        let (a, b) = ((z + dz_abs - zc) / s, (z - zc) / s);
        if (a < -6.5 && b < -6.5) || (a > 6.5 && b > 6.5) {
            return 0.0;
        }
        0.5 * self.he_reion_heat * erf_difference(a, b)
    }

    /// Redshift interval |Δz| = Δt H(z)(1+z) of a cooling step of `dt` seconds.
    pub fn step_redshift_interval(&self, z: f64, dt: f64) -> f64 {
        dt * self.hubble(z) * (1.0 + z)
    }

    #[inline]
    fn point(&self, s: &GasState) -> Point {
        let t = &self.tables;
        let nn = t.log_nh.len();
        let nhe = t.he.len();
        let nz = t.redshifts.len();
        let z = s.redshift;
        // Slots and weights along z.
        let (s0, s1, fz, compton) = if z > self.params.h_reion_z {
            (nz, nz, 0.0, true)
        } else if z > t.redshifts[nz - 1] {
            (nz + 1, nz + 1, 0.0, true)
        } else if z <= t.redshifts[0] || nz == 1 {
            (0, 0, 0.0, false)
        } else {
            let i = t.redshifts.partition_point(|&r| r < z).clamp(1, nz - 1) - 1;
            (i, i + 1, (z - t.redshifts[i]) / (t.redshifts[i + 1] - t.redshifts[i]), false)
        };
        let x_h = s.x_h;
        let n_h = s.n_h();
        let y = (1.0 - x_h - s.metallicity).max(0.0);
        let he_frac = y / (x_h + y).max(1e-30);
        let (jn, fn_) = t.log_nh.locate(n_h.max(1e-300).log10());
        let (ih, fh) = t.he.locate(he_frac);
        let jn1 = (jn + 1).min(nn - 1);
        let ih1 = (ih + 1).min(nhe - 1);
        let mut p = Point {
            c3: [0; 8],
            w3: [0.0; 8],
            c2: [0; 4],
            w2: [0.0; 4],
            n3: 0,
            n2: 0,
            compton,
            z,
            n_h,
            ratefact: n_h * x_h / cgs::HYDROGEN_MASS,
            metal_ratio: if s.metallicity > 0.0 && t.z_solar > 0.0 {
                (s.metallicity / t.z_solar) * (t.solar[0] / x_h.max(1e-30))
            } else {
                0.0
            },
        };
        let zs: [(usize, f64); 2] = [(s0, 1.0 - fz), (s1, fz)];
        for &(slot, wz) in zs.iter().take(if s0 == s1 { 1 } else { 2 }) {
            for &(j, wn) in &[(jn, 1.0 - fn_), (jn1, fn_)] {
                if wn == 0.0 {
                    continue;
                }
                p.c2[p.n2] = slot * nn + j;
                p.w2[p.n2] = wz * wn;
                p.n2 += 1;
                for &(i, wh) in &[(ih, 1.0 - fh), (ih1, fh)] {
                    if wh == 0.0 {
                        continue;
                    }
                    p.c3[p.n3] = (slot * nn + j) * nhe + i;
                    p.w3[p.n3] = wz * wn * wh;
                    p.n3 += 1;
                }
            }
        }
        p
    }

    /// Interpolated value of a [plane][x] table at the corners of `p` and position (i, f).
    #[inline(always)]
    fn interp(tab: &[f32], stride: usize, corners: &[usize], weights: &[f64], i: usize, f: f64) -> f64 {
        let mut acc = 0.0;
        for (c, w) in corners.iter().zip(weights) {
            let b = c * stride + i;
            let lo = tab[b] as f64;
            let hi = tab[b + 1] as f64;
            acc += w * (lo + f * (hi - lo));
        }
        acc
    }

    /// As [`Self::interp`] for a table of interleaved pairs.
    #[inline(always)]
    fn interp_pair(tab: &[f32], stride: usize, corners: &[usize], weights: &[f64], i: usize, f: f64) -> (f64, f64) {
        let (mut a, mut b) = (0.0, 0.0);
        for (c, w) in corners.iter().zip(weights) {
            let k = 2 * (c * stride + i);
            let q = &tab[k..k + 4];
            let (a0, b0, a1, b1) = (q[0] as f64, q[1] as f64, q[2] as f64, q[3] as f64);
            a += w * (a0 + f * (a1 - a0));
            b += w * (b0 + f * (b1 - b0));
        }
        (a, b)
    }

    #[inline(always)]
    fn log_temperature(&self, p: &Point, log10_u: f64) -> f64 {
        let t = &self.tables;
        let (iu, fu) = t.log_u.locate(log10_u);
        Self::interp(&t.log_temp, t.log_u.len(), &p.c3[..p.n3], &p.w3[..p.n3], iu, fu)
    }

    /// Net heating rate Λ_heat/n_H² [erg cm³ s⁻¹] at log10 u (positive = heating), with log10 T
    /// and the metal-free n_e/n_H.
    #[inline]
    fn heating(&self, p: &Point, log10_u: f64) -> (f64, f64, f64) {
        let log_t = self.log_temperature(p, log10_u);
        self.heating_at(p, log_t)
    }

    /// As [`Self::heating`] at a given log10 T.
    #[inline]
    fn heating_at(&self, p: &Point, log_t: f64) -> (f64, f64, f64) {
        let t = &self.tables;
        let nt = t.log_t.len();
        let (it, ft) = t.log_t.locate(log_t);
        let c3 = &p.c3[..p.n3];
        let w3 = &p.w3[..p.n3];
        let (mut lambda, x_e) = Self::interp_pair(&t.free, nt, c3, w3, it, ft);
        if p.metal_ratio > 0.0 {
            let c2 = &p.c2[..p.n2];
            let w2 = &p.w2[..p.n2];
            let (ne_sun, metal) = Self::interp_pair(&t.metal, nt, c2, w2, it, ft);
            let ne_ratio = if ne_sun > 0.0 { x_e / ne_sun } else { 1.0 };
            lambda += metal * ne_ratio * p.metal_ratio;
        }
        if p.compton {
            let temp = 10f64.powf(log_t);
            let zp1 = 1.0 + p.z;
            let zp1p4 = (zp1 * zp1) * (zp1 * zp1);
            let t_cmb = rates::T_CMB0 * zp1;
            lambda -= self.compton_rate * (temp - t_cmb) * zp1p4 * x_e / p.n_h;
        }
        (lambda, log_t, x_e)
    }

    /// Λ_heat/n_H² [erg cm³ s⁻¹] (positive = net heating) of the gas state at temperature `t`
    /// [K] (the table rate without the u → T map).
    pub fn lambda_net_heating_at_temperature(&self, s: &GasState, t: f64) -> f64 {
        let p = self.point(s);
        self.heating_at(&p, t.log10()).0
    }

    /// Λ_heat/n_H² [erg cm³ s⁻¹] (positive = net heating) of the gas state at energy `u`.
    pub fn lambda_net_heating(&self, s: &GasState, u: f64) -> f64 {
        let p = self.point(s);
        self.heating(&p, u.log10()).0
    }

    /// Implicit solution by SWIFT's bisection (module docs); returns the upper bound.
    fn bisection(&self, p: &Point, u0: f64, lambda_he: f64, dt: f64) -> f64 {
        let rd = p.ratefact * dt;
        let rate = |u: f64| lambda_he + self.heating(p, u.log10()).0;
        let mut lo = u0;
        let mut hi = u0;
        let l0 = rate(u0);
        if l0 < 0.0 {
            lo /= BRACKET_FACTOR;
            hi *= BRACKET_FACTOR;
            let mut l = rate(lo);
            let mut i = 0;
            while lo - u0 - l * rd > 0.0 && i < BISECTION_MAX_ITERATIONS {
                lo /= BRACKET_FACTOR;
                hi /= BRACKET_FACTOR;
                l = rate(lo);
                i += 1;
            }
        } else {
            lo /= BRACKET_FACTOR;
            hi *= BRACKET_FACTOR;
            let mut l = rate(hi);
            let mut i = 0;
            while hi - u0 - l * rd < 0.0 && i < BISECTION_MAX_ITERATIONS {
                lo *= BRACKET_FACTOR;
                hi *= BRACKET_FACTOR;
                l = rate(hi);
                i += 1;
            }
        }
        let mut i = 0;
        loop {
            let mid = 0.5 * (lo + hi);
            let l = rate(mid);
            if mid - u0 - l * rd > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
            i += 1;
            if !((hi - lo).abs() / mid > BISECTION_TOLERANCE && i < BISECTION_MAX_ITERATIONS) {
                break;
            }
        }
        hi
    }

    /// Number of grid redshift tables.
    pub fn n_redshifts(&self) -> usize {
        self.tables.redshifts.len()
    }
}

impl Cooling for EagleCooling {
    fn name(&self) -> &'static str {
        "eagle"
    }

    fn cool(&self, s: &GasState, dt: f64) -> f64 {
        let limit = self.u_min.max(s.u_floor);
        if !(dt > 0.0) {
            return s.u.max(limit);
        }
        let u0 = (s.u + s.du_dt_hydro * dt).max(self.u_min);
        let p = self.point(s);
        if !(p.ratefact > 0.0) {
            return u0.max(limit);
        }
        let he_heat = self.he_reionisation_energy(s.redshift, self.step_redshift_interval(s.redshift, dt));
        let lambda_he = he_heat / (dt * p.ratefact);
        let lambda0 = lambda_he + self.heating(&p, u0.log10()).0;
        let du = p.ratefact * lambda0 * dt;
        let u_final = if du.abs() < EXPLICIT_TOLERANCE * u0 {
            let u_exp = u0 + du;
            // Guard (not in SWIFT): an explicit step that crosses an equilibrium (Λ changes
            // sign between u₀ and u₀ + Δu, possible when Λ is steep, e.g. just above T_eq)
            // would overshoot it by up to 5 %; the implicit solution never does, so bisect.
            if du != 0.0 && (lambda_he + self.heating(&p, u_exp.log10()).0) * lambda0 < 0.0 {
                self.bisection(&p, u0, lambda_he, dt)
            } else {
                u_exp
            }
        } else {
            self.bisection(&p, u0, lambda_he, dt)
        };
        u_final.max(limit)
    }

    fn du_dt(&self, s: &GasState) -> f64 {
        let p = self.point(s);
        p.ratefact * self.heating(&p, s.u.max(1e-300).log10()).0
    }

    fn electron_density(&self, s: &GasState) -> Option<f64> {
        let p = self.point(s);
        let (_, _, x_e) = self.heating(&p, s.u.max(1e-300).log10());
        Some(x_e * p.n_h)
    }

    fn temperature(&self, s: &GasState) -> Option<f64> {
        let p = self.point(s);
        Some(10f64.powf(self.log_temperature(&p, s.u.max(1e-300).log10())))
    }

    fn u_floor(&self) -> f64 {
        self.u_min
    }

    fn reionisation_energy(&self, z_old: f64, z_new: f64) -> f64 {
        if z_new <= self.params.h_reion_z && z_old > self.params.h_reion_z {
            self.h_reion_heat
        } else {
            0.0
        }
    }
}

/// Minimal energy from `SPH:minimal_temperature` (SWIFT `hydro_props`: neutral μ below
/// `SPH:H_ionization_temperature`, ionised above).
pub fn minimal_energy_from_config(t_min: f64, x_h: f64, t_ion: f64) -> f64 {
    if !(t_min > 0.0) {
        return 0.0;
    }
    let mu = if t_min > t_ion { 4.0 / (8.0 - 5.0 * (1.0 - x_h)) } else { 4.0 / (1.0 + 3.0 * x_h) };
    cgs::BOLTZMANN_K * t_min / (mu * cgs::PROTON_MASS * (5.0 / 3.0 - 1.0))
}

/// Registry builder: reads `EAGLECooling:`, the `Cosmology:` section and `SPH:minimal_temperature`.
pub fn build(ctx: &ModelContext) -> Result<Box<dyn Cooling>, ConfigError> {
    let params: EagleCoolingParams = ctx.config.section("EAGLECooling")?.unwrap_or_default();
    let cosmology = match &ctx.config.cosmology {
        Some(p) => Some(cosmology_for(p, ctx)?),
        None => None,
    };
    let sph = &ctx.config.sph;
    let u_min = minimal_energy_from_config(sph.minimal_temperature, sph.h_mass_fraction, sph.h_ionization_temperature);
    Ok(Box::new(EagleCooling::from_params(params, cosmology, u_min)?))
}

fn cosmology_for(p: &CosmologyParams, ctx: &ModelContext) -> Result<Cosmology, ConfigError> {
    Cosmology::new(*p, &ctx.config.units, ctx.config.sph.adiabatic_index)
        .map_err(|e| ConfigError::Invalid { key: "Cosmology".into(), reason: e })
}

#[cfg(feature = "cooling-eagle")]
spmhd_core::inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::Cooling,
        name: "eagle",
        feature: "cooling-eagle",
        krate: "spmhd-subgrid",
        summary: "EAGLE element-by-element cooling (Wiersma et al. 2009 tables or generated ones), H/He reionisation, SWIFT implicit integrator",
        section: Some("EAGLECooling"),
        factory: spmhd_core::registry::Factory::Cooling(build),
    }
}

#[cfg(test)]
mod tests;
