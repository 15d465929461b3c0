#![allow(clippy::needless_range_loop)]

use super::hydro::*;
use super::mhd::*;
use super::operator::*;
use super::*;
use crate::ics::lattice::tests::min_periodic_spacing;
use spmhd_core::kernel::{CubicSpline, Kernel};
use spmhd_core::neighbours::CellGrid;
use std::collections::HashSet;
use std::f64::consts::PI;

fn volume(s: &Scene) -> f64 {
    s.domain.size[0] * s.domain.size[1] * s.domain.size[2]
}

/// Σ m over particles for which `inside(x)` holds.
fn mass_where(s: &Scene, inside: impl Fn(&Vec3) -> bool) -> f64 {
    let g = &s.particles.gas;
    g.x.iter().zip(&g.mass).filter(|(x, _)| inside(x)).map(|(_, m)| m).sum()
}

/// SPH summation density with the scene's initial h (cubic spline), and a flag telling whether
/// every particle within two supports carries the same intended density (away from jumps).
fn sph_density(s: &Scene) -> Vec<(f64, bool)> {
    let g = &s.particles.gas;
    let hmax = g.h.iter().cloned().fold(0.0, f64::max);
    let support = CubicSpline::GAMMA[2] * hmax;
    let grid = CellGrid::build(s.domain, &g.x, support, 128);
    (0..g.len())
        .map(|i| {
            let hi = g.h[i];
            let mut rho = 0.0;
            let mut uniform = true;
            // Flag: same intended density within two kernel supports (a coarser lattice next to
            // a jump may leave part of the support empty even if no foreign particle is inside it).
            grid.for_each_within(&g.x, &g.x[i], 2.0 * CubicSpline::GAMMA[2] * hi, |j, _, r2| {
                rho += g.mass[j] * CubicSpline::eval3(r2.sqrt(), hi).0;
                uniform &= (g.rho[j] - g.rho[i]).abs() < 1e-12 * g.rho[i];
            });
            (rho, uniform)
        })
        .collect()
}

/// The density the set-up intends on average over the whole box.
fn expected_mean_density(s: &Scene, name: &str) -> f64 {
    match name {
        "sod" | "brio-wu" => 0.5 * (1.0 + 0.125),
        "orszag-tang" | "orszag-tang-vp" => 25.0 / (36.0 * PI),
        "rotor" => {
            let a = PI * ROTOR_RADIUS * ROTOR_RADIUS;
            ROTOR_RHO_IN * a + ROTOR_RHO_OUT * (1.0 - a)
        }
        "density-contrast" => 0.5 * (1.0 + 0.5),
        "density-contrast-spacing" => {
            // Right density from the actual lattice (recorded in the name).
            let right = mass_where(s, |x| x[0] >= CONTRAST_INTERFACE) / 0.5;
            0.5 * (1.0 + right)
        }
        _ => 1.0,
    }
}

#[test]
fn every_problem_builds_with_sane_fields() {
    let mut seen = HashSet::new();
    for p in PROBLEMS {
        assert!(seen.insert(p.name), "duplicate problem {}", p.name);
        assert!(p.quick_resolution <= p.default_resolution && p.quick_resolution >= 2);
        assert!(!p.description.is_empty());
        assert_eq!(info(p.name).map(|i| i.name), Some(p.name));
        let s = build(p.name, p.quick_resolution).unwrap_or_else(|e| panic!("{}: {e}", p.name));
        let g = &s.particles.gas;
        let n = g.len();
        eprintln!("{:>26}: N = {:>6}, box = {:?}, t_end = {}", p.name, n, s.domain.size.as_slice(), s.t_end);
        assert!(n > 100, "{}: only {n} particles", p.name);
        assert!(s.domain.periodic);
        assert_eq!(s.mu_0, 1.0);
        assert!(s.gamma > 1.0 && s.t_end >= 0.0 && s.t_end.is_finite());
        assert!(s.particles.dm.is_empty() && s.particles.stars.is_empty());
        // IDs unique and ≥ 1.
        assert_eq!(g.id.len(), n);
        let ids: HashSet<u64> = g.id.iter().copied().collect();
        assert_eq!(ids.len(), n, "{}: duplicate IDs", p.name);
        assert!(g.id.iter().all(|&id| id >= 1));
        // Positions inside the box; fields finite and positive where they must be.
        for i in 0..n {
            for k in 0..3 {
                assert!(g.x[i][k] >= 0.0 && g.x[i][k] < s.domain.size[k], "{}: particle {i} at {:?}", p.name, g.x[i]);
            }
            assert!(g.mass[i] > 0.0 && g.mass[i].is_finite());
            assert!(g.h[i] > 0.0 && g.h[i].is_finite());
            assert!(g.u[i] > 0.0 && g.u[i].is_finite(), "{}: u[{i}] = {}", p.name, g.u[i]);
            assert_eq!(g.u[i], g.u_full[i]);
            assert!(g.rho[i] > 0.0 && g.rho[i].is_finite());
            assert!(g.v[i].iter().all(|c| c.is_finite()));
            assert_eq!(g.v[i], g.v_full[i]);
        }
        // B only for MHD scenes.
        assert_eq!(s.b_initial.is_some(), p.mhd, "{}: b_initial", p.name);
        assert_eq!(g.mhd.is_some(), p.mhd, "{}: MHD fields", p.name);
        if let Some(b) = &s.b_initial {
            assert_eq!(b.len(), n);
            assert!(b.iter().all(|v| v.iter().all(|c| c.is_finite())));
            assert!(b.iter().any(|v| v.norm() > 0.0), "{}: B identically zero", p.name);
        }
        // Mean density: Σ m / V.
        let total: f64 = g.mass.iter().sum();
        let want = expected_mean_density(&s, p.name);
        let tol = if p.name == "rotor" { 0.02 } else { 1e-10 };
        assert!(
            (total / volume(&s) / want - 1.0).abs() < tol,
            "{}: mean density {} vs {want}",
            p.name,
            total / volume(&s)
        );
        // The intended density field is reproduced by the SPH sum away from jumps (lattice and
        // masses consistent, h guess sensible).
        let mut worst: f64 = 0.0;
        let mut checked = 0;
        for (i, (rho, uniform)) in sph_density(&s).into_iter().enumerate() {
            if uniform {
                worst = worst.max((rho / g.rho[i] - 1.0).abs());
                checked += 1;
            }
        }
        eprintln!("{:>26}: SPH density error (initial h, {checked} interior particles) {worst:.2e}", p.name);
        if worst > 0.02 {
            for (i, (rho, uniform)) in sph_density(&s).into_iter().enumerate() {
                if uniform && (rho / g.rho[i] - 1.0).abs() > 0.02 {
                    eprintln!("  i={i} x={:?} rho_sph={rho} rho={} h={}", g.x[i].as_slice(), g.rho[i], g.h[i]);
                }
            }
        }
        // (The density-contrast halves are narrower than 4 supports at the quick resolution;
        // their region densities are checked exactly in `density_contrast_by_mass_and_by_spacing`.)
        if !p.name.starts_with("density-contrast") {
            assert!(checked > n / 4, "{}: too few interior particles ({checked})", p.name);
        }
        // Lattices: the unconverged h guess gives 0.4–0.7 %; glass: a few × its 0.5 % rms scatter.
        let tol = if p.name == "static-low-beta" { 0.03 } else { 0.01 };
        assert!(worst < tol, "{}: SPH density off by {worst}", p.name);
    }
}

