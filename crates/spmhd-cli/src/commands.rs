//! Implementations of the `spmhd` subcommands.

use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use spmhd::spmhd_core::config::Config;
use spmhd::spmhd_core::registry::{Axis, CATALOGUE};
use spmhd::spmhd_core::units::UnitSystem;
use spmhd::spmhd_core::Vec3;
use std::path::PathBuf;

type Res = Result<(), Box<dyn std::error::Error>>;

pub fn run(config: &str, params: &[String], resume: bool, output: &str, quiet: bool) -> Res {
    let cfg = Config::load(config, params)?;
    let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(1000) };
    bar.set_style(ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} t = {msg} (ETA {eta})").unwrap());
    // The run's time-line coordinate: t, or ln a in a cosmological run.
    let cosmological = cfg.cosmology.is_some();
    let t_begin = cfg.cosmology.map(|c| c.a_begin.ln()).unwrap_or(cfg.time.time_begin);
    let mut progress = |r: &spmhd::spmhd_physics::engine::StepReport, t_end: f64| {
        let frac = ((r.time - t_begin) / (t_end - t_begin)).clamp(0.0, 1.0);
        bar.set_position((frac * 1000.0) as u64);
        if cosmological {
            bar.set_message(format!("z = {:.3}, step {}, {} active", 1.0 / r.time.exp() - 1.0, r.step, r.active));
        } else {
            bar.set_message(format!("{:.4e}, step {}, {} active", r.time, r.step, r.active));
        }
    };
    tracing::info!("run `{}`: config {config}, output in {output}", cfg.meta.run_name);
    let summary = spmhd::run::run(&cfg, spmhd::run::RunOptions { output_dir: PathBuf::from(output), resume, progress: Some(&mut progress) })?;
    bar.finish_and_clear();
    let threads = rayon::current_num_threads();
    let cpu_us = summary.wall_seconds * threads as f64 * 1e6 / summary.particle_updates.max(1) as f64;
    println!(
        "{}: {} gas particles, {} steps, {} = {:.6}, wall {:.2} s on {} threads, {:.3e} particle-updates/s, {:.2} CPU µs per particle-update",
        if summary.stopped_for_restart { "stopped for restart" } else { "finished" },
        summary.n_gas,
        summary.steps,
        if cosmological { "ln a" } else { "t" },
        summary.final_time,
        summary.wall_seconds,
        threads,
        summary.particle_updates as f64 / summary.wall_seconds.max(1e-9),
        cpu_us
    );
    if !summary.phase_timers.is_empty() {
        println!("time per phase: {}", summary.phase_timers);
    }
    if cosmological {
        // Comoving kinetic + thermal energy is not a conserved quantity of an expanding box
        // (the Layzer–Irvine equation is not evaluated yet), so no "energy change" is printed.
        println!("z = {:.3} reached; limiter wake-ups {}", 1.0 / summary.final_time.exp() - 1.0, summary.wakeups);
    } else if summary.first.e_tot != 0.0 {
        println!("energy: E_tot {:.6e} -> {:.6e} (relative change {:.2e}); limiter wake-ups {}", summary.first.e_tot, summary.last.e_tot, (summary.last.e_tot - summary.first.e_tot) / summary.first.e_tot, summary.wakeups);
    }
    for s in &summary.snapshots {
        println!("snapshot {}", s.display());
    }
    println!("statistics {}", summary.statistics_file.display());
    if let Some(r) = summary.restart_file {
        println!("restart {}", r.display());
    }
    Ok(())
}

pub fn check_config(config: &str, params: &[String]) -> Res {
    let cfg = Config::load(config, params)?;
    let sel = spmhd::dispatch::select(&cfg)?;
    if cfg.ics.problem.is_none() {
        let f = cfg.ics.file_name.clone().unwrap_or_default();
        if !std::path::Path::new(&f).exists() {
            return Err(format!("InitialConditions:file_name: `{f}` does not exist").into());
        }
    }
    let scene = spmhd::run::build_scene(&cfg)?;
    spmhd::run::check_scene(&scene)?;
    println!(
        "{config}: OK — kernel {}, hydro {}, mhd {}{}; {} gas particles; t = {} .. {}",
        sel.kernel.name(),
        cfg.schemes.hydro,
        sel.mhd,
        if sel.mhd != "none" { format!(" ({}, {}, {})", sel.divergence_operator, sel.cleaning, sel.resistivity) } else { String::new() },
        scene.particles.gas.len(),
        cfg.time.time_begin,
        cfg.time.time_end
    );
    Ok(())
}

pub fn features() -> Res {
    let reg = spmhd::registry()?;
    for axis in Axis::ALL {
        println!("{} ({}):", axis.trait_name(), axis.config_key());
        for ((a, name), r) in &reg {
            if *a == axis {
                println!("  {:<18} feature {:<32} crate {:<26} {}", name, r.feature, r.krate, r.summary);
            }
        }
        for (a, name, feature) in CATALOGUE {
            if *a == axis && !reg.contains_key(&(*a, *name)) {
                println!("  {:<18} NOT COMPILED IN — enable with `--features {feature}`", name);
            }
        }
    }
    Ok(())
}

