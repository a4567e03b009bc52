"""Plots of one test as a lab report shows them: q-εa with the peak marked, εv-εa, the stress
ratio σ1/σ3-εa and the p-q stress path, titled with the test's conditions (analysis computes,
plotting draws).

matplotlib costs about 0.3 s to import and some more to load its fonts, so it is imported on first
use. :func:`warm_up` does both in a background thread; it runs whenever a solver starts (a hook of
:mod:`orchestrator.run.process`), so that a run pays for it while the solver works, not after.
"""

from __future__ import annotations

import os
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional

import pandas as pd

from orchestrator.run import process as runner

if TYPE_CHECKING:
    from matplotlib.axes import Axes

#: Margins of the four-panel test plot (figure fractions), in place of a tight_layout pass.
_MARGINS = {"left": 0.09, "right": 0.98, "bottom": 0.08, "top": 0.88, "hspace": 0.30, "wspace": 0.28}

_warm_lock = threading.Lock()
_warm_thread: Optional[threading.Thread] = None


def _import_pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _warm_up_body() -> None:
    try:
        # lowest CPU priority (Linux: per thread), so that on a busy machine the warm-up takes only
        # idle time and never slows the solver it overlaps with
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 19)
    except (AttributeError, OSError):
        pass
    try:
        plt = _import_pyplot()
        fig = plt.figure(figsize=(1, 1))
        fig.text(0.5, 0.5, "εa q (kPa) 0.5")
        fig.canvas.draw()  # loads the font and fills the text layout cache
        plt.close(fig)
    except Exception:  # best effort: a real plot reports any problem itself
        pass


def warm_up() -> None:
    """Import matplotlib and load its fonts in a background thread (once per process)."""
    global _warm_thread
    with _warm_lock:
        if _warm_thread is None:
            _warm_thread = threading.Thread(target=_warm_up_body, name="ctt-plots-warm-up", daemon=True)
            _warm_thread.start()


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (imported on first use; waits for :func:`warm_up`)."""
    with _warm_lock:
        thread = _warm_thread
    if thread is not None:
        thread.join()
    return _import_pyplot()


runner.add_solver_start_hook(warm_up)


def plot_stress_strain(table: pd.DataFrame, ax: Optional[Axes] = None, label: str = "",
                       mark_peak: bool = False) -> Axes:
    """Deviator stress q (kPa) against axial strain (%); ``mark_peak``: the peak as a point, labelled."""
    ax = ax or pyplot().gca()
    shear = table[table["stage"] == "shear"]
    ax.plot(100 * shear["eps_a"], shear["q"] / 1e3, label=label or None)
    if mark_peak and len(shear):
        eps, q = peak_point(table)
        ax.plot([100 * eps], [q / 1e3], "o", color="C3", ms=5)
        late = eps > 0.6 * float(shear["eps_a"].max())  # keep the label inside the axes
        ax.annotate(f"peak {q / 1e3:.1f} kPa at {100 * eps:.2f} %", (100 * eps, q / 1e3), textcoords="offset points",
                    xytext=(-6 if late else 6, -14), ha="right" if late else "left", fontsize=8, color="C3")
    ax.set_xlabel("axial strain εa (%)")
    ax.set_ylabel("deviator stress q (kPa)")
    ax.grid(alpha=0.3)
    return ax


def peak_point(table: pd.DataFrame) -> tuple[float, float]:
    """(εa, q) of the shear stage's largest deviator stress (its first row if there are several)."""
    shear = table[table["stage"] == "shear"]
    i = int(shear["q"].to_numpy().argmax())
    return float(shear["eps_a"].iloc[i]), float(shear["q"].iloc[i])


def plot_stress_ratio(table: pd.DataFrame, ax: Optional[Axes] = None) -> Axes:
    """The principal stress ratio σ1/σ3 = σa/σr against axial strain (%)."""
    ax = ax or pyplot().gca()
    shear = table[table["stage"] == "shear"]
    ax.plot(100 * shear["eps_a"], shear["sigma_a"] / shear["sigma_r"])
    ax.set_xlabel("axial strain εa (%)")
    ax.set_ylabel("stress ratio σ1/σ3")
    ax.grid(alpha=0.3)
    return ax


def plot_stress_path(table: pd.DataFrame, ax: Optional[Axes] = None) -> Axes:
    """The effective stress path q against p (kPa), the isotropic stage's last state first."""
    ax = ax or pyplot().gca()
    shear = table[table["stage"] == "shear"]
    ax.plot(shear["p"] / 1e3, shear["q"] / 1e3)
    ax.set_xlabel("mean stress p (kPa)")
    ax.set_ylabel("deviator stress q (kPa)")
    ax.grid(alpha=0.3)
    return ax


def plot_title(name: str, conditions: dict[str, Any]) -> str:
    """The run's name and, on a second line, the test's conditions (those that are known)."""
    parts = []
    if conditions.get("sigma3") is not None:
        parts.append(f"σ3 = {conditions['sigma3'] / 1e3:g} kPa")
    if conditions.get("engine"):
        parts.append(str(conditions["engine"]))
    if conditions.get("grains") is not None:
        parts.append(f"{int(conditions['grains'])} grains")
    if conditions.get("porosity") is not None:
        parts.append(f"n0 = {conditions['porosity']:.3f}")
    if conditions.get("inertia_number") is not None:
        parts.append(f"I = {conditions['inertia_number']:.2g}")
    return name + ("\n" + ", ".join(parts) if parts else "")


def plot_volumetric(table: pd.DataFrame, ax: Optional[Axes] = None, label: str = "") -> Axes:
    """Volumetric strain (%, compression positive) against axial strain (%)."""
    ax = ax or pyplot().gca()
    shear = table[table["stage"] == "shear"]
    ax.plot(100 * shear["eps_a"], 100 * shear["eps_v"], label=label or None)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("axial strain εa (%)")
    ax.set_ylabel("volumetric strain εv (%, compression +)")
    ax.grid(alpha=0.3)
    return ax


def figure_files(table: pd.DataFrame, title: str) -> dict[str, bytes]:
    """The test's four panels as {"png": bytes, "pdf": bytes} (the caller writes them where it wants)."""
    import io

    plt = pyplot()
    fig = lab_figure(table, title)
    out = {}
    for kind in ("png", "pdf"):
        buffer = io.BytesIO()
        if kind == "png":  # fast zlib level: 3x faster encode
            fig.savefig(buffer, dpi=130, format="png", pil_kwargs={"compress_level": 1})
        else:
            fig.savefig(buffer, format="pdf")
        out[kind] = buffer.getvalue()
    plt.close(fig)
    return out


def lab_figure(table: pd.DataFrame, title: str) -> Any:
    """The test's four panels as a lab report shows them (a matplotlib Figure): q–εa with the
    peak marked, εv–εa, σ1/σ3–εa and the p–q path, under ``title``."""
    fig, axes = pyplot().subplots(2, 2, figsize=(10, 7.5))
    plot_stress_strain(table, axes[0, 0], mark_peak=True)
    plot_volumetric(table, axes[1, 0])
    plot_stress_ratio(table, axes[0, 1])
    plot_stress_path(table, axes[1, 1])
    fig.suptitle(title, fontsize=11)
    fig.subplots_adjust(**_MARGINS)
    return fig
