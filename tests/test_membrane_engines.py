"""The flexible bonded-sphere membrane (seed 000 §3) on the real LIGGGHTS and YADE binaries, smoke
sample (configs/smoke_membrane.yaml, sheared to 15 %), and a weak-bond copy that must break bonds.

The membrane run checked here is tests/test_membrane_vs_wall.py's of seed 7 (the config's seed):
configs/smoke_membrane.yaml with configs/smoke.yaml's Lame wall for the isotropic stage before
the membrane is installed; the session runs it once for both files (conftest.membrane_pair). The
weak-bond copies run configs/smoke_membrane.yaml as shipped (its stiff isotropic wall)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from orchestrator.plan.membrane_lattice import enclosed_volume, lattice_modulus
from orchestrator.parse.dumps import read_dump
from orchestrator.parse.table import read_particles
from orchestrator.spec.loading import SpecError, load_spec, parse_spec, rebuild, spec_to_dict

from .conftest import ENGINE_MARKS, MEMBRANE_RUNS, ROOT, _shared_runs, membrane_pair

MEMBRANE = ROOT / "configs" / "smoke_membrane.yaml"
#: Bond strengths (Pa) that break a few bonds of the smoke membrane without tearing it open, on
#: the frictionless-compacted sample of issue 19's generation (measured up to 10 % strain):
#: LIGGGHTS 2.0e5 Pa breaks none, 1.9e5 Pa breaks 12 bonds; YADE, whose lattice is stiffer
#: in-plane (shear springs), 1.5e5 Pa breaks 7; every grain is kept in both.
WEAK_BONDS = {"liggghts": 1.9e5, "yade": 1.5e5}
ENGINES = [pytest.param(e, marks=[m, pytest.mark.solver]) for e, m in ENGINE_MARKS.items()]


def _run(spec, root):
    from orchestrator.api import run_loaded

    return run_loaded(spec, root, source=str(MEMBRANE), quiet=True)


@pytest.fixture(scope="module", params=ENGINES)
def membrane_run(request, tmp_path_factory):
    spec, _ = membrane_pair(request.param, load_spec(MEMBRANE).seed)
    return _run(spec, _shared_runs(tmp_path_factory, MEMBRANE_RUNS))


def _record(run) -> dict:
    return json.loads((run.path / "membrane.json").read_text())


def test_membrane_needs_the_linear_law():
    data = spec_to_dict(load_spec(MEMBRANE))
    data["contact"].update(law="hertz", youngs_modulus=7.0e7, poisson_ratio=0.3, kn=None, ks=None)
    data["contact"]["wall"].update(kn=None, ks=None)
    with pytest.raises(SpecError) as info:
        parse_spec(data, "m.yaml")
    assert "m.yaml: contact.law = 'hertz'" in str(info.value)


def test_membrane_renders_for_both_engines_from_one_description():
    from orchestrator.api import render_spec

    spec = load_spec(MEMBRANE)
    files = {e: render_spec(rebuild(spec, {"engine": e})).files for e in ("liggghts", "yade")}
    assert files["liggghts"]["membrane.json"] == files["yade"]["membrane.json"]
    record = json.loads(files["liggghts"]["membrane.json"])
    data = files["liggghts"]["particles.data"]
    assert f"{len(record['bonds'])} bonds" in data and "2 bond types" in data
    # harmonic K = kn / 2, and every bond type gets its installed rest length
    assert "bond_coeff      1 250.0 $(sqrt(" in files["liggghts"]["in.triaxial"]


def test_end_rows_settle_free_and_are_clamped_or_left_sliding_in_shear_as_the_spec_says():
    from orchestrator.api import render_spec

    spec = rebuild(load_spec(MEMBRANE), {"engine": "liggghts"})
    clamped = render_spec(spec).files["in.triaxial"]
    sliding = render_spec(rebuild(spec, {"boundary": {"end_rows": "sliding"}})).files["in.triaxial"]
    settle = "fix mv_mtop m_top move variable NULL NULL NULL NULL NULL v_vtop"  # radially free while settling
    assert settle in clamped and settle in sliding
    assert "fix mv_mbot m_bot move linear 0.0 0.0 0.0" in clamped and "unfix m_press_e" in clamped
    assert "fix mv_mbot m_bot move linear NULL NULL 0.0" in sliding and "unfix m_press_e" not in sliding
    record = json.loads(render_spec(rebuild(spec, {"engine": "yade", "boundary": {"end_rows": "sliding"}}))
                        .files["membrane.json"])
    assert record["end_rows"] == "sliding"
    # the creep limit: a tenth of what the shear's strain rate does to R in one control interval
    plan = json.loads(render_spec(spec).files["plan.json"])
    assert record["creep_limit"] == pytest.approx(0.1 * plan["strain_rate"] * plan["control_time"] * plan["radius0"])


@pytest.mark.solver
def test_membrane_volume_equals_the_cylinder_right_after_installation(membrane_run):
    stdout = (membrane_run.path / "stdout.txt").read_text()
    m = re.search(r"CTT_MEMBRANE_INSTALLED R (\S+) z_bottom (\S+) z_top (\S+)", stdout)
    radius, zb, zt = (float(v) for v in m.groups())
    record = _record(membrane_run)
    pos = read_dump(membrane_run.path / "membrane_installed.dump").sort_values("id")[["x", "y", "z"]].to_numpy()
    volume = enclosed_volume(pos, np.asarray(record["triangles"]), zb, zt, 0.5 * record["diameter"])
    assert volume == pytest.approx(math.pi * radius**2 * (zt - zb), rel=0.005)


@pytest.mark.solver
def test_no_grain_leaves_the_membrane_and_no_bond_breaks(membrane_run):
    record = _record(membrane_run)
    membrane = read_dump(membrane_run.path / "membrane.dump")
    grains = read_particles(membrane_run.path)
    assert grains["id"].max() == json.loads((membrane_run.path / "plan.json").read_text())["n_particles"]
    checked = 0
    for step, g in grains.groupby("step"):
        shell = membrane[membrane["step"] == step]
        if shell.empty:
            continue
        checked += 1
        outer = np.hypot(shell["x"], shell["y"]).max()
        assert (np.hypot(g["x"], g["y"]) < outer).all(), step
        assert (g["z"] > shell["z"].min() - record["diameter"]).all()
        assert (g["z"] < shell["z"].max() + record["diameter"]).all()
    assert checked >= 5
    table = pd.read_csv(membrane_run.path / "membrane.csv")
    assert table["eps_a"].max() > 0.14  # sheared to 15 %
    assert (table["broken_bonds"] == 0).all()
    # nor does the membrane sink into the sample: no free sphere more than a grain diameter inside
    # (it does on this sample at sigma3 = 360 kPa in LIGGGHTS, beyond 10 % strain: docs/method.md)
    assert (table["invaded_spheres"] == 0).all()
    summary = json.loads((membrane_run.path / "summary.json").read_text())
    assert summary["membrane_invaded_spheres_max"] == 0
    assert summary["conditions"]["boundary"] == "membrane"
    assert {k for k in summary if k.startswith("membrane_")} <= set(summary["units"])  # its keys have units


@pytest.mark.solver
def test_the_membrane_spheres_are_their_own_vtk_set(membrane_run, tmp_path):
    import meshio

    from orchestrator.report.vtk import write_vtk

    pvds = {p.name for p in write_vtk(membrane_run.path, tmp_path)}
    assert pvds == {"grains.pvd", "membrane.pvd", "walls.pvd"}
    nodes = len(json.loads((membrane_run.path / "membrane.json").read_text())["end"])  # one flag per sphere
    grains = json.loads((membrane_run.path / "plan.json").read_text())["n_particles"]
    spheres, sample = meshio.read(tmp_path / "membrane_0001.vtu"), meshio.read(tmp_path / "grains_0001.vtu")
    assert len(spheres.points) == nodes and len(sample.points) == grains
    # the membrane surrounds the grains: its spheres' radial distance beyond every grain centre's
    assert np.hypot(*spheres.points[:, :2].T).mean() > np.hypot(*sample.points[:, :2].T).max() - 1e-3


def test_membrane_bulges_and_transmits_the_cell_pressure(membrane_run):
    table = pd.read_csv(membrane_run.path / "results.csv")
    shear = table[table["stage"] == "shear"]
    assert shear["wall_radius"].iloc[-1] > shear["wall_radius"].iloc[0]  # the membrane bulges out
    profile = pd.read_csv(membrane_run.path / "membrane_profile.csv")
    last = profile[profile["eps_a"] == profile["eps_a"].max()]
    middle = last.iloc[len(last) // 2]["radius"]
    assert middle > last.iloc[1]["radius"] and middle > last.iloc[-2]["radius"]  # barrel shape
    # the pressure the free membrane transmits to the grains: within 5 % of sigma3 in LIGGGHTS; YADE's
    # lattice (shear springs: 1.5 times stiffer in-plane) adds a little more hoop tension as it
    # bulges (measured 1.046 and 1.052 sigma3; docs/method.md)
    own = pd.read_csv(membrane_run.path / "membrane.csv")
    engine = json.loads((membrane_run.path / "status.json").read_text())["engine"]
    tolerance = {"liggghts": 0.05, "yade": 0.08}[engine]
    assert own["transmitted_pressure"].mean() == pytest.approx(1.0e5, rel=tolerance)


@pytest.mark.solver
def test_the_end_rows_settle_with_the_membrane_and_leave_no_lip(membrane_run):
    """Issue 20: while the membrane settles its end rows move radially with it, so at the start of
    shear they lie at the free rows' radius within one membrane-sphere diameter (they stayed at the
    rigid wall's radius before, a lip whose inclined bonds pulled the membrane into tension)."""
    stdout = (membrane_run.path / "stdout.txt").read_text()
    done = re.search(r"CTT_MEMBRANE_DONE .* radius_free (\S+) radius_ends (\S+)", stdout)
    installed = float(re.search(r"CTT_MEMBRANE_INSTALLED R (\S+)", stdout).group(1))
    d = _record(membrane_run)["diameter"]
    free, ends = float(done.group(1)), float(done.group(2))
    assert abs(ends - free) < 0.1 * d
    assert abs(free - 0.5 * d - installed) > abs(ends - free)  # the membrane moved, and the ends with it


