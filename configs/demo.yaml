# Demo: ~1800 grains, rigid Lamé wall, shear to 15 % axial strain. A few minutes on one core.
name: demo
engine: liggghts
seed: 7
particles:
  density: 2500.0
  psd:
    - {diameter: 2.0e-3, fraction: 1.0}
  porosity: 0.40
contact:
  law: linear
  kn: 1.0e5
  ks: 1.0e5
  friction: 0.3
  damping: {ratio: 0.2}
  wall: {kn: 1.0e5, ks: 1.0e5, friction: 0.0}
sample:
  diameter: 0.020
  height: 0.040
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
    target_axial_strain: 0.15
    inertia_number: 5.0e-4
    output_interval: 0.0025
    snapshot_interval: 0.025
