"""The papers at their own scale: run each paper's triaxial series in both engines and write
docs/validation/seeds.md, the paper's numbers beside ctt's.

    python bench/validate_seeds.py [--cases KEY ...] [--packings N] [--workers N] [--page-only]
                                   [--runs-dir DIR] [--page docs/validation/seeds.md]
    make validate-seeds          # every case, one solver at a time, resumable

A case is one paper's series (configs/series_seed*.yaml) in one engine with one boundary. It
runs in this order: the series on the first packing (one member per σ3 of the paper), the
quasi-static check (the highest σ3 again at half the inertia number), then the series on the
other packings (the spec's seed + 1, + 2, ...: the spread between packings). Every member is an
ordinary run directory under --runs-dir, so a rerun (or `make validate-seeds` after a killed
session) starts only what has not finished, and --page-only writes the page from whatever has.

Where a paper's test is out of reach on this machine at its own settings, the case says what it
changes (a larger inertia number) and the page states it beside the numbers.
Seeds 002 and 003 have their own pages (periodic.md, bonds.md); this page links them.
"""

from __future__ import annotations

import math
import shutil
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench import _seed_records as seed_records  # noqa: E402
from bench._pages import fmt  # noqa: E402
from orchestrator.api import render_spec  # noqa: E402
from orchestrator.core import provenance  # noqa: E402
from orchestrator.run.process import sigterm_stops_solvers  # noqa: E402
from orchestrator.run.rundir import RESULTS, RunDir, run_dir_for  # noqa: E402
from orchestrator.series.sweep import Member, Series, build_series, run_series  # noqa: E402
from orchestrator.spec.loading import read_yaml, spec_hash  # noqa: E402

PAGE = ROOT / "docs" / "validation" / "seeds.md"
FIGURES = "seeds"  # folder beside the page
RECORDS = "seed-runs"  # folder beside the page: one record per finished run (bench/_seed_records.py)
WRITER = "python bench/validate_seeds.py"
SIGMA3 = "stages.isotropic.sigma3"
INERTIA = "stages.shear.inertia_number"
#: the quasi-static criterion of item 3: halving I changes the peak q by less than this
QUASI_STATIC_PEAK_CHANGE = 0.02


@dataclass(frozen=True)
class Case:
    """One paper's series in one engine with one boundary."""

    key: str
    paper: str
    series_file: str
    engine: str
    boundary: str
    overrides: dict[str, Any] = field(default_factory=dict)
    reduction: str = ""  # what the case changes from the paper's own test, and why

    def data(self, packing: int, inertia_factor: float = 1.0) -> dict[str, Any]:
        """The series file's spec with this case's engine, overrides, packing seed and rate."""
        data = read_yaml(ROOT / "configs" / self.series_file)
        data.pop("series", None)
        data["engine"] = self.engine
        for key, value in self.overrides.items():
            _set(data, key, value)
        data["seed"] = int(data["seed"]) + packing
        data["stages"]["shear"]["inertia_number"] = float(data["stages"]["shear"]["inertia_number"]) * inertia_factor
        rate = "" if inertia_factor == 1.0 else f"-I{inertia_factor:g}"
        data["name"] = f"{self.key}-p{packing + 1}{rate}"
        return data

    def pressures(self) -> list[float]:
        """The paper's confining pressures (the series file's sweep), Pa."""
        return [float(v) for v in read_yaml(ROOT / "configs" / self.series_file)["series"]["sweep"][SIGMA3]]

    def series(self, packing: int, inertia_factor: float = 1.0) -> Series:
        """Packing ``packing``'s series over the paper's pressures (only the highest at another rate)."""
        pressures = self.pressures()
        if inertia_factor != 1.0:
            pressures = [max(pressures)]
        return build_series(self.data(packing, inertia_factor), f"{self.series_file} ({self.key})",
                            ROOT / "configs", sweep={SIGMA3: pressures})


def _set(data: dict[str, Any], key: str, value: Any) -> None:
    """Replace the value at a dotted key path (a whole block when the value is a mapping)."""
    *parents, last = key.split(".")
    for part in parents:
        data = data.setdefault(part, {})
    data[last] = value


