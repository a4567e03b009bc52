# Seed 000 (Juárez Orta et al.) at full scale with its flexible membrane: 2902 steel balls of 3.2 mm
# in a 36 x 80 mm cylinder, membrane ratio 40 (13158 spheres), bonds kn = ks = 500 N/m, 10 MPa,
# sigma3 = 120 kPa, sheared to 15 % at I = 1e-3 (the paper: 1e-4, ten times the shear steps).
# 43 min of LIGGGHTS on one shared core of this machine (230 000 settling steps); YADE, extrapolated, about 2 h.
name: seed000-membrane-120kPa
engine: liggghts
seed: 2902
particles:
  density: 7680.0
  psd:
  - diameter: 0.0032
    fraction: 1.0
  count: 2902
contact:
  law: linear
  kn: 1.0e7
  ks: 1.0e7
  friction: 0.1
  damping:
    ratio: 0.1
  wall:
    kn: 1.0e7
    ks: 1.0e7
    friction: 0.0
sample:
  diameter: 0.036
  height: 0.08
  generation:
    method: radius_growth
    preparation_friction: 0.0
boundary:
  type: membrane
  ratio: 40.0
  bond_kn: 500.0
  bond_ks: 500.0
  bond_strength: 10000000.0
  isotropic_wall:
    type: lame_wall
    youngs_modulus: 1.0e10
    poisson_ratio: 0.3
    thickness: 0.002
    relaxation: 0.5
    max_speed: 0.05
    control_time: 7.26e-05
stages:
  isotropic:
    sigma3: 1.2e5
    tolerance: 0.02
    max_unbalanced: 0.02
  shear:
    target_axial_strain: 0.15
    inertia_number: 0.001
    output_interval: 0.0025
    snapshot_interval: 0.025
