"""Step 10, the left-out test: the named effect predicts a test that nothing was fitted to.

The acceptance's left-out χ² (:func:`.selection.loo_chi2`) predicts each test from the local
linear model refitted on the others; it never runs the solver there. Here, with an effect named
and at least three confining pressures, the test of the highest σ3 (outside the range of the
others: an extrapolation, as a user takes a calibrated model to another stress level) is left
out: the calibrated base and the final model are refitted on the other tests (their local
models, within their priors), both are run at their refitted points on that test with the
decision's K seeds, and the RMS of their q and εv against the measured curve is reported side by
side. An effect whose prediction there is no better than the base's is not named with high
confidence (issue 22). Cost: 2 × K runs per left-out test.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from orchestrator.diagnose.baseline import Baseline
from orchestrator.diagnose.calibration import Calibration
from orchestrator.diagnose.decision import Decisions
from orchestrator.diagnose.fit import solve_step
from orchestrator.diagnose.gaps import rms_gap
from orchestrator.diagnose.inputs import Inputs
from orchestrator.diagnose.runs import Theta
from orchestrator.diagnose.uncertainty import final_bounds
from orchestrator.diagnose.verdict import Final, Verdict

#: distinct confining pressures needed before one is left out (two are needed to refit on)
MIN_PRESSURES = 3


@dataclass(frozen=True)
class Holdout:
    """The left-out tests' prediction errors of the base and the final model, each refitted without them."""

    labels: list[str]
    sigma3: float
    theta_base: Theta
    theta_final: Theta
    rms_q: dict[str, float]  # "base", "final" (Pa)
    rms_eps_v: dict[str, float]  # "base", "final" (NaN: no measured εv)
    seeds: int

    @property
    def better(self) -> bool:
        """Whether the final model predicts the left-out q closer than the base."""
        return self.rms_q["final"] < self.rms_q["base"]

    def record(self) -> dict[str, Any]:
        return {"tests": self.labels, "sigma3": self.sigma3, "theta_base": self.theta_base,
                "theta_final": self.theta_final, "rms_q": self.rms_q, "rms_eps_v": self.rms_eps_v,
                "seeds": self.seeds, "final_better": self.better}


def left_out_blocks(baseline: Baseline) -> Optional[list[int]]:
    """The blocks of the highest σ3 (every height), when there are at least MIN_PRESSURES pressures."""
    blocks = baseline.obs.layout.blocks
    pressures = sorted({b.sigma3 for b in blocks})
    if len(pressures) < MIN_PRESSURES:
        return None
    return [i for i, b in enumerate(blocks) if b.sigma3 == pressures[-1]]


def predict_left_out(inputs: Inputs, baseline: Baseline, calibration: Calibration, decisions: Decisions,
                     final: Final, verdict: Verdict) -> Optional[Holdout]:
    """Refit base and final without the highest-σ3 tests, run both there, compare (None: no effect
    named, fewer than three pressures, or a run failed)."""
    if verdict.verdict != "effect":
        return None
    left = left_out_blocks(baseline)
    if not left:
        return None
    obs, noise, points = baseline.obs, decisions.evidence.noise, baseline.points
    layout = obs.layout
    rows = np.zeros(layout.n, dtype=bool)
    for b in left:
        rows |= layout.mask(block=b)
    y_meas, w = obs.y_meas, noise.weight
    space = inputs.space
    x_base = solve_step(calibration.fit.model, y_meas, w, space.lo, space.hi, rows=~rows)
    lo, hi = final_bounds(inputs, final.names)
    x_final = solve_step(final.fit.model, y_meas, w, lo, hi, rows=~rows)
    thetas = [points.theta(space.names, x_base), points.theta(final.names, x_final)]
    k = decisions.evidence.k
    seeds = [inputs.base.seed + i for i in range(k)]
    tests = [points.evaluator.tests[b] for b in left]
    preds = points.run(thetas, "left-out", seeds, tests)
    if not all(p.ok for p in preds):
        return None
    rms_q, rms_ev = {}, {}
    for label, pred in zip(("base", "final"), preds):
        y = np.full(layout.n, np.nan)  # the left-out blocks' mean over the seeds, nothing elsewhere
        for curves, b in zip(pred.curves, left):
            y[layout.mask(block=b)] = np.nanmean([layout.block_vector(b, c) for c in curves], axis=0)
        rms_q[label] = rms_gap(layout, y, y_meas, "q", left)["all"]
        rms_ev[label] = rms_gap(layout, y, y_meas, "eps_v", left)["all"]
    return Holdout([layout.blocks[b].label for b in left], layout.blocks[left[0]].sigma3, thetas[0], thetas[1],
                   rms_q, rms_ev, k)


def judged(verdict: Verdict, holdout: Optional[Holdout]) -> Verdict:
    """The verdict, its confidence lowered when the effect does not predict the left-out test better."""
    if holdout is None or holdout.better or verdict.confidence != "high":
        return verdict
    why = (f" It does not predict the left-out test ({', '.join(holdout.labels)}, refitted without it) better "
           f"than the base: RMS q {holdout.rms_q['final'] / 1e3:.3g} kPa against {holdout.rms_q['base'] / 1e3:.3g} kPa.")
    return Verdict(verdict.verdict, "low", verdict.message + why, verdict.named)
