//! Self-gravity: TreePM for periodic boxes and tree gravity for open boundaries (issue 4).
//!
//! * [`softening`]: Wendland-C2 softening (SWIFT convention, H = 3 ε_Plummer) and the comoving
//!   softening with a physical maximum.
//! * [`split`]: the erfc short/long-range split (Springel 2005 eqs. 20–22) and the radial
//!   derivatives the tree's multipoles need.
//! * [`pm`]: CIC particle-mesh long-range force (FFT with [`spmhd_core::fft::Fft3`]).
//! * [`tree`]: octree with monopole + quadrupole moments for the short-range (or full,
//!   open-boundary) force.
//! * [`ewald`]: the Ewald reference sum for tests and [`accuracy_study`].
//!
//! Units and conventions: positions and softenings are comoving, the returned accelerations
//! are −∇φ in comoving coordinates including Newton's constant (the caller applies the
//! a-factors, e.g. SWIFT's a_factor_grav_accel = a⁻²). Potentials are those of the
//! zero-mean periodic Green's function (the uniform background does not gravitate) and include
//! the particle's interaction with its own periodic images (ψ_self, see [`ewald`]) but not its
//! softened self-energy; for open boundaries φ_i = −G Σ_{j≠i} m_j f_φ/H_ij.

pub mod ewald;
pub mod pm;
pub mod softening;
pub mod special;
pub mod split;
pub mod tree;

use serde::{Deserialize, Serialize};
use spmhd_core::Vec3;
use std::f64::consts::PI;
use std::sync::{Arc, Mutex};

pub use tree::Mac;

/// Multipole acceptance criterion choice, SWIFT's `Gravity:MAC`.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MacChoice {
    /// Opening angle θ_cr only.
    Geometric,
    /// SWIFT's adaptive criterion with `epsilon_fmm` (the default, as in SWIFT's production
    /// configurations). It needs |a| from the previous step; without one the solver first
    /// runs a geometric (θ_cr) pass to estimate it.
    #[default]
    Adaptive,
}

fn d_eta() -> f64 {
    0.025
}
fn d_theta() -> f64 {
    0.7
}
fn d_eps_fmm() -> f64 {
    0.001
}
fn d_mesh() -> usize {
    64
}
fn d_a_smooth() -> f64 {
    1.25
}
fn d_r_cut_max() -> f64 {
    4.5
}
fn d_rebuild() -> f64 {
    0.01
}

