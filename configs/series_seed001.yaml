# Seed 001 series: steel balls (420C, 7800 kg/m3) with the three-size distribution of its Table 1
# (32204 x 2.77 mm, 605 x 11 mm, 77 x 18 mm: number fractions), a 0.1 x 0.2 m sample made by dry
# pluviation (gravity deposition), Table 2 contacts kn = ks = kw = 1e8 N/m, mu = 0.43, frictionless
# boundaries, sigma3 = 300, 400, 500 kPa (Table 3). The paper loads at 1 mm/min; ctt keeps the
# quasi-static inertia number I = 1e-4 instead (seed 000 Eq. 2). 32886 grains: a long run.
# Run: ctt series configs/series_seed001.yaml
name: seed001-series
engine: liggghts
seed: 1001
particles:
  density: 7800.0
  fraction_basis: number
  psd:
    - {diameter: 2.77e-3, fraction: 0.979261692}
    - {diameter: 11.0e-3, fraction: 0.018396886}
    - {diameter: 18.0e-3, fraction: 0.002341422}
  count: 32886
contact:
  law: linear
  kn: 1.0e8
  ks: 1.0e8
  friction: 0.43
  damping: {ratio: 0.1}
  wall: {kn: 1.0e8, ks: 1.0e8, friction: 0.0}
sample:
  diameter: 0.100
  height: 0.200
  generation:
    method: gravity
    preparation_friction: 0.43
boundary:
  type: lame_wall
  youngs_modulus: 1.0e10
  poisson_ratio: 0.3
  thickness: 5.0e-3
  relaxation: 0.5
  max_speed: 0.05
  control_time: 1.86e-05  # s: 100 steps of 1.86e-07 s (20 critical steps)
stages:
  isotropic:
    sigma3: 3.0e5
    tolerance: 0.02
    max_unbalanced: 0.02
  shear:
    target_axial_strain: 0.15
    inertia_number: 1.0e-4
    output_interval: 0.002
    snapshot_interval: 0.02
series:
  sweep:
    stages.isotropic.sigma3: [3.0e5, 4.0e5, 5.0e5]
