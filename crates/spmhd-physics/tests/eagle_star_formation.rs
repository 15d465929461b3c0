//! EAGLE star formation through the engine (issue 6): a uniform periodic box of star-forming
//! gas recovers the input Kennicutt–Schmidt law.
//!
//! The model is the real `spmhd_subgrid` EAGLE pressure law (Schaye & Dalla Vecchia 2008,
//! hereafter SD08) with its EAGLE defaults (`EAGLEStarFormation:` and `EAGLEEntropyFloor:`
//! sections absent): for a self-gravitating disc in vertical hydrostatic equilibrium the
//! Kennicutt–Schmidt law Σ̇_* = A (Σ_g/1 M⊙ pc⁻²)^n (SD08 eq. 1) with Σ_g = √(γ f_g P/G)
//! (SD08 eq. 7) becomes the per-particle rate (SD08 eq. 12)
//!
//!   ṁ_* = m A (1 M⊙ pc⁻²)^{−n} (γ f_g P/G)^{(n−1)/2},
//!
//! A = 1.515e-4 M⊙ kpc⁻² yr⁻¹, n = 1.4, f_g = 1, γ = 5/3. Each step the engine turns a
//! star-forming particle into a star with probability p = min(1, ṁ_* Δt/m) (SD08 eq. 21), so
//! the expected number of conversions is Σ_steps Σ_particles p, and its variance
//! Σ p(1 − p) (independent Bernoulli draws).
//!
//! Set-up: 24³ particles, n_H = 10 cm⁻³, solar-like metallicity Z = 0.014 (Zdep threshold
//! 0.1 (Z/0.002)^{−0.64} = 0.029 cm⁻³, 340× below the gas), on the Jeans floor
//! (T = 8000 K (n_H/0.1)^{1/3} = 3.7e4 K), so the gas is star forming (u < 10^{0.3} u_floor)
//! and P is the floor pressure. The consumption time m/ṁ_* is 0.83 Gyr; the run lasts 0.43 of
//! it in 32 fixed steps, so ~35 % of the gas turns into stars. No cooling or feedback, no
//! gravity; hydro is on but the box is static except for the holes left by converted
//! particles. The box side (96 kpc, spacing 4 kpc) only sets the sound-crossing time: with it the
//! CFL step exceeds the fixed step (asserted). The gas flows into the holes (up to ~½ spacing),
//! which does not change the survivors' mean density.
//!
//! Converted particles lower the SPH density of their neighbours, so the rate of the survivors
//! falls: with no cooling u stays at its initial value, P = (γ−1) ρ u ∝ ρ, ṁ_*/m ∝ ρ^{0.2}.
//! Two expectations are computed from the input law:
//! * per step, from each surviving particle's own ρ and u (what the engine's per-step
//!   product implements): E = Σ_k N_k ⟨p⟩_k, N_k the gas particles before step k's draws;
//! * in closed form, mean field: the survivors' mean density is S ρ₀ (S the surviving
//!   fraction), so S_{k+1} = S_k (1 − p₀ S_k^{0.2}) with p₀ the initial probability.
//!   (The self-contribution m W(0) to ρ is not removed, which raises ρ by ~(1−S) 4 % and the
//!   rate by < 0.5 %; ⟨ρ^{0.2}⟩ < ⟨ρ⟩^{0.2} by ~0.1 var(ρ)/ρ² ≲ 0.3 %.)
//! Gate: the stellar mass formed within 10 % of both (the tolerance). The binomial σ
//! of the conversions is 1.5 % of their number (~4700; asserted < 2 %, so 10 % is ≥ 4σ and the test
//! can fail: a 10 % error in A, n, f_g or γ^{(n−1)/2}, or a missed factor of Δt, is caught), and
//! the count must also lie within 4σ of the per-step expectation.

mod eagle_common;

use eagle_common::*;
use spmhd_core::kernel::CubicSpline;
use spmhd_core::units::cgs;
use spmhd_physics::engine::Engine;
use spmhd_physics::mhd::NoMhd;
use spmhd_physics::stats::totals;
use spmhd_subgrid::entropy_floor::{EagleEntropyFloor, EagleEntropyFloorParams};
use spmhd_subgrid::none::{NoCooling, NoFeedback};
use spmhd_subgrid::star_formation::eagle::{EagleStarFormation, EagleStarFormationParams};

const N_SIDE: usize = 24;
const BOX: f64 = 96.0;
const N_H: f64 = 10.0;
const Z: f64 = 0.014;
const STEPS: usize = 32;

