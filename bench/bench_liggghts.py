"""Speed of a LIGGGHTS triaxial run, measured side by side in one run (figures as ratios).

(a) particle-steps/s of ctt's deck against a plain LIGGGHTS deck with the same particles,
    contact law and number of steps (fixed primitive walls, no control, no output);
(b) `ctt run` wall time over the solver's own wall time;
(c) dump parsing speed (bench_parse.py, run here too);
(d) shear-stage steps against the quasi-static floor N = εa sqrt(k/(σ3 d)) / (I α), and the
    share of all steps spent before shear.

Usage: python bench/bench_liggghts.py [config]   (default configs/smoke.yaml)
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import run_spec  # noqa: E402
from orchestrator.engines import engine  # noqa: E402
from orchestrator.spec.loading import load_spec  # noqa: E402

PLAIN_DECK = """units si
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
read_data particles.data
neighbor {skin} bin
neigh_modify delay 0
{material}
pair_style gran model hooke/stiffness tangential history absolute_damping on limitForce on
pair_coeff * *
timestep {dt}
fix integr all nve/sphere
fix wz0 all wall/gran model hooke/stiffness tangential history primitive type {wt} zplane {zlo} absolute_damping on limitForce on
fix wz1 all wall/gran model hooke/stiffness tangential history primitive type {wt} zplane {zhi} absolute_damping on limitForce on
fix wc all wall/gran model hooke/stiffness tangential history primitive type {wt} zcylinder {r} 0.0 0.0 absolute_damping on limitForce on
thermo {steps}
run {steps}
"""


def total_steps(log: str) -> int:
    steps = [int(m.group(1)) for m in re.finditer(r"^\s+(\d+)\s+\d+\s", log, re.MULTILINE)]
    return max(steps)


def plain_deck_seconds(run_dir: Path, steps: int) -> float:
    """Wall time of the plain deck on the isotropic packing of the run, same steps."""
    plan = json.loads((run_dir / "plan.json").read_text())
    deck = (run_dir / "in.triaxial").read_text()
    material = "\n".join(line for line in deck.splitlines()
                         if line.startswith("fix m_") and "coefficientFriction" not in line or
                         line.startswith("fix m_mu"))
    material = "\n".join(dict.fromkeys(material.splitlines()))
    lines = (run_dir / "isotropic.dump").read_text().splitlines()
    n = int(lines[3])
    atoms = [ln.split() for ln in lines[9:9 + n]]
    box = plan["box"]
    data = ["plain", "", f"{n} atoms", f"{plan['n_types']} atom types", "",
            f"{box[0]} {box[1]} xlo xhi", f"{box[2]} {box[3]} ylo yhi", f"{box[4]} {box[5]} zlo zhi", "", "Atoms", ""]
    data += [f"{a[0]} {a[1]} {2 * float(a[5])!r} {load_density(run_dir)!r} {a[2]} {a[3]} {a[4]}" for a in atoms]
    zs = [float(a[4]) for a in atoms]
    radius = max(math.hypot(float(a[2]), float(a[3])) + float(a[5]) for a in atoms)
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "particles.data").write_text("\n".join(data) + "\n")
        Path(tmp, "in.plain").write_text(PLAIN_DECK.format(
            skin=plan["skin"], material=material, dt=plan["timestep"], wt=plan["wall_type"], zlo=min(zs) - 0.01 * radius,
            zhi=max(zs) + 0.01 * radius, r=radius, steps=steps))
        # launched the way ctt launches its deck (same environment), so that (a) compares decks
        command = engine("liggghts").command(deck="in.plain")
        start = time.perf_counter()
        subprocess.run(command.argv, cwd=tmp, check=True, env=command.environment(),
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - start


def load_density(run_dir: Path) -> float:
    import yaml

    return float(yaml.safe_load((run_dir / "spec.yaml").read_text())["particles"]["density"])


def main() -> None:
    config = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "configs" / "smoke.yaml"
    spec = load_spec(config)
    with tempfile.TemporaryDirectory() as runs:
        start = time.perf_counter()
        run = run_spec(config, Path(runs), quiet=True, force=True)
        wall = time.perf_counter() - start
        status = json.loads((run.path / "status.json").read_text())
        plan = json.loads((run.path / "plan.json").read_text())
        steps = total_steps((run.path / "log.liggghts").read_text())
        plain = plain_deck_seconds(run.path, steps)
        n = plan["n_particles"]
        ours_rate = n * steps / status["solver_seconds"]
        plain_rate = n * steps / plain
        print(f"config: {config.name}, {n} particles, {steps} steps in all")
        print(f"(a) particle-steps/s: ctt deck {ours_rate:.3g}, plain deck {plain_rate:.3g}, "
              f"ratio {ours_rate / plain_rate:.2f} (target >= 0.9)")
        print(f"(b) ctt run wall time {wall:.2f} s / solver wall time {status['solver_seconds']:.2f} s = "
              f"{wall / status['solver_seconds']:.3f} (target <= 1.05)")
        c = spec.contact
        k = c.kn if c.law == "linear" else plan["stiffness_ref"]
        floor = (spec.stages.shear.target_axial_strain * math.sqrt(k / (spec.stages.isotropic.sigma3 * plan["d_mean"]))
                 / (plan["inertia_number"] * spec.numerics.timestep_fraction))
        print(f"(d) shear steps {plan['shear_steps']} / quasi-static floor {floor:.0f} = "
              f"{plan['shear_steps'] / floor:.3f} (target <= 1.1); preparation share "
              f"{(steps - plan['shear_steps']) / steps:.1%} of all steps (target < 25 %)")
    subprocess.run([sys.executable, str(ROOT / "bench" / "bench_parse.py")], check=True)


if __name__ == "__main__":
    main()
