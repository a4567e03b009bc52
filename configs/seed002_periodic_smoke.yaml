# Tiny variant of configs/seed002_periodic.yaml (CI-sized: 300 grains, I = 1e-3, 10 % strain): the
# same spheres, contact law and cell servo in a cell of the same porosity.
name: seed002_periodic_smoke
engine: liggghts
seed: 20021
particles:
  density: 7800.0
  psd:
    - {diameter: 4.0e-3, fraction: 0.3333333333333333}
    - {diameter: 5.0e-3, fraction: 0.3333333333333334}
    - {diameter: 6.0e-3, fraction: 0.3333333333333333}
  count: 300
contact:
  law: hertz
  youngs_modulus: 2.02e11
  poisson_ratio: 0.28
  friction: 0.096
  damping: {ratio: 0.1}
sample:
  width: 0.0338
  height: 0.0338
  generation:
    method: radius_growth
    initial_scale: 0.7
boundary:
  type: periodic
stages:
  isotropic:
    sigma3: 8.0e4
    tolerance: 0.02
    max_unbalanced: 0.02
  shear:
    target_axial_strain: 0.10
    inertia_number: 1.0e-3
    output_interval: 0.002
    snapshot_interval: 0.02
