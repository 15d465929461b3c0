//! The background the particles live in: a static box or an expanding (comoving) universe.
//!
//! The integrator works on one integer time-line whose coordinate is the time t (static box)
//! or ln a (cosmology, SWIFT's convention, `swift-mhd-notes.md` §6). It never multiplies by Δt
//! directly: every drift and kick asks the background for the integration factors over the
//! interval, so the same leapfrog integrates both cases. With SWIFT's internal variables
//! (comoving x, v = a² dx/dt, comoving ρ, u, B/ρ, ψ/c_h):
//!
//! * positions drift with ∫dt/a²;
//! * the hydro (and Maxwell-stress) acceleration is kicked with ∫a^{−3(γ−1)} dt;
//! * the gravitational acceleration is kicked with ∫dt/a;
//! * u, h, B/ρ and ψ/c_h change with the "thermal" factor, which equals the drift factor.
//!
//! In a static box all four are Δt. Calls are per particle per kick, never per pair, so the
//! dynamic dispatch costs nothing measurable.

/// Integration factors over one interval of the time-line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Factors {
    /// ∫dt/a² (positions).
    pub drift: f64,
    /// ∫a^{−3(γ−1)} dt (hydro and magnetic accelerations).
    pub kick_hydro: f64,
    /// ∫dt/a (gravitational acceleration).
    pub kick_grav: f64,
    /// ∫dt/a² (u, h, B/ρ, ψ/c_h).
    pub therm: f64,
    /// ∫dt: the elapsed cosmic time (subgrid rates, stellar ages).
    pub time: f64,
}

impl Factors {
    pub fn uniform(dt: f64) -> Self {
        Self { drift: dt, kick_hydro: dt, kick_grav: dt, therm: dt, time: dt }
    }
}

/// A background: maps the time-line coordinate to a and H and integrates the factors.
pub trait Expansion: Send + Sync {
    /// Whether the time-line coordinate is ln a.
    fn cosmological(&self) -> bool;
    /// Scale factor at time-line coordinate `time`.
    fn a(&self, time: f64) -> f64;
    /// Hubble rate H(a) in internal units.
    fn hubble(&self, a: f64) -> f64;
    /// Factors between two time-line coordinates.
    fn factors(&self, t0: f64, t1: f64) -> Factors;
    /// Length on the time-line of a physical time step `dt` taken at coordinate `time`
    /// (Δt itself, or Δln a = H Δt).
    fn timeline_step(&self, dt: f64, time: f64) -> f64;
}

/// A static (non-expanding) box: a = 1, H = 0, every factor is Δt.
#[derive(Clone, Copy, Debug, Default)]
pub struct StaticBox;

impl Expansion for StaticBox {
    fn cosmological(&self) -> bool {
        false
    }
    fn a(&self, _: f64) -> f64 {
        1.0
    }
    fn hubble(&self, _: f64) -> f64 {
        0.0
    }
    fn factors(&self, t0: f64, t1: f64) -> Factors {
        Factors::uniform(t1 - t0)
    }
    fn timeline_step(&self, dt: f64, _: f64) -> f64 {
        dt
    }
}

/// Tabulated comoving background on ln a: the factors are cumulative integrals on a fine
/// uniform ln a grid (trapezoid on ln a, interpolated linearly), as SWIFT tabulates them. Built
/// from any E(a) so that it does not depend on how the cosmology is parametrised.
#[derive(Clone, Debug)]
pub struct Comoving {
    ln_a0: f64,
    dln: f64,
    h0: f64,
    /// Cumulative ∫ from ln a0 of [1/a², a^{−3(γ−1)}, 1/a] × dt/dln a, and of dt/dln a itself.
    drift: Vec<f64>,
    hydro: Vec<f64>,
    grav: Vec<f64>,
    time: Vec<f64>,
    e_of_a: Vec<f64>,
}

