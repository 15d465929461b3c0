//! Every simulation of thesis table 3.1 (`configs/table3.1/*.yml`) runs at tiny N: each
//! config parses against the compiled-in models (a typo or a key a model does not know fails
//! here), builds its ICs and takes steps from z = 63 with its own operator, resistivity and
//! subgrid choices, and the run stays finite and conserves mass (star formation only moves
//! mass from gas to stars). The overrides are the "one override" of the issue plus the small
//! mesh and short end that keep CI fast.

mod common;

use common::*;
use spmhd_core::config::Config;

const VARIANTS: [&str; 11] = [
    "aso-128-ad",
    "aso-128-ad-ar",
    "aso-128-ec",
    "so-128-ad",
    "so-128-ec",
    "so-128-ec-ar",
    "so-128-ec-pr",
    "so-128-ecsf",
    "so-256-ad",
    "so-256-ec",
    "so-128-ec-constB",
];

#[test]
fn every_table_3_1_variant_runs_at_tiny_n() {
    let dir = root().join("configs/table3.1");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().trim_end_matches(".yml").to_string()).collect();
    on_disk.sort();
    let mut want: Vec<String> = VARIANTS.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(on_disk, want, "configs/table3.1 must hold exactly the table's simulations");
    for name in VARIANTS {
        let tmp = tempfile::tempdir().unwrap();
        let path = dir.join(format!("{name}.yml"));
        let ov: Vec<String> = ["InitialConditions:resolution=6", "Gravity:mesh_side_length=16", "Cosmology:a_end=0.03", "Snapshots:scale_factor_first=0.03", "Snapshots:invoke_fof=0"].iter().map(|s| s.to_string()).collect();
        let cfg = Config::load(path.to_str().unwrap(), &ov).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (s, reports) = run_with_reports(2, &cfg, tmp.path(), false);
        assert!(reports.len() >= 3, "{name}: only {} steps", reports.len());
        let (m0, m1) = (s.first.mass, s.last.mass);
        assert!((m1 / m0 - 1.0).abs() < 1e-12, "{name}: mass {m0} → {m1}");
        assert!(s.last.e_therm.is_finite() && s.last.e_kin.is_finite() && s.last.e_mag.is_finite(), "{name}: non-finite energies {:?}", s.last);
        assert!(!s.snapshots.is_empty(), "{name}: no snapshot");
        eprintln!("  {name}: {} steps to a = 0.03, E_mag {:.3e}, radiated {:.3e}", reports.len(), s.last.e_mag, s.last.e_radiated);
    }
}
