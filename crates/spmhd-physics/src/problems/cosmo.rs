//! Scenes of the cosmology and gravity validation problems (issue 4): the Zel'dovich pancake
//! (hydro or MHD, EdS), a dark-matter-only ΛCDM box for the linear-growth test, and the
//! Evrard (1988) collapse with open boundaries. The uniform expanding box is the built-in
//! `cosmo-box` scene ([`crate::ics::cosmo`]) with σ8 → 0.

use crate::analytic::zeldovich::Zeldovich;
use crate::ics::cosmo::{cosmo_box_with_info, microgauss_to_internal, CosmoBoxInfo, CosmoBoxParams, FieldKind};
use crate::scene::Scene;
use spmhd_core::cosmology::{Cosmology, CosmologyParams};
use spmhd_core::neighbours::Domain;
use spmhd_core::particles::{Gas, Particles, Vec3};
use spmhd_core::units::{cgs, UnitSystem};

/// Einstein–de Sitter background with h = 1, all matter baryonic (the pancake is gas only).
pub fn eds(a_begin: f64, a_end: f64) -> CosmologyParams {
    CosmologyParams { h: 1.0, a_begin, a_end, omega_cdm: 0.0, omega_b: 1.0, omega_lambda: 0.0, omega_r: 0.0, omega_m: None, w_0: -1.0, w_a: 0.0 }
}

/// Orientation of the pancake's seed field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PancakeField {
    /// Pure hydro.
    None,
    /// B ∥ ŷ, perpendicular to the collapse (comoving B_y = B₀ ρ/ρ̄, flux freezing).
    Perpendicular,
    /// B ∥ x̂, along the collapse (comoving B_x = B₀ unchanged).
    Parallel,
    /// B at 45° in the x–y plane, (x̂ + ŷ) B₀/√2 at the mean density: both cases in one run
    /// (the kinematic induction of a 1-D compression acts on B_x and B_y independently, so
    /// comoving B_x = B₀/√2 and B_y = (B₀/√2) ρ/ρ̄).
    Oblique,
}

/// The Zel'dovich pancake set-up (spmhd-validation.md §3e; SWIFT ZeldovichPancake_3D).
#[derive(Clone, Debug, PartialEq)]
pub struct PancakeParams {
    /// Particles per side (n³ gas particles on a cubic lattice in Lagrangian space).
    pub n: usize,
    /// Box side = wavelength, in Mpc (h = 1, so 64 Mpc = 64 h⁻¹ Mpc).
    pub box_size_mpc: f64,
    pub solution: Zeldovich,
    pub field: PancakeField,
    /// Comoving field a²B_phys in µG.
    pub b0_microgauss: f64,
    /// Scale factor at which the run ends (t_end of the scene).
    pub a_end: f64,
    pub units: UnitSystem,
}

impl Default for PancakeParams {
    fn default() -> Self {
        Self { n: 16, box_size_mpc: 64.0, solution: Zeldovich::swift(64.0), field: PancakeField::None, b0_microgauss: 1e-2, a_end: 0.4, units: UnitSystem::default() }
    }
}

/// Mean molecular weight of the pancake's temperature ↔ u conversion (SWIFT's makeIC uses
/// u = k T / ((γ−1) m_H), i.e. μ = 1).
pub const PANCAKE_MU: f64 = 1.0;

