//! Ideal-MHD validation problems.

use super::hydro::{tube, Lattice, TubeState};
use super::{bcc_cells_per_unit, number_density, Builder};
use crate::ics::lattice::{fill_box, LatticeKind};
use crate::scene::Scene;
use spmhd_core::neighbours::Domain;
use spmhd_core::particles::Vec3;
use std::f64::consts::PI;

/// Slab [0,1)² × [0, Lz) for the 2-D-in-nature MHD problems: `c` BCC cells per unit length
/// (round(res / 2^{1/3}), ≥ 8) and `k_z = max(6, round(lz_target c))` cells across, so that
/// Lz = k_z / c ≈ `lz_target` and the lattice tiles the slab with cubic cells.
pub(crate) fn slab(resolution: usize, lz_target: f64) -> ([usize; 3], Vec3) {
    let c = bcc_cells_per_unit(resolution as f64, 8);
    let kz = ((lz_target * c as f64).round() as usize).max(super::hydro::THIN_SLAB_CELLS);
    ([c, c, kz], Vec3::new(1.0, 1.0, kz as f64 / c as f64))
}

/// Nominal slab thickness of the Orszag–Tang, blast and rotor problems (SWIFT: 1 × 1 × 0.25).
pub const SLAB_THICKNESS: f64 = 0.25;

/// Particle arrangement of the uniform-box MHD problems (`InitialConditions:lattice` and
/// `lattice_jitter`): the BCC lattice, optionally moved by [`jitter_positions`], or a relaxed
/// periodic glass ([`crate::ics::glass`]) with the lattice's number density.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Layout {
    /// Glass instead of the BCC lattice.
    pub glass: bool,
    /// Displacement amplitude in units of the mean spacing (BCC only; 0 = the exact lattice).
    pub jitter: f64,
}

impl Layout {
    /// The exact BCC lattice.
    pub const LATTICE: Layout = Layout { glass: false, jitter: 0.0 };
}

/// Seed of the glass of the uniform-box problems (fixed: a glass set-up repeats bit for bit,
/// whatever the thread count; see [`crate::ics::glass`]).
pub const UNIFORM_GLASS_SEED: u64 = 0x676c_6173_73; // "glass"

/// Uniform-density slab/box helper: returns (positions, mass, domain) for the box `size` that
/// `cells` BCC cells tile exactly. With [`Layout::glass`] the positions are a relaxed glass of
/// `round(2^{1/3} cells_k)` particles along each axis k (the lattice's 2 Π cells_k sites to the
/// rounding of each count; at Orszag–Tang res 66, 69,696 against 70,304; SWIFT's examples
/// start from glass cubes, swift-mhd-notes §3); otherwise the BCC lattice, moved by [`jitter_positions`]
/// when `jitter` > 0. The mass is ρ V / N for the actual count N, so the mean density is
/// exact. The callers set every field at the returned positions.
fn uniform(cells: [usize; 3], size: Vec3, rho: f64, layout: Layout) -> (Vec<Vec3>, f64, Domain) {
    let domain = Domain::periodic(size);
    let mut x = if layout.glass {
        let counts = cells.map(|c| ((2f64.cbrt() * c as f64).round() as usize).max(1));
        crate::ics::glass::glass_of_counts(counts, size, UNIFORM_GLASS_SEED, &Default::default()).positions
    } else {
        fill_box(LatticeKind::Bcc, cells, Vec3::zeros(), size)
    };
    let n = x.len() as f64 / (size[0] * size[1] * size[2]);
    if layout.jitter > 0.0 {
        jitter_positions(&mut x, &domain, layout.jitter * n.cbrt().recip(), JITTER_SEED);
    }
    (x, rho / n, domain)
}

/// Seed of [`jitter_positions`] for the built-in problems (fixed: a jittered set-up repeats bit
/// for bit).
pub const JITTER_SEED: u64 = 0x6a69_7474_6572; // "jitter"

