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
    """One fit: its local model, bounds, trust region and kernel scale (internal coordinates).

    ``support`` holds points already evaluated elsewhere (x, y) that inform this fit (for a
    candidate refit: the base runs, with the effect at its null value, and the probe run).
    """

    model: LocalModel
    lo: np.ndarray
    hi: np.ndarray
    trust: np.ndarray
    support: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)


RIDGE = 0.5  # weight of the prior Jacobian, in units of one evaluated point one kernel scale away


def regression_model(points: Sequence[tuple[np.ndarray, np.ndarray]], center: np.ndarray, scale: np.ndarray,
                     prior: np.ndarray) -> LocalModel:
    """A local linear model fitted to evaluated points by kernel-weighted least squares.

    Weights exp(−½ |(x − center)/scale|²); a ridge term pulls J towards ``prior`` in directions the
    points do not span. The intercept averages the DEM noise of the nearby evaluations, so it
    is a smoother estimate of y(center) than any single evaluation.
    """
    X = np.array([np.asarray(x, dtype=float) for x, _ in points])
    Y = np.nan_to_num(np.array([np.asarray(y, dtype=float) for _, y in points]))
    dX = X - center
    k = np.exp(-0.5 * np.sum((dX / scale) ** 2, axis=1))
    sw = np.sqrt(k)[:, None]
    D = np.column_stack([np.ones(len(X)), dX]) * sw
    T = Y * sw
    p = len(center)
    ridge_rows = np.zeros((p, p + 1))
    ridge_rows[:, 1:] = np.diag(np.sqrt(RIDGE) * scale)
    ridge_targets = (np.sqrt(RIDGE) * scale)[:, None] * np.asarray(prior, dtype=float).T
    coef, *_ = np.linalg.lstsq(np.vstack([D, ridge_rows]), np.vstack([T, ridge_targets]), rcond=None)
    return LocalModel(np.asarray(center, dtype=float), coef[0], coef[1:].T)


def gauss_newton_many(evaluate: EvaluateIndexed, problems: Sequence[Problem], y_meas: np.ndarray,
                      weight: np.ndarray, iterations: int,
                      starts: Optional[Sequence[Sequence[np.ndarray]]] = None) -> list[FitResult]:
    """Trust-region Gauss-Newton on several fits in lockstep (each iteration: one parallel batch).

    The local model of each fit is refitted after every batch to all its points (support,
    starts, steps) by :func:`regression_model`, centred on the point whose *smoothed* χ² is
    lowest: single DEM evaluations are too noisy to pick the best point or a slope from.
    ``starts`` (per fit) are extra starting points evaluated in a first batch. A step that
    does not lower the smoothed χ² halves the trust region.
    """
    models = [p.model for p in problems]
    trusts = [np.asarray(p.trust, dtype=float).copy() for p in problems]
    scales = [np.asarray(p.trust, dtype=float) for p in problems]
    priors = [p.model.J.copy() for p in problems]
    points: list[list[tuple[np.ndarray, np.ndarray]]] = [
        [(np.asarray(x, dtype=float), np.asarray(y, dtype=float)) for x, y in p.support] +
        [(p.model.x0.copy(), p.model.y0.copy())] for p in problems]
    raw = [[(p.model.x0.copy(), p.model.y0.copy())] for p in problems]  # evaluated with this fit's parameters
    best_chi = [weighted_chi2(m.y0, y_meas, weight) for m in models]
    histories = [[(m.x0.copy(), best_chi[i])] for i, m in enumerate(models)]
    evaluations = [0] * len(problems)
    active = [True] * len(problems)

    def refresh(i: int) -> bool:
        """Re-centre fit i on its best smoothed point; True when the best point changed."""
        old = models[i].x0.copy()
        scored = []
        for x, _ in raw[i]:
            local = regression_model(points[i], x, scales[i], priors[i])
            scored.append((weighted_chi2(local.y0, y_meas, weight), x, local))
        chi, x, local = min(scored, key=lambda t: t[0])
        models[i] = local
        best_chi[i] = chi
        return not np.allclose(x, old)

    def learn(i: int, x_new: np.ndarray, y_new: Optional[np.ndarray]) -> None:
        evaluations[i] += 1
        if y_new is None:
            return
        x_new = np.asarray(x_new, dtype=float)
        points[i].append((x_new, y_new))
        raw[i].append((x_new, y_new))
        histories[i].append((x_new.copy(), weighted_chi2(y_new, y_meas, weight)))

    if starts:
        items = [(i, np.asarray(x, dtype=float)) for i, xs in enumerate(starts) for x in xs]
        if items:
            for (i, x), y in zip(items, evaluate(items)):
                learn(i, x, y)
            for i in range(len(problems)):
                refresh(i)
    for _ in range(iterations):
        steps = {}
        for i, (prob, model) in enumerate(zip(problems, models)):
            if not active[i]:
                continue
            x_new = solve_step(model, y_meas, weight, prob.lo, prob.hi, trusts[i])
            if np.allclose(x_new, model.x0, atol=1e-3):
                active[i] = False
                continue
            steps[i] = x_new
        if not steps:
            break
        ys = evaluate(list(steps.items()))
        for (i, x_new), y_new in zip(steps.items(), ys):
            before = best_chi[i]
            learn(i, x_new, y_new)
            refresh(i)
            if y_new is None or best_chi[i] >= before - 1e-9:
                trusts[i] *= 0.5
    out = []
    for i, m in enumerate(models):
        y_raw = next((y for x, y in raw[i] if np.allclose(x, m.x0)), m.y0)
        out.append(FitResult(m.x0, y_raw, best_chi[i], m, histories[i], evaluations[i]))
    return out


def gauss_newton(evaluate: EvaluateMany, model: LocalModel, y_meas: np.ndarray, weight: np.ndarray,
                 lo: np.ndarray, hi: np.ndarray, trust: np.ndarray, iterations: int) -> FitResult:
    """One trust-region Gauss-Newton fit (see :func:`gauss_newton_many`)."""
    return gauss_newton_many(lambda items: evaluate([x for _, x in items]), [Problem(model, lo, hi, trust)],
                             y_meas, weight, iterations)[0]
