"""Cost of the flexible membrane (issue: flexible membrane), measured side by side in one run.

For each engine, configs/smoke_membrane.yaml runs twice: with the membrane, and with the rigid Lamé
wall in its place (configs/smoke.yaml's soft Lamé wall, which is also the membrane run's isotropic wall),
everything else equal. From the shear stage only
(LIGGGHTS: the "Loop time" of its runs; YADE: the CTT_CLOCK lines at the stage boundaries):

- grain-steps/s (sample grains x shear steps / s) with and without the membrane, and their ratio;
- the membrane's share of the cost per step, 1 - t_wall / t_membrane;
- E_i and peak q with the membrane and with the wall (the same packing);
- the wall time of the seed-000-scale membrane test (2902 grains, ratio 40: 13158 membrane
  spheres, configs/seed000_lame.yaml with the membrane), extrapolated from the measured per-step
  cost: t_step = a N_grains + b N_membrane (a from the wall run, b from the difference), times the
  seed test's shear steps from its plan (generation and isotropic stages excluded).

Usage: python bench/bench_membrane.py
"""

from __future__ import annotations

import json
import re
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import run_loaded  # noqa: E402
from orchestrator.plan.membrane import membrane_setup  # noqa: E402
from orchestrator.plan.build import make_plan  # noqa: E402
from orchestrator.spec.loading import load_spec, membrane_and_wall, parse_spec, rebuild, spec_to_dict  # noqa: E402

CONFIG = ROOT / "configs" / "smoke_membrane.yaml"
SMOKE = ROOT / "configs" / "smoke.yaml"
SEED = ROOT / "configs" / "seed000_lame.yaml"
_LOOP = re.compile(r"Loop time of (\S+) on \d+ procs for (\d+) steps")
_CLOCK = re.compile(r"CTT_CLOCK step (\d+) wall (\S+)")


def shear_cost(stdout: str, engine: str) -> tuple[float, int]:
    """(seconds, steps) of the shear stage."""
    tail = stdout[stdout.index("CTT_STAGE shear"):]
    if engine == "liggghts":
        loops = [(float(t), int(n)) for t, n in _LOOP.findall(tail)]
        return sum(t for t, _ in loops), sum(n for _, n in loops)
    clocks = [(int(s), float(w)) for s, w in _CLOCK.findall(tail)]
    (s0, w0), (s1, w1) = clocks[0], clocks[-1]
    return w1 - w0, s1 - s0


def same_packing_pair(spec):
    """(membrane spec, wall spec): the membrane run's isotropic wall and the wall run's wall are both
    configs/smoke.yaml's soft Lamé wall (near-constant confinement), so the two runs are identical
    up to the installation of the membrane."""
    return membrane_and_wall(spec, load_spec(SMOKE))


def main() -> None:
    base = load_spec(CONFIG)
    seed_data = spec_to_dict(load_spec(SEED))
    seed_data["boundary"] = {"type": "membrane", "ratio": 40.0, "isotropic_wall": seed_data["boundary"]}
    seed_membrane = parse_spec(seed_data, "seed 000 with the membrane")
    seed_plan = make_plan(seed_membrane)
    seed_nodes = membrane_setup(seed_membrane, seed_plan).lattice.n_nodes
    print(f"seed-000 scale: {seed_plan.n_particles} grains, {seed_nodes} membrane spheres, "
          f"{seed_plan.shear_steps} shear steps")
    with tempfile.TemporaryDirectory() as tmp:
        for engine in ("liggghts", "yade"):
            spec = rebuild(base, {"engine": engine})
            costs, summaries = {}, {}
            for label, member in zip(("membrane", "wall"), same_packing_pair(spec)):
                run = run_loaded(member, Path(tmp), quiet=True)
                seconds, steps = shear_cost((run.path / "stdout.txt").read_text(), engine)
                costs[label] = seconds / steps
                summaries[label] = json.loads((run.path / "summary.json").read_text())
            plan = make_plan(spec)
            nodes = membrane_setup(spec, plan).lattice.n_nodes
            grains = plan.n_particles
            a = costs["wall"] / grains
            b = (costs["membrane"] - costs["wall"]) / nodes
            share = 1 - costs["wall"] / costs["membrane"]
            seed_step = a * seed_plan.n_particles + b * seed_nodes
            print(f"{engine}: {grains} grains, {nodes} membrane spheres")
            print(f"  grain-steps/s: membrane {grains / costs['membrane']:.3g}, wall {grains / costs['wall']:.3g}, "
                  f"ratio {costs['wall'] / costs['membrane']:.2f}")
            print(f"  all-body steps/s with the membrane: {(grains + nodes) / costs['membrane']:.3g}")
            print(f"  membrane share of the cost per step: {100 * share:.0f} %")
            print(f"  per step: {1e6 * a:.2f} us per grain, {1e6 * b:.2f} us per membrane sphere")
            for key in ("youngs_modulus_initial", "peak_q"):
                m, w = summaries["membrane"][key], summaries["wall"][key]
                print(f"  {key}: membrane {m:.4g}, Lamé wall {w:.4g}, ratio {m / w:.3f}")
            print(f"  seed-000 membrane shear stage, extrapolated: {seed_step * seed_plan.shear_steps / 3600:.1f} h "
                  f"({1e3 * seed_step:.2f} ms per step)")


if __name__ == "__main__":
    main()
