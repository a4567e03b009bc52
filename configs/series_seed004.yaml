# Seed 004 series: 4 mm glass beads (2530 kg/m3) in a 50 x 125 mm sample, dense (void ratio
# 0.58 +- 0.01, i.e. porosity 0.367), sigma3 = 50, 100, 200 kPa, sheared to 15 %, with rolling
# resistance. The text of seed 004 available here lists the DEM symbols (E, nu, mu, mu_r, gamma_n)
# but not their values, so the contact values below are ASSUMPTIONS to calibrate: Hertz contacts
# with E reduced to 7 GPa (glass is ~70 GPa; a third of the steps that glass's own E would take),
# nu = 0.25, mu = 0.3, rolling 0.05. 7 GPa keeps the stiffness number kappa = (E/p)^(2/3) above
# 1000 at every pressure here (1070 at 200 kPa), the range where strength and dilatancy no longer
# depend on the grains' stiffness; the 70 MPa of an earlier version (kappa 50-125) moved the peak
# from the paper's 2 % to 7-12 % and squeezed the porosity to 0.29-0.35 under load.
# Run: ctt series configs/series_seed004.yaml
name: seed004-series
engine: liggghts
seed: 4004
particles:
  density: 2530.0
  psd:
    - {diameter: 4.0e-3, fraction: 1.0}
  porosity: 0.367
contact:
  law: hertz
  youngs_modulus: 7.0e9
  poisson_ratio: 0.25
  friction: 0.3
  damping: {restitution: 0.5}
  rolling_friction: 0.05
  wall: {friction: 0.0}
sample:
  diameter: 0.050
  height: 0.125
  generation:
    method: radius_growth
    preparation_friction: 0.0
boundary:
  type: lame_wall
  youngs_modulus: 1.0e10
  poisson_ratio: 0.3
  thickness: 5.0e-3
  relaxation: 0.5
  max_speed: 0.05
  control_time: 1.3e-4  # s: 100 steps of 1.3e-06 s
stages:
  isotropic:
    sigma3: 5.0e4
    tolerance: 0.02
    max_unbalanced: 0.02
  shear:
    target_axial_strain: 0.15
    inertia_number: 1.0e-4
    output_interval: 0.002
    snapshot_interval: 0.02
series:
  sweep:
    stages.isotropic.sigma3: [5.0e4, 1.0e5, 2.0e5]
