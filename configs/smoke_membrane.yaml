# The smoke sample with the flexible membrane of seed 000 §3 (YADE only so far): hexagonal bonded
# spheres (sample diameter / sphere diameter 12, so about 1100 spheres; seed 000 uses 40),
# bonds kn = ks = 500 N/m, strength 10 MPa, frictionless membrane-grain contacts, sheared to 15 %.
name: smoke_membrane
engine: yade
seed: 7
particles:
  density: 2500.0
  psd:
  - diameter: 0.002
    fraction: 1.0
  porosity: 0.4
contact:
  law: linear
  kn: 1.0e5
  ks: 1.0e5
  friction: 0.3
  damping:
    ratio: 0.2
  wall:
    kn: 1.0e5
    ks: 1.0e5
    friction: 0.0
sample:
  diameter: 0.012
  height: 0.024
  generation:
    method: radius_growth
    preparation_friction: 0.0
boundary:
  type: membrane
  ratio: 12.0
  bond_kn: 500.0
  bond_ks: 500.0
  bond_strength: 10000000.0
stages:
  isotropic:
    sigma3: 1.0e5
    tolerance: 0.02
    max_unbalanced: 0.02
  shear:
    target_axial_strain: 0.15
    inertia_number: 0.001
    output_interval: 0.0025
    snapshot_interval: 0.025
