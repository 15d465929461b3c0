//! A snapshot with star particles (`/PartType4`) written by the run path passes the
//! snapshot-contract checker (`python3 tools/check_snapshot.py FILE`: the format, swiftsimio
//! and yt), as the issue-6 acceptance asks.
//!
//! The cheapest honest way to get stars in a run: an IC file (written here with
//! `spmhd_io::ics::write_ics`) of a uniform periodic box of 8³ gas particles at n_H = 10 cm⁻³
//! on the EAGLE Jeans floor, run by `spmhd::run::run` with the EAGLE floor, star formation and
//! stochastic thermal feedback at their EAGLE defaults (no cooling, no gravity) for 0.4 Gyr,
//! about half the Schaye & Dalla Vecchia (2008) consumption time at that pressure (0.83 Gyr):
//! without feedback ~37 % of the gas (≈ 190 particles) would turn into stars; the stars older
//! than the 30 Myr SNII delay heat their neighbours by 10^{7.5} K, which (without cooling)
//! stops those forming stars, so 87 form. The final snapshot holds stars of every age, gas
//! heated by feedback, and the stars' mass already partly returned.
//! Needs python3 with swiftsimio, yt, h5py and numpy < 2.4 (`scripts/setup` installs them);
//! without them the test fails with the pip command to run (the convention of
//! `tests/snapshots.rs`).

mod common;

use common::*;
use spmhd::spmhd_core::config::Config;
use spmhd::spmhd_core::particles::{Gas, Particles, Vec3};
use spmhd::spmhd_core::units::{cgs, UnitSystem};

#[test]
fn snapshot_with_star_particles_passes_the_checker() {
    let tmp = tempfile::tempdir().unwrap();
    let units = UnitSystem { mass: 1.98841e43, length: 3.08567758149e21, velocity: 1e5, current: 1.0, temperature: 1.0 };
    let (x_h, n_h, n_side, l) = (0.752, 10.0, 8usize, 32.0);
    // ρ and the Jeans-floor energy u = k T/((γ−1) μ_neutral m_p), T = 8000 K (n_H/0.1)^{1/3}.
    let rho = n_h * cgs::PROTON_MASS / x_h / (units.mass / units.length.powi(3));
    let t_floor = 8000.0 * (n_h / 0.1f64).powf(1.0 / 3.0);
    let u = cgs::BOLTZMANN_K * t_floor / ((2.0 / 3.0) * 4.0 / (1.0 + 3.0 * x_h) * cgs::PROTON_MASS) / (units.velocity * units.velocity);
    let n = n_side.pow(3);
    let mut p = Particles::default();
    p.gas = Gas::new(n, false);
    let dx = l / n_side as f64;
    for i in 0..n {
        let (a, b, c) = (i % n_side, (i / n_side) % n_side, i / (n_side * n_side));
        p.gas.x[i] = Vec3::new((a as f64 + 0.5) * dx, (b as f64 + 0.5) * dx, (c as f64 + 0.5) * dx);
        p.gas.mass[i] = rho * l.powi(3) / n as f64;
        p.gas.h[i] = 1.2348 * dx;
        p.gas.u[i] = u;
        p.gas.id[i] = i as u64 + 1;
    }
    let ic = tmp.path().join("sf_box_ics.hdf5");
    spmhd::spmhd_io::ics::write_ics(&ic, &p, [l, l, l], &units, None).unwrap();
    let t_end = 0.4;
    let yaml = format!(
        "MetaData: {{ run_name: eagle-sf-box }}
InternalUnitSystem: {{ UnitMass_in_cgs: 1.98841e43, UnitLength_in_cgs: 3.08567758149e21, UnitVelocity_in_cgs: 1.0e5, UnitCurrent_in_cgs: 1.0, UnitTemp_in_cgs: 1.0 }}
TimeIntegration: {{ time_begin: 0, time_end: {t_end}, dt_min: 1.0e-10, dt_max: {dt_max} }}
Snapshots: {{ basename: sfbox, delta_time: {t_end} }}
Statistics: {{ delta_time: {stats} }}
SPH: {{ resolution_eta: 1.2348, CFL_condition: 0.1, H_mass_fraction: {x_h} }}
InitialConditions: {{ file_name: {ic}, periodic: 1 }}
Schemes: {{ kernel: cubic-spline, cooling: none, entropy_floor: eagle, star_formation: eagle, feedback: eagle-thermal }}
EAGLEChemistry: {{ init_abundance_metal: 0.014, init_abundance_Hydrogen: {x_h} }}
Subgrid: {{ random_seed: 3 }}
",
        dt_max = t_end / 16.0,
        stats = t_end / 4.0,
        ic = ic.display()
    );
    let cfg = Config::from_yaml(&yaml, "star-snapshot test", &[]).unwrap_or_else(|e| panic!("{e}"));
    let out = tmp.path().join("run");
    let (s, reports) = run_with_reports(2, &cfg, &out, false);
    assert_eq!(s.snapshots.len(), 2, "snapshots at t = 0 and t_end: {:?}", s.snapshots);
    assert!((s.last.mass / s.first.mass - 1.0).abs() < 1e-12, "mass {} → {}", s.first.mass, s.last.mass);
    let last = s.snapshots.last().unwrap();
    let f = hdf5::File::open(last).unwrap();
    let count = |g: &str| f.dataset(&format!("{g}/ParticleIDs")).map(|d| d.size()).unwrap_or(0);
    let (n_gas, n_stars) = (count("PartType0"), count("PartType4"));
    // Without feedback 0.37 × 512 ≈ 190 ± 11 would form; with it (and no cooling) the gas
    // heated by 10^7.5 K leaves the star-forming regime for good: 87 measured. The gate only
    // asks for a populated PartType4.
    assert!(n_stars >= 20 && n_gas + n_stars == n, "{n_gas} gas and {n_stars} star particles in the snapshot");
    let read = |name: &str| -> Vec<f64> { f.dataset(name).unwrap_or_else(|e| panic!("{name} in {}: {e}", last.display())).read_raw::<f64>().unwrap() };
    let birth = read("PartType4/BirthTimes");
    let (m, m0) = (read("PartType4/Masses"), read("PartType4/InitialMasses"));
    assert_eq!(birth.len(), n_stars);
    assert!(birth.iter().all(|&t| (0.0..t_end).contains(&t)), "birth times outside the run");
    // Stars older than a few Myr have returned mass (EAGLE enrichment), never gained any.
    assert!(m.iter().zip(&m0).all(|(a, b)| a <= b) && m.iter().zip(&m0).any(|(a, b)| a < b));
    let t_max = read("PartType0/Temperatures").into_iter().fold(0.0, f64::max);
    drop(f);
    eprintln!("star snapshot: {} steps, {n_stars} stars of {n} particles, max gas T = {t_max:.3e} K, {:.1} s", reports.len(), s.wall_seconds);
    match check_snapshot(last) {
        Ok(out) => eprintln!("  {}: PASS ({} WARN lines)", last.file_name().unwrap().to_string_lossy(), out.lines().filter(|l| l.contains("WARN")).count()),
        Err(e) => panic!("snapshot checker rejects {}: {e}", last.display()),
    }
}
