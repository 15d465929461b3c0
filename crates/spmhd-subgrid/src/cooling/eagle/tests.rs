use super::*;
use crate::cooling::rates::{equilibrium_cooling, equilibrium_state, he_to_h_number_ratio};
use crate::cooling::tables::{direct_net_cooling, solar_mass_fractions, Composition};
use std::sync::OnceLock;

/// The generated table set through the real path (generate into a temporary directory →
/// write HDF5 → rename into place → read), in a fixed test cache directory that later runs
/// reuse (named by the generator version, so a changed generator regenerates).
fn table_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = std::env::temp_dir().join("spmhd-subgrid-test-cache");
        let t = std::time::Instant::now();
        let d = generated_tables_dir(&root).expect("generate tables");
        eprintln!("generated the 49+2 tables in {:.2} s", t.elapsed().as_secs_f64());
        d
    })
}

fn shared_tables() -> &'static EagleTables {
    static T: OnceLock<EagleTables> = OnceLock::new();
    T.get_or_init(|| EagleTables::read_dir(table_dir(), 1.0, 1.0).expect("read generated tables"))
}

fn model_with(params: EagleCoolingParams, cosmo: Option<Cosmology>) -> EagleCooling {
    EagleCooling::new(params, shared_tables().clone(), cosmo, 0.0)
}

fn model() -> EagleCooling {
    model_with(EagleCoolingParams::default(), None)
}

fn flamingo() -> Cosmology {
    Cosmology::new(CosmologyParams::flamingo(), &spmhd_core::units::UnitSystem::default(), 5.0 / 3.0).unwrap()
}

/// A gas state at n_H [cm⁻³], temperature-like energy u, metallicity Z, redshift z
/// (X_H = 0.76 (1 − Z), metal-free He fraction 0.24).
fn gas(n_h: f64, u: f64, z_met: f64, z: f64) -> GasState {
    let x_h = 0.76 * (1.0 - z_met);
    GasState {
        rho: n_h * cgs::HYDROGEN_MASS / x_h,
        u,
        metallicity: z_met,
        x_h,
        redshift: z,
        ..Default::default()
    }
}

fn u_of_t(t: f64) -> f64 {
    // Fully ionised primordial μ ≈ 0.59 (only used to pick starting energies).
    1.5 * cgs::BOLTZMANN_K * t / (0.59 * cgs::HYDROGEN_MASS)
}

#[test]
fn generated_redshift_list_matches_wiersma_spacing() {
    let z = generated_redshifts();
    assert_eq!(z.len(), 49);
    assert_eq!(z[0], 0.0);
    assert!((z[1] - 0.049).abs() < 1e-9 && (z[2] - 0.101).abs() < 1e-9, "{:?}", &z[..3]);
    assert!((z[48] - 8.989).abs() < 1e-9, "{}", z[48]);
    assert_eq!(nocompton_file_name(z[48]), "z_8.989nocompton.hdf5");
    for f in ["redshifts.dat", PHOTODIS_FILE, "z_8.989nocompton.hdf5", "z_0.000.hdf5", "z_4.105.hdf5"] {
        assert!(table_dir().join(f).is_file(), "{f} missing");
    }
    assert_eq!(shared_tables().redshifts().len(), 49);
}

