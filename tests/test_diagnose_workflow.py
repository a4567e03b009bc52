"""The whole diagnosis (calibration, probes, ranking, refits, confirmation, decision, report) on an
analytic stand-in for the DEM: fast, solver-free, with known truth. The stand-in reads the very
specs the workflow builds (so the parameter and effect mappings are exercised), and adds
seed-dependent correlated noise like a small packing."""

from __future__ import annotations

import json

import numpy as np
import pytest

import orchestrator.diagnose.workflow as workflow
from orchestrator.diagnose.decision import bound_notes, is_rival, prefer_within_priors
from orchestrator.diagnose.observation import Curve
from orchestrator.diagnose.parameters import base_parameters
from orchestrator.diagnose.report import write_report
from orchestrator.diagnose.synth import write_measured
from orchestrator.core.errors import SpecError
from orchestrator.spec.model import Spec
from orchestrator.spec.loading import load_spec

from .conftest import SMOKE
from .diagnose_curves import EPS, AnalyticEvaluator, analytic_curve
from .diagnose_curves import measured_files as _measured

@pytest.fixture
def analytic(monkeypatch):
    monkeypatch.setattr(workflow, "Evaluator", AnalyticEvaluator)
    monkeypatch.setattr(workflow, "_slowest", lambda predictions: 1.0)


def test_hidden_rolling_is_named_and_the_gap_shrinks(tmp_path, analytic):
    base = load_spec(SMOKE)
    result = workflow.diagnose(base, _measured(tmp_path, base, 0.08), tmp_path / "runs")
    assert result.verdict == "effect" and result.accepted == ["rolling_resistance"], result.message
    assert result.theta_final["rolling_friction"] > 0.02
    record = write_report(result, tmp_path / "out")
    assert record["gaps"]["q_gap_shrink_vs_calibrated"] > 0.5
    assert (tmp_path / "out" / "extended.yaml").is_file()
    assert load_spec(tmp_path / "out" / "extended.yaml").contact.rolling_friction > 0.02
    saved = json.loads((tmp_path / "out" / "diagnosis.json").read_text())
    assert saved["named_effects"] == ["rolling_resistance"] and saved["runs"]["started"] == result.runs["started"]
    by_name = {c.effect.name: c for c in result.candidates}
    assert by_name["rolling_resistance"].status == "accepted"
    assert by_name["size_dispersion"].status != "accepted" and by_name["stiffness_ratio"].status != "accepted"


def test_no_hidden_effect_needs_none(tmp_path, analytic):
    base = load_spec(SMOKE)
    result = workflow.diagnose(base, _measured(tmp_path, base, 0.0), tmp_path / "runs")
    assert result.verdict == "none_needed" and result.accepted == [], result.message
    write_report(result, tmp_path / "out")
    assert not (tmp_path / "out" / "extended.yaml").exists()


def test_an_effect_missing_from_the_library_is_not_claimed(tmp_path, analytic):
    base = load_spec(SMOKE)
    result = workflow.diagnose(base, _measured(tmp_path, base, 0.08), tmp_path / "runs",
                               workflow.Options(exclude=["rolling_resistance"]))
    assert "rolling_resistance" not in result.accepted
    assert not (result.verdict == "effect" and result.confidence == "high"), result.message


def test_the_gaps_are_measured_on_more_seeds_and_the_decision_stays(tmp_path, analytic):
    """With an effect named, the base and the final model are rerun on fresh seeds for the gaps: the
    curves of the report are means over gap_seeds seeds, the noise floor of the gaps falls with K,
    and the decision (made on the decision's seeds) is the same as without the rerun."""
    base = load_spec(SMOKE)
    files = _measured(tmp_path, base, 0.08)
    few = workflow.diagnose(base, files, tmp_path / "runs_a", workflow.Options(gap_seeds=0))
    many = workflow.diagnose(base, files, tmp_path / "runs_b", workflow.Options(gap_seeds=8))
    assert many.accepted == few.accepted == ["rolling_resistance"]
    assert many.chi2 == pytest.approx(few.chi2)
    k = few.runs["gap_seeds"]
    assert k == 4 and many.runs["gap_seeds"] == 8
    for stage in ("base", "final"):
        assert [len(block) for block in few.predictions[stage].curves] == [k] * 3
        assert [len(block) for block in many.predictions[stage].curves] == [8] * 3
    assert many.runs["started"] == few.runs["started"] + 2 * 3 * (8 - k)
    rows = many.layout.mask(kind="q")
    assert np.mean(many.noise_of_gaps.sigma[rows]) < np.mean(few.noise_of_gaps.sigma[rows])
    assert not np.allclose(many.vectors["final"], few.vectors["final"])  # the means moved with the new seeds