/// Moves every position by an independent uniform deviate in [−`amplitude`, `amplitude`] per
/// axis (from one seeded stream, in particle order) and wraps it into the periodic `domain`.
///
/// Why: a 2-D flow on a slab of aligned BCC z-columns is a degenerate discrete state. The columns
/// stay aligned to round-off, and out-of-plane motion grows from round-off by about three
/// decades per 0.1 time units in the Orszag–Tang shear at 70,304 particles, whether or not the
/// field is on. So the moment the lattice becomes 3-D, and the errors that follow, depend on
/// the arithmetic precision. A seed far above round-off makes that moment a property of the
/// set-up (docs/validation.md, Orszag–Tang "Session 16"). Masses are unchanged, so the mean
/// density is exact and the local one fluctuates at O(`amplitude`/spacing).
pub fn jitter_positions(x: &mut [Vec3], domain: &Domain, amplitude: f64, seed: u64) {
    let mut rng = crate::ics::rng::Rng::new(seed);
    for p in x.iter_mut() {
        for k in 0..3 {
            p[k] += amplitude * rng.range(-1.0, 1.0);
        }
        domain.wrap(p);
    }
}

/// In-plane offset from (cx, cy) with the minimum-image convention (z component zero).
fn planar_offset(domain: &Domain, x: &Vec3, cx: f64, cy: f64) -> Vec3 {
    let mut d = domain.separation(x, &Vec3::new(cx, cy, x[2]));
    d[2] = 0.0;
    d
}

// ---------------------------------------------------------------------------------------------

/// Brio & Wu (1988) MHD shock tube (= Ryu & Jones 1995 5a; spmhd-validation.md §3a): γ = 2,
/// dense (ρ, P, B_y) = (1, 1, +1), sparse (0.125, 0.1, −1), B_x = 0.75, v = 0, t_end = 0.1.
///
/// Same periodic tube as [`super::sod`]: x ∈ [0, 2), dense state in [0.5, 1.5) on a BCC lattice
/// twice as fine per dimension (equal masses — SWIFT's stacked BCC 48/24 lattices,
/// swift-mhd-notes §3). At x = 1.5 ([`super::hydro::TUBE_INTERFACE`]) the set-up is the
/// reference problem (ξ = x − 1.5 ↔ the reference x ∈ [−0.5, 0.5], x0 = 0; plateau table in
/// spmhd-validation §3a). At x = 0.5 the states are the reference ones rotated by π about z
/// combined with B → −B (both exact symmetries of ideal MHD), so the solution there is
/// ρ, P, B_x, B_y (x) = ref(0.5 − x) and v_x, v_y (x) = −ref(0.5 − x). Waves span
/// ξ ∈ [−0.18, 0.37] at t = 0.1, far from the other interface.
pub fn brio_wu(resolution: usize) -> Scene {
    brio_wu_tube(resolution, None, Lattice::Bcc)
}

/// [`brio_wu`] with the tube section set to `width` sparse cells (see [`super::hydro::sod_tube`]).
pub fn brio_wu_tube(resolution: usize, width: Option<usize>, lattice: Lattice) -> Scene {
    let dense = TubeState { rho: 1.0, p: 1.0, v: Vec3::zeros(), b: Vec3::new(0.75, 1.0, 0.0) };
    let sparse = TubeState { rho: 0.125, p: 0.1, v: Vec3::zeros(), b: Vec3::new(0.75, -1.0, 0.0) };
    tube(resolution, width, lattice, dense, sparse, 2.0, 0.1, "brio-wu", true)
}

// ---------------------------------------------------------------------------------------------

/// Box of the circularly polarised Alfvén wave.
pub const ALFVEN_BOX: [f64; 3] = [3.0, 1.5, 1.5];
/// Wave amplitude (v_⊥ = B_⊥ amplitude), parallel field, wavelength.
pub const ALFVEN_AMPLITUDE: f64 = 0.1;
pub const ALFVEN_B_PAR: f64 = 1.0;
pub const ALFVEN_WAVELENGTH: f64 = 1.0;

