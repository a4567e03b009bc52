"""bench/bench_membrane.py --seed-scale without solvers: the pair of seed-000 runs it times starts
from the recorded consolidated packing in the walls that held it, and differs only by the membrane."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench import bench_membrane as bm  # noqa: E402
from orchestrator.api import render_spec  # noqa: E402
from orchestrator.spec.loading import spec_to_dict  # noqa: E402


@pytest.mark.parametrize("engine", ["liggghts", "yade"])
def test_the_seed_scale_pair_shares_the_packing_and_differs_only_by_the_membrane(engine):
    walls = json.loads(bm.SEED_WALLS.read_text())
    membrane, wall = bm.seed_pair(engine, 0.002, 30000)
    assert membrane.boundary.type == "membrane" and wall.boundary.type == "lame_wall"
    m, w = spec_to_dict(membrane), spec_to_dict(wall)
    assert m["boundary"]["isotropic_wall"] == w["boundary"]  # the same wall until the membrane goes on
    for key in ("sample", "particles", "contact", "stages", "engine", "seed"):
        assert m[key] == w[key], key
    assert m["sample"]["diameter"] == walls["diameter"] and m["sample"]["height"] == walls["height"]
    plan = json.loads(render_spec(wall, "wall.yaml").files["plan.json"])
    assert plan["n_particles"] == len(bm.SEED_PACKING.read_text().splitlines()) - 1 == 2902
    assert plan["sigma3"] == walls["sigma3"]
    # 0.2 % of shear at seed 000's rate: the steps the bench times
    assert plan["shear_steps"] * plan["strain_rate"] * plan["timestep"] == pytest.approx(0.002, rel=0.01)
    assert plan["iso_max_chunks"] * plan["control_interval"] == 30000
