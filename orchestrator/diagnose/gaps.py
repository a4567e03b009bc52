"""Step 8, the gaps: how far the calibrated base and the final model stay from the measured curves.

The gap a user reads is measured minus the model's expected curve; a mean over the decision's
few seeds adds σ_seed/√K of the model's own scatter to both the base's gap and the final one,
which hides how much of the gap the effect closes. With an effect named, the calibrated base and
the final model are rerun on fresh seeds up to ``Options.gap_seeds`` (:func:`gap_means`). The
decisions are not revisited (their χ² and margins stay those of the decision's seeds); only the
curves and gaps of the report use these. :func:`rms_gap` is the RMS of model − measured.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from orchestrator.diagnose.baseline import Baseline
from orchestrator.diagnose.calibration import Calibration
from orchestrator.diagnose.decision import Evidence
from orchestrator.diagnose.inputs import Inputs
from orchestrator.diagnose.noise import NoiseModel
from orchestrator.diagnose.observation import Layout
from orchestrator.diagnose.points import Observation, Points
from orchestrator.diagnose.runs import Prediction, Theta
from orchestrator.diagnose.verdict import Final


@dataclass
class Gaps:
    """The predictions and mean vectors the report compares with the measured curves, the noise
    model of those means (None: the decision's) and their seeds per point ``k``."""

    base: Prediction
    final: Prediction
    vectors: dict[str, np.ndarray]  # "start", "base", "final"
    noise: Optional[NoiseModel]
    k: int


def rms_gap(layout: Layout, y: np.ndarray, y_meas: np.ndarray, kind: str = "q",
            blocks: Optional[Sequence[int]] = None) -> dict[str, float]:
    """RMS of model − measured over the curve rows of one kind, per block and overall ("all"),
    over every block or only ``blocks``."""
    out = {}
    chosen = range(len(layout.blocks)) if blocks is None else blocks
    all_rows = np.zeros(layout.n, dtype=bool)
    for b in chosen:
        all_rows |= layout.mask(block=b, kind=kind)
    for b in chosen:
        block = layout.blocks[b]
        m = layout.mask(block=b, kind=kind)
        if m.any():
            out[block.label] = float(np.sqrt(np.nanmean((y[m] - y_meas[m]) ** 2)))
    out["all"] = float(np.sqrt(np.nanmean((y[all_rows] - y_meas[all_rows]) ** 2))) if all_rows.any() else float("nan")
    return out


def gap_means(points: Points, obs: Observation, theta_base: Theta, theta_final: Theta,
              vectors: dict[str, np.ndarray], first_seed: int, more: int) -> Gaps:
    """The calibrated base and the final model rerun on ``more`` fresh seeds from ``first_seed``, merged
    with their kept runs (a point whose new runs failed keeps the old ones)."""
    seeds = [first_seed + i for i in range(more)]
    thetas = [theta_base, theta_final]
    fresh = points.run(thetas, "gaps", seeds)
    preds = []
    for t, f in zip(thetas, fresh):
        old = points.get(t)
        preds.append(f if old is None else old.merged(f) if f.ok else old)
        points.keep(t, preds[-1])  # the intervals' surrogate (step 9) uses the better mean too
    out = dict(vectors)
    for name, pred in zip(("base", "final"), preds):
        y = points.mean(pred)
        if y is not None:
            out[name] = y
    k = min(len(c) for c in preds[0].curves)
    return Gaps(preds[0], preds[1], out, obs.noise(k), k)


def measure_gaps(inputs: Inputs, baseline: Baseline, calibration: Calibration, evidence: Evidence, final: Final,
                 named: bool) -> Gaps:
    """The gaps: on ``Options.gap_seeds`` seeds when an effect is ``named`` and that is more than the
    decision's K (fresh seeds from base seed + K on), otherwise on the decision's own seeds."""
    points, options = baseline.points, inputs.options
    kept_base = points.get(calibration.theta)
    pred_base = calibration.prediction if kept_base is None else kept_base
    kept_final = points.get(final.theta)
    pred_final = pred_base if kept_final is None else kept_final
    vectors = {"start": baseline.y_start, "base": evidence.base_fit.y, "final": final.fit.y}
    if named and options.gap_seeds > evidence.k:
        more = gap_means(points, baseline.obs, calibration.theta, final.theta, vectors,
                         inputs.base.seed + evidence.k, options.gap_seeds - evidence.k)
        return Gaps(more.base, more.final, more.vectors, more.noise, options.gap_seeds)
    return Gaps(pred_base, pred_final, vectors, None, evidence.k)
