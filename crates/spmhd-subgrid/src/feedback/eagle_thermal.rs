//! EAGLE stochastic thermal stellar feedback (Dalla Vecchia & Schaye 2012; Schaye et al. 2015
//! §4.5; SWIFT `feedback/EAGLE_thermal`, notes §7.5) with an approximate SSP mass return
//! (AGB, SNIa, SNII) as a per-star [`Feedback`] model.
//!
//! # YAML section `EAGLEFeedback:` (SWIFT keys; defaults = the EAGLE example values)
//! | key | default | meaning |
//! |---|---|---|
//! | `SNII_feedback_model` | `Random` | neighbour selection; only `Random` (the engine's) |
//! | `SNII_sampled_delay` | 0 | 0: all SNII energy when the age crosses the delay; 1: released continuously as the 6–100 M⊙ stars die (stellar lifetimes) |
//! | `SNII_wind_delay_Gyr` | 0.03 | delay of the single SNII event |
//! | `SNII_delta_T_K` | 3.16228e7 | ΔT of one stochastic heating event |
//! | `SNII_energy_erg` | 1e51 | E_SN |
//! | `SNII_energy_fraction_function` | `EAGLE` | only `EAGLE` |
//! | `SNII_energy_fraction_min` / `_max` | 0.3 / 3.0 | f_min, f_max |
//! | `SNII_energy_fraction_Z_0` | 0.0012663729 | Z₀ |
//! | `SNII_energy_fraction_n_0_H_p_cm3` | 1.4588 | n₀ |
//! | `SNII_energy_fraction_n_Z` / `_n_n` | 0.8686 / 0.8686 | exponents |
//! | `SNII_energy_fraction_use_birth_density` / `_metallicity` | 1 / 1 | only 1 (the star carries its birth values) |
//! | `SNII_energy_fraction_delta_E_n`, `_sigma_Z`, `_sigma_n` | – | accepted, used only by the other fraction functions (not implemented) |
//! | `IMF_min_mass_Msun` / `IMF_max_mass_Msun` | 0.1 / 100 | Chabrier (2003) IMF range |
//! | `SNII_min_mass_Msun` / `SNII_max_mass_Msun` | 6 / 100 | SNII progenitors |
//! | `SNIa_DTD` | `PowerLaw` | only the power law |
//! | `SNIa_DTD_delay_Gyr` | 0.04 | t_Ia |
//! | `SNIa_DTD_power_law_norm_p_Msun` | 0.0012 | ν: SNIa per M⊙ formed between t_Ia and 13.6 Gyr |
//! | `SNIa_energy_erg` | 1e51 | |
//! | `use_SNII_feedback`, `use_SNIa_feedback`, `use_AGB_enrichment`, `use_SNII_enrichment`, `use_SNIa_enrichment` | 1 | switches |
//! | `AGB_ejecta_velocity_km_p_s`, `stellar_evolution_age_cut_Gyr`, `stellar_evolution_sampling_rate`, `filename`, `SNII_yield_factor_<Element>` | – | accepted for SWIFT compatibility and ignored (built-in yields; the engine sets the enrichment cadence) |
//!
//! # Energy
//! * SNII ([`Feedback::energy`], stochastic): f_E E_SN N_SN m_*/M⊙, N_SN = ∫_{6}^{100} φ(m) dm
//!   of the Chabrier IMF normalised to ∫_{0.1}^{100} m φ dm = 1 (computed numerically at build:
//!   1.736e-2 per M⊙ for these limits, [`EagleThermalFeedback::n_snii_per_msun`]),
//!   released at once in the call whose age interval (age0, age1] contains the delay; f_E =
//!   f_min + (f_max − f_min)/(1 + (Z/Z₀)^{n_Z} (n_birth/n₀)^{−n_n}) with the birth metallicity
//!   and n_birth = X_H ρ_birth/m_p.
//! * [`Feedback::heating_delta_u`]: Δu = k_B ΔT/(μ_ion (γ−1) m_p), μ_ion = 4/(8 − 5(1 − X_H))
//!   with the run's primordial X_H. The engine heats each neighbour with probability
//!   E/(Δu Σ m_ngb) (or gives all Δu = E/Σm if that exceeds 1).
//! * SNIa ([`Feedback::deterministic_energy`], kernel-weighted): E_Ia m_*/M⊙ ν
//!   ln(t₁/t₀)/ln(13.6 Gyr/t_Ia) for t ≥ t_Ia (SWIFT's normalisation).
//!
//! # Mass return ([`Feedback::mass_return`])
//! Stars of mass m die at the age τ(m, Z) of the Raiteri, Villata & Navarro (1996, A&A 315,
//! 105, eq. 3) metallicity-dependent lifetime fit (log τ/yr = a₀ + a₁ log m + a₂ log² m,
//! Z clamped to its range 7e-5–0.03; EAGLE uses the Portinari et al. 1998 tables, which agree
//! to ~10–20 %). Between ages t₀ < t₁ the stars with τ⁻¹(t₁) < m ≤ τ⁻¹(t₀) return
//! m − m_rem(m): white dwarfs m_rem = 0.109 m + 0.394 M⊙ (Kalirai et al. 2008) below
//! `SNII_min_mass_Msun`, neutron stars 1.4 M⊙ up to 25 M⊙, black holes 1.4 + 0.25 (m − 25) M⊙
//! above (a simple fallback prescription). Metals: the ejecta carry the birth metallicity plus
//! newly synthesised metals, for SNII m_Z,new = 0.2 (m − 10 M⊙) (m > 10 M⊙), a linear fit to
//! the Woosley & Weaver (1995) solar-metallicity total metal ejecta (≈ 1, 3, 6 M⊙ at 15, 25,
//! 40 M⊙), capped at 0.9 of the ejecta; AGB stars return their birth metals only (their net
//! total-metal yields are ≲ 1 % of the ejecta). IMF-integrated: ≈ 0.02 new metals per M⊙
//! formed from SNII (EAGLE-like); total returned mass over 13.8 Gyr 0.47 m_* (0.49 at
//! Z = 1e-4). SNIa: 1.37 M⊙ of metals per event (Thielemann et al. 2003
//! W7-type; the exploding white dwarf was counted as a remnant, so this is returned on top).
//! Everything is integrated once on a 4000-point log-mass grid into cumulative tables; a call
//! costs two lifetime inversions and table look-ups, and sums over any partition of the ages
//! telescope exactly.

