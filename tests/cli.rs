//! The `spmhd` binary (crate `spmhd-cli`) end to end: bad input gives an error that names the
//! field and the fix, `features` lists every axis, `check-config` accepts the example scene,
//! and `ic glass|bcc` writes a file that a parameter file then runs.
//!
//! The binary belongs to another package, so `CARGO_BIN_EXE_spmhd` is not available here. The
//! first test that needs it runs `cargo build -p spmhd-cli --bin spmhd` with the cargo and
//! profile running this test (a no-op when `cargo test --workspace` already built it) and
//! uses the executable next to this test's own `deps/` directory.

mod common;

use spmhd::spmhd_core::particles::{Gas, Particles, Vec3};
use spmhd::spmhd_core::registry::{Axis, CATALOGUE};
use spmhd::spmhd_core::units::UnitSystem;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn spmhd_bin() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let exe = std::env::current_exe().expect("current_exe");
        // <target>/<profile>/deps/cli-<hash>
        let profile_dir = exe.parent().and_then(Path::parent).expect("test binary lives in <target>/<profile>/deps").to_path_buf();
        let target_dir = profile_dir.parent().expect("<target>").to_path_buf();
        let profile = match profile_dir.file_name().and_then(|s| s.to_str()) {
            Some("debug") => "dev".to_string(),
            Some(p) => p.to_string(),
            None => "release".to_string(),
        };
        let t0 = std::time::Instant::now();
        let out = Command::new(env!("CARGO"))
            .args(["build", "--quiet", "-p", "spmhd-cli", "--bin", "spmhd", "--profile", &profile, "--target-dir"])
            .arg(&target_dir)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("cannot run cargo");
        assert!(out.status.success(), "`cargo build -p spmhd-cli` failed:\n{}", String::from_utf8_lossy(&out.stderr));
        let bin = profile_dir.join(format!("spmhd{}", std::env::consts::EXE_SUFFIX));
        assert!(bin.is_file(), "cargo built spmhd-cli but {} does not exist", bin.display());
        eprintln!("spmhd binary {} (cargo build: {:.1} s)", bin.display(), t0.elapsed().as_secs_f64());
        bin
    })
}

fn spmhd(args: &[&str], cwd: &Path) -> Output {
    Command::new(spmhd_bin())
        .args(["--log", "warn", "--threads", "2"])
        .args(args)
        .current_dir(cwd)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .output()
        .expect("cannot run spmhd")
}

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// Runs `spmhd args`, expects success, returns stdout.
fn ok(args: &[&str], cwd: &Path) -> String {
    let o = spmhd(args, cwd);
    let (out, err) = text(&o);
    assert!(o.status.success(), "`spmhd {}` failed ({:?}):\nstdout:\n{out}\nstderr:\n{err}", args.join(" "), o.status);
    out
}

/// Runs `spmhd args`, expects a clean failure (exit 1, no panic) whose message contains every
/// one of `needles`; returns the message.
fn fails(args: &[&str], cwd: &Path, needles: &[&str]) -> String {
    let o = spmhd(args, cwd);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "`spmhd {}` should fail with exit status 1, got {:?}:\nstdout:\n{out}\nstderr:\n{err}", args.join(" "), o.status);
    assert!(!err.contains("panicked"), "`spmhd {}` panicked instead of reporting an error:\n{err}", args.join(" "));
    let msg = err.lines().filter(|l| l.starts_with("error:")).collect::<Vec<_>>().join("\n");
    assert!(!msg.is_empty(), "no `error:` line on stderr:\n{err}");
    for n in needles {
        assert!(msg.contains(n), "error of `spmhd {}` does not mention `{n}`:\n{msg}", args.join(" "));
    }
    eprintln!("spmhd {} -> {msg}", args.join(" "));
    msg
}

/// A complete parameter file for a uniform periodic box read from `ics`.
fn ic_config(ics: &str, extra: &str) -> String {
    format!(
        "MetaData: {{ run_name: cli-test }}
InternalUnitSystem: {{ UnitMass_in_cgs: 1, UnitLength_in_cgs: 1, UnitVelocity_in_cgs: 1, UnitCurrent_in_cgs: 1, UnitTemp_in_cgs: 1 }}
TimeIntegration: {{ time_begin: 0, time_end: 0.01, dt_min: 1.0e-10, dt_max: 1.0e-3 }}
Snapshots: {{ basename: snap, delta_time: 0.01 }}
Statistics: {{ delta_time: 0.005 }}
SPH: {{ resolution_eta: 1.2348, CFL_condition: 0.1 }}
InitialConditions: {{ file_name: {ics}, periodic: 1 }}
{extra}"
    )
}

