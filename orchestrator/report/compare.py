"""Compare runs with each other and with measured lab data: ``ctt compare RUN_DIR... --out DIR``.

What goes into ``DIR``:
- ``report.html``: the figures, the metrics table, the misfit table, the spec differences and
  the engine versions (rendered from ``templates/report/compare.html.j2``);
- ``q_eps_a.png``, ``eps_v_eps_a.png``, ``sigma_r_eps_a.png``, ``porosity_eps_a.png``: the
  overlaid shear-stage curves of every run (and of every measured file that has the quantity);
- ``metrics.csv``: one row per (metric, run), SI units, with the reference value (the first
  run's) and the absolute and relative differences from it;
- ``misfit.csv``: one row per (run, measured file), see :func:`misfit`;
- ``report.json``: all of the above as machine-readable data (NaN is written as null).

Conventions: SI units, compression positive (contraction εv > 0), strains from the start of
shear, shear-stage rows only. The metrics are those of :func:`orchestrator.analysis.curves.summarize`,
recomputed from each run's ``results.csv`` so that the report, the curves and the table always
agree (a ``summary.json`` that disagrees is reported as a warning). A run is labelled by its
directory name and its engine (``status.json`` ``engine``), e.g. ``smoke-92703d4f (liggghts)``.

Differences are ``run - reference`` and, relative, ``(run - reference) / |reference|`` (no
relative difference when the reference is zero). Misfit errors are ``run - measured``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Optional, Sequence

import numpy as np
import pandas as pd

from orchestrator.analysis import curves as analysis
from orchestrator.analysis.units import METRIC_UNITS
from orchestrator.core.errors import ParseError, SpecError
from orchestrator.core.jsondata import json_safe
from orchestrator.analysis.measured import MeasuredData, read_measured
from orchestrator.run.rundir import RESULTS, SUMMARY, RunDir

TEMPLATE = "report/compare.html.j2"

# summary key -> (description, display unit, display scale); the SI units: orchestrator.analysis.units
METRICS: dict[str, tuple[str, str, float]] = {
    "peak_q": ("peak deviator stress q_peak", "kPa", 1e-3),
    "eps_a_at_peak": ("axial strain at peak εa,peak", "%", 100.0),
    "stress_ratio_at_peak": ("stress ratio at peak σ1/σ3", "-", 1.0),
    "friction_angle_peak_deg": ("peak friction angle φ_peak", "°", 1.0),
    "youngs_modulus_initial": ("initial Young's modulus E_i", "MPa", 1e-6),
    "youngs_modulus_e50": ("secant modulus E50", "MPa", 1e-6),
    "poisson_ratio_initial": ("initial Poisson's ratio ν", "-", 1.0),
    "max_contraction_eps_v": ("maximum contraction εv,max", "%", 100.0),
    "eps_a_at_max_contraction": ("εa at maximum contraction", "%", 100.0),
    "max_dilatancy_rate": ("maximum dilatancy rate −dεv/dεa", "-", 1.0),
    "max_dilatancy_angle_deg": ("maximum dilatancy angle ψ_max", "°", 1.0),
    "q_final": ("final deviator stress q_end", "kPa", 1e-3),
    "eps_v_final": ("final volumetric strain εv,end", "%", 100.0),
    "eps_a_final": ("final axial strain εa,end", "%", 100.0),
    "porosity_initial": ("porosity at start of shear n0", "-", 1.0),
    "porosity_final": ("porosity at end of shear n_end", "-", 1.0),
    "sigma_r_mean": ("mean radial stress σr during shear", "kPa", 1e-3),
    "initial_fit_points": ("points in the initial-modulus fit", "count", 1.0),
    "initial_fit_eps_a_max": ("largest εa in the initial-modulus fit", "%", 100.0),
}

MISFIT_COLUMNS = [
    "run", "measured", "n_points", "eps_a_min", "eps_a_max", "rms_q", "rms_q_rel", "rms_eps_v",
    "peak_q_run", "peak_q_measured", "peak_q_error", "peak_q_rel_error",
    "eps_a_at_peak_run", "eps_a_at_peak_measured", "eps_a_at_peak_error",
    "sigma_r_mean_run", "sigma3_mean_measured",
]

METRIC_COLUMNS = ["metric", "unit", "run", "engine", "value", "reference_value", "abs_diff", "rel_diff"]

SIGMA3_TOLERANCE = 0.10  # warn when measured σ3 and the run's mean σr differ by more than this


@dataclass(frozen=True)
class RunData:
    """One run directory, read for comparison (shear rows only in ``shear``)."""

    path: Path
    label: str
    engine: str
    status: dict[str, Any]
    spec: dict[str, Any]
    shear: pd.DataFrame
    summary: dict[str, Any]
    warnings: tuple[str, ...] = ()


# --------------------------------------------------------------------------- reading runs


#: the columns of results.csv a comparison uses
COLUMNS = ("eps_a", "q", "eps_v", "sigma_r", "porosity", "stage")


def _read_run(path: Path) -> RunData:
    """One run directory for comparison; its metrics recomputed from results.csv."""
    run = RunDir(Path(path))
    path = run.path
    if not path.is_dir():
        raise SpecError([f"{path}: (run directory): no such directory; allowed: a run directory made by ctt run"])
    if not (path / RESULTS).is_file():
        raise SpecError([f"{path}: (run directory): no {RESULTS}; allowed: a run directory made by ctt run "
                         f"(re-parse with: ctt summarize {path})"])
    table = run.results(COLUMNS)
    shear = analysis.shear_rows(table)
    if shear.empty:
        raise ParseError(f"{path / RESULTS}: no shear-stage rows (the run stopped before shear?)")
    status = run.read_status()
    spec = _optional(run.spec_data) or {}
    engine = str(status.get("engine") or spec.get("engine") or "unknown")
    summary = analysis.summarize(table)
    warnings = []
    if status.get("state") != "finished":
        warnings.append(f"{path.name}: state is {status.get('state', 'unknown')!r}, not 'finished'"
                        + (f" ({status['reason']})" if status.get("reason") else ""))
    stored = _optional(run.summary)
    if stored is not None:
        stale = [k for k, v in summary.items() if not _close(v, stored.get(k))]
        if stale:
            warnings.append(f"{path.name}: {SUMMARY} differs from {RESULTS} in {', '.join(stale)} "
                            f"(the report uses {RESULTS}; re-run ctt summarize)")
    for line in status.get("warnings") or []:
        warnings.append(f"{path.name}: solver: {line}")
    return RunData(path=path, label=path.name, engine=engine, status=status, spec=spec, shear=shear,
                   summary=summary, warnings=tuple(warnings))


def _optional(read: Callable[[], dict[str, Any]]) -> Optional[dict[str, Any]]:
    """What a RunDir reader gives, or None when its file is missing or damaged (a comparison
    needs only results.csv)."""
    try:
        return read()
    except ParseError:
        return None


def _close(a: Any, b: Any) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if math.isnan(a) and math.isnan(b):
            return True
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-300)
    if isinstance(a, float) and math.isnan(a) and b is None:
        return True
    return a == b


def load_runs(paths: Sequence[str | Path]) -> list[RunData]:
    """Read the run directories and give each a unique label ``<dir name> (<engine>)``."""
    runs = [_read_run(Path(p)) for p in paths]
    plain = [f"{r.path.name} ({r.engine})" for r in runs]
    labels = [f"{r.path.parent.name}/{r.path.name} ({r.engine})" if plain.count(label) > 1 else label
              for r, label in zip(runs, plain)]  # same directory name under different roots
    seen: dict[str, int] = {}
    for i, label in enumerate(labels):
        seen[label] = seen.get(label, 0) + 1
        if seen[label] > 1:
            labels[i] = f"{label} #{seen[label]}"
    return [replace(r, label=label) for r, label in zip(runs, labels)]


def _measured_labels(measured: Sequence[MeasuredData]) -> list[str]:
    labels = [m.label for m in measured]
    return [label if labels.count(label) == 1 else f"{label} #{i + 1}" for i, label in enumerate(labels)]


# --------------------------------------------------------------------------- numbers


def relative_difference(value: float, reference: float) -> float:
    """(value - reference) / |reference|; NaN when the reference is zero or not finite."""
    if not (math.isfinite(reference) and math.isfinite(value)) or reference == 0:
        return float("nan")
    return (value - reference) / abs(reference)


def metric_rows(runs: Sequence[RunData]) -> list[dict[str, Any]]:
    """One row per (metric, run): value, the first run's value, and the differences from it."""
    reference = runs[0].summary
    keys = list(METRICS) + [k for r in runs for k in r.summary if k not in METRICS]
    keys = list(dict.fromkeys(k for k in keys if any(k in r.summary for r in runs)))
    keys = [k for k in keys if not any(isinstance(r.summary.get(k), bool) for r in runs)]  # flags are not metrics
    rows = []
    for key in keys:
        ref = _as_float(reference.get(key))
        for run in runs:
            value = _as_float(run.summary.get(key))
            rows.append({
                "metric": key, "unit": METRIC_UNITS.get(key, ""), "run": run.label,
                "engine": run.engine,
                "value": value, "reference_value": ref, "abs_diff": value - ref,
                "rel_diff": relative_difference(value, ref),
            })
    return rows


