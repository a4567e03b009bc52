"""ParaView/OVITO files of a run (issue 21 item 4), from both engines' smoke runs, read back with
meshio: the grain count and radii, the walls at the table's radius and platens, and the
laboratory frame (the platens' midpoint at rest, the grains' velocity field the affine one of
the imposed strain rate, −ε̇ (z − z_mid), in both engines)."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ElementTree

import meshio
import numpy as np
import pytest

from orchestrator.cli.main import main
from orchestrator.core.errors import ParseError
from orchestrator.parse.table import read_particles, read_raw_table
from orchestrator.report.vtk import write_vtk

pytestmark = pytest.mark.solver


def test_vtk_series_of_a_run(engine_run, tmp_path):
    out = tmp_path / "vtk"
    pvds = write_vtk(engine_run.path, out)
    assert sorted(p.name for p in pvds) == ["grains.pvd", "walls.pvd"]
    plan = json.loads((engine_run.path / "plan.json").read_text())
    grains = read_particles(engine_run.path)
    steps = sorted(grains["step"].unique())
    raw = read_raw_table(engine_run.path / "table_shear.txt").set_index("step")
    files = [d.get("file") for d in ElementTree.parse(out / "grains.pvd").getroot().iter("DataSet")]
    times = [float(d.get("timestep")) for d in ElementTree.parse(out / "grains.pvd").getroot().iter("DataSet")]
    assert len(files) == len(steps) and times == sorted(times)
    assert times == pytest.approx([s * plan["timestep"] for s in steps])
    midpoints, fits = [], []
    for k, (file, step) in enumerate(zip(files, steps)):
        mesh = meshio.read(out / file)
        snap = grains[grains["step"] == step].sort_values("id")
        assert len(mesh.points) == plan["n_particles"] == len(snap)
        order = np.argsort(mesh.point_data["id"])
        assert mesh.point_data["radius"][order] == pytest.approx(snap["radius"].to_numpy())
        walls = meshio.read(out / f"walls_{k:04d}.vtu")
        radial = np.hypot(walls.points[:48, 0], walls.points[:48, 1])
        assert radial == pytest.approx(raw.loc[step, "wall_radius"], rel=1e-9)
        z_bottom, z_top = walls.points[:, 2].min(), walls.points[:, 2].max()
        assert z_top - z_bottom == pytest.approx(raw.loc[step, "z_top"] - raw.loc[step, "z_bottom"], rel=1e-9)
        midpoints.append(0.5 * (z_top + z_bottom))
        assert mesh.points[:, 2].min() - mesh.point_data["radius"].max() < z_bottom + 1e-4 < mesh.points[:, 2].min()
        if k >= 1:  # shear under way: the affine part of the lab-frame velocity field
            slope, intercept = np.polyfit(mesh.points[:, 2], mesh.point_data["velocity"][:, 2], 1)
            platen_speed = plan["strain_rate"] * 0.5 * (z_top - z_bottom)
            fits.append((-slope / plan["strain_rate"], abs(slope * midpoints[-1] + intercept) / platen_speed))
    assert np.ptp(midpoints) < 1e-9  # the platens' midpoint is at rest: the laboratory frame
    rates, drifts = np.mean(fits, axis=0)  # per snapshot the tiny sample's grains fluctuate (YADE ±25 %)
    assert rates == pytest.approx(1.0, abs=0.2)  # the imposed strain rate, −dvz/dz = ε̇
    assert drifts < 0.3  # the sample's middle at rest (in LIGGGHTS' own frame it moves at the platen speed)


def test_ctt_vtk_command(engine_run, tmp_path, capsys):
    assert main(["vtk", str(engine_run.path), "--out", str(tmp_path / "v")]) == 0
    text = capsys.readouterr().out
    assert re.search(r"grains\.pvd \(\d+ snapshots\)", text) and "ParaView" in text
    with pytest.raises(ParseError, match="not a ctt run directory"):
        write_vtk(tmp_path)
