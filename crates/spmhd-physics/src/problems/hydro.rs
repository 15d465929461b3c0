//! Pure-hydrodynamics validation problems (and the periodic shock-tube geometry shared with
//! Brio–Wu).

use super::{bcc_cells_per_unit, number_density, Builder, H_GUESS_ETA};
use crate::ics::glass::glass;
use crate::ics::lattice::{fill_box, LatticeKind};
use crate::scene::Scene;
use spmhd_core::kernel::{CubicSpline, Kernel};
use spmhd_core::neighbours::Domain;
use spmhd_core::particles::Vec3;

// ---------------------------------------------------------------------------------------------
// Periodic shock tube.

/// Length of the periodic shock tubes (x ∈ [0, 2)).
pub const TUBE_LENGTH: f64 = 2.0;
/// Interface in the standard orientation: dense ("left") state at x < 1.5, sparse at x > 1.5.
/// Compare with a reference solution at ξ = x − 1.5.
pub const TUBE_INTERFACE: f64 = 1.5;
/// Mirror-image interface: sparse state at x < 0.5, dense at x > 0.5. The flow there is the
/// reference solution reflected, q(x) = q_ref(0.5 − x) with v_x (and, for Brio–Wu, v_y) negated.
pub const TUBE_INTERFACE_MIRRORED: f64 = 0.5;
/// Extent of the dense state: [0.5, 1.5).
pub const TUBE_DENSE_REGION: (f64, f64) = (0.5, 1.5);

/// A uniform primitive state of a shock tube.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TubeState {
    pub rho: f64,
    pub p: f64,
    pub v: Vec3,
    pub b: Vec3,
}

/// Smallest tube section in sparse BCC cells: the periodic section must hold two kernel
/// supports of the sparse gas (cubic spline at η = 1.2348: support 1.96 cells; quintic at
/// η = 1.3663: 2.17 cells, so 4 cells is the minimum-image limit for both within a margin
/// the neighbour search checks).
pub const TUBE_MIN_WIDTH_CELLS: usize = 4;

/// Cell counts of the tube: (dense cells per unit length, sparse cells across the section).
/// `width` overrides the section (`InitialConditions:tube_width`, sparse cells); by default it
/// is ≈ 1/8 of the tube length and at least [`TUBE_MIN_WIDTH_CELLS`].
pub(crate) fn tube_cells(resolution: usize, width: Option<usize>) -> (usize, usize) {
    // Dense cells per unit length: even, so that the sparse lattice (cells twice as large) has
    // an integer number of cells in its unit-length region too.
    let c_dense = 2 * ((resolution as f64 / (2.0 * 2f64.cbrt())).round() as usize).max(2);
    let c_sparse = c_dense / 2;
    // Cross-section: ≈ 1/8 of the tube length, at least 4 sparse cells.
    let k_sparse = width.unwrap_or(((0.25 * c_sparse as f64).round() as usize).max(TUBE_MIN_WIDTH_CELLS));
    (c_dense, k_sparse)
}

/// Particle arrangement of the shock tubes (`InitialConditions:tube_lattice`) and of the
/// uniform-box MHD problems (`InitialConditions:lattice`, `mhd::Layout`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lattice {
    /// BCC lattices (default): planar layers, no noise, but plane-by-plane ringing of the
    /// expanding lattice in a rarefaction is not damped (docs/validation.md, Sod).
    #[default]
    Bcc,
    /// A relaxed periodic glass ([`crate::ics::glass`]). In a tube (seed [`TUBE_GLASS_SEED`]):
    /// a glass of the sparse region, shrunk by 2 and tiled 2 × 2 × 2 for the dense region. In a
    /// uniform box: one glass with the BCC particle count to rounding (`mhd::UNIFORM_GLASS_SEED`).
    Glass,
}

/// The former name of [`Lattice`], from when only the shock tubes took it.
#[deprecated(since = "0.1.0", note = "renamed to `Lattice`: it also selects `InitialConditions:lattice` of the uniform-box problems")]
pub type TubeLattice = Lattice;

impl Lattice {
    /// Parses `bcc` / `glass` (case-insensitive): the values of `InitialConditions:tube_lattice`
    /// and of `InitialConditions:lattice` (the uniform-box problems, `mhd::Layout`).
    pub fn parse(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "bcc" => Ok(Self::Bcc),
            "glass" => Ok(Self::Glass),
            other => Err(format!("unknown lattice `{other}`; use `bcc` (the default) or `glass`")),
        }
    }
}

/// Seed of the glass of the shock tubes built with [`Lattice::Glass`].
pub const TUBE_GLASS_SEED: u64 = 0x50D_7B;

