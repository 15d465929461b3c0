//! Cooling tables in the per-redshift HDF5 layout of Wiersma, Schaye & Smith (2009), as read
//! by SWIFT's EAGLE cooling (`swift-mhd-notes.md` §7.1): a generator that fills them from
//! [`super::rates`] plus a documented metal-line approximation, and a reader that loads such
//! files (generated or the real CLOUDY tables) and interpolates.
//!
//! # Layout written (one file `z_%.3f.hdf5` per redshift, plus `redshifts.dat`)
//! All rates are Λ_net/n_H² in erg cm³ s⁻¹, **positive for net cooling** (Wiersma's sign; SWIFT
//! flips it on load). Grids are log10 except the helium mass fractions. Arrays are float32,
//! row-major with the last index fastest.
//! * `/Header/Number_of_temperature_bins`, `Number_of_density_bins`,
//!   `Number_of_helium_fractions`, `Number_of_metals` (9), `Redshift`;
//!   `/Header/Abundances/Number_of_abundances` (11), `/Header/Abundances/Solar_mass_fractions`
//!   (H, He, C, N, O, Ne, Mg, Si, S, Ca, Fe).
//! * `/Solar/Temperature_bins` [log10 K], `/Solar/Hydrogen_density_bins` [log10 cm⁻³],
//!   `/Metal_free/Helium_mass_fraction_bins`, `/Metal_free/Temperature/Energy_density_bins`
//!   [log10 erg g⁻¹].
//! * `/<Element>/Net_Cooling` [T, n_H] for Carbon … Iron.
//! * `/Metal_free/Net_Cooling` [He, T, n_H]; `/Metal_free/Electron_density_over_n_h`
//!   [He, T, n_H]; `/Metal_free/Temperature/Temperature` [He, u, n_H] (linear K, the u → T map).
//! * `/Solar/Electron_density_over_n_h` [T, n_H].
//!
//! The notes list the metal-free n_e table as [He, u, n_H]; SWIFT interpolates it on the same
//! temperature index as the net cooling, and with N_u = N_T the shapes agree, so it is written
//! on the temperature grid here.
//!
//! # Rate assembled by the reader (Wiersma et al. 2009 eq. 3, SWIFT `eagle_cooling_rate`)
//! Λ/n_H² = Λ_H+He(z, n_H, Y, T) + Σ_el Λ_el(z, n_H, T) · (n_e/n_H)/(n_e/n_H)_⊙ ·
//! (n_el/n_H)/(n_el/n_H)_⊙, each table interpolated linearly in (log n_H, Y, log T) and
//! linearly in z between the two bracketing files. Queries outside a grid are clamped to its
//! edge (as SWIFT does); redshifts outside the loaded range use the nearest file.
//!
//! # Metal-line approximation used by the generator (not real element-by-element cooling)
//! The total solar-abundance metal cooling is the **collisional-ionisation-equilibrium
//! "metals only" curve of Wiersma et al. (2009)** (their CLOUDY 07.02 CIE table, column
//! "Lambda/n_H^2 (metals only)"), sampled at the ≈0.1–0.2 dex nodes in [`METAL_CIE_NODES`]
//! and interpolated linearly in (log T, log Λ). It depends on T only: the suppression of
//! metal cooling by photo-ionisation at T ≲ 10⁵·⁵ K and any n_H dependence are **not**
//! modelled, so metal-enriched photo-ionised gas cools somewhat too fast below ~10⁵ K. The
//! curve is split over the nine elements in proportion to their solar mass fractions
//! (Asplund et al. 2009 photospheric abundances), so only the solar-scaled sum is meaningful:
//! for solar-scaled abundances the reader returns exactly Λ_metal,⊙(T) · Z/Z_⊙ (times the
//! n_e ratio, ≈ 1 for the primordial He range), i.e. the metal term scales linearly in Z/Z_⊙.

use std::fmt;
use std::path::{Path, PathBuf};

use super::rates::{self, UvBackground, HE_OVER_H_MASS};

/// Element groups written per file (SWIFT's order).
pub const ELEMENT_NAMES: [&str; 9] =
    ["Carbon", "Nitrogen", "Oxygen", "Neon", "Magnesium", "Silicon", "Sulphur", "Calcium", "Iron"];

/// Asplund, Grevesse, Sauval & Scott (2009, ARA&A 47, 481) Table 1 photospheric
/// log ε = 12 + log(n_el/n_H) for H, He, C, N, O, Ne, Mg, Si, S, Ca, Fe.
const ASPLUND09_LOG_EPS: [f64; 11] = [12.0, 10.93, 8.43, 7.83, 8.69, 7.93, 7.60, 7.51, 7.12, 6.34, 7.50];
/// Atomic masses [u] in the same order.
const ATOMIC_MASS: [f64; 11] =
    [1.00794, 4.002602, 12.0107, 14.0067, 15.9994, 20.1797, 24.305, 28.0855, 32.065, 40.078, 55.845];

/// Solar mass fractions (H, He, C, N, O, Ne, Mg, Si, S, Ca, Fe) from Asplund et al. (2009),
/// renormalised so that H + He + the nine metals sum to 1.
pub fn solar_mass_fractions() -> [f64; 11] {
    let mut w = [0.0; 11];
    for i in 0..11 {
        w[i] = ATOMIC_MASS[i] * 10f64.powf(ASPLUND09_LOG_EPS[i] - 12.0);
    }
    let s: f64 = w.iter().sum();
    w.map(|x| x / s)
}

