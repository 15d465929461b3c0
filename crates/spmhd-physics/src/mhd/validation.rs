//! Validation of the direct-induction hooks without the engine.
//!
//! 1. Phantom `derivsmhd` (spmhd-validation.md §1.1): the analytic periodic fields of
//!    Phantom's test on a periodic BCC lattice (uniform ρ, f = 1/Ω from the grad-h sum, all
//!    particles active). Each operator is compared
//!    (a) with its **lattice symbol**: on a uniform Bravais lattice every SPH sum applied to a
//!        Fourier mode e^{ik·x} returns the mode times a symbol computed independently here by
//!        direct summation over the lattice offsets (the modified wavenumber
//!        κ(k) = −(f m/ρ) Σ_y sin(k·y) ∇W(y) for gradients, Σ_y (W'/r) cos k·y for Laplacian and
//!        Joule sums, Σ_y W' cos k·y for the Hopkins–Raives kernel). Products (Maxwell stress,
//!        |ΔB|²) are expanded into modes exactly. Agreement must be at round-off: this is
//!        the sharp test of signs, factors, indices and pairings;
//!    (b) with the **exact** derivative, Phantom-style (per particle, pass if |err| ≤ tol or
//!        |err|/|exact| ≤ tol; also reported normalised by the field amplitude). On a lattice
//!        with f = 1/Ω the second moment Σ_j m_j f W'/r y yᵀ = −ρI holds exactly (cubic
//!        symmetry + Σ m r W' = −3ρΩ), so the only error left is the kernel-smoothing error
//!        1 − Ŵ(k) ∝ (kσ)². Phantom's gates are for psep = L/100, hfact 1.2, M4, where that error
//!        is 8.5e-4 at k = 2π and its gates are ≈ 1–30 times it; we scale them by the ratio of the
//!        smoothing errors at k = 2π (computed to all orders from the kernels' Fourier transforms)
//!        times 1.05 for the BCC-vs-cubic lattice aliasing (measured: κ/k vs Ŵ differ by ≈ 1 %).
//!        Note: with f = 1 instead of 1/Ω the M4 kernel at this η has a −2 % error in the
//!        long-wave gradient on any lattice (Phantom's cubic lattice included), far above
//!        Phantom's gates; the grad-h factor is what makes Phantom's test pass.
//! 2. Exact identities on a random variable-h, variable-ρ set: momentum conservation of the
//!    Maxwell stress, energy conservation of hyperbolic cleaning through the hooks, and the
//!    resistive energy bookkeeping Σ m [du/dt + B·d(B/ρ)/dt/μ0] = 0 for every resistivity.

use super::dedner::{Dedner, NoCleaning};
use super::direct_induction::{DirectInduction, MhdParams};
use super::operators::{AntiSymmetric, Symmetric};
use super::resistivity::{Hopkins2016, NoResistivity, Price2018};
use super::scheme::{LoopCtx, MhdScheme};
use super::testkit::*;
use spmhd_core::config::TensileBeta;
use spmhd_core::kernel::{CubicSpline, Kernel, QuinticSpline};
use spmhd_core::particles::Vec3;
use std::f64::consts::PI;

pub(crate) const TWO_PI: f64 = 2.0 * PI;

pub(crate) fn params() -> MhdParams {
    MhdParams {
        monopole_subtraction: 0.0,
        artificial_diffusion: 0.0,
        hyperbolic_dedner: 1.0,
        hyperbolic_dedner_divv: 0.0,
        parabolic_dedner: 1.0,
        resistive_eta: 0.0,
        max_rel_change_b_over_rho: None,
        max_rel_change_psi_over_ch: None,
        r_epsi_to_eb: None,
        tensile_beta: TensileBeta::Rms,
    }
}

pub(crate) fn ex() -> Vec3 {
    Vec3::new(TWO_PI, 0.0, 0.0)
}
pub(crate) fn ey() -> Vec3 {
    Vec3::new(0.0, TWO_PI, 0.0)
}
pub(crate) fn ez() -> Vec3 {
    Vec3::new(0.0, 0.0, TWO_PI)
}

/// Phantom derivsmhd velocity (L = 1, x_min = 0).
pub(crate) fn phantom_v() -> TrigV {
    TrigV([
        Trig::sin(0.5 / PI, ex()),
        Trig::sin(0.5 / PI, ex()).add(&Trig::sin(-0.5 / PI, ez())),
        Trig::cos(0.05 / PI, ey() * 2.0),
    ])
}
/// Phantom derivsmhd field, B_ext = (0.2, 0.3, 0.5); ∇·B = cos 2πx on purpose.
fn phantom_b() -> TrigV {
    TrigV([
        Trig::cos(-5.0 / PI, ez()).add(&Trig::konst(0.2)).add(&Trig::sin(0.5 / PI, ex())),
        Trig::sin(5.0 / PI, ex()).add(&Trig::konst(0.3)),
        Trig::cos(15.0 / PI, ey()).add(&Trig::konst(0.5)),
    ])
}
/// ψ/c_h for the cleaning test (c_h = 1; Phantom's is "(0.5/π) sin 2πx' + …", one 2π mode per axis).
fn psi_field() -> Trig {
    Trig::sin(0.5 / PI, ex()).add(&Trig::cos(0.3 / PI, ey())).add(&Trig::sin(-0.2 / PI, ez()))
}

