//! Analytic-derivative lattice tests of the vector-potential hooks (the pattern and gates of
//! `mhd/validation.rs`: on a periodic BCC lattice with f = 1/Ω every SPH sum maps a Fourier
//! mode onto itself times a lattice symbol, computed independently in `testkit::Symbols`;
//! agreement with that prediction must be at round-off (`LATTICE_TOL` = 1e-10), and agreement
//! with the exact derivative within Phantom's `derivsmhd` gates scaled to our kernel's
//! smoothing error).
//!
//! Gate for B = ∇×A against the exact curl: the operator is the same difference curl as
//! direct induction's ∇×B, so Phantom's curl gate 1e-3 (psep L/100, M4) applies, scaled by the
//! ratio of smoothing errors 1 − Ŵ(2π) (ours/Phantom's) × 1.05 (BCC aliasing) exactly as in
//! `validation.rs` — for a single Fourier mode the relative error *is* 1 − κ(k)/k ≈ 1 − Ŵ(k).

use super::super::testkit::*;
use super::super::validation::{check, div_maxwell, div_maxwell_sym, ex, ey, ez, mat_at, params, phantom_v, score, score_s, TWO_PI};
use super::*;
use crate::mhd::dedner::NoCleaning;
use crate::mhd::direct_induction::DirectInduction;
use crate::mhd::operators::AntiSymmetric;
use crate::mhd::resistivity::NoResistivity;
use spmhd_core::kernel::{CubicSpline, Kernel, QuinticSpline};
use std::f64::consts::PI;

/// A periodic vector potential with |k| = 2π modes along every axis (so every component of
/// ∇×A, ∇·A and ∇A is exercised; the gates are scaled at k = 2π): A = (0.3/π)(sin 2πy,
/// sin 2πz, sin 2πx) + (0.1/π)(cos 2πz, 0, cos 2πy) + a ∇·A ≠ 0 part (0.2/π) sin 2πx x̂.
fn potential() -> TrigV {
    TrigV([
        Trig::sin(0.3 / PI, ey()).add(&Trig::cos(0.1 / PI, ez())).add(&Trig::sin(0.2 / PI, ex())),
        Trig::sin(0.3 / PI, ez()),
        Trig::sin(0.3 / PI, ex()).add(&Trig::cos(0.1 / PI, ey())),
    ])
}

const B_EXT: [f64; 3] = [0.2, 0.3, 0.5];

fn vp(prm: MhdParams, w0: f64, gauge: bool, res: VpResistivity) -> VectorPotential {
    VectorPotential::from_params(prm, w0, VpDivergence::AntiSymmetric, gauge, res)
}

/// Puts A (predicted and full), B_ext and G = 0 on the lattice.
fn set_a(c: &mut Cloud, a: &TrigV) {
    let n = c.gas.len();
    c.mf.a_vec = (0..2 * n).map(|k| a.eval(&c.gas.x[k % n])).collect();
    for i in 0..n {
        c.mf.b_over_rho_full[i] = Vec3::from(B_EXT);
        c.mf.psi_over_ch[i] = 0.0;
    }
}