/// (log10 T [K], log10 Λ_metals,⊙/n_H² [erg cm³ s⁻¹]) nodes of the Wiersma et al. (2009) CIE
/// "metals only" column (see module docs). Values are log10 of the tabulated numbers at the
/// table temperatures nearest to the node spacing.
pub const METAL_CIE_NODES: &[(f64, f64)] = &[
    (2.0000, -26.904), // 100 K, 1.2468e-27
    (3.0145, -26.027), // 1.0338e3, 9.3936e-27
    (3.4719, -25.759), // 2.9645e3, 1.7407e-26
    (3.7106, -25.619), // 5.1363e3, 2.4023e-26
    (3.8499, -25.543), // 7.0777e3, 2.8627e-26
    (3.9494, -25.444), // 8.8992e3, 3.5928e-26
    (3.9891, -25.384), // 9.7529e3, 4.1329e-26
    (4.0090, -25.322), // 1.0210e4, 4.7696e-26
    (4.0289, -25.191), // 1.0688e4, 6.4449e-26
    (4.0488, -24.974), // 1.1189e4, 1.0606e-25
    (4.0687, -24.686), // 1.1714e4, 2.0629e-25
    (4.0886, -24.362), // 1.2263e4, 4.3448e-25
    (4.1085, -24.039), // 1.2837e4, 9.1325e-25
    (4.1284, -23.745), // 1.3439e4, 1.7968e-24
    (4.1483, -23.474), // 1.4069e4, 3.3577e-24
    (4.1682, -23.240), // 1.4728e4, 5.7551e-24
    (4.1880, -23.048), // 1.5419e4, 8.9603e-24
    (4.2079, -22.901), // 1.6141e4, 1.2561e-23
    (4.2278, -22.795), // 1.6898e4, 1.6036e-23
    (4.2676, -22.675), // 1.8519e4, 2.1155e-23
    (4.3074, -22.605), // 2.0295e4, 2.4838e-23
    (4.3870, -22.464), // 2.4376e4, 3.4322e-23
    (4.4665, -22.295), // 2.9277e4, 5.0715e-23
    (4.5461, -22.118), // 3.5163e4, 7.6206e-23
    (4.6256, -21.949), // 4.2233e4, 1.1256e-22
    (4.7052, -21.791), // 5.0725e4, 1.6175e-22
    (4.7848, -21.647), // 6.0923e4, 2.2554e-22
    (4.8643, -21.515), // 7.3173e4, 3.0532e-22
    (4.9439, -21.411), // 8.7885e4, 3.8779e-22
    (5.0036, -21.358), // 1.0083e5, 4.3832e-22
    (5.0633, -21.344), // 1.1568e5, 4.5284e-22
    (5.1230, -21.349), // 1.3272e5, 4.4743e-22
    (5.1826, -21.332), // 1.5227e5, 4.6595e-22
    (5.2423, -21.308), // 1.7470e5, 4.9223e-22
    (5.3020, -21.295), // 2.0043e5, 5.0742e-22
    (5.3616, -21.284), // 2.2995e5, 5.1977e-22
    (5.4213, -21.317), // 2.6382e5, 4.8160e-22
    (5.4810, -21.456), // 3.0268e5, 3.5008e-22
    (5.5407, -21.618), // 3.4726e5, 2.4116e-22
    (5.6004, -21.698), // 3.9841e5, 2.0041e-22
    (5.6600, -21.720), // 4.5709e5, 1.9040e-22
    (5.7197, -21.734), // 5.2442e5, 1.8464e-22
    (5.7794, -21.769), // 6.0166e5, 1.7005e-22
    (5.8390, -21.807), // 6.9028e5, 1.5587e-22
    (5.8987, -21.813), // 7.9195e5, 1.5398e-22
    (5.9584, -21.803), // 9.0860e5, 1.5749e-22
    (6.0180, -21.806), // 1.0424e6, 1.5647e-22
    (6.0777, -21.827), // 1.1960e6, 1.4884e-22
    (6.1374, -21.863), // 1.3721e6, 1.3720e-22
    (6.1970, -21.919), // 1.5742e6, 1.2064e-22
    (6.2567, -22.011), // 1.8061e6, 9.7614e-23
    (6.3164, -22.132), // 2.0721e6, 7.3756e-23
    (6.3761, -22.252), // 2.3773e6, 5.5934e-23
    (6.4357, -22.359), // 2.7275e6, 4.3782e-23
    (6.4954, -22.461), // 3.1292e6, 3.4578e-23
    (6.5551, -22.554), // 3.5901e6, 2.7935e-23
    (6.6147, -22.623), // 4.1189e6, 2.3825e-23
    (6.6744, -22.665), // 4.7256e6, 2.1614e-23
    (6.7341, -22.685), // 5.4217e6, 2.0649e-23
    (6.7938, -22.689), // 6.2202e6, 2.0466e-23
    (6.8535, -22.682), // 7.1364e6, 2.0801e-23
    (6.9131, -22.674), // 8.1876e6, 2.1197e-23
    (6.9728, -22.674), // 9.3935e6, 2.1176e-23
    (7.0325, -22.692), // 1.0777e7, 2.0350e-23
    (7.0922, -22.733), // 1.2365e7, 1.8512e-23
    (7.1519, -22.802), // 1.4186e7, 1.5780e-23
    (7.2115, -22.895), // 1.6275e7, 1.2731e-23
    (7.2712, -22.997), // 1.8672e7, 1.0065e-23
    (7.3309, -23.091), // 2.1423e7, 8.1166e-24
    (7.3905, -23.169), // 2.4578e7, 6.7762e-24
    (7.4502, -23.231), // 2.8198e7, 5.8705e-24
    (7.5099, -23.279), // 3.2352e7, 5.2572e-24
    (7.5696, -23.314), // 3.7117e7, 4.8527e-24
    (7.6293, -23.339), // 4.2584e7, 4.5860e-24
    (7.6889, -23.355), // 4.8856e7, 4.4190e-24
    (7.7486, -23.364), // 5.6052e7, 4.3261e-24
    (7.8083, -23.368), // 6.4308e7, 4.2898e-24
    (7.8679, -23.367), // 7.3780e7, 4.2952e-24
    (7.9276, -23.364), // 8.4647e7, 4.3274e-24
    (8.0072, -23.357), // 1.0167e8, 4.3909e-24
    (8.0868, -23.347), // 1.2211e8, 4.5002e-24
    (8.1663, -23.336), // 1.4666e8, 4.6139e-24
    (8.2459, -23.325), // 1.7615e8, 4.7341e-24
    (8.3255, -23.313), // 2.1156e8, 4.8678e-24
    (8.4050, -23.299), // 2.5410e8, 5.0221e-24
    (8.4846, -23.284), // 3.0519e8, 5.2014e-24
    (8.5641, -23.262), // 3.6655e8, 5.4696e-24
    (8.6437, -23.237), // 4.4025e8, 5.7926e-24
    (8.7233, -23.211), // 5.2877e8, 6.1562e-24
    (8.8028, -23.183), // 6.3508e8, 6.5605e-24
    (8.8824, -23.155), // 7.6277e8, 7.0044e-24
    (8.9620, -23.126), // 9.1614e8, 7.4873e-24
    (8.9818, -23.118), // 9.5907e8, 7.6142e-24
];