/// Maxwell stress divergence (∇·M)_j = ∂_j(B²/2) − Σ_i ∂_i(B_i B_j) (μ0 = 1).
pub(crate) fn div_maxwell(b: &TrigV) -> TrigV {
    let half_b2 = b.dot(b).scale(0.5);
    let comp = |j: usize| {
        let mut t = half_b2.d(j);
        for i in 0..3 {
            t = t.sub(&b.0[i].mul(&b.0[j]).d(i));
        }
        t
    };
    TrigV([comp(0), comp(1), comp(2)])
}

/// Errors of one quantity: Phantom `checkvalf` style per component (pass if |err| ≤ tol or
/// |err|/|exact| ≤ tol), the same normalised by the field amplitude (max_i |err| / max_i
/// |exact| per component), and the deviation from the lattice-symbol prediction normalised by
/// its amplitude.
#[derive(Default, Debug)]
pub(crate) struct Score {
    phantom: [f64; 3],
    amp: [f64; 3],
    lattice: f64,
}

pub(crate) fn score(num: &[Vec3], exact: &[Vec3], pred: &[Vec3]) -> Score {
    let mut s = Score::default();
    let (mut dev, mut pamp): (f64, f64) = (0.0, 0.0);
    let mut eamp = [0.0f64; 3];
    let mut emax = [0.0f64; 3];
    for i in 0..num.len() {
        for c in 0..3 {
            s.phantom[c] = s.phantom[c].max(phantom_err(num[i][c], exact[i][c]));
            emax[c] = emax[c].max((num[i][c] - exact[i][c]).abs());
            eamp[c] = eamp[c].max(exact[i][c].abs());
            dev = dev.max((num[i][c] - pred[i][c]).abs());
            pamp = pamp.max(pred[i][c].abs());
        }
    }
    for c in 0..3 {
        s.amp[c] = if eamp[c] > 0.0 { emax[c] / eamp[c] } else { emax[c] };
    }
    s.lattice = dev / pamp;
    s
}
pub(crate) fn score_s(num: &[f64], exact: &[f64], pred: &[f64]) -> Score {
    let v = |a: &[f64]| a.iter().map(|&x| Vec3::new(x, 0.0, 0.0)).collect::<Vec<_>>();
    score(&v(num), &v(exact), &v(pred))
}

/// Round-off gate for the lattice-symbol comparison: sums of ~10² terms whose individual size
/// exceeds the result by up to ~10² (Maxwell stress: B² ≫ the net force) → ≲ 1e-12; 1e-10
/// leaves a margin while any wrong factor, sign or index gives O(1e-2…1).
pub(crate) const LATTICE_TOL: f64 = 1e-10;

pub(crate) fn check(name: &str, s: &Score, tol_ph: [f64; 3], scale: f64, dims: usize) {
    let f = |a: &[f64; 3]| a[..dims].iter().map(|x| format!("{x:.2e}")).collect::<Vec<_>>().join(" ");
    let g = tol_ph.map(|t| t * scale);
    println!(
        "  {name:<30} vs exact: checkvalf {} | /amplitude {} (gate {}) | vs lattice symbol {:.1e}",
        f(&s.phantom),
        f(&s.amp),
        f(&g),
        s.lattice
    );
    assert!(s.lattice <= LATTICE_TOL, "{name}: deviation from the lattice-symbol prediction {}", s.lattice);
    for c in 0..dims {
        assert!(s.phantom[c] <= g[c] || s.amp[c] <= g[c], "{name}: component {c}: {:?} > {}", s, g[c]);
    }
}

type Anti = DirectInduction<AntiSymmetric, NoCleaning, NoResistivity>;
type Sym = DirectInduction<Symmetric, NoCleaning, NoResistivity>;

pub(crate) fn mat_at(g: &[[Trig; 3]; 3], x: &Vec3) -> spmhd_core::particles::Mat3 {
    spmhd_core::particles::Mat3::from_fn(|a, l| g[a][l].eval(x))
}

