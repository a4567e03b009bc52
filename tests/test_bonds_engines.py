"""Bonds between grains in the real solvers (docs/method.md, bonded grains).

- Two grains, one bond, pulled apart (both engines) and, YADE, sheared: the bond breaks at its
  strength, and not before; LIGGGHTS keeps the contact law on the bonded pair.
- The bonded smoke sample (configs/smoke_bonded.yaml, + _yade) against the same sample unbonded:
  no bond breaks before shear, the counts add up, the peak is higher, and E and ν of the
  load-unload cycle (seed 003 Eqs. 1-2) are reported.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from orchestrator.core.templating import environment
from orchestrator.engines import contract
from orchestrator.engines.liggghts.adapter import LIGGGHTS
from orchestrator.engines.liggghts.bonds import bond_coeffs, bond_deck, bonds_section
from orchestrator.engines.liggghts.context import INPUTS
from orchestrator.engines.yade import render as yade_render
from orchestrator.plan.bonds import BondSet

from .conftest import ROOT, _shared_runs, needs_liggghts, needs_yade

pytestmark = [pytest.mark.solver]

#: the two grains: 2 mm, linear contact kn = ks = 1e5 N/m, a bond of k_b = 1e5 N/m, 1 N strength
D, KN, KB, FN, FS = 0.002, 1.0e5, 1.0e5, 1.0, 1.0
DT, SPEED, CHECK = 1.0e-7, 0.01, 100  # time step (s), pull speed (m/s), steps between break checks


def _bond(overlap: float = 0.0, shear: float | None = None, bending: float | None = None,
          twisting: float | None = None) -> BondSet:
    return BondSet(np.array([[0, 1]]), np.array([D - overlap]), np.array([overlap]), KB, FN, shear, bending, twisting)


PULL_DECK = """{% import "liggghts/_bonds.j2" as bond with context %}
units           si
atom_style      hybrid granular molecular
atom_modify     map array sort 0 0.0
boundary        f f f
newton          off
communicate     single vel yes
read_data       {{ inputs.data }}
neighbor        0.0002 bin
neigh_modify    delay 0
{{ bond.bond_setup("all") }}
fix m_kn all property/global kn peratomtypepair 1 {{ kn }}
fix m_kt all property/global kt peratomtypepair 1 {{ kn }}
fix m_gn all property/global gamman_abs peratomtypepair 1 0.0
fix m_gt all property/global gammat_abs peratomtypepair 1 0.0
fix m_mu all property/global coefficientFriction peratomtypepair 1 0.5
pair_style      gran model hooke/stiffness tangential history absolute_damping on
pair_coeff      * *
timestep        {{ dt }}
fix integr all nve/sphere
variable tstep equal step
variable fx1 equal fx[1]
thermo_style    custom step atoms v_fx1 c_gbmin[1] c_gbmin[2] c_gbmin[3]
thermo          100000
run 0
print "CONTACT_FORCE $(v_fx1)"
{{ bond.bond_table() }}
fix hold all setforce 0.0 0.0 0.0
group pulled id 2
velocity pulled set {{ speed }} 0.0 0.0
variable k loop {{ chunks }}
label pull
run             {{ check }} post no
{{ bond.bond_check("pull") }}
next k
jump SELF pull
print "{{ markers.done }}"
"""


def _liggghts_pair(folder: Path, bonds: BondSet, chunks: int) -> str:
    x = float(D - bonds.overlap[0]) / 2
    data = "\n".join(["two grains", "", "2 atoms", "1 bonds", "1 atom types", "1 bond types", "",
                      "-0.01 0.01 xlo xhi", "-0.01 0.01 ylo yhi", "-0.01 0.01 zlo zhi", "", "Atoms", "",
                      f"1 1 {-x!r} 0.0 0.0 {D!r} 2500.0 0", f"2 1 {x!r} 0.0 0.0 {D!r} 2500.0 0",
                      *bonds_section(bonds)]) + "\n"
    (folder / INPUTS["data"]).write_text(data)
    (folder / INPUTS["bond_coeffs"]).write_text(bond_coeffs(bonds))
    deck = environment().from_string(PULL_DECK).render(
        inputs=INPUTS, bonds=bond_deck(bonds), markers=contract.as_data()["markers"],
        files=contract.as_data()["files"], plan={"output_steps": CHECK}, kn=KN, dt=DT, speed=SPEED, check=CHECK,
        chunks=chunks)
    (folder / "in.pull").write_text(deck)
    command = LIGGGHTS.command(deck="in.pull")
    done = subprocess.run(command.argv, cwd=folder, capture_output=True, text=True, timeout=300,
                          env=command.environment())
    assert done.returncode == 0, done.stdout[-2000:]
    return done.stdout


@needs_liggghts
def test_liggghts_bond_pulled_apart_breaks_at_its_strength_and_keeps_the_contact(tmp_path):
    overlap = 2.0e-6  # installed overlapping: the contact carries kn * overlap, the bond nothing
    bonds = _bond(overlap)
    # the bond's stretch reaches F_n / k_b after (overlap + F_n / k_b) / v of pulling
    steps_to_break = (FN / KB) / (SPEED * DT)
    out = _liggghts_pair(tmp_path, bonds, chunks=int(1.5 * steps_to_break / CHECK))
    contact = float(re.search(r"^CONTACT_FORCE (\S+)", out, re.M).group(1))
    assert contact == pytest.approx(-KN * overlap, rel=1e-6)  # on grain 1, pushed to -x
    broken = re.findall(rf"^{contract.BOND_BROKEN} step (\d+) atoms \S+ \S+ force (\S+)", out, re.M)
    assert len(broken) == 1
    step, force = int(broken[0][0]), float(broken[0][1])
    # checked every CHECK steps: at the first check past the strength, overshooting by at most
    # the force one interval adds
    assert FN <= force <= FN + KB * SPEED * DT * CHECK * 1.01
    assert steps_to_break <= step <= steps_to_break + CHECK
    table = pd.read_csv(tmp_path / contract.TABLE_BONDS, sep=r"\s+")
    assert table["intact"].iloc[0] == 1 and table["intact"].iloc[-1] == 0
    assert table["broken_tension"].iloc[-1] == 1 and (table["broken_shear"] == 0).all()


YADE_PAIR = """
import json, math, os, sys
sys.path.insert(0, os.getcwd())
import triaxial as d
from yade import (O, utils, Vector3, ViscElMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,
                  InteractionLoop, Ig2_Sphere_Sphere_ScGeom6D, Ip2_ViscElMat_ViscElMat_ViscElPhys,
                  Law2_ScGeom_ViscElPhys_Basic, Law2_ScGeom6D_CohFrictPhys_CohesionMoment, NewtonIntegrator)