/// Collisional-ionisation-equilibrium curve through the model (z = 12 > H_reion_z selects the
/// photo-dissociation table, i.e. no UV background; n_H = 1 cm⁻³ makes the analytic Compton
/// term ~1e-27, five decades below the peaks), scanned in u so that the u → T table is used.
/// Published values (Wiersma et al. 2009 CIE, n_He/n_H = 0.0787): H peak 1.31e-22 at 1.85e4 K,
/// He⁺ peak 8.62e-23 at 8.4e4 K; Sutherland & Dopita (1993): 1.78e4 K and 7.9e4 K. The KWH96
/// rates behind the generated tables put the H peak at 1.93e4 K with a 24 % higher value and
/// the He⁺ peak ×0.73 lower (rates.rs), so the bounds are: T_H ∈ [1.5, 2.1]e4 K (0.04 dex grid
/// → the peak can sit on the node 1.905e4 or 2.09e4 K), T_He ∈ [7, 12]e4 K, values within ×1.5.
#[test]
fn cooling_curve_peaks_through_the_tables() {
    let m = model();
    let mut best_h = (0.0, 0.0);
    let mut best_he = (0.0, 0.0);
    let mut lu = 11.0;
    while lu < 14.5 {
        let s = gas(1.0, 10f64.powf(lu), 0.0, 12.0);
        let t = m.temperature(&s).unwrap();
        let lambda = -m.lambda_net_heating(&s, s.u);
        if (1.0e4..4.0e4).contains(&t) && lambda > best_h.1 {
            best_h = (t, lambda);
        }
        if (5.0e4..3.0e5).contains(&t) && lambda > best_he.1 {
            best_he = (t, lambda);
        }
        lu += 0.002;
    }
    eprintln!(
        "model CIE curve: H peak T = {:.3e} K Λ/n_H² = {:.3e}; He+ peak T = {:.3e} K Λ/n_H² = {:.3e}",
        best_h.0, best_h.1, best_he.0, best_he.1
    );
    assert!((1.5e4..=2.1e4).contains(&best_h.0), "H peak at {}", best_h.0);
    assert!((7.0e4..=1.2e5).contains(&best_he.0), "He+ peak at {}", best_he.0);
    let within = |v: f64, r: f64, f: f64| v / r < f && r / v < f;
    assert!(within(best_h.1, 1.31e-22, 1.5), "H peak {}", best_h.1);
    assert!(within(best_he.1, 8.62e-23, 1.5), "He+ peak {}", best_he.1);
    // Solar metallicity raises the curve near 1e5–1e6 K by an order of magnitude or more.
    let t = 2.5e5;
    let prim = -m.lambda_net_heating_at_temperature(&gas(1.0, 1.0, 0.0, 12.0), t);
    let sol = -m.lambda_net_heating_at_temperature(&gas(1.0, 1.0, shared_tables().z_solar, 12.0), t);
    assert!(sol > 10.0 * prim, "metals: {sol:e} vs {prim:e}");
}

/// At table nodes (T, n_H, He fraction and table redshift on the grid) the model returns the
/// generator's direct rate: every term is stored as float32 (relative 6e-8) and the float32 axes
/// leak ≲ 3e-6 of a weight onto the next node (tables.rs); the tolerance 3e-5 of the gross
/// rate (cooling + heating magnitudes, the net can cancel) covers both.
#[test]
fn model_rate_matches_the_generator_at_nodes() {
    let m = model();
    let t = shared_tables();
    let uvb = generated_uv_background();
    let zsun = t.z_solar;
    let mut worst: f64 = 0.0;
    for &iz in &[0usize, 11, 30, 48] {
        let z = t.redshifts()[iz];
        for &ih in &[0usize, 3] {
            let hf = t.he_fractions()[ih];
            for jn in (0..t.log_nh().len()).step_by(8) {
                let n_h = 10f64.powf(t.log_nh()[jn]);
                for it in (0..t.log_t().len()).step_by(5) {
                    let temp = 10f64.powf(t.log_t()[it]);
                    let zm = 0.3 * zsun;
                    let x_h = (1.0 - hf) * (1.0 - zm);
                    let s = GasState {
                        rho: n_h * cgs::HYDROGEN_MASS / x_h,
                        metallicity: zm,
                        x_h,
                        redshift: z,
                        ..Default::default()
                    };
                    let sol = solar_mass_fractions();
                    let zs: f64 = sol[2..].iter().sum();
                    let mut metals = [0.0; 9];
                    for (e, v) in metals.iter_mut().enumerate() {
                        *v = sol[2 + e] * zm / zs;
                    }
                    let comp = Composition { x_h, y_he: hf, metals };
                    let direct = direct_net_cooling(z, n_h, temp, &comp, &uvb);
                    let got = -m.lambda_net_heating_at_temperature(&s, temp);
                    let pr = equilibrium_cooling(n_h, temp, z, he_to_h_number_ratio(1.0 - hf, hf), &uvb, true).rates;
                    let gross = direct.abs()
                        + (pr.photo_heating + pr.compton.abs()) / (n_h * n_h)
                        + tables::metal_cooling_solar(temp) * 0.3
                        + 1e-30;
                    let err = (got - direct).abs() / gross;
                    worst = worst.max(err);
                    assert!(err < 3e-5, "z={z} He={hf} n_H={n_h:e} T={temp:e}: model {got:e} direct {direct:e}");
                }
            }
        }
    }
    eprintln!("worst node error / gross rate: {worst:.2e}");
}