/// Phantom `derivsmhd` on a periodic BCC lattice with kernel `K`, n³ cells, resolution η.
fn derivs_suite<K: Kernel>(n: usize, eta: f64) {
    let mut c = bcc::<K>(n, eta, true);
    let np = c.gas.len();
    let (rho_s, f, h, m) = (c.gas.rho[0], c.gas.f_gradh[0], c.gas.h[0], c.gas.mass[0]);
    let spread = (0..np).map(|i| (c.gas.rho[i] / rho_s - 1.0).abs() + (c.gas.f_gradh[i] / f - 1.0).abs()).fold(0.0, f64::max);
    assert!(spread < 1e-12, "lattice not uniform: {spread}");
    let sy = Symbols::bcc::<K>(n, h, m, rho_s, f);
    assert!((sy.rho_sum / rho_s - 1.0).abs() < 1e-13, "symbol density {} vs {}", sy.rho_sum, rho_s);
    let kp = |k: &Vec3| sy.kappa(k);
    // Phantom's set-up: M4 with support 2 h_Ph = 2.4 psep, psep = 0.01, i.e. SWIFT-convention
    // h = 2.4·0.01/γ_K. Its gates are ≈ 1–30 × its own smoothing error 1 − Ŵ_Ph(2π) ≈ 8.5e-4;
    // we scale them by the ratio of the smoothing errors (exact, all orders) and allow 5 % for
    // the lattice (BCC vs simple cubic) aliasing, measured below as κ/k vs Ŵ.
    let what = w_hat::<K>(h);
    let smooth = 1.0 - what(TWO_PI);
    let smooth_ph = 1.0 - w_hat::<CubicSpline>(2.4 * 0.01 / CubicSpline::GAMMA[2])(TWO_PI);
    let scale = 1.05 * smooth / smooth_ph;
    let k1 = sy.kappa(&ex());
    println!(
        "derivsmhd {} BCC {n}³ ({np} particles), η = {eta:.4}: ρ = {rho_s:.8}, f = 1/Ω = {f:.6}, h = {h:.5}; \
         κ(2π x̂)/2π − 1 = {:.3e}, continuum 1 − Ŵ(2π) = {smooth:.3e} (Phantom's {smooth_ph:.3e}); gates = Phantom's × {scale:.2}",
        K::NAME,
        k1.x / TWO_PI - 1.0,
    );
    let ctx = LoopCtx::static_box(5.0 / 3.0, 1.0, K::GAMMA[2], 3.0, 0.1);
    let w0 = K::w0_3(1.0);
    let x = c.gas.x.clone();
    let bf = phantom_b();
    let vf = phantom_v();
    let at = |f: &TrigV| x.iter().map(|p| f.eval(p)).collect::<Vec<_>>();
    let at_s = |f: &Trig| x.iter().map(|p| f.eval(p)).collect::<Vec<_>>();

    // --- (A) difference operators, induction and Maxwell stress (no tensile correction).
    c.set_b(|p| bf.eval(p));
    for i in 0..np {
        c.gas.v[i] = vf.eval(&x[i]);
        c.gas.pressure[i] = 0.0;
        c.gas.sound_speed[i] = 1.0;
        c.gas.v_sig[i] = 2.0;
    }
    let s = Anti::from_params(params(), w0);
    c.gradient_loop::<_, K>(&s, &ctx);
    let out = c.force_loop::<_, K>(&s, &ctx);

    // ⟨1⟩ and ⟨∇1⟩ on the lattice: 1 + O(aliasing) and 0 by inversion symmetry.
    let one_err = c.mf.sph_err.iter().map(|e| (e - 1.0).abs()).fold(0.0, f64::max);
    let grad_one = c.mf.sph_grad_err.iter().map(|g| g.norm()).fold(0.0, f64::max);
    println!("  <1> − 1 = {one_err:.1e}, |<∇1>| = {grad_one:.1e}");
    assert!(one_err < 1e-12 && grad_one < 1e-9);

    let divb = bf.div();
    check("div B (difference)", &score_s(&c.mf.div_b, &at_s(&divb), &at_s(&bf.div_sym(&kp))), [1e-3; 3], scale, 1);
    check("curl B", &score(&c.mf.curl_b, &at(&bf.curl()), &at(&bf.curl_sym(&kp))), [1e-3; 3], scale, 3);
    // ∇B tensor: lattice check only (not in Phantom's list).
    let gsym = bf.grad_sym(&kp);
    let (mut dev, mut amp): (f64, f64) = (0.0, 0.0);
    for i in 0..np {
        let p = mat_at(&gsym, &x[i]);
        dev = dev.max((c.mf.grad_b[i] - p).abs().max());
        amp = amp.max(p.abs().max());
    }
    println!("  {:<30} vs lattice symbol {:.1e}", "grad B tensor", dev / amp);
    assert!(dev / amp <= LATTICE_TOL);

    // Induction d(B/ρ)/dt = (B·∇)v/ρ.
    let bvals = at(&bf);
    let gv = vf.grad_sym(&kp);
    let exact: Vec<Vec3> = (0..np).map(|i| vf.grad_eval(&x[i]) * bvals[i] / rho_s).collect();
    let pred: Vec<Vec3> = (0..np).map(|i| mat_at(&gv, &x[i]) * bvals[i] / rho_s).collect();
    check("d(B/rho)/dt induction", &score(&c.mf.db_over_rho_dt, &exact, &pred), [2e-3, 2e-3, 2e-2], scale, 3);

    // Maxwell stress a = −∇·M/(μ0ρ): each component of ∇·M with the symbol derivative.
    let dm = div_maxwell(&bf);
    let dm_sym = div_maxwell_sym(&bf, &kp);
    let exact: Vec<Vec3> = at(&dm).iter().map(|v| -v / rho_s).collect();
    let pred: Vec<Vec3> = at(&dm_sym).iter().map(|v| -v / rho_s).collect();
    let acc: Vec<Vec3> = out.iter().map(|o| o.0).collect();
    check("MHD force (Maxwell stress)", &score(&acc, &exact, &pred), [2.5e-2; 3], scale, 3);
    assert!(out.iter().all(|o| o.1 == 0.0));

    // --- (B) symmetric operator, and the tensile correction with β = 0 (τ = 1).
    let mut prm = params();
    prm.monopole_subtraction = 1.0;
    let s = Sym::from_params(prm, w0);
    c.gradient_loop::<_, K>(&s, &ctx);
    let out = c.force_loop::<_, K>(&s, &ctx);
    let divb_sym = bf.div_sym(&kp);
    check("div B (symmetric)", &score_s(&c.mf.div_b, &at_s(&divb), &at_s(&divb_sym)), [2e-3; 3], scale, 1);
    assert!(c.mf.beta_rms.iter().all(|&b| b == 0.0));
    // a = [−∇·M − B ∇·B]/(μ0ρ).
    let exact: Vec<Vec3> = (0..np).map(|i| -(dm.eval(&x[i]) + bvals[i] * divb.eval(&x[i])) / rho_s).collect();
    let pred: Vec<Vec3> = (0..np).map(|i| -(dm_sym.eval(&x[i]) + bvals[i] * divb_sym.eval(&x[i])) / rho_s).collect();
    let acc: Vec<Vec3> = out.iter().map(|o| o.0).collect();
    check("MHD force + Borve correction", &score(&acc, &exact, &pred), [2.5e-2; 3], scale, 3);
    let fm_dev = (0..np).map(|i| (c.mf.f_mag[i] - acc[i]).norm()).fold(0.0, f64::max);
    assert!(fm_dev == 0.0);

    // --- (C) cleaning term −∇ψ/ρ (v = 0, c_h = ½ v_sig = 1) and d(ψ/c_h)/dt, both pairings.
    let pf = psi_field();
    for i in 0..np {
        c.gas.v[i] = Vec3::zeros();
        c.mf.psi_over_ch[i] = pf.eval(&x[i]);
    }
    let gpsi = TrigV([pf.d(0), pf.d(1), pf.d(2)]);
    let gpsi_sym = TrigV([pf.d_sym(0, &kp), pf.d_sym(1, &kp), pf.d_sym(2, &kp)]);
    let exact: Vec<Vec3> = at(&gpsi).iter().map(|v| -v / rho_s).collect();
    let pred: Vec<Vec3> = at(&gpsi_sym).iter().map(|v| -v / rho_s).collect();
    fn clean<D: spmhd_core::traits::DivergenceOperator, K: Kernel>(c: &mut Cloud, ctx: &LoopCtx, w0: f64) {
        let s = DirectInduction::<D, Dedner, NoResistivity>::from_params(params(), w0);
        c.gradient_loop::<_, K>(&s, ctx);
        c.force_loop::<_, K>(&s, ctx);
    }
    for sym in [false, true] {
        if sym {
            clean::<Symmetric, K>(&mut c, &ctx, w0)
        } else {
            clean::<AntiSymmetric, K>(&mut c, &ctx, w0)
        };
        let name = if sym { "cleaning −∇ψ/ρ (difference ∇ψ)" } else { "cleaning −∇ψ/ρ (symmetric ∇ψ)" };
        check(name, &score(&c.mf.db_over_rho_dt, &exact, &pred), [8.5e-4, 9.3e-4, 2e-3], scale, 3);
        // d(ψ/c_h)/dt = −c_h ∇·B − (ψ/c_h) c_h/h (C_par = 1, ∇·v = 0): exact given ∇·B.
        let mut worst: f64 = 0.0;
        for i in 0..np {
            let want = -c.mf.div_b[i] - c.mf.psi_over_ch[i] / h;
            worst = worst.max((c.mf.dpsi_over_ch_dt[i] - want).abs() / want.abs().max(1.0));
        }
        assert!(worst < 1e-13, "dpsi/dt {worst}");
    }
    for i in 0..np {
        c.mf.psi_over_ch[i] = 0.0;
    }

    // --- (D) physical resistivity η∇²B/ρ and Joule heating (v = 0).
    let eta_r = 0.1;
    let mut prm = params();
    prm.resistive_eta = eta_r;
    let s = DirectInduction::<AntiSymmetric, NoCleaning, NoResistivity>::from_params(prm, w0);
    c.gradient_loop::<_, K>(&s, &ctx);
    let out = c.force_loop::<_, K>(&s, &ctx);
    let lap = |f: &Trig| f.d(0).d(0).add(&f.d(1).d(1)).add(&f.d(2).d(2));
    let lap_b = TrigV([lap(&bf.0[0]), lap(&bf.0[1]), lap(&bf.0[2])]);
    let q0 = sy.q(&Vec3::zeros());
    // d(B/ρ)_i = (2η/ρ) Σ_j (f m/ρ)(W'/r)(B_i − B_j) → (2η/ρ)(Q(0) − Q(k)) per mode.
    let lap_sym = bf.filter_k(&|k: &Vec3| 2.0 * (q0 - sy.q(k)));
    let exact: Vec<Vec3> = at(&lap_b).iter().map(|v| v * (eta_r / rho_s)).collect();
    let pred: Vec<Vec3> = at(&lap_sym).iter().map(|v| v * (eta_r / rho_s)).collect();
    check("physical η: d(B/rho)/dt", &score(&c.mf.db_over_rho_dt, &exact, &pred), [3.7e-2, 3.4e-2, 0.22], scale, 3);
    // du/dt = −(η/(μ0ρ)) [Q(0)|B_i|² + Q[|B|²]_i − 2 B_i·Q[B]_i]; continuum limit η‖∇B‖²_F/(μ0ρ)
    // (Price 2012 §4.4.3: the SPH Joule term is the ‖∇B‖² form).
    let b2 = bf.dot(&bf);
    let qb2 = b2.filter_k(&|k: &Vec3| sy.q(k));
    let qb = bf.filter_k(&|k: &Vec3| sy.q(k));
    let pred: Vec<f64> =
        (0..np).map(|i| -(eta_r / rho_s) * (q0 * bvals[i].norm_squared() + qb2.eval(&x[i]) - 2.0 * bvals[i].dot(&qb.eval(&x[i])))).collect();
    let exact: Vec<f64> = (0..np).map(|i| eta_r * bf.grad_eval(&x[i]).norm_squared() / rho_s).collect();
    let du: Vec<f64> = out.iter().map(|o| o.1).collect();
    check("physical η: Joule heating", &score_s(&du, &exact, &pred), [3.7e-2; 3], scale, 1);

    // --- (E) Hopkins–Raives AR on a constant-|B| helical field (uniform v_A).
    let (b0, bx0) = (1.0, 0.5);
    let helix = TrigV([Trig::konst(bx0), Trig::cos(b0, ex()), Trig::sin(b0, ex())]);
    c.set_b(|p| helix.eval(p));
    let babs = (b0 * b0 + bx0 * bx0).sqrt();
    let v_a = babs / rho_s.sqrt();
    // Switch α = h ‖∇B‖_F/|B| (α_max large): exact h k B0/|B|, lattice h|κ(k)| B0/|B|.
    let mut prm = params();
    prm.artificial_diffusion = 10.0;
    let s = DirectInduction::<AntiSymmetric, NoCleaning, Hopkins2016>::from_params(prm, w0);
    c.gradient_loop::<_, K>(&s, &ctx);
    let want = h * k1.x * b0 / babs;
    let dev = c.mf.alpha_ar.iter().map(|a| (a - want).abs()).fold(0.0, f64::max) / want;
    let ex_err = (c.mf.alpha_ar[0] / (h * TWO_PI * b0 / babs) - 1.0).abs();
    println!("  {:<30} α = {:.6}: vs exact {ex_err:.2e}, vs lattice symbol {dev:.1e}", "Hopkins switch", c.mf.alpha_ar[0]);
    assert!(dev < LATTICE_TOL && ex_err < 1e-3 * scale);
    // Saturated switch α = α_max = 0.05 everywhere: d(B/ρ)/dt = (α v_A/ρ)(R(0) − R(k)) B_k and
    // du/dt = −(α v_A/(μ0ρ))(R(0) − R(k)) B0² (|ΔB|² = 2B0²(1 − cos k·y)).
    let alpha = 0.05;
    prm.artificial_diffusion = alpha;
    let s = DirectInduction::<AntiSymmetric, NoCleaning, Hopkins2016>::from_params(prm, w0);
    c.gradient_loop::<_, K>(&s, &ctx);
    assert!(c.mf.alpha_ar.iter().all(|&a| a == alpha));
    let out = c.force_loop::<_, K>(&s, &ctx);
    let r_k = sy.r(&Vec3::zeros()) - sy.r(&ex());
    let varying = TrigV([Trig::konst(0.0), Trig::cos(b0, ex()), Trig::sin(b0, ex())]);
    let pred: Vec<Vec3> = at(&varying).iter().map(|v| v * (alpha * v_a / rho_s * r_k)).collect();
    // Continuum: ∫(1 − cos k·y) W' d³y → −(k²/6)∫ 4π r⁴ W' dr / (… ) ; we gate the lattice
    // symbol only and report the relative size of the smoothing correction.
    let s_b = score(&c.mf.db_over_rho_dt, &pred, &pred);
    println!("  {:<30} vs lattice symbol {:.1e}", "Hopkins AR d(B/rho)/dt", s_b.lattice);
    assert!(s_b.lattice <= LATTICE_TOL);
    let du_pred = -alpha * v_a / rho_s * r_k * b0 * b0;
    let du_dev = out.iter().map(|o| (o.1 - du_pred).abs()).fold(0.0, f64::max) / du_pred.abs();
    let du_ar_dev = c.mf.du_dt_ar.iter().map(|d| (d - du_pred).abs()).fold(0.0, f64::max) / du_pred.abs();
    println!("  {:<30} du/dt = {:.5e} vs lattice symbol {du_dev:.1e}", "Hopkins AR heating", out[0].1);
    assert!(du_dev < LATTICE_TOL && du_ar_dev < LATTICE_TOL);
}

