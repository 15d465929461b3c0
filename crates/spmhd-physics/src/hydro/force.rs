//! Force loop: pressure force with grad-h terms (Price 2012 eq. 33 in density–energy form),
//! SPHENIX artificial viscosity and conduction, dh/dt, and the MHD force hooks.
//!
//! Gather form: each active particle sums over all neighbours within max(H_i, H_j), read from
//! the step's [`NeighbourList`]. Every
//! pair term is written so that the contribution of (i, j) is the exact negative of that of
//! (j, i), so momentum is conserved to round-off when all particles are active.

use super::geometry::NeighbourGeometry;
use super::gradient::signal_velocity_mu;
use super::pair_cache::PairCache;
use crate::mhd::{LoopCtx, MhdPair, MhdScheme};
use rayon::prelude::*;
use spmhd_core::kernel::Kernel;
use spmhd_core::neighbours::{Domain, NeighbourList};
use spmhd_core::particles::{Gas, MhdFields, Vec3};
use spmhd_core::traits::PairTerms;

#[derive(Copy, Clone, Debug, Default)]
pub struct ForceOut<F> {
    pub a: Vec3,
    pub du_dt: f64,
    pub dh_dt: f64,
    pub v_sig: f64,
    pub min_ngb_bin: u8,
    pub max_ngb_bin: u8,
    pub mhd: F,
}

/// 1/r, 1/(ρ_i + ρ_j) and 1/(|P_i| + |P_j|) of a pair (`rho_sum`, `p_sum` the two sums),
/// which the force loop needs for every pair, from one division: with q = 1/(r ρ̄ P̄),
/// 1/r = ρ̄P̄ q, 1/ρ̄ = rP̄ q and 1/P̄ = rρ̄ q. A division costs several multiplications'
/// throughput (docs/performance.md, session 15); the three agree with separate divisions to
/// a few ulp. The result is symmetric in i ↔ j (it depends on the symmetric sums only), so
/// the pair forces stay antisymmetric. Where r ρ̄ P̄ leaves the normal range (P̄ = 0, or
/// extreme values) it divides separately; 1/P̄ is then 0 for P̄ = 0.
#[inline(always)]
pub fn pair_reciprocals(r: f64, rho_sum: f64, p_sum: f64) -> (f64, f64, f64) {
    let rho_p = rho_sum * p_sum;
    let prod = r * rho_p;
    if prod.is_normal() && rho_p.is_finite() {
        let q = 1.0 / prod;
        (rho_p * q, (r * p_sum) * q, (r * rho_sum) * q)
    } else {
        (1.0 / r, 1.0 / rho_sum, if p_sum > 0.0 { 1.0 / p_sum } else { 0.0 })
    }
}

/// The force loop's per-neighbour geometry and reciprocals of one particle, computed before
/// its pair loop ([`NeighbourGeometry`]; the three reciprocals of [`pair_reciprocals`]).
#[derive(Clone, Debug, Default)]
struct ForceGeometry {
    geo: NeighbourGeometry,
    inv_rho_sum: Vec<f64>,
    inv_p_sum: Vec<f64>,
}

impl ForceGeometry {
    #[inline]
    fn fill(&mut self, domain: &Domain, gas: &Gas, xi: &Vec3, rho_i: f64, p_i: f64, list: &[u32]) {
        self.geo.fill_separations(domain, &gas.x, xi, list);
        let n = list.len();
        self.geo.rinv.resize(n, 0.0);
        self.inv_rho_sum.resize(n, 0.0);
        self.inv_p_sum.resize(n, 0.0);
        let p_i_abs = p_i.abs();
        for (m, &j) in list.iter().enumerate() {
            let j = j as usize;
            let (a, b, c) = pair_reciprocals(self.geo.r[m], rho_i + gas.rho[j], p_i_abs + gas.pressure[j].abs());
            self.geo.rinv[m] = a;
            self.inv_rho_sum[m] = b;
            self.inv_p_sum[m] = c;
        }
    }
}

