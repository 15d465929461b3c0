//! Built-in validation problems: constructors that return a ready-to-run [`Scene`].
//!
//! Every set-up is fully 3-D and periodic; "2-D" problems are thin periodic slabs and 1-D
//! shock tubes are periodic tubes with two (mirror-image) interfaces. Unless stated otherwise
//! particles sit on body-centred cubic lattices ([`crate::ics::lattice`]) and γ = 5/3.
//!
//! Conventions shared by all constructors:
//! * `resolution` = particles per unit length of the (denser) lattice, i.e. `resolution³`
//!   particles per unit volume (mean spacing 1/resolution; BCC cell side `2^{1/3}/resolution`,
//!   rounded so that whole cells tile the box — see each problem for the exact rounding);
//! * masses are set from the lattice number density so that `Σ m / V` of each region is the
//!   intended density (equal masses where a density jump is made by spacing);
//! * `u = P / ((γ − 1) ρ)`, velocities are peculiar velocities (`v` and `v_full` both set),
//!   `h = 1.2348 (m/ρ)^{1/3}` (≈ 48 cubic-spline neighbours; the engine iterates h),
//!   `rho` holds the intended density as a first guess, IDs are `1..=N`;
//! * MHD problems allocate the MHD fields (`Gas::new(n, true)`) and put the physical B of each
//!   particle in [`Scene::b_initial`]; hydro problems leave both empty. `μ0 = 1`
//!   (code units with magnetic pressure B²/2, spmhd-validation.md conventions).
//!
//! [`Scene`] carries only a name; the geometry needed for analytic comparisons (interface
//! positions, centres, clean regions) is in [`ProblemInfo::description`], in the constructors'
//! doc comments and in the public constants of [`hydro`], [`mhd`] and [`operator`].

pub mod cosmo;
pub mod hydro;
pub mod mhd;
pub mod operator;
#[cfg(test)]
mod tests;

pub use cosmo::{dark_matter_box, evrard, zeldovich_pancake, PancakeField, PancakeParams};
#[allow(deprecated)]
pub use hydro::TubeLattice;
pub use hydro::{gresho, noh, sedov, sod, sod_tube, Lattice, TUBE_MIN_WIDTH_CELLS};
pub use mhd::{alfven, brio_wu, brio_wu_tube, current_loop, mhd_blast, monopole, orszag_tang, rotor};
pub use operator::{density_contrast, static_low_beta, thesis_monopole};

use crate::scene::Scene;
use spmhd_core::neighbours::Domain;
use spmhd_core::particles::{Gas, Particles, Vec3};

/// η used for the initial smoothing-length guess h = η (m/ρ)^{1/3}.
pub const H_GUESS_ETA: f64 = 1.2348;

/// Catalogue entry of a built-in problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProblemInfo {
    pub name: &'static str,
    /// Set-up, geometry and where to compare with the analytic/reference solution.
    pub description: &'static str,
    pub mhd: bool,
    /// Resolution for a validation run.
    pub default_resolution: usize,
    /// Small resolution for smoke tests (seconds to build and run a few steps).
    pub quick_resolution: usize,
}

