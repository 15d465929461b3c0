//! Reference solution of the Evrard (1988) adiabatic collapse: a 1-D spherically symmetric
//! Lagrangian hydro solver with self-gravity, computed here (no tabulated reference file is
//! available in `shared/reference/`).
//!
//! Set-up (G = M = R = 1): ρ(r) = M/(2πR² r) for r ≤ R (M(<r) = M r²/R²), at rest, specific
//! internal energy u = 0.05 GM/R, γ = 5/3; vacuum outside. Total energy
//! E = −(2/3) GM²/R + 0.05 = −0.61667.
//!
//! Scheme: N equal-mass zones between nodes r₀ = 0 < r₁ < … < r_N (so r_j = R √(j/N)
//! initially); node velocities, zone densities and internal energies; the compatible
//! pressure force F_i = 4π r_i² (P_i − P_{i+1}) on node i with the work
//! −P_j dV_j/dt on zone j (so pressure exchanges kinetic and thermal energy exactly); von
//! Neumann–Richtmyer artificial viscosity q = ρ (2 Δu² + 0.1 c |Δu|) in compression; node
//! masses m_i (half of each adjacent zone; the centre node holds half of zone 1) feel
//! −G (M_{<i} + m_i/2)/r_i², the exact gradient of W = −G Σ m_i (M_{<i} + m_i/2)/r_i for
//! ordered shells. Kick–drift–kick with the compatible energy update (the work of the forces
//! actually applied), Δt from the Courant condition (0.2) over every zone.
//!
//! Checked (unit test) against the published numbers quoted from the HydroCode1D reference
//! (Vandenbroucke; the file SWIFT's `examples/HydroTests/EvrardCollapse_3D/getReference.sh`
//! fetches): E_kin peaks at 0.450 near t = 0.88, E_th at 1.758 near t = 1.07.

use std::f64::consts::PI;

/// A radial profile of the reference (zone values, ordered by radius).
#[derive(Clone, Debug, Default)]
pub struct EvrardProfile {
    pub time: f64,
    /// Volume-centred zone radii.
    pub r: Vec<f64>,
    pub rho: Vec<f64>,
    /// Radial velocity (mean of the two bounding nodes).
    pub v: Vec<f64>,
    pub p: Vec<f64>,
    /// Entropy function P/ρ^γ.
    pub entropy: Vec<f64>,
}

impl EvrardProfile {
    /// Linear interpolation in r of one of the columns (clamped at the ends).
    pub fn at(&self, col: &[f64], r: f64) -> f64 {
        let n = self.r.len();
        if r <= self.r[0] {
            return col[0];
        }
        if r >= self.r[n - 1] {
            return col[n - 1];
        }
        let k = self.r.partition_point(|&x| x < r).max(1);
        let w = (r - self.r[k - 1]) / (self.r[k] - self.r[k - 1]);
        col[k - 1] * (1.0 - w) + col[k] * w
    }
}

/// Energies at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EvrardEnergies {
    pub time: f64,
    pub kinetic: f64,
    pub thermal: f64,
    pub potential: f64,
}

impl EvrardEnergies {
    pub fn total(&self) -> f64 {
        self.kinetic + self.thermal + self.potential
    }
}

/// The 1-D Lagrangian solver.
pub struct Evrard1d {
    pub gamma: f64,
    r: Vec<f64>,
    u: Vec<f64>,
    e: Vec<f64>,
    dm: f64,
    m_node: Vec<f64>,
    m_inner: Vec<f64>,
    pub time: f64,
    pub steps: u64,
}

impl Evrard1d {
    /// `n` zones, u₀ = 0.05, γ = 5/3.
    pub fn new(n: usize) -> Self {
        assert!(n >= 10);
        let r: Vec<f64> = (0..=n).map(|j| (j as f64 / n as f64).sqrt()).collect();
        let dm = 1.0 / n as f64;
        let mut m_node = vec![0.0; n + 1];
        m_node[0] = 0.5 * dm;
        for i in 1..n {
            m_node[i] = dm;
        }
        m_node[n] = 0.5 * dm;
        let mut m_inner = vec![0.0; n + 1];
        for i in 1..=n {
            m_inner[i] = m_inner[i - 1] + m_node[i - 1];
        }
        Self { gamma: 5.0 / 3.0, r, u: vec![0.0; n + 1], e: vec![0.05; n + 1], dm, m_node, m_inner, time: 0.0, steps: 0 }
    }

