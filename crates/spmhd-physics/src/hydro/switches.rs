//! SPHENIX viscosity and conduction switches (Borrow et al. 2022 §2.3–2.4; notes §2.2), with
//! the Cullen & Dehnen (2010) signal-velocity denominator as an option
//! (`SPH:viscosity_switch`).

use super::HydroParams;
use spmhd_core::config::ViscositySwitch;

/// Balsara (1995) limiter B = |∇·v| / (|∇·v| + |∇×v| + 10⁻⁴ c/h).
#[inline]
pub fn balsara(div_v: f64, curl_v: f64, c: f64, h: f64) -> f64 {
    let d = div_v.abs();
    let denom = d + curl_v.abs() + 1e-4 * c / h;
    if denom > 0.0 { d / denom } else { 0.0 }
}

/// The Balsara factor the run uses: [`balsara`], or 1 with `SPH:balsara_limiter: false`.
#[inline]
pub fn balsara_factor(p: &HydroParams, div_v: f64, curl_v: f64, c: f64, h: f64) -> f64 {
    if p.balsara { balsara(div_v, curl_v, c, h) } else { 1.0 }
}

/// New viscosity α from the shock indicator S = B H² max(0, −d(∇·v)/dt) (for converging flow,
/// ∇·v < 0; B the Balsara factor, H the kernel support, d(∇·v)/dt the finite difference over
/// the particle's last step). α jumps up to α_loc, otherwise decays towards it as
/// dα/dt = −(α − α_loc) ℓ v/H (integrated implicitly over dt), where, by `p.visc_switch`:
///
/// * [`ViscositySwitch::Sphenix`] (SWIFT's SPHENIX, Borrow et al. 2022 §2.3):
///   α_loc = α_max S/(c² + S) and v = c, with c the particle's sound speed. In a cold
///   converging flow (c → 0) α_loc saturates at α_max.
/// * [`ViscositySwitch::CullenDehnen`] (Cullen & Dehnen 2010, MNRAS 408, 669, eq. 13):
///   α_loc = α_max S/(v_sig² + S) and v = v_sig, with `v_sig_cd` the particle's signal speed
///   v_sig,i = max_j [c̄_ij − min(0, v_ij·x̂_ij)] (c̄_ij = (c_i + c_j)/2, over the gradient
///   loop's neighbours; [`super::gradient::GradientOut::v_sig_cd`]). The converging velocity
///   across a kernel keeps α_loc of order S/(S + (H ∇·v)²) in a cold inflow instead of α_max.
///   Cullen & Dehnen also use v_sig in the decay (their τ = h/(2ℓ v_sig) with their own h
///   and ℓ; the SPHENIX form ℓ v_sig/H is kept here). Their ξ limiter is replaced by Balsara's,
///   as SPHENIX does.
/// * [`ViscositySwitch::CullenDehnenSwiftVsig`]: as `CullenDehnen` with `v_sig` = SWIFT's
///   max_j (c_i + c_j − β μ_ij) of the gradient loop (≈ 3× larger in a cold inflow, hence a
///   lower α_loc there). Not the paper's definition.
///
/// The match on the switch is per particle (outside the pair loops); `Sphenix` ignores the
/// two signal speeds and gives the SPHENIX result bit for bit.
///
/// Every argument is physical: with cosmology the engine converts the support, h and the
/// speeds first (a H, a^{−3(γ−1)/2} c), as SWIFT's SPHENIX does.
#[allow(clippy::too_many_arguments)]
pub fn viscosity_alpha(p: &HydroParams, alpha: f64, div_v: f64, div_v_prev: f64, curl_v: f64, c: f64, v_sig: f64, v_sig_cd: f64, h_support: f64, h: f64, dt: f64) -> f64 {
    let b = balsara_factor(p, div_v, curl_v, c, h);
    let ddivv_dt = if dt > 0.0 { (div_v - div_v_prev) / dt } else { 0.0 };
    let s = if div_v < 0.0 { b * h_support * h_support * (-ddivv_dt).max(0.0) } else { 0.0 };
    // The speed in the denominator and the decay rate (a plain match per particle).
    let v = match p.visc_switch {
        ViscositySwitch::Sphenix => c,
        ViscositySwitch::CullenDehnen => v_sig_cd,
        ViscositySwitch::CullenDehnenSwiftVsig => v_sig,
    };
    let alpha_loc = if s > 0.0 { p.alpha_visc_max * s / (v * v + s) } else { 0.0 };
    let new = if alpha_loc > alpha {
        alpha_loc
    } else {
        let tau = dt * v / h_support * p.visc_length;
        (alpha + alpha_loc * tau) / (1.0 + tau)
    };
    new.clamp(p.alpha_visc_min, p.alpha_visc_max)
}

