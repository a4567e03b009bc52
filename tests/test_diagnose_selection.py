"""Fit, projection ranking and BIC/left-out selection on synthetic linear and nonlinear problems."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.diagnose.fit import LocalModel, finite_differences, gauss_newton, solve_step
from orchestrator.diagnose.ranking import project_out, rank, score, similar_pairs
from orchestrator.diagnose.selection import bic, decide, loo_chi2


def test_finite_differences_and_gauss_newton_recover_a_nonlinear_truth():
    t = np.linspace(0, 1, 40)

    def f(x):
        return np.exp(x[0]) * t + np.sin(3 * t) * x[1] ** 2

    truth = np.array([0.7, 1.3])
    y_meas = f(truth)
    weight = np.full(len(t), 10.0)
    evaluations = []

    def evaluate(xs):
        evaluations.extend(xs)
        return [f(x) for x in xs]

    x0 = np.array([0.0, 0.8])
    lo, hi = np.array([-2.0, 0.1]), np.array([2.0, 3.0])
    y0, J = finite_differences(evaluate, x0, np.array([0.1, 0.1]), lo, hi)
    assert len(evaluations) == 3  # one batch: the point and one step per parameter
    res = gauss_newton(evaluate, LocalModel(x0, y0, J), y_meas, weight, lo, hi, np.array([1.0, 1.0]), 8)
    np.testing.assert_allclose(res.x, truth, atol=0.02)
    assert res.chi2 < 1e-2 and res.history[0][1] > 100 * res.chi2


def test_solve_step_respects_bounds_and_trust_region():
    J = np.array([[1.0, 0.0], [0.0, 1.0]])
    model = LocalModel(np.zeros(2), np.zeros(2), J)
    x = solve_step(model, np.array([5.0, -5.0]), np.ones(2), np.array([-10.0, -1.0]), np.array([10.0, 10.0]))
    np.testing.assert_allclose(x, [5.0, -1.0], atol=1e-6)  # second parameter stops at its bound
    x = solve_step(model, np.array([5.0, -5.0]), np.ones(2), np.full(2, -10.0), np.full(2, 10.0),
                   trust=np.array([0.5, 0.5]))
    np.testing.assert_allclose(x, [0.5, -0.5], atol=1e-6)


def _problem(rng, n=120, alpha=2.0):
    B = rng.normal(size=(n, 2))
    hidden = rng.normal(size=n)
    noise = rng.normal(scale=0.3, size=n)
    # residual of the calibrated base: the hidden effect's part the base cannot absorb, plus noise
    r = project_out(B, -alpha * hidden + noise)
    return B, hidden, r


def test_ranking_finds_the_hidden_signature_and_sees_absorbed_ones():
    rng = np.random.default_rng(7)
    B, hidden, r = _problem(rng)
    directions = {
        "hidden": (hidden + B @ np.array([0.5, -0.2]), 0.0, 5.0),  # the true signature, partly base-like
        "absorbed": (B @ np.array([1.0, 2.0]) + 1e-3 * rng.normal(size=len(r)), 0.0, 5.0),  # base can mimic it
        "other": (rng.normal(size=len(r)), 0.0, 5.0),
    }
    scores = rank(r, B, directions)
    assert scores[0].name == "hidden"
    best = scores[0]
    w_perp = project_out(B, directions["hidden"][0])
    assert best.step == pytest.approx(2.0, rel=0.1)
    assert best.reduction == pytest.approx(4.0 * float(w_perp @ w_perp), rel=0.2)
    absorbed = next(s for s in scores if s.name == "absorbed")
    assert absorbed.identifiability < 0.05 and absorbed.reduction < 1.0
    other = next(s for s in scores if s.name == "other")
    assert other.reduction < 0.1 * best.reduction


def test_ranking_clips_the_step_to_the_prior():
    rng = np.random.default_rng(8)
    B, hidden, r = _problem(rng, alpha=3.0)
    free = score("h", r, B, hidden, 0.0, 10.0)
    clipped = score("h", r, B, hidden, 0.0, 1.0)
    wrong_sign = score("h", r, B, hidden, -5.0, 0.0)
    assert clipped.step == pytest.approx(1.0) and clipped.reduction < free.reduction
    assert wrong_sign.step == pytest.approx(0.0) and wrong_sign.reduction == pytest.approx(0.0, abs=1e-9)


def test_look_alike_signatures_are_flagged():
    rng = np.random.default_rng(9)
    B, hidden, r = _problem(rng)
    directions = {"a": (hidden, 0.0, 5.0), "b": (1.1 * hidden + 0.05 * rng.normal(size=len(r)), 0.0, 5.0),
                  "c": (rng.normal(size=len(r)), 0.0, 5.0)}
    pairs = similar_pairs(rank(r, B, directions))
    assert [(a, b) for a, b, _ in pairs] in ([("a", "b")], [("b", "a")])


def test_bic_decision_rules():
    n_eff = 50.0
    assert bic(10.0, 2, n_eff) == pytest.approx(10.0 + 2 * math.log(50.0))
    strong = decide(100.0, 2, 40.0, 3, n_eff, loo_base=80.0, loo_ext=30.0, at_null=False)
    assert strong.accepted and strong.delta_bic == pytest.approx(-60 + math.log(50.0))
    weak = decide(100.0, 2, 97.0, 3, n_eff, loo_base=80.0, loo_ext=79.0, at_null=False)
    assert not weak.accepted and "ΔBIC" in weak.reasons[0]
    overfit = decide(100.0, 2, 40.0, 3, n_eff, loo_base=80.0, loo_ext=95.0, at_null=False)
    assert not overfit.accepted and "not better" in overfit.reasons[1]
    off = decide(100.0, 2, 40.0, 3, n_eff, loo_base=80.0, loo_ext=30.0, at_null=True)
    assert not off.accepted
    single = decide(100.0, 2, 40.0, 3, n_eff, loo_base=None, loo_ext=None, at_null=False)
    assert single.accepted and "not available" in single.reasons[1]


def test_left_out_sigma3_prefers_the_model_that_generalises():
    """Two blocks; the data carry an effect e with the same sign at both σ3. The base (a block offset
    parameter only) cannot predict one block from the other; with e it can."""
    rng = np.random.default_rng(10)
    n = 30
    t = np.linspace(0, 1, n)
    blocks = [np.r_[np.ones(n, bool), np.zeros(n, bool)], np.r_[np.zeros(n, bool), np.ones(n, bool)]]
    shape = np.r_[t**2, 2 * t**2]  # effect, stronger at the higher σ3
    base_dir = np.r_[np.ones(n), np.ones(n)]
    y_meas = 0.5 * base_dir + 3.0 * shape + rng.normal(scale=0.05, size=2 * n)
    weight = np.full(2 * n, 20.0)
    base = LocalModel(np.zeros(1), np.zeros(2 * n), base_dir[:, None])
    ext = LocalModel(np.zeros(2), np.zeros(2 * n), np.column_stack([base_dir, shape]))
    loo_b = loo_chi2(base, y_meas, weight, blocks, np.array([-10.0]), np.array([10.0]))
    loo_e = loo_chi2(ext, y_meas, weight, blocks, np.array([-10.0, 0.0]), np.array([10.0, 10.0]))
    assert loo_e < 0.05 * loo_b
    assert loo_chi2(base, y_meas, weight, blocks[:1], np.array([-10.0]), np.array([10.0])) is None


def test_an_improvement_within_the_dem_noise_is_not_accepted():
    clear = decide(100.0, 2, 80.0, 3, 50.0, loo_base=80.0, loo_ext=60.0, at_null=False)
    noisy = decide(100.0, 2, 80.0, 3, 50.0, loo_base=80.0, loo_ext=60.0, at_null=False, noise_sd=6.0)
    assert clear.accepted and not noisy.accepted and "DEM noise" in noisy.reasons[0]


def test_chi2_noise_variance_matches_simulation():
    from orchestrator.diagnose.noise import NoiseModel, chi2_noise_var

    rng = np.random.default_rng(11)
    n, k = 80, 4
    sigma_seed = np.full(n, 2.0)
    weight = np.full(n, 0.5)
    noise = NoiseModel(np.full(n, 2.0), np.zeros(n), sigma_seed, k, weight, {}, {}, n)
    b = rng.normal(size=n)  # the model's true whitened bias
    s = weight * sigma_seed / np.sqrt(k)
    samples = [float(np.sum((b + s * rng.normal(size=n)) ** 2)) for _ in range(4000)]
    predicted = chi2_noise_var(noise, b, k)
    assert np.var(samples) == pytest.approx(predicted, rel=0.15)


def test_paired_delta_chi2_noise_matches_simulation_and_is_smaller_on_common_packings():
    """Two model points run on the same seeds: their noise is correlated (c), and the variance of
    Δχ² follows delta_chi2_noise_var; at c = 0 it is the sum of the two χ² variances."""
    from orchestrator.diagnose.noise import NoiseModel, chi2_noise_var, delta_chi2_noise_var, paired_correlation

    rng = np.random.default_rng(5)
    n, k, c = 80, 4, 0.8
    sigma_seed = np.full(n, 2.0)
    weight = np.full(n, 0.5)
    noise = NoiseModel(np.full(n, 2.0), np.zeros(n), sigma_seed, k, weight, {}, {}, n)
    b_a = rng.normal(size=n) + 1.0
    b_b = b_a + 0.3 * rng.normal(size=n)  # a nearby model: it differs from the base a little
    s = weight * sigma_seed / np.sqrt(k)
    deltas = []
    for _ in range(4000):
        z = rng.normal(size=n)
        e_b = s * (c * z + np.sqrt(1 - c**2) * rng.normal(size=n))
        deltas.append(float(np.sum((b_b + e_b) ** 2) - np.sum((b_a + s * z) ** 2)))
    predicted = delta_chi2_noise_var(noise, b_a, b_b, k, c)
    assert np.var(deltas) == pytest.approx(predicted, rel=0.15)
    independent = chi2_noise_var(noise, b_a, k) + chi2_noise_var(noise, b_b, k)
    assert delta_chi2_noise_var(noise, b_a, b_b, k, 0.0) == pytest.approx(independent)
    assert predicted < 0.5 * independent
    # the correlation is recovered from per-seed matrices (lowered by its standard error)
    z = rng.normal(size=(k, n))
    seeds_a = 10.0 + sigma_seed * z
    seeds_b = 3.0 + sigma_seed * (c * z + np.sqrt(1 - c**2) * rng.normal(size=(k, n)))
    estimate = paired_correlation(seeds_a, seeds_b, sigma_seed)
    assert 0.55 < estimate <= c + 0.05
    assert paired_correlation(seeds_a, seeds_b[:2], sigma_seed) == 0.0  # seeds do not pair up
    assert paired_correlation(seeds_a, 3.0 + sigma_seed * rng.normal(size=(k, n)), sigma_seed) < 0.3


def test_a_decision_that_fails_only_the_noise_margin_asks_for_more_seeds():
    """ΔBIC −27.9 at K = 4 with a DEM-noise sd of 9.1 needs −33.3: sd falls as 1/sqrt(K), so
    K' = ceil(4 (3 × 9.1 / 21.9)²) + 1 = 8 seeds would meet it; none for a weak or a
    left-out-worse decision, or beyond the cap."""
    from orchestrator.diagnose.decision import seeds_needed as _seeds_needed

    marginal = decide(100.0, 2, 68.0, 3, 60.0, loo_base=80.0, loo_ext=60.0, at_null=False, noise_sd=9.1)
    assert not marginal.accepted and marginal.delta_bic == pytest.approx(-27.9, abs=0.1)
    assert _seeds_needed([marginal], 4, 6.0, 10) == 4
    assert _seeds_needed([marginal], 4, 6.0, 6) == 0  # beyond the cap
    weak = decide(100.0, 2, 97.0, 3, 60.0, loo_base=80.0, loo_ext=60.0, at_null=False, noise_sd=9.1)
    worse_left_out = decide(100.0, 2, 68.0, 3, 60.0, loo_base=60.0, loo_ext=80.0, at_null=False, noise_sd=9.1)
    assert _seeds_needed([weak, worse_left_out, None], 4, 6.0, 10) == 0
