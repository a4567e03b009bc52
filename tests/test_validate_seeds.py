"""bench/validate_seeds.py without solvers: what each case runs, and how the page's cells are
computed from member figures (Mohr–Coulomb φ through the origin, differences, the half-rate test)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench import _seed_records as seed_records  # noqa: E402
from bench import validate_seeds as vs  # noqa: E402
from orchestrator.core import provenance  # noqa: E402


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
    return vs.MemberResult("s000-lame-liggghts", packing, factor, sigma3, "run", Path("/nonexistent"), "finished",
                           figures)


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
               vs.MemberResult(case.key, 0, 1.0, 1.2e5, "run", None, "not run")]
    cells = vs.case_rows(case, members)
    assert cells["phi"] == "not run" and cells["half_rate"] == "not run"
    assert cells["runs"] == "2 of 3 finished"


def _table(n: int) -> pd.DataFrame:
    eps = np.linspace(0.0, 0.2, n)
    q = 1e5 * np.sin(np.pi * eps / 0.2 * 0.7) + np.where(np.arange(n) == 777, 5e4, 0.0)  # a spike at row 777
    return pd.DataFrame({"step": np.arange(n) * 100, "stage": "shear", "eps_a": eps, "eps_v": -eps / 4, "q": q,
                         "p": 1e5 + q / 3, "sigma_a": 1e5 + q, "sigma_r": 1e5, "unbalanced": 0.01})


def test_a_record_keeps_the_peak_and_stands_only_for_the_same_inputs(tmp_path):
    table = _table(5000)
    thin = seed_records.thinned(table)
    assert len(thin) <= seed_records.ROWS and thin["q"].max() == table["q"].max()  # the peak row is kept
    assert list(thin.columns) == list(seed_records.COLUMNS)
    stamp = provenance.collect(ROOT)
    digest = seed_records.inputs_digest({"in.triaxial": "run 100\n"})
    seed_records.write(tmp_path, "s-p1-m01-abc", digest, {"q_peak": 1.5e5}, table, stamp)
    figures, kept, recorded = seed_records.read(tmp_path, "s-p1-m01-abc", digest)
    assert figures == {"q_peak": 1.5e5} and recorded["commit"] == stamp.commit
    assert kept["q"].max() == pytest.approx(table["q"].max())
    other = seed_records.inputs_digest({"in.triaxial": "run 200\n"})
    assert seed_records.read(tmp_path, "s-p1-m01-abc", other) is None  # another deck: not this run
    assert seed_records.prune(tmp_path, {"s-p1-m01-abc"}) == []
    assert seed_records.prune(tmp_path, set()) == ["s-p1-m01-abc"] and not list(tmp_path.iterdir())


def test_a_member_with_a_record_and_no_run_directory_is_finished_and_not_run_again(tmp_path):
    case = vs.BY_KEY["s004-lame-liggghts"]
    member = case.series(0).members[0]
    records, runs = tmp_path / "records", tmp_path / "runs"
    name = vs.member_path(runs, member).name
    digest = seed_records.inputs_digest(vs.render_spec(member.spec).files)
    figures = {"sigma1": 1.4e5, "sigma3": 5e4, "q_peak": 9e4, "eps_a_peak": 0.03, "phi_peak": 28.0,
               "eps_a_end": 0.15, "solver_seconds": 3.0e3, "n_grains": 4636, "last_step": 10**6}
    seed_records.write(records, name, digest, figures, _table(100), provenance.collect(ROOT))
    assert vs.recorded(member, runs, records)
    assert not vs.recorded(case.series(0).members[1], runs, records)
    results = vs.collect(case, runs, 1, 1000, records, provenance.collect(ROOT))
    first = next(r for r in results if r.name == name)
    assert first.state == "finished (record)" and first.figures["phi_peak"] == 28.0 and first.run_dir is None
    assert [r.state for r in results if r.name != name] == ["not run"] * 3
    assert name in "\n".join(vs.cost_rows({case.key: results}))