/// Solar-abundance metal-line cooling Λ_metals,⊙/n_H² [erg cm³ s⁻¹] of the approximation
/// (module docs); constant extrapolation beyond the node range.
pub fn metal_cooling_solar(t: f64) -> f64 {
    let lt = t.log10();
    let n = METAL_CIE_NODES;
    if lt <= n[0].0 {
        return 10f64.powf(n[0].1);
    }
    if lt >= n[n.len() - 1].0 {
        return 10f64.powf(n[n.len() - 1].1);
    }
    let i = n.partition_point(|p| p.0 <= lt) - 1;
    let (x0, y0) = n[i];
    let (x1, y1) = n[i + 1];
    10f64.powf(y0 + (y1 - y0) * (lt - x0) / (x1 - x0))
}

/// Axes of the generated tables.
#[derive(Debug, Clone, PartialEq)]
pub struct TableGrid {
    pub log_t: Vec<f64>,
    pub log_nh: Vec<f64>,
    /// Helium mass fractions Y of the metal-free tables.
    pub he_fractions: Vec<f64>,
    pub log_u: Vec<f64>,
    pub redshifts: Vec<f64>,
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    (0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect()
}

impl TableGrid {
    /// The Wiersma et al. (2009) dimensions: 176 temperatures (log T = 2…9, Δ = 0.04), 41
    /// densities (log n_H = −8…0, Δ = 0.2), 7 helium fractions (Y = 0.238…0.298, i.e. their
    /// n_He/n_H = 0.0787…0.107) and 176 energies (log u = 10…17.5), at the given redshifts.
    pub fn wiersma(redshifts: Vec<f64>) -> Self {
        Self {
            log_t: linspace(2.0, 9.0, 176),
            log_nh: linspace(-8.0, 0.0, 41),
            he_fractions: linspace(0.238, 0.298, 7),
            log_u: linspace(10.0, 17.5, 176),
            redshifts,
        }
    }
}

/// Error of table I/O.
#[derive(Debug)]
pub enum TableError {
    Io(PathBuf, std::io::Error),
    Hdf5(PathBuf, String),
    Format(PathBuf, String),
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TableError::Io(p, e) => write!(f, "{}: {e}", p.display()),
            TableError::Hdf5(p, e) => write!(f, "{}: HDF5: {e}", p.display()),
            TableError::Format(p, e) => write!(f, "{}: {e}", p.display()),
        }
    }
}

impl std::error::Error for TableError {}

/// File name of the table for redshift `z` (`printf("z_%1.3f.hdf5")`).
pub fn table_file_name(z: f64) -> String {
    format!("z_{z:.3}.hdf5")
}

/// One redshift's tables, all stored as f64, index order as in the file.
#[derive(Debug, Clone)]
pub struct TableSlice {
    pub redshift: f64,
    pub log_t: Vec<f64>,
    pub log_nh: Vec<f64>,
    pub he_fractions: Vec<f64>,
    pub log_u: Vec<f64>,
    pub solar_mass_fractions: Vec<f64>,
    /// [He][T][n_H]
    pub metal_free_net: Vec<f64>,
    /// [He][T][n_H]
    pub metal_free_ne: Vec<f64>,
    /// [He][u][n_H], linear K.
    pub metal_free_temperature: Vec<f64>,
    /// [T][n_H]
    pub solar_ne: Vec<f64>,
    /// [element][T][n_H]
    pub element_net: Vec<Vec<f64>>,
}

/// Metal-free helium-to-hydrogen number ratio for helium mass fraction Y (X = 1 − Y).
fn y_metal_free(he: f64) -> f64 {
    rates::he_to_h_number_ratio(1.0 - he, he)
}

/// Generate one redshift slice from the rate module (Compton exchange with the CMB included).
pub fn generate_slice(grid: &TableGrid, z: f64, uvb: &UvBackground) -> TableSlice {
    generate_slice_opts(grid, z, uvb, true)
}

