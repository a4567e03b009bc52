# Smoke variant of configs/seed003_bonded.yaml: configs/seed003_unbonded_smoke.yaml's 233 grains at
# sigma3 (configs/packings/seed003_smoke_consolidated_packing.csv, tests/regen_packing.py),
# every pair that touches in the consolidated packing joined by a bond (contact.bond; docs/method.md,
# bonded grains): seed 003's contact-bonded sample (Table 3, rows 2-3; its parallel bonds' moments
# are not modelled). The material and conditions of configs/seed003_unbonded.yaml, which says how
# seed 003's values were read; the bond's strength is a choice (seed 003's 0.05 and 0.10 MN cannot be
# forces on grains of its size: docs/method.md).
name: seed003-bonded-smoke
engine: liggghts
particles:
  density: 2650.0
  psd:
    - {diameter: 2.5e-3, fraction: 0.3333333333333333}
    - {diameter: 3.0e-3, fraction: 0.3333333333333333}
    - {diameter: 3.5e-3, fraction: 0.3333333333333334}
  fraction_basis: number
contact:
  law: linear
  kn: 1.0e6
  ks: 1.0e6
  friction: 0.5
  damping: {ratio: 0.2}
  wall: {kn: 1.0e6, ks: 1.0e6, friction: 0.0}
  bond:
    normal_stiffness: 1.0e6  # N/m: as the contacts' kn
    normal_strength: 20.0  # N: about 3 sigma3 d^2 (sigma3 d^2: a typical contact force at sigma3)
# the walls that held the consolidated packing at sigma3 (ctt packing prints them)
sample:
  diameter: 0.0157417505
  height: 0.0319972304
  generation:
    method: file
    file: packings/seed003_smoke_consolidated_packing.csv
boundary:
  type: lame_wall
  youngs_modulus: 5.0e7
  poisson_ratio: 0.3
  thickness: 2.0e-3
  relaxation: 0.015  # the Lamé loop gain λ C M / R about 1 (0.5 would be capped at the estimate 2, where YADE's wall oscillates)
  max_speed: 0.5  # m/s: the dilating sample at I = 1e-3 needs about 0.07 m/s of the wall
stages:
  isotropic:
    sigma3: 8.0e5
    tolerance: 0.02
    max_unbalanced: 0.02
  shear:
    target_axial_strain: 0.03
    inertia_number: 1.0e-3
    output_interval: 0.0001
    snapshot_interval: 0.01
    unload_reload:
      at_axial_strain: 0.004
      amplitude: 0.0005