cfg = json.load(open("pair.json"))
d.P = {"bonds": cfg["bonds"]}
d.C = cfg["contract"]
d.FILES = d.C["files"]
r = 0.5 * cfg["diameter"]
# ViscElPhys puts the two materials' stiffnesses in series: each gets twice the pair's
mat = O.materials.append(ViscElMat(kn=2 * cfg["kn"], ks=2 * cfg["kn"], cn=0.0, cs=0.0, density=2500.0,
                                   frictionAngle=math.atan(0.5)))
x = 0.5 * (cfg["diameter"] - cfg["overlap"])
O.bodies.append(utils.sphere((-x, 0, 0), r, material=mat, fixed=True))
O.bodies.append(utils.sphere((x, 0, 0), r, material=mat, fixed=True))  # moved at its velocity
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D()], [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                             [Law2_ScGeom_ViscElPhys_Basic(), Law2_ScGeom6D_CohFrictPhys_CohesionMoment()]),
             NewtonIntegrator(damping=0.0)]
O.dt = cfg["dt"]
bonds = d.GrainBonds()
bonds.install()
O.bodies[1].state.vel = Vector3(*cfg["velocity"])
O.bodies[1].state.angVel = Vector3(*cfg.get("angular_velocity", (0.0, 0.0, 0.0)))
most_tension = most_shear = 0.0
steps = 0
while bonds.state[0] == bonds.INTACT and steps < cfg["max_steps"]:
    O.step()
    steps += 1
    try:
        i = O.interactions[0, 1]
    except IndexError:
        i = None
    if i is not None and i.isReal:
        most_tension = max(most_tension, -i.phys.normalForce.dot(i.geom.normal))
        most_shear = max(most_shear, i.phys.shearForce.norm())
    if steps % cfg["check"] == 0:
        bonds.check()
bonds.check()
bonds.row()
moments = [0.0, 0.0]
try:
    i = O.interactions[0, 1]
    moments = [i.phys.moment_bending.norm(), i.phys.moment_twist.norm()]
except (IndexError, AttributeError):
    pass
print("RESULT " + json.dumps({"state": bonds.state[0], "steps": steps, "tension": most_tension,
                              "shear": most_shear, "bending": moments[0], "twisting": moments[1]}))