use serde::Deserialize;
use spmhd_core::config::ModelContext;
use spmhd_core::error::ConfigError;
use spmhd_core::traits::{Feedback, StarState};
use spmhd_core::units::cgs;

pub const GYR: f64 = 1e9 * cgs::YEAR;
/// SNIa ejecta [M⊙], all metals.
pub const SNIA_EJECTA_MSUN: f64 = 1.37;
/// Horizon of SWIFT's power-law DTD normalisation [Gyr].
pub const SNIA_DTD_HORIZON_GYR: f64 = 13.6;

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct EagleFeedbackParams {
    #[serde(rename = "SNII_feedback_model")]
    pub snii_feedback_model: String,
    #[serde(rename = "SNII_sampled_delay")]
    pub snii_sampled_delay: u8,
    #[serde(rename = "SNII_wind_delay_Gyr")]
    pub snii_wind_delay_gyr: f64,
    #[serde(rename = "SNII_delta_T_K")]
    pub snii_delta_t_k: f64,
    #[serde(rename = "SNII_energy_erg")]
    pub snii_energy_erg: f64,
    #[serde(rename = "SNII_energy_fraction_function")]
    pub snii_energy_fraction_function: String,
    #[serde(rename = "SNII_energy_fraction_min")]
    pub f_min: f64,
    #[serde(rename = "SNII_energy_fraction_max")]
    pub f_max: f64,
    #[serde(rename = "SNII_energy_fraction_Z_0")]
    pub f_z0: f64,
    #[serde(rename = "SNII_energy_fraction_n_0_H_p_cm3")]
    pub f_n0: f64,
    #[serde(rename = "SNII_energy_fraction_n_Z")]
    pub f_n_z: f64,
    #[serde(rename = "SNII_energy_fraction_n_n")]
    pub f_n_n: f64,
    #[serde(rename = "SNII_energy_fraction_use_birth_density")]
    pub use_birth_density: u8,
    #[serde(rename = "SNII_energy_fraction_use_birth_metallicity")]
    pub use_birth_metallicity: u8,
    #[serde(rename = "SNII_energy_fraction_delta_E_n")]
    pub f_delta_e_n: Option<f64>,
    #[serde(rename = "SNII_energy_fraction_sigma_Z")]
    pub f_sigma_z: Option<f64>,
    #[serde(rename = "SNII_energy_fraction_sigma_n")]
    pub f_sigma_n: Option<f64>,
    #[serde(rename = "IMF_min_mass_Msun")]
    pub imf_min_mass_msun: f64,
    #[serde(rename = "IMF_max_mass_Msun")]
    pub imf_max_mass_msun: f64,
    #[serde(rename = "SNII_min_mass_Msun")]
    pub snii_min_mass_msun: f64,
    #[serde(rename = "SNII_max_mass_Msun")]
    pub snii_max_mass_msun: f64,
    #[serde(rename = "SNIa_DTD")]
    pub snia_dtd: String,
    #[serde(rename = "SNIa_DTD_delay_Gyr")]
    pub snia_dtd_delay_gyr: f64,
    #[serde(rename = "SNIa_DTD_power_law_norm_p_Msun")]
    pub snia_dtd_power_law_norm_p_msun: f64,
    #[serde(rename = "SNIa_energy_erg")]
    pub snia_energy_erg: f64,
    #[serde(rename = "use_SNII_feedback")]
    pub use_snii_feedback: u8,
    #[serde(rename = "use_SNIa_feedback")]
    pub use_snia_feedback: u8,
    #[serde(rename = "use_AGB_enrichment")]
    pub use_agb_enrichment: u8,
    #[serde(rename = "use_SNII_enrichment")]
    pub use_snii_enrichment: u8,
    #[serde(rename = "use_SNIa_enrichment")]
    pub use_snia_enrichment: u8,
    // Accepted for SWIFT compatibility, ignored (module docs).
    #[serde(rename = "AGB_ejecta_velocity_km_p_s")]
    pub agb_ejecta_velocity_km_p_s: Option<f64>,
    #[serde(rename = "stellar_evolution_age_cut_Gyr")]
    pub stellar_evolution_age_cut_gyr: Option<f64>,
    pub stellar_evolution_sampling_rate: Option<f64>,
    pub filename: Option<String>,
    #[serde(rename = "SNII_yield_factor_Hydrogen")]
    pub yf_h: Option<f64>,
    #[serde(rename = "SNII_yield_factor_Helium")]
    pub yf_he: Option<f64>,
    #[serde(rename = "SNII_yield_factor_Carbon")]
    pub yf_c: Option<f64>,
    #[serde(rename = "SNII_yield_factor_Nitrogen")]
    pub yf_n: Option<f64>,
    #[serde(rename = "SNII_yield_factor_Oxygen")]
    pub yf_o: Option<f64>,
    #[serde(rename = "SNII_yield_factor_Neon")]
    pub yf_ne: Option<f64>,
    #[serde(rename = "SNII_yield_factor_Magnesium")]
    pub yf_mg: Option<f64>,
    #[serde(rename = "SNII_yield_factor_Silicon")]
    pub yf_si: Option<f64>,
    #[serde(rename = "SNII_yield_factor_Iron")]
    pub yf_fe: Option<f64>,
}

