"""Speed of a test series, measured side by side in one run (figures as ratios).

(a) wall time of a three-member series with --workers 2 against the same series run one member
    after another (--workers 1), both forced to run every member (target: >= 1.7x faster on a
    2-core machine);
(b) the time the analysis of the finished series takes (`ctt report`: Mohr-Coulomb, elastic
    parameters, grain-scale analysis with 10^7 Monte Carlo points per snapshot, figures, HTML)
    against the time its solver runs took (target: < 2 %); also with 10^6 points.

Usage: python bench/bench_series.py [config]   (default configs/smoke.yaml)
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.report.series_report import build_report  # noqa: E402
from orchestrator.series.sweep import load_series, run_series  # noqa: E402

SIGMA3 = [60e3, 100e3, 140e3]


def timed_series(config: Path, runs: Path, workers: int) -> tuple[float, Path]:
    series = load_series(config, sweep={"stages.isotropic.sigma3": SIGMA3})
    start = time.perf_counter()
    out = run_series(series, runs, workers=workers, force=True, quiet=True)
    return time.perf_counter() - start, out


def main() -> None:
    config = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "configs" / "smoke.yaml"
    with tempfile.TemporaryDirectory() as tmp:
        serial, _ = timed_series(config, Path(tmp) / "serial", 1)
        parallel, out = timed_series(config, Path(tmp) / "parallel", 2)
        record = json.loads((out / "series.json").read_text())
        solver = sum(json.loads((Path(m["run_dir"]) / "status.json").read_text())["solver_seconds"]
                     for m in record["members"])
        analysis = {}
        for points in (10**7, 10**6):
            start = time.perf_counter()
            build_report(out, Path(tmp) / f"report-{points}", mc_points=points)
            analysis[points] = time.perf_counter() - start
    print(f"config: {config.name}, 3 members (sigma3 = {', '.join(f'{s / 1e3:g}' for s in SIGMA3)} kPa)")
    print(f"(a) series wall time: --workers 1 {serial:.2f} s, --workers 2 {parallel:.2f} s, "
          f"speed-up {serial / parallel:.2f}x (target >= 1.7)")
    for points, seconds in analysis.items():
        print(f"(b) analysis (ctt report, {points:.0e} MC points) {seconds:.2f} s / solver {solver:.2f} s = "
              f"{100 * seconds / solver:.1f} % (target < 2 %)")


if __name__ == "__main__":
    main()