#[test]
fn builds_are_deterministic() {
    for name in ["sod", "rotor", "static-low-beta", "density-contrast-spacing"] {
        let q = info(name).unwrap().quick_resolution;
        let a = build(name, q).unwrap();
        let b = build(name, q).unwrap();
        assert_eq!(a.particles.gas.x, b.particles.gas.x, "{name}");
        assert_eq!(a.particles.gas.mass, b.particles.gas.mass, "{name}");
    }
}

#[test]
fn resolution_is_particles_per_unit_length() {
    for (name, res) in [("sedov", 32usize), ("noh", 16), ("alfven", 10), ("orszag-tang", 48), ("monopole", 12)] {
        let s = build(name, res).unwrap();
        let nd = s.particles.gas.len() as f64 / volume(&s);
        let ratio = nd.cbrt() / res as f64;
        assert!((ratio - 1.0).abs() < 0.06, "{name}: (N/V)^(1/3) / res = {ratio}");
    }
}

#[test]
fn unknown_name_lists_problems_with_hint() {
    let e = build("sedow", 8).unwrap_err();
    assert!(e.contains("did you mean 'sedov'"), "{e}");
    for p in PROBLEMS {
        assert!(e.contains(p.name), "{e}");
    }
    let e = build("orszag", 8).unwrap_err();
    assert!(e.contains("'orszag-tang'"), "{e}");
    let e = build("briowu", 8).unwrap_err();
    assert!(e.contains("'brio-wu'"), "{e}");
    assert!(build("Brio_Wu", 24).is_ok());
    assert!(build("sod", 1).is_err());
    assert_eq!(closest_name("rotr"), Some("rotor"));
    assert_eq!(closest_name(""), None);
}

#[test]
fn shock_tubes_have_documented_interfaces_and_states() {
    for name in ["sod", "brio-wu"] {
        let s = build(name, 24).unwrap();
        let g = &s.particles.gas;
        let (x0, x1) = TUBE_DENSE_REGION;
        assert_eq!((x0, x1), (TUBE_INTERFACE_MIRRORED, TUBE_INTERFACE));
        assert_eq!(s.domain.size[0], TUBE_LENGTH);
        let w = s.domain.size[1];
        assert_eq!(w, s.domain.size[2]);
        assert!((0.1..=0.5).contains(&w), "cross-section {w}");
        let dense = |x: &Vec3| x[0] >= x0 && x[0] < x1;
        let rho_dense = mass_where(&s, dense) / w / w;
        let rho_sparse = mass_where(&s, |x| !dense(x)) / w / w;
        assert!((rho_dense - 1.0).abs() < 1e-12 && (rho_sparse - 0.125).abs() < 1e-12, "{rho_dense} {rho_sparse}");
        // Equal masses; 8× the number density on the dense side.
        let m0 = g.mass[0];
        assert!(g.mass.iter().all(|&m| (m - m0).abs() < 1e-15 * m0));
        let nd = g.x.iter().filter(|x| dense(x)).count();
        assert_eq!(nd, 8 * (g.len() - nd));
        // Cross-section ≥ 4 sparse cells: ≥ 4 distinct sparse y layers per sublattice.
        let ys: HashSet<i64> = g.x.iter().filter(|x| !dense(x)).map(|x| (x[1] * 1e9).round() as i64).collect();
        assert!(ys.len() >= 8, "{} sparse y layers", ys.len());
        let gamma = s.gamma;
        for i in 0..g.len() {
            let (rho, p) = if dense(&g.x[i]) { (1.0, 1.0) } else { (0.125, 0.1) };
            assert!((g.u[i] - p / ((gamma - 1.0) * rho)).abs() < 1e-14);
            assert_eq!(g.v[i], Vec3::zeros());
        }
        if let Some(b) = &s.b_initial {
            assert_eq!(gamma, 2.0);
            for i in 0..g.len() {
                let by = if dense(&g.x[i]) { 1.0 } else { -1.0 };
                assert_eq!(b[i], Vec3::new(0.75, by, 0.0));
            }
        } else {
            assert_eq!(gamma, 5.0 / 3.0);
        }
        // No particle pair across the interfaces closer than 0.8 of the dense nearest-neighbour distance.
        let a_dense = 1.0 / tube_cells(24, None).0 as f64;
        let smin = min_periodic_spacing(&g.x, s.domain.size, a_dense);
        assert!(smin > 0.8 * crate::ics::LatticeKind::Bcc.nearest_neighbour(a_dense), "min spacing {smin}");
    }
}