/// ∇·M with lattice-symbol derivatives (the discrete Maxwell stress on a lattice).
pub(crate) fn div_maxwell_sym(b: &TrigV, kp: &impl Fn(&Vec3) -> Vec3) -> TrigV {
    let half_b2 = b.dot(b).scale(0.5);
    let comp = |j: usize| {
        let mut t = half_b2.d_sym(j, kp);
        for i in 0..3 {
            t = t.sub(&b.0[i].mul(&b.0[j]).d_sym(i, kp));
        }
        t
    };
    TrigV([comp(0), comp(1), comp(2)])
}

/// Phantom `derivsmhd` on a BCC lattice with the cubic (M4, as Phantom) and quintic kernels.
/// The cubic runs at Phantom's own resolution hfact = 1.2 (support 2.4 psep, η = 1.2·2/γ_K),
/// the quintic at η = 1.2.
#[test]
fn mhd_derivs_phantom_lattice() {
    derivs_suite::<CubicSpline>(32, 1.2 * 2.0 / CubicSpline::GAMMA[2]);
    derivs_suite::<QuinticSpline>(24, 1.2);
}

// -------------------------------------------------------------------------------------------
// Exact identities on a random set.

fn run<S: MhdScheme>(set: &mut RandomSet, s: &S, ctx: &LoopCtx) -> Vec<(Vec3, f64)> {
    set.cloud.gradient_loop::<_, RandomKernel>(s, ctx);
    set.cloud.force_loop::<_, RandomKernel>(s, ctx)
}