fn lattice_suite<K: Kernel>(n: usize, eta: f64) {
    let mut c = bcc::<K>(n, eta, true);
    let np = c.gas.len();
    let (rho_s, f, h, m) = (c.gas.rho[0], c.gas.f_gradh[0], c.gas.h[0], c.gas.mass[0]);
    let sy = Symbols::bcc::<K>(n, h, m, rho_s, f);
    let kp = |k: &Vec3| sy.kappa(k);
    let smooth = 1.0 - w_hat::<K>(h)(TWO_PI);
    let smooth_ph = 1.0 - w_hat::<CubicSpline>(2.4 * 0.01 / CubicSpline::GAMMA[2])(TWO_PI);
    let scale = 1.05 * smooth / smooth_ph;
    println!("vector potential {} BCC {n}³ ({np} particles): 1 − Ŵ(2π) = {smooth:.3e}; gates = Phantom's × {scale:.2}", K::NAME);
    let ctx = LoopCtx::static_box(5.0 / 3.0, 1.0, K::GAMMA[2], 3.0, 0.1);
    let w0 = K::w0_3(1.0);
    let x = c.gas.x.clone();
    let af = potential();
    let vf = phantom_v();
    let at = |f: &TrigV| x.iter().map(|p| f.eval(p)).collect::<Vec<_>>();
    let at_s = |f: &Trig| x.iter().map(|p| f.eval(p)).collect::<Vec<_>>();
    let b_ext = Vec3::from(B_EXT);
    set_a(&mut c, &af);
    for i in 0..np {
        c.gas.v[i] = vf.eval(&x[i]);
        c.gas.pressure[i] = 0.0;
        c.gas.sound_speed[i] = 1.0;
        c.gas.v_sig[i] = 2.0;
    }

    // --- (A) B = B_ext + ∇×A, ∇·A through dG/dτ (c_h = 1, G = 0: dG/dτ = −C_hyp ∇·A),
    // dA/dτ = v × B_ext + (∇A)ᵀ v (G = 0, no Hubble term).
    let s = vp(params(), w0, true, VpResistivity::None);
    c.gradient_loop::<_, K>(&s, &ctx);
    let b_num: Vec<Vec3> = (0..np).map(|i| c.b(i)).collect();
    let exact: Vec<Vec3> = at(&af.curl()).iter().map(|b| b + b_ext).collect();
    let pred: Vec<Vec3> = at(&af.curl_sym(&kp)).iter().map(|b| b + b_ext).collect();
    check("B = curl A (+ B_ext)", &score(&b_num, &exact, &pred), [1e-3; 3], scale, 3);
    check("dG/dt = -div A", &score_s(&c.mf.dpsi_over_ch_dt, &at_s(&af.div().scale(-1.0)), &at_s(&af.div_sym(&kp).scale(-1.0))), [1e-3; 3], scale, 1);
    let ga = af.grad_sym(&kp);
    let exact: Vec<Vec3> = (0..np).map(|i| vf.eval(&x[i]).cross(&b_ext) + af.grad_eval(&x[i]).transpose() * vf.eval(&x[i])).collect();
    let pred: Vec<Vec3> = (0..np).map(|i| vf.eval(&x[i]).cross(&b_ext) + mat_at(&ga, &x[i]).transpose() * vf.eval(&x[i])).collect();
    check("dA/dt (normal gauge)", &score(&c.mf.db_over_rho_dt, &exact, &pred), [2e-3, 2e-3, 2e-2], scale, 3);

    // --- (B) the gauge term −a²∇G (v = 0, G a field): dA/dτ = −∇G, and dG/dτ's damping.
    let gf = Trig::sin(0.5 / PI, ex()).add(&Trig::cos(0.3 / PI, ey())).add(&Trig::sin(-0.2 / PI, ez()));
    for i in 0..np {
        c.gas.v[i] = Vec3::zeros();
        c.mf.psi_over_ch[i] = gf.eval(&x[i]);
    }
    c.gradient_loop::<_, K>(&s, &ctx);
    let exact: Vec<Vec3> = (0..np).map(|i| -Vec3::new(gf.d(0).eval(&x[i]), gf.d(1).eval(&x[i]), gf.d(2).eval(&x[i]))).collect();
    let pred: Vec<Vec3> = (0..np).map(|i| -Vec3::new(gf.d_sym(0, &kp).eval(&x[i]), gf.d_sym(1, &kp).eval(&x[i]), gf.d_sym(2, &kp).eval(&x[i]))).collect();
    check("gauge term -grad G", &score(&c.mf.db_over_rho_dt, &exact, &pred), [8.5e-4, 9.3e-4, 2e-3], scale, 3);
    let div_a = af.div_sym(&kp);
    let worst = (0..np)
        .map(|i| {
            let want = -div_a.eval(&x[i]) - c.mf.psi_over_ch[i] / h;
            (c.mf.dpsi_over_ch_dt[i] - want).abs() / want.abs().max(1.0)
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "dG/dt with damping: {worst}");
    // No gauge driving: G is not used and not evolved.
    let s0 = vp(params(), w0, false, VpResistivity::None);
    c.gradient_loop::<_, K>(&s0, &ctx);
    assert!(c.mf.db_over_rho_dt.iter().all(|d| d.norm() < 1e-14) && c.mf.dpsi_over_ch_dt.iter().all(|&d| d == 0.0));
    for i in 0..np {
        c.mf.psi_over_ch[i] = 0.0;
    }

    // --- (C) Maxwell stress + Børve correction on B = ∇×A, compared with the exact force of
    // that field and (bit for bit) with direct induction given the same B.
    let mut prm = params();
    prm.monopole_subtraction = 1.0;
    let s = vp(prm, w0, true, VpResistivity::None);
    c.gradient_loop::<_, K>(&s, &ctx);
    // Twice: the neighbour β of the first pass saw the B of the previous call.
    c.gradient_loop::<_, K>(&s, &ctx);
    let out = c.force_loop::<_, K>(&s, &ctx);
    let bf = TrigV([af.curl().0[0].add(&Trig::konst(B_EXT[0])), af.curl().0[1].add(&Trig::konst(B_EXT[1])), af.curl().0[2].add(&Trig::konst(B_EXT[2]))]);
    let bs = af.curl_sym(&kp);
    let bs = TrigV([bs.0[0].add(&Trig::konst(B_EXT[0])), bs.0[1].add(&Trig::konst(B_EXT[1])), bs.0[2].add(&Trig::konst(B_EXT[2]))]);
    // The lattice ∇×A is solenoidal under the lattice symbol (κ·(κ×Â) = 0): B is then exactly
    // the field direct induction would see with ∇·B = 0 at the symbol level, so the Børve term
    // vanishes in the prediction; a = −∇·M/ρ with the symbol derivative of the symbol field.
    let dm = div_maxwell(&bf);
    let dm_sym = div_maxwell_sym(&bs, &kp);
    let exact: Vec<Vec3> = at(&dm).iter().map(|v| -v / rho_s).collect();
    let bvals: Vec<Vec3> = at(&bs);
    let divb_sym = bs.div_sym(&kp);
    let pred: Vec<Vec3> = (0..np).map(|i| -(dm_sym.eval(&x[i]) + bvals[i] * divb_sym.eval(&x[i])) / rho_s).collect();
    let acc: Vec<Vec3> = out.iter().map(|o| o.0).collect();
    check("VP force (Maxwell + Borve)", &score(&acc, &exact, &pred), [2.5e-2; 3], scale, 3);
    let divb_dev = c.mf.div_b.iter().map(|d| d.abs()).fold(0.0, f64::max);
    let bmax = b_num.iter().map(|b| b.amax()).fold(0.0, f64::max);
    println!("  max |div B| h/|B|max of B = curl A on the lattice: {:.1e}", divb_dev * h / bmax);
    assert!(divb_dev * h / bmax < 1e-10, "lattice curl not solenoidal: {divb_dev}");
    // Direct induction with the same B (its B/ρ copied) gives the same force to round-off.
    let mut d = bcc::<K>(n, eta, true);
    for i in 0..np {
        d.gas.v[i] = Vec3::zeros();
        d.gas.pressure[i] = 0.0;
        d.gas.sound_speed[i] = 1.0;
        d.gas.v_sig[i] = 2.0;
        d.mf.b_over_rho[i] = c.mf.b_over_rho[i];
    }
    let di = DirectInduction::<AntiSymmetric, NoCleaning, NoResistivity>::from_params(prm, w0);
    d.gradient_loop::<_, K>(&di, &ctx);
    let out_di = d.force_loop::<_, K>(&di, &ctx);
    let amax = acc.iter().map(|a| a.amax()).fold(0.0, f64::max);
    let dev = (0..np).map(|i| (out_di[i].0 - acc[i]).amax()).fold(0.0, f64::max);
    println!("  VP vs DI force on the same B: {:.1e} of {amax:.2e}", dev);
    assert!(dev <= 1e-13 * amax, "VP and DI forces differ: {dev}");
    let cdev = (0..np).map(|i| (d.mf.curl_b[i] - c.mf.curl_b[i]).amax() + (d.mf.grad_b[i] - c.mf.grad_b[i]).amax()).fold(0.0, f64::max);
    assert!(cdev < 1e-12, "curl B / grad B differ from direct induction: {cdev}");

    // --- (D) physical η on A: dA/dτ = η ∇²A (lattice: (2η)(Q(0) − Q(k)) per mode, as for B).
    let eta_r = 0.1;
    let mut prm = params();
    prm.resistive_eta = eta_r;
    let s = vp(prm, w0, false, VpResistivity::None);
    c.gradient_loop::<_, K>(&s, &ctx);
    c.force_loop::<_, K>(&s, &ctx);
    let lap = |f: &Trig| f.d(0).d(0).add(&f.d(1).d(1)).add(&f.d(2).d(2));
    let q0 = sy.q(&Vec3::zeros());
    let exact: Vec<Vec3> = at(&TrigV([lap(&af.0[0]), lap(&af.0[1]), lap(&af.0[2])])).iter().map(|v| v * eta_r).collect();
    let pred: Vec<Vec3> = at(&af.filter_k(&|k: &Vec3| 2.0 * (q0 - sy.q(k)))).iter().map(|v| v * eta_r).collect();
    check("physical eta: dA/dt = eta lap A", &score(&c.mf.db_over_rho_dt, &exact, &pred), [3.7e-2, 3.4e-2, 0.22], scale, 3);
}

#[test]
fn vector_potential_lattice_derivatives() {
    lattice_suite::<CubicSpline>(32, 1.2 * 2.0 / CubicSpline::GAMMA[2]);
    lattice_suite::<QuinticSpline>(24, 1.2);
}

/// Beltrami field (thesis eq. 3.1): A = B/k gives ∇×A = B to the smoothing error of one mode,
/// |k|-scaled: the relative error is 1 − κ(k)/k, ≈ 1 − Ŵ(k) (`validation.rs` docs), gate
/// 1.05 × (1 − Ŵ(k)) + 1e-10 per component amplitude.
#[test]
fn vector_potential_beltrami_initial_field() {
    let n = 24;
    let mut c = bcc::<QuinticSpline>(n, 1.2, true);
    let np = c.gas.len();
    let k = TWO_PI;
    let b0 = 0.7;
    let ctx = LoopCtx::static_box(5.0 / 3.0, 1.0, QuinticSpline::GAMMA[2], 3.0, 0.1);
    let b: Vec<Vec3> = c.gas.x.iter().map(|x| crate::ics::cosmo::beltrami_field(x, b0, k)).collect();
    let s = vp(params(), QuinticSpline::w0_3(1.0), true, VpResistivity::None).with_beltrami_k(k);
    s.init_from_b(&c.gas, &mut c.mf, &b, &ctx);
    assert_eq!(c.mf.a_vec.len(), 2 * np);
    let bext = c.mf.b_over_rho_full[0];
    assert!(bext.amax() < 1e-12 * b0, "Beltrami mean field {bext:?}");
    for i in 0..np {
        assert!((c.mf.a_vec[i] - crate::ics::cosmo::beltrami_vector_potential(&c.gas.x[i], b0, k)).amax() < 1e-12 * b0);
        assert_eq!(c.mf.a_vec[i], c.mf.a_vec[np + i]);
    }
    for i in 0..np {
        c.gas.v[i] = Vec3::zeros();
        c.gas.v_sig[i] = 2.0;
        c.gas.sound_speed[i] = 1.0;
        c.gas.pressure[i] = 1.0;
    }
    c.gradient_loop::<_, QuinticSpline>(&s, &ctx);
    let err = (0..np).map(|i| (c.b(i) - b[i]).amax()).fold(0.0, f64::max) / (2.0 * b0);
    let smooth = 1.0 - w_hat::<QuinticSpline>(c.gas.h[0])(k);
    println!("Beltrami: max |curl(B/k) − B|/max|B| = {err:.3e}, 1 − Ŵ(k) = {smooth:.3e}");
    assert!(err <= 1.05 * smooth + 1e-10, "{err} vs {smooth}");
    // Force-free: |a| ≪ |B|²k/ρ (the Maxwell stress of a Beltrami field cancels; what is left is
    // the smoothing error of the two curls).
    let out = c.force_loop::<_, QuinticSpline>(&s, &ctx);
    let amax = out.iter().map(|o| o.0.amax()).fold(0.0, f64::max);
    println!("Beltrami: max |a_mag| = {amax:.2e} vs B0² k/ρ = {:.2e}", b0 * b0 * k / c.gas.rho[0]);
    assert!(amax < 0.05 * b0 * b0 * k / c.gas.rho[0]);
}

/// init_from_b: the mean field is split off, a supplied A is kept (and duplicated into the full
/// copy), a uniform field needs no A, anything else without A is refused; drift, kick and
/// reset act on the predicted/full halves; the external field follows a^{3γ/2−2}.
#[test]
fn vector_potential_lifecycle() {
    let mut c = bcc::<CubicSpline>(4, 1.2348, false);
    let np = c.gas.len();
    let mut ctx = LoopCtx::static_box(5.0 / 3.0, 1.0, CubicSpline::GAMMA[2], 3.0, 0.1);
    let s = vp(params(), CubicSpline::w0_3(1.0), true, VpResistivity::Hopkins2016);
    // Uniform field: A = 0, B_ext = B.
    let b = vec![Vec3::new(1.0, -2.0, 0.5); np];
    s.init_from_b(&c.gas, &mut c.mf, &b, &ctx);
    assert!(c.mf.a_vec.iter().all(|a| *a == Vec3::zeros()) && c.mf.a_vec.len() == 2 * np);
    assert!((c.mf.b_over_rho_full[3] - b[0]).amax() < 1e-14);
    assert!((c.mf.b_over_rho[3] * c.gas.rho[3] - b[0]).amax() < 1e-14);
    // Supplied A is kept.
    c.mf.a_vec = (0..np).map(|i| Vec3::new(i as f64, 0.0, 1.0)).collect();
    s.init_from_b(&c.gas, &mut c.mf, &b, &ctx);
    assert_eq!(c.mf.a_vec[5], Vec3::new(5.0, 0.0, 1.0));
    assert_eq!(c.mf.a_vec[np + 5], Vec3::new(5.0, 0.0, 1.0));
    // Drift / kick / reset.
    c.mf.db_over_rho_dt[5] = Vec3::new(1.0, 2.0, 3.0);
    c.mf.dpsi_over_ch_dt[5] = 4.0;
    s.drift(&mut c.mf, 5, 0.5);
    assert_eq!(c.mf.a_vec[5], Vec3::new(5.5, 1.0, 2.5));
    assert_eq!(c.mf.a_vec[np + 5], Vec3::new(5.0, 0.0, 1.0));
    assert_eq!(c.mf.psi_over_ch[5], 2.0);
    s.kick(&mut c.mf, 5, 0.25);
    assert_eq!(c.mf.a_vec[np + 5], Vec3::new(5.25, 0.5, 1.75));
    assert_eq!(c.mf.psi_over_ch_full[5], 1.0);
    s.reset_predicted(&mut c.mf, 5);
    assert_eq!(c.mf.a_vec[5], c.mf.a_vec[np + 5]);
    assert_eq!(c.mf.psi_over_ch[5], 1.0);
    // External field in an expanding background: B_ext,c ∝ a^{3γ/2−2} (= a^{1/2} for γ = 5/3).
    ctx.a = 0.25;
    s.init_from_b(&c.gas, &mut c.mf, &b, &ctx);
    assert!((VectorPotential::external_field(&c.mf, 0, &ctx) - b[0]).amax() < 1e-14);
    ctx.a = 1.0;
    assert!((VectorPotential::external_field(&c.mf, 0, &ctx) - b[0] * 2.0).amax() < 1e-13);
    // Time step: only the resistive limit.
    assert_eq!(s.timestep(&c.gas, &c.mf, 0, &ctx), f64::INFINITY);
    assert_eq!(<VectorPotential as MhdScheme>::NAME, "vector-potential");
    // A non-uniform field without A or Beltrami k is refused.
    c.mf.a_vec.clear();
    let b2: Vec<Vec3> = (0..np).map(|i| Vec3::new((i % 3) as f64, 0.0, 0.0)).collect();
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| s.init_from_b(&c.gas, &mut c.mf.clone(), &b2, &ctx)));
    assert!(r.is_err());
}