impl Comoving {
    /// `e_of_a` is E(a) = H(a)/H0; `h0` the Hubble constant in internal units; the table spans
    /// [a_begin, a_end] with `n` intervals.
    pub fn new(e_of_a: impl Fn(f64) -> f64, h0: f64, gamma: f64, a_begin: f64, a_end: f64, n: usize) -> Self {
        let (l0, l1) = (a_begin.ln(), a_end.ln());
        let dln = (l1 - l0) / n as f64;
        let mut drift = vec![0.0; n + 1];
        let mut hydro = vec![0.0; n + 1];
        let mut grav = vec![0.0; n + 1];
        let mut time = vec![0.0; n + 1];
        let mut es = vec![0.0; n + 1];
        // Integrands per d ln a: dt/dln a = 1/H.
        let f = |l: f64| {
            let a = l.exp();
            let inv_h = 1.0 / (h0 * e_of_a(a));
            [inv_h / (a * a), inv_h * a.powf(-3.0 * (gamma - 1.0)), inv_h / a, e_of_a(a), inv_h]
        };
        let mut prev = f(l0);
        es[0] = prev[3];
        for k in 1..=n {
            // Simpson on each interval (midpoint evaluation), so the tables are accurate to
            // ~(Δln a)⁴ — 1e-12 relative at the default 2¹⁴ intervals.
            let lm = l0 + (k as f64 - 0.5) * dln;
            let l = l0 + k as f64 * dln;
            let (mid, cur) = (f(lm), f(l));
            drift[k] = drift[k - 1] + dln / 6.0 * (prev[0] + 4.0 * mid[0] + cur[0]);
            hydro[k] = hydro[k - 1] + dln / 6.0 * (prev[1] + 4.0 * mid[1] + cur[1]);
            grav[k] = grav[k - 1] + dln / 6.0 * (prev[2] + 4.0 * mid[2] + cur[2]);
            time[k] = time[k - 1] + dln / 6.0 * (prev[4] + 4.0 * mid[4] + cur[4]);
            es[k] = cur[3];
            prev = cur;
        }
        Self { ln_a0: l0, dln, h0, drift, hydro, grav, time, e_of_a: es }
    }

    fn interp(&self, table: &[f64], ln_a: f64) -> f64 {
        let x = ((ln_a - self.ln_a0) / self.dln).clamp(0.0, (table.len() - 1) as f64);
        let k = (x.floor() as usize).min(table.len() - 2);
        let w = x - k as f64;
        table[k] * (1.0 - w) + table[k + 1] * w
    }
}

impl Expansion for Comoving {
    fn cosmological(&self) -> bool {
        true
    }
    fn a(&self, time: f64) -> f64 {
        time.exp()
    }
    fn hubble(&self, a: f64) -> f64 {
        self.h0 * self.interp(&self.e_of_a, a.ln())
    }
    fn factors(&self, t0: f64, t1: f64) -> Factors {
        let d = self.interp(&self.drift, t1) - self.interp(&self.drift, t0);
        Factors { drift: d, kick_hydro: self.interp(&self.hydro, t1) - self.interp(&self.hydro, t0), kick_grav: self.interp(&self.grav, t1) - self.interp(&self.grav, t0), therm: d, time: self.interp(&self.time, t1) - self.interp(&self.time, t0) }
    }
    fn timeline_step(&self, dt: f64, time: f64) -> f64 {
        dt * self.hubble(time.exp())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Einstein–de Sitter: E = a^{−3/2}, so dt/dln a = a^{3/2}/H0 and the factors are closed
    /// forms, e.g. ∫dt/a² = (2/H0)(a1^{−1/2} − a0^{−1/2})·(−1).
    #[test]
    fn eds_factors_match_closed_forms() {
        let gamma = 5.0 / 3.0;
        let c = Comoving::new(|a| a.powf(-1.5), 1.0, gamma, 1.0 / 64.0, 1.0, 1 << 14);
        let (a0, a1) = (0.1f64, 0.5f64);
        let f = c.factors(a0.ln(), a1.ln());
        let drift = 2.0 * (a0.powf(-0.5) - a1.powf(-0.5));
        let grav = 2.0 * (a1.sqrt() - a0.sqrt());
        // hydro: ∫ a^{3/2−3(γ−1)} dln a = ∫ a^{−1/2} dln a for γ = 5/3.
        let hydro = 2.0 * (a0.powf(-0.5) - a1.powf(-0.5));
        // cosmic time: t = (2/3) a^{3/2}/H0
        let time = 2.0 / 3.0 * (a1.powf(1.5) - a0.powf(1.5));
        for (got, want) in [(f.drift, drift), (f.kick_grav, grav), (f.kick_hydro, hydro), (f.time, time)] {
            // Linear interpolation of the cumulative table between knots of Δln a = 2.5e-4:
            // error ~ (Δln a)² × the integrand's curvature ~ 1e-7 relative.
            assert!((got / want - 1.0).abs() < 1e-6, "{got} vs {want}");
        }
        assert!((c.hubble(0.25) - 8.0).abs() < 1e-6);
        assert!((c.timeline_step(1e-3, 0.25f64.ln()) - 8e-3).abs() < 1e-9);
    }
}