impl Default for EagleFeedbackParams {
    fn default() -> Self {
        Self {
            snii_feedback_model: "Random".into(),
            snii_sampled_delay: 0,
            snii_wind_delay_gyr: 0.03,
            snii_delta_t_k: 3.16228e7,
            snii_energy_erg: 1e51,
            snii_energy_fraction_function: "EAGLE".into(),
            f_min: 0.3,
            f_max: 3.0,
            f_z0: 0.0012663729,
            f_n0: 1.4588,
            f_n_z: 0.8686,
            f_n_n: 0.8686,
            use_birth_density: 1,
            use_birth_metallicity: 1,
            f_delta_e_n: None,
            f_sigma_z: None,
            f_sigma_n: None,
            imf_min_mass_msun: 0.1,
            imf_max_mass_msun: 100.0,
            snii_min_mass_msun: 6.0,
            snii_max_mass_msun: 100.0,
            snia_dtd: "PowerLaw".into(),
            snia_dtd_delay_gyr: 0.04,
            snia_dtd_power_law_norm_p_msun: 0.0012,
            snia_energy_erg: 1e51,
            use_snii_feedback: 1,
            use_snia_feedback: 1,
            use_agb_enrichment: 1,
            use_snii_enrichment: 1,
            use_snia_enrichment: 1,
            agb_ejecta_velocity_km_p_s: None,
            stellar_evolution_age_cut_gyr: None,
            stellar_evolution_sampling_rate: None,
            filename: None,
            yf_h: None,
            yf_he: None,
            yf_c: None,
            yf_n: None,
            yf_o: None,
            yf_ne: None,
            yf_mg: None,
            yf_si: None,
            yf_fe: None,
        }
    }
}

