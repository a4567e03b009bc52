"""Elastic and dilatancy parameters of one member (orchestrator.analysis.elastic) on synthetic tables
built from exact linear segments."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from orchestrator.analysis import curves as analysis
from orchestrator.analysis.elastic import (dilatancy_angle_deg, dilatancy_rate, elastic_parameters, find_loop,
                                  unload_reload, virgin_rows)

from .tables import canonical_from

H = 2e-4  # axial-strain step of the synthetic tables
SIGMA3 = 100e3


def build(segments, sigma3=SIGMA3):
    """Shear rows from segments (k_target, E, nu): εa moves one step H at a time from the
    current k to k_target (either direction) with dq = E dεa and dεr = −nu dεa. εv = εa + 2εr."""
    k, q, er = 0, 0.0, 0.0
    ks, qs, ers = [0], [0.0], [0.0]
    for k_target, e_mod, nu in segments:
        step = 1 if k_target > k else -1
        while k != k_target:
            k_new = k + step
            d_eps = k_new * H - k * H
            q += e_mod * d_eps
            er += -nu * d_eps
            k = k_new
            ks.append(k), qs.append(q), ers.append(er)
    eps_a = np.array(ks) * H
    eps_r = np.array(ers)
    shear = pd.DataFrame({"eps_a": eps_a, "eps_r": eps_r, "eps_v": eps_a + 2 * eps_r,
                          "sigma_r": sigma3, "q": np.array(qs), "stage": "shear"})
    iso = pd.DataFrame({"eps_a": [0.0, 0.0], "eps_r": [0.0, 0.0], "eps_v": [0.0, 0.0],
                        "sigma_r": [0.5 * sigma3, sigma3], "q": [0.0, 0.0], "stage": "isotropic"})
    return canonical_from(iso, shear, step_every=10)


E0, NU0 = 50e6, 0.2          # initial linear part: εa 0 → 0.4 %, q 0 → 200 kPa
E1, NU1 = 20e6, 0.4          # up to εa = 1 %, q = 320 kPa
EC, NUC = 3.5e6, 0.8         # εa 1 → 3 %, q → 390 kPa (the peak): dilating, d = 0.6
ED = -1e6                    # softening after the peak, same dilation rate
EU, NUU = 100e6, 0.15        # unloading / reloading branch
D_PEAK = 2 * NUC - 1         # d = −dεv/dεa = −(1 − 2ν) for εv = εa + 2εr
PSI_PEAK = math.degrees(math.asin(D_PEAK / (2 + D_PEAK)))


def virgin_segments():
    return [(20, E0, NU0), (50, E1, NU1), (150, EC, NUC), (400, ED, NUC)]


def with_loop(e_reload=EU, nu_reload=NUU, bottom=40):
    """The virgin path with an unload–reload loop at εa = 1 % down to εa = bottom·H."""
    a, b, c, d = virgin_segments()
    return [a, b, (bottom, EU, NUU), (50, e_reload, nu_reload), c, d]


def test_initial_parameters_without_loop():
    t = build(virgin_segments())
    ep = elastic_parameters(t)
    assert ep.youngs_modulus_initial == pytest.approx(E0, rel=1e-9)
    assert ep.poisson_ratio_initial == pytest.approx(NU0, rel=1e-9)
    # q50 = 195 kPa lies on the initial line, so the secant equals it
    assert ep.youngs_modulus_e50 == pytest.approx(E0, rel=1e-9)
    assert ep.peak_q == pytest.approx(390e3) and ep.eps_a_at_peak == pytest.approx(0.03)
    assert ep.dilatancy_rate_peak == pytest.approx(D_PEAK, rel=1e-9)
    assert ep.dilatancy_angle_peak_deg == pytest.approx(PSI_PEAK, rel=1e-9)
    assert ep.dilatancy_rate_max == pytest.approx(D_PEAK, rel=1e-6)
    assert ep.dilatancy_angle_max_deg == pytest.approx(PSI_PEAK, rel=1e-6)
    assert ep.loop is None
    d = ep.to_dict()
    ur = {k: v for k, v in d.items() if k.startswith("ur_")}
    assert ur and all(v is None for v in ur.values())
    assert unload_reload(t) is None


def test_same_numbers_as_the_run_summary():
    t = build(virgin_segments())
    s, ep = analysis.summarize(t), elastic_parameters(t)
    assert ep.youngs_modulus_initial == s["youngs_modulus_initial"]
    assert ep.youngs_modulus_e50 == s["youngs_modulus_e50"]
    assert ep.poisson_ratio_initial == s["poisson_ratio_initial"]
    assert ep.dilatancy_angle_max_deg == s["max_dilatancy_angle_deg"]


def test_e50_secant_below_a_knee():
    # knee at q = 100 kPa (εa = 0.2 %), then 20 MPa to the peak of 390 kPa
    t = build([(10, E0, NU0), (150, (390e3 - 100e3) / (140 * H), NU1), (200, -1e6, NU1)])
    eps50 = 10 * H + (195e3 - 100e3) / ((390e3 - 100e3) / (140 * H))
    assert elastic_parameters(t).youngs_modulus_e50 == pytest.approx(195e3 / eps50, rel=1e-9)


def test_loop_retraced_exactly():
    t = build(with_loop())
    loop = elastic_parameters(t).loop
    assert loop is not None and loop.closed
    assert (loop.eps_a_top, loop.eps_a_bottom) == pytest.approx((0.01, 0.008))
    assert loop.q_top == pytest.approx(320e3) and loop.q_bottom == pytest.approx(120e3)
    assert (loop.n_unloading, loop.n_reloading) == (11, 11)
    for value in (loop.youngs_modulus_unloading, loop.youngs_modulus_reloading, loop.youngs_modulus_combined,
                  loop.youngs_modulus_secant):
        assert value == pytest.approx(EU, rel=1e-9)
    for value in (loop.poisson_ratio_unloading, loop.poisson_ratio_reloading, loop.poisson_ratio_combined,
                  loop.poisson_ratio_secant):
        assert value == pytest.approx(NUU, rel=1e-9)
    assert loop.dsigma_r_dq == pytest.approx(0.0, abs=1e-12)


def test_loop_with_hysteresis_branches_separately():
    er, nur = 80e6, 0.25
    t = build(with_loop(er, nur))
    loop = unload_reload(t)
    assert loop.youngs_modulus_unloading == pytest.approx(EU, rel=1e-9)
    assert loop.youngs_modulus_reloading == pytest.approx(er, rel=1e-9)
    assert loop.poisson_ratio_unloading == pytest.approx(NUU, rel=1e-9)
    assert loop.poisson_ratio_reloading == pytest.approx(nur, rel=1e-9)
    assert min(EU, er) < loop.youngs_modulus_combined < max(EU, er)
    assert min(NUU, nur) < loop.poisson_ratio_combined < max(NUU, nur)
    # the pooled fit is ordinary least squares over all loop rows (bottom counted once)
    shear = analysis.shear_rows(t).iloc[loop.i_top:loop.i_end + 1]
    assert loop.youngs_modulus_combined == pytest.approx(np.polyfit(shear["eps_a"], shear["q"], 1)[0], rel=1e-12)


def test_loop_does_not_disturb_the_initial_fit():
    # a loop inside the initial part (at εa = 0.2 %, down to 0.1 %) with a stiffer modulus
    a, b, c, d = virgin_segments()
    t = build([(10, E0, NU0), (5, EU, NUU), (10, EU, NUU), a, b, c, d])
    ep = elastic_parameters(t)
    assert ep.youngs_modulus_initial == pytest.approx(E0, rel=1e-9)
    assert ep.poisson_ratio_initial == pytest.approx(NU0, rel=1e-9)
    assert ep.youngs_modulus_e50 == pytest.approx(E0, rel=1e-9)
    assert ep.loop.youngs_modulus_combined == pytest.approx(EU, rel=1e-9)
    assert len(analysis.shear_rows(virgin_rows(t))) == 401


def test_open_loop_and_unloading_only():
    a, b, _, _ = virgin_segments()
    open_loop = build([a, b, (40, EU, NUU), (45, EU, NUU)])
    loop = unload_reload(open_loop)
    assert loop is not None and not loop.closed and loop.n_reloading == 6
    assert loop.youngs_modulus_reloading == pytest.approx(EU, rel=1e-9)
    assert unload_reload(build([a, b, (40, EU, NUU)])) is None


def test_small_reversal_is_skipped_with_min_amplitude():
    e = np.array([0, 1, 2, 3, 2.9, 3.1, 4, 5, 4, 3, 4, 5, 6], dtype=float) * 1e-3
    assert find_loop(e)[:2] == (3, 4)
    top, bottom, end, closed = find_loop(e, min_amplitude=5e-4)
    assert (top, bottom, end, closed) == (7, 9, 11, True)


def test_dilatancy_definition():
    assert dilatancy_angle_deg(0.0) == 0.0
    assert dilatancy_angle_deg(-1.0) == -90.0  # no lateral strain
    assert dilatancy_angle_deg(2.0) == pytest.approx(30.0)  # −ε̇v = 2ε̇a: sin ψ = 2/4
    t = build(virgin_segments())
    assert dilatancy_rate(t, 0.0, 0.004) == pytest.approx(-(1 - 2 * NU0), rel=1e-9)
    assert dilatancy_rate(t, 0.012, 0.08) == pytest.approx(D_PEAK, rel=1e-9)


def test_initial_tangent_skips_the_start_up_transient_and_stays_above_e50():
    """Dense first rows: a platen start that jumps q and pauses (the first 5 rows soft), then the
    straight elastic part, then the bend: E_i is the straight part's slope (8 rows), ≥ E50."""
    start = [(1, 40e6, NU0), (5, 1e6, NU0)]  # q jumps 8 kPa in one row, then pauses for four
    t = build(start + [(25, E0, NU0), (50, E1, NU1), (150, EC, NUC)])
    summary = analysis.summarize(t)
    assert summary["youngs_modulus_initial"] == pytest.approx(E0, rel=1e-9)
    assert summary["initial_fit_points"] == analysis.INITIAL_FIT_POINTS
    assert summary["initial_fit_eps_a_min"] >= 5 * H  # after the pause
    assert summary["youngs_modulus_initial"] >= summary["youngs_modulus_e50"]