@pytest.mark.solver
def test_sigma_r_is_the_pressure_on_the_free_membrane_and_holds_sigma3(membrane_run):
    """Issue 20: the table's σr is the grains' radial force on the free rows over their share of the
    height (the end rows, clamped to the platens in shear, report their radial reaction apart); over
    the shear stage its mean lies within ±5 % of σ3 and every row within ±15 %."""
    table = pd.read_csv(membrane_run.path / "results.csv")
    shear = table[(table["stage"] == "shear") & (table["eps_a"] > 0.005)]
    assert shear["sigma_r"].mean() == pytest.approx(1.0e5, rel=0.05)
    assert shear["sigma_r"].between(0.85e5, 1.15e5).all(), shear["sigma_r"].describe()
    own = pd.read_csv(membrane_run.path / "membrane.csv")
    ends = own["radial_force_end_rows"].to_numpy()
    assert ends == pytest.approx((own["radial_force"] - own["radial_force_free"]).to_numpy())
    assert ends[-1] > 0  # the clamped ends hold part of the bulging sample


def _shell_ratio(run) -> float:
    """The membrane's own axial force slope over shell theory's 2π R E_2D (one run)."""
    own = pd.read_csv(run.path / "membrane.csv")
    record = _record(run)
    engine = json.loads((run.path / "status.json").read_text())["engine"]
    modulus = lattice_modulus(record["bond_kn"], record["bond_ks"] if engine == "yade" else 0.0)
    stdout = (run.path / "stdout.txt").read_text()
    radius = float(re.search(r"CTT_MEMBRANE_INSTALLED R (\S+)", stdout).group(1)) + 0.5 * record["diameter"]
    return np.polyfit(own["eps_a"], own["axial_force"], 1)[0] / (2 * math.pi * radius * modulus)


