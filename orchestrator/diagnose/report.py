"""The files of a diagnosis: report.html with figures, diagnosis.json, CSV tables and the specs.

``OUT/`` holds:
- ``report.html`` (``templates/report/diagnose.html.j2``): the verdict, the gap numbers, the
  measured vs base (as given) vs calibrated base vs extended curves of every test, the feature
  residuals before and after, the fitted values with their standard errors, every candidate
  with its score and why it was accepted or rejected, the noise model, runs and wall time;
- ``curves_<label>.png`` per measured test and ``feature_residuals.png``;
- ``features.csv`` (one row per feature and test; a ``height`` and ``diameter`` column when a
  file states its geometry), ``candidates.csv``, ``diagnosis.json``;
- ``calibrated.yaml`` (the base spec with its calibrated parameters) and, when an effect is
  named, ``extended.yaml`` (that spec with the effect). A transform effect is not a spec key:
  it is stated in the YAML's header comment and in ``diagnosis.json`` (``postprocess``).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from orchestrator.core.jsondata import json_safe
from orchestrator.spec.loading import parse_spec
from orchestrator.diagnose.effects import LIBRARY, effect_dict
from orchestrator.diagnose.features import FEATURES
from orchestrator.diagnose.gaps import rms_gap
from orchestrator.diagnose.observation import Curve, mean_curve
from orchestrator.diagnose.parameters import Parameter
from orchestrator.diagnose.runs import apply_theta
from orchestrator.diagnose.workflow import Diagnosis

TEMPLATE = "report/diagnose.html.j2"
STAGES = {"start": "base as given", "base": "calibrated base", "final": "extended"}


def _fmt(value: Any, scale: float = 1.0, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value * scale:.{digits}g}"


def feature_rows(d: Diagnosis) -> list[dict[str, Any]]:
    """Feature residuals per test: measured, σ, each model stage, and z = (model − measured)/σ."""
    rows = []
    geometry = any(b.height is not None or b.diameter is not None for b in d.layout.blocks)
    for i, row in enumerate(d.layout.rows):
        if row.kind != "feature":
            continue
        block = d.layout.blocks[row.block]
        out = {"sigma3": block.sigma3, "measured_file": block.label, "feature": row.name,
               "unit": FEATURES[row.name].unit, "measured": float(d.y_meas[i]), "sigma": float(d.noise.sigma[i])}
        if geometry:
            out = {"sigma3": block.sigma3, "height": block.height, "diameter": block.diameter, **out}
        for key, name in (("start", "as_given"), ("base", "calibrated"), ("final", "extended")):
            out[name] = float(d.vectors[key][i])
            out[f"z_{name}"] = float((d.vectors[key][i] - d.y_meas[i]) / d.noise.sigma[i])
        rows.append(out)
    return rows


def candidate_rows(d: Diagnosis) -> list[dict[str, Any]]:
    """One row per library entry: score, fit, decision and reasons (or why it was left out)."""
    rows = []
    for c in d.candidates:
        s, dec = c.score, c.decision
        rows.append({"effect": c.effect.name, "title": c.effect.title, "status": c.status,
                     "reduction": s.reduction if s else None, "identifiability": s.identifiability if s else None,
                     "value": c.value, "stderr": c.stderr, "unit": c.effect.parameter.unit,
                     "chi2": c.fit.chi2 if c.fit else None, "delta_bic": dec.delta_bic if dec else None,
                     "noise_correlation": c.noise_correlation if dec else None,
                     "loo_base": dec.loo_base if dec else None, "loo_extended": dec.loo_extended if dec else None,
                     "similar_to": ", ".join(c.similar_to),
                     "reasons": "; ".join(c.reasons + list(dec.reasons if dec else ()))})
    for name, reason in d.skipped.items():
        rows.append({"effect": name, "title": LIBRARY[name].title, "status": "left out", "reasons": reason})
    return rows


def gap_numbers(d: Diagnosis) -> dict[str, Any]:
    """RMS q and εv per stage and test, χ² per stage, and the shrink of the q gap."""
    out: dict[str, Any] = {"rms_q": {}, "rms_eps_v": {}, "chi2": d.chi2, "n_eff": d.n_eff}
    for key in STAGES:
        out["rms_q"][key] = rms_gap(d.layout, d.vectors[key], d.y_meas, "q")
        out["rms_eps_v"][key] = rms_gap(d.layout, d.vectors[key], d.y_meas, "eps_v")
    q = out["rms_q"]
    out["q_gap_shrink_vs_calibrated"] = 1 - q["final"]["all"] / q["base"]["all"] if q["base"]["all"] > 0 else 0.0
    out["q_gap_shrink_vs_given"] = 1 - q["final"]["all"] / q["start"]["all"] if q["start"]["all"] > 0 else 0.0
    # the part of the q gap that noise alone leaves: a model without bias still misses the measured
    # curve by the RMS of σ (the measured sample's own packing, over its specimens, the model's K-seed mean, the stated
    # uncertainty, the resolution discrepancy of the model's sample size); the excess over it is what a missing
    # effect can explain
    rows = d.layout.mask(kind="q")
    noise_rms = float(np.sqrt(np.mean(d.noise_of_gaps.sigma[rows] ** 2))) if rows.any() else float("nan")
    out["rms_q_noise"] = noise_rms
    out["rms_q_excess"] = {key: float(np.sqrt(max(q[key]["all"] ** 2 - noise_rms**2, 0.0))) for key in STAGES}
    excess = out["rms_q_excess"]
    out["q_excess_shrink_vs_calibrated"] = 1 - excess["final"] / excess["base"] if excess["base"] > 0 else 0.0
    return out


def spec_files(d: Diagnosis, out: Path) -> dict[str, str]:
    """calibrated.yaml and (with a named effect) extended.yaml; both validated specs."""
    files = {}
    effects = {e.name: e for e in LIBRARY.values()}
    params = {n: p for n, p in d.parameters.items() if n in d.theta_base}
    for label, theta in (("calibrated", d.theta_base), ("extended", d.theta_final)):
        if label == "extended" and d.verdict != "effect":
            continue
        data = apply_theta(d.base, theta, params, {k: e for k, e in effects.items() if e.name in d.accepted})
        data["name"] = f"{d.base.name[:50]}-{label}"
        spec = parse_spec(data, f"ctt diagnose {label} spec")
        header = [f"# ctt diagnose: {label} spec ({time.strftime('%Y-%m-%d %H:%M')})"]
        for name, value in theta.items():
            header.append(f"#   {name} = {value:.6g}")
        for name in d.accepted if label == "extended" else []:
            effect = LIBRARY[name]
            if effect.kind == "transform":
                header.append(f"# post-processing (not a spec key): {effect.title}, {effect.parameter.name} = "
                              f"{theta[effect.parameter.name]:.6g} {effect.parameter.unit}; see diagnosis.json")
        path = out / f"{label}.yaml"
        from orchestrator.spec.loading import spec_to_dict

        path.write_text("\n".join(header) + "\n" + yaml.safe_dump(spec_to_dict(spec), sort_keys=False))
        files[label] = str(path)
    return files


def _figures(d: Diagnosis, out: Path) -> list[dict[str, str]]:
    from orchestrator.report.plots import pyplot

    plt = pyplot()
    figures = []
    colors = {"start": "0.6", "base": "tab:blue", "final": "tab:red"}
    for b, (block, data) in enumerate(zip(d.layout.blocks, d.measured)):
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(6, 7), sharex=True)
        top.errorbar(100 * data.eps_a, data.q / 1e3, yerr=None if data.q_err is None else data.q_err / 1e3,
                     fmt="o", ms=3, color="k", label="measured")
        if data.eps_v is not None:
            bottom.errorbar(100 * data.eps_a, 100 * data.eps_v,
                            yerr=None if data.eps_v_err is None else 100 * data.eps_v_err, fmt="o", ms=3, color="k")
        grid = np.linspace(0, float(block.grid[-1]), 200)
        for key, label in STAGES.items():
            if key == "final" and d.verdict != "effect":
                continue
            curves = d.predictions[key].curves[b]
            if not curves:
                continue
            mean = mean_curve(curves, grid)
            if key == "final":  # transform effects are part of the extended model
                mean = _final_transform(d, curves, grid)
            top.plot(100 * grid, mean.q / 1e3, color=colors[key], label=label)
            if mean.eps_v is not None:
                bottom.plot(100 * grid, 100 * mean.eps_v, color=colors[key])
        top.set_ylabel("q (kPa)")
        bottom.set_ylabel("εv (%, compression +)")
        bottom.set_xlabel("εa (%)")
        top.legend(fontsize=8)
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
        fig.suptitle(f"{block.label}: {block.title}")
        name = f"curves_{block.label}.png"
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        figures.append({"file": name, "title": f"{block.title} ({block.label})"})
    rows = feature_rows(d)
    if rows:
        fig, ax = plt.subplots(figsize=(8, 4))
        labels = [f"{r['feature']}\n{r['sigma3'] / 1e3:.0f} kPa"
                  + (f", H {r['height'] * 1e3:.3g} mm" if r.get("height") is not None else "") for r in rows]
        x = np.arange(len(rows))
        ax.bar(x - 0.2, [r["z_calibrated"] for r in rows], 0.4, label="calibrated base", color="tab:blue")
        if d.verdict == "effect":
            ax.bar(x + 0.2, [r["z_extended"] for r in rows], 0.4, label="extended", color="tab:red")
        ax.axhline(0, color="k", lw=0.8)
        for level in (-2, 2):
            ax.axhline(level, color="0.6", lw=0.6, ls="--")
        ax.set_xticks(x, labels, rotation=90, fontsize=6)
        ax.set_ylabel("(model − measured) / σ")
        ax.legend(fontsize=8)
        fig.subplots_adjust(bottom=0.3)
        fig.savefig(out / "feature_residuals.png", dpi=110)
        plt.close(fig)
        figures.append({"file": "feature_residuals.png", "title": "feature residuals in units of their noise"})
    figures += joint_figures(d, out)
    return figures


def _axis_label(p: Parameter) -> str:
    """A parameter's description (or name) with its unit, none for a dimensionless one."""
    text = p.description or p.name
    return text if p.unit == "-" else f"{text} ({p.unit})"