#[test]
fn thin_shock_tubes_keep_the_states_and_shrink_the_section() {
    // A 4-cell section at resolution 96: same spacing along x and the same masses as the
    // default (10-cell) section, cost ∝ section area.
    let wide = sod_tube(96, None, Lattice::Bcc);
    let thin = build_with("sod", 96, &ProblemOptions { tube_width: Some(4), ..Default::default() }).unwrap();
    let (c_dense, k_default) = tube_cells(96, None);
    assert_eq!(k_default, 10);
    let w = 4.0 / (c_dense / 2) as f64;
    assert!((thin.domain.size.y - w).abs() < 1e-12 && (thin.domain.size.z - w).abs() < 1e-12, "{:?}", thin.domain.size);
    let ratio = wide.particles.gas.len() as f64 / thin.particles.gas.len() as f64;
    assert!((ratio - (10.0f64 / 4.0).powi(2)).abs() < 1e-9, "particle ratio {ratio}");
    assert_eq!(wide.particles.gas.mass[0], thin.particles.gas.mass[0]);
    // The mean density of each state is unchanged: dense 1, sparse 0.125.
    for s in [&wide, &thin] {
        let vol_dense = 1.0 * s.domain.size.y * s.domain.size.z;
        let m_dense = mass_where(s, |x| (TUBE_DENSE_REGION.0..TUBE_DENSE_REGION.1).contains(&x.x));
        assert!((m_dense / vol_dense - 1.0).abs() < 1e-12);
        let m_sparse = mass_where(s, |x| !(TUBE_DENSE_REGION.0..TUBE_DENSE_REGION.1).contains(&x.x));
        assert!((m_sparse / vol_dense - 0.125).abs() < 1e-12);
    }
    // Brio–Wu takes the same option; too thin a section and non-tube problems are errors
    // naming the key's fix.
    let bw = build_with("brio-wu", 48, &ProblemOptions { tube_width: Some(4), ..Default::default() }).unwrap();
    assert!((bw.domain.size.y - 4.0 / (tube_cells(48, None).0 / 2) as f64).abs() < 1e-12);
    let e = build_with("sod", 96, &ProblemOptions { tube_width: Some(3), ..Default::default() }).unwrap_err();
    assert!(e.contains("at least 4"), "{e}");
    let e = build_with("sedov", 16, &ProblemOptions { tube_width: Some(4), ..Default::default() }).unwrap_err();
    assert!(e.contains("only to the shock tubes") && e.contains("InitialConditions:tube_width"), "{e}");
}

#[test]
fn glass_shock_tubes_keep_the_states_with_exactly_eight_times_the_number_density() {
    // `tube_lattice: glass`: the sparse region is one periodic glass, the dense one the same
    // glass shrunk by 2 and tiled 2 x 2 x 2, so equal masses give exactly rho 1 / 0.125.
    let opts = ProblemOptions { tube_width: Some(4), tube_lattice: Lattice::Glass, ..Default::default() };
    let s = build_with("sod", 96, &opts).unwrap();
    let bcc = build_with("sod", 96, &ProblemOptions { tube_width: Some(4), ..Default::default() }).unwrap();
    assert_eq!(s.domain.size, bcc.domain.size, "same tube as the lattice version");
    let dense = |x: &Vec3| (TUBE_DENSE_REGION.0..TUBE_DENSE_REGION.1).contains(&x.x);
    let n_dense = s.particles.gas.x.iter().filter(|x| dense(x)).count();
    let n_sparse = s.particles.gas.len() - n_dense;
    assert_eq!(n_dense, 8 * n_sparse);
    // Within 3 % of the BCC particle count (the glass has a cubic cell count per unit length).
    let r = s.particles.gas.len() as f64 / bcc.particles.gas.len() as f64;
    assert!((r - 1.0).abs() < 0.03, "glass / bcc particle count {r}");
    let vol = s.domain.size.y * s.domain.size.z;
    assert!((mass_where(&s, dense) / vol - 1.0).abs() < 1e-12);
    assert!((mass_where(&s, |x| !dense(x)) / vol - 0.125).abs() < 1e-12);
    // Inside the box, no lattice left (positions are not on the BCC sites), no close pairs:
    // the dense glass's smallest separation is well above zero (relaxed, >= 0.5 mean spacing).
    for x in &s.particles.gas.x {
        assert!((0..3).all(|k| x[k] >= 0.0 && x[k] < s.domain.size[k]), "{x:?} outside {:?}", s.domain.size);
    }
    let a_mean = (vol / n_dense as f64).cbrt();
    let xd: Vec<Vec3> = s.particles.gas.x.iter().filter(|x| dense(x) && x.x > 0.6 && x.x < 1.4).cloned().collect();
    let smin = min_periodic_spacing(&xd, s.domain.size, a_mean);
    assert!(smin > 0.5 * a_mean, "min spacing {smin} vs mean {a_mean}");
    // Brio–Wu takes it too; other problems and bad names are errors naming the key.
    assert!(build_with("brio-wu", 48, &ProblemOptions { tube_width: Some(4), tube_lattice: Lattice::Glass, ..Default::default() }).is_ok());
    let e = build_with("sedov", 16, &ProblemOptions { tube_width: None, tube_lattice: Lattice::Glass, ..Default::default() }).unwrap_err();
    assert!(e.contains("InitialConditions:tube_lattice"), "{e}");
    let e = Lattice::parse("glas").unwrap_err();
    assert!(e.contains("bcc") && e.contains("glass"), "{e}");
}

