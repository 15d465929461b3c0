//! The quick rung (`spmhd validate PROBLEM --quick`, what CI runs) of every hydro and MHD validation
//! problem passes its acceptance criterion; the error norms and timings are printed
//! (`cargo test --release --test validation_quick -- --nocapture`).

use spmhd::validate::{run, Report, Request};
use std::time::Instant;

fn quick(problem: &str) -> Report {
    quick_with(problem, vec![])
}

/// [`quick`] with `-P Section:key=value` overrides.
fn quick_with(problem: &str, params: Vec<String>) -> Report {
    let tmp = tempfile::tempdir().unwrap();
    let req = Request { problem: problem.into(), resolutions: vec![], quick: true, output: tmp.path().to_path_buf(), params };
    let t0 = Instant::now();
    let report = run(&req).unwrap_or_else(|e| panic!("validate {problem} --quick: {e}"));
    let wall = t0.elapsed().as_secs_f64();
    println!("{}  ({wall:.1} s including set-up, {} rayon threads)", report.text.trim_end(), rayon::current_num_threads());
    assert!(!report.norms.is_empty(), "{problem}: no error norms");
    for (res, name, v) in &report.norms {
        assert!(v.is_finite(), "{problem} res {res}: {name} = {v}");
    }
    let dir = tmp.path().join(problem);
    for f in ["results.csv", "results.json", "error_vs_time.png"] {
        assert!(dir.join(f).is_file(), "{problem}: {f} not written");
    }
    assert!(report.pass, "{problem} --quick FAILS its acceptance criterion:\n{}", report.text);
    report
}

/// The value of one norm of a one-rung report.
fn norm(r: &Report, name: &str) -> f64 {
    r.norms.iter().find(|(_, n, _)| n == name).map(|(_, _, v)| *v).unwrap_or_else(|| panic!("no norm {name}"))
}

#[test]
fn sod_quick() {
    quick("sod");
}

/// Sod's first-order criterion (issue 2) on thin tubes (`InitialConditions:tube_width: 4`,
/// cost linear in the resolution): the layer-binned L1 errors of ρ (against the lattice's
/// SPH states, see `validate.rs`) and of v_x fall at least as h^0.75 from resolution 48 to 192
/// (measured: 0.82 and 0.83; the per-particle and 64-bin norms flatten at ≈ 0.5 because of
/// the transverse noise, the lattice's 0.7 % density bias and the bins' fixed width).
/// ≈ 4 min on one core: `cargo test --release --test validation_quick -- --ignored`.
#[test]
#[ignore = "heavier ladder (res 48-192, ~4 CPU-min); run with --ignored"]
fn sod_thin_tube_converges() {
    let tmp = tempfile::tempdir().unwrap();
    let req = Request {
        problem: "sod".into(),
        resolutions: vec![48, 96, 192],
        quick: false,
        output: tmp.path().to_path_buf(),
        params: vec!["InitialConditions:tube_width=4".into()],
    };
    let report = run(&req).unwrap();
    println!("{}", report.text);
    for name in ["L1_rho_layers_lattice_states", "L1_vx_layers"] {
        let pts: Vec<(usize, f64)> = report.norms.iter().filter(|(_, n, _)| n == name).map(|(r, _, v)| (*r, *v)).collect();
        let order = spmhd::validate::convergence_order(&pts).unwrap();
        assert!(order >= 0.75, "{name}: order {order:.2} < 0.75 ({pts:?})");
    }
}

/// Least-squares orders over res 96, 192, 384 that the glass ladder must reach. Measured
/// (session 9, 1 thread): ρ 0.94, v_x 0.94, P 0.86 (pairwise 96 → 192 → 384: ρ 0.94 / 0.94,
/// v_x 1.08 / 0.79, P 0.89 / 0.83). The BCC lattice reaches ρ 0.58, v_x 0.81 and P 0.49 on the
/// same norms and rungs (its rarefaction rings), so the gates separate the two.
const SOD_GLASS_ORDER_GATES: [(&str, f64); 3] = [("L1_rho_cells", 0.85), ("L1_vx_cells", 0.85), ("L1_P_cells", 0.78)];

