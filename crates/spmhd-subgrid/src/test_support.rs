//! Helpers shared by the unit tests.

/// A minimal valid run configuration.
pub(crate) fn base_config() -> spmhd_core::config::Config {
    let yaml = "
MetaData: { run_name: t }
TimeIntegration: { time_begin: 0, time_end: 1, dt_min: 1e-9, dt_max: 1e-2 }
Snapshots: { basename: snap, delta_time: 0.1 }
Statistics: { delta_time: 0.01 }
SPH: { resolution_eta: 1.2348, CFL_condition: 0.1, minimal_temperature: 100.0 }
InitialConditions: { problem: sod }
";
    spmhd_core::config::Config::from_yaml(yaml, "t.yml", &[]).unwrap()
}

/// A config with extra model sections (merged into the figment directly, so the tests do not
/// depend on the registrations being compiled in, i.e. on the cargo features).
pub(crate) fn config_with(section_yaml: &str) -> spmhd_core::config::Config {
    let mut cfg = base_config();
    let extra = spmhd_core::config::parse_yaml(section_yaml, "t.yml").unwrap();
    let fig = cfg.figment.take().unwrap().merge(figment::providers::Serialized::defaults(extra));
    cfg.figment = Some(fig);
    cfg
}
