"""The 95 % intervals of the diagnosis (orchestrator.diagnose.intervals): the profile of χ² through
a surrogate of the runs, against analytic results, and their coverage of known truths on the
analytic stand-in for the DEM (issue 22: the local standard errors missed the truth by up to 15 of
themselves along the friction-rolling valley)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import orchestrator.diagnose.workflow as workflow
from orchestrator.diagnose.intervals import Surrogate, estimate
from orchestrator.diagnose.parameters import Parameter
from orchestrator.spec.loading import load_spec

from .conftest import SMOKE
from .diagnose_curves import AnalyticEvaluator, measured_files

LINEAR = {n: Parameter(n, n, -10.0, 10.0) for n in ("a", "b")}  # internal x = (v + 10) / 20


def _grid(n: int, half: float) -> np.ndarray:
    g = np.linspace(-half, half, n)
    return np.array([(u, v) for u in g for v in g])


def test_a_linear_model_gives_the_textbook_interval():
    """y = J x exactly: the profile's 95 % interval is x̂ ± sqrt(χ²₁(0.95) cov_ii)."""
    J = 40 * np.array([[3.0, 1.0], [1.0, 2.0], [0.5, -1.0]])
    x_true = np.array([0.5, 0.5])
    y_meas = J @ x_true
    w = np.ones(3)
    points = [(x, J @ x) for x in x_true + _grid(5, 0.05)]
    iv = estimate(points, ["a", "b"], LINEAR, x_true, y_meas, w, np.zeros(2), np.ones(2), np.full(2, 0.1), J,
                  n_eff=50.0)
    cov = np.linalg.inv(J.T @ J)
    for i, name in enumerate(("a", "b")):
        half = math.sqrt(3.841 * cov[i, i]) * 20  # internal to value units
        got = iv.intervals[name]
        assert got.low == pytest.approx(-half, rel=0.02) and got.high == pytest.approx(half, rel=0.02), (name, got)
        assert not (got.low_at_bound or got.high_at_bound)


def test_a_curved_valley_is_followed_where_the_local_model_is_narrow():
    """y = ((x1 − x0²)/ε, x0/σ), measured 0: the data pin x1 − x0² and x0 loosely, so the profile of
    x1 runs along the parabola up to x1 = χ²₁(0.95) σ² and down to −1.96 ε only; the local linear
    model at the minimum (J = [[0, 1/ε], [1/σ, 0]]) would give ±1.96 ε both ways."""
    eps, sig = 0.01, 0.2
    params = {n: Parameter(n, n, -1.0, 1.0) for n in ("x0", "x1")}  # internal u = (v + 1) / 2

    def y(u: np.ndarray) -> np.ndarray:
        x0, x1 = 2 * u - 1
        return np.array([(x1 - x0**2) / eps, x0 / sig])

    centre = np.array([0.5, 0.5])
    points = [(u, y(u)) for u in centre + _grid(9, 0.2)]
    prior = np.array([[0.0, 2 / eps], [2 / sig, 0.0]])
    iv = estimate(points, ["x0", "x1"], params, centre, np.zeros(2), np.ones(2), np.zeros(2), np.ones(2),
                  np.full(2, 0.3), prior, n_eff=100.0)
    x1 = iv.intervals["x1"]
    assert x1.high == pytest.approx(3.841 * sig**2, rel=0.15), x1
    assert x1.low == pytest.approx(-1.96 * eps, abs=0.5 * eps), x1
    assert iv.intervals["x0"].high == pytest.approx(1.96 * sig, rel=0.15)


def test_the_surrogate_reproduces_a_quadratic_response():
    """Within 2 % of the response's range: what is left is the ridges' pull of slope and curvature
    towards the prior (here 0)."""
    def f(x):
        return np.array([1 + 2 * x[0] - x[1] + 3 * x[0] * x[1], x[0] ** 2 - 0.5 * x[1] ** 2])

    points = [(x, f(x)) for x in _grid(4, 0.3)]
    s = Surrogate(points, np.full(2, 0.2), np.zeros((2, 2)))
    for x in (np.array([0.1, -0.2]), np.array([0.25, 0.25])):
        assert s.predict(x) == pytest.approx(f(x), abs=0.03)


@pytest.fixture
def analytic(monkeypatch):
    monkeypatch.setattr(workflow, "Evaluator", AnalyticEvaluator)
    monkeypatch.setattr(workflow, "_slowest", lambda predictions: 1.0)


