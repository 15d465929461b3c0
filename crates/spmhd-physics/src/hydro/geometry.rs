//! The separations of one particle's neighbours, computed in a pass of their own before the
//! pair loop.
//!
//! In the gradient and force loops every pair term waits on r = √(x_ij²) and then on 1/r: a
//! square root and a division in a row, each with the latency of several multiplications.
//! The loop body is too long for the processor to overlap that wait with the next pair: a
//! quarter of the gradient loop's profile samples sat on it (docs/performance.md, session
//! 15). Taken out of the pair loop, the roots and divisions of all neighbours are independent
//! and run back to back (two at a time with SSE2). The values are the same to the bit as
//! computed in the pair loop: IEEE square roots and divisions are exactly rounded.

use spmhd_core::neighbours::Domain;
use spmhd_core::particles::Vec3;

/// x_ij, r and 1/r of the neighbours of one particle, in the list's order. Reused across
/// particles (one per rayon worker), so it allocates only when a longer list comes.
#[derive(Clone, Debug, Default)]
pub struct NeighbourGeometry {
    pub dx: Vec<Vec3>,
    pub r: Vec<f64>,
    pub rinv: Vec<f64>,
}

impl NeighbourGeometry {
    /// Fills x_ij, r and 1/r of `xi` to the particles `list` of `x` (minimum image).
    #[inline]
    pub fn fill(&mut self, domain: &Domain, x: &[Vec3], xi: &Vec3, list: &[u32]) {
        self.fill_separations(domain, x, xi, list);
        self.rinv.resize(list.len(), 0.0);
        for (ri, r) in self.rinv.iter_mut().zip(&self.r) {
            *ri = 1.0 / r;
        }
    }

    /// Fills x_ij and r only (`rinv` is left to the caller, as the force loop forms 1/r
    /// together with two other reciprocals: `force::pair_reciprocals`).
    #[inline]
    pub fn fill_separations(&mut self, domain: &Domain, x: &[Vec3], xi: &Vec3, list: &[u32]) {
        self.dx.clear();
        self.dx.extend(list.iter().map(|&j| domain.separation(xi, &x[j as usize])));
        self.r.resize(list.len(), 0.0);
        for (r, d) in self.r.iter_mut().zip(&self.dx) {
            *r = d.norm_squared();
        }
        for r in self.r.iter_mut() {
            *r = r.sqrt();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geometry_equals_the_inline_separations_to_the_bit() {
        let d = Domain::periodic(Vec3::new(1.0, 1.0, 1.0));
        let x: Vec<Vec3> = (0..40).map(|k| Vec3::new(0.37 * k as f64 % 1.0, 0.61 * k as f64 % 1.0, 0.13 * k as f64 % 1.0)).collect();
        let mut g = NeighbourGeometry::default();
        for i in [0usize, 7, 39] {
            let list: Vec<u32> = (0..40u32).filter(|&j| j as usize != i).collect();
            g.fill(&d, &x, &x[i], &list);
            assert_eq!(g.dx.len(), list.len());
            for (n, &j) in list.iter().enumerate() {
                let dx = d.separation(&x[i], &x[j as usize]);
                let r = dx.norm_squared().sqrt();
                assert_eq!(g.dx[n], dx);
                assert_eq!(g.r[n].to_bits(), r.to_bits());
                assert_eq!(g.rinv[n].to_bits(), (1.0 / r).to_bits());
            }
            // A shorter list reuses the buffers.
            g.fill(&d, &x, &x[i], &list[..3]);
            assert_eq!((g.dx.len(), g.r.len(), g.rinv.len()), (3, 3, 3));
        }
    }
}