/// Sod's first-order criterion (issue 2) on thin *glass* tubes (`tube_lattice: glass`): the
/// cell-averaged L1 errors (64 bins against the bin average of the exact solution, ρ and P
/// against the states the glass carries; `L1_*_cells` in `validate.rs`) fall as h^ORDER from
/// resolution 96 to 384. The glass removes the plane-by-plane ringing of the BCC lattice in the
/// rarefaction, which flattens the lattice's order to ≈ 0.4 beyond res 192; the bin averaging
/// removes the 64-bin floor at the contact and the shock. Gates and measured orders:
/// [`SOD_GLASS_ORDER_GATES`] (docs/validation.md). ≈ 6 CPU-min (188 s on 2 threads): `cargo test --release --test
/// validation_quick -- --ignored`.
#[test]
#[ignore = "heavier ladder (res 96-384 glass tubes, ~6 CPU-min); run with --ignored"]
fn sod_glass_tube_converges_first_order() {
    let tmp = tempfile::tempdir().unwrap();
    let req = Request {
        problem: "sod".into(),
        resolutions: vec![96, 192, 384],
        quick: false,
        output: tmp.path().to_path_buf(),
        params: vec!["InitialConditions:tube_width=4".into(), "InitialConditions:tube_lattice=glass".into()],
    };
    let report = run(&req).unwrap();
    println!("{}", report.text);
    for (name, min) in SOD_GLASS_ORDER_GATES {
        let pts: Vec<(usize, f64)> = report.norms.iter().filter(|(_, n, _)| n == name).map(|(r, _, v)| (*r, *v)).collect();
        let order = spmhd::validate::convergence_order(&pts).unwrap();
        assert!(order >= min, "{name}: order {order:.2} < {min} ({pts:?})");
    }
}

#[test]
fn sedov_quick() {
    quick("sedov");
}

/// Noh at the quick resolution (res 10, 8,192 particles, t = 0.6): the 20 % plateau gate needs
/// res 24 (below), but the pre-heating of the cold inflow, which decides the plateau, shows
/// here already. The validator's Cullen–Dehnen switch with SWIFT's v_sig gives a plateau median
/// of 25.5 (relative error 0.60); SPHENIX's c_s² switch, which saturates α in the inflow,
/// gives 7.6 (0.88). The gate 0.70 (plateau > 19.2) fails on a return to the saturating switch
/// or a 25 % loss of plateau, and demands energy conservation to 1e-3 and finite fields.
#[test]
fn noh_quick_inflow_not_preheated() {
    let tmp = tempfile::tempdir().unwrap();
    let req = Request { problem: "noh".into(), resolutions: vec![], quick: true, output: tmp.path().to_path_buf(), params: vec![] };
    let r = run(&req).unwrap();
    println!("{}", r.text);
    let plateau = norm(&r, "plateau_rel_error");
    assert!(plateau < 0.70, "Noh res 10 plateau relative error {plateau:.3} >= 0.70\n{}", r.text);
    assert!(norm(&r, "energy_rel_error") < 1e-3, "{}", r.text);
}

/// Issue 2's Noh criterion: no NaN and the post-shock plateau (median ρ over 0.25–0.75 r_s) within
/// 20 % of 64, at res 24 (109,744 particles, 818 steps; measured 53.3, i.e. 16.8 %, 131 s on one
/// core). `cargo test --release --test validation_quick -- --ignored noh`.
#[test]
#[ignore = "heavier rung (110 k particles, ~2 CPU-min); run with --ignored"]
fn noh_plateau_within_20_percent_at_res_24() {
    let tmp = tempfile::tempdir().unwrap();
    let req = Request { problem: "noh".into(), resolutions: vec![24], quick: false, output: tmp.path().to_path_buf(), params: vec![] };
    let r = run(&req).unwrap();
    println!("{}", r.text);
    assert!(r.pass, "{}", r.text);
    assert!(norm(&r, "plateau_rel_error") < 0.2, "{}", r.text);
}

