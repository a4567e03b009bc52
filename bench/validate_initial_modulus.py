"""The initial modulus on every shipped config: E_i against E50, and what the dense first rows cost.

Issue 21's rule: the shear stage writes its first rows densely (``orchestrator.plan.timing``:
EARLY_ROWS rows over the first EARLY_STRAIN of axial strain, at most one per control interval)
so that E_i is a tangent fitted on at least 8 rows where the curve is straight, and E_i ≥ E50 on
every hardening test. This script runs each small shipped config in each engine it supports
twice, side by side: as shipped, and with the dense rows switched off (EARLY_ROWS = 0, patched
for this measurement only). It writes docs/validation/initial-modulus.md: E_i, E50, their ratio,
the fit's rows and strain range per run, and the cost of the dense rows as ratios (solver time,
table rows, bytes written) between the two variants of the same run. Finished seed-scale runs
under runs/validate-seeds (bench/validate_seeds.py) are read, not rerun, and added to the E_i
table.

    python bench/validate_initial_modulus.py [--runs-dir DIR] [--page PAGE] [--reuse]

About 40 small runs: some 20 minutes on two cores.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional
from unittest import mock

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench._pages import fmt, page_arguments  # noqa: E402
from orchestrator.analysis.curves import shear_rows  # noqa: E402
from orchestrator.api import run_loaded, with_engine  # noqa: E402
from orchestrator.core import provenance  # noqa: E402
from orchestrator.core.errors import CttError  # noqa: E402
from orchestrator.plan import timing  # noqa: E402
from orchestrator.run.process import sigterm_stops_solvers  # noqa: E402
from orchestrator.run.rundir import RunDir  # noqa: E402
from orchestrator.spec.loading import load_spec  # noqa: E402

PAGE = ROOT / "docs" / "validation" / "initial-modulus.md"
WRITER = "python bench/validate_initial_modulus.py"
BOTH = ("liggghts", "yade")
#: the small shipped configs and the engines each runs in (the bonded ones are written per engine)
CONFIGS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("demo.yaml", BOTH), ("smoke.yaml", BOTH), ("smoke_membrane.yaml", BOTH), ("smoke_periodic.yaml", BOTH),
    ("cross_engine.yaml", BOTH), ("cross_engine_periodic.yaml", BOTH), ("fcc_check.yaml", BOTH),
    ("seed002_periodic_smoke.yaml", BOTH), ("seed003_unbonded_smoke.yaml", BOTH),
    ("seed003_bonded_smoke.yaml", ("liggghts",)), ("smoke_bonded.yaml", ("liggghts",)),
    ("smoke_bonded_yade.yaml", ("yade",)),
)
VARIANTS = ("dense", "sparse")  # as shipped; without the dense first rows
MIN_FIT_ROWS = 8  # issue 21: E_i from at least this many rows
OVERSHOOT = 0.05  # σr this far above its start of shear before half the peak: the boundary lags
HARDENING_END = 0.95  # a run is hardening when q at the end is at least this share of the peak


@dataclass
class Measured:
    """One run's E_i figures and cost."""

    label: str
    engine: str
    path: Optional[Path]
    summary: dict[str, Any]
    solver_seconds: float
    shear_rows: int
    bytes_written: int
    error: str = ""
    sigma_r_overshoot: float = float("nan")  # σr above its start of shear, most, before q reaches half its peak

    @property
    def ratio(self) -> float:
        e_i, e50 = self.summary.get("youngs_modulus_initial"), self.summary.get("youngs_modulus_e50")
        return e_i / e50 if isinstance(e_i, float) and isinstance(e50, float) and e50 else float("nan")

    @property
    def hardening(self) -> bool:
        peak, final = self.summary.get("peak_q"), self.summary.get("q_final")
        return isinstance(peak, float) and isinstance(final, float) and final >= HARDENING_END * peak


def measure(label: str, run: Optional[RunDir], engine: str, error: str = "") -> Measured:
    """The figures of a finished run directory (or of a failure)."""
    if run is None:
        return Measured(label, engine, None, {}, float("nan"), 0, 0, error)
    status = run.read_status()
    summary = run.summary_metrics() if (run.path / "summary.json").exists() else {}
    rows, overshoot = 0, float("nan")
    results = run.path / "results.csv"
    if results.exists():
        import pandas as pd

        shear = shear_rows(pd.read_csv(results, usecols=["stage", "q", "sigma_r"]))
        rows = len(shear)
        overshoot = early_overshoot(shear["q"].to_numpy(float), shear["sigma_r"].to_numpy(float))
    size = sum(f.stat().st_size for f in run.path.rglob("*") if f.is_file())
    return Measured(label, engine, run.path, summary, float(status.get("solver_seconds") or float("nan")), rows, size,
                    error or ("" if status.get("state") == "finished" else str(status.get("reason"))), overshoot)