/// A built-in-scene parameter file (Sod), for the key and scheme errors.
const SOD: &str = "MetaData: { run_name: sod }
TimeIntegration: { time_begin: 0, time_end: 0.01, dt_min: 1.0e-10, dt_max: 1.0e-2 }
Snapshots: { basename: snap, delta_time: 0.01 }
Statistics: { delta_time: 0.01 }
SPH: { resolution_eta: 1.2348, CFL_condition: 0.1 }
InitialConditions: { problem: sod, resolution: 8 }
";

const MHD: &str = "MHD: { monopole_subtraction: 1.0, artificial_diffusion: 1.0, hyperbolic_dedner: 1.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0 }\n";

fn write(dir: &Path, name: &str, contents: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p.to_string_lossy().into_owned()
}

/// A 5³ cubic lattice of gas in the unit box, as an IC file, after `edit`.
fn write_ic(path: &Path, edit: impl FnOnce(&mut Gas)) {
    let n_side = 5;
    let n = n_side * n_side * n_side;
    let mut gas = Gas::new(n, false);
    for i in 0..n {
        let (a, b, c) = (i % n_side, (i / n_side) % n_side, i / (n_side * n_side));
        gas.x[i] = Vec3::new(a as f64 + 0.5, b as f64 + 0.5, c as f64 + 0.5) / n_side as f64;
        gas.mass[i] = 1.0 / n as f64;
        gas.u[i] = 1.0;
        gas.h[i] = 1.2348 / n_side as f64;
    }
    edit(&mut gas);
    let p = Particles { gas, ..Default::default() };
    spmhd::spmhd_io::ics::write_ics(path, &p, [1.0; 3], &UnitSystem::cgs(), None).unwrap();
}

#[test]
fn typo_keys_get_did_you_mean() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let cfg = write(d, "key.yml", &SOD.replace("CFL_condition", "CFL_conditon"));
    // The key exactly as written in the file, `Section:key`.
    fails(&["check-config", &cfg], d, &["`SPH:CFL_conditon`", "did you mean `CFL_condition`"]);
    fails(&["run", &cfg, "-o", "out"], d, &["`SPH:CFL_conditon`", "did you mean `CFL_condition`"]);
    let cfg = write(d, "section.yml", &SOD.replace("Snapshots:", "Snapshot:"));
    fails(&["check-config", &cfg], d, &["`Snapshot`", "did you mean `Snapshots`"]);
    // The same for a command-line override.
    let cfg = write(d, "sod.yml", SOD);
    fails(&["check-config", &cfg, "-P", "TimeIntegration:dt_maxx=0.1"], d, &["`TimeIntegration:dt_maxx`", "did you mean `dt_max`"]);
}

#[test]
fn unknown_scheme_names_are_reported_with_the_known_ones() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let cfg = write(d, "kernel.yml", &format!("{SOD}Schemes: {{ kernel: quartic-splin }}\n"));
    fails(&["check-config", &cfg], d, &["Schemes:kernel", "quartic-splin", "did you mean `quartic-spline`"]);
    let cfg = write(d, "res.yml", &format!("{SOD}{MHD}Schemes: {{ mhd: direct-induction, resistivity: hopkins2061 }}\n"));
    fails(&["check-config", &cfg], d, &["Schemes:resistivity", "hopkins2061", "hopkins2016", "price2018"]);
    let cfg = write(d, "clean.yml", &format!("{SOD}{MHD}Schemes: {{ mhd: direct-induction, cleaning: dedenr }}\n"));
    fails(&["check-config", &cfg], d, &["Schemes:cleaning", "dedenr", "did you mean `dedner`"]);
}

#[test]
fn scheme_not_compiled_in_names_the_feature() {
    // Every catalogue model whose cargo feature this build leaves out must be refused by
    // `check-config` and `run` with the feature's name. The default build compiles every
    // first-party model in, so this exercises the path in reduced builds
    // (`--no-default-features --features …`); the message itself is checked in
    // tests/registry.rs either way.
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for (axis, name, feature) in CATALOGUE {
        if spmhd::feature_enabled(feature) || *axis == Axis::Kernel {
            continue;
        }
        let key = axis.config_key();
        let field = key.trim_start_matches("Schemes:");
        let cfg = write(d, "feature.yml", &format!("{SOD}{MHD}Schemes: {{ {field}: {name} }}\n"));
        let want = format!("--features {feature}");
        fails(&["check-config", &cfg], d, &[key, &want, "not compiled into this binary"]);
        fails(&["run", &cfg, "-o", "out"], d, &[key, &want]);
    }
}

