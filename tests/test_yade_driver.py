"""The YADE driver (orchestrator/engines/yade/driver.py) under our pytest, without YADE: a small
stand-in for the ``yade`` module (O, utils, Vector3 and the classes the driver names) is put in
sys.modules, the driver is imported from a rendered run directory (with its ctt_control_*.py
copies) and its stages are driven on a fake scene whose platen and wall forces follow a linear
elastic sample. Also: the driver and the control modules import only the standard library, numpy,
yade and each other, in Python 3.9 syntax."""

from __future__ import annotations

import ast
import importlib
import json
import os
import math
import sys
import types

import pytest

from orchestrator import control
from orchestrator.api import render_spec, with_engine
from orchestrator.engines import contract
from orchestrator.engines.yade import render
from orchestrator.spec.loading import load_spec

from .conftest import SMOKE


# ---------------------------------------------------------------- the stand-in for yade
class Vector3(tuple):
    def __new__(cls, *xyz):
        if len(xyz) == 1:
            xyz = tuple(xyz[0])
        return super().__new__(cls, (float(xyz[0]), float(xyz[1]), float(xyz[2])))

    def __add__(self, other):
        return Vector3(self[0] + other[0], self[1] + other[1], self[2] + other[2])

    def __sub__(self, other):
        return Vector3(self[0] - other[0], self[1] - other[1], self[2] - other[2])

    def __neg__(self):
        return Vector3(-self[0], -self[1], -self[2])

    def __mul__(self, k):
        return Vector3(self[0] * k, self[1] * k, self[2] * k)

    __rmul__ = __mul__

    def squaredNorm(self):  # noqa: N802 (YADE's name)
        return self[0] ** 2 + self[1] ** 2 + self[2] ** 2


ZERO = Vector3(0, 0, 0)


class Thing:
    """Any YADE engine, functor or material: keeps its keyword arguments as attributes."""

    def __init__(self, *args, **kwargs):
        self.args = args
        self.label = ""
        self.__dict__.update(kwargs)


class State:
    def __init__(self, pos, mass=1.0):
        self.pos, self.vel, self.angVel, self.mass, self.blockedDOFs = Vector3(pos), ZERO, ZERO, mass, ""


class Body:
    def __init__(self, kind, pos, material, radius=None, mass=1.0):
        if isinstance(material, int):  # YADE takes a material or its index in O.materials
            material = FAKE.O.materials[material]
        self.kind, self.material, self.id = kind, material, None
        self.shape = types.SimpleNamespace(radius=radius)
        self.state = State(pos, mass)

    def intrs(self):
        return [i for i in FAKE.O.interactions if self.id in (i.id1, i.id2)]


class Interaction:
    def __init__(self, id1, id2, fn=ZERO, fs=ZERO):
        self.id1, self.id2, self.isReal = id1, id2, True
        self.phys = types.SimpleNamespace(normalForce=Vector3(fn), shearForce=Vector3(fs), tangensOfFrictionAngle=0.0)
        self.geom = types.SimpleNamespace(penetrationDepth=0.0)


class Bodies(list):
    def append(self, body):
        body.id = len(self)
        super().append(body)
        return body.id

    def erase(self, i):
        self[i] = None


class Materials(list):
    def append(self, material):
        material.id = len(self)
        super().append(material)
        return material.id


class Forces:
    def __init__(self, scene):
        self.scene, self.perm = scene, {}

    def f(self, i):
        return self.scene.force(i) + self.perm.get(i, ZERO)

    def setPermF(self, i, f):  # noqa: N802
        self.perm[i] = Vector3(f)


class Omega:
    """O: bodies, materials, interactions, engines and a step that moves bodies at their velocity
    and runs the PyRunners in the driver's namespace, as ``yade -x`` does."""

    def __init__(self):
        self.bodies, self.materials, self.interactions, self.engines = Bodies(), Materials(), [], []
        self.iter, self.dt = 0, 1.0
        self.forces = Forces(self)
        self.namespace = {}
        self.force = lambda i: ZERO  # the scene's contact forces, set by a test

    def step(self):
        for body in self.bodies:
            if body is not None and body.state.vel != ZERO:
                body.state.pos = body.state.pos + body.state.vel * self.dt
        self.iter += 1
        for engine in self.engines:
            if type(engine).__name__ == "PyRunner" and self.iter % engine.iterPeriod == 0:
                exec(engine.command, self.namespace)