/// Builds the pancake at z_i: n³ particles at Lagrangian lattice sites q (cell centres),
/// displaced to x(q, z_i) along x with the Zel'dovich velocities, the caustic plane at
/// x = L/2. Internal (SWIFT) variables: v = a v_pec, comoving ρ and u_c = a^{3(γ−1)} u_phys,
/// B_c = a^{3γ/2−2} (a²B_phys). Particle `id − 1` = (i n + j) n + k with q_x from i.
///
/// For the vector-potential scheme (`mhd::vector_potential`) the MHD scenes also carry the
/// comoving potential of B − ⟨B⟩ in `gas.mhd.a_vec`: with the Zel'dovich displacement
/// ψ(q) = x(q) − q and δ = ρ/ρ̄ = dq/dx = 1/(1 + ψ′), the flux-frozen B_y = B_{0,y} δ has
/// B_y − B_{0,y} = −∂_x A_z for A_z = B_{0,y} ψ(q) (since −ψ′/(1 + ψ′) = δ − 1), so
/// **A = a^{3γ/2−2} B_{0,y} ψ(q) ẑ**; ψ is periodic (a sine), and so is A. Its Lagrangian
/// rate dA_z/dt = B_{0,y} v_x is exactly the v × B_ext term of the scheme's dA/dτ (module docs
/// there), so the potential keeps describing the flux-frozen field as the pancake collapses.
pub fn zeldovich_pancake(p: &PancakeParams) -> Result<Scene, String> {
    let z = &p.solution;
    if p.n < 4 {
        return Err(format!("pancake resolution {} must be at least 4", p.n));
    }
    let a_i = 1.0 / (1.0 + z.z_i);
    if !(p.a_end > a_i && p.a_end < 1.0 / (1.0 + z.z_c)) {
        return Err(format!("a_end = {} must lie between a_i = {a_i} and the caustic a_c = {} (the solution holds before the caustic only)", p.a_end, 1.0 / (1.0 + z.z_c)));
    }
    let units = &p.units;
    let cosmo = Cosmology::new(eds(a_i, p.a_end), units, z.gamma)?;
    let l_fac = cgs::MEGAPARSEC / units.length;
    let l = p.box_size_mpc * l_fac;
    let sol = Zeldovich { lambda: l, ..*z };
    let n = p.n;
    let total = n * n * n;
    let dx = l / n as f64;
    let rho_bar = cosmo.critical_density_0();
    let mass = rho_bar * dx * dx * dx;
    let h0 = cosmo.hubble(1.0);
    let z_i = z.z_i;
    let mhd = p.field != PancakeField::None;
    let mut gas = Gas::new(total, mhd);
    let mut b = Vec::with_capacity(if mhd { total } else { 0 });
    let mut a_vec = Vec::with_capacity(if mhd { total } else { 0 });
    let b0 = microgauss_to_internal(p.b0_microgauss, units);
    let b_c_factor = a_i.powf(1.5 * z.gamma - 2.0);
    let k_b = units.boltzmann_k();
    let m_h = units.proton_mass();
    let domain = Domain::periodic(Vec3::new(l, l, l));
    for i in 0..n {
        let q = -0.5 * l + (i as f64 + 0.5) * dx;
        let x = sol.position(q, z_i) + 0.5 * l;
        let v = a_i * sol.peculiar_velocity(q, z_i, h0);
        let delta = sol.density_contrast(q, z_i);
        let t = sol.temperature(q, z_i);
        let psi = sol.position(q, z_i) - q;
        let u_c = a_i.powf(3.0 * (z.gamma - 1.0)) * k_b * t / ((z.gamma - 1.0) * PANCAKE_MU * m_h);
        for j in 0..n {
            for k in 0..n {
                let idx = (i * n + j) * n + k;
                let mut pos = Vec3::new(x, (j as f64 + 0.5) * dx, (k as f64 + 0.5) * dx);
                domain.wrap(&mut pos);
                gas.x[idx] = pos;
                gas.v[idx] = Vec3::new(v, 0.0, 0.0);
                gas.v_full[idx] = gas.v[idx];
                gas.mass[idx] = mass;
                gas.rho[idx] = rho_bar * delta;
                gas.h[idx] = super::H_GUESS_ETA * dx / delta.cbrt();
                gas.u[idx] = u_c;
                gas.u_full[idx] = u_c;
                gas.id[idx] = (idx + 1) as u64;
                // (B, B_{0,y}) of the field variant.
                let (field, b0y) = match p.field {
                    PancakeField::None => continue,
                    PancakeField::Perpendicular => (Vec3::new(0.0, b0 * delta, 0.0), b0),
                    PancakeField::Parallel => (Vec3::new(b0, 0.0, 0.0), 0.0),
                    PancakeField::Oblique => (Vec3::new(b0, b0 * delta, 0.0) * std::f64::consts::FRAC_1_SQRT_2, b0 * std::f64::consts::FRAC_1_SQRT_2),
                };
                b.push(field * b_c_factor);
                a_vec.push(Vec3::new(0.0, 0.0, b0y * psi * b_c_factor));
            }
        }
    }
    if let Some(m) = gas.mhd.as_mut() {
        m.a_vec = a_vec;
    }
    Ok(Scene {
        name: format!("zeldovich pancake ({n}^3, {:?} field, z_c = {}, z_i = {})", p.field, z.z_c, z.z_i),
        particles: Particles { gas, ..Default::default() },
        domain,
        gamma: z.gamma,
        b_initial: mhd.then_some(b),
        t_end: p.a_end,
        mu_0: units.mu_0(),
    })
}

