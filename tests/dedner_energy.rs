//! The Dedner scalar's energy, the statistics column `Epsi` = Σ m (ψ/c_h)² / (2 μ₀ ρ)
//! (Tricco & Price 2012 eq. 25).
//!
//! With purely hyperbolic cleaning (`MHD:parabolic_dedner: 0`, `hyperbolic_dedner_divv: 0`) and
//! every non-conservative MHD term off (no tensile correction, no artificial resistivity), the
//! conjugate ∇·B / ∇ψ pair only moves energy between the field and ψ (Tricco & Price 2012
//! §3.3): E_kin + E_therm + E_mag + E_psi is conserved to the integrator's error, while
//! E_tot = E_kin + E_therm + E_mag (SWIFT's total, the statistics `Etot`) falls by what ψ gains.
//! The set-up is the `monopole` problem (Tricco, Price & Bate 2016), whose initial ∇·B ≠ 0
//! feeds ψ from zero. A wrong factor in `Epsi` (c_h, ρ, μ₀ or the ½) would leave a residual of
//! the size of E_psi itself.

mod common;

use common::*;
use spmhd::validate::simulate;

#[test]
fn hyperbolic_cleaning_trades_magnetic_energy_for_psi_energy() {
    let cfg = problem(
        "monopole",
        16,
        0.1,
        0.1,
        &["Schemes:resistivity=none", "MHD:monopole_subtraction=0", "MHD:parabolic_dedner=0", "MHD:hyperbolic_dedner_divv=0"],
    );
    let o = simulate(&cfg, true).expect("monopole runs");
    let (a, b) = (&o.first, &o.last);
    assert_eq!(a.e_psi, 0.0, "ψ starts at zero");
    let gain_psi = b.e_psi - a.e_psi;
    let d_tot = b.e_tot - a.e_tot;
    let d_with_psi = d_tot + gain_psi;
    let d_mag = b.e_mag - a.e_mag;
    eprintln!(
        "{} particles, {} steps to t = {:.3}: dE_psi = {gain_psi:.4e}, dE_mag = {d_mag:.4e}, dE_tot = {d_tot:.4e}, d(E_tot + E_psi) = {d_with_psi:.4e} (E_mag0 = {:.4e})",
        o.particles.gas.len(),
        o.steps,
        o.time,
        a.e_mag
    );
    // ψ takes a measurable share of the field energy (the monopole's ∇·B is O(B/h)).
    assert!(gain_psi > 1e-4 * a.e_mag, "E_psi gained only {gain_psi:.3e} of E_mag0 {:.3e}", a.e_mag);
    // The exchange: E_tot alone falls by about what ψ gains, and counting ψ closes the budget
    // to a small fraction of that gain. Measured (31,250 particles, 32 steps, t = 0.1):
    // ΔE_psi = +3.99e-3, ΔE_tot = −3.98e-3, Δ(E_tot + E_psi) = +4.6e-6, i.e. 1.2e-3 of the
    // gain (the leapfrog's error); the gate, 2e-2 of the gain, leaves a factor 17.
    assert!(d_tot < -0.5 * gain_psi, "E_tot changed by {d_tot:.3e}, E_psi by {gain_psi:.3e}");
    assert!(d_with_psi.abs() < 2e-2 * gain_psi, "E_tot + E_psi changed by {d_with_psi:.3e} against a ψ gain of {gain_psi:.3e}");
}