/// Every built-in problem, in the order of the validation document.
pub const PROBLEMS: &[ProblemInfo] = &[
    ProblemInfo {
        name: "sod",
        description: "Sod shock tube (Sod 1978), gamma 5/3, t_end 0.2. Periodic tube x in [0,2), cross-section W x W \
            (W ~ 1/8 of the length, >= 4 sparse BCC cells). Dense state rho=1, P=1 in [0.5,1.5) on a lattice 2x finer per \
            dimension than the sparse state rho=0.125, P=0.1 elsewhere; equal masses. Interfaces: x=1.5 is the standard \
            orientation (compare with the exact Riemann solution at xi = x-1.5, left state at xi<0); x=0.5 is its mirror \
            image (rho(x)=rho_ref(0.5-x), vx=-vx_ref). Shock speed 1.84, rarefaction head 1.29: the two wave fans \
            meet only at t = 0.27 (shocks, in the sparse gas), after t_end.",
        mhd: false,
        default_resolution: 64,
        quick_resolution: 24,
    },
    ProblemInfo {
        name: "sedov",
        description: "Sedov-Taylor point explosion: rho=1, P=1e-6, gamma 5/3, E=1 deposited (kernel-weighted, cubic spline \
            at the h of the lattice, ~48 particles) around the centre (0.5,0.5,0.5) of the periodic unit box. t_end 0.05: \
            shock radius R = 1.152 (E t^2/rho)^(1/5) = 0.348 (at t=0.1 it would be 0.459, touching the periodic images).",
        mhd: false,
        default_resolution: 48,
        quick_resolution: 16,
    },
    ProblemInfo {
        name: "noh",
        description: "3-D Noh implosion (Noh 1987; SWIFT Noh_3D geometry): rho=1, P=1e-6, v=-r_hat towards the centre \
            (1,1,1) of the periodic box [0,2)^3, gamma 5/3, t_end 0.6. Analytic: shock at r=t/3=0.2, rho=64 inside, \
            rho=(1+t/r)^2 outside. Gas now at r started at r+t, so the analytic solution holds for r < 1-t = 0.4 (the \
            inscribed sphere of radius 1 is unaffected by the periodic faces until then).",
        mhd: false,
        default_resolution: 24,
        quick_resolution: 10,
    },
    ProblemInfo {
        name: "gresho",
        description: "Gresho-Chan vortex (Gresho & Chan 1990; Springel 2010 sec 8.2): rho=1, P0=5, gamma 5/3, v_phi = 5r \
            (r<0.2), 2-5r (0.2<=r<0.4), 0 beyond, about (0.5,0.5) in the periodic slab [0,1)^2 x [0,Lz), Lz = 6 BCC cells. \
            Steady state: compare v_phi(r), P(r) at t_end 1 with the initial profile.",
        mhd: false,
        default_resolution: 64,
        quick_resolution: 32,
    },
    ProblemInfo {
        name: "brio-wu",
        description: "Brio & Wu (1988) MHD shock tube (spmhd-validation 3a), gamma 2, t_end 0.1: dense rho=1, P=1, By=+1 \
            in [0.5,1.5) (lattice 2x finer per dimension, equal masses, as SWIFT's BCC 48/24), sparse rho=0.125, P=0.1, \
            By=-1 elsewhere, Bx=0.75, periodic tube x in [0,2). x=1.5 is the reference orientation (xi = x-1.5 <-> the \
            reference x in [-0.5,0.5] with x0=0); x=0.5 is an exact mirror: rho,P,By(x) = ref(0.5-x), vx,vy = -ref. \
            The fans span xi in [-0.18,0.37] at t_end and never meet.",
        mhd: true,
        default_resolution: 64,
        quick_resolution: 24,
    },
    ProblemInfo {
        name: "alfven",
        description: "Circularly polarised Alfven wave, 3-D rotated (Toth 2000; Gardiner & Stone 2008; spmhd-validation \
            3c): periodic box 3 x 1.5 x 1.5, k_hat = (cos a cos b, cos a sin b, sin a), sin a = 2/3, sin b = 2/sqrt5, \
            lambda = 1, rho=1, P=0.1, gamma 5/3, B_par=1, v_perp = B_perp = 0.1 (sin phi e2 + cos phi e3), phi = 2 pi \
            x.k_hat. Travels along -k_hat at vA = 1; t_end = 1 period: compare with the initial profile.",
        mhd: true,
        default_resolution: 16,
        quick_resolution: 8,
    },
    ProblemInfo {
        name: "orszag-tang",
        description: "Orszag-Tang vortex (spmhd-validation 3d): periodic slab [0,1)^2 x [0,~0.25), gamma 5/3, \
            rho0 = 25/(36 pi), P0 = 5/(12 pi), v = (-sin 2pi y, sin 2pi x, 0), B = B0 (-sin 2pi y, sin 4pi x, 0), \
            B0 = 1/sqrt(4 pi); t_end 1 (cuts at t=0.5, y=0.3125 for the GIZMO-MFM reference).",
        mhd: true,
        default_resolution: 64,
        quick_resolution: 24,
    },
    ProblemInfo {
        name: "alfven-vp",
        description: "The alfven scene (same ICs) validated side by side with the two MHD formulations: direct induction \
            and the vector potential (Schemes:mhd vector-potential; A = B_perp/kappa, B_par the carried mean field), each \
            with and without artificial resistivity; L1(B_perp) after one period, convergence orders.",
        mhd: true,
        default_resolution: 16,
        quick_resolution: 8,
    },
    ProblemInfo {
        name: "orszag-tang-vp",
        description: "The orszag-tang scene (same ICs) run with direct induction and with the vector potential \
            (A_z = B0 (cos 4 pi x/(4 pi) + cos 2 pi y/(2 pi))): cuts vs GIZMO-MFM at t = 0.5, total-energy conservation \
            and h|div B|/|B| to t = 1.",
        mhd: true,
        default_resolution: 64,
        quick_resolution: 24,
    },
    ProblemInfo {
        name: "current-loop",
        description: "Field-loop advection (Gardiner & Stone 2005, 2-D): periodic slab [0,2)x[0,1)x[0,~0.25), rho=1, \
            P=1, gamma 5/3, v=(2,1,0), A_z = A0 (R - r) for r < R = 0.3, A0 = 1e-3, centre (1,0.5), t_end 2 (loop back \
            at its start at t = 1, 2); B = A0(-dy/r, dx/r) point-wise for direct induction, A_z for the vector \
            potential. Measures: magnetic-energy decay and L1(B) vs the advected loop, both formulations.",
        mhd: true,
        default_resolution: 32,
        quick_resolution: 16,
    },
    ProblemInfo {
        name: "mhd-blast",
        description: "Magnetised blast wave (SWIFT MagneticBlastWave, swift-mhd-notes 3): rho=1, P=10 for cylindrical \
            r<0.1 about (0.5,0.5), P=0.1 outside (beta_out = 0.2, beta_in = 20), B = (1,1,0)/sqrt2, gamma 5/3, periodic \
            slab [0,1)^2 x [0,~0.25), t_end 0.2.",
        mhd: true,
        default_resolution: 64,
        quick_resolution: 24,
    },
    ProblemInfo {
        name: "rotor",
        description: "Fast rotor (Balsara & Spicer 1999, SWIFT FastRotor / Phantom mhdrotor variant without taper): disc \
            r<0.1 about (0.5,0.5), rho=10, rigid rotation v_phi = 20 r (v=2 at the edge), on a lattice 10^(1/3) finer; \
            ambient rho=1 at rest; P=1, Bx = 5/sqrt(4 pi), gamma 1.4, periodic slab [0,1)^2 x [0,~0.25), t_end 0.15.",
        mhd: true,
        default_resolution: 128,
        quick_resolution: 48,
    },
    ProblemInfo {
        name: "monopole",
        description: "Divergence advection / cleaning test (Dedner et al. 2002; Tricco & Price 2012; Tricco, Price & Bate \
            2016; SWIFT Monopole): periodic box [0,2)^3, rho=1, P=6, v=(1,1,0), Bz = 1/sqrt(4 pi), Bx = (1/sqrt(4 pi)) \
            ((r/r0)^8 - 2 (r/r0)^4 + 1) for cylindrical r < r0 = 1/sqrt8 about (0.5,0.5); t_end 2 (one diagonal box \
            crossing). Run with artificial resistivity off: measures h|divB|/|B| decay.",
        mhd: true,
        default_resolution: 16,
        quick_resolution: 8,
    },
    ProblemInfo {
        name: "thesis-monopole",
        description: "Operator test of Elion (2025) sec 4.2, eqs 4.8-4.13: cubic grid in the periodic unit box, \
            B = B_m ((r_s/r)^2 - 1) r_hat (r <= r_s) + B_b z_hat, B_m = B_b = 1, r_s = 0.25 about (0.5,0.5,0.5); \
            analytic div B = -2 B_m / r inside, 0 outside (operator::thesis_monopole_field). rho=1, P=1, static; \
            t_end 0 (evaluate the divergence operators on the initial state).",
        mhd: true,
        default_resolution: 32,
        quick_resolution: 16,
    },
    ProblemInfo {
        name: "density-contrast",
        description: "Operator test of Elion (2025) sec 4.1.1: cubic grid (resolution^3) in the periodic unit box, \
            rho_L=1 for x<0.5, rho_R = rho_L/2 for x>=0.5 by particle MASS; interfaces at x=0.5 and x=0 (=1); constant \
            B = (1,0,0), P = 1, static; t_end 0. Use operator::density_contrast for other ratios.",
        mhd: true,
        default_resolution: 128,
        quick_resolution: 16,
    },
    ProblemInfo {
        name: "density-contrast-spacing",
        description: "Operator test of Elion (2025) sec 4.1.2: as density-contrast but the jump (rho_L/rho_R ~ 2, actual \
            value in the scene name) is made by inter-particle SPACING with equal masses: cubic grid resolution^3 on the \
            left half, a coarser cubic grid on the right half.",
        mhd: true,
        default_resolution: 128,
        quick_resolution: 16,
    },
    ProblemInfo {
        name: "static-low-beta",
        description: "Uniform static field at plasma beta = 2 P / B^2 = 1e-3 on a relaxed glass (seeded) in the periodic \
            unit box: rho=1, B=(1,0,0) (vA = 1), P = 5e-4, v=0, gamma 5/3; t_end 10 = 10 Alfven crossing times. Any motion \
            is spurious (tensile instability / magnetic force errors): monitor v_rms and particle pairing.",
        mhd: true,
        default_resolution: 32,
        quick_resolution: 16,
    },
];