sys.stdout.flush()
os._exit(0)
"""


def _yade_pair(folder: Path, bonds: BondSet, velocity: tuple[float, float, float], max_steps: int,
               angular_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> dict:
    for name, text in yade_render.package_copies().items():
        (folder / name).write_text(text)
    (folder / "triaxial.py").write_text(yade_render.DRIVER.read_text())
    (folder / "pair.json").write_text(json.dumps({
        "bonds": yade_render.bond_params(bonds), "contract": contract.as_data(), "diameter": D, "kn": KN,
        "overlap": float(bonds.overlap[0]), "dt": DT, "velocity": velocity, "max_steps": max_steps,
        "check": 1, "angular_velocity": angular_velocity}))
    (folder / "pair.py").write_text(YADE_PAIR)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(["yade", "-n", "-x", "pair.py"], cwd=folder, capture_output=True, text=True,
                          timeout=600, env=env)
    match = re.search(r"^RESULT (.*)$", done.stdout, re.M)
    assert match, done.stdout[-2000:] + done.stderr[-2000:]
    return json.loads(match.group(1))


@needs_yade
def test_yade_bond_pulled_apart_breaks_at_its_normal_strength(tmp_path):
    # YADE's bonded pair is one spring of kn + k_b: the tension reaches F_n at a stretch F_n/(kn + k_b)
    steps_to_break = FN / (KN + KB) / (SPEED * DT)
    result = _yade_pair(tmp_path, _bond(0.0, FS), (SPEED, 0.0, 0.0), int(2 * steps_to_break))
    assert result["state"] == 1  # broken in tension
    assert FN * 0.999 <= result["tension"] <= FN + (KN + KB) * SPEED * DT * 1.01
    assert result["steps"] == pytest.approx(steps_to_break, abs=2)
    table = pd.read_csv(tmp_path / contract.TABLE_BONDS, sep=r"\s+")
    assert table[["intact", "broken_tension", "broken_shear"]].iloc[-1].tolist() == [0, 1, 0]


@needs_yade
def test_yade_bond_sheared_breaks_at_its_shear_strength(tmp_path):
    # touching, no normal force: the shear force reaches F_s (plus μ times nothing) at ks Δs = F_s
    steps_to_break = FS / KN / (SPEED * DT)
    result = _yade_pair(tmp_path, _bond(0.0, FS), (0.0, SPEED, 0.0), int(2 * steps_to_break))
    assert result["state"] == 2  # broken in shear
    assert result["shear"] == pytest.approx(FS, rel=0.01)
    assert result["tension"] < 0.05 * FN


@needs_yade
@pytest.mark.parametrize("axis, key", [((0.0, 0.0, 1.0), "bending"), ((1.0, 0.0, 0.0), "twisting")])
def test_yade_bond_resists_a_relative_rotation_with_its_moment_stiffness(tmp_path, axis, key):
    """Grain 2 turns at ω for n steps about an axis in the contact plane (bending) or along the
    line of centres (twisting): the bond's moment is k θ, θ = ω n dt (give or take one step),
    while the bond holds."""
    kr, kt, omega, steps = 1.0e-3, 2.0e-3, 1.0, 1000
    result = _yade_pair(tmp_path, _bond(0.0, 10 * FS, bending=kr, twisting=kt), (0.0, 0.0, 0.0), steps,
                        tuple(omega * a for a in axis))
    assert result["state"] == 0 and result["steps"] == steps
    stiffness = kr if key == "bending" else kt
    # the first step's rotation comes before the bond's moment law first sees the pair
    assert stiffness * omega * (steps - 1) * DT * (1 - 1e-9) <= result[key] <= stiffness * omega * steps * DT
    other = "twisting" if key == "bending" else "bending"
    assert result[other] < 1e-3 * result[key]


# ---------------------------------------------------------------- the bonded smoke sample

CONFIGS = {"liggghts": ROOT / "configs" / "smoke_bonded.yaml", "yade": ROOT / "configs" / "smoke_bonded_yade.yaml"}


def _unbonded(path: Path, folder: Path) -> Path:
    """The same spec without its bonds (its packing file by absolute path)."""
    data = yaml.safe_load(path.read_text())
    del data["contact"]["bond"]
    data["name"] = data["name"].replace("bonded", "unbonded")
    data["sample"]["generation"]["file"] = str(path.parent / data["sample"]["generation"]["file"])
    out = folder / f"{data['name']}.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


@pytest.fixture(scope="module", params=[pytest.param("liggghts", marks=needs_liggghts),
                                        pytest.param("yade", marks=needs_yade)])
def bonded_pair(request, tmp_path_factory):
    from orchestrator.api import run_spec

    runs = _shared_runs(tmp_path_factory, f"bonds_{request.param}")
    spec = CONFIGS[request.param]
    bonded = run_spec(spec, runs, quiet=True)
    unbonded = run_spec(_unbonded(spec, runs), runs, quiet=True)
    return {name: json.loads((run.path / "summary.json").read_text()) | {"path": str(run.path)}
            for name, run in (("bonded", bonded), ("unbonded", unbonded))}


def test_no_bond_breaks_before_shear_and_the_counts_add_up(bonded_pair):
    s = bonded_pair["bonded"]
    assert s["bonds_installed"] > 300 and s["bonds_broken_before_shear"] == 0
    assert s["bonds_intact"] + s["bonds_broken_tension"] + s["bonds_broken_shear"] == s["bonds_installed"]
    assert s["bonds_intact"] < s["bonds_installed"]  # shearing to 5 % breaks some
    bonds = pd.read_csv(Path(s["path"]) / "bonds.csv")
    broken = bonds["broken_tension"] + bonds["broken_shear"]
    assert (np.diff(broken) >= 0).all()  # bonds break for good


def test_a_bonded_sample_is_stronger_than_the_same_sample_unbonded(bonded_pair):
    assert bonded_pair["bonded"]["peak_q"] > 1.2 * bonded_pair["unbonded"]["peak_q"]
    assert "bonds_installed" not in bonded_pair["unbonded"]


def test_e_and_nu_of_the_load_unload_cycle_are_reported(bonded_pair):
    """Seed 003 Eqs. 1-2 (Eq. 2's sign corrected) over the cycle at εa = 0.4 %: a stiff elastic
    response, stiffer than the initial loading, with a Poisson's ratio of a granular solid."""
    s = bonded_pair["bonded"]
    assert s["ur_youngs_modulus_secant"] > s["youngs_modulus_initial"] > 0
    assert 0.0 < s["ur_poisson_ratio_secant"] < 0.5
    assert math.isfinite(s["ur_youngs_modulus_combined"])


def test_ctt_packing_writes_a_run_s_consolidated_grains_with_their_walls(bonded_pair, tmp_path):
    """ctt packing: the unbonded run's grains at the end of its isotropic stage, the bottom platen
    at z = 0, and the walls that held them (which a spec that imports them takes)."""
    run = Path(bonded_pair["unbonded"]["path"])
    out = tmp_path / "consolidated.csv"
    done = subprocess.run(["ctt", "packing", str(run), "--out", str(out)], capture_output=True, text=True,
                          env={**os.environ, "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}"})
    assert done.returncode == 0, done.stderr
    grains = pd.read_csv(out)
    started = pd.read_csv(ROOT / "configs" / "packings" / "smoke_consolidated_packing.csv")
    assert len(grains) == len(started) and np.allclose(np.sort(grains["diameter"]), np.sort(started["diameter"]))
    diameter, height = (float(v) for v in re.search(r"sample.diameter: (\S+), sample.height: (\S+) ",
                                                     done.stdout).groups())
    shear = pd.read_csv(run / "results.csv").query("stage == 'shear'").iloc[0]
    assert diameter == pytest.approx(2 * shear["wall_radius"], rel=1e-6)
    assert height == pytest.approx(shear["height"], rel=1e-6)
    # every grain inside the walls, give or take its overlap with them at sigma3
    r = np.hypot(grains["x"], grains["y"]) + grains["diameter"] / 2
    assert r.max() < diameter / 2 + 0.02 * grains["diameter"].max()
    assert (grains["z"] - grains["diameter"] / 2).min() > -0.02 * grains["diameter"].max()


@needs_liggghts
def test_liggghts_bonds_work_across_the_faces_of_a_periodic_cell(tmp_path):
    """configs/cross_engine_periodic.yaml's grains, linear law, bonded: some bonds join grains
    across a face of the cell (their centres more than half a side apart in the file), and the
    run counts its bonds like a cylinder's."""
    from orchestrator.api import run_spec

    data = yaml.safe_load((ROOT / "configs" / "cross_engine_periodic.yaml").read_text())
    data["name"] = "periodic_bonded"
    data["sample"]["generation"]["file"] = str(ROOT / "configs" / data["sample"]["generation"]["file"])
    data["contact"] = {"law": "linear", "kn": 1.0e5, "ks": 1.0e5, "friction": 0.3, "damping": {"ratio": 0.2},
                       "bond": {"normal_stiffness": 1.0e5, "normal_strength": 1.0}}
    data["stages"]["shear"]["target_axial_strain"] = 0.02
    spec = tmp_path / "periodic_bonded.yaml"
    spec.write_text(yaml.safe_dump(data, sort_keys=False))
    run = run_spec(spec, tmp_path / "runs", quiet=True)
    bonds = json.loads((run.path / "bonds.json").read_text())
    grains = pd.read_csv(data["sample"]["generation"]["file"])[["x", "y", "z"]].to_numpy()
    pairs = np.array(bonds["pairs"])
    apart = np.abs(grains[pairs[:, 0]] - grains[pairs[:, 1]]).max(axis=1)
    assert (apart > 0.5 * data["sample"]["width"]).any()
    s = json.loads((run.path / "summary.json").read_text())
    assert s["reached_target_strain"] and s["bonds_installed"] == bonds["count"] > 0
    assert {k for k in s if k.startswith("bonds_")} <= set(s["units"])  # its keys have units
    assert s["bonds_intact"] + s["bonds_broken_tension"] == s["bonds_installed"] and s["bonds_broken_shear"] == 0
