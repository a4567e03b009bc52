"""Plots of one test: q-εa and εv-εa (analysis computes, plotting draws).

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

#: Margins of the two-panel test plot (figure fractions), in place of a tight_layout pass.
_MARGINS = {"left": 0.13, "right": 0.97, "bottom": 0.08, "top": 0.93, "hspace": 0.16}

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


def plot_stress_strain(table: pd.DataFrame, ax: Optional[Axes] = None, label: str = "") -> Axes:
    """Deviator stress q (kPa) against axial strain (%)."""
    ax = ax or pyplot().gca()
    shear = table[table["stage"] == "shear"]
    ax.plot(100 * shear["eps_a"], shear["q"] / 1e3, label=label or None)
    ax.set_xlabel("axial strain εa (%)")
    ax.set_ylabel("deviator stress q (kPa)")
    ax.grid(alpha=0.3)
    return ax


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


def test_plot_png(table: pd.DataFrame, title: str) -> bytes:
    """The two standard panels as PNG bytes (the caller writes them where it wants)."""
    import io

    buffer = io.BytesIO()
    save_test_plot(table, buffer, title)
    return buffer.getvalue()


def save_test_plot(table: pd.DataFrame, path, title: str):
    """The two standard panels in one PNG (``path``: a file name or a binary file object)."""
    plt = pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6, 7), sharex=True)
    plot_stress_strain(table, top)
    plot_volumetric(table, bottom)
    fig.suptitle(title)
    fig.subplots_adjust(**_MARGINS)
    fig.savefig(path, dpi=130, format="png", pil_kwargs={"compress_level": 1})  # fast zlib level: 3x faster encode
    plt.close(fig)
    return path