/// Wave frame of the rotated Alfvén wave: (k̂, e₂, e₃) with sin α = 2/3, sin β = 2/√5
/// (Gardiner & Stone 2008): k̂ = (cos α cos β, cos α sin β, sin α), e₂ = (−sin β, cos β, 0),
/// e₃ = (−sin α cos β, −sin α sin β, cos α).
pub fn alfven_frame() -> (Vec3, Vec3, Vec3) {
    let (sa, sb): (f64, f64) = (2.0 / 3.0, 2.0 / 5f64.sqrt());
    let (ca, cb) = ((1.0 - sa * sa).sqrt(), (1.0 - sb * sb).sqrt());
    (Vec3::new(ca * cb, ca * sb, sa), Vec3::new(-sb, cb, 0.0), Vec3::new(-sa * cb, -sa * sb, ca))
}

/// Exact CPAW state (v, B) at position x and time t (ρ = 1, v_A = 1, travelling along −k̂).
pub fn alfven_state(x: &Vec3, t: f64) -> (Vec3, Vec3) {
    let (k, e2, e3) = alfven_frame();
    let phi = 2.0 * PI * (x.dot(&k) + t) / ALFVEN_WAVELENGTH;
    let perp = (e2 * phi.sin() + e3 * phi.cos()) * ALFVEN_AMPLITUDE;
    (perp, k * ALFVEN_B_PAR + perp)
}

/// Circularly polarised Alfvén wave in the 3-D rotated geometry (Tóth 2000 §6.3.1; Gardiner &
/// Stone 2008; Phantom/SWIFT 3-D version; spmhd-validation.md §3c): periodic box 3 × 1.5 × 1.5,
/// ρ = 1, P = 0.1, γ = 5/3, B = B∥ k̂ + B⊥, v = B⊥ = 0.1 (sin φ e₂ + cos φ e₃),
/// φ = 2π x·k̂ / λ, λ = 1, B∥ = 1 ⇒ v_A = 1; k·L is a multiple of 2π along every axis, so the
/// wave is periodic. With v⊥ = +B⊥/√ρ the wave travels along −k̂ ([`alfven_state`]);
/// t_end = 1 period (λ / v_A = 1), after which the state should equal the initial one.
/// `resolution` = particles per unit length (BCC cells along x: the even integer nearest
/// 3 res / 2^{1/3}, half as many along y and z — cubic cells, exact box).
pub fn alfven(resolution: usize) -> Scene {
    alfven_with(resolution, Layout::LATTICE)
}

/// [`alfven`] on the particle arrangement `layout` ([`Layout`]: the BCC lattice, jittered by
/// `InitialConditions:lattice_jitter`, or a glass, `InitialConditions:lattice: glass`); the
/// fields are set at the particle positions.
pub fn alfven_with(resolution: usize, layout: Layout) -> Scene {
    let gamma = 5.0 / 3.0;
    let (rho, p) = (1.0, 0.1);
    let cx = 2 * ((ALFVEN_BOX[0] * resolution as f64 / (2.0 * 2f64.cbrt())).round() as usize).max(4);
    let cells = [cx, cx / 2, cx / 2];
    let size = Vec3::from(ALFVEN_BOX);
    let (x, m, domain) = uniform(cells, size, rho, layout);
    let mut b = Builder::with_capacity(x.len());
    for pos in x {
        let (v, bf) = alfven_state(&pos, 0.0);
        b.add(pos, v, m, rho, p, gamma, bf);
    }
    let mut scene = b.finish("alfven".into(), domain, gamma, ALFVEN_WAVELENGTH / ALFVEN_B_PAR * rho.sqrt(), true);
    super::set_vector_potential(&mut scene, |x| alfven_vector_potential(x, 0.0));
    scene
}

/// Vector potential of the wave's B⊥ (the uniform B∥ k̂ is the mean field the vector-potential
/// scheme carries separately): A = B⊥/κ, κ = 2π/λ, since (k̂, e₂, e₃) is right-handed
/// (k̂ × e₂ = e₃) and ∇×(e₂ sin φ + e₃ cos φ) = κ (e₂ sin φ + e₃ cos φ). Coulomb gauge (A ⟂ k̂).
pub fn alfven_vector_potential(x: &Vec3, t: f64) -> Vec3 {
    let (k, _, _) = alfven_frame();
    let (_, b) = alfven_state(x, t);
    (b - k * ALFVEN_B_PAR) * (ALFVEN_WAVELENGTH / (2.0 * PI))
}