/// `InitialConditions:lattice_jitter`: every particle of the Orszag–Tang slab moves by at most
/// j × spacing per axis (the bound is reached: the maximum over 3 N deviates lies within 1 % of
/// it), the per-axis RMS is that of a uniform deviate, j/√3 (±5 %: the 3 N = 6,084 samples of
/// the 2,028-particle slab give a relative standard error of 0.6 %), the state is set at the
/// moved positions exactly, the
/// build repeats bit for bit, and j = 0 is the lattice itself.
#[test]
fn lattice_jitter_moves_particles_within_the_amplitude_and_sets_the_state_there() {
    let res = 16;
    let lattice = orszag_tang(res);
    assert_eq!(orszag_tang_with(res, Layout::LATTICE).particles.gas.x, lattice.particles.gas.x);
    let j = 0.05;
    let opts = ProblemOptions { lattice_jitter: j, ..Default::default() };
    let moved = build_with("orszag-tang", res, &opts).unwrap();
    let again = build_with("orszag-tang", res, &opts).unwrap();
    assert_eq!(moved.particles.gas.x, again.particles.gas.x, "a jittered build must repeat");
    let (g0, g) = (&lattice.particles.gas, &moved.particles.gas);
    assert_eq!(g.len(), g0.len());
    assert_eq!(g.mass, g0.mass, "masses stay those of the lattice");
    let spacing = (volume(&lattice) / g0.len() as f64).cbrt();
    let bound = j * spacing;
    let (mut max, mut sum2) = (0.0f64, 0.0);
    let b0 = 1.0 / (4.0 * PI).sqrt();
    for i in 0..g.len() {
        let d = moved.domain.separation(&g.x[i], &g0.x[i]);
        for k in 0..3 {
            assert!(d[k].abs() <= bound * (1.0 + 1e-12), "particle {i} moved {} > {bound}", d[k]);
            assert!((0.0..moved.domain.size[k]).contains(&g.x[i][k]), "particle {i} left the box");
            max = max.max(d[k].abs());
            sum2 += d[k] * d[k];
        }
        let (x, y) = (g.x[i][0], g.x[i][1]);
        let v = Vec3::new(-(2.0 * PI * y).sin(), (2.0 * PI * x).sin(), 0.0);
        let b = Vec3::new(-(2.0 * PI * y).sin(), (4.0 * PI * x).sin(), 0.0) * b0;
        assert_eq!(g.v[i], v, "velocity of {i} not set at its moved position");
        assert_eq!(moved.b_initial.as_ref().unwrap()[i], b, "B of {i} not set at its moved position");
    }
    assert!(max > 0.99 * bound, "largest displacement {max} vs bound {bound}");
    let rms = (sum2 / (3 * g.len()) as f64).sqrt();
    assert!((rms / (bound / 3f64.sqrt()) - 1.0).abs() < 0.05, "rms {rms} vs {}", bound / 3f64.sqrt());
}

/// `lattice_jitter` outside [0, 0.5], not finite, or on a problem that is not built on the
/// uniform lattice is an error naming the key.
#[test]
fn lattice_jitter_is_checked() {
    for bad in [-0.01, 0.6, f64::NAN, f64::INFINITY] {
        let e = build_with("orszag-tang", 16, &ProblemOptions { lattice_jitter: bad, ..Default::default() }).unwrap_err();
        assert!(e.contains("lattice_jitter"), "{e}");
    }
    let e = build_with("sod", 48, &ProblemOptions { lattice_jitter: 0.01, ..Default::default() }).unwrap_err();
    assert!(e.contains("lattice_jitter") && e.contains("orszag-tang"), "{e}");
    assert!(build_with("sod", 48, &ProblemOptions::default()).is_ok());
    for name in JITTER_PROBLEMS {
        assert!(build_with(name, 16, &ProblemOptions { lattice_jitter: 0.01, ..Default::default() }).is_ok(), "{name}");
    }
}

/// `InitialConditions:lattice: glass` on the Orszag–Tang slab (res 16: 13 × 13 × 6 BCC cells,
/// 2,028 sites, give a 16 × 16 × 8 glass of 2,048). Checked: the count is the lattice's to the
/// rounding of the per-axis counts round(2^{1/3} cells_k) (within 5 %; 1 % here); the total
/// mass is ρ0 V to round-off (the mass follows the actual count); every particle is in the box;
/// the SPH density scatter is that of a relaxed glass (< 1 %; the stratified random start has
/// ≈ 13 %), so the relaxation ran; no two particles share an (x, y) column, which is what
/// makes the slab 3-D from the start (the BCC slab's 2,028 sites stand on 338 columns, which a
/// 2-D flow keeps aligned in double precision, docs/validation.md "Session 16"); v and B are the analytic
/// fields at each position exactly; and the build repeats bit for bit.
#[test]
fn uniform_glass_keeps_the_density_breaks_the_columns_and_sets_the_state_there() {
    let res = 16;
    let lattice = orszag_tang(res);
    let opts = ProblemOptions { lattice: Lattice::Glass, ..Default::default() };
    let glass = build_with("orszag-tang", res, &opts).unwrap();
    let again = build_with("orszag-tang", res, &opts).unwrap();
    assert_eq!(glass.particles.gas.x, again.particles.gas.x, "a glass build must repeat");
    assert_eq!(glass.domain.size, lattice.domain.size, "the glass fills the lattice's box");
    let (g0, g) = (&lattice.particles.gas, &glass.particles.gas);
    let ratio = g.len() as f64 / g0.len() as f64;
    assert!((ratio - 1.0).abs() < 0.05, "glass count {} vs lattice {}", g.len(), g0.len());
    let rho0 = 25.0 / (36.0 * PI);
    let m_tot: f64 = g.mass.iter().sum();
    assert!((m_tot / (rho0 * volume(&glass)) - 1.0).abs() < 1e-12, "total mass {m_tot}");
    let scatter = crate::ics::glass::density_scatter(&g.x, glass.domain.size, crate::ics::glass::GLASS_ETA);
    assert!(scatter < 0.01, "glass density scatter {scatter}");
    let mut columns = HashSet::new();
    let mut lattice_columns = HashSet::new();
    let b0 = 1.0 / (4.0 * PI).sqrt();
    for i in 0..g.len() {
        for k in 0..3 {
            assert!((0.0..glass.domain.size[k]).contains(&g.x[i][k]), "particle {i} outside the box");
        }
        columns.insert((g.x[i][0].to_bits(), g.x[i][1].to_bits()));
        let (x, y) = (g.x[i][0], g.x[i][1]);
        assert_eq!(g.v[i], Vec3::new(-(2.0 * PI * y).sin(), (2.0 * PI * x).sin(), 0.0), "velocity of {i}");
        let b = Vec3::new(-(2.0 * PI * y).sin(), (4.0 * PI * x).sin(), 0.0) * b0;
        assert_eq!(glass.b_initial.as_ref().unwrap()[i], b, "B of {i}");
    }
    for p in &g0.x {
        lattice_columns.insert((p[0].to_bits(), p[1].to_bits()));
    }
    assert_eq!(columns.len(), g.len(), "glass particles share (x, y) columns");
    assert_eq!(lattice_columns.len(), 338, "the BCC slab's columns");
}

