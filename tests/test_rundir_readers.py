"""RunDir reads what it writes: one reader per file, a one-line ParseError naming a missing or
damaged file, and strict JSON (no bare NaN) in everything it writes."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from orchestrator.core.errors import ParseError
from orchestrator.parse.table import CANONICAL_COLUMNS
from orchestrator.run.rundir import PLAN_JSON, RESULTS, SPEC, STATUS, SUMMARY, RunDir

from .conftest import SMOKE


def _strict(text: str):
    def no_constant(token):
        raise AssertionError(f"bare {token} in JSON written by ctt")

    return json.loads(text, parse_constant=no_constant)


@pytest.fixture
def run(tmp_path):
    run = RunDir(tmp_path / "smoke-00000000")
    run.path.mkdir()
    return run


def _table(n_shear: int = 6) -> pd.DataFrame:
    rows = []
    for i, (stage, e) in enumerate([("isotropic", 0.0)] + [("shear", 0.01 * k) for k in range(n_shear)]):
        q = 1.0e6 * e
        rows.append({"step": 100 * i, "time": 1e-3 * i, "eps_a": e, "eps_r": -0.3 * e, "eps_v": 0.4 * e,
                     "sigma_a": 1e5 + q, "sigma_r": 1e5, "q": q, "p": 1e5 + q / 3, "stress_ratio": 1 + q / 1e5,
                     "porosity": 0.4, "void_ratio": 0.67, "coordination": 4.0, "inertia_number": 1e-3,
                     "unbalanced": 0.01, "wall_radius": 0.006, "height": 0.024 * (1 - e), "stage": stage})
    return pd.DataFrame(rows, columns=CANONICAL_COLUMNS)


# --------------------------------------------------------------------------- round trips


def test_the_spec_reads_back_as_written_and_as_a_valid_spec(run):
    from orchestrator.spec.loading import load_spec, spec_to_dict

    spec = load_spec(SMOKE)
    run.write_inputs({"in.test": "x\n"}, spec_to_dict(spec))
    assert run.spec_data() == spec_to_dict(spec)
    assert run.spec() == spec


def test_summary_plan_status_and_results_read_back(run):
    run.write_json(SUMMARY, {"peak_q": 1.5e5, "flag": True})
    run.write_json(PLAN_JSON, {"n_particles": 10})
    run.write_status(state="finished", engine="liggghts")
    table = _table()
    run.write_file(RESULTS, table.to_csv(index=False))
    assert run.summary() == {"peak_q": 1.5e5, "flag": True}
    assert run.plan() == {"n_particles": 10}
    assert run.read_status()["state"] == "finished" and run.read_status()["engine"] == "liggghts"
    pd.testing.assert_frame_equal(run.results(("eps_a", "q")), table)
    assert run.stdout() is None
    (run.path / "stdout.txt").write_bytes(b"CTT_DONE \xff\n")
    assert run.stdout() == "CTT_DONE \ufffd\n"


# --------------------------------------------------------------------------- missing and damaged files


@pytest.mark.parametrize("reader, name", [("spec_data", SPEC), ("spec", SPEC), ("plan", PLAN_JSON),
                                          ("summary", SUMMARY), ("results", RESULTS)])
def test_a_missing_file_is_one_line_naming_it(run, reader, name):
    with pytest.raises(ParseError) as info:
        getattr(run, reader)()
    line = str(info.value)
    assert "\n" not in line and str(run.path / name) in line and "missing" in line


@pytest.mark.parametrize("reader, name, text", [
    ("summary", SUMMARY, '{"peak_q": 1.0'),
    ("plan", PLAN_JSON, "{not json"),
    ("summary", SUMMARY, "[1, 2]"),
    ("spec_data", SPEC, "name: [unclosed\n"),
    ("spec_data", SPEC, "just text\n"),
    ("results", RESULTS, ""),
])
def test_a_damaged_file_is_one_line_naming_it(run, reader, name, text):
    (run.path / name).write_text(text)
    with pytest.raises(ParseError) as info:
        getattr(run, reader)()
    line = str(info.value)
    assert "\n" not in line and str(run.path / name) in line and "unreadable" in line


def test_undecodable_bytes_and_a_directory_in_place_of_a_file_are_damaged(run):
    (run.path / SUMMARY).write_bytes(b"\xff\xfe{")
    (run.path / PLAN_JSON).mkdir()
    for reader, name in (("summary", SUMMARY), ("plan", PLAN_JSON)):
        with pytest.raises(ParseError, match="unreadable") as info:
            getattr(run, reader)()
        assert str(run.path / name) in str(info.value)


def test_a_results_table_without_a_needed_column_says_which(run):
    run.write_file(RESULTS, _table().drop(columns=["eps_v"]).to_csv(index=False))
    with pytest.raises(ParseError, match="column eps_v is missing"):
        run.results(("eps_a", "eps_v"))


def test_a_spec_that_no_longer_validates_is_a_parse_error(run):
    (run.path / SPEC).write_text("name: smoke\nengine: liggghts\n")
    with pytest.raises(ParseError, match="not a valid spec") as info:
        run.spec()
    assert str(run.path / SPEC) in str(info.value)


def test_a_damaged_status_reads_as_none_written_and_is_replaced(run):
    (run.path / STATUS).write_text("{half")
    assert run.read_status() == {}
    run.write_status(state="failed", reason="x")
    assert run.read_status()["state"] == "failed"


# --------------------------------------------------------------------------- strict JSON


def test_status_and_summary_never_hold_a_bare_nan(run):
    status = run.write_status(state="finished", solver_seconds=float("nan"), np_value=np.float64("inf"),
                              nested={"a": [1.0, float("-inf")]})
    on_disk = _strict((run.path / STATUS).read_text())
    assert on_disk["solver_seconds"] is None and on_disk["np_value"] is None
    assert on_disk["nested"] == {"a": [1.0, None]} and status["solver_seconds"] is None
    run.write_json(SUMMARY, {"youngs_modulus_e50": float("nan"), "n": np.int64(3)})
    assert _strict((run.path / SUMMARY).read_text()) == {"youngs_modulus_e50": None, "n": 3}


def test_write_results_writes_strict_json_for_a_summary_with_nan(run):
    from orchestrator.results import Outputs, write_results

    table = _table()
    write_results(run, Outputs(table), {"peak_q": 5.0e4, "poisson_ratio_initial": float("nan")})
    assert _strict((run.path / SUMMARY).read_text()) == {"peak_q": 5.0e4, "poisson_ratio_initial": None}
    assert run.summary()["poisson_ratio_initial"] is None
    pd.testing.assert_frame_equal(run.results(), table)
    assert (run.path / "plot.png").stat().st_size > 1000
    assert (run.path / "plot.pdf").read_bytes()[:5] == b"%PDF-"  # the lab report's figure, also as PDF
    assert not (run.path / "membrane.csv").exists()


def test_plot_title_gives_the_conditions_and_the_peak_is_the_largest_q():
    from orchestrator.report.plots import peak_point, plot_title

    title = plot_title("smoke-1a2b3c4d", {"sigma3": 1.0e5, "engine": "yade", "grains": 389, "porosity": 0.4213,
                                           "inertia_number": 1.0e-3})
    assert title == "smoke-1a2b3c4d\nσ3 = 100 kPa, yade, 389 grains, n0 = 0.421, I = 0.001"
    assert plot_title("bare", {"sigma3": None}) == "bare"
    table = _table()
    shear = table[table["stage"] == "shear"]
    eps, q = peak_point(table)
    assert q == shear["q"].max() and eps == shear.loc[shear["q"].idxmax(), "eps_a"]


# --------------------------------------------------------------------------- the readers' users


def test_read_curve_names_a_missing_results_table(tmp_path):
    from orchestrator.diagnose.runs import read_curve

    with pytest.raises(ParseError, match="results.csv: missing"):
        read_curve(tmp_path)
    RunDir(tmp_path).write_file(RESULTS, _table().to_csv(index=False))
    curve = read_curve(tmp_path)
    assert len(curve.eps_a) == 6 and math.isclose(curve.q[-1], 5.0e4)


def test_compare_names_a_damaged_results_table(run):
    from orchestrator.report.compare import load_runs

    (run.path / RESULTS).write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ParseError, match="results.csv: unreadable"):
        load_runs([run.path])


def test_compare_reads_a_run_with_damaged_side_files(run):
    from orchestrator.report.compare import load_runs

    run.write_file(RESULTS, _table().to_csv(index=False))
    (run.path / SPEC).write_text(":\n  - [")
    (run.path / SUMMARY).write_text("{")
    (loaded,) = load_runs([run.path])
    assert loaded.spec == {} and loaded.engine == "unknown" and len(loaded.shear) == 6
    assert any("state is 'unknown'" in w for w in loaded.warnings)
