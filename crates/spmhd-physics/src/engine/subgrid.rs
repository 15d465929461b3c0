//! The engine side of the subgrid physics of issue 6: radiative cooling with the entropy floor,
//! star formation (gas → star particles) and stellar feedback with mass return.
//!
//! The models (`Cooling`, `EntropyFloor`, `StarFormation`, `Feedback` of `spmhd-core`) are
//! per-particle trait objects working in physical cgs units; this module converts the engine's
//! comoving internal variables (u_phys = a^{−3(γ−1)} u_c, ρ_phys = a^{−3} ρ_c,
//! P_phys = a^{−3γ} P_c; swift-mhd-notes §6) once per particle and step, in SWIFT's order:
//!
//! 1. **Cooling** (SWIFT `cooling_cool_part`), when a gas particle gets its new step: the model
//!    solves u_new = u + Δt (du/dt_hydro + Λ(u_new)/ρ) implicitly over the coming step, never
//!    below the entropy floor; the difference to the hydro change becomes a separate
//!    `du_dt_cool` that the opening half-kick and the drifts add to the hydro du/dt. At the end
//!    of the step, after the force loop, it is solved again over the closing half with the new
//!    hydro du/dt, so each half-kick pairs a hydro rate with the cooling solved against it.
//! 2. **Star formation** at the end of the step: each active star-forming particle turns into a
//!    star with probability min(1, ṁ_* Δt/m) (a hashed random number of its ID and the tick,
//!    as SWIFT does, so runs are reproducible and restarts bit-identical). Its magnetic field is
//!    removed with it (the thesis' choice) or its flux ∫B dV = m B/ρ is handed to the gas
//!    neighbours, kernel-weighted, so Σ m B/ρ is conserved.
//! 3. **Feedback** at the end of the step for every star: the energy of the age interval since
//!    the last call, as stochastic heating by Δu (EAGLE: ΔT = 10^7.5 K, Dalla Vecchia & Schaye
//!    2012) of the neighbours within the star's kernel, each with probability
//!    E/(Δu Σ m_ngb) (all neighbours get E/Σm if that exceeds 1); heated particles and their
//!    neighbours start a new step now, on the CFL step of the heated gas (SWIFT's time-step
//!    synchronisation, extended to the neighbours: `sync_heated`). Mass and metals
//!    returned go to the neighbours kernel-weighted, conserving momentum.

use super::Engine;
use crate::mhd::MhdScheme;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use spmhd_core::kernel::Kernel;
use spmhd_core::particles::{StarFields, Vec3};
use spmhd_core::traits::{Cooling, EntropyFloor, Feedback, GasState, StarFormation, StarState};
use spmhd_core::units::UnitSystem;

/// What happens to the magnetic field of a gas particle that becomes a star.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FieldOnStarFormation {
    /// The field leaves with the particle (thesis §3.2.3; SWIFT).
    #[default]
    Remove,
    /// The magnetic flux m B/ρ is given to the gas neighbours (kernel-weighted).
    Redistribute,
}

/// The selected subgrid models and the unit conversions they need.
pub struct SubgridModels {
    pub cooling: Box<dyn Cooling>,
    pub floor: Box<dyn EntropyFloor>,
    pub star_formation: Box<dyn StarFormation>,
    pub feedback: Box<dyn Feedback>,
    pub units: UnitSystem,
    /// Hydrogen mass fraction of the gas.
    pub x_h: f64,
    /// Initial metal mass fraction of the gas.
    pub z_init: f64,
    /// Comoving mean baryon density Ω_b ρ_crit,0 in internal units (0 in a static box).
    pub rho_mean_baryon_comoving: f64,
    pub field_on_sf: FieldOnStarFormation,
    pub seed: u64,
    /// Whether the cooling/floor step runs (false for `cooling: none` and `entropy_floor: none`).
    pub thermal: bool,
    pub forms_stars: bool,
    pub has_feedback: bool,
}

