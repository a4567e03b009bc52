"""The control rules of orchestrator/control (pure functions, both engines): the platen servo
step, the Lamé wall step, the stop tests, seed 002 Eq. 7's estimate, the schedules and the
membrane's pressure and settled criterion, each against a hand computation or the plan."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from orchestrator.control import lame, membrane, schedule, servo, stop, unbalance
from orchestrator.api import render_spec, with_engine
from orchestrator.spec.loading import load_spec, rebuild

from orchestrator.plan.gains import PLATEN_INTEGRAL_INTERVALS

from .conftest import ROOT, SMOKE

SMOKE_MEMBRANE = ROOT / "configs" / "smoke_membrane.yaml"


# ---------------------------------------------------------------- platen servo
def test_servo_step_is_gain_times_error_clamped_to_the_speed_limit():
    assert servo.platen_speed(1.1e5, 1.0e5, 2.0e-6, 0.5) == pytest.approx(0.02)
    assert servo.platen_speed(0.9e5, 1.0e5, 2.0e-6, 0.5) == pytest.approx(-0.02)
    assert servo.platen_speed(1.0e9, 1.0e5, 2.0e-6, 0.5) == 0.5
    assert servo.platen_speed(-1.0e9, 1.0e5, 2.0e-6, 0.5) == -0.5
    assert servo.platen_speed(1.0e5, 1.0e5, 2.0e-6, 0.5, integral=0.01, error_sum=1.0e5) == pytest.approx(0.002)


def test_servo_moves_each_platen_away_when_its_stress_is_too_high():
    platens = servo.PlatenServo(1.0e-6, 0.0, 1.0)
    v_top, v_bottom = platens.velocities(1.2e5, 0.8e5, 1.0e5)
    assert v_top == pytest.approx(0.02) and v_bottom == pytest.approx(0.02)  # top up, bottom up (towards)
    v_top, v_bottom = platens.velocities(1.2e5, 1.2e5, 1.0e5)
    assert v_top == pytest.approx(0.02) and v_bottom == pytest.approx(-0.02)
    # symmetric: by the mean error, mirror velocities (no axial drift)
    v_top, v_bottom = platens.symmetric_velocities(1.3e5, 0.9e5, 1.0e5)
    assert v_top == pytest.approx(0.01) and v_bottom == -v_top


def _creeping_platen(integral, intervals=4000, start=1.0e5, loop_gain=0.005, creep=0.02, max_speed=1.0):
    """The top platen's stress per interval on a creeping sample: the servo's speed v (the plant an
    integrator, σ -= (loop_gain / gain) v per interval) while the sample relaxes the stress by
    ``creep`` σ3 per 100 intervals (seed 000 at 50 kPa: g ≈ 0.005, the platens 3-7 % low)."""
    target, gain = 1.0e5, 1.0e-6
    platens = servo.PlatenServo(gain, integral, max_speed)
    stress, history = start, []
    for _ in range(intervals):
        v_top, _ = platens.velocities(stress, target, target)
        stress -= loop_gain / gain * v_top + creep * target / 100
        platens.end_interval(stress, target, target)
        history.append(stress)
    return history, platens


def test_integral_term_removes_a_creeping_samples_steady_error():
    proportional, _ = _creeping_platen(0.0)
    # P alone: the error that drives the speed the creep needs, creep / g = 4 % of σ3 below target
    assert proportional[-1] / 1.0e5 - 1 == pytest.approx(-0.02 / 100 / 0.005, rel=0.01)
    with_integral, _ = _creeping_platen(1.0 / PLATEN_INTEGRAL_INTERVALS)
    assert abs(with_integral[-1] / 1.0e5 - 1) < 1.0e-3  # within 0.1 %
    assert min(with_integral) > 0.9e5  # the damped servo does not dip beyond the P servo's error


def test_platen_sum_does_not_wind_up_while_the_speed_is_at_its_limit():
    # from no contact (σ = 0) at a low speed limit: the speed saturates for many intervals
    history, platens = _creeping_platen(1.0 / PLATEN_INTEGRAL_INTERVALS, intervals=6000, start=0.0,
                                        loop_gain=0.5, creep=0.0, max_speed=1.0e-4)
    assert abs(platens.gain * platens.integral * platens.sums["top"]) <= platens.max_speed * (1 + 1e-12)
    assert max(history) < 1.05e5  # no overshoot from a stored error
    assert history[-1] == pytest.approx(1.0e5, rel=1e-3)


# ---------------------------------------------------------------- Lamé wall
def test_lame_step_is_proportional_plus_integral():
    step, total = lame.lame_step(2000.0, 5000.0, 1.0e-10, 0.1, 1.0)
    assert total == 7000.0
    assert step == pytest.approx(1.0e-10 * (2000.0 + 0.1 * 7000.0))


def test_lame_step_at_its_limit_stores_no_error():
    """Anti-windup: a step limited to max_step leaves the sum as it was (a runaway wall, issue 19)."""
    step, total = lame.lame_step(1.0e6, 0.0, 1.0e-10, 0.1, 3.0e-5)
    assert step == 3.0e-5 and total == 0.0
    step, total = lame.lame_step(-1.0e6, 0.0, 1.0e-10, 0.1, 3.0e-5)
    assert step == -3.0e-5 and total == 0.0
    step, total = lame.lame_step(-1.0e5, 0.0, 1.0e-10, 0.1, 3.0e-5)
    assert step == pytest.approx(-1.1e-5) and total == -1.0e5  # within the limit: the sum takes it
    # an error against the sum unwinds it even when the step is limited
    step, total = lame.lame_step(-1.0e6, 2.0e5, 1.0e-10, 0.1, 3.0e-5)
    assert step == -3.0e-5 and total == pytest.approx(-8.0e5)


def test_lame_sum_alone_never_asks_for_more_than_the_limit():
    rule = lame.LameIntegrator(1.0e-10, 0.5, 1.0e-5)
    for _ in range(1000):
        rule.step(1.0e5)  # a wall pressed hard for a long time
    assert abs(1.0e-10 * 0.5 * rule.error_sum) <= 1.0e-5 * (1 + 1e-12)
    # once the error reverses the wall comes back at once instead of running on for the stored sum
    assert rule.step(-1.0e5) < 0


def test_a_pressed_wall_comes_back_within_a_few_intervals_once_released():
    """The seed-000 runaway in miniature: 200 intervals pushed beyond its limit, then the grains
    lose contact (the error is -sigma3): with anti-windup the step turns inwards at once."""
    rule = lame.LameIntegrator(1.0e-10, 0.1, 1.0e-6)
    for _ in range(200):
        assert rule.step(5.0e6) == pytest.approx(1.0e-6)
    assert rule.step(-1.2e5) < 0


def test_lame_integrator_accumulates_over_intervals():
    rule = lame.LameIntegrator(1.0e-10, 0.5, 1.0)
    steps = [rule.step(e) for e in (1000.0, -400.0, 200.0)]
    assert rule.error_sum == pytest.approx(800.0)
    assert steps == pytest.approx([1.0e-10 * (1000 + 500), 1.0e-10 * (-400 + 300), 1.0e-10 * (200 + 400)])
    assert rule.max_step == 1.0
    assert lame.step_speed(1.0e-6, 50, 2.0e-6) == pytest.approx(1.0e-6 / 1.0e-4)


def test_shear_rows_are_dense_first_then_every_output_interval():
    """Rows every 50 steps over the first 4 intervals after the shear start (step 1000), then on
    the 250-step grid (as LIGGGHTS' fix print counts, from step 0)."""
    rows = [k for k in range(1000, 3001, 50) if schedule.row_due(k, 1000, 250, 50, 4, 50)]
    assert rows == [1000, 1050, 1100, 1150, 1200, 1250, 1500, 1750, 2000, 2250, 2500, 2750, 3000]
    assert [k for k in range(1000, 2001, 50) if schedule.row_due(k, 1000, 250, 250, 0, 50)] == [1000, 1250, 1500,
                                                                                               1750, 2000]


def test_isotropic_stage_waits_until_the_sample_no_longer_creeps():
    at_target = (1.0e5, 1.0e5, 1.0e5, 1.0e5, 0.02, 0.001, 0.02)
    assert stop.isotropic_done(*at_target)  # no creep test asked
    assert stop.isotropic_done(*at_target, height_change=-0.9e-7, creep_limit=1.0e-7)
    assert not stop.isotropic_done(*at_target, height_change=-1.1e-7, creep_limit=1.0e-7)  # still compacting
    assert not stop.isotropic_done(*at_target, height_change=float("-inf"), creep_limit=1.0e-7)  # first interval
    assert not stop.isotropic_done(1.0e5, 1.0e5, 0.9e5, 1.0e5, 0.02, 0.001, 0.02, 0.0, 1.0e-7)


def test_generation_settled_needs_both_stillness_and_small_overlaps():
    calls = []

    def overlap():
        calls.append(1)
        return 1.0e-6

    assert stop.generation_settled(0.01, 0.02, overlap, 2.0e-6) and calls == [1]
    assert not stop.generation_settled(0.03, 0.02, overlap, 2.0e-6) and calls == [1]  # not asked when moving
    assert not stop.generation_settled(0.01, 0.02, 3.0e-6, 2.0e-6)


# ---------------------------------------------------------------- stop tests
def _stress(ok):
    return 1.0e5 * (1.005 if ok else 1.05)


@pytest.mark.parametrize("top, bottom, radial, calm", list(itertools.product([True, False], repeat=4)))
def test_isotropic_stop_truth_table(top, bottom, radial, calm):
    got = stop.isotropic_done(_stress(top), _stress(bottom), _stress(radial), 1.0e5, 0.02,
                              0.01 if calm else 0.03, 0.02)
    assert got is (top and bottom and radial and calm)


def test_isotropic_stop_reads_the_costly_estimate_only_when_the_stresses_pass():
    calls = []

    def estimate():
        calls.append(1)
        return 0.0

    assert not stop.isotropic_done(1.0e5, 1.0e5, 1.1e5, 1.0e5, 0.02, estimate, 0.02)
    assert calls == []
    assert stop.isotropic_done(1.0e5, 1.0e5, 1.0e5, 1.0e5, 0.02, estimate, 0.02)
    assert calls == [1]
    # the tolerance is strict, as in the LIGGGHTS deck's abs(s/sigma3 - 1) < tol
    assert not stop.isotropic_done(1.02e5, 1.0e5, 1.0e5, 1.0e5, 0.01, 0.0, 0.02)
    assert not stop.near(1.5, 1.0, 0.5) and stop.near(1.49, 1.0, 0.5)


@pytest.mark.parametrize("platens, settled, calm", list(itertools.product([True, False], repeat=3)))
def test_membrane_stop_truth_table(platens, settled, calm):
    # the platens' mean counts, not each platen: 1.0 and 1.02 average within 2 %
    top, bottom = (1.0e5, 1.02e5) if platens else (1.05e5, 1.03e5)
    got = stop.membrane_done(top, bottom, 1.0e5, 0.02, settled, 0.01 if calm else 0.03, 0.02)
    assert got is (platens and settled and calm)


# ---------------------------------------------------------------- seed 002 Eq. 7 estimate
def test_unbalanced_estimate_against_a_hand_computation():
    # 400 grains, Σ|F|² = 0.04 N² (RMS 0.01 N), 800 contacts, d = 2 mm, p = 1e5 Pa, R = 6 mm, h = 24 mm
    area, height = math.pi * 0.006**2, 0.024
    mean_contact_force = 3 * 1.0e5 * area * height / (800.5 * 0.002)  # 3 p V / (N_c d)
    expected = 0.01 / mean_contact_force
    got = unbalance.unbalanced_estimate(0.04, 400, 800, 0.002, 1.0e5, area, height)
    assert got == pytest.approx(expected, rel=1e-12)
    assert unbalance.unbalanced_estimate(0.04, 400, 800, 0.002, 0.0, area, height) > 1e290  # no stress: huge
    assert unbalance.mean_stress(1.2e5, 1.0e5, 0.9e5) == pytest.approx((1.1e5 + 1.8e5) / 3)


# ---------------------------------------------------------------- schedules
def _plans():
    spec = with_engine(load_spec(SMOKE), "yade", str(SMOKE))
    cycle = rebuild(spec, {"stages": {"shear": {"unload_reload": {"at_axial_strain": 0.04, "amplitude": 0.01}}}})
    membrane_spec = load_spec(SMOKE_MEMBRANE)
    return [render_spec(s, "x.yaml").plan for s in (spec, cycle, membrane_spec)]


@pytest.fixture(scope="module")
def plans():
    return _plans()


def test_growth_schedules_sum_to_the_plan_growth_steps(plans):
    for plan in plans:
        assert plan.growth_steps > 0
        calls = schedule.growth_calls(plan.growth_steps, 100, 5)
        chunks = schedule.growth_chunks(plan.growth_steps, calls)
        assert len(chunks) == calls and sum(chunks) == plan.growth_steps and min(chunks) >= 5
        scales = schedule.growth_scales(plan.initial_scale, calls)
        assert scales[-1] == pytest.approx(1.0) and all(b > a for a, b in zip(scales, scales[1:]))
        assert scales[0] == pytest.approx(plan.initial_scale + (1 - plan.initial_scale) / calls)
        runs, per_run, rest = schedule.liggghts_growth(plan.growth_steps, plan.control_interval, 10)
        assert runs * per_run + rest == plan.growth_steps and runs <= 10 and per_run % plan.control_interval == 0
        # both engines start the isotropic stage on the control grid
        assert (sum(chunks) + plan.settle_steps + plan.approach_steps) % plan.control_interval == 0
    assert schedule.growth_calls(0, 100, 5) == 0 and schedule.growth_chunks(0, 0) == []
    assert schedule.growth_calls(12, 100, 5) == 2 and schedule.growth_chunks(12, 2) == [6, 6]
    assert schedule.growth_chunks(10, 3) == [3, 3, 4]


def test_shear_and_stage_schedules_sum_to_the_plan_step_counts(plans):
    for plan in plans:
        phases = schedule.shear_schedule(plan.shear_phases, plan.strain_rate, 0.024)
        assert sum(chunks for _, _, chunks in phases) * plan.control_interval == plan.shear_steps
        for (v_top, v_bottom, _), phase in zip(phases, plan.shear_phases):
            assert v_top == -v_bottom == pytest.approx(-phase["direction"] * 0.5 * plan.strain_rate * 0.024)
        stage = schedule.stage_chunks(plan.iso_max_chunks, plan.control_interval)
        assert len(stage) == plan.iso_max_chunks and set(stage) == {plan.control_interval}
        assert plan.output_steps % plan.control_interval == 0 and plan.snapshot_steps % plan.output_steps == 0
    cycle = plans[1]
    assert [p["direction"] for p in cycle.shear_phases] == [1, -1, 1]
    v = schedule.shear_schedule(cycle.shear_phases, cycle.strain_rate, 0.024)
    assert v[1][0] > 0 > v[0][0]  # unloading: the top platen moves up


def test_small_schedule_rules():
    assert schedule.sample_period(50, 5) == 5 and schedule.sample_period(52, 5) == 1
    assert schedule.approach_velocity(0.03, 0.02, 0.001, 1000, 1.0e-6) == pytest.approx(-0.009 / 1.0e-3)
    assert schedule.due(500, 250) and not schedule.due(600, 250) and schedule.due(0, 250)


# ---------------------------------------------------------------- membrane
def test_membrane_pressure_load_is_the_exact_formula_for_float_list_and_array():
    rho, n, rise, sigma3 = 0.0059, 24, 0.0021, 1.2e5
    exact = sigma3 * 2.0 * math.sin(math.pi / n) * rho * rise
    assert membrane.radial_pressure_load(rho, n, rise, sigma3) == pytest.approx(exact, rel=1e-15)
    assert membrane.radial_pressure_load([rho, 2 * rho], n, rise, sigma3) == pytest.approx([exact, 2 * exact])
    array = membrane.radial_pressure_load(np.array([rho, 2 * rho]), n, rise, sigma3)
    assert isinstance(array, np.ndarray) and array == pytest.approx([exact, 2 * exact], rel=1e-15)
    assert membrane.pressure_coefficient(n) == pytest.approx(2 * math.sin(math.pi / n))
    # over a full ring the chords add up to (nearly) the circumference
    assert n * membrane.radial_pressure_load(rho, n, rise, sigma3) == pytest.approx(
        sigma3 * 2 * math.pi * rho * rise, rel=5e-3)


def test_the_parser_and_the_liggghts_deck_use_this_membrane_rule():
    from orchestrator.engines.liggghts import context
    from orchestrator.parse import membrane as parsed

    assert parsed.radial_pressure_load is membrane.radial_pressure_load
    assert context.pressure_coefficient is membrane.pressure_coefficient


def test_nodal_pressure_forces_share_each_triangle_load_among_its_three_corners():
    m = json.loads(render_spec(load_spec(SMOKE_MEMBRANE), "m.yaml").files["membrane.json"])
    radius, height = 0.0065, 0.024
    centres = [(radius * math.cos(t), radius * math.sin(t), 0.5 * m["diameter"] + z * (height - m["diameter"]))
               for t, z in zip(m["theta"], m["zeta"])]
    inner = membrane.inner_points(centres, 0.5 * m["diameter"])
    assert math.hypot(*inner[0][:2]) == pytest.approx(radius - 0.5 * m["diameter"])
    got = membrane.nodal_pressure_forces(inner, m["triangles"], 1.0e5)
    # the rule written out triangle by triangle: p A n / 3 to each corner, inwards
    expected = np.zeros((len(inner), 3))
    for i, j, k in m["triangles"]:
        area_normal = 0.5 * np.cross(inner[j] - inner[i], inner[k] - inner[i])
        for corner in (i, j, k):
            expected[corner] -= 1.0e5 * area_normal / 3.0
    assert got == pytest.approx(expected, rel=1e-9, abs=1e-15)
    radial = membrane.radial_components(got, centres)
    assert radial.min() > 0  # every node is pushed towards the axis


def test_membrane_settled_criterion_is_the_unbalance_over_the_pressure_load():
    centres = [(0.01, 0.0, 0.0), (0.0, -0.01, 0.0)]
    forces = [(0.3, 5.0, 0.0), (1.0, 0.2, 7.0)]  # outward 0.3 N on the first, inward 0.2 N on the second
    velocities = [(0.0, 0.0, 0.0), (0.0, 0.4, 0.0)]  # the second moves inwards at 0.4 m/s
    assert membrane.radial_unbalance(centres, forces, velocities, 0.0) == pytest.approx(0.1)
    # the drag -b v is left out: with b = 0.5 the second sphere's resultant holds 0.2 N of outward
    # drag, so without it the net is 0.3 - 0.4
    assert membrane.radial_unbalance(centres, forces, velocities, 0.5) == pytest.approx(-0.1)
    assert membrane.membrane_unbalance(-0.3, 10.0) == pytest.approx(0.03)
    assert membrane.membrane_unbalance(0.3, 0.0) == math.inf
    assert membrane.membrane_settled(0.3, 10.0, 0.05) and not membrane.membrane_settled(0.6, 10.0, 0.05)
    # balanced but still creeping: the inner radius moved by more than the creep limit in the interval
    assert membrane.membrane_settled(0.3, 10.0, 0.05, radius_change=-2e-7, creep_limit=3e-7)
    assert not membrane.membrane_settled(0.3, 10.0, 0.05, radius_change=-4e-7, creep_limit=3e-7)
    assert not membrane.membrane_settled(0.3, 10.0, 0.05, radius_change=math.inf, creep_limit=3e-7)  # first interval


def test_the_free_rows_carry_all_but_half_a_row_spacing_at_each_end():
    # 5 rows of spheres of 1 mm between platens 9 mm apart: 4 spacings of 2 mm between the end rows'
    # centres; the free rows take 3 of them, each end row half a spacing plus the half diameter to its platen
    assert membrane.free_height(9e-3, 1e-3, 5) == pytest.approx(6e-3)
    assert membrane.free_height(9e-3, 1e-3, 5) + 2 * (1e-3 + 0.5e-3) == pytest.approx(9e-3)
