//! EAGLE stochastic thermal SNII feedback through the engine (issue 6): feedback events in a
//! cold dense medium stay stable and the energy is accounted for.
//!
//! The real `spmhd_subgrid` EAGLE thermal feedback (Dalla Vecchia & Schaye 2012, hereafter
//! DS12; Schaye et al. 2015 §4.5) with the EAGLE parameters (defaults: ΔT = 10^{7.5} K,
//! E_SN = 10⁵¹ erg, f_E between 0.3 and 3, SNII delay 30 Myr): each star releases
//! E = f_E E_SN N_SN m_*/M⊙ when its age crosses the delay, as stochastic heating of its gas
//! neighbours by Δu = k_B ΔT/((γ−1) μ_ion m_p) with probability E/(Δu Σ m_ngb) (DS12 eqs. 7–8).
//!
//! Set-up: 12³ gas particles of 1.9e6 M⊙ (EAGLE's resolution) at n_H = 30 cm⁻³ and
//! T = 100 K in a periodic 1.5 kpc box, Z = 0.014, no entropy floor (it would lift the cold
//! gas to 5e4 K), SPHENIX hydro, no gravity; 8 star particles of one gas mass each, born
//! 30 Myr − 1 kyr before t = 0, so every SNII event happens at the end of the first step
//! (~20 heating events, each raising a particle from 100 K to 3e7 K, c_s 1.2 → 850 km/s);
//! the blasts are followed for 4 Myr. Checked after every step: all positions, velocities,
//! densities and energies (predicted and full) finite, ρ > 0, u > 0.
//!
//! * **Global step** (`dt_max` = 4 Myr/256 = 15.6 kyr, below the hot gas's CFL step of
//!   ~30 kyr, so every particle stays on one bin — asserted), adiabatic and with EAGLE cooling
//!   (generated tables, z = 0): E_end − E_0 = E_feedback − E_radiated (`SubgridTotals`).
//!   The SNII-delay mass return (~1 % of the stars' mass, given to neighbours at the stars' zero
//!   velocity with the neighbours' own u) changes E by ≲ 1e-6 of E_feedback; what remains is
//!   the KDK leapfrog's error on the blast, measured 6e-4 (adiabatic): gate 1 %, well below one
//!   event (1/20 = 5 % of the budget), so a lost, doubled or unbooked event fails. Momentum
//!   is conserved to round-off (pairwise forces on one step): gate 1e-10 of Σ m|v|.
//! * **Individual steps** (`dt_max` = 4 Myr/16 = 0.25 Myr, the cold gas on that bin): the
//!   heated particles must leave the cold bin for ≥ 8× shorter steps (bins drop by ≥ 3, the
//!   time-step synchronisation and CFL), and stay finite and positive; momentum within 1e-2
//!   of Σ m|v| (measured 5e-4: forces between particles on different bins are not applied
//!   at the same times), and the energy balance within 6 % of E_feedback (below).
//! * The EAGLE-cooling case exposed an engine bug (closing half-kick with a stale cooling rate),
//!   fixed in `engine/subgrid.rs::apply_cooling_closing` (see its comment).

mod eagle_common;

use eagle_common::*;
use spmhd_core::kernel::CubicSpline;
use spmhd_core::particles::{Collisionless, Vec3};
use spmhd_core::traits::Cooling;
use spmhd_core::units::cgs;
use spmhd_physics::engine::Engine;
use spmhd_physics::mhd::NoMhd;
use spmhd_physics::stats::totals;
use spmhd_subgrid::feedback::eagle_thermal::{EagleFeedbackParams, EagleThermalFeedback};
use spmhd_subgrid::none::{NoEntropyFloor, NoStarFormation};

const N_SIDE: usize = 12;
const BOX: f64 = 1.5;
const N_H: f64 = 30.0;
const T_GAS: f64 = 100.0;
const Z: f64 = 0.014;
const N_STARS: usize = 8;

struct Outcome {
    steps: usize,
    events: u64,
    e_fb: f64,
    e_rad: f64,
    rel_energy_err: f64,
    rel_momentum: f64,
    bin_cold: u8,
    bin_hot_min: u8,
    bin_spread: u8,
    n_heated: usize,
    t_max: f64,
    wall: f64,
}

