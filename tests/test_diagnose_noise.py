"""Noise model, misfit and effective sample size (solver-free)."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.diagnose.noise import (FLOOR_FRACTION, build_noise, chi2, correlated_noise, effective_size,
                                         lag1_correlation, measurement_sigma, pooled_variance)
from orchestrator.diagnose.observation import Curve, build_layout
from orchestrator.diagnose.gaps import rms_gap

from .diagnose_curves import measured, peaked_curve


def _ar1(n: int, phi: float, rng: np.random.Generator) -> np.ndarray:
    x = np.empty(n)
    x[0] = rng.normal()
    for i in range(1, n):
        x[i] = phi * x[i - 1] + np.sqrt(1 - phi**2) * rng.normal()
    return x


def test_pooled_variance_recovers_the_scatter():
    rng = np.random.default_rng(1)
    groups = [rng.normal(5.0 * g, 2.0, size=(3, 40)) for g in range(60)]  # group means differ, σ = 2
    var, dof = pooled_variance(groups)
    assert dof == 120
    assert float(np.mean(var)) == pytest.approx(4.0, rel=0.1)


def test_lag1_correlation_and_effective_size():
    rng = np.random.default_rng(2)
    series = [_ar1(60, 0.8, rng) for _ in range(50)]
    rho = lag1_correlation(series)
    assert rho == pytest.approx(0.8, abs=0.05)
    assert lag1_correlation([rng.normal(size=60) for _ in range(50)]) < 0.1
    assert effective_size(100, 0.0) == 100
    assert effective_size(100, 0.8) == pytest.approx(100 * 0.2 / 1.8)
    assert effective_size(5, 0.95) == 1.0  # never below one point


def test_correlated_noise_has_its_amplitude_and_length():
    rng = np.random.default_rng(3)
    eps = np.linspace(0, 0.1, 101)  # spacing 0.001
    draws = np.array([correlated_noise(eps, 2.0, 0.005, rng) for _ in range(3000)])
    assert float(draws.std()) == pytest.approx(2.0, rel=0.05)
    lag = np.mean(draws[:, :-5] * draws[:, 5:]) / np.mean(draws**2)  # Δεa = 0.005 = length
    assert lag == pytest.approx(np.exp(-1.0), abs=0.05)


def _layout_and_groups(rng, n_groups=4, k=3, sigma_q=3e3, phi=0.9):
    data = [measured(peaked_curve(n=41), 100e3, q_err=1e3, name="a")]
    layout = build_layout(data)
    y_meas = layout.vector([Curve(d.eps_a, d.q, d.eps_v) for d in data])
    q_rows = layout.mask(kind="q")
    groups = []
    for _ in range(n_groups):
        g = np.tile(y_meas, (k, 1))
        for s in range(k):
            g[s, q_rows] += sigma_q * _ar1(int(q_rows.sum()), phi, rng)
            g[s, ~q_rows] *= 1 + 0.02 * rng.normal(size=int((~q_rows).sum()))
        groups.append(g)
    return data, layout, y_meas, groups


def test_noise_model_combines_stated_and_seed_noise_and_downweights_correlated_points():
    rng = np.random.default_rng(4)
    data, layout, y_meas, groups = _layout_and_groups(rng)
    sm = measurement_sigma(layout, data)
    q_rows = layout.mask(kind="q")
    np.testing.assert_allclose(sm[q_rows], 1e3)  # the stated q_err at the curve points
    peak = [i for i, r in enumerate(layout.rows) if r.name == "peak_q"][0]
    assert 0 < sm[peak] < 1e3
    noise = build_noise(layout, y_meas, sm, groups, n_seeds=3)
    floor = FLOOR_FRACTION * float(np.max(y_meas[q_rows]))
    total = np.sqrt(1e3**2 + noise.sigma_seed[q_rows] ** 2 * (1 + 1 / 3) + floor**2)
    np.testing.assert_allclose(noise.sigma[q_rows], total, rtol=1e-9)
    assert float(np.median(noise.sigma_seed[q_rows])) == pytest.approx(3e3, rel=0.35)
    rho = noise.rho[(0, "q")]
    assert rho > 0.6
    n_q = int(q_rows.sum())
    assert noise.n_eff[(0, "q")] == pytest.approx(effective_size(n_q, rho))
    # curve rows count as n_eff points: a 1-σ offset on every q row adds n_eff to χ²
    y_off = y_meas + np.where(q_rows, noise.sigma, 0.0)
    assert chi2(noise.whiten(y_off, y_meas)) == pytest.approx(noise.n_eff[(0, "q")], rel=1e-6)
    assert noise.n_eff_total == pytest.approx(noise.n_features + sum(noise.n_eff.values()))
    assert chi2(noise.whiten(y_meas, y_meas)) == 0.0


def test_a_mean_of_specimens_scatters_less():
    """A measured curve that is the mean of R specimens carries σ_seed²/R of packing scatter, not σ_seed²."""
    from dataclasses import replace

    rng = np.random.default_rng(4)
    data, layout, y_meas, groups = _layout_and_groups(rng)
    sm = measurement_sigma(layout, data)
    four = build_layout([replace(data[0], specimens=4)])
    assert four.blocks[0].specimens == 4 and "mean of 4 specimens" in four.blocks[0].title
    one, mean = build_noise(layout, y_meas, sm, groups, 3), build_noise(four, y_meas, sm, groups, 3)
    np.testing.assert_allclose(mean.sigma_seed, one.sigma_seed)
    q_rows = layout.mask(kind="q")
    floor = FLOOR_FRACTION * float(np.max(y_meas[q_rows]))
    expected = np.sqrt(1e3**2 + one.sigma_seed[q_rows] ** 2 * (1 / 4 + 1 / 3) + floor**2)
    np.testing.assert_allclose(mean.sigma[q_rows], expected, rtol=1e-9)
    assert np.all(mean.sigma < one.sigma + 1e-12) and np.median(mean.sigma[q_rows] / one.sigma[q_rows]) < 0.8


def test_rms_gap_of_a_known_offset():
    data, layout, y_meas, _ = _layout_and_groups(np.random.default_rng(5))
    y = y_meas + np.where(layout.mask(kind="q"), 4e3, 0.0)
    gaps = rms_gap(layout, y, y_meas)
    assert gaps["all"] == pytest.approx(4e3) and gaps["a"] == pytest.approx(4e3)
    assert rms_gap(layout, y, y_meas, kind="eps_v")["all"] == pytest.approx(0.0)


def test_feature_scatter_is_pooled_per_sample_geometry():
    """A short sample (fewer grains) keeps its own feature scatter; tests of one geometry pool
    across σ3 (relative for stress-like features), as before."""
    from dataclasses import replace

    from orchestrator.diagnose.noise import regularize

    base = measured(peaked_curve(n=21), sigma3=100e3)
    files = [replace(base, sigma3=np.full(len(base.eps_a), s), height=h) for s, h in
             ((60e3, None), (140e3, None), (60e3, 0.012), (140e3, 0.012))]
    layout = build_layout(files)
    var = np.ones(layout.n)
    peak = [i for i, r in enumerate(layout.rows) if r.name == "peak_q"]
    var[peak] = [1.0, 1.0, 9.0, 9.0]
    out = regularize(layout, var)
    assert out[peak[0]] < 1.5 < 5 < out[peak[2]]  # not averaged with the other geometry
    same = regularize(build_layout(files[:2]), np.ones(build_layout(files[:2]).n))
    np.testing.assert_allclose(same, regularize(layout, np.ones(layout.n))[: len(same)])


def test_resolution_variance_recovers_a_size_bias_and_not_scatter():
    """A size bias (the larger sample's mean q 5 kPa lower everywhere) comes back as σ_res ≈ 5 kPa;
    with no bias, the packing scatter of the two means is subtracted and σ_res stays near zero;
    σ_res² adds to every row's σ²."""
    from orchestrator.diagnose.noise import resolution_variance, seed_variance

    rng = np.random.default_rng(6)
    data, layout, y_meas, groups = _layout_and_groups(rng, n_groups=6)
    var_seed = seed_variance(layout, groups)
    q_rows = layout.mask(kind="q")

    def draws(k: int, shift: float, scatter: float) -> np.ndarray:
        out = np.tile(y_meas, (k, 1))
        for s in range(k):
            out[s, q_rows] += shift + scatter * 3e3 * _ar1(int(q_rows.sum()), 0.9, rng)
        return out

    small = draws(2, 0.0, 1.0)
    biased = resolution_variance(layout, small, draws(2, -5e3, 1 / np.sqrt(2)), var_seed, 2.0)
    assert float(np.sqrt(np.mean(biased[q_rows]))) == pytest.approx(5e3, rel=0.35)
    unbiased = [resolution_variance(layout, draws(2, 0.0, 1.0), draws(2, 0.0, 1 / np.sqrt(2)), var_seed, 2.0)
                for _ in range(20)]
    assert float(np.sqrt(np.mean([u[q_rows].mean() for u in unbiased]))) < 2e3  # scatter mostly subtracted
    assert all(np.all(u >= 0) for u in unbiased)
    sm = measurement_sigma(layout, data)
    plain = build_noise(layout, y_meas, sm, groups, 3)
    with_res = build_noise(layout, y_meas, sm, groups, 3, var_resolution=biased)
    np.testing.assert_allclose(with_res.sigma**2, plain.sigma**2 + biased, rtol=1e-9)
    np.testing.assert_allclose(with_res.sigma_res, np.sqrt(biased))
    assert plain.sigma_res is None