/// Gresho–Chan at the quick resolution (res 32, 7,500 particles, t = 1): L1(v_φ) < 0.1 (the
/// validator's gate). The validator runs the quintic at η = 1.3663: measured 0.0949 (512 steps,
/// 30 s on 2 threads). The cubic spline at η = 1.2348 gives 0.202 here, its E0 noise in the
/// shearing flow; the gate fails on a return to it (docs/validation.md, Gresho).
#[test]
fn gresho_quick() {
    quick("gresho");
}

/// Orszag–Tang at the quick resolution (24 per unit length, 4,332 particles, t = 0.5): the
/// problem's own gates — |ΔE/E| < 1e-2, Phantom's abort limits on h|∇·B|/|B|, and the GIZMO-MFM
/// cut errors against SWIFT's figures scaled to this N (`validate_mhd::SWIFT_OT_CUT_L1`;
/// measured L1 2.88e-2 / 4.61e-2 / 8.30e-2 for ρ / B_x / B_y, 0.71 / 0.51 / 0.67 of the gates;
/// at SWIFT's N the gate is SWIFT's figure, which ρ misses by 2 %: docs/validation.md).
#[test]
fn orszag_tang_quick() {
    let r = quick("orszag-tang");
    for l in ["rho", "Bx", "By"] {
        assert!(norm(&r, &format!("cut_L1_over_gate_{l}")) <= 1.0, "{l}\n{}", r.text);
    }
}

/// SWIFT's Orszag–Tang set-up: its example's glass, the quartic spline at η = 1.2, CFL 0.075.
const OT_SWIFT_SETUP: [&str; 4] = ["InitialConditions:lattice=glass", "Schemes:kernel=quartic-spline", "SPH:resolution_eta=1.2", "SPH:CFL_condition=0.075"];

/// Over-cleaning, `MHD:hyperbolic_dedner: 4` (cleaning waves at √4 = 2 × c_h), with
/// `MHD:artificial_diffusion: 0.75`: on [`OT_SWIFT_SETUP`] the one configuration that meets
/// SWIFT's Orszag–Tang error figures at its N, its energy drift within the round-off scatter
/// (`configs/orszag-tang-swift.yml`; docs/validation.md, Orszag–Tang, session 21).
const OT_OVERCLEANING: [&str; 2] = ["MHD:hyperbolic_dedner=4", "MHD:artificial_diffusion=0.75"];

/// [`OT_SWIFT_SETUP`] followed by the MHD keys `mhd`.
fn ot_swift(mhd: &[&str]) -> Vec<String> {
    OT_SWIFT_SETUP.iter().chain(mhd).map(|s| s.to_string()).collect()
}

/// One non-quick rung of `spmhd validate PROBLEM` at resolution `res` with `-P` overrides;
/// its report text is printed.
fn rung(problem: &str, res: usize, params: Vec<String>) -> Report {
    let tmp = tempfile::tempdir().unwrap();
    let req = Request { problem: problem.into(), resolutions: vec![res], quick: false, output: tmp.path().to_path_buf(), params };
    let r = run(&req).unwrap();
    println!("{}", r.text);
    r
}

/// `configs/orszag-tang-swift.yml` holds exactly [`OT_SWIFT_SETUP`] and [`OT_OVERCLEANING`] (the file is
/// what `spmhd run` users take; the validator runs below take the list).
#[test]
fn orszag_tang_swift_config_matches_the_tested_parameters() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/orszag-tang-swift.yml");
    let cfg = spmhd_core::config::Config::load(path.to_str().unwrap(), &[]).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    for kv in ot_swift(&OT_OVERCLEANING) {
        let (key, want) = kv.split_once('=').unwrap();
        let got = cfg.flat.get(key).unwrap_or_else(|| panic!("{key} missing from {}", path.display()));
        let same = match (got.parse::<f64>(), want.parse::<f64>()) {
            (Ok(a), Ok(b)) => a == b,
            _ => got == want,
        };
        assert!(same, "{}: {key} = {got}, the tests run {want}", path.display());
    }
    assert_eq!(cfg.flat.get("InitialConditions:resolution").map(String::as_str), Some("66"), "SWIFT's N (69,696 glass particles)");
    assert_eq!(cfg.time.time_end, 1.0, "SWIFT's figures are at t = 1");
}