/// As [`generate_slice`]; `compton = false` leaves the CMB Compton term out of the metal-free
/// net rates (the layout of Wiersma's redshift-invariant `z_photodis` / `z_8.989nocompton`
/// files, to which the reader adds Compton analytically).
pub fn generate_slice_opts(grid: &TableGrid, z: f64, uvb: &UvBackground, compton: bool) -> TableSlice {
    let (nt, nn, nhe, nu) = (grid.log_t.len(), grid.log_nh.len(), grid.he_fractions.len(), grid.log_u.len());
    let solar = solar_mass_fractions();
    let y_sun = solar[1] / (HE_OVER_H_MASS * solar[0]);
    let mut net = vec![0.0; nhe * nt * nn];
    let mut ne = vec![0.0; nhe * nt * nn];
    let mut temp = vec![0.0; nhe * nu * nn];
    let mut solar_ne = vec![0.0; nt * nn];
    let mut element_net = vec![vec![0.0; nt * nn]; 9];
    let metal_sum: f64 = solar[2..].iter().sum();
    for (ih, &he) in grid.he_fractions.iter().enumerate() {
        let y = y_metal_free(he);
        for (jn, &lnh) in grid.log_nh.iter().enumerate() {
            let n_h = 10f64.powf(lnh);
            // log u(T) on the temperature grid, then invert for the u grid.
            let mut lu_of_t = Vec::with_capacity(nt);
            for (it, &lt) in grid.log_t.iter().enumerate() {
                let t = 10f64.powf(lt);
                let c = rates::equilibrium_cooling(n_h, t, z, y, uvb, compton);
                let k = (ih * nt + it) * nn + jn;
                net[k] = c.lambda_net_over_nh2;
                ne[k] = c.x_e;
                lu_of_t.push(rates::u_from_temperature(t, y, c.x_e).log10());
            }
            for (iu, &lu) in grid.log_u.iter().enumerate() {
                let lt = interp_monotone(&lu_of_t, &grid.log_t, lu);
                temp[(ih * nu + iu) * nn + jn] = 10f64.powf(lt);
            }
        }
    }
    for (it, &lt) in grid.log_t.iter().enumerate() {
        let t = 10f64.powf(lt);
        let lm = metal_cooling_solar(t);
        for (jn, &lnh) in grid.log_nh.iter().enumerate() {
            let n_h = 10f64.powf(lnh);
            let s = rates::equilibrium_state(n_h, t, y_sun, &uvb.rates(z));
            solar_ne[it * nn + jn] = s.x_e();
            for (e, tab) in element_net.iter_mut().enumerate() {
                tab[it * nn + jn] = lm * solar[2 + e] / metal_sum;
            }
        }
    }
    TableSlice {
        redshift: z,
        log_t: grid.log_t.clone(),
        log_nh: grid.log_nh.clone(),
        he_fractions: grid.he_fractions.clone(),
        log_u: grid.log_u.clone(),
        solar_mass_fractions: solar.to_vec(),
        metal_free_net: net,
        metal_free_ne: ne,
        metal_free_temperature: temp,
        solar_ne,
        element_net,
    }
}

/// Linear interpolation of y(x) for increasing x, clamped to the ends.
fn interp_monotone(x: &[f64], y: &[f64], v: f64) -> f64 {
    let (i, f) = bracket(x, v);
    if x.len() == 1 {
        return y[0];
    }
    y[i] * (1.0 - f) + y[i + 1] * f
}

/// Index i and weight f ∈ [0, 1] with v ≈ (1−f) x[i] + f x[i+1], clamped to the grid.
fn bracket(x: &[f64], v: f64) -> (usize, f64) {
    let n = x.len();
    if n < 2 || v <= x[0] {
        return (0, 0.0);
    }
    if v >= x[n - 1] {
        return (n - 2, 1.0);
    }
    let i = x.partition_point(|&a| a <= v).clamp(1, n - 1) - 1;
    (i, (v - x[i]) / (x[i + 1] - x[i]))
}

fn h5err(p: &Path) -> impl Fn(hdf5::Error) -> TableError + '_ {
    move |e| TableError::Hdf5(p.to_path_buf(), e.to_string())
}

/// Write a slice as `dir/z_%.3f.hdf5`; returns the path.
pub fn write_slice(dir: &Path, s: &TableSlice) -> Result<PathBuf, TableError> {
    let path = dir.join(table_file_name(s.redshift));
    write_slice_as(&path, s)?;
    Ok(path)
}