#[test]
fn missing_mandatory_keys_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let cfg = write(d, "dtmin.yml", &SOD.replace("dt_min: 1.0e-10, ", ""));
    fails(&["check-config", &cfg], d, &["missing mandatory parameter", "TimeIntegration:dt_min"]);
    let cfg = write(d, "sph.yml", &SOD.replace("SPH: { resolution_eta: 1.2348, CFL_condition: 0.1 }\n", ""));
    fails(&["check-config", &cfg], d, &["missing mandatory parameter", "SPH"]);
    let cfg = write(d, "ics.yml", &SOD.replace("InitialConditions: { problem: sod, resolution: 8 }\n", "InitialConditions: { periodic: 1 }\n"));
    fails(&["check-config", &cfg], d, &["InitialConditions:file_name"]);
    let cfg = write(d, "mhd.yml", &format!("{SOD}Schemes: {{ mhd: direct-induction }}\n"));
    fails(&["check-config", &cfg], d, &["missing mandatory parameter", "MHD", "monopole_subtraction"]);
    let cfg = write(d, "nofile.yml", &ic_config("does-not-exist.hdf5", ""));
    fails(&["check-config", &cfg], d, &["InitialConditions:file_name", "does-not-exist.hdf5"]);
    fails(&["run", &cfg, "-o", "out"], d, &["does-not-exist.hdf5"]);
    // The shock-tube section: a thin tube is accepted, too thin or on a non-tube problem is
    // an error naming the key.
    let thin = |w: &str, problem: &str| SOD.replace("{ problem: sod, resolution: 8 }", &format!("{{ problem: {problem}, resolution: 8, tube_width: {w} }}"));
    let cfg = write(d, "thin.yml", &thin("4", "sod"));
    ok(&["check-config", &cfg], d);
    let cfg = write(d, "thin3.yml", &thin("3", "sod"));
    fails(&["check-config", &cfg], d, &["InitialConditions:tube_width", "at least 4"]);
    let cfg = write(d, "thin-sedov.yml", &thin("4", "sedov"));
    fails(&["check-config", &cfg], d, &["InitialConditions:tube_width", "only to the shock tubes"]);
    // The lattice jitter: accepted on a uniform-lattice problem, an error naming the key out
    // of range, on another problem, or with an IC file.
    let jit = |j: &str, problem: &str| SOD.replace("{ problem: sod, resolution: 8 }", &format!("{{ problem: {problem}, resolution: 8, lattice_jitter: {j} }}"));
    let ot = |j: &str| format!("{}Schemes: {{ mhd: direct-induction }}\n{MHD}", jit(j, "orszag-tang").replace("CFL_condition: 0.1 }", "CFL_condition: 0.1, adiabatic_index: 1.6666666666666667 }"));
    let cfg = write(d, "jit.yml", &ot("0.01"));
    ok(&["check-config", &cfg], d);
    let cfg = write(d, "jit-big.yml", &ot("0.7"));
    fails(&["check-config", &cfg], d, &["InitialConditions:lattice_jitter", "[0, 0.5]"]);
    let cfg = write(d, "jit-sod.yml", &jit("0.01", "sod"));
    fails(&["check-config", &cfg], d, &["InitialConditions:lattice_jitter", "uniform-lattice problems"]);
    write_ic(&d.join("jit.hdf5"), |_| {});
    let cfg = write(d, "jit-file.yml", &ic_config("jit.hdf5", "").replace("periodic: 1 }", "periodic: 1, lattice_jitter: 0.01 }"));
    fails(&["check-config", &cfg], d, &["InitialConditions:lattice_jitter", "IC file"]);
    // The glass arrangement: accepted on a uniform-box problem; an unknown word, a shock tube
    // (which takes tube_lattice), glass with a jitter, or an IC file is an error naming the key.
    let lat = |l: &str| ot("0").replace("lattice_jitter: 0", &format!("lattice: {l}"));
    let cfg = write(d, "glass.yml", &lat("glass"));
    ok(&["check-config", &cfg], d);
    let cfg = write(d, "glas.yml", &lat("glas"));
    fails(&["check-config", &cfg], d, &["InitialConditions:lattice", "`bcc`"]);
    let cfg = write(d, "glass-jit.yml", &ot("0.01").replace("lattice_jitter: 0.01", "lattice_jitter: 0.01, lattice: glass"));
    fails(&["check-config", &cfg], d, &["InitialConditions:lattice_jitter", "glass"]);
    let cfg = write(d, "glass-sod.yml", &SOD.replace("{ problem: sod, resolution: 8 }", "{ problem: sod, resolution: 8, lattice: glass }"));
    fails(&["check-config", &cfg], d, &["InitialConditions:lattice", "tube_lattice"]);
    let cfg = write(d, "glass-file.yml", &ic_config("jit.hdf5", "").replace("periodic: 1 }", "periodic: 1, lattice: glass }"));
    fails(&["check-config", &cfg], d, &["InitialConditions:lattice", "IC file"]);
}