MEMBRANE_000 = {"boundary": read_yaml(ROOT / "configs" / "seed000_membrane.yaml")["boundary"]}
YADE_RATE = ("YADE at I = 1e-3 (the paper: 1e-4): YADE takes about 6x LIGGGHTS' time per step on this sample, "
             "so 20 % strain at 1e-4 would take some 4 h per member; the LIGGGHTS rows at both rates show "
             "what the rate changes")
CASES: tuple[Case, ...] = (
    Case("s000-lame-liggghts", "000", "series_seed000.yaml", "liggghts", "lame_wall"),
    Case("s004-lame-liggghts", "004", "series_seed004.yaml", "liggghts", "lame_wall"),
    Case("s000-lame-liggghts-I1e-3", "000", "series_seed000.yaml", "liggghts", "lame_wall",
         {INERTIA: 1.0e-3}, "I = 1e-3 (the paper: 1e-4), to set beside YADE's rows at the same rate"),
    Case("s000-lame-yade", "000", "series_seed000.yaml", "yade", "lame_wall", {INERTIA: 1.0e-3}, YADE_RATE),
    Case("s001-lame-liggghts", "001", "series_seed001.yaml", "liggghts", "lame_wall", {INERTIA: 1.0e-3},
         "I = 1e-3 (the paper loads at 1 mm/min; ctt's default 1e-4 would take the hours of the estimate "
         "below)"),
    Case("s000-membrane-liggghts", "000", "series_seed000.yaml", "liggghts", "membrane", MEMBRANE_000),
    Case("s000-membrane-yade", "000", "series_seed000.yaml", "yade", "membrane",
         {**MEMBRANE_000, INERTIA: 1.0e-3}, YADE_RATE),
)
BY_KEY = {case.key: case for case in CASES}

#: the papers' own numbers (table and equation references in the text)
PAPERS: dict[str, dict[str, Any]] = {
    "000": {"title": "Seed 000: steel balls, 2902 grains, μ = 0.10, σ3 = 50/80/120 kPa",
            "phi": 25.0, "porosity": 0.4006, "porosity_sd": 9.33e-3,
            # Fig. 6 calls it "negligible"; compression-shell theory gives 4.4 % at this scale (docs/method.md)
            "membrane_share": "negligible (Fig. 6, no number); shell theory: 4.4",
            "notes": ["φ = 25° measured and simulated (Fig. 10); the text also says φ = 25° corresponds to μ = 0.45 "
                      "in its sensitivity study, while Table 2 uses μ = 0.10: ctt runs Table 2's μ = 0.10.",
                      "Porosity: Monte Carlo in a central cube of edge 4.5 d at the start of shear; its s.d. is "
                      "Eq. 3 corrected (docs/reports.md) and, beside it, the spread between ctt's packings."]},
    "001": {"title": "Seed 001: steel balls of three sizes, 32886 grains, μ = 0.43, σ3 = 300/400/500 kPa",
            "phi": 25.0,
            # Table 4: largest normal and tangential contact forces at the end of shear (N)
            "forces": {3.0e5: (7.4, 0.86), 4.0e5: (8.6, 1.11), 5.0e5: (11.6, 1.40)},
            "notes": ["Table 5: c = 0 and φ = 25° (μ = 0.43). Gravity deposition (dry pluviation) as in the paper.",
                      "YADE: not run (gravity deposition of 32886 grains at YADE's speed on this machine would "
                      "take longer than the rest of this page together)."]},
    "004": {"title": "Seed 004: 4 mm glass beads, dense (e = 0.58), σ3 = 50/100/200 kPa, rolling resistance",
            "peak_strain": 0.02, "porosity_whole": 0.367,  # e = 0.58 ± 0.01 of its specimens
            "notes": ["The text available lists the contact parameters' symbols but not their values: the "
                      "configs' Hertz E = 7 GPa (glass: about 70 GPa), μ = 0.3, μr = 0.05 are assumptions (configs/series_seed004.yaml); "
                      "7 GPa keeps the stiffness number (E/p)^(2/3) above 1000 at 200 kPa, where strength no longer "
                      "depends on the grains' stiffness.",
                      "Porosity: its specimens' void ratio 0.58 (n = 0.367) is of the whole specimen; ctt's whole-sample "
                      "porosity counts the grains in the cylinder (docs/method.md, generation: frictionless compaction "
                      "inside a wall 12.5 grains across ends at the densest random packing the wall allows).",
                      "LIGGGHTS only: YADE's Hertz contact (ViscElPhys) has no rolling resistance, and ctt refuses "
                      "the spec for YADE rather than run it without (docs/engines.md)."]},
}


