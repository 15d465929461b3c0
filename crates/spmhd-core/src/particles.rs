//! Structure-of-arrays particle storage.
//!
//! Gas carries the SPHENIX hydro fields; MHD fields live in an `Option<MhdFields>` that is
//! `None` (nothing allocated, no MHD loop code run) in a pure-hydro scene. "Full" quantities are
//! the kicked values (SWIFT's `xpart`), the others are predicted (drifted) values used in the
//! interaction loops.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

pub type Vec3 = Vector3<f64>;
pub type Mat3 = Matrix3<f64>;

/// Per-particle time-stepping state on the integer time-line.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TimeState {
    /// Time bin: the step is 2^bin ticks.
    pub bin: Vec<u8>,
    /// Start of the current step (ticks).
    pub ti_begin: Vec<u64>,
    /// Tick up to which the "full" (kicked) quantities have been integrated.
    pub ti_kick: Vec<u64>,
}

impl TimeState {
    pub fn new(n: usize) -> Self {
        Self { bin: vec![0; n], ti_begin: vec![0; n], ti_kick: vec![0; n] }
    }
    #[inline]
    pub fn ti_end(&self, i: usize) -> u64 {
        self.ti_begin[i] + (1u64 << self.bin[i])
    }
    pub fn len(&self) -> usize {
        self.bin.len()
    }
    pub fn is_empty(&self) -> bool {
        self.bin.is_empty()
    }
}

/// Gas particles (PartType0).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Gas {
    pub id: Vec<u64>,
    /// Comoving positions.
    pub x: Vec<Vec3>,
    /// Predicted velocity (internal: a² dx/dt).
    pub v: Vec<Vec3>,
    /// Kicked velocity (leapfrog half-step velocity between kicks).
    pub v_full: Vec<Vec3>,
    /// Hydrodynamic acceleration.
    pub a_hydro: Vec<Vec3>,
    /// Gravitational acceleration (zero without gravity).
    pub a_grav: Vec<Vec3>,
    pub mass: Vec<f64>,
    /// Smoothing length h (support H = γ_K h).
    pub h: Vec<f64>,
    pub dh_dt: Vec<f64>,
    /// Predicted specific internal energy (comoving).
    pub u: Vec<f64>,
    pub u_full: Vec<f64>,
    pub du_dt: Vec<f64>,
    pub rho: Vec<f64>,
    pub pressure: Vec<f64>,
    pub sound_speed: Vec<f64>,
    /// Grad-h term f_i = (1 + h/(3ρ) ∂ρ/∂h)⁻¹ (SWIFT `force.f`).
    pub f_gradh: Vec<f64>,
    /// Neighbour number estimate n_i h^3 (for the η iteration).
    pub n_ngb: Vec<f64>,
    /// Maximal signal velocity over neighbours.
    pub v_sig: Vec<f64>,
    pub div_v: Vec<f64>,
    pub div_v_prev: Vec<f64>,
    pub curl_v: Vec<f64>,
    /// Laplacian of u for the conduction switch.
    pub lap_u: Vec<f64>,
    pub alpha_visc: Vec<f64>,
    /// Balsara (1995) shear limiter B_i, multiplying the viscosity in the force loop.
    pub balsara: Vec<f64>,
    pub alpha_diff: Vec<f64>,
    /// Largest viscosity α among neighbours (conduction limiter).
    pub alpha_visc_max_ngb: Vec<f64>,
    /// Smallest time bin among neighbours (time-step limiter).
    pub min_ngb_bin: Vec<u8>,
    /// Largest time bin among neighbours at the last force loop (lets the limiter's wake-up
    /// skip the neighbour walk of a particle that cannot wake anyone).
    pub max_ngb_bin: Vec<u8>,
    pub time: TimeState,
    pub mhd: Option<MhdFields>,
    /// Cooling du/dt (per unit thermal factor ∫dt/a², comoving u) applied on top of the hydro
    /// du/dt over the particle's step; allocated only when subgrid physics is on.
    #[serde(default)]
    pub du_dt_cool: Vec<f64>,
    /// Metal mass fraction Z (subgrid physics only).
    #[serde(default)]
    pub metallicity: Vec<f64>,
    /// Star formation rate (internal mass per internal time; star formation only).
    #[serde(default)]
    pub sfr: Vec<f64>,
}