// ---------------------------------------------------------------------------------------------

/// Orszag–Tang vortex (Orszag & Tang 1979; 3-D slab as in SWIFT OrszagTangVortex / Phantom
/// orstang; spmhd-validation.md §3d): periodic slab [0,1)² × [0, Lz ≈ 0.25) ([`slab`]),
/// γ = 5/3, ρ0 = 25/(36π), P0 = 5/(12π) (c_s = 1, β0 = 10/3), v = (−sin 2πy, sin 2πx, 0),
/// B = B0 (−sin 2πy, sin 4πx, 0), B0 = 1/√(4π); t_end = 1 (standard cuts at t = 0.5,
/// y = 0.3125). Initial energies per unit area: E_kin = ρ0/2, E_mag = 1/(8π), E_th = P0/(γ−1).
pub fn orszag_tang(resolution: usize) -> Scene {
    orszag_tang_with(resolution, Layout::LATTICE)
}

/// [`orszag_tang`] on the particle arrangement `layout` ([`Layout`]: the BCC lattice, jittered by
/// `InitialConditions:lattice_jitter`, or a glass, `InitialConditions:lattice: glass`); the
/// fields are set at the particle positions.
pub fn orszag_tang_with(resolution: usize, layout: Layout) -> Scene {
    let gamma = 5.0 / 3.0;
    let rho = 25.0 / (36.0 * PI);
    let p = 5.0 / (12.0 * PI);
    let b0 = 1.0 / (4.0 * PI).sqrt();
    let (cells, size) = slab(resolution, SLAB_THICKNESS);
    let (x, m, domain) = uniform(cells, size, rho, layout);
    let tau = 2.0 * PI;
    let mut b = Builder::with_capacity(x.len());
    for pos in x {
        let (sx, sy) = (pos[0], pos[1]);
        let v = Vec3::new(-(tau * sy).sin(), (tau * sx).sin(), 0.0);
        let bf = Vec3::new(-(tau * sy).sin(), (2.0 * tau * sx).sin(), 0.0) * b0;
        b.add(pos, v, m, rho, p, gamma, bf);
    }
    let mut scene = b.finish("orszag-tang".into(), domain, gamma, 1.0, true);
    super::set_vector_potential(&mut scene, orszag_tang_vector_potential);
    scene
}

/// B = ∇×(A_z ẑ) of the Orszag–Tang field: A_z = B0 (cos 4πx/(4π) + cos 2πy/(2π))
/// (spmhd-validation.md §3d), B0 = 1/√(4π).
pub fn orszag_tang_vector_potential(x: &Vec3) -> Vec3 {
    let b0 = 1.0 / (4.0 * PI).sqrt();
    let tau = 2.0 * PI;
    Vec3::new(0.0, 0.0, b0 * ((2.0 * tau * x[0]).cos() / (2.0 * tau) + (tau * x[1]).cos() / tau))
}

// ---------------------------------------------------------------------------------------------

/// Current-loop box, loop radius, amplitude and advection velocity (Gardiner & Stone 2005 §5.2).
pub const CURRENT_LOOP_BOX: [f64; 2] = [2.0, 1.0];
pub const CURRENT_LOOP_RADIUS: f64 = 0.3;
pub const CURRENT_LOOP_A0: f64 = 1e-3;
pub const CURRENT_LOOP_V: [f64; 2] = [2.0, 1.0];

/// Vector potential of the current loop at time t (advected with v, periodic):
/// A_z = A0 (R − r) for r < R, 0 outside, r the in-plane distance to the moving centre.
pub fn current_loop_potential(domain: &Domain, x: &Vec3, t: f64) -> Vec3 {
    let (cx, cy) = current_loop_centre(t);
    let r = planar_offset(domain, x, cx, cy).norm();
    Vec3::new(0.0, 0.0, CURRENT_LOOP_A0 * (CURRENT_LOOP_RADIUS - r).max(0.0))
}

