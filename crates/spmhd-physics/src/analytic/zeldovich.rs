//! Zel'dovich (1970) pancake: a single plane-wave perturbation in an Einstein–de Sitter
//! universe, exact for pressureless matter until the first caustic (Bryan et al. 1995;
//! Springel 2010 eqs. 127–130; set-up of SWIFT's `examples/Cosmology/ZeldovichPancake_3D`,
//! spmhd-validation.md §3e).
//!
//! With the Lagrangian coordinate q ∈ [−λ/2, λ/2) (caustic at q = 0), k = 2π/λ and
//! A(z) = (1 + z_c)/(1 + z) (the growing mode D ∝ a of EdS, normalised so that A = 1 at the
//! caustic redshift z_c):
//!
//! * comoving position x(q, z) = q − A sin(kq)/k;
//! * comoving density ρ(q, z) = ρ̄ / (1 − A cos kq);
//! * peculiar velocity v(q, z) = a dx/dt = −H₀ (1 + z_c) sin(kq) / (k √(1 + z));
//! * temperature (adiabatic, uniform entropy): T = T_i [((1+z)/(1+z_i))³ ρ/ρ̄]^{2/3} — the
//!   gas starts at T_i (ρ_i/ρ̄)^{2/3}, SWIFT's convention;
//! * flux freezing in the 1-D compression: a field perpendicular to k keeps B/ρ, so the
//!   comoving field a²B_phys = B₀ ρ/ρ̄; a field along k stays B₀.
//!
//! Valid for z > z_c only (A < 1: no shell crossing).

use std::f64::consts::PI;

/// One pancake: wavelength, caustic and initial redshift, initial temperature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zeldovich {
    /// Comoving wavelength λ (= the box side).
    pub lambda: f64,
    pub z_c: f64,
    pub z_i: f64,
    /// Temperature T_i of the mean-density gas at z_i (K).
    pub t_i: f64,
    pub gamma: f64,
}

impl Zeldovich {
    /// SWIFT's set-up: λ = 64 h⁻¹ Mpc, z_c = 1, z_i = 100, T_i = 100 K, γ = 5/3.
    pub fn swift(lambda: f64) -> Self {
        Self { lambda, z_c: 1.0, z_i: 100.0, t_i: 100.0, gamma: 5.0 / 3.0 }
    }

    pub fn k(&self) -> f64 {
        2.0 * PI / self.lambda
    }

    /// Growth amplitude A(z) = (1 + z_c)/(1 + z).
    pub fn amplitude(&self, z: f64) -> f64 {
        (1.0 + self.z_c) / (1.0 + z)
    }

    /// Comoving position of Lagrangian coordinate q (relative to the caustic plane).
    pub fn position(&self, q: f64, z: f64) -> f64 {
        q - self.amplitude(z) * (self.k() * q).sin() / self.k()
    }

    /// Comoving density in units of the mean.
    pub fn density_contrast(&self, q: f64, z: f64) -> f64 {
        1.0 / (1.0 - self.amplitude(z) * (self.k() * q).cos())
    }

    /// Peculiar velocity a dx/dt for a Hubble constant `h0` (in velocity per length units of
    /// λ, e.g. km/s/Mpc with λ in Mpc).
    pub fn peculiar_velocity(&self, q: f64, z: f64, h0: f64) -> f64 {
        -h0 * (1.0 + self.z_c) / (1.0 + z).sqrt() * (self.k() * q).sin() / self.k()
    }

    /// Temperature (K) of the pre-caustic adiabatic solution.
    pub fn temperature(&self, q: f64, z: f64) -> f64 {
        let r = ((1.0 + z) / (1.0 + self.z_i)).powi(3) * self.density_contrast(q, z);
        self.t_i * r.powf(self.gamma - 1.0)
    }

    /// Lagrangian coordinate q of comoving position x (relative to the caustic plane, in
    /// [−λ/2, λ/2)): Newton iteration on x = q − A sin(kq)/k (monotonic for A < 1).
    pub fn lagrangian(&self, x: f64, z: f64) -> f64 {
        let (a, k) = (self.amplitude(z), self.k());
        let x = (x + 0.5 * self.lambda).rem_euclid(self.lambda) - 0.5 * self.lambda;
        let mut q = x;
        for _ in 0..100 {
            let f = q - a * (k * q).sin() / k - x;
            let d = 1.0 - a * (k * q).cos();
            let dq = f / d;
            q -= dq;
            if dq.abs() < 1e-14 * self.lambda {
                break;
            }
        }
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference numbers of spmhd-validation.md §3e (computed there from the formulas).
    #[test]
    fn reference_numbers() {
        let z = Zeldovich::swift(64.0);
        for (zz, rmax) in [(3.0, 2.0), (2.0, 3.0), (1.5, 5.0)] {
            assert!((z.density_contrast(0.0, zz) - rmax).abs() < 1e-12, "z = {zz}");
        }
        // Velocity amplitude 100 km/s/Mpc × 2 × 64/(2π) Mpc / √(1+z): 1440.6 km/s at z = 1.
        let vmax = -z.peculiar_velocity(16.0, 1.0, 100.0);
        assert!((vmax - 1440.6).abs() < 0.1, "{vmax}");
        // Mean-density temperature at z = 1: 100 K × (2/101)².
        let t = z.temperature(16.0, 1.0);
        assert!((t / (100.0 * (2.0f64 / 101.0).powi(2)) - 1.0).abs() < 1e-12, "{t}");
        // The Lagrangian inverse.
        for q in [-31.0, -5.0, 0.0, 0.3, 17.0] {
            let x = z.position(q, 1.5);
            assert!((z.lagrangian(x, 1.5) - q).abs() < 1e-10, "q = {q}");
        }
    }
}
