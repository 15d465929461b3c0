//! The engine side of the subgrid physics (issue 6) with models whose answers are known in
//! closed form, so every number below is exact or a stated multiple of a binomial σ:
//!
//! * constant-Λ cooling of a static uniform box: u(t) = u₀ − Λ n_H² t/ρ to round-off, the energy
//!   booked as radiated equals the thermal energy lost, and u stops at the entropy floor;
//! * star formation at a constant specific rate ε on equal steps Δt: the expected surviving gas
//!   fraction is (1 − εΔt)^n, mass is conserved exactly and stars keep the parents' IDs;
//! * stochastic thermal feedback: every heating event adds exactly Δu; the injected energy
//!   equals the budget in expectation (and exactly when each neighbour is heated).

use spmhd_core::kernel::CubicSpline;
use spmhd_core::neighbours::Domain;
use spmhd_core::particles::{Collisionless, Particles, Vec3};
use spmhd_core::traits::{Cooling, EntropyFloor, Feedback, GasState, StarFormation, StarState};
use spmhd_core::units::{cgs, UnitSystem};
use spmhd_physics::engine::{Engine, FieldOnStarFormation, IntegratorParams, SubgridModels};
use spmhd_physics::hydro::HydroParams;
use spmhd_physics::mhd::NoMhd;
use spmhd_physics::scene::Scene;
use spmhd_physics::stats::totals;

/// 1 kpc, 10¹⁰ M☉, 1 km/s: ρ = 0.01 is 6.8e-24 g cm⁻³ (n_H ≈ 3 cm⁻³).
fn units() -> UnitSystem {
    UnitSystem { mass: 1.98841e43, length: 3.08567758149e21, velocity: 1e5, current: 1.0, temperature: 1.0 }
}
const X_H: f64 = 0.752;
const N_SIDE: usize = 12;

fn uniform_box(rho: f64, u: f64) -> Scene {
    let n = N_SIDE * N_SIDE * N_SIDE;
    let mut p = Particles::default();
    p.gas = spmhd_core::particles::Gas::new(n, false);
    let dx = 1.0 / N_SIDE as f64;
    for i in 0..n {
        let (a, b, c) = (i % N_SIDE, (i / N_SIDE) % N_SIDE, i / (N_SIDE * N_SIDE));
        p.gas.x[i] = Vec3::new((a as f64 + 0.5) * dx, (b as f64 + 0.5) * dx, (c as f64 + 0.5) * dx);
        p.gas.mass[i] = rho / n as f64;
        p.gas.h[i] = 1.2348 * dx;
        p.gas.u[i] = u;
    }
    Scene { name: "uniform".into(), particles: p, domain: Domain::periodic(Vec3::new(1.0, 1.0, 1.0)), gamma: 5.0 / 3.0, b_initial: None, t_end: 1.0, mu_0: 1.0 }
}

fn hydro() -> HydroParams {
    let yaml = "MetaData: {run_name: t}\nTimeIntegration: {time_begin: 0, time_end: 1, dt_min: 1e-12, dt_max: 1}\nSnapshots: {basename: s, delta_time: 1}\nStatistics: {delta_time: 1}\nSPH: {resolution_eta: 1.2348, CFL_condition: 0.1}\nInitialConditions: {problem: sod}\n";
    let sph = spmhd_core::config::Config::from_yaml(yaml, "test", &[]).unwrap().sph;
    HydroParams::from_config(&sph, 0.0)
}

fn integ(t_end: f64, fixed_dt: Option<f64>) -> IntegratorParams {
    IntegratorParams { t_begin: 0.0, t_end, dt_min: 1e-30, dt_max: t_end / 8.0, cfl: 0.1, max_delta_bin: 2, limiter: true, fixed_dt }
}