/// Over-cleaning at the quick resolution (24 per unit length, 4,608 glass particles, t = 0.5):
/// `MHD:hyperbolic_dedner: 4` lowers the time-mean h|∇·B|/|B| of SWIFT's set-up by a quarter
/// (measured 1.62e-2 against 2.17e-2, ratio 0.75, with `spmhd run`), and the configuration
/// meets the problem's gates, including the GIZMO-MFM cuts against SWIFT's figures scaled to
/// this N. The ratio gate (< 0.85) leaves room for the glass realisation; without the key the
/// ratio is 1, so the test fails if the key stops acting.
#[test]
fn orszag_tang_overcleaning_quick() {
    // SWIFT's own cleaning and resistivity against over-cleaning.
    let plain = quick_with("orszag-tang", ot_swift(&["MHD:hyperbolic_dedner=1", "MHD:artificial_diffusion=1"]));
    let over = quick_with("orszag-tang", ot_swift(&OT_OVERCLEANING));
    for l in ["rho", "Bx", "By"] {
        assert!(norm(&over, &format!("cut_L1_over_gate_{l}")) <= 1.0, "{l}\n{}", over.text);
    }
    let (r_plain, r_over) = (norm(&plain, "mean_R0_time_average"), norm(&over, "mean_R0_time_average"));
    println!("time-mean R0 to t = 0.5: {r_plain:.4e} (hyperbolic_dedner 1), {r_over:.4e} (4): ratio {:.3}", r_over / r_plain);
    assert!(r_over < 0.85 * r_plain, "over-cleaning does not lower R0: {r_over:.4e} against {r_plain:.4e}");
}

/// All of SWIFT's Orszag–Tang figures (issue 3) with [`OT_OVERCLEANING`] at res 66 (69,696 glass
/// particles against SWIFT's 70,304): the GIZMO-MFM cut at t = 0.5 (L1 of ρ, B_x, B_y at most
/// SWIFT's, scaled to this N), and to t = 1 the total-energy drift (|ΔE/E| at most SWIFT's
/// 6.7e-4, with the scatter below) and the time-mean of the mean h|∇·B|/|B| (|B| > 0.1 B_rms)
/// at most SWIFT's 7.0e-3. Measured values are in docs/validation.md (Orszag–Tang, session 21).
/// The runs are deterministic, but Orszag–Tang is chaotic: a change at round-off level moves
/// the energy drift at t = 1 by up to 4 % with SWIFT's parameters (session 15), and with
/// `hyperbolic_dedner: 4` the drift was −6.35e-4, −6.81e-4 and −7.12e-4 for
/// `artificial_diffusion` 1, 0.75 and 0.85, not monotonic in the key (session 21). SWIFT's
/// figure is one run of the same kind, so the energy gate is SWIFT's figure plus that 10 %
/// scatter, 7.4e-4 (issue 3's own bound is 1e-3). The R0 and cut gates are SWIFT's figures:
/// measured 5–25 % below them. ≈ 25 CPU-min: `cargo test --release --test validation_quick --
/// --ignored`.
#[test]
#[ignore = "heavier (Orszag-Tang at SWIFT's N to t = 0.5 and t = 1, ~25 CPU-min); run with --ignored"]
fn orszag_tang_meets_swifts_figures_with_overcleaning() {
    let cut = rung("orszag-tang", 66, ot_swift(&OT_OVERCLEANING));
    for l in ["rho", "Bx", "By"] {
        assert!(norm(&cut, &format!("cut_L1_over_gate_{l}")) <= 1.0, "cut {l} above SWIFT's\n{}", cut.text);
    }
    let mut to_t1 = ot_swift(&OT_OVERCLEANING);
    to_t1.push("TimeIntegration:time_end=1".into());
    let end = rung("orszag-tang", 66, to_t1);
    let de = norm(&end, "energy_rel_change");
    assert!(de.abs() <= 7.4e-4, "energy drift to t = 1: {de:+.3e} (SWIFT −6.7e-4, scatter 10 %)");
    let r0 = norm(&end, "mean_R0_time_average");
    assert!(r0 <= 7.0e-3, "time-mean R0 over (0, 1]: {r0:.3e} (SWIFT 7.0e-3)");
}

