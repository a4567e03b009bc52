"""The periodic cell without a solver: spec rules, plan, placement, the cell servo rule, the
LIGGGHTS deck's form of that rule, and how the parser reads a cell."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

from orchestrator.control import cell
from orchestrator.engines.liggghts.periodic import servo_expressions
from orchestrator.parse.table import canonical_table, minimum_image, periodic_as_raw
from orchestrator.plan.build import make_plan
from orchestrator.plan.packing import place_random_periodic
from orchestrator.spec.loading import load_spec, spec_to_dict
from orchestrator.spec.model import Spec

from .conftest import ROOT

PERIODIC = ROOT / "configs" / "smoke_periodic.yaml"


def _data() -> dict:
    return spec_to_dict(load_spec(PERIODIC))


def _refused(data: dict, key: str) -> str:
    with pytest.raises(Exception) as info:
        Spec.model_validate(data)
    assert key in str(info.value)
    return str(info.value)


def test_periodic_spec_needs_width_and_refuses_cylinder_keys():
    data = _data()
    data["sample"]["width"] = None
    _refused(data, "sample.width")
    data = _data()
    data["sample"]["diameter"] = 0.012
    _refused(data, "sample.diameter")
    data = _data()
    data["sample"]["generation"]["method"] = "gravity"
    _refused(data, "gravity")
    data = _data()
    data["contact"]["wall"]["platen_friction"] = 0.2
    _refused(data, "platen_friction")


def test_a_cylinder_refuses_width():
    data = spec_to_dict(load_spec(ROOT / "configs" / "smoke.yaml"))
    data["sample"]["width"] = 0.01
    _refused(data, "sample.width")


def test_plan_of_a_cell_is_its_box_with_the_equivalent_radius_and_cell_gains():
    spec = load_spec(PERIODIC)
    plan = make_plan(spec)
    w, h = spec.sample.width, spec.sample.height
    assert plan.boundary == "periodic"
    assert plan.box == [0.0, w, 0.0, w, 0.0, h]
    assert math.isclose(math.pi * plan.radius0**2, w * w)  # V = π R² h is the cell volume
    assert plan.cell_gain > 0 and plan.cell_integral == pytest.approx(0.1)
    # the default cap: 10 times the shear rate, at least the rate of I = 1e-3
    assert plan.cell_max_rate == pytest.approx(max(10 * plan.strain_rate, plan.strain_rate / plan.inertia_number * 1e-3))
    assert plan.lame_step == 0.0 and plan.platen_gain == 0.0
    # the porosity sets the count in the cell's volume
    p = spec.particles
    assert plan.n_particles == round((1 - p.porosity) * w * w * h / p.mean_volume())


def test_placement_in_a_cell_has_no_overlap_through_the_faces():
    rng = np.random.default_rng(3)
    radii = rng.choice([0.9e-3, 1.0e-3, 1.1e-3], size=100)
    sides = (0.012, 0.012, 0.012)
    xyz = place_random_periodic(radii, sides, rng)
    assert ((xyz >= 0) & (xyz < np.array(sides))).all()
    i, j = np.triu_indices(len(radii), 1)
    gap = np.linalg.norm(minimum_image(xyz[i] - xyz[j], np.array(sides)), axis=1) - radii[i] - radii[j]
    assert gap.min() >= -1e-12


def test_cell_servo_sign_gain_and_limit():
    # too much stress extends the side, too little shortens it; proportional inside the limit
    rate, total = cell.pi_rate(1000.0, 0.0, 1e-4, 0.1, 10.0)
    assert rate == pytest.approx(1e-4 * (1000 + 0.1 * 1000)) and total == 1000.0
    assert cell.pi_rate(-1000.0, 0.0, 1e-4, 0.1, 10.0)[0] < 0
    assert cell.pi_rate(1e9, 0.0, 1e-4, 0.1, 10.0)[0] == 10.0


def test_cell_servo_does_not_wind_up_at_its_limit():
    servo = cell.CellServo(1e-4, 0.1, 1.0)
    for _ in range(200):  # a loose start: the stress far below the target for a long time
        rates = servo.rates([0.0, 0.0, 0.0], 1e5)
    assert rates == [-1.0, -1.0, -1.0]
    # the sum never asks for more than the limit: |gain integral S| <= max_rate
    assert all(abs(1e-4 * 0.1 * s) <= 1.0 + 1e-12 for s in servo.sums)
    # once the target is reached the output leaves the limit within a few intervals
    for _ in range(5):
        rates = servo.rates([1e5, 1e5, 1e5], 1e5)
    assert all(abs(r) < 1.0 for r in rates)
    # an error that unwinds the sum is always taken
    rate, total = cell.pi_rate(+5e4, -8e4, 1e-4, 0.1, 1.0)
    assert rate == 1.0 and total == pytest.approx(-8e4 + 5e4)


def test_cell_servo_leaves_prescribed_axes_alone():
    servo = cell.CellServo(1e-4, 0.1, 1.0)
    rates = servo.rates([2e5, 0.5e5, 3e5], 1e5, controlled=(True, True, False), prescribed=(0.0, 0.0, -0.3))
    assert rates[0] > 0 and rates[1] < 0 and rates[2] == -0.3 and servo.sums[2] == 0.0


def test_cell_isotropic_stop_and_axial_rate():
    calm = 0.001
    assert cell.cell_isotropic_done([1.01e5, 0.99e5, 1.0e5], 1e5, 0.02, calm, 0.02)
    assert not cell.cell_isotropic_done([1.03e5, 1.0e5, 1.0e5], 1e5, 0.02, calm, 0.02)
    assert not cell.cell_isotropic_done([1.0e5] * 3, 1e5, 0.02, 0.5, 0.02)
    # dh/dt = -rate h0 whatever the current height
    assert cell.axial_rate(2.0, 1, 0.01, 0.008) * 0.008 == pytest.approx(-2.0 * 0.01)
    assert cell.axial_rate(2.0, -1, 0.01, 0.008) > 0


def _deck_value(expression: str, values: dict[str, float]) -> float:
    """A LIGGGHTS equal-style expression of the deck evaluated in Python (same operators)."""
    python = re.sub(r"v_(\w+)", lambda m: repr(values[m.group(1)]), expression)
    return float(eval(python, {"abs": abs}))  # noqa: S307 (our own generated expression)


@pytest.mark.parametrize("error,total", [(2e4, 0.0), (-3e4, 1e5), (5e6, 0.0), (-2e5, -3e7), (1e3, -2e4)])
def test_the_liggghts_deck_evaluates_the_same_rule(error, total):
    plan = make_plan(load_spec(PERIODIC))
    expressions = servo_expressions(plan)
    values = {"ex": error, "Sx": total}
    values["Sx"] = _deck_value(expressions["accept_sum"]["x"], values)
    values["Sx"] = _deck_value(expressions["limit_sum"]["x"], values)
    rate = _deck_value(expressions["rate"]["x"], values)
    expected, expected_sum = cell.pi_rate(error, total, plan.cell_gain, plan.cell_integral, plan.cell_max_rate)
    assert rate == pytest.approx(expected, rel=1e-12, abs=1e-15)
    assert values["Sx"] == pytest.approx(expected_sum, rel=1e-12, abs=1e-9)


def test_a_cell_is_read_as_the_cylinder_of_its_volume():
    cell_table = pd.DataFrame({"step": [0.0, 100.0], "lx": [0.010, 0.0102], "ly": [0.011, 0.0111],
                               "lz": [0.012, 0.0114], "sxx": [1.0e5, 1.01e5], "syy": [1.0e5, 0.97e5],
                               "szz": [1.0e5, 2.5e5], "sxy": [0.0, 1.0], "sxz": [0.0, 2.0], "syz": [0.0, 3.0],
                               "contact_ends": [1000.0, 990.0], "force_sq_sum": [1e-6, 2e-6],
                               "kinetic_energy": [1e-9, 2e-9]})
    raw = periodic_as_raw(cell_table)
    r0 = math.sqrt(0.010 * 0.011 / math.pi)
    table = canonical_table(raw, "shear", h0=0.012, r0=r0, dt=1e-6, solid_volume=0.6 * 0.010 * 0.011 * 0.012,
                            n_particles=300, sigma3=1e5, d_mean=2e-3, m_mean=1e-5)
    v0, v1 = 0.010 * 0.011 * 0.012, 0.0102 * 0.0111 * 0.0114
    assert table["eps_v"].iloc[1] == pytest.approx((v0 - v1) / v0, rel=1e-12)
    assert table["eps_a"].iloc[1] == pytest.approx((0.012 - 0.0114) / 0.012)
    assert table["sigma_a"].iloc[1] == pytest.approx(2.5e5) and table["sigma_r"].iloc[1] == pytest.approx(0.99e5)
    assert table["porosity"].iloc[0] == pytest.approx(0.4)


def test_the_fcc_packing_file_is_the_lattice_of_touching_spheres():
    from orchestrator.plan.packing import fcc_lattice

    frame = pd.read_csv(ROOT / "configs" / "packings" / "fcc_108.csv")
    centres, side = fcc_lattice(3, 2.0e-3)
    assert np.allclose(frame[["x", "y", "z"]].to_numpy(), centres, rtol=0, atol=1e-15)
    spec = load_spec(ROOT / "configs" / "fcc_check.yaml")
    assert spec.sample.width == pytest.approx(side, rel=1e-15)
    i, j = np.triu_indices(len(centres), 1)
    distance = np.linalg.norm(minimum_image(centres[i] - centres[j], np.array([side] * 3)), axis=1)
    assert distance.min() == pytest.approx(2.0e-3, rel=1e-12)  # touching, none overlapping
    assert np.sum(np.isclose(distance, 2.0e-3, rtol=1e-9)) == 6 * len(centres)  # 12 contacts each


def test_the_diagnosis_offers_no_platen_or_membrane_effect_for_a_cell():
    from orchestrator.diagnose.effects import default_candidates

    usable, skipped = default_candidates(load_spec(ROOT / "configs" / "cross_engine_periodic.yaml"))
    names = {e.name for e in usable}
    assert "rolling_resistance" in names
    assert not names & {"platen_friction", "membrane_restraint", "membrane_boundary"}
    assert "periodic" in skipped["membrane_restraint"] and "platens" in skipped["platen_friction"]
