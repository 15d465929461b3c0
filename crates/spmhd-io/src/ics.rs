//! SWIFT-format HDF5 initial conditions: reader and writer (`snapshot-format.md` §17,
//! swift-mhd-notes §1.3 and §4 "IC input names").
//!
//! [`read_ics`] reads what SWIFT's `read_ic_single` reads, with SWIFT's conventions:
//!
//! * `/Header`: `BoxSize` (3,) or a single value (cubic GADGET box), `NumPart_Total` +
//!   `NumPart_Total_HighWord` with 6 or 7 entries, `Flag_Entropy_ICs` (entropy ICs are
//!   refused), `NumFilesPerSnapshot` (must be 1), `Dimension` (must be 3), `Redshift`
//!   (checked against `a_begin` in cosmological runs, relative tolerance 1e-3);
//! * `/Units` (optional): every value is converted to the run's internal units;
//! * `PartType0`: `Coordinates`, `Velocities`, `Masses`, `ParticleIDs`, `SmoothingLength`
//!   (or `SmoothingLengths`), `InternalEnergy` (or `InternalEnergies`), optional `Density`
//!   (or `Densities`) and `MagneticFluxDensities` (mandatory in MHD runs);
//!   `PartType1` (dark matter) and `PartType4` (stars): `Coordinates`, `Velocities`,
//!   `Masses`, `ParticleIDs`. Any float width and any integer width for the IDs.
//!
//! Conventions (§17 table): coordinates and smoothing lengths comoving; velocities peculiar
//! `a dx/dt` (internal `v = a² dx/dt = a · v_pec`); `InternalEnergy` **physical**
//! (u_c = a^{3(γ−1)} u); `MagneticFluxDensities` **physical** (B_c = a^{3γ/2} B). A snapshot
//! (its datasets carry `a-scale exponent`) is accepted too: its `InternalEnergies` and
//! `MagneticFluxDensities` are first made physical with their own a-exponents.
//! `cleanup_h_factors` divides out GADGET's little-h (x·h^{−(m+l+t)}, BoxSize/h) and
//! `cleanup_velocity_factors` multiplies GADGET velocities by √a, as SWIFT does.
//!
//! Every value is validated ([`spmhd_core::error::DataError`], wrapped with the file and
//! dataset in [`IoError::Data`]).
//!
//! [`write_ics`] writes the same format (SWIFT's input names), atomically.

// Index loops over the structure-of-arrays particle store read better than zipped iterators.
#![allow(clippy::needless_range_loop)]

use crate::atomic::TempFile;
use crate::error::{h5, IoError};
use crate::h5util::{attr_num, set_cloexec, write_dataset};
use hdf5::types::TypeDescriptor;
use hdf5::{Dataset, Group};
use spmhd_core::config::Config;
use spmhd_core::error::DataError;
use spmhd_core::particles::{Collisionless, Gas, Particles, Vec3};
use spmhd_core::units::{dims, UnitSystem};
use std::path::Path;

/// The cosmological quantities the IC reader needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IcCosmology {
    /// `Cosmology:a_begin`: scale factor of the ICs.
    pub a_begin: f64,
    /// Reduced Hubble constant, for `cleanup_h_factors`.
    pub h: f64,
}

/// How to read and convert initial conditions (`InitialConditions:` section, §16).
#[derive(Clone, Debug, PartialEq)]
pub struct IcOptions {
    /// The run's internal unit system; values are converted into it when the file has `/Units`.
    pub units: UnitSystem,
    /// `InitialConditions:periodic`: wrap positions into the box; otherwise positions outside
    /// [0, L) are an error.
    pub periodic: bool,
    /// Adiabatic index γ (for the comoving internal energy and B).
    pub gamma: f64,
    /// `Some` in cosmological runs (a = `a_begin`), `None` otherwise (a = 1, h = 1).
    pub cosmology: Option<IcCosmology>,
    /// `InitialConditions:cleanup_h_factors`.
    pub cleanup_h_factors: bool,
    /// `InitialConditions:cleanup_velocity_factors`.
    pub cleanup_velocity_factors: bool,
    /// MHD run: `PartType0/MagneticFluxDensities` is mandatory and `gas.mhd` is allocated.
    pub mhd: bool,
    /// `InitialConditions:shift`, internal length units, added to every position.
    pub shift: Option<[f64; 3]>,
    /// `InitialConditions:smoothing_length_scaling`.
    pub smoothing_length_scaling: f64,
    /// Ignore the file's `ParticleIDs` (they may be absent) and number the particles
    /// 1, 2, … (gas, then dark matter, then stars), as SWIFT's `remap_ids`.
    pub remap_ids: bool,
}

impl IcOptions {
    /// Non-cosmological, periodic, pure hydro, γ = 5/3, no clean-ups.
    pub fn new(units: UnitSystem) -> Self {
        Self {
            units,
            periodic: true,
            gamma: 5.0 / 3.0,
            cosmology: None,
            cleanup_h_factors: false,
            cleanup_velocity_factors: false,
            mhd: false,
            shift: None,
            smoothing_length_scaling: 1.0,
            remap_ids: false,
        }
    }

    /// From a parsed parameter file; `cosmology` is `Some` in cosmological runs.
    pub fn from_config(cfg: &Config, cosmology: Option<IcCosmology>) -> Self {
        Self {
            units: cfg.units,
            periodic: cfg.ics.periodic,
            gamma: cfg.sph.adiabatic_index,
            cosmology,
            cleanup_h_factors: cfg.ics.cleanup_h_factors,
            cleanup_velocity_factors: cfg.ics.cleanup_velocity_factors,
            mhd: cfg.schemes.mhd != "none",
            shift: cfg.ics.shift,
            smoothing_length_scaling: cfg.ics.smoothing_length_scaling.unwrap_or(1.0),
            remap_ids: false,
        }
    }