// Vector potential side by side with direct induction (same ICs; docs/validation-vp.md).

#[test]
fn alfven_vp_quick() {
    quick("alfven-vp");
}

/// Orszag–Tang side by side at the quick resolution (24 per unit length). The problem's own
/// gates (GIZMO cuts within 10 %) are not met by either formulation this coarse (the direct-
/// induction `orszag-tang` rung at the same resolution misses them too: 15/31/41 % for
/// ρ/B_x/B_y), so the quick test checks what must hold at any resolution instead.
#[test]
fn orszag_tang_vp_quick() {
    let tmp = tempfile::tempdir().unwrap();
    let req = Request { problem: "orszag-tang-vp".into(), resolutions: vec![], quick: true, output: tmp.path().to_path_buf(), params: vec![] };
    let r = run(&req).unwrap_or_else(|e| panic!("validate orszag-tang-vp --quick: {e}"));
    println!("{}", r.text);
    for f in ["results.csv", "results.json", "error_vs_time.png", "variants.csv", "error_vs_wall_variants.png"] {
        assert!(tmp.path().join("orszag-tang-vp").join(f).is_file(), "{f} not written");
    }
    for v in ["DI", "VP"] {
        // Phantom's abort limits on h|∇·B|/|B| (SV §1.4): mean < 0.1, max < 100 at all times.
        assert!(norm(&r, &format!("mean_R0_max_over_time_{v}")) < 0.1, "{v}\n{}", r.text);
        assert!(norm(&r, &format!("max_R0_max_over_time_{v}")) < 100.0, "{v}\n{}", r.text);
        // Energy: direct induction within the `orszag-tang` gate 1e-2 (2× Phantom's drift at
        // nx = 32); the vector potential is a hybrid (A from its own discretisation, force from
        // the B-form stress), not energy-conserving by construction: measured −9.9e-3 at this
        // resolution, gate 2e-2.
        let gate = if v == "DI" { 1e-2 } else { 2e-2 };
        assert!(norm(&r, &format!("energy_rel_change_{v}")).abs() < gate, "{v}\n{}", r.text);
    }
    // Same ICs and the same force: the two formulations' density cuts agree to within 25 % of
    // each other (measured 15.5 % vs 14.7 % of the reference) — a wrong induction or sign in
    // either would move the shocks and the cut error by far more.
    let (d, p) = (norm(&r, "cut_L1rel_rho_DI"), norm(&r, "cut_L1rel_rho_VP"));
    assert!(p < 1.25 * d && d < 1.25 * p, "cut L1(rho): DI {d}, VP {p}");
}

#[test]
fn current_loop_quick() {
    let r = quick("current-loop");
    // B = ∇×A: its SPH divergence is only the commutator error of two difference operators
    // (measured ~4e-8 for this A_z-only field), against 0.2 for the point-wise B of direct
    // induction; 1e-3 is far below the latter and fails for any curl that is not a curl.
    assert!(norm(&r, "mean_R0_max_over_time_VP") < 1e-3, "{}", r.text);
    // Pure advection: the vector potential, free of divergence errors, loses no more magnetic
    // energy by t = 1 than direct induction (measured 0.5 % vs 2.6 % at resolution 16).
    assert!(norm(&r, "emag_loss_VP") <= norm(&r, "emag_loss_DI"), "{}", r.text);
}