/// Cumulative subgrid bookkeeping (kept in the restart state), internal units.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SubgridTotals {
    /// Energy removed (> 0) or added (< 0) by cooling and the floor, Σ m Δu_c.
    pub e_radiated: f64,
    /// Energy injected by feedback, Σ m Δu_c.
    pub e_feedback: f64,
    pub stars_formed: u64,
    pub mass_formed: f64,
    pub heating_events: u64,
    pub mass_returned: f64,
    /// Magnetic flux Σ m B/ρ that left the gas with star-forming particles (`remove`).
    #[serde(default)]
    pub flux_removed: Vec3,
}

/// A uniform deviate in [0, 1) from a 64-bit hash of (seed, a, b, c) (splitmix64 finaliser).
pub fn hashed_uniform(seed: u64, a: u64, b: u64, c: u64) -> f64 {
    let z = seed ^ a.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ b.rotate_left(21).wrapping_mul(0xBF58_476D_1CE4_E5B9) ^ c.rotate_left(42).wrapping_mul(0x94D0_49BB_1331_11EB);
    let z = crate::ics::rng::mix64(crate::ics::rng::mix64(z));
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// Conversions between internal comoving and physical cgs quantities at one scale factor.
#[derive(Copy, Clone, Debug)]
pub(crate) struct Conv {
    /// u_phys[cgs] = u_c × this.
    pub u: f64,
    /// ρ_phys[cgs] = ρ_c × this.
    pub rho: f64,
    pub time: f64,
    pub mass: f64,
    pub energy: f64,
    pub redshift: f64,
    pub rho_mean_baryon: f64,
}

impl SubgridModels {
    pub(crate) fn conv(&self, a: f64, gamma: f64) -> Conv {
        let u = &self.units;
        let v2 = u.velocity * u.velocity;
        let rho_cgs = u.mass / u.length.powi(3);
        Conv {
            u: a.powf(-3.0 * (gamma - 1.0)) * v2,
            rho: a.powi(-3) * rho_cgs,
            time: u.time(),
            mass: u.mass,
            energy: u.mass * v2,
            redshift: 1.0 / a - 1.0,
            rho_mean_baryon: self.rho_mean_baryon_comoving * a.powi(-3) * rho_cgs,
        }
    }
}

impl<K: Kernel, M: MhdScheme> Engine<K, M> {
    /// Attaches subgrid models; allocates the subgrid particle fields.
    pub fn with_subgrid(mut self, s: SubgridModels) -> Self {
        let gas = &mut self.state.particles.gas;
        let n = gas.len();
        gas.du_dt_cool.resize(n, 0.0);
        if gas.metallicity.len() != n {
            gas.metallicity = vec![s.z_init; n];
        }
        if s.forms_stars {
            gas.sfr.resize(n, 0.0);
        }
        self.subgrid = Some(s);
        self
    }

    /// Physical gas state of particle i (predicted or full u chosen by `u_c`).
    fn gas_state(&self, s: &SubgridModels, c: &Conv, i: usize, u_c: f64, du_dt_hydro_phys: f64) -> GasState {
        let gas = &self.state.particles.gas;
        let rho = gas.rho[i] * c.rho;
        let u = u_c * c.u;
        let mut st = GasState {
            rho,
            u,
            du_dt_hydro: du_dt_hydro_phys,
            pressure: (self.hydro.gamma - 1.0) * rho * u,
            metallicity: gas.metallicity.get(i).copied().unwrap_or(s.z_init),
            x_h: s.x_h,
            redshift: c.redshift,
            rho_mean_baryon: c.rho_mean_baryon,
            u_floor: 0.0,
        };
        st.u_floor = s.floor.u_floor(&st);
        st
    }

    /// Cooling and entropy floor over the coming step of each active particle (bins given):
    /// sets `du_dt_cool` (SWIFT `cooling_cool_part`) for the opening half-kick and the drift.
    pub(super) fn apply_cooling(&mut self, active: &[usize], bins: &[u8]) {
        let ti = self.state.ti_current;
        let intervals: Vec<(u64, u64)> = bins.iter().map(|&b| (ti, ti + (1u64 << b))).collect();
        self.solve_cooling(active, &intervals);
    }

    /// Cooling over the closing half of the step that ends now, solved again with the hydro
    /// du/dt of the force loop just done: the rate found when the step began was balanced
    /// against the *old* hydro du/dt, and pairing it with the new one in the closing half-kick
    /// can drive u to zero where the hydro heating changes fast (gas next to a feedback event:
    /// `tests/eagle_feedback_blast.rs`). Each half of a step thus sees a cooling rate solved
    /// implicitly with the hydro rate it is kicked with, as SWIFT's cooling task does before
    /// its closing kick. For a u-independent Λ the result is unchanged.
    pub(super) fn apply_cooling_closing(&mut self, active: &[usize], ti_end: u64) {
        let gas = &self.state.particles.gas;
        let intervals: Vec<(u64, u64)> = active.iter().map(|&i| (gas.time.ti_kick[i], ti_end)).collect();
        self.solve_cooling(active, &intervals);
    }

    /// Implicit cooling of each active particle from u_full over its interval of ticks with its
    /// current hydro du/dt; stores the difference to the hydro change as the rate `du_dt_cool`
    /// (per unit thermal factor).
    fn solve_cooling(&mut self, active: &[usize], intervals: &[(u64, u64)]) {
        let Some(s) = self.subgrid.as_ref() else { return };
        if !s.thermal {
            return;
        }
        let a = self.ctx.a;
        let c = s.conv(a, self.hydro.gamma);
        let tl = self.state.timeline;
        let new: Vec<f64> = active
            .par_iter()
            .zip(intervals)
            .map(|(&i, &(t0, t1))| {
                let gas = &self.state.particles.gas;
                if t1 <= t0 {
                    return 0.0;
                }
                let f = self.expansion.factors(tl.time(t0), tl.time(t1));
                if f.therm <= 0.0 || f.time <= 0.0 {
                    return 0.0;
                }
                // hydro du_c/dt per unit thermal factor → physical erg g⁻¹ s⁻¹
                let du_hydro_c = gas.du_dt[i] * f.therm;
                let dt_s = f.time * c.time;
                let st = self.gas_state(s, &c, i, gas.u_full[i], du_hydro_c * c.u / dt_s);
                let u_new = s.cooling.cool(&st, dt_s).max(st.u_floor);
                let du_total_c = u_new / c.u - gas.u_full[i];
                (du_total_c - du_hydro_c) / f.therm
            })
            .collect();
        let gas = &mut self.state.particles.gas;
        for (k, &i) in active.iter().enumerate() {
            gas.du_dt_cool[i] = if new[k].is_finite() { new[k] } else { 0.0 };
        }
    }

    /// One-off heating of every gas particle for the step from `t_prev` to now (EAGLE hydrogen
    /// reionisation when the box crosses `EAGLECooling:H_reion_z`).
    pub(super) fn reionisation(&mut self, t_prev: f64) {
        let Some(s) = self.subgrid.as_ref() else { return };
        if !s.thermal || !self.expansion.cosmological() {
            return;
        }
        let (z_old, z_new) = (1.0 / self.expansion.a(t_prev) - 1.0, 1.0 / self.ctx.a - 1.0);
        let du = s.cooling.reionisation_energy(z_old, z_new);
        if !(du > 0.0) {
            return;
        }
        let du_c = du / s.conv(self.ctx.a, self.hydro.gamma).u;
        let gas = &mut self.state.particles.gas;
        let mut e = 0.0;
        for i in 0..gas.len() {
            gas.u[i] += du_c;
            gas.u_full[i] += du_c;
            e += gas.mass[i] * du_c;
        }
        self.state.subgrid.e_radiated -= e;
        self.update_eos_all();
    }

    /// Star formation, then feedback; run at the end of a step (indices change here).
    pub(super) fn subgrid_end_of_step(&mut self, active: &[usize]) {
        let Some(s) = self.subgrid.as_ref() else { return };
        let (forms, fb) = (s.forms_stars, s.has_feedback);
        if forms {
            self.form_stars(active);
        }
        if fb && self.state.particles.stars.len() > 0 {
            self.do_feedback();
        }
    }

    fn form_stars(&mut self, active: &[usize]) {
        let s = self.subgrid.as_ref().unwrap();
        let a = self.ctx.a;
        let c = s.conv(a, self.hydro.gamma);
        let tl = self.state.timeline;
        let ti = self.state.ti_current;
        let t_now = tl.time(ti);
        let seed = s.seed;
        // (index, convert?) — the SFR is recorded for every active particle.
        let decided: Vec<(usize, f64, bool)> = active
            .par_iter()
            .map(|&i| {
                let gas = &self.state.particles.gas;
                let st = self.gas_state(s, &c, i, gas.u_full[i], 0.0);
                if !s.star_formation.is_star_forming(&st) {
                    return (i, 0.0, false);
                }
                let m_g = gas.mass[i] * c.mass;
                let rate = s.star_formation.rate(&st, m_g); // g/s
                let f = self.expansion.factors(t_now, tl.time(self.state.ti_end[i].max(ti)));
                let prob = (rate * f.time * c.time / m_g).min(1.0);
                let r = hashed_uniform(seed, gas.id[i], ti, 0x5F);
                (i, rate / c.mass * c.time, r < prob)
            })
            .collect();
        for &(i, sfr, _) in &decided {
            self.state.particles.gas.sfr[i] = sfr;
        }
        let mut convert: Vec<usize> = decided.iter().filter(|d| d.2).map(|d| d.0).collect();
        if convert.is_empty() {
            return;
        }
        convert.sort_unstable();
        let redistribute = s.field_on_sf == FieldOnStarFormation::Redistribute && self.state.particles.gas.mhd.is_some();
        if redistribute {
            self.redistribute_flux(&convert);
        }
        for &i in convert.iter().rev() {
            let gas = &self.state.particles.gas;
            // The gas velocity was kicked to mid-step; the star starts from the tick-now value.
            let fk = self.expansion.factors(t_now, tl.time(gas.time.ti_kick[i]));
            let v = gas.v_full[i] - gas.a_hydro[i] * fk.kick_hydro - gas.a_grav[i] * fk.kick_grav;
            let star = (t_now, a, gas.rho[i], gas.metallicity.get(i).copied().unwrap_or(0.0), gas.h[i]);
            let (id, x, m, agrav) = (gas.id[i], gas.x[i], gas.mass[i], gas.a_grav[i]);
            if !redistribute {
                if let Some(mf) = gas.mhd.as_ref() {
                    self.state.subgrid.flux_removed += mf.b_over_rho[i] * m;
                }
            }
            let stars = &mut self.state.particles.stars;
            if stars.star.is_none() {
                stars.star = Some(StarFields::default());
            }
            stars.push(id, x, v, m, Some(star));
            let k = stars.len() - 1;
            stars.a_grav[k] = agrav;
            stars.time.ti_kick[k] = ti;
            self.state.ti_end_stars.push(ti);
            let tot = &mut self.state.subgrid;
            tot.stars_formed += 1;
            tot.mass_formed += m;
            self.remove_gas(i);
        }
        // New stars get their gravity step now (gravity-only particles, SWIFT's stars).
        let n = self.state.particles.stars.len();
        let new_stars: Vec<usize> = (n - convert.len()..n).collect();
        let _ = self.assign_steps_collisionless(super::Species::Stars, &new_stars);
    }

    /// Removes gas particle i from every per-particle array of the engine.
    fn remove_gas(&mut self, i: usize) {
        self.state.particles.gas.swap_remove(i);
        self.state.ti_end.swap_remove(i);
        if let Some(b) = self.state.b_initial.as_mut() {
            if b.len() > i {
                b.swap_remove(i);
            }
        }
    }

    /// Gives the magnetic flux m_i (B/ρ)_i of each converting particle to its gas neighbours
    /// (weights W(r_ij, h_i) m_j/ρ_j normalised to one), so Σ m B/ρ is unchanged.
    fn redistribute_flux(&mut self, convert: &[usize]) {
        let (grid, support) = self.build_grid();
        let gas = &self.state.particles.gas;
        let is_conv: std::collections::HashSet<usize> = convert.iter().cloned().collect();
        let mut add: Vec<(usize, Vec3)> = Vec::new();
        let m = gas.mhd.as_ref().unwrap();
        for &i in convert {
            let mut w: Vec<(usize, f64)> = Vec::new();
            grid.for_each_within(&gas.x, &gas.x[i], support[i], |j, _, r2| {
                if !is_conv.contains(&j) {
                    w.push((j, K::eval3(r2.sqrt(), gas.h[i]).0 * gas.mass[j] / gas.rho[j].max(1e-300)));
                }
            });
            let sum: f64 = w.iter().map(|x| x.1).sum();
            if sum <= 0.0 {
                continue;
            }
            let flux = m.b_over_rho[i] * gas.mass[i];
            for (j, wj) in w {
                add.push((j, flux * (wj / sum) / gas.mass[j]));
            }
        }
        let gas = &mut self.state.particles.gas;
        let m = gas.mhd.as_mut().unwrap();
        for (j, d) in add {
            m.b_over_rho[j] += d;
            m.b_over_rho_full[j] += d;
        }
    }

    fn do_feedback(&mut self) {
        let s = self.subgrid.as_ref().unwrap();
        let a = self.ctx.a;
        let c = s.conv(a, self.hydro.gamma);
        let tl = self.state.timeline;
        let ti = self.state.ti_current;
        let t_now = tl.time(ti);
        let seed = s.seed;
        let x_h = s.x_h;
        let du_event = s.feedback.heating_delta_u().map(|du| du / c.u);
        let stars = &self.state.particles.stars;
        let Some(sf) = stars.star.as_ref() else { return };
        // Energy and mass of each star's age interval since the last call.
        let mut work: Vec<(usize, f64, f64, f64, f64)> = Vec::new();
        for k in 0..stars.len() {
            let t0 = sf.feedback_time[k];
            if t0 >= t_now {
                continue;
            }
            let age0 = self.expansion.factors(sf.birth_time[k], t0).time * c.time;
            let age1 = self.expansion.factors(sf.birth_time[k], t_now).time * c.time;
            let st = StarState { birth_mass: sf.initial_mass[k] * c.mass, metallicity: sf.metallicity[k], birth_density: sf.birth_density[k] * s.conv(sf.birth_scale_factor[k], self.hydro.gamma).rho, x_h };
            let e = s.feedback.energy(&st, age0, age1) / c.energy;
            let e_det = s.feedback.deterministic_energy(&st, age0, age1) / c.energy;
            let (dm, dz) = s.feedback.mass_return(&st, age0, age1);
            work.push((k, e, e_det, (dm / c.mass).min(0.9 * stars.mass[k]), dz / c.mass));
        }
        for &(k, ..) in &work {
            self.state.particles.stars.star.as_mut().unwrap().feedback_time[k] = t_now;
        }
        let work: Vec<_> = work.into_iter().filter(|w| w.1 > 0.0 || w.2 > 0.0 || w.3 > 0.0).collect();
        if work.is_empty() {
            return;
        }
        let (grid, support) = self.build_grid();
        let mut heated: Vec<usize> = Vec::new();
        for (k, e, e_det, dm, dz) in work {
            let stars = &self.state.particles.stars;
            let xs = stars.x[k];
            let vs = stars.v_full[k];
            let hs = stars.star.as_ref().unwrap().h[k];
            let gas = &self.state.particles.gas;
            // Neighbours within the star's kernel (grown until some gas is found).
            let mut r = K::GAMMA[2] * hs;
            let mut ngb: Vec<(usize, f64)> = Vec::new();
            for _ in 0..6 {
                ngb.clear();
                grid.for_each_within(&gas.x, &xs, r, |j, _, r2| ngb.push((j, r2.sqrt())));
                if !ngb.is_empty() {
                    break;
                }
                r *= 2.0;
            }
            if ngb.is_empty() {
                continue;
            }
            let h_eff = r / K::GAMMA[2];
            let w: Vec<f64> = ngb.iter().map(|&(j, rj)| K::eval3(rj, h_eff).0 * gas.mass[j] / gas.rho[j].max(1e-300)).collect();
            let wsum: f64 = w.iter().sum::<f64>().max(1e-300);
            let msum: f64 = ngb.iter().map(|&(j, _)| gas.mass[j]).sum();
            let sid = stars.id[k];
            // Energy.
            let mut injected = 0.0;
            let mut du: Vec<(usize, f64)> = Vec::new();
            if e > 0.0 {
                match du_event {
                    Some(d) if e < d * msum => {
                        let prob = e / (d * msum);
                        for &(j, _) in &ngb {
                            if hashed_uniform(seed, sid, gas.id[j], ti ^ 0xFEED) < prob {
                                du.push((j, d));
                            }
                        }
                    }
                    _ => {
                        for &(j, _) in &ngb {
                            du.push((j, e / msum));
                        }
                    }
                }
            }
            let n_events = du.len() as u64;
            // Deterministic energy (EAGLE SNIa): kernel-weighted, E w_j/Σw to neighbour j.
            if e_det > 0.0 {
                for (n, &(j, _)) in ngb.iter().enumerate() {
                    du.push((j, e_det * w[n] / wsum / gas.mass[j]));
                }
            }
            let gas = &mut self.state.particles.gas;
            for &(j, d) in &du {
                gas.u[j] += d;
                gas.u_full[j] += d;
                injected += gas.mass[j] * d;
                heated.push(j);
            }
            // Mass and metals, conserving momentum.
            if dm > 0.0 {
                for (n, &(j, _)) in ngb.iter().enumerate() {
                    let f = w[n] / wsum;
                    let (mj, dmj) = (gas.mass[j], dm * f);
                    let mz = gas.metallicity.get(j).copied().unwrap_or(0.0) * mj + dz * f;
                    gas.v_full[j] = (gas.v_full[j] * mj + vs * dmj) / (mj + dmj);
                    gas.v[j] = (gas.v[j] * mj + vs * dmj) / (mj + dmj);
                    gas.mass[j] = mj + dmj;
                    if !gas.metallicity.is_empty() {
                        gas.metallicity[j] = (mz / (mj + dmj)).clamp(0.0, 1.0);
                    }
                }
                self.state.particles.stars.mass[k] -= dm;
                self.state.subgrid.mass_returned += dm;
            }
            self.state.subgrid.e_feedback += injected;
            self.state.subgrid.heating_events += n_events;
        }
        heated.sort_unstable();
        heated.dedup();
        for &j in &heated {
            let gas = &mut self.state.particles.gas;
            gas.pressure[j] = self.hydro.pressure(gas.rho[j], gas.u[j]);
            gas.sound_speed[j] = self.hydro.sound_speed(gas.u[j]);
        }
        // (A fixed global step, for exact-conservation tests, is never cut.)
        if self.integ.fixed_dt.is_none() {
            self.sync_heated(&heated, &grid, &support);
        }
    }

    /// Time-step synchronisation after feedback (SWIFT `timestep_sync`, Durier & Dalla Vecchia
    /// 2012 §2.2): a heated particle's step is cut now ([`Engine::cut_step`]: its old kick is
    /// undone back to now) and a new one starts on the CFL step of its new sound speed
    /// (v_sig ≥ 2c), at most the largest bin that starts at this tick, with the cooling
    /// re-solved for the heated state.
    ///
    /// Its gas neighbours (mutual kernel supports) are cut onto the *same* step. The pair
    /// terms between a heated particle and a cold neighbour — the pressure force and, above
    /// all, SPHENIX's artificial conduction, which removes ~10 % of the injected energy per
    /// CFL step of the hot particle — switch on discontinuously at the injection; in the
    /// density–energy SPH form each side books its half of a pair exchange only with the
    /// rate of its own last force loop. A neighbour still on the cold gas's long step keeps
    /// its rate from before the injection (du/dt ≈ 0, a ≈ 0) until its next force loop, while
    /// the heated particle loses energy at the full rate from its first force loop on: the
    /// time-step limiter wakes the neighbour only then, and the wake-up ends its step one
    /// (short) step later, so the exchange of about one hot step is lost from the books
    /// (`tests/eagle_feedback_blast.rs` at dt_max = t_end/16: −24 % of the injected energy
    /// without the neighbours' sync, +2.2e-3 with conduction off; +2.4 % with the sync).
    /// Starting both sides together makes the first force loop of the pair common, as on a
    /// global step. The limiter then relaxes the neighbours' bins as usual.
    fn sync_heated(&mut self, heated: &[usize], grid: &spmhd_core::neighbours::CellGrid, support: &[f64]) {
        let Some(s) = self.subgrid.as_ref() else { return };
        let thermal = s.thermal;
        let tl = self.state.timeline;
        let ti = self.state.ti_current;
        let time = tl.time(ti);
        let mut sync: Vec<(usize, u8)> = Vec::new();
        for &j in heated {
            let gas = &mut self.state.particles.gas;
            let c = self.hydro.sound_speed(gas.u[j]);
            gas.v_sig[j] = gas.v_sig[j].max(2.0 * c);
            let gas = &self.state.particles.gas;
            let dt_phys = self.dt_cfl(gas, j);
            let dt = self.expansion.timeline_step(dt_phys, time).min(self.integ.dt_max);
            sync.push((j, tl.bin_for(dt).min(gas.time.bin[j]).max(1)));
        }
        {
            let gas = &self.state.particles.gas;
            let mut ngb: Vec<(usize, u8)> = Vec::new();
            for &(j, b) in &sync {
                grid.for_each_mutual(&gas.x, support, &gas.x[j], support[j], |k, _, _| ngb.push((k, b)));
            }
            sync.extend(ngb);
        }
        // Each particle once, on the shortest step asked for.
        sync.sort_unstable();
        sync.dedup_by_key(|e| e.0);
        for (j, b) in sync {
            if self.cut_step(j, b) && thermal {
                // Cooling over the new step (cut_step gave the new half-kick with the old
                // step's cooling rate: undo it, re-solve, kick again).
                let b = self.state.particles.gas.time.bin[j];
                let half = ti + (1u64 << (b - 1));
                self.kick_to(j, ti);
                self.apply_cooling(&[j], &[b]);
                self.kick_to(j, half);
            }
        }
    }

    /// Temperature [K] and electron density [cm⁻³] of every gas particle from the cooling model
    /// (`None` entries where the model does not know them), for the snapshots.
    pub fn gas_thermo(&self) -> Option<(Vec<Option<f64>>, Vec<Option<f64>>)> {
        let s = self.subgrid.as_ref()?;
        let c = s.conv(self.ctx.a, self.hydro.gamma);
        let n = self.state.particles.gas.len();
        let out: Vec<(Option<f64>, Option<f64>)> = (0..n)
            .into_par_iter()
            .map(|i| {
                let st = self.gas_state(s, &c, i, self.state.particles.gas.u[i], 0.0);
                (s.cooling.temperature(&st), s.cooling.electron_density(&st))
            })
            .collect();
        Some(out.into_iter().unzip())
    }
}
