# Seed 002 (Sazzad & Rahman, OVAL): 9826 chrome-steel spheres of radii 2, 2.5 and 3 mm (1:1:1 by
# number) in a periodic cell, Hertz-Mindlin contacts, friction 0.096, damping 0.1, compressed
# isotropically to 80 kPa (the paper reaches a void ratio of 0.626) and sheared under strain
# control with the lateral stresses held by the cell servo.
# The paper's Table 1 gives a shear modulus of 7.9e3 Pa: a typo for chrome steel's 79 GPa
# (7.9e10 Pa); with nu = 0.28, E = 2 G (1 + nu) = 2.02e11 Pa (docs/method.md).
# The cell: a cube holding the 9826 grains at porosity 0.45 after radius growth (a side of
# 0.108 m); the isotropic stage then compresses it. Tiny variant: configs/seed002_periodic_smoke.yaml.
name: seed002_periodic
engine: liggghts
seed: 20021
particles:
  density: 7800.0
  psd:
    - {diameter: 4.0e-3, fraction: 0.3333333333333333}
    - {diameter: 5.0e-3, fraction: 0.3333333333333334}
    - {diameter: 6.0e-3, fraction: 0.3333333333333333}
  count: 9826
contact:
  law: hertz
  youngs_modulus: 2.02e11
  poisson_ratio: 0.28
  friction: 0.096
  damping: {ratio: 0.1}
sample:
  width: 0.108
  height: 0.108
  generation:
    method: radius_growth
    initial_scale: 0.7
boundary:
  type: periodic
stages:
  isotropic:
    sigma3: 8.0e4
    tolerance: 0.01
    max_unbalanced: 0.01
  shear:
    target_axial_strain: 0.20
    inertia_number: 1.0e-4
    output_interval: 0.002
    snapshot_interval: 0.02