def _fake_yade():
    module = types.ModuleType("yade")
    module.O = Omega()
    module.Vector3 = Vector3
    for name in ("Quaternion", "MatchMaker", "ViscElMat", "FrictMat", "CohFrictMat", "CohFrictPhys", "ForceResetter",
                 "InsertionSortCollider", "Bo1_Sphere_Aabb", "Bo1_Wall_Aabb", "Bo1_Box_Aabb", "InteractionLoop",
                 "Ig2_Sphere_Sphere_ScGeom", "Ig2_Sphere_Sphere_ScGeom6D", "Ig2_Wall_Sphere_ScGeom",
                 "Ig2_Box_Sphere_ScGeom", "Ip2_ViscElMat_ViscElMat_ViscElPhys", "Ip2_FrictMat_FrictMat_MindlinPhys",
                 "Ip2_CohFrictMat_CohFrictMat_CohFrictPhys", "Ip2_FrictMat_FrictMat_FrictPhys",
                 "Law2_ScGeom_ViscElPhys_Basic", "Law2_ScGeom_MindlinPhys_Mindlin",
                 "Law2_ScGeom6D_CohFrictPhys_CohesionMoment", "Law2_ScGeom_FrictPhys_CundallStrack",
                 "NewtonIntegrator", "PyRunner", "LinearDragEngine", "Matrix3", "FrictViscoMat",
                 "Ip2_FrictViscoMat_FrictViscoMat_FrictViscoPhys", "Law2_ScGeom_FrictViscoPhys_CundallStrackVisco"):
        setattr(module, name, type(name, (Thing,), {}))
    grown = []

    def sphere(pos, radius, material=None):
        return Body("sphere", pos, material, radius=radius, mass=4.0 / 3.0 * math.pi * radius**3)

    def grow(factor, updateMass=True, dynamicOnly=True):  # noqa: N803
        grown.append(factor)
        for body in module.O.bodies:
            if body is not None and body.kind == "sphere":
                body.shape.radius *= factor

    def create_interaction(i, j):
        inter = Interaction(i, j)
        module.O.interactions.append(inter)
        return inter

    module.utils = types.SimpleNamespace(
        sphere=sphere, growParticles=grow, grown=grown, createInteraction=create_interaction,
        wall=lambda pos, axis, sense, material=None: Body("wall", pos, material),
        box=lambda centre, extents, orientation=None, fixed=True, material=None: Body("box", centre, material))
    return module


FAKE = types.SimpleNamespace(O=None)


@pytest.fixture()
def driver(tmp_path, monkeypatch):
    """The driver module imported from a rendered run directory, with a fresh fake yade."""
    files = render_spec(with_engine(load_spec(SMOKE), "yade", str(SMOKE)), str(SMOKE)).files
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    yade = _fake_yade()
    FAKE.O = yade.O
    monkeypatch.setitem(sys.modules, "yade", yade)
    for name in list(sys.modules):
        if name.startswith(control.RUN_DIR_PREFIX) or name == "triaxial":
            monkeypatch.delitem(sys.modules, name)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    module = importlib.import_module("triaxial")
    yade.O.namespace = module.__dict__
    module.yade = yade
    return module


def _elastic_sample(d, stiffness_ratio=0.5, offset=0.2):
    """Platen and panel forces of a linear elastic sample around the scene as built: every
    stress starts ``offset`` above sigma3 and grows with the plan's modulus estimate (half of it
    radially, so that the Lamé loop gain stays below one)."""
    O, P = d.yade.O, d.P
    modulus = json.loads(open("plan.json").read())["lame_loop_gain"] * P["radius0"] / P["lame_step"]
    h_ref, a_ref = d.z_top() - d.z_bottom(), d.apothem()
    start = d.SIGMA3 * (1 + offset)

    def force(i):
        r, h = d.FACTOR * d.apothem(), d.z_top() - d.z_bottom()
        if i in (d.TOP, d.BOTTOM):
            sigma = start + modulus * (h_ref - h) / h_ref
            return Vector3(0, 0, sigma * math.pi * r * r * (1 if i == d.TOP else -1))
        if i in d.PANEL_IDS:
            k = d.PANEL_IDS.index(i)
            n = d.NORMALS[k]
            a = O.bodies[i].state.pos[0] * n[0] + O.bodies[i].state.pos[1] * n[1] - 0.5 * d.THICK
            sigma = start + stiffness_ratio * modulus * (a_ref - a) / a_ref
            per_panel = sigma * 2 * math.pi * r * h / len(d.PANEL_IDS)
            return Vector3(per_panel * n[0], per_panel * n[1], 0)
        return ZERO

    O.force = force


