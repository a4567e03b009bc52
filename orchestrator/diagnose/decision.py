"""Step 6, confirmation and decision: fresh seeds, the acceptance rules, the order of the accepted.

The calibrated base and every refit get ``Options.confirm_seeds`` fresh seeds
(:func:`add_seeds`), so the decisions do not inherit the luck of the point that was selected.
Every refit is then decided (:func:`decide_all`, :func:`.selection.decide`): ΔBIC beyond the
DEM noise of the two predictions (paired on common packings), a better left-out test, a fitted
value away from the null value. When the best candidate fails only the noise margin, all points
get as many more seeds as the margin would need (:func:`seeds_needed`, at most
``Options.max_seeds``) and are decided again. Accepted effects that fit within their priors come
before those whose refit ends on a prior bound (:func:`prefer_within_priors`); two accepted
effects closer in BIC than 2 + 1 sd of the DEM noise are look-alikes the data cannot tell apart,
unless only the runner-up needs a prior bound (:func:`is_rival`, :func:`look_alikes`).

What the decisions rest on for K seeds is one value, :class:`Evidence`; adding seeds makes a new one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from orchestrator.diagnose.baseline import Baseline
from orchestrator.diagnose.calibration import Calibration
from orchestrator.diagnose.fit import FitResult, LocalModel, weighted_chi2
from orchestrator.diagnose.inputs import Inputs
from orchestrator.diagnose.noise import NoiseModel, delta_chi2_noise_var
from orchestrator.diagnose.parameters import Parameter
from orchestrator.diagnose.points import Observation, Points
from orchestrator.diagnose.probes import Ranking
from orchestrator.diagnose.refit import Refits
from orchestrator.diagnose.runs import Theta
from orchestrator.diagnose.selection import NOISE_SIGMAS, Decision, bic, decide, loo_chi2

NULL_TOLERANCE = 0.02  # fitted within 2 % of the prior range of the null value: "off"
AMBIGUOUS_BIC = 2.0  # two accepted effects closer in BIC than this plus 1 sd of DEM noise: not told apart


@dataclass(frozen=True)
class Evidence:
    """What the decisions rest on, for model means over ``k`` seeds per point: the calibrated
    base's fit, every refit's, the noise model and the base's left-out χ² (None: one test)."""

    k: int
    base_fit: FitResult
    refits: list[FitResult]
    noise: NoiseModel
    loo_base: Optional[float]


@dataclass
class Decisions:
    """The evidence the last decisions used, the accepted effects (best first) and the look-alikes."""

    evidence: Evidence
    accepted: list[str]
    indistinct: list[tuple[str, str, float]]


def first_evidence(inputs: Inputs, baseline: Baseline, calibration: Calibration, refits: Refits) -> Evidence:
    """The evidence of the first K seeds."""
    space = inputs.space
    loo_base = loo_chi2(calibration.fit.model, baseline.obs.y_meas, baseline.noise.weight, baseline.obs.blocks,
                        space.lo, space.hi)
    return Evidence(inputs.options.seeds, calibration.fit, list(refits.results), baseline.noise, loo_base)


def confirm(points: Points, obs: Observation, thetas: Sequence[Theta], fits: Sequence[FitResult],
            new_seeds: Sequence[int], n_seeds: int) -> tuple[list[FitResult], NoiseModel]:
    """The fits re-evaluated with the runs of ``new_seeds`` added (their merged predictions kept),
    and the noise model for means over ``n_seeds`` seeds. A point whose new runs failed keeps its fit."""
    fresh = points.run(thetas, "confirm", new_seeds)
    noise = obs.noise(n_seeds)
    w = noise.weight
    confirmed = []
    for t, f, fit in zip(thetas, fresh, fits):
        old = points.get(t)
        merged = old.merged(f) if old is not None and f.ok else old
        y_c = points.mean(merged) if merged is not None and merged.ok else None
        if merged is None or y_c is None:
            confirmed.append(fit)
            continue
        points.keep(t, merged)
        confirmed.append(FitResult(fit.x, y_c, weighted_chi2(y_c, obs.y_meas, w), LocalModel(fit.x, y_c, fit.model.J),
                                   fit.history, fit.evaluations))
    return confirmed, noise


