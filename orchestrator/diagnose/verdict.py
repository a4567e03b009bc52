"""Step 7, the verdict: the final model, the optional pair of effects, and what the diagnosis says.

The final model is the calibrated base, or the base with the first accepted effect. With
``Options.pairs`` and two accepted effects that are not look-alikes, the two are refitted together
against the best single effect refined for as many more iterations (:func:`try_pair`: the pair
must not win by extra optimisation alone); an accepted pair becomes the final model.

The verdict (:func:`judge`): ``ambiguous`` when the first two accepted effects are look-alikes;
``effect`` when one (or the pair) is named, with low confidence when χ²/n_eff stays above the fit
limit (:func:`.selection.fit_limit`) or its fit ends on a prior bound; otherwise ``none_needed``
when the calibrated base fits within that limit and ``unexplained`` when it does not.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from orchestrator.diagnose.baseline import Baseline
from orchestrator.diagnose.calibration import Calibration
from orchestrator.diagnose.decision import NULL_TOLERANCE, Decisions, Evidence
from orchestrator.diagnose.effects import LIBRARY
from orchestrator.diagnose.fit import FitResult, LocalModel, Problem
from orchestrator.diagnose.inputs import Inputs
from orchestrator.diagnose.points import NamedProblem
from orchestrator.diagnose.probes import Candidate, Ranking
from orchestrator.diagnose.refit import EFFECT_TRUST
from orchestrator.diagnose.runs import Theta
from orchestrator.diagnose.selection import decide, fit_limit, loo_chi2


@dataclass
class PairTrial:
    """The two best accepted effects refitted together, against the best single effect."""

    effects: list[str]
    names: list[str]
    fit: FitResult
    chi2: float
    chi2_single: float
    values: dict[str, float]
    accepted: bool
    reasons: list[str]
    delta_bic: float

    def record(self) -> dict[str, Any]:
        """What the report states (everything but the fit)."""
        return {"effects": self.effects, "names": self.names, "chi2": self.chi2, "chi2_single": self.chi2_single,
                "values": self.values, "accepted": self.accepted, "reasons": self.reasons,
                "delta_bic": self.delta_bic}


@dataclass
class Final:
    """The final model: its parameters, fit, point and standard errors, and the pair trial if any."""

    names: list[str]
    fit: FitResult
    theta: Theta
    stderr: dict[str, float]
    pair: Optional[PairTrial] = None

    @property
    def pair_accepted(self) -> bool:
        return self.pair is not None and self.pair.accepted


@dataclass(frozen=True)
class Verdict:
    """``verdict`` (effect, ambiguous, none_needed or unexplained), its confidence and message, and
    the effects it names."""

    verdict: str
    confidence: str
    message: str
    named: list[str]


def try_pair(inputs: Inputs, baseline: Baseline, evidence: Evidence, a: Candidate, b: Candidate) -> Optional[PairTrial]:
    """Refit the two best accepted effects together, against the best single effect refined for as
    many more iterations (a fair comparison: the pair must not win by extra optimisation alone).
    The single effect's fit is replaced by the refined one when that is better."""
    fa, fb = a.fit, b.fit
    if fa is None or fb is None:
        return None
    space, options, y_meas = inputs.space, inputs.options, baseline.obs.y_meas
    noise = evidence.noise
    w, blocks = noise.weight, baseline.obs.blocks
    single_names = space.names + [a.effect.parameter.name]
    p_names = single_names + [b.effect.parameter.name]
    lo1, hi1 = np.append(space.lo, 0.0), np.append(space.hi, 1.0)
    trust1 = np.append(space.trust, EFFECT_TRUST)
    pair = Problem(LocalModel(np.append(fa.x, fb.x[-1]), fa.y, np.column_stack([fa.model.J, fb.model.J[:, -1]])),
                   np.append(lo1, 0.0), np.append(hi1, 1.0), np.append(trust1, EFFECT_TRUST))
    single = Problem(fa.model, lo1, hi1, trust1)
    res, res_single = baseline.points.fit([NamedProblem(p_names, pair), NamedProblem(single_names, single)], y_meas,
                                          w, options.refit_iterations, "pair")
    ref = res_single if res_single.chi2 < fa.chi2 else fa
    a.fit = ref
    loo_single = loo_chi2(ref.model, y_meas, w, blocks, lo1, hi1)
    loo_pair = loo_chi2(res.model, y_meas, w, blocks, pair.lo, pair.hi)
    at_null = abs(float(res.x[-1]) - b.effect.parameter.to_x(b.effect.null_value(inputs.base))) < NULL_TOLERANCE
    decision = decide(ref.chi2, len(single_names), res.chi2, len(p_names), noise.n_eff_total, loo_single, loo_pair,
                      at_null, options.bic_threshold)
    values = {n: inputs.parameters[n].from_x(float(x)) for n, x in zip(p_names, res.x)}
    return PairTrial([a.effect.name, b.effect.name], p_names, res, res.chi2, ref.chi2, values, decision.accepted,
                     list(decision.reasons), decision.delta_bic)