/// Between the last table and H reionisation the no-Compton table at the last redshift plus the
/// analytic Compton term at the actual z is used; above H_reion_z the photo-dissociation table
/// (no UV) plus Compton. Checked against the rate module evaluated the same way (tolerance as
/// in the node test).
#[test]
fn high_redshift_tables_and_analytic_compton() {
    let m = model();
    let t = shared_tables();
    let hf = t.he_fractions()[0];
    let y = he_to_h_number_ratio(1.0 - hf, hf);
    let z_last = *t.redshifts().last().unwrap();
    for &(z, photo) in &[(10.0, generated_uv_background().rates(z_last)), (13.0, rates::PhotoRates::default())] {
        for &lnh in &[-6.0, -4.0, -2.0] {
            let n_h = 10f64.powf(lnh);
            for &lt in &[3.0, 4.2, 5.0, 6.0, 7.0] {
                let temp = 10f64.powf(lt);
                let x_h = 1.0 - hf;
                let s = GasState { rho: n_h * cgs::HYDROGEN_MASS / x_h, x_h, redshift: z, ..Default::default() };
                let st = equilibrium_state(n_h, temp, y, &photo);
                let r = rates::cooling_rates(&st, temp, z, &photo);
                let want = r.net() / (n_h * n_h);
                let got = -m.lambda_net_heating_at_temperature(&s, temp);
                let gross = (r.net().abs() + r.photo_heating + 2.0 * r.compton.abs()) / (n_h * n_h) + 1e-30;
                assert!(
                    (got - want).abs() < 3e-5 * gross + 1e-4 * (r.compton.abs() / (n_h * n_h)),
                    "z={z} n_H={n_h:e} T={temp:e}: {got:e} vs {want:e}"
                );
            }
        }
    }
    // Compton really is on: hot diffuse gas at z = 10 cools much faster than the table alone.
    let s = gas(1e-6, u_of_t(1e7), 0.0, 10.0);
    assert!(-m.lambda_net_heating_at_temperature(&s, 1e7) > 10.0 * 1e-23);
}

/// Equilibrium temperature under the UV background, where Λ_net(u_eq) = 0 (found by bisection
/// of the model rate at fixed state).
fn u_equilibrium(m: &EagleCooling, base: &GasState) -> f64 {
    let f = |u: f64| m.lambda_net_heating(base, u);
    let (mut lo, mut hi) = (1e11_f64, 1e14_f64);
    assert!(f(lo) > 0.0 && f(hi) < 0.0, "no equilibrium bracket");
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo * hi).sqrt()
}

