# Analytic check in the periodic cell: a face-centred cubic array of 108 equal spheres (3 unit
# cells per side, configs/packings/fcc_108.csv = orchestrator.plan.packing.fcc_lattice(3, 2e-3)),
# compressed along a cube axis at constant lateral stress, peaks at sigma1/sigma3 =
# 2 (1 + mu)/(1 - mu) (Thornton 1979; docs/method.md derives it). tests/test_periodic_engines.py
# and bench/validate_periodic.py run it at mu = 0.1 and 0.3 in both engines.
# The small time step and damping: with 12 contacts per grain, the rotational dashpots at the
# default time step and a damping ratio of 0.2 reach the integrator's stability limit.
name: fcc_check
engine: liggghts
particles:
  density: 2500.0
  psd:
    - {diameter: 2.0e-3, fraction: 1.0}
contact:
  law: linear
  kn: 1.0e5
  ks: 1.0e5
  friction: 0.3
  damping: {ratio: 0.1}
sample:
  width: 0.0084852813742385706
  height: 0.0084852813742385706
  generation:
    method: file
    file: packings/fcc_108.csv
boundary:
  type: periodic
  relaxation: 0.3
stages:
  isotropic:
    sigma3: 1.0e5
  shear:
    target_axial_strain: 0.008
    inertia_number: 1.0e-4
    output_interval: 0.0004
    snapshot_interval: 0.004
numerics:
  timestep_fraction: 0.05