// ---------------------------------------------------------------------------------------
// MHD problems (issue 3). The quick rungs run in CI; the ladders and their figures are in
// docs/validation.md ("MHD (issue 3)").

/// Brio–Wu at the quick resolution (24 per unit length of the dense lattice, 2,880
/// particles): the plateau gate (2 % of the HLLD reference) needs ≥ 64 (the ladder), because
/// at 24 the sparse side has 12 particles per unit length and the plateaus between the
/// compound wave and the slow shock are 2–3 smoothing lengths wide. The quick test checks what
/// must hold at any resolution — finite fields, the undisturbed left state within 2 %, the
/// divergence error far below Phantom's abort limit — and pins the L1 errors with 35 % margin
/// over the measured values (ρ 4.30e-2, B_y 0.117, with the problem's default
/// `SPH:balsara_limiter: false`; 4.47e-2 / 0.120 with the limiter) so a regression in the shock
/// capturing fails.
#[test]
fn brio_wu_quick() {
    let tmp = tempfile::tempdir().unwrap();
    let req = Request { problem: "brio-wu".into(), resolutions: vec![], quick: true, output: tmp.path().to_path_buf(), params: vec![] };
    let r = run(&req).unwrap_or_else(|e| panic!("validate brio-wu --quick: {e}"));
    println!("{}", r.text);
    assert!(tmp.path().join("brio-wu/results.csv").is_file());
    assert!(norm(&r, "plateau_max_rel_err:left_state") < 0.02, "{}", r.text);
    assert!(norm(&r, "L1_rho_binned") < 0.06, "{}", r.text);
    assert!(norm(&r, "L1_By_binned") < 0.16, "{}", r.text);
    assert!(norm(&r, "mean_R0") < 1e-2, "{}", r.text);
    // Phantom's other per-particle norms (measured P 4.98e-2, v_x 7.77e-2, v_y 0.115 at
    // 2,880 particles before the conduction floor of session 20, P 4.56e-2, v_x 7.60e-2,
    // v_y 0.117 with it; gates about 1.5× that).
    assert!(norm(&r, "L1_p_particles") < 0.075, "{}", r.text);
    assert!(norm(&r, "L1_vx_particles") < 0.12, "{}", r.text);
    assert!(norm(&r, "L1_vy_particles") < 0.17, "{}", r.text);
    // SWIFT's measure of R0 averages over the whole periodic tube, which holds both interfaces.
    // The second one is the mirror image of the first, so the whole-tube sum is twice the
    // sum over the |ξ| < 0.45 window, which holds 45 % of the particles: the ratio of the two
    // means is 2 × 0.45 = 0.9 (measured 0.903 here, 0.896 at 124,416 particles; both means
    // are of the unmasked h|∇·B|/|B|). A fault in either mean, or a second interface that
    // evolves differently, moves the ratio off 0.9.
    let ratio = norm(&r, "mean_R0_domain") / norm(&r, "mean_R0");
    assert!((ratio - 0.9).abs() < 0.05, "whole-tube / window mean R0 = {ratio}\n{}", r.text);
    // Energy: the Dedner parabolic damping and the tensile-instability correction are not
    // energy-conserving by construction; measured +1.28e-2 here, gate 3e-2.
    assert!(norm(&r, "energy_rel_change").abs() < 3e-2, "{}", r.text);
}

/// `spmhd validate brio-wu` at one resolution on the thin tube (4 sparse cells across) with
/// extra `-P` overrides: the largest relative error of the five values behind the right slow
/// shock.
fn slow_shock_plateau_error(res: usize, extra: &[&str]) -> f64 {
    let mut params = vec!["InitialConditions:tube_width=4".to_string()];
    params.extend(extra.iter().map(|s| s.to_string()));
    let r = rung("brio-wu", res, params);
    norm(&r, "plateau_max_rel_err:after_right_slow_shock")
}