/// A dark-matter-only ΛCDM box for the linear-growth test: the `cosmo-box` Zel'dovich ICs
/// (EH98 spectrum) with the gas removed and its mass given to the dark matter, so that the
/// particles carry Ω_m = Ω_cdm + Ω_b.
pub fn dark_matter_box(p: &CosmoBoxParams) -> Result<(Scene, CosmoBoxInfo), String> {
    let p = CosmoBoxParams { field: FieldKind::None, ..p.clone() };
    let (mut scene, info) = cosmo_box_with_info(&p)?;
    let f = p.cosmology.omega_m() / p.cosmology.omega_cdm;
    for m in scene.particles.dm.mass.iter_mut() {
        *m *= f;
    }
    scene.particles.gas = Gas::new(0, false);
    scene.b_initial = None;
    scene.name = format!("dark-matter box (L = {} cMpc, {}^3, z = {}, seed {})", p.box_size_mpc, p.n, p.z_start, p.seed);
    Ok((scene, info))
}

/// Internal energy of the Evrard sphere (G M / R).
pub const EVRARD_U: f64 = 0.05;
/// End time of the profile comparison.
pub const EVRARD_T_END: f64 = 0.8;

/// Evrard (1988) collapse, G = M = R = 1: ρ = 1/(2π r) for r ≤ 1, u = 0.05, at rest, γ = 5/3,
/// open boundaries, centred on the origin. Particles: the sites of a cubic lattice with
/// `n_cells` cells across [−1, 1]³ inside the unit sphere, stretched radially r → r^{3/2}
/// (which maps the uniform M(<r) ∝ r³ onto M(<r) = r²), equal masses 1/N. A uniform weak
/// field B = `bz` ẑ (physical, μ0 = 1) is added when `bz` > 0 (MHD fields allocated).
pub fn evrard(n_cells: usize, bz: f64) -> Scene {
    let d = 2.0 / n_cells as f64;
    let mut pos = Vec::new();
    for i in 0..n_cells {
        for j in 0..n_cells {
            for k in 0..n_cells {
                let x = Vec3::new(-1.0 + (i as f64 + 0.5) * d, -1.0 + (j as f64 + 0.5) * d, -1.0 + (k as f64 + 0.5) * d);
                let r = x.norm();
                if r < 1.0 {
                    pos.push(x * r.sqrt());
                }
            }
        }
    }
    let n = pos.len();
    let mhd = bz > 0.0;
    let mut gas = Gas::new(n, mhd);
    let m = 1.0 / n as f64;
    for (i, x) in pos.iter().enumerate() {
        let r = x.norm().max(0.5 * d);
        let rho = 1.0 / (2.0 * std::f64::consts::PI * r);
        gas.x[i] = *x;
        gas.mass[i] = m;
        gas.rho[i] = rho;
        gas.h[i] = super::H_GUESS_ETA * (m / rho).cbrt();
        gas.u[i] = EVRARD_U;
        gas.u_full[i] = EVRARD_U;
    }
    Scene {
        name: format!("evrard collapse (N = {n}, Bz = {bz})"),
        particles: Particles { gas, ..Default::default() },
        domain: Domain { size: Vec3::new(2.0, 2.0, 2.0), periodic: false },
        gamma: 5.0 / 3.0,
        b_initial: mhd.then(|| vec![Vec3::new(0.0, 0.0, bz); n]),
        t_end: EVRARD_T_END,
        mu_0: 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pancake_initial_state_matches_the_solution() {
        let p = PancakeParams { n: 8, field: PancakeField::Perpendicular, ..Default::default() };
        let s = zeldovich_pancake(&p).unwrap();
        let g = &s.particles.gas;
        assert_eq!(g.len(), 512);
        let l = s.domain.size.x;
        assert!((l - 64.0).abs() < 1e-9, "box {l} Mpc");
        // Mass: ρ_crit(h = 1) = 2.775e11 M☉/Mpc³ = 27.75 internal; × (8 Mpc)³.
        assert!((g.mass[0] / (27.754 * 512.0) - 1.0).abs() < 1e-3, "{}", g.mass[0]);
        // Velocity amplitude at z_i: 2037.2/√101 km/s × a_i (internal v = a v_pec).
        let vmax = g.v.iter().map(|v| v.x.abs()).fold(0.0, f64::max);
        // Nearest lattice sites to q = ±λ/4 are q = ±12, ±20 Mpc: sin(kq) = 0.9239.
        let amp = 2037.18 / 101f64.sqrt() / 101.0;
        assert!((vmax / (amp * 0.92388) - 1.0).abs() < 1e-3, "{vmax} vs {}", amp * 0.92388);
        let b = s.b_initial.as_ref().unwrap();
        let a: f64 = 1.0 / 101.0;
        let b0 = microgauss_to_internal(1e-2, &UnitSystem::default()) * a.powf(0.5);
        for i in 0..g.len() {
            assert!((b[i].y / (b0 * g.rho[i] / 27.754) - 1.0).abs() < 1e-3);
        }
        // The vector potential: −ΔA_z/Δx between neighbouring particle planes equals
        // B_y − B_{0,y} = B_{0,y}(δ − 1) at their midpoint up to the central-difference error
        // of the sine ψ (sinc(kΔq/2) = 0.974 at 8³, and O(δ − 1) ≈ 2 % from Δx ≠ Δq): checked
        // to 5 % of the largest |B_{0,y}(δ − 1)| (a wrong sign or a missing a^{3γ/2−2} fail).
        let m = g.mhd.as_ref().unwrap();
        assert_eq!(m.a_vec.len(), g.len());
        let n = p.n;
        let l = s.domain.size.x;
        let mut worst = (0.0f64, 0.0f64);
        for i in 0..n - 1 {
            let (lo, hi) = (i * n * n, (i + 1) * n * n);
            let dx = g.x[hi].x - g.x[lo].x;
            let by_minus_mean = -(m.a_vec[hi].z - m.a_vec[lo].z) / dx;
            let q_mid = -0.5 * l + (i as f64 + 1.0) * (l / n as f64);
            let want = b0 * (p.solution.density_contrast(q_mid, p.solution.z_i) - 1.0);
            worst = (worst.0.max((by_minus_mean - want).abs()), worst.1.max(want.abs()));
            assert!(m.a_vec[lo].x == 0.0 && m.a_vec[lo].y == 0.0);
        }
        assert!(worst.1 > 0.0 && worst.0 < 0.05 * worst.1, "{worst:?}");
    }

    #[test]
    fn evrard_sphere_has_the_1_over_r_profile() {
        let s = evrard(24, 0.0);
        let g = &s.particles.gas;
        let n = g.len() as f64;
        // Enclosed mass M(<r) = r² at r = 0.5: a quarter of the particles.
        let inside = g.x.iter().filter(|x| x.norm() < 0.5).count() as f64;
        assert!((inside / n - 0.25).abs() < 0.01, "{}", inside / n);
        assert!((g.mass.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(g.x.iter().all(|x| x.norm() < 1.0));
    }
}
