"""Ranking candidate effects by what their signature can explain beyond the base parameters.

In whitened space (rows multiplied by the noise weights), let r be the residual of the
calibrated base model, B the columns of the base parameters' sensitivities and w the
candidate's sensitivity (from one probe run). The part of w that the base parameters cannot
mimic is w⊥ = (I − B B⁺) w; the best step along it, α = −(r⊥·w⊥)/(w⊥·w⊥), clipped to the
prior range, lowers χ² by  Δχ² = |r⊥|² − |r⊥ + α w⊥|². ``identifiability`` = |w⊥|/|w| (near 0:
the base parameters absorb the effect). Two candidates whose w⊥ are nearly parallel
(|cos| ≥ 0.9) cannot be told apart by these data.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

SIMILAR_COS = 0.9


@dataclass(frozen=True)
class Score:
    """The ranking of one candidate."""

    name: str
    reduction: float  # Δχ² available along the projected signature
    step: float  # best internal step (clipped to the prior)
    identifiability: float
    direction: np.ndarray  # w⊥


def project_out(B: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v minus its least-squares projection on the columns of B."""
    if B.size == 0:
        return v.copy()
    coef, *_ = np.linalg.lstsq(B, v, rcond=None)
    return v - B @ coef


def score(name: str, r: np.ndarray, B: np.ndarray, w: np.ndarray, step_lo: float, step_hi: float) -> Score:
    """Δχ² available to one candidate (steps limited to [step_lo, step_hi] in internal units)."""
    r_perp = project_out(B, r)
    w_perp = project_out(B, w)
    norm2 = float(w_perp @ w_perp)
    norm_w = float(np.linalg.norm(w))
    ident = float(np.sqrt(norm2) / norm_w) if norm_w > 0 else 0.0
    if norm2 <= 0:
        return Score(name, 0.0, 0.0, ident, w_perp)
    alpha = float(np.clip(-(r_perp @ w_perp) / norm2, step_lo, step_hi))
    reduction = float(r_perp @ r_perp - np.sum((r_perp + alpha * w_perp) ** 2))
    return Score(name, reduction, alpha, ident, w_perp)


def rank(r: np.ndarray, B: np.ndarray, directions: dict[str, tuple[np.ndarray, float, float]]) -> list[Score]:
    """Scores of every candidate, best first (directions: name → (w, step_lo, step_hi))."""
    scores = [score(n, r, B, w, lo, hi) for n, (w, lo, hi) in directions.items()]
    return sorted(scores, key=lambda s: -s.reduction)


def cosine(a: np.ndarray, b: np.ndarray) -> float:
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    return float(a @ b / (na * nb)) if na > 0 and nb > 0 else 0.0


def similar_pairs(scores: Sequence[Score], threshold: float = SIMILAR_COS) -> list[tuple[str, str, float]]:
    """Pairs of candidates whose projected signatures are nearly parallel."""
    out = []
    for i, a in enumerate(scores):
        for b in scores[i + 1:]:
            c = cosine(a.direction, b.direction)
            if abs(c) >= threshold:
                out.append((a.name, b.name, c))
    return out