/// Exact field B = ∇×(A_z ẑ) = A0 (−Δy/r, Δx/r, 0) inside the loop at time t.
pub fn current_loop_field(domain: &Domain, x: &Vec3, t: f64) -> Vec3 {
    let (cx, cy) = current_loop_centre(t);
    let d = planar_offset(domain, x, cx, cy);
    let r = d.norm();
    if r < CURRENT_LOOP_RADIUS && r > 0.0 {
        Vec3::new(-d[1] / r, d[0] / r, 0.0) * CURRENT_LOOP_A0
    } else {
        Vec3::zeros()
    }
}

/// Loop centre at t (starts at the box centre (1, 0.5); back there at t = 1, 2, …).
pub fn current_loop_centre(t: f64) -> (f64, f64) {
    (
        (1.0 + CURRENT_LOOP_V[0] * t).rem_euclid(CURRENT_LOOP_BOX[0]),
        (0.5 + CURRENT_LOOP_V[1] * t).rem_euclid(CURRENT_LOOP_BOX[1]),
    )
}

/// Field-loop advection (Gardiner & Stone 2005 §5.2, 2-D version; spmhd-validation.md §2
/// `jadvect` and §4.7): periodic slab [0,2) × [0,1) × [0, Lz) (thin: ≥ 6 BCC cells, Lz ≈ 0.25),
/// ρ = 1, P = 1, γ = 5/3, uniform v = (2, 1, 0), weak loop A_z = A0 (R − r), A0 = 1e-3, R = 0.3
/// (β ≈ 2e6: the field is passive) centred at (1, 0.5); t_end = 2 (two crossings: the loop is
/// back at its start at t = 1 and t = 2). B is set point-wise (discontinuous at r = R and at
/// the centre); the vector-potential scheme starts from A_z instead ([`set_vector_potential`]).
/// The measure is the magnetic-energy decay E_mag(t)/E_mag(0) and L1 of B against the advected
/// loop.
///
/// [`set_vector_potential`]: super::set_vector_potential
pub fn current_loop(resolution: usize) -> Scene {
    current_loop_with(resolution, Layout::LATTICE)
}

/// [`current_loop`] on the particle arrangement `layout` ([`Layout`]: the BCC lattice, jittered by
/// `InitialConditions:lattice_jitter`, or a glass, `InitialConditions:lattice: glass`); the
/// fields are set at the particle positions.
pub fn current_loop_with(resolution: usize, layout: Layout) -> Scene {
    let gamma = 5.0 / 3.0;
    let (rho, p) = (1.0, 1.0);
    let c = bcc_cells_per_unit(resolution as f64, 8);
    let kz = ((SLAB_THICKNESS * c as f64).round() as usize).max(super::hydro::THIN_SLAB_CELLS);
    let cells = [2 * c, c, kz];
    let size = Vec3::new(CURRENT_LOOP_BOX[0], CURRENT_LOOP_BOX[1], kz as f64 / c as f64);
    let (x, m, domain) = uniform(cells, size, rho, layout);
    let v = Vec3::new(CURRENT_LOOP_V[0], CURRENT_LOOP_V[1], 0.0);
    let mut b = Builder::with_capacity(x.len());
    for pos in x {
        let bf = current_loop_field(&domain, &pos, 0.0);
        b.add(pos, v, m, rho, p, gamma, bf);
    }
    let mut scene = b.finish("current-loop".into(), domain, gamma, 2.0, true);
    super::set_vector_potential(&mut scene, |x| current_loop_potential(&domain, x, 0.0));
    scene
}

// ---------------------------------------------------------------------------------------------

