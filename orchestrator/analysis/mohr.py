"""Mohr–Coulomb strength parameters (c, φ) of a test series from its failure states.

Compression positive, SI (Pa). For a conventional triaxial compression test σ1 = σa and
σ3 = σr (the *measured* radial stress of the row, not the nominal cell pressure: a servo or
Lamé wall can hold σr a few per cent off σ3).

The envelope
------------
Mohr–Coulomb: τ = c + σ tan φ in the (σ, τ) plane, tangent to every failure circle. A circle
has centre s = (σ1 + σ3)/2 and radius t = (σ1 − σ3)/2. The distance from its centre (s, 0) to
the line τ = c + σ tan φ is (c + s tan φ) cos φ = c cos φ + s sin φ, so the line is tangent
exactly when

    t = a + s tan α,   with   tan α = sin φ,   a = c cos φ.

The fit is an ordinary least-squares line in s–t space. Its residual t_i − (a + s_i tan α) is
(minus) the gap between circle i and the envelope, measured perpendicular to the envelope
(distance from the centre to the line minus the radius), so the s–t fit *is* the least-squares
tangent envelope, and its RMS residual is the RMS tangency gap in Pa. Then

    φ = asin(tan α),   c = a / cos φ.

Standard errors: the line's covariance is σ̂² (XᵀX)⁻¹ with σ̂² = SSR/(n − 2) (n − 1 for a line
through the origin), propagated to (c, φ) to first order (delta method) with the Jacobian
∂φ/∂b = 1/√(1 − b²), ∂c/∂a = 1/√(1 − b²), ∂c/∂b = a b/(1 − b²)^{3/2}, b = tan α. They need at
least one degree of freedom (n ≥ 3 members, n ≥ 2 with c fixed at 0); otherwise they are None.
With three members they rest on one degree of freedom, so read them as rough. With one
member, c is fixed at 0 and φ = asin((σ1 − σ3)/(σ1 + σ3)), with no standard error. A negative
fitted c is returned as it is (it means the circles lie on a curved envelope, or scatter);
`cohesion_fixed=True` gives the cohesionless fit t = s tan α instead.

Only numpy is used (scipy is installed here but is not a declared dependency of ctt).

Peak and residual states of one member
--------------------------------------
- peak: the shear row with the largest q (σ1, σ3 of that row);
- residual (end of shear): the mean of σa, σr (and q, εa) over the rows in the last 10 % of
  the axial-strain range of shear, on the virgin loading curve only (rows of an
  unload–reload loop, where εa is not above all earlier εa, are left out).

Notes on the source papers
--------------------------
- Seed 001 (Fig. 6, Table 5) reads c and φ "as the intercept and the slope of the failure
  envelope"; the slope of the envelope in (σ, τ) is tan φ, not φ (the paper's tgφ1 = 0.47
  for φ = 25° is consistent with that). It then calls tan 25° = 0.47 "the same as" the
  interparticle μ = 0.43; tan⁻¹(0.43) = 23.3°, so they are close, not the same.
- Seed 000 (Fig. 10) says φ = 25° "corresponds to μ = 0.45"; tan 25° = 0.466. It also says the
  envelope "is not secant to the three Mohr circles": an envelope is tangent to the circles,
  and a single straight line that is not tangent to all three means the envelope is curved
  (φ falls with σ3, the dilatancy effect). Here that shows as a non-zero RMS tangency gap and
  as the spread of the per-member angles of :func:`member_friction_angles_deg`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Iterable, Optional, Sequence

import numpy as np
import pandas as pd

from orchestrator.analysis.curves import shear_rows, virgin_mask

RESIDUAL_FRACTION = 0.10


# --------------------------------------------------------------------------- states


@dataclass(frozen=True)
class StressState:
    """One failure state of one member (Pa; strain from the start of shear)."""

    sigma1: float
    sigma3: float
    q: float
    p: float
    eps_a: float
    rows: int  # number of table rows behind it (1 for the peak, the averaged rows for residual)

    @property
    def centre(self) -> float:
        """s = (σ1 + σ3)/2, the centre of the Mohr circle."""
        return 0.5 * (self.sigma1 + self.sigma3)

    @property
    def radius(self) -> float:
        """t = (σ1 − σ3)/2, the radius of the Mohr circle."""
        return 0.5 * (self.sigma1 - self.sigma3)


def _shear(table: pd.DataFrame) -> pd.DataFrame:
    shear = shear_rows(table)
    if shear.empty:
        raise ValueError("the table has no shear rows")
    return shear


def peak_state(table: pd.DataFrame) -> StressState:
    """The state at the largest q of the shear stage."""
    shear = _shear(table)
    i = int(np.argmax(shear["q"].to_numpy()))
    row = shear.iloc[i]
    return StressState(float(row["sigma_a"]), float(row["sigma_r"]), float(row["q"]), float(row["p"]),
                       float(row["eps_a"]), 1)


def residual_state(table: pd.DataFrame, fraction: float = RESIDUAL_FRACTION) -> StressState:
    """The mean state over the last `fraction` of the axial-strain range of shear (virgin
    loading rows only): rows with εa ≥ εa_end − fraction (εa_end − εa_start)."""
    if not 0 < fraction <= 1:
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    shear = _shear(table)
    eps_a = shear["eps_a"].to_numpy(dtype=float)
    start, end = float(eps_a[0]), float(np.max(eps_a))
    if end <= start:
        raise ValueError("the shear stage has no axial-strain range")
    mask = virgin_mask(eps_a) & (eps_a >= end - fraction * (end - start))
    rows = shear[mask]
    return StressState(float(rows["sigma_a"].mean()), float(rows["sigma_r"].mean()), float(rows["q"].mean()),
                       float(rows["p"].mean()), float(rows["eps_a"].mean()), int(len(rows)))


# --------------------------------------------------------------------------- angles


def member_friction_angles_deg(sigma1: Iterable[float], sigma3: Iterable[float]) -> np.ndarray:
    """φ of each state alone (c = 0): asin((σ1 − σ3)/(σ1 + σ3)), degrees."""
    s1 = np.asarray(list(sigma1), dtype=float)
    s3 = np.asarray(list(sigma3), dtype=float)
    return np.degrees(np.arcsin((s1 - s3) / (s1 + s3)))


# --------------------------------------------------------------------------- fit


@dataclass(frozen=True)
class MohrCoulombFit:
    """Envelope τ = c + σ tan φ fitted to n failure circles (SI: Pa, angles in degrees).

    `intercept` (a = c cos φ, Pa) and `slope` (tan α = sin φ) are the s–t line. `residuals` are
    t_i − (a + b s_i) per circle, i.e. minus the perpendicular gap between circle i and the
    envelope; `rms_residual` = sqrt(mean residual²). Standard errors are None where the fit has
    no degree of freedom left, or where the quantity was fixed (c with `cohesion_fixed`).
    """

    cohesion: float
    friction_angle_deg: float
    cohesion_se: Optional[float]
    friction_angle_se_deg: Optional[float]
    correlation: Optional[float]  # correlation of the estimates of c and φ
    intercept: float
    slope: float
    rms_residual: float
    residuals: tuple[float, ...]
    n: int
    cohesion_fixed: bool
    sigma1: tuple[float, ...]
    sigma3: tuple[float, ...]

    @property
    def friction_angle(self) -> float:
        """φ in radians."""
        return math.radians(self.friction_angle_deg)

    def shear_strength(self, sigma_n):
        """τ_f = c + σn tan φ (Pa), for a number or an array of normal stresses."""
        return self.cohesion + np.asarray(sigma_n, dtype=float) * math.tan(self.friction_angle)

    def tangent_points(self) -> tuple[np.ndarray, np.ndarray]:
        """(σ, τ) of the point of each circle nearest the envelope: σ = s − t sin φ,
        τ = t cos φ (the point of tangency when the circle touches the envelope)."""
        s = 0.5 * (np.asarray(self.sigma1) + np.asarray(self.sigma3))
        t = 0.5 * (np.asarray(self.sigma1) - np.asarray(self.sigma3))
        phi = self.friction_angle
        return s - t * math.sin(phi), t * math.cos(phi)

    def critical_state_line(self) -> tuple[float, float]:
        """The same criterion in p–q for triaxial compression: q = M p + q0 with
        M = 6 sin φ/(3 − sin φ) and q0 = 6 c cos φ/(3 − sin φ)."""
        sin_phi, cos_phi = math.sin(self.friction_angle), math.cos(self.friction_angle)
        return 6 * sin_phi / (3 - sin_phi), 6 * self.cohesion * cos_phi / (3 - sin_phi)

    def to_dict(self) -> dict:
        """Plain JSON-able numbers (tuples become lists)."""
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


def _as_arrays(sigma1: Sequence[float], sigma3: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    s1 = np.asarray(list(sigma1), dtype=float)
    s3 = np.asarray(list(sigma3), dtype=float)
    if s1.shape != s3.shape or s1.ndim != 1:
        raise ValueError("sigma1 and sigma3 must be two sequences of the same length")
    if len(s1) == 0:
        raise ValueError("no failure states to fit")
    if not (np.all(np.isfinite(s1)) and np.all(np.isfinite(s3))):
        raise ValueError("sigma1 and sigma3 must be finite")
    if np.any(s1 < s3):
        raise ValueError("every state needs σ1 ≥ σ3 (compression positive, triaxial compression)")
    if np.any(s1 + s3 <= 0):
        raise ValueError("every state needs σ1 + σ3 > 0 (compression positive)")
    return s1, s3


def fit_mohr_coulomb(sigma1: Sequence[float], sigma3: Sequence[float],
                     cohesion_fixed: bool = False) -> MohrCoulombFit:
    """Least-squares Mohr–Coulomb envelope tangent to the circles (σ1_i, σ3_i), in Pa.

    One state: c = 0 and φ from σ1/σ3, no standard errors. `cohesion_fixed=True` fits a
    cohesionless envelope (t = b s through the origin) to any number of states.
    Raises ValueError for unusable input (σ1 < σ3, all circles with the same centre, or a
    fitted slope |tan α| ≥ 1, which has no friction angle).
    """
    s1, s3 = _as_arrays(sigma1, sigma3)
    s, t = 0.5 * (s1 + s3), 0.5 * (s1 - s3)
    n = len(s)
    fixed = cohesion_fixed or n == 1

    if fixed:
        sxx = float(np.dot(s, s))
        b = float(np.dot(s, t) / sxx)
        a = 0.0
        dof = n - 1
    else:
        if np.ptp(s) <= 1e-12 * np.max(np.abs(s)):
            raise ValueError("all circles have the same centre: the envelope is undetermined")
        X = np.column_stack([np.ones(n), s])
        (a, b), *_ = np.linalg.lstsq(X, t, rcond=None)
        a, b = float(a), float(b)
        dof = n - 2
    if not -1 < b < 1:
        raise ValueError(f"fitted slope tan α = {b:.4g} is outside (−1, 1): no friction angle")

    residuals = t - (a + b * s)
    ssr = float(np.dot(residuals, residuals))
    root = math.sqrt(1 - b * b)
    phi = math.asin(b)
    c = a / root

    c_se = phi_se = corr = None
    if dof > 0:
        sigma2 = ssr / dof
        if fixed:
            var_b = sigma2 / sxx
            phi_se = math.degrees(math.sqrt(var_b) / root)
        else:
            cov = sigma2 * np.linalg.inv(X.T @ X)
            jac = np.array([[0.0, 1.0 / root],                       # φ(a, b)
                            [1.0 / root, a * b / root ** 3]])         # c(a, b)
            cov_pc = jac @ cov @ jac.T
            phi_se = math.degrees(math.sqrt(max(cov_pc[0, 0], 0.0)))
            c_se = math.sqrt(max(cov_pc[1, 1], 0.0))
            denom = math.sqrt(cov_pc[0, 0] * cov_pc[1, 1])
            corr = float(cov_pc[0, 1] / denom) if denom > 0 else None

    return MohrCoulombFit(
        cohesion=c, friction_angle_deg=math.degrees(phi), cohesion_se=c_se, friction_angle_se_deg=phi_se,
        correlation=corr, intercept=a, slope=b, rms_residual=math.sqrt(ssr / n),
        residuals=tuple(float(r) for r in residuals), n=n, cohesion_fixed=fixed,
        sigma1=tuple(float(v) for v in s1), sigma3=tuple(float(v) for v in s3))


# --------------------------------------------------------------------------- series


@dataclass(frozen=True)
class SeriesStrength:
    """Peak and residual (end-of-shear) strength of a series of members."""

    labels: tuple[str, ...]
    sigma3_nominal: tuple[float, ...]
    peak_states: tuple[StressState, ...]
    residual_states: tuple[StressState, ...]
    peak: MohrCoulombFit
    residual: MohrCoulombFit
    phi_peak_members_deg: tuple[float, ...]
    phi_residual_members_deg: tuple[float, ...]

    def to_dict(self) -> dict:
        """JSON-able: one record per member plus the two fits."""
        members = [
            {"label": lab, "sigma3_nominal": s3n,
             "peak": asdict(ps), "residual": asdict(rs),
             "friction_angle_peak_deg": fp, "friction_angle_residual_deg": fr}
            for lab, s3n, ps, rs, fp, fr in zip(self.labels, self.sigma3_nominal, self.peak_states,
                                                self.residual_states, self.phi_peak_members_deg,
                                                self.phi_residual_members_deg)
        ]
        return {"members": members, "peak": self.peak.to_dict(), "residual": self.residual.to_dict()}


def fit_series(members: Sequence[tuple[str, float, pd.DataFrame]],
               residual_fraction: float = RESIDUAL_FRACTION,
               cohesion_fixed: bool = False) -> SeriesStrength:
    """Peak and residual Mohr–Coulomb fits of members given as (label, σ3 nominal [Pa], table)."""
    if not members:
        raise ValueError("no members")
    peaks = tuple(peak_state(table) for _, _, table in members)
    residuals = tuple(residual_state(table, residual_fraction) for _, _, table in members)
    peak_fit = fit_mohr_coulomb([p.sigma1 for p in peaks], [p.sigma3 for p in peaks], cohesion_fixed)
    res_fit = fit_mohr_coulomb([r.sigma1 for r in residuals], [r.sigma3 for r in residuals], cohesion_fixed)
    return SeriesStrength(
        labels=tuple(str(label) for label, _, _ in members),
        sigma3_nominal=tuple(float(s3) for _, s3, _ in members),
        peak_states=peaks, residual_states=residuals, peak=peak_fit, residual=res_fit,
        phi_peak_members_deg=tuple(float(v) for v in member_friction_angles_deg(
            [p.sigma1 for p in peaks], [p.sigma3 for p in peaks])),
        phi_residual_members_deg=tuple(float(v) for v in member_friction_angles_deg(
            [r.sigma1 for r in residuals], [r.sigma3 for r in residuals])))