/// Write a slice to an explicit file name (used for the redshift-invariant tables).
pub fn write_slice_as(path: &Path, s: &TableSlice) -> Result<(), TableError> {
    let path = path.to_path_buf();
    let e = h5err(&path);
    let f = hdf5::File::create(&path).map_err(&e)?;
    let f32v = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
    let put = |g: &hdf5::Group, name: &str, shape: &[usize], v: &[f64]| -> hdf5::Result<()> {
        g.new_dataset::<f32>().shape(shape.to_vec()).create(name)?.write_raw(&f32v(v))
    };
    let put_i = |g: &hdf5::Group, name: &str, v: i32| -> hdf5::Result<()> {
        g.new_dataset::<i32>().shape(()).create(name)?.write_scalar(&v)
    };
    let (nt, nn, nhe, nu) = (s.log_t.len(), s.log_nh.len(), s.he_fractions.len(), s.log_u.len());
    (|| -> hdf5::Result<()> {
        let h = f.create_group("Header")?;
        put_i(&h, "Number_of_temperature_bins", nt as i32)?;
        put_i(&h, "Number_of_density_bins", nn as i32)?;
        put_i(&h, "Number_of_helium_fractions", nhe as i32)?;
        put_i(&h, "Number_of_metals", 9)?;
        h.new_dataset::<f32>().shape(()).create("Redshift")?.write_scalar(&(s.redshift as f32))?;
        let a = h.create_group("Abundances")?;
        put_i(&a, "Number_of_abundances", s.solar_mass_fractions.len() as i32)?;
        put(&a, "Solar_mass_fractions", &[s.solar_mass_fractions.len()], &s.solar_mass_fractions)?;
        let sol = f.create_group("Solar")?;
        put(&sol, "Temperature_bins", &[nt], &s.log_t)?;
        put(&sol, "Hydrogen_density_bins", &[nn], &s.log_nh)?;
        put(&sol, "Electron_density_over_n_h", &[nt, nn], &s.solar_ne)?;
        let mf = f.create_group("Metal_free")?;
        put(&mf, "Helium_mass_fraction_bins", &[nhe], &s.he_fractions)?;
        put(&mf, "Net_Cooling", &[nhe, nt, nn], &s.metal_free_net)?;
        put(&mf, "Electron_density_over_n_h", &[nhe, nt, nn], &s.metal_free_ne)?;
        let tg = mf.create_group("Temperature")?;
        put(&tg, "Energy_density_bins", &[nu], &s.log_u)?;
        put(&tg, "Temperature", &[nhe, nu, nn], &s.metal_free_temperature)?;
        for (name, tab) in ELEMENT_NAMES.iter().zip(&s.element_net) {
            let g = f.create_group(name)?;
            put(&g, "Net_Cooling", &[nt, nn], tab)?;
        }
        Ok(())
    })()
    .map_err(&e)?;
    drop(f);
    Ok(())
}

/// Read one table file (generated or a real Wiersma et al. file).
pub fn read_slice(path: &Path) -> Result<TableSlice, TableError> {
    read_slice_like(path, None)
}

/// As [`read_slice`]; where `template` is given, grid axes and solar abundances missing from
/// the file are taken from it (SWIFT reads them from `z_0.000.hdf5` only, so the
/// redshift-invariant files need not carry them).
pub fn read_slice_like(path: &Path, template: Option<&TableSlice>) -> Result<TableSlice, TableError> {
    let e = h5err(path);
    let f = hdf5::File::open(path).map_err(&e)?;
    let rd = |name: &str| -> Result<Vec<f64>, TableError> {
        f.dataset(name).and_then(|d| d.read_raw::<f64>()).map_err(|x| TableError::Hdf5(path.to_path_buf(), format!("{name}: {x}")))
    };
    // Whether every component of an absolute path exists (H5Lexists needs the parents).
    let has = |name: &str| -> bool {
        let mut cur = String::new();
        name.trim_start_matches('/').split('/').all(|c| {
            cur.push('/');
            cur.push_str(c);
            f.link_exists(&cur)
        })
    };
    let axis = |name: &str, fallback: Option<&Vec<f64>>| -> Result<Vec<f64>, TableError> {
        match fallback {
            Some(v) if !has(name) => Ok(v.clone()),
            _ => rd(name),
        }
    };
    let log_t = axis("/Solar/Temperature_bins", template.map(|t| &t.log_t))?;
    let log_nh = axis("/Solar/Hydrogen_density_bins", template.map(|t| &t.log_nh))?;
    let he_fractions = axis("/Metal_free/Helium_mass_fraction_bins", template.map(|t| &t.he_fractions))?;
    let log_u = axis("/Metal_free/Temperature/Energy_density_bins", template.map(|t| &t.log_u))?;
    let solar_mass_fractions = axis("/Header/Abundances/Solar_mass_fractions", template.map(|t| &t.solar_mass_fractions))?;
    let redshift = if has("/Header/Redshift") {
        rd("/Header/Redshift")?[0]
    } else {
        f64::NAN
    };
    let (nt, nn, nhe, nu) = (log_t.len(), log_nh.len(), he_fractions.len(), log_u.len());
    let check = |name: &str, v: Vec<f64>, n: usize| -> Result<Vec<f64>, TableError> {
        if v.len() != n {
            return Err(TableError::Format(path.to_path_buf(), format!("{name} has {} values, expected {n}", v.len())));
        }
        Ok(v)
    };
    let metal_free_net = check("Metal_free/Net_Cooling", rd("/Metal_free/Net_Cooling")?, nhe * nt * nn)?;
    let metal_free_ne =
        check("Metal_free/Electron_density_over_n_h", rd("/Metal_free/Electron_density_over_n_h")?, nhe * nt * nn)?;
    let metal_free_temperature =
        check("Metal_free/Temperature/Temperature", rd("/Metal_free/Temperature/Temperature")?, nhe * nu * nn)?;
    let solar_ne = check("Solar/Electron_density_over_n_h", rd("/Solar/Electron_density_over_n_h")?, nt * nn)?;
    let mut element_net = Vec::with_capacity(9);
    for name in ELEMENT_NAMES {
        element_net.push(check(name, rd(&format!("/{name}/Net_Cooling"))?, nt * nn)?);
    }
    if solar_mass_fractions.len() != 11 {
        return Err(TableError::Format(path.to_path_buf(), "expected 11 solar mass fractions".into()));
    }
    Ok(TableSlice {
        redshift,
        log_t,
        log_nh,
        he_fractions,
        log_u,
        solar_mass_fractions,
        metal_free_net,
        metal_free_ne,
        metal_free_temperature,
        solar_ne,
        element_net,
    })
}

/// Generate and write the tables of every redshift of `grid` into `dir`, plus
/// `redshifts.dat` (first line N, then one redshift per line).
pub fn generate_tables(dir: &Path, grid: &TableGrid, uvb: &UvBackground) -> Result<(), TableError> {
    std::fs::create_dir_all(dir).map_err(|x| TableError::Io(dir.to_path_buf(), x))?;
    let mut list = format!("{}\n", grid.redshifts.len());
    for &z in &grid.redshifts {
        write_slice(dir, &generate_slice(grid, z, uvb))?;
        list.push_str(&format!("{z:.3}\n"));
    }
    let p = dir.join("redshifts.dat");
    std::fs::write(&p, list).map_err(|x| TableError::Io(p, x))
}