/// t_cool ≪ Δt: one step lands on the equilibrium energy (implicit solution: bisection tolerance
/// 1e-6 plus the linearised miss δ ≲ 1e-4 for the Δt chosen below: bound 2e-4), from above and
/// from below; a sequence of steps approaches it monotonically, never overshoots, never goes
/// negative; `u_floor` above the equilibrium wins.
#[test]
fn stiff_step_reaches_equilibrium_without_overshoot() {
    let m = model();
    for &(n_h, z, zmet) in &[(1e-3, 2.0, 0.0), (1e-1, 0.5, 0.01), (1e-5, 4.0, 0.0)] {
        let base = gas(n_h, 1.0, zmet, z);
        let u_eq = u_equilibrium(&m, &base);
        let t_eq = m.temperature(&GasState { u: u_eq, ..base }).unwrap();
        let hot = GasState { u: u_of_t(1e6), ..base };
        let t_cool = hot.u / m.du_dt(&hot).abs();
        // Linear relaxation time at the equilibrium: near u_eq the implicit solution misses it
        // by δ ≈ (u₀/u_eq)(t_lin/Δt), so Δt = 1e4 (u₀/u_eq) max(t_lin, t_cool) gives δ ≲ 1e-4.
        let eps = 1e-2;
        let t_lin = eps * u_eq / m.du_dt(&GasState { u: u_eq * (1.0 + eps), ..base }).abs();
        let dt = 1e4 * (hot.u / u_eq) * t_lin.max(t_cool);
        let from_above = m.cool(&hot, dt);
        let cold = GasState { u: u_of_t(300.0), ..base };
        let from_below = m.cool(&cold, dt);
        eprintln!(
            "n_H={n_h:e} z={z} Z={zmet}: T_eq = {t_eq:.0} K, t_cool(1e6 K) = {:.3e} yr, t_lin(T_eq) = {:.3e} yr, u/u_eq − 1: {:.1e} (hot), {:.1e} (cold)",
            t_cool / cgs::YEAR,
            t_lin / cgs::YEAR,
            from_above / u_eq - 1.0,
            from_below / u_eq - 1.0
        );
        assert!((from_above / u_eq - 1.0).abs() < 2e-4, "{from_above} vs {u_eq}");
        assert!((from_below / u_eq - 1.0).abs() < 2e-4, "{from_below} vs {u_eq}");
        assert!((5e3..1e5).contains(&t_eq), "T_eq = {t_eq}");
        // Repeated steps: the fixed Δt = 1e4 t_cool(1e6 K), and 3 local cooling times, and a
        // mix: monotone, no overshoot below u_eq (tolerance: bisection), never negative.
        let mut u = hot.u;
        for k in 0..150 {
            let s = GasState { u, ..base };
            let t_c = u / m.du_dt(&s).abs().max(1e-300);
            let step = match k / 50 {
                0 => dt,
                1 => 3.0 * t_c,
                _ => [0.01, 0.1, 1.0, 30.0][k % 4] * t_c.min(1e6 * t_cool),
            };
            if k == 50 || k == 100 {
                u = hot.u;
                continue;
            }
            let new = m.cool(&s, step);
            // (The bisection returns the upper end of a bracket of relative width 1e-6.)
            assert!(new > 0.0 && new <= u * (1.0 + 2e-6), "non-monotone {u} -> {new}");
            assert!(new >= u_eq * (1.0 - 1e-5), "overshoot {new} < {u_eq}");
            u = new;
        }
        assert!((u / u_eq - 1.0).abs() < 1e-3);
        // The entropy floor.
        let floored = GasState { u_floor: 2.0 * u_eq, ..hot };
        assert_eq!(m.cool(&floored, dt), 2.0 * u_eq);
        // Hydro heating shifts the implicit solution up (u_new − u₀ = Δt Λ(u_new) n_H²/ρ).
        let heated = GasState { du_dt_hydro: 1e-3 * hot.u / t_cool, ..hot };
        assert!(m.cool(&heated, dt) > from_above);
    }
    // Model minimum: the tables' lowest energy.
    let s = gas(1.0, 1.0, 0.0, 0.0);
    assert!(m.cool(&s, 1.0) >= m.u_floor() && m.u_floor() == 10f64.powf(shared_tables().log_u()[0]));
}