/// The `Gravity:` section, with SWIFT's key names.
///
/// SWIFT makes `eta`, `MAC`, `theta_cr`, `mesh_side_length` and the softenings mandatory; here
/// the first four default to the values below. The default MAC is `adaptive` because this
/// tree expands only to quadrupole order (SWIFT's default is order 4): with the purely
/// geometric criterion at θ_cr = 0.7 its 99th-percentile force error is several per cent
/// (see the accuracy study), with `adaptive`/ε_fmm = 1e-3 it is a few 1e-3. Softenings are Plummer-equivalent lengths
/// (the kernel support is H = 3 ε); for non-cosmological runs only the `max_physical_*` keys
/// are needed (SWIFT uses them as the comoving values).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityParams {
    /// Time-step parameter η of dt = √(2 η ε / |a|). Default 0.025 (SWIFT's examples).
    #[serde(default = "d_eta")]
    pub eta: f64,
    /// Multipole acceptance criterion, `adaptive` (default) or `geometric`.
    #[serde(rename = "MAC", default)]
    pub mac: MacChoice,
    /// Opening angle θ_cr. Default 0.7.
    #[serde(default = "d_theta")]
    pub theta_cr: f64,
    /// Relative force tolerance of the adaptive MAC. Default 0.001.
    #[serde(default = "d_eps_fmm")]
    pub epsilon_fmm: f64,
    /// Comoving Plummer-equivalent DM softening.
    #[serde(rename = "comoving_DM_softening", default)]
    pub comoving_dm_softening: Option<f64>,
    /// Maximal physical Plummer-equivalent DM softening.
    #[serde(rename = "max_physical_DM_softening", default)]
    pub max_physical_dm_softening: Option<f64>,
    /// Comoving Plummer-equivalent baryon softening.
    #[serde(default)]
    pub comoving_baryon_softening: Option<f64>,
    /// Maximal physical Plummer-equivalent baryon softening.
    #[serde(default)]
    pub max_physical_baryon_softening: Option<f64>,
    /// PM mesh cells per side (even). Default 64. Choose ≈ N^{1/3}–1.5 N^{1/3} for N particles:
    /// finer meshes move the nearest-neighbour force onto the mesh and raise the force errors
    /// (random N = 10⁴: 99 % error 5.7e-3 at 16, 9.5e-3 at 32, 1.4e-2 at 64).
    #[serde(default = "d_mesh")]
    pub mesh_side_length: usize,
    /// r_s = a_smooth · L / mesh_side_length. Default 1.25 (SWIFT).
    #[serde(default = "d_a_smooth")]
    pub a_smooth: f64,
    /// Short-range cut-off r_cut = r_cut_max · r_s. Default 4.5 (SWIFT).
    #[serde(default = "d_r_cut_max")]
    pub r_cut_max: f64,
    /// Accepted for SWIFT compatibility; unused (SWIFT uses it to skip the truncation in
    /// interactions much closer than r_s; here the truncation is always evaluated).
    #[serde(default)]
    pub r_cut_min: f64,
    /// Fraction of particles that must have moved before the tree is rebuilt (for the
    /// integrator; the solver rebuilds on every call). Default 0.01 (SWIFT).
    #[serde(default = "d_rebuild")]
    pub rebuild_frequency: f64,
    /// Accepted for SWIFT compatibility; only 0 is supported.
    #[serde(rename = "allow_truncation_in_MAC", default)]
    pub allow_truncation_in_mac: i32,
    /// Accepted for SWIFT compatibility; only 0 (never use multipoles within the softening) is supported.
    #[serde(default)]
    pub use_tree_below_softening: i32,
}

impl Default for GravityParams {
    fn default() -> Self {
        Self {
            eta: d_eta(),
            mac: MacChoice::Adaptive,
            theta_cr: d_theta(),
            epsilon_fmm: d_eps_fmm(),
            comoving_dm_softening: None,
            max_physical_dm_softening: None,
            comoving_baryon_softening: None,
            max_physical_baryon_softening: None,
            mesh_side_length: d_mesh(),
            a_smooth: d_a_smooth(),
            r_cut_max: d_r_cut_max(),
            r_cut_min: 0.0,
            rebuild_frequency: d_rebuild(),
            allow_truncation_in_mac: 0,
            use_tree_below_softening: 0,
        }
    }
}