    fn a(&self) -> f64 {
        self.cosmology.map_or(1.0, |c| c.a_begin)
    }
}

/// What [`read_ics`] returns.
#[derive(Clone, Debug)]
pub struct IcData {
    /// Particles in internal units and the code's variables: comoving x (wrapped when
    /// periodic), `v = v_full = a² dx/dt`, `u = u_full` comoving, `h`, masses, IDs, and `rho`
    /// when the file has densities (zero otherwise). `gas.mhd` is allocated when
    /// [`IcOptions::mhd`] is set; its `b_over_rho` is filled only if densities were read.
    pub particles: Particles,
    /// Comoving box size, internal units.
    pub box_size: [f64; 3],
    /// Comoving magnetic field B_c = a^{3γ/2} B_phys (internal units, gas order) if the file
    /// has `MagneticFluxDensities`. SWIFT divides it by the SPH density after the first
    /// density loop to obtain `b_over_rho`.
    pub b_initial: Option<Vec<[f64; 3]>>,
    /// True if the gas densities came from the file.
    pub has_density: bool,
    /// True if the file is one of our (or SWIFT's) snapshots rather than an IC file.
    pub from_snapshot: bool,
    /// The file's scale factor (`Header/Scale-factor`, or from `Header/Redshift`), if any.
    pub file_scale_factor: Option<f64>,
    /// The file's unit system if it has `/Units` (values were converted from it).
    pub file_units: Option<UnitSystem>,
}

/// Dataset descriptions: (name in the file, accepted alternative, unit exponents).
const COORDS: (&str, &str, [f64; 5]) = ("Coordinates", "Coordinates", dims::LENGTH);
const VELS: (&str, &str, [f64; 5]) = ("Velocities", "Velocities", dims::VELOCITY);
const MASSES: (&str, &str, [f64; 5]) = ("Masses", "Masses", dims::MASS);
const HSML: (&str, &str, [f64; 5]) = ("SmoothingLength", "SmoothingLengths", dims::LENGTH);
const UINT: (&str, &str, [f64; 5]) = ("InternalEnergy", "InternalEnergies", dims::ENERGY_PER_MASS);
const DENS: (&str, &str, [f64; 5]) = ("Density", "Densities", dims::DENSITY);
const BFIELD: (&str, &str, [f64; 5]) = ("MagneticFluxDensities", "MagneticFluxDensities", dims::MAGNETIC_FIELD);
/// Vector potential (SWIFT VPotential IC name; optional): B·L.
const AFIELD: (&str, &str, [f64; 5]) = ("MagneticVectorPotentials", "MagneticVectorPotentials", [1.0, 1.0, -2.0, -1.0, 0.0]);

/// Per-file reading context.
struct Reader<'a> {
    path: &'a Path,
    file: hdf5::File,
    opts: &'a IcOptions,
    /// factor × value converts the file's units to internal ones, given unit exponents.
    file_units: Option<UnitSystem>,
    from_snapshot: bool,
    file_a: f64,
    hubble_h: f64,
}

const CORRUPT_HINT: &str = "; the file may be truncated or corrupt: re-copy or regenerate it";

