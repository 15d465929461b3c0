//! Test-only scaffolding: particle sets, brute-force pair construction, a minimal gather-type
//! driver of the [`MhdScheme`] hooks, and exact trigonometric fields with their SPH-smoothed
//! counterparts (the continuum limit of each discrete operator on a lattice).

use super::scheme::{LoopCtx, MhdPair, MhdScheme};
use rayon::prelude::*;
use spmhd_core::kernel::Kernel;
use spmhd_core::neighbours::{CellGrid, Domain};
use spmhd_core::particles::{Gas, Mat3, MhdFields, Vec3};
use spmhd_core::traits::PairTerms;
use std::f64::consts::PI;

pub fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

/// A particle set with its MHD fields held apart (the hooks take `&Gas` and `&mut MhdFields`).
pub struct Cloud {
    pub gas: Gas,
    pub mf: MhdFields,
    pub grid: CellGrid,
    pub kernel_gamma: f64,
    /// Largest h (the grid and the symmetric search radius; h is not changed after `new`).
    pub h_max: f64,
}

/// Pair terms of (i, j) with separation `dx` = x_i − x_j, from per-particle data (kernel `K`).
pub fn make_pair<K: Kernel>(gas: &Gas, i: usize, j: usize, dx: Vec3) -> MhdPair {
    let r = dx.norm();
    let (wi, dwi) = K::eval3(r, gas.h[i]);
    let (_, dwj) = K::eval3(r, gas.h[j]);
    let terms = PairTerms {
        dx,
        r,
        m_i: gas.mass[i],
        m_j: gas.mass[j],
        rho_i: gas.rho[i],
        rho_j: gas.rho[j],
        inv_rho_i: 1.0 / gas.rho[i],
        inv_rho_j: 1.0 / gas.rho[j],
        inv_rho_sum: 1.0 / (gas.rho[i] + gas.rho[j]),
        fwi_r: gas.f_gradh[i] * dwi / r,
        fwj_r: gas.f_gradh[j] * dwj / r,
    };
    MhdPair { i, j, terms, dv: gas.v[i] - gas.v[j], w_i: wi }
}

impl Cloud {
    fn new(gas: Gas, domain: Domain, kernel_gamma: f64) -> Self {
        let hmax = gas.h.iter().cloned().fold(0.0, f64::max);
        let grid = CellGrid::build(domain, &gas.x, kernel_gamma * hmax, 64);
        let n = gas.len();
        Self { gas, mf: MhdFields::new(n), grid, kernel_gamma, h_max: hmax }
    }

    /// Calls `f(j, dx)` for neighbours j ≠ i: r < H_i (gather) or r < max(H_i, H_j) (`symmetric`).
    pub fn for_each_ngb<F: FnMut(usize, Vec3)>(&self, i: usize, symmetric: bool, mut f: F) {
        let g = self.kernel_gamma;
        let hi = g * self.gas.h[i];
        let search = if symmetric { g * self.h_max } else { hi };
        self.grid.for_each_within(&self.gas.x, &self.gas.x[i], search, |j, dx, r2| {
            if j == i {
                return;
            }
            let lim = if symmetric { hi.max(g * self.gas.h[j]) } else { hi };
            if r2 < lim * lim {
                f(j, dx);
            }
        });
    }

    /// Recomputes ρ_i = Σ_j m_j W(r_ij, h_i) + m_i W(0, h_i).
    pub fn sum_density<K: Kernel>(&mut self) {
        let rho: Vec<f64> = (0..self.gas.len())
            .into_par_iter()
            .map(|i| {
                let mut s = self.gas.mass[i] * K::w0_3(self.gas.h[i]);
                self.for_each_ngb(i, false, |j, dx| s += self.gas.mass[j] * K::eval3(dx.norm(), self.gas.h[i]).0);
                s
            })
            .collect();
        self.gas.rho = rho;
    }

    /// Gradient loop over every particle (all active), then `end_gradient`.
    pub fn gradient_loop<S: MhdScheme, K: Kernel>(&mut self, s: &S, ctx: &LoopCtx) {
        // β of every particle for the β_rms sum, as the engine fills it before this loop.
        crate::mhd::tensile::refresh_plasma_beta(&mut self.mf, &self.gas.rho, &self.gas.pressure, ctx.mu_0);
        let accs: Vec<S::Grad> = (0..self.gas.len())
            .into_par_iter()
            .map(|i| {
                let mut acc = S::Grad::default();
                self.for_each_ngb(i, false, |j, dx| {
                    let p = make_pair::<K>(&self.gas, i, j, dx);
                    s.gradient_pair(&self.gas, &self.mf, &p, ctx, &mut acc);
                });
                acc
            })
            .collect();
        for (i, acc) in accs.into_iter().enumerate() {
            s.end_gradient(&self.gas, &mut self.mf, i, acc, ctx);
        }
    }

