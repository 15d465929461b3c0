# Brio & Wu (1988) shock tube on the thin tube (4 sparse cells across), with the parameters of
# `spmhd validate brio-wu` (quintic spline, eta 1.3663, CFL 0.075, no Balsara limiter, the
# conduction floor alpha_D >= 0.5 of session 20, SWIFT's MHD section) and a snapshot every 0.01:
# docs/validation.md, Brio-Wu, sessions 18-20. The session-18 and -19 runs predate the floor:
# add -P SPH:diffusion_alpha=0 -P SPH:diffusion_alpha_min=0 to repeat them.
#   spmhd run configs/brio-wu-thin.yml -o bw        (res 256: 29,376 particles, ~90 s on 2 threads)
#   python3 tools/bw_entropy.py bw 256              (entropy of the slow-shock gas per snapshot)
#   python3 tools/tensile_impulse.py bw/snaps/bw_0010.hdf5
# Each snapshot at time t is the res 256 t / 0.1 run at t = 0.1 (the problem is self-similar).
MetaData: { run_name: brio-wu-thin }
InternalUnitSystem: { UnitMass_in_cgs: 1, UnitLength_in_cgs: 1, UnitVelocity_in_cgs: 1, UnitCurrent_in_cgs: 1, UnitTemp_in_cgs: 1 }
TimeIntegration: { time_begin: 0, time_end: 0.1, dt_min: 1e-12, dt_max: 1e-2 }
Snapshots: { basename: bw, delta_time: 0.01, subdir: snaps }
Statistics: { delta_time: 0.001 }
SPH: { resolution_eta: 1.3663, CFL_condition: 0.075, adiabatic_index: 2, balsara_limiter: false, diffusion_alpha: 0.5, diffusion_alpha_min: 0.5 }
InitialConditions: { problem: brio-wu, resolution: 256, tube_width: 4 }
PhysicalConstants: { mu_0: 1.0 }
MHD: { monopole_subtraction: 1.0, artificial_diffusion: 1.0, hyperbolic_dedner: 1.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0 }
Schemes: { kernel: quintic-spline, mhd: direct-induction, divergence_operator: anti-symmetric, cleaning: dedner, resistivity: hopkins2016 }
