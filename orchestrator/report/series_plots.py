"""Figures of a test series: Mohr circles with the fitted envelope, q–εa and εv–εa of every
member, p–q stress paths.

Members are given as (label, σ3 nominal [Pa], table) with the canonical table columns. Every
member keeps one colour in all figures, chosen by its confining pressure (members at the same
σ3 share the colour and differ in line style). Stresses are drawn in kPa, strains in %,
compression positive. Each figure is saved as PNG (200 dpi) and PDF; sizes and fonts are set
for a single print column (about 16 cm wide). The Mohr figure follows seed 000 Fig. 10 and
seed 001 Fig. 6: one circle per member through (σ3, 0) and (σ1, 0), and the straight envelope
τ = c + σ tan φ touching them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from orchestrator.analysis.curves import shear_rows  # noqa: E402
from orchestrator.analysis.mohr import MohrCoulombFit, SeriesStrength, StressState, fit_series  # noqa: E402

Member = tuple[str, float, pd.DataFrame]

KPA = 1e-3
STYLE = {
    "font.size": 9,
    "axes.labelsize": 9,
    "axes.titlesize": 10,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "lines.linewidth": 1.4,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "savefig.bbox": "tight",
}
LINESTYLES = ["-", "--", ":", "-."]
EPS_LABEL = "axial strain εa (%)"


# --------------------------------------------------------------------------- colours


def pressure_colours(sigma3: Sequence[float]) -> dict[float, tuple]:
    """One colour per distinct confining pressure, ordered by pressure (viridis, from dark to
    green, legible on white; a single pressure gets the first colour)."""
    levels = sorted({float(s) for s in sigma3})
    cmap = plt.get_cmap("viridis")
    if len(levels) == 1:
        return {levels[0]: cmap(0.15)}
    return {s: cmap(0.05 + 0.7 * i / (len(levels) - 1)) for i, s in enumerate(levels)}


def _styles(members: Sequence[Member]) -> list[dict]:
    """Colour by σ3, line style by the repeat number within one σ3."""
    colours = pressure_colours([m[1] for m in members])
    seen: dict[float, int] = {}
    out = []
    for label, s3, _ in members:
        k = seen.get(float(s3), 0)
        seen[float(s3)] = k + 1
        out.append({"color": colours[float(s3)], "linestyle": LINESTYLES[k % len(LINESTYLES)],
                    "label": f"{label} (σ3 = {float(s3) * KPA:g} kPa)"})
    return out


# --------------------------------------------------------------------------- panels


def plot_mohr_circles(members: Sequence[Member], fit: MohrCoulombFit,
                      states: Optional[Sequence[StressState]] = None, ax: Optional[plt.Axes] = None,
                      title: str = "Mohr circles at peak") -> plt.Axes:
    """Mohr circles of the members' failure states with the fitted envelope and the points of
    tangency. `states` default to the circles of the fit itself (its σ1, σ3)."""
    ax = ax or plt.gca()
    styles = _styles(members)
    if states is None:
        pairs = list(zip(fit.sigma1, fit.sigma3))
    else:
        pairs = [(st.sigma1, st.sigma3) for st in states]
    angle = np.linspace(0, np.pi, 181)
    for (s1, s3), style in zip(pairs, styles):
        s, t = 0.5 * (s1 + s3), 0.5 * (s1 - s3)
        ax.plot((s + t * np.cos(angle)) * KPA, t * np.sin(angle) * KPA, color=style["color"],
                linestyle=style["linestyle"], label=style["label"])
    s1_max = max(p[0] for p in pairs)
    sigma = np.linspace(0.0, 3 * s1_max, 50)  # clipped by the axis limits
    ax.plot(sigma * KPA, fit.shear_strength(sigma) * KPA, color="0.15", linewidth=1.6,
            label="envelope τ = c + σ tan φ")
    ts, tt = fit.tangent_points()
    ax.plot(ts * KPA, tt * KPA, "o", color="0.15", markersize=3.5, label="tangent points")
    ax.set_xlim(0, 1.05 * s1_max * KPA)
    ax.set_ylim(0, 1.2 * max(0.5 * (p[0] - p[1]) for p in pairs) * KPA)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("normal stress σ (kPa)")
    ax.set_ylabel("shear stress τ (kPa)")
    ax.set_title(f"{title}\n{_fit_text(fit)}" if title else _fit_text(fit))
    ax.legend(loc="upper left", framealpha=1.0)
    return ax


def _fit_text(fit: MohrCoulombFit) -> str:
    if fit.cohesion_fixed:
        c = "c = 0 (fixed)"
    else:
        c = f"c = {fit.cohesion * KPA:.2f}" + (f" ± {fit.cohesion_se * KPA:.2f}" if fit.cohesion_se is not None else "") + " kPa"
    phi = f"φ = {fit.friction_angle_deg:.2f}" + (
        f" ± {fit.friction_angle_se_deg:.2f}" if fit.friction_angle_se_deg is not None else "") + "°"
    return f"{c}\n{phi}, n = {fit.n}"


def plot_deviator_series(members: Sequence[Member], ax: Optional[plt.Axes] = None) -> plt.Axes:
    """q (kPa) against εa (%) for each member (shear stage)."""
    ax = ax or plt.gca()
    for (_, _, table), style in zip(members, _styles(members)):
        shear = shear_rows(table)
        ax.plot(100 * shear["eps_a"], shear["q"] * KPA, **style)
    ax.set_xlabel(EPS_LABEL)
    ax.set_ylabel("deviator stress q = σ1 − σ3 (kPa)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(loc="best")
    return ax


def plot_volumetric_series(members: Sequence[Member], ax: Optional[plt.Axes] = None) -> plt.Axes:
    """εv (%, compression +) against εa (%) for each member (shear stage)."""
    ax = ax or plt.gca()
    for (_, _, table), style in zip(members, _styles(members)):
        shear = shear_rows(table)
        ax.plot(100 * shear["eps_a"], 100 * shear["eps_v"], **style)
    ax.axhline(0, color="0.5", linewidth=0.8)
    ax.set_xlabel(EPS_LABEL)
    ax.set_ylabel("volumetric strain εv (%, contraction +)")
    ax.set_xlim(left=0)
    ax.legend(loc="lower left")
    return ax


def plot_stress_paths(members: Sequence[Member], fit: Optional[MohrCoulombFit] = None,
                      ax: Optional[plt.Axes] = None) -> plt.Axes:
    """q against p (kPa) for each member (shear stage), with the peak states marked and, given
    a fit, the Mohr–Coulomb line for triaxial compression q = M p + q0."""
    ax = ax or plt.gca()
    p_max = 0.0
    for (_, _, table), style in zip(members, _styles(members)):
        shear = shear_rows(table)
        ax.plot(shear["p"] * KPA, shear["q"] * KPA, **style)
        i = int(np.argmax(shear["q"].to_numpy()))
        ax.plot(shear["p"].iloc[i] * KPA, shear["q"].iloc[i] * KPA, "o", color=style["color"], markersize=4)
        p_max = max(p_max, float(shear["p"].max()))
    if fit is not None:
        m, q0 = fit.critical_state_line()
        p = np.linspace(0, 1.05 * p_max, 50)
        ax.plot(p * KPA, (m * p + q0) * KPA, color="0.15", linewidth=1.6,
                label=f"peak Mohr–Coulomb line, M = {m:.3f}")
    ax.set_xlabel("mean stress p = (σ1 + 2σ3)/3 (kPa)")
    ax.set_ylabel("deviator stress q (kPa)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper left")
    return ax


# --------------------------------------------------------------------------- files


def save_figure(fig: plt.Figure, stem: Path) -> list[Path]:
    """Write `stem`.png (200 dpi) and `stem`.pdf, close the figure, return both paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_suffix(".png"), stem.with_suffix(".pdf")]
    fig.savefig(paths[0], dpi=200)
    fig.savefig(paths[1])
    plt.close(fig)
    return paths