# --------------------------------------------------------------------------- collecting

@dataclass
class MemberResult:
    """One member's figures (None where the run has not finished or lacks the quantity)."""

    case: str
    packing: int
    inertia_factor: float
    sigma3: float
    name: str  # the run directory's name
    run_dir: Optional[Path]  # None where only the record beside the page is left
    state: str
    figures: dict[str, Any] = field(default_factory=dict)
    table: Optional[pd.DataFrame] = None  # results.csv of a finished run (its record: shear rows thinned)
    recorded: dict[str, Any] = field(default_factory=dict)  # commit and date of the record


def member_path(runs_dir: Path, member: Member) -> Path:
    return run_dir_for(runs_dir, member.spec.name, spec_hash(member.spec)).path


def member_figures(run: RunDir, table: pd.DataFrame, mc_points: int) -> dict[str, Any]:
    """What the page takes of a finished run: its summary's peak, porosity, σr and membrane figures,
    the peak state (for the Mohr fit), the unbalanced-force index over shear, the Monte Carlo
    porosity and the largest contact forces, and the cost."""
    from orchestrator.analysis.grains import grain_analysis
    from orchestrator.analysis.mohr import peak_state

    summary, status = run.summary(), run.read_status()
    peak = peak_state(table)
    unbalanced = table.loc[table["stage"] == "shear", "unbalanced"]
    out: dict[str, Any] = {
        "last_step": int(table["step"].iloc[-1]), "sigma1": peak.sigma1, "sigma3": peak.sigma3,
        "q_peak": summary.get("peak_q"), "eps_a_peak": summary.get("eps_a_at_peak"),
        "eps_a_end": summary.get("eps_a_reached"), "phi_peak": summary.get("friction_angle_peak_deg"),
        "porosity_table": summary.get("porosity_initial"), "sigma_r_mean": summary.get("sigma_r_mean"),
        "n_grains": run.plan().get("n_particles"),
        "solver_seconds": status.get("solver_seconds"), "solver": status.get("solver_version"),
        "unbalanced_mean": float(unbalanced.mean()), "unbalanced_max": float(unbalanced.max()),
        "membrane_share": summary.get("membrane_axial_share_at_peak"),
        "membrane_pressure": summary.get("membrane_transmitted_pressure_mean"),
        "membrane_broken": summary.get("membrane_broken_bonds"),
        "membrane_invaded": summary.get("membrane_invaded_spheres_max"),
    }
    grains = grain_analysis(run.path, n_points=mc_points)
    snaps = [s for s in grains["snapshots"] if s.get("mc_porosity") is not None]
    if snaps:
        out.update(mc_porosity=snaps[0]["mc_porosity"], mc_sd_eq3=snaps[0]["mc_std_auvinet_bouvard"])
    end = grains.get("end_of_test") or {}
    out.update(max_normal_force=end.get("max_normal_force"), max_tangential_force=end.get("max_tangential_force"))
    return out


def collect(case: Case, runs_dir: Path, packings: int, mc_points: int, records: Path,
            stamp: provenance.Provenance) -> list[MemberResult]:
    """Every member of the case: a finished run under ``runs_dir`` whose inputs are the ones the
    current ctt renders (recorded beside the page), else that member's record, else its state."""
    out = []
    plans = [(p, 1.0) for p in range(packings)] + [(0, 0.5)]
    for packing, factor in plans:
        series = case.series(packing, factor)
        for member in series.members:
            path = member_path(runs_dir, member)
            sigma3 = float(member.values[SIGMA3])
            files = render_spec(member.spec).files
            digest = seed_records.inputs_digest(files)
            kept = seed_records.read(records, path.name, digest)
            result = MemberResult(case.key, packing, factor, sigma3, path.name, None, "not run")
            if path.exists():
                run = RunDir(path)
                result.run_dir, result.state = path, run.read_status().get("state", "unknown")
                if result.state == "finished" and not run.inputs_match(files):
                    result.state = "finished by another version of ctt (stale)"
                elif result.state == "finished" and (path / RESULTS).exists():
                    result.table = run.results()
                    if kept is None:  # a run finished since the last page: record it (once)
                        seed_records.write(records, path.name, digest, member_figures(run, result.table, mc_points),
                                           result.table, stamp)
                        kept = seed_records.read(records, path.name, digest)
            if kept is not None:
                result.figures, result.recorded = kept[0], kept[2]
                if result.table is None:  # no finished run directory: the record alone
                    result.table, result.state = kept[1], "finished (record)"
            out.append(result)
    return out


