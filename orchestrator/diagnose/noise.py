"""Noise of the observation vector: stated measurement uncertainty plus DEM packing scatter.

The residual model − measured of one row has the variance

    σ² = σ_meas² + σ_seed² (1/R + 1/K) + σ_res² + σ_floor²

- σ_meas: the file's stated one-sigma uncertainty (``q_err``, ``eps_v_err`` columns) at the
  curve points, propagated to the features by Monte Carlo (independent points);
- σ_seed: the scatter of one realisation, pooled over all groups of runs that differ only in
  their packing ``seed`` (the model's prediction is the mean of K seeds; the measured sample
  is one realisation of its own, or the mean of R specimens when its file says so
  (``# specimens = R``), hence 1/R + 1/K). Stress-like features are pooled across the
  confining pressures relative to σ3, among the tests of one sample geometry (height and
  diameter); curve variances are smoothed along the strain, per test;
- σ_res: the model's resolution discrepancy. A measured specimen holds more grains than the
  model's sample, and a DEM sample's mean response depends on its size (boundary layers at the
  walls and platens, fewer grains across). The base model is also run with its sample's height
  and diameter scaled up (``resolution_scale``, default 1.26: twice the grains, same porosity);
  the squared change of its mean, less the share of that change that is packing scatter,
  σ_seed² (1/K + 1/(K' g)) with g the grain ratio, pooled like σ_seed, is the variance of the part
  of the gap that no parameter of the model can remove. It is the discrepancy against a specimen
  of twice the grains: against a far larger laboratory specimen it is a lower bound (about half
  the bias, if the bias goes as 1/N);
- σ_floor: a small floor (0.5 % of the scale of the row) so that no row has zero noise.

Curve points are correlated (neighbouring points of one curve move together). The lag-1
correlation ρ of the seed deviations gives the effective number of independent points of an
AR(1) series, n_eff = n (1 − ρ)/(1 + ρ); the curve rows of a block are down-weighted by
sqrt(n_eff/n), so that together they count as n_eff points in χ² and in the BIC.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from orchestrator.analysis.measured import MeasuredData
from orchestrator.analysis.curves import smooth
from orchestrator.diagnose.features import FEATURES
from orchestrator.diagnose.observation import Curve, Layout, measured_curve

FLOOR_FRACTION = 0.005
STRAIN_FLOOR = 2e-5
ANGLE_FLOOR_DEG = 0.2
SMOOTH_POINTS = 5
MAX_RHO = 0.95


@dataclass(frozen=True)
class NoiseModel:
    """One σ per row and the weights that turn residuals into χ² contributions."""

    sigma: np.ndarray
    sigma_meas: np.ndarray
    sigma_seed: np.ndarray
    n_seeds: int
    weight: np.ndarray  # 1/σ times sqrt(n_eff/n) for curve rows
    rho: dict[tuple[int, str], float]
    n_eff: dict[tuple[int, str], float]
    n_features: int
    sigma_res: Optional[np.ndarray] = None  # the resolution discrepancy per row (None: not estimated)

    @property
    def n_eff_total(self) -> float:
        """Effective number of independent observations (features + effective curve points)."""
        return float(self.n_features + sum(self.n_eff.values()))

    def whiten(self, y_model: np.ndarray, y_meas: np.ndarray) -> np.ndarray:
        """Weighted residuals (model − measured); NaN rows count as zero."""
        r = (np.asarray(y_model, dtype=float) - y_meas) * self.weight
        return np.where(np.isfinite(r), r, 0.0)


def chi2_noise_var(noise: "NoiseModel", r: np.ndarray, n_seeds: int) -> float:
    """Variance of χ² caused by the DEM noise of a model mean over ``n_seeds`` seeds.

    With whitened residual r_i = b_i + e_i and e_i ~ N(0, s_i²), s_i = weight_i σ_seed,i / √K:
    Var(Σ r_i²) ≈ Σ 4 r_i² s_i² + 2 s_i⁴ (the observed r standing in for b).
    """
    s2 = (noise.weight * noise.sigma_seed) ** 2 / max(1, n_seeds)
    return float(np.sum(4 * r**2 * s2 + 2 * s2**2))


def paired_correlation(seeds_a: Optional[np.ndarray], seeds_b: Optional[np.ndarray],
                       sigma_seed: np.ndarray) -> float:
    """Correlation of the seed deviations of two model points run on the same packing seeds.

    ``seeds_a``, ``seeds_b``: per-seed matrices K × n, row k of both from the same packing seed.
    The deviations from each point's seed mean, scaled by σ_seed per row, are pooled over rows
    and seeds. The estimate is lowered by two standard errors, (1 − c²)/sqrt(N) with N the pooled
    number of deviations over 4 (curve points are correlated), and clipped to [0, 1): an
    uncertain correlation counts as less pairing. 0 when the matrices do not pair up.
    """
    if seeds_a is None or seeds_b is None or seeds_a.shape != seeds_b.shape or seeds_a.shape[0] < 2:
        return 0.0
    scale = np.where(sigma_seed > 0, sigma_seed, np.inf)
    da = (seeds_a - np.nanmean(seeds_a, axis=0)) / scale
    db = (seeds_b - np.nanmean(seeds_b, axis=0)) / scale
    ok = np.isfinite(da) & np.isfinite(db)
    num = float(np.sum(da[ok] * db[ok]))
    den = float(np.sqrt(np.sum(da[ok] ** 2) * np.sum(db[ok] ** 2)))
    if den <= 0:
        return 0.0
    c = num / den
    n = max(1.0, (seeds_a.shape[0] - 1) * ok.any(axis=0).sum() / 4.0)
    return float(np.clip(c - 2.0 * (1 - c**2) / np.sqrt(n), 0.0, 0.99))


def delta_chi2_noise_var(noise: "NoiseModel", r_a: np.ndarray, r_b: np.ndarray, n_seeds: int,
                         correlation: float = 0.0) -> float:
    """Variance of χ²_b − χ²_a caused by the DEM noise of two model means on the same K seeds.

    With whitened residuals r = bias + e, e ~ N(0, s²) per row, s = weight σ_seed / √K, and the
    two points' noise correlated by c (common packings):
    Var ≈ Σ 4 s² (r_a² + r_b² − 2 c r_a r_b) + 4 s⁴ (1 − c²).
    At c = 0 this is the sum of the two :func:`chi2_noise_var`; at c → 1 only the difference of
    the residuals counts: the comparison of two models on common packings is much less noisy
    than either χ².
    """
    s2 = (noise.weight * noise.sigma_seed) ** 2 / max(1, n_seeds)
    c = float(correlation)
    return float(np.sum(4 * s2 * (r_a**2 + r_b**2 - 2 * c * r_a * r_b) + 4 * s2**2 * (1 - c**2)))


def chi2(r: np.ndarray) -> float:
    return float(np.dot(r, r))


def measurement_sigma(layout: Layout, measured: Sequence[MeasuredData], draws: int = 300,
                      seed: int = 0) -> np.ndarray:
    """σ_meas per row: stated point uncertainties, propagated to the features by Monte Carlo."""
    rng = np.random.default_rng(seed)
    out = np.zeros(layout.n)
    for b, data in enumerate(measured):
        if data.q_err is None and data.eps_v_err is None:
            continue
        base = measured_curve(data)
        samples = []
        for _ in range(draws):
            q = base.q + (rng.normal(0, 1, len(base.q)) * data.q_err if data.q_err is not None else 0)
            v = base.eps_v
            if v is not None and data.eps_v_err is not None:
                v = v + rng.normal(0, 1, len(v)) * data.eps_v_err
            samples.append(layout.block_vector(b, Curve(base.eps_a, q, v)))
        out[layout.mask(block=b)] = np.nanstd(np.array(samples), axis=0)
        keep = layout.blocks[b].curve_mask
        for kind, err in (("q", data.q_err), ("eps_v", data.eps_v_err)):  # curve rows: the stated values
            m = layout.mask(block=b, kind=kind)
            if m.any():
                out[m] = err[: len(keep)][keep] if err is not None else 0.0
    return out


def pooled_variance(groups: Sequence[np.ndarray]) -> tuple[np.ndarray, int]:
    """Within-group variance of per-seed vectors (each group: K × n, same θ), and its dof."""
    total, dof = None, 0
    for g in groups:
        g = np.asarray(g, dtype=float)
        if g.shape[0] < 2:
            continue
        dev = g - np.nanmean(g, axis=0)
        ss = np.nansum(dev**2, axis=0)
        total = ss if total is None else total + ss
        dof += g.shape[0] - 1
    if total is None:
        return np.zeros(groups[0].shape[1] if groups else 0), 0
    return total / dof, dof


def regularize(layout: Layout, var: np.ndarray) -> np.ndarray:
    """Pool feature variances across σ3 (relative for stress-like ones) among the tests of one
    sample geometry (a shorter sample has fewer grains and its own scatter); smooth curve variances."""
    out = var.copy()
    sigma3 = np.array([b.sigma3 for b in layout.blocks])
    geometries: dict[tuple, list[int]] = {}
    for b, block in enumerate(layout.blocks):
        geometries.setdefault((block.height, block.diameter), []).append(b)
    for members in geometries.values():
        ref = float(np.mean(sigma3[members]))
        for name, info in FEATURES.items():
            idx = [i for i, r in enumerate(layout.rows) if r.kind == "feature" and r.name == name
                   and r.block in members]
            if not idx:
                continue
            scale = np.array([(sigma3[layout.rows[i].block] / ref) if info.stress_like else 1.0 for i in idx])
            pooled = float(np.nanmean(var[idx] / scale**2))
            out[idx] = pooled * scale**2
    for b in range(len(layout.blocks)):
        for kind in ("q", "eps_v"):
            m = layout.mask(block=b, kind=kind)
            if m.any():
                out[m] = smooth(var[m], SMOOTH_POINTS)
    return out


def lag1_correlation(series: Sequence[np.ndarray]) -> float:
    """Pooled lag-1 autocorrelation of deviation series (0 when undetermined)."""
    num = den = 0.0
    for s in series:
        s = np.asarray(s, dtype=float)
        s = s[np.isfinite(s)]
        if len(s) < 3:
            continue
        num += float(np.dot(s[:-1], s[1:]))
        den += float(np.dot(s, s))
    return float(np.clip(num / den, 0.0, MAX_RHO)) if den > 0 else 0.0


def effective_size(n: int, rho: float) -> float:
    """Independent-equivalent size of n AR(1)-correlated points (between 1 and n)."""
    if n <= 0:
        return 0.0
    return float(np.clip(n * (1 - rho) / (1 + rho), 1.0, n))


def floors(layout: Layout, y_meas: np.ndarray) -> np.ndarray:
    """The floor σ of every row (a small fraction of the row's scale)."""
    out = np.zeros(layout.n)
    for i, row in enumerate(layout.rows):
        if row.kind == "q":
            out[i] = FLOOR_FRACTION * float(np.nanmax(np.abs(y_meas[layout.mask(block=row.block, kind="q")])))
        elif row.kind == "eps_v":
            out[i] = STRAIN_FLOOR
        else:
            info = FEATURES[row.name]
            if info.unit == "deg":
                out[i] = ANGLE_FLOOR_DEG
            elif info.unit == "-":
                out[i] = max(STRAIN_FLOOR, FLOOR_FRACTION * abs(y_meas[i]))
            else:
                out[i] = FLOOR_FRACTION * abs(y_meas[i])
    return out


def specimens_per_row(layout: Layout) -> np.ndarray:
    """R of each row: how many specimens the measured curve of its block is the mean of."""
    return np.array([layout.blocks[r.block].specimens for r in layout.rows], dtype=float)


def seed_variance(layout: Layout, groups: Sequence[np.ndarray]) -> np.ndarray:
    """σ_seed² per row: the pooled, regularized scatter of one packing (zeros without two seeds)."""
    var_seed, dof = pooled_variance(groups)
    return regularize(layout, var_seed) if dof else np.zeros(layout.n)


def resolution_variance(layout: Layout, small: np.ndarray, large: np.ndarray, var_seed: np.ndarray,
                        grain_ratio: float) -> np.ndarray:
    """σ_res² per row from per-seed vectors of one point at the model's size (``small``, K × n)
    and with ``grain_ratio`` times the grains (``large``, K' × n).

    The squared difference of the two means, less its packing-scatter share
    σ_seed² (1/K + 1/(K' g)) (a sample of g times the grains scatters about g times less), is pooled
    like σ_seed (features across σ3, curves smoothed along the strain) and clipped at zero.
    """
    small, large = np.atleast_2d(np.asarray(small, float)), np.atleast_2d(np.asarray(large, float))
    delta = np.nanmean(large, axis=0) - np.nanmean(small, axis=0)
    scatter = var_seed * (1 / small.shape[0] + 1 / (large.shape[0] * max(grain_ratio, 1.0)))
    excess = np.where(np.isfinite(delta), delta**2 - scatter, 0.0)
    return np.clip(regularize(layout, excess), 0.0, None)


def build_noise(layout: Layout, y_meas: np.ndarray, sigma_meas: np.ndarray, groups: Sequence[np.ndarray],
                n_seeds: int, rho_override: Optional[float] = None,
                var_resolution: Optional[np.ndarray] = None) -> NoiseModel:
    """The noise model from the stated uncertainty, the seed groups (K × n per θ) and, when
    estimated, the resolution discrepancy (σ_res² per row)."""
    var_seed = seed_variance(layout, groups)
    var_res = np.zeros(layout.n) if var_resolution is None else np.asarray(var_resolution, float)
    sigma = np.sqrt(sigma_meas**2 + var_seed * (1 / specimens_per_row(layout) + 1 / max(1, n_seeds))
                    + var_res + floors(layout, y_meas) ** 2)
    weight = 1.0 / sigma
    rho: dict[tuple[int, str], float] = {}
    n_eff: dict[tuple[int, str], float] = {}
    for b in range(len(layout.blocks)):
        for kind in ("q", "eps_v"):
            m = layout.mask(block=b, kind=kind)
            if not m.any():
                continue
            series = []
            for g in groups:
                g = np.asarray(g, dtype=float)
                if g.shape[0] >= 2:
                    dev = (g - np.nanmean(g, axis=0))[:, m] / sigma[m]
                    series += list(dev[: g.shape[0] - 1])  # K-1 independent deviations per group
            rho[(b, kind)] = rho_override if rho_override is not None else lag1_correlation(series)
            n_eff[(b, kind)] = effective_size(int(m.sum()), rho[(b, kind)])
            weight[m] *= np.sqrt(n_eff[(b, kind)] / m.sum())
    n_features = int(layout.mask(kind="feature").sum())
    return NoiseModel(sigma, sigma_meas, np.sqrt(var_seed), n_seeds, weight, rho, n_eff, n_features,
                      None if var_resolution is None else np.sqrt(var_res))


def correlated_noise(eps_a: np.ndarray, sigma: float | np.ndarray, length: float,
                     rng: np.random.Generator) -> np.ndarray:
    """Gaussian noise with correlation exp(-|Δεa|/length) between points (Ornstein-Uhlenbeck)."""
    eps_a = np.asarray(eps_a, dtype=float)
    unit = np.empty(len(eps_a))
    if not len(eps_a):
        return unit
    unit[0] = rng.normal()
    for i in range(1, len(eps_a)):
        phi = float(np.exp(-(eps_a[i] - eps_a[i - 1]) / length)) if length > 0 else 0.0
        unit[i] = phi * unit[i - 1] + np.sqrt(1 - phi**2) * rng.normal()
    return unit * sigma