# ---------------------------------------------------------------- the driver on the fake scene
def test_isotropic_stage_tests_before_the_lame_update_and_writes_the_contract(driver, capsys):
    driver.setup()
    driver.P["iso_max_chunks"] = 60
    _elastic_sample(driver)
    updates = []
    original = driver.LAME.update
    driver.LAME.update = lambda: (updates.append(driver.yade.O.iter), original())
    driver.isotropic()
    out = capsys.readouterr().out
    markers = contract.as_data()["markers"]
    assert f"{markers['stage']} isotropic" in out
    assert f"{markers['isotropic_done']} sa " in out and markers["warning"] not in out
    chunks = driver.yade.O.iter // driver.CONTROL
    assert 3 < chunks < 60, chunks  # a few intervals: the servos had work to do
    # the stop interval applies no update: one update per interval before it, the wall then at rest
    assert updates == [k * driver.CONTROL for k in range(1, chunks)]
    assert all(driver.yade.O.bodies[i].state.vel == ZERO for i in driver.PANEL_IDS)
    # the servos hold sigma3 (the stop test passed on the window means)
    for stress in (driver.SAMPLER.top, driver.SAMPLER.bot, driver.SAMPLER.rad):
        assert abs(driver.SAMPLER.mean(stress) / driver.SIGMA3 - 1) < driver.P["iso_tolerance"]
    table = open(contract.TABLE_ISOTROPIC).read().splitlines()
    assert table[0] == " ".join(contract.RAW_COLUMNS)
    assert len(table) == 1 + driver.yade.O.iter // driver.P["output_steps"]
    assert open(contract.ISOTROPIC_DUMP).read().splitlines()[8] == "ITEM: ATOMS " + " ".join(contract.STATE_COLUMNS)


def test_isotropic_stage_fails_with_its_error_line_when_it_does_not_converge(driver, capsys):
    driver.setup()
    driver.P["iso_max_chunks"] = 3
    _elastic_sample(driver, offset=0.5)
    a0 = driver.apothem()
    with pytest.raises(driver.StageFailed) as failed:
        driver.isotropic()
    message = str(failed.value)
    assert message.startswith("ERROR: isotropic stage did not converge within stages.isotropic.max_steps")
    assert f"after {3 * driver.CONTROL} steps" in message and "sigma3" in message
    assert driver.yade.O.iter == 3 * driver.CONTROL
    assert os.path.getsize(driver.FILES["table_isotropic"]) > 0  # what it computed stays
    # the stresses started 50 % too high: the Lamé integral holds positive errors, the wall moved out
    assert driver.LAME.rule.error_sum > 0 and driver.apothem() > a0


def test_whole_run_on_a_tiny_fake_scene_writes_every_contract_file(driver, capsys, monkeypatch):
    # three stand-in grains carry no stress: the isotropic stop test (tested above) is taken as passed
    monkeypatch.setattr(driver.stop, "isotropic_done", lambda *args, **kwargs: True)
    params = json.loads(open(render.PARAMS).read())
    params["grains"] = params["grains"][:3]
    params.update(growth_steps=100, growth_calls=4, settle_steps=50, iso_max_chunks=2,
                  shear_phases=[{"direction": 1, "chunks": 6}, {"direction": -1, "chunks": 2}],
                  output_steps=2 * params["control_interval"], snapshot_steps=4 * params["control_interval"],
                  early_chunks=0)  # no dense first rows here (control.schedule.row_due is tested alone)
    open(render.PARAMS, "w").write(json.dumps(params))
    O = driver.yade.O
    build = driver.build

    def build_with_contacts():
        scene = build()
        O.interactions.append(Interaction(0, 1, fn=(1.0, 2.0, 3.0), fs=(0.5, 0.0, 0.0)))
        O.interactions.append(Interaction(0, scene[2], fn=(9.0, 9.0, 9.0)))  # grain-top platen: not dumped
        return scene

    driver.build = build_with_contacts
    driver.main()
    out = capsys.readouterr().out
    stages = [line.split()[1] for line in out.splitlines() if line.startswith(contract.STAGE + " ")]
    assert stages == ["generation", "isotropic", "shear"]
    assert f"{contract.DONE} steps {O.iter}" in out and contract.CLOCK in out
    # growth: four radius steps from the initial scale to full size
    assert driver.yade.utils.grown == pytest.approx([s1 / s0 for s0, s1 in zip(
        [0.7, 0.775, 0.85, 0.925], [0.775, 0.85, 0.925, 1.0])], rel=1e-12)
    # growth, settling, one isotropic interval (its stop test passes), eight shear intervals
    assert O.iter == 100 + 50 + 1 * driver.CONTROL + 8 * driver.CONTROL
    assert "CTT_ISOTROPIC_DONE" in out and "ERROR" not in out
    shear = open(contract.TABLE_SHEAR).read().splitlines()
    assert shear[0] == " ".join(contract.RAW_COLUMNS) and len(shear) == 1 + 1 + 8 // 2
    # the platens ended the unloading phase moving apart
    assert O.bodies[driver.TOP].state.vel[2] > 0 > O.bodies[driver.BOTTOM].state.vel[2]
    contacts = open(contract.CONTACTS_DUMP).read().splitlines()
    assert contacts[8] == "ITEM: ENTRIES " + " ".join(contract.CONTACT_COLUMNS)
    assert contacts[3] == "1"  # the grain-grain contact only
    row = dict(zip(contract.CONTACT_COLUMNS, contacts[9].split()))
    assert (row["id1"], row["id2"], row["periodic"]) == ("1", "2", "0")
    assert [float(row[c]) for c in ("fx", "fy", "fz", "fnx", "ftx")] == [-1.5, -2.0, -3.0, -1.0, -0.5]
    forces = open(contract.CONTACT_FORCES_DUMP).read().splitlines()
    assert forces[8] == "ITEM: ENTRIES " + " ".join(contract.FORCE_COLUMNS)
    particles = open(contract.PARTICLES_DUMP).read().splitlines()
    assert particles[8] == "ITEM: ATOMS " + " ".join(contract.PARTICLE_COLUMNS)
    assert particles.count("ITEM: TIMESTEP") == 1 + 8 // 4
    assert open(contract.GENERATED_DUMP).read().splitlines()[3] == "3"