impl Reader<'_> {
    fn err_missing(&self, kind: &'static str, name: &str, fix: impl Into<String>) -> IoError {
        IoError::Missing { path: self.path.to_path_buf(), kind, name: name.into(), fix: fix.into() }
    }
    fn err_format(&self, name: &str, problem: impl Into<String>, fix: impl Into<String>) -> IoError {
        IoError::Format { path: self.path.to_path_buf(), name: name.into(), problem: problem.into(), fix: fix.into() }
    }
    fn err_h5(&self, object: &str, e: hdf5::Error) -> IoError {
        IoError::Hdf5 { path: self.path.to_path_buf(), object: object.into(), reason: e.to_string(), hint: CORRUPT_HINT.into() }
    }

    /// Unit conversion factor file → internal for exponents `e`, times SWIFT's h clean-up.
    fn factor(&self, e: [f64; 5]) -> f64 {
        let mut f = match &self.file_units {
            Some(fu) => fu.conversion(e) / self.opts.units.conversion(e),
            None => 1.0,
        };
        if self.opts.cleanup_h_factors {
            f *= self.hubble_h.powf(-(e[0] + e[1] + e[2]));
        }
        f
    }

    fn attr_f64s(&self, loc: &hdf5::Location, obj: &str, name: &str) -> Result<Option<Vec<f64>>, IoError> {
        if !loc.attr_names().map_err(|e| self.err_h5(obj, e))?.iter().any(|n| n == name) {
            return Ok(None);
        }
        let a = loc.attr(name).map_err(|e| self.err_h5(&format!("{obj}:{name}"), e))?;
        let v = a.read_raw::<f64>().map_err(|e| self.err_h5(&format!("{obj}:{name}"), e))?;
        Ok(Some(v))
    }

    fn attr_i64s(&self, loc: &hdf5::Location, obj: &str, name: &str) -> Result<Option<Vec<i64>>, IoError> {
        if !loc.attr_names().map_err(|e| self.err_h5(obj, e))?.iter().any(|n| n == name) {
            return Ok(None);
        }
        let a = loc.attr(name).map_err(|e| self.err_h5(&format!("{obj}:{name}"), e))?;
        let v = a.read_raw::<i64>().map_err(|e| self.err_h5(&format!("{obj}:{name}"), e))?;
        Ok(Some(v))
    }

    /// Opens dataset `name` (or `alt`) in `g`; `None` if neither exists.
    fn dataset(&self, g: &Group, gname: &str, name: &str, alt: &str) -> Result<Option<(Dataset, String)>, IoError> {
        for n in [name, alt] {
            if g.link_exists(n) {
                let full = format!("{gname}/{n}");
                let ds = g.dataset(n).map_err(|e| self.err_h5(&full, e))?;
                return Ok(Some((ds, full)));
            }
        }
        Ok(None)
    }

    /// Reads a float dataset of `n` rows and `ncomp` columns as f64 (any float width),
    /// checking its shape.
    fn read_floats(&self, ds: &Dataset, full: &str, n: usize, ncomp: usize) -> Result<Vec<f64>, IoError> {
        let shape = ds.shape();
        let ok = if ncomp == 1 { shape == [n] || shape == [n, 1] } else { shape == [n, ncomp] };
        if !ok {
            let want = if ncomp == 1 { format!("({n},)") } else { format!("({n}, {ncomp})") };
            return Err(self.err_format(
                &format!("dataset `{full}`"),
                format!("has shape {shape:?}, expected {want} (the header's NumPart_Total says {n} particles)"),
                "make the dataset lengths agree with Header/NumPart_Total",
            ));
        }
        match ds.dtype().and_then(|t| t.to_descriptor()) {
            Ok(TypeDescriptor::Float(_)) | Ok(TypeDescriptor::Integer(_)) | Ok(TypeDescriptor::Unsigned(_)) => {}
            Ok(other) => {
                return Err(self.err_format(&format!("dataset `{full}`"), format!("has type {other}"), "store it as a floating-point dataset"));
            }
            Err(e) => return Err(self.err_h5(full, e)),
        }
        if n == 0 {
            return Ok(Vec::new());
        }
        ds.read_raw::<f64>().map_err(|e| self.err_h5(full, e))
    }

    /// a-scale exponent of a dataset (snapshots only).
    fn a_exponent(&self, ds: &Dataset, full: &str) -> Result<f64, IoError> {
        Ok(self.attr_f64s(ds, full, "a-scale exponent")?.and_then(|v| v.first().copied()).unwrap_or(0.0))
    }

    fn read_ids(&self, g: &Group, gname: &str, n: usize, ptype: &'static str) -> Result<Vec<u64>, IoError> {
        let Some((ds, full)) = self.dataset(g, gname, "ParticleIDs", "ParticleIDs")? else {
            return Err(self.err_missing("dataset", &format!("{gname}/ParticleIDs"), "add unique particle IDs (unsigned integers), or read the file with ID remapping (IcOptions::remap_ids)"));
        };
        let shape = ds.shape();
        if !(shape == [n] || shape == [n, 1]) {
            return Err(self.err_format(&format!("dataset `{full}`"), format!("has shape {shape:?}, expected ({n},)"), "make the dataset lengths agree with Header/NumPart_Total"));
        }
        if n == 0 {
            return Ok(Vec::new());
        }
        match ds.dtype().and_then(|t| t.to_descriptor()).map_err(|e| self.err_h5(&full, e))? {
            TypeDescriptor::Unsigned(_) => ds.read_raw::<u64>().map_err(|e| self.err_h5(&full, e)),
            TypeDescriptor::Integer(_) => {
                let v = ds.read_raw::<i64>().map_err(|e| self.err_h5(&full, e))?;
                v.iter()
                    .enumerate()
                    .map(|(i, &x)| {
                        u64::try_from(x).map_err(|_| IoError::Data {
                            path: self.path.to_path_buf(),
                            dataset: full.clone(),
                            source: Box::new(DataError::BadValue { ptype, field: "ParticleIDs", index: i, id: 0, value: x.to_string(), fix: "particle IDs must be non-negative integers; renumber the particles" }),
                        })
                    })
                    .collect()
            }
            other => Err(self.err_format(&format!("dataset `{full}`"), format!("has type {other}"), "particle IDs must be stored as integers (u64)")),
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn bad(path: &Path, dataset: &str, ptype: &'static str, field: &'static str, index: usize, id: u64, value: impl std::fmt::Display, fix: &'static str) -> IoError {
    IoError::Data { path: path.to_path_buf(), dataset: dataset.into(), source: Box::new(DataError::BadValue { ptype, field, index, id, value: value.to_string(), fix }) }
}

/// Reads SWIFT-format initial conditions (or one of our snapshots) into internal units and
/// variables. See the module documentation for the conventions.
///
/// Errors ([`IoError`]) name the file, the dataset/attribute and the fix: missing file,
/// unreadable/truncated HDF5, missing mandatory datasets, wrong shapes, entropy or
/// multi-file ICs, a redshift that does not match `a_begin`, NaN/inf values, non-positive
/// masses or smoothing lengths, negative internal energies, duplicate IDs, and particles
/// outside a non-periodic box.
pub fn read_ics(path: &Path, opts: &IcOptions) -> Result<IcData, IoError> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => {}
        Ok(_) => return Err(IoError::fs_hint("read initial conditions", path, std::io::Error::other("not a regular file"), "set `InitialConditions:file_name` to an HDF5 file")),
        Err(e) => return Err(IoError::fs_hint("read initial conditions", path, e, "check `InitialConditions:file_name` (relative paths are relative to the working directory)")),
    }
    let file = hdf5::File::open(path).map_err(|e| IoError::Unreadable { path: path.to_path_buf(), reason: e.to_string() })?;
    set_cloexec(&file);
    if opts.gamma.is_nan() || opts.gamma <= 1.0 {
        return Err(IoError::input(path, "IcOptions::gamma", format!("is {}; the adiabatic index must be > 1", opts.gamma)));
    }
    let mut r = Reader { path, file, opts, file_units: None, from_snapshot: false, file_a: 1.0, hubble_h: opts.cosmology.map_or(1.0, |c| c.h) };

    // ---------------- Header ----------------
    if !r.file.link_exists("Header") {
        return Err(r.err_missing("group", "/Header", "an IC file needs /Header with BoxSize, NumPart_Total, NumPart_Total_HighWord and Flag_Entropy_ICs (snapshot-format.md §17)"));
    }
    let hdr = r.file.group("Header").map_err(|e| r.err_h5("/Header", e))?;
    let Some(bs) = r.attr_f64s(&hdr, "/Header", "BoxSize")? else {
        return Err(r.err_missing("attribute", "Header:BoxSize", "add the comoving box size, a single value (cube) or three values"));
    };
    let mut box_size = match bs.as_slice() {
        [l] => [*l; 3],
        [x, y, z] => [*x, *y, *z],
        _ => return Err(r.err_format("attribute `Header:BoxSize`", format!("has {} entries", bs.len()), "give one value (cubic box) or three")),
    };
    if !box_size.iter().all(|l| l.is_finite() && *l > 0.0) {
        return Err(r.err_format("attribute `Header:BoxSize`", format!("is {box_size:?}"), "every side must be positive and finite"));
    }
    let np = match r.attr_i64s(&hdr, "/Header", "NumPart_Total")? {
        Some(v) => v,
        None => match r.attr_i64s(&hdr, "/Header", "NumPart_ThisFile")? {
            Some(v) => {
                tracing::warn!("{}: Header:NumPart_Total missing, using NumPart_ThisFile", path.display());
                v
            }
            None => return Err(r.err_missing("attribute", "Header:NumPart_Total", "add the particle numbers per type (6 or 7 entries) and NumPart_Total_HighWord")),
        },
    };
    if np.is_empty() || np.len() > 7 {
        return Err(r.err_format("attribute `Header:NumPart_Total`", format!("has {} entries", np.len()), "give 6 (GADGET) or 7 (SWIFT) entries"));
    }
    let hw = r.attr_i64s(&hdr, "/Header", "NumPart_Total_HighWord")?.unwrap_or_default();
    let mut numpart = [0u64; 7];
    for (t, slot) in numpart.iter_mut().enumerate().take(np.len()) {
        let (lo, hi) = (np[t], hw.get(t).copied().unwrap_or(0));
        if lo < 0 || hi < 0 {
            return Err(r.err_format("attribute `Header:NumPart_Total`", format!("has a negative entry for type {t}"), "particle numbers must be non-negative"));
        }
        *slot = (lo as u64 & 0xFFFF_FFFF) + ((hi as u64) << 32);
    }
    if let Some(f) = r.attr_i64s(&hdr, "/Header", "Flag_Entropy_ICs")? {
        if f.first().copied().unwrap_or(0) != 0 {
            return Err(r.err_format(
                "attribute `Header:Flag_Entropy_ICs`",
                "is 1: the `InternalEnergy` column holds entropies",
                "convert entropies A to internal energies u = A rho^(gamma-1)/(gamma-1) and set Flag_Entropy_ICs to 0",
            ));
        }
    }
    if let Some(v) = r.attr_i64s(&hdr, "/Header", "NumFilesPerSnapshot")? {
        if v.first().copied().unwrap_or(1) != 1 {
            return Err(r.err_format("attribute `Header:NumFilesPerSnapshot`", format!("is {}", v[0]), "multi-file ICs are not supported: combine the files into one"));
        }
    }
    if let Some(v) = r.attr_i64s(&hdr, "/Header", "Dimension")? {
        if v.first().copied().unwrap_or(3) != 3 {
            return Err(r.err_format("attribute `Header:Dimension`", format!("is {}", v[0]), "this code runs in 3 dimensions; generate 3-D ICs"));
        }
    }
    let file_a = match r.attr_f64s(&hdr, "/Header", "Scale-factor")? {
        Some(v) if !v.is_empty() => Some(v[0]),
        _ => r.attr_f64s(&hdr, "/Header", "Redshift")?.and_then(|v| v.first().map(|z| 1.0 / (1.0 + z))),
    };
    if let (Some(c), Some(fa)) = (opts.cosmology, file_a) {
        // SWIFT: the ICs' redshift must match Cosmology:a_begin
        if fa.is_nan() || (fa - c.a_begin).abs() > 1e-3 * c.a_begin {
            return Err(r.err_format(
                "attribute `Header:Redshift`",
                format!("gives a = {fa} (z = {}), but Cosmology:a_begin = {} (z = {})", 1.0 / fa - 1.0, c.a_begin, 1.0 / c.a_begin - 1.0),
                "set `Cosmology:a_begin` to the scale factor of the ICs (relative tolerance 1e-3)",
            ));
        }
    }

    // ---------------- Units ----------------
    if r.file.link_exists("Units") {
        let ug = r.file.group("Units").map_err(|e| r.err_h5("/Units", e))?;
        let mut v = [0.0; 5];
        for (slot, name) in v.iter_mut().zip(["Unit mass in cgs (U_M)", "Unit length in cgs (U_L)", "Unit time in cgs (U_t)", "Unit current in cgs (U_I)", "Unit temperature in cgs (U_T)"]) {
            let Some(x) = r.attr_f64s(&ug, "/Units", name)? else {
                return Err(r.err_missing("attribute", &format!("Units:{name}"), "/Units must hold all five unit attributes, or be removed if the file is in internal units"));
            };
            *slot = x.first().copied().unwrap_or(f64::NAN);
            if !(slot.is_finite() && *slot > 0.0) {
                return Err(r.err_format(&format!("attribute `Units:{name}`"), format!("is {slot}"), "units must be positive and finite"));
            }
        }
        r.file_units = Some(UnitSystem { mass: v[0], length: v[1], velocity: v[1] / v[2], current: v[3], temperature: v[4] });
    }
    let lf = r.factor(dims::LENGTH);
    for l in &mut box_size {
        *l *= lf;
    }

    // snapshot or IC file? (datasets of a snapshot carry a-scale exponents, §17)
    r.from_snapshot = r.file.link_exists("PartType0/Coordinates") && {
        let ds = r.file.dataset("PartType0/Coordinates").map_err(|e| r.err_h5("PartType0/Coordinates", e))?;
        r.attr_f64s(&ds, "PartType0/Coordinates", "a-scale exponent")?.is_some()
    };
    r.file_a = file_a.unwrap_or(1.0);

    for (t, &n) in numpart.iter().enumerate() {
        if n > 0 && ![0, 1, 4].contains(&t) {
            let name = ["gas", "dark matter", "background dark matter", "sink", "star", "black hole", "neutrino"][t];
            return Err(r.err_format(&format!("Header:NumPart_Total[{t}]"), format!("is {n}: the file has {name} particles (PartType{t})"), "this code reads only PartType0 (gas), PartType1 (dark matter) and PartType4 (stars); remove the others"));
        }
    }
    let n_gas = numpart[0] as usize;
    let (n_dm, n_stars) = (numpart[1] as usize, numpart[4] as usize);

    // ---------------- particles ----------------
    let a = opts.a();
    let vfac = a * if opts.cleanup_velocity_factors { a.sqrt() } else { 1.0 };
    let mut gas = Gas::new(n_gas, opts.mhd);
    let mut b_initial = None;
    let mut has_density = false;
    if n_gas > 0 {
        let gname = "PartType0";
        let g = open_group(&r, gname, n_gas)?;
        let x = read_vec3(&r, &g, gname, COORDS, n_gas)?;
        let v = read_vec3(&r, &g, gname, VELS, n_gas)?;
        let m = read_scalar(&r, &g, gname, MASSES, n_gas)?;
        let Some((hds, hname)) = r.dataset(&g, gname, HSML.0, HSML.1)? else {
            return Err(r.err_missing("dataset", "PartType0/SmoothingLength", "add initial smoothing lengths (an estimate such as eta*(m/rho)^(1/3) is enough; they are iterated)"));
        };
        let hs = r.read_floats(&hds, &hname, n_gas, 1)?;
        let Some((uds, uname)) = r.dataset(&g, gname, UINT.0, UINT.1)? else {
            return Err(r.err_missing("dataset", "PartType0/InternalEnergy", "add the physical specific internal energies (SPH:initial_temperature can override the values, but the dataset must exist)"));
        };
        let us = r.read_floats(&uds, &uname, n_gas, 1)?;
        let u_alpha = if r.from_snapshot { r.a_exponent(&uds, &uname)? } else { 0.0 };
        let ids = if opts.remap_ids { (1..=n_gas as u64).collect() } else { r.read_ids(&g, gname, n_gas, "gas")? };
        let (hf, uf, mf) = (r.factor(dims::LENGTH) * opts.smoothing_length_scaling, r.factor(dims::ENERGY_PER_MASS), r.factor(dims::MASS));
        // physical u (snapshot: make physical with the dataset's own exponent), then comoving
        let u_to_c = r.file_a.powf(u_alpha) * a.powf(3.0 * (opts.gamma - 1.0)) * uf;
        for i in 0..n_gas {
            gas.id[i] = ids[i];
            gas.x[i] = x[i];
            gas.v[i] = v[i] * vfac;
            gas.v_full[i] = gas.v[i];
            gas.mass[i] = m[i] * mf;
            gas.h[i] = hs[i] * hf;
            gas.u[i] = us[i] * u_to_c;
            gas.u_full[i] = gas.u[i];
        }
        let p = path;
        for i in 0..n_gas {
            let id = gas.id[i];
            if !gas.mass[i].is_finite() || gas.mass[i] <= 0.0 {
                return Err(bad(p, "PartType0/Masses", "gas", "Masses", i, id, gas.mass[i], "masses must be positive and finite; fix the IC generator"));
            }
            if !gas.h[i].is_finite() || gas.h[i] <= 0.0 {
                return Err(bad(p, &hname, "gas", "SmoothingLength", i, id, gas.h[i], "smoothing lengths must be positive and finite; an estimate eta*(m/rho)^(1/3) is enough"));
            }
            if !gas.u[i].is_finite() || gas.u[i] < 0.0 {
                return Err(bad(p, &uname, "gas", "InternalEnergy", i, id, gas.u[i], "internal energies must be finite and non-negative"));
            }
            if !(gas.v[i].iter().all(|c| c.is_finite())) {
                return Err(bad(p, "PartType0/Velocities", "gas", "Velocities", i, id, format!("{:?}", [gas.v[i][0], gas.v[i][1], gas.v[i][2]]), "velocities must be finite"));
            }
        }
        if let Some((dds, dname)) = r.dataset(&g, gname, DENS.0, DENS.1)? {
            let rho = r.read_floats(&dds, &dname, n_gas, 1)?;
            let df = r.factor(dims::DENSITY);
            for i in 0..n_gas {
                gas.rho[i] = rho[i] * df;
                if !gas.rho[i].is_finite() || gas.rho[i] < 0.0 {
                    return Err(bad(p, &dname, "gas", "Density", i, gas.id[i], gas.rho[i], "densities must be finite and non-negative (or remove the optional dataset)"));
                }
            }
            has_density = gas.rho.iter().all(|&r| r > 0.0);
        }
        match r.dataset(&g, gname, BFIELD.0, BFIELD.1)? {
            Some((bds, bname)) => {
                let b = read_floats3(&r, &bds, &bname, n_gas)?;
                let alpha = if r.from_snapshot { r.a_exponent(&bds, &bname)? } else { 0.0 };
                // physical B, then B_c = a^{3γ/2} B_phys (SWIFT mhd_convert_quantities)
                let f = r.file_a.powf(alpha) * a.powf(1.5 * opts.gamma) * r.factor(dims::MAGNETIC_FIELD);
                let mut out = Vec::with_capacity(n_gas);
                for (i, bi) in b.iter().enumerate() {
                    let bc = [bi[0] * f, bi[1] * f, bi[2] * f];
                    if !bc.iter().all(|c| c.is_finite()) {
                        return Err(bad(p, &bname, "gas", "MagneticFluxDensities", i, gas.id[i], format!("{bc:?}"), "magnetic fields must be finite"));
                    }
                    out.push(bc);
                }
                if let Some(mhd) = gas.mhd.as_mut() {
                    if has_density {
                        for i in 0..n_gas {
                            mhd.b_over_rho[i] = Vec3::from(out[i]) / gas.rho[i];
                            mhd.b_over_rho_full[i] = mhd.b_over_rho[i];
                        }
                    }
                }
                b_initial = Some(out);
            }
            None if opts.mhd => {
                return Err(r.err_missing("dataset", "PartType0/MagneticFluxDensities", "MHD runs need the initial physical magnetic field (N, 3); write zeros for an unmagnetised start"));
            }
            None => {}
        }
        // Optional vector potential for `Schemes:mhd: vector-potential` (SWIFT VPotential reads
        // it alongside B): physical A at a_begin, then A_c = a^{3γ/2−1} A_phys (B_c = ∇_c × A_c
        // with ∇_c = a∇). It must describe B minus its mean in a periodic box (mhd::vector_potential).
        if let (Some((ads, aname)), Some(mhd)) = (r.dataset(&g, gname, AFIELD.0, AFIELD.1)?, gas.mhd.as_mut()) {
            let av = read_floats3(&r, &ads, &aname, n_gas)?;
            let alpha = if r.from_snapshot { r.a_exponent(&ads, &aname)? } else { 0.0 };
            let f = r.file_a.powf(alpha) * a.powf(1.5 * opts.gamma - 1.0) * r.factor(AFIELD.2);
            mhd.a_vec = Vec::with_capacity(n_gas);
            for (i, ai) in av.iter().enumerate() {
                let ac = Vec3::new(ai[0], ai[1], ai[2]) * f;
                if !ac.iter().all(|c| c.is_finite()) {
                    return Err(bad(p, &aname, "gas", "MagneticVectorPotentials", i, gas.id[i], format!("{:?}", [ac[0], ac[1], ac[2]]), "vector potentials must be finite"));
                }
                mhd.a_vec.push(ac);
            }
        }
    }
    let dm = read_collisionless(&r, "PartType1", n_dm, "dark matter", vfac, if opts.remap_ids { n_gas as u64 } else { u64::MAX })?;
    let stars = read_collisionless(&r, "PartType4", n_stars, "star", vfac, if opts.remap_ids { (n_gas + n_dm) as u64 } else { u64::MAX })?;
    let mut particles = Particles { gas, dm, stars };

    // ---------------- positions: shift, box check / wrap ----------------
    let shift = opts.shift.unwrap_or([0.0; 3]);
    place(path, "PartType0/Coordinates", "gas", &mut particles.gas.x, &particles.gas.id, shift, box_size, opts.periodic)?;
    place(path, "PartType1/Coordinates", "dark matter", &mut particles.dm.x, &particles.dm.id, shift, box_size, opts.periodic)?;
    place(path, "PartType4/Coordinates", "star", &mut particles.stars.x, &particles.stars.id, shift, box_size, opts.periodic)?;

    check_unique_ids(&r, &particles)?;
    let from_snapshot = r.from_snapshot;
    let file_units = r.file_units;
    Ok(IcData { particles, box_size, b_initial, has_density, from_snapshot, file_scale_factor: file_a, file_units })
}