@pytest.mark.solver
def test_membrane_axial_force_follows_compression_shell_theory(membrane_run, tmp_path_factory):
    """The membrane's own axial force (its bonds' push on the end rows) grows with the axial strain
    as a thin shell's, 2π R E_2D εa (Henkel & Gilbert 1952), with the lattice's in-plane modulus:
    harmonic bonds (LIGGGHTS) have no shear spring, YADE's bonds have ks. Within 25 % on the mean
    over the five packings of tests/test_membrane_vs_wall.py (the same runs, shared): one packing
    scatters by ±15 % (LIGGGHTS 1.08-1.32, YADE 0.82-1.02 measured), within 45 % each."""
    from orchestrator.series.sweep import Member, Series, run_series

    from .test_membrane_vs_wall import SEEDS

    own = pd.read_csv(membrane_run.path / "membrane.csv")
    engine = json.loads((membrane_run.path / "status.json").read_text())["engine"]
    series = Series("membrane-shell", "issue 20: membrane against shell theory", {}, "product")
    for seed in SEEDS:
        series.members.append(Member(len(series.members) + 1, {"seed": seed}, membrane_pair(engine, seed)[0]))
    record = json.loads((run_series(series, _shared_runs(tmp_path_factory, MEMBRANE_RUNS), workers=2, quiet=True)
                         / "series.json").read_text())
    assert all(m["state"] == "finished" for m in record["members"]), record["members"]
    from orchestrator.run.rundir import RunDir

    ratios = [_shell_ratio(RunDir(Path(m["run_dir"]))) for m in record["members"]]
    assert np.mean(ratios) == pytest.approx(1.0, abs=0.25), ratios
    assert all(0.55 < r < 1.45 for r in ratios), ratios
    # the grains' load on the end rows (fixed to the platens) is sample load, counted in sigma_a: the
    # grains can only push the rows towards the platens (compressive contacts, the platen behind)
    for column in ("grain_force_top_row", "grain_force_bottom_row"):
        assert (own[column] >= -1e-9).all() and own[column].mean() > 0.1