def test_membrane_radial_balance_leaves_the_drag_out_beside_the_pressure_load(driver):
    driver.setup()
    O = driver.yade.O
    ids = [O.bodies.append(Body("sphere", (0.01 * math.cos(t), 0.01 * math.sin(t), 0.0), None, radius=1e-3))
           for t in (0.0, 2.0)]
    driver.MEMBRANE.ids, driver.MEMBRANE.free = ids, ids
    driver.MEMBRANE.pressure_force_free = 4.0
    # sphere 0: pushed outwards by 1 N net, moving outwards at 2 m/s against a drag b = 0.25
    O.bodies[ids[0]].state.vel = Vector3(2.0, 0.0, 0.0)
    O.force = lambda i: {ids[0]: Vector3(1.0 - 0.25 * 2.0, 0.0, 0.0)}.get(i, ZERO)
    assert driver.MEMBRANE.radial_balance(0.25) == pytest.approx((1.0, 4.0))
    assert driver.MEMBRANE.radial_balance(0.0) == pytest.approx((0.5, 4.0))


# ---------------------------------------------------------------- what the driver may import
STDLIB = set(getattr(sys, "stdlib_module_names", ())) or {"json", "math", "os", "sys", "time", "traceback"}
#: Debian's yade package depends on python3-numpy: the membrane's surface rules are vectorised with it
YADE_PYTHON = STDLIB | {"numpy"}


def _imports(path):
    tree = ast.parse(path.read_text(), feature_version=(3, 9))  # YADE's Python: 3.9 syntax at most
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}: relative import"
            names.append(node.module)
    return names


def test_driver_imports_only_the_standard_library_yade_and_the_control_copies():
    allowed_control = {name[:-3] for name in render.control_files()}
    names = _imports(render.DRIVER)
    assert "yade" in names and "orchestrator" not in {n.split(".")[0] for n in names}
    for name in names:
        top = name.split(".")[0]
        assert top in YADE_PYTHON or top == "yade" or name in allowed_control, name
    # it imports every control module it is given (directly or through another control module,
    # as the Lamé wall and the cell import the shared PI rule), and nothing it is not given
    direct = {n for n in names if n.startswith(control.RUN_DIR_PREFIX)}
    indirect = {n for m in direct for n in _imports(render.control_files()[f"{m}.py"])
                if n.startswith(control.RUN_DIR_PREFIX)}
    assert direct | indirect == allowed_control


@pytest.mark.parametrize("name", control.MODULES)
def test_control_modules_import_only_what_yades_python_has(name):
    """A control module imports the standard library, numpy and its sibling control modules only: as
    ``orchestrator.control.<m>`` in the package, falling back to the run directory's copy
    ``ctt_control_<m>`` under YADE."""
    path = render.control_files()[f"{control.RUN_DIR_PREFIX}{name}.py"]
    siblings = {f"orchestrator.control.{m}" for m in control.MODULES} | {f"{control.RUN_DIR_PREFIX}{m}"
                                                                         for m in control.MODULES}
    for imported in _imports(path):
        assert imported.split(".")[0] in YADE_PYTHON or imported in siblings, f"{path}: imports {imported}"


def test_params_file_names_agree():
    tree = ast.parse(render.DRIVER.read_text())
    constants = {node.targets[0].id: node.value.value for node in tree.body
                 if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant)}
    assert constants["PARAMS"] == render.PARAMS
