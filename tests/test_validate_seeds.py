"""bench/validate_seeds.py without solvers: what each case runs, and how the page's cells are
computed from member figures (Mohr–Coulomb φ through the origin, differences, the half-rate test)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench import validate_seeds as vs  # noqa: E402


def test_a_case_changes_only_engine_overrides_seed_and_rate():
    case = vs.BY_KEY["s000-membrane-yade"]
    base = vs.read_yaml(ROOT / "configs" / case.series_file)
    data = case.data(packing=2, inertia_factor=0.5)
    assert data["engine"] == "yade" and data["seed"] == base["seed"] + 2
    assert data["boundary"]["type"] == "membrane" and "youngs_modulus" not in data["boundary"]  # replaced, not merged
    assert data["stages"]["shear"]["inertia_number"] == pytest.approx(0.5 * 1.0e-3)
    assert data["name"] == "s000-membrane-yade-p3-I0.5"
    series = case.series(2, 0.5)
    assert [m.values[vs.SIGMA3] for m in series.members] == [max(case.pressures())]  # half rate: highest σ3 only
    assert [m.values[vs.SIGMA3] for m in case.series(0).members] == [5.0e4, 8.0e4, 1.2e5]


def test_every_case_builds_a_valid_series_with_distinct_run_names():
    names = set()
    for case in vs.CASES:
        for member in case.series(0).members + case.series(1).members + case.series(0, 0.5).members:
            assert member.spec.engine == case.engine and member.spec.boundary.type == case.boundary
            names.add(member.spec.name)
    assert len(names) == sum(len(c.pressures()) * 2 + 1 for c in vs.CASES)


def _member(sigma3: float, phi_deg: float, packing: int = 0, factor: float = 1.0, q_scale: float = 1.0):
    """A finished member whose peak lies on an envelope through the origin with angle phi_deg."""
    s = math.sin(math.radians(phi_deg))
    sigma1 = sigma3 * (1 + s) / (1 - s)
    figures = {"sigma1": sigma1, "sigma3": sigma3, "q_peak": (sigma1 - sigma3) * q_scale, "eps_a_peak": 0.03,
               "phi_peak": phi_deg, "mc_porosity": 0.40, "mc_sd_eq3": 0.009, "porosity_table": 0.41,
               "max_normal_force": 5.0, "max_tangential_force": 0.5}
    return vs.MemberResult("s000-lame-liggghts", packing, factor, sigma3, Path("/nonexistent"), "finished", figures)


def test_cells_give_phi_its_spread_the_difference_and_the_half_rate_verdict():
    case = vs.BY_KEY["s000-lame-liggghts"]
    members = [_member(s3, 24.0) for s3 in (5e4, 8e4, 1.2e5)] + [_member(s3, 26.0, packing=1) for s3 in (5e4, 8e4, 1.2e5)]
    members.append(_member(1.2e5, 24.0, factor=0.5, q_scale=1.03))  # 3 % stronger at half the rate
    cells = vs.case_rows(case, members)
    assert cells["phi_mean"] == pytest.approx(25.0, abs=1e-6)
    assert cells["phi"].startswith("25 ± 1.4 (2)")
    assert vs._with_difference(cells, "phi", 25.0, 1) == cells["phi"] + "; Δ = +0"
    assert vs._with_difference(cells, "peak_strain", 0.02, 100).endswith("Δ = +1")
    assert "rate-dependent" in cells["half_rate"] and cells["half_rate"].startswith("3 %")
    assert cells["runs"] == "7 of 7 finished"


def test_a_packing_missing_a_pressure_gives_no_phi():
    case = vs.BY_KEY["s000-lame-liggghts"]
    members = [_member(5e4, 24.0), _member(8e4, 24.0),
               vs.MemberResult(case.key, 0, 1.0, 1.2e5, None, "not run")]
    cells = vs.case_rows(case, members)
    assert cells["phi"] == "not run" and cells["half_rate"] == "not run"
    assert cells["runs"] == "2 of 3 finished"