impl EagleFeedbackParams {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |k: &str, r: String| Err(ConfigError::Invalid { key: format!("EAGLEFeedback:{k}"), reason: r });
        if self.snii_feedback_model != "Random" {
            return bad(
                "SNII_feedback_model",
                format!("only `Random` is implemented (the engine heats random neighbours; got `{}`)", self.snii_feedback_model),
            );
        }
        if self.snii_energy_fraction_function != "EAGLE" {
            return bad(
                "SNII_energy_fraction_function",
                format!("only `EAGLE` is implemented (got `{}`)", self.snii_energy_fraction_function),
            );
        }
        if self.snia_dtd != "PowerLaw" {
            return bad("SNIa_DTD", format!("only `PowerLaw` is implemented (got `{}`)", self.snia_dtd));
        }
        if self.use_birth_density != 1 || self.use_birth_metallicity != 1 {
            return bad(
                "SNII_energy_fraction_use_birth_density",
                "only 1 is supported for use_birth_density and use_birth_metallicity (the star carries its birth values)".into(),
            );
        }
        if self.snii_sampled_delay > 1 {
            return bad("SNII_sampled_delay", format!("must be 0 or 1 (got {})", self.snii_sampled_delay));
        }
        let pos = [
            ("SNII_delta_T_K", self.snii_delta_t_k),
            ("SNII_energy_fraction_Z_0", self.f_z0),
            ("SNII_energy_fraction_n_0_H_p_cm3", self.f_n0),
            ("IMF_min_mass_Msun", self.imf_min_mass_msun),
            ("SNIa_DTD_delay_Gyr", self.snia_dtd_delay_gyr),
        ];
        for (k, v) in pos {
            if !(v > 0.0 && v.is_finite()) {
                return bad(k, format!("must be positive (got {v})"));
            }
        }
        let nonneg = [
            ("SNII_wind_delay_Gyr", self.snii_wind_delay_gyr),
            ("SNII_energy_erg", self.snii_energy_erg),
            ("SNII_energy_fraction_min", self.f_min),
            ("SNIa_DTD_power_law_norm_p_Msun", self.snia_dtd_power_law_norm_p_msun),
            ("SNIa_energy_erg", self.snia_energy_erg),
        ];
        for (k, v) in nonneg {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(k, format!("must be ≥ 0 (got {v})"));
            }
        }
        if !(self.f_max >= self.f_min) {
            return bad("SNII_energy_fraction_max", format!("must be ≥ SNII_energy_fraction_min ({} < {})", self.f_max, self.f_min));
        }
        if !(self.imf_max_mass_msun > self.imf_min_mass_msun) {
            return bad("IMF_max_mass_Msun", "must exceed IMF_min_mass_Msun".into());
        }
        if !(self.snii_min_mass_msun >= self.imf_min_mass_msun
            && self.snii_max_mass_msun > self.snii_min_mass_msun
            && self.snii_max_mass_msun <= self.imf_max_mass_msun)
        {
            return bad(
                "SNII_min_mass_Msun",
                "need IMF_min_mass_Msun ≤ SNII_min_mass_Msun < SNII_max_mass_Msun ≤ IMF_max_mass_Msun".into(),
            );
        }
        if !(self.snia_dtd_delay_gyr < SNIA_DTD_HORIZON_GYR) {
            return bad("SNIa_DTD_delay_Gyr", "must be below 13.6 Gyr (the DTD normalisation horizon)".into());
        }
        Ok(())
    }
}

