//! Per-particle quantities that the gradient and force loops read for every neighbour j.
//!
//! A floating-point division or square root costs several times the throughput of a
//! multiplication, and Rust (without fast-math) never turns `a / b` into `a * (1/b)`. A
//! per-pair quantity that depends on one particle only is therefore computed here once per
//! particle and step: the signal speed c (c_ms with MHD), 1/ρ, the reciprocal kernel support
//! 1/H = 1/(γ_K h) and the grad-h corrected pressure term f P/ρ² of the momentum equation.
//! The pair sums then differ from dividing in the loop by round-off only (docs/performance.md,
//! session 14).

use rayon::prelude::*;
use spmhd_core::kernel::Kernel;
use spmhd_core::particles::Gas;

/// Per-particle inputs of the pair loops, indexed like the gas store.
#[derive(Clone, Debug, Default)]
pub struct PairCache {
    /// Signal speed of each particle (c_s, or c_ms = sqrt(c_s² + v_A²) with MHD).
    pub c_fast: Vec<f64>,
    /// 1/ρ.
    pub inv_rho: Vec<f64>,
    /// 1/H = 1/(γ_K h), the argument of [`Kernel::eval3_inv`].
    pub inv_support: Vec<f64>,
    /// f P/ρ² (f the grad-h factor): the pressure term of the SPHENIX momentum equation.
    pub pr: Vec<f64>,
}

impl PairCache {
    /// The cache of every gas particle for kernel `K`, with the given signal speeds.
    pub fn new<K: Kernel>(gas: &Gas, c_fast: Vec<f64>) -> Self {
        let n = gas.len();
        let mut inv_rho = vec![0.0; n];
        let mut inv_support = vec![0.0; n];
        let mut pr = vec![0.0; n];
        inv_rho.par_iter_mut().zip(inv_support.par_iter_mut().zip(pr.par_iter_mut())).enumerate().for_each(|(i, (ir, (is, p)))| {
            let r = 1.0 / gas.rho[i];
            *ir = r;
            *is = K::inv_support3(gas.h[i]);
            *p = gas.f_gradh[i] * gas.pressure[i] * (r * r);
        });
        Self { c_fast, inv_rho, inv_support, pr }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use spmhd_core::kernel::QuinticSpline;

    #[test]
    fn pair_cache_holds_the_reciprocals() {
        let mut gas = Gas::new(3, false);
        for i in 0..3 {
            gas.rho[i] = 0.5 + i as f64;
            gas.h[i] = 0.1 * (1.0 + i as f64);
            gas.f_gradh[i] = 0.9;
            gas.pressure[i] = 2.0 + i as f64;
        }
        let c = PairCache::new::<QuinticSpline>(&gas, vec![1.0; 3]);
        for i in 0..3 {
            // One rounding in 1/ρ and one per product: a few ulp.
            assert!((c.inv_rho[i] * gas.rho[i] - 1.0).abs() < 4e-16);
            assert!((c.inv_support[i] * QuinticSpline::GAMMA[2] * gas.h[i] - 1.0).abs() < 4e-16);
            let want = gas.f_gradh[i] * gas.pressure[i] / (gas.rho[i] * gas.rho[i]);
            assert!((c.pr[i] / want - 1.0).abs() < 1e-15);
        }
    }
}