/// t_cool ≫ Δt: the explicit branch (taken since |ΔΛ Δt| < 0.05 u₀) agrees with the implicit
/// bisection solution to O((Δt/t_cool)²) = 1e-6 plus the bisection tolerance 1e-6: bound 5e-6.
#[test]
fn explicit_and_implicit_agree_for_slow_cooling() {
    let m = model();
    for &(n_h, t, zmet, z) in &[(1e-4, 1e6, 0.0, 0.0), (1e-2, 3e5, 0.02, 1.0), (1.0, 2e4, 0.0, 3.0), (1e-3, 1e7, 0.01, 6.0)] {
        let s = gas(n_h, u_of_t(t), zmet, z);
        let rate = m.du_dt(&s);
        let dt = 1e-3 * s.u / rate.abs();
        let explicit = m.cool(&s, dt);
        assert_eq!(explicit, s.u + rate * dt, "explicit branch expected");
        let p = m.point(&s);
        let implicit = m.bisection(&p, s.u, 0.0, dt);
        let d = (explicit - implicit).abs() / s.u;
        eprintln!("n_H={n_h:e} T={t:e}: |explicit − implicit|/u = {d:.1e}");
        assert!(d < 5e-6, "{explicit} vs {implicit}");
    }
}

/// Energy radiated over many small steps equals ∫ Λ dt: the reference integrates du/dt = Λ(u)
/// n_H²/ρ with RK4 at 10× finer steps; with Δt = 1e-4 t_cool over ~0.5 t_cool the forward
/// steps have a global error ≲ ½ (Δt/t_cool) ~ 5e-5 of the energy lost: bound 1e-3.
#[test]
fn energy_lost_equals_integral_of_lambda() {
    let m = model();
    for &(n_h, t, zmet, z) in &[(1e-3, 2e6, 0.0, 0.0), (1e-1, 5e5, 0.01, 2.0)] {
        let s0 = gas(n_h, u_of_t(t), zmet, z);
        let t_cool = s0.u / m.du_dt(&s0).abs();
        let dt = 1e-4 * t_cool;
        let n = 5000;
        let mut u = s0.u;
        for _ in 0..n {
            u = m.cool(&GasState { u, ..s0 }, dt);
        }
        let f = |u: f64| m.du_dt(&GasState { u, ..s0 });
        let mut v = s0.u;
        let h = dt / 10.0;
        for _ in 0..10 * n {
            let k1 = f(v);
            let k2 = f(v + 0.5 * h * k1);
            let k3 = f(v + 0.5 * h * k2);
            let k4 = f(v + h * k3);
            v += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        let (lost, want) = (s0.u - u, s0.u - v);
        eprintln!("n_H={n_h:e}: lost {:.4} of u0, ∫Λdt {:.4}, rel diff {:.1e}", lost / s0.u, want / s0.u, lost / want - 1.0);
        assert!(want > 0.1 * s0.u, "test should radiate a sizeable fraction");
        assert!((lost / want - 1.0).abs() < 1e-3, "{lost} vs {want}");
    }
}

/// Table temperature and electron density agree with the rate module's equilibrium (3 % and
/// 5 %: interpolation of the ionisation fronts on the 0.04 dex / 0.2 dex grid, as in tables.rs).
#[test]
fn temperature_and_electron_density() {
    let m = model();
    let uvb = generated_uv_background();
    for &(t, n_h, z) in &[(3e3, 1e-2, 2.0), (2e4, 1e-2, 2.0), (1e6, 1e-4, 0.0), (1e5, 1.0, 12.0)] {
        let s0 = gas(n_h, 1.0, 0.0, z);
        let y = he_to_h_number_ratio(0.76, 0.24);
        let photo = if z > 11.5 { rates::PhotoRates::default() } else { uvb.rates(z) };
        let x_e = equilibrium_state(n_h, t, y, &photo).x_e();
        let s = GasState { u: rates::u_from_temperature(t, y, x_e), ..s0 };
        let t_m = m.temperature(&s).unwrap();
        let ne = m.electron_density(&s).unwrap();
        assert!((t_m / t - 1.0).abs() < 0.03, "T {t} -> {t_m}");
        assert!((ne / (x_e * s.n_h()) - 1.0).abs() < 0.05, "n_e {ne} vs {}", x_e * s.n_h());
    }
}

/// H reionisation: one injection for the step crossing H_reion_z. He II: the Gaussian history
/// summed over any partition of z = 15 → 0 gives the full He_reion_eV_p_H (the erf differences
/// telescope; the tails beyond 6σ/√2 from the centre are < 1e-15); inside `cool` it adds exactly
/// that energy in the explicit regime.
#[test]
fn reionisation_energies() {
    let m = model_with(EagleCoolingParams::default(), Some(flamingo()));
    let e = 2.0 * ELECTRON_VOLT / cgs::PROTON_MASS;
    assert_eq!(m.reionisation_energy(12.0, 11.0), e);
    assert_eq!(m.reionisation_energy(11.0, 10.0), 0.0);
    assert_eq!(m.reionisation_energy(13.0, 12.0), 0.0);
    let mut zs = vec![15.0];
    let mut z = 15.0;
    let mut k = 0u64;
    while z > 0.0 {
        k = k.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        z = (z - 0.003 - 0.05 * ((k >> 33) as f64 / (1u64 << 31) as f64)).max(0.0);
        zs.push(z);
    }
    let total: f64 = zs.windows(2).map(|w| m.he_reionisation_energy(w[1], w[0] - w[1])).sum();
    // The Gaussian tail below z = 0 (7σ from the centre) is erfc(4.95)/2 = 1.3e-12 of E.
    let s2 = std::f64::consts::SQRT_2 * 0.5;
    let want = 0.5 * e * (erf((15.0 - 3.5) / s2) - erf(-3.5 / s2));
    assert!((total / want - 1.0).abs() < 1e-11, "He reion total {total} vs {want}");
    assert!((want / e - 1.0).abs() < 2e-12);
    // The quadrature branch of erf_difference agrees with the series.
    // The difference against composite Simpson with 4000 intervals (error ≲ 1e-17 here); the
    // series erf loses ~1e-12 absolute near |x| = 3 to cancellation, the quadrature does not.
    for &(a, b) in &[(0.3, 0.2), (-1.2, -1.29), (2.95, 2.87), (3.05, 2.98), (0.01, 0.0), (1.0, 0.5), (2.0, 1.5)] {
        let n = 4000;
        let h = (a - b) / n as f64;
        let g = |t: f64| (-t * t).exp();
        let mut simpson = g(a) + g(b);
        for i in 1..n {
            simpson += if i % 2 == 1 { 4.0 } else { 2.0 } * g(b + i as f64 * h);
        }
        let reference = simpson * h / 3.0 * std::f64::consts::FRAC_2_SQRT_PI;
        let tol = if (a - b) > 0.1 { 2e-12 } else { 1e-13 * reference.abs() + 1e-17 };
        assert!((erf_difference(a, b) - reference).abs() < tol, "erf({a}) − erf({b}): {} vs {reference}", erf_difference(a, b));
    }
    // erf accuracy against known values.
    for (x, v) in [(0.5, 0.5204998778130465), (1.0, 0.8427007929497149), (2.5, 0.9995930479825550), (3.5, 0.9999992569016276)] {
        assert!((erf(x) - v).abs() < 1e-12 && (erf(-x) + v).abs() < 1e-12, "erf({x}) = {}", erf(x));
    }
    // Inside cool(): slowly cooling hot diffuse gas at z = 3.5, explicit branch.
    let s = gas(1e-6, u_of_t(1e6), 0.0, 3.5);
    let off = model_with(EagleCoolingParams { he_reion_ev_p_h: 0.0, ..Default::default() }, Some(flamingo()));
    let dt = 1e6 * cgs::YEAR;
    let dz = m.step_redshift_interval(3.5, dt);
    let h = flamingo().e(1.0 / 4.5) * 0.681 * 1e7 / cgs::MEGAPARSEC;
    assert!((dz / (dt * h * 4.5) - 1.0).abs() < 1e-12);
    let gain = m.cool(&s, dt) - off.cool(&s, dt);
    let want = m.he_reionisation_energy(3.5, dz);
    assert!(want > 0.0 && (gain / want - 1.0).abs() < 1e-6, "{gain} vs {want}");
    // No cosmology: no He II heating.
    assert_eq!(model().step_redshift_interval(3.5, dt), 0.0);
}

use crate::test_support::config_with;

#[test]
fn builder_reads_the_section_and_reports_bad_directories() {
    let dir = table_dir().display().to_string();
    let cfg = config_with(&format!("EAGLECooling: {{ dir_name: \"{dir}/\", H_reion_z: 9.5 }}"));
    let m = build(&ModelContext { config: &cfg }).unwrap();
    assert_eq!(m.name(), "eagle");
    // SPH:minimal_temperature = 100 K (neutral μ) is above the table's lowest energy here?
    let u100 = minimal_energy_from_config(100.0, 0.755, 1e4);
    assert!(m.u_floor() >= u100);
    assert!(m.reionisation_energy(10.0, 9.0) > 0.0);
    // Missing directory: error names the key and the missing file.
    let cfg = config_with("EAGLECooling: { dir_name: /nonexistent/coolingtables/ }");
    let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
    assert!(e.contains("EAGLECooling:dir_name") && e.contains("redshifts.dat"), "{e}");
    // A directory without the invariant tables.
    let tmp = tempfile::tempdir().unwrap();
    let grid = TableGrid { redshifts: vec![0.0, 1.0], ..TableGrid::wiersma(vec![]) };
    let grid = TableGrid { log_nh: vec![-4.0, -2.0], he_fractions: vec![0.24, 0.26], ..grid };
    tables::generate_tables(tmp.path(), &grid, &generated_uv_background()).unwrap();
    let cfg = config_with(&format!("EAGLECooling: {{ dir_name: \"{}\" }}", tmp.path().display()));
    let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
    assert!(e.contains("EAGLECooling:dir_name") && e.contains(PHOTODIS_FILE), "{e}");
    // Invariant tables may omit the axes (SWIFT reads them from z_0.000 only): write both
    // with the rate datasets only and the directory loads.
    let (_, photo, noc) = generate_slices(&grid, &generated_uv_background());
    for (name, sl) in [(PHOTODIS_FILE.to_string(), &photo), (nocompton_file_name(1.0), &noc)] {
        let f = hdf5::File::create(tmp.path().join(name)).unwrap();
        let put = |g: &hdf5::Group, n: &str, shape: &[usize], v: &[f64]| {
            let v32: Vec<f32> = v.iter().map(|&x| x as f32).collect();
            g.new_dataset::<f32>().shape(shape.to_vec()).create(n).unwrap().write_raw(&v32).unwrap();
        };
        let (nt, nn, nhe, nu) = (sl.log_t.len(), sl.log_nh.len(), sl.he_fractions.len(), sl.log_u.len());
        let mf = f.create_group("Metal_free").unwrap();
        put(&mf, "Net_Cooling", &[nhe, nt, nn], &sl.metal_free_net);
        put(&mf, "Electron_density_over_n_h", &[nhe, nt, nn], &sl.metal_free_ne);
        put(&mf.create_group("Temperature").unwrap(), "Temperature", &[nhe, nu, nn], &sl.metal_free_temperature);
        put(&f.create_group("Solar").unwrap(), "Electron_density_over_n_h", &[nt, nn], &sl.solar_ne);
        for (el, tab) in tables::ELEMENT_NAMES.iter().zip(&sl.element_net) {
            put(&f.create_group(el).unwrap(), "Net_Cooling", &[nt, nn], tab);
        }
    }
    let m = build(&ModelContext { config: &cfg }).unwrap();
    assert!(m.cool(&gas(1e-2, u_of_t(1e6), 0.0, 12.0), 1e13) > 0.0);
    // A table file lacking a dataset: the error names the file and the dataset.
    let p = tmp.path().join("z_1.000.hdf5");
    std::fs::remove_file(&p).unwrap();
    {
        let f = hdf5::File::create(&p).unwrap();
        let g = f.create_group("Solar").unwrap();
        g.new_dataset::<f32>().shape([3]).create("Temperature_bins").unwrap().write_raw(&[2.0f32, 3.0, 4.0]).unwrap();
    }
    let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
    assert!(e.contains("z_1.000.hdf5") && e.contains("Hydrogen_density_bins"), "{e}");
    // Typo in a key and an invalid value.
    let cfg = config_with("EAGLECooling: { H_reion_zz: 9.5 }");
    let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
    assert!(e.contains("EAGLECooling:H_reion_zz") && e.contains("H_reion_z"), "{e}");
    let cfg = config_with(&format!("EAGLECooling: {{ dir_name: \"{dir}\", He_reion_z_sigma: 0 }}"));
    let e = build(&ModelContext { config: &cfg }).err().unwrap().to_string();
    assert!(e.contains("EAGLECooling:He_reion_z_sigma"), "{e}");
}

/// CPU time of this thread [ns] from /proc/thread-self/schedstat (on-CPU time, so the figure
/// is not inflated by other processes sharing the cores); wall time where unavailable.
fn thread_cpu_ns(wall0: std::time::Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|t| t.split_whitespace().next().and_then(|x| x.parse::<f64>().ok()))
        .unwrap_or_else(|| wall0.elapsed().as_nanos() as f64)
}