/// The input law, written from its parameters (not from the model's code): ṁ_*/m [s⁻¹] at
/// pressure P [dyn cm⁻²] (SD08 eq. 12).
fn ks_specific_rate(p: &EagleStarFormationParams, pressure: f64) -> f64 {
    let a = p.ks_normalisation * cgs::SOLAR_MASS / (1e3 * cgs::PARSEC).powi(2) / cgs::YEAR; // g cm⁻² s⁻¹
    let sigma_unit = cgs::SOLAR_MASS / cgs::PARSEC.powi(2);
    let sigma_g = (GAMMA * p.gas_fraction * pressure / cgs::NEWTON_G).sqrt(); // SD08 eq. 7
    a * (sigma_g / sigma_unit).powf(p.ks_exponent) / sigma_g
}

/// EAGLE Jeans floor pressure [dyn cm⁻²] at ρ [g cm⁻³]: P = ρ_th k T₀/(μ m_p) (ρ/ρ_th)^{4/3}
/// with ρ_th = 0.1 cm⁻³ m_p/X_H, T₀ = 8000 K and the neutral μ, written from the floor's
/// definition (Schaye et al. 2015 §4.3), not from the model's code.
fn floor_pressure(rho: f64) -> f64 {
    let rho_th = 0.1 * cgs::PROTON_MASS / X_H;
    (GAMMA - 1.0) * rho_th * u_neutral_cgs(8000.0) * (rho / rho_th).powf(4.0 / 3.0)
}