/// Periodic tube x ∈ [0, 2) × [0, W)², dense state in [0.5, 1.5) on a BCC lattice (or glass,
/// [`Lattice`]) with cells half the size (per dimension) of the sparse lattice filling
/// [1.5, 2) ∪ [0, 0.5); equal particle masses, so `dense.rho / sparse.rho` must be 8.
pub(crate) fn tube(
    resolution: usize,
    width: Option<usize>,
    lattice: Lattice,
    dense: TubeState,
    sparse: TubeState,
    gamma: f64,
    t_end: f64,
    name: &str,
    mhd: bool,
) -> Scene {
    assert!(
        (dense.rho / sparse.rho - 8.0).abs() < 1e-12,
        "equal-mass tube needs a density ratio of 8 (2x spacing per dimension)"
    );
    let (c_dense, k_sparse) = tube_cells(resolution, width);
    let c_sparse = c_dense / 2;
    let w = k_sparse as f64 / c_sparse as f64;
    let size = Vec3::new(TUBE_LENGTH, w, w);
    let domain = Domain::periodic(size);
    let extent = Vec3::new(1.0, w, w);
    let (xd, xs, m) = match lattice {
        Lattice::Bcc => {
            let dense_cells = [c_dense, 2 * k_sparse, 2 * k_sparse];
            let sparse_cells = [c_sparse, k_sparse, k_sparse];
            let xd = fill_box(LatticeKind::Bcc, dense_cells, Vec3::new(TUBE_DENSE_REGION.0, 0.0, 0.0), extent);
            let xs = fill_box(LatticeKind::Bcc, sparse_cells, Vec3::new(TUBE_DENSE_REGION.1, 0.0, 0.0), extent);
            (xd, xs, dense.rho / number_density(LatticeKind::Bcc, dense_cells, extent))
        }
        Lattice::Glass => {
            // One periodic glass of the sparse region (same mean number density as its BCC
            // lattice, 2 c_sparse³ per unit volume); the dense region is the same glass shrunk
            // by 2 and tiled 2 × 2 × 2, so the number-density ratio is exactly 8 and both
            // regions are seamless across their own periodic faces (SWIFT stacks
            // glassCube_64 / glassCube_32 the same way for its 3-D Sod tube).
            let n_side = ((2.0 * (c_sparse as f64).powi(3)).cbrt()).round() as usize;
            let g = glass(n_side, extent, TUBE_GLASS_SEED);
            let xs: Vec<Vec3> = g.positions.iter().map(|p| Vec3::new(TUBE_DENSE_REGION.1 + p.x, p.y, p.z)).collect();
            let mut xd = Vec::with_capacity(8 * g.positions.len());
            for (a, b, c) in (0..8).map(|k| (k & 1, (k >> 1) & 1, k >> 2)) {
                let off = Vec3::new(TUBE_DENSE_REGION.0 + 0.5 * a as f64, 0.5 * w * b as f64, 0.5 * w * c as f64);
                xd.extend(g.positions.iter().map(|p| off + 0.5 * p));
            }
            let m = dense.rho * extent.x * extent.y * extent.z / xd.len() as f64;
            (xd, xs, m)
        }
    };
    let mut b = Builder::with_capacity(xd.len() + xs.len());
    for x in xd {
        b.add(x, dense.v, m, dense.rho, dense.p, gamma, dense.b);
    }
    for x in xs {
        b.add(x, sparse.v, m, sparse.rho, sparse.p, gamma, sparse.b);
    }
    b.finish(name.to_string(), domain, gamma, t_end, mhd)
}

/// Sod (1978) shock tube in 3-D: ρ = 1, P = 1 (dense) / ρ = 0.125, P = 0.1 (sparse), v = 0,
/// γ = 5/3, t_end = 0.2.
///
/// Geometry ([`tube`]): periodic tube x ∈ [0, 2), dense state in [0.5, 1.5) on a BCC lattice
/// twice as fine per dimension as the sparse one (8× the number density, equal masses, so the
/// density jump is made by spacing). Interfaces at x = 1.5 ([`TUBE_INTERFACE`], standard
/// orientation: exact Riemann solution at ξ = x − 1.5) and x = 0.5
/// ([`TUBE_INTERFACE_MIRRORED`], mirrored). Cross-section W × W with W ≈ 0.25 (at least 4
/// sparse cells). `resolution` = dense particles per unit length (the dense BCC cell is
/// `1/c` with `c` = the even integer nearest `resolution / 2^{1/3}`).
/// With these states (exact solution: P* = 0.2939, u* = 0.8412, post-shock ρ = 0.2298) the
/// fastest signals — rarefaction head c_L = 1.291, shock 1.844 — travel < 0.37 by t = 0.2; the
/// two mirrored fans first meet at t = 0.27 (the shocks, half-way through the sparse gas).
pub fn sod(resolution: usize) -> Scene {
    sod_tube(resolution, None, Lattice::Bcc)
}