def test_pairs_try_the_two_best_effects_together_and_keep_the_single_true_one(tmp_path, analytic):
    """--pairs refits the two best accepted effects together against the best one refined as long;
    on data with one hidden effect the pair must not win, and the named effect stays that one."""
    base = load_spec(SMOKE)
    result = workflow.diagnose(base, _measured(tmp_path, base, 0.08), tmp_path / "runs", workflow.Options(pairs=True))
    assert result.pair is not None and set(result.pair["effects"]) == {"rolling_resistance", "membrane_restraint"}
    assert not result.pair["accepted"] and result.pair["delta_bic"] > -6
    assert result.verdict == "effect" and result.accepted == ["rolling_resistance"]
    record = write_report(result, tmp_path / "out")
    assert record["pair"]["effects"] == result.pair["effects"]


def test_a_refit_on_the_bound_of_a_prior_is_noted():
    """Measured: with five refit iterations, hidden rolling resistance was 'explained' by membrane
    restraint with friction at its 2.0 bound and E_m t_m at 2000 N/m; such a fit must say so."""
    from orchestrator.diagnose.effects import LIBRARY

    base = load_spec(SMOKE)
    params = {p.name: p for p, _ in base_parameters(base)}
    effect = LIBRARY["membrane_restraint"].parameter
    params[effect.name] = effect
    names = ["friction", "stiffness", effect.name]
    lo = np.array([params["friction"].to_x(0.05), params["stiffness"].to_x(2e4), 0.0])
    hi = np.array([params["friction"].to_x(2.0), params["stiffness"].to_x(5e5), 1.0])
    pinned = np.array([hi[0], 0.5 * (lo[1] + hi[1]), 1.0])
    notes = bound_notes(names, pinned, lo, hi, params)
    assert len(notes) == 2 and notes[0].startswith("friction ends on the upper bound of its prior (2)")
    assert "membrane_em_tm ends on the upper bound" in notes[1]
    inside = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.0])  # the effect at its null value: fine
    assert bound_notes(names, inside, lo, hi, params) == []


def test_an_effect_whose_fit_ends_on_its_prior_bound_is_named_with_low_confidence(tmp_path, analytic, monkeypatch):
    """Hidden rolling resistance μr 0.08 with the prior cut to 0–0.03: the refit pins μr at 0.03 (it fits 0.045 without the cut).
    The effect still helps, but a value that the data pull past the prior is no confident claim,
    even when χ² would pass (the fit limit is lifted here to isolate the rule)."""
    from dataclasses import replace

    from orchestrator.diagnose.effects import LIBRARY

    base = load_spec(SMOKE)
    files = _measured(tmp_path, base, 0.08)
    rolling = LIBRARY["rolling_resistance"]
    monkeypatch.setitem(LIBRARY, "rolling_resistance", replace(rolling, parameter=replace(rolling.parameter, hi=0.03)))
    others = [name for name in LIBRARY if name != "rolling_resistance"]
    result = workflow.diagnose(base, files, tmp_path / "runs", workflow.Options(gap_seeds=0, exclude=others,
                                                                                    fit_limit=100.0))
    by_name = {c.effect.name: c for c in result.candidates}
    assert by_name["rolling_resistance"].bound_notes, by_name["rolling_resistance"].reasons
    assert result.verdict == "effect" and result.accepted[0] == "rolling_resistance", result.message
    assert result.confidence == "low" and "prior bound of rolling_friction" in result.message
    assert "above" not in result.message  # low for the bound alone


