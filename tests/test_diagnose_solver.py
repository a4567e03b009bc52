"""ctt synth + ctt diagnose on tiny real LIGGGHTS samples: a hidden effect is named and the gap
shrinks; data without a hidden effect need none. Both cases share one runs root (the base runs
are cached), three confining pressures each."""

from __future__ import annotations

import json
import shutil
import time

import pytest

from orchestrator.cli.main import main
from orchestrator.spec.loading import load_spec

from .conftest import SMOKE, needs_liggghts

pytestmark = [pytest.mark.solver, needs_liggghts]

SIGMA3 = ["60e3", "100e3", "140e3"]


@pytest.fixture(scope="module")
def runs_root(tmp_path_factory):
    return tmp_path_factory.mktemp("diagnose_runs")


def _synth_and_diagnose(tmp_path, runs_root, effect):
    data, truth_dir = tmp_path / "data", tmp_path / "truth"
    truth_dir.mkdir()
    args = ["synth", "--spec", str(SMOKE), "--sigma3", *SIGMA3, "--noise", "q=1%,eps_v=1e-4,corr=0.01",
            "--out", str(data), "--truth", str(truth_dir / "truth.json"), "--runs-dir", str(runs_root),
            "--workers", "2"]
    if effect:
        args += ["--effect", effect]
    assert main(args) == 0
    truth = json.loads((truth_dir / "truth.json").read_text())
    base = load_spec(SMOKE)
    assert truth["seed"] != base.seed and truth["particle_counts"][0] > 1.5 * 389  # another packing, more grains
    shutil.rmtree(truth_dir)  # diagnose never reads the truth
    files = sorted(str(p) for p in data.glob("*.csv"))
    assert len(files) == len(SIGMA3)
    start = time.perf_counter()
    out = tmp_path / "out"
    assert main(["diagnose", "--spec", str(SMOKE), "--measured", *files, "--out", str(out),
                 "--runs-dir", str(runs_root), "--workers", "2", "--gap-seeds", "8"]) == 0
    record = json.loads((out / "diagnosis.json").read_text())
    print(f"\n{effect or 'no effect'}: {record['verdict']}: {record['message']}; runs {record['runs']['started']} "
          f"started / {record['runs']['reused']} reused, {time.perf_counter() - start:.0f} s; "
          f"q gap shrink {record['gaps']['q_gap_shrink_vs_calibrated']:.2f}")
    assert (out / "report.html").is_file() and (out / "calibrated.yaml").is_file()
    return out, record


def _interval(record, name):
    """(low, high) of a fitted parameter's 95 % interval, which holds the fitted value."""
    row = next(r for r in record["fitted"] if r["name"] == name)
    interval = row["interval"]
    print(f"{name} = {row['final']:.4g}, 95 % interval [{interval['low']:.4g}, {interval['high']:.4g}]")
    assert interval["low"] <= row["final"] <= interval["high"]
    return interval["low"], interval["high"]


def test_hidden_rolling_resistance_is_named_and_the_gap_shrinks(tmp_path, runs_root):
    out, record = _synth_and_diagnose(tmp_path, runs_root, "rolling_resistance=0.15")
    assert record["verdict"] == "effect" and record["named_effects"] == ["rolling_resistance"]
    gaps = record["gaps"]["rms_q"]
    assert gaps["final"]["all"] <= 0.5 * gaps["base"]["all"]  # the q gap of the calibrated base halves at least
    assert record["runs"]["gap_seeds"] == 8  # the gaps compare means over 8 seeds (the decision's 4 and 4 fresh)
    extended = load_spec(out / "extended.yaml")
    assert extended.contact.rolling_friction and extended.contact.rolling_friction > 0
    rolling = next(c for c in record["candidates"] if c["effect"] == "rolling_resistance")
    assert rolling["status"] == "accepted" and rolling["delta_bic"] <= -6
    assert rolling["loo_extended"] < rolling["loo_base"]
    html = (out / "report.html").read_text()
    assert "rolling resistance" in html and "curves_synth_060kPa.png" in html
    assert record["runs"]["started"] > 0
    # issue 22: both parameters of the friction-rolling valley come back inside their 95 % intervals
    # (the truth: the smoke spec's friction, rolling friction 0.15; measured friction 0.317 in
    # [0.262, 0.669], rolling friction 0.105 in [0.045, ≥ 0.2]), the trade-off is stated, and
    # the 140 kPa test, left out of a refit of both models, is predicted closer by the extended one
    low, high = _interval(record, "friction")
    assert low <= load_spec(SMOKE).contact.friction <= high
    low, high = _interval(record, "rolling_friction")
    assert low <= 0.15 <= high
    assert record["intervals"]["checks"] > 0
    assert [r["names"] for r in record["intervals"]["regions"]] == [["friction", "rolling_friction"]]
    holdout = record["holdout"]
    assert holdout["tests"] == ["synth_140kPa"] and holdout["rms_q"]["final"] < holdout["rms_q"]["base"]


def test_no_hidden_effect_needs_none(tmp_path, runs_root):
    out, record = _synth_and_diagnose(tmp_path, runs_root, None)
    assert record["verdict"] == "none_needed" and record["named_effects"] == []
    assert not (out / "extended.yaml").exists()
    assert all(c["status"] != "accepted" for c in record["candidates"])
    assert record["runs"]["reused"] > 0  # the base runs of the first case were reused
    _interval(record, "friction")  # (the truth's sample has twice the grains: its strength is not the
    # smoke sample's at the same friction, so the base's fitted friction need not hold 0.3)
    assert record["holdout"] is None  # no effect named: nothing to predict
