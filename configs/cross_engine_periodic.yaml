# Cross-engine check in the periodic cell: the grains of configs/smoke_periodic.yaml after
# generation, imported from one packing file by LIGGGHTS and by YADE (re-record with
# python3 tests/regen_packing.py smoke_periodic.yaml). Run both: ctt run configs/cross_engine_periodic.yaml --engine both
name: cross_engine_periodic
engine: liggghts
seed: 7
particles:
  density: 2500.0
  psd:
    - {diameter: 1.8e-3, fraction: 0.3333333333333333}
    - {diameter: 2.0e-3, fraction: 0.3333333333333334}
    - {diameter: 2.2e-3, fraction: 0.3333333333333333}
# Hertz-Mindlin, seed 002's law: in a periodic cell YADE's linear law is FrictVisco (its ViscEl
# law mishandles periodic images, docs/engines.md), which has no tangential dashpot; the Hertz
# laws of the two engines are the same model on both sides.
contact:
  law: hertz
  youngs_modulus: 1.0e8
  poisson_ratio: 0.3
  friction: 0.3
  damping: {ratio: 0.2}
sample:
  width: 0.012
  height: 0.012
  generation:
    method: file
    file: packings/smoke_periodic_packing.csv
boundary:
  type: periodic
stages:
  isotropic:
    sigma3: 1.0e5
    tolerance: 0.02
    max_unbalanced: 0.02
  shear:
    target_axial_strain: 0.10
    inertia_number: 1.0e-3
    output_interval: 0.002
    snapshot_interval: 0.02