@pytest.mark.solver
def test_liggghts_pressure_approximation_error_is_measured(membrane_run):
    own = pd.read_csv(membrane_run.path / "membrane.csv")
    if "pressure_error" not in own.columns:
        pytest.skip("YADE applies seed 000 Eq. 1 exactly")
    # the atom-style load (chord x row spacing, radial) against the exact triangle formula: the total
    # on the free rows agrees closely, the per-sphere vectors less so (dimples tilt the triangles)
    assert own["pressure_error"].abs().max() < 0.02
    assert (own["pressure_error_rms"] > 0).all() and (own["pressure_error_rms"] < 1.0).all()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_bond_beyond_its_strength_breaks_and_is_counted(engine, tmp_path):
    spec = rebuild(load_spec(MEMBRANE), {"engine": engine, "name": "weak_membrane",
                                         "boundary": {"bond_strength": WEAK_BONDS[engine]},
                                         "stages": {"shear": {"target_axial_strain": 0.10}}})
    run = _run(spec, tmp_path)
    own = pd.read_csv(run.path / "membrane.csv")
    assert own["broken_bonds"].iloc[-1] > 0
    assert own["broken_bonds"].is_monotonic_increasing
    if engine == "liggghts":  # the deck logs every break with the force that exceeded the strength
        breaking_force = _record(run)["bond_force"]
        forces = [float(f) for f in re.findall(r"CTT_BOND_BROKEN .* force (\S+)", (run.path / "stdout.txt").read_text())]
        assert forces and min(forces) >= breaking_force
