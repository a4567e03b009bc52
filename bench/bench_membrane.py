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

``--seed-scale`` measures the issue's own figure instead, at seed 000's scale (2902 grains, ratio
40: about 14 000 membrane spheres), in both engines: the shear stage's cost per unit axial strain with
the membrane over the same with the Lamé wall, on a short strain interval (``--strain``, default
0.2 %) from the same consolidated packing (configs/packings/seed000_consolidated_packing.csv, the
grains of a seed-000 Lamé run at the end of its isotropic stage, with the walls that held them in
its .json; ``--record RUN`` writes both from such a run). The membrane's settling is cut at
``--settle-steps`` (its CTT_WARNING is expected): the cost of a shear step does not depend on
how far the settling got. Writes docs/validation/membrane-speed.md.
"""

from __future__ import annotations

import argparse
import json
import os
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
from orchestrator.core import provenance  # noqa: E402

CONFIG = ROOT / "configs" / "smoke_membrane.yaml"
SMOKE = ROOT / "configs" / "smoke.yaml"
SEED = ROOT / "configs" / "seed000_lame.yaml"
SEED_PACKING = ROOT / "configs" / "packings" / "seed000_consolidated_packing.csv"
SEED_WALLS = SEED_PACKING.with_suffix(".json")
SEED_PAGE = ROOT / "docs" / "validation" / "membrane-speed.md"
#: the issue's bound: the seed-000 membrane shear at most this many times the Lamé wall's cost per strain
SEED_BOUND = 3.0
WRITER = "python bench/bench_membrane.py"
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


def record_seed_packing(run_dir: Path) -> None:
    """configs/packings/seed000_consolidated_packing.csv and its walls (.json) from a seed-000
    Lamé run past its isotropic stage."""
    from orchestrator.parse.packing_export import export_packing

    packing = export_packing(run_dir, "isotropic")
    SEED_PACKING.write_text(packing.csv())
    SEED_WALLS.write_text(json.dumps({"diameter": packing.diameter, "height": packing.height,
                                      "sigma3": load_spec(run_dir / "spec.yaml").stages.isotropic.sigma3,
                                      "from_run": run_dir.name}, indent=1) + "\n")
    print(f"wrote {SEED_PACKING} ({len(packing.grains)} grains) and {SEED_WALLS.name}")


def seed_pair(engine: str, strain: float, settle_steps: int):
    """(membrane spec, Lamé wall spec) of seed 000 from the consolidated packing, sheared to ``strain``."""
    walls = json.loads(SEED_WALLS.read_text())
    data = spec_to_dict(load_spec(SEED))
    data.update(name="seed000_speed", engine=engine)
    data["particles"].pop("count", None)
    data["particles"].pop("porosity", None)
    data["sample"].update(diameter=walls["diameter"], height=walls["height"],
                          generation={"method": "file", "file": str(SEED_PACKING)})
    data["stages"]["isotropic"].update(sigma3=walls["sigma3"], max_steps=settle_steps)
    data["stages"]["shear"].update(target_axial_strain=strain, output_interval=strain / 4,
                                   snapshot_interval=strain)
    wall = parse_spec(data, "seed 000 with the Lamé wall")
    membrane = parse_spec(dict(data, boundary={"type": "membrane", "ratio": 40.0}), "seed 000 with the membrane")
    return membrane_and_wall(membrane, wall)


def seed_scale(strain: float, settle_steps: int, runs_dir: Path) -> None:
    """The seed-000 membrane shear's cost per unit strain over the Lamé wall's, both engines."""
    load_before = os.getloadavg()[0]
    runs_dir.mkdir(parents=True, exist_ok=True)
    rows, solvers, members = [], {}, {}
    for engine in ("liggghts", "yade"):
        cost = {}
        for label, member in zip(("membrane", "wall"), seed_pair(engine, strain, settle_steps)):
            run = run_loaded(member, runs_dir, quiet=True)
            solvers[engine] = json.loads((run.path / "status.json").read_text()).get("solver_version") or "unknown"
            members[label] = run.path
            stdout = (run.path / "stdout.txt").read_text()
            seconds, steps = shear_cost(stdout, engine)
            plan = json.loads((run.path / "plan.json").read_text())
            # the strain the platens imposed over those steps (both runs share the rate and the
            # time step); the table's last row can fall short of the end by up to an output interval
            strain_done = steps * plan["strain_rate"] * plan["timestep"]
            cost[label] = (seconds / strain_done, seconds, steps, strain_done, run.path.name)
            print(f"{engine} {label}: {seconds:.1f} s for {steps} shear steps, εa {100 * strain_done:.3f} %")
        ratio = cost["membrane"][0] / cost["wall"][0]
        rows.append((engine, cost, ratio))
        print(f"{engine}: membrane / Lamé wall cost per unit strain {ratio:.2f} (bound {SEED_BOUND:g})")
    lattice = json.loads((members["membrane"] / "membrane.json").read_text())  # the same in both engines
    stamp = provenance.collect(ROOT, solvers=solvers, command=" ".join([WRITER, *sys.argv[1:]]))
    extra = [("load", f"1-minute load average {load_before:.2f} at the start, {os.getloadavg()[0]:.2f} at the end "
                      f"(runs already finished in {runs_dir.name} are reused)")]
    body = ["Seed 000 (2902 grains, 36 x 80 mm, I = 1e-4) from the consolidated packing "
            f"`{SEED_PACKING.relative_to(ROOT)}`, sheared to εa = {100 * strain:g} %, once with the Lamé wall and "
            f"once with the flexible membrane (ratio 40: {len(lattice['theta'])} spheres, {len(lattice['bonds'])} "
            "bonds), one core each, the two runs of an engine one after the other under the same machine load "
            "(so the ratio stands even where the seconds do not). Cost: solver seconds of the shear stage per unit axial "
            f"strain. The membrane's settling is cut at {settle_steps} steps (its warning is expected): the "
            f"cost of a shear step does not depend on it. Issue 20's bound: at most {SEED_BOUND:g} times the "
            "Lamé wall's.", "",
            "| engine | Lamé wall: s per 1 % strain | membrane: s per 1 % strain | ratio | within the bound |",
            "| --- | --- | --- | --- | --- |"]
    for engine, cost, ratio in rows:
        body.append(f"| {engine} | {cost['wall'][0] / 100:.1f} | {cost['membrane'][0] / 100:.1f} | {ratio:.2f} | "
                    f"{'yes' if ratio <= SEED_BOUND else 'no'} |")
    body += ["", "Runs (shear steps, seconds, the axial strain the platens imposed over them):", ""]
    for engine, cost, _ in rows:
        for label, (_, seconds, steps, reached, name) in cost.items():
            body.append(f"- {engine}, {label}: {steps} steps, {seconds:.1f} s, εa {100 * reached:.3f} % ({name})")
    page = provenance.write_page(SEED_PAGE, "Membrane speed at seed 000's scale", WRITER, body, stamp, extra)
    print(f"wrote {page}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed-scale", action="store_true", help="the issue's ratio at seed 000's scale")
    parser.add_argument("--strain", type=float, default=0.002, help="axial strain of the seed-scale shear")
    parser.add_argument("--settle-steps", type=int, default=20000, help="the membrane settling's cut (steps)")
    parser.add_argument("--record", type=Path, help="record the seed-000 packing from this run directory")
    parser.add_argument("--runs-dir", type=Path, default=ROOT / "runs" / "bench-membrane")
    args = parser.parse_args()
    if args.record:
        record_seed_packing(args.record)
        return
    if args.seed_scale:
        seed_scale(args.strain, args.settle_steps, args.runs_dir)
        return
    smoke_scale()


def smoke_scale() -> None:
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
