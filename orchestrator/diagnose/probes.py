"""Step 4, probes and ranking: what each candidate's signature can explain beyond the base parameters.

One batch: a probe run per spec candidate at the calibrated base (its sensitivity d = Δy/Δx
there, for the ranking) and at the base as given (the refit's second start); transform
candidates run no solver (their curves are transformed). In whitened space the ranking
(:func:`.ranking.rank`) projects each sensitivity on the base parameters' and scores what is
left: the Δχ² its best step, clipped to the prior, can still remove, and its identifiability
|w⊥|/|w|. Candidates whose Δχ² exceeds ln n_eff with identifiability above 0.05 are promising,
the ``Options.top`` best of them go on to the refit; look-alike signatures (|cos| ≥ 0.9) are noted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from orchestrator.diagnose.baseline import Baseline
from orchestrator.diagnose.calibration import Calibration
from orchestrator.diagnose.effects import Effect
from orchestrator.diagnose.fit import FitResult
from orchestrator.diagnose.inputs import Inputs
from orchestrator.diagnose.ranking import Score, rank, similar_pairs
from orchestrator.diagnose.selection import Decision

MIN_IDENTIFIABILITY = 0.05  # below: the base parameters absorb the candidate's signature


@dataclass
class Candidate:
    """One candidate's path through the diagnosis."""

    effect: Effect
    score: Optional[Score] = None
    fit: Optional[FitResult] = None
    decision: Optional[Decision] = None
    value: Optional[float] = None
    stderr: Optional[float] = None
    status: str = "not ranked"
    reasons: list[str] = field(default_factory=list)  # ranking and seeding notes; the decision's are in decision
    similar_to: list[str] = field(default_factory=list)
    noise_correlation: float = 0.0  # of its refit's DEM noise with the base's (same packing seeds)
    bound_notes: list[str] = field(default_factory=list)  # parameters of its refit that end on a prior bound


@dataclass(frozen=True)
class Direction:
    """A candidate's sensitivity at the calibrated base, per unit of its internal coordinate, and the
    internal coordinate of its null value."""

    d: np.ndarray
    x_null: float

    @property
    def step_lo(self) -> float:
        return min(0.0, self.x_null) - self.x_null

    @property
    def step_hi(self) -> float:
        return max(1.0, self.x_null) - self.x_null


@dataclass
class Ranking:
    """Every candidate with its status, the sensitivities, and which go on to the refit."""

    candidates: list[Candidate]
    directions: dict[str, Direction]  # at the calibrated base
    given_directions: dict[str, np.ndarray]  # at the base as given
    promising: list[Score]  # best first, at most Options.top
    similar: list[tuple[str, str, float]]  # look-alike signatures among those above ln n_eff

    @property
    def by_name(self) -> dict[str, Candidate]:
        return {c.effect.name: c for c in self.candidates}


def probe_and_rank(inputs: Inputs, baseline: Baseline, calibration: Calibration) -> Ranking:
    """Run the probes (one batch) and rank the candidates."""
    points, noise, base_fit = baseline.points, baseline.noise, calibration.fit
    w = noise.weight
    cands = [Candidate(e) for e in inputs.candidates]
    probe_thetas = [{**calibration.theta, c.effect.parameter.name: c.effect.probe} for c in cands]
    given_thetas = [{**inputs.start, c.effect.parameter.name: c.effect.probe} for c in cands]
    # one batch: the probes at the calibrated base (ranking) and at the base as given (second start)
    all_probes = points.run(probe_thetas + given_thetas, "probe") if cands else []
    probes, given_probes = all_probes[: len(cands)], all_probes[len(cands):]
    given_directions: dict[str, np.ndarray] = {}
    directions: dict[str, Direction] = {}
    for c, t, p in zip(cands, given_thetas, given_probes):
        points.keep(t, p)
        y_g = points.mean(p) if p.ok else None
        dx = c.effect.parameter.to_x(c.effect.probe) - c.effect.parameter.to_x(c.effect.null_value(inputs.base))
        if y_g is not None and dx != 0:
            given_directions[c.effect.name] = np.nan_to_num((y_g - baseline.y_start) / dx)
    for c, t, p in zip(cands, probe_thetas, probes):
        points.keep(t, p)
        param = c.effect.parameter
        x_null = param.to_x(c.effect.null_value(inputs.base))
        dx = param.to_x(c.effect.probe) - x_null
        y_p = points.mean(p) if p.ok else None
        if y_p is None or dx == 0:
            c.status = "probe run failed" if y_p is None else "probe equals the null value"
            continue
        directions[c.effect.name] = Direction(np.nan_to_num((y_p - base_fit.y) / dx), x_null)
    r_base = noise.whiten(base_fit.y, baseline.obs.y_meas)
    B = base_fit.model.J * w[:, None]
    scores = rank(r_base, B, {k: (v.d * w, v.step_lo, v.step_hi) for k, v in directions.items()})
    by_name = {c.effect.name: c for c in cands}
    penalty = math.log(max(noise.n_eff_total, 1.0))
    for s in scores:
        by_name[s.name].score = s
        by_name[s.name].status = "ranked"
    promising = [s for s in scores if s.reduction > penalty and s.identifiability > MIN_IDENTIFIABILITY][
        : inputs.options.top]
    for s in scores:
        if s not in promising:
            c = by_name[s.name]
            c.status = "not refitted"
            c.reasons.append(f"Δχ² available {s.reduction:.1f} " + (
                f"≤ ln n_eff = {penalty:.1f}" if s.reduction <= penalty else "but not among the top candidates")
                + (f"; identifiability {s.identifiability:.2f} (absorbed by the base parameters)"
                   if s.identifiability <= MIN_IDENTIFIABILITY else ""))
    similar = similar_pairs([s for s in scores if s.reduction > penalty])
    for a, b, _ in similar:
        by_name[a].similar_to.append(b)
        by_name[b].similar_to.append(a)
    return Ranking(cands, directions, given_directions, promising, similar)