/// `lattice: glass` on a problem without the uniform box, with `lattice_jitter`, or as an
/// unknown word is an error naming the key (and, for the shock tubes, the key they take).
#[test]
fn uniform_glass_is_checked() {
    let glass = ProblemOptions { lattice: Lattice::Glass, ..Default::default() };
    let e = build_with("brio-wu", 48, &glass).unwrap_err();
    assert!(e.contains("InitialConditions:lattice") && e.contains("tube_lattice"), "{e}");
    let e = build_with("rotor", 16, &glass).unwrap_err();
    assert!(e.contains("InitialConditions:lattice") && !e.contains("tube_lattice"), "{e}");
    let e = build_with("orszag-tang", 16, &ProblemOptions { lattice: Lattice::Glass, lattice_jitter: 0.01, ..Default::default() }).unwrap_err();
    assert!(e.contains("lattice_jitter") && e.contains("glass"), "{e}");
    assert_eq!(Lattice::parse(" Glass "), Ok(Lattice::Glass));
    assert_eq!(Lattice::parse("bcc"), Ok(Lattice::Bcc));
    let e = Lattice::parse("glas").unwrap_err();
    assert!(e.contains("bcc") && e.contains("glass"), "{e}");
    for name in JITTER_PROBLEMS {
        assert!(build_with(name, 16, &glass).is_ok(), "{name}");
    }
}

/// Every rejected option names its own `InitialConditions:` key (the CLI reports that key).
#[test]
fn option_errors_name_their_key() {
    let cases: [(&str, ProblemOptions, &str); 7] = [
        ("orszag-tang", ProblemOptions { tube_lattice: Lattice::Glass, ..Default::default() }, "tube_lattice"),
        ("orszag-tang", ProblemOptions { lattice_jitter: 0.7, ..Default::default() }, "lattice_jitter"),
        ("sod", ProblemOptions { lattice_jitter: 0.01, ..Default::default() }, "lattice_jitter"),
        ("brio-wu", ProblemOptions { lattice: Lattice::Glass, ..Default::default() }, "lattice"),
        ("orszag-tang", ProblemOptions { lattice: Lattice::Glass, lattice_jitter: 0.01, ..Default::default() }, "lattice_jitter"),
        ("orszag-tang", ProblemOptions { tube_width: Some(4), ..Default::default() }, "tube_width"),
        ("sod", ProblemOptions { tube_width: Some(TUBE_MIN_WIDTH_CELLS - 1), ..Default::default() }, "tube_width"),
    ];
    for (name, opts, key) in cases {
        let e = opts.check(name).unwrap_err();
        assert_eq!(e.key, key, "{name} {opts:?}: {e}");
        assert!(e.to_string().starts_with(&format!("InitialConditions:{key}: ")), "{e}");
    }
    assert!(ProblemOptions { tube_width: Some(4), tube_lattice: Lattice::Glass, ..Default::default() }.check("brio-wu").is_ok());
}

/// `try_build` keys every failure: the resolution, an unknown problem, and each option error
/// of `check` (the same error `check` gives); `build_with` carries the same message, and the
/// spellings `problem_key` folds together build the same scene.
#[test]
fn try_build_names_the_key_at_fault() {
    let d = ProblemOptions::default();
    let e = try_build("sod", 1, &d).err().unwrap();
    assert_eq!((e.key, e.reason.contains("at least 2")), ("resolution", true), "{e}");
    let e = try_build("orszag-tnag", 16, &d).err().unwrap();
    assert_eq!(e.key, "problem");
    assert!(e.reason.contains("did you mean 'orszag-tang'"), "{e}");
    // A tube option on a misspelt tube is still the name's fault; on a real box it is the option's.
    let bad = ProblemOptions { tube_width: Some(4), ..Default::default() };
    assert_eq!(try_build("brio-wo", 16, &bad).err().unwrap().key, "problem");
    let e = try_build("orszag-tang", 16, &bad).err().unwrap();
    assert_eq!(e, bad.check("orszag-tang").unwrap_err());
    assert_eq!(build_with("orszag-tang", 16, &bad).err().unwrap(), e.reason);
    assert_eq!(problem_key(" Orszag_Tang "), "orszag-tang");
    let a = try_build(" Orszag_Tang ", 8, &d).unwrap();
    let b = try_build("orszag-tang", 8, &d).unwrap();
    assert_eq!(a.particles.gas.x, b.particles.gas.x);
    #[allow(deprecated)]
    let old: TubeLattice = Lattice::Glass;
    assert_eq!(old, Lattice::Glass);
}

