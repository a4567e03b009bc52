"""The one-line result ctt run and ctt compare print: a summary whose figures could not be
computed (a test whose stresses were lost: peak q null) prints n/a instead of a traceback."""

from __future__ import annotations

from orchestrator.cli.main import _headline


def test_a_summary_without_a_peak_prints_n_a():
    line = _headline({"peak_q": None, "eps_a_at_peak": 0.01, "friction_angle_peak_deg": float("nan"),
                      "youngs_modulus_initial": None})
    assert line == "peak q = n/a at εa = 1.00 %, φ_peak = n/a, E_initial = n/a"


def test_a_full_summary_prints_its_figures_in_lab_units():
    line = _headline({"peak_q": 827.0e3, "eps_a_at_peak": 0.019, "friction_angle_peak_deg": 16.7,
                      "youngs_modulus_initial": 81.5e6})
    assert line == "peak q = 827.0 kPa at εa = 1.90 %, φ_peak = 16.7°, E_initial = 81.5 MPa"
    assert _headline({"peak_q": 1.0e3, "eps_a_at_peak": 0.02, "friction_angle_peak_deg": 30.0},
                     modulus=False) == "peak q = 1.0 kPa at εa = 2.00 %, φ_peak = 30.0°"