/// Scheme names of the `Schemes:` axes.
#[test]
fn vector_potential_config_names() {
    let p = Mhd::default();
    let s = VectorPotential::new::<QuinticSpline>(&p, "symmetric", "none", "price2018").unwrap();
    assert_eq!((s.divergence, s.gauge_driving, s.resistivity), (VpDivergence::Symmetric, false, VpResistivity::Price2018));
    assert!(VectorPotential::new::<QuinticSpline>(&p, "anti-symmetric", "dedner", "ohm").unwrap_err().contains("hopkins2016"));
    assert!(VectorPotential::new::<QuinticSpline>(&p, "wrong", "dedner", "none").is_err());
    // `MHD:vp_smooth_b`: off by default, on on request (parsing: `config.rs` tests).
    assert!(!s.smooth_b && !s.smoothing_on());
    let on = Mhd { vp_smooth_b: true, ..Mhd::default() };
    let s = VectorPotential::new::<QuinticSpline>(&on, "symmetric", "none", "none").unwrap();
    assert!(s.smooth_b && s.smoothing_on());
    #[cfg(feature = "mhd-vector-potential")]
    {
        let r = spmhd_core::registry::lookup(spmhd_core::registry::Axis::MhdScheme, "vector-potential").unwrap();
        assert_eq!((r.krate, r.feature, r.section), ("spmhd-physics", "mhd-vector-potential", Some("MHD")));
    }
}

