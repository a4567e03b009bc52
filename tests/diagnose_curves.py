"""Synthetic triaxial curves with known features, for the solver-free diagnose tests."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

from orchestrator.diagnose.observation import Curve
from orchestrator.analysis.measured import MeasuredData


def peaked_curve(q_peak: float = 150e3, eps_peak: float = 0.03, c: float = 0.2, d: float = 4.0,
                 eps_end: float = 0.1, n: int = 51) -> Curve:
    """q = q_peak 2x/(1 + x²), x = εa/εpeak (peak q_peak at εpeak); εv = c εa − d εa²."""
    eps = np.linspace(0.0, eps_end, n)
    x = eps / eps_peak
    return Curve(eps, q_peak * 2 * x / (1 + x**2), c * eps - d * eps**2)


def measured(curve: Curve, sigma3: float = 100e3, q_err: Optional[float] = None,
             eps_v_err: Optional[float] = None, name: str = "test") -> MeasuredData:
    n = len(curve.eps_a)
    return MeasuredData(path=Path(f"{name}.csv"), eps_a=curve.eps_a, q=curve.q, eps_v=curve.eps_v,
                        sigma3=np.full(n, sigma3),
                        q_err=None if q_err is None else np.full(n, q_err),
                        eps_v_err=None if eps_v_err is None else np.full(n, eps_v_err))
