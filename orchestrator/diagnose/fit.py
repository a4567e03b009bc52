"""Least-squares calibration on noise-weighted residuals with a local linear model of the DEM.

Every DEM evaluation is costly and noisy, so the fit works on a local linear model
y(x) ≈ y0 + J (x − x0) (x: internal coordinates, :mod:`.parameters`). J starts from finite
differences (one perturbed point per parameter, all run in one parallel batch) and is updated
by Broyden's rule after each new evaluation. Each step solves the bounded linear least-squares
problem min ||W (y0 + J dx − y_meas)|| (``scipy.optimize.lsq_linear``) inside a trust region,
evaluates the new point with the solver, and keeps the best point seen.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

import numpy as np
from scipy.optimize import lsq_linear

EvaluateMany = Callable[[Sequence[np.ndarray]], list[Optional[np.ndarray]]]
#: evaluates steps of several fits at once: [(fit index, x)] -> [y or None]
EvaluateIndexed = Callable[[Sequence[tuple[int, np.ndarray]]], list[Optional[np.ndarray]]]


@dataclass
class LocalModel:
    """y(x) ≈ y0 + J (x − x0) around the point x0."""

    x0: np.ndarray
    y0: np.ndarray
    J: np.ndarray

    def predict(self, x: np.ndarray) -> np.ndarray:
        return self.y0 + self.J @ (np.asarray(x, dtype=float) - self.x0)

    def broyden(self, x: np.ndarray, y: np.ndarray) -> "LocalModel":
        """The model re-anchored at (x, y), J corrected along the step (Broyden's good update)."""
        dx = np.asarray(x, dtype=float) - self.x0
        denom = float(dx @ dx)
        J = self.J.copy()
        if denom > 0:
            J += np.outer(np.nan_to_num(y - self.predict(x)), dx) / denom
        return LocalModel(np.asarray(x, dtype=float), np.asarray(y, dtype=float), J)


@dataclass
class FitResult:
    """The best evaluated point of a fit and the local model there."""

    x: np.ndarray
    y: np.ndarray
    chi2: float
    model: LocalModel
    history: list[tuple[np.ndarray, float]] = field(default_factory=list)
    evaluations: int = 0

    def covariance(self, weight: np.ndarray, n_eff: float) -> np.ndarray:
        """Covariance of x from the weighted Jacobian, scaled by χ²/dof when that exceeds 1."""
        A = self.model.J * weight[:, None]
        A = np.nan_to_num(A)
        p = A.shape[1]
        scale = max(1.0, self.chi2 / max(1.0, n_eff - p))
        return np.linalg.pinv(A.T @ A) * scale


def weighted_chi2(y: np.ndarray, y_meas: np.ndarray, weight: np.ndarray, rows: Optional[np.ndarray] = None) -> float:
    r = np.nan_to_num((y - y_meas) * weight)
    if rows is not None:
        r = r[rows]
    return float(r @ r)


def solve_step(model: LocalModel, y_meas: np.ndarray, weight: np.ndarray, lo: np.ndarray, hi: np.ndarray,
               trust: Optional[np.ndarray] = None, rows: Optional[np.ndarray] = None,
               free: Optional[np.ndarray] = None) -> np.ndarray:
    """The bounded least-squares minimiser of the local model (within ±trust of x0)."""
    A = np.nan_to_num(model.J * weight[:, None])
    b = -np.nan_to_num((model.y0 - y_meas) * weight)
    if rows is not None:
        A, b = A[rows], b[rows]
    p = len(model.x0)
    free = np.ones(p, dtype=bool) if free is None else free
    lower = np.asarray(lo, dtype=float) - model.x0
    upper = np.asarray(hi, dtype=float) - model.x0
    if trust is not None:
        lower, upper = np.maximum(lower, -trust), np.minimum(upper, trust)
    lower, upper = np.minimum(lower, 0.0), np.maximum(upper, 0.0)
    dx = np.zeros(p)
    if free.any():
        lb, ub = lower[free], upper[free]
        same = np.isclose(lb, ub)
        ub = np.where(same, lb + 1e-12, ub)
        dx[free] = lsq_linear(A[:, free], b, bounds=(lb, ub), method="trf").x
    return model.x0 + dx


def finite_differences(evaluate: EvaluateMany, x0: np.ndarray, steps: np.ndarray,
                       lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """y0 and J from x0 and one forward (backward at an upper bound) step per parameter, in one batch."""
    points = [np.asarray(x0, dtype=float)]
    used = []
    for i, h in enumerate(steps):
        h = float(h) if x0[i] + h <= hi[i] + 1e-12 else -float(h)
        x = points[0].copy()
        x[i] += h
        points.append(x)
        used.append(h)
    ys = evaluate(points)
    if ys[0] is None:
        raise RuntimeError("the reference point of the finite differences failed")
    J = np.zeros((len(ys[0]), len(steps)))
    for i, (y, h) in enumerate(zip(ys[1:], used)):
        J[:, i] = 0.0 if y is None else np.nan_to_num((y - ys[0]) / h)
    return ys[0], J


@dataclass
class Problem:
    """One fit: its local model, bounds and trust region (internal coordinates)."""

    model: LocalModel
    lo: np.ndarray
    hi: np.ndarray
    trust: np.ndarray


def gauss_newton_many(evaluate: EvaluateIndexed, problems: Sequence[Problem], y_meas: np.ndarray,
                      weight: np.ndarray, iterations: int,
                      starts: Optional[Sequence[Sequence[np.ndarray]]] = None) -> list[FitResult]:
    """Trust-region Gauss-Newton on several fits in lockstep (each iteration: one parallel batch).

    ``starts`` (per fit, optional) are extra starting points evaluated together in a first
    batch; the best point seen becomes the anchor. Each fit keeps its best evaluated point; a
    step that does not lower χ² halves the trust region but still teaches the Jacobian (Broyden).
    """
    models = [p.model for p in problems]
    trusts = [np.asarray(p.trust, dtype=float).copy() for p in problems]
    best = [(m.x0, m.y0, weighted_chi2(m.y0, y_meas, weight)) for m in models]
    histories = [[(m.x0.copy(), b[2])] for m, b in zip(models, best)]
    evaluations = [0] * len(problems)
    active = [True] * len(problems)

    def learn(i: int, x_new: np.ndarray, y_new: Optional[np.ndarray]) -> bool:
        evaluations[i] += 1
        if y_new is None:
            return False
        chi = weighted_chi2(y_new, y_meas, weight)
        histories[i].append((np.asarray(x_new, dtype=float).copy(), chi))
        updated = models[i].broyden(x_new, y_new)
        if chi < best[i][2]:
            best[i] = (np.asarray(x_new, dtype=float), y_new, chi)
            models[i] = updated
            return True
        models[i] = LocalModel(models[i].x0, models[i].y0, updated.J)  # keep the better anchor, learn the slope
        return False

    if starts:
        items = [(i, np.asarray(x, dtype=float)) for i, xs in enumerate(starts) for x in xs]
        if items:
            for (i, x), y in zip(items, evaluate(items)):
                learn(i, x, y)
    for _ in range(iterations):
        steps = {}
        for i, (prob, model) in enumerate(zip(problems, models)):
            if not active[i]:
                continue
            x_new = solve_step(model, y_meas, weight, prob.lo, prob.hi, trusts[i])
            if np.allclose(x_new, model.x0, atol=1e-6):
                active[i] = False
                continue
            steps[i] = x_new
        if not steps:
            break
        ys = evaluate(list(steps.items()))
        for (i, x_new), y_new in zip(steps.items(), ys):
            if not learn(i, x_new, y_new):
                trusts[i] *= 0.5
    return [FitResult(b[0], b[1], b[2], m, h, e) for b, m, h, e in zip(best, models, histories, evaluations)]


def gauss_newton(evaluate: EvaluateMany, model: LocalModel, y_meas: np.ndarray, weight: np.ndarray,
                 lo: np.ndarray, hi: np.ndarray, trust: np.ndarray, iterations: int) -> FitResult:
    """One trust-region Gauss-Newton fit (see :func:`gauss_newton_many`)."""
    return gauss_newton_many(lambda items: evaluate([x for _, x in items]), [Problem(model, lo, hi, trust)],
                             y_meas, weight, iterations)[0]