#[test]
fn mhd_maxwell_stress_conserves_momentum() {
    let mut set = random_set(1500, 3);
    let ctx = LoopCtx::static_box(5.0 / 3.0, 1.3, RandomKernel::GAMMA[2], 3.0, 0.1);
    let s = DirectInduction::<AntiSymmetric, NoCleaning, NoResistivity>::from_params(params(), RandomKernel::w0_3(1.0));
    let out = run(&mut set, &s, &ctx);
    let mut p = Vec3::zeros();
    let mut scale = 0.0;
    for (i, o) in out.iter().enumerate() {
        p += o.0 * set.m[i];
        scale += o.0.norm() * set.m[i];
    }
    println!("Maxwell stress: |Σ m a| = {:.2e} of Σ m|a| = {scale:.2e}", p.norm());
    assert!(p.norm() < 1e-13 * scale);
}

/// Ideal SPMHD conserves total energy pair by pair (Price 2012 §4.6): with the tensile
/// correction, cleaning and resistivity off, the Maxwell-stress acceleration and the direct
/// induction of B/ρ are conjugate, so
/// Σ_i m_i [v_i·a_mag,i + B_i·d(B/ρ)_i/dt/μ0 + B_i²/(2μ0ρ_i²) dρ_i/dt] = 0 to round-off, with
/// dρ_i/dt = f_i Σ_j m_j v_ij·∇_iW_ij(h_i) the rate of the summation density. The random set
/// has unrelated h, ρ, f, v and B per particle, so the identity cannot hold by symmetry of the
/// data. With β̂ = 1 the correction's force −β̂ B_i(∇·B)_i is not conjugate to anything, and the
/// sum moves by a finite amount: the test checks that too, so it can fail.
#[test]
fn mhd_ideal_force_and_induction_conserve_energy() {
    fn one(monopole_subtraction: f64) -> (f64, f64) {
        let mut set = random_set(1500, 11);
        let mu0 = 1.3;
        let ctx = LoopCtx::static_box(5.0 / 3.0, mu0, RandomKernel::GAMMA[2], 3.0, 0.1);
        let mut prm = params();
        prm.monopole_subtraction = monopole_subtraction;
        let s = DirectInduction::<AntiSymmetric, NoCleaning, NoResistivity>::from_params(prm, RandomKernel::w0_3(1.0));
        let out = run(&mut set, &s, &ctx);
        let c = &set.cloud;
        let (mut e, mut scale) = (0.0, 0.0);
        for i in 0..set.x.len() {
            let mut drho_dt = 0.0;
            c.for_each_ngb(i, true, |j, dx| {
                let p = make_pair::<RandomKernel>(&c.gas, i, j, dx);
                drho_dt += p.terms.m_j * p.dv.dot(&dx) * p.terms.fwi_r;
            });
            let m = c.gas.mass[i];
            let b = c.b(i);
            let terms = [
                m * c.gas.v[i].dot(&out[i].0),
                m * b.dot(&c.mf.db_over_rho_dt[i]) / mu0,
                m * b.norm_squared() / (2.0 * mu0 * c.gas.rho[i] * c.gas.rho[i]) * drho_dt,
                m * out[i].1,
            ];
            e += terms.iter().sum::<f64>();
            scale += terms.iter().map(|t| t.abs()).sum::<f64>();
        }
        println!("ideal MHD energy, monopole_subtraction = {monopole_subtraction}: dE/dt = {e:.3e} of scale {scale:.3e}");
        (e, scale)
    }
    let (e, scale) = one(0.0);
    assert!(scale > 0.0 && e.abs() < 1e-12 * scale, "ideal SPMHD must conserve energy: {e} of {scale}");
    let (e1, scale1) = one(1.0);
    assert!(e1.abs() > 1e-6 * scale1, "the tensile correction should not conserve energy: {e1} of {scale1}");
}

