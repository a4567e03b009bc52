# Seed 000 (Juárez Orta et al.) series at 50, 80 and 120 kPa (Table 2 parameters; rigid Lamé wall
# in place of the membrane until the membrane boundary lands): 2902 steel balls of 3.2 mm,
# kn = ks = 1e7 N/m, mu = 0.10, frictionless walls, 20 % axial strain at I = 1e-4.
# Run: ctt series configs/series_seed000.yaml   (three long runs, in parallel on all cores)
name: seed000-series
engine: liggghts
seed: 2902
particles:
  density: 7680.0
  psd:
    - {diameter: 3.2e-3, fraction: 1.0}
  count: 2902
contact:
  law: linear
  kn: 1.0e7
  ks: 1.0e7
  friction: 0.10
  damping: {ratio: 0.1}
  wall: {kn: 1.0e7, ks: 1.0e7, friction: 0.0}
sample:
  diameter: 0.036
  height: 0.080
  generation:
    method: radius_growth
    preparation_friction: 0.0
boundary:
  type: lame_wall
  youngs_modulus: 1.0e10
  poisson_ratio: 0.3
  thickness: 2.0e-3
  relaxation: 0.5
  max_speed: 0.05
  control_time: 7.26e-05  # s: 100 steps of 7.26e-07 s (20 critical steps)
stages:
  isotropic:
    sigma3: 1.2e5
    tolerance: 0.02
    max_unbalanced: 0.02
  shear:
    target_axial_strain: 0.20
    inertia_number: 1.0e-4
    output_interval: 0.002
    snapshot_interval: 0.02
series:
  sweep:
    stages.isotropic.sigma3: [5.0e4, 8.0e4, 1.2e5]