def joint_figures(d: Diagnosis, out: Path) -> list[dict[str, str]]:
    """One figure per correlated pair: Δχ² of the 2-D profile, its 95 % region, the 1-D intervals."""
    if d.intervals is None or not d.intervals.regions:
        return []
    from orchestrator.report.plots import pyplot

    plt = pyplot()
    figures = []
    for region in d.intervals.regions:
        a, b = (d.parameters[n] for n in region.names)
        va = np.array([a.from_x(float(v)) for v in region.grid_a])
        vb = np.array([b.from_x(float(v)) for v in region.grid_b])
        fig, ax = plt.subplots(figsize=(5.5, 4.5))
        if len(va) > 1 and len(vb) > 1:
            shown = np.clip(region.delta, 0, 4 * region.threshold)
            c = ax.contourf(va, vb, shown, levels=12, cmap="viridis_r")
            fig.colorbar(c, ax=ax, label="Δχ² of the profile (others refitted)")
            ax.contour(va, vb, region.delta, levels=[region.threshold], colors="w", linewidths=2)
        ax.plot(a.from_x(region.best[0]), b.from_x(region.best[1]), "r*", ms=12, label="best fit")
        for name, axis in zip(region.names, ("x", "y")):
            iv = d.intervals.intervals[name]
            line = ax.axvline if axis == "x" else ax.axhline
            for end in (iv.low, iv.high):
                line(end, color="w", ls="--", lw=0.8)
        ax.set_xlabel(_axis_label(a))
        ax.set_ylabel(_axis_label(b))
        ax.set_title(f"joint 95 % region (white), ρ = {region.rho:+.2f}", fontsize=9)
        ax.legend(fontsize=8, loc="upper right")
        name = f"joint_{region.names[0]}_{region.names[1]}.png"
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        figures.append({"file": name, "title": f"{region.names[0]} against {region.names[1]}: what the data pin down"})
    return figures