/// Errors from the gravity parameters or inputs, naming the `Gravity:` key.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GravityError {
    #[error("Gravity:{key}: {reason}")]
    Invalid { key: &'static str, reason: String },
    #[error("Gravity:{key} is needed (Plummer-equivalent softening length)")]
    MissingSoftening { key: &'static str },
}

impl GravityParams {
    /// Range checks (SWIFT's, plus the ones this implementation needs).
    pub fn validate(&self) -> Result<(), GravityError> {
        let bad = |key, reason: &str| Err(GravityError::Invalid { key, reason: reason.into() });
        if !(self.eta > 0.0) {
            return bad("eta", "must be positive (0.025 is usual)");
        }
        if !(self.theta_cr > 0.0 && self.theta_cr < 1.0) {
            return bad("theta_cr", "must lie in (0, 1); 0.7 is usual");
        }
        if self.mac == MacChoice::Adaptive && !(self.epsilon_fmm > 0.0) {
            return bad("epsilon_fmm", "must be positive with MAC: adaptive (0.001 is usual)");
        }
        if self.mesh_side_length < 4 || self.mesh_side_length % 2 != 0 {
            return bad("mesh_side_length", "must be an even number ≥ 4");
        }
        if !(self.a_smooth > 0.0) {
            return bad("a_smooth", "must be positive (1.25 is usual)");
        }
        if !(self.r_cut_max > 0.0) {
            return bad("r_cut_max", "must be positive (4.5 is usual)");
        }
        if 2.0 * self.a_smooth * self.r_cut_max >= self.mesh_side_length as f64 {
            return bad("mesh_side_length", &format!("too small for r_cut_max: the short-range cut-off must stay below half the box, i.e. mesh_side_length > {}", (2.0 * self.a_smooth * self.r_cut_max).floor()));
        }
        if self.allow_truncation_in_mac != 0 {
            return bad("allow_truncation_in_MAC", "only 0 is supported");
        }
        if self.use_tree_below_softening != 0 {
            return bad("use_tree_below_softening", "only 0 is supported");
        }
        for (key, v) in [
            ("comoving_DM_softening", self.comoving_dm_softening),
            ("max_physical_DM_softening", self.max_physical_dm_softening),
            ("comoving_baryon_softening", self.comoving_baryon_softening),
            ("max_physical_baryon_softening", self.max_physical_baryon_softening),
        ] {
            if let Some(v) = v {
                if !(v > 0.0) {
                    return bad(key, "must be positive");
                }
            }
        }
        Ok(())
    }

    fn softening(comoving: Option<f64>, max_physical: Option<f64>, a: f64, key: &'static str) -> Result<f64, GravityError> {
        let max_phys = max_physical.ok_or(GravityError::MissingSoftening { key })?;
        Ok(softening::comoving_softening(comoving.unwrap_or(max_phys), max_phys, a))
    }

    /// Comoving Plummer-equivalent DM softening at scale factor `a` (1 without cosmology):
    /// min(ε_comoving, ε_max,phys/a); without `comoving_DM_softening` the physical maximum is
    /// used as the comoving value (SWIFT, non-cosmological runs).
    pub fn dm_softening(&self, a: f64) -> Result<f64, GravityError> {
        Self::softening(self.comoving_dm_softening, self.max_physical_dm_softening, a, "max_physical_DM_softening")
    }

    /// Comoving Plummer-equivalent baryon softening at scale factor `a` (see [`Self::dm_softening`]).
    pub fn baryon_softening(&self, a: f64) -> Result<f64, GravityError> {
        Self::softening(self.comoving_baryon_softening, self.max_physical_baryon_softening, a, "max_physical_baryon_softening")
    }

    fn mac(&self) -> Mac {
        match self.mac {
            MacChoice::Geometric => Mac::Geometric { theta: self.theta_cr },
            MacChoice::Adaptive => Mac::Adaptive { epsilon_fmm: self.epsilon_fmm, theta: self.theta_cr },
        }
    }
}

/// Gravity time-step (GADGET-2's criterion as used by SWIFT): dt = √(2 η ε / |a|), with the
/// physical Plummer-equivalent softening ε and the physical acceleration |a| (∞ if a = 0).
pub fn gravity_timestep(eta: f64, eps_plummer_physical: f64, a_physical: f64) -> f64 {
    if a_physical > 0.0 {
        (2.0 * eta * eps_plummer_physical / a_physical).sqrt()
    } else {
        f64::INFINITY
    }
}

/// Accelerations and potentials of the active particles, in the order of `active`.
#[derive(Clone, Debug, Default)]
pub struct GravityResult {
    pub acc: Vec<Vec3>,
    pub pot: Vec<f64>,
}

/// The gravity solver: TreePM when a box is given, tree with open boundaries otherwise.
pub struct GravitySolver {
    params: GravityParams,
    mesh: Mutex<Option<Arc<pm::PmMesh>>>,
    /// Cumulative wall time of the TreePM parts (tree build, tree walk, mesh) of this solver,
    /// in nanoseconds, for `spmhd run`'s cost breakdown ([`GravitySolver::treepm_seconds`]).
    treepm_nanos: [std::sync::atomic::AtomicU64; 3],
}

impl GravitySolver {
    pub fn new(params: GravityParams) -> Result<Self, GravityError> {
        params.validate()?;
        Ok(Self { params, mesh: Mutex::new(None), treepm_nanos: Default::default() })
    }

    /// Seconds this solver spent in (tree build, tree walk, mesh) of periodic TreePM solves.
    pub fn treepm_seconds(&self) -> [f64; 3] {
        self.treepm_nanos.each_ref().map(|n| n.load(std::sync::atomic::Ordering::Relaxed) as f64 * 1e-9)
    }

    pub fn params(&self) -> &GravityParams {
        &self.params
    }

    fn mesh_for(&self, l: [f64; 3]) -> Arc<pm::PmMesh> {
        let mut guard = self.mesh.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(m) = guard.as_ref() {
            if m.box_size() == l && m.side() == self.params.mesh_side_length {
                return m.clone();
            }
        }
        let m = Arc::new(pm::PmMesh::new(self.params.mesh_side_length, l, self.params.a_smooth));
        *guard = Some(m.clone());
        m
    }

    /// Gravitational accelerations and potentials at the `active` particles from all particles.
    ///
    /// `x` comoving positions, `m` masses, `eps` comoving Plummer-equivalent softenings
    /// (e.g. from [`GravityParams::dm_softening`]), `box_size` `Some(L)` for a periodic box
    /// (TreePM) or `None` for open boundaries (tree only), `g_newton` Newton's constant in
    /// internal units.
    pub fn accelerations(&self, x: &[Vec3], m: &[f64], eps: &[f64], box_size: Option<[f64; 3]>, active: &[usize], g_newton: f64) -> GravityResult {
        self.accelerations_with_estimate(x, m, eps, box_size, active, g_newton, None)
    }

    /// As [`Self::accelerations`]; `a_old` (|a| of every particle from its previous step, in
    /// the same comoving units) enables the adaptive MAC when `Gravity:MAC` is `adaptive`.
    #[allow(clippy::too_many_arguments)]
    pub fn accelerations_with_estimate(&self, x: &[Vec3], m: &[f64], eps: &[f64], box_size: Option<[f64; 3]>, active: &[usize], g_newton: f64, a_old: Option<&[f64]>) -> GravityResult {
        assert!(x.len() == m.len() && x.len() == eps.len(), "x, m and eps must have one entry per particle");
        let h: Vec<f64> = eps.iter().map(|&e| softening::support_from_plummer(e)).collect();
        let mac = self.params.mac();
        // The adaptive MAC compares against G-free accelerations. Without an estimate, a
        // geometric pass over the targets provides one (|a| to ~10 % is enough).
        let a_est: Option<Vec<f64>> = match (mac, a_old) {
            (Mac::Adaptive { .. }, Some(a)) => Some(a.iter().map(|v| v / g_newton).collect()),
            (Mac::Adaptive { theta, .. }, None) => {
                let pre = self.solve(x, m, &h, box_size, active, Mac::Geometric { theta }, None);
                let mut est = vec![0.0; x.len()];
                for (k, &i) in active.iter().enumerate() {
                    est[i] = pre.acc[k].norm();
                }
                Some(est)
            }
            _ => None,
        };
        let mut res = self.solve(x, m, &h, box_size, active, mac, a_est.as_deref());
        for a in res.acc.iter_mut() {
            *a *= g_newton;
        }
        for p in res.pot.iter_mut() {
            *p *= g_newton;
        }
        res
    }

    /// One force calculation with G = 1 (kernel supports `h`).
    #[allow(clippy::too_many_arguments)]
    fn solve(&self, x: &[Vec3], m: &[f64], h: &[f64], box_size: Option<[f64; 3]>, active: &[usize], mac: Mac, a_est: Option<&[f64]>) -> GravityResult {
        match box_size {
            Some(l) => {
                let mesh = self.mesh_for(l);
                let rs = mesh.rs();
                let split = split::Split::periodic(rs);
                let r_cut = self.params.r_cut_max * rs;
                let t0 = std::time::Instant::now();
                let tree = tree::Tree::build(x, m, h, Some(l));
                let t1 = std::time::Instant::now();
                let short = tree.accelerations(x, h, active, &split, r_cut, mac, a_est);
                let t2 = std::time::Instant::now();
                let (long_a, long_p) = mesh.accelerations(x, m, active, 1.0);
                for (slot, d) in self.treepm_nanos.iter().zip([t1 - t0, t2 - t1, t2.elapsed()]) {
                    slot.fetch_add(d.as_nanos() as u64, std::sync::atomic::Ordering::Relaxed);
                }
                // Potential constants of the split (see `ewald`): the mesh misses the mean of
                // the short-range kernel, −4π r_s²/V per unit mass, and contains the particle's
                // own long-range self-term −1/(√π r_s), which is not part of φ.
                let vol = l[0] * l[1] * l[2];
                let m_tot: f64 = m.iter().sum();
                let c_mean = 4.0 * PI * rs * rs / vol * m_tot;
                let c_self = 1.0 / (PI.sqrt() * rs);
                let mut acc = Vec::with_capacity(active.len());
                let mut pot = Vec::with_capacity(active.len());
                for (k, &i) in active.iter().enumerate() {
                    acc.push(short[k].0 + long_a[k]);
                    pot.push(short[k].1 + long_p[k] + c_mean + m[i] * c_self);
                }
                GravityResult { acc, pot }
            }
            None => {
                let split = split::Split::open();
                let tree = tree::Tree::build(x, m, h, None);
                let res = tree.accelerations(x, h, active, &split, f64::INFINITY, mac, a_est);
                GravityResult { acc: res.iter().map(|r| r.0).collect(), pot: res.iter().map(|r| r.1).collect() }
            }
        }
    }
}

/// Direct O(N²) softened Newtonian sum for open boundaries (reference for tests).
pub fn direct_open(x: &[Vec3], m: &[f64], eps: &[f64], targets: &[usize], g: f64) -> (Vec<Vec3>, Vec<f64>) {
    use rayon::prelude::*;
    targets
        .par_iter()
        .map(|&i| {
            let hi = softening::support_from_plummer(eps[i]);
            let mut a = Vec3::zeros();
            let mut p = 0.0;
            for j in 0..x.len() {
                if j == i {
                    continue;
                }
                let d = x[i] - x[j];
                let (ps, fs) = softening::softened_pair(d.norm_squared(), hi.max(softening::support_from_plummer(eps[j])));
                a -= d * (m[j] * fs);
                p -= m[j] * ps;
            }
            (a * g, p * g)
        })
        .unzip()
}

/// Relative-error percentiles |a − a_ref|/|a_ref|.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorPercentiles {
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

/// Percentiles of the relative acceleration errors.
pub fn error_percentiles(a: &[Vec3], a_ref: &[Vec3]) -> ErrorPercentiles {
    let mut e: Vec<f64> = a.iter().zip(a_ref).map(|(a, r)| (a - r).norm() / r.norm().max(1e-300)).collect();
    e.sort_by(|x, y| x.total_cmp(y));
    let q = |f: f64| e[((f * e.len() as f64).ceil() as usize).clamp(1, e.len()) - 1];
    ErrorPercentiles { p50: q(0.5), p99: q(0.99), p999: q(0.999), max: *e.last().unwrap() }
}

/// One line of [`accuracy_study`].
#[derive(Clone, Debug, Serialize)]
pub struct AccuracyRow {
    pub n: usize,
    /// `geometric` or `adaptive` (ε_fmm = 1e-3).
    pub mac: &'static str,
    pub theta: f64,
    pub mesh: usize,
    pub errors: ErrorPercentiles,
    /// Wall time of one TreePM force calculation for all particles (s).
    pub wall_s: f64,
    pub threads: usize,
}

/// A random periodic set of `n` equal-mass particles in a unit box (G = 1, total mass 1,
/// ε = 1/50 of the mean spacing), reproducible.
pub fn random_periodic_set(n: usize, seed: u64) -> (Vec<Vec3>, Vec<f64>, Vec<f64>) {
    let mut rng = crate::ics::rng::Rng::new(seed);
    let x: Vec<Vec3> = (0..n).map(|_| Vec3::new(rng.uniform(), rng.uniform(), rng.uniform())).collect();
    let eps = 1.0 / (50.0 * (n as f64).cbrt());
    (x, vec![1.0 / n as f64; n], vec![eps; n])
}

/// TreePM accuracy against the Ewald sum on [`random_periodic_set`]`(n)` for each mesh size,
/// with the geometric MAC at each opening angle and with the adaptive MAC (ε_fmm = 1e-3, the
/// default; its wall time includes the geometric estimate pass): relative-error percentiles
/// and wall time of one force calculation for all particles. The Ewald reference (δ = 1e-10) is computed once, for all particles when
/// n ≤ 20,000 and for 20,000 random ones otherwise.
pub fn accuracy_study(n: usize, thetas: &[f64], meshes: &[usize]) -> Vec<AccuracyRow> {
    let (x, m, eps) = random_periodic_set(n, 42);
    let all: Vec<usize> = (0..n).collect();
    let targets: Vec<usize> = if n <= 20_000 { all.clone() } else { (0..n).step_by(n / 20_000).take(20_000).collect() };
    let (a_ref, _) = ewald::EwaldSum::new([1.0; 3], 1e-10).accelerations(&x, &m, &eps, &targets, 1.0);
    let mut rows = Vec::new();
    for &mesh in meshes {
        let mut settings: Vec<(MacChoice, f64)> = thetas.iter().map(|&t| (MacChoice::Geometric, t)).collect();
        settings.push((MacChoice::Adaptive, d_theta()));
        for (mac, theta) in settings {
            let params = GravityParams { theta_cr: theta, mesh_side_length: mesh, mac, ..Default::default() };
            let solver = match GravitySolver::new(params) {
                Ok(s) => s,
                Err(_) => continue,
            };
            let t0 = std::time::Instant::now();
            let _ = solver.accelerations(&x, &m, &eps, Some([1.0; 3]), &all, 1.0);
            let wall_s = t0.elapsed().as_secs_f64();
            let res = solver.accelerations(&x, &m, &eps, Some([1.0; 3]), &targets, 1.0);
            let mac = if mac == MacChoice::Adaptive { "adaptive" } else { "geometric" };
            rows.push(AccuracyRow { n, mac, theta, mesh, errors: error_percentiles(&res.acc, &a_ref), wall_s, threads: rayon::current_num_threads() });
        }
    }
    rows
}

#[cfg(feature = "gravity-treepm")]
inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::Gravity,
        name: "treepm",
        feature: "gravity-treepm",
        krate: "spmhd-physics",
        summary: "periodic TreePM: CIC particle mesh with the erfc split plus a quadrupole octree, Wendland-C2 softening (Springel 2005; SWIFT conventions)",
        section: Some("Gravity"),
        factory: spmhd_core::registry::Factory::Static,
    }
}

#[cfg(feature = "gravity-treepm")]
inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::Gravity,
        name: "tree",
        feature: "gravity-treepm",
        krate: "spmhd-physics",
        summary: "open-boundary quadrupole octree gravity with Wendland-C2 softening",
        section: Some("Gravity"),
        factory: spmhd_core::registry::Factory::Static,
    }
}

#[cfg(test)]
mod tests;