@pytest.mark.parametrize("strain50", [2e-4, 5e-3, 1e-2])
def test_initial_tangent_of_a_hyperbola_is_above_e50(strain50):
    """q = εa/(a + b εa) (Kondner's hyperbola, initial tangent 1/a): with eight rows below a
    quarter of the peak, the steepest 8-row slope is within 15 % of 1/a (the rows span a bend)
    and above E50; a curve sampled too coarsely for eight rows there is the warned case."""
    eps = np.linspace(0.0, 0.15, 751)
    a, b = strain50 / 1e5, 1 / 2e5  # E_i = 1e5/strain50 Pa, q_ult = 200 kPa
    q = eps / (a + b * eps)
    shear = pd.DataFrame({"eps_a": eps, "eps_r": -0.3 * eps, "eps_v": 0.4 * eps, "sigma_r": SIGMA3, "q": q,
                          "stage": "shear"})
    iso = pd.DataFrame({"eps_a": [0.0], "eps_r": [0.0], "eps_v": [0.0], "sigma_r": [SIGMA3], "q": [0.0],
                        "stage": "isotropic"})
    summary = analysis.summarize(canonical_from(iso, shear, step_every=10))
    if strain50 < 1e-3:
        assert summary["initial_fit_points"] < analysis.INITIAL_FIT_POINTS  # too coarse: warned
        return
    assert summary["initial_fit_points"] == analysis.INITIAL_FIT_POINTS
    assert summary["youngs_modulus_initial"] >= summary["youngs_modulus_e50"]
    assert summary["youngs_modulus_initial"] == pytest.approx(1 / a, rel=0.15)


def test_window_slopes_are_the_least_squares_slopes():
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.uniform(1e-5, 3e-5, 60))
    y = 4e7 * x - 2e9 * x**2 + rng.normal(0, 50, 60)
    expected = [np.polyfit(x[i:i + 8], y[i:i + 8], 1)[0] for i in range(53)]
    assert analysis.window_slopes(x, y, 8) == pytest.approx(expected, rel=1e-9)
    assert np.isnan(analysis.window_slopes(np.ones(9), np.arange(9.0), 8)).all()  # x does not vary
