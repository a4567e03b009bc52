"""LIGGGHTS and YADE on identical grains (one packing file imported by both), linear contacts,
same kn, ks, μ and damping: the responses must agree (issue 3's tolerances), and `ctt compare`
must report exactly the numbers recomputed from the two tables."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from orchestrator.analysis.curves import summarize

from .conftest import ROOT, needs_liggghts, needs_yade

pytestmark = [pytest.mark.solver, needs_liggghts, needs_yade]
CROSS = ROOT / "configs" / "cross_engine.yaml"


@pytest.fixture(scope="module")
def both_runs(tmp_path_factory):
    from orchestrator.api import run_spec

    runs = tmp_path_factory.mktemp("cross")
    return {engine: run_spec(CROSS, runs, engine=engine, quiet=True) for engine in ("liggghts", "yade")}


def _shear(run) -> pd.DataFrame:
    table = pd.read_csv(run.path / "results.csv")
    return table[table["stage"] == "shear"]


def _at(shear: pd.DataFrame, column: str, eps_a: float) -> float:
    return float(np.interp(eps_a, shear["eps_a"], shear[column]))


def test_both_engines_start_from_the_same_grains(both_runs):
    plans = {e: json.loads((r.path / "plan.json").read_text()) for e, r in both_runs.items()}
    assert plans["liggghts"]["n_particles"] == plans["yade"]["n_particles"] == 389
    assert plans["liggghts"]["timestep"] == plans["yade"]["timestep"]


def test_engines_agree_on_moduli_strength_and_dilatancy(both_runs):
    lig, yad = (summarize(pd.read_csv(both_runs[e].path / "results.csv")) for e in ("liggghts", "yade"))
    sl, sy = _shear(both_runs["liggghts"]), _shear(both_runs["yade"])
    assert yad["youngs_modulus_initial"] == pytest.approx(lig["youngs_modulus_initial"], rel=0.10)
    assert yad["peak_q"] == pytest.approx(lig["peak_q"], rel=0.10)
    assert _at(sy, "q", 0.05) == pytest.approx(_at(sl, "q", 0.05), rel=0.10)
    # εv at 5 %: 1.4 % and 1.7 % on the frictionless-compacted smoke sample (issue 19's generation);
    # 389 grains sheared from one packing diverge chaotically, the dilation most
    assert abs(_at(sy, "eps_v", 0.05) - _at(sl, "eps_v", 0.05)) < 0.004


def test_compare_report_numbers_equal_the_tables(both_runs, tmp_path):
    from orchestrator.report.compare import build_report

    runs = [both_runs["liggghts"].path, both_runs["yade"].path]
    report = build_report(runs, out_dir=tmp_path / "cmp")
    assert report["engines"] == ["liggghts", "yade"]
    values = {(row["metric"], row["engine"]): row for row in report["metrics"]}
    for engine, run in both_runs.items():
        shear = _shear(run)
        assert values[("peak_q", engine)]["value"] == pytest.approx(shear["q"].max(), rel=1e-12)
    ref, other = (_shear(both_runs["liggghts"])["q"].max(), _shear(both_runs["yade"])["q"].max())
    row = values[("peak_q", "yade")]
    assert row["abs_diff"] == pytest.approx(other - ref, rel=1e-9)
    assert row["rel_diff"] == pytest.approx((other - ref) / ref, rel=1e-9)
    assert (tmp_path / "cmp" / "report.html").stat().st_size > 0