/// du/dt = −Λ n_H²/ρ, independent of u: the implicit step is exact.
struct ConstLambda(f64);
impl Cooling for ConstLambda {
    fn name(&self) -> &'static str {
        "test-constant-lambda"
    }
    fn du_dt(&self, s: &GasState) -> f64 {
        -self.0 * s.n_h() * s.n_h() / s.rho
    }
    fn cool(&self, s: &GasState, dt: f64) -> f64 {
        (s.u + (s.du_dt_hydro + self.du_dt(s)) * dt).max(s.u_floor)
    }
}
struct Floor(f64);
impl EntropyFloor for Floor {
    fn name(&self) -> &'static str {
        "test-floor"
    }
    fn u_floor(&self, _: &GasState) -> f64 {
        self.0
    }
}
/// ṁ_* = ε m for every particle.
struct ConstSfr(f64);
impl StarFormation for ConstSfr {
    fn name(&self) -> &'static str {
        "test-sfr"
    }
    fn is_star_forming(&self, _: &GasState) -> bool {
        true
    }
    fn rate(&self, _: &GasState, mass: f64) -> f64 {
        self.0 * mass
    }
}
/// e₀ erg per gram of stars, released when the age crosses `delay`; stochastic events of Δu.
struct Burst {
    e_per_g: f64,
    delay: f64,
    du: Option<f64>,
}
impl Feedback for Burst {
    fn name(&self) -> &'static str {
        "test-burst"
    }
    fn energy(&self, s: &StarState, a0: f64, a1: f64) -> f64 {
        if a0 < self.delay && a1 >= self.delay {
            self.e_per_g * s.birth_mass
        } else {
            0.0
        }
    }
    fn heating_delta_u(&self) -> Option<f64> {
        self.du
    }
}

fn models(cooling: Box<dyn Cooling>, floor: Box<dyn EntropyFloor>, sf: Box<dyn StarFormation>, fb: Box<dyn Feedback>) -> SubgridModels {
    SubgridModels {
        thermal: true,
        forms_stars: sf.name() != "none",
        has_feedback: fb.name() != "none",
        cooling,
        floor,
        star_formation: sf,
        feedback: fb,
        units: units(),
        x_h: X_H,
        z_init: 0.0,
        rho_mean_baryon_comoving: 0.0,
        field_on_sf: FieldOnStarFormation::Remove,
        seed: 7,
    }
}

fn none_models() -> (Box<dyn Cooling>, Box<dyn EntropyFloor>, Box<dyn StarFormation>, Box<dyn Feedback>) {
    struct N;
    impl Cooling for N {
        fn name(&self) -> &'static str {
            "none"
        }
        fn du_dt(&self, _: &GasState) -> f64 {
            0.0
        }
        fn cool(&self, s: &GasState, dt: f64) -> f64 {
            (s.u + s.du_dt_hydro * dt).max(s.u_floor)
        }
    }
    impl EntropyFloor for N {
        fn name(&self) -> &'static str {
            "none"
        }
        fn u_floor(&self, _: &GasState) -> f64 {
            0.0
        }
    }
    impl StarFormation for N {
        fn name(&self) -> &'static str {
            "none"
        }
        fn is_star_forming(&self, _: &GasState) -> bool {
            false
        }
        fn rate(&self, _: &GasState, _: f64) -> f64 {
            0.0
        }
    }
    impl Feedback for N {
        fn name(&self) -> &'static str {
            "none"
        }
        fn energy(&self, _: &StarState, _: f64, _: f64) -> f64 {
            0.0
        }
    }
    (Box::new(N), Box::new(N), Box::new(N), Box::new(N))
}

fn run_to_end(e: &mut Engine<CubicSpline, NoMhd>) -> usize {
    let mut steps = 0;
    loop {
        let r = e.step().unwrap();
        steps += 1;
        if r.finished {
            return steps;
        }
    }
}