fn run_blast(cooling: Box<dyn Cooling>, dt_max_div: f64) -> Outcome {
    let wall = std::time::Instant::now();
    let us = units();
    let u_c = us.velocity * us.velocity;
    let rho0 = rho_internal(N_H);
    let mut scene = lattice_box(N_SIDE, BOX, rho0, u_neutral_cgs(T_GAS) / u_c);
    let m_gas = scene.particles.gas.mass[0];
    let fbp = EagleFeedbackParams::default();
    let delay = fbp.snii_wind_delay_gyr * 1e9 * cgs::YEAR / us.time();
    let birth = -(delay - 1e3 * cgs::YEAR / us.time());
    let mut st = Collisionless::default();
    for k in 0..N_STARS {
        // Quasi-random positions (golden-ratio sequence), away from the lattice sites.
        let f = |a: f64| ((k as f64 + 0.5) * a).fract() * BOX;
        let x = Vec3::new(f(0.618_033_988_75), f(0.754_877_666_2), f(0.569_840_290_99));
        st.push(5_000_000 + k as u64, x, Vec3::zeros(), m_gas, Some((birth, 1.0, rho0, Z, ETA * BOX / N_SIDE as f64)));
    }
    scene.particles.stars = st;
    let fb = EagleThermalFeedback::new(fbp, X_H);
    let du_event = fb.delta_u / u_c;
    let t_end = 4e6 * cgs::YEAR / us.time();
    let m = models(cooling, Box::new(NoEntropyFloor), Box::new(NoStarFormation), Box::new(fb), Z);
    let mut e = Engine::<CubicSpline, NoMhd>::new(scene, hydro(), integ(t_end, t_end / dt_max_div, None), NoMhd, &[], &[]).with_subgrid(m);
    let t0 = totals(&e.state.particles, 1.0);
    let n = e.state.particles.gas.len();
    let mut heated: Vec<usize> = Vec::new();
    let mut bin_cold = 0u8;
    let mut bin_hot_min = u8::MAX;
    let mut bin_spread = 0u8;
    let mut t_max: f64 = 0.0;
    let mut steps = 0;
    loop {
        let bins_before = e.state.particles.gas.time.bin.clone();
        let r = e.step().unwrap();
        steps += 1;
        let g = &e.state.particles.gas;
        assert_eq!(g.len(), n);
        for i in 0..n {
            let ok = g.x[i].iter().all(|c| c.is_finite()) && g.v_full[i].iter().all(|c| c.is_finite()) && g.rho[i].is_finite() && g.rho[i] > 0.0 && g.u_full[i].is_finite() && g.u_full[i] > 0.0 && g.u[i] > 0.0 && g.u[i].is_finite();
            assert!(ok, "step {steps}: gas {i} x {:?} v {:?} ρ {} u {} / {} (du/dt {:e}, du/dt_cool {:e}, bin {})", g.x[i], g.v_full[i], g.rho[i], g.u[i], g.u_full[i], g.du_dt[i], g.du_dt_cool.get(i).copied().unwrap_or(0.0), g.time.bin[i]);
        }
        if heated.is_empty() && e.state.subgrid.heating_events > 0 {
            heated = (0..n).filter(|&i| g.u_full[i] > 0.5 * du_event).collect();
            bin_cold = heated.iter().map(|&i| bins_before[i]).max().unwrap();
        }
        for &i in &heated {
            bin_hot_min = bin_hot_min.min(g.time.bin[i]);
        }
        let (b_lo, b_hi) = g.time.bin.iter().fold((u8::MAX, 0u8), |(lo, hi), &b| (lo.min(b), hi.max(b)));
        bin_spread = bin_spread.max(b_hi - b_lo);
        let mu_ion = 4.0 / (8.0 - 5.0 * (1.0 - X_H));
        t_max = t_max.max(g.u_full.iter().cloned().fold(0.0, f64::max) * u_c * (GAMMA - 1.0) * mu_ion * cgs::PROTON_MASS / cgs::BOLTZMANN_K);
        if r.finished {
            break;
        }
    }
    let t1 = totals(&e.state.particles, 1.0);
    let s = &e.state.subgrid;
    let gain = t1.e_tot - t0.e_tot;
    let p_scale: f64 = {
        let g = &e.state.particles.gas;
        (0..n).map(|i| g.mass[i] * g.v_full[i].norm()).sum()
    };
    assert!(s.mass_returned > 0.0 && (t1.mass / t0.mass - 1.0).abs() < 1e-12, "mass {} → {}", t0.mass, t1.mass);
    let _ = m_gas;
    Outcome {
        steps,
        events: s.heating_events,
        e_fb: s.e_feedback,
        e_rad: s.e_radiated,
        rel_energy_err: (gain - (s.e_feedback - s.e_radiated)) / s.e_feedback,
        rel_momentum: (t1.momentum - t0.momentum).norm() / p_scale,
        bin_cold,
        bin_hot_min,
        bin_spread,
        n_heated: heated.len(),
        t_max,
        wall: wall.elapsed().as_secs_f64(),
    }
}

fn report(name: &str, o: &Outcome) {
    eprintln!(
        "SNII blast ({name}): {} steps, {:.1} s wall, {} threads; {} events on {} particles, E_fb = {:.4e}, E_rad = {:.4e} (internal), (ΔE − (E_fb − E_rad))/E_fb = {:.3e}, |ΔP|/Σm|v| = {:.2e}, heated bins {} → {}, bin spread {}, T_max = {:.3e} K",
        o.steps,
        o.wall,
        rayon::current_num_threads(),
        o.events,
        o.n_heated,
        o.e_fb,
        o.e_rad,
        o.rel_energy_err,
        o.rel_momentum,
        o.bin_cold,
        o.bin_hot_min,
        o.bin_spread,
        o.t_max
    );
    assert!(o.events >= 5 && o.n_heated >= 5, "{name}: only {} events", o.events);
    assert!(o.t_max > 1e7, "{name}: no particle reached ΔT = 10^7.5 K (T_max {})", o.t_max);
}

