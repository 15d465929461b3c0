//! Every implementation compiled into this build is registered (the inventory
//! linker-drops-unreferenced-crate pitfall cannot bite), and the third-party example crate's
//! model is selectable by name from a config.

use spmhd_core::registry::{lookup, Axis, CATALOGUE};

// The example crate is a dev-dependency: naming it keeps its registration linked.
use constant_lambda_cooling as _;

#[test]
fn every_compiled_in_model_is_registered() {
    let reg = spmhd::registry().expect("no duplicate registrations");
    let mut checked = 0;
    for (axis, name, feature) in CATALOGUE {
        if spmhd::feature_enabled(feature) {
            assert!(reg.contains_key(&(*axis, *name)), "{:?} `{name}` (feature {feature}) is compiled in but not registered", axis);
            checked += 1;
        }
    }
    assert!(checked >= 10, "only {checked} catalogue entries enabled");
}

#[test]
fn missing_feature_is_named_in_the_error() {
    // Every catalogue entry whose feature this build leaves out must fail with the feature's
    // name (`cargo test --no-default-features --features …` builds exercise this path).
    let mut missing = 0;
    for (axis, name, feature) in CATALOGUE {
        if !spmhd::feature_enabled(feature) {
            let e = lookup(*axis, name).unwrap_err().to_string();
            assert!(e.contains(&format!("--features {feature}")) && e.contains(axis.config_key()), "{e}");
            missing += 1;
        }
    }
    // The default build compiles everything in: check the message itself.
    if missing == 0 {
        let e = spmhd_core::error::ConfigError::NotCompiledIn { key: "Schemes:cooling".into(), name: "eagle".into(), feature: "cooling-eagle".into() }.to_string();
        assert!(e.contains("--features cooling-eagle") && e.contains("Schemes:cooling"), "{e}");
    }
    let e = lookup(Axis::Cooling, "constant-lambd").unwrap_err().to_string();
    assert!(e.contains("did you mean `constant-lambda`"), "{e}");
}

#[test]
fn third_party_model_selected_by_config() {
    let yaml = "
MetaData: { run_name: t }
TimeIntegration: { time_begin: 0, time_end: 1, dt_min: 1e-9, dt_max: 1e-2 }
Snapshots: { basename: snap, delta_time: 0.1 }
Statistics: { delta_time: 0.01 }
SPH: { resolution_eta: 1.2348, CFL_condition: 0.1 }
InitialConditions: { problem: sod }
Schemes: { cooling: constant-lambda }
ConstantLambdaCooling: { lambda_cgs: 1.0e-23, minimal_temperature: 100.0 }
";
    let cfg = spmhd_core::config::Config::from_yaml(yaml, "t.yml", &[]).unwrap();
    let reg = lookup(Axis::Cooling, &cfg.schemes.cooling).unwrap();
    let spmhd_core::registry::Factory::Cooling(build) = reg.factory else { panic!("not a cooling factory") };
    let model = build(&spmhd_core::config::ModelContext { config: &cfg }).unwrap();
    assert_eq!(model.name(), "constant-lambda");
    // n_H = X ρ/m_H with ρ = 1e-24 g/cm³, X = 0.75: du/dt = −Λ n_H²/ρ.
    let s = spmhd_core::traits::GasState { rho: 1e-24, u: 1e13, metallicity: 0.0, x_h: 0.75, redshift: 0.0, ..Default::default() };
    let n_h = 0.75 * 1e-24 / spmhd_core::units::cgs::HYDROGEN_MASS;
    let want = -1e-23 * n_h * n_h / 1e-24;
    assert!((model.du_dt(&s) / want - 1.0).abs() < 1e-12);
    // A typo in the model's own section is caught with the model's key names.
    let bad = yaml.replace("lambda_cgs", "lamda_cgs");
    let cfg = spmhd_core::config::Config::from_yaml(&bad, "t.yml", &[]).unwrap();
    let e = build(&spmhd_core::config::ModelContext { config: &cfg }).err().unwrap().to_string();
    assert!(e.contains("ConstantLambdaCooling:lamda_cgs") && e.contains("lambda_cgs"), "{e}");
}

/// `Schemes: { mhd: vector-potential }` resolves to the vector-potential type (one config key),
/// with the operator, gauge and resistivity names checked by the scheme.
#[test]
fn vector_potential_is_selected_by_one_config_key() {
    use spmhd::dispatch::{dispatch, select, SchemeVisitor};
    struct Name;
    impl SchemeVisitor for Name {
        type Out = &'static str;
        fn visit<K: spmhd_core::kernel::Kernel, M: spmhd_physics::mhd::MhdScheme>(self, _: M) -> &'static str {
            M::NAME
        }
    }
    let yaml = |schemes: &str| {
        format!(
            "
MetaData: {{ run_name: t }}
TimeIntegration: {{ time_begin: 0, time_end: 1, dt_min: 1e-9, dt_max: 1e-2 }}
Snapshots: {{ basename: snap, delta_time: 0.1 }}
Statistics: {{ delta_time: 0.01 }}
SPH: {{ resolution_eta: 1.2348, CFL_condition: 0.1 }}
InitialConditions: {{ problem: orszag-tang }}
MHD: {{ monopole_subtraction: 1.0, artificial_diffusion: 1.0, hyperbolic_dedner: 1.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0 }}
Schemes: {schemes}
"
        )
    };
    let cfg = spmhd_core::config::Config::from_yaml(&yaml("{ mhd: vector-potential }"), "t.yml", &[]).unwrap();
    let sel = select(&cfg).unwrap();
    assert_eq!(dispatch(&cfg, &sel, Name).unwrap(), "vector-potential");
    let cfg = spmhd_core::config::Config::from_yaml(&yaml("{ mhd: vector-potential, resistivity: ohm }"), "t.yml", &[]).unwrap();
    let sel = select(&cfg).unwrap();
    let e = dispatch(&cfg, &sel, Name).err().unwrap().to_string();
    assert!(e.contains("hopkins2016"), "{e}");
    let cfg = spmhd_core::config::Config::from_yaml(&yaml("{ mhd: direct-induction }"), "t.yml", &[]).unwrap();
    assert_eq!(dispatch(&cfg, &select(&cfg).unwrap(), Name).unwrap(), "direct-induction");
}