#[test]
fn bad_initial_conditions_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // NaN and negative masses.
    write_ic(&d.join("nan.hdf5"), |g| g.mass[7] = f64::NAN);
    let cfg = write(d, "nan.yml", &ic_config("nan.hdf5", ""));
    fails(&["check-config", &cfg], d, &["nan.hdf5", "Masses", "NaN", "particle 7", "positive and finite"]);
    fails(&["run", &cfg, "-o", "out"], d, &["nan.hdf5", "Masses", "NaN", "particle 7"]);
    write_ic(&d.join("neg.hdf5"), |g| g.mass[3] = -1.0);
    let cfg = write(d, "neg.yml", &ic_config("neg.hdf5", ""));
    fails(&["check-config", &cfg], d, &["neg.hdf5", "Masses", "-1", "particle 3", "positive and finite"]);
    // A NaN smoothing length and a negative internal energy.
    write_ic(&d.join("h.hdf5"), |g| g.h[5] = f64::NAN);
    let cfg = write(d, "h.yml", &ic_config("h.hdf5", ""));
    fails(&["check-config", &cfg], d, &["h.hdf5", "SmoothingLength", "NaN"]);
    write_ic(&d.join("u.hdf5"), |g| g.u[2] = -3.0);
    let cfg = write(d, "u.yml", &ic_config("u.hdf5", ""));
    fails(&["check-config", &cfg], d, &["u.hdf5", "InternalEnergy", "-3"]);

    // A particle outside a non-periodic box (fine, wrapped, when periodic).
    write_ic(&d.join("out.hdf5"), |g| g.x[11].x = 1.25);
    let cfg = write(d, "outside.yml", &ic_config("out.hdf5", "").replace("periodic: 1", "periodic: 0"));
    fails(&["check-config", &cfg], d, &["out.hdf5", "outside the box", "particle 11", "1.25", "InitialConditions:periodic"]);
    let cfg = write(d, "wrapped.yml", &ic_config("out.hdf5", ""));
    ok(&["check-config", &cfg], d);

    // A truncated file.
    write_ic(&d.join("good.hdf5"), |_| {});
    let bytes = std::fs::read(d.join("good.hdf5")).unwrap();
    std::fs::write(d.join("trunc.hdf5"), &bytes[..bytes.len() / 2]).unwrap();
    let cfg = write(d, "trunc.yml", &ic_config("trunc.hdf5", ""));
    fails(&["check-config", &cfg], d, &["trunc.hdf5", "truncated"]);
    fails(&["run", &cfg, "-o", "out"], d, &["trunc.hdf5", "truncated"]);
    // Not HDF5 at all.
    std::fs::write(d.join("text.hdf5"), "this is not HDF5\n").unwrap();
    let cfg = write(d, "text.yml", &ic_config("text.hdf5", ""));
    fails(&["check-config", &cfg], d, &["text.hdf5", "not a readable HDF5 file"]);
    // The unmodified file is accepted.
    let cfg = write(d, "good.yml", &ic_config("good.hdf5", ""));
    let out = ok(&["check-config", &cfg], d);
    assert!(out.contains("OK") && out.contains("125 gas particles"), "{out}");
}