fn check_global(name: &str, o: &Outcome) {
    report(name, o);
    assert_eq!(o.bin_spread, 0, "{name}: the particles did not share one step (the premise of the exact balance)");
    assert!(o.rel_energy_err.abs() < 0.01, "{name}: energy not accounted: (ΔE − (E_fb − E_rad))/E_fb = {}", o.rel_energy_err);
    assert!(o.rel_momentum < 1e-10, "{name}: momentum {}", o.rel_momentum);
}

#[test]
fn snii_feedback_in_cold_dense_gas_conserves_energy_on_a_global_step() {
    let o = run_blast(Box::new(spmhd_subgrid::none::NoCooling), 256.0);
    check_global("adiabatic, global step", &o);
    assert_eq!(o.e_rad, 0.0);
}

/// With EAGLE cooling (generated tables, z = 0): the dense gas heated to 10^7.5 K radiates
/// most of the injected energy within 4 Myr, and E_end − E_0 = E_feedback − E_radiated must hold
/// to the integrator's 1 % (measured 4.0e-4 of E_feedback with 97 % radiated). This failed before
/// the engine re-solved the cooling for the closing half-kick with the new hydro du/dt: pairing
/// the new hydro rate with the cooling rate solved against the old one drove u_full below zero
/// in the photoheated gas next to the blasts (hydro 6.8e7 → 3.9e4 internal units against
/// du_dt_cool = −7.9e7), and u was clamped to 0.
#[test]
fn snii_feedback_with_eagle_cooling_books_the_radiated_energy() {
    use spmhd_subgrid::cooling::eagle::{EagleCooling, EagleCoolingParams};
    let c = EagleCooling::from_params(EagleCoolingParams::default(), None, 0.0).expect("generated EAGLE cooling tables");
    let o = run_blast(Box::new(c), 256.0);
    check_global("EAGLE cooling, global step", &o);
    // Dense gas heated to 10^7.5 K radiates part of the injected energy within 4 Myr.
    assert!(o.e_rad > 0.0, "nothing radiated");
}

/// Individual steps (cold gas on dt_max = t_end/16, heated gas 8–16× shorter).
///
/// Energy gate 6 % of E_feedback. Before the fix the balance was off by +125 %: the heated
/// particles kept the cold gas's step (0.25 Myr, ~10 CFL steps of the hot gas) with the cold
/// state's rates, so at its end their neighbours received a closing half-kick of 0.125 Myr
/// with the blast's pressure force and no matching P dV loss. Giving the heated gas its own
/// CFL step from the injection on (SWIFT `timestep_sync`) left −24 %: SPHENIX's artificial
/// conduction drained the hot particles from their first force loop on while the cold
/// neighbours, still on the old step with du/dt ≈ 0, booked their side only after the limiter
/// woke them; the engine now starts the neighbours on the heated particle's step too
/// (`engine/subgrid.rs::sync_heated`). What remains is the individual-step truncation error of
/// the fast conduction exchange between particles one or two bins apart: measured +2.4 % here
/// and +2.2…+5.3 % for dt_max = t_end/2 … t_end/64 (`energy_error_vs_dt_max`), −0.09 % with
/// `max_delta_bin` = 0 (neighbours on one bin) and +0.2 % with conduction off. 6 % is above every
/// measured value and far below either failure (+125 %, −24 %); a doubled event (+4 % of the
/// budget) on top of the measured +2.4 % also fails it. A *lost* event (−4 %) is caught by the
/// global-step tests' 1 % gate.
#[test]
fn snii_feedback_wakes_the_heated_gas_onto_short_steps() {
    let o = run_blast(Box::new(spmhd_subgrid::none::NoCooling), 16.0);
    report("adiabatic, individual steps", &o);
    assert!(o.bin_hot_min + 3 <= o.bin_cold, "heated particles stayed on bin {} (cold bin {})", o.bin_hot_min, o.bin_cold);
    assert!(o.rel_momentum < 1e-2, "momentum {}", o.rel_momentum);
    assert!(o.rel_energy_err.abs() < 0.06, "energy not accounted with individual steps: (ΔE − (E_fb − E_rad))/E_fb = {}", o.rel_energy_err);
}

/// The energy error against the cold gas's step (diagnostic, not run by default):
/// `cargo test --release -p spmhd-physics --test eagle_feedback_blast energy_error_vs_dt_max -- --ignored --nocapture`.
#[test]
#[ignore]
fn energy_error_vs_dt_max() {
    for div in [2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 256.0] {
        let o = run_blast(Box::new(spmhd_subgrid::none::NoCooling), div);
        report(&format!("adiabatic, dt_max = t_end/{div}"), &o);
    }
}