#[derive(Subcommand)]
pub enum IcKind {
    /// Simple cubic lattice.
    Lattice(IcArgs),
    /// Body-centred cubic lattice.
    Bcc(IcArgs),
    /// Relaxed glass.
    Glass(IcArgs),
    /// Cosmological box: gas + dark matter displaced from an Eisenstein & Hu spectrum
    /// (Zel'dovich or 2LPT) at z_start, with a Beltrami/constant seed field. Writes SWIFT IC
    /// conventions in SWIFT's cosmological units (Mpc, 1e10 Msun, km/s): comoving positions,
    /// peculiar velocities, physical internal energies and magnetic fields at a_start.
    Cosmo(CosmoIcArgs),
}

#[derive(Args)]
pub struct CosmoIcArgs {
    /// Comoving box side in Mpc (not Mpc/h).
    #[arg(long, default_value_t = 50.0)]
    pub box_size: f64,
    /// Particles per side of each species (N^3 gas + N^3 dark matter).
    #[arg(long, short = 'n', default_value_t = 32)]
    pub n: usize,
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    #[arg(long, default_value_t = 63.0)]
    pub z_start: f64,
    /// Seed field: beltrami (thesis eq. 3.1, lambda = L/10), constant (B0 x_hat) or none.
    #[arg(long, default_value = "beltrami")]
    pub field: String,
    /// Comoving field amplitude a^2 B_phys in microgauss.
    #[arg(long, default_value_t = 1e-6)]
    pub b0: f64,
    /// Second-order Lagrangian perturbation theory displacements and velocities.
    #[arg(long = "2lpt")]
    pub second_order: bool,
    /// Initial gas temperature in K (default: T_CMB (1+z)^2/(1+150), 74 K at z = 63).
    #[arg(long)]
    pub temperature: Option<f64>,
    #[arg(long, default_value_t = 0.807)]
    pub sigma_8: f64,
    #[arg(long, default_value_t = 0.967)]
    pub n_s: f64,
    /// Use the no-wiggle Eisenstein & Hu transfer function.
    #[arg(long)]
    pub no_wiggles: bool,
    /// Put the gas on a relaxed glass instead of the half-cell-offset grid.
    #[arg(long)]
    pub glass: bool,
    /// Output IC file.
    #[arg(long, short = 'o', default_value = "ics_cosmo.hdf5")]
    pub output: String,
}

pub fn ic_cosmo(a: &CosmoIcArgs) -> Res {
    use spmhd::spmhd_physics::ics::cosmo::{cosmo_box_with_info, to_ic_convention, CosmoBoxParams, FieldKind, GasLayout};
    use spmhd::spmhd_physics::ics::TransferKind;
    let field: FieldKind = a.field.parse()?;
    let p = CosmoBoxParams {
        box_size_mpc: a.box_size,
        n: a.n,
        seed: a.seed,
        z_start: a.z_start,
        sigma_8: a.sigma_8,
        n_s: a.n_s,
        transfer: if a.no_wiggles { TransferKind::NoWiggles } else { TransferKind::Wiggles },
        second_order: a.second_order,
        field,
        b0_microgauss: a.b0,
        temperature: a.temperature,
        gas_layout: if a.glass { GasLayout::Glass } else { GasLayout::OffsetGrid },
        ..Default::default()
    };
    let (scene, info) = cosmo_box_with_info(&p)?;
    let (particles, b) = to_ic_convention(&scene, info.a_start);
    let l = info.box_size;
    spmhd::spmhd_io::ics::write_ics(std::path::Path::new(&a.output), &particles, [l, l, l], &p.units, b.as_deref())?;
    println!(
        "wrote {} (2 x {}^3 particles, L = {} cMpc, z = {}, a = {:.6}; D = {:.5e}, f = {:.5}, sigma_8 = {:.4}; m_gas = {:.4e}, m_dm = {:.4e} x 1e10 Msun; rms/max displacement {:.3}/{:.3} of the spacing; T = {:.1} K (mu {:.4}); field {:?}, B0 = {:e} comoving uG)",
        a.output, a.n, a.box_size, a.z_start, info.a_start, info.growth_factor, info.growth_rate, info.sigma_8, info.mass_gas, info.mass_dm, info.rms_displacement, info.max_displacement, info.temperature, info.mu, field, a.b0
    );
    println!("run it with Cosmology:a_begin = {:.10} (the file has no Header/Redshift)", info.a_start);
    Ok(())
}