#[test]
fn constant_lambda_cooling_is_exact_and_stops_at_the_floor() {
    let us = units();
    let (rho, u0) = (0.01, 2.0e4); // u₀ = 2e14 erg/g ≈ 1e6 K
    let lambda = 1e-23;
    // du/dt ∝ ρ: evaluated at each particle's SPH density (the lattice's differs from the
    // nominal ρ by the smoothing error, ~0.4 %).
    let rate_at = |rho: f64| {
        let rho_cgs = rho * us.mass / us.length.powi(3);
        let n_h = X_H * rho_cgs / cgs::HYDROGEN_MASS;
        lambda * n_h * n_h / rho_cgs / (us.velocity * us.velocity) * us.time() // internal u per internal time
    };
    let t_cool = u0 / rate_at(rho);
    let floor = 0.25 * u0;
    // Half-way: linear in t, exact (uniform box: no hydro du/dt).
    let (_, _, sf, fb) = none_models();
    let mut e = Engine::<CubicSpline, NoMhd>::new(uniform_box(rho, u0), hydro(), integ(0.5 * t_cool, None), NoMhd, &[], &[]).with_subgrid(models(Box::new(ConstLambda(lambda)), Box::new(Floor(0.0)), sf, fb));
    let e_th0 = totals(&e.state.particles, 1.0).e_therm;
    let steps = run_to_end(&mut e);
    let g = &e.state.particles.gas;
    let worst = (0..g.len()).map(|i| (g.u_full[i] / (u0 - rate_at(g.rho[i]) * 0.5 * t_cool) - 1.0).abs()).fold(0.0, f64::max);
    let lost = e_th0 - totals(&e.state.particles, 1.0).e_therm;
    eprintln!("constant Λ: {steps} steps, u/u_exact − 1 ≤ {worst:.2e}, radiated {:.6e} vs lost {lost:.6e}", e.state.subgrid.e_radiated);
    // Round-off of a few hundred kicks: 1e-10.
    assert!(worst < 1e-10, "u deviates from the linear solution by {worst:e}");
    assert!((e.state.subgrid.e_radiated / lost - 1.0).abs() < 1e-10, "radiated {} vs lost {lost}", e.state.subgrid.e_radiated);
    // Beyond t_cool with a floor: exactly the floor, never below (the implicit step is clamped).
    let (_, _, sf, fb) = none_models();
    let mut e = Engine::<CubicSpline, NoMhd>::new(uniform_box(rho, u0), hydro(), integ(3.0 * t_cool, None), NoMhd, &[], &[]).with_subgrid(models(Box::new(ConstLambda(lambda)), Box::new(Floor(floor * us.velocity * us.velocity)), sf, fb));
    run_to_end(&mut e);
    let g = &e.state.particles.gas;
    let floor_int = floor;
    for &u in &g.u_full {
        assert!((u / floor_int - 1.0).abs() < 1e-12, "u = {u} vs floor {floor_int}");
    }
    for &u in &g.u {
        assert!(u >= floor_int * (1.0 - 1e-12), "predicted u {u} below the floor {floor_int}");
    }
}

#[test]
fn constant_specific_sfr_converts_the_binomial_fraction_and_conserves_mass() {
    // Δt = t_end/8 is a power-of-two fraction of the time-line, so every step is exactly Δt.
    let (eps, dt, n_steps) = (0.05, 1e-3, 8usize);
    let (cool, floor, _, fb) = none_models();
    let mut e = Engine::<CubicSpline, NoMhd>::new(uniform_box(0.01, 1.0), hydro(), integ(dt * n_steps as f64, Some(dt)), NoMhd, &[], &[]).with_subgrid(models(cool, floor, Box::new(ConstSfr(eps / dt / units().time())), fb));
    let n0 = e.state.particles.gas.len();
    let m0 = totals(&e.state.particles, 1.0).mass;
    let ids0: std::collections::BTreeSet<u64> = e.state.particles.gas.id.iter().cloned().collect();
    let steps = run_to_end(&mut e);
    assert_eq!(steps, n_steps + 1, "initialisation + {n_steps} steps of Δt");
    let p = &e.state.particles;
    let n_gas = p.gas.len();
    // Conversion is decided at the start of each of the n_steps steps (the initialisation
    // call included, not the final tick).
    let p_keep = (1.0 - eps).powi(n_steps as i32);
    let expect = n0 as f64 * p_keep;
    let sigma = (n0 as f64 * p_keep * (1.0 - p_keep)).sqrt();
    eprintln!("SFR ε = {eps}/Δt, {n_steps} steps: {n_gas} of {n0} gas left (expected {expect:.1} ± {sigma:.1}), {} stars", p.stars.len());
    assert!((n_gas as f64 - expect).abs() < 4.0 * sigma, "{n_gas} gas particles left, expected {expect:.1} ± {sigma:.1}");
    assert_eq!(n_gas + p.stars.len(), n0);
    let m1 = totals(&e.state.particles, 1.0).mass;
    assert!((m1 / m0 - 1.0).abs() < 1e-14, "mass {m1} vs {m0}");
    let ids1: std::collections::BTreeSet<u64> = p.gas.id.iter().chain(&p.stars.id).cloned().collect();
    assert_eq!(ids0, ids1, "stars must keep their parents' IDs");
    let sf = p.stars.star.as_ref().unwrap();
    assert!(sf.birth_time.iter().all(|&t| t >= 0.0 && t < dt * n_steps as f64));
    assert_eq!(e.state.ti_end.len(), n_gas);
    assert_eq!(e.state.ti_end_stars.len(), p.stars.len());
    assert_eq!(p.gas.sfr.len(), n_gas);
    assert_eq!(e.state.subgrid.stars_formed as usize, p.stars.len());
}