/// Direct-induction MHD fields (SWIFT `mhd_part_data` / `mhd_xpart_data`).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct MhdFields {
    /// Predicted comoving B/ρ: the evolved variable.
    pub b_over_rho: Vec<Vec3>,
    pub b_over_rho_full: Vec<Vec3>,
    pub db_over_rho_dt: Vec<Vec3>,
    /// Predicted ψ/c_h: the evolved Dedner variable.
    pub psi_over_ch: Vec<f64>,
    pub psi_over_ch_full: Vec<f64>,
    pub dpsi_over_ch_dt: Vec<f64>,
    pub div_b: Vec<f64>,
    pub curl_b: Vec<Vec3>,
    /// ∂_j B_i.
    pub grad_b: Vec<Mat3>,
    /// Neighbour-RMS plasma β.
    pub beta_rms: Vec<f64>,
    pub alpha_ar: Vec<f64>,
    pub du_dt_ar: Vec<f64>,
    /// SPH estimate of ⟨1⟩ and |⟨∇1⟩| (signal-to-noise mask of the error metrics).
    pub sph_err: Vec<f64>,
    pub sph_grad_err: Vec<Vec3>,
    /// Total magnetic force (per unit mass) for R1.
    pub f_mag: Vec<Vec3>,
    /// Vector potential (vector-potential formulation only; empty otherwise).
    pub a_vec: Vec<Vec3>,
    /// Unsmoothed B/ρ of the last gradient loop, read by the B-smoothing pass of the vector
    /// potential (`MHD:vp_smooth_b`); empty otherwise.
    #[serde(default)]
    pub b_raw_over_rho: Vec<Vec3>,
    /// Pair-loop scratch, refilled every step before the force loop by
    /// `spmhd_physics::mhd::resistivity::refresh_alfven_speed` and never written out: the
    /// Alfvén speed v_A = sqrt(B²/(μ0 ρ)) of each particle, read by the Hopkins-2016
    /// resistivity.
    #[serde(skip, default)]
    pub v_alfven: Vec<f64>,
    /// Pair-loop scratch like `v_alfven`, refilled before the gradient loop by
    /// `spmhd_physics::mhd::tensile::refresh_plasma_beta`: the plasma β = 2μ0 P/B² (∞ for
    /// B = 0), read for every neighbour by the β_rms sum of the gradient loop.
    #[serde(skip, default)]
    pub plasma_beta: Vec<f64>,
}

impl MhdFields {
    pub fn new(n: usize) -> Self {
        Self {
            b_over_rho: vec![Vec3::zeros(); n],
            b_over_rho_full: vec![Vec3::zeros(); n],
            db_over_rho_dt: vec![Vec3::zeros(); n],
            psi_over_ch: vec![0.0; n],
            psi_over_ch_full: vec![0.0; n],
            dpsi_over_ch_dt: vec![0.0; n],
            div_b: vec![0.0; n],
            curl_b: vec![Vec3::zeros(); n],
            grad_b: vec![Mat3::zeros(); n],
            beta_rms: vec![0.0; n],
            alpha_ar: vec![0.0; n],
            du_dt_ar: vec![0.0; n],
            sph_err: vec![0.0; n],
            sph_grad_err: vec![Vec3::zeros(); n],
            f_mag: vec![Vec3::zeros(); n],
            a_vec: Vec::new(),
            b_raw_over_rho: Vec::new(),
            v_alfven: Vec::new(),
            plasma_beta: Vec::new(),
        }
    }
    /// Removes particle `i` (swap with the last); arrays that are not in use (empty) stay empty.
    pub fn swap_remove(&mut self, i: usize) {
        macro_rules! rm {
            ($($f:ident),*) => { $( if !self.$f.is_empty() { self.$f.swap_remove(i); } )* };
        }
        // `a_vec` (vector potential) holds two blocks of N: predicted A in [0, N), full A in
        // [N, 2N). Particle i must leave both blocks, each swapped with its own last entry.
        let n = self.b_over_rho.len();
        if self.a_vec.len() == 2 * n && n > 0 {
            let mut full = self.a_vec.split_off(n);
            self.a_vec.swap_remove(i);
            full.swap_remove(i);
            self.a_vec.append(&mut full);
        } else if !self.a_vec.is_empty() {
            self.a_vec.swap_remove(i);
        }
        rm!(b_over_rho, b_over_rho_full, db_over_rho_dt, psi_over_ch, psi_over_ch_full, dpsi_over_ch_dt, div_b, curl_b, grad_b, beta_rms, alpha_ar, du_dt_ar, sph_err, sph_grad_err, f_mag, b_raw_over_rho, v_alfven, plasma_beta);
    }

