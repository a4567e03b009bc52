# Seed 000 (Juárez Orta et al.) at full scale with the rigid Lamé wall instead of the membrane:
# 2902 steel balls of 3.2 mm (specific gravity 7.68) in a 36 x 80 mm cylinder,
# kn = ks = 1e7 N/m, mu = 0.10, frictionless walls (Table 2), sigma3 = 120 kPa,
# shear to 20 % axial strain at I = 1e-4 (Eq. 2). About 1.6 M shear steps: a long run.
name: seed000-lame-120kPa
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
