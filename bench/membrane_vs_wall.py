"""Membrane against rigid Lamé wall on the same packings, over several packing seeds (issue:
flexible membrane, "membrane and Lamé-wall runs agree on the initial modulus and on peak q within
15 %").

For each engine and seed, configs/smoke_membrane.yaml runs with the membrane and with the soft
Lamé wall of configs/smoke.yaml in its place (specio.membrane_and_wall: identical up to the
installation of the membrane). Prints per seed E_i, E50, peak q and q at 5 % for both, their
ratios membrane / wall, and the mean and standard deviation of each ratio over the seeds: one seed
of a 389-grain sample is not enough to tell a boundary effect from packing scatter.

Usage: python bench/membrane_vs_wall.py [--engines liggghts yade] [--seeds 7 8 9 10 11] [--runs-dir DIR]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from bench_membrane import CONFIG, same_packing_pair  # noqa: E402
from orchestrator.api import run_loaded  # noqa: E402
from orchestrator.spec.loading import load_spec, rebuild  # noqa: E402

KEYS = ("youngs_modulus_initial", "youngs_modulus_e50", "peak_q", "q_at_5pct")


def measures(run_dir: Path) -> dict[str, float]:
    summary = json.loads((run_dir / "summary.json").read_text())
    table = pd.read_csv(run_dir / "results.csv")
    shear = table[table["stage"] == "shear"]
    out = {key: float(summary[key]) for key in KEYS[:3]}
    out["q_at_5pct"] = float(np.interp(0.05, shear["eps_a"], shear["q"]))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engines", nargs="+", default=["liggghts", "yade"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[7, 8, 9, 10, 11])  # tests/test_membrane_vs_wall.py's
    parser.add_argument("--runs-dir", type=Path, default=None)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = args.runs_dir or Path(tmp)
        for engine in args.engines:
            ratios: dict[str, list[float]] = {key: [] for key in KEYS}
            for seed in args.seeds:
                spec = rebuild(load_spec(CONFIG), {"engine": engine, "seed": seed})
                got = {}
                for label, member in zip(("membrane", "wall"), same_packing_pair(spec)):
                    got[label] = measures(run_loaded(member, root, quiet=True).path)
                print(f"{engine} seed {seed}: " + ", ".join(
                    f"{key} {got['membrane'][key]:.4g} / {got['wall'][key]:.4g}" for key in KEYS))
                for key in KEYS:
                    ratios[key].append(got["membrane"][key] / got["wall"][key])
            for key in KEYS:
                values = ratios[key]
                spread = statistics.stdev(values) if len(values) > 1 else float("nan")
                print(f"  {engine} {key}: membrane / wall = {statistics.mean(values):.3f} ± {spread:.3f} "
                      f"(per seed {', '.join(f'{v:.3f}' for v in values)})")


if __name__ == "__main__":
    main()