#[test]
fn features_lists_every_axis_and_model() {
    let out = ok(&["features"], Path::new(env!("CARGO_MANIFEST_DIR")));
    // Split into one block per axis heading.
    let mut blocks: Vec<(String, Vec<String>)> = Vec::new();
    for line in out.lines() {
        if !line.starts_with(' ') && line.ends_with(':') {
            blocks.push((line.to_string(), Vec::new()));
        } else if let Some(b) = blocks.last_mut() {
            b.1.push(line.to_string());
        }
    }
    assert_eq!(blocks.len(), Axis::ALL.len(), "one heading per axis expected:\n{out}");
    for (axis, (head, _)) in Axis::ALL.iter().zip(&blocks) {
        assert_eq!(head, &format!("{} ({}):", axis.trait_name(), axis.config_key()), "\n{out}");
    }
    for (axis, name, feature) in CATALOGUE {
        let (_, lines) = &blocks[Axis::ALL.iter().position(|a| a == axis).unwrap()];
        let hits: Vec<&String> = lines.iter().filter(|l| l.split_whitespace().next() == Some(name)).collect();
        assert_eq!(hits.len(), 1, "{} `{name}` should be listed once under its axis:\n{out}", axis.trait_name());
        let l = hits[0];
        let default_on = *feature == "(always)" || spmhd::feature_enabled(feature);
        if default_on {
            assert!(l.contains(&format!("feature {feature}")) && !l.contains("NOT COMPILED IN"), "`{name}` is in the default build:\n{l}");
        } else {
            assert!(l.contains("NOT COMPILED IN") && l.contains(&format!("--features {feature}")), "`{name}` should name its feature:\n{l}");
        }
    }
}

#[test]
fn check_config_accepts_the_example_scene() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = ok(&["check-config", "configs/orszag-tang.yml"], root);
    for s in ["configs/orszag-tang.yml: OK", "quartic-spline", "direct-induction", "anti-symmetric", "dedner", "hopkins2016", "gas particles"] {
        assert!(out.contains(s), "check-config output lacks `{s}`:\n{out}");
    }
}

/// `ic glass` / `ic bcc` write an IC file that a parameter file runs for a few steps.
fn ic_then_run(kind: &str, n: &str, extra_args: &[&str], extra_cfg: &str, want_n: usize) {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let mut args = vec!["ic", kind, "-n", n, "--box-size", "1,1,1", "-o", "ics.hdf5"];
    args.extend_from_slice(extra_args);
    let out = ok(&args, d);
    assert!(out.contains(&format!("{want_n} particles")), "{out}");
    let cfg = write(d, "run.yml", &ic_config("ics.hdf5", extra_cfg));
    let out = ok(&["check-config", &cfg], d);
    assert!(out.contains(&format!("{want_n} gas particles")), "{out}");
    let out = ok(&["run", &cfg, "-o", "out", "--quiet"], d);
    let line = out.lines().find(|l| l.starts_with("finished:")).unwrap_or_else(|| panic!("no `finished:` line:\n{out}"));
    let steps: u64 = line.split(", ").find_map(|p| p.strip_suffix(" steps")).and_then(|s| s.parse().ok()).unwrap_or_else(|| panic!("cannot read the step count from `{line}`"));
    assert!(line.contains(&format!("{want_n} gas particles")) && steps >= 3, "{line}");
    assert!(line.contains("t = 0.010000"), "{line}");
    assert!(d.join("out/snap_0001.hdf5").is_file() && d.join("out/statistics.txt").is_file(), "outputs missing:\n{out}");
    // The per-step log: its header names the phases, then one row per step that moved particles.
    let log = std::fs::read_to_string(d.join("out/timesteps.txt")).expect("out/timesteps.txt");
    assert!(log.lines().nth(1).is_some_and(|l| l.starts_with("# Step Time Dt Updates WallClock drift grid density")), "{log}");
    let rows: Vec<Vec<&str>> = log.lines().filter(|l| !l.starts_with('#')).map(|l| l.split_whitespace().collect()).collect();
    assert!(rows.len() >= 3 && rows.len() as u64 <= steps + 1 && rows.iter().all(|r| r.len() == 14 && r[3].parse::<usize>().is_ok_and(|u| u > 0 && u <= want_n)), "{log}");
}

#[test]
fn ic_glass_runs() {
    ic_then_run("glass", "8", &[], "", 512);
}

#[test]
fn ic_bcc_with_field_runs_mhd() {
    // 5 BCC cells along each side (250 particles) carrying a uniform B read by an MHD run.
    ic_then_run("bcc", "5", &["--b", "0,0,0.1"], &format!("{MHD}Schemes: {{ mhd: direct-induction }}\nPhysicalConstants: {{ mu_0: 1.0 }}\n"), 250);
}