/// Conduction α_D: dα_D/dt = β_D H ∇²u/√u − (α_D − α_D,min) v_sig/H, integrated over dt and
/// limited to α_D,max (1 − α_visc,max,ngb/α_visc,max) (no diffusion near strong shocks).
#[allow(clippy::too_many_arguments)]
pub fn diffusion_alpha(p: &HydroParams, alpha_d: f64, lap_u: f64, u: f64, v_sig: f64, h_support: f64, alpha_visc_max_ngb: f64, dt: f64) -> f64 {
    if p.alpha_diff_max <= 0.0 {
        return 0.0;
    }
    let source = if u > 0.0 { p.diff_beta * h_support * lap_u.abs() / u.sqrt() } else { 0.0 };
    let decay = (alpha_d - p.alpha_diff_min) * v_sig / h_support;
    let mut a = alpha_d + (source - decay) * dt;
    let cap = p.alpha_diff_max * (1.0 - alpha_visc_max_ngb / p.alpha_visc_max).max(0.0);
    a = a.max(p.alpha_diff_min).min(cap.max(p.alpha_diff_min));
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(switch: ViscositySwitch) -> HydroParams {
        HydroParams {
            eta: 1.2348,
            h_tolerance: 1e-4,
            h_max: f64::MAX,
            h_min: 0.0,
            max_iterations: 30,
            log_max_h_change: 1.4f64.ln() / 3.0,
            gamma: 5.0 / 3.0,
            alpha_visc: 0.1,
            alpha_visc_max: 2.0,
            alpha_visc_min: 0.0,
            visc_length: 0.05,
            visc_beta: 3.0,
            alpha_diff: 0.0,
            diff_beta: 1.0,
            alpha_diff_max: 1.0,
            alpha_diff_min: 0.0,
            visc_switch: switch,
            balsara: true,
            u_min: 0.0,
        }
    }

    /// A particle of the cold Noh inflow v = −r̂ at radius r, one step dt after r + dt:
    /// ∇·v = −2/r, d(∇·v)/dt = −2/r², c_s ≈ 0, curl-free; the Cullen–Dehnen signal speed is
    /// the approach speed across the kernel, H/r.
    fn cold_inflow(switch: ViscositySwitch, alpha: f64) -> f64 {
        let (r, dt, c, h) = (0.4, 1e-3, 1e-3, 0.03);
        let big_h = 1.825742 * h;
        // Approach speed across the kernel H/r: Cullen & Dehnen's v_sig ≈ c + H/r, SWIFT's
        // 2c + 3H/r.
        viscosity_alpha(&params(switch), alpha, -2.0 / r, -2.0 / (r + dt), 0.0, c, 2.0 * c + 3.0 * big_h / r, c + big_h / r, big_h, h, dt)
    }

    #[test]
    fn switches_cold_converging_flow_sphenix_saturates_cullen_dehnen_does_not() {
        let a_max = params(ViscositySwitch::Sphenix).alpha_visc_max;
        let sph = cold_inflow(ViscositySwitch::Sphenix, 0.1);
        assert!(sph > 0.999 * a_max, "SPHENIX α in a cold inflow {sph}");
        let cd = cold_inflow(ViscositySwitch::CullenDehnen, 0.1);
        // S = H²·2/r², v_sig² = H²/r² (+ c²): α_loc = α_max·2/3.
        assert!((cd - 2.0 / 3.0 * a_max).abs() < 0.01, "Cullen–Dehnen α in a cold inflow {cd}");
        assert!(cd < 0.7 * a_max);
        // SWIFT's v_sig: S/(S + 9H²/r²) = 2/11.
        let cds = cold_inflow(ViscositySwitch::CullenDehnenSwiftVsig, 0.1);
        assert!((cds - 2.0 / 11.0 * a_max).abs() < 0.01, "Cullen–Dehnen (SWIFT v_sig) α in a cold inflow {cds}");
        // A particle that arrives with α_max decays towards α_loc only with Cullen–Dehnen
        // (SPHENIX's decay rate ℓ c_s/H vanishes with c_s); one step moves it by ℓ v_sig dt/H.
        let cd_decay = cold_inflow(ViscositySwitch::CullenDehnen, a_max);
        assert!(cd_decay < a_max && cd_decay > cd, "{cd_decay}");
    }

    #[test]
    fn switches_sphenix_default_matches_the_c_s_formula_bit_for_bit() {
        let p = params(ViscositySwitch::Sphenix);
        for &(alpha, div_v, prev, curl, c, h, dt) in &[(0.1, -0.5, -0.4, 0.2, 0.7, 0.05, 1e-3), (1.5, -0.5, -0.6, 0.1, 0.3, 0.02, 2e-3), (0.3, 0.4, 0.2, 0.0, 1.0, 0.1, 1e-2)] {
            let hs = 1.825742 * h;
            let b = balsara(div_v, curl, c, h);
            let dd: f64 = (div_v - prev) / dt;
            let s = if div_v < 0.0 { b * hs * hs * (-dd).max(0.0) } else { 0.0 };
            let loc = if s > 0.0 { p.alpha_visc_max * s / (c * c + s) } else { 0.0 };
            let want = if loc > alpha { loc } else { (alpha + loc * (dt * c / hs * p.visc_length)) / (1.0 + dt * c / hs * p.visc_length) };
            // The signal speed arguments are ignored by the default switch.
            let got = viscosity_alpha(&p, alpha, div_v, prev, curl, c, 321.0, 123.0, hs, h, dt);
            assert_eq!(got.to_bits(), want.clamp(p.alpha_visc_min, p.alpha_visc_max).to_bits());
        }
    }

    #[test]
    fn switches_without_the_balsara_limiter_a_sheared_shock_keeps_its_viscosity() {
        // A compressing particle with ∇×v = 3|∇·v| (the Brio–Wu slow shock has Δv_y ≈ 1.6 Δv_x):
        // the limiter scales S by B = 1/4; without it S is the bare H² |d(∇·v)/dt|.
        let mut p = params(ViscositySwitch::Sphenix);
        let (alpha, div_v, prev, curl, c, h, dt) = (0.0, -0.5, -0.45, 1.5, 0.5, 0.02, 1e-3);
        let hs = 1.825742 * h;
        let s_bare = hs * hs * (div_v - prev) / -dt;
        let with = viscosity_alpha(&p, alpha, div_v, prev, curl, c, 0.0, 0.0, hs, h, dt);
        let b = balsara(div_v, curl, c, h);
        assert!((b - 0.25).abs() < 1e-3, "{b}");
        assert!((with - p.alpha_visc_max * b * s_bare / (c * c + b * s_bare)).abs() < 1e-15, "{with}");
        p.balsara = false;
        let without = viscosity_alpha(&p, alpha, div_v, prev, curl, c, 0.0, 0.0, hs, h, dt);
        assert!((without - p.alpha_visc_max * s_bare / (c * c + s_bare)).abs() < 1e-15, "{without}");
        assert!(without > 2.0 * with, "{without} vs {with}");
    }

    #[test]
    fn switches_cullen_dehnen_strong_shock_reaches_alpha_max() {
        // A shock: d(∇·v)/dt ≫ (v_sig/H)², α_loc → α_max.
        let p = params(ViscositySwitch::CullenDehnen);
        let (h, dt) = (0.02, 1e-4);
        let hs = 1.825742 * h;
        let a = viscosity_alpha(&p, 0.1, -50.0, 0.0, 0.0, 0.01, 9.0, 1.0, hs, h, dt);
        assert!(a > 0.95 * p.alpha_visc_max, "{a}");
        // No compression: decays towards α_min at the rate ℓ v_sig/H.
        let d = viscosity_alpha(&p, 1.0, 0.5, 0.5, 0.0, 0.01, 9.0, 1.0, hs, h, dt);
        let tau = dt * 1.0 / hs * p.visc_length;
        assert!((d - 1.0 / (1.0 + tau)).abs() < 1e-15, "{d}");
    }
}