    /// Force loop over every particle (symmetric neighbour set), then `end_force`.
    pub fn force_loop<S: MhdScheme, K: Kernel>(&mut self, s: &S, ctx: &LoopCtx) -> Vec<(Vec3, f64)> {
        // v_A of every particle for the Hopkins coefficient, as the engine fills it before this loop.
        crate::mhd::resistivity::refresh_alfven_speed(&mut self.mf, &self.gas.rho, ctx.mu_0);
        let accs: Vec<S::Force> = (0..self.gas.len())
            .into_par_iter()
            .map(|i| {
                let mut acc = S::Force::default();
                self.for_each_ngb(i, true, |j, dx| {
                    let p = make_pair::<K>(&self.gas, i, j, dx);
                    s.force_pair(&self.gas, &self.mf, &p, ctx, &mut acc);
                });
                acc
            })
            .collect();
        accs.into_iter().enumerate().map(|(i, acc)| s.end_force(&self.gas, &mut self.mf, i, acc, ctx)).collect()
    }

    /// Sets B (comoving, so B/ρ = B/ρ_i) on every particle, predicted and full copies.
    pub fn set_b(&mut self, f: impl Fn(&Vec3) -> Vec3) {
        for i in 0..self.gas.len() {
            let b = f(&self.gas.x[i]) / self.gas.rho[i];
            self.mf.b_over_rho[i] = b;
            self.mf.b_over_rho_full[i] = b;
        }
    }
    pub fn b(&self, i: usize) -> Vec3 {
        self.mf.b_over_rho[i] * self.gas.rho[i]
    }
}

/// Periodic BCC lattice of `n`³ cells (2n³ particles) in the unit box, ρ_0 = 1 (m = 1/N),
/// h = η (1/N)^{1/3}, ρ from the SPH sum (uniform by symmetry) and f_gradh = 1/Ω with
/// Ω = 1 + h/(3ρ) ∂ρ/∂h (`grad_h = true`) or f_gradh = 1.
pub fn bcc<K: Kernel>(n: usize, eta: f64, grad_h: bool) -> Cloud {
    let np = 2 * n * n * n;
    let mut gas = Gas::new(np, false);
    let a = 1.0 / n as f64;
    let mut k = 0;
    for ix in 0..n {
        for iy in 0..n {
            for iz in 0..n {
                let c = Vec3::new(ix as f64, iy as f64, iz as f64) * a;
                gas.x[k] = c;
                gas.x[k + 1] = c + Vec3::new(0.5, 0.5, 0.5) * a;
                k += 2;
            }
        }
    }
    let h = eta * (1.0 / np as f64).cbrt();
    for i in 0..np {
        gas.mass[i] = 1.0 / np as f64;
        gas.h[i] = h;
        gas.f_gradh[i] = 1.0;
    }
    let mut c = Cloud::new(gas, Domain::periodic(Vec3::new(1.0, 1.0, 1.0)), K::GAMMA[2]);
    c.sum_density::<K>();
    if grad_h {
        c.grad_h_terms::<K>();
    }
    c
}

impl Cloud {
    /// f_i = 1/Ω_i, Ω_i = 1 + h/(3ρ) ∂ρ/∂h with ∂W/∂h = −(3W + r W')/h (3-D scaling).
    pub fn grad_h_terms<K: Kernel>(&mut self) {
        let f: Vec<f64> = (0..self.gas.len())
            .into_par_iter()
            .map(|i| {
                let h = self.gas.h[i];
                let mut drho = -3.0 * self.gas.mass[i] * K::w0_3(h) / h;
                self.for_each_ngb(i, false, |j, dx| {
                    let r = dx.norm();
                    let (w, dw) = K::eval3(r, h);
                    drho -= self.gas.mass[j] * (3.0 * w + r * dw) / h;
                });
                1.0 / (1.0 + h / (3.0 * self.gas.rho[i]) * drho)
            })
            .collect();
        self.gas.f_gradh = f;
    }
}

