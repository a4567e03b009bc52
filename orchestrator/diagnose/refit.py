"""Step 5, the refits: each promising candidate fitted jointly with the base parameters, in lockstep.

One parallel batch per iteration for all refits (:meth:`.points.Points.fit`). The local model of a
refit is the calibrated base's with the candidate's probe sensitivity as one more column; its
support holds every base point run so far (the effect at its null value) and the two probe
points. Each refit has three starts: the step from the calibrated base; one from the base as
given (the calibration may have bent the base parameters to mimic the effect); and the effect
alone added to the base as given (measured: with hidden rolling resistance μr 0.15 the
calibration pushed friction to 1, and both other starts crawled along the friction-rolling valley).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orchestrator.diagnose.baseline import Baseline
from orchestrator.diagnose.calibration import Calibration
from orchestrator.diagnose.fit import FitResult, LocalModel, Problem, solve_step
from orchestrator.diagnose.inputs import Inputs
from orchestrator.diagnose.points import NamedProblem
from orchestrator.diagnose.probes import Ranking
from orchestrator.diagnose.runs import Theta

EFFECT_TRUST = 0.5  # in prior-range units


@dataclass
class Refit:
    """One candidate's joint fit: its name, its parameters (the base's, then the effect's), its
    problem and its three starting points."""

    effect: str
    fit: NamedProblem
    starts: list[np.ndarray]


@dataclass
class Refits:
    """The refits of the promising candidates and their results on the first K seeds."""

    items: list[Refit]
    results: list[FitResult]
    thetas: list[Theta]  # the refits' points

    @property
    def names(self) -> list[str]:
        return [r.effect for r in self.items]


def refit_problem(inputs: Inputs, baseline: Baseline, calibration: Calibration, ranking: Ranking,
                  name: str) -> Refit:
    """The joint fit of candidate ``name`` with the base parameters, and its three starts."""
    space, base_fit, y_meas, w = inputs.space, calibration.fit, baseline.obs.y_meas, baseline.noise.weight
    effect = inputs.effects[name]
    direction = ranking.directions[name]
    d, x_null = direction.d, direction.x_null
    names = space.names + [effect.parameter.name]
    model = LocalModel(np.append(base_fit.x, x_null), base_fit.y, np.column_stack([base_fit.model.J, d]))
    prob = Problem(model, np.append(space.lo, min(0.0, x_null)), np.append(space.hi, max(1.0, x_null)),
                   np.append(space.trust, EFFECT_TRUST))
    support = [(np.append(x, x_null), y) for x, y in baseline.points.support(space.names)]
    x_probe = effect.parameter.to_x(effect.probe)
    support.append((np.append(base_fit.x, x_probe), base_fit.y + d * (x_probe - x_null)))
    d_given = ranking.given_directions.get(name, d)
    support.append((np.append(space.x_start, x_probe), baseline.y_start + d_given * (x_probe - x_null)))
    prob.support.extend(support)
    from_given = LocalModel(np.append(space.x_start, x_null), baseline.y_start, np.column_stack([baseline.J, d_given]))
    effect_only = np.arange(len(names)) == len(space.names)
    starts = [solve_step(model, y_meas, w, prob.lo, prob.hi, prob.trust),
              solve_step(from_given, y_meas, w, prob.lo, prob.hi, 2 * prob.trust),
              solve_step(from_given, y_meas, w, prob.lo, prob.hi, 2 * prob.trust, free=effect_only)]
    return Refit(name, NamedProblem(names, prob), starts)


def refit(inputs: Inputs, baseline: Baseline, calibration: Calibration, ranking: Ranking) -> Refits:
    """Refit every promising candidate (``Options.refit_iterations`` batches after the starts)."""
    items = [refit_problem(inputs, baseline, calibration, ranking, s.name) for s in ranking.promising]
    points = baseline.points
    results = points.fit([r.fit for r in items], baseline.obs.y_meas, baseline.noise.weight,
                         inputs.options.refit_iterations, "refit", [r.starts for r in items])
    return Refits(items, results, [points.theta(r.fit.names, res.x) for r, res in zip(items, results)])