def add_seeds(inputs: Inputs, baseline: Baseline, calibration: Calibration, refits: Refits, evidence: Evidence,
              more: int) -> Evidence:
    """The base and every refit re-evaluated with ``more`` fresh seeds: the evidence of K + more seeds."""
    new_seeds = [inputs.base.seed + evidence.k + i for i in range(more)]
    k = evidence.k + more
    fits, noise = confirm(baseline.points, baseline.obs, [calibration.theta] + refits.thetas,
                          [evidence.base_fit] + evidence.refits, new_seeds, k)
    loo_base = loo_chi2(fits[0].model, baseline.obs.y_meas, noise.weight, baseline.obs.blocks, inputs.space.lo,
                        inputs.space.hi)
    return Evidence(k, fits[0], fits[1:], noise, loo_base)


def decide_all(inputs: Inputs, baseline: Baseline, calibration: Calibration, ranking: Ranking, refits: Refits,
               evidence: Evidence) -> list[str]:
    """Decide every refitted candidate (:func:`.selection.decide`); the names of the accepted."""
    points, y_meas, noise, base_fit = baseline.points, baseline.obs.y_meas, evidence.noise, evidence.base_fit
    w = noise.weight
    by_name = ranking.by_name
    accepted: list[str] = []
    for refit, res in zip(refits.items, evidence.refits):
        c = by_name[refit.effect]
        p_names, prob = refit.fit.names, refit.fit.problem
        c.fit = res
        param = c.effect.parameter
        x_eff = float(res.x[-1])
        c.value = param.from_x(x_eff)
        cov_c = res.covariance(w, noise.n_eff_total)
        c.stderr = param.standard_error(x_eff, cov_c[-1, -1])
        at_null = abs(x_eff - param.to_x(c.effect.null_value(inputs.base))) < NULL_TOLERANCE
        loo_ext = loo_chi2(res.model, y_meas, w, baseline.obs.blocks, prob.lo, prob.hi)
        c.noise_correlation = points.pairing(calibration.theta, points.theta(p_names, res.x), noise)
        sd = math.sqrt(delta_chi2_noise_var(noise, noise.whiten(base_fit.y, y_meas), noise.whiten(res.y, y_meas),
                                            evidence.k, c.noise_correlation))
        c.decision = decide(base_fit.chi2, len(inputs.space.names), res.chi2, len(p_names), noise.n_eff_total,
                            evidence.loo_base, loo_ext, at_null, inputs.options.bic_threshold, sd,
                            c.noise_correlation)
        c.status = "accepted" if c.decision.accepted else "rejected"
        c.bound_notes = bound_notes(p_names, res.x, prob.lo, prob.hi, inputs.parameters)
        for note in c.bound_notes:
            if note not in c.reasons:  # a marginal decision is made twice
                c.reasons.append(note)
        if c.decision.accepted:
            accepted.append(refit.effect)
    return accepted


def prefer_within_priors(accepted: Sequence[str], chi2: dict[str, float], pinned: dict[str, bool]) -> list[str]:
    """The accepted effects, best first: those whose refit ends inside every prior before those that
    end on a prior bound, each group by χ². A fit on a bound says that the data pull the parameter
    past what the prior allows as physical, so its χ² is no fair score against an explanation
    that fits within the priors (measured: hidden rolling resistance was "explained" better by
    membrane restraint, but only with friction at its bound of 1 and E_m t_m at 2000 N/m)."""
    return sorted(accepted, key=lambda n: (pinned.get(n, False), chi2[n]))


def is_rival(first_bounds: Sequence[str], second_bounds: Sequence[str]) -> bool:
    """Whether the runner-up can make the first accepted effect ambiguous: not when only the
    runner-up's fit ends on a prior bound."""
    return not (second_bounds and not first_bounds)


def bound_notes(names: Sequence[str], x: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                parameters: dict[str, Parameter], tol: float = 1e-3) -> list[str]:
    """Notes for a refit that ends on the bound of a prior: the data pull that parameter further
    than the prior allows, so the fitted values (and a decision resting on them) are suspect. The
    last name is the effect's, whose lower bound is its null value (no note there)."""
    out = []
    for i, (n, xi, a, b) in enumerate(zip(names, x, lo, hi)):
        width = tol * (b - a)
        edge = "upper" if xi >= b - width else "lower" if xi <= a + width and i < len(names) - 1 else None
        if edge:
            out.append(f"{n} ends on the {edge} bound of its prior ({parameters[n].from_x(float(xi)):.4g}): "
                       "the data pull it further; the fitted values are suspect")
    return out


