"""The YADE engine: contact mapping checked on real YADE interactions, errors surfaced like LIGGGHTS'."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pytest

from orchestrator.api import render_spec, with_engine
from orchestrator.engines.yade import render as yade_engine
from orchestrator.core.errors import SolverFailed, SpecError
from orchestrator.run.rundir import RunDir
from orchestrator.engines import contract, engine
from orchestrator.run.process import execute
from orchestrator.spec.loading import load_spec, parse_spec, spec_to_dict

from .conftest import ROOT, SMOKE, needs_yade

SMOKE_MEMBRANE = ROOT / "configs" / "smoke_membrane.yaml"

# Builds two grains of class 0, one grain on a platen (Wall) and one against a lateral panel (Box)
# from params.json, takes one step and prints the interaction physics YADE made.
PROBE = r'''
import json, math
from yade import *
from yade import utils
P = json.load(open("params.json"))
if P["law"] == "linear":
    mats = [O.materials.append(ViscElMat(kn=m["kn"], ks=m["ks"], cn=m["cn"], cs=m["cs"], density=P["density"],
                                         frictionAngle=0.0)) for m in P["materials"]]
    ip2, law = Ip2_ViscElMat_ViscElMat_ViscElPhys(), Law2_ScGeom_ViscElPhys_Basic()
else:
    mats = [O.materials.append(FrictMat(young=m["young"], poisson=m["poisson"], density=P["density"],
                                        frictionAngle=0.0)) for m in P["materials"]]
    ip2 = Ip2_FrictMat_FrictMat_MindlinPhys(betan=P["hertz_damping_ratio"], betas=P["hertz_damping_ratio"])
    law = Law2_ScGeom_MindlinPhys_Mindlin()
r = P["grains"][0][3] / P["initial_scale"]
a = O.bodies.append(utils.sphere((0, 0, 10 * r), r, material=mats[0]))
b = O.bodies.append(utils.sphere((0, 0, 12 * r - 1e-3 * r), r, material=mats[0]))
c = O.bodies.append(utils.sphere((0, 0, r - 1e-3 * r), r, material=mats[0]))
d = O.bodies.append(utils.sphere((20 * r, 0, 20 * r), r, material=mats[0]))
w = O.bodies.append(utils.wall((0, 0, 0), axis=2, sense=1, material=mats[-1]))
x = O.bodies.append(utils.box((21 * r - 1e-3 * r + 0.5 * r, 0, 20 * r), (0.5 * r, 5 * r, 5 * r), fixed=True,
                              material=mats[-1]))
ip2.frictAngle = MatchMaker(matches=[(int(i), int(j), float(phi)) for i, j, phi in P["friction"]])
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb(), Bo1_Box_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()], [ip2],
                             [law]), NewtonIntegrator(damping=0)]
O.dt = P["timestep"]
O.step()
out = {}
for i in O.interactions:
    kind = {w: "grain_wall", x: "grain_box"}.get(max(i.id1, i.id2), "grain_grain")
    ph = i.phys
    out[kind] = dict(mu=ph.tangensOfFrictionAngle, mass=O.bodies[min(i.id1, i.id2)].state.mass, radius=r)
    for key in ("kn", "ks", "cn", "cs", "kno", "kso", "betan", "betas"):
        if hasattr(ph, key):
            out[kind][key] = getattr(ph, key)
print("PROBE " + json.dumps(out))
'''


def _probe(tmp_path, spec) -> tuple[dict, object]:
    rendered = render_spec(spec, str(SMOKE))
    (tmp_path / "params.json").write_text(rendered.files["params.json"])
    (tmp_path / "probe.py").write_text(PROBE)
    out = subprocess.run([engine("yade").find(), "-n", "-x", "probe.py"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=120).stdout
    line = next(ln for ln in out.splitlines() if ln.startswith("PROBE "))
    return json.loads(line[len("PROBE "):]), rendered.plan


def _yade_spec():
    return with_engine(load_spec(SMOKE), "yade", str(SMOKE))


@needs_yade
@pytest.mark.solver
def test_linear_law_maps_to_exact_stiffness_damping_and_friction_in_yade(tmp_path):
    got, plan = _probe(tmp_path, _yade_spec())
    n = plan.n_types
    kn, kt = np.reshape(plan.kn, (n, n)), np.reshape(plan.kt, (n, n))
    gn, gt = np.reshape(plan.gamman, (n, n)), np.reshape(plan.gammat, (n, n))
    mu = np.reshape(plan.friction, (n, n))
    for kind, (i, j) in {"grain_grain": (0, 0), "grain_wall": (0, n - 1), "grain_box": (0, n - 1)}.items():
        phys = got[kind]
        assert phys["kn"] == pytest.approx(kn[i, j], rel=1e-9), kind
        assert phys["ks"] == pytest.approx(kt[i, j], rel=1e-9), kind
        assert phys["cn"] == pytest.approx(gn[i, j], rel=1e-9), kind
        assert phys["cs"] == pytest.approx(gt[i, j], rel=1e-9), kind
        assert phys["mu"] == pytest.approx(mu[i, j], rel=1e-9, abs=1e-12), kind


HERTZ = {"contact": {"law": "hertz", "kn": None, "ks": None, "youngs_modulus": 7.0e7, "poisson_ratio": 0.3,
                     "friction": 0.4, "damping": {"restitution": 0.6, "ratio": None},
                     "wall": {"kn": None, "ks": None, "youngs_modulus": 1.2e8, "poisson_ratio": 0.25,
                              "friction": 0.1}}}


def _liggghts_hertz(e1, nu1, e2, nu2, r_star):
    """LIGGGHTS' Hertz coefficients: F_n = 4/3 Y* sqrt(R*) δ^1.5, k_t = 8 G* sqrt(R*) sqrt(δ)."""
    y = 1 / ((1 - nu1**2) / e1 + (1 - nu2**2) / e2)
    g = 1 / (2 * (2 - nu1) * (1 + nu1) / e1 + 2 * (2 - nu2) * (1 + nu2) / e2)
    return 4 / 3 * y * math.sqrt(r_star), 8 * g * math.sqrt(r_star)


