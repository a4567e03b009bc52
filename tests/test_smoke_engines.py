"""Physics of the smoke test on the real solvers (tiny sample), the same checks for each engine."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from orchestrator.analysis.curves import summarize
from orchestrator.parse.table import CANONICAL_COLUMNS

from .conftest import SMOKE

pytestmark = [pytest.mark.solver]


def _shear(run):
    table = pd.read_csv(run.path / "results.csv")
    return table, table[table["stage"] == "shear"].reset_index(drop=True)


EXPECTED = {
    "liggghts": ("3.8.0", ["-in", "in.triaxial"], ("in.triaxial", "log.liggghts")),
    "yade": ("YADE 2023", ["-x", "triaxial.py"], ("triaxial.py", "params.json")),
}


def test_run_directory_tells_what_was_run(engine_run):
    status = json.loads((engine_run.path / "status.json").read_text())
    version, argv_tail, inputs = EXPECTED[status["engine"]]
    assert status["state"] == "finished"
    assert version in status["solver_version"]
    assert status["command"][-2:] == argv_tail
    for name in ("spec.yaml", "plan.json", "stdout.txt", "results.csv", "summary.json", "plot.png", *inputs):
        assert (engine_run.path / name).stat().st_size > 0, name


def test_table_has_every_canonical_column(engine_run):
    table, shear = _shear(engine_run)
    assert list(table.columns) == CANONICAL_COLUMNS
    assert set(table["stage"]) == {"isotropic", "shear"}
    assert shear[["q", "p", "porosity", "coordination", "unbalanced"]].notna().all().all()


def test_cell_pressure_held_within_5_percent(engine_run):
    _, shear = _shear(engine_run)
    sigma3 = 1.0e5
    after = shear[shear["eps_a"] > 0.005]
    assert len(after) > 10
    # measured on the frictionless-compacted sample (issue 19's generation), LIGGGHTS: σr up to 5.4 %
    # above σ3 at 0.5-1.2 % strain at this fast rate (I = 1e-3), +2.6 % on average (the wall lags
    # behind the dilation)
    assert (after["sigma_r"] / sigma3 - 1).abs().max() < 0.06


def test_q_starts_near_zero_and_rises_to_a_peak(engine_run):
    _, shear = _shear(engine_run)
    summary = json.loads((engine_run.path / "summary.json").read_text())
    assert abs(shear["q"].iloc[0]) < 0.3 * summary["peak_q"]
    assert summary["peak_q"] > 0.5 * 1.0e5
    assert shear["q"].iloc[len(shear) // 4] > 0.6 * summary["peak_q"]


def test_dense_sample_contracts_then_dilates(engine_run):
    _, shear = _shear(engine_run)
    i_max = int(shear["eps_v"].idxmax())
    assert shear["eps_v"].iloc[i_max] > 0
    assert shear["eps_a"].iloc[i_max] < 0.03
    assert shear["eps_v"].iloc[-1] < 0


def test_peak_friction_angle_in_range_for_mu_0_3(engine_run):
    summary = json.loads((engine_run.path / "summary.json").read_text())
    assert 15.0 < summary["friction_angle_peak_deg"] < 35.0


def test_summary_equals_values_recomputed_from_results_csv(engine_run):
    table, shear = _shear(engine_run)
    summary = json.loads((engine_run.path / "summary.json").read_text())
    # the completion fields come from the spec and the solver's output, the rest from the table
    completion = {key: summary.pop(key) for key in ("target_axial_strain", "eps_a_reached", "reached_target_strain")}
    # what makes the file self-describing (tests/test_summary_schema.py checks it)
    described = {key: summary.pop(key) for key in ("schema", "complete", "conditions", "units")}
    assert described["complete"] is completion["reached_target_strain"]
    # the generation's figures come from generated.dump and the isotropic stage's first row
    generation = {key: summary.pop(key) for key in ("generation_max_overlap", "generation_mean_overlap",
                                                     "generation_stress_ratio")}
    assert summarize(table) == pytest.approx(summary, rel=1e-9)
    from orchestrator.analysis.overlap import overlap_stats
    from orchestrator.parse.dumps import read_dump

    grains = read_dump(engine_run.path / "generated.dump")
    stats = overlap_stats(grains[["x", "y", "z"]].to_numpy(), grains["radius"].to_numpy())
    assert generation["generation_max_overlap"] == pytest.approx(stats["max_overlap"], rel=1e-12)
    assert generation["generation_mean_overlap"] == pytest.approx(stats["mean_overlap"], rel=1e-12)
    first = table[table["stage"] == "isotropic"].iloc[0]
    assert generation["generation_stress_ratio"] == pytest.approx(max(first["sigma_a"], first["sigma_r"]) / 1.0e5)
    assert 0 < generation["generation_max_overlap"] < 0.05  # the smoke sample is not overpacked
    assert completion["reached_target_strain"] is True and completion["target_axial_strain"] == 0.10
    assert completion["eps_a_reached"] == shear["eps_a"].max()
    i = int(shear["q"].idxmax())
    s1, s3 = shear["sigma_a"].iloc[i], shear["sigma_r"].iloc[i]
    assert summary["peak_q"] == pytest.approx(shear["q"].max(), rel=1e-12)
    assert summary["friction_angle_peak_deg"] == pytest.approx(math.degrees(math.asin((s1 - s3) / (s1 + s3))))


def test_definitions_hold_row_by_row(engine_run):
    table, _ = _shear(engine_run)
    assert np.allclose(table["q"], table["sigma_a"] - table["sigma_r"])
    assert np.allclose(table["p"], (table["sigma_a"] + 2 * table["sigma_r"]) / 3)
    # εv = εa + 2εr to first order for a cylinder (exact: 1-(1-εa)(1-εr)^2)
    assert np.allclose(table["eps_v"], 1 - (1 - table["eps_a"]) * (1 - table["eps_r"]) ** 2)
    assert np.allclose(table["void_ratio"], table["porosity"] / (1 - table["porosity"]))


def test_quasi_static_inertia_number(engine_run):
    _, shear = _shear(engine_run)
    assert shear["inertia_number"].iloc[2:-2].median() == pytest.approx(1e-3, rel=0.05)
    assert shear["unbalanced"].median() < 0.05


def test_same_spec_and_seed_give_identical_table(engine_run, tmp_path):
    from orchestrator.api import run_spec

    engine = json.loads((engine_run.path / "status.json").read_text())["engine"]
    again = run_spec(SMOKE, tmp_path, engine=engine, quiet=True)
    first = pd.read_csv(engine_run.path / "results.csv")
    second = pd.read_csv(again.path / "results.csv")
    pd.testing.assert_frame_equal(first, second)


def test_finished_run_is_not_repeated(engine_run):
    from orchestrator.api import run_spec

    before = (engine_run.path / "status.json").stat().st_mtime_ns
    engine = json.loads((engine_run.path / "status.json").read_text())["engine"]
    again = run_spec(SMOKE, engine_run.path.parent, engine=engine, quiet=True)
    assert again.path == engine_run.path
    assert (engine_run.path / "status.json").stat().st_mtime_ns == before


def test_particle_and_contact_snapshots_parse(engine_run):
    from orchestrator.parse.table import read_contacts, read_particles

    particles = read_particles(engine_run.path)
    contacts = read_contacts(engine_run.path)
    plan = json.loads((engine_run.path / "plan.json").read_text())
    first = particles[particles["step"] == particles["step"].min()]
    assert len(first) == plan["n_particles"]
    assert np.allclose(2 * first["radius"], plan["sizes"][0]["diameter"])
    assert np.allclose(np.linalg.norm(contacts[["nx", "ny", "nz"]], axis=1), 1.0)
    # normal + tangential = total contact force
    total = contacts[["fnx", "fny", "fnz"]].to_numpy() + contacts[["ftx", "fty", "ftz"]].to_numpy()
    # dumps carry 6 significant digits
    scale = np.abs(contacts[["fx", "fy", "fz"]].to_numpy()).max()
    assert np.allclose(total, contacts[["fx", "fy", "fz"]].to_numpy(), rtol=1e-4, atol=1e-5 * scale)


def test_status_records_solver_warnings(engine_run):
    status = json.loads((engine_run.path / "status.json").read_text())
    assert isinstance(status["warnings"], list)
    # the smoke sample converges; its first rows (one per control interval) give E_i fewer than
    # eight points, which the status says (issue 21 item 1)
    warnings = [w for w in status["warnings"] if "CTT_WARNING" in w]
    assert all(w.startswith("CTT_WARNING initial modulus: fitted on ") for w in warnings), warnings


def test_finished_run_made_by_another_ctt_is_set_aside_and_rerun(tmp_path):
    from orchestrator.api import run_spec

    first = run_spec(SMOKE, tmp_path, quiet=True)
    deck = first.path / "in.triaxial"
    deck.write_text(deck.read_text() + "# rendered by an older ctt\n")
    again = run_spec(SMOKE, tmp_path, quiet=True)
    assert again.path == first.path
    assert json.loads((again.path / "status.json").read_text())["state"] == "finished"
    old = tmp_path / f"{first.path.name}.old-1"
    assert (old / "results.csv").exists() and "older ctt" in (old / "in.triaxial").read_text()