    /// Magnetic flux density B = (B/ρ) ρ of particle i.
    #[inline]
    pub fn b(&self, i: usize, rho: f64) -> Vec3 {
        self.b_over_rho[i] * rho
    }
}

impl Gas {
    /// Allocates `n` gas particles with zeroed fields; `mhd` allocates the MHD fields.
    pub fn new(n: usize, mhd: bool) -> Self {
        let z = || vec![0.0; n];
        let zv = || vec![Vec3::zeros(); n];
        Self {
            id: (1..=n as u64).collect(),
            x: zv(),
            v: zv(),
            v_full: zv(),
            a_hydro: zv(),
            a_grav: zv(),
            mass: z(),
            h: z(),
            dh_dt: z(),
            u: z(),
            u_full: z(),
            du_dt: z(),
            rho: z(),
            pressure: z(),
            sound_speed: z(),
            f_gradh: vec![1.0; n],
            n_ngb: z(),
            v_sig: z(),
            div_v: z(),
            div_v_prev: z(),
            curl_v: z(),
            lap_u: z(),
            alpha_visc: z(),
            balsara: vec![1.0; n],
            alpha_diff: z(),
            alpha_visc_max_ngb: z(),
            min_ngb_bin: vec![0; n],
            max_ngb_bin: vec![0; n],
            time: TimeState::new(n),
            mhd: if mhd { Some(MhdFields::new(n)) } else { None },
            du_dt_cool: Vec::new(),
            metallicity: Vec::new(),
            sfr: Vec::new(),
        }
    }

