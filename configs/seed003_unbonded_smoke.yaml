# Smoke variant of configs/seed003_unbonded.yaml: the same material in a 16 x 32 mm sample (about
# 230 grains at porosity 0.46, 4.6 of the largest across; the full sample's 0.42 overfills so narrow
# a cylinder: too few for the paper's numbers, enough to check the path),
# sheared to 3 %. Its consolidated packing (tests/regen_packing.py) is configs/seed003_bonded_smoke.yaml's.
name: seed003-unbonded-smoke
engine: liggghts
seed: 3003
particles:
  density: 2650.0
  psd:
    - {diameter: 2.5e-3, fraction: 0.3333333333333333}
    - {diameter: 3.0e-3, fraction: 0.3333333333333333}
    - {diameter: 3.5e-3, fraction: 0.3333333333333334}
  fraction_basis: number
  porosity: 0.46
contact:
  law: linear
  kn: 1.0e6
  ks: 1.0e6
  friction: 0.5
  damping: {ratio: 0.2}
  wall: {kn: 1.0e6, ks: 1.0e6, friction: 0.0}
sample:
  diameter: 0.016
  height: 0.032
  generation:
    method: radius_growth
    preparation_friction: 0.1
boundary:
  type: lame_wall
  youngs_modulus: 5.0e7
  poisson_ratio: 0.3
  thickness: 2.0e-3
  relaxation: 0.015  # the Lamé loop gain λ C M / R about 1 (0.5 would be capped at the estimate 2, where YADE's wall oscillates)
  max_speed: 0.5  # m/s: the dilating sample at I = 1e-3 needs about 0.07 m/s of the wall
stages:
  isotropic:
    sigma3: 8.0e5
    tolerance: 0.02
    max_unbalanced: 0.02
  shear:
    target_axial_strain: 0.03
    inertia_number: 1.0e-3
    output_interval: 0.0001
    snapshot_interval: 0.01
    unload_reload:
      at_axial_strain: 0.004
      amplitude: 0.0005
