"""The plan's parts, each on its own (sizes, contact law, time, servos, geometry), and make_plan
composing them."""

from __future__ import annotations

import math

import pytest

from orchestrator.plan.build import make_plan
from orchestrator.plan.contact import contact_law, pair_tables
from orchestrator.plan.gains import servo
from orchestrator.plan.geometry import GRAVITY_LOOSE_FRACTION, GROWTH_PACKING_MARGIN, geometry, wall_packing_fraction
from orchestrator.plan.sizes import grains
from orchestrator.plan.timing import (EARLY_ROWS, EARLY_STRAIN, GROWTH_PER_CRITICAL_STEP, SETTLE_DRAG_INTERVALS,
                                     SETTLE_MAX_OVERLAP, SETTLE_SPEED_FRACTION, schedule, shear_rate, time_step)
from orchestrator.spec.loading import load_spec, merge, parse_spec, spec_to_dict

from .conftest import SMOKE


def _with(update: dict):
    return parse_spec(merge(spec_to_dict(load_spec(SMOKE)), update))


def test_sizes_and_the_linear_contact_law():
    spec = _with({"particles": {"psd": [{"diameter": 2e-3, "fraction": 0.5}, {"diameter": 3e-3, "fraction": 0.5}],
                                "fraction_basis": "number"}, "contact": {"wall": {"kn": 3e5}}})
    g = grains(spec)
    assert g.wall_type == 3 and g.d_min == 2e-3 and g.d_max == 3e-3
    assert g.masses[0] == pytest.approx(2500 * math.pi / 6 * 8e-9)
    law = contact_law(spec, g)
    assert law.critical_timestep == pytest.approx(math.sqrt(g.masses[0] / 3e5))  # the stiffer wall sets it
    tables = pair_tables(spec, g, law)
    assert tables.kn == [1e5, 1e5, 3e5, 1e5, 1e5, 3e5, 3e5, 3e5, 3e5]
    zeta = spec.contact.damping.critical_ratio()
    assert tables.gamman[0] == pytest.approx(2 * zeta * math.sqrt(g.masses[0] / 2 * 1e5))
    assert tables.gamman[2] == pytest.approx(2 * zeta * math.sqrt(g.masses[0] * 3e5))  # the wall's mass is infinite
    assert tables.gamman[8] == 0.0


def test_time_rates_and_schedule():
    spec = _with({"stages": {"shear": {"unload_reload": {"at_axial_strain": 0.03, "amplitude": 0.005}}}})
    g = grains(spec)
    law = contact_law(spec, g)
    dt, notes = time_step(spec, law.critical_timestep)
    assert dt == pytest.approx(spec.numerics.timestep_fraction * law.critical_timestep) and notes == []
    rate, inertia = shear_rate(spec, g)
    assert inertia == spec.stages.shear.inertia
    assert rate * math.sqrt(g.m_mean / (spec.stages.isotropic.sigma3 * g.d_mean)) == pytest.approx(inertia)
    geo = geometry(spec, g)
    ctl = servo(spec, g, law.stiffness_ref, law.critical_timestep, dt, geo.radius0)
    stages = schedule(spec, g, geo, rate, dt, ctl.control_interval, ctl.crossing_time, ctl.max_wall_speed,
                      law.critical_timestep)
    assert [p["direction"] for p in stages.shear_phases] == [1, -1, 1]
    assert sum(p["chunks"] for p in stages.shear_phases) == stages.shear_chunks
    assert stages.shear_steps == stages.shear_chunks * ctl.control_interval
    assert stages.output_steps % ctl.control_interval == 0 and stages.snapshot_steps % stages.output_steps == 0
    # the dense first rows: 20 over the first 0.1 % (at most one per control interval), within phase 1
    per_row = EARLY_STRAIN / EARLY_ROWS / (rate * dt)
    assert stages.early_output_steps % ctl.control_interval == 0
    assert stages.early_output_steps == max(ctl.control_interval, math.ceil(per_row / ctl.control_interval)
                                            * ctl.control_interval)
    assert 0 < stages.early_chunks <= stages.shear_phases[0]["chunks"]
    # growth at its own rate, whatever the shear rate: 5e-4 ln r per critical step
    assert stages.growth_rate == pytest.approx(GROWTH_PER_CRITICAL_STEP / law.critical_timestep)
    faster = _with({"stages": {"shear": {"inertia_number": 1e-2}}})
    g2 = grains(faster)
    stages2 = schedule(faster, g2, geometry(faster, g2), shear_rate(faster, g2)[0], dt, ctl.control_interval,
                       ctl.crossing_time, ctl.max_wall_speed, law.critical_timestep)
    assert stages2.growth_steps == stages.growth_steps
    assert stages.settle_speed == pytest.approx(SETTLE_SPEED_FRACTION * g.d_mean * GROWTH_PER_CRITICAL_STEP
                                                / law.critical_timestep)
    assert stages.settle_overlap == pytest.approx(SETTLE_MAX_OVERLAP * g.d_min) and stages.settle_max_chunks > 0
    assert stages.settle_drag == pytest.approx([t.mass / (SETTLE_DRAG_INTERVALS * ctl.control_interval * dt)
                                                for t in g.sizes])