/// Gas composition for a table query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Composition {
    /// Hydrogen mass fraction X_H.
    pub x_h: f64,
    /// Helium mass fraction Y (selects the metal-free table).
    pub y_he: f64,
    /// Mass fractions of C, N, O, Ne, Mg, Si, S, Ca, Fe.
    pub metals: [f64; 9],
}

impl Composition {
    /// Metal-free gas with helium mass fraction `y_he`.
    pub fn primordial(y_he: f64) -> Self {
        Self { x_h: 1.0 - y_he, y_he, metals: [0.0; 9] }
    }
    /// Solar-scaled metals with total metal mass fraction `z` (in the nine tracked elements)
    /// and helium mass fraction `y_he`; X_H = 1 − Y − Z.
    pub fn solar_scaled(z: f64, y_he: f64) -> Self {
        let s = solar_mass_fractions();
        let zs: f64 = s[2..].iter().sum();
        let mut metals = [0.0; 9];
        for (i, m) in metals.iter_mut().enumerate() {
            *m = s[2 + i] * z / zs;
        }
        Self { x_h: 1.0 - y_he - z, y_he, metals }
    }
}

/// All redshift slices of a table set, sorted by redshift.
#[derive(Debug, Clone)]
pub struct CoolingTables {
    pub slices: Vec<TableSlice>,
}

impl CoolingTables {
    /// Load `dir/redshifts.dat` and every `z_%.3f.hdf5` it lists.
    pub fn read_dir(dir: &Path) -> Result<Self, TableError> {
        let p = dir.join("redshifts.dat");
        let txt = std::fs::read_to_string(&p).map_err(|x| TableError::Io(p.clone(), x))?;
        let mut it = txt.split_whitespace();
        let n: usize = it
            .next()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| TableError::Format(p.clone(), "missing redshift count".into()))?;
        let zs: Vec<f64> = it.take(n).filter_map(|s| s.parse().ok()).collect();
        if zs.len() != n || n == 0 {
            return Err(TableError::Format(p, format!("expected {n} redshifts, found {}", zs.len())));
        }
        let mut slices = Vec::with_capacity(n);
        for z in zs {
            let mut s = read_slice(&dir.join(table_file_name(z)))?;
            s.redshift = z;
            slices.push(s);
        }
        Self::from_slices(slices)
    }

    /// Build from in-memory slices (must share grids).
    pub fn from_slices(mut slices: Vec<TableSlice>) -> Result<Self, TableError> {
        slices.sort_by(|a, b| a.redshift.total_cmp(&b.redshift));
        let bad = |m: &str| TableError::Format(PathBuf::new(), m.to_string());
        let first = slices.first().ok_or_else(|| bad("no table slices"))?;
        for s in &slices {
            if s.log_t != first.log_t || s.log_nh != first.log_nh || s.he_fractions != first.he_fractions || s.log_u != first.log_u {
                return Err(bad("table slices have different grids"));
            }
        }
        Ok(Self { slices })
    }

    /// Bracketing slices and weight for redshift z (clamped to the loaded range).
    fn z_bracket(&self, z: f64) -> (usize, f64) {
        let zs: Vec<f64> = self.slices.iter().map(|s| s.redshift).collect();
        bracket(&zs, z)
    }

    fn at_z(&self, z: f64, f: impl Fn(&TableSlice) -> f64) -> f64 {
        let (i, w) = self.z_bracket(z);
        if self.slices.len() == 1 || w == 0.0 {
            return f(&self.slices[i]);
        }
        (1.0 - w) * f(&self.slices[i]) + w * f(&self.slices[i + 1])
    }

    /// Net cooling Λ_net/n_H² [erg cm³ s⁻¹] (positive = cooling) at redshift z, n_H [cm⁻³],
    /// T [K] for composition `c` (module docs for the formula).
    pub fn net_cooling(&self, z: f64, n_h: f64, t: f64, c: &Composition) -> f64 {
        let (lnh, lt) = (n_h.log10(), t.log10());
        self.at_z(z, |s| {
            let prim = interp3(&s.metal_free_net, &s.he_fractions, &s.log_t, &s.log_nh, c.y_he, lt, lnh);
            let ne = interp3(&s.metal_free_ne, &s.he_fractions, &s.log_t, &s.log_nh, c.y_he, lt, lnh);
            let ne_sun = interp2(&s.solar_ne, &s.log_t, &s.log_nh, lt, lnh);
            let ne_ratio = if ne_sun > 0.0 { ne / ne_sun } else { 1.0 };
            let xh_sun = s.solar_mass_fractions[0];
            let mut metals = 0.0;
            for (e, tab) in s.element_net.iter().enumerate() {
                let sol = s.solar_mass_fractions[2 + e];
                if c.metals[e] == 0.0 || sol <= 0.0 {
                    continue;
                }
                let ab = (c.metals[e] / c.x_h) / (sol / xh_sun);
                metals += interp2(tab, &s.log_t, &s.log_nh, lt, lnh) * ab;
            }
            prim + metals * ne_ratio
        })
    }

    /// Electron abundance n_e/n_H of the metal-free gas (metal electrons neglected).
    pub fn electron_abundance(&self, z: f64, n_h: f64, t: f64, y_he: f64) -> f64 {
        let (lnh, lt) = (n_h.log10(), t.log10());
        self.at_z(z, |s| interp3(&s.metal_free_ne, &s.he_fractions, &s.log_t, &s.log_nh, y_he, lt, lnh))
    }

    /// Temperature [K] of metal-free gas of specific energy u [erg g⁻¹] (interpolated in log T).
    pub fn temperature(&self, z: f64, n_h: f64, u: f64, y_he: f64) -> f64 {
        let (lnh, lu) = (n_h.log10(), u.log10());
        let lt = self.at_z(z, |s| {
            let log_tab: Vec<f64> = s.metal_free_temperature.iter().map(|t| t.max(1e-30).log10()).collect();
            interp3(&log_tab, &s.he_fractions, &s.log_u, &s.log_nh, y_he, lu, lnh)
        });
        10f64.powf(lt)
    }
}

