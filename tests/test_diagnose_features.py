"""Curve features and the observation vector (solver-free, synthetic curves with known answers)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.diagnose.features import FEATURES, curve_features
from orchestrator.diagnose.observation import Curve, build_layout
from orchestrator.analysis.measured import MeasuredDataError

from .diagnose_curves import measured, peaked_curve


def test_features_of_a_known_curve():
    curve = peaked_curve(q_peak=150e3, eps_peak=0.03, c=0.2, d=4.0, n=201)
    f = curve_features(curve.eps_a, curve.q, curve.eps_v)
    assert f["peak_q"] == pytest.approx(150e3, rel=2e-3)
    assert f["eps_a_peak"] == pytest.approx(0.03, abs=1e-3)
    x50 = 2 - math.sqrt(3)  # 2x/(1+x²) = 1/2
    assert f["E50"] == pytest.approx(75e3 / (x50 * 0.03), rel=0.01)
    assert f["E50"] < f["E_i"] < 2 * 150e3 / 0.03  # below the tangent at the origin, above the secant
    assert f["max_contraction"] == pytest.approx(0.2**2 / (4 * 4.0), rel=1e-3)  # at εa = c/(2d)
    d = 2 * 4.0 * 0.1 - 0.2  # -dεv/dεa at the end of the test
    assert f["dilatancy_angle"] == pytest.approx(math.degrees(math.asin(d / (2 + d))), abs=0.3)
    late = curve.eps_a >= 0.08
    assert f["q_large"] == pytest.approx(float(np.mean(curve.q[late])))
    assert f["eps_v_final"] == pytest.approx(float(np.mean(curve.eps_v[late])))


def test_features_react_to_what_they_measure():
    soft, stiff = peaked_curve(eps_peak=0.04), peaked_curve(eps_peak=0.02)
    fs, ft = (curve_features(c.eps_a, c.q, c.eps_v) for c in (soft, stiff))
    assert ft["E50"] > 1.5 * fs["E50"] and ft["eps_a_peak"] < fs["eps_a_peak"]
    assert fs["peak_q"] == pytest.approx(ft["peak_q"], rel=0.01)


def test_features_without_eps_v_are_nan():
    curve = peaked_curve()
    f = curve_features(curve.eps_a, curve.q, None)
    assert all(math.isnan(f[n]) for n, info in FEATURES.items() if info.needs_eps_v)
    assert math.isfinite(f["peak_q"])


def test_layout_lines_up_measured_and_model_rows():
    truth = peaked_curve(n=26)
    data = [measured(truth, 60e3, name="a"), measured(peaked_curve(q_peak=250e3, n=26), 140e3, name="b")]
    layout = build_layout(data, model_end=0.08)
    assert [b.sigma3 for b in layout.blocks] == [60e3, 140e3]
    assert all(b.grid[-1] <= 0.08 + 1e-9 for b in layout.blocks)
    n_points = int(np.sum((truth.eps_a > 0) & (truth.eps_a <= 0.08 + 1e-9)))
    assert layout.mask(block=0, kind="q").sum() == n_points == layout.mask(block=1, kind="eps_v").sum()
    y_meas = layout.vector([Curve(d.eps_a, d.q, d.eps_v) for d in data])
    # a finer model curve of the same response gives (almost) the same vector
    fine = peaked_curve(n=401)
    y_model = layout.vector([fine, peaked_curve(q_peak=250e3, n=401)])
    q_rows = layout.mask(kind="q")
    np.testing.assert_allclose(y_model[q_rows], y_meas[q_rows], rtol=1e-3, atol=50.0)
    # and a stronger model shows up in the q rows and the peak feature of that block only
    y_strong = layout.vector([peaked_curve(q_peak=180e3, n=401), peaked_curve(q_peak=250e3, n=401)])
    diff = y_strong - y_model
    assert np.all(diff[layout.mask(block=0, kind="q")] > 0)
    assert np.allclose(diff[layout.mask(block=1, kind="q")], 0)
    peak_row = [i for i, r in enumerate(layout.rows) if r.block == 0 and r.name == "peak_q"][0]
    assert diff[peak_row] == pytest.approx(30e3, rel=0.01)


def test_layout_needs_sigma3_and_overlap():
    curve = peaked_curve(n=26)
    no_s3 = measured(curve)
    no_s3 = type(no_s3)(path=no_s3.path, eps_a=no_s3.eps_a, q=no_s3.q, eps_v=no_s3.eps_v)
    with pytest.raises(MeasuredDataError, match="no confining pressure"):
        build_layout([no_s3])
    with pytest.raises(MeasuredDataError, match="fewer than 3 points"):
        build_layout([measured(curve)], model_end=0.005)
