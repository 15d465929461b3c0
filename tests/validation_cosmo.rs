//! The quick rungs of the cosmology and gravity validation problems of issue 4, and of their
//! issue-7 vector-potential variants `zeldovich-vp`/`expansion-vp` (`spmhd validate PROBLEM
//! --quick`), pass their acceptance criteria; error norms and timings
//! are printed (`cargo test --release --test validation_cosmo -- --nocapture`). The
//! acceptance thresholds and their justification are in `src/validate_cosmo.rs`; the full
//! ladders (`spmhd validate PROBLEM`) and their figures are in docs/validation.md.

use spmhd::validate::{run, Request};
use std::time::Instant;

fn quick(problem: &str) -> spmhd::validate::Report {
    let tmp = tempfile::tempdir().unwrap();
    // SPMHD_VALIDATE_OUT keeps the outputs (plots, CSV) for inspection.
    let out = std::env::var_os("SPMHD_VALIDATE_OUT").map(std::path::PathBuf::from).unwrap_or_else(|| tmp.path().to_path_buf());
    quick_in(problem, &out)
}

fn quick_in(problem: &str, out: &std::path::Path) -> spmhd::validate::Report {
    let out = out.to_path_buf();
    // SPMHD_VALIDATE_PARAMS: extra `-P` style overrides (`;`-separated), for experiments.
    let params: Vec<String> = std::env::var("SPMHD_VALIDATE_PARAMS").map(|s| s.split(';').filter(|p| !p.is_empty()).map(String::from).collect()).unwrap_or_default();
    let req = Request { problem: problem.into(), resolutions: vec![], quick: true, output: out.clone(), params };
    let t0 = Instant::now();
    let report = run(&req).unwrap_or_else(|e| panic!("validate {problem} --quick: {e}"));
    println!("{}  ({:.1} s including set-up, {} rayon threads)", report.text.trim_end(), t0.elapsed().as_secs_f64(), rayon::current_num_threads());
    assert!(!report.norms.is_empty(), "{problem}: no error norms");
    for (res, name, v) in &report.norms {
        assert!(v.is_finite(), "{problem} res {res}: {name} = {v}");
    }
    let dir = out.join(problem);
    for f in ["results.csv", "results.json", "error_vs_time.png"] {
        assert!(dir.join(f).is_file(), "{problem}: {f} not written");
    }
    assert!(report.pass, "{problem} --quick FAILS its acceptance criterion:\n{}", report.text);
    report
}

fn norm(r: &spmhd::validate::Report, name: &str) -> f64 {
    r.norms.iter().find(|n| n.1 == name).unwrap_or_else(|| panic!("no norm {name}")).2
}

#[test]
fn zeldovich_quick() {
    let r = quick("zeldovich");
    // Both variants ran and the MHD one measured both field components.
    for k in ["hydro_L1_x", "hydro_L1_rho", "mhd_L1_v", "mhd_L1_By", "mhd_L1_Bx"] {
        norm(&r, k);
    }
    // The adiabatic temperature profile (no viscous heating of the converging layers):
    // measured 8.1e-2 at 12³ (SPHENIX's saturated α gives 6.7e6); gated at 0.15.
    for k in ["hydro_L1_T", "mhd_L1_T"] {
        assert!(norm(&r, k) < 0.15, "{k} = {}", norm(&r, k));
    }
}

#[test]
fn expansion_quick() {
    let r = quick("expansion");
    assert!(norm(&r, "lattice_B_max_rel_dev") < norm(&r, "glass_B_max_rel_dev").max(1e-4));
}

/// Issue 7: the vector-potential MHD pancake (direct induction's is `zeldovich_quick`):
/// flux freezing through the evolution of A, ∇·B of the difference operator far below the
/// production scheme's (gates in `validate_cosmo::zeldovich_vp_pass`).
#[test]
fn zeldovich_vp_quick() {
    let r = quick_vp("zeldovich-vp");
    for k in ["vp_L1_x", "vp_L1_By", "vp_L1_Bx", "vp_Emag_rel_dev", "vp_divB_sym_mean", "vp_L1rel_Az"] {
        norm(&r, k);
    }
    assert!(norm(&r, "vp_divB_anti_mean") < spmhd::validate_cosmo::PANCAKE_VP_DIVB_TOL);
}

/// Issue 7, `MHD:vp_smooth_b: true` (B̄ = Σ m W B/Σ m W before the force, SWIFT's choice; off
/// by default): the engine's smoothing pass runs through a whole cosmological run and passes
/// the `zeldovich-vp` gates. Its L1(B_y) is the smoothed profile's, 0.446 at 12³ against
/// 0.345 unsmoothed (docs/validation-vp.md §5); bound 0.65 = 1.45× the measured value.
#[test]
fn zeldovich_vp_smoothed_quick() {
    let tmp = tempfile::tempdir().unwrap();
    let req = Request { problem: "zeldovich-vp".into(), resolutions: vec![], quick: true, output: tmp.path().to_path_buf(), params: vec!["MHD:vp_smooth_b=true".into()] };
    let r = run(&req).unwrap_or_else(|e| panic!("validate zeldovich-vp --quick -P MHD:vp_smooth_b=true: {e}"));
    println!("{}", r.text);
    assert!(r.pass, "{}", r.text);
    let by = norm(&r, "vp_L1_By");
    assert!(by > 0.4 && by < 0.65, "smoothed L1(B_y) {by} (0.446 measured; unsmoothed 0.345)");
    assert!(norm(&r, "vp_divB_anti_mean") < spmhd::validate_cosmo::PANCAKE_VP_DIVB_TOL);
}