#[test]
fn sedov_energy_is_deposited_at_the_centre() {
    let s = sedov(16);
    let g = &s.particles.gas;
    let u0 = SEDOV_P / ((s.gamma - 1.0) * SEDOV_RHO);
    let e_th: f64 = g.mass.iter().zip(&g.u).map(|(m, u)| m * u).sum();
    let m_tot: f64 = g.mass.iter().sum();
    assert!((e_th - SEDOV_ENERGY - u0 * m_tot).abs() < 1e-12, "E_th = {e_th}");
    let hot: Vec<usize> = (0..g.len()).filter(|&i| g.u[i] > 2.0 * u0).collect();
    assert!(hot.len() >= 20 && hot.len() <= 120, "{} heated particles", hot.len());
    let c = Vec3::from(SEDOV_CENTRE);
    let rmax = hot.iter().map(|&i| (g.x[i] - c).norm()).fold(0.0, f64::max);
    assert!(rmax < CubicSpline::GAMMA[2] * g.h[0] + 1e-12);
    // Energy-weighted centre of the deposit is the box centre.
    let mut xc = Vec3::zeros();
    for &i in &hot {
        xc += (g.x[i] - c) * (g.mass[i] * (g.u[i] - u0));
    }
    assert!(xc.norm() < 1e-12, "{xc:?}");
    // Shock radius at t_end well inside the box.
    let r_shock = 1.15167 * (SEDOV_ENERGY * s.t_end.powi(2) / SEDOV_RHO).powf(0.2);
    assert!(r_shock < 0.4, "{r_shock}");
}

#[test]
fn noh_velocity_field() {
    let s = noh(10);
    let g = &s.particles.gas;
    let c = Vec3::from(NOH_CENTRE);
    assert_eq!(s.domain.size, Vec3::new(NOH_BOX, NOH_BOX, NOH_BOX));
    for i in 0..g.len() {
        let d = g.x[i] - c;
        assert!((g.v[i].norm() - 1.0).abs() < 1e-12);
        assert!((g.v[i] + d / d.norm()).norm() < 1e-12);
    }
    assert!(NOH_CLEAN_RADIUS + s.t_end <= 0.5 * NOH_BOX + 1e-12);
    assert!(s.t_end / 3.0 < NOH_CLEAN_RADIUS);
}

#[test]
fn gresho_profile_is_in_equilibrium() {
    // Continuity and radial force balance dP/dr = v²/r.
    for r0 in [0.2, 0.4] {
        let (va, pa) = gresho_profile(r0 - 1e-12);
        let (vb, pb) = gresho_profile(r0 + 1e-12);
        assert!((va - vb).abs() < 1e-9 && (pa - pb).abs() < 1e-9);
    }
    for &r in &[0.05, 0.15, 0.25, 0.35, 0.45] {
        let d = 1e-6;
        let dp = (gresho_profile(r + d).1 - gresho_profile(r - d).1) / (2.0 * d);
        let v = gresho_profile(r).0;
        assert!((dp - v * v / r).abs() < 1e-6, "r={r}: {dp} vs {}", v * v / r);
    }
    assert!((gresho_profile(0.0).1 - GRESHO_P0).abs() < 1e-15);
    let s = gresho(24);
    let g = &s.particles.gas;
    let vmax = g.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
    assert!(vmax <= 1.0 + 1e-12 && vmax > 0.9);
    assert!(g.v.iter().all(|v| v[2] == 0.0));
    // Slab thin but several kernel supports thick.
    let hmax = g.h.iter().cloned().fold(0.0, f64::max);
    assert!(s.domain.size[2] > 2.5 * CubicSpline::GAMMA[2] * hmax && s.domain.size[2] < 0.5);
}

#[test]
fn alfven_wave_is_exact_and_periodic() {
    let (k, e2, e3) = alfven_frame();
    assert!((k.norm() - 1.0).abs() < 1e-15 && k.dot(&e2).abs() < 1e-15 && k.dot(&e3).abs() < 1e-15);
    assert!(e2.dot(&e3).abs() < 1e-15 && (e2.norm() - 1.0).abs() < 1e-15 && (e3.norm() - 1.0).abs() < 1e-15);
    // k·L_i = integer × 2π/λ along each axis.
    for (i, l) in ALFVEN_BOX.iter().enumerate() {
        let kl = k[i] * l / ALFVEN_WAVELENGTH;
        assert!((kl - kl.round()).abs() < 1e-12 && kl.round() >= 1.0, "axis {i}: {kl}");
    }
    let s = alfven(8);
    let g = &s.particles.gas;
    let b = s.b_initial.as_ref().unwrap();
    assert_eq!(s.domain.size, Vec3::from(ALFVEN_BOX));
    assert!((s.t_end - 1.0).abs() < 1e-15);
    for i in 0..g.len() {
        assert!((b[i].norm() - (1.0f64 + 0.01).sqrt()).abs() < 1e-12);
        assert!((b[i].dot(&k) - 1.0).abs() < 1e-12);
        assert!((g.v[i] - (b[i] - k)).norm() < 1e-12);
        // Periodic images carry the same state; one period later the state repeats.
        for ax in 0..3 {
            let mut y = g.x[i];
            y[ax] += ALFVEN_BOX[ax];
            let (v2, b2) = alfven_state(&y, 0.0);
            assert!((v2 - g.v[i]).norm() < 1e-12 && (b2 - b[i]).norm() < 1e-12);
        }
        let (v3, _) = alfven_state(&g.x[i], s.t_end);
        assert!((v3 - g.v[i]).norm() < 1e-12);
    }
}

#[test]
fn orszag_tang_energies() {
    let s = orszag_tang(24);
    let g = &s.particles.gas;
    let b = s.b_initial.as_ref().unwrap();
    let area = s.domain.size[0] * s.domain.size[1];
    let lz = s.domain.size[2];
    let rho0 = 25.0 / (36.0 * PI);
    let e_kin: f64 = (0..g.len()).map(|i| 0.5 * g.mass[i] * g.v[i].norm_squared()).sum::<f64>() / (area * lz);
    let e_mag: f64 = (0..g.len()).map(|i| 0.5 * g.mass[i] / g.rho[i] * b[i].norm_squared()).sum::<f64>() / (area * lz);
    let e_th: f64 = (0..g.len()).map(|i| g.mass[i] * g.u[i]).sum::<f64>() / (area * lz);
    // Lattice sums of sin² over whole periods are exact.
    assert!((e_kin - rho0 / 2.0).abs() < 1e-10, "{e_kin}");
    assert!((e_mag - 1.0 / (8.0 * PI)).abs() < 1e-10, "{e_mag}");
    assert!((e_th - 5.0 / (12.0 * PI) / (2.0 / 3.0)).abs() < 1e-10, "{e_th}");
    // Lz ≈ 0.25 (within half a cell), but never thinner than 6 BCC cells at low resolution.
    let (cells, size) = slab(24, SLAB_THICKNESS);
    assert_eq!(size[2], lz);
    assert_eq!(cells[2], 6);
    let (cells, size) = slab(64, SLAB_THICKNESS);
    assert!((size[2] - SLAB_THICKNESS).abs() <= 0.5 / cells[0] as f64 + 1e-12 && cells[2] > 6);
}