def recorded(member: Member, runs_dir: Path, records: Path) -> bool:
    """Whether ``member`` has a record of the inputs ctt renders now and no run directory."""
    path = member_path(runs_dir, member)
    digest = seed_records.inputs_digest(render_spec(member.spec).files)
    return not path.exists() and seed_records.read(records, path.name, digest) is not None


# --------------------------------------------------------------------------- running

def run_case(case: Case, runs_dir: Path, packings: int, workers: int, records: Path) -> None:
    """The first packing's series, the half-rate check, then the other packings (resumable: a
    finished run, or a member recorded beside the page, is not run again)."""
    order = [(0, 1.0), (0, 0.5)] + [(p, 1.0) for p in range(1, packings)]
    for packing, factor in order:
        series = case.series(packing, factor)
        todo = [m for m in series.members if not recorded(m, runs_dir, records)]
        print(f"{case.key}: packing {packing + 1}, I x{factor:g}: {len(series.members)} members, "
              f"{len(series.members) - len(todo)} recorded", flush=True)
        if todo:
            run_series(replace(series, members=todo), runs_dir, workers=workers, quiet=True)


# --------------------------------------------------------------------------- the page

def _stats(values: Sequence[Optional[float]]) -> tuple[float, float, int]:
    vals = np.array([v for v in values if isinstance(v, (int, float)) and math.isfinite(v)], dtype=float)
    if not len(vals):
        return math.nan, math.nan, 0
    return float(vals.mean()), float(vals.std(ddof=1)) if len(vals) > 1 else math.nan, len(vals)


def _cell(values: Sequence[Optional[float]], scale: float = 1.0, digits: int = 3) -> str:
    mean, sd, n = _stats(values)
    if not n:
        return "not run"
    spread = f" ± {fmt(sd, scale, 2)}" if n > 1 else ""
    return f"{fmt(mean, scale, digits)}{spread} ({n})"


def _mohr(members: Sequence[MemberResult]) -> dict[int, Any]:
    """φ of the Mohr–Coulomb envelope with c = 0 per packing that has all its pressures."""
    from orchestrator.analysis.mohr import fit_mohr_coulomb

    fits = {}
    for packing in sorted({m.packing for m in members}):
        done = [m for m in members if m.packing == packing and m.inertia_factor == 1.0 and m.figures]
        allp = [m for m in members if m.packing == packing and m.inertia_factor == 1.0]
        if done and len(done) == len(allp):
            fits[packing] = fit_mohr_coulomb([m.figures["sigma1"] for m in done],
                                             [m.figures["sigma3"] for m in done], cohesion_fixed=True)
    return fits


