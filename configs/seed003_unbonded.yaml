# Seed 003 (PFC3D triaxial test of a uniform sand), unbonded: the sample of its Table 3's first row,
# and the consolidated packing its bonded samples start from (configs/seed003_bonded.yaml).
# The lab sample: 35 mm x 70 mm. Seed 003's grains (0.075-1 mm) would number about 10^6 in it; ctt
# scales them up about 5.5 times to a uniform sand of 2.5, 3.0 and 3.5 mm (a third of each by
# number), so that the sample is 10 of its largest grains across (about 2700 grains).
# Friction 0.5 (seed 003); quartz grains (2650 kg/m3: seed 003's 1500 kg/m3 is a bulk density of
# sand, not a grain's). kn = ks = 1e6 N/m, set by seed 003's own E = 230 MPa (Eq. 1; random packings
# of linear springs have E of about 0.5 kn/d), not by its "10e8 N/m", which with any grain size of
# its range gives a modulus two to three orders above that E. Seed 003 gives no confining stress:
# 0.8 MPa here, which Table 3's unbonded peak (1.672 MPa = sigma3 (N_phi - 1)) implies for phi near
# 30 degrees. docs/method.md (bonded grains) says what was read how.
# The isotropic stage is the consolidated packing of the bonded samples:
#   ctt run configs/seed003_unbonded.yaml
#   ctt packing runs/seed003-unbonded-<hash> --out configs/packings/seed003_consolidated_packing.csv
name: seed003-unbonded
engine: liggghts
seed: 3003
particles:
  density: 2650.0
  psd:
    - {diameter: 2.5e-3, fraction: 0.3333333333333333}
    - {diameter: 3.0e-3, fraction: 0.3333333333333333}
    - {diameter: 3.5e-3, fraction: 0.3333333333333334}
  fraction_basis: number
  porosity: 0.42
contact:
  law: linear
  kn: 1.0e6
  ks: 1.0e6
  friction: 0.5
  damping: {ratio: 0.2}
  wall: {kn: 1.0e6, ks: 1.0e6, friction: 0.0}
sample:
  diameter: 0.035
  height: 0.070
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
    target_axial_strain: 0.05
    inertia_number: 1.0e-3
    output_interval: 0.0001
    snapshot_interval: 0.01
    unload_reload:
      at_axial_strain: 0.004
      amplitude: 0.0005