/// Lattice symbols of the SPH sums on a uniform BCC lattice (cell a = 1/n, mass m, density ρ,
/// grad-h factor f, smoothing length h), computed by direct summation over the lattice offsets
/// y within the support, independently of the loop code. For a Fourier mode e^{ik·x}:
/// * difference/symmetric gradient → i κ(k), κ(k) = −(f m/ρ) Σ_y sin(k·y) W'(|y|) y/|y|;
/// * Σ_j (f m_j/ρ) (W'/r) A_j → Q(k) A (Q(k) = (f m/ρ) Σ_y (W'/r) cos k·y);
/// * Σ_j (f m_j/ρ) W' A_j → R(k) A (R(k) = (f m/ρ) Σ_y W' cos k·y).
pub struct Symbols {
    offs: Vec<(Vec3, f64, f64)>,
    pub pref: f64,
    pub rho_sum: f64,
}

impl Symbols {
    pub fn bcc<K: Kernel>(n: usize, h: f64, m: f64, rho: f64, f: f64) -> Self {
        let a = 1.0 / n as f64;
        let hh = K::GAMMA[2] * h;
        let nn = (hh / a).ceil() as i64 + 1;
        let mut offs = Vec::new();
        let mut rho_sum = m * K::w0_3(h);
        for i in -nn..=nn {
            for j in -nn..=nn {
                for k in -nn..=nn {
                    let c = Vec3::new(i as f64, j as f64, k as f64) * a;
                    for y in [c, c + Vec3::new(0.5, 0.5, 0.5) * a] {
                        let r = y.norm();
                        if r > 0.0 && r < hh {
                            let (w, dw) = K::eval3(r, h);
                            rho_sum += m * w;
                            offs.push((y, r, dw));
                        }
                    }
                }
            }
        }
        Self { offs, pref: f * m / rho, rho_sum }
    }
    pub fn kappa(&self, k: &Vec3) -> Vec3 {
        let mut s = Vec3::zeros();
        for (y, r, dw) in &self.offs {
            s -= y * (k.dot(y).sin() * dw / r);
        }
        s * self.pref
    }
    pub fn q(&self, k: &Vec3) -> f64 {
        self.pref * self.offs.iter().map(|(y, r, dw)| dw / r * k.dot(y).cos()).sum::<f64>()
    }
    pub fn r(&self, k: &Vec3) -> f64 {
        self.pref * self.offs.iter().map(|(y, _, dw)| dw * k.dot(y).cos()).sum::<f64>()
    }
}

/// Random periodic set for the exact identities: random positions, h (±20 %), ρ, f, masses,
/// B, ψ/c_h, v, P, c_s and v_sig, ~50 neighbours (cubic kernel). The fields need not be
/// mutually consistent: the identities hold for any values.
pub struct RandomSet {
    pub cloud: Cloud,
    pub x: Vec<Vec3>,
    pub m: Vec<f64>,
    pub rho: Vec<f64>,
    pub b: Vec<Vec3>,
    pub psi: Vec<f64>,
}

pub type RandomKernel = spmhd_core::kernel::CubicSpline;

pub fn random_set(n: usize, seed: u64) -> RandomSet {
    let mut s = seed.wrapping_mul(2654435761).wrapping_add(12345);
    let mut u = || lcg(&mut s);
    let mut gas = Gas::new(n, false);
    let g = RandomKernel::GAMMA[2];
    let h0 = (50.0 * 3.0 / (4.0 * PI * n as f64)).cbrt() / g;
    for i in 0..n {
        gas.x[i] = Vec3::new(u(), u(), u());
        gas.h[i] = h0 * (0.8 + 0.4 * u());
        gas.rho[i] = 0.5 + 1.5 * u();
        gas.f_gradh[i] = 0.7 + 0.6 * u();
        gas.mass[i] = (0.5 + u()) / n as f64;
        gas.v[i] = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5);
        gas.pressure[i] = 0.1 + u();
        gas.sound_speed[i] = 0.5 + u();
        gas.v_sig[i] = 1.0 + u();
        gas.div_v[i] = u() - 0.5;
    }
    let mut cloud = Cloud::new(gas, Domain::periodic(Vec3::new(1.0, 1.0, 1.0)), g);
    let mut b = Vec::with_capacity(n);
    let mut psi = Vec::with_capacity(n);
    for i in 0..n {
        let bi = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5);
        cloud.mf.b_over_rho[i] = bi / cloud.gas.rho[i];
        cloud.mf.b_over_rho_full[i] = cloud.mf.b_over_rho[i];
        let pc = u() - 0.5;
        cloud.mf.psi_over_ch[i] = pc;
        cloud.mf.psi_over_ch_full[i] = pc;
        b.push(bi);
        psi.push(pc * 0.5 * cloud.gas.v_sig[i]);
    }
    let x = cloud.gas.x.clone();
    let m = cloud.gas.mass.clone();
    let rho = cloud.gas.rho.clone();
    RandomSet { cloud, x, m, rho, b, psi }
}