fn with_stars(n_stars: usize) -> Scene {
    let mut s = uniform_box(0.01, 1.0);
    let mut st = Collisionless::default();
    let h = 1.2348 / N_SIDE as f64;
    for k in 0..n_stars {
        // Quasi-random positions (golden-ratio sequence) away from particle sites.
        let f = |m: f64| ((k as f64 + 0.5) * m).fract();
        let x = Vec3::new(f(0.618_033_988_75), f(0.754_877_666_2), f(0.569_840_290_99));
        st.push(1_000_000 + k as u64, x, Vec3::zeros(), 1e-6, Some((0.0, 1.0, 0.01, 0.0, h)));
    }
    s.particles.stars = st;
    s
}

#[test]
fn stochastic_feedback_injects_the_budget() {
    let us = units();
    let n_stars = 200;
    let m_star_g = 1e-6 * us.mass;
    let du_int = 50.0; // internal u per event
    let du_cgs = du_int * us.velocity * us.velocity;
    let delay = 2e-3;
    let gas_m = 0.01 / (N_SIDE * N_SIDE * N_SIDE) as f64;
    // Budget per star: 10 % of the mass of ~33 neighbours heated by Δu.
    let e_star_int = 0.1 * 33.0 * gas_m * du_int;
    let e_per_g = e_star_int * us.mass * us.velocity * us.velocity / m_star_g;
    let (cool, floor, sf, _) = none_models();
    let fb = Burst { e_per_g, delay: delay * us.time(), du: Some(du_cgs) };
    let mut e = Engine::<CubicSpline, NoMhd>::new(with_stars(n_stars), hydro(), integ(4e-3, Some(2.5e-4)), NoMhd, &[], &[]).with_subgrid(models(cool, floor, sf, Box::new(fb)));
    let e0 = totals(&e.state.particles, 1.0).e_tot;
    run_to_end(&mut e);
    let t = &e.state.subgrid;
    let budget = n_stars as f64 * e_star_int;
    let events = t.heating_events as f64;
    // Every event adds exactly Δu to one particle.
    assert!((t.e_feedback / (events * gas_m * du_int) - 1.0).abs() < 1e-12);
    // The total energy rose by what was injected (no cooling; the blasts then trade thermal
    // for kinetic energy, conserved by the global-step leapfrog to ~1e-3 here: gate 1 %).
    let gain = totals(&e.state.particles, 1.0).e_tot - e0;
    assert!((gain / t.e_feedback - 1.0).abs() < 1e-2, "energy gain {gain} vs injected {}", t.e_feedback);
    // Expectation: budget/(m Δu) events, binomial σ ≈ √events.
    let expect = budget / (gas_m * du_int);
    eprintln!("stochastic feedback: {events} events (expected {expect:.0} ± {:.0}), injected/budget = {:.3}", expect.sqrt(), t.e_feedback / budget);
    assert!((events - expect).abs() < 4.0 * expect.sqrt(), "{events} events, expected {expect:.0}");
    // Deterministic regime (budget ≥ Δu Σm): each neighbour gets E/Σm, exactly the budget.
    let (cool, floor, sf, _) = none_models();
    let fb = Burst { e_per_g: e_per_g * 100.0, delay: delay * us.time(), du: Some(du_cgs) };
    let mut e = Engine::<CubicSpline, NoMhd>::new(with_stars(n_stars), hydro(), integ(4e-3, Some(2.5e-4)), NoMhd, &[], &[]).with_subgrid(models(cool, floor, sf, Box::new(fb)));
    run_to_end(&mut e);
    let t = &e.state.subgrid;
    assert!((t.e_feedback / (100.0 * budget) - 1.0).abs() < 1e-10, "injected {} vs budget {}", t.e_feedback, 100.0 * budget);
}