def early_overshoot(q: "np.ndarray", sigma_r: "np.ndarray") -> float:
    """How far σr rose above its value at the start of shear, at most, over the rows before q first
    reaches half its peak: a lateral servo that lags the first rows (or a Lamé wall's elastic
    response) confines them, and E_i then measures a stiffer response than under a constant σ3."""
    if len(q) < 2 or not sigma_r[0]:
        return float("nan")
    half = int(np.argmax(q >= 0.5 * np.nanmax(q)))
    return float(np.nanmax(sigma_r[: max(half, 1) + 1]) / sigma_r[0] - 1)


def run_variant(config: str, engine: str, variant: str, runs_dir: Path, reuse: bool) -> Measured:
    """One config in one engine, with or without the dense first rows."""
    label = f"{config} ({engine})"
    try:
        spec = with_engine(load_spec(ROOT / "configs" / config), engine, config)
        rows = timing.EARLY_ROWS if variant == "dense" else 0
        with mock.patch.object(timing, "EARLY_ROWS", rows):  # this measurement's switch, nothing else
            run = run_loaded(spec, runs_dir / variant, source=config, force=not reuse, quiet=True, figures=False)
        return measure(label, run, engine)
    except CttError as exc:
        return measure(label, None, engine, str(exc).splitlines()[0])


def seed_runs(root: Path) -> list[Measured]:
    """The finished seed-scale runs of bench/validate_seeds.py (read only)."""
    out = []
    for status in sorted(root.glob("*/status.json")) if root.is_dir() else []:
        run = RunDir(status.parent)
        if ".old-" in run.path.name or run.read_status().get("state") != "finished":
            continue
        if not (run.path / "summary.json").exists():
            continue
        out.append(measure(run.path.name, run, str(run.read_status().get("engine"))))
    return out


def _ratio(a: float, b: float) -> str:
    return "n/a" if not (a and b and math.isfinite(a) and math.isfinite(b)) else f"{a / b:.3f}"