/// Hyperbolic cleaning through the hooks: with v = 0, no parabolic/∇·v/Hubble term,
/// d/dt Σ m [B²/(2μ0ρ) + (ψ/c_h)²/(2μ0ρ)] = Σ m/μ0 [B·d(B/ρ)/dt + (ψ/c_h)/ρ d(ψ/c_h)/dt] = 0.
#[test]
fn mhd_hyperbolic_cleaning_conserves_energy() {
    fn one<D: spmhd_core::traits::DivergenceOperator>(name: &str) {
        let mut set = random_set(1500, 5);
        for i in 0..set.x.len() {
            set.cloud.gas.v[i] = Vec3::zeros();
        }
        let mu0 = 0.7;
        let ctx = LoopCtx::static_box(5.0 / 3.0, mu0, RandomKernel::GAMMA[2], 3.0, 0.1);
        let mut prm = params();
        prm.parabolic_dedner = 0.0;
        prm.hyperbolic_dedner_divv = 0.0;
        let s = DirectInduction::<D, Dedner, NoResistivity>::from_params(prm, RandomKernel::w0_3(1.0));
        run(&mut set, &s, &ctx);
        let c = &set.cloud;
        let (mut e, mut scale) = (0.0, 0.0);
        for i in 0..set.x.len() {
            let eb = c.gas.mass[i] * c.b(i).dot(&c.mf.db_over_rho_dt[i]) / mu0;
            let ep = c.gas.mass[i] * c.mf.psi_over_ch[i] * c.mf.dpsi_over_ch_dt[i] / (mu0 * c.gas.rho[i]);
            e += eb + ep;
            scale += eb.abs() + ep.abs();
        }
        println!("hyperbolic cleaning ({name}): dE/dt = {e:.2e} of scale {scale:.2e}");
        assert!(e.abs() < 1e-12 * scale && scale > 0.0);
    }
    one::<AntiSymmetric>("anti-symmetric");
    one::<Symmetric>("symmetric");
}