def test_an_explanation_within_the_priors_is_preferred_to_one_on_a_bound():
    """Measured on hidden rolling resistance: membrane restraint had the lower χ², but only with
    friction at 1 and E_m t_m at 2000 N/m (both prior bounds); rolling resistance fitted inside
    its priors. The one within the priors comes first; among equals, the lower χ²."""
    chi2 = {"membrane_restraint": 128.0, "rolling_resistance": 299.0, "size_dispersion": 150.0}
    pinned = {"membrane_restraint": True, "rolling_resistance": False, "size_dispersion": False}
    assert prefer_within_priors(list(chi2), chi2, pinned) == [
        "size_dispersion", "rolling_resistance", "membrane_restraint"]
    assert prefer_within_priors(list(chi2), chi2, {}) == [
        "membrane_restraint", "size_dispersion", "rolling_resistance"]


def test_a_runner_up_on_a_prior_bound_is_no_rival_to_a_fit_within_the_priors():
    """Only a runner-up whose fit stays within its priors, or a first that needs a bound too, can
    make the verdict ambiguous."""
    bound = ["friction ends on the upper bound of its prior (1)"]
    assert not is_rival([], bound)
    assert is_rival([], []) and is_rival(bound, bound) and is_rival(bound, [])


def _size_bias(spec: Spec, d_ref: float) -> np.ndarray:
    """A bias that shrinks with the sample: a small sample's early hump (no model parameter makes it)."""
    return 0.4 * spec.stages.isotropic.sigma3 * (d_ref / spec.sample.diameter) ** 3 * np.sin(np.pi * EPS / EPS[-1])


class SizedEvaluator(AnalyticEvaluator):
    """The analytic model with a response that depends on the sample's size."""

    def evaluate(self, thetas, label="batch", seeds=None, tests=None):
        out = super().evaluate(thetas, label, seeds, tests)
        for pred in out:
            for block, test in zip(pred.curves, tests if tests is not None else self.tests):
                spec = self.spec(pred.theta, test, self.seeds[0])
                for i, c in enumerate(block):
                    block[i] = Curve(c.eps_a, c.q + _size_bias(spec, self.base.sample.diameter), c.eps_v)
        return out


def test_the_resolution_discrepancy_keeps_a_size_bias_from_counting_as_missing_physics(tmp_path, monkeypatch):
    """Measured on a sample of twice the grains, with no effect hidden, a model whose response
    depends on its sample size misses the data by its size bias: with the resolution term (the
    model rerun 1.26 times larger) no effect is needed; without it the bias reads as a gap."""
    monkeypatch.setattr(workflow, "Evaluator", SizedEvaluator)
    monkeypatch.setattr(workflow, "_slowest", lambda predictions: 1.0)
    base = load_spec(SMOKE)
    files = []
    for s3 in (60e3, 100e3, 140e3):
        truth = base.model_copy(update={"seed": 999, "sample": base.sample.model_copy(
            update={"diameter": base.sample.diameter * 1.26, "height": base.sample.height * 1.26}),
            "stages": base.stages.model_copy(update={"isotropic": base.stages.isotropic.model_copy(
                update={"sigma3": s3})})})
        curve = analytic_curve(truth, noise=0.7)
        curve = Curve(curve.eps_a, curve.q + _size_bias(truth, base.sample.diameter), curve.eps_v)
        path = tmp_path / f"m{int(s3 / 1e3)}.csv"
        write_measured(path, curve, s3, 0.005 * s3, 1e-4, "analytic truth, twice the grains")
        files.append(str(path))
    plain = workflow.diagnose(base, files, tmp_path / "runs_a", workflow.Options(resolution_scale=0))
    assert plain.verdict != "none_needed" and plain.runs["resolution"] is None
    aware = workflow.diagnose(base, files, tmp_path / "runs_b")
    assert aware.verdict == "none_needed", aware.message
    assert aware.runs["resolution"]["estimated"] and aware.noise.sigma_res is not None
    q_rows = aware.layout.mask(kind="q")
    assert float(np.max(aware.noise.sigma_res[q_rows])) > 0.03 * 60e3  # the bias is seen
    with pytest.raises(SpecError, match="--resolution-scale = 3: allowed: 0 \\(off\\) or 1.05 to 2"):
        workflow.diagnose(base, files, tmp_path / "runs_c", workflow.Options(resolution_scale=3))
