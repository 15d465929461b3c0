# Orszag-Tang vortex on a relaxed glass (`lattice: glass`) at 69,696 particles, with the
# parameters of `spmhd validate orszag-tang` (quintic spline, eta 1.3663, CFL 0.1, SWIFT's MHD
# section), to t = 1 with snapshots at t = 0.5 (the GIZMO-MFM cut) and t = 1 and statistics every
# 0.01: docs/validation.md, Orszag-Tang, session 19.
#   spmhd run configs/orszag-tang-glass.yml -t 2 -o otg      (588 s on 1 thread: 994 steps)
#   python3 tools/ot_cut.py otg/orszag_tang_0001.hdf5      (L1 of rho, Bx, By at y = 0.3125)
# The energy change and the mean R0 history are columns Etot and MeanR0 of otg/statistics.txt.
# -P SPH:resolution_eta=1.2 trades a lower rho-cut error for a larger R0 and energy error.
MetaData: { run_name: orszag-tang-glass }
InternalUnitSystem: { UnitMass_in_cgs: 1, UnitLength_in_cgs: 1, UnitVelocity_in_cgs: 1, UnitCurrent_in_cgs: 1, UnitTemp_in_cgs: 1 }
TimeIntegration: { time_begin: 0, time_end: 1.0, dt_min: 1e-12, dt_max: 1e-2 }
Snapshots: { basename: orszag_tang, time_first: 0.0, delta_time: 0.5 }
Statistics: { delta_time: 0.01 }
SPH: { resolution_eta: 1.3663, CFL_condition: 0.1, adiabatic_index: 1.6666666667 }
InitialConditions: { problem: orszag-tang, resolution: 66, periodic: 1, lattice: glass }
PhysicalConstants: { mu_0: 1.0 }
MHD: { monopole_subtraction: 1.0, artificial_diffusion: 1.0, hyperbolic_dedner: 1.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0 }
Schemes: { kernel: quintic-spline, mhd: direct-induction, divergence_operator: anti-symmetric, cleaning: dedner, resistivity: hopkins2016 }
