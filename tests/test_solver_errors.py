"""Solver failures: a missing binary says how to install it; an ERROR line keeps the run dir."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from orchestrator.core.errors import SolverFailed, SolverNotFound
from orchestrator.run.rundir import RunDir
from orchestrator.engines import engine
from orchestrator.run.process import execute

from .conftest import ROOT, SMOKE, needs_liggghts


def _run_dir_with_deck(path, deck: str) -> RunDir:
    run = RunDir(path)
    run.path.mkdir()
    (run.path / "in.triaxial").write_text(deck)
    return run


def test_missing_binary_says_how_to_install(tmp_path):
    runs = tmp_path / "runs"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli.main", "run", str(SMOKE), "--runs-dir", str(runs),
                           "--quiet"], capture_output=True, text=True, cwd=ROOT,
                          env={**os.environ, "CTT_LIGGGHTS": "liggghts-that-does-not-exist"})
    assert proc.returncode == SolverNotFound.exit_code
    assert "apt-get install -y liggghts" in proc.stderr
    assert not runs.exists() or not any(runs.iterdir())


def test_version_names_ctt_and_each_solver_or_how_to_install_it():
    from orchestrator import __version__

    env = {**os.environ, "CTT_LIGGGHTS": "liggghts-that-does-not-exist"}
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli.main", "--version"], capture_output=True,
                          text=True, cwd=ROOT, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith(f"ctt {__version__} (Python ")
    assert lines[1].startswith("liggghts: not found") and "apt-get install -y liggghts" in lines[1]
    assert lines[2].startswith("yade: ")


@needs_liggghts
@pytest.mark.solver
def test_solver_error_line_is_raised_and_run_dir_kept(tmp_path):
    run = _run_dir_with_deck(tmp_path / "broken", "units si\nthis_is_not_a_command 1 2 3\n")
    with pytest.raises(SolverFailed) as info:
        execute(run, engine("liggghts").command(), timeout=60)
    assert "ERROR" in str(info.value)
    assert "this_is_not_a_command" in str(info.value) or "Unknown command" in str(info.value)
    status = json.loads((run.path / "status.json").read_text())
    assert status["state"] == "failed" and "ERROR" in status["reason"]
    assert (run.path / "stdout.txt").exists()


@needs_liggghts
@pytest.mark.solver
def test_timeout_kills_and_records(tmp_path):
    run = _run_dir_with_deck(tmp_path / "slow", "units si\nshell sleep 30\n")
    with pytest.raises(SolverFailed, match="timed out"):
        execute(run, engine("liggghts").command(), timeout=1.0, poll_seconds=0.1)
    assert json.loads((run.path / "status.json").read_text())["state"] == "failed"
