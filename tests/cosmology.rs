//! The comoving integration end to end, through the main job's parameter file
//! (`configs/cosmo-box.yml`) at tiny N: a uniform expanding box, and the main job itself.

mod common;

use common::*;
use spmhd_core::config::Config;

fn cosmo_box(extra: &[&str]) -> Config {
    let path = root().join("configs/cosmo-box.yml");
    let ov: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    Config::load(path.to_str().unwrap(), &ov).unwrap_or_else(|e| panic!("configs/cosmo-box.yml with {ov:?}: {e}"))
}

fn read(path: &std::path::Path, name: &str) -> Vec<f64> {
    let f = hdf5::File::open(path).unwrap();
    f.dataset(name).unwrap_or_else(|e| panic!("{name} in {}: {e}", path.display())).read_raw::<f64>().unwrap()
}

fn scale_factor(path: &std::path::Path) -> f64 {
    let f = hdf5::File::open(path).unwrap();
    let a: Vec<f64> = f.group("Header").unwrap().attr("Scale-factor").unwrap().read_raw().unwrap();
    a[0]
}

/// A uniform expanding box (σ8 → 10⁻¹⁰: displacements ~10⁻¹² of the spacing) with a
/// constant field, from z = 63 to 0, MHD on and self-gravity off (as the test asks:
/// with TreePM on, its ~10⁻³ relative force errors on the two interleaved lattices seed
/// perturbations that grow ∝ D(a) — ρ_max/ρ̄ − 1 ≈ 0.5 % and a 2.6 % spread in B by z = 0).
/// Flux freezing in a uniformly expanding fluid keeps the comoving field a²B_phys constant,
/// so SWIFT's internal B_c = a^{3γ/2} B_phys must grow as a^{3γ/2−2} = a^{1/2}: ×8 from
/// a = 1/64 to 1. On the lattice every force and ∇·B vanishes by symmetry, so the only error is
/// the leapfrog integration of the Hubble term in d(B/ρ)/dt over Δln a ≤ 0.01 steps (measured
/// 2.5e-5): gate 1e-4. Peculiar velocities must stay at their ~10⁻⁹ km/s level (gate 10⁻⁶).
#[test]
fn uniform_expanding_box_keeps_the_comoving_field() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = cosmo_box(&["InitialConditions:resolution=6", "CosmoBox:sigma_8=1e-10", "CosmoBox:field=constant", "Snapshots:scale_factor_first=0.015625", "Snapshots:delta_time=8.0", "Schemes:gravity=none"]);
    let (s, _) = run_with_reports(2, &cfg, tmp.path(), false);
    assert!(s.snapshots.len() >= 3, "{:?}", s.snapshots);
    let (first, last) = (&s.snapshots[0], s.snapshots.last().unwrap());
    let (a0, a1) = (scale_factor(first), scale_factor(last));
    assert!((a0 - 1.0 / 64.0).abs() < 1e-9 && (a1 - 1.0).abs() < 1e-9, "snapshots at a = {a0}, {a1}");
    let (b0, b1) = (read(first, "PartType0/MagneticFluxDensities"), read(last, "PartType0/MagneticFluxDensities"));
    let want = (a1 / a0).powf(1.5 * 5.0 / 3.0 - 2.0);
    for k in (0..b0.len()).step_by(3) {
        let r = b1[k] / b0[k];
        assert!((r / want - 1.0).abs() < 1e-4, "B_c grew by {r}, flux freezing wants {want}");
        assert!((b1[k] / b1[0] - 1.0).abs() < 1e-9, "the field must stay uniform: {} vs {}", b1[k], b1[0]);
        assert!(b1[k + 1].abs() < 1e-8 * b1[k].abs() && b1[k + 2].abs() < 1e-8 * b1[k].abs());
    }
    let v = read(last, "PartType0/Velocities");
    let vmax = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(vmax < 1e-6, "gas velocities grew to {vmax} km/s in a uniform box");
}

