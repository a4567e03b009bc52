"""Speed of a YADE triaxial run, measured side by side in one run (figures as ratios).

(a) particle-steps/s of ctt's YADE script against a plain YADE script with the same particles
    (the isotropic packing of the run), the same contact law (the same ViscElMat materials and
    friction), the same walls held fixed, the same number of steps, and no Python controller;
    both timed as whole `yade -n -x` processes, start-up included;
(b) the same plain script with YADE's default verletDist, to show what the tuned one buys;
(c) the wall time of one smoke CTT in each engine (`ctt run`, LIGGGHTS and YADE).

Usage: python bench/bench_yade.py [config]   (default configs/smoke.yaml)
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import run_spec  # noqa: E402
from orchestrator.parse.dumps import read_dump  # noqa: E402
from orchestrator.engines import engine  # noqa: E402

PLAIN = r'''
import json, math
from yade import *
from yade import utils
P = json.load(open("params.json"))
G = json.load(open("grains.json"))
mats = [O.materials.append(ViscElMat(kn=m["kn"], ks=m["ks"], cn=m["cn"], cs=m["cs"], density=P["density"],
                                     frictionAngle=0.0)) for m in P["materials"]]
for x, y, z, r, c in G["grains"]:
    O.bodies.append(utils.sphere((x, y, z), r, material=mats[c]))
O.bodies.append(utils.wall((0, 0, G["z_bottom"]), axis=2, sense=1, material=mats[-1]))
O.bodies.append(utils.wall((0, 0, G["z_top"]), axis=2, sense=-1, material=mats[-1]))
n, a, t = P["wall_panels"], G["apothem"], P["panel_thickness"]
for i in range(n):
    th = 2 * math.pi * i / n
    O.bodies.append(utils.box(((a + t / 2) * math.cos(th), (a + t / 2) * math.sin(th), P["panel_z0"] + P["panel_height"] / 2),
                              (t / 2, a * math.tan(math.pi / n) * 1.6, P["panel_height"] / 2),
                              orientation=Quaternion((0, 0, 1), th), fixed=True, material=mats[-1]))
ip2 = Ip2_ViscElMat_ViscElMat_ViscElPhys()
ip2.frictAngle = MatchMaker(matches=[(int(i), int(j), float(p)) for i, j, p in P["friction"]])
O.engines = [ForceResetter(),
             InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb(), Bo1_Box_Aabb()]{verlet}),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()], [ip2],
                             [Law2_ScGeom_ViscElPhys_Basic()]),
             NewtonIntegrator(damping=0.0)]
O.dt = P["timestep"]
O.run(G["steps"], True)
'''


def plain_seconds(run_dir: Path, steps: int, verlet: str) -> float:
    params = json.loads((run_dir / "params.json").read_text())
    iso = read_dump(run_dir / "isotropic.dump")
    shear = (run_dir / "table_shear.txt").read_text().splitlines()[1].split()
    z_top, z_bottom, radius = float(shear[1]), float(shear[2]), float(shear[3])
    grains = [[r.x, r.y, r.z, r.radius, int(r.type) - 1] for r in iso.itertuples()]
    data = {"grains": grains, "z_top": z_top, "z_bottom": z_bottom,
            "apothem": radius / params["equal_area_factor"], "steps": steps}
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "params.json").write_text(json.dumps(params))
        Path(tmp, "grains.json").write_text(json.dumps(data))
        Path(tmp, "plain.py").write_text(PLAIN.replace("{verlet}", verlet))
        start = time.perf_counter()
        subprocess.run([engine("yade").find(), "-n", "-x", "plain.py"], cwd=tmp, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - start


def main() -> None:
    config = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "configs" / "smoke.yaml"
    with tempfile.TemporaryDirectory() as runs:
        walls = {}
        for engine in ("liggghts", "yade"):
            start = time.perf_counter()
            run = run_spec(config, Path(runs), engine=engine, quiet=True, force=True)
            walls[engine] = time.perf_counter() - start
        status = json.loads((run.path / "status.json").read_text())
        params = json.loads((run.path / "params.json").read_text())
        steps = int(re.search(r"CTT_DONE steps (\d+)", (run.path / "stdout.txt").read_text()).group(1))
        n = params["n_particles"]
        ours = n * steps / status["solver_seconds"]
        tuned = n * steps / plain_seconds(run.path, steps, f", verletDist={params['verlet_distance']!r}")
        default = n * steps / plain_seconds(run.path, steps, "")
    print(f"config: {config.name}, {n} particles, {steps} steps in all (YADE)")
    print(f"(a) particle-steps/s: ctt YADE script {ours:.3g}, plain YADE script {tuned:.3g}, "
          f"ratio {ours / tuned:.2f} (target >= 0.85)")
    print(f"(b) plain script, verletDist = skin {params['verlet_distance']:.3g} m vs YADE default: "
          f"{tuned:.3g} vs {default:.3g} particle-steps/s, ratio {tuned / default:.2f}")
    print(f"(c) one smoke CTT, ctt run wall time: LIGGGHTS {walls['liggghts']:.2f} s, YADE {walls['yade']:.2f} s, "
          f"YADE/LIGGGHTS {walls['yade'] / walls['liggghts']:.2f}")


if __name__ == "__main__":
    main()