def _final_transform(d: Diagnosis, curves: list[Curve], grid: np.ndarray) -> Curve:
    """The extended model's mean curve (the stored curves already carry any transform)."""
    return mean_curve(curves, grid)


def write_report(d: Diagnosis, out: Path) -> dict[str, Any]:
    """Write every output file of a diagnosis; returns the content of diagnosis.json."""
    from orchestrator.core.templating import render_template

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    features = feature_rows(d)
    candidates = candidate_rows(d)
    gaps = gap_numbers(d)
    specs = spec_files(d, out)
    figures = _figures(d, out)
    pd.DataFrame(features).to_csv(out / "features.csv", index=False)
    pd.DataFrame(candidates).to_csv(out / "candidates.csv", index=False)
    postprocess = {n: d.theta_final[LIBRARY[n].parameter.name] for n in d.accepted if LIBRARY[n].kind == "transform"}
    fitted = []
    intervals = d.intervals.intervals if d.intervals is not None else {}
    for name, value in d.theta_final.items():
        param = d.parameters[name]
        interval = intervals.get(name)
        fitted.append({"name": name, "description": param.description, "unit": param.unit,
                       "start": d.theta_start.get(name), "calibrated": d.theta_base.get(name), "final": value,
                       "stderr": d.final_stderr.get(name), "prior": [param.lo, param.hi],
                       "interval": None if interval is None else {**interval.record(), "text": interval.text(param.unit)}})
    record = {
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "verdict": d.verdict, "confidence": d.confidence,
        "message": d.message, "named_effects": d.accepted, "indistinguishable": d.indistinguishable,
        "base_spec": d.base.name, "measured": [str(m.path) for m in d.measured],
        "sigma3": [b.sigma3 for b in d.layout.blocks], "fitted": fitted, "postprocess": postprocess,
        "gaps": gaps, "candidates": candidates, "pair": d.pair, "features": features, "specs": specs,
        "runs": d.runs, "figures": figures,
        "intervals": None if d.intervals is None else d.intervals.record(d.parameters),
        "holdout": None if d.holdout is None else d.holdout.record(),
        "noise": {"n_eff_total": d.n_eff, "n_features": d.noise.n_features, "n_seeds": d.noise.n_seeds,
                  "rho": {f"{d.layout.blocks[b].label}/{k}": v for (b, k), v in d.noise.rho.items()},
                  "n_eff": {f"{d.layout.blocks[b].label}/{k}": v for (b, k), v in d.noise.n_eff.items()},
                  "resolution": d.runs.get("resolution")},
        "library": [effect_dict(e, d.base) for e in LIBRARY.values()],
    }
    (out / "diagnosis.json").write_text(json.dumps(json_safe(record), indent=2, ensure_ascii=False, default=str) + "\n")
    html = render_template(TEMPLATE, d=record, fmt=_fmt, stages=STAGES, features_info=FEATURES)
    (out / "report.html").write_text(html, encoding="utf-8")
    return record