/// [`sod`] with the tube section set to `width` sparse cells (`None`: the default ≈ W/8). A
/// thin section (4 cells) makes the cost linear in the resolution, for convergence ladders in
/// the 1-D spacing.
pub fn sod_tube(resolution: usize, width: Option<usize>, lattice: Lattice) -> Scene {
    let gamma = 5.0 / 3.0;
    let dense = TubeState { rho: 1.0, p: 1.0, v: Vec3::zeros(), b: Vec3::zeros() };
    let sparse = TubeState { rho: 0.125, p: 0.1, v: Vec3::zeros(), b: Vec3::zeros() };
    tube(resolution, width, lattice, dense, sparse, gamma, 0.2, "sod", false)
}

// ---------------------------------------------------------------------------------------------
// Sedov–Taylor blast.

/// Centre of the Sedov blast.
pub const SEDOV_CENTRE: [f64; 3] = [0.5, 0.5, 0.5];
/// Blast energy.
pub const SEDOV_ENERGY: f64 = 1.0;
/// Background density and pressure.
pub const SEDOV_RHO: f64 = 1.0;
pub const SEDOV_P: f64 = 1e-6;
/// End time: the γ = 5/3 Sedov–Taylor shock is at R = 1.15167 (E t²/ρ)^{1/5} = 0.348, well
/// inside the half-box 0.5 (at t = 0.1 it would already be at 0.459).
pub const SEDOV_T_END: f64 = 0.05;

/// Sedov–Taylor point explosion (Sedov 1959; Taylor 1950): uniform ρ = 1, cold background
/// P = 1e-6, γ = 5/3, BCC lattice filling the periodic unit box; E = 1 added as thermal energy
/// to the particles around the box centre with weights W(|x − c|, h₀) (cubic spline at the
/// lattice's h₀ = 1.2348 × mean spacing, support ≈ 2.25 spacings, ≈ 48 particles), i.e. a
/// kernel-smoothed point source. t_end = 0.05 ([`SEDOV_T_END`], shock radius 0.348; the brief's
/// 0.1 would put the shock at 0.459, on top of the periodic images' fronts).
/// `resolution` = particles per unit length (BCC cells per unit length = round(res / 2^{1/3})).
pub fn sedov(resolution: usize) -> Scene {
    let gamma = 5.0 / 3.0;
    let c = bcc_cells_per_unit(resolution as f64, 4);
    let size = Vec3::new(1.0, 1.0, 1.0);
    let domain = Domain::periodic(size);
    let x = fill_box(LatticeKind::Bcc, [c, c, c], Vec3::zeros(), size);
    let m = SEDOV_RHO / number_density(LatticeKind::Bcc, [c, c, c], size);
    let h0 = H_GUESS_ETA * (m / SEDOV_RHO).cbrt();
    let centre = Vec3::from(SEDOV_CENTRE);
    let w: Vec<f64> = x.iter().map(|p| CubicSpline::eval3(domain.separation(p, &centre).norm(), h0).0).collect();
    let wsum: f64 = w.iter().sum();
    assert!(wsum > 0.0);
    let u0 = SEDOV_P / ((gamma - 1.0) * SEDOV_RHO);
    let mut b = Builder::with_capacity(x.len());
    for (p, wi) in x.into_iter().zip(w) {
        let u = u0 + SEDOV_ENERGY * wi / (wsum * m);
        b.add_u(p, Vec3::zeros(), m, SEDOV_RHO, u, Vec3::zeros());
    }
    b.finish("sedov".into(), domain, gamma, SEDOV_T_END, false)
}

// ---------------------------------------------------------------------------------------------
// Noh implosion.

/// Side of the periodic Noh box and its centre (SWIFT Noh_3D: box 2, centre (1, 1, 1)).
pub const NOH_BOX: f64 = 2.0;
pub const NOH_CENTRE: [f64; 3] = [1.0, 1.0, 1.0];
pub const NOH_T_END: f64 = 0.6;
/// Radius within which the analytic solution is valid at `NOH_T_END`: gas found at r at time t
/// started at r + t, so it has not been influenced by the periodic faces while r + t < 1.
pub const NOH_CLEAN_RADIUS: f64 = 0.4;

