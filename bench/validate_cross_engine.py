"""LIGGGHTS against YADE on one packing: run both, compare, write docs/validation/cross-engine.md.

The cross-engine config (configs/cross_engine.yaml: the smoke grains, imported from one packing
file by both engines, linear contacts with the same kn, ks, μ and damping) runs once in each
engine through ``orchestrator.api.run_spec`` (fresh runs unless ``--reuse``), then ``ctt
compare``'s machinery (``orchestrator.report.compare.build_report``, LIGGGHTS the reference)
gives every summary metric of both runs with the differences YADE − LIGGGHTS, absolute and
relative. The page adds q and εv at εa = 5 %, interpolated on the shear rows as
tests/test_cross_engine.py does, and the stamp of the measurement (commit, dirty files, UTC
date, CPU, cores, OS, solver versions: orchestrator.core.provenance).

    python bench/validate_cross_engine.py [--spec configs/cross_engine.yaml] [--runs-dir DIR]
                                          [--page docs/validation/cross-engine.md] [--reuse]

Two small solver runs: a few minutes on two cores.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import run_spec  # noqa: E402
from orchestrator.core import provenance  # noqa: E402
from orchestrator.report.compare import METRICS, build_report  # noqa: E402
from orchestrator.run.process import sigterm_stops_solvers  # noqa: E402

ENGINES = ("liggghts", "yade")  # the first is the reference
PAGE = ROOT / "docs" / "validation" / "cross-engine.md"
WRITER = "python bench/validate_cross_engine.py"
AT_STRAIN = 0.05  # the curve points tests/test_cross_engine.py compares


def _fmt(value: float, scale: float = 1.0, sign: bool = False) -> str:
    if value is None or not isinstance(value, (int, float)) or not math.isfinite(value):
        return "–"
    return f"{value * scale:{'+' if sign else ''}.4g}"


def _rel(value: float) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{100 * value:+.2f} %"


def _at(run_dir: Path, column: str, eps_a: float) -> float:
    table = pd.read_csv(run_dir / "results.csv")
    shear = table[table["stage"] == "shear"]
    return float(np.interp(eps_a, shear["eps_a"], shear[column]))


def page_body(spec: Path, runs: dict[str, Path], report: dict) -> list[str]:
    """The page below the stamp: the runs, the metric table, the curve points."""
    ref, other = ENGINES
    by_key: dict[str, dict[str, dict]] = {}
    for row in report["metrics"]:
        by_key.setdefault(row["metric"], {})[row["engine"]] = row
    info = {r["engine"]: r for r in report["runs"]}
    plans = {e: json.loads((runs[e] / "plan.json").read_text()) for e in ENGINES}
    lines = [
        f"Both engines run `{spec.relative_to(ROOT) if spec.is_relative_to(ROOT) else spec}` from the same packing "
        f"file: {plans[ref]['n_particles']} grains (LIGGGHTS) and {plans[other]['n_particles']} (YADE), time "
        f"step {plans[ref]['timestep']:.4g} s and {plans[other]['timestep']:.4g} s. Differences are YADE − LIGGGHTS; "
        "relative ones are over |LIGGGHTS| (the conventions of `ctt compare`, docs/reports.md). Metric definitions: "
        "[outputs.md](../outputs.md#summaryjson).",
        "",
        "| run | engine | solver | shear rows | solver time (s) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for engine in ENGINES:
        r = info[engine]
        lines.append(f"| `{Path(r['path']).name}` | {engine} | {r['solver_version'] or '–'} | {r['n_shear_rows']} | "
                     f"{_fmt(r['solver_seconds'])} |")
    lines += ["", "## Summary metrics", "",
              "| metric | unit | LIGGGHTS | YADE | YADE − LIGGGHTS | relative |", "| --- | --- | --- | --- | --- | --- |"]
    for key, rows in by_key.items():
        description, unit, scale = METRICS.get(key, (key, "", 1.0))
        a, b = rows.get(ref), rows.get(other)
        if a is None or b is None:
            continue
        lines.append(f"| {description} (`{key}`) | {unit} | {_fmt(a['value'], scale)} | {_fmt(b['value'], scale)} | "
                     f"{_fmt(b['abs_diff'], scale, sign=True)} | {_rel(b['rel_diff'])} |")
    q = {e: _at(runs[e], "q", AT_STRAIN) for e in ENGINES}
    ev = {e: _at(runs[e], "eps_v", AT_STRAIN) for e in ENGINES}
    lines += ["", f"## On the curves at εa = {100 * AT_STRAIN:g} %", "",
              "Interpolated on the shear rows, as `tests/test_cross_engine.py` checks them (its tolerances are "
              "in the test).", "",
              "| quantity | unit | LIGGGHTS | YADE | YADE − LIGGGHTS | relative |", "| --- | --- | --- | --- | --- | --- |",
              f"| q | kPa | {_fmt(q[ref], 1e-3)} | {_fmt(q[other], 1e-3)} | {_fmt(q[other] - q[ref], 1e-3, True)} | "
              f"{_rel((q[other] - q[ref]) / abs(q[ref]) if q[ref] else float('nan'))} |",
              f"| εv | % | {_fmt(ev[ref], 100)} | {_fmt(ev[other], 100)} | {_fmt(ev[other] - ev[ref], 100, True)} | "
              "– (compared in absolute terms) |"]
    if report["warnings"]:
        lines += ["", "Warnings of the comparison:", ""] + [f"- {w}" for w in report["warnings"]]
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=WRITER, description=__doc__.split("\n")[0])
    parser.add_argument("--spec", type=Path, default=ROOT / "configs" / "cross_engine.yaml")
    parser.add_argument("--runs-dir", type=Path, default=ROOT / "runs" / "validate-cross-engine")
    parser.add_argument("--page", type=Path, default=PAGE, help="the page to write")
    parser.add_argument("--reuse", action="store_true", help="reuse finished identical runs instead of rerunning")
    args = parser.parse_args(argv)
    command = " ".join([WRITER, *(argv if argv is not None else sys.argv[1:])])
    stamp = provenance.collect(ROOT, command=command)  # the code that runs: taken before the runs
    start = time.perf_counter()
    with sigterm_stops_solvers():  # a killed script stops its solver; the status says why
        runs = {e: run_spec(args.spec, args.runs_dir, engine=e, force=not args.reuse, quiet=True).path
                for e in ENGINES}
    report = build_report([runs[e] for e in ENGINES], out_dir=args.runs_dir / "compare")
    solvers = {r["engine"]: str(r["solver_version"] or "unknown") for r in report["runs"]}
    stamp = provenance.Provenance.from_dict({**stamp.to_dict(), "solvers": solvers})
    extra = [("wall time", f"{time.perf_counter() - start:.0f} s for both runs and the comparison"),
             ("runs", "reused where finished (--reuse)" if args.reuse else "fresh (--force)")]
    page = provenance.write_page(args.page, "Cross-engine agreement: LIGGGHTS against YADE", WRITER,
                                 page_body(args.spec.resolve(), runs, report), stamp, extra)
    print(f"wrote {page}; comparison report in {args.runs_dir / 'compare' / 'report.html'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