def _as_float(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return float("nan")
    return float(value)


def _flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(data, dict):
        out: dict[str, Any] = {}
        for key, value in data.items():
            out.update(_flatten(value, f"{prefix}.{key}" if prefix else str(key)))
        return out or {prefix: {}}
    if isinstance(data, list) and data and any(isinstance(v, (dict, list)) for v in data):
        out = {}
        for i, value in enumerate(data):
            out.update(_flatten(value, f"{prefix}[{i}]"))
        return out
    return {prefix: data}


_ABSENT = object()


def spec_differences(runs: Sequence[RunData]) -> list[dict[str, Any]]:
    """The flattened spec keys (``contact.friction``, ``particles.psd[0].diameter``) that differ."""
    flat = [_flatten(r.spec) for r in runs]
    keys = list(dict.fromkeys(k for f in flat for k in f))
    rows = []
    for key in keys:
        values = [f.get(key, _ABSENT) for f in flat]
        if any(v != values[0] for v in values[1:]):
            rows.append({"key": key, "values": [None if v is _ABSENT else v for v in values],
                         "present": [v is not _ABSENT for v in values]})
    return rows


def misfit(run: RunData, measured: MeasuredData, measured_label: Optional[str] = None) -> dict[str, Any]:
    """The misfit of one run against one measured test.

    The run's shear curve is interpolated linearly (``np.interp``) at the measured strain
    points inside the common strain range [max of the two starts, min of the two ends]:
    ``rms_q`` = sqrt(mean((q_run - q_meas)²)) in Pa, ``rms_q_rel`` = rms_q / measured peak q,
    ``rms_eps_v`` likewise for εv (NaN when εv was not measured). Peak errors compare the two
    whole curves: ``peak_q_error`` = peak q_run - peak q_meas (and relative to peak q_meas),
    ``eps_a_at_peak_error`` = εa at the run's peak - εa at the measured peak.
    """
    eps_run = run.shear["eps_a"].to_numpy(dtype=float)
    steps = np.diff(eps_run)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise ParseError(f"{run.path / RESULTS}: shear eps_a does not increase at step "
                         f"{run.shear['step'].iloc[i] if 'step' in run.shear else i}; cannot interpolate")
    lo = max(float(eps_run[0]), float(measured.eps_a[0]))
    hi = min(float(eps_run[-1]), float(measured.eps_a[-1]))
    inside = (measured.eps_a >= lo) & (measured.eps_a <= hi)
    points = measured.eps_a[inside]
    nan = float("nan")
    rms_q = rms_v = nan
    if len(points):
        q_run = np.interp(points, eps_run, run.shear["q"].to_numpy(dtype=float))
        rms_q = float(np.sqrt(np.mean((q_run - measured.q[inside]) ** 2)))
        if measured.eps_v is not None:
            v_run = np.interp(points, eps_run, run.shear["eps_v"].to_numpy(dtype=float))
            rms_v = float(np.sqrt(np.mean((v_run - measured.eps_v[inside]) ** 2)))
    q_all = run.shear["q"].to_numpy(dtype=float)
    i_peak = int(np.argmax(q_all))
    peak_run, peak_meas = float(q_all[i_peak]), measured.peak_q
    eps_peak_run, eps_peak_meas = float(eps_run[i_peak]), measured.eps_a_at_peak
    return {
        "run": run.label,
        "measured": measured_label or measured.label,
        "n_points": int(len(points)),
        "eps_a_min": lo if len(points) else nan,
        "eps_a_max": hi if len(points) else nan,
        "rms_q": rms_q,
        "rms_q_rel": rms_q / abs(peak_meas) if peak_meas != 0 else nan,
        "rms_eps_v": rms_v,
        "peak_q_run": peak_run,
        "peak_q_measured": peak_meas,
        "peak_q_error": peak_run - peak_meas,
        "peak_q_rel_error": relative_difference(peak_run, peak_meas),
        "eps_a_at_peak_run": eps_peak_run,
        "eps_a_at_peak_measured": eps_peak_meas,
        "eps_a_at_peak_error": eps_peak_run - eps_peak_meas,
        "sigma_r_mean_run": float(run.shear["sigma_r"].mean()),
        "sigma3_mean_measured": float(np.mean(measured.sigma3)) if measured.sigma3 is not None else nan,
    }


def _misfit_warnings(row: dict[str, Any]) -> list[str]:
    out = []
    if row["n_points"] == 0:
        out.append(f"{row['run']} vs {row['measured']}: no measured point in the common strain range; "
                   f"no RMS errors")
    s3, sr = row["sigma3_mean_measured"], row["sigma_r_mean_run"]
    if math.isfinite(s3) and s3 > 0 and abs(sr - s3) > SIGMA3_TOLERANCE * s3:
        out.append(f"{row['run']} vs {row['measured']}: cell pressure differs: measured σ3 = {s3 / 1e3:.4g} kPa, "
                   f"run mean σr = {sr / 1e3:.4g} kPa")
    return out


# --------------------------------------------------------------------------- figures

FIGURES = [
    # file, column, y label, scale, measured attribute, caption
    ("q_eps_a.png", "q", "deviator stress q (kPa)", 1e-3, "q", "Deviator stress q against axial strain"),
    ("eps_v_eps_a.png", "eps_v", "volumetric strain εv (%, contraction +)", 100.0, "eps_v",
     "Volumetric strain against axial strain (compression positive)"),
    ("sigma_r_eps_a.png", "sigma_r", "radial stress σr (kPa)", 1e-3, "sigma3",
     "Radial (cell) stress against axial strain"),
    ("porosity_eps_a.png", "porosity", "porosity n (-)", 1.0, None, "Porosity against axial strain"),
]


def _draw_figures(runs: Sequence[RunData], measured: Sequence[MeasuredData], labels: Sequence[str],
                  out: Path) -> list[dict[str, str]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    markers = "osd^v<>P*X"
    figures = []
    for name, column, ylabel, scale, attr, caption in FIGURES:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for run in runs:
            ax.plot(100 * run.shear["eps_a"], scale * run.shear[column], lw=1.4, label=run.label)
        for i, (m, label) in enumerate(zip(measured, labels)):
            values = getattr(m, attr) if attr else None
            if values is not None:
                ax.plot(100 * m.eps_a, scale * values, ls="none", marker=markers[i % len(markers)], ms=4,
                        mfc="none", color=f"{0.1 + 0.5 * (i % 3) / 2:.2f}", label=f"{label} (measured)")
        if column == "eps_v":
            ax.axhline(0, color="0.6", lw=0.8)
        ax.set_xlabel("axial strain εa (%)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        plt.close(fig)
        figures.append({"file": name, "caption": caption})
    return figures


# --------------------------------------------------------------------------- output


def _fmt(value: Any, scale: float = 1.0, digits: int = 4, sign: bool = False) -> str:
    if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return "—" if value is None else str(value)
    if not math.isfinite(value):
        return "—"
    if isinstance(value, int):
        return f"{value:+d}" if sign else str(value)
    return f"{value * scale:{'+' if sign else ''}.{digits}g}"


def _fmt_rel(value: float) -> str:
    return "—" if not math.isfinite(value) else f"{100 * value:+.1f} %"


def _fmt_spec(value: Any, present: bool) -> str:
    if not present:
        return "(absent)"
    if isinstance(value, (dict, list)):
        return json.dumps(value)
    return "null" if value is None else str(value)


def _html_context(report: dict[str, Any], runs: Sequence[RunData]) -> dict[str, Any]:
    by_key: dict[str, dict[str, dict[str, Any]]] = {}
    for row in report["metrics"]:
        by_key.setdefault(row["metric"], {})[row["run"]] = row
    metric_table = []
    for key, per_run in by_key.items():
        description, shown_unit, scale = METRICS.get(key, (key, "", 1.0))
        cells = [_fmt(per_run[r.label]["value"], scale) for r in runs]
        diffs = []
        for r in runs[1:]:
            row = per_run[r.label]
            diffs += [_fmt(row["abs_diff"], scale, sign=True), _fmt_rel(row["rel_diff"])]
        metric_table.append({"key": key, "description": description, "unit": shown_unit,
                             "values": cells, "diffs": diffs})
    misfit_table = [{
        "run": m["run"], "measured": m["measured"], "n_points": str(m["n_points"]),
        "range": ("—" if m["n_points"] == 0 else f"{100 * m['eps_a_min']:.3g} – {100 * m['eps_a_max']:.3g}"),
        "rms_q": _fmt(m["rms_q"], 1e-3), "rms_q_rel": _fmt_rel(m["rms_q_rel"]).lstrip("+"),
        "rms_eps_v": _fmt(m["rms_eps_v"], 100.0),
        "peak_q_run": _fmt(m["peak_q_run"], 1e-3), "peak_q_measured": _fmt(m["peak_q_measured"], 1e-3),
        "peak_q_error": _fmt(m["peak_q_error"], 1e-3, sign=True), "peak_q_rel_error": _fmt_rel(m["peak_q_rel_error"]),
        "eps_a_at_peak_run": _fmt(m["eps_a_at_peak_run"], 100.0),
        "eps_a_at_peak_measured": _fmt(m["eps_a_at_peak_measured"], 100.0),
        "eps_a_at_peak_error": _fmt(m["eps_a_at_peak_error"], 100.0, sign=True),
    } for m in report["misfit"]]
    spec_table = [{"key": d["key"], "values": [_fmt_spec(v, p) for v, p in zip(d["values"], d["present"])]}
                  for d in report["spec_differences"]]
    engines = [{
        "label": r["label"], "engine": r["engine"], "solver_version": str(r["solver_version"] or "—"),
        "state": str(r["state"] or "—"), "spec_hash": str(r["spec_hash"] or "—"), "np": _fmt(r["np"]),
        "solver_seconds": _fmt(r["solver_seconds"], 1.0, 3), "path": r["path"], "n_shear_rows": str(r["n_shear_rows"]),
    } for r in report["runs"]]
    measured = [{"label": m["label"], "path": m["path"], "n_points": str(m["n_points"]),
                 "columns": ", ".join(f"{c} [{u}]" for c, u in m["units"].items())} for m in report["measured"]]
    return {
        "title": "ctt compare: " + ", ".join(r.label for r in runs),
        "created": report["created"],
        "reference": report["reference"],
        "labels": [r.label for r in runs],
        "others": [r.label for r in runs[1:]],
        "figures": report["figures"],
        "metrics": metric_table,
        "misfit": misfit_table,
        "spec_differences": spec_table,
        "engines": engines,
        "measured": measured,
        "warnings": report["warnings"],
    }


def build_report(run_dirs: Sequence[str | Path], measured_files: Iterable[str | Path] = (),
                 out_dir: str | Path = "compare") -> dict[str, Any]:
    """Read the runs (the first is the reference) and the measured files, write ``out_dir``.

    Returns the content of ``report.json`` (with NaN as in Python, not null).
    """
    from orchestrator.core.templating import render_template

    if not run_dirs:
        raise SpecError(["ctt compare: no run directory given; allowed: one or more run directories"])
    measured = [read_measured(p) for p in measured_files]  # bad input fails before anything is written
    runs = load_runs(run_dirs)
    measured_labels = _measured_labels(measured)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    metrics = metric_rows(runs)
    misfits = [misfit(r, m, label) for r in runs for m, label in zip(measured, measured_labels)]
    warnings = [w for r in runs for w in r.warnings] + [w for row in misfits for w in _misfit_warnings(row)]
    engines = {r.engine for r in runs}
    figures = _draw_figures(runs, measured, measured_labels, out)
    report = {
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "reference": runs[0].label,
        "conventions": "SI units (Pa, strain as a fraction), compression positive, shear stage only; "
                       "differences are run - reference, misfit errors are run - measured",
        "runs": [{
            "label": r.label, "path": str(r.path), "engine": r.engine,
            "solver_version": r.status.get("solver_version"), "state": r.status.get("state"),
            "spec_hash": r.status.get("spec_hash"), "np": r.status.get("np"),
            "solver_seconds": r.status.get("solver_seconds"), "n_shear_rows": int(len(r.shear)),
            "summary": r.summary,
        } for r in runs],
        "engines": sorted(engines),
        "measured": [{
            "label": label, "path": str(m.path), "n_points": int(len(m.eps_a)), "units": m.units,
            "peak_q": m.peak_q, "eps_a_at_peak": m.eps_a_at_peak,
        } for m, label in zip(measured, measured_labels)],
        "metrics": metrics,
        "misfit": misfits,
        "spec_differences": spec_differences(runs),
        "figures": figures,
        "warnings": warnings,
    }
    pd.DataFrame(metrics, columns=METRIC_COLUMNS).to_csv(out / "metrics.csv", index=False)
    pd.DataFrame(misfits, columns=MISFIT_COLUMNS).to_csv(out / "misfit.csv", index=False)
    (out / "report.json").write_text(json.dumps(json_safe(report), indent=2, ensure_ascii=False) + "\n")
    html = render_template(TEMPLATE, **_html_context(report, runs))
    (out / "report.html").write_text(html, encoding="utf-8")
    return report
