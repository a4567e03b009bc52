"""Elastic and dilatancy parameters of one member, including an unload–reload loop.

Compression positive, SI (Pa), strains from the start of shear; columns of the canonical
table (results.csv). σ1 = σa, σ3 = σr, q = σa − σr.

Initial loading (taken from :func:`orchestrator.analysis.curves.summarize`, so the numbers are the
ones in summary.json; here it is applied to the *virgin* loading rows only, so that the rows
of an unload–reload loop cannot enter the initial window or the E50 interpolation):
- E_initial: least-squares slope of q against εa over the initial part (q ≤ q_peak/2, before
  the peak, at least three rows). Seed 003 Eq. 1, E = Δσa/Δεa = Δq/Δεa at constant σ3.
- ν_initial = −Δεr/Δεa = (1 − Δεv/Δεa)/2 over the same rows (seed 003 Eq. 2 corrected, below).
- E50 = q50/εa(q50), the secant to half the peak deviator.

Dilatancy angle. With d = −dεv/dεa (compression positive: d > 0 while the sample dilates),
this module uses, as analysis.py does,

    sin ψ = −ε̇v/(2ε̇a − ε̇v) = d/(2 + d),

the triaxial form used by Schanz & Vermeer (1996), which in tension-positive strains reads
sin ψ = ε̇v/(ε̇v − 2ε̇1). With ε̇v = ε̇a + 2ε̇r it is
sin ψ = −(ε̇a + 2ε̇r)/(ε̇a − 2ε̇r): the plane-strain definition −(ε̇1 + ε̇3)/(ε̇1 − ε̇3) with both
lateral directions counted. It is 0 at constant volume, → +1 for unbounded lateral expansion
and −1 at zero lateral strain (ε̇r = 0, d = −1), so it is a sine over the whole admissible
range. Two alternatives were rejected:
- sin ψ = −dεv/dεγ with dεγ = dεa − dεr gives −(ε̇a + 2ε̇r)/(ε̇a − ε̇r), which reaches 2 for
  ε̇r → −∞: a dilatancy *rate*, not the sine of an angle.
- "sin ψ = −dεv/(dεv − 2dεa)" is the tension-positive formula with its sign flipped; in the
  project's compression-positive strains it gives ψ > 0 for contraction. Its correct
  compression-positive form is the one above.
Two values are reported: ψ_max from the largest smoothed rate (analysis.py), and ψ_peak from
the least-squares slope of εv–εa over the rows around the peak with q ≥ 0.95 q_peak.

Unload–reload loop. The loop starts at the first shear row after which εa decreases (the top),
the unloading branch runs to the row after which εa increases again (the bottom), and the
reloading branch runs from the bottom until εa is back at the top (the loop is closed), or
until εa decreases again or the table ends (open loop). Per branch, and for both branches
pooled (the bottom row counted once), least squares give

    E_ur = Δq/Δεa  (slope of q on εa),   ν_ur = −Δεr/Δεa  (minus the slope of εr on εa);

the secant values through the two turning points are reported too. Δq/Δεa equals Young's
modulus only while σr stays constant; `dsigma_r_dq` (the slope of σr on q over the loop) says
how far that holds (0 for an ideal cell pressure).

Seed 003, Eqs. 1–2 (the elastic unload–reload test), as printed:
- Eq. 1 writes "σd = σa" for the constant confinement; it means Δσd = Δσa (σd = σa − σ3).
  Its numbers give 1.349e6/5.846e-3 = 230.76 MPa; the equation prints 230.8 MPa and the text
  230.08 MPa.
- Eq. 2 writes ν = ½(Δεx + Δεy)/Δεa, which lacks the minus sign on the lateral strains (ν would
  be negative for a bulging sample), and then ½(1 − Δεy/Δεa), where Δεy must be the
  volumetric strain Δεv. The correct forms are ν = −½(Δεx + Δεy)/Δεa = −Δεr/Δεa
  = ½(1 − Δεv/Δεa) (small strains, εv = εa + 2εr). Its numbers give
  ½(1 − 4.694/5.846) = 0.0985, while the paper prints 0.096.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Optional

import numpy as np
import pandas as pd

from orchestrator.analysis.curves import MIN_FIT_POINTS, _slope, dilatancy_angle_deg, shear_rows, summarize, virgin_mask

PEAK_BAND = 0.95


def virgin_rows(table: pd.DataFrame) -> pd.DataFrame:
    """The whole table with the shear rows of any unload–reload loop removed (only shear rows
    whose εa exceeds every earlier shear εa are kept; isotropic rows are kept as they are)."""
    shear = table["stage"] == "shear"
    keep = ~shear.to_numpy()
    eps = table.loc[shear, "eps_a"].to_numpy(dtype=float)
    keep[np.flatnonzero(shear.to_numpy())] = virgin_mask(eps)
    return table[keep].reset_index(drop=True)


# --------------------------------------------------------------------------- dilatancy


def dilatancy_rate(table: pd.DataFrame, eps_a_min: float, eps_a_max: float) -> float:
    """d = −dεv/dεa, least squares over the virgin shear rows with eps_a_min ≤ εa ≤ eps_a_max."""
    shear = shear_rows(virgin_rows(table))
    sel = shear[(shear["eps_a"] >= eps_a_min) & (shear["eps_a"] <= eps_a_max)]
    return -_slope(sel["eps_a"].to_numpy(dtype=float), sel["eps_v"].to_numpy(dtype=float))


def _peak_band(shear: pd.DataFrame, band: float) -> pd.DataFrame:
    """The contiguous rows around the peak with q ≥ band · q_peak (at least MIN_FIT_POINTS)."""
    q = shear["q"].to_numpy(dtype=float)
    i = int(np.argmax(q))
    lo = hi = i
    while lo > 0 and q[lo - 1] >= band * q[i]:
        lo -= 1
    while hi < len(q) - 1 and q[hi + 1] >= band * q[i]:
        hi += 1
    while hi - lo + 1 < MIN_FIT_POINTS and (lo > 0 or hi < len(q) - 1):
        lo, hi = max(lo - 1, 0), min(hi + 1, len(q) - 1)
    return shear.iloc[lo:hi + 1]


# --------------------------------------------------------------------------- loop


@dataclass(frozen=True)
class UnloadReloadLoop:
    """One unload–reload loop (indices are positions in the shear rows, from 0)."""

    i_top: int
    i_bottom: int
    i_end: int
    closed: bool
    eps_a_top: float
    eps_a_bottom: float
    q_top: float
    q_bottom: float
    n_unloading: int
    n_reloading: int
    youngs_modulus_unloading: float
    youngs_modulus_reloading: float
    youngs_modulus_combined: float
    youngs_modulus_secant: float
    poisson_ratio_unloading: float
    poisson_ratio_reloading: float
    poisson_ratio_combined: float
    poisson_ratio_secant: float
    dsigma_r_dq: float


def find_loop(eps_a: np.ndarray, min_amplitude: float = 0.0) -> Optional[tuple[int, int, int, bool]]:
    """(top, bottom, end, closed) of the first unload–reload loop in a shear-stage εa series, or
    None. The unloading must lower εa by more than `min_amplitude` (smaller reversals, e.g.
    jitter, are skipped) and must be followed by reloading."""
    e = np.asarray(eps_a, dtype=float)
    d = np.diff(e)
    start = 0
    while True:
        down = np.flatnonzero(d[start:] < 0)
        if not len(down):
            return None
        top = start + int(down[0])
        up = np.flatnonzero(d[top:] > 0)
        if not len(up):
            return None  # unloaded, never reloaded
        bottom = top + int(up[0])
        if e[top] - e[bottom] > min_amplitude:
            break
        start = bottom
    end, closed = len(e) - 1, False
    for k in range(bottom + 1, len(e)):
        if e[k] >= e[top]:
            closed = True
            end = k if e[k] <= e[top] + 1e-12 * max(1.0, abs(e[top])) else k - 1
            break
        if d[k - 1] < 0:  # unloading again before closing
            end = k - 1
            break
    return top, bottom, end, closed


def unload_reload(table: pd.DataFrame, min_amplitude: float = 0.0) -> Optional[UnloadReloadLoop]:
    """E_ur and ν_ur of the first unload–reload loop of the shear stage, or None if there is
    none."""
    shear = shear_rows(table)
    if shear.empty:
        return None
    found = find_loop(shear["eps_a"].to_numpy(dtype=float), min_amplitude)
    if found is None:
        return None
    top, bottom, end, closed = found
    ea, er = shear["eps_a"].to_numpy(dtype=float), shear["eps_r"].to_numpy(dtype=float)
    q, sr = shear["q"].to_numpy(dtype=float), shear["sigma_r"].to_numpy(dtype=float)
    un, re, both = slice(top, bottom + 1), slice(bottom, end + 1), slice(top, end + 1)

    def modulus(part: slice) -> float:
        return _slope(ea[part], q[part])

    def poisson(part: slice) -> float:
        return -_slope(ea[part], er[part])

    d_ea = ea[top] - ea[bottom]
    return UnloadReloadLoop(
        i_top=top, i_bottom=bottom, i_end=end, closed=closed,
        eps_a_top=float(ea[top]), eps_a_bottom=float(ea[bottom]), q_top=float(q[top]), q_bottom=float(q[bottom]),
        n_unloading=bottom - top + 1, n_reloading=end - bottom + 1,
        youngs_modulus_unloading=modulus(un), youngs_modulus_reloading=modulus(re),
        youngs_modulus_combined=modulus(both),
        youngs_modulus_secant=float((q[top] - q[bottom]) / d_ea),
        poisson_ratio_unloading=poisson(un), poisson_ratio_reloading=poisson(re),
        poisson_ratio_combined=poisson(both),
        poisson_ratio_secant=float(-(er[top] - er[bottom]) / d_ea),
        dsigma_r_dq=_slope(q[both], sr[both]),
    )


# --------------------------------------------------------------------------- member


@dataclass(frozen=True)
class ElasticParameters:
    """Elastic and dilatancy parameters of one member (Pa, degrees)."""

    youngs_modulus_initial: float
    poisson_ratio_initial: float
    initial_fit_points: int
    youngs_modulus_e50: float
    peak_q: float
    eps_a_at_peak: float
    dilatancy_rate_max: float
    dilatancy_angle_max_deg: float
    dilatancy_rate_peak: float
    dilatancy_angle_peak_deg: float
    loop: Optional[UnloadReloadLoop]

    def to_dict(self) -> dict:
        """Flat JSON-able dict; the loop's values are `ur_*` keys, all None without a loop."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "loop"}
        loop = asdict(self.loop) if self.loop is not None else None
        for f in fields(UnloadReloadLoop):
            out[f"ur_{f.name}"] = None if loop is None else loop[f.name]
        return out


