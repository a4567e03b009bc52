"""The flexible bonded-sphere membrane (seed 000 §3) on the real YADE binary, smoke sample."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pandas as pd
import pytest

from orchestrator.membrane import enclosed_volume
from orchestrator.parsing.dumps import read_dump
from orchestrator.parsing.liggghts import read_particles
from orchestrator.specio import SpecError, load_spec, parse_spec, spec_to_dict

from .conftest import ROOT, needs_yade

MEMBRANE = ROOT / "configs" / "smoke_membrane.yaml"


@pytest.fixture(scope="module")
def membrane_run(tmp_path_factory):
    from orchestrator.api import run_spec

    return run_spec(MEMBRANE, tmp_path_factory.mktemp("membrane"), quiet=True)


def test_membrane_needs_yade_and_the_linear_law():
    data = spec_to_dict(load_spec(MEMBRANE))
    data["engine"] = "liggghts"
    with pytest.raises(SpecError) as info:
        parse_spec(data, "m.yaml")
    assert "m.yaml: boundary.type = 'membrane'" in str(info.value)


@needs_yade
@pytest.mark.solver
def test_membrane_volume_equals_the_cylinder_right_after_installation(membrane_run):
    stdout = (membrane_run.path / "stdout.txt").read_text()
    m = re.search(r"CTT_MEMBRANE_INSTALLED R (\S+) z_bottom (\S+) z_top (\S+)", stdout)
    radius, zb, zt = (float(v) for v in m.groups())
    params = json.loads((membrane_run.path / "params.json").read_text())["membrane"]
    pos = read_dump(membrane_run.path / "membrane_installed.dump").sort_values("id")[["x", "y", "z"]].to_numpy()
    volume = enclosed_volume(pos, np.asarray(params["triangles"]), zb, zt, 0.5 * params["diameter"])
    assert volume == pytest.approx(math.pi * radius**2 * (zt - zb), rel=0.005)


@needs_yade
@pytest.mark.solver
def test_no_grain_leaves_the_membrane_and_no_bond_breaks(membrane_run):
    params = json.loads((membrane_run.path / "params.json").read_text())["membrane"]
    membrane = read_dump(membrane_run.path / "membrane.dump")
    grains = read_particles(membrane_run.path)
    for step, g in grains.groupby("step"):
        shell = membrane[membrane["step"] == step]
        if shell.empty:
            continue
        outer = np.hypot(shell["x"], shell["y"]).max()
        assert (np.hypot(g["x"], g["y"]) < outer).all(), step
        assert (g["z"] > shell["z"].min() - params["diameter"]).all() and (g["z"] < shell["z"].max() + params["diameter"]).all()
    table = pd.read_csv(membrane_run.path / "membrane.csv")
    assert (table["broken_bonds"] == 0).all()


@needs_yade
@pytest.mark.solver
def test_membrane_bulges_and_the_volume_comes_from_it(membrane_run):
    table = pd.read_csv(membrane_run.path / "results.csv")
    shear = table[table["stage"] == "shear"]
    assert shear["wall_radius"].iloc[-1] > shear["wall_radius"].iloc[0]  # the membrane bulges out
    profile = pd.read_csv(membrane_run.path / "membrane_profile.csv")
    last = profile[profile["eps_a"] == profile["eps_a"].max()]
    middle = last.iloc[len(last) // 2]["radius"]
    assert middle > last.iloc[1]["radius"] and middle > last.iloc[-2]["radius"]  # barrel shape
    # the pressure the free membrane transmits to the grains stays near sigma3 while shearing
    own = pd.read_csv(membrane_run.path / "membrane.csv")
    assert own["transmitted_pressure"].mean() == pytest.approx(1.0e5, rel=0.15)
