//! Gradient loop: velocity divergence and curl, ∇²u for the conduction switch, the maximal
//! signal velocity, and the neighbour extremes the switches and the time-step limiter need
//! (SPHENIX, `swift-mhd-notes.md` §2.2). MHD gradient terms are accumulated alongside.

use super::geometry::NeighbourGeometry;
use super::pair_cache::PairCache;
use crate::mhd::{LoopCtx, MhdPair, MhdScheme};
use rayon::prelude::*;
use spmhd_core::kernel::Kernel;
use spmhd_core::neighbours::{Domain, NeighbourList};
use spmhd_core::particles::{Gas, MhdFields, Vec3};
use spmhd_core::traits::PairTerms;

#[derive(Copy, Clone, Debug, Default)]
pub struct GradientOut<G> {
    pub div_v: f64,
    pub curl_v: f64,
    pub lap_u: f64,
    pub v_sig: f64,
    /// Cullen & Dehnen's signal speed max_j (c̄_ij − μ_ij) ([`signal_velocity_cd`]), for the
    /// `cullen-dehnen` viscosity switch.
    pub v_sig_cd: f64,
    pub alpha_visc_max_ngb: f64,
    pub min_ngb_bin: u8,
    pub mhd: G,
}

/// μ_ij = a_μ min(v_ij·x_ij + a²H r², 0)/r (≤ 0; the approach speed along x̂_ij with the
/// Hubble flow, SWIFT `signal_velocity.h`), with 1/r already known: no division. Zero for
/// coincident particles (r = 0).
#[inline(always)]
pub fn approach_mu_rinv(dvdr: f64, r: f64, rinv: f64, ctx: &LoopCtx) -> f64 {
    let dvdr_h = dvdr + ctx.a * ctx.a * ctx.hubble * r * r;
    if r > 0.0 { ctx.a_factor_mu * dvdr_h.min(0.0) * rinv } else { 0.0 }
}

/// Signal velocity v_sig,ij = c_i + c_j − β μ_ij for μ_ij from [`approach_mu_rinv`]
/// (SWIFT `signal_velocity.h`, notes §1.5); c = c_ms with MHD.
#[inline(always)]
pub fn signal_velocity_mu(ci: f64, cj: f64, mu: f64, ctx: &LoopCtx) -> f64 {
    ci + cj - ctx.visc_beta * mu
}

/// Cullen & Dehnen's (2010) pair signal speed c̄_ij − μ_ij (c̄_ij = (c_i + c_j)/2, their
/// β = 1), whose neighbour maximum limits their viscosity switch.
#[inline(always)]
pub fn signal_velocity_cd(ci: f64, cj: f64, mu: f64) -> f64 {
    0.5 * (ci + cj) - mu
}

/// Runs the gradient loop for the active particles over their mutual neighbours `ngb` (one
/// list per active particle, in `active`'s order). `pc` holds the per-particle signal speeds
/// (c_s, or c_ms with MHD) and reciprocals ([`PairCache`]).
#[allow(clippy::too_many_arguments)]
pub fn gradient<K: Kernel, M: MhdScheme>(
    domain: &Domain,
    ngb: &NeighbourList,
    gas: &Gas,
    mhd_fields: &MhdFields,
    pc: &PairCache,
    active: &[usize],
    scheme: &M,
    ctx: &LoopCtx,
) -> Vec<GradientOut<M::Grad>> {
    let c_fast = &pc.c_fast[..];
    active
        .par_iter()
        .enumerate()
        .map_init(NeighbourGeometry::default, |geo, (k, &i)| {
            let xi = gas.x[i];
            let inv_hi = pc.inv_support[i];
            let (rho_i, u_i, vi) = (gas.rho[i], gas.u[i], gas.v[i]);
            let inv_rho_i = pc.inv_rho[i];
            let mut out = GradientOut::<M::Grad> { v_sig: 2.0 * c_fast[i], v_sig_cd: c_fast[i], min_ngb_bin: gas.time.bin[i], ..Default::default() };
            let mut curl = Vec3::zeros();
            let list = ngb.of(k);
            geo.fill(domain, &gas.x, &xi, list);
            for (n, &j) in list.iter().enumerate() {
                let j = j as usize;
                let (dx, r, rinv) = (geo.dx[n], geo.r[n], geo.rinv[n]);
                let dv = vi - gas.v[j];
                let dvdr = dv.dot(&dx);
                let mu = approach_mu_rinv(dvdr, r, rinv, ctx);
                out.v_sig = out.v_sig.max(signal_velocity_mu(c_fast[i], c_fast[j], mu, ctx));
                out.v_sig_cd = out.v_sig_cd.max(signal_velocity_cd(c_fast[i], c_fast[j], mu));
                out.alpha_visc_max_ngb = out.alpha_visc_max_ngb.max(gas.alpha_visc[j]);
                out.min_ngb_bin = out.min_ngb_bin.min(gas.time.bin[j]);
                if r * inv_hi < 1.0 {
                    let (w_i, dw_i) = K::eval3_inv(r, inv_hi);
                    let mj = gas.mass[j];
                    let inv_rho_j = pc.inv_rho[j];
                    let dw_r = dw_i * rinv;
                    // ∇·v_i = −(1/ρ_i) Σ m_j v_ij·∇_i W_ij ; ∇×v_i = (1/ρ_i) Σ m_j v_ij × ∇_i W_ij
                    out.div_v -= mj * dvdr * dw_r;
                    curl += mj * dv.cross(&dx) * dw_r;
                    // SPHENIX's ∇²u estimator (Borrow et al. 2022 eq. 25; Brookshaw 1985
                    // without its factor 2, which SPHENIX absorbs into β_D):
                    // Σ (m_j/ρ_j)(u_i − u_j) W'_i/r.
                    out.lap_u += mj * inv_rho_j * (u_i - gas.u[j]) * dw_r;
                    if M::ACTIVE {
                        let (_, dw_j) = K::eval3_inv(r, pc.inv_support[j]);
                        let terms = PairTerms {
                            dx,
                            r,
                            m_i: gas.mass[i],
                            m_j: mj,
                            rho_i,
                            rho_j: gas.rho[j],
                            inv_rho_i,
                            inv_rho_j,
                            inv_rho_sum: f64::NAN,
                            fwi_r: gas.f_gradh[i] * dw_r,
                            fwj_r: gas.f_gradh[j] * dw_j * rinv,
                        };
                        let pair = MhdPair { i, j, terms, dv, w_i };
                        scheme.gradient_pair(gas, mhd_fields, &pair, ctx, &mut out.mhd);
                    }
                }
            }
            out.div_v *= inv_rho_i;
            out.curl_v = curl.norm() * inv_rho_i;
            // Hubble flow enters the physical divergence (SWIFT adds 3H).
            out.div_v = out.div_v / (ctx.a * ctx.a) + 3.0 * ctx.hubble;
            out.curl_v /= ctx.a * ctx.a;
            out
        })
        .collect()
}