#[test]
fn uniform_box_recovers_the_kennicutt_schmidt_law() {
    let wall = std::time::Instant::now();
    let us = units();
    let (rho_c, u_c) = (us.mass / us.length.powi(3), us.velocity * us.velocity);
    let rho0 = rho_internal(N_H);
    let u0 = floor_pressure(rho0 * rho_c) / ((GAMMA - 1.0) * rho0 * rho_c) / u_c;
    // The models as a run builds them from absent config sections (the EAGLE values).
    let floor_p = EagleEntropyFloorParams::default();
    let floor = EagleEntropyFloor::new(floor_p, X_H);
    let sfp = EagleStarFormationParams::default();
    let sf = EagleStarFormation::new(sfp.clone(), &floor, X_H, 1e4);
    // Run length: 0.43 consumption times, in STEPS equal steps (a power-of-two fraction of
    // the time-line, so every step is exactly Δt).
    let t_sf = 1.0 / ks_specific_rate(&sfp, floor_pressure(rho0 * rho_c)) / us.time();
    let t_end = 0.43 * t_sf;
    let dt = t_end / STEPS as f64;
    let m = models(Box::new(NoCooling), Box::new(floor), Box::new(sf), Box::new(NoFeedback), Z);
    let mut e = Engine::<CubicSpline, NoMhd>::new(lattice_box(N_SIDE, BOX, rho0, u0), hydro(), integ(t_end, t_end / 8.0, Some(dt)), NoMhd, &[], &[]).with_subgrid(m);
    let n0 = e.state.particles.gas.len();
    let m_gas = e.state.particles.gas.mass[0];
    let mass0 = totals(&e.state.particles, 1.0).mass;
    // Per-step expectation from the survivors' own state after each decision (the converted
    // particles left with the draw; their probabilities differ from the survivors' only by the
    // ~1 % density scatter).
    let p_of = |rho: f64, u: f64| {
        let (rho_cgs, u_cgs) = (rho * rho_c, u * u_c);
        let p = ((GAMMA - 1.0) * rho_cgs * u_cgs).max(floor_pressure(rho_cgs));
        (ks_specific_rate(&sfp, p) * dt * us.time()).min(1.0)
    };
    let mut per_step: Vec<(usize, Vec<f64>)> = Vec::new();
    let mut rho_sph0 = 0.0;
    let mut max_disp: f64 = 0.0;
    let x0: std::collections::HashMap<u64, spmhd_core::particles::Vec3> = e.state.particles.gas.id.iter().cloned().zip(e.state.particles.gas.x.iter().cloned()).collect();
    let dom = e.state.domain;
    for k in 0..=STEPS {
        let n_before = e.state.particles.gas.len();
        let r = e.step().unwrap();
        let g = &e.state.particles.gas;
        if k == 0 {
            rho_sph0 = g.rho.iter().sum::<f64>() / g.len() as f64;
            // The fixed step must be below the CFL step (2 γ_K C h/v_sig, γ_K = 1.825).
            let dt_cfl = (0..g.len()).map(|i| 2.0 * 1.825 * 0.1 * g.h[i] / g.v_sig[i]).fold(f64::INFINITY, f64::min);
            assert!(dt < dt_cfl, "fixed step {dt:e} above the CFL step {dt_cfl:e}");
            eprintln!("KS box: Δt = {:.2} Myr, CFL step {:.2} Myr", dt * us.time() / cgs::YEAR / 1e6, dt_cfl * us.time() / cgs::YEAR / 1e6);
        }
        if k < STEPS {
            per_step.push((n_before, (0..g.len()).map(|i| p_of(g.rho[i], g.u_full[i])).collect()));
        } else {
            assert!(r.finished);
        }
        for i in 0..g.len() {
            max_disp = max_disp.max(dom.separation(&g.x[i], &x0[&g.id[i]]).norm());
        }
    }
    let p = &e.state.particles;
    let n_conv = p.stars.len();
    let m_stars: f64 = p.stars.mass.iter().sum();
    // Mass conservation and bookkeeping.
    assert_eq!(n_conv + p.gas.len(), n0);
    assert!((totals(p, 1.0).mass / mass0 - 1.0).abs() < 1e-13);
    assert_eq!(e.state.subgrid.stars_formed as usize, n_conv);
    assert!((m_stars / (n_conv as f64 * m_gas) - 1.0).abs() < 1e-12);
    // Expectations.
    let expect_at = |lambda: f64| -> f64 { per_step.iter().map(|(n, ps)| *n as f64 * ps.iter().map(|&q| (lambda * q).min(1.0)).sum::<f64>() / ps.len() as f64).sum() };
    let e_step = expect_at(1.0);
    let var: f64 = per_step.iter().map(|(n, ps)| *n as f64 * ps.iter().map(|&q| q * (1.0 - q)).sum::<f64>() / ps.len() as f64).sum();
    let sigma = var.sqrt();
    let p0 = p_of(rho_sph0, u0);
    let mean_field = |lambda: f64| -> f64 {
        let mut s = 1.0f64;
        for _ in 0..STEPS {
            s *= 1.0 - (lambda * p0 * s.powf(0.2)).min(1.0);
        }
        n0 as f64 * (1.0 - s)
    };
    let e_mf = mean_field(1.0);
    // Recovered normalisation: the λ A that makes each expectation equal the measured count
    // (both are increasing in λ; bisection).
    let solve = |f: &dyn Fn(f64) -> f64| {
        let (mut lo, mut hi) = (0.0, 10.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < n_conv as f64 {
                lo = mid
            } else {
                hi = mid
            }
        }
        0.5 * (lo + hi)
    };
    let (l_step, l_mf) = (solve(&expect_at), solve(&mean_field));
    // Σ_SFR vs Σ_g at the initial pressure (SD08 eq. 7 and 1): Σ_SFR = (ṁ_*/m) Σ_g.
    let p_init = floor_pressure(rho_sph0 * rho_c).max((GAMMA - 1.0) * rho_sph0 * rho_c * u0 * u_c);
    let sigma_g = (GAMMA * sfp.gas_fraction * p_init / cgs::NEWTON_G).sqrt() / (cgs::SOLAR_MASS / cgs::PARSEC.powi(2));
    let sigma_sfr = l_step * sfp.ks_normalisation * sigma_g.powf(sfp.ks_exponent);
    let m_sun = |x: f64| x * us.mass / cgs::SOLAR_MASS;
    eprintln!(
        "KS box {N_SIDE}³, n_H = {N_H}, {STEPS} steps of {:.2} Myr ({:.1} s wall, {} threads): {n_conv} stars ({:.4e} M⊙); per-step expectation {e_step:.1} ± {sigma:.1} (σ/N = {:.2} %), mean field {e_mf:.1}; measured/expected = {:.4} (per step), {:.4} (mean field); recovered A = {:.4e} (per step), {:.4e} (mean field) vs input {:.4e} M⊙ kpc⁻² yr⁻¹; Σ_g = {sigma_g:.2} M⊙ pc⁻², Σ_SFR = {sigma_sfr:.4e} M⊙ kpc⁻² yr⁻¹; max displacement {:.3} spacings",
        dt * us.time() / cgs::YEAR / 1e6,
        wall.elapsed().as_secs_f64(),
        rayon::current_num_threads(),
        m_sun(m_stars),
        100.0 * sigma / e_step,
        n_conv as f64 / e_step,
        n_conv as f64 / e_mf,
        l_step * sfp.ks_normalisation,
        l_mf * sfp.ks_normalisation,
        sfp.ks_normalisation,
        max_disp / (BOX / N_SIDE as f64)
    );
    assert!(sigma / e_step < 0.02, "binomial σ {sigma:.1} is not ≪ 10 % of {e_step:.1}: the 10 % gate would not be meaningful");
    assert!((n_conv as f64 - e_step).abs() < 4.0 * sigma, "{n_conv} conversions, per-step expectation {e_step:.1} ± {sigma:.1}");
    for (what, expect) in [("per-step", e_step), ("mean-field", e_mf)] {
        let m_exp = expect * m_gas;
        assert!((m_stars / m_exp - 1.0).abs() < 0.1, "stellar mass {m_stars:e} vs {what} KS expectation {m_exp:e}");
    }
    assert!((l_step - 1.0).abs() < 0.1 && (l_mf - 1.0).abs() < 0.1, "recovered KS normalisation {l_step} / {l_mf} × input");
}