/// Lattice symbol of the smoothing pass (module docs eq. S) by direct summation over the BCC
/// offsets within the support, y = 0 included, independently of the loop code:
/// S(k) = Σ_y W(|y|) cos(k·y) / Σ_y W(|y|).
fn smoothing_symbol<K: Kernel>(n: usize, h: f64, k: &Vec3) -> f64 {
    let a = 1.0 / n as f64;
    let hh = K::GAMMA[2] * h;
    let nn = (hh / a).ceil() as i64 + 1;
    let (mut num, mut den) = (0.0, 0.0);
    for i in -nn..=nn {
        for j in -nn..=nn {
            for l in -nn..=nn {
                let c = Vec3::new(i as f64, j as f64, l as f64) * a;
                for y in [c, c + Vec3::new(0.5, 0.5, 0.5) * a] {
                    let w = K::eval3(y.norm(), h).0;
                    num += w * k.dot(&y).cos();
                    den += w;
                }
            }
        }
    }
    num / den
}

/// Runs the engine's smoothing pass (`hydro::smooth`) over every particle and `end_smooth`.
fn smoothing_pass<K: Kernel>(c: &mut Cloud, s: &VectorPotential, ctx: &LoopCtx) {
    let all: Vec<usize> = (0..c.gas.len()).collect();
    let out = crate::hydro::smooth::smooth::<K, VectorPotential>(&c.grid, &c.gas, &c.mf, &all, s);
    for (i, acc) in out.into_iter().enumerate() {
        s.end_smooth(&c.gas, &mut c.mf, i, acc, ctx);
    }
}

