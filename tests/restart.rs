//! Restarting is exact: a run stopped with `Restarts:stop_steps` and resumed (`resume: true`)
//! ends bit-identical to the same run done in one go on the same number of threads — every
//! dataset of every snapshot, the statistics file, and (at an intermediate step) the complete
//! engine state written to the restart file.

mod common;

use common::*;
use spmhd::spmhd_core::config::Config;
use spmhd::spmhd_physics::engine::State;
use std::path::{Path, PathBuf};

const THREADS: usize = 2;

fn restart_file(cfg: &Config, dir: &Path) -> PathBuf {
    dir.join(&cfg.restarts.subdir).join(format!("{}.rst", cfg.restarts.basename))
}

/// Panics with the first differing field if two restart files do not hold the same state.
fn assert_same_restart(a: &Path, b: &Path) {
    let (ba, bb) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    if ba == bb {
        return;
    }
    let sa: State = spmhd::spmhd_io::restart::read_restart(a).unwrap();
    let sb: State = spmhd::spmhd_io::restart::read_restart(b).unwrap();
    let (ja, jb) = (serde_json::to_value(&sa).unwrap(), serde_json::to_value(&sb).unwrap());
    match first_difference(&ja, &jb, "State") {
        Some(d) => panic!("restart files {} and {} hold different states: {d}", a.display(), b.display()),
        None => panic!("restart files {} and {} differ in their bytes ({} vs {}) but not in any field", a.display(), b.display(), ba.len(), bb.len()),
    }
}

fn file_name(p: &Path) -> String {
    p.file_name().unwrap().to_string_lossy().into_owned()
}