/// Chabrier (2003) IMF dN/dm (unnormalised): log-normal (m_c = 0.079 M⊙, σ = 0.69 dex) below
/// 1 M⊙, m^−2.3 above, continuous at 1 M⊙.
pub fn chabrier_unnormalised(m: f64) -> f64 {
    const LOG_MC: f64 = -1.102_372_908_709_558_4; // log10(0.079)
    const SIGMA: f64 = 0.69;
    if m <= 1.0 {
        let x = m.log10() - LOG_MC;
        (-x * x / (2.0 * SIGMA * SIGMA)).exp() / m
    } else {
        let x = -LOG_MC;
        (-x * x / (2.0 * SIGMA * SIGMA)).exp() * m.powf(-2.3)
    }
}

/// Raiteri, Villata & Navarro (1996) lifetime coefficients at metallicity Z.
fn lifetime_coefficients(z: f64) -> (f64, f64, f64) {
    let lz = z.clamp(7e-5, 0.03).log10();
    (
        10.13 + 0.07547 * lz - 0.008084 * lz * lz,
        -4.424 - 0.7939 * lz - 0.1187 * lz * lz,
        1.262 + 0.3385 * lz + 0.05417 * lz * lz,
    )
}

/// Lifetime [s] of a star of mass m [M⊙] at metallicity Z.
pub fn lifetime(m: f64, z: f64) -> f64 {
    let (a0, a1, a2) = lifetime_coefficients(z);
    let lm = m.log10();
    10f64.powf(a0 + a1 * lm + a2 * lm * lm) * cgs::YEAR
}

/// Mass [M⊙] of the stars dying at age t [s] (inverse of [`lifetime`] on the decreasing branch),
/// clamped to [m_lo, m_hi].
pub fn dying_mass(t: f64, z: f64, m_lo: f64, m_hi: f64) -> f64 {
    if !(t > 0.0) {
        return m_hi;
    }
    let (a0, a1, a2) = lifetime_coefficients(z);
    let lt = (t / cgs::YEAR).log10();
    // a2 x² + a1 x + (a0 − lt) = 0, smaller root (the fit's minimum is near 10^2.03 M⊙).
    let disc = a1 * a1 - 4.0 * a2 * (a0 - lt);
    if disc <= 0.0 {
        return m_lo.max(m_hi.min(10f64.powf(-a1 / (2.0 * a2))));
    }
    let x = (-a1 - disc.sqrt()) / (2.0 * a2);
    10f64.powf(x).clamp(m_lo, m_hi)
}