/// Bilinear interpolation of a [a][b] table.
fn interp2(tab: &[f64], xa: &[f64], xb: &[f64], a: f64, b: f64) -> f64 {
    let nb = xb.len();
    let (ia, fa) = bracket(xa, a);
    let (ib, fb) = bracket(xb, b);
    let ja = (ia + 1).min(xa.len() - 1);
    let jb = (ib + 1).min(nb - 1);
    let v = |i: usize, j: usize| tab[i * nb + j];
    (1.0 - fa) * ((1.0 - fb) * v(ia, ib) + fb * v(ia, jb)) + fa * ((1.0 - fb) * v(ja, ib) + fb * v(ja, jb))
}

/// Trilinear interpolation of a [a][b][c] table.
fn interp3(tab: &[f64], xa: &[f64], xb: &[f64], xc: &[f64], a: f64, b: f64, c: f64) -> f64 {
    let plane = xb.len() * xc.len();
    let (ia, fa) = bracket(xa, a);
    let ja = (ia + 1).min(xa.len() - 1);
    let lo = interp2(&tab[ia * plane..(ia + 1) * plane], xb, xc, b, c);
    if fa == 0.0 {
        return lo;
    }
    let hi = interp2(&tab[ja * plane..(ja + 1) * plane], xb, xc, b, c);
    (1.0 - fa) * lo + fa * hi
}