def elastic_parameters(table: pd.DataFrame, peak_band: float = PEAK_BAND,
                       min_loop_amplitude: float = 0.0) -> ElasticParameters:
    """All parameters of one member table (see the module docstring for the definitions)."""
    virgin = virgin_rows(table)
    summary = summarize(virgin)
    if "error" in summary:
        raise ValueError(summary["error"])
    band = _peak_band(shear_rows(virgin), peak_band)
    d_peak = -_slope(band["eps_a"].to_numpy(dtype=float), band["eps_v"].to_numpy(dtype=float))
    return ElasticParameters(
        youngs_modulus_initial=float(summary["youngs_modulus_initial"]),
        poisson_ratio_initial=float(summary["poisson_ratio_initial"]),
        initial_fit_points=int(summary["initial_fit_points"]),
        youngs_modulus_e50=float(summary["youngs_modulus_e50"]),
        peak_q=float(summary["peak_q"]),
        eps_a_at_peak=float(summary["eps_a_at_peak"]),
        dilatancy_rate_max=float(summary["max_dilatancy_rate"]),
        dilatancy_angle_max_deg=float(summary["max_dilatancy_angle_deg"]),
        dilatancy_rate_peak=d_peak,
        dilatancy_angle_peak_deg=dilatancy_angle_deg(d_peak),
        loop=unload_reload(table, min_loop_amplitude),
    )
