"""summary.json describes itself (issue 21 item 3): units for every value, the test's conditions,
a complete flag; status.json's times in one format. The units agree with docs/outputs.md."""

from __future__ import annotations

import json
import re
from datetime import datetime

import numpy as np
import pytest

from orchestrator.analysis.units import CONDITION_UNITS, METRIC_UNITS
from orchestrator.results import SUMMARY_SCHEMA

from .conftest import ROOT


def _documented_units() -> dict[str, str]:
    """key -> unit from docs/outputs.md's summary.json tables (a cell 'Pa, 1' gives one per key)."""
    text = (ROOT / "docs" / "outputs.md").read_text()
    section = text.split("## summary.json", 1)[1].split("## membrane.csv", 1)[0]
    out = {}
    for line in section.splitlines():
        if not line.startswith("| `"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        keys = re.findall(r"`([a-z0-9_]+)`", cells[0])
        units = [u.strip() for u in cells[1].split(",")]
        out.update(zip(keys, units * len(keys) if len(units) == 1 else units))
    return out


def test_the_documented_units_are_the_codes():
    assert _documented_units() == METRIC_UNITS


@pytest.mark.solver
def test_a_runs_summary_carries_units_conditions_and_completeness(engine_run):
    summary = json.loads((engine_run.path / "summary.json").read_text())
    plan = json.loads((engine_run.path / "plan.json").read_text())
    spec = engine_run.spec_data()
    assert summary["schema"] == SUMMARY_SCHEMA
    assert summary["complete"] is True and summary["reached_target_strain"] is True
    c = summary["conditions"]
    assert c["sigma3"] == spec["stages"]["isotropic"]["sigma3"] and c["engine"] == spec["engine"]
    assert c["n_grains"] == plan["n_particles"] and c["inertia_number"] == plan["inertia_number"]
    assert c["porosity_initial"] == summary["porosity_initial"] and 0.3 < c["porosity_initial"] < 0.5
    assert c["eps_a_reached"] == summary["eps_a_reached"] >= 0.95 * c["target_axial_strain"]
    assert c["solver_version"] and c["solver_version"] == engine_run.read_status()["solver_version"]
    assert c["boundary"] == "lame_wall" and c["ctt_version"]
    values = [k for k, v in summary.items() if k != "schema" and not isinstance(v, dict)]
    assert set(summary["units"]) == set(values) | set(c)  # every value has its unit, and nothing else
    assert summary["units"]["peak_q"] == "Pa" and summary["units"]["strain_rate"] == CONDITION_UNITS["strain_rate"]
    status = engine_run.read_status()
    times = [datetime.strptime(status[k], "%Y-%m-%dT%H:%M:%S%z") for k in ("created", "started", "updated")]
    assert times == sorted(times)


@pytest.mark.solver
def test_the_initial_tangent_is_at_least_the_secant_e50(engine_run):
    """On a hardening curve the initial tangent is the steepest: E_i >= E50 (issue 21 item 1),
    from the rows below a quarter of the peak, whose strain range the summary records."""
    summary = json.loads((engine_run.path / "summary.json").read_text())
    assert summary["youngs_modulus_initial"] >= summary["youngs_modulus_e50"] > 0
    points = summary["initial_fit_points"]
    assert 3 <= points <= 8
    table = engine_run.results()
    shear = table[table["stage"] == "shear"]
    eps = shear["eps_a"]
    fitted = shear[(eps >= summary["initial_fit_eps_a_min"] - 1e-12) & (eps <= summary["initial_fit_eps_a_max"] + 1e-12)]
    assert len(fitted) == points and summary["initial_fit_eps_a_max"] < 0.005  # within the first 0.5 %
    assert fitted["q"].iloc[:-1].max() <= 0.25 * summary["peak_q"]  # below a quarter of the peak
    slope = np.polyfit(fitted["eps_a"], fitted["q"], 1)[0]
    assert summary["youngs_modulus_initial"] == pytest.approx(slope, rel=1e-9)


@pytest.mark.solver
def test_results_parquet_is_the_csv_table(engine_run):
    """results.parquet (pyarrow, installed with the test tools) holds results.csv's table, typed."""
    import pandas as pd

    parquet = pd.read_parquet(engine_run.path / "results.parquet")
    csv = pd.read_csv(engine_run.path / "results.csv")
    assert list(parquet.columns) == list(csv.columns) and len(parquet) == len(csv)
    assert parquet["step"].dtype.kind == "i" and parquet["stage"].iloc[-1] == "shear"
    numeric = csv.select_dtypes("number").columns
    assert parquet[numeric].to_numpy() == pytest.approx(csv[numeric].to_numpy(), rel=1e-12, nan_ok=True)


def test_no_parquet_without_pyarrow(monkeypatch):
    import importlib.util

    import pandas as pd

    from orchestrator.results import parquet_bytes

    table = pd.DataFrame({"step": [0, 10], "q": [0.0, 1.5e3]})
    assert parquet_bytes(table)[:4] == b"PAR1"
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pyarrow" else real(name, *a))
    assert parquet_bytes(table) is None