/// Cumulative integrals from m to the IMF top on a log-mass grid.
#[derive(Debug, Clone)]
struct Cumulative {
    log_m: Vec<f64>,
    /// ∫_m^{m_max} (m' − m_rem) φ dm' [M⊙ per M⊙ formed].
    ejecta: Vec<f64>,
    /// ∫ new metals φ dm'.
    new_metals: Vec<f64>,
    /// ∫ over the SNII range φ dm' (number per M⊙).
    n_snii: Vec<f64>,
}

impl Cumulative {
    fn at(&self, v: &[f64], m: f64) -> f64 {
        let lm = m.log10();
        let x = &self.log_m;
        let n = x.len();
        if lm <= x[0] {
            return v[0];
        }
        if lm >= x[n - 1] {
            return v[n - 1];
        }
        let h = (x[n - 1] - x[0]) / (n - 1) as f64;
        let i = (((lm - x[0]) / h) as usize).min(n - 2);
        let f = (lm - x[i]) / (x[i + 1] - x[i]);
        v[i] + f * (v[i + 1] - v[i])
    }
}

/// EAGLE stochastic thermal feedback (module docs).
#[derive(Debug, Clone)]
pub struct EagleThermalFeedback {
    pub params: EagleFeedbackParams,
    /// IMF normalisation: φ = imf_norm × chabrier_unnormalised.
    pub imf_norm: f64,
    /// SNII per M⊙ formed.
    pub n_snii_per_msun: f64,
    /// Δu of one heating event [erg g⁻¹].
    pub delta_u: f64,
    cum: Cumulative,
}

/// Simpson integral of f over [a, b] in ln m with n (even) intervals.
fn simpson_log(f: &dyn Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    if !(b > a) {
        return 0.0;
    }
    let (la, lb) = (a.ln(), b.ln());
    let h = (lb - la) / n as f64;
    let g = |x: f64| {
        let m = x.exp();
        f(m) * m
    };
    let mut s = g(la) + g(lb);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * g(la + i as f64 * h);
    }
    s * h / 3.0
}

impl EagleThermalFeedback {
    /// `x_h`: the run's primordial hydrogen mass fraction (for μ_ionised).
    pub fn new(params: EagleFeedbackParams, x_h: f64) -> Self {
        let (lo, hi) = (params.imf_min_mass_msun, params.imf_max_mass_msun);
        // Normalise ∫ m φ dm = 1, integrating piecewise so that the kink at 1 M⊙ is a node.
        let mphi = |m: f64| m * chabrier_unnormalised(m);
        let piecewise = |f: &dyn Fn(f64) -> f64, a: f64, b: f64| -> f64 {
            let mut nodes = vec![a];
            for k in [1.0, params.snii_min_mass_msun, 10.0, 25.0] {
                if k > a && k < b {
                    nodes.push(k);
                }
            }
            nodes.push(b);
            nodes.windows(2).map(|w| simpson_log(f, w[0], w[1], 2000)).sum()
        };
        let imf_norm = 1.0 / piecewise(&mphi, lo, hi);
        let phi = move |m: f64| imf_norm * chabrier_unnormalised(m);
        let (s_lo, s_hi) = (params.snii_min_mass_msun, params.snii_max_mass_msun);
        let n_snii_per_msun = piecewise(&phi, s_lo, s_hi);
        let mu_ion = 4.0 / (8.0 - 5.0 * (1.0 - x_h));
        let delta_u = cgs::BOLTZMANN_K * params.snii_delta_t_k / (mu_ion * (5.0 / 3.0 - 1.0) * cgs::PROTON_MASS);
        let mut fb = Self {
            params,
            imf_norm,
            n_snii_per_msun,
            delta_u,
            cum: Cumulative { log_m: vec![], ejecta: vec![], new_metals: vec![], n_snii: vec![] },
        };
        // Cumulative tables from the top of the IMF down, on a uniform log-mass grid (the
        // integrand's kinks fall inside cells; each cell is integrated with Simpson on 16
        // sub-intervals, so the table is exact to ~1e-9 at the nodes and telescopes exactly).
        let n = 4000;
        let (llo, lhi) = (lo.log10(), hi.log10());
        let log_m: Vec<f64> = (0..n).map(|i| llo + (lhi - llo) * i as f64 / (n - 1) as f64).collect();
        let mut ej = vec![0.0; n];
        let mut mz = vec![0.0; n];
        let mut ns = vec![0.0; n];
        let p = fb.params.clone();
        for i in (0..n - 1).rev() {
            let (a, b) = (10f64.powf(log_m[i]), 10f64.powf(log_m[i + 1]));
            ej[i] = ej[i + 1] + simpson_log(&|m| fb.ejecta_msun(m) * phi(m), a, b, 16);
            mz[i] = mz[i + 1] + simpson_log(&|m| fb.new_metals_msun(m) * phi(m), a, b, 16);
            let (c, d) = (a.max(p.snii_min_mass_msun), b.min(p.snii_max_mass_msun));
            ns[i] = ns[i + 1] + if d > c { simpson_log(&phi, c, d, 16) } else { 0.0 };
        }
        fb.cum = Cumulative { log_m, ejecta: ej, new_metals: mz, n_snii: ns };
        fb
    }