#[test]
fn blast_and_rotor_regions() {
    let s = mhd_blast(24);
    let g = &s.particles.gas;
    let inside = |x: &Vec3| ((x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2)).sqrt() < 0.1;
    for i in 0..g.len() {
        let p = (s.gamma - 1.0) * g.rho[i] * g.u[i];
        let want = if inside(&g.x[i]) { 10.0 } else { 0.1 };
        assert!((p / want - 1.0).abs() < 1e-12);
    }
    let b = s.b_initial.as_ref().unwrap();
    let beta_out = 2.0 * 0.1 / b[0].norm_squared();
    assert!((beta_out - 0.2).abs() < 1e-12);

    let s = rotor(48);
    let g = &s.particles.gas;
    let lz = s.domain.size[2];
    let disc = PI * ROTOR_RADIUS * ROTOR_RADIUS * lz;
    let rho_in = mass_where(&s, inside) / disc;
    let rho_out = mass_where(&s, |x| !inside(x)) / (lz - disc);
    eprintln!("rotor: disc <rho> = {rho_in:.4}, ambient <rho> = {rho_out:.5}");
    assert!((rho_in / ROTOR_RHO_IN - 1.0).abs() < 0.06, "disc density {rho_in}");
    assert!((rho_out / ROTOR_RHO_OUT - 1.0).abs() < 0.01, "ambient density {rho_out}");
    let (mmin, mmax) = g.mass.iter().fold((f64::MAX, 0.0f64), |(a, b), &m| (a.min(m), b.max(m)));
    assert!(mmax / mmin < 1.1, "masses {mmin} .. {mmax}");
    for i in 0..g.len() {
        if inside(&g.x[i]) {
            let r = ((g.x[i][0] - 0.5).powi(2) + (g.x[i][1] - 0.5).powi(2)).sqrt();
            assert!((g.v[i].norm() - ROTOR_V0 * r / ROTOR_RADIUS).abs() < 1e-12);
            assert_eq!(g.rho[i], ROTOR_RHO_IN);
        } else {
            assert_eq!(g.v[i], Vec3::zeros());
        }
    }
    let smin = min_periodic_spacing(&g.x, s.domain.size, 0.05);
    eprintln!("rotor: min pair separation {smin:.3e} (disc spacing {:.3e})", 1.0 / 48.0);
    assert!(smin > 0.05 / 48.0);
}

#[test]
fn monopole_fields() {
    let s = monopole(8);
    let b = s.b_initial.as_ref().unwrap();
    let g = &s.particles.gas;
    let b0 = 1.0 / (4.0 * PI).sqrt();
    let mut n_blob = 0;
    for i in 0..g.len() {
        assert!((b[i][2] - b0).abs() < 1e-15 && b[i][1] == 0.0);
        assert!(b[i][0] >= 0.0 && b[i][0] <= b0 + 1e-15);
        assert_eq!(g.v[i], Vec3::new(1.0, 1.0, 0.0));
        let r = ((g.x[i][0] - 0.5).powi(2) + (g.x[i][1] - 0.5).powi(2)).sqrt();
        if r < MONOPOLE_R0 {
            n_blob += 1;
        } else {
            assert_eq!(b[i][0], 0.0);
        }
    }
    assert!(n_blob > 50);
    let p = (s.gamma - 1.0) * g.rho[0] * g.u[0];
    assert!((p - 6.0).abs() < 1e-12);
}

#[test]
fn thesis_monopole_divergence_matches_eq_4_13() {
    // Central-difference divergence of the analytic field vs eq. 4.13.
    let c = Vec3::from(THESIS_MONOPOLE_CENTRE);
    for &(r, dir) in &[(0.05, [1.0, 0.0, 0.0]), (0.12, [0.6, 0.0, 0.8]), (0.2, [0.0, 1.0, 0.0]), (0.3, [1.0, 0.0, 0.0])] {
        let x = c + Vec3::from(dir) * r;
        let d = 1e-6;
        let mut div = 0.0;
        for k in 0..3 {
            let mut e = Vec3::zeros();
            e[k] = d;
            div += (thesis_monopole_field(&(x + e)).0[k] - thesis_monopole_field(&(x - e)).0[k]) / (2.0 * d);
        }
        let want = thesis_monopole_field(&x).1;
        assert!((div - want).abs() < 1e-5 * (1.0 + want.abs()), "r={r}: {div} vs {want}");
    }
    // Continuous at r_s.
    let xs = c + Vec3::new(THESIS_MONOPOLE_RS * (1.0 + 1e-12), 0.0, 0.0);
    assert!((thesis_monopole_field(&xs).0 - Vec3::new(0.0, 0.0, THESIS_MONOPOLE_BB)).norm() < 1e-9);
    let s = thesis_monopole(15);
    assert_eq!(s.particles.gas.len(), 16 * 16 * 16);
    assert_eq!(s.t_end, 0.0);
    let b = s.b_initial.as_ref().unwrap();
    let rmin = s.particles.gas.x.iter().map(|x| (x - c).norm()).fold(f64::MAX, f64::min);
    assert!((rmin - 3f64.sqrt() / 32.0).abs() < 1e-12);
    assert!(b.iter().all(|v| v.iter().all(|c| c.is_finite())));
}

