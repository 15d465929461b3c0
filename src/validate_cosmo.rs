//! Cosmology and gravity validators of `spmhd validate` (issue 4).
//!
//! | problem | what is measured per rung | acceptance |
//! |---|---|---|
//! | `zeldovich` | EdS pancake (z_c = 1, z_i = 100 → z = 1.5), hydro and MHD (B at 45° in x–y): per-particle L1 of x, v, ρ, T against the Zel'dovich solution at each particle's Lagrangian q; comoving B_y vs B₀ρ/ρ̄ and B_x vs B₀ | see [`zeldovich_pass`] |
//! | `expansion` | uniform ΛCDM box z = 63 → 0 without gravity, constant comoving field, on a lattice and on a glass: max \|a²B_phys − B₀\|/B₀, mean/max h\|∇·B\|/\|B\| at start and end | lattice 1e-4, glass 1e-3, ∇·B ≤ its initial level |
//! | `growth` | DM-only ΛCDM box, TreePM, z = 63 → 2: P(k)/P₀(k) ÷ (D/D₀)² − 1 in the low-k bins | 5 % |
//! | `ewald` | TreePM vs Ewald on a random periodic set: 50/99/99.9 % relative force errors, error vs cost over θ_cr and mesh sizes | 99 % < 1 % at the default MAC with mesh ≈ N^{1/3} |
//! | `zeldovich-vp` | the MHD pancake of `zeldovich` with direct induction and with the vector potential side by side (issue 7): the same norms, E_mag against flux freezing, h\|∇·B\|/\|B\| with both SPH divergence operators | see [`zeldovich_vp_pass`] |
//! | `expansion-vp` | `expansion` with both formulations on both layouts | as `expansion`; vector potential on the lattice to round-off ([`EXPANSION_VP_LATTICE_TOL`]) |
//! | `evrard` | Evrard collapse, open boundaries, tree gravity, weak B_z: \|ΔE/E\| to t = 0.8; binned ρ, v_r, entropy profiles vs the 1-D Lagrangian reference ([`spmhd_physics::analytic::evrard`]) | see [`evrard_pass`] |
//!
//! Each problem runs a ladder of resolutions (`--quick`: the smallest rung only) and writes
//! `results.{csv,json}` (one row per rung and norm, with wall time and threads),
//! `error_vs_time.png` and per-rung profile plots into `<output>/<problem>/`; the `-vp` problems
//! also write `variants.csv` and `error_vs_wall_variants.png` (each formulation's error against
//! its own wall time, `validate_mhd::record_variants`).

use crate::run::RunError;
use crate::validate_mhd::{record_variants, reevaluate, VariantCost};
use crate::validate::{simulate_scene, Outcome, ProfilePlot, Report, Request};
use spmhd_core::config::Config;
use spmhd_core::cosmology::{Cosmology, CosmologyParams};
use spmhd_core::kernel::KernelChoice;
use spmhd_core::particles::Vec3;
use spmhd_core::units::UnitSystem;
use spmhd_io::plot::{plot_error_vs_time, plot_lines, plot_profiles, PlotOptions, Series};
use spmhd_io::table::{Table, Value};
use spmhd_physics::analytic::evrard as evr;
use spmhd_physics::analytic::zeldovich::Zeldovich;
use spmhd_physics::gravity;
use spmhd_physics::ics::cosmo::{measure_power, microgauss_to_internal, CosmoBoxParams};
use spmhd_physics::problems::cosmo as pc;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The problems of this module with their descriptions.
pub const COSMO_VALIDATIONS: [(&str, &str); 7] = [
    ("zeldovich", "Zel'dovich pancake (EdS, lambda = 64 Mpc, h = 1, z_c = 1, z_i = 100, T_i = 100 K; SWIFT ZeldovichPancake_3D): gas only, TreePM, run to z = 1.5 (rho_max = 5 rho_mean); hydro and MHD (comoving B0 = 0.01 muG at 45 deg in x-y) against the analytic solution"),
    ("zeldovich-vp", "MHD Zel'dovich pancake (as zeldovich) with direct induction and with the vector potential (A_z = B0y x displacement, B_ext = B0) side by side: flux freezing B_y = B0y rho/rho_mean, B_x = B0x, div B with both operators, E_mag (--quick: vector potential only)"),
    ("expansion", "Uniform expanding box (FLAMINGO LCDM, z = 63 -> 0, no gravity, constant comoving field 1e-6 muG) on a lattice and on a glass: comoving B constant, div B at its initial level"),
    ("expansion-vp", "Uniform expanding box (as expansion) with direct induction and with the vector potential (B carried as B_ext a^(3 gamma/2 - 2), A = 0) on a lattice and on a glass"),
    ("growth", "Linear growth: dark-matter-only LCDM box (500 cMpc, EH98, z = 63 -> 2, TreePM): low-k P(k) grows as D(a)^2"),
    ("ewald", "TreePM forces on a random periodic set against an Ewald sum: 50/99/99.9 % relative errors, error vs cost over opening angles and mesh sizes"),
    ("evrard", "Evrard (1988) adiabatic collapse, M = R = G = 1, u = 0.05, open boundaries, tree gravity, weak field Bz = 0.01 (beta ~ 200): energy conservation and rho, v_r, entropy profiles at t = 0.8 against a 1-D Lagrangian reference"),
];

pub fn has_validator(name: &str) -> bool {
    COSMO_VALIDATIONS.iter().any(|p| p.0 == name)
}

pub fn list() -> Vec<(&'static str, &'static str)> {
    COSMO_VALIDATIONS.to_vec()
}

/// Resolutions of a ladder (`quick`: the CI rung).
pub fn ladder(name: &str, quick: bool) -> Vec<usize> {
    let (q, full): (usize, &[usize]) = match name {
        "zeldovich" | "zeldovich-vp" => (12, &[12, 16, 24]),
        "expansion" | "expansion-vp" => (6, &[6, 8, 12]),
        "growth" => (16, &[16, 32, 64]),
        "ewald" => (2000, &[2000, 5000, 10000]),
        "evrard" => (12, &[12, 16, 24]),
        _ => (8, &[8]),
    };
    if quick {
        vec![q]
    } else {
        full.to_vec()
    }
}

/// One rung: its cost and what it measured.
struct CosmoRung {
    n_part: usize,
    steps: u64,
    wall: f64,
    norms: Vec<(String, f64)>,
    pass: bool,
    note: String,
    lines: Vec<String>,
    profiles: Vec<ProfilePlot>,
}

fn err(e: impl std::fmt::Display) -> RunError {
    RunError::Other(e.to_string())
}

/// First rung of the ladder the request runs (restarts `variants.csv`).
fn first_rung(name: &str, req: &Request) -> Option<usize> {
    if req.resolutions.is_empty() {
        ladder(name, req.quick).first().copied()
    } else {
        req.resolutions.first().copied()
    }
}