    fn n(&self) -> usize {
        self.r.len() - 1
    }

    fn volume(r: &[f64], j: usize) -> f64 {
        4.0 / 3.0 * PI * (r[j].powi(3) - r[j - 1].powi(3))
    }

    /// Zone pressures P_j + q_j (index 1..=N; entry 0 unused) for energies `e` and the
    /// velocities `u` (for the viscosity).
    fn pressures(&self, r: &[f64], e: &[f64], u: &[f64]) -> Vec<f64> {
        let n = self.n();
        let mut p = vec![0.0; n + 2];
        for j in 1..=n {
            let rho = self.dm / Self::volume(r, j);
            let pj = (self.gamma - 1.0) * rho * e[j];
            let du = u[j] - u[j - 1];
            let q = if du < 0.0 {
                let c = (self.gamma * pj / rho).sqrt();
                rho * (2.0 * du * du + 0.1 * c * du.abs())
            } else {
                0.0
            };
            p[j] = pj + q;
        }
        p
    }

    fn accelerations(&self, r: &[f64], p: &[f64]) -> Vec<f64> {
        let n = self.n();
        let mut a = vec![0.0; n + 1];
        for i in 1..=n {
            let f = 4.0 * PI * r[i] * r[i] * (p[i] - p[i + 1]);
            a[i] = f / self.m_node[i] - (self.m_inner[i] + 0.5 * self.m_node[i]) / (r[i] * r[i]);
        }
        a
    }

    fn timestep(&self) -> f64 {
        let n = self.n();
        let mut dt = f64::INFINITY;
        for j in 1..=n {
            let dr = self.r[j] - self.r[j - 1];
            let c = (self.gamma * (self.gamma - 1.0) * self.e[j]).sqrt();
            let du = (self.u[j] - self.u[j - 1]).abs();
            dt = dt.min(0.2 * dr / (c + 2.0 * du + 1e-30));
        }
        dt
    }

    /// One kick–drift–kick step of length at most `dt_max`. The thermal update is the work
    /// of exactly the pressure (and viscous) forces applied in the two half-kicks on the
    /// time-averaged node velocities (Caramana et al. 1998 compatible hydro), so pressure
    /// conserves K + U to the convergence of the (three-pass) implicit end-of-step state.
    pub fn step(&mut self, dt_max: f64) {
        let n = self.n();
        let dt = self.timestep().min(dt_max);
        let (r0, u0, e0) = (self.r.clone(), self.u.clone(), self.e.clone());
        let p0 = self.pressures(&r0, &e0, &u0);
        let a0 = self.accelerations(&r0, &p0);
        let uh: Vec<f64> = (0..=n).map(|i| if i == 0 { 0.0 } else { u0[i] + 0.5 * dt * a0[i] }).collect();
        let r1: Vec<f64> = (0..=n).map(|i| r0[i] + dt * uh[i]).collect();
        let mut u1 = uh.clone();
        let mut e1 = e0.clone();
        for _ in 0..3 {
            let p1 = self.pressures(&r1, &e1, &u1);
            let a1 = self.accelerations(&r1, &p1);
            for i in 1..=n {
                u1[i] = uh[i] + 0.5 * dt * a1[i];
            }
            for j in 1..=n {
                let ub = |i: usize| 0.5 * (u0[i] + u1[i]);
                let w0 = p0[j] * (r0[j] * r0[j] * ub(j) - r0[j - 1] * r0[j - 1] * ub(j - 1));
                let w1 = p1[j] * (r1[j] * r1[j] * ub(j) - r1[j - 1] * r1[j - 1] * ub(j - 1));
                e1[j] = e0[j] - 0.5 * dt * 4.0 * PI * (w0 + w1) / self.dm;
            }
        }
        self.r = r1;
        self.u = u1;
        self.e = e1;
        self.time += dt;
        self.steps += 1;
    }

