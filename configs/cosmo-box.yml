# The main job: an adiabatic cosmological MHD box — the thesis's so-128-ad set-up (§3,
# table 3.1) scaled down to 2 × 16³ particles in a 50 cMpc box so that it reaches z = 0 in
# minutes on 2 cores. Gas and dark matter from built-in Zel'dovich ICs (Eisenstein & Hu 1998
# spectrum, σ8 = 0.807) at z = 63, FLAMINGO cosmology, Beltrami seed field B0 = 1e-6
# comoving µG (thesis eq. 3.1, λ = L/10), symmetric ∇·B operator, Dedner cleaning, no
# resistivity, TreePM gravity. Scale it up with
#   -P InitialConditions:resolution=32 -P CosmoBox:box_size=100 …
MetaData:
  run_name: cosmo-box

# SWIFT's cosmological units: 1e10 Msun, 1 Mpc, 1 km/s, 1 A, 1 K.
InternalUnitSystem:
  UnitMass_in_cgs: 1.98841e43
  UnitLength_in_cgs: 3.08567758149e24
  UnitVelocity_in_cgs: 1.0e5
  UnitCurrent_in_cgs: 1.0
  UnitTemp_in_cgs: 1.0

Cosmology:
  h: 0.681
  a_begin: 0.015625     # z = 63
  a_end: 1.0
  Omega_cdm: 0.2574
  Omega_b: 0.0486
  Omega_lambda: 0.694
  Omega_r: 0.0

# In a cosmological run the time-line is ln a: time_begin/time_end are ignored and
# dt_min/dt_max are Δln a (SWIFT).
TimeIntegration:
  time_begin: 0.0
  time_end: 1.0
  dt_min: 1.0e-10
  dt_max: 1.0e-2

# Outputs at a = a_first · delta_time^k.
Snapshots:
  basename: cosmo_box
  scale_factor_first: 0.2
  delta_time: 1.4983     # a = 0.2, 0.3, 0.45, 0.67, 1

Statistics:
  scale_factor_first: 0.015625
  delta_time: 1.05

Gravity:
  eta: 0.025
  # SWIFT's adaptive opening criterion: the geometric one (θ = 0.7) gives 7 % median / 62 %
  # 99th-percentile force errors with this quadrupole TreePM (`spmhd validate ewald`) and
  # spurious growth on small scales (`spmhd validate growth`).
  MAC: adaptive
  epsilon_fmm: 0.001
  theta_cr: 0.7
  # 1/25 of the mean inter-particle separation (50/16 cMpc), capped at 50 physical kpc.
  comoving_DM_softening: 0.125
  max_physical_DM_softening: 0.05
  comoving_baryon_softening: 0.125
  max_physical_baryon_softening: 0.05
  mesh_side_length: 32

SPH:
  resolution_eta: 1.2348
  CFL_condition: 0.1
  adiabatic_index: 1.6666666667
  minimal_temperature: 10.0

MHD:
  monopole_subtraction: 1.0
  artificial_diffusion: 0.0
  hyperbolic_dedner: 1.0
  hyperbolic_dedner_divv: 0.5
  parabolic_dedner: 1.0
  resistive_eta: 0.0

InitialConditions:
  problem: cosmo-box
  resolution: 16        # particles per side of each species
  periodic: 1

CosmoBox:
  box_size: 50.0        # cMpc
  seed: 42
  sigma_8: 0.807
  n_s: 0.967
  second_order: 0
  field: beltrami       # beltrami | constant | none
  B0: 1.0e-6            # comoving µG

Schemes:
  kernel: wendland-C2
  mhd: direct-induction
  divergence_operator: symmetric
  cleaning: dedner
  resistivity: none
  gravity: treepm