/// Runs the validation ladder of one cosmology/gravity problem.
pub fn run(req: &Request) -> Result<Report, RunError> {
    let name = req.problem.as_str();
    let resolutions = if req.resolutions.is_empty() { ladder(name, req.quick) } else { req.resolutions.clone() };
    let dir = req.output.join(name);
    std::fs::create_dir_all(&dir).map_err(|e| err(format!("cannot create {}: {e}", dir.display())))?;
    let threads = rayon::current_num_threads();
    let desc = COSMO_VALIDATIONS.iter().find(|p| p.0 == name).map(|p| p.1).unwrap_or("");
    let mut text = String::new();
    let _ = writeln!(text, "{name}: {desc}");
    let mut table = Table::new(["problem", "resolution", "n_part", "threads", "steps", "wall_s", "norm", "value", "pass"]);
    let mut norms = Vec::new();
    let mut pass = true;
    let mut series: std::collections::BTreeMap<String, Vec<(f64, f64)>> = Default::default();
    for &res in &resolutions {
        let rung = match name {
            "zeldovich" => zeldovich_rung(res, req)?,
            "expansion" => expansion_rung(res, req)?,
            "zeldovich-vp" => zeldovich_vp_rung(res, req, &dir, first_rung(name, req))?,
            "expansion-vp" => expansion_vp_rung(res, req, &dir, first_rung(name, req))?,
            "growth" => growth_rung(res, req, &dir)?,
            "ewald" => ewald_rung(res, &dir)?,
            "evrard" => evrard_rung(res, req)?,
            _ => return Err(err(format!("`{name}` is not a cosmology validation problem"))),
        };
        let _ = writeln!(
            text,
            "  res {res:>5}: N = {:>8}, {:>5} steps, wall {:>8.2} s ({threads} threads) {}{}",
            rung.n_part,
            rung.steps,
            rung.wall,
            if rung.pass { "pass" } else { "FAIL" },
            if rung.note.is_empty() { String::new() } else { format!("; {}", rung.note) }
        );
        for l in &rung.lines {
            let _ = writeln!(text, "      {l}");
        }
        for (k, v) in &rung.norms {
            let _ = writeln!(text, "      {k} = {v:.4e}");
            table
                .push_row(vec![
                    Value::from(name),
                    Value::from(res),
                    Value::from(rung.n_part),
                    Value::from(threads),
                    Value::from(rung.steps),
                    Value::F64(rung.wall),
                    Value::from(k.as_str()),
                    Value::F64(*v),
                    Value::from(rung.pass),
                ])
                .map_err(err)?;
            norms.push((res, k.clone(), *v));
            if !k.contains("initial") && !k.starts_with("n_") {
                series.entry(k.clone()).or_default().push((rung.wall, *v));
            }
        }
        pass &= rung.pass;
        for p in &rung.profiles {
            let path = dir.join(format!("{}_{res}.png", p.stem));
            let exact = p.exact.as_ref().map(|(x, q)| (x.as_slice(), q.as_slice()));
            plot_profiles(&path, &p.title, &p.x_label, &p.y_label, (&p.px, &p.pq), exact).map_err(|e| err(format!("{}: {e}", path.display())))?;
        }
    }
    let s: Vec<Series> = series.into_iter().map(|(k, v)| Series::new(k, v)).collect();
    if s.iter().any(|x| x.points.iter().any(|&(t, e)| t > 0.0 && e > 0.0 && t.is_finite() && e.is_finite())) {
        plot_error_vs_time(dir.join("error_vs_time.png"), &format!("{name}: error vs wall time ({threads} threads)"), &s, "error").map_err(err)?;
    }
    table.write_csv(dir.join("results.csv")).map_err(err)?;
    table.write_json(dir.join("results.json")).map_err(err)?;
    let _ = writeln!(text, "  {}: wrote {}/results.{{csv,json}}, error_vs_time.png and the per-rung plots", if pass { "PASS" } else { "FAIL" }, dir.display());
    Ok(Report { text, table, norms, pass })
}

// ------------------------------------------------------------------------------------------
// Shared configuration pieces

const COSMO_UNITS: &str = "InternalUnitSystem: { UnitMass_in_cgs: 1.98841e43, UnitLength_in_cgs: 3.08567758149e24, UnitVelocity_in_cgs: 1.0e5, UnitCurrent_in_cgs: 1.0, UnitTemp_in_cgs: 1.0 }";
/// The production MHD settings of `configs/cosmo-box.yml`.
const COSMO_MHD: &str = "MHD: { monopole_subtraction: 1.0, artificial_diffusion: 0.0, hyperbolic_dedner: 1.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0 }";
const COSMO_MHD_SCHEMES: &str = "mhd: direct-induction, divergence_operator: symmetric, cleaning: dedner, resistivity: none";
/// The formulations of the `-vp` problems: (label, norm prefix, internal overrides). The
/// vector potential differs from the production scheme in `Schemes:mhd` only: the same ICs,
/// MHD constants, Børve correction and (diagnostic) symmetric ∇·B operator; `cleaning: dedner`
/// drives its gauge scalar towards the Coulomb gauge instead of cleaning B.
const FORMULATIONS: [(&str, &str, &str); 2] = [("DI", "di", ""), ("VP", "vp", "Schemes:mhd=vector-potential")];

fn formulation_overrides(ov: &str) -> Vec<String> {
    if ov.is_empty() {
        vec![]
    } else {
        vec![ov.to_string()]
    }
}

fn cosmology_yaml(c: &CosmologyParams) -> String {
    format!(
        "Cosmology: {{ h: {}, a_begin: {:.12e}, a_end: {:.12e}, Omega_cdm: {}, Omega_b: {}, Omega_lambda: {}, Omega_r: {} }}",
        c.h, c.a_begin, c.a_end, c.omega_cdm, c.omega_b, c.omega_lambda, c.omega_r
    )
}

/// Softening `eps` (comoving = maximal physical, so the comoving value applies throughout)
/// and a PM mesh of `mesh` cells.
fn gravity_yaml(eps: f64, mesh: usize, mac: &str) -> String {
    format!(
        "Gravity: {{ eta: 0.025, MAC: {mac}, theta_cr: 0.7, comoving_DM_softening: {eps:.6e}, max_physical_DM_softening: {eps:.6e}, comoving_baryon_softening: {eps:.6e}, max_physical_baryon_softening: {eps:.6e}, mesh_side_length: {mesh} }}"
    )
}

fn even_mesh(n: usize) -> usize {
    (n.max(16) + 1) / 2 * 2
}

fn config(yaml: &str, name: &str, req: &Request, internal: &[String]) -> Result<Config, RunError> {
    let mut ov = req.params.clone();
    ov.extend_from_slice(internal);
    Ok(Config::from_yaml(yaml, &format!("validate:{name}"), &ov)?)
}

/// Mean h|∇·B|/|B| over the gas with the symmetric (thesis eq. 2.17) and the anti-symmetric
/// difference (eq. 2.18) SPH divergence, re-evaluated from the final state whichever operator
/// the run used (`validate_mhd::reevaluate`). The difference form is the one paired with the
/// SPH curl of the vector potential (B = B_ext + ∇×A by SE15 §2's difference curl): its ∇·B
/// is the commutator error of two difference operators only. The symmetric form measures a
/// uniform field on a non-uniform particle set as divergent (its discretisation error), which
/// dominates the production scheme's reported ∇·B in the pancake.
fn div_b_operators(o: &Outcome, kernel: &str) -> Result<(f64, f64), RunError> {
    let g = &o.particles.gas;
    let m = g.mhd.as_ref().ok_or_else(|| err("no MHD fields"))?;
    let kc = KernelChoice::from_name(kernel).ok_or_else(|| err(format!("kernel `{kernel}`")))?;
    let all: Vec<usize> = (0..g.len()).collect();
    let re = spmhd_core::with_kernel!(kc, K => reevaluate::<K>(g, m, &o.domain, &all, None));
    let (mut s, mut a) = (0.0, 0.0);
    for (i, r) in re.iter().enumerate() {
        let b = (m.b_over_rho[i] * g.rho[i]).norm();
        if b > 0.0 {
            s += g.h[i] * r.div_sym.abs() / b;
            a += g.h[i] * r.div_anti.abs() / b;
        }
    }
    let nf = g.len().max(1) as f64;
    Ok((s / nf, a / nf))
}

/// Mean and max of h|∇·B|/|B| over the gas.
fn div_b_level(o: &Outcome) -> (f64, f64) {
    let g = &o.particles.gas;
    let Some(m) = g.mhd.as_ref() else { return (f64::NAN, f64::NAN) };
    let (mut s, mut mx) = (0.0, 0.0f64);
    for i in 0..g.len() {
        let b = (m.b_over_rho[i] * g.rho[i]).norm();
        let r = if b > 0.0 { g.h[i] * m.div_b[i].abs() / b } else { 0.0 };
        s += r;
        mx = mx.max(r);
    }
    (s / g.len().max(1) as f64, mx)
}

// ------------------------------------------------------------------------------------------
// Zel'dovich pancake

/// End of the pancake runs: z = 1.5, where ρ_max/ρ̄ = 5 (before the caustic at z_c = 1).
pub const PANCAKE_Z_END: f64 = 1.5;