fn open_group(r: &Reader, gname: &str, n: usize) -> Result<Group, IoError> {
    if !r.file.link_exists(gname) {
        return Err(r.err_missing("group", &format!("/{gname}"), format!("Header:NumPart_Total says {n} particles of this type; add the group or set the count to 0")));
    }
    r.file.group(gname).map_err(|e| r.err_h5(&format!("/{gname}"), e))
}

fn read_floats3(r: &Reader, ds: &Dataset, full: &str, n: usize) -> Result<Vec<[f64; 3]>, IoError> {
    let v = r.read_floats(ds, full, n, 3)?;
    Ok(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

fn read_vec3(r: &Reader, g: &Group, gname: &str, d: (&str, &str, [f64; 5]), n: usize) -> Result<Vec<Vec3>, IoError> {
    let Some((ds, full)) = r.dataset(g, gname, d.0, d.1)? else {
        return Err(r.err_missing("dataset", &format!("{gname}/{}", d.0), format!("add `{}` with shape (N, 3)", d.0)));
    };
    let f = r.factor(d.2);
    Ok(read_floats3(r, &ds, &full, n)?.into_iter().map(|c| Vec3::new(c[0] * f, c[1] * f, c[2] * f)).collect())
}

fn read_scalar(r: &Reader, g: &Group, gname: &str, d: (&str, &str, [f64; 5]), n: usize) -> Result<Vec<f64>, IoError> {
    let Some((ds, full)) = r.dataset(g, gname, d.0, d.1)? else {
        let fix = if d.0 == "Masses" { "per-particle masses are required (Header/MassTable is not used, as in SWIFT)".to_string() } else { format!("add `{}` with shape (N,)", d.0) };
        return Err(r.err_missing("dataset", &format!("{gname}/{}", d.0), fix));
    };
    r.read_floats(&ds, &full, n, 1)
}

/// Dark matter or stars; `id_base` = u64::MAX reads IDs, otherwise numbers them from id_base+1.
fn read_collisionless(r: &Reader, gname: &str, n: usize, ptype: &'static str, vfac: f64, id_base: u64) -> Result<Collisionless, IoError> {
    let mut c = Collisionless::new(n);
    if n == 0 {
        return Ok(c);
    }
    let g = open_group(r, gname, n)?;
    let x = read_vec3(r, &g, gname, COORDS, n)?;
    let v = read_vec3(r, &g, gname, VELS, n)?;
    let m = read_scalar(r, &g, gname, MASSES, n)?;
    let ids = if id_base == u64::MAX { r.read_ids(&g, gname, n, ptype)? } else { (id_base + 1..=id_base + n as u64).collect() };
    let mf = r.factor(dims::MASS);
    let mds = format!("{gname}/Masses");
    for i in 0..n {
        c.id[i] = ids[i];
        c.x[i] = x[i];
        c.v_full[i] = v[i] * vfac;
        c.mass[i] = m[i] * mf;
        if !c.mass[i].is_finite() || c.mass[i] <= 0.0 {
            return Err(bad(r.path, &mds, ptype, "Masses", i, c.id[i], c.mass[i], "masses must be positive and finite; fix the IC generator"));
        }
        if !c.v_full[i].iter().all(|x| x.is_finite()) {
            return Err(bad(r.path, &format!("{gname}/Velocities"), ptype, "Velocities", i, c.id[i], format!("{:?}", [v[i][0], v[i][1], v[i][2]]), "velocities must be finite"));
        }
    }
    Ok(c)
}

/// Unit-converted positions are shifted, then wrapped (periodic) or checked against the box.
#[allow(clippy::too_many_arguments)]
fn place(path: &Path, dataset: &str, ptype: &'static str, x: &mut [Vec3], ids: &[u64], shift: [f64; 3], l: [f64; 3], periodic: bool) -> Result<(), IoError> {
    for (i, p) in x.iter_mut().enumerate() {
        for k in 0..3 {
            p[k] += shift[k];
        }
        if !p.iter().all(|c| c.is_finite()) {
            return Err(bad(path, dataset, ptype, "Coordinates", i, ids[i], format!("{:?}", [p[0], p[1], p[2]]), "positions must be finite"));
        }
        if periodic {
            for k in 0..3 {
                let mut w = p[k].rem_euclid(l[k]);
                if w >= l[k] {
                    w = 0.0;
                }
                p[k] = w;
            }
        } else if (0..3).any(|k| p[k] < 0.0 || p[k] >= l[k]) {
            return Err(IoError::Data { path: path.to_path_buf(), dataset: dataset.into(), source: Box::new(DataError::OutsideBox { ptype, index: i, id: ids[i], pos: [p[0], p[1], p[2]], size: l }) });
        }
    }
    Ok(())
}

fn check_unique_ids(r: &Reader, p: &Particles) -> Result<(), IoError> {
    let mut all: Vec<(u64, &'static str, usize)> = Vec::with_capacity(p.gas.id.len() + p.dm.id.len() + p.stars.id.len());
    all.extend(p.gas.id.iter().enumerate().map(|(i, &id)| (id, "PartType0", i)));
    all.extend(p.dm.id.iter().enumerate().map(|(i, &id)| (id, "PartType1", i)));
    all.extend(p.stars.id.iter().enumerate().map(|(i, &id)| (id, "PartType4", i)));
    all.sort_unstable();
    for w in all.windows(2) {
        if w[0].0 == w[1].0 {
            return Err(r.err_format(
                "dataset `ParticleIDs`",
                format!("has the ID {} twice ({} particle {} and {} particle {})", w[0].0, w[0].1, w[0].2, w[1].1, w[1].2),
                "IDs must be unique across all particle types: renumber them, or read the file with ID remapping (IcOptions::remap_ids)",
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// writer
// ---------------------------------------------------------------------------------------------

/// Writes `p` as a SWIFT-format IC file (§17, SWIFT's input dataset names), atomically
/// (temporary file + rename).
///
/// The arrays are written verbatim in the IC conventions, which coincide with the code's
/// variables when a = 1: `Coordinates` = `x` (comoving), `Velocities` = gas `v` / collisionless
/// `v_full` (peculiar a·dx/dt), `InternalEnergy` = `u` (physical), `SmoothingLength` = `h`,
/// `Masses`, `ParticleIDs`, `Density` = `rho` when every density is positive, and
/// `MagneticFluxDensities` = `b` (physical B) when given, `MagneticVectorPotentials` = the
/// particles' vector potential when they carry one. For a cosmological IC at a ≠ 1
/// fill the arrays with the IC-convention values (physical u and B, peculiar velocities).
/// All floats are stored as f64; `/Units` holds `units`.
pub fn write_ics(path: &Path, p: &Particles, box_size: [f64; 3], units: &UnitSystem, b: Option<&[[f64; 3]]>) -> Result<(), IoError> {
    let g = &p.gas;
    let n = g.x.len();
    for (what, len) in [("gas.id", g.id.len()), ("gas.v", g.v.len()), ("gas.mass", g.mass.len()), ("gas.h", g.h.len()), ("gas.u", g.u.len()), ("gas.rho", g.rho.len())] {
        if len != n {
            return Err(IoError::input(path, what, format!("has {len} entries but gas.x has {n}")));
        }
    }
    if let Some(b) = b {
        if b.len() != n {
            return Err(IoError::input(path, "b (magnetic field)", format!("has {} entries but there are {n} gas particles", b.len())));
        }
    }
    for (name, c) in [("dm", &p.dm), ("stars", &p.stars)] {
        let m = c.x.len();
        for (what, len) in [("id", c.id.len()), ("v_full", c.v_full.len()), ("mass", c.mass.len())] {
            if len != m {
                return Err(IoError::input(path, format!("{name}.{what}"), format!("has {len} entries but {name}.x has {m}")));
            }
        }
    }
    if !box_size.iter().all(|l| l.is_finite() && *l > 0.0) {
        return Err(IoError::input(path, "box_size", format!("is {box_size:?}; every side must be positive and finite")));
    }
    let tmp = TempFile::new(path)?;
    let file = hdf5::File::create(&tmp.tmp).map_err(|e| IoError::Hdf5 {
        path: tmp.tmp.clone(),
        object: "/".into(),
        reason: e.to_string(),
        hint: "; check that the directory is writable and the disk is not full".into(),
    })?;
    set_cloexec(&file);
    write_ic_contents(path, &file, p, box_size, units, b)?;
    file.close().map_err(h5(path, "/ (closing the file)"))?;
    tmp.commit()
}

fn flat(v: &[Vec3]) -> Vec<f64> {
    v.iter().flat_map(|x| [x[0], x[1], x[2]]).collect()
}

fn write_ic_contents(path: &Path, file: &hdf5::File, p: &Particles, box_size: [f64; 3], units: &UnitSystem, b: Option<&[[f64; 3]]>) -> Result<(), IoError> {
    let mut numpart = [0i64; 7];
    numpart[0] = p.gas.x.len() as i64;
    numpart[1] = p.dm.x.len() as i64;
    numpart[4] = p.stars.x.len() as i64;
    let low: Vec<u32> = numpart.iter().map(|&n| (n as u64 & 0xFFFF_FFFF) as u32).collect();
    let high: Vec<u32> = numpart.iter().map(|&n| ((n as u64) >> 32) as u32).collect();
    let hdr = file.create_group("Header").map_err(h5(path, "/Header"))?;
    let res: hdf5::Result<()> = (|| {
        attr_num(&hdr, "BoxSize", &box_size)?;
        attr_num(&hdr, "NumPart_ThisFile", &numpart)?;
        attr_num(&hdr, "NumPart_Total", &low)?;
        attr_num(&hdr, "NumPart_Total_HighWord", &high)?;
        attr_num(&hdr, "MassTable", &[0f64; 7])?;
        attr_num(&hdr, "Flag_Entropy_ICs", &[0u32; 7])?;
        attr_num(&hdr, "NumFilesPerSnapshot", &[1i32])?;
        attr_num(&hdr, "Dimension", &[3i32])?;
        Ok(())
    })();
    res.map_err(h5(path, "/Header"))?;
    let ug = file.create_group("Units").map_err(h5(path, "/Units"))?;
    let res: hdf5::Result<()> = (|| {
        attr_num(&ug, "Unit mass in cgs (U_M)", &[units.mass])?;
        attr_num(&ug, "Unit length in cgs (U_L)", &[units.length])?;
        attr_num(&ug, "Unit time in cgs (U_t)", &[units.time()])?;
        attr_num(&ug, "Unit current in cgs (U_I)", &[units.current])?;
        attr_num(&ug, "Unit temperature in cgs (U_T)", &[units.temperature])?;
        Ok(())
    })();
    res.map_err(h5(path, "/Units"))?;

    let ds = |g: &Group, gname: &str, name: &str, data: &[f64], ncomp: usize| -> Result<(), IoError> {
        write_dataset(g, name, data, ncomp, 0).map(|_| ()).map_err(h5(path, format!("/{gname}/{name}")))
    };
    let ids = |g: &Group, gname: &str, data: &[u64]| -> Result<(), IoError> {
        write_dataset(g, "ParticleIDs", data, 1, 0).map(|_| ()).map_err(h5(path, format!("/{gname}/ParticleIDs")))
    };
    let gas = &p.gas;
    if !gas.x.is_empty() {
        let gn = "PartType0";
        let g = file.create_group(gn).map_err(h5(path, "/PartType0"))?;
        ds(&g, gn, "Coordinates", &flat(&gas.x), 3)?;
        ds(&g, gn, "Velocities", &flat(&gas.v), 3)?;
        ds(&g, gn, "Masses", &gas.mass, 1)?;
        ds(&g, gn, "SmoothingLength", &gas.h, 1)?;
        ds(&g, gn, "InternalEnergy", &gas.u, 1)?;
        ids(&g, gn, &gas.id)?;
        if gas.rho.iter().all(|&r| r > 0.0) {
            ds(&g, gn, "Density", &gas.rho, 1)?;
        }
        if let Some(b) = b {
            ds(&g, gn, "MagneticFluxDensities", &b.iter().flatten().copied().collect::<Vec<_>>(), 3)?;
        }
        // The vector potential of the vector-potential scheme, when the particles carry one.
        let n = gas.x.len();
        if let Some(m) = gas.mhd.as_ref().filter(|m| m.a_vec.len() == n || m.a_vec.len() == 2 * n) {
            ds(&g, gn, "MagneticVectorPotentials", &m.a_vec[..n].iter().flat_map(|a| [a[0], a[1], a[2]]).collect::<Vec<_>>(), 3)?;
        }
    }
    for (gn, c) in [("PartType1", &p.dm), ("PartType4", &p.stars)] {
        if c.x.is_empty() {
            continue;
        }
        let g = file.create_group(gn).map_err(h5(path, format!("/{gn}")))?;
        ds(&g, gn, "Coordinates", &flat(&c.x), 3)?;
        ds(&g, gn, "Velocities", &flat(&c.v_full), 3)?;
        ds(&g, gn, "Masses", &c.mass, 1)?;
        ids(&g, gn, &c.id)?;
    }
    Ok(())
}