    /// Removes particle `i` by moving the last particle into its slot (every per-particle
    /// array, the MHD and subgrid ones included, so the store stays consistent).
    pub fn swap_remove(&mut self, i: usize) {
        macro_rules! rm {
            ($($f:ident),*) => { $( self.$f.swap_remove(i); )* };
        }
        rm!(id, x, v, v_full, a_hydro, a_grav, mass, h, dh_dt, u, u_full, du_dt, rho, pressure, sound_speed, f_gradh, n_ngb, v_sig, div_v, div_v_prev, curl_v, lap_u, alpha_visc, balsara, alpha_diff, alpha_visc_max_ngb, min_ngb_bin, max_ngb_bin);
        self.time.bin.swap_remove(i);
        self.time.ti_begin.swap_remove(i);
        self.time.ti_kick.swap_remove(i);
        for v in [&mut self.du_dt_cool, &mut self.metallicity, &mut self.sfr] {
            if !v.is_empty() {
                v.swap_remove(i);
            }
        }
        if let Some(m) = self.mhd.as_mut() {
            m.swap_remove(i);
        }
    }
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// Reorders `v` so that its new element k is its old element `perm[k]`; an empty (unused)
/// optional array stays empty. In parallel: one gather into a fresh array.
pub fn permute_vec<T: Clone + Send + Sync>(v: &mut Vec<T>, perm: &[usize]) {
    use rayon::prelude::*;
    if v.is_empty() {
        return;
    }
    assert_eq!(v.len(), perm.len(), "permutation of the wrong length");
    let old = std::mem::take(v);
    *v = perm.par_iter().with_min_len(4096).map(|&p| old[p].clone()).collect();
}

/// Checks that `perm` is a permutation of 0..n (every index exactly once).
pub fn is_permutation(perm: &[usize], n: usize) -> bool {
    if perm.len() != n {
        return false;
    }
    let mut seen = vec![false; n];
    perm.iter().all(|&p| p < n && !std::mem::replace(&mut seen[p], true))
}

impl TimeState {
    /// Reorders every array: new particle k is old particle `perm[k]`.
    pub fn permute(&mut self, perm: &[usize]) {
        // Exhaustive destructuring: a new field is a compile error here until it is permuted.
        let TimeState { bin, ti_begin, ti_kick } = self;
        permute_vec(bin, perm);
        permute_vec(ti_begin, perm);
        permute_vec(ti_kick, perm);
    }
}

impl MhdFields {
    /// Reorders every array: new particle k is old particle `perm[k]`. The vector potential's
    /// `a_vec` (predicted A in [0, N), full A in [N, 2N)) is permuted block by block.
    pub fn permute(&mut self, perm: &[usize]) {
        let MhdFields {
            b_over_rho,
            b_over_rho_full,
            db_over_rho_dt,
            psi_over_ch,
            psi_over_ch_full,
            dpsi_over_ch_dt,
            div_b,
            curl_b,
            grad_b,
            beta_rms,
            alpha_ar,
            du_dt_ar,
            sph_err,
            sph_grad_err,
            f_mag,
            a_vec,
            b_raw_over_rho,
            v_alfven,
            plasma_beta,
        } = self;
        // Scratch, refilled before it is read: dropped rather than moved.
        v_alfven.clear();
        plasma_beta.clear();
        let n = perm.len();
        if a_vec.len() == 2 * n && n > 0 {
            let mut full = a_vec.split_off(n);
            permute_vec(a_vec, perm);
            permute_vec(&mut full, perm);
            a_vec.append(&mut full);
        } else {
            permute_vec(a_vec, perm);
        }
        permute_vec(b_over_rho, perm);
        permute_vec(b_over_rho_full, perm);
        permute_vec(db_over_rho_dt, perm);
        permute_vec(psi_over_ch, perm);
        permute_vec(psi_over_ch_full, perm);
        permute_vec(dpsi_over_ch_dt, perm);
        permute_vec(div_b, perm);
        permute_vec(curl_b, perm);
        permute_vec(grad_b, perm);
        permute_vec(beta_rms, perm);
        permute_vec(alpha_ar, perm);
        permute_vec(du_dt_ar, perm);
        permute_vec(sph_err, perm);
        permute_vec(sph_grad_err, perm);
        permute_vec(f_mag, perm);
        permute_vec(b_raw_over_rho, perm);
    }
}

impl Gas {
    /// Reorders every per-particle array (hydro, time, MHD and subgrid): new particle k is
    /// old particle `perm[k]`, which must be a permutation of 0..len (checked). Used to keep
    /// the store in cell order as particles mix (docs/performance.md, hotspot 4).
    pub fn permute(&mut self, perm: &[usize]) {
        assert!(is_permutation(perm, self.len()), "Gas::permute needs a permutation of 0..{}", self.len());
        let Gas {
            id,
            x,
            v,
            v_full,
            a_hydro,
            a_grav,
            mass,
            h,
            dh_dt,
            u,
            u_full,
            du_dt,
            rho,
            pressure,
            sound_speed,
            f_gradh,
            n_ngb,
            v_sig,
            div_v,
            div_v_prev,
            curl_v,
            lap_u,
            alpha_visc,
            balsara,
            alpha_diff,
            alpha_visc_max_ngb,
            min_ngb_bin,
            max_ngb_bin,
            time,
            mhd,
            du_dt_cool,
            metallicity,
            sfr,
        } = self;
        macro_rules! p {
            ($($f:ident),*) => { $( permute_vec($f, perm); )* };
        }
        p!(id, x, v, v_full, a_hydro, a_grav, mass, h, dh_dt, u, u_full, du_dt, rho, pressure, sound_speed, f_gradh, n_ngb, v_sig, div_v, div_v_prev, curl_v, lap_u, alpha_visc, balsara, alpha_diff, alpha_visc_max_ngb, min_ngb_bin, max_ngb_bin, du_dt_cool, metallicity, sfr);
        time.permute(perm);
        if let Some(m) = mhd.as_mut() {
            m.permute(perm);
        }
    }
}

/// Collisionless particles: dark matter (PartType1) and stars (PartType4).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Collisionless {
    pub id: Vec<u64>,
    pub x: Vec<Vec3>,
    pub v_full: Vec<Vec3>,
    pub a_grav: Vec<Vec3>,
    pub mass: Vec<f64>,
    pub time: TimeState,
    /// Star properties (PartType4 only).
    #[serde(default)]
    pub star: Option<StarFields>,
}

/// Properties of star particles (SWIFT's EAGLE stars: birth time, masses, metallicity).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct StarFields {
    /// Time-line coordinate of birth (t, or ln a in a cosmological run).
    pub birth_time: Vec<f64>,
    pub birth_scale_factor: Vec<f64>,
    /// Comoving density of the parent gas particle at birth.
    pub birth_density: Vec<f64>,
    pub metallicity: Vec<f64>,
    pub initial_mass: Vec<f64>,
    /// Time-line coordinate up to which feedback and mass return have been done.
    pub feedback_time: Vec<f64>,
    /// Comoving smoothing length (the parent's at birth): the feedback neighbourhood.
    pub h: Vec<f64>,
}