#[test]
fn density_contrast_by_mass_and_by_spacing() {
    let left = |x: &Vec3| x[0] < CONTRAST_INTERFACE;
    for &ratio in &[1.0, 1.1, 2.0, 10.0] {
        let s = density_contrast(ratio, true, 16);
        let g = &s.particles.gas;
        assert_eq!(g.len(), 16 * 16 * 16);
        let rl = mass_where(&s, left) / 0.5;
        let rr = mass_where(&s, |x| !left(x)) / 0.5;
        assert!((rl - 1.0).abs() < 1e-12 && (rl / rr - ratio).abs() < 1e-12, "{rl} {rr}");
        // Same lattice on both sides: the spacing is uniform.
        assert!((min_periodic_spacing(&g.x, s.domain.size, 0.1) - 1.0 / 16.0).abs() < 1e-12);
        for i in 0..g.len() {
            let p = (s.gamma - 1.0) * g.rho[i] * g.u[i];
            assert!((p - CONTRAST_P).abs() < 1e-12);
        }
        assert!(s.b_initial.as_ref().unwrap().iter().all(|b| *b == Vec3::from(CONTRAST_B)));
    }
    for &ratio in &[1.0, 2.0, 8.0] {
        let s = density_contrast(ratio, false, 16);
        let g = &s.particles.gas;
        let m0 = g.mass[0];
        assert!(g.mass.iter().all(|&m| m == m0));
        let rl = mass_where(&s, left) / 0.5;
        let rr = mass_where(&s, |x| !left(x)) / 0.5;
        assert!((rl - 1.0).abs() < 1e-12);
        assert!((rl / rr / ratio - 1.0).abs() < 0.05, "ratio {ratio}: got {}", rl / rr);
        assert!(s.name.contains(&format!("{:.6}", rl / rr)), "{}", s.name);
        // Intended per-particle densities agree with the lattice's.
        assert!(g.rho.iter().zip(&g.x).all(|(r, x)| (*r - if left(x) { rl } else { rr }).abs() < 1e-12));
    }
    // Ratio 1 by spacing reduces to the uniform lattice.
    let a = density_contrast(1.0, false, 16);
    let b = density_contrast(1.0, true, 16);
    assert_eq!(a.particles.gas.x, b.particles.gas.x);
}

#[test]
fn static_low_beta_parameters() {
    let s = static_low_beta(12);
    let g = &s.particles.gas;
    let b = s.b_initial.as_ref().unwrap();
    for i in 0..g.len() {
        let p = (s.gamma - 1.0) * g.rho[i] * g.u[i];
        let beta = 2.0 * s.mu_0 * p / b[i].norm_squared();
        assert!((beta / LOW_BETA - 1.0).abs() < 1e-12);
        assert_eq!(g.v[i], Vec3::zeros());
    }
    let v_a = b[0].norm() / g.rho[0].sqrt();
    assert!((s.t_end - 10.0 * s.domain.size[0] / v_a).abs() < 1e-12);
    let scatter = crate::ics::density_scatter(&g.x, s.domain.size, crate::ics::GLASS_ETA);
    assert!(scatter < 0.01, "glass scatter {scatter}");
}

/// The vector potentials the MHD scenes carry for the vector-potential scheme: ∇×A (central
/// differences of the analytic A, step 1e-5: error ~1e-10 of |B|) equals the scene's B minus its
/// mean (the uniform B∥ of the Alfvén wave), and `gas.mhd.a_vec` holds A at the particles.
#[test]
fn vector_potentials_curl_to_the_scene_field() {
    use crate::problems::mhd::{alfven_vector_potential, current_loop_potential, orszag_tang_vector_potential};
    let curl = |f: &dyn Fn(&Vec3) -> Vec3, x: &Vec3| {
        let e = 1e-5;
        let d = |k: usize| {
            let mut dx = Vec3::zeros();
            dx[k] = e;
            (f(&(x + dx)) - f(&(x - dx))) / (2.0 * e)
        };
        let (dx, dy, dz) = (d(0), d(1), d(2));
        Vec3::new(dy[2] - dz[1], dz[0] - dx[2], dx[1] - dy[0])
    };
    for name in ["alfven", "orszag-tang", "current-loop"] {
        let s = build(name, info(name).unwrap().quick_resolution).unwrap();
        let g = &s.particles.gas;
        let m = g.mhd.as_ref().unwrap();
        let b = s.b_initial.as_ref().unwrap();
        assert_eq!(m.a_vec.len(), g.len(), "{name}");
        let domain = s.domain;
        let a: Box<dyn Fn(&Vec3) -> Vec3> = match name {
            "alfven" => Box::new(|x: &Vec3| alfven_vector_potential(x, 0.0)),
            "orszag-tang" => Box::new(|x: &Vec3| orszag_tang_vector_potential(x)),
            _ => Box::new(move |x: &Vec3| current_loop_potential(&domain, x, 0.0)),
        };
        let mean = if name == "alfven" { crate::problems::mhd::alfven_frame().0 * crate::problems::mhd::ALFVEN_B_PAR } else { Vec3::zeros() };
        let bmax = b.iter().map(|v| v.amax()).fold(0.0, f64::max);
        let (mut worst, mut checked) = (0.0f64, 0);
        for i in 0..g.len() {
            assert!((m.a_vec[i] - a(&g.x[i])).amax() == 0.0, "{name}: a_vec[{i}]");
            // The loop's A has kinks at r = R and r = 0: skip particles within 1e-4 of them.
            if name == "current-loop" {
                let (cx, cy) = crate::problems::mhd::current_loop_centre(0.0);
                let r = ((g.x[i][0] - cx).powi(2) + (g.x[i][1] - cy).powi(2)).sqrt();
                if (r - crate::problems::mhd::CURRENT_LOOP_RADIUS).abs() < 1e-4 || r < 1e-4 {
                    continue;
                }
            }
            worst = worst.max((curl(&*a, &g.x[i]) + mean - b[i]).amax() / bmax);
            checked += 1;
        }
        eprintln!("{name}: max |curl A + <B> - B|/max|B| = {worst:.2e} over {checked} particles");
        assert!(worst < 1e-6 && checked > g.len() / 2, "{name}: {worst}");
    }
}