    /// Remnant mass [M⊙] of a star of initial mass m (module docs).
    pub fn remnant_msun(&self, m: f64) -> f64 {
        if m < self.params.snii_min_mass_msun {
            (0.109 * m + 0.394).min(m)
        } else if m <= 25.0 {
            1.4
        } else {
            1.4 + 0.25 * (m - 25.0)
        }
    }

    /// Mass [M⊙] ejected by a star of initial mass m (0 where the channel is switched off).
    pub fn ejecta_msun(&self, m: f64) -> f64 {
        let snii = m >= self.params.snii_min_mass_msun;
        if (snii && self.params.use_snii_enrichment == 0) || (!snii && self.params.use_agb_enrichment == 0) {
            return 0.0;
        }
        m - self.remnant_msun(m)
    }

    /// Newly synthesised metals [M⊙] in the ejecta of a star of initial mass m.
    pub fn new_metals_msun(&self, m: f64) -> f64 {
        if m < self.params.snii_min_mass_msun || m <= 10.0 {
            return 0.0;
        }
        (0.2 * (m - 10.0)).min(0.9 * self.ejecta_msun(m))
    }

    /// EAGLE energy fraction f_E for a star's birth metallicity and density.
    pub fn energy_fraction(&self, star: &StarState) -> f64 {
        let p = &self.params;
        let x_h = if star.x_h > 0.0 { star.x_h } else { 0.752 };
        let n_birth = x_h * star.birth_density / cgs::PROTON_MASS;
        let zt = (star.metallicity.max(0.0) / p.f_z0).powf(p.f_n_z);
        let nt = if n_birth > 0.0 { (n_birth / p.f_n0).powf(-p.f_n_n) } else { f64::INFINITY };
        let q = zt * nt;
        let q = if q.is_nan() { 0.0 } else { q };
        p.f_min + (p.f_max - p.f_min) / (1.0 + q)
    }

    /// Total SNII energy of the population [erg].
    pub fn snii_total_energy(&self, star: &StarState) -> f64 {
        if self.params.use_snii_feedback == 0 {
            return 0.0;
        }
        self.energy_fraction(star) * self.params.snii_energy_erg * self.n_snii_per_msun * star.birth_mass / cgs::SOLAR_MASS
    }

    /// Number of SNIa per M⊙ formed between ages t0 and t1 [s].
    pub fn snia_number_per_msun(&self, t0: f64, t1: f64) -> f64 {
        let td = self.params.snia_dtd_delay_gyr * GYR;
        let (a, b) = (t0.max(td), t1.max(td));
        if !(b > a) {
            return 0.0;
        }
        self.params.snia_dtd_power_law_norm_p_msun / (SNIA_DTD_HORIZON_GYR * GYR / td).ln() * (b / a).ln()
    }

