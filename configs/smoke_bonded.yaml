# Bonded (cemented) smoke sample: the cross-engine smoke grains consolidated at sigma3
# (configs/packings/smoke_consolidated_packing.csv, recorded by tests/regen_packing.py),
# every pair that touches in the file joined by a bond (contact.bond; docs/method.md, bonded grains).
# LIGGGHTS: ctt run configs/smoke_bonded.yaml
# YADE (its bonds also have a shear part, which it needs): configs/smoke_bonded_yade.yaml
name: smoke_bonded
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
  bond:
    normal_stiffness: 1.0e5
    normal_strength: 1.0
# the walls as they held the consolidated packing at sigma3 (tests/regen_packing.py prints them), so
# that nothing is released when the bonds are made
sample:
  diameter: 0.0121752
  height: 0.0240819
  generation:
    method: file
    file: packings/smoke_consolidated_packing.csv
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
    target_axial_strain: 0.05
    inertia_number: 0.001
    output_interval: 0.0005
    snapshot_interval: 0.01
    # E and nu from a load-unload cycle (seed 003 Eqs. 1-2), before the peak
    unload_reload:
      at_axial_strain: 0.004
      amplitude: 0.002