/// Cosmological scenes, looked up by name like [`PROBLEMS`] but kept out of that list (they
/// have dark matter, physical μ0 and SWIFT cosmological units, unlike the idealised tests).
pub const COSMO_PROBLEMS: &[ProblemInfo] = &[ProblemInfo {
    name: "cosmo-box",
    description: "Adiabatic cosmological (MHD) box (crate::ics::cosmo): resolution^3 gas + resolution^3 dark matter \
        in a 50 cMpc periodic box (Mpc, 1e10 Msun, km/s units), FLAMINGO cosmology, EH98 sigma_8 = 0.807 spectrum, \
        Zel'dovich displacements at z = 63 (seed 42), T = 74 K, Beltrami seed field B0 = 1e-6 comoving microgauss \
        (lambda = L/10). Velocities a^2 dx/dt, u and B comoving (SWIFT internal variables); t_end = a_end = 1. Needs \
        gravity and the comoving integrator.",
    mhd: true,
    default_resolution: 32,
    quick_resolution: 16,
}];

/// Geometry options of the built-in problems beyond the resolution
/// (`InitialConditions:` keys).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProblemOptions {
    /// Section of the shock tubes (`sod`, `brio-wu`) in sparse BCC cells
    /// (`InitialConditions:tube_width`); `None` = ≈ 1/8 of the tube length, at least 4.
    pub tube_width: Option<usize>,
    /// Particle arrangement of the shock tubes (`InitialConditions:tube_lattice`: `bcc`, the
    /// default, or `glass`).
    pub tube_lattice: Lattice,
    /// Random displacement of the uniform-lattice MHD problems ([`JITTER_PROBLEMS`]) in units
    /// of the mean interparticle spacing (`InitialConditions:lattice_jitter`; 0 = the exact
    /// lattice). See `mhd::jitter_positions`.
    pub lattice_jitter: f64,
    /// Particle arrangement of the same problems (`InitialConditions:lattice`: `bcc`, the
    /// default, or `glass`, a relaxed glass; see `mhd::Layout`).
    pub lattice: Lattice,
}