impl Collisionless {
    pub fn new(n: usize) -> Self {
        Self {
            id: vec![0; n],
            x: vec![Vec3::zeros(); n],
            v_full: vec![Vec3::zeros(); n],
            a_grav: vec![Vec3::zeros(); n],
            mass: vec![0.0; n],
            time: TimeState::new(n),
            star: None,
        }
    }
    /// Appends one particle (with star fields when `star` is given).
    pub fn push(&mut self, id: u64, x: Vec3, v: Vec3, mass: f64, star: Option<(f64, f64, f64, f64, f64)>) {
        self.id.push(id);
        self.x.push(x);
        self.v_full.push(v);
        self.a_grav.push(Vec3::zeros());
        self.mass.push(mass);
        self.time.bin.push(0);
        self.time.ti_begin.push(0);
        self.time.ti_kick.push(0);
        if let Some((birth_time, birth_a, birth_density, z, h)) = star {
            let s = self.star.get_or_insert_with(StarFields::default);
            s.birth_time.push(birth_time);
            s.birth_scale_factor.push(birth_a);
            s.birth_density.push(birth_density);
            s.metallicity.push(z);
            s.initial_mass.push(mass);
            s.feedback_time.push(birth_time);
            s.h.push(h);
        }
    }
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// Every particle of a run.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Particles {
    pub gas: Gas,
    pub dm: Collisionless,
    pub stars: Collisionless,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Removing a gas particle keeps the vector potential's two blocks (predicted A in [0, N),
    /// full A in [N, 2N)) aligned with every other per-particle array.
    #[test]
    fn swap_remove_keeps_both_vector_potential_blocks_aligned() {
        let n = 5;
        let mut m = MhdFields::new(n);
        m.a_vec = (0..2 * n).map(|k| Vec3::new(k as f64, 0.0, 0.0)).collect();
        for i in 0..n {
            m.b_over_rho[i] = Vec3::new(i as f64, 0.0, 0.0);
        }
        m.swap_remove(1);
        assert_eq!(m.b_over_rho.len(), n - 1);
        assert_eq!(m.a_vec.len(), 2 * (n - 1));
        for i in 0..n - 1 {
            let id = m.b_over_rho[i].x;
            assert_eq!(m.a_vec[i].x, id, "predicted A of slot {i}");
            assert_eq!(m.a_vec[n - 1 + i].x, id + n as f64, "full A of slot {i}");
        }
    }

