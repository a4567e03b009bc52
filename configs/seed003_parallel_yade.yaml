# Seed 003, parallel-bonded (Table 3, row 4), YADE: configs/seed003_bonded_yade.yaml's bonds with
# the parallel bond's bending and twisting stiffness (elastic while the bond holds; the bond breaks
# on its forces only, where PFC3D's parallel bond also counts the moment's stress: docs/method.md).
name: seed003-parallel-yade
engine: yade
particles:
  density: 2650.0
  psd:
    - {diameter: 2.5e-3, fraction: 0.3333333333333333}
    - {diameter: 3.0e-3, fraction: 0.3333333333333333}
    - {diameter: 3.5e-3, fraction: 0.3333333333333334}
  fraction_basis: number
contact:
  law: linear
  kn: 1.0e6
  ks: 1.0e6
  friction: 0.5
  damping: {ratio: 0.2}
  wall: {kn: 1.0e6, ks: 1.0e6, friction: 0.0}
  bond:
    normal_stiffness: 1.0e6  # N/m: as the contacts' kn
    normal_strength: 20.0  # N: about 3 sigma3 d^2 (sigma3 d^2: a typical contact force at sigma3)
    shear_strength: 20.0  # N
    # the parallel bond's moments: a disc of radius R = 1.25 mm (the smallest grain's radius) with the
    # bond's normal and shear stiffness per area, k_b/A and k_s/A: k_r = k_b R^2/4, k_t = k_s R^2/2
    bending_stiffness: 0.39  # N m/rad
    twisting_stiffness: 0.78  # N m/rad
# the walls that held the consolidated packing at sigma3 (ctt packing prints them)
sample:
  diameter: 0.0347931572
  height: 0.0698836629
  generation:
    method: file
    file: packings/seed003_consolidated_packing.csv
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
    target_axial_strain: 0.05
    inertia_number: 1.0e-3
    output_interval: 0.0001
    snapshot_interval: 0.01
    unload_reload:
      at_axial_strain: 0.004
      amplitude: 0.0005
