# Cross-engine check: the smoke grains, imported from one packing file by LIGGGHTS and by YADE.
# Re-record the packing with: python3 tests/regen_packing.py
# Run both engines with: ctt run configs/cross_engine.yaml --engine both
name: cross_engine
engine: liggghts
seed: 7
particles:
  density: 2500.0
  psd:
  - diameter: 0.002
    fraction: 1.0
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
    method: file
    file: packings/smoke_packing.csv
boundary:
  type: lame_wall
  youngs_modulus: 5.0e7
  poisson_ratio: 0.3
  thickness: 0.002
  relaxation: 0.5
  max_speed: 0.5
stages:
  isotropic:
    sigma3: 1.0e5
    tolerance: 0.02
    max_unbalanced: 0.02
  shear:
    target_axial_strain: 0.08
    inertia_number: 0.001
    output_interval: 0.0005
    snapshot_interval: 0.02
