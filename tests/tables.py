"""Synthetic canonical tables for the unit tests of the analysis modules."""

from __future__ import annotations

import numpy as np
import pandas as pd

from orchestrator.parse.table import CANONICAL_COLUMNS


def canonical_from(iso: pd.DataFrame, shear: pd.DataFrame, step_every: int = 10) -> pd.DataFrame:
    """Isotropic then shear rows (each with eps_a, eps_r, eps_v, sigma_r, q, stage and optionally
    sigma_a) completed into the canonical columns: σa = σr + q where missing, p, σ1/σ3, steps
    ``step_every`` apart, and fixed values for the columns the analyses do not read."""
    t = pd.concat([iso, shear], ignore_index=True)
    if "sigma_a" not in t:
        t["sigma_a"] = t["sigma_r"] + t["q"]
    t["p"] = (t["sigma_a"] + 2 * t["sigma_r"]) / 3
    t["stress_ratio"] = t["sigma_a"] / t["sigma_r"]
    n = len(t)
    t["step"], t["time"] = np.arange(n) * step_every, np.arange(n) * 1e-3
    t["porosity"], t["void_ratio"], t["coordination"] = 0.4, 0.4 / 0.6, 5.0
    t["inertia_number"], t["unbalanced"], t["wall_radius"], t["height"] = 1e-4, 1e-3, 0.018, 0.08
    return t[CANONICAL_COLUMNS]