/// The magnetic flux ∫B dV = Σ m B/ρ of star-forming gas: `remove` takes it out with the
/// particle (thesis; booked in `SubgridTotals::flux_removed`), `redistribute` hands it to the
/// neighbours so the gas total is unchanged. One step of conversions is measured: the forces
/// of that step saw the uniform static state (d(B/ρ)/dt = 0), so nothing else changes the
/// flux and both balances hold to round-off. (Later steps move the gas into the holes and the
/// induction equation then changes ∫B dV physically.)
#[test]
fn star_formation_removes_or_redistributes_the_magnetic_flux() {
    use spmhd_physics::mhd::{DirectInduction, NoCleaning, NoResistivity, Symmetric};
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    /// Constant specific SFR, switched on by the test after the first step (which sets B/ρ).
    struct Armed(f64, Arc<AtomicBool>);
    impl StarFormation for Armed {
        fn name(&self) -> &'static str {
            "test-armed"
        }
        fn is_star_forming(&self, _: &GasState) -> bool {
            self.1.load(Ordering::Relaxed)
        }
        fn rate(&self, _: &GasState, mass: f64) -> f64 {
            self.0 * mass
        }
    }
    let yaml = "MetaData: {run_name: t}\nTimeIntegration: {time_begin: 0, time_end: 1, dt_min: 1e-12, dt_max: 1}\nSnapshots: {basename: s, delta_time: 1}\nStatistics: {delta_time: 1}\nSPH: {resolution_eta: 1.2348, CFL_condition: 0.1}\nInitialConditions: {problem: sod}\nMHD: {monopole_subtraction: 1.0, artificial_diffusion: 0.0, hyperbolic_dedner: 1.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0}\n";
    let mhd = spmhd_core::config::Config::from_yaml(yaml, "test", &[]).unwrap().mhd.unwrap();
    type Di = DirectInduction<Symmetric, NoCleaning, NoResistivity>;
    let b0 = Vec3::new(0.3, -0.2, 0.1);
    let flux = |e: &Engine<CubicSpline, Di>| -> Vec3 {
        let g = &e.state.particles.gas;
        let m = g.mhd.as_ref().unwrap();
        (0..g.len()).map(|i| m.b_over_rho[i] * g.mass[i]).sum()
    };
    let (eps, dt) = (0.1, 1e-3);
    for mode in [FieldOnStarFormation::Remove, FieldOnStarFormation::Redistribute] {
        let mut scene = uniform_box(0.01, 1.0);
        scene.b_initial = Some(vec![b0; scene.particles.gas.len()]);
        let (cool, floor, _, fb) = none_models();
        let armed = Arc::new(AtomicBool::new(false));
        let mut s = models(cool, floor, Box::new(Armed(eps / dt / units().time(), armed.clone())), fb);
        s.field_on_sf = mode;
        let mut e = Engine::<CubicSpline, Di>::new(scene, hydro(), integ(4.0 * dt, Some(dt)), Di::new::<CubicSpline>(&mhd), &[], &[]).with_subgrid(s);
        e.step().unwrap();
        let phi0 = flux(&e);
        armed.store(true, Ordering::Relaxed);
        e.step().unwrap();
        let phi1 = flux(&e);
        let gone = e.state.subgrid.flux_removed;
        let n_stars = e.state.particles.stars.len();
        assert!(n_stars > 100, "{n_stars} stars");
        let tol = 1e-12 * phi0.norm();
        match mode {
            FieldOnStarFormation::Redistribute => {
                assert!((phi1 - phi0).norm() < tol, "redistribute: flux {phi1:?} vs {phi0:?}");
                assert!(gone.norm() == 0.0);
            }
            FieldOnStarFormation::Remove => {
                assert!((phi1 + gone - phi0).norm() < tol, "remove: {phi1:?} + {gone:?} vs {phi0:?}");
                // ~10 % of the particles converted: the gas keeps ~90 % of the flux.
                let kept = phi1.norm() / phi0.norm();
                let want = 1.0 - n_stars as f64 / 1728.0;
                assert!((kept / want - 1.0).abs() < 0.02, "remove: the gas keeps {kept} of the flux after {n_stars} conversions, expected {want}");
            }
        }
        eprintln!("flux {mode:?}: {n_stars} stars, |Φ_gas|/|Φ0| = {:.4}", phi1.norm() / phi0.norm());
    }
}
