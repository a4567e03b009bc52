"""Bonds between grains without a solver: which pairs are bonded, what each engine is given, the
spec's and the engines' refusals, and the bond table's parsing (tests/test_bonds_engines.py runs
the solvers)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from orchestrator.api import render_spec
from orchestrator.core.errors import SpecError
from orchestrator.engines import contract
from orchestrator.parse.bonds import bond_summary, bond_table
from orchestrator.plan.bonds import BONDS_JSON, touching_pairs
from orchestrator.spec.loading import load_spec, parse_spec, spec_hash, spec_to_dict

ROOT = Path(__file__).resolve().parent.parent
BONDED = ROOT / "configs" / "smoke_bonded.yaml"
BONDED_YADE = ROOT / "configs" / "smoke_bonded_yade.yaml"


def _variant(path: Path, tmp_path: Path, change) -> Path:
    """A copy of a config (its packing file by absolute path) with ``change`` applied to its data."""
    data = yaml.safe_load(path.read_text())
    generation = data["sample"]["generation"]
    if "file" in generation:
        generation["file"] = str(path.parent / generation["file"])
    change(data)
    out = tmp_path / path.name
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def test_touching_pairs_takes_every_pair_within_the_gap_and_no_other():
    rng = np.random.default_rng(3)
    xyz = rng.uniform(0, 0.01, (300, 3))
    diameter = rng.uniform(0.001, 0.002, 300)
    pairs, distance = touching_pairs(xyz, diameter, 0.01)
    brute = {(i, j) for i in range(300) for j in range(i + 1, 300)
             if np.linalg.norm(xyz[i] - xyz[j]) <= 1.01 * (diameter[i] + diameter[j]) / 2}
    assert {tuple(p) for p in pairs.tolist()} == brute and brute
    assert np.allclose(distance, np.linalg.norm(xyz[pairs[:, 0]] - xyz[pairs[:, 1]], axis=1))


def test_touching_pairs_across_a_periodic_face_use_the_nearest_image():
    xyz = np.array([[0.0005, 0.005, 0.005], [0.0094, 0.005, 0.005], [0.005, 0.005, 0.005]])
    pairs, distance = touching_pairs(xyz, np.full(3, 0.002), 0.0, cell=(0.01, 0.01, 0.01))
    assert pairs.tolist() == [[0, 1]] and distance[0] == pytest.approx(0.0011)


def test_the_bonded_smoke_spec_renders_the_same_bonds_for_both_engines():
    lig = render_spec(load_spec(BONDED))
    yad = render_spec(load_spec(BONDED_YADE))
    bonds = json.loads(lig.files[BONDS_JSON])
    assert bonds["pairs"] == json.loads(yad.files[BONDS_JSON])["pairs"] and bonds["count"] > 300
    # LIGGGHTS: one bond type per bond, its rest length the installed distance, K = k_b / 2
    coeffs = lig.files["bond_coeffs.in"].splitlines()
    assert len(coeffs) == bonds["count"]
    first = coeffs[0].split()
    assert first[:2] == ["bond_coeff", "1"] and float(first[2]) == pytest.approx(0.5e5)
    assert float(first[3]) == bonds["distance"][0]
    data = lig.files["particles.data"]
    assert f"{bonds['count']} bonds" in data and f"{bonds['count']} bond types" in data
    i, j = bonds["pairs"][0]
    assert f"\n1 1 {i + 1} {j + 1}\n" in data
    deck = lig.files["in.triaxial"]
    assert "special_bonds   lj 1.0 1.0 1.0" in deck and "include         bond_coeffs.in" in deck
    assert "hybrid granular molecular" in deck
    # YADE: the same pairs, as 0-based body ids, with their installed overlaps
    params = json.loads(yad.files["params.json"])["bonds"]
    assert params["pairs"] == bonds["pairs"] and params["overlap"] == pytest.approx(bonds["overlap"])
    assert params["shear_strength"] == 1.0


def test_an_unset_bond_leaves_the_hash_of_every_other_spec_unchanged(tmp_path):
    spec = load_spec(ROOT / "configs" / "smoke.yaml")
    data = spec_to_dict(spec)
    assert data["contact"]["bond"] is None
    del data["contact"]["bond"]
    assert spec_hash(parse_spec(data, "x")) == spec_hash(spec)


@pytest.mark.parametrize("change, key", [
    (lambda d: d["contact"].update(law="hertz", kn=None, ks=None, youngs_modulus=1e8, poisson_ratio=0.3),
     "contact.law"),
    (lambda d: d["sample"].update(generation={"method": "radius_growth"}) or d["particles"].update(count=300),
     "sample.generation.method"),
    (lambda d: d["contact"]["bond"].update(contact_gap=0.2), "contact.bond.contact_gap"),
    (lambda d: d["contact"]["bond"].update(normal_strength=-1.0), "contact.bond.normal_strength"),
])
def test_the_spec_refuses_bonds_it_cannot_build(tmp_path, change, key):
    with pytest.raises(SpecError) as err:
        load_spec(_variant(BONDED, tmp_path, change))
    assert key in str(err.value).splitlines()[0]


def test_each_engine_refuses_the_bond_parts_it_lacks_in_one_line_naming_itself(tmp_path):
    lig = _variant(BONDED, tmp_path, lambda d: d["contact"]["bond"].update(shear_strength=1.0))
    with pytest.raises(SpecError) as err:
        render_spec(load_spec(lig), str(lig))
    line = str(err.value).splitlines()[0]
    assert "contact.bond.shear_strength = 1" in line and "engine liggghts" in line
    yad = _variant(BONDED, tmp_path, lambda d: d.update(engine="yade"))
    with pytest.raises(SpecError) as err:
        render_spec(load_spec(yad), str(yad))
    assert "contact.bond.shear_strength" in str(err.value) and "engine yade" in str(err.value)


@pytest.mark.parametrize("key", ["bending_stiffness", "twisting_stiffness"])
def test_liggghts_refuses_a_bond_moment(tmp_path, key):
    bad = _variant(BONDED, tmp_path, lambda d: d["contact"]["bond"].update({key: 1.0e-3}))
    with pytest.raises(SpecError) as err:
        render_spec(load_spec(bad), str(bad))
    assert f"contact.bond.{key} = 0.001" in str(err.value) and "engine liggghts" in str(err.value)


def test_ctt_run_refuses_a_liggghts_bond_with_a_shear_strength_before_any_run(tmp_path):
    bad = _variant(BONDED, tmp_path, lambda d: d["contact"]["bond"].update(shear_strength=1.0))
    done = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(bad), "--runs-dir",
                           str(tmp_path / "runs"), "--quiet"], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 2
    assert "contact.bond.shear_strength" in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").iterdir())


def test_the_bond_table_becomes_bonds_csv_and_summary_counts(tmp_path):
    (tmp_path / BONDS_JSON).write_text(json.dumps({"count": 10}))
    (tmp_path / contract.TABLE_BONDS).write_text(
        "step intact broken_tension broken_shear\n100 10 0 0\n200 10 0 0\n300 8 1 1\n300 7 2 1\n400 5 4 1\n")
    table = pd.DataFrame({"step": [100, 200, 250, 300, 400], "eps_a": [0, 0, 0.001, 0.002, 0.003],
                          "stage": ["isotropic", "shear", "shear", "shear", "shear"]})
    bonds = bond_table(tmp_path, table)
    assert bonds["intact"].tolist() == [10, 10, 10, 7, 5]  # a repeated step: its last row
    assert (bonds["intact"] + bonds["broken_tension"] + bonds["broken_shear"] == 10).all()
    summary = bond_summary(bonds, 10)
    assert summary == {"bonds_installed": 10, "bonds_broken_before_shear": 0, "bonds_intact": 5,
                       "bonds_broken_tension": 4, "bonds_broken_shear": 1}