/// The shock tubes of `hydro::tube`, which take `InitialConditions:tube_width` and
/// `InitialConditions:tube_lattice`.
pub const TUBE_PROBLEMS: &[&str] = &["sod", "brio-wu"];

/// The problems built on the uniform BCC lattice of `mhd::uniform`, which take
/// `InitialConditions:lattice_jitter` and `InitialConditions:lattice`.
pub const JITTER_PROBLEMS: &[&str] = &["alfven", "alfven-vp", "orszag-tang", "orszag-tang-vp", "current-loop", "mhd-blast", "monopole"];

/// Largest accepted `lattice_jitter`: a displacement of half a spacing per axis already
/// destroys the lattice, and beyond it particles could swap places.
pub const MAX_LATTICE_JITTER: f64 = 0.5;

/// The catalogue spelling of a problem name: trimmed, lower case, `_` read as `-`
/// (`Orszag_Tang` is `orszag-tang`).
pub fn problem_key(name: &str) -> String {
    name.trim().to_ascii_lowercase().replace('_', "-")
}

/// Builds the named problem at `resolution` (see the module docs; per-problem details in
/// [`PROBLEMS`]). Unknown names give an error listing every problem and the closest match.
pub fn build(name: &str, resolution: usize) -> Result<Scene, String> {
    build_with(name, resolution, &ProblemOptions::default())
}

