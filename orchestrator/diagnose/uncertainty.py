"""Step 9, the final model's 95 % intervals (:mod:`.intervals`) from the runs the diagnosis made.

The surrogate is built from every kept prediction whose parameters are the final model's, or a
subset of them with the missing ones effect parameters at their null value (the base runs are
the extended model with the effect off, as a refit's support is). The runs of the walk lie along
its path; where a valley curves away from it the surrogate can only continue it linearly, so
``Options.interval_checks`` batches run the model where the surrogate matters most, and the
profiles are redrawn after each: first 2p + 1 points of a Latin hypercube around the fit, then
the surrogate's minimum and beyond both ends of every profile (2p + 1 points again), each point
on one packing seed (:data:`CHECK_SEEDS`), the next batch only while the last one still moved an
interval's end (:func:`settled`). The walk
can stop well short of the minimum along a valley (on the analytic stand-in with a hidden
rolling resistance of 0.16, χ² 131 at the fit against 30 at the truth); the second batch is what
follows the valley there (bench/validate_intervals.py measures the coverage with 1 and 2).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from orchestrator.diagnose.baseline import Baseline
from orchestrator.diagnose.decision import Decisions
from orchestrator.diagnose.inputs import Inputs
from orchestrator.diagnose.intervals import DESIGN_SPAN, Intervals, estimate
from orchestrator.diagnose.noise import chi2_noise_var
from orchestrator.diagnose.points import key
from orchestrator.diagnose.refit import EFFECT_TRUST
from orchestrator.diagnose.runs import Theta
from orchestrator.diagnose.verdict import Final

#: packing seeds per check run: the surrogate averages over neighbouring runs and counts each
#: run's seeds in its noise, so one seed per point spreads the batch over more of the valley
CHECK_SEEDS = 1
#: the next check batch runs only while the last one moved a profile's end by more than this
#: share of its interval's width
SETTLED = 0.25


def null_coordinates(inputs: Inputs) -> dict[str, float]:
    """Each effect parameter's null value (the effect off) in internal coordinates."""
    return {e.parameter.name: e.parameter.to_x(e.null_value(inputs.base)) for e in inputs.effects.values()}


def model_points(inputs: Inputs, baseline: Baseline,
                 names: Sequence[str]) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """(x, mean vector, seeds) of every kept run of the model with parameters ``names`` or a
    null-effect part of it."""
    nulls = null_coordinates(inputs)
    points = baseline.points
    out = []
    for pred in points.kept.values():
        if not pred.ok or not set(pred.theta) <= set(names):
            continue
        missing = [n for n in names if n not in pred.theta]
        if any(n not in nulls for n in missing):
            continue
        y = points.mean(pred)
        if y is None:
            continue
        x = [inputs.parameters[n].to_x(pred.theta[n]) if n in pred.theta else nulls[n] for n in names]
        out.append((np.array(x, dtype=float), y, min(len(c) for c in pred.curves)))
    return out


def final_bounds(inputs: Inputs, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """The final model's bounds in internal coordinates: the base space's, then each effect
    parameter's prior range [0, 1] widened to hold its null value (as the refits' problems)."""
    space = inputs.space
    nulls = null_coordinates(inputs)
    lo, hi = list(space.lo), list(space.hi)
    for n in names[len(space.names):]:
        lo.append(min(0.0, nulls.get(n, 0.0)))
        hi.append(max(1.0, nulls.get(n, 1.0)))
    return np.array(lo), np.array(hi)


def final_intervals(inputs: Inputs, baseline: Baseline, decisions: Decisions, final: Final) -> Intervals:
    """The intervals of the final model's parameters (and the joint regions of correlated pairs)."""
    space, names = inputs.space, final.names
    lo, hi = final_bounds(inputs, names)
    scale = np.append(space.trust, np.full(len(names) - len(space.names), EFFECT_TRUST))
    noise = decisions.evidence.noise

    def draw() -> Intervals:
        runs = model_points(inputs, baseline, names) or [(final.fit.x, final.fit.y, decisions.evidence.k)]
        return estimate([(x, y) for x, y, _ in runs], names, inputs.parameters, final.fit.x, baseline.obs.y_meas,
                        noise.weight, lo, hi, scale, final.fit.model.J,
                        noise.n_eff_total, baseline.obs.layout, [k for _, _, k in runs], noise.sigma_seed,
                        [chi2_noise_var(noise, noise.whiten(y, baseline.obs.y_meas), k) for _, y, k in runs])

    intervals, checks = draw(), 0
    seeds = list(baseline.points.evaluator.seeds)[:CHECK_SEEDS]
    # the check batches follow a valley between an effect and the base parameters; the base alone
    # (no effect named) keeps the intervals of its calibration's runs
    rounds = inputs.options.interval_checks if len(names) > len(space.names) else 0
    for round_ in range(rounds):
        xs = (intervals.design_points(2 * len(names) + 1, seed=inputs.base.seed) if round_ == 0
              else intervals.check_points())
        thetas = new_points(baseline, names, xs)
        if not thetas:
            break
        baseline.points.mean_vectors(thetas, "intervals", seeds)
        checks += len(thetas)
        before, intervals = intervals, draw()
        if settled(before, intervals):
            break
    intervals.checks = checks
    return intervals


def settled(before: Intervals, after: Intervals) -> bool:
    """Whether no end of any profile moved by more than SETTLED of its interval's width (internal
    units, at least the design span): a further check batch would change little."""
    for name, end in after.ends.items():
        old = before.ends.get(name)
        if old is None:
            return False
        width = max(old.high - old.low, DESIGN_SPAN)
        if max(abs(end.low - old.low), abs(end.high - old.high)) > SETTLED * width:
            return False
    return True


def new_points(baseline: Baseline, names: Sequence[str], xs: Sequence[np.ndarray]) -> list[Theta]:
    """The points of ``xs`` not run yet, each once."""
    out: dict[tuple, Theta] = {}
    for x in xs:
        theta = baseline.points.theta(names, x)
        k = key(theta)
        if baseline.points.get(theta) is None and k not in out:
            out[k] = theta
    return list(out.values())
