"""Cost of bonds: particle-steps per second of a bonded run against the same run unbonded, in each
engine, measured side by side in one run (figures as ratios).

The bonded smoke sample (configs/smoke_bonded.yaml for LIGGGHTS, smoke_bonded_yade.yaml for
YADE) and the same spec without contact.bond, each run REPEATS times with ``ctt run --force``;
the fastest run of each side counts (the runs are short, so start-up and the other core's load
would otherwise decide the ratio). A run's rate is grains x time steps over the solver process's
own wall time (status.json ``solver_seconds``), the steps from the last row of table_shear.txt.

Usage: python bench/bench_bonds.py [--repeats N]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import run_spec  # noqa: E402
from orchestrator.engines import contract  # noqa: E402
from orchestrator.parse.table import read_raw_table  # noqa: E402
from bench.validate_bonds import unbonded  # noqa: E402  (the same spec without its bonds)

CONFIGS = {"liggghts": ROOT / "configs" / "smoke_bonded.yaml", "yade": ROOT / "configs" / "smoke_bonded_yade.yaml"}
REPEATS = 3


def rate(spec: Path, runs: Path, engine: str) -> tuple[float, int, int, float, int]:
    """(particle-steps/s, grains, steps, solver seconds, bonds installed) of one fresh run."""
    run = run_spec(spec, runs, engine=engine, quiet=True, force=True)
    status = json.loads((run.path / "status.json").read_text())
    seconds = float(status["solver_seconds"])
    steps = int(read_raw_table(run.path / contract.TABLE_SHEAR)["step"].iloc[-1])
    grains = int(json.loads((run.path / contract.PLAN_JSON).read_text())["n_particles"])
    bonds_json = run.path / "bonds.json"
    bonds = int(json.loads(bonds_json.read_text())["count"]) if bonds_json.exists() else 0
    return grains * steps / seconds, grains, steps, seconds, bonds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=REPEATS)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="ctt-bench-bonds-") as scratch:
        runs = Path(scratch)
        for engine, config in CONFIGS.items():
            plain = unbonded(config, runs)
            best: dict[str, tuple[float, int, int, float, int]] = {}
            for _ in range(args.repeats):  # interleaved, so that both sides see the same machine
                for side, spec in (("bonded", config), ("unbonded", plain)):
                    measured = rate(spec, runs, engine)
                    if side not in best or measured[0] > best[side][0]:
                        best[side] = measured
            b, u = best["bonded"], best["unbonded"]
            print(f"{engine}: {config.name}, {b[1]} grains, {b[4]} bonds: particle-steps/s bonded {b[0]:.3g} ({b[2]} steps, "
                  f"{b[3]:.2f} s), unbonded {u[0]:.3g} ({u[2]} steps, {u[3]:.2f} s): bonded/unbonded "
                  f"{b[0] / u[0]:.2f} (fastest of {args.repeats} each)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
