//! Run-time scheme selection, resolved once per run into a monomorphised call.
//!
//! The `Schemes:` names are checked against the registry (so a name whose cargo feature is not
//! compiled in gets an error naming that feature), then mapped onto concrete types and handed
//! to a [`SchemeVisitor`], whose generic `visit::<K, M>` is instantiated for each kernel ×
//! MHD-variant combination: the hot loops never see a `dyn` call.

use spmhd_core::config::Config;
use spmhd_core::error::ConfigError;
use spmhd_core::kernel::{Kernel, KernelChoice};
use spmhd_core::registry::{lookup, Axis};
use spmhd_physics::mhd::{MhdScheme, NoMhd};

/// Something generic over the kernel and the MHD scheme (a run, a validation, a benchmark).
pub trait SchemeVisitor {
    type Out;
    fn visit<K: Kernel, M: MhdScheme>(self, scheme: M) -> Self::Out;
}

/// Names of the selected implementations, checked against the registry.
#[derive(Clone, Debug)]
pub struct Selection {
    pub kernel: KernelChoice,
    pub mhd: String,
    pub divergence_operator: String,
    pub cleaning: String,
    pub resistivity: String,
}

/// Validates every `Schemes:` entry against the registry.
pub fn select(cfg: &Config) -> Result<Selection, ConfigError> {
    crate::registry()?;
    let s = &cfg.schemes;
    lookup(Axis::Kernel, &s.kernel)?;
    let kernel = KernelChoice::from_name(&s.kernel).ok_or_else(|| ConfigError::Invalid { key: "Schemes:kernel".into(), reason: format!("`{}` has no kernel type", s.kernel) })?;
    lookup(Axis::Hydro, &s.hydro)?;
    lookup(Axis::MhdScheme, &s.mhd)?;
    // The vector-potential scheme reads the same three names (reported ∇·B, gauge driving,
    // resistivity on A) and checks them itself (`VectorPotential::new`), so that it does not
    // depend on the direct-induction registrations.
    if s.mhd != "none" && s.mhd != "vector-potential" {
        lookup(Axis::DivergenceOperator, &s.divergence_operator)?;
        lookup(Axis::CleaningScheme, &s.cleaning)?;
        lookup(Axis::Resistivity, &s.resistivity)?;
    }
    lookup(Axis::Gravity, &s.gravity)?;
    lookup(Axis::Cooling, &s.cooling)?;
    lookup(Axis::EntropyFloor, &s.entropy_floor)?;
    lookup(Axis::StarFormation, &s.star_formation)?;
    lookup(Axis::Feedback, &s.feedback)?;
    Ok(Selection {
        kernel,
        mhd: s.mhd.clone(),
        divergence_operator: s.divergence_operator.clone(),
        cleaning: s.cleaning.clone(),
        resistivity: s.resistivity.clone(),
    })
}

/// Resolves the selection and calls `v.visit::<K, M>(scheme)`.
pub fn dispatch<V: SchemeVisitor>(cfg: &Config, sel: &Selection, v: V) -> Result<V::Out, ConfigError> {
    spmhd_core::with_kernel!(sel.kernel, K => dispatch_mhd::<K, V>(cfg, sel, v))
}

fn dispatch_mhd<K: Kernel, V: SchemeVisitor>(cfg: &Config, sel: &Selection, v: V) -> Result<V::Out, ConfigError> {
    match sel.mhd.as_str() {
        "none" => Ok(v.visit::<K, NoMhd>(NoMhd)),
        #[cfg(feature = "mhd-direct-induction")]
        "direct-induction" => direct_induction::dispatch::<K, V>(cfg, sel, v),
        #[cfg(feature = "mhd-vector-potential")]
        "vector-potential" => vector_potential::dispatch::<K, V>(cfg, sel, v),
        other => Err(lookup(Axis::MhdScheme, other).err().unwrap_or(ConfigError::Invalid {
            key: "Schemes:mhd".into(),
            reason: format!("`{other}` is registered but this binary has no driver for it"),
        })),
    }
}

#[cfg(feature = "mhd-direct-induction")]
mod direct_induction {
    use super::*;
    use spmhd_physics::mhd::{AntiSymmetric, Dedner, DirectInduction, Hopkins2016, NoCleaning, NoResistivity, Price2018, Symmetric};

    pub fn dispatch<K: Kernel, V: SchemeVisitor>(cfg: &Config, sel: &Selection, v: V) -> Result<V::Out, ConfigError> {
        let p = cfg.mhd.clone().ok_or_else(|| ConfigError::Missing { key: "MHD".into(), example: "MHD: { monopole_subtraction: 1.0, ... }".into() })?;
        macro_rules! go {
            ($d:ty, $c:ty, $r:ty) => {
                Ok(v.visit::<K, DirectInduction<$d, $c, $r>>(DirectInduction::<$d, $c, $r>::new::<K>(&p)))
            };
        }
        macro_rules! res {
            ($d:ty, $c:ty) => {
                match sel.resistivity.as_str() {
                    "none" => go!($d, $c, NoResistivity),
                    "price2018" => go!($d, $c, Price2018),
                    _ => go!($d, $c, Hopkins2016),
                }
            };
        }
        macro_rules! clean {
            ($d:ty) => {
                match sel.cleaning.as_str() {
                    "none" => res!($d, NoCleaning),
                    _ => res!($d, Dedner),
                }
            };
        }
        match sel.divergence_operator.as_str() {
            "anti-symmetric" => clean!(AntiSymmetric),
            _ => clean!(Symmetric),
        }
    }
}

/// One monomorphised vector-potential type per kernel: the operator, gauge and resistivity
/// choices are run-time fields (`spmhd_physics::mhd::VectorPotential`).
#[cfg(feature = "mhd-vector-potential")]
mod vector_potential {
    use super::*;
    use spmhd_physics::mhd::VectorPotential;

    pub fn dispatch<K: Kernel, V: SchemeVisitor>(cfg: &Config, sel: &Selection, v: V) -> Result<V::Out, ConfigError> {
        let p = cfg.mhd.clone().ok_or_else(|| ConfigError::Missing { key: "MHD".into(), example: "MHD: { monopole_subtraction: 1.0, ... }".into() })?;
        let mut s = VectorPotential::new::<K>(&p, &sel.divergence_operator, &sel.cleaning, &sel.resistivity).map_err(|reason| ConfigError::Invalid { key: "Schemes".into(), reason })?;
        if let Some(k) = beltrami_wavenumber(cfg) {
            s = s.with_beltrami_k(k);
        }
        Ok(v.visit::<K, VectorPotential>(s))
    }

    /// k of the built-in cosmological box's Beltrami field (thesis eq. 3.1, λ = L/10) in
    /// internal units, so that the initial A = B/k (thesis §3: "the same initial field,
    /// corrected by a prefactor"). Other scenes and IC files supply A themselves.
    fn beltrami_wavenumber(cfg: &Config) -> Option<f64> {
        if cfg.ics.file_name.is_some() || cfg.ics.problem.as_deref() != Some("cosmo-box") {
            return None;
        }
        let cb = cfg.cosmo_box.clone().unwrap_or_default();
        (cb.field == "beltrami").then(|| spmhd_physics::ics::cosmo::beltrami_wavenumber(cb.box_size * spmhd_core::units::cgs::MEGAPARSEC / cfg.units.length))
    }
}
