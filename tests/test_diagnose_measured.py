"""Measured data for diagnose: σ3 from a comment or a column, uncertainty columns, clear errors;
and the CLI stops on bad input before any solver starts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestrator.cli.main import main
from orchestrator.analysis.measured import MeasuredDataError, read_measured, require_sigma3

from .conftest import SMOKE


def _write(tmp_path: Path, text: str, name: str = "m.csv") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_sigma3_from_a_comment_and_uncertainty_columns(tmp_path):
    path = _write(tmp_path, "# loose sand\n# sigma3 = 0.12 MPa, drained\n"
                            "eps_a [%], q [kPa], eps_v [%], q_err [kPa], eps_v_err [%]\n"
                            "0, 0, 0, 1.0, 0.01\n1, 50, 0.1, 1.5, 0.02\n2, 70, 0.05, 2.0, 0.02\n")
    m = read_measured(path)
    assert m.sigma3 is None and m.sigma3_comment == pytest.approx(120e3)
    assert require_sigma3(m) == pytest.approx(120e3)
    np.testing.assert_allclose(m.q_err, [1e3, 1.5e3, 2e3])
    np.testing.assert_allclose(m.eps_v_err, [1e-4, 2e-4, 2e-4])


@pytest.mark.parametrize("text,expected", [
    ("# sigma3 = 100\neps_a [%], q [kPa]\n0, 0\n1, 5\n", ["line 1", "sigma3 comment", "no unit", "kPa"]),
    ("# sigma3 = 100 psi\neps_a [%], q [kPa]\n0, 0\n1, 5\n", ["[psi]", "allowed"]),
    ("# sigma3 = 100 kPa\neps_a [%], q [kPa], sigma3 [kPa]\n0, 0, 150\n1, 5, 150\n", ["disagrees", "within 5 %"]),
    ("eps_a [%], q [kPa], q_err [kPa]\n0, 0, 1\n1, 5, -1\n", ["line 3, column q_err", "negative uncertainty"]),
    ("eps_a [%], q [kPa], eps_v_err [%]\n0, 0, 1\n1, 5, 1\n", ["column eps_v_err", "without its column eps_v"]),
    ("eps_a [%], q [kPa], q_err\n0, 0, 1\n1, 5, 1\n", ["column 3 'q_err'", "no unit in [brackets]"]),
    # the sample's geometry comments
    ("# height = 12\neps_a [%], q [kPa]\n0, 0\n1, 5\n", ["line 1", "height comment", "no unit", "mm"]),
    ("# height = 12 in\neps_a [%], q [kPa]\n0, 0\n1, 5\n", ["[in]", "allowed", "m, cm, mm"]),
    ("# x\n# diameter = -5 mm\neps_a [%], q [kPa]\n0, 0\n1, 5\n", ["line 2", "positive sample diameter"]),
    ("# height = 0 m\neps_a [%], q [kPa]\n0, 0\n1, 5\n", ["positive sample height"]),
    # the number of replicate specimens averaged
    ("# specimens = 2.5\neps_a [%], q [kPa]\n0, 0\n1, 5\n", ["line 1", "specimens = '2.5'", "whole number"]),
    ("# x\n# replicates: 0\neps_a [%], q [kPa]\n0, 0\n1, 5\n", ["line 2", "from 1 to"]),
])
def test_bad_files_give_one_clear_line(tmp_path, text, expected):
    path = _write(tmp_path, text)
    with pytest.raises(MeasuredDataError) as info:
        read_measured(path)
    line = info.value.lines[0]
    assert len(info.value.lines) == 1 and line.startswith(f"{path}: ")
    for part in expected:
        assert part in line, (part, line)


def test_the_number_of_specimens_averaged_from_a_comment(tmp_path):
    plain = read_measured(_write(tmp_path, "# sigma3 = 100 kPa\neps_a [%], q [kPa]\n0, 0\n1, 5\n", "a.csv"))
    assert plain.specimens == 1
    text = "# dense sand; specimens = 4 (mean curve)\n# sigma3 = 100 kPa\neps_a [%], q [kPa]\n0, 0\n1, 5\n"
    assert read_measured(_write(tmp_path, text, "b.csv")).specimens == 4
    # only a comment that starts with the key (or has it after a comma, semicolon or parenthesis) states it
    text = "# two broken test specimens = 2 were discarded\n"
    assert read_measured(_write(tmp_path, text + "eps_a [%], q [kPa]\n0, 0\n1, 5\n", "c.csv")).specimens == 1


def test_diagnose_stops_before_any_solver_on_bad_input(tmp_path, capsys):
    runs = tmp_path / "runs"
    no_sigma3 = _write(tmp_path, "eps_a [%], q [kPa]\n0, 0\n1, 5\n2, 7\n")
    code = main(["diagnose", "--spec", str(SMOKE), "--measured", str(no_sigma3), "--out", str(tmp_path / "o"),
                 "--runs-dir", str(runs)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no confining pressure" in err[0] and str(no_sigma3) in err[0]
    good = _write(tmp_path, "# sigma3 = 100 kPa\neps_a [%], q [kPa]\n0, 0\n1, 5\n2, 7\n", "good.csv")
    code = main(["diagnose", "--spec", str(SMOKE), "--measured", str(good), "--out", str(tmp_path / "o"),
                 "--runs-dir", str(runs), "--effects", "no_such_effect"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "unknown effect" in err[0] and "rolling_resistance" in err[0]
    code = main(["synth", "--spec", str(SMOKE), "--sigma3", "1e5", "--noise", "q=lots", "--out", str(tmp_path / "s"),
                 "--runs-dir", str(runs)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--noise" in err[0]
    assert not runs.exists()  # nothing was run


def test_sample_height_and_diameter_from_comments(tmp_path):
    path = _write(tmp_path, "# short sample, grain diameter = 2 mm\n# sigma3 = 60 kPa, height = 12 mm\n"
                            "# sample diameter: 1.2 cm\neps_a [%], q [kPa]\n0, 0\n1, 5\n")
    m = read_measured(path)
    assert m.height == pytest.approx(0.012) and m.diameter == pytest.approx(0.012)  # not the grain diameter
    plain = read_measured(_write(tmp_path, "# sigma3 = 60 kPa\neps_a [%], q [kPa]\n0, 0\n1, 5\n", "p.csv"))
    assert plain.height is None and plain.diameter is None  # the base spec's geometry


def test_diagnose_stops_on_a_sample_smaller_than_its_grains(tmp_path, capsys):
    runs = tmp_path / "runs"
    tiny = _write(tmp_path, "# sigma3 = 100 kPa\n# height = 4 mm\neps_a [%], q [kPa]\n0, 0\n1, 5\n2, 7\n")
    code = main(["diagnose", "--spec", str(SMOKE), "--measured", str(tiny), "--out", str(tmp_path / "o"),
                 "--runs-dir", str(runs)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and str(tiny) in err[0] and "height = 4 mm" in err[0]
    code = main(["synth", "--spec", str(SMOKE), "--sigma3", "1e5", "--height", "-0.01", "--out", str(tmp_path / "s"),
                 "--runs-dir", str(runs)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--height" in err[0]
    assert not runs.exists()
