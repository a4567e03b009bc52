"""Mohr–Coulomb fit of a series (orchestrator.analysis.mohr) and the series figures (series_plots)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from orchestrator.analysis.mohr import fit_mohr_coulomb, fit_series, member_friction_angles_deg, peak_state, residual_state

from .tables import canonical_from

KPA = 1e3


def mc_sigma1(sigma3, c, phi_deg):
    """σ1 at failure for Mohr–Coulomb: σ1 = σ3 Kp + 2c √Kp, Kp = tan²(45° + φ/2)."""
    kp = math.tan(math.radians(45 + phi_deg / 2)) ** 2
    return np.asarray(sigma3, dtype=float) * kp + 2 * c * math.sqrt(kp)


def table_from(eps_a, q, sigma3, eps_r=None, n_iso=3):
    """A canonical table: a few isotropic rows, then shear rows with the given εa and q."""
    eps_a = np.asarray(eps_a, dtype=float)
    q = np.asarray(q, dtype=float)
    eps_r = -0.3 * eps_a if eps_r is None else np.asarray(eps_r, dtype=float)
    sigma_r = np.full_like(eps_a, sigma3)
    shear = pd.DataFrame({"eps_a": eps_a, "eps_r": eps_r, "eps_v": eps_a + 2 * eps_r, "sigma_a": sigma_r + q,
                          "sigma_r": sigma_r, "q": q, "stage": "shear"})
    iso = pd.DataFrame({"eps_a": np.zeros(n_iso), "eps_r": np.zeros(n_iso), "eps_v": np.zeros(n_iso),
                        "sigma_a": np.linspace(0.5, 1.0, n_iso) * sigma3,
                        "sigma_r": np.linspace(0.5, 1.0, n_iso) * sigma3, "q": np.zeros(n_iso),
                        "stage": "isotropic"})
    return canonical_from(iso, shear, step_every=100)


def member(sigma3, q_peak, q_res, eps_peak=0.03, eps_end=0.2, n=201):
    """Rises linearly to q_peak at eps_peak, softens linearly to q_res at 0.7 eps_end, then flat."""
    eps = np.linspace(0, eps_end, n)
    q = np.interp(eps, [0, eps_peak, 0.7 * eps_end, eps_end], [0, q_peak, q_res, q_res])
    return table_from(eps, q, sigma3)


# --------------------------------------------------------------------------- fit


def test_recovers_cohesion_and_friction_angle():
    s3 = np.array([50, 100, 200]) * KPA
    fit = fit_mohr_coulomb(mc_sigma1(s3, 10 * KPA, 30.0), s3)
    assert abs(fit.cohesion - 10 * KPA) < 0.1 * KPA
    assert abs(fit.friction_angle_deg - 30.0) < 0.1
    assert fit.n == 3 and not fit.cohesion_fixed
    assert fit.rms_residual < 1e-6  # Pa
    assert fit.cohesion_se < 1e-6 and fit.friction_angle_se_deg < 1e-9  # exact data
    assert fit.slope == pytest.approx(0.5) and fit.intercept == pytest.approx(10 * KPA * math.cos(math.pi / 6))


def test_cohesionless_circles_give_zero_cohesion():
    s3 = np.array([50, 100, 200]) * KPA
    fit = fit_mohr_coulomb(mc_sigma1(s3, 0.0, 25.0), s3)
    assert abs(fit.cohesion) < 0.1 * KPA
    assert fit.friction_angle_deg == pytest.approx(25.0, abs=1e-9)


def test_envelope_is_tangent_to_every_circle():
    s3 = np.array([50, 100, 200]) * KPA
    s1 = mc_sigma1(s3, 10 * KPA, 30.0)
    fit = fit_mohr_coulomb(s1, s3)
    tan_phi = math.tan(fit.friction_angle)
    centre, radius = (s1 + s3) / 2, (s1 - s3) / 2
    # distance from (s, 0) to the line τ = c + σ tan φ, i.e. tan φ σ − τ + c = 0
    distance = np.abs(tan_phi * centre + fit.cohesion) / math.hypot(tan_phi, 1.0)
    np.testing.assert_allclose(distance, radius, rtol=1e-12)
    # the reported tangent points lie on both the circle and the envelope
    ts, tt = fit.tangent_points()
    np.testing.assert_allclose((ts - centre) ** 2 + tt ** 2, radius ** 2, rtol=1e-12)
    np.testing.assert_allclose(fit.shear_strength(ts), tt, rtol=1e-12)


def test_noisy_circles_standard_errors_cover_truth():
    rng = np.random.default_rng(12345)
    s3 = np.array([50, 80, 120, 160, 200, 300]) * KPA
    s1_true = mc_sigma1(s3, 10 * KPA, 30.0)
    noise = 4 * KPA
    # two-sided 95 % t quantile, 4 degrees of freedom
    t95 = 2.776
    c_hits = phi_hits = 0
    c_est, c_se, phi_est, phi_se = [], [], [], []
    reps = 400
    for _ in range(reps):
        fit = fit_mohr_coulomb(s1_true + rng.normal(0, noise, len(s3)), s3)
        c_hits += abs(fit.cohesion - 10 * KPA) <= t95 * fit.cohesion_se
        phi_hits += abs(fit.friction_angle_deg - 30.0) <= t95 * fit.friction_angle_se_deg
        c_est.append(fit.cohesion), c_se.append(fit.cohesion_se)
        phi_est.append(fit.friction_angle_deg), phi_se.append(fit.friction_angle_se_deg)
    assert 0.90 <= c_hits / reps <= 0.99
    assert 0.90 <= phi_hits / reps <= 0.99
    # the typical standard error matches the actual scatter of the estimates (within 25 %)
    assert np.std(c_est) == pytest.approx(np.sqrt(np.mean(np.square(c_se))), rel=0.25)
    assert np.std(phi_est) == pytest.approx(np.sqrt(np.mean(np.square(phi_se))), rel=0.25)
    assert abs(np.mean(c_est) - 10 * KPA) < 3 * np.std(c_est) / math.sqrt(reps)


def test_rms_residual_is_the_tangency_gap():
    s3 = np.array([50, 100, 200]) * KPA
    s1 = mc_sigma1(s3, 0.0, 30.0)
    s1[1] += 6 * KPA  # the middle circle pokes 3 kPa out in radius
    fit = fit_mohr_coulomb(s1, s3)
    tan_phi = math.tan(fit.friction_angle)
    centre, radius = (s1 + s3) / 2, (s1 - s3) / 2
    gap = (tan_phi * centre + fit.cohesion) / math.hypot(tan_phi, 1.0) - radius
    np.testing.assert_allclose(-gap, fit.residuals, atol=1e-9)
    assert fit.rms_residual == pytest.approx(math.sqrt(np.mean(gap ** 2)))
    assert fit.rms_residual > 0.5 * KPA


def test_one_member_fixes_cohesion():
    fit = fit_mohr_coulomb([300 * KPA], [100 * KPA])
    assert fit.cohesion == 0 and fit.cohesion_fixed and fit.n == 1
    assert fit.friction_angle_deg == pytest.approx(math.degrees(math.asin(200 / 400)))
    assert fit.cohesion_se is None and fit.friction_angle_se_deg is None


def test_two_members_have_no_standard_errors():
    s3 = np.array([50, 200]) * KPA
    fit = fit_mohr_coulomb(mc_sigma1(s3, 5 * KPA, 28.0), s3)
    assert fit.cohesion == pytest.approx(5 * KPA) and fit.friction_angle_deg == pytest.approx(28.0)
    assert fit.cohesion_se is None and fit.friction_angle_se_deg is None


def test_cohesion_fixed_zero_through_origin():
    s3 = np.array([50, 100, 200]) * KPA
    fit = fit_mohr_coulomb(mc_sigma1(s3, 0.0, 27.0), s3, cohesion_fixed=True)
    assert fit.cohesion == 0 and fit.cohesion_se is None
    assert fit.friction_angle_deg == pytest.approx(27.0) and fit.friction_angle_se_deg < 1e-9


def test_member_friction_angles():
    s3 = np.array([50, 100, 200]) * KPA
    np.testing.assert_allclose(member_friction_angles_deg(mc_sigma1(s3, 0.0, 31.0), s3), 31.0)


@pytest.mark.parametrize("s1, s3", [([100, 200], [150, 50]),   # σ1 < σ3
                                    ([300, 300], [100, 100]),   # one centre
                                    ([], [])])
def test_bad_input_is_refused(s1, s3):
    with pytest.raises(ValueError):
        fit_mohr_coulomb(s1, s3)


# --------------------------------------------------------------------------- states


def test_peak_and_residual_states():
    t = member(100 * KPA, q_peak=200 * KPA, q_res=150 * KPA)
    peak = peak_state(t)
    assert peak.q == pytest.approx(200 * KPA) and peak.eps_a == pytest.approx(0.03)
    assert peak.sigma1 == pytest.approx(300 * KPA) and peak.sigma3 == pytest.approx(100 * KPA)
    res = residual_state(t)
    assert res.q == pytest.approx(150 * KPA) and res.sigma1 == pytest.approx(250 * KPA)
    assert res.rows == 21  # εa from 0.18 to 0.20 in steps of 0.001
    assert res.eps_a == pytest.approx(0.19)


def test_residual_skips_a_loop_in_the_window():
    eps = list(np.linspace(0, 0.19, 191)) + [0.188, 0.186, 0.188, 0.19] + list(np.linspace(0.191, 0.2, 10))
    q = [100 * KPA] * len(eps)
    for i in range(191, 195):
        q[i] = 10 * KPA  # the loop rows would drag the mean down
    t = table_from(eps, q, 100 * KPA)
    res = residual_state(t)
    assert res.q == pytest.approx(100 * KPA)
    assert res.rows == 21


def test_fit_series_from_tables():
    s3 = [50 * KPA, 100 * KPA, 200 * KPA]
    members = [(f"m{i}", s, member(s, mc_sigma1(s, 10 * KPA, 30.0) - s, mc_sigma1(s, 0.0, 24.0) - s))
               for i, s in enumerate(s3)]
    strength = fit_series(members)
    assert strength.peak.cohesion == pytest.approx(10 * KPA, abs=1e-6)
    assert strength.peak.friction_angle_deg == pytest.approx(30.0)
    assert strength.residual.cohesion == pytest.approx(0.0, abs=1e-6)
    assert strength.residual.friction_angle_deg == pytest.approx(24.0)
    np.testing.assert_allclose(strength.phi_residual_members_deg, 24.0)
    d = strength.to_dict()
    assert len(d["members"]) == 3 and d["peak"]["n"] == 3


# --------------------------------------------------------------------------- figures


def test_series_figures_are_written(tmp_path):
    from orchestrator.report import series_plots

    s3 = [50 * KPA, 100 * KPA, 100 * KPA, 200 * KPA]  # two members share σ3 (one colour)
    members = [(f"run{i}", s, member(s, mc_sigma1(s, 10 * KPA, 30.0) - s + 2 * KPA * i,
                                     mc_sigma1(s, 0.0, 24.0) - s))
               for i, s in enumerate(s3)]
    written = series_plots.save_series_figures(members, tmp_path / "figs")
    assert set(written) == {"mohr", "curves", "stress_paths"}
    for png, pdf in written.values():
        assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert pdf.stat().st_size > 5_000 and pdf.read_bytes()[:5] == b"%PDF-"
    colours = series_plots.pressure_colours(s3)
    assert len(colours) == 3