/// An `InitialConditions:` value a built-in problem cannot take (a [`ProblemOptions`] field,
/// the resolution or the problem name, see [`try_build`]): the key at fault and a message
/// saying what to change.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OptionError {
    /// The key under `InitialConditions:` (e.g. `tube_width`).
    pub key: &'static str,
    pub reason: String,
}

impl OptionError {
    fn new(key: &'static str, reason: impl Into<String>) -> Self {
        Self { key, reason: reason.into() }
    }
}

impl std::fmt::Display for OptionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "InitialConditions:{}: {}", self.key, self.reason)
    }
}

impl ProblemOptions {
    /// The uniform-box arrangement these options select.
    pub fn layout(&self) -> mhd::Layout {
        mhd::Layout { glass: self.lattice == Lattice::Glass, jitter: self.lattice_jitter }
    }

    /// Checks the options against problem `name`: an option the problem does not have, or a
    /// tube section below [`TUBE_MIN_WIDTH_CELLS`], is an error naming the offending
    /// `InitialConditions:` key ([`OptionError::key`]) and the fix.
    pub fn check(&self, name: &str) -> Result<(), OptionError> {
        let key = problem_key(name);
        if self.tube_lattice != Lattice::Bcc && !TUBE_PROBLEMS.contains(&key.as_str()) {
            return Err(OptionError::new("tube_lattice", format!("tube_lattice applies only to the shock tubes ({}), not to '{name}'; remove InitialConditions:tube_lattice", TUBE_PROBLEMS.join(", "))));
        }
        let j = self.lattice_jitter;
        if !(j.is_finite() && (0.0..=MAX_LATTICE_JITTER).contains(&j)) {
            return Err(OptionError::new("lattice_jitter", format!(
                "lattice_jitter = {j} is not a fraction of the spacing in [0, {MAX_LATTICE_JITTER}]; use e.g. 0.01 (1 % of the mean interparticle spacing) or 0 for the exact lattice"
            )));
        }
        if j > 0.0 && !JITTER_PROBLEMS.contains(&key.as_str()) {
            return Err(OptionError::new("lattice_jitter", format!(
                "lattice_jitter applies only to the uniform-lattice problems ({}), not to '{name}'; remove InitialConditions:lattice_jitter",
                JITTER_PROBLEMS.join(", ")
            )));
        }
        let glass = self.lattice == Lattice::Glass;
        if glass && !JITTER_PROBLEMS.contains(&key.as_str()) {
            let hint = if TUBE_PROBLEMS.contains(&key.as_str()) { "; the shock tubes take InitialConditions:tube_lattice: glass" } else { "" };
            return Err(OptionError::new("lattice", format!(
                "lattice: glass applies only to the uniform-box problems ({}), not to '{name}'; remove InitialConditions:lattice{hint}",
                JITTER_PROBLEMS.join(", ")
            )));
        }
        if glass && j > 0.0 {
            return Err(OptionError::new("lattice_jitter", "lattice_jitter displaces the BCC lattice, but InitialConditions:lattice is glass (already disordered); remove InitialConditions:lattice_jitter or use lattice: bcc"));
        }
        if let Some(w) = self.tube_width {
            if !TUBE_PROBLEMS.contains(&key.as_str()) {
                return Err(OptionError::new("tube_width", format!("tube_width applies only to the shock tubes ({}), not to '{name}'; remove InitialConditions:tube_width", TUBE_PROBLEMS.join(", "))));
            }
            if w < TUBE_MIN_WIDTH_CELLS {
                return Err(OptionError::new("tube_width", format!(
                    "tube_width = {w} sparse cells is too thin: the periodic section must hold two kernel supports; use at least {TUBE_MIN_WIDTH_CELLS}"
                )));
            }
        }
        Ok(())
    }
}