/// Magnetised blast wave, SWIFT `MagneticBlastWave` variant (swift-mhd-notes §3; after Londrillo
/// & Del Zanna 2000 / Gardiner & Stone 2005): ρ = 1, P = 10 inside the cylinder r < 0.1 about
/// (0.5, 0.5), P = 0.1 outside (jump 100), B = (1, 1, 0)/√2 (|B| = 1: β = 0.2 outside, 20
/// inside), v = 0, γ = 5/3, periodic slab [0,1)² × [0, Lz ≈ 0.25), t_end = 0.2. (Phantom's
/// mhdblast is the stronger-field 3-D cousin: P 100/1, |B| = 10, r < 0.125, γ = 1.4.)
pub fn mhd_blast(resolution: usize) -> Scene {
    mhd_blast_with(resolution, Layout::LATTICE)
}

/// [`mhd_blast`] on the particle arrangement `layout` ([`Layout`]: the BCC lattice, jittered by
/// `InitialConditions:lattice_jitter`, or a glass, `InitialConditions:lattice: glass`); the
/// fields are set at the particle positions.
pub fn mhd_blast_with(resolution: usize, layout: Layout) -> Scene {
    let gamma = 5.0 / 3.0;
    let rho = 1.0;
    let (p_in, p_out, r0) = (10.0, 0.1, 0.1);
    let bf = Vec3::new(1.0, 1.0, 0.0) / 2f64.sqrt();
    let (cells, size) = slab(resolution, SLAB_THICKNESS);
    let (x, m, domain) = uniform(cells, size, rho, layout);
    let mut b = Builder::with_capacity(x.len());
    for pos in x {
        let r = planar_offset(&domain, &pos, 0.5, 0.5).norm();
        let p = if r < r0 { p_in } else { p_out };
        b.add(pos, Vec3::zeros(), m, rho, p, gamma, bf);
    }
    b.finish("mhd-blast".into(), domain, gamma, 0.2, true)
}

// ---------------------------------------------------------------------------------------------

/// Rotor radius, densities, edge speed.
pub const ROTOR_RADIUS: f64 = 0.1;
pub const ROTOR_RHO_IN: f64 = 10.0;
pub const ROTOR_RHO_OUT: f64 = 1.0;
pub const ROTOR_V0: f64 = 2.0;

/// Fast rotor (Balsara & Spicer 1999; SWIFT FastRotor and Phantom mhdrotor geometry, no taper):
/// a disc r < 0.1 about (0.5, 0.5) (a cylinder through the slab) with ρ = 10 in rigid rotation,
/// v = (v0/r0)(−(y − ½), x − ½, 0), v0 = 2; ambient ρ = 1 at rest; P = 1 and
/// B = (5/√(4π), 0, 0) everywhere; γ = 1.4; periodic slab [0,1)² × [0, Lz ≈ 0.25); t_end = 0.15.
///
/// The density jump is made by spacing: the disc is carved from a BCC lattice with
/// ≈ 10^{1/3} more cells per unit length than the ambient lattice (which is carved to r ≥ 0.1),
/// as SWIFT does with its denser inner lattice. Masses are set from each lattice's number
/// density (equal to within the rounding of the cell counts, typically < 3 %), so the interior
/// densities are exactly 10 and 1. `resolution` = particles per unit length of the *disc*
/// lattice (the denser one).
pub fn rotor(resolution: usize) -> Scene {
    let gamma = 1.4;
    let p = 1.0;
    let bf = Vec3::new(5.0 / (4.0 * PI).sqrt(), 0.0, 0.0);
    let c_in = bcc_cells_per_unit(resolution as f64, 16);
    let c_out = ((c_in as f64 / (ROTOR_RHO_IN / ROTOR_RHO_OUT).cbrt()).round() as usize).max(8);
    let kz_out = ((SLAB_THICKNESS * c_out as f64).round() as usize).max(super::hydro::THIN_SLAB_CELLS);
    let lz = kz_out as f64 / c_out as f64;
    let size = Vec3::new(1.0, 1.0, lz);
    let domain = Domain::periodic(size);
    let cells_out = [c_out, c_out, kz_out];
    let cells_in = [c_in, c_in, ((lz * c_in as f64).round() as usize).max(1)];
    let m_out = ROTOR_RHO_OUT / number_density(LatticeKind::Bcc, cells_out, size);
    let m_in = ROTOR_RHO_IN / number_density(LatticeKind::Bcc, cells_in, size);
    let omega = ROTOR_V0 / ROTOR_RADIUS;
    let mut b = Builder::default();
    for pos in fill_box(LatticeKind::Bcc, cells_in, Vec3::zeros(), size) {
        let d = planar_offset(&domain, &pos, 0.5, 0.5);
        if d.norm() < ROTOR_RADIUS {
            let v = Vec3::new(-d[1], d[0], 0.0) * omega;
            b.add(pos, v, m_in, ROTOR_RHO_IN, p, gamma, bf);
        }
    }
    for pos in fill_box(LatticeKind::Bcc, cells_out, Vec3::zeros(), size) {
        if planar_offset(&domain, &pos, 0.5, 0.5).norm() >= ROTOR_RADIUS {
            b.add(pos, Vec3::zeros(), m_out, ROTOR_RHO_OUT, p, gamma, bf);
        }
    }
    b.finish("rotor".into(), domain, gamma, 0.15, true)
}

