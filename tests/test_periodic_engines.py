"""The periodic cell on the real solvers (tiny samples): the servo holds the lateral stresses,
the reported stress is the Love–Weber average of the dumped contacts, the cell's strain is the
grains' mean strain, and an FCC array reaches Thornton's analytic peak stress ratio."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from orchestrator.engines import contract
from orchestrator.parse.table import minimum_image, read_contacts, read_particles, read_raw_table

from .conftest import ENGINE_MARKS, ROOT, _shared_runs

pytestmark = [pytest.mark.solver]

#: both engines run the same packing file (Hertz–Mindlin, 222 grains): the cross-engine test
#: compares them, the other tests check each
CROSS = ROOT / "configs" / "cross_engine_periodic.yaml"
ENGINES = [pytest.param(e, marks=m) for e, m in ENGINE_MARKS.items()]


@pytest.fixture(scope="module", params=ENGINES)
def cell_run(request, tmp_path_factory):
    from orchestrator.api import run_spec

    return run_spec(CROSS, _shared_runs(tmp_path_factory, f"periodic_{request.param}"), engine=request.param,
                    quiet=True)


def _shear(run) -> pd.DataFrame:
    table = pd.read_csv(run.path / "results.csv")
    return table[table["stage"] == "shear"].reset_index(drop=True)


def test_the_servo_holds_the_lateral_stress_at_sigma3(cell_run):
    shear = _shear(cell_run)
    sigma3 = 1.0e5
    after = shear[shear["eps_a"] > 0.005]
    assert len(after) > 20
    assert abs(after["sigma_r"].mean() / sigma3 - 1) < 0.02
    assert (after["sigma_r"] / sigma3 - 1).abs().max() < 0.05
    assert shear["eps_a"].iloc[-1] == pytest.approx(0.10, abs=0.003)


def test_the_table_stress_is_the_love_weber_average_of_the_dumped_contacts(cell_run):
    contacts = read_contacts(cell_run.path)
    cell = read_raw_table(cell_run.path / contract.TABLE_SHEAR, contract.PERIODIC_RAW_COLUMNS).set_index("step")
    checked = 0
    for step, group in contacts.groupby("step"):
        lx, ly, lz = cell.loc[float(step), ["lx", "ly", "lz"]]
        force = group[["fx", "fy", "fz"]].to_numpy()  # on grain 1; branch from grain 1 to grain 2
        branch = group[["lx", "ly", "lz"]].to_numpy()
        stress = -(force[:, :, None] * branch[:, None, :]).sum(axis=0) / (lx * ly * lz)
        table = cell.loc[float(step), ["sxx", "syy", "szz"]].to_numpy()
        assert np.diag(stress) == pytest.approx(table, rel=0.01)
        assert np.allclose(stress, stress.T, atol=0.02 * np.abs(table).max())  # no net couple
        checked += 1
    assert checked >= 4


def test_the_cell_strain_is_the_grains_mean_strain(cell_run):
    """εv and εa of the cell against the best affine fit of the grains' own displacements from the
    first to the last particle snapshot of shear (nearest-image displacements)."""
    particles = read_particles(cell_run.path).sort_values(["step", "id"])
    steps = sorted(particles["step"].unique())
    first, last = (particles[particles["step"] == s] for s in (steps[0], steps[-1]))
    cell = read_raw_table(cell_run.path / contract.TABLE_SHEAR, contract.PERIODIC_RAW_COLUMNS).set_index("step")
    sides0 = cell.loc[float(steps[0]), ["lx", "ly", "lz"]].to_numpy()
    sides1 = cell.loc[float(steps[-1]), ["lx", "ly", "lz"]].to_numpy()
    x0 = first[["x", "y", "z"]].to_numpy()
    x1 = last[["x", "y", "z"]].to_numpy()
    moved = minimum_image(x1 - x0, sides1)
    # displacement = (F - I) x0 + c, fitted per axis by least squares over every grain
    design = np.column_stack([x0, np.ones(len(x0))])
    gradient = np.linalg.lstsq(design, moved, rcond=None)[0][:3].T
    grain_strain = np.diag(gradient)
    cell_strain = sides1 / sides0 - 1
    assert grain_strain[2] == pytest.approx(cell_strain[2], rel=0.05)
    grain_volume = np.prod(1 + grain_strain) - 1
    cell_volume = np.prod(1 + cell_strain) - 1
    assert abs(grain_volume - cell_volume) < 0.1 * abs(cell_strain[2])


@pytest.fixture(scope="module")
def both_cells(tmp_path_factory):
    from orchestrator.api import run_spec

    if any(shutil.which(name) is None for name in ENGINE_MARKS):
        pytest.skip("needs both solvers")
    return {e: run_spec(CROSS, _shared_runs(tmp_path_factory, f"periodic_{e}"), engine=e, quiet=True)
            for e in ENGINE_MARKS}


def test_both_engines_agree_on_the_same_packing(both_cells):
    summaries = {e: json.loads((run.path / "summary.json").read_text()) for e, run in both_cells.items()}
    lig, yad = summaries["liggghts"], summaries["yade"]
    assert yad["youngs_modulus_initial"] == pytest.approx(lig["youngs_modulus_initial"], rel=0.10)
    assert yad["peak_q"] == pytest.approx(lig["peak_q"], rel=0.10)


FCC = ROOT / "configs" / "fcc_check.yaml"


def fcc_spec(folder: Path, friction: float) -> Path:
    """configs/fcc_check.yaml with friction μ (its packing file by absolute path)."""
    data = yaml.safe_load(FCC.read_text())
    data["name"] = f"fcc_mu{friction}"
    data["contact"]["friction"] = friction
    data["sample"]["generation"]["file"] = str(FCC.parent / data["sample"]["generation"]["file"])
    path = folder / f"fcc_mu{friction}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("engine", [pytest.param("liggghts", marks=ENGINE_MARKS["liggghts"]),
                                    pytest.param("yade", marks=ENGINE_MARKS["yade"])])
@pytest.mark.parametrize("friction", [0.1, 0.3])
def test_fcc_array_reaches_thorntons_peak_stress_ratio(engine, friction, tmp_path):
    """Thornton (1979): an FCC array of equal spheres with friction μ, compressed along a cube axis
    at constant lateral stress, peaks at σ1/σ3 = 2(1 + μ)/(1 − μ) (docs/method.md derives it)."""
    from orchestrator.api import run_spec

    run = run_spec(fcc_spec(tmp_path, friction), tmp_path / "runs", engine=engine, quiet=True)
    shear = _shear(run)
    ratio = (shear["sigma_a"] / shear["sigma_r"]).max()
    assert ratio == pytest.approx(2 * (1 + friction) / (1 - friction), rel=0.03)