impl RandomSet {
    /// Calls `f(i, j, terms)` for every ordered pair with r < max(H_i, H_j).
    pub fn for_each_force_pair<F: FnMut(usize, usize, &PairTerms)>(&self, mut f: F) {
        for i in 0..self.x.len() {
            self.cloud.for_each_ngb(i, true, |j, dx| {
                let p = make_pair::<RandomKernel>(&self.cloud.gas, i, j, dx);
                f(i, j, &p.terms);
            });
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Exact periodic fields as finite Fourier sums, and the kernel transforms that give the
// continuum limit of each SPH operator on a lattice (Poisson summation, G = 0 term).

/// c cos(k·x) + s sin(k·x).
#[derive(Copy, Clone, Debug)]
pub struct Mode {
    pub c: f64,
    pub s: f64,
    pub k: Vec3,
}

/// A real trigonometric polynomial Σ_modes (c cos k·x + s sin k·x).
#[derive(Clone, Debug, Default)]
pub struct Trig(pub Vec<Mode>);

impl Trig {
    pub fn konst(c: f64) -> Self {
        Trig(vec![Mode { c, s: 0.0, k: Vec3::zeros() }])
    }
    pub fn cos(a: f64, k: Vec3) -> Self {
        Trig(vec![Mode { c: a, s: 0.0, k }])
    }
    pub fn sin(a: f64, k: Vec3) -> Self {
        Trig(vec![Mode { c: 0.0, s: a, k }])
    }
    pub fn add(&self, o: &Trig) -> Trig {
        let mut v = self.0.clone();
        v.extend_from_slice(&o.0);
        Trig(v)
    }
    pub fn scale(&self, f: f64) -> Trig {
        Trig(self.0.iter().map(|m| Mode { c: m.c * f, s: m.s * f, k: m.k }).collect())
    }
    pub fn sub(&self, o: &Trig) -> Trig {
        self.add(&o.scale(-1.0))
    }
    pub fn mul(&self, o: &Trig) -> Trig {
        let mut v = Vec::new();
        for a in &self.0 {
            for b in &o.0 {
                // cosA cosB = ½[cos(A−B) + cos(A+B)], sinA sinB = ½[cos(A−B) − cos(A+B)],
                // sinA cosB = ½[sin(A+B) + sin(A−B)], cosA sinB = ½[sin(A+B) − sin(A−B)].
                let (kp, km) = (a.k + b.k, a.k - b.k);
                let cp = 0.5 * (a.c * b.c - a.s * b.s);
                let cm = 0.5 * (a.c * b.c + a.s * b.s);
                let sp = 0.5 * (a.s * b.c + a.c * b.s);
                let sm = 0.5 * (a.s * b.c - a.c * b.s);
                v.push(Mode { c: cp, s: sp, k: kp });
                v.push(Mode { c: cm, s: sm, k: km });
            }
        }
        Trig(v)
    }
    /// ∂/∂x_l.
    pub fn d(&self, l: usize) -> Trig {
        Trig(self.0.iter().map(|m| Mode { c: m.s * m.k[l], s: -m.c * m.k[l], k: m.k }).collect())
    }
    /// ∂/∂x_l with the wavevector k of each mode replaced by the lattice symbol κ(k).
    pub fn d_sym(&self, l: usize, kappa: &impl Fn(&Vec3) -> Vec3) -> Trig {
        Trig(
            self.0
                .iter()
                .map(|m| {
                    let kl = kappa(&m.k)[l];
                    Mode { c: m.s * kl, s: -m.c * kl, k: m.k }
                })
                .collect(),
        )
    }
    /// Multiplies every mode by `f(k)`.
    pub fn filter_k(&self, f: &impl Fn(&Vec3) -> f64) -> Trig {
        Trig(
            self.0
                .iter()
                .map(|m| {
                    let g = f(&m.k);
                    Mode { c: m.c * g, s: m.s * g, k: m.k }
                })
                .collect(),
        )
    }
    pub fn eval(&self, x: &Vec3) -> f64 {
        self.0.iter().map(|m| {
            let ph = m.k.dot(x);
            m.c * ph.cos() + m.s * ph.sin()
        }).sum()
    }
}

/// A vector field of three trigonometric polynomials.
#[derive(Clone, Debug, Default)]
pub struct TrigV(pub [Trig; 3]);

impl TrigV {
    pub fn eval(&self, x: &Vec3) -> Vec3 {
        Vec3::new(self.0[0].eval(x), self.0[1].eval(x), self.0[2].eval(x))
    }
    pub fn div(&self) -> Trig {
        self.0[0].d(0).add(&self.0[1].d(1)).add(&self.0[2].d(2))
    }
    pub fn curl(&self) -> TrigV {
        let f = &self.0;
        TrigV([f[2].d(1).sub(&f[1].d(2)), f[0].d(2).sub(&f[2].d(0)), f[1].d(0).sub(&f[0].d(1))])
    }
    /// (∇F)[a][l] = ∂_l F_a, evaluated.
    pub fn grad_eval(&self, x: &Vec3) -> Mat3 {
        let mut m = Mat3::zeros();
        for a in 0..3 {
            for l in 0..3 {
                m[(a, l)] = self.0[a].d(l).eval(x);
            }
        }
        m
    }
    pub fn div_sym(&self, kp: &impl Fn(&Vec3) -> Vec3) -> Trig {
        self.0[0].d_sym(0, kp).add(&self.0[1].d_sym(1, kp)).add(&self.0[2].d_sym(2, kp))
    }
    pub fn curl_sym(&self, kp: &impl Fn(&Vec3) -> Vec3) -> TrigV {
        let f = &self.0;
        TrigV([
            f[2].d_sym(1, kp).sub(&f[1].d_sym(2, kp)),
            f[0].d_sym(2, kp).sub(&f[2].d_sym(0, kp)),
            f[1].d_sym(0, kp).sub(&f[0].d_sym(1, kp)),
        ])
    }
    /// The nine lattice-symbol derivatives ∂^κ_l F_a as trigonometric polynomials.
    pub fn grad_sym(&self, kp: &impl Fn(&Vec3) -> Vec3) -> [[Trig; 3]; 3] {
        std::array::from_fn(|a| std::array::from_fn(|l| self.0[a].d_sym(l, kp)))
    }
    pub fn filter_k(&self, f: &impl Fn(&Vec3) -> f64) -> TrigV {
        TrigV([self.0[0].filter_k(f), self.0[1].filter_k(f), self.0[2].filter_k(f)])
    }
    pub fn dot(&self, o: &TrigV) -> Trig {
        self.0[0].mul(&o.0[0]).add(&self.0[1].mul(&o.0[1])).add(&self.0[2].mul(&o.0[2]))
    }
}

/// Radial quadrature ∫_0^H 4π r² g(r) dr (composite Simpson, 4000 intervals: the integrands
/// are C¹ piecewise polynomials times smooth functions, error ≪ 1e-10).
fn radial<K: Kernel>(h: f64, g: impl Fn(f64) -> f64) -> f64 {
    let hh = K::GAMMA[2] * h;
    let n = 4000;
    let dr = hh / n as f64;
    let mut s = 0.0;
    for i in 0..=n {
        let r = i as f64 * dr;
        let w = if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
        s += w * 4.0 * PI * r * r * g(r);
    }
    s * dr / 3.0
}

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-6 { 1.0 - x * x / 6.0 } else { x.sin() / x }
}

/// Kernel Fourier transform Ŵ(k) = ∫ W e^{−ik·y} d³y: the continuum SPH gradient of a mode
/// e^{ik·x} is Ŵ(k) times the exact one.
pub fn w_hat<K: Kernel>(h: f64) -> impl Fn(f64) -> f64 {
    move |k| radial::<K>(h, |r| K::eval3(r, h).0 * sinc(k * r))
}

/// Phantom `checkvalf`-style pass test: absolute error ≤ tol, or relative error ≤ tol.
pub fn phantom_err(num: f64, exact: f64) -> f64 {
    let e = (num - exact).abs();
    if exact.abs() > 1e-12 { e.min(e / exact.abs()) } else { e }
}