def case_rows(case: Case, members: Sequence[MemberResult]) -> dict[str, str]:
    """The page's cells for one case."""
    full = [m for m in members if m.inertia_factor == 1.0 and m.figures]
    fits = _mohr(members)
    series_values = {
        "phi": [f.friction_angle_deg for f in fits.values()],
        "porosity": [m.figures.get("mc_porosity") for m in full],
        "porosity_sd_eq3": [m.figures.get("mc_sd_eq3") for m in full],
        "peak_strain": [m.figures["eps_a_peak"] for m in full],
        "porosity_table": [m.figures.get("porosity_table") for m in full],
    }
    cells: dict[str, Any] = {f"{k}_mean": _stats(v)[0] for k, v in series_values.items()}
    cells.update({
        "phi": _cell(series_values["phi"], 1, 3),
        "phi_members": ", ".join(f"{fmt(m.sigma3, 1e-3)} kPa: {fmt(m.figures['phi_peak'], 1, 3)}°"
                                 for m in full if m.packing == 0) or "not run",
        "porosity": _cell(series_values["porosity"], 1, 4),
        "porosity_table": _cell(series_values["porosity_table"], 1, 4),
        "porosity_sd_eq3": _cell(series_values["porosity_sd_eq3"], 1, 3),
        "peak_strain": _cell(series_values["peak_strain"], 100, 3),
        "max_fn": _cell([m.figures.get("max_normal_force") for m in full], 1, 3),
        "unbalanced": _cell([m.figures.get("unbalanced_mean") for m in full], 1, 2) + (
            f"; largest {fmt(max(m.figures.get('unbalanced_max') or 0.0 for m in full), 1, 2)}" if full else ""),
        "sigma_r": _cell([m.figures["sigma_r_mean"] / m.sigma3 for m in full if m.figures.get("sigma_r_mean")], 1, 3),
    })
    if case.boundary != "membrane":
        cells.update({k: "–" for k in ("membrane_share", "membrane_pressure", "membrane_broken", "membrane_invaded")})
    else:
        cells.update({
            "membrane_share": _cell([m.figures.get("membrane_share") for m in full], 100, 2),
            "membrane_pressure": _cell([m.figures["membrane_pressure"] / m.sigma3 for m in full
                                        if m.figures.get("membrane_pressure")], 1, 3),
            "membrane_broken": _cell([m.figures.get("membrane_broken") for m in full], 1, 3),
            "membrane_invaded": _cell([m.figures.get("membrane_invaded") for m in full], 1, 3),
        })
    for m in full:
        if m.packing == 0:
            for name in ("normal", "tangential"):
                value = m.figures.get(f"max_{name}_force")
                cells[f"f{name[0]}_{m.sigma3:g}"] = fmt(value, 1, 3)
                cells[f"f{name[0]}_{m.sigma3:g}_mean"] = value if isinstance(value, (int, float)) else None
    half = [m for m in members if m.inertia_factor == 0.5 and m.figures]
    base = [m for m in members if m.inertia_factor == 1.0 and m.packing == 0 and m.figures
            and half and m.sigma3 == half[0].sigma3]
    if half and base:
        change = half[0].figures["q_peak"] / base[0].figures["q_peak"] - 1
        verdict = "quasi-static" if abs(change) < QUASI_STATIC_PEAK_CHANGE else "rate-dependent"
        cells["half_rate"] = f"{fmt(change, 100, 2)} % ({verdict})"
    else:
        cells["half_rate"] = "not run"
    cells["runs"] = f"{sum(1 for m in members if m.figures)} of {len(members)} finished"
    return cells


def _with_difference(cells: dict[str, Any], key: str, paper_value: Optional[float], scale: float) -> str:
    """The cell, and its mean's difference from the paper's value where both exist."""
    text = cells[key]
    mean = cells.get(f"{key}_mean")
    if paper_value is None or mean is None or not math.isfinite(mean):
        return text
    return f"{text}; Δ = {(mean - paper_value) * scale:+.3g}"


def _figures(case: Case, members: Sequence[MemberResult], out: Path) -> list[str]:
    """q–εa, εv–εa and Mohr circles of the first packing (when all its pressures finished)."""
    from orchestrator.report.series_plots import save_series_figures
    from orchestrator.analysis.mohr import fit_series

    first = [m for m in members if m.packing == 0 and m.inertia_factor == 1.0]
    if not first or not all(m.figures for m in first):
        return []
    triples = [(f"{m.sigma3 / 1e3:g} kPa", m.sigma3, m.table) for m in first]
    folder = out / case.key
    folder.mkdir(parents=True, exist_ok=True)
    saved = save_series_figures(triples, folder, fit_series(triples, cohesion_fixed=True))
    for path in (p for paths in saved.values() for p in paths if p.suffix != ".png"):
        path.unlink()  # the page shows the PNGs; the PDFs stay with `ctt report`
    return [str(p.relative_to(out.parent)) for paths in saved.values() for p in paths if p.suffix == ".png"]


