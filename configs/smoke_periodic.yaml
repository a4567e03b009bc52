# Tiny periodic-cell test (boundary 'periodic', seed 002's setting): ~250 grains of three sizes in
# a cubic cell, no walls; the cell servo compresses it to sigma3 on all three axes, then shortens
# it axially while holding the two lateral stresses. Finishes in about a minute.
name: smoke_periodic
engine: liggghts
seed: 7
particles:
  density: 2500.0
  psd:
    - {diameter: 1.8e-3, fraction: 0.3333333333333333}
    - {diameter: 2.0e-3, fraction: 0.3333333333333334}
    - {diameter: 2.2e-3, fraction: 0.3333333333333333}
  porosity: 0.45
contact:
  law: linear
  kn: 1.0e5
  ks: 1.0e5
  friction: 0.3
  damping: {ratio: 0.2}
sample:
  width: 0.012
  height: 0.012
  generation:
    method: radius_growth
    preparation_friction: 0.0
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