    fn dying(&self, t: f64, z: f64) -> f64 {
        dying_mass(t, z, self.params.imf_min_mass_msun, self.params.imf_max_mass_msun)
    }
}

impl Feedback for EagleThermalFeedback {
    fn name(&self) -> &'static str {
        "eagle-thermal"
    }

    fn energy(&self, star: &StarState, age0: f64, age1: f64) -> f64 {
        if !(age1 > age0) {
            return 0.0;
        }
        let e = self.snii_total_energy(star);
        if e == 0.0 {
            return 0.0;
        }
        if self.params.snii_sampled_delay == 1 {
            // Continuous release as the SNII progenitors die.
            let (m0, m1) = (self.dying(age0, star.metallicity), self.dying(age1, star.metallicity));
            let dn = self.cum.at(&self.cum.n_snii, m1) - self.cum.at(&self.cum.n_snii, m0);
            let total = self.cum.n_snii[0];
            return if total > 0.0 { e * dn / total } else { 0.0 };
        }
        let td = self.params.snii_wind_delay_gyr * GYR;
        let crosses = (age0 < td && td <= age1) || (td == 0.0 && age0 <= 0.0 && age1 > 0.0);
        if crosses {
            e
        } else {
            0.0
        }
    }

    fn heating_delta_u(&self) -> Option<f64> {
        Some(self.delta_u)
    }

    fn mass_return(&self, star: &StarState, age0: f64, age1: f64) -> (f64, f64) {
        if !(age1 > age0) {
            return (0.0, 0.0);
        }
        let z = star.metallicity.max(0.0);
        let (m0, m1) = (self.dying(age0, z), self.dying(age1, z));
        let c = &self.cum;
        let ej = (c.at(&c.ejecta, m1) - c.at(&c.ejecta, m0)).max(0.0);
        let new = (c.at(&c.new_metals, m1) - c.at(&c.new_metals, m0)).max(0.0);
        let mut mass = ej;
        let mut metals = new + z * (ej - new);
        if self.params.use_snia_enrichment != 0 {
            let nia = self.snia_number_per_msun(age0, age1) * SNIA_EJECTA_MSUN;
            mass += nia;
            metals += nia;
        }
        let scale = star.birth_mass;
        (mass * scale, metals.min(mass) * scale)
    }

    fn deterministic_energy(&self, star: &StarState, age0: f64, age1: f64) -> f64 {
        if self.params.use_snia_feedback == 0 || !(age1 > age0) {
            return 0.0;
        }
        self.params.snia_energy_erg * self.snia_number_per_msun(age0, age1) * star.birth_mass / cgs::SOLAR_MASS
    }
}

/// Registry builder: `EAGLEFeedback:` and `SPH:H_mass_fraction`.
pub fn build(ctx: &ModelContext) -> Result<Box<dyn Feedback>, ConfigError> {
    let p: EagleFeedbackParams = ctx.config.section("EAGLEFeedback")?.unwrap_or_default();
    p.validate()?;
    Ok(Box::new(EagleThermalFeedback::new(p, ctx.config.sph.h_mass_fraction)))
}

#[cfg(feature = "subgrid-eagle")]
spmhd_core::inventory::submit! {
    spmhd_core::registry::Registration {
        axis: spmhd_core::registry::Axis::Feedback,
        name: "eagle-thermal",
        feature: "subgrid-eagle",
        krate: "spmhd-subgrid",
        summary: "EAGLE stochastic thermal SNII feedback (ΔT heating, f_E(Z, n_birth)), SNIa energy, AGB/SNIa/SNII mass and metal return",
        section: Some("EAGLEFeedback"),
        factory: spmhd_core::registry::Factory::Feedback(build),
    }
}

#[cfg(test)]
mod tests;