/// B smoothing (eq. S): (a) the identity on a uniform field, through the whole gradient →
/// smoothing path with A = 0 and B = B_ext (the weights sum to one: round-off, gate 1e-14
/// relative); (b) a sum of Fourier modes is multiplied mode by mode by the lattice symbol S(k)
/// of an independent direct sum (round-off, gate 1e-12 of the amplitude), and S(k) is the
/// kernel's Fourier transform Ŵ(k) up to the BCC aliasing (1 − S within 5 % of 1 − Ŵ, the
/// 1.05 aliasing allowance of the other lattice gates).
fn smoothing_suite<K: Kernel>(n: usize, eta: f64) {
    let mut c = bcc::<K>(n, eta, true);
    let np = c.gas.len();
    let h = c.gas.h[0];
    let ctx = LoopCtx::static_box(5.0 / 3.0, 1.0, K::GAMMA[2], 3.0, 0.1);
    let s = vp(params(), K::w0_3(1.0), true, VpResistivity::None).with_smoothing(true);
    assert!(s.smooth_b && s.smoothing_on() && <VectorPotential as MhdScheme>::NEEDS_SMOOTHING);
    let zero = TrigV([Trig::konst(0.0), Trig::konst(0.0), Trig::konst(0.0)]);
    set_a(&mut c, &zero);
    for i in 0..np {
        c.gas.sound_speed[i] = 1.0;
        c.gas.v_sig[i] = 2.0;
    }
    c.gradient_loop::<_, K>(&s, &ctx);
    assert_eq!(c.mf.b_raw_over_rho.len(), np);
    smoothing_pass::<K>(&mut c, &s, &ctx);
    let b_ext = Vec3::from(B_EXT);
    let e_uni = (0..np).map(|i| (c.b(i) - b_ext).amax()).fold(0.0, f64::max) / b_ext.amax();
    println!("B smoothing {} BCC {n}³ ({np}): uniform B_ext: max|B̄ − B_ext|/|B_ext| = {e_uni:.1e}", K::NAME);
    assert!(e_uni < 1e-14, "uniform field not preserved: {e_uni:e}");

    // (b) B = B_ext + 0.4 sin(4πx) ŷ + 0.3 cos(2π(y + z)) x̂ + 0.2 sin(2π(x + y + z)) ẑ.
    let modes = [(Vec3::new(2.0, 0.0, 0.0) * TWO_PI, 0.4, 1usize, true), (Vec3::new(0.0, 1.0, 1.0) * TWO_PI, 0.3, 0, false), (Vec3::new(1.0, 1.0, 1.0) * TWO_PI, 0.2, 2, true)];
    let field = |x: &Vec3, damp: &dyn Fn(&Vec3) -> f64| {
        let mut b = b_ext;
        for (k, amp, comp, sin) in &modes {
            let ph = k.dot(x);
            b[*comp] += amp * damp(k) * if *sin { ph.sin() } else { ph.cos() };
        }
        b
    };
    for i in 0..np {
        c.mf.b_raw_over_rho[i] = field(&c.gas.x[i], &|_| 1.0) / c.gas.rho[i];
    }
    smoothing_pass::<K>(&mut c, &s, &ctx);
    let sym = |k: &Vec3| smoothing_symbol::<K>(n, h, k);
    let e_sym = (0..np).map(|i| (c.b(i) - field(&c.gas.x[i], &sym)).amax()).fold(0.0, f64::max) / 0.4;
    let wh = w_hat::<K>(h);
    for (k, _, _, _) in &modes {
        let (sk, wk) = (sym(k), wh(k.norm()));
        println!("  |k| = {:.3}: S(k) = {sk:.6} (damping 1 − S = {:.3e}), kernel FT Ŵ = {wk:.6} (1 − Ŵ = {:.3e})", k.norm(), 1.0 - sk, 1.0 - wk);
        assert!(((1.0 - sk) - (1.0 - wk)).abs() <= 0.05 * (1.0 - wk), "S(k) {sk} vs Ŵ(k) {wk}");
        assert!(1.0 - sk > 1e-4, "the test modes must be damped measurably");
    }
    println!("  modes: max|B̄ − S(k)-damped field|/amplitude = {e_sym:.1e}");
    assert!(e_sym < 1e-12, "smoothing vs lattice symbol: {e_sym:e}");
}

#[test]
fn vector_potential_b_smoothing() {
    smoothing_suite::<CubicSpline>(16, 1.2 * 2.0 / CubicSpline::GAMMA[2]);
    smoothing_suite::<QuinticSpline>(12, 1.2);
}