/// Σ_i m_i [du_i/dt + B_i·d(B/ρ)_i^res/dt/μ0] = 0 to round-off, all particles active, for
/// every resistivity (with and without physical η), the resistive part of d(B/ρ)/dt being the
/// difference with a resistivity-free evaluation of the same state.
#[test]
fn mhd_resistive_energy_bookkeeping_is_exact() {
    fn one<R: super::resistivity::ResistivityForm>(eta: f64, alpha: f64) {
        let mut set = random_set(1500, 9);
        let mu0 = 1.3;
        let mut ctx = LoopCtx::static_box(5.0 / 3.0, mu0, RandomKernel::GAMMA[2], 3.0, 0.1);
        // A cosmological context too: every resistive factor must stay pair-symmetric.
        ctx.a = 0.6;
        ctx.a_factor_sound_speed = 0.6f64.powf(-1.0);
        let w0 = RandomKernel::w0_3(1.0);
        let base = DirectInduction::<AntiSymmetric, Dedner, NoResistivity>::from_params(params(), w0);
        run(&mut set, &base, &ctx);
        let d0 = set.cloud.mf.db_over_rho_dt.clone();
        let mut prm = params();
        prm.resistive_eta = eta;
        prm.artificial_diffusion = alpha;
        let s = DirectInduction::<AntiSymmetric, Dedner, R>::from_params(prm, w0);
        let out = run(&mut set, &s, &ctx);
        let c = &set.cloud;
        let (mut e, mut scale) = (0.0, 0.0);
        let mut eb_tot = 0.0;
        for i in 0..set.x.len() {
            let eb = c.gas.mass[i] * c.b(i).dot(&(c.mf.db_over_rho_dt[i] - d0[i])) / mu0;
            let eu = c.gas.mass[i] * out[i].1;
            e += eb + eu;
            eb_tot += eb;
            scale += eb.abs() + eu.abs();
        }
        println!("resistive energy {:<12} eta={eta} alpha={alpha}: Σ m(du + B·dB/μ0) = {e:.2e} of {scale:.2e}, dE_B/dt = {eb_tot:.3e}", R::NAME);
        assert!(e.abs() < 1e-12 * scale && scale > 0.0, "{e} vs {scale}");
        assert!(eb_tot < 0.0, "resistivity must dissipate magnetic energy");
    }
    one::<NoResistivity>(0.05, 0.0);
    one::<Price2018>(0.0, 1.0);
    one::<Price2018>(0.05, 1.0);
    one::<Hopkins2016>(0.0, 1.0);
    one::<Hopkins2016>(0.05, 0.3);
}