def modulus_rows(runs: list[Measured]) -> list[str]:
    lines = ["| run | engine | E_i (MPa) | E50 (MPa) | E_i / E50 | fit rows | fit εa range (%) | σr overshoot (%) | "
             "hardening | E_i ≥ E50 |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for m in runs:
        if m.error:
            lines.append(f"| {m.label} | {m.engine} | failed: {m.error} | | | | | | | |")
            continue
        s = m.summary
        lo, hi = s.get("initial_fit_eps_a_min"), s.get("initial_fit_eps_a_max")
        lo = 0.0 if isinstance(lo, float) and abs(lo) < 1e-12 else lo  # εa = 0 up to rounding
        span = f"{fmt(lo, 100)}–{fmt(hi, 100)}" if lo is not None else f"up to {fmt(hi, 100)}"
        ok = "yes" if m.ratio >= 1 else ("no" if math.isfinite(m.ratio) else "n/a")
        lines.append(f"| {m.label} | {m.engine} | {fmt(s.get('youngs_modulus_initial'), 1e-6)} | "
                     f"{fmt(s.get('youngs_modulus_e50'), 1e-6)} | {fmt(m.ratio)} | {s.get('initial_fit_points', 'n/a')} | "
                     f"{span} | {fmt(m.sigma_r_overshoot, 100, 2)} | {'yes' if m.hardening else 'no'} | {ok} |")
    return lines


def cost_rows(pairs: list[tuple[Measured, Measured]]) -> list[str]:
    lines = ["| run | shear rows, dense / sparse | solver time (s), dense / sparse | time ratio | bytes ratio |",
             "| --- | --- | --- | --- | --- |"]
    for dense, sparse in pairs:
        if dense.error or sparse.error:
            continue
        lines.append(f"| {dense.label} | {dense.shear_rows} / {sparse.shear_rows} | {dense.solver_seconds:.1f} / "
                     f"{sparse.solver_seconds:.1f} | {_ratio(dense.solver_seconds, sparse.solver_seconds)} | "
                     f"{_ratio(dense.bytes_written, sparse.bytes_written)} |")
    return lines


def page_body(pairs: list[tuple[Measured, Measured]], seeds: list[Measured]) -> list[str]:
    dense = [d for d, _ in pairs]
    ok = [m for m in dense + seeds if not m.error]
    below = [m for m in ok if m.hardening and not m.ratio >= 1]
    few = [m for m in ok if int(m.summary.get("initial_fit_points") or 0) < MIN_FIT_ROWS]
    lagging = [m for m in ok if m.sigma_r_overshoot > OVERSHOOT]
    lag_text = ", ".join(f"{m.label}: +{100 * m.sigma_r_overshoot:.0f} %, E_i/E50 {fmt(m.ratio)}" for m in lagging)
    times = [d.solver_seconds / s.solver_seconds for d, s in pairs
             if not (d.error or s.error) and s.solver_seconds > 0]
    lines = [
        f"E_i is the steepest {MIN_FIT_ROWS}-row least-squares slope among the shear rows up to the first row past "
        "a quarter of the peak (`orchestrator/analysis/curves.py`); E50 the secant to half the peak. The shear "
        f"stage writes {timing.EARLY_ROWS} rows over the first {100 * timing.EARLY_STRAIN:g} % of axial strain, at "
        "most one per control interval, then one per `output_interval`. 'Hardening': q at the end at least "
        f"{HARDENING_END:.0%} of the peak.",
        "",
        f"- hardening runs with E_i < E50: **{len(below)}** of {sum(m.hardening for m in ok)}"
        + (f" ({', '.join(m.label for m in below)})" if below else ""),
        f"- runs whose E_i has fewer than {MIN_FIT_ROWS} rows (the summary warns): {len(few)} of {len(ok)}"
        + (f" ({', '.join(m.label for m in few)})" if few else ""),
        f"- runs whose σr rose more than {OVERSHOOT:.0%} above its start of shear before q reached half its peak: "
        f"{len(lagging)} of {len(ok)}" + (f" ({lag_text}): E_i there is measured under a confinement that grows "
                                        "over the first rows (a lateral servo that lags, or a Lamé wall's elastic "
                                        "response), not under a constant σ3" if lagging else ""),
        f"- cost of the dense rows, solver time dense / sparse: median {_median(times)} over {len(times)} runs "
        f"(range {min(times, default=float('nan')):.3f}–{max(times, default=float('nan')):.3f})",
        "",
        "## E_i and E50, every small config in each engine (dense rows, as shipped)",
        "",
        *modulus_rows(dense),
        "",
        "## What the dense rows cost: the same run without them (EARLY_ROWS = 0)",
        "",
        "Both variants of a run start from the same spec on the same machine in this one measurement; the ratios "
        "are dense over sparse. The bytes are everything in the run directory (the dense rows add contact-force "
        "snapshots too).",
        "",
        *cost_rows(pairs),
        "",
        "## E_i with the dense rows off (the same runs)",
        "",
        *modulus_rows([s for _, s in pairs]),
    ]
    if seeds:
        lines += ["", "## Seed-scale runs (bench/validate_seeds.py, finished, read not rerun)", "",
                  *modulus_rows(seeds)]
    return lines


def _median(values: list[float]) -> str:
    if not values:
        return "n/a"
    v = sorted(values)
    mid = len(v) // 2
    return f"{(v[mid] if len(v) % 2 else 0.5 * (v[mid - 1] + v[mid])):.3f}"


def main(argv: list[str] | None = None) -> int:
    args, stamp = page_arguments(WRITER, __doc__.split("\n")[0], ROOT / "runs" / "validate-initial-modulus",
                                 PAGE, ROOT, argv)
    start = time.perf_counter()
    pairs = []
    with sigterm_stops_solvers():
        for config, engines in CONFIGS:
            for engine in engines:
                dense, sparse = (run_variant(config, engine, v, args.runs_dir, args.reuse) for v in VARIANTS)
                print(f"{dense.label}: E_i/E50 {fmt(dense.ratio)} on {dense.summary.get('initial_fit_points')} rows; "
                      f"time dense/sparse {_ratio(dense.solver_seconds, sparse.solver_seconds)}"
                      + (f"; {dense.error or sparse.error}" if dense.error or sparse.error else ""), flush=True)
                pairs.append((dense, sparse))
    seeds = seed_runs(ROOT / "runs" / "validate-seeds")
    extra = [("wall time", f"{time.perf_counter() - start:.0f} s"),
             ("runs", "reused where finished (--reuse)" if args.reuse else "fresh (--force)")]
    page = provenance.write_page(args.page, "The initial modulus: E_i against E50, and the dense rows' cost", WRITER,
                                 page_body(pairs, seeds), stamp, extra)
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
