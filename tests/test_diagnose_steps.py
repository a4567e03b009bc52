"""Each step of the diagnosis on its own (inputs, first batch, calibration, probes and ranking,
refits, decision, verdict, gaps), driven with the analytic stand-in for the DEM
(:class:`tests.diagnose_curves.AnalyticEvaluator`): solver-free, with known truth."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from orchestrator.core.errors import CttError, SpecError
from orchestrator.diagnose.baseline import observe, run_first_batch
from orchestrator.diagnose.calibration import calibrate
from orchestrator.diagnose.decision import add_seeds, decide_candidates, first_evidence
from orchestrator.diagnose.effects import LIBRARY
from orchestrator.diagnose.gaps import measure_gaps
from orchestrator.diagnose.inputs import Options, check_specs, prepare
from orchestrator.diagnose.points import key
from orchestrator.diagnose.probes import probe_and_rank
from orchestrator.diagnose.refit import refit
from orchestrator.diagnose.runs import Prediction
from orchestrator.diagnose.verdict import final_model, judge
from orchestrator.spec.loading import load_spec, merge, parse_spec, spec_to_dict

from .conftest import SMOKE
from .diagnose_curves import AnalyticEvaluator, measured_files

STEPS = ("baseline", "calibration", "ranking", "refits", "decisions")


def steps(tmp_path, until: str, rolling: float = 0.08, friction=None, **options) -> SimpleNamespace:
    """The diagnosis of analytic data up to and including step ``until`` (one of STEPS)."""
    base = load_spec(SMOKE)
    s = SimpleNamespace(base=base)
    tmp_path.mkdir(parents=True, exist_ok=True)
    s.inputs = prepare(base, measured_files(tmp_path, base, rolling, friction), Options(**options))
    s.evaluator = s.inputs.evaluator(tmp_path / "runs", AnalyticEvaluator)
    s.first = run_first_batch(s.inputs, s.evaluator)
    s.baseline = observe(s.inputs, s.evaluator, s.first)
    if until == "baseline":
        return s
    s.calibration = calibrate(s.inputs, s.baseline)
    if until == "calibration":
        return s
    s.ranking = probe_and_rank(s.inputs, s.baseline, s.calibration)
    if until == "ranking":
        return s
    s.refits = refit(s.inputs, s.baseline, s.calibration, s.ranking)
    if until == "refits":
        return s
    s.decisions = decide_candidates(s.inputs, s.baseline, s.calibration, s.ranking, s.refits)
    return s


# ---------------------------------------------------------------------------------------- inputs


def test_inputs_refuse_bad_options_and_choose_the_candidates(tmp_path):
    base = load_spec(SMOKE)
    files = measured_files(tmp_path, base, 0.0)
    with pytest.raises(SpecError, match="--seeds = 0: allowed: 1 or more"):
        prepare(base, files, Options(seeds=0))
    with pytest.raises(SpecError, match="unknown effect"):
        prepare(base, files, Options(effects=["gravity_waves"]))
    with pytest.raises(SpecError, match="--measured: no file"):
        prepare(base, [], Options())
    inputs = prepare(base, files, Options(effects=["rolling_resistance", "membrane_restraint"],
                                          exclude=["membrane_restraint"]))
    assert [e.name for e in inputs.candidates] == ["rolling_resistance"]
    assert inputs.skipped["membrane_restraint"] == "excluded (--exclude)"
    assert inputs.skipped["size_dispersion"] == "not requested"
    space = inputs.space
    assert space.names == ["friction", "stiffness"] and list(inputs.parameters) == space.names + ["rolling_friction"]
    assert space.x_start[0] == pytest.approx(np.log(0.3)) and np.all(space.lo < space.x_start)
    assert np.all(space.x_start < space.hi)
    assert [t.sigma3 for t in inputs.tests] == [60e3, 100e3, 140e3] and inputs.seeds == [7, 8]
    assert len(inputs.resolution_tests()) == 3 and inputs.resolution_tests()[0].height == pytest.approx(0.024 * 1.26)


def test_inputs_check_every_first_spec_before_anything_runs(tmp_path):
    """A candidate the engine cannot run stops the diagnosis at the spec check, with no run started."""
    yade = parse_spec(merge(spec_to_dict(load_spec(SMOKE)), {"engine": "yade",
                                                              "contact": {"wall": {"kn": None, "ks": None}}}))
    inputs = prepare(yade, measured_files(tmp_path, yade, 0.0), Options())
    assert "rolling_resistance" in inputs.skipped  # the adapter refuses it: not a candidate
    evaluator = inputs.evaluator(tmp_path / "runs", AnalyticEvaluator)
    check_specs(inputs, evaluator)  # every candidate left can be run
    forced = replace(inputs, candidates=inputs.candidates + [LIBRARY["rolling_resistance"]])
    evaluator = forced.evaluator(tmp_path / "runs", AnalyticEvaluator)
    with pytest.raises(SpecError, match="contact.rolling_friction = 0.03: allowed: 0 or absent with engine yade"):
        check_specs(forced, evaluator)
    assert evaluator.stats.started == 0 and evaluator.stats.batches == 0


# ----------------------------------------------------------------------------------- first batch


def test_the_first_batch_gives_the_noise_and_the_finite_differences(tmp_path):
    s = steps(tmp_path, "baseline")
    stats = s.evaluator.stats
    assert stats.batches == 2 and stats.started == 3 * 3 * 2 + 3 * 2  # base + 2 FD points; the resolution runs
    b = s.baseline
    assert len(b.obs.groups) == 3 and b.noise.n_seeds == 2
    assert b.obs.var_resolution is not None and b.resolution is not None and b.resolution["estimated"]
    assert b.J.shape == (b.obs.layout.n, 2) and np.all(np.abs(b.J).sum(axis=0) > 0)
    y_friction = b.points.mean(s.first.predictions[1])
    np.testing.assert_allclose(b.J[:, 0], np.nan_to_num((y_friction - b.y_start) / s.inputs.space.steps[0]))
    assert [key(t) in b.points.kept for t in s.first.thetas] == [True] * 3
    assert len(b.fd_support) == 2


def test_the_first_batch_without_the_resolution_term_and_with_a_failed_base(tmp_path):
    s = steps(tmp_path, "baseline", resolution_scale=0)
    assert s.baseline.resolution is None and s.baseline.obs.var_resolution is None
    assert s.evaluator.stats.batches == 1

    class FailingBase(AnalyticEvaluator):
        def evaluate(self, thetas, label="batch", seeds=None, tests=None):
            return [Prediction(dict(t), [[] for _ in self.tests], [[] for _ in self.tests], ["dg-smoke-x"])
                    for t in thetas]

    evaluator = s.inputs.evaluator(tmp_path / "runs", FailingBase)
    with pytest.raises(CttError, match="the base model failed to run: dg-smoke-x"):
        run_first_batch(s.inputs, evaluator)


# ----------------------------------------------------------------------------------- calibration


def test_calibration_finds_the_hidden_friction(tmp_path):
    """Truth friction 0.45, base 0.3: the calibration lands near 0.45 and lowers χ² severalfold."""
    s = steps(tmp_path, "calibration", rolling=0.0, friction=0.45)
    cal, b = s.calibration, s.baseline
    chi2_start = float(np.sum(b.noise.whiten(b.y_start, b.obs.y_meas) ** 2))
    assert cal.theta["friction"] == pytest.approx(0.45, abs=0.03)
    assert cal.fit.chi2 < chi2_start / 3
    assert 0 < cal.stderr["friction"] < 0.05 and cal.stderr["stiffness"] > 0
    assert b.points.get(cal.theta) is cal.prediction  # the calibrated point's runs are kept
    assert s.evaluator.stats.batches == 2 + s.inputs.options.iterations


# ------------------------------------------------------------------------------ probes and ranking


def test_ranking_puts_the_hidden_effect_first(tmp_path):
    s = steps(tmp_path, "ranking")
    rk = s.ranking
    assert [p.name for p in rk.promising] == ["rolling_resistance", "membrane_restraint"]
    status = {c.effect.name: c.status for c in rk.candidates}
    assert status["rolling_resistance"] == "ranked" and status["stiffness_ratio"] == "not refitted"
    assert any("not among the top candidates" in r or "ln n_eff" in r for r in rk.by_name["size_dispersion"].reasons)
    assert set(rk.directions) == set(status)  # every probe ran
    assert set(rk.given_directions) == set(status)
    assert rk.directions["rolling_resistance"].x_null == 0.0 and rk.directions["rolling_resistance"].step_hi == 1.0
    assert s.evaluator.stats.batches == 2 + s.inputs.options.iterations + 1  # one probe batch


# ------------------------------------------------------------------------------------------ refits


def test_refits_fit_the_hidden_effect_with_the_base_parameters(tmp_path):
    s = steps(tmp_path, "refits")
    rf = s.refits
    assert rf.names == ["rolling_resistance", "membrane_restraint"]
    for item in rf.items:
        assert item.fit.names == ["friction", "stiffness", s.inputs.effects[item.effect].parameter.name]
        assert len(item.starts) == 3 and len(item.fit.problem.support) >= 2 + 3  # base points + two probe points
    rolling = rf.results[0]
    assert rolling.chi2 < s.calibration.fit.chi2 / 3
    assert 0.02 < rf.thetas[0]["rolling_friction"] < 0.15
    assert rf.thetas[0]["friction"] < s.calibration.theta["friction"]  # friction no longer mimics the effect


# ---------------------------------------------------------------------------------------- decision


def test_decision_confirms_on_fresh_seeds_and_accepts_the_hidden_effect(tmp_path):
    s = steps(tmp_path, "decisions")
    d = s.decisions
    assert d.accepted[0] == "rolling_resistance" and d.indistinct == []
    assert d.evidence.k == 4 and d.evidence.noise.n_seeds == 4
    rolling = s.ranking.by_name["rolling_resistance"]
    assert rolling.status == "accepted" and rolling.decision is not None and rolling.decision.delta_bic < -6
    assert [len(b) for b in s.baseline.points.get(s.calibration.theta).curves] == [4, 4, 4]
    first = first_evidence(s.inputs, s.baseline, s.calibration, s.refits)
    assert first.k == 2 and first.base_fit is s.calibration.fit
    more = add_seeds(s.inputs, s.baseline, s.calibration, s.refits, d.evidence, 1)
    assert more.k == 5 and more.base_fit.chi2 != d.evidence.base_fit.chi2  # a new value, the old one unchanged


def test_a_marginal_decision_is_decided_again_on_more_seeds(tmp_path):
    """Weak hidden rolling (μr 0.02) with a threshold of 40: ΔBIC passes the threshold but not its DEM-noise
    margin, so every point gets the seeds the margin asks for and is decided again."""
    s = steps(tmp_path, "decisions", rolling=0.02, bic_threshold=40, max_seeds=30, gap_seeds=0)
    assert s.decisions.evidence.k > 4
    for name in s.refits.names:
        assert f"marginal at 4 seeds: decided again on {s.decisions.evidence.k}" in s.ranking.by_name[name].reasons


# ----------------------------------------------------------------------------------------- verdict


def test_the_verdict_names_the_effect_or_says_none_is_needed(tmp_path):
    s = steps(tmp_path / "a", "decisions")
    final = final_model(s.inputs, s.baseline, s.calibration, s.ranking, s.decisions)
    assert final.names == ["friction", "stiffness", "rolling_friction"] and final.pair is None
    assert final.theta["rolling_friction"] > 0.02 and set(final.stderr) == set(final.names)
    verdict = judge(s.inputs, s.decisions, final, s.ranking)
    assert verdict.verdict == "effect" and verdict.named == ["rolling_resistance"]
    assert verdict.message.startswith("missing effect: rolling resistance")

    null = steps(tmp_path / "b", "decisions", rolling=0.0)
    final = final_model(null.inputs, null.baseline, null.calibration, null.ranking, null.decisions)
    assert final.theta == null.calibration.theta and final.fit is null.decisions.evidence.base_fit
    assert judge(null.inputs, null.decisions, final, null.ranking).verdict == "none_needed"
    strict = replace(null.inputs, options=replace(null.inputs.options, fit_limit=1e-3))
    verdict = judge(strict, null.decisions, final, null.ranking)
    assert verdict.verdict == "unexplained" and verdict.named == [] and verdict.confidence == "low"


def test_the_pair_is_tried_against_the_single_effect_refined_as_long(tmp_path):
    s = steps(tmp_path, "decisions", pairs=True)
    final = final_model(s.inputs, s.baseline, s.calibration, s.ranking, s.decisions)
    assert final.pair is not None and final.pair.effects == ["rolling_resistance", "membrane_restraint"]
    assert not final.pair.accepted and final.names[-1] == "rolling_friction"
    assert final.pair.chi2_single == pytest.approx(final.fit.chi2)
    assert "fit" not in final.pair.record() and final.pair.record()["delta_bic"] == final.pair.delta_bic


# -------------------------------------------------------------------------------------------- gaps


def test_the_gaps_rerun_on_more_seeds_only_when_an_effect_is_named(tmp_path):
    s = steps(tmp_path, "decisions", gap_seeds=6)
    final = final_model(s.inputs, s.baseline, s.calibration, s.ranking, s.decisions)
    evidence = s.decisions.evidence
    started = s.evaluator.stats.started
    plain = measure_gaps(s.inputs, s.baseline, s.calibration, evidence, final, named=False)
    assert s.evaluator.stats.started == started and plain.k == 4 and plain.noise is None
    assert plain.vectors["final"] is final.fit.y
    gaps = measure_gaps(s.inputs, s.baseline, s.calibration, evidence, final, named=True)
    assert s.evaluator.stats.started == started + 2 * 3 * (6 - 4)
    assert gaps.k == 6 and gaps.noise is not None and gaps.noise.n_seeds == 6
    assert [len(b) for b in gaps.final.curves] == [6, 6, 6]
    assert not np.allclose(gaps.vectors["final"], final.fit.y)  # the mean over six seeds, not the decision's four