#[allow(clippy::too_many_arguments)]
pub fn force<K: Kernel, M: MhdScheme>(
    domain: &Domain,
    ngb: &NeighbourList,
    gas: &Gas,
    mhd_fields: &MhdFields,
    pc: &PairCache,
    active: &[usize],
    scheme: &M,
    ctx: &LoopCtx,
) -> Vec<ForceOut<M::Force>> {
    let c_fast = &pc.c_fast[..];
    active
        .par_iter()
        .enumerate()
        .map_init(ForceGeometry::default, |fg, (k, &i)| {
            let xi = gas.x[i];
            let inv_hi = pc.inv_support[i];
            let (rho_i, p_i, f_i, u_i, vi) = (gas.rho[i], gas.pressure[i], gas.f_gradh[i], gas.u[i], gas.v[i]);
            let (inv_rho_i, pr_i) = (pc.inv_rho[i], pc.pr[i]);
            let mut out = ForceOut::<M::Force> { v_sig: gas.v_sig[i], min_ngb_bin: gas.time.bin[i], max_ngb_bin: gas.time.bin[i], ..Default::default() };
            let list = ngb.of(k);
            fg.fill(domain, gas, &xi, rho_i, p_i, list);
            let p_i_abs = p_i.abs();
            for (n, &j) in list.iter().enumerate() {
                let j = j as usize;
                let (dx, r) = (fg.geo.dx[n], fg.geo.r[n]);
                let r2 = dx.norm_squared();
                let (rinv, inv_rho_ij, inv_p_ij) = (fg.geo.rinv[n], fg.inv_rho_sum[n], fg.inv_p_sum[n]);
                let p_j_abs = gas.pressure[j].abs();
                let (w_i, dw_i) = K::eval3_inv(r, inv_hi);
                let (_, dw_j) = K::eval3_inv(r, pc.inv_support[j]);
                let mj = gas.mass[j];
                let (rho_j, p_j, f_j) = (gas.rho[j], gas.pressure[j], gas.f_gradh[j]);
                let (inv_rho_j, pr_j) = (pc.inv_rho[j], pc.pr[j]);
                let dv = vi - gas.v[j];
                let dvdr = dv.dot(&dx);
                // Pressure: a_i = −Σ m_j [f_i P_i/ρ_i² ∇W_i + f_j P_j/ρ_j² ∇W_j].
                let fwi_r = f_i * dw_i * rinv;
                let fwj_r = f_j * dw_j * rinv;
                let acc_p = (pr_i * dw_i + pr_j * dw_j) * rinv;
                // Viscosity (SPHENIX): Π = −¼(α_i+α_j)(B_i+B_j) v_sig μ_ij/(ρ_i+ρ_j) with the
                // Balsara limiters B, convolved with the mean kernel gradient.
                let dvdr_h = dvdr + ctx.a * ctx.a * ctx.hubble * r2;
                let mu = ctx.a_factor_mu * dvdr_h.min(0.0) * rinv;
                let v_sig = signal_velocity_mu(c_fast[i], c_fast[j], mu, ctx);
                out.v_sig = out.v_sig.max(v_sig);
                out.min_ngb_bin = out.min_ngb_bin.min(gas.time.bin[j]);
                out.max_ngb_bin = out.max_ngb_bin.max(gas.time.bin[j]);
                let visc = -0.25 * (gas.alpha_visc[i] + gas.alpha_visc[j]) * (gas.balsara[i] + gas.balsara[j]) * v_sig * mu * inv_rho_ij;
                let visc_term = visc * 0.5 * (fwi_r + fwj_r);
                out.a -= mj * (acc_p + visc_term) * dx;
                // du/dt: P dV work of i plus half the viscous heating of the pair.
                out.du_dt += mj * pr_i * dvdr * dw_i * rinv + 0.5 * mj * visc_term * dvdr_h;
                // Conduction (Price 2008 form, SPHENIX signal speed and pressure-weighted α_D).
                // (inv_p_ij = 0 for P_i = P_j = 0, where α_D = 0.)
                let alpha_d = (p_i_abs * gas.alpha_diff[i] + p_j_abs * gas.alpha_diff[j]) * inv_p_ij;
                if alpha_d > 0.0 {
                    // Borrow et al. (2022) eq. 21–23: v_D = ½ α_D (√(2|P_i−P_j|/(ρ_i+ρ_j)) +
                    // |a^{(3γ−5)/2} v_ij·r̂_ij|) — the full, not only the converging, radial
                    // velocity — and du_i/dt = Σ m_j v_D (u_i − u_j)(f_i W'_i/ρ_i + f_j W'_j/ρ_j)
                    // with the kernel derivative W' = ∂W/∂r itself (not W'/r: that would make
                    // the term dimensionally wrong and h/r times too strong for close pairs).
                    let v_diff = alpha_d * 0.5 * ((2.0 * (p_i - p_j).abs() * inv_rho_ij).sqrt() + (ctx.a_factor_mu * dvdr_h * rinv).abs());
                    out.du_dt += mj * v_diff * (u_i - gas.u[j]) * (f_i * dw_i * inv_rho_i + f_j * dw_j * inv_rho_j);
                }
                // dh/dt = −(h_i/3) Σ (m_j/ρ_j) v_ij·∇_i W_ij.
                out.dh_dt -= mj * inv_rho_j * dvdr * dw_i * rinv;
                if M::ACTIVE {
                    let terms = PairTerms { dx, r, m_i: gas.mass[i], m_j: mj, rho_i, rho_j, inv_rho_i, inv_rho_j, inv_rho_sum: inv_rho_ij, fwi_r, fwj_r };
                    let pair = MhdPair { i, j, terms, dv, w_i };
                    scheme.force_pair(gas, mhd_fields, &pair, ctx, &mut out.mhd);
                }
            }
            out.dh_dt *= gas.h[i] / 3.0;
            out
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::pair_reciprocals;

    #[test]
    fn pair_reciprocals_match_separate_divisions() {
        // Three roundings (two products and the division) against one: a few ulp.
        for &(r, rho, p) in &[(0.013, 2.5, 0.7), (1e-6, 1e8, 3e-12), (0.5, 1.0, 1e5), (2.0, 1e-30, 1e-40)] {
            let (ri, rhoi, pi) = pair_reciprocals(r, rho, p);
            assert!((ri * r - 1.0).abs() < 1e-15, "1/r at {r}");
            assert!((rhoi * rho - 1.0).abs() < 1e-15, "1/rho at {rho}");
            assert!((pi * p - 1.0).abs() < 1e-15, "1/P at {p}");
        }
        // P_i = P_j = 0: separate divisions, 1/P̄ = 0 (α_D = 0), 1/r and 1/ρ̄ exact.
        assert_eq!(pair_reciprocals(0.25, 4.0, 0.0), (4.0, 0.25, 0.0));
        // A product below the normal range falls back to separate divisions.
        let (ri, rhoi, pi) = pair_reciprocals(1e-200, 1e-100, 1e-50);
        assert_eq!((ri, rhoi, pi), (1.0 / 1e-200, 1.0 / 1e-100, 1.0 / 1e-50));
    }
}