def seeds_needed(decisions: Sequence[Optional[Decision]], k_model: int, threshold: float, max_seeds: int) -> int:
    """Seeds to add when the best candidate fails only the DEM-noise margin of its ΔBIC.

    The noise sd falls as 1/sqrt(K), so K' = K (3 sd / (|ΔBIC| − threshold))² seeds would meet
    the margin if ΔBIC held; one more for safety. 0 when no decision is marginal or K' exceeds
    ``max_seeds``.
    """
    best = 0
    for d in decisions:
        if d is None or d.accepted or d.at_null or d.noise_sd <= 0:
            continue
        if d.loo_base is not None and d.loo_extended is not None and d.loo_extended >= d.loo_base:
            continue
        excess = -d.delta_bic - threshold
        if excess <= 0:
            continue
        k_new = math.ceil(k_model * (NOISE_SIGMAS * d.noise_sd / excess) ** 2) + 1
        if k_new <= max_seeds:
            best = max(best, k_new - k_model)
    return best


def look_alikes(inputs: Inputs, baseline: Baseline, ranking: Ranking, evidence: Evidence, accepted: Sequence[str],
                fits: dict[str, FitResult]) -> list[tuple[str, str, float]]:
    """The first two accepted effects when they end closer in BIC than 2 plus one sd of the DEM noise
    and the runner-up is a rival (measured on the CI case, hidden rolling resistance μr 0.15 with
    the resolution term: membrane restraint at 2000 N/m with friction 1.0, both on their bounds,
    ended 10 in BIC below rolling resistance, μ 0.28 and μr 0.11, inside the 2 + 1 sd margin),
    with the cosine of their projected signatures (NaN: not look-alike signatures)."""
    by_name = ranking.by_name
    if len(accepted) < 2 or not is_rival(by_name[accepted[0]].bound_notes, by_name[accepted[1]].bound_notes):
        return []
    names, points, noise, y_meas = inputs.space.names, baseline.points, evidence.noise, baseline.obs.y_meas
    a, b = accepted[0], accepted[1]
    fit_a, fit_b = fits[a], fits[b]
    bic_a = bic(fit_a.chi2, len(names) + 1, noise.n_eff_total)
    bic_b = bic(fit_b.chi2, len(names) + 1, noise.n_eff_total)
    corr_ab = points.pairing(points.theta(names + [by_name[a].effect.parameter.name], fit_a.x),
                             points.theta(names + [by_name[b].effect.parameter.name], fit_b.x), noise)
    sd_ab = math.sqrt(delta_chi2_noise_var(noise, noise.whiten(fit_a.y, y_meas), noise.whiten(fit_b.y, y_meas),
                                           evidence.k, corr_ab))
    if abs(bic_a - bic_b) >= AMBIGUOUS_BIC + sd_ab:
        return []
    cosines = {frozenset((p, q)): cos for p, q, cos in ranking.similar}
    return [(a, b, cosines.get(frozenset((a, b)), float("nan")))]


def decide_candidates(inputs: Inputs, baseline: Baseline, calibration: Calibration, ranking: Ranking,
                      refits: Refits) -> Decisions:
    """Confirm on fresh seeds, decide, reseed a marginal decision, order the accepted, find look-alikes."""
    options, by_name = inputs.options, ranking.by_name
    evidence = first_evidence(inputs, baseline, calibration, refits)
    if options.confirm_seeds > 0:
        evidence = add_seeds(inputs, baseline, calibration, refits, evidence, options.confirm_seeds)
    accepted = decide_all(inputs, baseline, calibration, ranking, refits, evidence)
    # a marginal decision (the evidence is there, the DEM noise margin cannot yet tell) gets more seeds
    more = 0 if accepted else seeds_needed([by_name[n].decision for n in refits.names], evidence.k,
                                           options.bic_threshold, options.max_seeds)
    if more:
        for n in refits.names:
            by_name[n].reasons.append(f"marginal at {evidence.k} seeds: decided again on {evidence.k + more}")
        evidence = add_seeds(inputs, baseline, calibration, refits, evidence, more)
        accepted = decide_all(inputs, baseline, calibration, ranking, refits, evidence)
    fits = dict(zip(refits.names, evidence.refits))
    accepted = prefer_within_priors(accepted, {n: fits[n].chi2 for n in accepted},
                                    {n: bool(by_name[n].bound_notes) for n in accepted})
    for n in accepted[1:]:
        if not is_rival(by_name[accepted[0]].bound_notes, by_name[n].bound_notes):
            by_name[n].reasons.append(f"not preferred and no rival: its fit needs a prior bound, "
                                      f"{by_name[accepted[0]].effect.title} fits within its priors")
    return Decisions(evidence, accepted, look_alikes(inputs, baseline, ranking, evidence, accepted, fits))