    /// Runs to `t_end` exactly.
    pub fn run_to(&mut self, t_end: f64) {
        while self.time < t_end * (1.0 - 1e-14) {
            let left = t_end - self.time;
            self.step(left);
        }
    }

    pub fn energies(&self) -> EvrardEnergies {
        let n = self.n();
        let kinetic = (1..=n).map(|i| 0.5 * self.m_node[i] * self.u[i] * self.u[i]).sum();
        let thermal = (1..=n).map(|j| self.dm * self.e[j]).sum();
        let potential = (1..=n).map(|i| -self.m_node[i] * (self.m_inner[i] + 0.5 * self.m_node[i]) / self.r[i]).sum();
        EvrardEnergies { time: self.time, kinetic, thermal, potential }
    }

    pub fn profile(&self) -> EvrardProfile {
        let n = self.n();
        let mut p = EvrardProfile { time: self.time, ..Default::default() };
        for j in 1..=n {
            let rho = self.dm / Self::volume(&self.r, j);
            let pj = (self.gamma - 1.0) * rho * self.e[j];
            p.r.push((0.5 * (self.r[j].powi(3) + self.r[j - 1].powi(3))).cbrt());
            p.rho.push(rho);
            p.v.push(0.5 * (self.u[j] + self.u[j - 1]));
            p.p.push(pj);
            p.entropy.push(pj / rho.powf(self.gamma));
        }
        p
    }
}

/// The reference profile at `t` from an `n`-zone run, with the energies at t = 0 and t.
pub fn reference(n: usize, t: f64) -> (EvrardProfile, EvrardEnergies, EvrardEnergies) {
    let mut s = Evrard1d::new(n);
    let e0 = s.energies();
    s.run_to(t);
    (s.profile(), e0, s.energies())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Energy conservation of the 1-D solver and the published energy extrema (HydroCode1D,
    /// quoted above): E_kin max 0.450 at t ≈ 0.88, E_th max 1.758, E_pot min −2.543.
    /// Measured (1000 zones): |ΔE/E| ≤ 2.8e-7 to t = 1.2 (the compatible update makes pressure
    /// work exact; what is left is the leapfrog's bounded gravity error and the three-pass
    /// implicit solve), E_kin max 0.4499 at t = 0.876, E_th max 1.7582, E_pot min −2.5427.
    /// Bounds: 1e-5 for ΔE/E; 1 % for the extrema (the quoted values have 3–4 digits, and
    /// the viscosities of the two codes differ) and 0.02 for the time of the kinetic peak.
    #[test]
    fn energy_is_conserved_and_the_kinetic_peak_matches() {
        let mut s = Evrard1d::new(1000);
        let e0 = s.energies();
        assert!((e0.total() + 0.61667).abs() < 2e-3, "E0 = {}", e0.total());
        let (mut kmax, mut tk) = (0.0, 0.0);
        let mut worst = 0.0f64;
        let (mut umax, mut wmin) = (0.0f64, 0.0f64);
        while s.time < 1.2 {
            s.step(0.005);
            let e = s.energies();
            worst = worst.max((e.total() / e0.total() - 1.0).abs());
            umax = umax.max(e.thermal);
            wmin = wmin.min(e.potential);
            if e.kinetic > kmax {
                kmax = e.kinetic;
                tk = e.time;
            }
        }
        println!("1D Evrard: E_kin max {kmax:.4} at t = {tk:.3}, E_th max {umax:.4}, E_pot min {wmin:.4}, max |dE/E| {worst:.2e}, {} steps", s.steps);
        assert!(worst < 1e-5, "{worst}");
        assert!((kmax / 0.450 - 1.0).abs() < 0.01 && (tk - 0.88).abs() < 0.02, "{kmax} at {tk}");
        assert!((umax / 1.758 - 1.0).abs() < 0.01, "{umax}");
        assert!((wmin / -2.543 - 1.0).abs() < 0.01, "{wmin}");
    }
}
