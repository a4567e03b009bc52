"""Accepting an effect: ΔBIC with an effective sample size, and a left-out measured test.

BIC = χ² + k ln n_eff (χ² of the noise-weighted residuals, k fitted parameters, n_eff the
effective number of independent observations, :mod:`.noise`). An effect is accepted when
(1) ΔBIC = BIC_extended − BIC_base ≤ −(threshold + 3 sd), threshold 6 (strong evidence) and sd
the standard deviation of Δχ² that the DEM noise of the two model predictions alone causes
(:func:`.noise.delta_chi2_noise_var`; both run on the same packing seeds, so their noise is
correlated and their difference is less noisy than either χ²): the improvement must stand out
of the evaluation noise,
(2) it predicts a measured test (a confining pressure, or a sample height) left out of the fit
better than the base model does: for each test in turn, both models are refitted on the others
(on their local linear models) and the χ² of the left-out test is summed (with a single test
this check is not available), and
(3) its fitted value is not at its null value. An accepted effect leaves a χ² per effective
observation; above :func:`fit_limit` = 1 + 2 sqrt(2/n_eff) (the 2-sigma upper end of χ²/n_eff for
a model that fits within the noise) it is named with low confidence: it explains part of the
gap only, or stands in for something else. The same limit tells "no effect needed" from
"unexplained" for the calibrated base.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from orchestrator.diagnose.fit import LocalModel, solve_step, weighted_chi2

BIC_THRESHOLD = 6.0
NOISE_SIGMAS = 3.0  # the improvement must exceed this many sd of its own DEM noise
FIT_LIMIT: Optional[float] = None  # None: fit_limit(n_eff)


def fit_limit(n_eff: float) -> float:
    """Largest χ²/n_eff that still counts as a fit within the noise (about 2 sigma of χ²)."""
    return 1.0 + 2.0 * math.sqrt(2.0 / max(n_eff, 1.0))


def bic(chi2: float, k: int, n_eff: float) -> float:
    return float(chi2 + k * math.log(max(n_eff, 1.0)))


def loo_chi2(model: LocalModel, y_meas: np.ndarray, weight: np.ndarray, blocks: Sequence[np.ndarray],
             lo: np.ndarray, hi: np.ndarray) -> Optional[float]:
    """Σ over blocks of the χ² of a block predicted from a refit on the other blocks (None: < 2 blocks)."""
    if len(blocks) < 2:
        return None
    total = 0.0
    for rows in blocks:
        x = solve_step(model, y_meas, weight, lo, hi, rows=~rows)
        total += weighted_chi2(model.predict(x), y_meas, weight, rows)
    return total


@dataclass(frozen=True)
class Decision:
    """Why a candidate was accepted or rejected."""

    accepted: bool
    delta_bic: float
    loo_base: Optional[float]
    loo_extended: Optional[float]
    at_null: bool
    reasons: tuple[str, ...]
    noise_sd: float = 0.0


def decide(chi2_base: float, k_base: int, chi2_ext: float, k_ext: int, n_eff: float,
           loo_base: Optional[float], loo_ext: Optional[float], at_null: bool,
           threshold: float = BIC_THRESHOLD, noise_sd: float = 0.0, pairing: Optional[float] = None) -> Decision:
    """Apply the three acceptance rules; the reasons say which passed or failed."""
    d = bic(chi2_ext, k_ext, n_eff) - bic(chi2_base, k_base, n_eff)
    reasons = []
    need = threshold + NOISE_SIGMAS * noise_sd
    ok_bic = d <= -need
    paired = f", paired on common packings, c = {pairing:.2f}" if pairing else ""
    reasons.append(f"ΔBIC = {d:+.1f} ({'≤' if ok_bic else '>'} −{need:.1f}"
                   + (f" = −({threshold:g} + {NOISE_SIGMAS:g} × {noise_sd:.1f} DEM noise{paired})" if noise_sd > 0 else "")
                   + ")")
    ok_loo = True
    if loo_base is not None and loo_ext is not None:
        ok_loo = loo_ext < loo_base
        reasons.append(f"left-out test χ² {loo_ext:.1f} vs base {loo_base:.1f} ({'better' if ok_loo else 'not better'})")
    else:
        reasons.append("left-out test check not available (one test)")
    if at_null:
        reasons.append("fitted value at the null value (effect off)")
    return Decision(ok_bic and ok_loo and not at_null, d, loo_base, loo_ext, at_null, tuple(reasons), noise_sd)
