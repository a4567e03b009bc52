"""Step 3, the calibration of the base parameters on the measured tests.

Gauss-Newton with bounds and a trust region (:func:`.fit.gauss_newton_many` through
:meth:`.points.Points.fit`), starting from the first batch's finite differences; the local
model is refitted after every batch to all evaluated points by kernel-weighted least squares,
and the best point is the one with the lowest smoothed χ². Standard errors come from the
weighted Jacobian (:meth:`.fit.FitResult.covariance`).
"""

from __future__ import annotations

from dataclasses import dataclass

from orchestrator.diagnose.baseline import Baseline
from orchestrator.diagnose.fit import FitResult, LocalModel, Problem
from orchestrator.diagnose.inputs import Inputs
from orchestrator.diagnose.points import NamedProblem
from orchestrator.diagnose.runs import Prediction, Theta


@dataclass
class Calibration:
    """The calibrated base: its fit (on the first K seeds), its point, standard errors and runs."""

    fit: FitResult
    theta: Theta
    stderr: dict[str, float]
    prediction: Prediction


def calibrate(inputs: Inputs, baseline: Baseline) -> Calibration:
    """Fit the base parameters to the measured tests (``Options.iterations`` batches at most)."""
    space, points, noise = inputs.space, baseline.points, baseline.noise
    w = noise.weight
    problem = Problem(LocalModel(space.x_start, baseline.y_start, baseline.J), space.lo, space.hi, space.trust,
                      baseline.fd_support)
    fit = points.fit([NamedProblem(space.names, problem)], baseline.obs.y_meas, w, inputs.options.iterations,
                     "calibrate")[0]
    theta = points.theta(space.names, fit.x)
    prediction = points.get(theta)
    cov = fit.covariance(w, noise.n_eff_total)
    stderr = {n: inputs.parameters[n].standard_error(fit.x[i], cov[i, i]) for i, n in enumerate(space.names)}
    return Calibration(fit, theta, stderr, baseline.first.start if prediction is None else prediction)
