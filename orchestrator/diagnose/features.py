"""Curve features of one triaxial test, computed the same way for measured and simulated curves.

Both curves are first sampled at the same strain points (the measured ones), so that the
features differ only because the responses differ, not because of their discretisation.
Compression positive (a contracting sample has εv > 0), SI units.

=====================  ==================================================================
feature                definition
=====================  ==================================================================
``E_i``                least-squares slope of q(εa) up to half the peak (at least 2 points)
``E50``                secant modulus q50/εa(q50), q50 = half the peak
``peak_q``             maximum of the 3-point smoothed q
``eps_a_peak``         εa at that maximum
``q_large``            mean q over the last 20 % of the strain range
``max_contraction``    maximum εv
``dilatancy_angle``    max of ψ = asin(d/(2 + d)), d = -dεv/dεa of the 5-point smoothed εv (deg)
``eps_v_final``        mean εv over the last 20 % of the strain range
=====================  ==================================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from orchestrator.analysis.curves import dilatancy_angle_deg, secant_e50, smooth

LARGE_STRAIN_FRACTION = 0.2


@dataclass(frozen=True)
class FeatureInfo:
    """What a feature is, its unit, and whether it scales with the confining pressure."""

    description: str
    unit: str
    display_unit: str
    display_scale: float
    stress_like: bool
    needs_eps_v: bool = False


FEATURES: dict[str, FeatureInfo] = {
    "E_i": FeatureInfo("initial modulus E_i", "Pa", "MPa", 1e-6, True),
    "E50": FeatureInfo("secant modulus E50", "Pa", "MPa", 1e-6, True),
    "peak_q": FeatureInfo("peak deviator q_peak", "Pa", "kPa", 1e-3, True),
    "eps_a_peak": FeatureInfo("axial strain at peak", "-", "%", 100.0, False),
    "q_large": FeatureInfo("q at large strain", "Pa", "kPa", 1e-3, True),
    "max_contraction": FeatureInfo("maximum contraction εv,max", "-", "%", 100.0, False, True),
    "dilatancy_angle": FeatureInfo("maximum dilatancy angle ψ", "deg", "°", 1.0, False, True),
    "eps_v_final": FeatureInfo("εv at large strain", "-", "%", 100.0, False, True),
}


def _initial_slope(eps_a: np.ndarray, q: np.ndarray, i_peak: int) -> float:
    half = 0.5 * q[i_peak]
    idx = [i for i in range(i_peak + 1) if q[i] <= half or i == 0]
    if len(idx) < 2:
        idx = [0, 1]
    x, y = eps_a[idx], q[idx]
    if np.ptp(x) == 0:
        return float("nan")
    return float(np.polyfit(x, y, 1)[0])


def curve_features(eps_a: np.ndarray, q: np.ndarray, eps_v: Optional[np.ndarray] = None) -> dict[str, float]:
    """All features of one curve (NaN for the εv features when εv is absent)."""
    eps_a, q = np.asarray(eps_a, dtype=float), np.asarray(q, dtype=float)
    q_s = smooth(q, 3)
    i_peak = int(np.argmax(q_s))
    span = eps_a[-1] - eps_a[0]
    late = eps_a >= eps_a[-1] - LARGE_STRAIN_FRACTION * span
    out = {
        "E_i": _initial_slope(eps_a, q, i_peak),
        "E50": secant_e50(eps_a, q_s, i_peak),
        "peak_q": float(q_s[i_peak]),
        "eps_a_peak": float(eps_a[i_peak]),
        "q_large": float(np.mean(q[late])),
    }
    nan = float("nan")
    if eps_v is None or len(eps_a) < 3:
        out.update(max_contraction=nan, dilatancy_angle=nan, eps_v_final=nan)
        return out
    eps_v = np.asarray(eps_v, dtype=float)
    rate = -np.gradient(smooth(eps_v, 5), eps_a)
    d = float(np.nanmax(rate))
    out["max_contraction"] = float(np.max(eps_v))
    out["dilatancy_angle"] = dilatancy_angle_deg(d)
    out["eps_v_final"] = float(np.mean(eps_v[late]))
    return out