def page_body(results: dict[str, list[MemberResult]], figure_dir: Path, cost: list[str]) -> list[str]:
    body = ["Every paper's triaxial series at the paper's own scale, in both engines where the engine "
            "supports the test. Cells give the mean ± the standard deviation between packings (the spec's "
            "seed, + 1, + 2) and, in brackets, how many runs or series the mean is over; 'not run' means that "
            "the rerun (`make validate-seeds`) has not reached that row yet. φ: Mohr–Coulomb envelope through "
            "the origin (c = 0) over the peak states of one packing's three pressures. Half rate: the change "
            "of peak q at the highest σ3 when I is halved (quasi-static when below "
            f"{QUASI_STATIC_PEAK_CHANGE:.0%}). Seeds 002 and 003: [periodic.md](periodic.md) and "
            "[bonds.md](bonds.md).", ""]
    for paper, ref in PAPERS.items():
        cases = [c for c in CASES if c.paper == paper]
        body += [f"## {ref['title']}", ""]
        header = "| quantity | paper | " + " | ".join(f"{c.engine}, {c.boundary.replace('_', ' ')}"
                                                     + (" *" if c.reduction else "") for c in cases) + " |"
        body += [header, "| --- | --- | " + " | ".join("---" for _ in cases) + " |"]
        cells = {c.key: case_rows(c, results[c.key]) for c in cases}
        rows = [("φ peak (°), c = 0", "phi", "phi"),
                ("φ per σ3, first packing", None, "phi_members"),
                ("strain at peak (%)", "peak_strain", "peak_strain"),
                ("porosity, Monte Carlo, start of shear", "porosity", "porosity"),
                ("porosity, whole sample, start of shear", "porosity_whole", "porosity_table"),
                ("porosity s.d., Eq. 3 (corrected)", "porosity_sd", "porosity_sd_eq3"),
                ("largest normal contact force at the end (N)", None, "max_fn"),
                ("σr over σ3, mean over shear", None, "sigma_r"),
                ("unbalanced-force index in shear (Eq. 7 estimate), mean", None, "unbalanced"),
                ("membrane's share of the deviator force at the peak (%)", "membrane_share", "membrane_share"),
                ("pressure the membrane transmits over σ3, mean", None, "membrane_pressure"),
                ("membrane bonds broken", None, "membrane_broken"),
                ("membrane spheres sunk into the sample, most", None, "membrane_invaded"),
                ("peak q at half I", None, "half_rate"),
                ("runs", None, "runs")]
        if not any(c.boundary == "membrane" for c in cases):
            rows = [row for row in rows if not row[2].startswith("membrane_")]
        for sigma3, (normal, tangential) in ref.get("forces", {}).items():
            rows += [(f"largest normal force at the end, {sigma3 / 1e3:g} kPa (N)", normal, f"fn_{sigma3:g}"),
                     (f"largest tangential force at the end, {sigma3 / 1e3:g} kPa (N)", tangential, f"ft_{sigma3:g}")]
        for label, ref_key, key in rows:
            paper_value = ref_key if isinstance(ref_key, float) else ref.get(ref_key) if ref_key else None
            scale = 100 if key == "peak_strain" else 1
            shown = paper_value if isinstance(paper_value, str) else fmt(paper_value, scale, 4) \
                if paper_value is not None else "–"
            if isinstance(paper_value, str):
                paper_value = None  # words: no difference to compute
            body.append(f"| {label} | {shown} | " + " | ".join(
                _with_difference(cells[c.key], key, paper_value, scale) if key in cells[c.key] else "not run"
                for c in cases) + " |")
        body.append("")
        notes = {}
        for c in cases:
            if c.reduction:
                notes.setdefault(c.reduction, []).append(f"{c.engine}, {c.boundary.replace('_', ' ')}")
        body += [f"\\* {' and '.join(who)}: {text}." for text, who in notes.items()]
        body += [""] + [f"- {note}" for note in ref["notes"]] + [""]
        for c in cases:
            pngs = _figures(c, results[c.key], figure_dir)
            if pngs:
                body += [f"{c.key}:", ""] + [f"![{Path(p).stem}]({p})" for p in pngs] + [""]
    rate = throughput(results, "liggghts")
    body += ["## Seed 001 at its own rate", "",
             "Seed 001 at I = 1e-4 (`ctt series configs/series_seed001.yaml`), estimated from the LIGGGHTS speed "
             "measured on this page's runs" + (f" ({rate:.3g} grain-steps per second)" if rate else
                                                  " (none finished yet)") + "; `--np N` divides it on N cores.", "",
             *out_of_reach("series_seed001.yaml", rate), ""]
    body += ["## Cost", "", "Each finished run is kept as a record in [seed-runs/](seed-runs/) (its figures and "
             "thinned shear rows), so the page outlives the runs/ folder; 'recorded' gives the commit whose "
             "rendered inputs it ran (a change of them runs the member again).", "",
             "| run | grains | shear steps reached | solver time (s) | recorded |", "| --- | --- | --- | --- | --- |",
             *cost, ""]
    return body