def cli_lines(record: dict[str, Any]) -> list[str]:
    """The short summary ``ctt diagnose`` prints."""
    g = record["gaps"]["rms_q"]
    lines = [f"verdict: {record['verdict']} ({record['confidence']} confidence): {record['message']}",
             f"RMS q gap: as given {g['start']['all'] / 1e3:.2f} kPa, calibrated base {g['base']['all'] / 1e3:.2f} kPa"
             + (f", extended {g['final']['all'] / 1e3:.2f} kPa "
                f"({100 * record['gaps']['q_gap_shrink_vs_calibrated']:.0f} % smaller than calibrated)"
                if record["verdict"] == "effect" else ""),
             f"  noise alone leaves {record['gaps']['rms_q_noise'] / 1e3:.2f} kPa RMS; the excess over it: calibrated "
             f"{record['gaps']['rms_q_excess']['base'] / 1e3:.2f} kPa"
             + (f", extended {record['gaps']['rms_q_excess']['final'] / 1e3:.2f} kPa "
                f"({100 * record['gaps']['q_excess_shrink_vs_calibrated']:.0f} % smaller)"
                if record["verdict"] == "effect" else "")]
    for row in record["fitted"]:
        se = f" ± {row['stderr']:.3g}" if row.get("stderr") is not None else ""
        interval = f", 95 % interval {row['interval']['text']}" if row.get("interval") else ""
        lines.append(f"  {row['name']} = {row['final']:.4g}{se} {row['unit']}{interval} "
                     f"(start {row['start'] if row['start'] is not None else '–'})")
    for region in (record.get("intervals") or {}).get("regions", []):
        lines.append(f"  trade-off: {region['words']}")
    if record.get("holdout"):
        h = record["holdout"]
        lines.append(f"  left-out test {', '.join(h['tests'])} (refitted without it): RMS q {h['rms_q']['final'] / 1e3:.3g} kPa "
                     f"extended against {h['rms_q']['base'] / 1e3:.3g} kPa base")
    for c in record["candidates"]:
        lines.append(f"  candidate {c['effect']}: {c['status']}" + (f" ({c['reasons']})" if c.get("reasons") else ""))
    r = record["runs"]
    lines.append(f"solver runs: {r['started']} started, {r['reused']} reused from the cache, {r['failed']} failed; "
                 f"wall time {r['wall_seconds']:.0f} s")
    lines += [f"  failed: {line}" for line in failure_lines(r.get("failures") or [])]
    return lines


def failure_lines(failures: list[dict]) -> list[str]:
    """One line per failed run: its name, parameters, test and seed, why, and where it stood."""
    out = []
    for f in failures:
        theta = ", ".join(f"{k} {v:.4g}" for k, v in f.get("theta", {}).items()) or "the base"
        line = f"{f['name']} ({theta}; {f.get('test')}, seed {f.get('seed')}): {f.get('reason')}"
        out.append(line + (f"; {f['last_state']}" if f.get("last_state") else ""))
    return out
