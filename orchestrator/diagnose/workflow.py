"""The whole diagnosis: calibrate the base, rank the candidates, refit, confirm, decide, measure the gaps.

:func:`diagnose` runs the steps in order, each a module that a test can drive on its own:

1. :mod:`.inputs`: read the measured tests (each its own σ3 and, when its file states them,
   sample height and diameter), check the options and every spec of the first points: bad
   input stops here, before any solver starts.
2. :mod:`.baseline`: one parallel batch, the base spec and one finite-difference point per base
   parameter, each for every measured test with K seeds; their seed groups give the DEM scatter
   (:mod:`.noise`), the base rerun on a larger sample the resolution discrepancy.
3. :mod:`.calibration`: the base parameters (:func:`.fit.gauss_newton_many`, kernel-regression
   local models).
4. :mod:`.probes`: one probe run per spec candidate at the calibrated base and at the base as
   given (transform candidates need none); rank by the misfit their signature removes beyond
   the base directions (:mod:`.ranking`).
5. :mod:`.refit`: the most promising ones jointly with the base parameters, in lockstep, from
   three starts.
6. :mod:`.decision`: confirm the calibrated base and every refit on fresh seeds; decide with
   ΔBIC beyond the DEM noise and the left-out test (:mod:`.selection`); reseed a marginal
   decision; flag effects the data cannot tell apart.
7. :mod:`.verdict`: the final model (optionally the best pair together, ``Options.pairs``), the
   verdict and its confidence.
8. :mod:`.gaps`: with an effect named, the calibrated base and the final model rerun up to
   ``Options.gap_seeds`` seeds, so that the gaps compare the measured curves with the models'
   expected curves, not with a few seeds' luck.
9. :mod:`.uncertainty`: the final model's 95 % intervals from a χ² profile through a surrogate
   of every run made (plus up to two batches of 2p + 1 check runs) and the joint region of a
   correlated pair.
10. :mod:`.holdout`: the highest σ3 predicted by the base and the final model refitted without
   it (2 K runs); an effect that does not predict it better loses its high confidence.

Every run goes through one :class:`.runs.Evaluator` (``Evaluator`` here: a test replaces it by a
stand-in) and :class:`.points.Points`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np

from orchestrator.analysis.measured import MeasuredData
from orchestrator.diagnose.baseline import Baseline, observe, run_first_batch
from orchestrator.diagnose.calibration import Calibration, calibrate
from orchestrator.diagnose.decision import Decisions, decide_candidates
from orchestrator.diagnose.gaps import Gaps, measure_gaps
from orchestrator.diagnose.holdout import Holdout, judged, predict_left_out
from orchestrator.diagnose.inputs import Inputs, Options, check_specs, prepare
from orchestrator.diagnose.intervals import Intervals
from orchestrator.diagnose.noise import NoiseModel
from orchestrator.diagnose.observation import Layout
from orchestrator.diagnose.parameters import Parameter
from orchestrator.diagnose.probes import Candidate, Ranking, probe_and_rank
from orchestrator.diagnose.refit import refit
from orchestrator.diagnose.runs import Evaluator, Prediction, Theta
from orchestrator.diagnose.uncertainty import final_intervals
from orchestrator.diagnose.verdict import Final, Verdict, final_model, judge
from orchestrator.spec.model import Spec
from orchestrator.run.rundir import RunDir

TIMEOUT_FACTOR = 20.0  # later runs may take this many times the slowest run of the first batch
MIN_TIMEOUT = 60.0


@dataclass
class Diagnosis:
    """Everything a report needs."""

    base: Spec
    measured: list[MeasuredData]
    layout: Layout
    noise: NoiseModel
    y_meas: np.ndarray
    parameters: dict[str, Parameter]
    theta_start: Theta
    theta_base: Theta
    theta_final: Theta
    base_stderr: dict[str, float]
    predictions: dict[str, Prediction]  # "start", "base", "final"
    vectors: dict[str, np.ndarray]
    chi2: dict[str, float]
    candidates: list[Candidate]
    skipped: dict[str, str]
    accepted: list[str]
    verdict: str
    message: str
    confidence: str
    indistinguishable: list[tuple[str, str, float]]
    runs: dict[str, Any]
    final_stderr: dict[str, float] = field(default_factory=dict)
    pair: Optional[dict[str, Any]] = None
    gap_noise: Optional[NoiseModel] = None  # the noise model of the gaps' K (gap_seeds), when rerun
    intervals: Optional[Intervals] = None  # the final model's 95 % intervals (profile of χ²)
    holdout: Optional[Holdout] = None  # the highest σ3 predicted by base and final refitted without it

    @property
    def noise_of_gaps(self) -> NoiseModel:
        return self.gap_noise or self.noise

    @property
    def n_eff(self) -> float:
        return self.noise.n_eff_total


def diagnose(base: Spec, measured_paths: Sequence[str | Path], runs_root: Path,
             options: Optional[Options] = None) -> Diagnosis:
    """Run the whole diagnosis of ``base`` against the measured files."""
    options = options or Options()
    t_start = time.perf_counter()
    inputs = prepare(base, measured_paths, options)
    evaluator = inputs.evaluator(Path(runs_root), Evaluator)
    check_specs(inputs, evaluator)
    first = run_first_batch(inputs, evaluator)
    evaluator.timeout = min(options.timeout, max(MIN_TIMEOUT, TIMEOUT_FACTOR * _slowest(first.predictions)))
    baseline = observe(inputs, evaluator, first)
    calibration = calibrate(inputs, baseline)
    ranking = probe_and_rank(inputs, baseline, calibration)
    refits = refit(inputs, baseline, calibration, ranking)
    decisions = decide_candidates(inputs, baseline, calibration, ranking, refits)
    final = final_model(inputs, baseline, calibration, ranking, decisions)
    verdict = judge(inputs, decisions, final, ranking)
    gaps = measure_gaps(inputs, baseline, calibration, decisions.evidence, final, verdict.verdict == "effect")
    intervals = final_intervals(inputs, baseline, decisions, final)
    holdout = predict_left_out(inputs, baseline, calibration, decisions, final, verdict)
    verdict = judged(verdict, holdout)
    runs = run_record(inputs, evaluator, baseline, decisions, gaps, time.perf_counter() - t_start)
    return assemble(inputs, baseline, calibration, ranking, decisions, final, verdict, gaps, runs, intervals,
                    holdout)


def run_record(inputs: Inputs, evaluator: Evaluator, baseline: Baseline, decisions: Decisions, gaps: Gaps,
               wall_seconds: float) -> dict[str, Any]:
    """The solver runs started and reused, the seeds, the tests and the wall time (diagnosis.json)."""
    options, stats = inputs.options, evaluator.stats
    k_model = decisions.evidence.k
    runs: dict[str, Any] = {
        "started": stats.started, "reused": stats.reused, "failed": stats.failed, "failures": stats.failures,
        "batches": stats.batches,
        "solver_wall_seconds": stats.wall_seconds, "wall_seconds": wall_seconds, "seeds": evaluator.seeds,
        "confirm_seeds": [inputs.base.seed + options.seeds + i for i in range(k_model - options.seeds)],
        "gap_seeds": gaps.k, "sigma3": evaluator.sigma3, "workers": options.workers,
        "resolution": baseline.resolution}
    if any(c.height is not None or c.diameter is not None for c in evaluator.tests):
        runs["height"] = [c.height for c in evaluator.tests]
        runs["diameter"] = [c.diameter for c in evaluator.tests]
    return runs


def assemble(inputs: Inputs, baseline: Baseline, calibration: Calibration, ranking: Ranking, decisions: Decisions,
             final: Final, verdict: Verdict, gaps: Gaps, runs: dict[str, Any],
             intervals: Optional[Intervals] = None, holdout: Optional[Holdout] = None) -> Diagnosis:
    """The :class:`Diagnosis` of the steps' results."""
    evidence, obs = decisions.evidence, baseline.obs
    chi2 = {"start": float(np.sum(evidence.noise.whiten(baseline.y_start, obs.y_meas) ** 2)),
            "base": evidence.base_fit.chi2, "final": final.fit.chi2}
    return Diagnosis(inputs.base, inputs.measured, obs.layout, evidence.noise, obs.y_meas, inputs.parameters,
                     inputs.start, calibration.theta, final.theta, calibration.stderr,
                     {"start": baseline.first.start, "base": gaps.base, "final": gaps.final}, gaps.vectors, chi2,
                     ranking.candidates, inputs.skipped, verdict.named, verdict.verdict, verdict.message,
                     verdict.confidence, decisions.indistinct, runs, final.stderr,
                     final.pair.record() if final.pair is not None else None, gaps.noise, intervals, holdout)


def _slowest(predictions: Sequence[Prediction]) -> float:
    """The longest solver time (s) among the runs of these predictions."""
    times = [0.0]
    for p in predictions:
        for dirs in p.run_dirs:
            for d in dirs:
                try:
                    times.append(float(RunDir(Path(d)).read_status().get("solver_seconds") or 0.0))
                except (TypeError, ValueError):
                    pass
    return max(times)