@needs_yade
@pytest.mark.solver
def test_hertz_law_maps_to_liggghts_coefficients_at_grains_and_walls(tmp_path):
    from orchestrator.spec.loading import merge

    spec = parse_spec(merge(spec_to_dict(_yade_spec()), HERTZ), "hertz.yaml")
    got, plan = _probe(tmp_path, spec)
    r = got["grain_grain"]["radius"]
    e = 0.6
    beta = -math.sqrt(5 / 6) * math.log(e) / math.sqrt(math.log(e) ** 2 + math.pi**2)
    expected = {"grain_grain": (*_liggghts_hertz(7e7, 0.3, 7e7, 0.3, r / 2), 0.4),
                "grain_wall": (*_liggghts_hertz(7e7, 0.3, 1.2e8, 0.25, r), 0.1),
                "grain_box": (*_liggghts_hertz(7e7, 0.3, 1.2e8, 0.25, r), 0.1)}
    for kind, (kno, kso, mu) in expected.items():
        phys = got[kind]
        assert phys["kno"] == pytest.approx(kno, rel=1e-9), kind
        assert phys["kso"] == pytest.approx(kso, rel=1e-9), kind
        assert phys["betan"] == pytest.approx(beta, rel=1e-9) and phys["betas"] == pytest.approx(beta, rel=1e-9)
        assert phys["mu"] == pytest.approx(mu, rel=1e-9), kind


def test_series_partner_inverts_the_series_rule():
    x = yade_engine.series_partner(3.0, 10.0)
    assert 10.0 * x / (10.0 + x) == pytest.approx(3.0)
    with pytest.raises(ValueError):
        yade_engine.series_partner(10.0, 10.0)


def test_equal_area_factor_gives_the_polygon_area():
    n = yade_engine.WALL_PANELS
    apothem = 0.006
    polygon_area = n * apothem**2 * math.tan(math.pi / n)
    radius = yade_engine.equal_area_factor() * apothem
    assert math.pi * radius**2 == pytest.approx(polygon_area, rel=1e-12)
    assert 2 * math.pi * radius / (2 * n * apothem * math.tan(math.pi / n)) == pytest.approx(1.0, abs=1e-3)


def test_params_are_plain_data_and_the_script_contains_no_spec_values():
    spec = _yade_spec()
    files = render_spec(spec, str(SMOKE)).files
    params = json.loads(files["params.json"])
    assert len(params["grains"]) == params["n_particles"]
    assert params["timestep"] == pytest.approx(json.loads(files["plan.json"])["timestep"])
    code = [text for name, text in files.items() if name.endswith(".py")]
    assert len(code) == 1 + len(yade_engine.control_files())
    for script in code:
        for value in (repr(params["sigma3"]), repr(params["timestep"]), repr(spec.contact.kn)):
            assert value not in script
    # the code is the package's, whatever the spec: nothing of it is rendered
    other = render_spec(with_engine(load_spec(SMOKE_MEMBRANE), "yade", str(SMOKE_MEMBRANE)),
                        str(SMOKE_MEMBRANE)).files
    assert {n: t for n, t in files.items() if n.endswith(".py")} == {n: t for n, t in other.items() if n.endswith(".py")}
    assert params["contract"] == contract.as_data()


@pytest.mark.parametrize("update, key", [
    ({"contact": {"rolling_friction": 0.1}}, "contact.rolling_friction"),
    ({"contact": {"wall": {"kn": 3.0e5}}}, "contact.wall.kn"),
])
def test_what_yade_cannot_represent_is_a_spec_error(update, key):
    """The YADE adapter refuses it in render_spec (ctt validate and ctt run), before anything runs."""
    from orchestrator.api import render_spec
    from orchestrator.spec.loading import merge

    spec = parse_spec(merge(spec_to_dict(_yade_spec()), update), "x.yaml")
    with pytest.raises(SpecError) as info:
        render_spec(spec, "x.yaml")
    assert str(info.value).startswith(f"x.yaml: {key} = ")


@needs_yade
@pytest.mark.solver
def test_python_exception_in_yade_is_raised_and_run_dir_kept(tmp_path):
    run = RunDir(tmp_path / "broken")
    run.path.mkdir()
    for name, text in render_spec(_yade_spec(), str(SMOKE)).files.items():
        (run.path / name).write_text(text)
    (run.path / yade_engine.SCRIPT).write_text("print('CTT_STAGE generation')\n" + yade_engine.DRIVER.read_text())
    (run.path / "params.json").write_text("{\"timestep\": 1e-6}\n")  # missing keys: KeyError inside YADE
    with pytest.raises(SolverFailed) as info:
        execute(run, engine("yade").command(), timeout=120)
    assert "ERROR: YADE script failed: KeyError" in str(info.value)
    status = json.loads((run.path / "status.json").read_text())
    assert status["state"] == "failed" and "KeyError" in status["reason"]
    assert "Traceback" in (run.path / "stderr.txt").read_text()
