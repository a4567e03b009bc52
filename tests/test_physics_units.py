"""Derived physics against analytic results (no solver)."""

from __future__ import annotations

import math

import pytest

from orchestrator.plan.lame import lame_compliance, lame_displacement, wall_step
from orchestrator.plan.packing import class_counts, place_random
from orchestrator.plan.build import make_plan
from orchestrator.spec.loading import load_spec

from .conftest import SMOKE


def test_lame_equal_pressures_give_uniform_compression():
    # P1 = P2 = P: u(r1) = -(1-ν) P r1 / E (plane stress), independent of r2
    for r2 in (0.02, 0.05):
        assert lame_displacement(1e5, 1e5, 0.018, r2, 2e9, 0.3) == pytest.approx(-(1 - 0.3) * 1e5 * 0.018 / 2e9)


def test_lame_compliance_is_the_derivative_and_servo_is_zero_at_target():
    c = lame_compliance(0.018, 0.02, 2e9, 0.3)
    du = lame_displacement(1e5 + 10, 1e5, 0.018, 0.02, 2e9, 0.3) - lame_displacement(1e5, 1e5, 0.018, 0.02, 2e9, 0.3)
    assert du / 10 == pytest.approx(c, rel=1e-9)
    assert wall_step(1e5, 1e5, c, 0.5, 1.0) == 0.0
    assert wall_step(2e5, 1e5, c, 0.5, 1e-12) == 1e-12


def test_time_step_and_rate_follow_their_definitions():
    spec = load_spec(SMOKE)
    plan = make_plan(spec)
    m = spec.particles.density * math.pi / 6 * 2e-3**3
    assert plan.critical_timestep == pytest.approx(math.sqrt(m / 1e5))
    assert plan.timestep == pytest.approx(0.2 * plan.critical_timestep)
    # seed 000 Eq. 2: I = ε̇ sqrt(m / (σ3 d))
    assert plan.strain_rate * math.sqrt(m / (1e5 * 2e-3)) == pytest.approx(1e-3)
    assert plan.shear_steps * plan.timestep * plan.strain_rate >= 0.10
    assert plan.shear_steps % plan.control_interval == 0


def test_particle_count_from_porosity():
    spec = load_spec(SMOKE)
    volume = math.pi / 4 * 0.012**2 * 0.024
    expected = round(0.6 * volume / (math.pi / 6 * 2e-3**3))
    assert make_plan(spec).n_particles == expected


def test_class_counts_sum_exactly():
    assert class_counts([1 / 3, 1 / 3, 1 / 3], 100) == [34, 33, 33]
    assert sum(class_counts([0.1, 0.25, 0.65], 2902)) == 2902


def test_random_placement_has_no_overlap_and_fits():
    import numpy as np

    rng = np.random.default_rng(1)
    radii = np.full(300, 0.7e-3)
    xyz = place_random(radii, 0.006, 0.0, 0.024, rng)
    d = np.linalg.norm(xyz[:, None, :] - xyz[None, :, :], axis=2) + np.eye(300)
    assert d.min() >= 2 * 0.7e-3
    assert (np.hypot(xyz[:, 0], xyz[:, 1]) + 0.7e-3 <= 0.006 + 1e-12).all()


def test_control_period_is_a_physical_time_independent_of_the_time_step():
    from orchestrator.spec.loading import rebuild

    spec = load_spec(SMOKE)
    base = make_plan(spec)
    assert base.control_interval == 50  # ten critical steps at timestep_fraction 0.2
    finer = make_plan(rebuild(spec, {"numerics": {"timestep": base.timestep / 4}}))
    assert finer.control_interval == 4 * base.control_interval
    assert finer.control_time == pytest.approx(base.control_time, rel=1e-12)
    # the servo's physical gains do not depend on the resolution
    assert finer.platen_gain == pytest.approx(base.platen_gain, rel=1e-9)
    assert finer.lame_step == pytest.approx(base.lame_step)


def test_the_isotropic_stage_starts_on_the_control_grid():
    """fix ave/time and ave/atom give their averages at multiples of the control interval in
    absolute steps; the generation runs must end on that grid whatever the interval (83 steps
    here, a time step of 0.12 critical: 41 intervals of growth do not split evenly into 10 runs)."""
    import re

    from orchestrator.api import render_spec
    from orchestrator.spec.loading import rebuild

    spec = rebuild(load_spec(SMOKE), {"numerics": {"timestep_fraction": 0.12}})
    plan = make_plan(spec)
    chunks = 10 if plan.growth_steps // plan.control_interval >= 10 else plan.growth_steps // plan.control_interval
    assert plan.control_interval == 83 and (plan.growth_steps // chunks) * chunks != plan.growth_steps
    deck = render_spec(spec).files["in.triaxial"]
    generation = deck.split('print "CTT_STAGE generation"')[1].split('print "CTT_STAGE isotropic"')[0]
    loops = int(re.search(r"variable k loop (\d+)", generation).group(1))
    runs = [int(n) for n in re.findall(r"^run\s+(\d+)", generation, re.M)]
    # the growth chunk (looped), the settling run, then the stillness test's control intervals
    assert loops == chunks and len(runs) == 3 and runs[2] == plan.control_interval
    assert runs[0] % plan.control_interval == 0 and (loops * runs[0] + runs[1]) % plan.control_interval == 0
    assert loops * runs[0] + runs[1] == plan.growth_steps + plan.settle_steps
