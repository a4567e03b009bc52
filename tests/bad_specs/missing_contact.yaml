# BAD SPEC: the whole contact section is missing.
name: smoke
engine: liggghts
seed: 7
particles:
  density: 2500.0
  psd:
    - {diameter: 2.0e-3, fraction: 1.0}
  porosity: 0.40
sample:
  diameter: 0.012
  height: 0.024
  generation:
    method: radius_growth
    preparation_friction: 0.0
boundary:
  type: lame_wall
  youngs_modulus: 5.0e7
  poisson_ratio: 0.3
  thickness: 2.0e-3
  relaxation: 0.5
  max_speed: 0.5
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