/// Acceptance of the pancake runs: per-particle mean relative errors at z = 1.5.
///
/// The pressureless solution is exact for the gas while P ≪ ρv² (T ~ 0.1 K), and before the
/// caustic the flow has no shock, so the runs use no artificial viscosity
/// (`SPH: viscosity_alpha{,_min,_max}: 0`), as SWIFT's ZeldovichPancake examples do (minimal
/// SPH, α_visc = 0; swift-mhd-notes §3). With SPHENIX's switch on, α saturates at α_max in the
/// cold converging layers (S/(c_s² + S) → 1 as c_s → 0) and heats them from 0.1 K to ~10⁶ K
/// (mean relative T error 6.7e6 at 12³) while x, v and ρ change by < 2 %. What remains is
/// resolution: with 12–24 lattice planes per wavelength the kernel (support ≈ 2.4 spacings)
/// spans the whole inner pancake and the SPH density under-estimates the 5 ρ̄ peak (measured
/// ρ_max/ρ̄ = 4.0 at 12³, 4.9 at 16³). The gates are those of the 12³ quick rung with
/// 1.35–2× margin (measured, mesh 24: x 3.2e-2, v 0.149, ρ 0.140, T 8.1e-2, B_y 0.125,
/// B_x 0.072; 16³: x 1.9e-2, v 0.098, ρ 0.111, T 5.9e-2; deterministic lattice set-up);
/// they fail for wrong a-factors or growth (a run stopped at z = 2.5, A = 0.57 instead of
/// 0.8, would be off by ≈ 0.29 × ⟨|sin kq|⟩ ≈ 0.18 of the displacement amplitude in x) and
/// for any heating of the adiabatic flow (T gate 0.15: viscous heating gives ~10⁶).
fn zeldovich_pass(norms: &[(String, f64)]) -> bool {
    let get = |k: &str| norms.iter().find(|(n, _)| n == k).map(|p| p.1);
    let lim = [("hydro_L1_x", 0.05), ("hydro_L1_v", 0.2), ("hydro_L1_rho", 0.25), ("hydro_L1_T", 0.15), ("mhd_L1_x", 0.05), ("mhd_L1_v", 0.2), ("mhd_L1_rho", 0.25), ("mhd_L1_T", 0.15), ("mhd_L1_By", 0.25), ("mhd_L1_Bx", 0.1)];
    lim.iter().all(|(k, l)| get(k).is_some_and(|v| v.is_finite() && v < *l))
}

/// Acceptance of `zeldovich-vp` (norm prefixes `di`, `vp`; `--quick` runs `vp` only).
///
/// * Both formulations: the `zeldovich` gates on x (0.05), v (0.2) and ρ (0.25) — the field
///   is kinematic (measured E_kin(VP)/E_kin(DI) − 1 = −3.9e-5 at 12³, 5.2e-6 at 16³), so
///   these are the same gravity + hydro.
/// * Direct induction: the `zeldovich` field gates, B_y 0.25, B_x 0.1.
/// * Vector potential, B_x < 0.01: B_x = B_ext,x + ∂_y A_z − ∂_z A_y is B_ext,x up to the
///   in-plane asymmetries of the TreePM forces (measured 1.0e-4 at 12³, 3.0e-5 at 16³,
///   against 7.3e-2 / 6.4e-2 for direct induction, whose B_x/ρ responds to the mismatch of
///   the SPH induction's ∂_x v_x with the summation density and to the Dedner cleaning of
///   the symmetric operator's spurious ∇·B — not separated here).
/// * Vector potential, B_y < 0.5 (not direct induction's 0.25): B_y = B_ext,y − ∂_x A_z is an
///   SPH derivative of A_z = (B₀/√2)ψ, and the difference-form gradient (1/ρ_i) Σ m_j (…)∇W
///   weights the compressed neighbours by ρ_j/ρ_i across a layer that the kernel (2.4
///   spacings, a quarter of the box in x at 16³ in the rarefied part) does not resolve: it
///   spreads the flux of the sheet over its flanks (B_y 3.1 vs 2.0 at x − L/2 = 3 Mpc at 16³)
///   while direct induction's B_y/ρ stays put and inherits only the density-summation error.
///   Measured 0.345 (12³) → 0.260 (16³), first order (DI 0.125 → 0.088); the gate is the
///   quick rung's value with 1.45× margin (the `zeldovich` convention), a regression limit.
///   With `MHD:vp_smooth_b: true` (B̄, a second kernel average of the same profile, reported
///   in place of B) it is 0.446 → 0.382, inside this gate by 1.12× only
///   (`tests/validation_cosmo.rs::zeldovich_vp_smoothed_quick` runs it).
/// * Vector potential: mean h|∇·B|/|B| of the difference operator below
///   [`PANCAKE_VP_DIVB_TOL`].
fn zeldovich_vp_pass(norms: &[(String, f64)], quick: bool) -> bool {
    let get = |k: String| norms.iter().find(|(n, _)| *n == k).map(|p| p.1);
    let below = |k: String, l: f64| get(k).is_some_and(|v| v.is_finite() && v < l);
    let flow = [("L1_x", 0.05), ("L1_v", 0.2), ("L1_rho", 0.25)];
    let field: &[(&str, &str, f64)] = &[("di", "L1_By", 0.25), ("di", "L1_Bx", 0.1), ("vp", "L1_By", 0.5), ("vp", "L1_Bx", 0.01)];
    let prefixes: &[&str] = if quick { &["vp"] } else { &["di", "vp"] };
    prefixes.iter().all(|p| flow.iter().all(|(k, l)| below(format!("{p}_{k}"), *l)))
        && field.iter().filter(|f| prefixes.contains(&f.0)).all(|(p, k, l)| below(format!("{p}_{k}"), *l))
        && below("vp_divB_anti_mean".into(), PANCAKE_VP_DIVB_TOL)
}

/// Gate on the vector potential's mean h|∇·B|/|B| (difference operator) in the pancake at
/// z = 1.5. B = B_ext + ∇×A of an A_z that varies along x only has ∇·B = 0 exactly on the
/// lattice for the difference operators (the y–z sums of antisymmetric pair terms cancel by
/// symmetry); what is left comes from the y–z asymmetries of the TreePM forces (relative
/// errors ~1e-3, `ewald`), which displace the particles within their planes and make ∇·(∇×A)
/// non-zero at the commutator level of two SPH difference operators. Measured 2.2e-5 (12³)
/// and 1.1e-5 (16³); direct induction's B has 3.4e-2 with the same operator (and 0.11 / 0.09
/// with the symmetric one it runs with). The gate 1e-3 has 45× margin and fails for any
/// B that is not a curl at the level of direct induction's.
pub const PANCAKE_VP_DIVB_TOL: f64 = 1e-3;

fn zeldovich_yaml(n: usize, a_i: f64, a_end: f64, mhd: bool) -> String {
    let eps = 0.04 * 64.0 / n as f64;
    format!(
        "MetaData: {{ run_name: zeldovich }}
{COSMO_UNITS}
{cosmo}
TimeIntegration: {{ time_begin: 0.0, time_end: 1.0, dt_min: 1.0e-10, dt_max: 1.0e-2 }}
Snapshots: {{ basename: zeldovich, scale_factor_first: {a_end:.12e}, delta_time: 1.5 }}
Statistics: {{ scale_factor_first: {a_i:.12e}, delta_time: 1.05 }}
{grav}
SPH: {{ resolution_eta: 1.2348, CFL_condition: 0.1, adiabatic_index: 1.6666666667, minimal_temperature: 0.0, viscosity_alpha: 0.0, viscosity_alpha_max: 0.0, viscosity_alpha_min: 0.0 }}
{mhd_section}
InitialConditions: {{ problem: zeldovich, resolution: {n}, periodic: 1 }}
Schemes: {{ kernel: wendland-C2, {mhd_schemes}gravity: treepm }}
",
        cosmo = cosmology_yaml(&pc::eds(a_i, a_end)),
        // Mesh of 2n cells: the short-range tree walk stays within r_cut = 2.8 spacings, half
        // the cost of mesh n (34 s vs 62 s per variant at 12³ on the shared machine) for
        // somewhat larger errors (x 3.1e-2 / v 0.147 vs 2.2e-2 / 0.112 with mesh n: a mesh
        // finer than the particle planes aliases their CIC deposit).
        grav = gravity_yaml(eps, even_mesh(2 * n), "adaptive"),
        mhd_section = if mhd { COSMO_MHD } else { "" },
        mhd_schemes = if mhd { format!("{COSMO_MHD_SCHEMES}, ") } else { String::new() },
    )
}