    /// Every per-particle array follows the permutation (the hydro, time, MHD, vector
    /// potential and subgrid ones), and a non-permutation is refused.
    #[test]
    fn permute_moves_every_array_with_its_particle() {
        let n = 7;
        let mut g = Gas::new(n, true);
        g.du_dt_cool = vec![0.0; n];
        g.metallicity = vec![0.0; n];
        g.sfr = vec![0.0; n];
        let m = g.mhd.as_mut().unwrap();
        m.a_vec = vec![Vec3::zeros(); 2 * n];
        m.b_raw_over_rho = vec![Vec3::zeros(); n];
        // Value of field number `f` for particle i.
        let val = |i: usize, f: usize| (100 * i + f) as f64;
        macro_rules! fill {
            ($s:expr, $f0:expr; $($f:ident),*) => {{ let mut f = $f0; $( for i in 0..n { set(&mut $s.$f[i], val(i, f)); } f += 1; )* let _ = f; }};
        }
        macro_rules! check {
            ($s:expr, $perm:expr, $f0:expr; $($f:ident),*) => {{ let mut f = $f0; $( for k in 0..n { assert_eq!(get(&$s.$f[k]), val($perm[k], f), concat!("field ", stringify!($f))); } f += 1; )* let _ = f; }};
        }
        trait Cell {
            fn set_to(&mut self, v: f64);
            fn value(&self) -> f64;
        }
        impl Cell for f64 {
            fn set_to(&mut self, v: f64) { *self = v; }
            fn value(&self) -> f64 { *self }
        }
        impl Cell for u64 {
            fn set_to(&mut self, v: f64) { *self = v as u64; }
            fn value(&self) -> f64 { *self as f64 }
        }
        impl Cell for u8 {
            fn set_to(&mut self, v: f64) { *self = (v as u64 % 251) as u8; }
            fn value(&self) -> f64 { *self as f64 }
        }
        impl Cell for Vec3 {
            fn set_to(&mut self, v: f64) { *self = Vec3::new(v, -v, 0.5 * v); }
            fn value(&self) -> f64 { self.x }
        }
        impl Cell for Mat3 {
            fn set_to(&mut self, v: f64) { *self = Mat3::identity() * v; }
            fn value(&self) -> f64 { self[(0, 0)] }
        }
        fn set<T: Cell>(c: &mut T, v: f64) { c.set_to(v) }
        fn get<T: Cell>(c: &T) -> f64 { c.value() }
        // u8 fields are compared modulo 251.
        let val8 = |i: usize, f: usize| ((100 * i + f) as u64 % 251) as f64;
        fill!(g, 0; id, x, v, v_full, a_hydro, a_grav, mass, h, dh_dt, u, u_full, du_dt, rho, pressure, sound_speed, f_gradh, n_ngb, v_sig, div_v, div_v_prev, curl_v, lap_u, alpha_visc, balsara, alpha_diff, alpha_visc_max_ngb, du_dt_cool, metallicity, sfr);
        fill!(g.time, 40; ti_begin, ti_kick);
        for i in 0..n {
            g.time.bin[i] = val8(i, 42) as u8;
            g.min_ngb_bin[i] = val8(i, 43) as u8;
            g.max_ngb_bin[i] = val8(i, 44) as u8;
        }
        let m = g.mhd.as_mut().unwrap();
        fill!(m, 50; b_over_rho, b_over_rho_full, db_over_rho_dt, psi_over_ch, psi_over_ch_full, dpsi_over_ch_dt, div_b, curl_b, grad_b, beta_rms, alpha_ar, du_dt_ar, sph_err, sph_grad_err, f_mag, b_raw_over_rho);
        for i in 0..n {
            m.a_vec[i] = Vec3::new(val(i, 70), 0.0, 0.0);
            m.a_vec[n + i] = Vec3::new(val(i, 71), 0.0, 0.0);
        }
        let perm = [3usize, 0, 6, 1, 5, 2, 4];
        assert!(!is_permutation(&[0, 1, 1, 2, 3, 4, 5], n) && !is_permutation(&[0, 1], n));
        assert!(std::panic::catch_unwind(|| g.clone().permute(&[0, 0, 1, 2, 3, 4, 5])).is_err());
        g.permute(&perm);
        check!(g, perm, 0; id, x, v, v_full, a_hydro, a_grav, mass, h, dh_dt, u, u_full, du_dt, rho, pressure, sound_speed, f_gradh, n_ngb, v_sig, div_v, div_v_prev, curl_v, lap_u, alpha_visc, balsara, alpha_diff, alpha_visc_max_ngb, du_dt_cool, metallicity, sfr);
        check!(g.time, perm, 40; ti_begin, ti_kick);
        for k in 0..n {
            assert_eq!(g.time.bin[k] as f64, val8(perm[k], 42));
            assert_eq!(g.min_ngb_bin[k] as f64, val8(perm[k], 43));
            assert_eq!(g.max_ngb_bin[k] as f64, val8(perm[k], 44));
        }
        let m = g.mhd.as_ref().unwrap();
        check!(m, perm, 50; b_over_rho, b_over_rho_full, db_over_rho_dt, psi_over_ch, psi_over_ch_full, dpsi_over_ch_dt, div_b, curl_b, grad_b, beta_rms, alpha_ar, du_dt_ar, sph_err, sph_grad_err, f_mag, b_raw_over_rho);
        for k in 0..n {
            assert_eq!(m.a_vec[k].x, val(perm[k], 70), "predicted A");
            assert_eq!(m.a_vec[n + k].x, val(perm[k], 71), "full A");
        }
        // Optional arrays that are not in use stay empty.
        let mut plain = Gas::new(n, false);
        plain.permute(&perm);
        assert!(plain.du_dt_cool.is_empty() && plain.mhd.is_none());
        assert_eq!(plain.id, perm.iter().map(|&p| p as u64 + 1).collect::<Vec<_>>());
    }
}
