"""Material response from the canonical table: peak strength, moduli, Poisson's ratio, dilatancy.

Compression positive. Definitions:
- φ_peak = asin((σ1 - σ3)/(σ1 + σ3)) at peak q, with σ1 = σa, σ3 = σr.
- E_initial: the initial tangent, the steepest least-squares slope of q against εa over
  ``INITIAL_FIT_POINTS`` consecutive rows among the first ones, up to q = ``INITIAL_Q_FRACTION``
  of the peak (the straight part after the platens' start-up transient; the shear stage writes
  its first rows densely for this, orchestrator.plan.timing.EARLY_ROWS); all of them, at least
  three, where fewer lie there (a warning). Never stretched past that fraction, where the fit
  would span the bend and give a secant below E50.
  Seed 003 Eq. 1: E = Δσa/Δεa (σ3 constant). The summary records the rows and the strain range.
- E50: secant modulus q50/εa(q50) at half the peak deviator.
- ν: seed 003 Eq. 2 as it should read, ν = -Δεr/Δεa = (1 - Δεv/Δεa)/2 over the same initial
  part. (The seed prints ½(Δεx + Δεy)/Δεa, which lacks the minus sign of the lateral strains.)
- dilatancy: the rate d = -dεv/dεa (smoothed) and the angle sin ψ = d/(2 + d), which for
  compression-positive strains equals -ε̇v/(2ε̇a - ε̇v).
- With an unload-reload cycle, peak, moduli and dilatancy come from the virgin loading curve
  (:func:`virgin_mask`); the loop itself is analysed by :mod:`orchestrator.analysis.elastic`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

MIN_FIT_POINTS = 3
#: the initial modulus is fitted up to this fraction of the peak deviator ...
INITIAL_Q_FRACTION = 0.25
#: ... on at least this many rows
INITIAL_FIT_POINTS = 8


def shear_rows(table: pd.DataFrame) -> pd.DataFrame:
    """The shear-stage rows, renumbered from 0."""
    return table[table["stage"] == "shear"].reset_index(drop=True)


def virgin_mask(eps_a: np.ndarray) -> np.ndarray:
    """Rows on the virgin loading curve: the first row and every row whose εa exceeds all
    earlier εa (drops the unloading and the reloading branch of an unload–reload loop)."""
    eps_a = np.asarray(eps_a, dtype=float)
    if len(eps_a) == 0:
        return np.zeros(0, dtype=bool)
    previous_max = np.maximum.accumulate(np.concatenate(([-np.inf], eps_a[:-1])))
    return eps_a > previous_max


def _initial_window(shear: pd.DataFrame, i_peak: int) -> pd.DataFrame:
    """The rows of the initial-modulus fit: of the first rows, up to where q first exceeds
    INITIAL_Q_FRACTION of the peak (never past the peak), the INITIAL_FIT_POINTS consecutive ones
    with the steepest least-squares slope of q on εa: the straight loading part, after the
    start-up transient of the platens and before the bend. Fewer rows there: all of them, at
    least MIN_FIT_POINTS (the run's status warns). On a curve whose tangent falls as it hardens
    the steepest initial slope is at least the secant E50."""
    q = shear["q"].to_numpy()
    q_peak = q[i_peak]
    above = np.nonzero(q[: i_peak + 1] > INITIAL_Q_FRACTION * q_peak)[0]
    end = int(above[0]) + 1 if len(above) else i_peak + 1  # the first row past the fraction closes the range
    end = max(end, min(MIN_FIT_POINTS, i_peak + 1))
    if end <= INITIAL_FIT_POINTS:
        return shear.iloc[:end]
    slopes = window_slopes(shear["eps_a"].to_numpy()[:end], q[:end], INITIAL_FIT_POINTS)
    start = int(np.nanargmax(slopes)) if np.isfinite(slopes).any() else 0
    return shear.iloc[start:start + INITIAL_FIT_POINTS]


def window_slopes(x: np.ndarray, y: np.ndarray, n: int) -> np.ndarray:
    """The least-squares slope of y on x over every window of ``n`` consecutive points (NaN
    where x does not vary), from running sums: one pass, however many windows."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    x0 = x - x.mean()  # centred: the sums' cancellation stays small

    def sums(v: np.ndarray) -> np.ndarray:
        c = np.concatenate(([0.0], np.cumsum(v)))
        return c[n:] - c[:-n]

    sx, sy, sxx, sxy = sums(x0), sums(y), sums(x0 * x0), sums(x0 * y)
    denominator = n * sxx - sx * sx
    with np.errstate(invalid="ignore", divide="ignore"):
        out = (n * sxy - sx * sy) / denominator
    return np.where(denominator > 1e-12 * n * np.maximum(sxx, 1e-300), out, np.nan)


def _slope(x: np.ndarray, y: np.ndarray) -> float:
    if len(x) < 2 or np.ptp(x) == 0:
        return float("nan")
    return float(np.polyfit(x, y, 1)[0])


def smooth(values: np.ndarray, width: int = 5) -> np.ndarray:
    """Centred moving average (edge values repeated); unchanged when shorter than ``width``."""
    values = np.asarray(values, dtype=float)
    if width < 2 or len(values) < width:
        return values
    padded = np.pad(values, width // 2, mode="edge")
    return np.convolve(padded, np.ones(width) / width, mode="valid")[: len(values)]


def secant_e50(eps_a: np.ndarray, q: np.ndarray, i_peak: int) -> float:
    """E50 = q50 / εa(q50), q50 half the peak, εa(q50) interpolated where q first reaches q50."""
    q50 = 0.5 * q[i_peak]
    above = np.nonzero(q[: i_peak + 1] >= q50)[0]
    if not len(above):
        return float("nan")
    j = int(above[0])
    eps50 = eps_a[j] if j == 0 else float(np.interp(q50, [q[j - 1], q[j]], [eps_a[j - 1], eps_a[j]]))
    return q50 / eps50 if eps50 > 0 else float("nan")


def dilatancy_angle_deg(rate: float) -> float:
    """ψ (degrees) from the dilatancy rate d = −dεv/dεa: sin ψ = d/(2 + d), clipped to [−1, 1]
    (d ≤ −1 means no lateral expansion: ψ = −90°)."""
    if not math.isfinite(rate):
        return float("nan")
    if rate <= -1:
        return -90.0
    return math.degrees(math.asin(max(-1.0, min(1.0, rate / (2 + rate)))))


def summarize(table: pd.DataFrame) -> dict[str, Any]:
    """The summary of one test (all numbers recomputable from the table)."""
    every = shear_rows(table)
    if every.empty:
        return {"error": "no shear rows"}
    shear = every[virgin_mask(every["eps_a"].to_numpy())].reset_index(drop=True)
    eps_a, q, eps_v = shear["eps_a"].to_numpy(), shear["q"].to_numpy(), shear["eps_v"].to_numpy()
    i_peak = int(np.argmax(q))
    s1, s3 = shear["sigma_a"].iloc[i_peak], shear["sigma_r"].iloc[i_peak]
    window = _initial_window(shear, i_peak)
    e_initial = _slope(window["eps_a"].to_numpy(), window["q"].to_numpy())
    dv_da = _slope(window["eps_a"].to_numpy(), window["eps_v"].to_numpy())
    e50 = secant_e50(eps_a, q, i_peak)
    rate = -np.gradient(smooth(eps_v), eps_a) if len(shear) > 2 else np.array([float("nan")])
    d_max = float(np.nanmax(rate))
    i_contract = int(np.argmax(eps_v))
    return {
        "peak_q": float(q[i_peak]),
        "eps_a_at_peak": float(eps_a[i_peak]),
        "stress_ratio_at_peak": float(s1 / s3),
        "friction_angle_peak_deg": math.degrees(math.asin((s1 - s3) / (s1 + s3))),
        "youngs_modulus_initial": e_initial,
        "youngs_modulus_e50": e50,
        "poisson_ratio_initial": 0.5 * (1 - dv_da),
        "max_contraction_eps_v": float(eps_v[i_contract]),
        "eps_a_at_max_contraction": float(eps_a[i_contract]),
        "max_dilatancy_rate": d_max,
        "max_dilatancy_angle_deg": dilatancy_angle_deg(d_max),
        "q_final": float(every["q"].iloc[-1]),
        "eps_v_final": float(every["eps_v"].iloc[-1]),
        "eps_a_final": float(every["eps_a"].iloc[-1]),
        "porosity_initial": float(every["porosity"].iloc[0]),
        "porosity_final": float(every["porosity"].iloc[-1]),
        "sigma_r_mean": float(every["sigma_r"].mean()),
        "initial_fit_points": int(len(window)),
        "initial_fit_eps_a_min": float(window["eps_a"].min()),
        "initial_fit_eps_a_max": float(window["eps_a"].max()),
    }


def completion(table: pd.DataFrame, target_axial_strain: float, shear_done: bool) -> dict[str, Any]:
    """Whether the shear reached its target axial strain, and how far it got.

    ``shear_done``: the solver printed that its shear stage ran all its steps (``CTT_DONE``), the
    only sure sign: the last output row may lie up to one output interval before the end.
    ``eps_a_reached`` is the largest εa of the table's shear rows.
    """
    every = shear_rows(table)
    reached = float(every["eps_a"].max()) if len(every) else float("nan")
    return {"target_axial_strain": float(target_axial_strain), "eps_a_reached": reached,
            "reached_target_strain": bool(shear_done)}