/// Per-particle comparison of a finished pancake run with the Zel'dovich solution.
fn zeldovich_norms(o: &Outcome, p: &pc::PancakeParams, prefix: &str, profiles: &mut Vec<ProfilePlot>) -> Vec<(String, f64)> {
    let units = &p.units;
    let g = &o.particles.gas;
    let n = p.n;
    let l = o.domain.size.x;
    let sol = Zeldovich { lambda: l, ..p.solution };
    let a = p.a_end;
    let z = 1.0 / a - 1.0;
    let cosmo = Cosmology::new(pc::eds(1.0 / (1.0 + sol.z_i), a), units, sol.gamma).expect("EdS");
    let h0 = cosmo.hubble(1.0);
    let rho_bar = cosmo.critical_density_0();
    let k = sol.k();
    let amp_x = sol.amplitude(z) / k;
    let amp_v = h0 * (1.0 + sol.z_c) / (1.0 + z).sqrt() / k;
    let dx = l / n as f64;
    let gm = sol.gamma;
    let t_of_u = |u_c: f64| u_c * a.powf(-3.0 * (gm - 1.0)) * (gm - 1.0) * pc::PANCAKE_MU * units.proton_mass() / units.boltzmann_k();
    let b0 = microgauss_to_internal(p.b0_microgauss, units) * std::f64::consts::FRAC_1_SQRT_2;
    let b_comoving = a.powf(2.0 - 1.5 * gm);
    let (mut ex, mut ev, mut er, mut et, mut eby, mut ebx) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    // Comoving magnetic energy Σ (m/ρ)|B|² (× 1/2μ0, common) against flux freezing at each
    // particle's exact density: B = (B₀/√2)(1, δ, 0), volume m/(ρ̄ δ).
    let (mut emag, mut emag_exact) = (0.0, 0.0);
    // Vector potential (a_vec holds predicted and full A, 2N entries): comoving A_z against
    // the exact A_z = (B₀/√2) ψ(q) of the flux-frozen field (problems::zeldovich_pancake),
    // which separates the evolution of A (v × B_ext, Hubble term) from the SPH curl.
    let vp = g.mhd.as_ref().is_some_and(|m| m.a_vec.len() == 2 * g.len());
    let (mut ea, mut a_norm) = (0.0, 0.0);
    let mut prof: [Vec<f64>; 6] = Default::default();
    let mut t_err = Vec::with_capacity(g.len());
    for i in 0..g.len() {
        let idx = (g.id[i] - 1) as usize;
        let q = -0.5 * l + ((idx / (n * n)) as f64 + 0.5) * dx;
        let x_exact = sol.position(q, z) + 0.5 * l;
        let mut d = g.x[i].x - x_exact;
        d -= l * (d / l).round();
        ex += d.abs() / amp_x;
        let v_pec = g.v_full[i].x / a;
        ev += (v_pec - sol.peculiar_velocity(q, z, h0)).abs() / amp_v;
        let delta = sol.density_contrast(q, z);
        er += (g.rho[i] / rho_bar / delta - 1.0).abs();
        let t = t_of_u(g.u_full[i]);
        let dt_rel = (t / sol.temperature(q, z) - 1.0).abs();
        et += dt_rel;
        t_err.push(dt_rel);
        if let Some(m) = g.mhd.as_ref() {
            let b = m.b_over_rho[i] * g.rho[i] * b_comoving;
            eby += (b.y / (b0 * delta) - 1.0).abs();
            ebx += (b.x / b0 - 1.0).abs();
            emag += g.mass[i] / g.rho[i] * b.norm_squared();
            if vp {
                let a_exact = b0 * (sol.position(q, z) - q);
                ea += (m.a_vec[i].z * b_comoving - a_exact).abs();
                a_norm += a_exact.abs();
            }
            emag_exact += g.mass[i] / (rho_bar * delta) * b0 * b0 * (1.0 + delta * delta);
            prof[5].push(b.y / b0);
        }
        let xr = g.x[i].x - 0.5 * l;
        prof[0].push(xr);
        prof[1].push(g.rho[i] / rho_bar);
        prof[2].push(v_pec);
        prof[3].push(t);
    }
    let nf = g.len() as f64;
    let mut norms = vec![
        (format!("{prefix}_L1_x"), ex / nf),
        (format!("{prefix}_L1_v"), ev / nf),
        (format!("{prefix}_L1_rho"), er / nf),
        (format!("{prefix}_L1_T"), et / nf),
        (format!("{prefix}_median_T"), median(&mut t_err)),
    ];
    if g.mhd.is_some() {
        norms.push((format!("{prefix}_L1_By"), eby / nf));
        norms.push((format!("{prefix}_L1_Bx"), ebx / nf));
        norms.push((format!("{prefix}_Emag_rel_dev"), (emag / emag_exact - 1.0).abs()));
        if vp {
            norms.push((format!("{prefix}_L1rel_Az"), ea / a_norm));
        }
    }
    // Exact curves on a fine Lagrangian grid.
    let qs: Vec<f64> = (0..800).map(|j| -0.5 * l + l * (j as f64 + 0.5) / 800.0).collect();
    let xs: Vec<f64> = qs.iter().map(|&q| sol.position(q, z)).collect();
    let mut curves: Vec<(&str, &str, usize, Vec<f64>)> = vec![
        ("rho", "comoving density / mean", 1, qs.iter().map(|&q| sol.density_contrast(q, z)).collect()),
        ("vx", "peculiar velocity v_x [km/s]", 2, qs.iter().map(|&q| sol.peculiar_velocity(q, z, h0)).collect()),
        ("T", "temperature [K]", 3, qs.iter().map(|&q| sol.temperature(q, z)).collect()),
    ];
    if g.mhd.is_some() {
        curves.push(("By", "comoving B_y / (B0/sqrt2)", 5, qs.iter().map(|&q| sol.density_contrast(q, z)).collect()));
    }
    for (stem, label, col, exact) in curves {
        profiles.push(ProfilePlot {
            stem: format!("{prefix}_{stem}"),
            title: format!("Zel'dovich pancake ({prefix}), {n}^3, z = {z:.2}"),
            x_label: "x - L/2 [Mpc]".into(),
            y_label: label.into(),
            px: prof[0].clone(),
            pq: prof[col].clone(),
            exact: Some((xs.clone(), exact)),
        });
    }
    norms
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// One pancake run to z = 1.5 (`internal`: overrides after the user's) with its norms
/// (prefixed `prefix`) appended to the rung; returns the outcome, its norms and the config.
fn pancake_variant(n: usize, field: pc::PancakeField, prefix: &str, name: &str, internal: &[String], req: &Request, rung: &mut CosmoRung) -> Result<(Outcome, Vec<(String, f64)>, Config), RunError> {
    let a_end = 1.0 / (1.0 + PANCAKE_Z_END);
    let p = pc::PancakeParams { n, field, a_end, ..Default::default() };
    let a_i = 1.0 / (1.0 + p.solution.z_i);
    let scene = pc::zeldovich_pancake(&p).map_err(err)?;
    let cfg = config(&zeldovich_yaml(n, a_i, a_end, field != pc::PancakeField::None), name, req, internal)?;
    let o = simulate_scene(&cfg, scene, false, false)?;
    rung.steps += o.steps;
    rung.wall += o.wall;
    let norms = zeldovich_norms(&o, &p, prefix, &mut rung.profiles);
    let rho_max = o.particles.gas.rho.iter().cloned().fold(0.0, f64::max) / Cosmology::new(pc::eds(a_i, a_end), &p.units, p.solution.gamma).map_err(err)?.critical_density_0();
    rung.lines.push(format!("{prefix}: {} steps, {:.2} s, rho_max/rho_mean = {rho_max:.3} (analytic 5), h failures {}", o.steps, o.wall, o.h_failures));
    if field != pc::PancakeField::None {
        let (mean, max) = div_b_level(&o);
        rung.lines.push(format!("{prefix}: h|div B|/|B| ({} operator of the run) mean {mean:.2e}, max {max:.2e} at z = {PANCAKE_Z_END}", cfg.schemes.divergence_operator));
    }
    rung.norms.extend(norms.iter().cloned());
    Ok((o, norms, cfg))
}

fn zeldovich_rung(n: usize, req: &Request) -> Result<CosmoRung, RunError> {
    let mut rung = CosmoRung { n_part: n * n * n, steps: 0, wall: 0.0, norms: vec![], pass: true, note: String::new(), lines: vec![], profiles: vec![] };
    for (prefix, field) in [("hydro", pc::PancakeField::None), ("mhd", pc::PancakeField::Oblique)] {
        pancake_variant(n, field, prefix, "zeldovich", &[], req, &mut rung)?;
    }
    rung.pass = zeldovich_pass(&rung.norms);
    Ok(rung)
}

/// `zeldovich-vp`: the MHD pancake with both formulations (`--quick`: the vector potential
/// only — the direct-induction MHD pancake of the same rung is `zeldovich --quick`).
fn zeldovich_vp_rung(n: usize, req: &Request, dir: &Path, first: Option<usize>) -> Result<CosmoRung, RunError> {
    let mut rung = CosmoRung { n_part: n * n * n, steps: 0, wall: 0.0, norms: vec![], pass: true, note: String::new(), lines: vec![], profiles: vec![] };
    let mut rows = Vec::new();
    let mut e_kin = Vec::new();
    for (label, prefix, ov) in FORMULATIONS {
        if req.quick && label == "DI" {
            continue;
        }
        let (o, mut norms, cfg) = pancake_variant(n, pc::PancakeField::Oblique, prefix, "zeldovich-vp", &formulation_overrides(ov), req, &mut rung)?;
        let (sym, anti) = div_b_operators(&o, &cfg.schemes.kernel)?;
        let extra = [(format!("{prefix}_divB_sym_mean"), sym), (format!("{prefix}_divB_anti_mean"), anti)];
        rung.lines.push(format!(
            "{prefix}: re-evaluated mean h|div B|/|B|: symmetric {sym:.3e}, difference {anti:.3e}; E_kin {:.6e}, E_therm {:.6e}, E_mag {:.6e} (internal) at z = {PANCAKE_Z_END}",
            o.last.e_kin, o.last.e_therm, o.last.e_mag
        ));
        e_kin.push(o.last.e_kin);
        rung.norms.extend(extra.iter().cloned());
        norms.extend(extra);
        rows.push(VariantCost { variant: label.into(), n_gas: o.particles.gas.len(), steps: o.steps, wall: o.wall, norms });
    }
    if let [di, vp] = e_kin[..] {
        // The field is kinematic (v_A ≈ 10 km/s ≪ the infall): the two formulations must give
        // the same flow; reported, the x/v/ρ gates of each formulation bound it.
        let d = (vp / di - 1.0).abs();
        rung.lines.push(format!("E_kin(VP)/E_kin(DI) - 1 = {:.2e}", vp / di - 1.0));
        rung.norms.push(("vp_Ekin_rel_diff_DI".into(), d));
    }
    record_variants("zeldovich-vp", dir, first, n, &rows, &|k| k.ends_with("_L1_By") || k.ends_with("_L1_Bx") || k.ends_with("_divB_anti_mean"), &mut rung.lines)?;
    rung.pass = zeldovich_vp_pass(&rung.norms, req.quick);
    rung.note = if req.quick { "vector potential only (--quick)".into() } else { "direct induction and vector potential".into() };
    Ok(rung)
}

// ------------------------------------------------------------------------------------------
// Uniform expanding box

fn cosmo_box_yaml(n: usize, a_begin: f64, a_end: f64, extra: &str, schemes: &str, c: &CosmologyParams) -> String {
    format!(
        "MetaData: {{ run_name: cosmo-validate }}
{COSMO_UNITS}
{cosmo}
TimeIntegration: {{ time_begin: 0.0, time_end: 1.0, dt_min: 1.0e-10, dt_max: 1.0e-2 }}
Snapshots: {{ basename: snap, scale_factor_first: {a_end:.12e}, delta_time: 1.5 }}
Statistics: {{ scale_factor_first: {a_begin:.12e}, delta_time: 1.05 }}
SPH: {{ resolution_eta: 1.2348, CFL_condition: 0.1, adiabatic_index: 1.6666666667, minimal_temperature: 10.0 }}
InitialConditions: {{ problem: cosmo-box, resolution: {n}, periodic: 1 }}
{extra}
Schemes: {{ kernel: wendland-C2, {schemes} }}
",
        cosmo = cosmology_yaml(&CosmologyParams { a_begin, a_end, ..*c }),
    )
}

/// Comoving-field constancy of one uniform-box run: (max, mean) of |a²B_phys − B₀x̂|/B₀.
fn field_deviation(o: &Outcome, b0: f64, a: f64, gamma: f64) -> (f64, f64) {
    let g = &o.particles.gas;
    let m = g.mhd.as_ref().expect("MHD run");
    let f = a.powf(2.0 - 1.5 * gamma);
    let want = Vec3::new(b0, 0.0, 0.0);
    let (mut mx, mut s) = (0.0f64, 0.0);
    for i in 0..g.len() {
        let d = (m.b_over_rho[i] * g.rho[i] * f - want).norm() / b0;
        mx = mx.max(d);
        s += d;
    }
    (mx, s / g.len().max(1) as f64)
}

/// Comoving field of the uniform-box runs, µG.
const EXPANSION_B0_UG: f64 = 1e-6;

/// What one uniform-box run measured.
struct ExpansionRun {
    o: Outcome,
    kernel: String,
    /// max and mean |a²B_phys − B₀|/B₀ at z = 0.
    max_dev: f64,
    mean_dev: f64,
    /// Final mean and max h|∇·B|/|B| (the run's operator).
    r0_mean: f64,
    r0_max: f64,
    /// |Σ(m/ρ)|a²B_phys|² / Σ(m/ρ)B₀² − 1| at z = 0 (comoving magnetic energy).
    emag_dev: f64,
}

/// One uniform-box run z = 63 → 0 on the lattice or the glass (`internal`: overrides after
/// the user's).
fn expansion_run(n: usize, glass: bool, name: &str, internal: &[String], req: &Request) -> Result<ExpansionRun, RunError> {
    let c = CosmologyParams::flamingo();
    let (a0, a1) = (1.0 / 64.0, 1.0);
    let b0 = microgauss_to_internal(EXPANSION_B0_UG, &UnitSystem::default());
    let extra = format!("{COSMO_MHD}\nCosmoBox: {{ box_size: 50.0, seed: 42, sigma_8: 1.0e-10, n_s: 0.967, second_order: 0, field: constant, B0: {EXPANSION_B0_UG}, glass: {} }}", u8::from(glass));
    let yaml = cosmo_box_yaml(n, a0, a1, &extra, &format!("{COSMO_MHD_SCHEMES}, gravity: none"), &c);
    let cfg = config(&yaml, name, req, internal)?;
    let scene = crate::run::build_scene(&cfg)?;
    let o = simulate_scene(&cfg, scene, false, false)?;
    let gamma = cfg.sph.adiabatic_index;
    let (max_dev, mean_dev) = field_deviation(&o, b0, a1, gamma);
    let (r0_mean, r0_max) = div_b_level(&o);
    let g = &o.particles.gas;
    let f = a1.powf(2.0 - 1.5 * gamma);
    let m = g.mhd.as_ref().ok_or_else(|| err("no MHD fields"))?;
    let (mut e, mut e0) = (0.0, 0.0);
    for i in 0..g.len() {
        let v = g.mass[i] / g.rho[i];
        e += v * (m.b_over_rho[i] * g.rho[i] * f).norm_squared();
        e0 += v * b0 * b0;
    }
    Ok(ExpansionRun { kernel: cfg.schemes.kernel.clone(), o, max_dev, mean_dev, r0_mean, r0_max, emag_dev: (e / e0 - 1.0).abs() })
}

impl ExpansionRun {
    fn line(&self, tag: &str) -> String {
        let o = &self.o;
        let vmax = o.particles.gas.v_full.iter().map(|v| v.norm()).fold(0.0, f64::max);
        format!(
            "{tag}: {} steps, {:.2} s; comoving B max dev {:.2e}, mean {:.2e}; h|divB|/|B| mean {:.2e} -> {:.2e}, max {:.2e} -> {:.2e}; comoving E_mag dev {:.2e}; max v_pec {vmax:.2e} km/s",
            o.steps, o.wall, self.max_dev, self.mean_dev, o.first.mean_r0, self.r0_mean, o.first.max_r0, self.r0_max, self.emag_dev
        )
    }
    /// ∇·B stays at its initial level: final mean ≤ 2 × initial + 1e-10 (the lattice's is
    /// round-off, measured 1.7e-12 → 4.5e-12 at 6³; the glass's is the symmetric operator's
    /// discretisation error of a constant field, 9.71e-3 → 9.71e-3).
    fn div_b_kept(&self) -> bool {
        self.r0_mean <= 2.0 * self.o.first.mean_r0 + 1e-10
    }
}

fn expansion_rung(n: usize, req: &Request) -> Result<CosmoRung, RunError> {
    let mut rung = CosmoRung { n_part: n * n * n, steps: 0, wall: 0.0, norms: vec![], pass: true, note: String::new(), lines: vec![], profiles: vec![] };
    for (layout, glass) in [("lattice", false), ("glass", true)] {
        let r = expansion_run(n, glass, "expansion", &[], req)?;
        rung.steps += r.o.steps;
        rung.wall += r.o.wall;
        rung.lines.push(r.line(layout));
        rung.norms.push((format!("{layout}_B_max_rel_dev"), r.max_dev));
        rung.norms.push((format!("{layout}_divB_mean_initial"), r.o.first.mean_r0));
        rung.norms.push((format!("{layout}_divB_mean_final"), r.r0_mean));
        // Lattice: every force and ∇·B vanish by symmetry; the only error is the leapfrog
        // integration of the a^{1/2} growth of SWIFT's internal B_c (measured 2.5e-5 at
        // Δln a ≤ 0.01, tests/cosmology.rs): bound 1e-4. Glass: issue 4's 1e-3.
        let lim = if glass { 1e-3 } else { 1e-4 };
        rung.pass &= r.max_dev < lim && r.div_b_kept();
    }
    Ok(rung)
}

/// Gate of the vector potential's comoving-field deviation on the lattice. Its B = B_ext,c +
/// ∇×A with B_ext,c = B₀ a^{3γ/2−2} in closed form (`powf`, not integrated) and A = 0 from
/// the uniform ICs; dA/dτ = v × B_ext + (∇A)ᵀv + a²H(3γ/2 − 2)A stays zero while v = 0, which
/// the lattice keeps up to round-off of the (symmetric) pressure forces. Measured 4.2e-12 at
/// 6³ and 8.0e-12 at 8³ (the A of the round-off velocities, |v_pec| ≤ 1.5e-10 km/s); the gate
/// 1e-10 keeps 12–24× margin and is 2.5e5 below direct induction's leapfrog error of the
/// Hubble term (2.5e-5).
pub const EXPANSION_VP_LATTICE_TOL: f64 = 1e-10;

/// `expansion-vp`: both formulations on both layouts (cheap: 6³ takes seconds per run).
/// Gates: direct induction as `expansion`; the vector potential [`EXPANSION_VP_LATTICE_TOL`]
/// on the lattice and issue 4's 1e-3 on the glass (the same physics: comoving B constant),
/// ∇·B at its initial level for both.
fn expansion_vp_rung(n: usize, req: &Request, dir: &Path, first: Option<usize>) -> Result<CosmoRung, RunError> {
    let mut rung = CosmoRung { n_part: n * n * n, steps: 0, wall: 0.0, norms: vec![], pass: true, note: "direct induction and vector potential, lattice and glass".into(), lines: vec![], profiles: vec![] };
    let mut rows = Vec::new();
    for (layout, glass) in [("lattice", false), ("glass", true)] {
        for (label, prefix, ov) in FORMULATIONS {
            let r = expansion_run(n, glass, "expansion-vp", &formulation_overrides(ov), req)?;
            let tag = format!("{prefix}_{layout}");
            rung.steps += r.o.steps;
            rung.wall += r.o.wall;
            rung.lines.push(r.line(&tag));
            let (sym, anti) = div_b_operators(&r.o, &r.kernel)?;
            rung.lines.push(format!("{tag}: re-evaluated final mean h|div B|/|B|: symmetric {sym:.3e}, difference {anti:.3e}"));
            let norms = vec![
                (format!("{tag}_B_max_rel_dev"), r.max_dev),
                (format!("{tag}_Emag_rel_dev"), r.emag_dev),
                (format!("{tag}_divB_mean_initial"), r.o.first.mean_r0),
                (format!("{tag}_divB_mean_final"), r.r0_mean),
                (format!("{tag}_divB_anti_mean_final"), anti),
            ];
            let lim = match (glass, label) {
                (true, _) => 1e-3,
                (false, "DI") => 1e-4,
                (false, _) => EXPANSION_VP_LATTICE_TOL,
            };
            rung.pass &= r.max_dev < lim && r.div_b_kept();
            rung.norms.extend(norms.iter().cloned());
            rows.push(VariantCost { variant: format!("{label} {layout}"), n_gas: r.o.particles.gas.len(), steps: r.o.steps, wall: r.o.wall, norms });
        }
    }
    record_variants("expansion-vp", dir, first, n, &rows, &|k| k.ends_with("_B_max_rel_dev"), &mut rung.lines)?;
    Ok(rung)
}

// ------------------------------------------------------------------------------------------
// Linear growth

/// Box side of the growth test (cMpc): large enough that k ≤ 4 k_f stays linear at z = 2.
pub const GROWTH_BOX: f64 = 500.0;
/// End of the growth runs.
pub const GROWTH_Z_END: f64 = 2.0;

fn growth_rung(n: usize, req: &Request, dir: &Path) -> Result<CosmoRung, RunError> {
    let a0 = 1.0 / 64.0;
    let a1 = 1.0 / (1.0 + GROWTH_Z_END);
    let c = CosmologyParams { a_begin: a0, a_end: a1, ..CosmologyParams::flamingo() };
    let p = CosmoBoxParams { box_size_mpc: GROWTH_BOX, n, seed: 42, z_start: 63.0, cosmology: c, ..Default::default() };
    let (scene, _) = pc::dark_matter_box(&p).map_err(err)?;
    let l = scene.domain.size.x;
    let p0 = measure_power(&scene.particles.dm.x, &scene.particles.dm.mass, l, n);
    // Softening 1/25 of the mean spacing (as configs/cosmo-box.yml). The adaptive MAC is
    // needed: near-uniform ICs have tiny net forces, and the geometric θ_cr = 0.7 of
    // configs/cosmo-box.yml (median force error 7 % on random sets, `ewald`) seeded spurious
    // growth (×1.7 at k = 2 k_f, ×5 at k_Ny/2 for 16³). Mesh 2n keeps the adaptive tree walk
    // short (r_cut = 2.8 spacings): 33 s instead of 164 s at 16³ for the same low-k result.
    let eps = GROWTH_BOX / n as f64 / 25.0;
    let extra = gravity_yaml(eps, even_mesh(2 * n), "adaptive");
    let yaml = cosmo_box_yaml(n, a0, a1, &extra, "gravity: treepm", &c);
    let cfg = config(&yaml, "growth", req, &[])?;
    let cosmo = Cosmology::new(c, &cfg.units, cfg.sph.adiabatic_index).map_err(err)?;
    let o = simulate_scene(&cfg, scene, false, false)?;
    let p1 = measure_power(&o.particles.dm.x, &o.particles.dm.mass, l, n);
    let growth2 = (cosmo.growth_factor(a1) / cosmo.growth_factor(a0)).powi(2);
    let kf = 2.0 * std::f64::consts::PI / l;
    let k_ny = std::f64::consts::PI * n as f64 / l;
    // Low k: below a quarter of the particle Nyquist frequency (lattice discreteness changes
    // the growth near k_Ny) and below 4 k_f (linear at z = 2 in this box).
    let k_max = (0.25 * k_ny).min(4.5 * kf);
    let mut lines = vec![format!("D(z=2)/D(z=63) = {:.5}, (D/D0)^2 = {growth2:.3}; low k: k <= {k_max:.4} /Mpc (k_f = {kf:.4})", growth2.sqrt())];
    let mut t = Table::new(["k_per_Mpc", "modes", "P0", "P1", "ratio_over_D2"]);
    let (mut worst, mut sum, mut cnt) = (0.0f64, 0.0, 0usize);
    let mut pts = Vec::new();
    for (b0, b1) in p0.iter().zip(&p1) {
        if b0.modes == 0 || b0.power <= 0.0 {
            continue;
        }
        let r = b1.power / b0.power / growth2;
        t.push_row(vec![Value::F64(b0.k), Value::from(b0.modes), Value::F64(b0.power), Value::F64(b1.power), Value::F64(r)]).map_err(err)?;
        pts.push((b0.k, r));
        if b0.k <= k_max {
            worst = worst.max((r - 1.0).abs());
            sum += (r - 1.0) * b0.modes as f64;
            cnt += b0.modes;
            lines.push(format!("k = {:.4} /Mpc ({} modes): P/P0/(D/D0)^2 = {r:.4}", b0.k, b0.modes));
        }
    }
    t.write_csv(dir.join(format!("power_ratio_{n}.csv"))).map_err(err)?;
    let opts = PlotOptions { log_x: true, markers: true, ..Default::default() };
    plot_lines(dir.join(format!("power_ratio_{n}.png")), &format!("growth: P(k, z=2)/P(k, z=63)/(D/D0)^2, DM-only {n}^3, {GROWTH_BOX} cMpc"), "k [1/Mpc]", "ratio", &[Series::new("measured", pts), Series::new("linear theory", vec![(kf, 1.0), (k_ny, 1.0)])], &opts).map_err(err)?;
    lines.push(format!("{} steps, {:.1} s wall", o.steps, o.wall));
    Ok(CosmoRung {
        n_part: n * n * n,
        steps: o.steps,
        wall: o.wall,
        // Issue 4: low-k P(k) grows as D² within 5 %.
        pass: worst < 0.05 && cnt > 0,
        norms: vec![("growth_max_rel_dev".into(), worst), ("growth_mean_rel_dev".into(), if cnt > 0 { sum / cnt as f64 } else { f64::NAN }.abs())],
        note: format!("low-k modes {cnt}"),
        lines,
        profiles: vec![],
    })
}

// ------------------------------------------------------------------------------------------
// TreePM vs Ewald

/// Opening angles and meshes of the error-vs-cost table.
const EWALD_THETAS: [f64; 4] = [0.3, 0.5, 0.7, 0.9];
const EWALD_MESHES: [usize; 4] = [16, 24, 32, 64];

fn ewald_rung(n: usize, dir: &Path) -> Result<CosmoRung, RunError> {
    let t0 = Instant::now();
    let rows = gravity::accuracy_study(n, &EWALD_THETAS, &EWALD_MESHES);
    let total = t0.elapsed().as_secs_f64();
    let mut t = Table::new(["n", "mac", "theta", "mesh", "p50", "p99", "p999", "max", "wall_s", "threads"]);
    let mut by_mesh: std::collections::BTreeMap<usize, Vec<(f64, f64)>> = Default::default();
    let mut lines = vec![format!("{:>6} {:>9} {:>5} {:>4} {:>9} {:>9} {:>9} {:>9} {:>8}", "N", "MAC", "theta", "mesh", "50%", "99%", "99.9%", "max", "wall[s]")];
    for r in &rows {
        t.push_row(vec![
            Value::from(r.n),
            Value::from(r.mac),
            Value::F64(r.theta),
            Value::from(r.mesh),
            Value::F64(r.errors.p50),
            Value::F64(r.errors.p99),
            Value::F64(r.errors.p999),
            Value::F64(r.errors.max),
            Value::F64(r.wall_s),
            Value::from(r.threads),
        ])
        .map_err(err)?;
        by_mesh.entry(r.mesh).or_default().push((r.wall_s, r.errors.p99));
        lines.push(format!("{:>6} {:>9} {:>5.2} {:>4} {:>9.2e} {:>9.2e} {:>9.2e} {:>9.2e} {:>8.3}", r.n, r.mac, r.theta, r.mesh, r.errors.p50, r.errors.p99, r.errors.p999, r.errors.max, r.wall_s));
    }
    t.write_csv(dir.join(format!("accuracy_{n}.csv"))).map_err(err)?;
    let series: Vec<Series> = by_mesh.into_iter().map(|(m, mut v)| {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        Series::new(format!("mesh {m}"), v)
    }).collect();
    let opts = PlotOptions { log_x: true, log_y: true, markers: true, lines: false, ..Default::default() };
    plot_lines(dir.join(format!("error_vs_cost_{n}.png")), &format!("TreePM vs Ewald, N = {n}: 99 % force error vs cost (geometric theta 0.3-0.9, adaptive)"), "wall time of one force calculation [s]", "99 % relative force error", &series, &opts).map_err(err)?;
    // Default MAC (adaptive, ε_fmm = 1e-3) with the recommended mesh (smallest listed ≥ N^{1/3})
    // and with the default mesh_side_length (64).
    let rec = EWALD_MESHES.iter().cloned().find(|&m| m as f64 >= (n as f64).cbrt()).unwrap_or(64);
    let pick = |mesh: usize| rows.iter().find(|r| r.mac == "adaptive" && r.mesh == mesh);
    let d = pick(rec).ok_or_else(|| err("no adaptive row"))?;
    let d64 = pick(gravity::GravityParams::default().mesh_side_length);
    let mut norms = vec![("p50_default".into(), d.errors.p50), ("p99_default".into(), d.errors.p99), ("p999_default".into(), d.errors.p999)];
    if let Some(r) = d64 {
        norms.push(("p99_mesh64".into(), r.errors.p99));
    }
    Ok(CosmoRung {
        n_part: n,
        steps: 0,
        wall: d.wall_s,
        // Issue 4's target: 99 % < 1 % at default settings (mesh ≈ N^{1/3}, docs/validation.md).
        pass: d.errors.p99 < 0.01,
        norms,
        note: format!("default MAC (adaptive), mesh {rec}; whole table incl. the Ewald reference {total:.1} s"),
        lines,
        profiles: vec![],
    })
}

// ------------------------------------------------------------------------------------------
// Evrard collapse

/// Weak field of the MHD Evrard run (β = 2P/B² ≈ 200 at r = 0.5 initially).
pub const EVRARD_BZ: f64 = 0.01;
/// Zones of the 1-D reference.
const EVRARD_REF_ZONES: usize = 1000;

fn evrard_yaml(eps: f64) -> String {
    format!(
        "MetaData: {{ run_name: evrard }}
InternalUnitSystem: {{ UnitMass_in_cgs: 1, UnitLength_in_cgs: 1, UnitVelocity_in_cgs: 1, UnitCurrent_in_cgs: 1, UnitTemp_in_cgs: 1 }}
TimeIntegration: {{ time_begin: 0, time_end: {t}, dt_min: 1e-10, dt_max: 1e-2 }}
Snapshots: {{ basename: evrard, delta_time: {t} }}
Statistics: {{ delta_time: {t} }}
PhysicalConstants: {{ G: 1.0, mu_0: 1.0 }}
Gravity: {{ eta: 0.025, MAC: adaptive, theta_cr: 0.7, max_physical_DM_softening: {eps:.6e}, max_physical_baryon_softening: {eps:.6e} }}
SPH: {{ resolution_eta: 1.2348, CFL_condition: 0.1, adiabatic_index: 1.6666666667 }}
MHD: {{ monopole_subtraction: 1.0, artificial_diffusion: 1.0, hyperbolic_dedner: 1.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0 }}
InitialConditions: {{ problem: evrard, periodic: 0 }}
Schemes: {{ kernel: wendland-C2, mhd: direct-induction, divergence_operator: anti-symmetric, cleaning: dedner, resistivity: hopkins2016, gravity: tree }}
",
        t = pc::EVRARD_T_END
    )
}

/// Softened gravitational potential energy ½ Σ m φ (direct sum).
fn potential_energy(x: &[Vec3], m: &[f64], eps: f64) -> f64 {
    let all: Vec<usize> = (0..x.len()).collect();
    let (_, phi) = gravity::direct_open(x, m, &vec![eps; x.len()], &all, 1.0);
    0.5 * phi.iter().zip(m).map(|(p, m)| p * m).sum::<f64>()
}

/// Acceptance of an Evrard run. Energy: the tree's force errors (~1e-3) and individual time
/// steps do not conserve energy exactly; bound 1 % to t = 0.8 (measured 1.5e-4 at N = 912).
/// Profiles (16 log-spaced bins in 0.05 < r < 1): mean |log10 ρ/ρ_ref|, mean |v − v_ref| /
/// max|v_ref| and mean |log10 A/A_ref| against the 1-D reference. At N ~ 10³ the smoothing
/// (h ≈ 0.1–0.2 in the core) and the viscosity of the converging flow delay the collapse
/// (E_kin(0.8) = 0.15 vs 0.41; measured 0.25 dex, 0.33, 0.24 dex at N = 912), so these gates
/// are the quick rung's with ~1.5× margin — regression limits, not accuracy claims; the
/// ladder's convergence towards the reference is in docs/validation.md.
fn evrard_pass(de: f64, l_rho: f64, l_v: f64, l_a: f64) -> bool {
    de < 0.01 && l_rho < 0.4 && l_v < 0.5 && l_a < 0.4
}

fn evrard_rung(n_cells: usize, req: &Request) -> Result<CosmoRung, RunError> {
    let scene = pc::evrard(n_cells, EVRARD_BZ);
    let n = scene.particles.gas.len();
    // Softening: a tenth of the initial mean spacing at r = 0.5 (ρ = 1/π).
    let eps = 0.1 * (std::f64::consts::PI / n as f64).cbrt();
    let cfg = config(&evrard_yaml(eps), "evrard", req, &[])?;
    let w0 = potential_energy(&scene.particles.gas.x, &scene.particles.gas.mass, eps);
    let o = simulate_scene(&cfg, scene, false, false)?;
    let g = &o.particles.gas;
    let w1 = potential_energy(&g.x, &g.mass, eps);
    let e0 = o.first.e_kin + o.first.e_therm + o.first.e_mag + w0;
    let e1 = o.last.e_kin + o.last.e_therm + o.last.e_mag + w1;
    let de = ((e1 - e0) / e0).abs();
    // Profiles about the centre of mass.
    let mtot: f64 = g.mass.iter().sum();
    let com: Vec3 = g.x.iter().zip(&g.mass).map(|(x, m)| x * *m).sum::<Vec3>() / mtot;
    let gamma = cfg.sph.adiabatic_index;
    let (mut r, mut vr, mut ent) = (Vec::with_capacity(g.len()), Vec::with_capacity(g.len()), Vec::with_capacity(g.len()));
    for i in 0..g.len() {
        let d = g.x[i] - com;
        let rr = d.norm();
        r.push(rr);
        vr.push(if rr > 0.0 { g.v_full[i].dot(&d) / rr } else { 0.0 });
        ent.push(g.pressure[i] / g.rho[i].powf(gamma));
    }
    let (reference, _, ref_e) = evr::reference(EVRARD_REF_ZONES, o.time);
    let bins = 16;
    let (lo, hi) = (0.05f64, 1.0f64);
    let edge = |k: usize| lo * (hi / lo).powf(k as f64 / bins as f64);
    let mut sums = vec![[0.0f64; 4]; bins];
    for i in 0..g.len() {
        if r[i] < lo || r[i] >= hi {
            continue;
        }
        let k = (((r[i] / lo).ln() / (hi / lo).ln() * bins as f64) as usize).min(bins - 1);
        sums[k][0] += 1.0;
        sums[k][1] += g.rho[i];
        sums[k][2] += vr[i];
        sums[k][3] += ent[i];
    }
    let vmax = reference.v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (mut l_rho, mut l_v, mut l_a, mut nb) = (0.0, 0.0, 0.0, 0usize);
    for (k, s) in sums.iter().enumerate() {
        if s[0] < 1.0 {
            continue;
        }
        let rc = (edge(k) * edge(k + 1)).sqrt();
        l_rho += (s[1] / s[0] / reference.at(&reference.rho, rc)).log10().abs();
        l_v += (s[2] / s[0] - reference.at(&reference.v, rc)).abs() / vmax;
        l_a += (s[3] / s[0] / reference.at(&reference.entropy, rc)).log10().abs();
        nb += 1;
    }
    let nbf = nb.max(1) as f64;
    let (l_rho, l_v, l_a) = (l_rho / nbf, l_v / nbf, l_a / nbf);
    let (mean_r0, max_r0) = div_b_level(&o);
    let lines = vec![
        format!("E: {e0:.5} -> {e1:.5} (K {:.4}, U {:.4}, E_mag {:.2e}, W {w1:.4}); 1-D reference at t = {:.3}: K {:.4}, U {:.4}, W {:.4}", o.last.e_kin, o.last.e_therm, o.last.e_mag, o.time, ref_e.kinetic, ref_e.thermal, ref_e.potential),
        format!("softening {eps:.4}; h|div B|/|B| mean {mean_r0:.2e}, max {max_r0:.2e}; h failures {}", o.h_failures),
    ];
    let sel = |q: &[f64]| -> (Vec<f64>, Vec<f64>) { r.iter().zip(q).filter(|(rr, _)| **rr < 1.2).map(|(a, b)| (a.log10(), *b)).unzip() };
    let rlog: Vec<f64> = reference.r.iter().map(|x| x.log10()).collect();
    let mk = |stem: &str, label: &str, q: &[f64], ex: &[f64], log_q: bool| {
        let (px, pq) = sel(q);
        let f = |v: f64| if log_q { v.max(1e-30).log10() } else { v };
        ProfilePlot {
            stem: stem.into(),
            title: format!("Evrard collapse, N = {n}, t = {:.2} (line: 1-D reference)", o.time),
            x_label: "log10 r".into(),
            y_label: label.into(),
            px,
            pq: pq.into_iter().map(f).collect(),
            exact: Some((rlog.clone(), ex.iter().cloned().map(f).collect())),
        }
    };
    let rho_log: Vec<f64> = g.rho.clone();
    let profiles = vec![
        mk("rho", "log10 density", &rho_log, &reference.rho, true),
        mk("vr", "radial velocity", &vr, &reference.v, false),
        mk("entropy", "log10 P/rho^gamma", &ent, &reference.entropy, true),
    ];
    Ok(CosmoRung {
        n_part: n,
        steps: o.steps,
        wall: o.wall,
        pass: evrard_pass(de, l_rho, l_v, l_a),
        norms: vec![("energy_rel_error".into(), de), ("L1_log_rho".into(), l_rho), ("L1_vr".into(), l_v), ("L1_log_entropy".into(), l_a)],
        note: format!("{nb} radial bins in {lo} < r < {hi}"),
        lines,
        profiles,
    })
}