def final_model(inputs: Inputs, baseline: Baseline, calibration: Calibration, ranking: Ranking,
                decisions: Decisions) -> Final:
    """The calibrated base, or the base with the first accepted effect (or with the accepted pair)."""
    evidence, accepted, points = decisions.evidence, decisions.accepted, baseline.points
    names: list[str] = list(inputs.space.names)
    fit, theta, pair = evidence.base_fit, calibration.theta, None
    by_name = ranking.by_name
    if accepted:
        best = by_name[accepted[0]]
        names = inputs.space.names + [best.effect.parameter.name]
        if inputs.options.pairs and len(accepted) >= 2 and not decisions.indistinct:
            pair = try_pair(inputs, baseline, evidence, best, by_name[accepted[1]])  # may refine best.fit
        best_fit = best.fit
        if best_fit is None:  # pragma: no cover - every accepted candidate has a refit
            raise ValueError(f"accepted effect {best.effect.name} has no refit")
        fit = best_fit
        if pair is not None and pair.accepted:
            fit, names = pair.fit, pair.names
        theta = points.theta(names, fit.x)
    noise = evidence.noise
    cov = fit.covariance(noise.weight, noise.n_eff_total)
    stderr = {n: inputs.parameters[n].standard_error(fit.x[i], cov[i, i]) for i, n in enumerate(names)}
    return Final(names, fit, theta, stderr, pair)


def judge(inputs: Inputs, decisions: Decisions, final: Final, ranking: Ranking) -> Verdict:
    """What the diagnosis says, from the decisions and the final model's χ²."""
    options, evidence = inputs.options, decisions.evidence
    accepted, indistinct = decisions.accepted, decisions.indistinct
    n_eff = evidence.noise.n_eff_total
    limit = options.fit_limit if options.fit_limit is not None else fit_limit(n_eff)
    chi2_base_per = evidence.base_fit.chi2 / n_eff
    chi2_final_per = final.fit.chi2 / n_eff
    if accepted and indistinct:
        names_amb = sorted({n for a, b, _ in indistinct for n in (a, b)})
        return Verdict("ambiguous", "low", f"the data cannot tell apart {' and '.join(names_amb)}: each explains the "
                                           f"gap about as well; no single effect is named", [])
    if accepted:
        chosen = list(final.pair.effects) if final.pair is not None and final.pair.accepted else [accepted[0]]
        by_name = ranking.by_name
        pinned = [note.split(" ends on")[0] for n in chosen for note in by_name[n].bound_notes]
        confidence = "high" if chi2_final_per <= limit and not pinned else "low"
        why = []
        if chi2_final_per > limit:
            why.append(f"χ²/n_eff = {chi2_final_per:.2f} after adding it, above {limit:.2f}: it explains part of "
                       f"the gap only")
        if pinned:
            why.append(f"its fit ends on the prior bound of {', '.join(pinned)}: the values are suspect")
        message = (f"missing effect: {' + '.join(LIBRARY[n].title for n in chosen)}"
                   + (f" (low confidence: {'; '.join(why)})" if why else ""))
        return Verdict("effect", confidence, message, chosen)
    if chi2_base_per <= limit:
        return Verdict("none_needed", "high", f"no missing effect is needed: the calibrated base model fits the data "
                                              f"within their noise (χ²/n_eff = {chi2_base_per:.2f})", [])
    return Verdict("unexplained", "low", f"no candidate effect explains the remaining gap (χ²/n_eff = "
                                         f"{chi2_base_per:.2f} after calibrating the base); the missing physics is "
                                         f"not in the library", [])
