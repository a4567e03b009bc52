"""Speed of a periodic-cell run in each engine, measured side by side in one run (figures as ratios).

Particle-steps/s of ctt's run (`ctt run`, the solver process's own wall time) against a plain
run of the same engine with the same grains (the run's isotropic packing) in the same periodic
cell, the same contact law and the same number of steps, the cell shortened at a constant rate,
with no servo, no table and no dump. Both are timed as whole solver processes, start-up included.
LIGGGHTS' plain deck takes the contact-law lines of ctt's deck; YADE's plain script builds its
scene with ctt's own driver (triaxial.setup) and then removes the sampler.

Each side runs REPEATS times and the fastest counts (the runs are short, so start-up and the
other core's load would otherwise decide the ratio).

Usage: python bench/bench_periodic.py [config]   (default configs/cross_engine_periodic.yaml)
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import run_spec  # noqa: E402
from orchestrator.engines import contract, engine  # noqa: E402
from orchestrator.parse.dumps import read_dump  # noqa: E402
from orchestrator.parse.table import read_raw_table  # noqa: E402

REPEATS = 3
LAW_LINE = re.compile(r"^(fix m_|hard_particles|pair_style|pair_coeff|timestep)")
PLAIN_DECK = """units si
atom_style granular
atom_modify map array sort 0 0.0
boundary p p p
newton off
communicate single vel yes
read_data particles.data
neighbor {skin} bin
neigh_modify delay 0 binsize {binsize}
{law}
fix integr all nve/sphere
fix cell all deform 1 z erate {rate} remap v
thermo {steps}
run {steps}
"""
PLAIN_SCRIPT = """import sys, os
sys.path.insert(0, os.getcwd())
import triaxial as T
from yade import O, PyRunner, Matrix3
T.setup()
O.engines = [e for e in O.engines if not isinstance(e, PyRunner)]
O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, {rate})
O.run({steps}, True)
sys.stdout.flush()
os._exit(0)
"""


def isotropic_state(run_dir: Path) -> tuple[list[list[float]], list[float]]:
    """The grains ([x, y, z, r, type]) and the cell's sides at the end of the isotropic stage."""
    grains = read_dump(run_dir / contract.ISOTROPIC_DUMP).sort_values("id")
    cell = read_raw_table(run_dir / contract.TABLE_SHEAR, contract.PERIODIC_RAW_COLUMNS).iloc[0]
    rows = grains[["x", "y", "z", "radius", "type"]].to_numpy().tolist()
    return rows, [float(cell["lx"]), float(cell["ly"]), float(cell["lz"])]


def timed(argv: list[str], cwd: Path, env: dict[str, str]) -> float:
    start = time.perf_counter()
    subprocess.run(argv, cwd=cwd, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def plain_liggghts(run_dir: Path, steps: int) -> float:
    plan = json.loads((run_dir / contract.PLAN_JSON).read_text())
    law = "\n".join(line for line in (run_dir / "in.triaxial").read_text().splitlines()
                    if LAW_LINE.match(line) and "coefficientFriction" not in line)
    friction = [line for line in (run_dir / "in.triaxial").read_text().splitlines()
                if line.startswith("fix m_mu")][-1]  # the shear stage's friction
    grains, sides = isotropic_state(run_dir)
    density = float(yaml.safe_load((run_dir / "spec.yaml").read_text())["particles"]["density"])
    data = ["plain", "", f"{len(grains)} atoms", f"{plan['n_types']} atom types", "",
            f"0.0 {sides[0]!r} xlo xhi", f"0.0 {sides[1]!r} ylo yhi", f"0.0 {sides[2]!r} zlo zhi", "", "Atoms", ""]
    data += [f"{i + 1} {int(t)} {2 * r!r} {density!r} {x % sides[0]!r} {y % sides[1]!r} {z % sides[2]!r}"
             for i, (x, y, z, r, t) in enumerate(grains)]
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "particles.data").write_text("\n".join(data) + "\n")
        Path(tmp, "in.plain").write_text(PLAIN_DECK.format(
            skin=plan["skin"], binsize=plan["neighbor_bin"], law=law + "\n" + friction, rate=-plan["strain_rate"],
            steps=steps))
        command = engine("liggghts").command(deck="in.plain")
        return timed(command.argv, Path(tmp), command.environment())


def plain_yade(run_dir: Path, steps: int) -> float:
    plan = json.loads((run_dir / contract.PLAN_JSON).read_text())
    grains, sides = isotropic_state(run_dir)
    with tempfile.TemporaryDirectory() as tmp:
        for path in run_dir.glob("*.py"):
            shutil.copy(path, tmp)
        params = json.loads((run_dir / "params.json").read_text())
        params["grains"] = [[x, y, z, r, int(t) - 1] for x, y, z, r, t in grains]
        params["cell"] = sides
        Path(tmp, "params.json").write_text(json.dumps(params))
        Path(tmp, "plain.py").write_text(PLAIN_SCRIPT.format(rate=-plan["strain_rate"], steps=steps))
        yade = engine("yade")
        return timed([yade.find(), "-n", "-x", "plain.py"], Path(tmp), yade.command().environment())


def steps_run(run_dir: Path) -> int:
    """The time steps of the whole run: the last row of the shear table."""
    return int(read_raw_table(run_dir / contract.TABLE_SHEAR, contract.PERIODIC_RAW_COLUMNS)["step"].iloc[-1])


def main() -> None:
    config = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "configs" / "cross_engine_periodic.yaml"
    plain = {"liggghts": plain_liggghts, "yade": plain_yade}
    with tempfile.TemporaryDirectory() as runs:
        for name, plain_run in plain.items():
            ours_seconds = []
            for _ in range(REPEATS):
                run = run_spec(config, Path(runs), engine=name, quiet=True, force=True)
                ours_seconds.append(json.loads((run.path / "status.json").read_text())["solver_seconds"])
            n = json.loads((run.path / contract.PLAN_JSON).read_text())["n_particles"]
            steps = steps_run(run.path)
            ours = n * steps / min(ours_seconds)
            theirs = n * steps / min(plain_run(run.path, steps) for _ in range(REPEATS))
            print(f"{name}: {config.name}, {n} grains, {steps} steps: particle-steps/s ctt {ours:.3g}, plain "
                  f"{theirs:.3g}, ratio {ours / theirs:.2f} (target >= 0.85; fastest of {REPEATS} each)")


if __name__ == "__main__":
    main()