/// One uninterrupted run (A); the same run stopped at step `s1`, resumed for `second` more
/// steps and stopped again at `s2 = s1 + second`, then resumed to the end (B); and a run stopped
/// once at `s2` (C), whose restart must equal B's second one. `s1` is the first step after the
/// particles have spread over several time bins (the first steps of a run share one growing
/// bin), so that the stops fall inside the time-bin hierarchy.
///
/// `Restarts:stop_steps = N` counts the calls that moved particles in this session: on a fresh
/// run the first of them is the initialisation (step 0), so a fresh run stops at step N − 1, a
/// resumed one N steps after its restart.
fn stop_and_resume_is_bit_identical(cfg: &Config, second: u64) {
    let tmp = tempfile::tempdir().unwrap();
    let (da, db, dc) = (tmp.path().join("a"), tmp.path().join("b"), tmp.path().join("c"));

    let (a, reports) = run_with_reports(THREADS, cfg, &da, false);
    assert!(!a.stopped_for_restart && a.restart_file.is_none(), "the uninterrupted run wrote a restart: {a:?}");
    let partial: Vec<u64> = reports.iter().filter(|r| r.active > 0 && r.active < a.n_gas).map(|r| r.step).collect();
    let n_sync = reports.iter().filter(|r| r.active == a.n_gas).count();
    eprintln!("  {}: {} steps, {n_sync} with every particle active, {} partial (first at step {:?})", cfg.meta.run_name, a.steps, partial.len(), partial.first());
    assert!(partial.len() >= 3, "the scene never uses the time-bin hierarchy; make it longer");
    // Stop right after the second partial step, i.e. with some particles in mid-step.
    let s1 = partial[1];
    let s2 = s1 + second;
    assert!(s2 + 3 < a.steps, "scene too short: {} steps, stops at {s1} and {s2}", a.steps);
    assert!(a.snapshots.len() >= 3, "want snapshots before, between and after the stops, got {:?}", a.snapshots);
    let first = s1 + 1;

    let c = run_on(THREADS, &stopping_after(cfg, s2 + 1), &dc, false);
    assert!(c.stopped_for_restart, "Restarts:stop_steps = {} did not stop the run: {c:?}", s2 + 1);
    assert_eq!(c.steps, s2, "a fresh run with Restarts:stop_steps = {} should stop at step {s2}", s2 + 1);
    assert_eq!(c.restart_file.as_deref(), Some(restart_file(cfg, &dc).as_path()));

    let b1 = run_on(THREADS, &stopping_after(cfg, first), &db, false);
    assert!(b1.stopped_for_restart, "Restarts:stop_steps = {first} did not stop the run: {b1:?}");
    assert_eq!(b1.steps, s1);
    assert!(b1.final_time < a.final_time);
    let rst = b1.restart_file.clone().expect("stopped run names its restart file");
    assert!(rst.is_file(), "restart file {} missing", rst.display());
    // The stop must fall inside the time-bin hierarchy, not at a global synchronisation point.
    let st: State = spmhd::spmhd_io::restart::read_restart(&rst).unwrap();
    let mut bins = st.particles.gas.time.bin.clone();
    bins.sort_unstable();
    bins.dedup();
    let mid_step = st.particles.gas.time.ti_begin.iter().filter(|&&t| t < st.ti_current).count();
    eprintln!("  first stop at step {s1}: time bins {bins:?}, {mid_step} of {} particles in mid-step", st.ti_end.len());
    assert!(bins.len() > 1 && mid_step > 0, "the first stop (step {s1}) is at a synchronisation point: bins {bins:?}; move it");

    let b2 = run_on(THREADS, &stopping_after(cfg, second), &db, true);
    assert!(b2.stopped_for_restart, "the resumed session did not stop after {second} steps: {b2:?}");
    assert_eq!(b2.steps, c.steps, "step counters disagree at the second stop");
    assert_eq!(b2.final_time.to_bits(), c.final_time.to_bits(), "times disagree at the second stop: {} vs {}", b2.final_time, c.final_time);
    // The complete engine state (every particle field, time bins, output schedule, counters).
    assert_same_restart(&rst, c.restart_file.as_ref().unwrap());

    let b3 = run_on(THREADS, cfg, &db, true);
    assert!(!b3.stopped_for_restart, "{b3:?}");
    assert_eq!(b3.steps, a.steps, "total step count differs from the uninterrupted run");
    assert_eq!(b3.final_time.to_bits(), a.final_time.to_bits());
    assert_eq!(b3.wakeups, a.wakeups, "limiter wake-ups differ");
    // The store was re-sorted into cell order during the run, and the resumed sessions did
    // so at the same steps (the update counter is part of the restart state).
    eprintln!("  re-sorts into cell order: {} before the first stop, {} in all", b1.cell_sorts, a.cell_sorts);
    assert!(a.cell_sorts > b1.cell_sorts, "no re-sort into cell order after the first stop ({} / {})", b1.cell_sorts, a.cell_sorts);
    assert_eq!(b3.cell_sorts, a.cell_sorts, "re-sorts differ");
    assert_eq!(b3.last.e_tot.to_bits(), a.last.e_tot.to_bits(), "final total energy {} vs {}", b3.last.e_tot, a.last.e_tot);

    // Each snapshot written exactly once across the three sessions, under the same names.
    let names_a: Vec<String> = a.snapshots.iter().map(|p| file_name(p)).collect();
    let names_b: Vec<String> = b1.snapshots.iter().chain(&b2.snapshots).chain(&b3.snapshots).map(|p| file_name(p)).collect();
    assert_eq!(names_a, names_b, "snapshot sequence of the restarted run differs");
    assert!(!b3.snapshots.is_empty() && !b1.snapshots.is_empty(), "want snapshots on both sides of the stops");
    for (pa, pb) in a.snapshots.iter().zip(b1.snapshots.iter().chain(&b2.snapshots).chain(&b3.snapshots)) {
        assert_snapshots_identical(pa, pb);
    }
    // The statistics file continues seamlessly.
    let (sa, sb) = (std::fs::read_to_string(&a.statistics_file).unwrap(), std::fs::read_to_string(&b3.statistics_file).unwrap());
    assert!(sa.lines().count() > 4, "statistics file too short:\n{sa}");
    if sa != sb {
        let (la, lb): (Vec<_>, Vec<_>) = (sa.lines().collect(), sb.lines().collect());
        let i = (0..la.len().min(lb.len())).find(|&i| la[i] != lb[i]).unwrap_or(la.len().min(lb.len()));
        panic!("statistics files differ at line {} ({} vs {} lines):\n  uninterrupted: {:?}\n  restarted:     {:?}", i + 1, la.len(), lb.len(), la.get(i), lb.get(i));
    }
    // So does the per-step log (`Statistics:timestep_file_name`): one header, then the same
    // step, time, Δt and update count in every row (the wall-clock columns differ).
    let steps_of = |stats: &Path| -> (usize, Vec<String>) {
        let text = std::fs::read_to_string(stats.with_file_name("timesteps.txt")).expect("timesteps.txt beside the statistics file");
        let headers = text.lines().filter(|l| l.starts_with('#')).count();
        let rows = text.lines().filter(|l| !l.starts_with('#')).map(|l| l.split_whitespace().take(4).collect::<Vec<_>>().join(" ")).collect();
        (headers, rows)
    };
    let ((ha, ra), (hb, rb)) = (steps_of(&a.statistics_file), steps_of(&b3.statistics_file));
    assert_eq!((ha, hb), (2, 2), "the per-step log should have one two-line header");
    let moved = reports.iter().filter(|r| r.active > 0).count();
    assert_eq!(ra.len(), moved, "one per-step row for each step that updated particles");
    assert_eq!(ra, rb, "the restarted run's per-step log differs from the uninterrupted run's");
}

#[test]
fn mhd_orszag_tang_restart_is_bit_identical() {
    // 1,200 particles, ~72 steps; the time-bin hierarchy is in use from step ~61.
    // Re-sorted into cell order after every particle-update per particle.
    let cfg = orszag_tang(12, 0.1, 0.04, &["Scheduler:cell_sort_interval=1"]);
    stop_and_resume_is_bit_identical(&cfg, 5);
}

#[test]
fn hydro_sedov_restart_is_bit_identical() {
    // 1,024 particles; the blast spreads the particles over several time bins.
    let cfg = problem("sedov", 10, 0.05, 0.0125, &["Scheduler:cell_sort_interval=1"]);
    stop_and_resume_is_bit_identical(&cfg, 5);
}