/// Issue 7: the uniform expanding box with both formulations on both layouts.
#[test]
fn expansion_vp_quick() {
    let r = quick_vp("expansion-vp");
    // The vector potential scales its carried uniform field in closed form: on the lattice it
    // beats direct induction's leapfrog integration of the Hubble term (2.5e-5).
    assert!(norm(&r, "vp_lattice_B_max_rel_dev") < spmhd::validate_cosmo::EXPANSION_VP_LATTICE_TOL);
    assert!(norm(&r, "vp_lattice_B_max_rel_dev") < norm(&r, "di_lattice_B_max_rel_dev"));
    assert!(norm(&r, "vp_glass_B_max_rel_dev") < 1e-3);
}

/// The `-vp` gates can fail: runs that stop at a = 0.5 while the validator expects the
/// comoving field at a = 1 are off by 1 − 0.5^{3γ/2−2} ≈ 0.29 in the internal B_c of both
/// formulations.
#[test]
fn expansion_vp_can_fail() {
    let tmp = tempfile::tempdir().unwrap();
    let req = Request { problem: "expansion-vp".into(), resolutions: vec![6], quick: true, output: tmp.path().to_path_buf(), params: vec!["Cosmology:a_end=0.5".into()] };
    let report = run(&req).unwrap();
    println!("{}", report.text);
    assert!(!report.pass, "a uniform box stopped at a = 0.5 must fail the comoving-field check");
    assert!(report.norms.iter().any(|n| n.1 == "vp_lattice_B_max_rel_dev" && n.2 > 0.2));
}

/// As [`quick`], and the side-by-side table `variants.csv` is written.
fn quick_vp(problem: &str) -> spmhd::validate::Report {
    let tmp = tempfile::tempdir().unwrap();
    let out = std::env::var_os("SPMHD_VALIDATE_OUT").map(std::path::PathBuf::from).unwrap_or_else(|| tmp.path().to_path_buf());
    let r = quick_in(problem, &out);
    let csv = std::fs::read_to_string(out.join(problem).join("variants.csv")).unwrap_or_else(|e| panic!("{problem}: variants.csv: {e}"));
    assert!(csv.lines().skip(1).any(|l| l.contains(",VP")), "{problem}: no VP rows in variants.csv");
    r
}

#[test]
fn growth_quick() {
    quick("growth");
}

#[test]
fn ewald_quick() {
    let r = quick("ewald");
    assert!(norm(&r, "p50_default") < norm(&r, "p99_default"));
}

#[test]
fn evrard_quick() {
    quick("evrard");
}

/// The validators can fail: a growth run that stops early (`Cosmology:a_end=0.2`, z = 4)
/// while the validator expects D(z = 2)² must fail the 5 % gate (it is off by a factor ~0.4).
#[test]
fn acceptance_can_fail() {
    let tmp = tempfile::tempdir().unwrap();
    let req = Request { problem: "growth".into(), resolutions: vec![16], quick: true, output: tmp.path().to_path_buf(), params: vec!["Cosmology:a_end=0.2".into()] };
    let report = run(&req).unwrap();
    println!("{}", report.text);
    assert!(!report.pass, "a growth run stopped at z = 4 must fail the D(z=2)^2 check");
}

/// A full ladder, as `spmhd validate NAME [--resolutions …]` runs it, without building the CLI:
/// `SPMHD_VALIDATE_PROBLEM=growth SPMHD_VALIDATE_RES=16,32 SPMHD_VALIDATE_OUT=validation \
///  cargo test --release --test validation_cosmo ladder -- --ignored --nocapture`
/// (resolutions default to the problem's ladder). Prints the report; fails if it fails.
#[test]
#[ignore = "full validation ladder (minutes); set SPMHD_VALIDATE_PROBLEM"]
fn ladder() {
    let Ok(problem) = std::env::var("SPMHD_VALIDATE_PROBLEM") else { return };
    let resolutions: Vec<usize> = std::env::var("SPMHD_VALIDATE_RES").map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect()).unwrap_or_default();
    let out = std::env::var_os("SPMHD_VALIDATE_OUT").map(std::path::PathBuf::from).unwrap_or_else(|| "validation".into());
    let req = Request { problem: problem.clone(), resolutions, quick: false, output: out, params: vec![] };
    let t0 = Instant::now();
    let report = run(&req).unwrap_or_else(|e| panic!("validate {problem}: {e}"));
    println!("{}  ({:.1} s in total, {} rayon threads)", report.text.trim_end(), t0.elapsed().as_secs_f64(), rayon::current_num_threads());
    assert!(report.pass, "{problem} ladder FAILS");
}