/// [`build`] with geometry options; an option the problem does not have is an error
/// ([`ProblemOptions::check`]). [`try_build`] gives the same error with its key.
pub fn build_with(name: &str, resolution: usize, opts: &ProblemOptions) -> Result<Scene, String> {
    try_build(name, resolution, opts).map_err(|e| e.reason)
}

/// [`build_with`] whose error names the `InitialConditions:` key at fault
/// ([`OptionError::key`]): `resolution`, `problem` (an unknown name, reported before any option
/// so a misspelt problem is not blamed on its options), or the option that
/// [`ProblemOptions::check`] rejects. The options are checked once, here.
pub fn try_build(name: &str, resolution: usize, opts: &ProblemOptions) -> Result<Scene, OptionError> {
    if resolution < 2 {
        return Err(OptionError::new("resolution", format!("resolution must be at least 2 (got {resolution})")));
    }
    if info(name).is_none() {
        return Err(OptionError::new("problem", unknown_problem(name)));
    }
    opts.check(name)?;
    let key = problem_key(name);
    let scene = match key.as_str() {
        "sod" => sod_tube(resolution, opts.tube_width, opts.tube_lattice),
        "sedov" => sedov(resolution),
        "noh" => noh(resolution),
        "gresho" => gresho(resolution),
        "brio-wu" => brio_wu_tube(resolution, opts.tube_width, opts.tube_lattice),
        "alfven" | "alfven-vp" => mhd::alfven_with(resolution, opts.layout()),
        "orszag-tang" | "orszag-tang-vp" => mhd::orszag_tang_with(resolution, opts.layout()),
        "current-loop" => mhd::current_loop_with(resolution, opts.layout()),
        "mhd-blast" => mhd::mhd_blast_with(resolution, opts.layout()),
        "rotor" => rotor(resolution),
        "monopole" => mhd::monopole_with(resolution, opts.layout()),
        "thesis-monopole" => thesis_monopole(resolution),
        "density-contrast" => density_contrast(2.0, true, resolution),
        "density-contrast-spacing" => density_contrast(2.0, false, resolution),
        "static-low-beta" => static_low_beta(resolution),
        "cosmo-box" => {
            crate::ics::cosmo::cosmo_box_with_info(&crate::ics::cosmo::CosmoBoxParams { n: resolution, ..Default::default() })
                .map_err(|e| OptionError::new("resolution", e))?
                .0
        }
        _ => return Err(OptionError::new("problem", unknown_problem(name))),
    };
    Ok(scene)
}

/// Looks up a problem's catalogue entry.
pub fn info(name: &str) -> Option<&'static ProblemInfo> {
    let key = problem_key(name);
    PROBLEMS.iter().chain(COSMO_PROBLEMS).find(|p| p.name == key)
}

fn unknown_problem(name: &str) -> String {
    let names: Vec<&str> = PROBLEMS.iter().chain(COSMO_PROBLEMS).map(|p| p.name).collect();
    let mut msg = format!("unknown problem '{name}'; available: {}", names.join(", "));
    if let Some(best) = closest_name(name) {
        msg.push_str(&format!(" (did you mean '{best}'?)"));
    }
    msg
}

/// The catalogue name closest to `name` (edit distance, with prefix/substring matches
/// preferred), if any is plausibly what was meant.
pub fn closest_name(name: &str) -> Option<&'static str> {
    let key = problem_key(name);
    if key.is_empty() {
        return None;
    }
    if let Some(p) = PROBLEMS.iter().chain(COSMO_PROBLEMS).find(|p| p.name.starts_with(&key) || key.starts_with(p.name)) {
        return Some(p.name);
    }
    let (best, d) = PROBLEMS
        .iter()
        .chain(COSMO_PROBLEMS)
        .map(|p| (p.name, levenshtein(&key, p.name)))
        .min_by_key(|&(_, d)| d)?;
    (d <= (best.len().max(key.len()) / 2).max(2)).then_some(best)
}