def throughput(results: dict[str, list[MemberResult]], engine: str) -> Optional[float]:
    """Median grain-steps per solver second of the finished runs of ``engine``."""
    rates = []
    for key, members in results.items():
        if BY_KEY[key].engine != engine:
            continue
        for m in members:
            if m.figures and m.figures.get("solver_seconds") and m.figures.get("n_grains"):
                rates.append(m.figures["n_grains"] * m.figures["last_step"] / m.figures["solver_seconds"])
    return float(np.median(rates)) if rates else None


def out_of_reach(series_file: str, rate: Optional[float]) -> list[str]:
    """Seed 001's series sized: grains, shear steps and the LIGGGHTS hours its shear alone would take."""
    from orchestrator.plan.prepare import prepare
    from orchestrator.series.sweep import load_series

    rows = ["| σ3 (kPa) | grains | shear steps at I = 1e-4 | LIGGGHTS hours for the shear alone, one core |",
            "| --- | --- | --- | --- |"]
    for member in load_series(ROOT / "configs" / series_file).members:
        plan, _ = prepare(member.spec)
        hours = plan.n_particles * plan.shear_steps / rate / 3600 if rate else math.nan
        rows.append(f"| {fmt(member.spec.stages.isotropic.sigma3, 1e-3)} | {plan.n_particles} | "
                    f"{plan.shear_steps} | {fmt(hours, 1, 3)} |")
    return rows


def cost_rows(results: dict[str, list[MemberResult]]) -> list[str]:
    rows = []
    for key, members in results.items():
        for m in members:
            if m.figures:
                made = f"`{m.recorded.get('commit', '?')}`, {m.recorded.get('date', '?')}"
                rows.append(f"| {m.name} | {m.figures.get('n_grains') or 'n/a'} | "
                            f"εa = {fmt(m.figures['eps_a_end'], 100, 3)} % | {fmt(m.figures['solver_seconds'], 1, 4)} | "
                            f"{made} |")
            elif m.run_dir is not None:
                rows.append(f"| {m.name} | | {m.state} | | |")
    return rows


def main(argv: Optional[list[str]] = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog=WRITER, description=__doc__.split("\n")[0])
    parser.add_argument("--cases", nargs="+", choices=sorted(BY_KEY), help="default: all, in the listed order")
    parser.add_argument("--packings", type=int, default=3, help="packings per case (default 3)")
    parser.add_argument("--workers", type=int, default=1, help="solvers at a time (default 1)")
    parser.add_argument("--page-only", action="store_true", help="write the page from finished runs, run nothing")
    parser.add_argument("--mc-points", type=int, default=10**7, help="Monte Carlo points per porosity")
    parser.add_argument("--runs-dir", type=Path, default=ROOT / "runs" / "validate-seeds")
    parser.add_argument("--page", type=Path, default=PAGE)
    args = parser.parse_args(argv)
    args.runs_dir.mkdir(parents=True, exist_ok=True)
    command = " ".join([WRITER, *(argv if argv is not None else sys.argv[1:])])
    stamp = provenance.collect(ROOT, command=command)
    cases = [BY_KEY[k] for k in args.cases] if args.cases else list(CASES)
    records = args.page.parent / RECORDS
    start = time.perf_counter()
    if not args.page_only:
        with sigterm_stops_solvers():
            for case in cases:
                run_case(case, args.runs_dir, args.packings, args.workers, records)
    results = {c.key: collect(c, args.runs_dir, args.packings, args.mc_points, records, stamp) for c in CASES}
    gone = seed_records.prune(records, {m.name for ms in results.values() for m in ms})
    if gone:
        print(f"records of members the page no longer has, deleted: {', '.join(gone)}")
    figure_dir = args.page.parent / FIGURES
    shutil.rmtree(figure_dir, ignore_errors=True)
    body = page_body(results, figure_dir, cost_rows(results))
    solvers = {m.figures["solver"] for ms in results.values() for m in ms if m.figures.get("solver")}
    stamp = provenance.Provenance.from_dict({**stamp.to_dict(), "solvers": {"runs": ", ".join(sorted(solvers))}})
    extra = [("wall time", f"{time.perf_counter() - start:.0f} s"),
             ("runs", f"{args.runs_dir} (finished runs reused; --page-only: {args.page_only})")]
    page = provenance.write_page(args.page, "The papers at their own scale", WRITER, body, stamp, extra)
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
