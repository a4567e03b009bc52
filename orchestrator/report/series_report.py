"""``ctt report RUN_OR_SERIES_DIR --out DIR``: the material parameters an engineer reports.

For a series directory (made by ``ctt series``) every finished member is analysed; a single run
directory is a one-member series. What goes into ``DIR``:

- ``report.html``: parameter tables (Mohr–Coulomb c and φ at peak and at the end of shear with
  their standard errors, φ per member, E_i, ν, E50, dilatancy, unload–reload moduli), the
  grain-scale table (coordination, seed 001 Table 4 maximum contact forces, Monte Carlo
  porosity against the Auvinet–Bouvard spread, the seed 002 Eq. 11 fabric–stress slope), the
  figures, the specs, engine versions and timings;
- the figures as PNG and PDF: ``series_mohr``, ``series_curves``, ``series_stress_paths``
  (:mod:`orchestrator.report.series_plots`), ``fabric`` (fabric ratio against σ_d, seed 002 Fig./Eq. 11)
  and ``porosity`` (table and Monte Carlo porosity against εa);
- ``report.json``: every number above (SI units, NaN as null).

Definitions are those of :mod:`orchestrator.analysis.mohr`, :mod:`orchestrator.analysis.elastic` and
:mod:`orchestrator.analysis.grains`; compression positive.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from orchestrator.core.errors import CttError
from orchestrator.core.jsondata import json_safe
from orchestrator.core.templating import render_template
from orchestrator.run.rundir import RESULTS, STATUS, RunDir

TEMPLATE = "report/report.html.j2"
#: Monte Carlo points per snapshot (seed 000 uses 10^7).
MC_POINTS = 10**7


@dataclass(frozen=True)
class ReportMember:
    """One analysed member: its label, nominal σ3, table and run directory."""

    label: str
    sigma3: float
    table: pd.DataFrame
    run_dir: Path
    status: dict[str, Any]
    spec: dict[str, Any]


def collect_members(path: Path) -> tuple[str, list[ReportMember], list[dict[str, Any]]]:
    """(title, finished members, failed members) of a series or run directory."""
    path = Path(path)
    record_path = path / "series.json"
    if record_path.exists():
        record = json.loads(record_path.read_text())
        entries = [(m, Path(m["run_dir"])) for m in record["members"] if m.get("run_dir")]
        failed = [m for m in record["members"] if m.get("state") != "finished"]
        title = f"series {record['name']}"
    elif RunDir(path).status_path.exists():
        entries, failed, title = [({"member": 1, "state": "finished"}, path)], [], f"run {path.name}"
    else:
        raise CttError(f"{path}: neither a series directory (series.json) nor a run directory ({STATUS})")
    members = []
    for entry, run_dir in entries:
        run = RunDir(run_dir)
        if entry.get("state") != "finished" or not (run.path / RESULTS).exists():
            continue
        spec = run.spec_data()
        members.append(ReportMember(run.path.name, float(spec["stages"]["isotropic"]["sigma3"]), run.results(),
                                    run.path, run.read_status(), spec))
    if not members:
        raise CttError(f"{path}: no finished member to report on")
    members.sort(key=lambda m: m.sigma3)
    return title, members, failed


def _grain_figures(members: list[ReportMember], grains: dict[str, dict[str, Any]], out: Path) -> dict[str, list[Path]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from orchestrator.report.series_plots import STYLE, pressure_colours, save_figure

    colours = pressure_colours([m.sigma3 for m in members])
    written = {}
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.3, 3.6))
        for m in members:
            snaps = pd.DataFrame(grains[m.label]["snapshots"])
            snaps = snaps.dropna(subset=["fabric_ratio"])
            ax.plot(snaps["sigma_d"], snaps["fabric_ratio"], "o-", color=colours[m.sigma3],
                    label=f"σ3 = {m.sigma3 / 1e3:g} kPa")
        xs = ax.get_xlim()
        ax.plot(xs, [1.35 * x for x in xs], "k--", lw=0.8, label="seed 002 Eq. 11: 1.35 σ_d")
        ax.set_xlabel("normalized deviatoric stress σ_d = (σ1 − σ3)/σ3 (–)")
        ax.set_ylabel("strong-contact fabric ratio H_d (–)")
        ax.legend()
        fig.tight_layout()
        written["fabric"] = save_figure(fig, out / "fabric")

        fig, ax = plt.subplots(figsize=(6.3, 3.6))
        for m in members:
            shear = m.table[m.table["stage"] == "shear"]
            ax.plot(100 * shear["eps_a"], shear["porosity"], color=colours[m.sigma3],
                    label=f"σ3 = {m.sigma3 / 1e3:g} kPa, whole sample")
            snaps = pd.DataFrame(grains[m.label]["snapshots"]).dropna(subset=["mc_porosity"])
            ax.errorbar(100 * snaps["eps_a"], snaps["mc_porosity"], yerr=snaps["mc_std_auvinet_bouvard"],
                        fmt="s", ms=3, capsize=2, color=colours[m.sigma3], alpha=0.8,
                        label=f"σ3 = {m.sigma3 / 1e3:g} kPa, central cube (Monte Carlo ± Auvinet–Bouvard)")
        ax.set_xlabel("axial strain εa (%)")
        ax.set_ylabel("porosity n (–)")
        ax.legend(fontsize=7, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.18))
        fig.set_size_inches(6.3, 4.6)
        fig.tight_layout()
        written["porosity"] = save_figure(fig, out / "porosity")
    return written


def build_report(path: Path, out_dir: Path, mc_points: int = MC_POINTS) -> dict[str, Any]:
    """Analyse the members of ``path`` and write the report into ``out_dir``; return report.json's data."""
    from orchestrator.analysis.elastic import elastic_parameters
    from orchestrator.analysis.grains import grain_analysis
    from orchestrator.analysis.mohr import fit_series
    from orchestrator.report.series_plots import save_series_figures

    start = time.perf_counter()
    title, members, failed = collect_members(path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    triples = [(m.label, m.sigma3, m.table) for m in members]
    strength = fit_series(triples)
    elastic = {m.label: elastic_parameters(m.table).to_dict() for m in members}
    grains = {m.label: grain_analysis(m.run_dir, n_points=mc_points) for m in members}
    figures = save_series_figures(triples, out, strength)
    figures.update(_grain_figures(members, grains, out))
    report = {
        "title": title, "source": str(path), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "conventions": "SI units (Pa), compression positive, strains from the start of shear",
        "strength": strength.to_dict(),
        "members": [{
            "label": m.label, "sigma3": m.sigma3, "run_dir": str(m.run_dir), "engine": m.status.get("engine"),
            "solver_version": m.status.get("solver_version"), "solver_seconds": m.status.get("solver_seconds"),
            "elastic": elastic[m.label],
            "grains": {k: v for k, v in grains[m.label].items() if k != "snapshots"},
            "grain_snapshots": grains[m.label]["snapshots"],
        } for m in members],
        "failed_members": failed,
        "figures": {name: [p.name for p in paths] for name, paths in figures.items()},
        "mc_points": mc_points,
    }
    report["analysis_seconds"] = time.perf_counter() - start
    report = json_safe(report)
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    specs = {m.label: yaml.safe_dump(m.spec, sort_keys=False) for m in members}
    html = render_template(TEMPLATE, report=report, specs=specs, fmt=_fmt)
    (out / "report.html").write_text(html)
    return report


def _fmt(value: Any, scale: float = 1.0, digits: int = 3) -> str:
    """A number for the HTML tables ('–' when missing)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, (int, float)):
        return f"{value * scale:.{digits}g}"
    return str(value)


def cli_summary(report: dict[str, Any]) -> list[str]:
    """A few lines for the terminal."""
    lines = []
    for key, name in (("peak", "peak"), ("residual", "end of shear")):
        fit = report["strength"][key]
        c, phi = fit.get("cohesion"), fit.get("friction_angle_deg")
        c_se, phi_se = fit.get("cohesion_se"), fit.get("friction_angle_se_deg")
        se = f" (± {_fmt(c_se, 1e-3)} kPa, ± {_fmt(phi_se)}°)" if c_se is not None else ""
        lines.append(f"  Mohr–Coulomb, {name}: c = {_fmt(c, 1e-3)} kPa, φ = {_fmt(phi)}°{se}, "
                     f"{fit.get('n')} members")
    return lines