/// The rate the tables tabulate, evaluated directly (no table): primordial equilibrium net
/// cooling for metal-free helium fraction `c.y_he` plus the metal approximation scaled by the
/// element abundances and the n_e ratio exactly as the reader does.
pub fn direct_net_cooling(z: f64, n_h: f64, t: f64, c: &Composition, uvb: &UvBackground) -> f64 {
    let y = y_metal_free(c.y_he);
    let prim = rates::equilibrium_cooling(n_h, t, z, y, uvb, true);
    let solar = solar_mass_fractions();
    let y_sun = solar[1] / (HE_OVER_H_MASS * solar[0]);
    let ne_sun = rates::equilibrium_state(n_h, t, y_sun, &uvb.rates(z)).x_e();
    let metal_sum: f64 = solar[2..].iter().sum();
    let lm = metal_cooling_solar(t);
    let mut metals = 0.0;
    for e in 0..9 {
        metals += lm * solar[2 + e] / metal_sum * (c.metals[e] / c.x_h) / (solar[2 + e] / solar[0]);
    }
    let ne_ratio = if ne_sun > 0.0 { prim.x_e / ne_sun } else { 1.0 };
    prim.lambda_net_over_nh2 + metals * ne_ratio
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_grid() -> TableGrid {
        TableGrid {
            log_t: linspace(2.0, 9.0, 176),
            log_nh: linspace(-6.0, 0.0, 7),
            he_fractions: vec![0.238, 0.258, 0.278],
            log_u: linspace(10.0, 17.5, 176),
            redshifts: vec![0.0, 2.0, 4.0],
        }
    }

    #[test]
    fn solar_abundances_and_metal_scaling() {
        let s = solar_mass_fractions();
        assert!((s.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let z: f64 = s[2..].iter().sum();
        // Asplund et al. (2009): X = 0.7381, Y = 0.2485, Z = 0.0134 (we track 9 metals only).
        assert!((s[0] - 0.74).abs() < 0.01 && (s[1] - 0.25).abs() < 0.01 && (0.010..0.014).contains(&z), "{s:?}");
        // The approximation is linear in Z/Z⊙ at fixed n_e.
        let uv = UvBackground::none();
        let t = 2e5;
        let base = direct_net_cooling(0.0, 1.0, t, &Composition::solar_scaled(0.0, 0.25), &uv);
        let half = direct_net_cooling(0.0, 1.0, t, &Composition::solar_scaled(0.5 * z, 0.25), &uv) - base;
        let full = direct_net_cooling(0.0, 1.0, t, &Composition::solar_scaled(z, 0.25), &uv) - base;
        // X_H changes slightly with Z, hence the loose bound.
        assert!((full / half - 2.0).abs() < 0.02, "{full} {half}");
        assert!((full / metal_cooling_solar(t) - 1.0).abs() < 0.05);
    }

    /// Generate → write → read → interpolate. At grid nodes the reader must return the direct
    /// rate to float32 round-off. Off the nodes, multilinear interpolation has the error
    /// E ≈ Σ_axes ½ ∂²f/∂x² (x−x₀)(x₁−x) ≤ Σ_axes h²/8 |∂²f/∂x²| (no cross terms at second
    /// order), so each point is checked against 1.5× that bound, with ∂²f/∂x² estimated by
    /// central differences of the direct rate at the cell ends and centre, plus the float32
    /// storage error.
    #[test]
    fn table_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let grid = small_grid();
        let uvb = UvBackground::default();
        generate_tables(dir.path(), &grid, &uvb).unwrap();
        let tabs = CoolingTables::read_dir(dir.path()).unwrap();
        assert_eq!(tabs.slices.len(), 3);
        let zsun: f64 = solar_mass_fractions()[2..].iter().sum();
        let comp = Composition::solar_scaled(0.3 * zsun, 0.258);
        // Nodes.
        let mut worst_node: f64 = 0.0;
        for &z in &grid.redshifts {
            for it in (0..grid.log_t.len()).step_by(7) {
                for &lnh in &grid.log_nh {
                    let (t, n_h) = (10f64.powf(grid.log_t[it]), 10f64.powf(lnh));
                    let d = direct_net_cooling(z, n_h, t, &comp, &uvb);
                    let r = tabs.net_cooling(z, n_h, t, &comp);
                    // Measured against the gross heating + cooling (the net can cancel) plus a
                    // 1e-26 floor. The axes are stored as float32, so a node query leaks a
                    // weight ≲ 1.2e-7/0.04 ≈ 3e-6 onto the neighbouring node, which differs by at
                    // most a factor ~3 per 0.04 dex: error ≲ 1e-5 of the gross rate.
                    let pr = rates::equilibrium_cooling(n_h, t, z, y_metal_free(comp.y_he), &uvb, true).rates;
                    let gross = d.abs() + (pr.photo_heating + pr.compton.abs()) / (n_h * n_h) + 1e-26;
                    let err = (r - d).abs() / gross;
                    worst_node = worst_node.max(err);
                }
            }
        }
        eprintln!("worst relative node error {worst_node:.2e}");
        assert!(worst_node < 3e-5, "{worst_node}");
        // Off-node points: mid-cells in log T and log n_H, a He value between bins, z between files.
        let f = |z: f64, lnh: f64, lt: f64, he: f64| {
            direct_net_cooling(z, 10f64.powf(lnh), 10f64.powf(lt), &Composition { y_he: he, ..comp }, &uvb)
        };
        let d2 = |g: &dyn Fn(f64) -> f64, x: f64, h: f64| (g(x + h) - 2.0 * g(x) + g(x - h)) / (h * h);
        let (ht, hn, hhe, hz) = (0.04, 1.0, 0.02, 2.0);
        let mut n_checked = 0;
        let mut worst_ratio: f64 = 0.0;
        for &(z, he) in &[(1.0, 0.248), (3.0, 0.268), (2.0, 0.258)] {
            for k in (3..170).step_by(4) {
                let lt = grid.log_t[k] + 0.5 * ht;
                for j in 0..grid.log_nh.len() - 1 {
                    let lnh = grid.log_nh[j] + 0.5 * hn;
                    let exact = f(z, lnh, lt, he);
                    let got = tabs.net_cooling(z, 10f64.powf(lnh), 10f64.powf(lt), &Composition { y_he: he, ..comp });
                    let mut bound = 0.0;
                    for s in [-0.5, 0.0, 0.5] {
                        let ct = d2(&|x| f(z, lnh, x, he), lt + s * ht, 0.5 * ht).abs();
                        let cn = d2(&|x| f(z, x, lt, he), lnh + s * hn, 0.25 * hn).abs();
                        let ch = d2(&|x| f(z, lnh, lt, x), he, 0.5 * hhe).abs();
                        let cz = d2(&|x| f(x, lnh, lt, he), z, 0.5 * hz).abs();
                        let b = (ht * ht * ct + hn * hn * cn + hhe * hhe * ch + hz * hz * cz) / 8.0;
                        bound = f64::max(bound, b);
                    }
                    let tol = 1.5 * bound + 1e-6 * exact.abs() + 1e-32;
                    let err = (got - exact).abs();
                    worst_ratio = worst_ratio.max(err / tol);
                    assert!(err <= tol, "z={z} lnh={lnh} lt={lt}: table {got:e} direct {exact:e} tol {tol:e}");
                    n_checked += 1;
                }
            }
        }
        eprintln!("{n_checked} off-node points, worst error/tolerance {worst_ratio:.3}");
        // Along log T alone (z and n_H on nodes), away from the H/He ionisation fronts, the
        // 0.04 dex grid is accurate to well below 1 %. (Off-node in n_H and z this coarse test
        // grid — 1 dex, Δz = 2 — is much worse for the Compton term ∝ (1+z)⁴/n_H, which the
        // layout interpolates linearly; the real tables have Δz ≈ 0.1–0.5 and 0.2 dex.)
        for &lt in &[5.50, 6.02, 7.02, 8.02] {
            let (z, n_h) = (2.0, 1e-3);
            let d = direct_net_cooling(z, n_h, 10f64.powf(lt), &comp, &uvb);
            let r = tabs.net_cooling(z, n_h, 10f64.powf(lt), &comp);
            eprintln!("log T {lt}: table/direct − 1 = {:.2e}", r / d - 1.0);
            assert!((r / d - 1.0).abs() < 0.01, "log T {lt}: {r:e} vs {d:e}");
        }
        // u → T map and electron abundance.
        for &t in &[3e3, 2e4, 1e6] {
            let (z, n_h, he) = (2.0, 1e-2, 0.258);
            let y = y_metal_free(he);
            let x_e = rates::equilibrium_state(n_h, t, y, &uvb.rates(z)).x_e();
            let u = rates::u_from_temperature(t, y, x_e);
            let t2 = tabs.temperature(z, n_h, u, he);
            assert!((t2 / t - 1.0).abs() < 0.03, "{t} -> {t2}");
            let xe_tab = tabs.electron_abundance(z, n_h, t, he);
            assert!((xe_tab / x_e - 1.0).abs() < 0.05, "x_e {xe_tab} vs {x_e}");
        }
    }
}