def test_an_overfilled_cylinder_grows_in_a_taller_column():
    """Seed 000's 2902 balls in 36 x 80 mm ask 0.611 where walls 11 grains apart admit 0.599
    (Benyahia & O'Neill): the grains grow in a column that holds them at 0.97 of that."""
    assert wall_packing_fraction(11.25) == pytest.approx(1 - (0.390 + 1.740 / 12.39**2))
    assert wall_packing_fraction(1e9) == pytest.approx(0.61)
    spec = _with({"particles": {"porosity": 0.36}})
    g = grains(spec)
    geo = geometry(spec, g)
    fraction = g.solid_volume / (math.pi * geo.radius0**2 * geo.column_height)
    assert geo.column_height > spec.sample.height
    assert fraction == pytest.approx(GROWTH_PACKING_MARGIN * wall_packing_fraction(2 * geo.radius0 / g.d_mean))
    loose = _with({"particles": {"porosity": 0.5}})
    assert geometry(loose, grains(loose)).column_height == loose.sample.height
    # a periodic cell has no wall: the bulk limit 0.61; an overfilled cell is grown taller
    data = merge(spec_to_dict(load_spec(SMOKE)), {"particles": {"porosity": 0.38},
                                                 "sample": {"diameter": None, "width": 0.012}})
    data["boundary"] = {"type": "periodic", "relaxation": 0.5}
    cell = parse_spec(data)
    g = grains(cell)
    geo = geometry(cell, g)
    assert geo.box[5] == geo.column_height > cell.sample.height
    assert g.solid_volume / (0.012**2 * geo.box[5]) == pytest.approx(GROWTH_PACKING_MARGIN * 0.61)


def test_servo_caps_the_lame_loop_gain_and_a_gravity_column_holds_the_grains():
    soft = _with({"boundary": {"youngs_modulus": 1e4, "relaxation": 1.0}})
    g = grains(soft)
    law = contact_law(soft, g)
    ctl = servo(soft, g, law.stiffness_ref, law.critical_timestep, 1e-7, soft.sample.diameter / 2)
    assert ctl.lame_relaxation < 1.0 and "Lamé loop gain" in ctl.notes[0]
    assert ctl.lame_relaxation * ctl.lame_compliance * ctl.modulus / (soft.sample.diameter / 2) == pytest.approx(2.0)
    gravity = _with({"sample": {"generation": {"method": "gravity"}}})
    g = grains(gravity)
    geo = geometry(gravity, g)
    reach = math.pi * (geo.radius0 - g.d_max / 2) ** 2
    assert geo.gravity
    assert geo.column_height == pytest.approx(g.solid_volume / (GRAVITY_LOOSE_FRACTION * reach) + g.d_max)
    assert geo.box[-1] > geo.column_height and geo.platen_half < geo.box[1]


def test_make_plan_composes_the_parts():
    spec = load_spec(SMOKE)
    plan = make_plan(spec)
    g = grains(spec)
    law = contact_law(spec, g)
    assert plan.n_particles == g.n and plan.critical_timestep == law.critical_timestep
    assert plan.timestep == time_step(spec, law.critical_timestep)[0]
    assert plan.neighbor_bin == g.d_max + plan.skin and plan.n_types == plan.wall_type == g.wall_type
    assert make_plan(spec, [(2e-3, 10)]).n_particles == 10

