"""Model points, the one way every step of the diagnosis runs the model and reads it back.

A point θ maps parameter names to values; the fits work in internal coordinates x
(:mod:`.parameters`), :func:`theta_at` turns one into the other. :class:`Points` runs points
through the :class:`.runs.Evaluator` (the solver, or a test's stand-in), keeps every prediction by
θ (later steps reuse them: the support of the refits, the pairing of two points' noise, the
confirmation's merge) and turns predictions into observation vectors (:func:`vectors`).
:meth:`Points.fit` is the evaluation that every Gauss-Newton fit of the diagnosis uses
(calibration, refits, the pair): one solver batch per iteration. :class:`Observation` is the
measured side: the layout, the measured vector, the stated uncertainty, the seed groups and
σ_res², and the noise model for a mean over K seeds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from orchestrator.diagnose.fit import FitResult, Problem, gauss_newton_many
from orchestrator.diagnose.noise import NoiseModel, build_noise, paired_correlation
from orchestrator.diagnose.observation import Layout
from orchestrator.diagnose.parameters import Parameter
from orchestrator.diagnose.runs import Condition, Evaluator, Prediction, Theta


def theta_at(parameters: dict[str, Parameter], names: Sequence[str], x: Sequence[float] | np.ndarray) -> Theta:
    """The point θ of internal coordinates ``x`` of the parameters ``names``."""
    return {n: parameters[n].from_x(float(v)) for n, v in zip(names, x)}


def key(theta: Theta) -> tuple:
    """The cache key of a point (values to 9 significant digits, as the run names)."""
    return tuple(sorted((k, float(f"{v:.9g}")) for k, v in theta.items()))


def vectors(layout: Layout, pred: Prediction) -> tuple[Optional[np.ndarray], Optional[np.ndarray]]:
    """(mean vector, per-seed matrix K × n) of a prediction; (None, None) if a block has no run."""
    if not all(pred.curves):
        return None, None
    per_block = [np.array([layout.block_vector(b, c) for c in curves]) for b, curves in enumerate(pred.curves)]
    mean = np.concatenate([np.nanmean(m, axis=0) for m in per_block])
    k = min(len(m) for m in per_block)
    seeds = np.concatenate([m[:k] for m in per_block], axis=1) if k >= 1 else None
    return mean, seeds


@dataclass
class Observation:
    """The measured side of every comparison: the layout of the observation vector, the measured
    vector, its stated uncertainty σ_meas per row, the seed groups of the first batch (K × n per
    point) and the resolution discrepancy σ_res² per row (None: not estimated)."""

    layout: Layout
    y_meas: np.ndarray
    sigma_meas: np.ndarray
    groups: list[np.ndarray]
    var_resolution: Optional[np.ndarray] = None

    @property
    def blocks(self) -> list[np.ndarray]:
        """The rows of each measured test (for the left-out test)."""
        return [self.layout.mask(block=b) for b in range(len(self.layout.blocks))]

    def noise(self, n_seeds: int) -> NoiseModel:
        """The noise model of a model mean over ``n_seeds`` seeds."""
        return build_noise(self.layout, self.y_meas, self.sigma_meas, self.groups, n_seeds,
                           var_resolution=self.var_resolution)


@dataclass
class NamedProblem:
    """One fit: the parameters it sets (in the order of x) and its problem (:class:`.fit.Problem`)."""

    names: list[str]
    problem: Problem


class Points:
    """The evaluator and every prediction kept so far, by point."""

    def __init__(self, evaluator: Evaluator, parameters: dict[str, Parameter], layout: Layout):
        self.evaluator = evaluator
        self.parameters = parameters
        self.layout = layout
        self.kept: dict[tuple, Prediction] = {}

    def theta(self, names: Sequence[str], x: Sequence[float] | np.ndarray) -> Theta:
        return theta_at(self.parameters, names, x)

    def keep(self, theta: Theta, pred: Prediction) -> None:
        self.kept[key(theta)] = pred

    def get(self, theta: Theta) -> Optional[Prediction]:
        return self.kept.get(key(theta))

    def mean(self, pred: Prediction) -> Optional[np.ndarray]:
        """The mean observation vector of a prediction (None: a block has no run)."""
        return vectors(self.layout, pred)[0]

    def seeds(self, pred: Prediction) -> Optional[np.ndarray]:
        """The per-seed matrix K × n of a prediction (None: a block has no run)."""
        return vectors(self.layout, pred)[1]

    def run(self, thetas: Sequence[Theta], label: str, seeds: Optional[Sequence[int]] = None,
            tests: Optional[Sequence[Condition]] = None) -> list[Prediction]:
        """One solver batch (nothing kept)."""
        return self.evaluator.evaluate(thetas, label, seeds, tests)

    def mean_vectors(self, thetas: Sequence[Theta], label: str,
                     seeds: Optional[Sequence[int]] = None) -> list[Optional[np.ndarray]]:
        """One solver batch, every prediction kept; the mean vectors (None: a run failed)."""
        out = []
        for theta, pred in zip(thetas, self.run(thetas, label, seeds)):
            self.keep(theta, pred)
            out.append(self.mean(pred) if pred.ok else None)
        return out

    def fit(self, problems: Sequence[NamedProblem], y_meas: np.ndarray, weight: np.ndarray, iterations: int,
            label: str, starts: Optional[Sequence[Sequence[np.ndarray]]] = None) -> list[FitResult]:
        """Gauss-Newton on several fits with their own parameter sets, in lockstep: one solver
        batch per iteration (:func:`.fit.gauss_newton_many`)."""
        if not problems:
            return []

        def evaluate(items: Sequence[tuple[int, np.ndarray]]) -> list[Optional[np.ndarray]]:
            return self.mean_vectors([self.theta(problems[i].names, x) for i, x in items], label)

        return gauss_newton_many(evaluate, [p.problem for p in problems], y_meas, weight, iterations, starts)

    def support(self, names: Sequence[str]) -> list[tuple[np.ndarray, np.ndarray]]:
        """Every kept point that sets exactly these parameters, as (x, mean vector)."""
        out = []
        for pred in self.kept.values():
            if set(pred.theta) != set(names) or not pred.ok:
                continue
            y = self.mean(pred)
            if y is not None:
                out.append((np.array([self.parameters[n].to_x(pred.theta[n]) for n in names]), y))
        return out

    def pairing(self, theta_a: Theta, theta_b: Theta, noise: NoiseModel) -> float:
        """Correlation of the DEM noise of two kept points run on the same packing seeds (0: unknown)."""
        pa, pb = self.get(theta_a), self.get(theta_b)
        if pa is None or pb is None or not (pa.ok and pb.ok):
            return 0.0
        return paired_correlation(self.seeds(pa), self.seeds(pb), noise.sigma_seed)
