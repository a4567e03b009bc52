"""Step 2, the first batch: the base as given and its finite differences; what they tell about the noise.

One parallel batch (:func:`run_first_batch`): the base spec and one finite-difference point per
base parameter (``FD_STEP_LOG``), each for every measured test (its σ3 and geometry) with K
seeds. :func:`observe` then builds the observation layout on the simulated strain range, the
measured vector, the seed scatter (each point's K seeds are one group, :mod:`.noise`), the
resolution discrepancy σ_res² (the base rerun with its sample ``Options.resolution_scale`` times
larger and the same seeds, :func:`resolution_discrepancy`), the noise model for K seeds, and the
finite-difference Jacobian J = (y_i − y_start) / step_i of the calibration's first local model.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from orchestrator.core.errors import CttError
from orchestrator.diagnose.inputs import Inputs
from orchestrator.diagnose.noise import NoiseModel, measurement_sigma, resolution_variance, seed_variance
from orchestrator.diagnose.observation import Layout, build_layout, measured_curve
from orchestrator.diagnose.points import Observation, Points, theta_at, vectors
from orchestrator.diagnose.runs import Evaluator, Prediction, Theta


@dataclass
class FirstBatch:
    """The base as given (first) and its finite-difference points, in internal coordinates and as θ."""

    x: list[np.ndarray]
    thetas: list[Theta]
    predictions: list[Prediction]

    @property
    def start(self) -> Prediction:
        return self.predictions[0]


@dataclass
class Baseline:
    """What the first batch gives the later steps."""

    first: FirstBatch
    obs: Observation
    noise: NoiseModel  # of the first K seeds
    points: Points  # every later run goes through it; it holds the first batch's predictions
    y_start: np.ndarray  # the base as given
    J: np.ndarray  # finite differences (zero columns where a point failed)
    fd_support: list[tuple[np.ndarray, np.ndarray]]  # the finite-difference points that ran, as (x, y)
    resolution: Optional[dict[str, Any]]  # what the report states about σ_res (None: off)


def run_first_batch(inputs: Inputs, evaluator: Evaluator) -> FirstBatch:
    """The base point and one finite-difference point per base parameter, in one batch
    (CttError when the base itself fails)."""
    space = inputs.space
    n = len(space.names)
    xs = [space.x_start] + [space.x_start + np.eye(n)[i] * space.steps[i] for i in range(n)]
    thetas = [theta_at(inputs.parameters, space.names, x) for x in xs]
    first = evaluator.evaluate(thetas, "base")
    if not first[0].ok:
        raise CttError(f"the base model failed to run: {', '.join(first[0].failed[:3])} (see the run directories "
                       f"under {evaluator.runs_root})")
    return FirstBatch(xs, thetas, first)


def resolution_discrepancy(inputs: Inputs, evaluator: Evaluator, layout: Layout, theta: Theta,
                           at_size: Prediction, groups: list[np.ndarray]
                           ) -> tuple[Optional[np.ndarray], Optional[dict[str, Any]]]:
    """Run ``theta`` on the scaled-up sample with the same seeds: σ_res² per row
    (:func:`.noise.resolution_variance`; None when off or failed) and what the report states about it."""
    tests = inputs.resolution_tests()
    scale = inputs.options.resolution_scale
    if not tests:
        return None, None
    large = evaluator.evaluate([theta], "resolution", tests=tests)[0]
    small_seeds, large_seeds = vectors(layout, at_size)[1], vectors(layout, large)[1]
    if small_seeds is None or large_seeds is None:
        return None, {"scale": scale, "estimated": False,
                      "why": f"the scaled-up runs failed: {', '.join(large.failed[:3])}"}
    ratio = scale ** 3
    var_res = resolution_variance(layout, small_seeds, large_seeds, seed_variance(layout, groups), ratio)
    q_rows = layout.mask(kind="q")
    return var_res, {"scale": scale, "grain_ratio": ratio, "estimated": True, "seeds": len(large_seeds),
                     "run_dirs": [d for block in large.run_dirs for d in block],
                     "rms_q_sigma_res": float(np.sqrt(np.mean(var_res[q_rows]))) if q_rows.any() else None}


def observe(inputs: Inputs, evaluator: Evaluator, first: FirstBatch) -> Baseline:
    """The layout, the measured vector, the noise model and the finite differences of the first batch."""
    measured = inputs.measured
    model_end = min(float(c.eps_a[-1]) for curves in first.start.curves for c in curves)
    layout = build_layout(measured, model_end)
    y_meas = layout.vector([measured_curve(m) for m in measured])
    groups = [seeds for p in first.predictions if p.ok and (seeds := vectors(layout, p)[1]) is not None]
    sigma_meas = measurement_sigma(layout, measured)
    var_res, resolution = resolution_discrepancy(inputs, evaluator, layout, first.thetas[0], first.start, groups)
    obs = Observation(layout, y_meas, sigma_meas, groups, var_res)
    points = Points(evaluator, inputs.parameters, layout)
    for theta, pred in zip(first.thetas, first.predictions):
        points.keep(theta, pred)
    y_start = points.mean(first.start)
    if y_start is None:  # pragma: no cover - run_first_batch refuses a base with a failed run
        raise CttError("the base model has a test without a run")
    J = np.zeros((layout.n, len(inputs.space.names)))
    for i, pred in enumerate(first.predictions[1:]):
        y_i = points.mean(pred)
        if y_i is not None:
            J[:, i] = np.nan_to_num((y_i - y_start) / inputs.space.steps[i])
    fd_support = [(x, y) for x, p in zip(first.x[1:], first.predictions[1:]) if (y := points.mean(p)) is not None]
    return Baseline(first, obs, obs.noise(inputs.options.seeds), points, y_start, J, fd_support, resolution)