#[test]
fn mhd_lifecycle_init_speed_timestep_integration() {
    use spmhd_core::particles::{Gas, MhdFields};
    let gamma = 5.0 / 3.0;
    let mut ctx = LoopCtx::static_box(gamma, 2.0, 1.825742, 3.0, 0.2);
    ctx.a = 0.5;
    let mut gas = Gas::new(2, false);
    let mut m = MhdFields::new(2);
    gas.rho = vec![2.0, 4.0];
    gas.h = vec![0.1, 0.2];
    gas.sound_speed = vec![1.0, 1.0];
    let mut prm = params();
    prm.resistive_eta = 0.01;
    prm.max_rel_change_b_over_rho = Some(0.125);
    prm.max_rel_change_psi_over_ch = Some(1.0);
    prm.r_epsi_to_eb = Some(0.5);
    let s = DirectInduction::<Symmetric, Dedner, NoResistivity>::from_params(prm, 1.0);
    // init: B_c/ρ from the comoving B_c = a^{1.5γ} B_phys the scene holds.
    let f = 0.5f64.powf(1.5 * gamma);
    let bp = [Vec3::new(f, 0.0, 0.0), Vec3::new(0.0, 2.0 * f, 0.0)];
    s.init_from_b(&gas, &mut m, &bp, &ctx);
    assert!((m.b_over_rho[0] - Vec3::new(f / 2.0, 0.0, 0.0)).norm() < 1e-15);
    assert_eq!(m.b_over_rho_full[1], m.b_over_rho[1]);
    // c_ms = sqrt(c² + B²/(μ0ρ)).
    let b = m.b_over_rho[0] * 2.0;
    assert!((s.fast_speed(&gas, &m, 0, &ctx) - (1.0 + b.norm_squared() / 4.0).sqrt()).abs() < 1e-15);
    // Time steps: resistive C a² h²/η = 0.2·0.25·0.01/0.01 = 0.05; ΔB: 0.125 a² |B/ρ|/|d/dt|.
    m.db_over_rho_dt[0] = m.b_over_rho[0] * 10.0;
    let dt_b: f64 = 0.125 * 0.25 / 10.0;
    assert!((s.timestep(&gas, &m, 0, &ctx) - dt_b.min(0.05)).abs() < 1e-15);
    // Δψ only where |ψ/c_h| > R |B|: |B| = f, ψ/c_h = 0.1 f < 0.5 f → not applied.
    m.db_over_rho_dt[0] = Vec3::zeros();
    m.psi_over_ch[0] = 0.1 * f;
    m.dpsi_over_ch_dt[0] = 1e3;
    assert!((s.timestep(&gas, &m, 0, &ctx) - 0.05).abs() < 1e-15);
    m.psi_over_ch[0] = f;
    assert!((s.timestep(&gas, &m, 0, &ctx) - 0.25 * f / 1e3).abs() < 1e-15);
    // Drift, kick, reset.
    m.db_over_rho_dt[0] = Vec3::new(1.0, 2.0, 3.0);
    m.dpsi_over_ch_dt[0] = 2.0;
    let (b0, p0) = (m.b_over_rho[0], m.psi_over_ch[0]);
    s.drift(&mut m, 0, 0.5);
    assert!((m.b_over_rho[0] - b0 - Vec3::new(0.5, 1.0, 1.5)).norm() < 1e-15);
    assert!((m.psi_over_ch[0] - p0 - 1.0).abs() < 1e-15);
    s.kick(&mut m, 0, 0.25);
    assert!((m.b_over_rho_full[0] - b0 - Vec3::new(0.25, 0.5, 0.75)).norm() < 1e-15);
    s.reset_predicted(&mut m, 0);
    assert_eq!(m.b_over_rho[0], m.b_over_rho_full[0]);
    assert_eq!(m.psi_over_ch[0], m.psi_over_ch_full[0]);
    // Hubble term: a²H(3γ/2 − 2) B/ρ with nothing else acting (isolated particle, no pairs).
    ctx.hubble = 3.0;
    let s0 = DirectInduction::<Symmetric, NoCleaning, NoResistivity>::from_params(params(), 1.0);
    let (a, _) = s0.end_force(&gas, &mut m, 1, Default::default(), &ctx);
    assert_eq!(a, Vec3::zeros());
    let want = m.b_over_rho[1] * (0.25 * 3.0 * (1.5 * gamma - 2.0));
    assert!((m.db_over_rho_dt[1] - want).norm() < 1e-15);
}

#[cfg(feature = "mhd-direct-induction")]
#[test]
fn mhd_registrations_match_catalogue() {
    use spmhd_core::registry::{lookup, Axis};
    for (axis, name) in [
        (Axis::MhdScheme, "direct-induction"),
        (Axis::DivergenceOperator, "symmetric"),
        (Axis::DivergenceOperator, "anti-symmetric"),
        (Axis::CleaningScheme, "none"),
        (Axis::CleaningScheme, "dedner"),
        (Axis::Resistivity, "none"),
        (Axis::Resistivity, "price2018"),
        (Axis::Resistivity, "hopkins2016"),
    ] {
        let r = lookup(axis, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.krate, "spmhd-physics");
        assert_eq!(r.feature, "mhd-direct-induction");
    }
    assert_eq!(lookup(Axis::MhdScheme, "direct-induction").unwrap().section, Some("MHD"));
    assert_eq!(<AntiSymmetric as spmhd_core::traits::DivergenceOperator>::NAME, "anti-symmetric");
    assert_eq!(<Sym as MhdScheme>::NAME, "direct-induction");
}

#[test]
fn mhd_dispatch_macro_covers_every_combination() {
    let mut n = 0;
    for op in ["symmetric", "anti-symmetric"] {
        for cl in ["none", "dedner"] {
            for rs in ["none", "price2018", "hopkins2016"] {
                let d = crate::with_direct_induction!(op, cl, rs, S => {
                    let s = S::new::<CubicSpline>(&spmhd_core::config::Mhd::default());
                    assert_eq!(<S as MhdScheme>::NAME, "direct-induction");
                    format!("{s:?}")
                }, else panic!("{op} {cl} {rs} not dispatched"));
                assert!(d.contains(&format!("\"{op}\"")) && d.contains(&format!("\"{cl}\"")) && d.contains(&format!("\"{rs}\"")), "{d}");
                n += 1;
            }
        }
    }
    assert_eq!(n, 12);
    let unknown: Option<()> = crate::with_direct_induction!("symmetric", "dedner", "ohm", S => { let _ = std::marker::PhantomData::<S>; Some(()) }, else None);
    assert!(unknown.is_none());
}