/// Nanoseconds per `cool` call (printed, not asserted; on-CPU time): a mix of slowly cooling
/// (explicit) and rapidly cooling (bisection) particles at various densities and redshifts.
#[test]
fn cool_call_cost() {
    let wall = std::time::Instant::now();
    let m = model_with(EagleCoolingParams::default(), Some(flamingo()));
    let mut states = Vec::new();
    for i in 0..64 {
        let f = i as f64 / 64.0;
        states.push(gas(10f64.powf(-6.0 + 6.0 * f), u_of_t(10f64.powf(3.5 + 4.0 * f)), 0.02 * f, 8.0 * (1.0 - f)));
    }
    for (label, dt_scale) in [("explicit (Δt = 1e-3 t_cool)", 1e-3), ("implicit (Δt = 10 t_cool)", 10.0)] {
        let dts: Vec<f64> = states.iter().map(|s| dt_scale * s.u / m.du_dt(s).abs()).collect();
        let reps = 400;
        let t0 = thread_cpu_ns(wall);
        let mut acc = 0.0;
        for _ in 0..reps {
            for (s, &dt) in states.iter().zip(&dts) {
                acc += m.cool(std::hint::black_box(s), dt);
            }
        }
        let ns = (thread_cpu_ns(wall) - t0) / (reps * states.len()) as f64;
        eprintln!("cool(): {ns:.0} ns per call, {label} [checksum {acc:.3e}]");
    }
    // One rate evaluation (particle set-up + one table look-up of T(u), Λ, n_e).
    let reps = 4000;
    let t0 = thread_cpu_ns(wall);
    let mut acc = 0.0;
    for _ in 0..reps {
        for s in &states {
            acc += m.du_dt(std::hint::black_box(s));
        }
    }
    let ns = (thread_cpu_ns(wall) - t0) / (reps * states.len()) as f64;
    eprintln!("du_dt(): {ns:.0} ns per call (one rate evaluation) [checksum {acc:.3e}]");
}

/// Hot-cache cost of one rate evaluation and of the per-particle set-up (one state repeated;
/// `cargo test --release -p spmhd-subgrid -- --ignored --nocapture rate_evaluation`).
#[test]
#[ignore]
fn rate_evaluation_cost_hot_cache() {
    let wall = std::time::Instant::now();
    let m = model();
    let s = gas(1e-3, u_of_t(1e5), 0.01, 1.3);
    let p = m.point(&s);
    let n = 2_000_000;
    let t0 = thread_cpu_ns(wall);
    let mut acc = 0.0;
    for i in 0..n {
        acc += m.heating(&p, std::hint::black_box(13.0 + 1e-7 * (i % 1000) as f64)).0;
    }
    let t1 = thread_cpu_ns(wall);
    for _ in 0..n {
        acc += m.point(std::hint::black_box(&s)).ratefact;
    }
    let t2 = thread_cpu_ns(wall);
    eprintln!("heating: {:.1} ns, point: {:.1} ns [{acc:e}]", (t1 - t0) / n as f64, (t2 - t1) / n as f64);
}