/// Edit distance (insertions, deletions, substitutions) between two strings.
fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

// ---------------------------------------------------------------------------------------------
// Shared construction helpers.

/// Accumulates particles and turns them into a [`Scene`].
#[derive(Default)]
pub(crate) struct Builder {
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    m: Vec<f64>,
    rho: Vec<f64>,
    u: Vec<f64>,
    b: Vec<Vec3>,
}

impl Builder {
    pub(crate) fn with_capacity(n: usize) -> Self {
        Self {
            x: Vec::with_capacity(n),
            v: Vec::with_capacity(n),
            m: Vec::with_capacity(n),
            rho: Vec::with_capacity(n),
            u: Vec::with_capacity(n),
            b: Vec::with_capacity(n),
        }
    }

    /// Adds a particle of mass `m` at `x` in a region of density `rho` and pressure `p`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add(&mut self, x: Vec3, v: Vec3, m: f64, rho: f64, p: f64, gamma: f64, b: Vec3) {
        assert!(p > 0.0 && gamma > 1.0, "non-physical pressure {p} or gamma {gamma}");
        self.add_u(x, v, m, rho, p / ((gamma - 1.0) * rho), b);
    }

    /// Adds a particle with a given specific internal energy `u`.
    pub(crate) fn add_u(&mut self, x: Vec3, v: Vec3, m: f64, rho: f64, u: f64, b: Vec3) {
        assert!(m > 0.0 && rho > 0.0 && u > 0.0 && u.is_finite(), "non-physical particle state m={m} rho={rho} u={u}");
        self.x.push(x);
        self.v.push(v);
        self.m.push(m);
        self.rho.push(rho);
        self.u.push(u);
        self.b.push(b);
    }

    /// Finalises the scene; `mhd` allocates the MHD fields and fills `b_initial`.
    pub(crate) fn finish(self, name: String, domain: Domain, gamma: f64, t_end: f64, mhd: bool) -> Scene {
        let n = self.x.len();
        let mut gas = Gas::new(n, mhd);
        for i in 0..n {
            let mut x = self.x[i];
            domain.wrap(&mut x);
            gas.x[i] = x;
            gas.v[i] = self.v[i];
            gas.v_full[i] = self.v[i];
            gas.mass[i] = self.m[i];
            gas.rho[i] = self.rho[i];
            gas.h[i] = H_GUESS_ETA * (self.m[i] / self.rho[i]).cbrt();
            gas.u[i] = self.u[i];
            gas.u_full[i] = self.u[i];
        }
        let particles = Particles { gas, ..Default::default() };
        Scene {
            name,
            particles,
            domain,
            gamma,
            b_initial: mhd.then_some(self.b),
            t_end,
            mu_0: 1.0,
        }
    }
}

/// Stores the scene's vector potential A(x) (comoving; the periodic part, B − ⟨B⟩ = ∇×A) in
/// `gas.mhd.a_vec` for the vector-potential formulation (`mhd::vector_potential`); the
/// direct-induction scheme ignores it.
pub(crate) fn set_vector_potential(scene: &mut Scene, a: impl Fn(&Vec3) -> Vec3) {
    let gas = &mut scene.particles.gas;
    let av: Vec<Vec3> = gas.x.iter().map(&a).collect();
    if let Some(m) = gas.mhd.as_mut() {
        m.a_vec = av;
    }
}

/// BCC cells per unit length for `resolution³` particles per unit volume (≥ `min`).
pub(crate) fn bcc_cells_per_unit(resolution: f64, min: usize) -> usize {
    ((resolution / 2f64.cbrt()).round() as usize).max(min)
}

/// Number density of a lattice of `kind` with `cells` filling `extent`.
pub(crate) fn number_density(kind: crate::ics::LatticeKind, cells: [usize; 3], extent: Vec3) -> f64 {
    (kind.sites_per_cell() * cells[0] * cells[1] * cells[2]) as f64 / (extent[0] * extent[1] * extent[2])
}