/// The Brio–Wu slow shock with and without the Balsara limiter (docs/validation.md, Brio–Wu,
/// session 8), res 256 on a thin tube (29,376 particles). The problem's default
/// (`SPH:balsara_limiter: false`) keeps the state behind the right slow shock within 4 % in all
/// five quantities (measured: worst 2.4 %, v_x −0.2342 against −0.2400, with the conduction
/// floor of session 20; 2.0 % with the switch alone. v_x and v_y magnify a density error 14×,
/// and the fast rarefaction's startup transient moves them by ±2 % between resolutions, hence
/// 4 %). With the limiter the jump conditions fail and v_x, v_y converge 10–16 % off (measured
/// 12.6 % with the floor, 16.5 % with the switch alone); the test demands > 8 % there, so it
/// shows what the key does.
/// ≈ 12 CPU-min: `cargo test --release --test validation_quick -- --ignored`.
#[test]
#[ignore = "heavier (two res-256 Brio-Wu runs, ~12 CPU-min); run with --ignored"]
fn brio_wu_slow_shock_needs_no_balsara_limiter() {
    let without = slow_shock_plateau_error(256, &[]);
    assert!(without < 0.04, "behind the slow shock without the limiter: {without}");
    let with = slow_shock_plateau_error(256, &["SPH:balsara_limiter=true"]);
    assert!(with > 0.08, "the limiter's slow-shock error disappeared: {with}");
}

/// The validator's conduction floor (α_D ≥ 0.5: `SPH:diffusion_alpha=0.5`,
/// `SPH:diffusion_alpha_min=0.5`, the `brio-wu` default since session 20) against SPHENIX's
/// switch alone, res 512 on the thin tube (58,464 particles; docs/validation.md, Brio–Wu,
/// sessions 19 and 20). With the switch alone α_D decays behind the slow shock, and v_x, v_y
/// there converge 2–3 % off from res 512 on (measured 2.8 %, v_y −0.1716 against −0.1670, the
/// worst of the five). With the floor the worst of the five is within issue 3's 2 % (measured
/// 1.4 %, v_y −0.1694). The gates (< 2 % and > 2.5 %) sit between the two; the runs are
/// deterministic. Phantom's constant α_u = 1 (`SPH:diffusion_alpha=1`,
/// `SPH:diffusion_alpha_min=1`, which the README documents) keeps its session-19 gate of
/// < 1.5 % (measured 0.9 %, v_x −0.2378). ≈ 30 CPU-min (≈ 900 s on 2 threads):
/// `cargo test --release --test validation_quick -- --ignored`.
#[test]
#[ignore = "heavier (three res-512 Brio-Wu runs, ~30 CPU-min); run with --ignored"]
fn brio_wu_slow_shock_velocities_need_the_conduction_floor() {
    let floored = slow_shock_plateau_error(512, &[]);
    assert!(floored < 0.02, "behind the slow shock with the default conduction floor: {floored}");
    let switched = slow_shock_plateau_error(512, &["SPH:diffusion_alpha=0", "SPH:diffusion_alpha_min=0"]);
    assert!(switched > 0.025, "the switch's slow-shock velocity error disappeared: {switched}");
    let constant = slow_shock_plateau_error(512, &["SPH:diffusion_alpha=1", "SPH:diffusion_alpha_min=1"]);
    assert!(constant < 0.015, "behind the slow shock with constant conduction: {constant}");
}

/// Circularly polarised Alfvén wave, one period at 4,000 particles: L1(B⊥) at most Phantom's
/// at the same N (the problem's gate; measured 3.44e-2 vs 4.31e-2 with SWIFT's example
/// kernel, quartic at η = 1.2).
#[test]
fn alfven_quick() {
    let r = quick("alfven");
    // Without artificial resistivity the wave keeps its amplitude (measured 0.998 with the
    // quartic kernel at η = 1.2, SWIFT's example); with the Hopkins switch it is damped but by
    // less than 20 % in one period (measured 0.903). The rung's own gate: L1(B⊥) at most
    // Phantom's at the same N (measured 3.44e-2 against 4.31e-2).
    assert!((norm(&r, "amplitude_ratio_noAR") - 1.0).abs() < 0.05, "{}", r.text);
    assert!(norm(&r, "amplitude_ratio") > 0.8, "{}", r.text);
}