/// 3-D spherical Noh (1987) implosion: ρ = 1, P = 1e-6, |v| = 1 towards the box centre, γ = 5/3.
///
/// Geometry: periodic box [0, 2)³ centred on (1, 1, 1), as SWIFT's `Noh_3D` (box volume 8).
/// A periodic box is used because the engine has no open boundaries; the gas flowing out of
/// the box through the faces is replaced by the images' inflow only beyond the inscribed
/// sphere, so the exact solution — shock at r_s = t/3, ρ = 64 (= ((γ+1)/(γ−1))³) inside,
/// ρ = (1 + t/r)² outside, u = ½ behind the shock — holds for r < 1 − t ([`NOH_CLEAN_RADIUS`]
/// = 0.4 at t_end = 0.6). (In a unit box at t = 0.6 the stream along the face normals would
/// already have run out: material from r₀ < 0.8 has been shocked by then.)
/// `resolution` = particles per unit length (BCC cells = round(2 res / 2^{1/3}), ≥ 4).
pub fn noh(resolution: usize) -> Scene {
    let gamma = 5.0 / 3.0;
    let (rho, p) = (1.0, 1e-6);
    let c = ((NOH_BOX * resolution as f64 / 2f64.cbrt()).round() as usize).max(4);
    let size = Vec3::new(NOH_BOX, NOH_BOX, NOH_BOX);
    let domain = Domain::periodic(size);
    let x = fill_box(LatticeKind::Bcc, [c, c, c], Vec3::zeros(), size);
    let m = rho / number_density(LatticeKind::Bcc, [c, c, c], size);
    let centre = Vec3::from(NOH_CENTRE);
    let mut b = Builder::with_capacity(x.len());
    for pos in x {
        let d = pos - centre;
        let r = d.norm();
        let v = if r > 0.0 { -d / r } else { Vec3::zeros() };
        b.add(pos, v, m, rho, p, gamma, Vec3::zeros());
    }
    b.finish("noh".into(), domain, gamma, NOH_T_END, false)
}

// ---------------------------------------------------------------------------------------------
// Gresho–Chan vortex.

/// Centre of the Gresho vortex (x, y).
pub const GRESHO_CENTRE: [f64; 2] = [0.5, 0.5];
/// Background pressure P0 (value at the vortex centre).
pub const GRESHO_P0: f64 = 5.0;

/// Gresho–Chan vortex azimuthal velocity and pressure at cylindrical radius r (ρ = 1):
/// v_φ = 5r, P = P0 + 12.5 r² (r < 0.2); v_φ = 2 − 5r, P = P0 + 4 + 12.5 r² − 20 r + 4 ln(5r)
/// (0.2 ≤ r < 0.4); v_φ = 0, P = P0 − 2 + 4 ln 2 (r ≥ 0.4). Satisfies dP/dr = ρ v_φ²/r.
pub fn gresho_profile(r: f64) -> (f64, f64) {
    if r < 0.2 {
        (5.0 * r, GRESHO_P0 + 12.5 * r * r)
    } else if r < 0.4 {
        (2.0 - 5.0 * r, GRESHO_P0 + 4.0 + 12.5 * r * r - 20.0 * r + 4.0 * (5.0 * r).ln())
    } else {
        (0.0, GRESHO_P0 - 2.0 + 4.0 * 2f64.ln())
    }
}

/// Thin slab thickness, in BCC cells, for problems that are 2-D in nature.
pub(crate) const THIN_SLAB_CELLS: usize = 6;

/// Gresho–Chan (1990) vortex (as in Springel 2010, MNRAS 401, 791, sec. 8.2): ρ = 1, P0 = 5,
/// γ = 5/3, [`gresho_profile`] about (0.5, 0.5), in the periodic slab [0,1)² × [0, Lz) with
/// Lz = 6 BCC cells (≈ 7.6 mean spacings, > 3 kernel supports). A steady state: compare v_φ(r)
/// and P(r) at t_end = 1 with the initial profile.
/// `resolution` = particles per unit length (BCC cells per unit length = round(res / 2^{1/3}), ≥ 8).
pub fn gresho(resolution: usize) -> Scene {
    let gamma = 5.0 / 3.0;
    let rho = 1.0;
    let c = bcc_cells_per_unit(resolution as f64, 8);
    let kz = THIN_SLAB_CELLS;
    let size = Vec3::new(1.0, 1.0, kz as f64 / c as f64);
    let domain = Domain::periodic(size);
    let cells = [c, c, kz];
    let x = fill_box(LatticeKind::Bcc, cells, Vec3::zeros(), size);
    let m = rho / number_density(LatticeKind::Bcc, cells, size);
    let centre = Vec3::new(GRESHO_CENTRE[0], GRESHO_CENTRE[1], 0.0);
    let mut b = Builder::with_capacity(x.len());
    for pos in x {
        let mut d = domain.separation(&pos, &centre);
        d[2] = 0.0;
        let r = d.norm();
        let (vphi, p) = gresho_profile(r);
        let v = if r > 0.0 { Vec3::new(-d[1], d[0], 0.0) * (vphi / r) } else { Vec3::zeros() };
        b.add(pos, v, m, rho, p, gamma, Vec3::zeros());
    }
    b.finish("gresho".into(), domain, gamma, 1.0, false)
}