/// A cosmological run restarted from one of its own snapshots (read as SWIFT-format ICs at
/// `Cosmology:a_begin` = the snapshot's scale factor) starts where the first run was: the
/// kinetic, thermal and magnetic energies of the first statistics line equal the original
/// run's at that scale factor. The snapshot stores peculiar velocities a·dx/dt and physical u
/// and B; before the fix the run path read them as if a = 1 (internal v = a·v_pec and
/// u_c = a² u missing, B_c = a^{5/2} B missing), which gave E_kin × a⁻², E_therm × a⁻² and
/// E_mag × a⁻⁵ — factors of 10² to 10⁵ at a = 0.1. The gate, 2 %, covers the float32 storage
/// and the recomputed densities (E_mag ∝ 1/ρ) of the restarted run.
#[test]
fn cosmological_run_restarts_from_its_own_snapshot_as_ics() {
    let tmp = tempfile::tempdir().unwrap();
    let a_s = 0.1;
    let base = ["InitialConditions:resolution=6", "Snapshots:scale_factor_first=0.1", "Snapshots:delta_time=100", "Statistics:scale_factor_first=0.1", "Statistics:delta_time=100", "Cosmology:a_end=0.105"];
    let cfg = cosmo_box(&base);
    let s1 = run_on(2, &cfg, &tmp.path().join("first"), false);
    let snap = s1.snapshots.first().expect("a snapshot at a = 0.1").clone();
    assert!((scale_factor(&snap) - a_s).abs() < 1e-9);
    let mut c2 = cfg.clone();
    c2.ics.problem = None;
    c2.ics.file_name = Some(snap.to_str().unwrap().to_string());
    c2.cosmology.as_mut().unwrap().a_begin = a_s;
    let s2 = run_on(2, &c2, &tmp.path().join("second"), false);
    let (t1, t2) = (&s1.first, &s2.first);
    assert!((t1.time - t2.time).abs() < 1e-9, "first statistics at ln a = {} and {}", t1.time, t2.time);
    for (name, x1, x2) in [("E_kin", t1.e_kin, t2.e_kin), ("E_therm", t1.e_therm, t2.e_therm), ("E_mag", t1.e_mag, t2.e_mag)] {
        assert!(x1 > 0.0 && (x2 / x1 - 1.0).abs() < 0.02, "{name}: {x1:e} in the run, {x2:e} after restarting from its snapshot");
    }
}

/// The main job at 2 × 8³: runs from z = 63 to 0 with TreePM gravity and MHD, conserves
/// mass, produces snapshots at the configured scale factors that pass the snapshot checker
/// (swiftsimio and yt), and structure grows (the gas density contrast at z = 0 exceeds the
/// initial one by orders of magnitude).
#[test]
fn main_job_runs_to_redshift_zero_at_tiny_n() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = cosmo_box(&["InitialConditions:resolution=8", "Snapshots:invoke_fof=1", "FOF:min_group_size=8", "FOF:basename=fof"]);
    let (s, _) = run_with_reports(2, &cfg, tmp.path(), false);
    eprintln!("cosmo-box 2x8^3: {} steps, {:.1} s, {} snapshots", s.steps, s.wall_seconds, s.snapshots.len());
    assert_eq!(s.snapshots.len(), 5, "snapshots at a = 0.2, 0.3, 0.45, 0.67, 1: {:?}", s.snapshots);
    let last = s.snapshots.last().unwrap();
    assert!((scale_factor(last) - 1.0).abs() < 1e-9);
    let rho = read(last, "PartType0/Densities");
    let mean = rho.iter().sum::<f64>() / rho.len() as f64;
    let max = rho.iter().cloned().fold(0.0, f64::max);
    assert!(max > 5.0 * mean, "no structure formed: max/mean density {}", max / mean);
    assert!((s.last.mass / s.first.mass - 1.0).abs() < 1e-12);
    // On-the-fly FoF: one catalogue per snapshot, group ids written into the snapshot.
    assert_eq!(s.fof_catalogues.len(), s.snapshots.len());
    let cat = s.fof_catalogues.last().unwrap();
    assert!(cat.file_name().unwrap().to_str().unwrap() == "fof_0004.hdf5", "{}", cat.display());
    let f = hdf5::File::open(last).unwrap();
    let ids: Vec<i64> = f.dataset("PartType1/FOFGroupIDs").unwrap().read_raw().unwrap();
    assert_eq!(ids.len(), 512);
    drop(f);
    match check_snapshot(last) {
        Ok(_) => {}
        Err(e) => panic!("snapshot checker rejects {}: {e}", last.display()),
    }
}
