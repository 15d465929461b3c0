use super::*;

fn model() -> EagleThermalFeedback {
    EagleThermalFeedback::new(EagleFeedbackParams::default(), 0.755)
}

fn star(z: f64, n_birth: f64) -> StarState {
    let x_h = 0.752;
    StarState { birth_mass: 1e6 * cgs::SOLAR_MASS, metallicity: z, birth_density: n_birth * cgs::PROTON_MASS / x_h, x_h }
}

/// A deterministic pseudo-random partition of [0, t_end] (plus a final bin to "∞").
fn partition(seed: u64, n: usize, t_end: f64) -> Vec<f64> {
    let mut k = seed;
    let mut w: Vec<f64> = (0..n)
        .map(|_| {
            k = k.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            1e-3 + (k >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect();
    w.sort_by(|a, b| a.total_cmp(b));
    let mut edges = vec![0.0];
    let s: f64 = w.iter().sum();
    let mut acc = 0.0;
    for x in w.iter().rev() {
        acc += x;
        // Log-ish spacing: many small early bins.
        edges.push(t_end * (acc / s).powi(3));
    }
    edges.push(1e3 * t_end);
    edges
}

/// IMF normalisation and the SNII number: ∫ m φ = 1 by construction (checked with an
/// independent trapezoid in ln m at 2e5 points, 1e-6), and N_SN(6–100 M⊙) = 1.736e-2 per M⊙,
/// the value Dalla Vecchia & Schaye (2012) quote for this IMF and mass range (1 % bound: the
/// IMF parameters are given to 2–3 digits).
#[test]
fn imf_and_snii_number() {
    let f = model();
    let trap = |g: &dyn Fn(f64) -> f64, a: f64, b: f64| {
        let n = 200_000;
        let (la, lb) = (f64::ln(a), f64::ln(b));
        let h = (lb - la) / n as f64;
        (0..=n).map(|i| {
            let m = (la + i as f64 * h).exp();
            let w = if i == 0 || i == n { 0.5 } else { 1.0 };
            w * g(m) * m
        }).sum::<f64>() * h
    };
    let phi = |m: f64| f.imf_norm * chabrier_unnormalised(m);
    let mass = trap(&|m| m * phi(m), 0.1, 100.0);
    assert!((mass - 1.0).abs() < 1e-6, "∫mφ = {mass}");
    let n = trap(&phi, 6.0, 100.0);
    assert!((f.n_snii_per_msun / n - 1.0).abs() < 1e-6);
    eprintln!("N_SNII(6–100 M⊙) = {:.5e} per M⊙", f.n_snii_per_msun);
    assert!((f.n_snii_per_msun / 1.736e-2 - 1.0).abs() < 0.01, "{}", f.n_snii_per_msun);
    // Continuity of the IMF at 1 M⊙.
    assert!((chabrier_unnormalised(1.0 - 1e-12) / chabrier_unnormalised(1.0 + 1e-12) - 1.0).abs() < 1e-9);
}

/// SNII energy summed over arbitrary age partitions of 0 → ∞ equals f_E E_SN N_SN m_*/M⊙
/// exactly (a single release; the sum of one non-zero term), for both delay modes; with the
/// continuous release the bins telescope, so the sum agrees to round-off (1e-12).
#[test]
fn energy_over_any_partition_is_the_total() {
    for sampled in [0u8, 1] {
        let f = EagleThermalFeedback::new(EagleFeedbackParams { snii_sampled_delay: sampled, ..Default::default() }, 0.755);
        for (seed, s) in [(1u64, star(0.0127, 0.1)), (2, star(1e-4, 50.0)), (3, star(0.0, 1.0))] {
            let total = f.energy_fraction(&s) * 1e51 * f.n_snii_per_msun * 1e6;
            for n in [1usize, 7, 100, 3000] {
                let e = partition(seed + n as u64, n, 14.0 * GYR);
                let sum: f64 = e.windows(2).map(|w| f.energy(&s, w[0], w[1])).sum();
                assert!((sum / total - 1.0).abs() < 1e-12, "sampled={sampled} n={n}: {sum:e} vs {total:e}");
            }
        }
    }
    // The single event happens in the bin containing 30 Myr.
    let f = model();
    let s = star(0.01, 1.0);
    assert_eq!(f.energy(&s, 0.0, 0.029 * GYR), 0.0);
    assert!(f.energy(&s, 0.029 * GYR, 0.030 * GYR) > 0.0);
    assert_eq!(f.energy(&s, 0.030 * GYR, 0.031 * GYR), 0.0);
}

/// f_E limits and the EAGLE reference point: Z = Z₀ and n = n₀ give the mid value; low Z /
/// high density → f_max, high Z / low density → f_min.
#[test]
fn energy_fraction_and_delta_u() {
    let f = model();
    let p = &f.params;
    let mid = f.energy_fraction(&StarState {
        birth_mass: 1.0,
        metallicity: p.f_z0,
        birth_density: p.f_n0 * cgs::PROTON_MASS / 0.752,
        x_h: 0.752,
    });
    assert!((mid - 0.5 * (p.f_min + p.f_max)).abs() < 1e-12, "{mid}");
    assert!((f.energy_fraction(&star(0.0, 1.0)) - 3.0).abs() < 1e-12);
    assert!(f.energy_fraction(&star(1.0, 1e-6)) < 0.3 + 1e-3);
    assert!(f.energy_fraction(&star(1e-8, 1e6)) > 3.0 - 1e-3);
    // Δu for ΔT = 10^7.5 K, μ_ion = 4/(8 − 5·0.245) = 0.5904 → 6.6e15 erg/g.
    let du = f.heating_delta_u().unwrap();
    let want = cgs::BOLTZMANN_K * 3.16228e7 / (4.0 / (8.0 - 5.0 * 0.245) * (2.0 / 3.0) * cgs::PROTON_MASS);
    assert!((du / want - 1.0).abs() < 1e-12);
    assert!((6.0e15..7.0e15).contains(&du), "{du}");
}

/// Lifetimes: the fit gives ~10 Gyr at 1 M⊙, ~40 Myr at 8 M⊙, ~3 Myr at 100 M⊙ (solar Z), and
/// the inversion round-trips to 1e-10.
#[test]
fn lifetimes() {
    let z = 0.02;
    assert!((8.0..11.0).contains(&(lifetime(1.0, z) / GYR)));
    assert!((0.03..0.05).contains(&(lifetime(8.0, z) / GYR)));
    assert!((0.002..0.005).contains(&(lifetime(100.0, z) / GYR)));
    for &z in &[1e-4, 0.004, 0.02, 0.05] {
        for &m in &[0.8, 1.0, 3.0, 8.0, 40.0, 99.0] {
            let t = lifetime(m, z);
            assert!((dying_mass(t, z, 0.1, 100.0) / m - 1.0).abs() < 1e-10, "m={m} Z={z}");
        }
    }
    assert_eq!(dying_mass(0.0, 0.02, 0.1, 100.0), 100.0);
    // The fit's lifetime of a 0.1 M⊙ star is ~1.7e14 yr.
    assert_eq!(dying_mass(1e7 * GYR, 0.02, 0.1, 100.0), 0.1);
    assert!((0.2..0.4).contains(&dying_mass(1e3 * GYR, 0.02, 0.1, 100.0)));
}

/// Mass return: cumulative returned mass is monotone in age, metals ≤ mass in every bin, the
/// total over a Hubble time (13.8 Gyr) equals the independently integrated IMF-weighted
/// ejecta m − m_rem of the stars that have died plus the SNIa ejecta (trapezoid at 2e5 points
/// vs the 4000-node cumulative table: 1e-5), and lies in 0.3–0.5 of m_* (Chabrier IMF:
/// ≈ 0.4–0.5 depending on the remnant masses; 0.47 here); summing over arbitrary partitions
/// telescopes (1e-12).
#[test]
fn mass_return_monotone_bounded_and_consistent() {
    let f = model();
    let t_h = 13.8 * GYR;
    for &z in &[1e-4, 0.0127, 0.03] {
        let s = star(z, 1.0);
        let m_star = s.birth_mass;
        let edges = partition(11, 400, t_h);
        let mut cum = 0.0;
        let mut cum_z = 0.0;
        for w in edges.windows(2).take(edges.len() - 2) {
            let (dm, dz) = f.mass_return(&s, w[0], w[1]);
            assert!(dm >= 0.0 && dz >= 0.0 && dz <= dm * (1.0 + 1e-12), "bin {:?}: {dm} {dz}", w);
            cum += dm;
            cum_z += dz;
        }
        let (tot, tot_z) = f.mass_return(&s, 0.0, t_h);
        assert!((cum / tot - 1.0).abs() < 1e-12 && (cum_z / tot_z - 1.0).abs() < 1e-9, "{cum} {tot}");
        // Independent integral.
        let m_dead = dying_mass(t_h, z, 0.1, 100.0);
        let n = 200_000;
        let (la, lb) = (m_dead.ln(), 100f64.ln());
        let h = (lb - la) / n as f64;
        let mut ej = 0.0;
        for i in 0..=n {
            let m = (la + i as f64 * h).exp();
            let w = if i == 0 || i == n { 0.5 } else { 1.0 };
            ej += w * f.ejecta_msun(m) * f.imf_norm * chabrier_unnormalised(m) * m;
        }
        ej *= h;
        let snia = f.snia_number_per_msun(0.0, t_h) * SNIA_EJECTA_MSUN;
        let want = (ej + snia) * m_star;
        eprintln!(
            "Z={z}: returned mass fraction over 13.8 Gyr {:.4} (SNIa {:.4}), metal mass {:.4} (new {:.4}), dying mass {:.3} M⊙",
            tot / m_star,
            snia,
            tot_z / m_star,
            tot_z / m_star - z * (tot / m_star - snia),
            m_dead
        );
        assert!((tot / want - 1.0).abs() < 1e-5, "{tot} vs {want}");
        assert!((0.3..0.5).contains(&(tot / m_star)), "{}", tot / m_star);
        assert!(tot_z < tot && tot_z > z * tot);
        // New metals per M⊙ formed: EAGLE-like 0.015–0.04.
        let y = tot_z / m_star - z * (tot / m_star - snia);
        assert!((0.015..0.04).contains(&y), "metal yield {y}");
    }
    // Nothing before the most massive stars die; SNIa only after their delay.
    let s = star(0.0127, 1.0);
    assert_eq!(f.mass_return(&s, 0.0, 1e-3 * GYR), (0.0, 0.0));
    assert_eq!(f.deterministic_energy(&s, 0.0, 0.039 * GYR), 0.0);
    // SNIa energy over the DTD horizon: ν E m_*/M⊙.
    let e = f.deterministic_energy(&s, 0.0, 13.6 * GYR);
    assert!((e / (0.0012 * 1e51 * 1e6) - 1.0).abs() < 1e-12);
}

#[test]
fn config_keys_and_errors() {
    use crate::test_support::config_with;
    let cfg = config_with(
        "EAGLEFeedback: { SNII_delta_T_K: 1.0e7, filename: ./yieldtables/, SNII_yield_factor_Iron: 0.5, stellar_evolution_sampling_rate: 10 }",
    );
    let f = build(&ModelContext { config: &cfg }).unwrap();
    assert_eq!(f.name(), "eagle-thermal");
    let cfg = config_with("EAGLEFeedback: { SNII_feedback_model: Isotropic }");
    let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
    assert!(e.contains("EAGLEFeedback:SNII_feedback_model"), "{e}");
    let cfg = config_with("EAGLEFeedback: { SNII_delta_T: 1.0e7 }");
    let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
    assert!(e.contains("EAGLEFeedback:SNII_delta_T") && e.contains("SNII_delta_T_K"), "{e}");
    let cfg = config_with("EAGLEFeedback: { SNII_energy_fraction_max: 0.1 }");
    let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
    assert!(e.contains("EAGLEFeedback:SNII_energy_fraction_max"), "{e}");
}