CASES = [(rolling, friction) for rolling in (0.04, 0.08, 0.12) for friction in (0.3, 0.45)]


def test_the_intervals_cover_hidden_truths_on_the_analytic_stand_in(tmp_path, analytic):
    """Six hidden rolling resistances and frictions, each diagnosed on its own data: the true
    friction, stiffness and rolling friction lie inside the reported 95 % intervals far more often
    than within 1.96 local standard errors (measured: 17 of 18 against 11 of 18, the miss μr 0.12
    with μ 0.3, upper end 0.106; over bench/validate_intervals.py's 30 cases,
    docs/validation/intervals.md, the coverage is the issue's 90 % or more)."""
    base = load_spec(SMOKE)
    inside = within_se = total = 0
    for rolling, friction in CASES:
        case = tmp_path / f"r{rolling}-f{friction}"
        case.mkdir()
        result = workflow.diagnose(base, measured_files(case, base, rolling, friction), case / "runs",
                                   workflow.Options(gap_seeds=4))
        assert result.accepted == ["rolling_resistance"], (rolling, friction, result.message)
        assert result.intervals is not None and result.intervals.checks > 0
        truth = {"friction": friction, "stiffness": base.contact.kn, "rolling_friction": rolling}
        for name, interval in result.intervals.intervals.items():
            total += 1
            inside += interval.covers(truth[name])
            within_se += abs(result.theta_final[name] - truth[name]) <= 1.96 * result.final_stderr[name]
    assert total == 18
    assert inside >= 15 and inside > within_se, (inside, within_se)


def test_a_correlated_pair_gets_its_joint_region_and_words(tmp_path, analytic):
    base = load_spec(SMOKE)
    result = workflow.diagnose(base, measured_files(tmp_path, base, 0.12, 0.45), tmp_path / "runs")
    regions = result.intervals.regions  # measured ρ −0.82
    assert [r.names for r in regions] == [("friction", "rolling_friction")], result.intervals.correlation
    region = regions[0]
    assert abs(region.rho) > 0.8 and 0.0 <= region.delta.min() < region.threshold  # the best fit lies inside
    assert (region.delta <= region.threshold).any() and (region.delta > region.threshold).any()
    assert "the data pin down friction" in region.words and "would separate them" in region.words
    from orchestrator.diagnose.report import write_report

    record = write_report(result, tmp_path / "out")
    assert (tmp_path / "out" / "joint_friction_rolling_friction.png").is_file()
    rows = {r["name"]: r for r in record["fitted"]}
    interval = rows["rolling_friction"]["interval"]
    assert interval["low"] <= rows["rolling_friction"]["final"] <= interval["high"] and interval["low"] < interval["high"]
    html = (tmp_path / "out" / "report.html").read_text()
    assert "Trade-offs" in html
    # issue 22 item 3: the highest σ3, left out of a refit of both models and run there; the
    # extended model predicts it closer than the base (the stand-in's rolling resistance raises the
    # large-strain strength, which friction alone cannot match at another σ3)
    holdout = result.holdout
    assert holdout is not None and holdout.sigma3 == 140e3 and holdout.seeds >= 2
    assert "rolling_friction" in holdout.theta_final and "rolling_friction" not in holdout.theta_base
    assert holdout.rms_q["final"] < holdout.rms_q["base"], holdout.rms_q
    assert record["holdout"]["final_better"] and "The left-out test" in html


def test_an_effect_that_does_not_predict_the_left_out_test_loses_its_high_confidence():
    from orchestrator.diagnose.holdout import Holdout, judged
    from orchestrator.diagnose.verdict import Verdict

    verdict = Verdict("effect", "high", "rolling resistance.", ["rolling_resistance"])
    worse = Holdout(["m140"], 140e3, {"friction": 0.5}, {"friction": 0.4, "rolling_friction": 0.1},
                    {"base": 5e3, "final": 6e3}, {"base": 1e-3, "final": 1e-3}, 4)
    lowered = judged(verdict, worse)
    assert lowered.confidence == "low" and "does not predict the left-out test (m140" in lowered.message
    assert lowered.named == verdict.named and lowered.verdict == "effect"
    better = Holdout(["m140"], 140e3, {}, {}, {"base": 6e3, "final": 5e3}, {"base": 1e-3, "final": 1e-3}, 4)
    assert judged(verdict, better) is verdict and judged(verdict, None) is verdict
