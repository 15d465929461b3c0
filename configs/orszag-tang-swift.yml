# Orszag-Tang vortex with SWIFT's set-up (its OrszagTangVortex example: a relaxed glass,
# quartic spline at eta 1.2, CFL 0.075) at SWIFT's N (res 66: 69,696 glass particles against
# SWIFT's 70,304), to t = 1, with over-cleaning: MHD:hyperbolic_dedner 4 (cleaning waves at
# sqrt(4) = 2 c_h) and MHD:artificial_diffusion 0.75. This configuration meets SWIFT's
# Orszag-Tang error figures of issue 3 in one run (docs/validation.md, Orszag-Tang, session 21):
# the GIZMO-MFM cut at t = 0.5 and the time-mean R0 to t = 1; its energy drift at t = 1 is
# SWIFT's within the round-off scatter of this chaotic flow. On 2 threads it costs 12.8 CPU us per
# particle-update (SWIFT: 13.7; docs/performance.md, session 23).
#   spmhd run configs/orszag-tang-swift.yml -t 2 -o ots     (~7 min on 2 threads: 1,598 steps)
#   python3 tools/ot_cut.py ots/orszag_tang_0001.hdf5     (L1 of rho, Bx, By at y = 0.3125)
# The energy change and the mean R0 history are columns Etot and MeanR0 of ots/statistics.txt.
# The cleaning-wave Courant number is sqrt(hyperbolic_dedner) * CFL = 0.15 here; keep it below
# ~0.3 when raising either.
MetaData: { run_name: orszag-tang-swift }
InternalUnitSystem: { UnitMass_in_cgs: 1, UnitLength_in_cgs: 1, UnitVelocity_in_cgs: 1, UnitCurrent_in_cgs: 1, UnitTemp_in_cgs: 1 }
TimeIntegration: { time_begin: 0, time_end: 1.0, dt_min: 1e-12, dt_max: 1e-2 }
Snapshots: { basename: orszag_tang, time_first: 0.0, delta_time: 0.5 }
Statistics: { delta_time: 0.01 }
SPH: { resolution_eta: 1.2, CFL_condition: 0.075, adiabatic_index: 1.6666666667 }
InitialConditions: { problem: orszag-tang, resolution: 66, periodic: 1, lattice: glass }
PhysicalConstants: { mu_0: 1.0 }
MHD: { monopole_subtraction: 1.0, artificial_diffusion: 0.75, hyperbolic_dedner: 4.0, hyperbolic_dedner_divv: 0.5, parabolic_dedner: 1.0, resistive_eta: 0.0 }
Schemes: { kernel: quartic-spline, mhd: direct-induction, divergence_operator: anti-symmetric, cleaning: dedner, resistivity: hopkins2016 }