/// Magnetised blast (P jump 100, β_out = 0.2) and fast rotor: stiff cases with strong shocks
/// in a magnetically dominated medium; the rung gates are finiteness, |ΔE/E| < 1e-2 and
/// Phantom's abort limits on h|∇·B|/|B| (mean < 0.1, max < 100 at all times).
#[test]
fn mhd_blast_quick() {
    quick("mhd-blast");
}

#[test]
fn rotor_quick() {
    quick("rotor");
}

/// Dedner cleaning of a divergence blob: with cleaning the mean h|∇·B|/|B| falls below 0.1 of
/// its initial value over one crossing (the rung gate; measured ×0.010); without cleaning it
/// must not (measured ×1.33) — otherwise the test would not show what the cleaning does.
#[test]
fn monopole_quick() {
    let r = quick("monopole");
    assert!(norm(&r, "decay_factor_noclean") > 0.5, "{}", r.text);
}

/// Thesis §4.2 monopole (eqs. 4.8–4.13): ∇·B against the analytic −2B_m/r in the clean
/// annulus H < r < r_s − H within 1 % on average (measured 3.7e-3 at n = 32), zero outside the
/// monopole to round-off, and both operators agree on this uniform-density grid.
#[test]
fn thesis_monopole_quick() {
    let r = quick("thesis-monopole");
    for op in ["symmetric", "anti-symmetric"] {
        assert!(norm(&r, &format!("{op}:clean_rel_err_mean")) < 1e-2, "{}", r.text);
        assert!(norm(&r, &format!("{op}:far_R0_max")) < 1e-12, "{}", r.text);
    }
    assert!(norm(&r, "symmetric:sym_minus_anti_max") < 1e-12, "{}", r.text);
}

/// Thesis §4.1: a constant field across a density jump. The anti-symmetric (difference)
/// operator is exact for a constant field at any contrast; the symmetric one is exact only
/// without contrast and errs by O(1) at a factor-2 jump (thesis fig. 4.1/4.2; measured 0.23 by
/// mass, 0.28 by spacing).
fn density_contrast_checks(problem: &str) {
    let r = quick(problem);
    let mut contrasts = 0;
    for (_, name, v) in &r.norms {
        if let Some(ratio) = name.strip_prefix("anti-symmetric:R_max_ratio") {
            assert!(*v < 1e-13, "{problem}: anti-symmetric ∇·B of a constant field at contrast {ratio} = {v}");
            contrasts += 1;
        }
    }
    assert!(contrasts >= 4, "{problem}: only {contrasts} contrasts measured");
    assert!(norm(&r, "symmetric:R_max_ratio1") < 1e-13, "{}", r.text);
    let sym2 = norm(&r, "symmetric:R_mean_ratio2");
    assert!(sym2 > 0.1 && sym2 < 0.5, "{problem}: symmetric error at contrast 2 = {sym2}");
}

#[test]
fn density_contrast_quick() {
    density_contrast_checks("density-contrast");
}

#[test]
fn density_contrast_spacing_quick() {
    density_contrast_checks("density-contrast-spacing");
}

/// Static field at β = 1e-3 for 10 Alfvén crossings on a glass: with the tensile correction
/// (Børve et al. 2001, thesis eq. 2.36) no particles pair (the rung gate: pair fraction
/// ≤ 1 %); without it the tensile instability must clump the glass (measured 5 % pairs, v_rms
/// 0.11 v_A) — the validator flags that as `clumping_shown`.
#[test]
fn static_low_beta_quick() {
    let r = quick("static-low-beta");
    assert_eq!(norm(&r, "tensile_off:clumping_shown"), 1.0, "{}", r.text);
    assert!(norm(&r, "tensile_on:v_rms") < 1e-2, "{}", r.text);
}