#[derive(Args)]
pub struct IcArgs {
    /// Particles (cubic/glass) or lattice cells (BCC) along x.
    #[arg(long, short = 'n', default_value_t = 32)]
    pub n: usize,
    /// Box side lengths (internal units).
    #[arg(long, value_delimiter = ',', default_value = "1,1,1")]
    pub box_size: Vec<f64>,
    /// Uniform density and specific internal energy.
    #[arg(long, default_value_t = 1.0)]
    pub density: f64,
    #[arg(long, default_value_t = 1.0)]
    pub internal_energy: f64,
    /// Uniform magnetic field B (writes MagneticFluxDensities).
    #[arg(long, value_delimiter = ',')]
    pub b: Option<Vec<f64>>,
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Output IC file.
    #[arg(long, short = 'o', default_value = "ics.hdf5")]
    pub output: String,
}

pub fn ic(kind: IcKind) -> Res {
    use spmhd::spmhd_physics::ics;
    let (name, a) = match &kind {
        IcKind::Lattice(a) => ("cubic lattice", a),
        IcKind::Bcc(a) => ("BCC lattice", a),
        IcKind::Glass(a) => ("glass", a),
        IcKind::Cosmo(c) => return ic_cosmo(c),
    };
    if a.box_size.len() != 3 || a.box_size.iter().any(|&l| !(l > 0.0)) {
        return Err("--box-size needs three positive lengths, e.g. --box-size 1,1,1".into());
    }
    let size = Vec3::new(a.box_size[0], a.box_size[1], a.box_size[2]);
    let x = match &kind {
        IcKind::Lattice(a) => ics::cubic_lattice(a.n, size),
        IcKind::Bcc(a) => ics::bcc_lattice(a.n, size),
        IcKind::Cosmo(_) => unreachable!(),
        IcKind::Glass(a) => {
            let g = ics::glass(a.n, size, a.seed);
            eprintln!("glass: density scatter {:.3e} after {} iterations (initial {:.3e})", g.density_scatter, g.iterations, g.initial_scatter);
            g.positions
        }
    };
    let n = x.len();
    let vol = size.x * size.y * size.z;
    let m = a.density * vol / n as f64;
    let mut gas = spmhd::spmhd_core::particles::Gas::new(n, false);
    for i in 0..n {
        gas.x[i] = x[i];
        gas.mass[i] = m;
        gas.u[i] = a.internal_energy;
        gas.h[i] = 1.2348 * (vol / n as f64).cbrt();
    }
    let p = spmhd::spmhd_core::particles::Particles { gas, ..Default::default() };
    let b: Option<Vec<[f64; 3]>> = match &a.b {
        Some(b) if b.len() == 3 => Some(vec![[b[0], b[1], b[2]]; n]),
        Some(_) => return Err("--b needs three components, e.g. --b 0,0,1e-3".into()),
        None => None,
    };
    spmhd::spmhd_io::ics::write_ics(std::path::Path::new(&a.output), &p, [size.x, size.y, size.z], &UnitSystem::cgs(), b.as_deref())?;
    println!("wrote {} ({name}, {n} particles, box {:?})", a.output, a.box_size);
    Ok(())
}

#[derive(Args)]
pub struct ValidateArgs {
    /// Problem name (see --list).
    pub problem: Option<String>,
    /// Comma-separated resolutions (particles per unit length).
    #[arg(long, value_delimiter = ',')]
    pub resolutions: Vec<usize>,
    /// Run one small rung only (seconds; for CI).
    #[arg(long)]
    pub quick: bool,
    /// List the problems.
    #[arg(long)]
    pub list: bool,
    /// Output directory for CSV, JSON and PNG.
    #[arg(long, short = 'o', default_value = "validation")]
    pub output: String,
    /// Scheme overrides `Section:key=value` applied to the problem's default parameters.
    #[arg(long = "param", short = 'P')]
    pub params: Vec<String>,
}

pub fn validate(a: ValidateArgs) -> Res {
    if a.list || a.problem.is_none() {
        for (name, desc) in spmhd::validate::list() {
            println!("{name:<18} {desc}");
        }
        return Ok(());
    }
    let req = spmhd::validate::Request {
        problem: a.problem.unwrap(),
        resolutions: a.resolutions,
        quick: a.quick,
        output: PathBuf::from(a.output),
        params: a.params,
    };
    let report = spmhd::validate::run(&req)?;
    print!("{}", report.text);
    Ok(())
}

#[derive(Args)]
pub struct BenchArgs {
    /// Particles along a side of the glass.
    #[arg(long, short = 'n', default_value_t = 64)]
    pub n: usize,
    /// Repetitions of each loop.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Thread counts to measure.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Kernel.
    #[arg(long, default_value = "cubic-spline")]
    pub kernel: String,
    /// Include the MHD loops (direct induction).
    #[arg(long)]
    pub mhd: bool,
}

pub fn bench(a: BenchArgs) -> Res {
    let out = spmhd::bench::run(&spmhd::bench::BenchRequest { n_side: a.n, repeat: a.repeat, threads: a.threads, kernel: a.kernel, mhd: a.mhd })?;
    print!("{out}");
    Ok(())
}