// ---------------------------------------------------------------------------------------------

/// Monopole blob radius r0 = 1/√8 and centre (x, y) of the divergence-advection test.
pub const MONOPOLE_R0: f64 = 0.353_553_390_593_273_8;
pub const MONOPOLE_CENTRE: [f64; 2] = [0.5, 0.5];

/// Initial B of the divergence-advection test at x (before advection).
pub fn monopole_field(domain: &Domain, x: &Vec3) -> Vec3 {
    let b0 = 1.0 / (4.0 * PI).sqrt();
    let r = planar_offset(domain, x, MONOPOLE_CENTRE[0], MONOPOLE_CENTRE[1]).norm();
    let q = r / MONOPOLE_R0;
    let bx = if q < 1.0 { b0 * (q.powi(8) - 2.0 * q.powi(4) + 1.0) } else { 0.0 };
    Vec3::new(bx, 0.0, b0)
}

/// Divergence advection / cleaning test (Dedner et al. 2002, JCP 175, 645; Tricco & Price 2012; Tricco,
/// Price & Bate 2016; SWIFT `Monopole`, swift-mhd-notes §3): periodic box [0, 2)³ (the
/// Dedner domain [−0.5, 1.5]² shifted by +0.5, extended in z), ρ = 1, P = 6, γ = 5/3,
/// v = (1, 1, 0), B_z = 1/√(4π), B_x = (1/√(4π)) ((r/r0)⁸ − 2 (r/r0)⁴ + 1) for cylindrical
/// r < r0 = 1/√8 about (0.5, 0.5) (a cylinder along z, as in SWIFT's 3-D port), so ∇·B ≠ 0
/// inside the blob. t_end = 2: the flow crosses the box once diagonally and the blob returns to
/// its start. Run with artificial resistivity off to test pure cleaning (h|∇·B|/|B| decay).
/// `resolution` = particles per unit length (BCC cells = round(2 res / 2^{1/3}), ≥ 8).
pub fn monopole(resolution: usize) -> Scene {
    monopole_with(resolution, Layout::LATTICE)
}

/// [`monopole`] on the particle arrangement `layout` ([`Layout`]: the BCC lattice, jittered by
/// `InitialConditions:lattice_jitter`, or a glass, `InitialConditions:lattice: glass`); the
/// fields are set at the particle positions.
pub fn monopole_with(resolution: usize, layout: Layout) -> Scene {
    let gamma = 5.0 / 3.0;
    let (rho, p) = (1.0, 6.0);
    let c = ((2.0 * resolution as f64 / 2f64.cbrt()).round() as usize).max(8);
    let size = Vec3::new(2.0, 2.0, 2.0);
    let (x, m, domain) = uniform([c, c, c], size, rho, layout);
    let mut b = Builder::with_capacity(x.len());
    for pos in x {
        let bf = monopole_field(&domain, &pos);
        b.add(pos, Vec3::new(1.0, 1.0, 0.0), m, rho, p, gamma, bf);
    }
    b.finish("monopole".into(), domain, gamma, 2.0, true)
}
