"""Coverage of the diagnosis's 95 % intervals on an analytic stand-in for the DEM with known truths:
writes docs/validation/intervals.md.

    python bench/validate_intervals.py [--quick] [--page docs/validation/intervals.md]

Each case hides a rolling resistance (several strengths) with a sliding friction (several values)
in "measured" curves of the analytic stand-in of tests/diagnose_curves.py (a saturating
triaxial-like response whose friction and rolling resistance trade off, with correlated noise of
its own per spec), or hides nothing (null cases), and runs the whole `ctt diagnose` workflow on
it with the solver replaced by the stand-in. For every case whose effect is named correctly the
page counts the fitted parameters whose true value lies inside the reported 95 % interval, and,
beside it, within 1.96 local standard errors (what the report gave before the intervals), and
what the intervals cost in runs. Issue 22 asks for at least 90 % coverage. No solver runs: the
real-solver check is tests/test_diagnose_solver.py (hidden rolling resistance on the smoke
sample, both parameters inside their intervals).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional
from unittest import mock

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench._pages import fmt  # noqa: E402
from orchestrator.core import provenance  # noqa: E402
from orchestrator.diagnose import workflow  # noqa: E402
from orchestrator.spec.loading import load_spec  # noqa: E402
from tests.diagnose_curves import AnalyticEvaluator, measured_files  # noqa: E402

PAGE = ROOT / "docs" / "validation" / "intervals.md"
WRITER = "python bench/validate_intervals.py"
SPEC = ROOT / "configs" / "smoke.yaml"
ROLLING = (0.04, 0.08, 0.12, 0.16)
FRICTION = (0.3, 0.45, 0.6)
TRUTH_SEEDS = (999, 1999)  # two noise realisations of every truth
TARGET = 0.90  # issue 22: the truth inside the 95 % interval for at least 90 % of the fitted parameters


@dataclass(frozen=True)
class Case:
    rolling: float  # 0: no hidden effect
    friction: float
    seed: int

    @property
    def label(self) -> str:
        return f"μr {self.rolling:g}, μ {self.friction:g}, noise {self.seed}"


def cases(quick: bool) -> list[Case]:
    seeds = TRUTH_SEEDS[:1] if quick else TRUTH_SEEDS
    rolling = ROLLING[::2] if quick else ROLLING
    out = [Case(r, f, s) for s in seeds for r in rolling for f in FRICTION]
    return out + [Case(0.0, f, s) for s in seeds for f in FRICTION]


def run_case(case: Case, base, folder: Path, interval_checks: int) -> dict:
    folder.mkdir(parents=True)
    files = measured_files(folder, base, case.rolling, case.friction, seed=case.seed)
    options = workflow.Options(gap_seeds=4, interval_checks=interval_checks)
    start = time.perf_counter()
    with mock.patch.object(workflow, "Evaluator", AnalyticEvaluator), \
            mock.patch.object(workflow, "_slowest", lambda predictions: 1.0):
        result = workflow.diagnose(base, files, folder / "runs", options)
    expected = ["rolling_resistance"] if case.rolling else []
    truth = {"friction": case.friction, "stiffness": base.contact.kn, "rolling_friction": case.rolling}
    rows = []
    if result.accepted == expected and result.intervals is not None:
        for name, interval in result.intervals.intervals.items():
            value, se = result.theta_final[name], result.final_stderr.get(name)
            rows.append({"name": name, "truth": truth[name], "value": value, "low": interval.low,
                         "high": interval.high, "inside": interval.covers(truth[name]),
                         "within_se": se is not None and abs(value - truth[name]) <= 1.96 * se, "se": se})
    return {"case": case, "named": result.accepted, "correct": result.accepted == expected, "rows": rows,
            "runs": result.runs.get("started", 0), "checks": result.intervals.checks if result.intervals else 0,
            "regions": len(result.intervals.regions) if result.intervals else 0,
            "seconds": time.perf_counter() - start}


def page_body(results: list[dict], runs_without: Optional[dict[Case, int]]) -> list[str]:
    rows = [r for res in results for r in res["rows"]]
    inside, within, n = sum(r["inside"] for r in rows), sum(r["within_se"] for r in rows), len(rows)
    correct = sum(res["correct"] for res in results)
    body = [
        "The diagnosis's 95 % intervals (docs/diagnosis.md, step 8) on an analytic stand-in for the DEM "
        "(tests/diagnose_curves.py: friction and rolling resistance trade off, correlated noise per spec) with "
        f"known truths: rolling resistance {', '.join(f'{r:g}' for r in sorted({res['case'].rolling for res in results} - {0.0}))}"
        f" hidden with sliding friction {', '.join(f'{f:g}' for f in FRICTION)}, each with "
        f"{len({res['case'].seed for res in results})} noise realisations, and null cases (nothing hidden). "
        "The whole `ctt diagnose` workflow runs on each, the solver replaced by the stand-in.", "",
        f"- effect named correctly: {correct} of {len(results)} cases",
        f"- true value inside the reported 95 % interval: **{inside} of {n}** fitted parameters of the correctly "
        f"named cases ({fmt(inside / n if n else float('nan'), 100, 3)} %; issue 22 asks {TARGET:.0%})",
        f"- within 1.96 local standard errors (what the report gave before): {within} of {n} "
        f"({fmt(within / n if n else float('nan'), 100, 3)} %)",
    ]
    if runs_without:
        ratios = [res["runs"] / runs_without[res["case"]] for res in results if runs_without.get(res["case"])]
        if ratios:
            body.append(f"- cost: runs per diagnosis with the intervals' check batch against without "
                        f"(`interval_checks` 0), mean {fmt(sum(ratios) / len(ratios), 1, 3)} "
                        f"(range {fmt(min(ratios), 1, 3)}-{fmt(max(ratios), 1, 3)}) over {len(ratios)} cases")
    body += ["", "| case | named | parameter | truth | fitted | 95 % interval | inside | ± 1.96 s.e. covers |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for res in results:
        named = ", ".join(res["named"]) or "none"
        if not res["rows"]:
            body.append(f"| {res['case'].label} | {named} (wrong) | | | | | | |")
        for r in res["rows"]:
            body.append(f"| {res['case'].label} | {named} | {r['name']} | {fmt(r['truth'], 1, 3)} | "
                        f"{fmt(r['value'], 1, 3)} | [{fmt(r['low'], 1, 3)}, {fmt(r['high'], 1, 3)}] | "
                        f"{'yes' if r['inside'] else '**no**'} | {'yes' if r['within_se'] else 'no'} |")
    body += ["", f"Runs per case (stand-in evaluations): {', '.join(str(res['runs']) for res in results)}; "
             f"check runs of the intervals: {', '.join(str(res['checks']) for res in results)}."]
    return body


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog=WRITER, description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="half the strengths, one noise realisation")
    parser.add_argument("--no-cost", action="store_true", help="skip the rerun without the check batch")
    parser.add_argument("--interval-checks", type=int, default=workflow.Options.interval_checks,
                        help="batches of check runs (the diagnosis's Options.interval_checks)")
    parser.add_argument("--rolling", type=float, nargs="+", help="only these hidden strengths (and the null cases)")
    parser.add_argument("--page", type=Path, default=PAGE)
    args = parser.parse_args(argv)
    stamp = provenance.collect(ROOT, command=" ".join([WRITER, *(argv if argv is not None else sys.argv[1:])]))
    base = load_spec(SPEC)
    start = time.perf_counter()
    results, runs_without = [], {}
    with tempfile.TemporaryDirectory(prefix="ctt-intervals-") as tmp:
        chosen = [c for c in cases(args.quick) if not args.rolling or c.rolling in args.rolling or not c.rolling]
        for i, case in enumerate(chosen):
            res = run_case(case, base, Path(tmp) / f"c{i}", interval_checks=args.interval_checks)
            results.append(res)
            print(f"{case.label}: named {res['named'] or 'none'}; "
                  + ", ".join(f"{r['name']} {r['truth']:.3g} in [{r['low']:.3g}, {r['high']:.3g}]: {r['inside']}"
                              for r in res["rows"]) + f" ({res['seconds']:.0f} s)", flush=True)
            if not args.no_cost:
                runs_without[case] = run_case(case, base, Path(tmp) / f"c{i}-0", interval_checks=0)["runs"]
    extra = [("wall time", f"{time.perf_counter() - start:.0f} s")]
    page = provenance.write_page(args.page, "Coverage of the diagnosis's 95 % intervals", WRITER,
                                 page_body(results, runs_without), stamp, extra)
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
