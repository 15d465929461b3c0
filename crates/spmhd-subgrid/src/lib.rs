//! spmhd-subgrid: cooling, entropy floor, star formation and feedback models.
//!
//! Each model registers itself with `inventory` under its cargo feature; the run selects it
//! by name (`Schemes:cooling`, `Schemes:entropy_floor`, `Schemes:star_formation`,
//! `Schemes:feedback`). The EAGLE-like models of issue 6 (see `README.md` of this crate):
//! [`cooling::eagle`] (feature `cooling-eagle`), [`entropy_floor`], [`star_formation::eagle`]
//! and [`feedback::eagle_thermal`] (feature `subgrid-eagle`).

pub mod cooling;
pub mod entropy_floor;
pub mod feedback;
pub mod none;
pub mod star_formation;

#[cfg(test)]
pub(crate) mod test_support;

/// With the features on, every EAGLE model is registered under its catalogue name and builds
/// from a config (`cargo test -p spmhd-subgrid --features cooling-eagle,subgrid-eagle`).
#[cfg(all(test, feature = "cooling-eagle", feature = "subgrid-eagle"))]
mod registration_tests {
    use spmhd_core::config::ModelContext;
    use spmhd_core::registry::{lookup, Axis, Factory};

    #[test]
    fn eagle_models_are_registered_and_build() {
        let cfg = crate::test_support::config_with(
            "EAGLEEntropyFloor: { Jeans_temperature_norm_K: 8000 }\nEAGLEStarFormation: { KS_exponent: 1.4 }\nEAGLEFeedback: { SNII_delta_T_K: 3.16228e7 }",
        );
        let ctx = ModelContext { config: &cfg };
        for (axis, name, section) in [
            (Axis::Cooling, "eagle", "EAGLECooling"),
            (Axis::EntropyFloor, "eagle", "EAGLEEntropyFloor"),
            (Axis::StarFormation, "eagle", "EAGLEStarFormation"),
            (Axis::Feedback, "eagle-thermal", "EAGLEFeedback"),
        ] {
            let r = lookup(axis, name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(r.section, Some(section));
            assert!(spmhd_core::registry::model_sections().contains(&section));
            match r.factory {
                Factory::EntropyFloor(b) => assert_eq!(b(&ctx).unwrap().name(), "eagle"),
                Factory::StarFormation(b) => assert_eq!(b(&ctx).unwrap().name(), "eagle"),
                Factory::Feedback(b) => assert_eq!(b(&ctx).unwrap().name(), "eagle-thermal"),
                Factory::Cooling(_) => {} // built in cooling::eagle::tests (needs the tables)
                Factory::Static => panic!("{name} is not a factory"),
            }
        }
        // With the registrations linked, the sections pass the config's unknown-section check.
        let yaml = "
MetaData: { run_name: t }
TimeIntegration: { time_begin: 0, time_end: 1, dt_min: 1e-9, dt_max: 1e-2 }
Snapshots: { basename: snap, delta_time: 0.1 }
Statistics: { delta_time: 0.01 }
SPH: { resolution_eta: 1.2348, CFL_condition: 0.1 }
InitialConditions: { problem: sod }
Schemes: { cooling: eagle, entropy_floor: eagle, star_formation: eagle, feedback: eagle-thermal }
EAGLECooling: { H_reion_z: 11.5 }
EAGLEEntropyFloor: { Cool_gamma_effective: 1.0 }
EAGLEStarFormation: { SF_model: PressureLaw }
EAGLEFeedback: { SNII_wind_delay_Gyr: 0.03 }
";
        spmhd_core::config::Config::from_yaml(yaml, "t.yml", &[]).unwrap();
    }
}
