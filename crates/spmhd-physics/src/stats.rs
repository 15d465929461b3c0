//! Conservation diagnostics for the statistics file (SWIFT `statistics.txt` analogue).

use spmhd_core::particles::{Particles, Vec3};

/// Global sums at one instant (non-cosmological, internal units).
#[derive(Clone, Debug, Default)]
pub struct Totals {
    pub time: f64,
    pub step: u64,
    pub mass: f64,
    pub momentum: Vec3,
    pub e_kin: f64,
    pub e_therm: f64,
    pub e_mag: f64,
    /// E_tot = E_kin + E_therm + E_mag (SWIFT's total; the Dedner scalar's energy is apart).
    pub e_tot: f64,
    /// Energy of the Dedner scalar, Σ m (ψ/c_h)² / (2 μ₀ ρ) (Tricco & Price 2012 eq. 25):
    /// hyperbolic cleaning trades it with E_mag, the parabolic term damps it. Not in E_tot.
    pub e_psi: f64,
    /// Mean and max h|∇·B|/|B| over particles with |B| > 0.1 B_rms.
    pub mean_r0: f64,
    pub max_r0: f64,
    pub cross_helicity: f64,
    pub b_rms: f64,
    pub div_b_rel_max: f64,
    /// Stellar mass.
    pub m_stars: f64,
    /// Cumulative energy radiated (cooling minus floor heating) and injected by feedback.
    pub e_radiated: f64,
    pub e_feedback: f64,
}

impl Totals {
    pub const COLUMNS: [&'static str; 20] = [
        "Step", "Time", "Mass", "Px", "Py", "Pz", "Ekin", "Etherm", "Emag", "Etot", "MeanR0", "MaxR0", "CrossHelicity", "Brms", "MaxRelDivB", "Pnorm", "Mstars", "Eradiated", "Efeedback", "Epsi",
    ];
    pub fn row(&self) -> Vec<f64> {
        vec![
            self.step as f64,
            self.time,
            self.mass,
            self.momentum.x,
            self.momentum.y,
            self.momentum.z,
            self.e_kin,
            self.e_therm,
            self.e_mag,
            self.e_tot,
            self.mean_r0,
            self.max_r0,
            self.cross_helicity,
            self.b_rms,
            self.div_b_rel_max,
            self.momentum.norm(),
            self.m_stars,
            self.e_radiated,
            self.e_feedback,
            self.e_psi,
        ]
    }
}

/// Computes the totals from predicted (drifted) quantities at the current time.
pub fn totals(p: &Particles, mu_0: f64) -> Totals {
    let g = &p.gas;
    let mut t = Totals::default();
    for i in 0..g.len() {
        let m = g.mass[i];
        t.mass += m;
        t.momentum += m * g.v[i];
        t.e_kin += 0.5 * m * g.v[i].norm_squared();
        t.e_therm += m * g.u[i];
    }
    for i in 0..p.dm.len() {
        let m = p.dm.mass[i];
        t.mass += m;
        t.momentum += m * p.dm.v_full[i];
        t.e_kin += 0.5 * m * p.dm.v_full[i].norm_squared();
    }
    for i in 0..p.stars.len() {
        let m = p.stars.mass[i];
        t.mass += m;
        t.m_stars += m;
        t.momentum += m * p.stars.v_full[i];
        t.e_kin += 0.5 * m * p.stars.v_full[i].norm_squared();
    }
    if let Some(mhd) = g.mhd.as_ref() {
        let n = g.len().max(1) as f64;
        let mut b2sum = 0.0;
        for i in 0..g.len() {
            let b = mhd.b_over_rho[i] * g.rho[i];
            b2sum += b.norm_squared();
            t.e_mag += 0.5 * g.mass[i] * b.norm_squared() / (g.rho[i] * mu_0);
            t.cross_helicity += g.mass[i] * g.v[i].dot(&mhd.b_over_rho[i]);
            if let Some(p) = mhd.psi_over_ch.get(i) {
                t.e_psi += 0.5 * g.mass[i] * p * p / (g.rho[i] * mu_0);
            }
        }
        t.b_rms = (b2sum / n).sqrt();
        let (mut sum, mut cnt, mut max) = (0.0, 0usize, 0.0f64);
        for i in 0..g.len() {
            let b = (mhd.b_over_rho[i] * g.rho[i]).norm();
            if b > 0.1 * t.b_rms && b > 0.0 {
                let r0 = g.h[i] * mhd.div_b[i].abs() / b;
                sum += r0;
                cnt += 1;
                max = max.max(r0);
            }
        }
        t.mean_r0 = if cnt > 0 { sum / cnt as f64 } else { 0.0 };
        t.max_r0 = max;
        t.div_b_rel_max = max;
    }
    t.e_tot = t.e_kin + t.e_therm + t.e_mag;
    t
}
