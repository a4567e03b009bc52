"""Plots of one test: q-εa and εv-εa (analysis computes, plotting draws)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def plot_stress_strain(table: pd.DataFrame, ax: Optional[plt.Axes] = None, label: str = "") -> plt.Axes:
    """Deviator stress q (kPa) against axial strain (%)."""
    ax = ax or plt.gca()
    shear = table[table["stage"] == "shear"]
    ax.plot(100 * shear["eps_a"], shear["q"] / 1e3, label=label or None)
    ax.set_xlabel("axial strain εa (%)")
    ax.set_ylabel("deviator stress q (kPa)")
    ax.grid(alpha=0.3)
    return ax


def plot_volumetric(table: pd.DataFrame, ax: Optional[plt.Axes] = None, label: str = "") -> plt.Axes:
    """Volumetric strain (%, compression positive) against axial strain (%)."""
    ax = ax or plt.gca()
    shear = table[table["stage"] == "shear"]
    ax.plot(100 * shear["eps_a"], 100 * shear["eps_v"], label=label or None)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("axial strain εa (%)")
    ax.set_ylabel("volumetric strain εv (%, compression +)")
    ax.grid(alpha=0.3)
    return ax


def save_test_plot(table: pd.DataFrame, path: Path, title: str) -> Path:
    """The two standard panels in one PNG."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6, 7), sharex=True)
    plot_stress_strain(table, top)
    plot_volumetric(table, bottom)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