def save_series_figures(members: Sequence[Member], out_dir: Path,
                        strength: Optional[SeriesStrength] = None, prefix: str = "series") -> dict[str, list[Path]]:
    """All series figures in `out_dir` (PNG and PDF each); returns {figure name: [png, pdf]}.

    - `<prefix>_mohr`: peak circles and envelope, next to the residual (end-of-shear) ones;
    - `<prefix>_curves`: q–εa above εv–εa;
    - `<prefix>_stress_paths`: p–q paths with the peak Mohr–Coulomb line.
    `strength` defaults to :func:`orchestrator.analysis.mohr.fit_series` of the members.
    """
    if not members:
        raise ValueError("no members to plot")
    strength = strength or fit_series(members)
    out_dir = Path(out_dir)
    written: dict[str, list[Path]] = {}
    with plt.rc_context(STYLE):
        fig, (left, right) = plt.subplots(1, 2, figsize=(6.3, 3.4), layout="constrained")
        plot_mohr_circles(members, strength.peak, strength.peak_states, left, "peak")
        plot_mohr_circles(members, strength.residual, strength.residual_states, right, "end of shear (residual)")
        for ax in (left, right):  # the same scale in both panels
            ax.set_xlim(0, max(left.get_xlim()[1], right.get_xlim()[1]))
            ax.set_ylim(0, max(left.get_ylim()[1], right.get_ylim()[1]))
        ratio = left.get_ylim()[1] / left.get_xlim()[1]
        fig.set_size_inches(6.3, 2.9 * ratio + 1.7)  # equal aspect: height follows the data
        _shared_legend(fig, left, right)
        written["mohr"] = save_figure(fig, out_dir / f"{prefix}_mohr")

        fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.3, 6.0), sharex=True)
        plot_deviator_series(members, top)
        plot_volumetric_series(members, bottom)
        bottom.get_legend().remove()
        top.set_xlabel("")
        fig.tight_layout()
        written["curves"] = save_figure(fig, out_dir / f"{prefix}_curves")

        fig, ax = plt.subplots(figsize=(6.3, 4.2))
        plot_stress_paths(members, strength.peak, ax)
        fig.tight_layout()
        written["stress_paths"] = save_figure(fig, out_dir / f"{prefix}_stress_paths")
    return written


def _shared_legend(fig: plt.Figure, left: plt.Axes, right: plt.Axes) -> None:
    """One legend below both panels (members, envelope, tangent points)."""
    handles, labels = left.get_legend_handles_labels()
    for ax in (left, right):
        ax.get_legend().remove()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(3, len(labels)), frameon=False)
