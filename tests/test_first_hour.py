"""What a new user meets first, with real LIGGGHTS on the smoke sample: the default path with the
progress bar; a solver never outlives ctt (SIGKILL, SIGHUP, an error inside ctt); one run directory,
one solver; --force keeps the old directory; a full disk ends the run as failed, with the reason."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator.core.errors import SolverFailed
from orchestrator.run.lock import process_alive

from .conftest import ROOT, SMOKE, needs_liggghts

pytestmark = [pytest.mark.solver, needs_liggghts]


def _ctt(*args: str) -> list[str]:
    return [sys.executable, "-m", "orchestrator.cli.main", *args]


def _start(*args: str) -> subprocess.Popen:
    return subprocess.Popen(_ctt(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)


def _slow_smoke(tmp_path: Path, inertia_number: str = "1.0e-4") -> Path:
    """The smoke spec with a slower shear (I = 1e-4: about 25 s of solver time), so a signal sent
    as soon as the solver has started always lands mid-run."""
    slow = tmp_path / "slow.yaml"
    slow.write_text(SMOKE.read_text().replace("inertia_number: 1.0e-3", f"inertia_number: {inertia_number}"))
    assert slow.read_text() != SMOKE.read_text()
    return slow


def _wait_for_solver(runs: Path, seconds: float = 60) -> tuple[Path, dict]:
    deadline = time.time() + seconds
    while time.time() < deadline:
        for path in runs.glob("*/status.json"):
            with contextlib.suppress(json.JSONDecodeError, FileNotFoundError):
                status = json.loads(path.read_text())
                if "solver_pid" in status and status.get("state") == "running":
                    return path.parent, status
        time.sleep(0.1)
    raise AssertionError("the solver did not start")


def _wait_for_output(run_dir: Path, seconds: float = 60) -> None:
    """Poll until the solver has written to its log (it is computing), instead of a fixed wait."""
    log, deadline = run_dir / "log.liggghts", time.time() + seconds
    while time.time() < deadline:
        if log.exists() and log.stat().st_size > 0:
            return
        time.sleep(0.05)
    raise AssertionError(f"the solver wrote nothing in {seconds} s")


def _gone_within(pid: int, seconds: float) -> bool:
    deadline = time.time() + seconds
    while time.time() < deadline:
        if not process_alive(pid):
            return True
        time.sleep(0.05)
    return False


def test_the_default_path_draws_the_bar_and_finishes(tmp_path):
    proc = subprocess.run(_ctt("run", str(SMOKE), "--runs-dir", str(tmp_path / "runs")), capture_output=True,
                          text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    drawn = proc.stderr.replace("\r", "\n")
    assert "shear εa" in drawn and "of 10.00 %" in drawn  # the stage, the strain, the time estimate
    assert "peak q =" in proc.stdout
    run_dir = next((tmp_path / "runs").glob("smoke-*"))
    assert json.loads((run_dir / "status.json").read_text())["state"] == "finished"
    assert json.loads((run_dir / "summary.json").read_text())["reached_target_strain"] is True


def test_sigkill_of_ctt_takes_the_solver_and_the_rerun_reports_it(tmp_path):
    # the rerun runs this spec to its end, so its shear is slowed less than _slow_smoke's (I = 3e-4:
    # measured 8 s of solver time, against the kill sent as soon as the solver has written its log;
    # a kill after the end would fail the 'running' check below, not pass silently)
    slow, runs = _slow_smoke(tmp_path, "3.0e-4"), tmp_path / "runs"
    ctt = _start("run", str(slow), "--runs-dir", str(runs), "--quiet")
    run_dir, status = _wait_for_solver(runs)
    _wait_for_output(run_dir)
    ctt.kill()  # SIGKILL: ctt cannot clean up; the solver must learn that its parent died
    ctt.communicate(timeout=30)
    assert _gone_within(status["solver_pid"], 5.0), "the solver outlived a SIGKILLed ctt"
    assert json.loads((run_dir / "status.json").read_text())["state"] == "running"  # what ctt left
    # the next ctt on that spec says what happened, keeps the interrupted directory, runs cleanly
    summarize = subprocess.run(_ctt("summarize", str(run_dir)), capture_output=True, text=True, cwd=ROOT)
    assert "interrupted: ctt (pid" in summarize.stderr
    rerun = subprocess.run(_ctt("run", str(slow), "--runs-dir", str(runs), "--quiet"), capture_output=True,
                           text=True, cwd=ROOT, timeout=600)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    assert "interrupted" in rerun.stderr and f"kept as {run_dir.name}.old-1" in rerun.stderr
    old = json.loads((runs / f"{run_dir.name}.old-1" / "status.json").read_text())
    assert old["state"] == "failed" and old["reason"].startswith("interrupted")
    assert json.loads((run_dir / "status.json").read_text())["state"] == "finished"


def test_sighup_stops_the_solver_and_records_why(tmp_path):
    runs = tmp_path / "runs"
    ctt = _start("run", str(_slow_smoke(tmp_path)), "--runs-dir", str(runs), "--quiet")
    run_dir, status = _wait_for_solver(runs)
    ctt.send_signal(signal.SIGHUP)  # the terminal was closed
    _, err = ctt.communicate(timeout=30)
    assert ctt.returncode == 128 + signal.SIGHUP
    assert _gone_within(status["solver_pid"], 5.0)
    final = json.loads((run_dir / "status.json").read_text())
    assert final["state"] == "failed" and final["reason"] == "terminated (SIGHUP)"


def test_an_error_inside_ctt_stops_the_solver(tmp_path):
    from orchestrator.api import render_spec
    from orchestrator.run.rundir import RunDir
    from orchestrator.engines import engine
    from orchestrator.run.process import execute
    from orchestrator.spec.loading import load_spec

    run = RunDir(tmp_path / "run")
    run.path.mkdir()
    for name, text in render_spec(load_spec(_slow_smoke(tmp_path))).files.items():
        (run.path / name).write_text(text)
    calls = []

    def broken_poll() -> None:
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("a bug in a progress callback")

    with pytest.raises(RuntimeError):
        execute(run, engine("liggghts").command(), timeout=120, on_poll=broken_poll, poll_seconds=0.2)
    status = run.read_status()
    assert not process_alive(status["solver_pid"])
    assert status["state"] == "failed" and status["reason"] == "ctt error: RuntimeError: a bug in a progress callback"


def test_two_ctt_of_one_spec_never_share_a_directory_and_force_keeps_the_old_one(tmp_path, smoke_run):
    runs = tmp_path / "runs"
    first = _start("run", str(SMOKE), "--runs-dir", str(runs), "--quiet")
    _wait_for_solver(runs)
    second = _start("run", str(SMOKE), "--runs-dir", str(runs), "--quiet")
    out1, err1 = first.communicate(timeout=300)
    out2, err2 = second.communicate(timeout=300)
    assert first.returncode == 0 and second.returncode == 0, err1 + err2
    assert "waiting for it to end" in err2  # the second waited, then reused the finished run
    clean = json.loads((smoke_run.path / "summary.json").read_text())
    run_dir = next(p for p in runs.iterdir() if p.name.startswith("smoke-"))
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["peak_q"] == clean["peak_q"] and summary["eps_a_at_peak"] == clean["eps_a_at_peak"]
    assert out1.splitlines()[1] == out2.splitlines()[1]  # the same peak printed by both
    assert [p.name for p in runs.iterdir() if p.name.startswith("smoke-")] == [run_dir.name]
    forced = subprocess.run(_ctt("run", str(SMOKE), "--runs-dir", str(runs), "--quiet", "--force"),
                            capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert forced.returncode == 0
    old = runs / f"{run_dir.name}.old-1"
    assert json.loads((old / "status.json").read_text())["state"] == "finished"
    assert json.loads((old / "summary.json").read_text())["peak_q"] == clean["peak_q"]  # the old results, intact
    assert json.loads((run_dir / "status.json").read_text())["state"] == "finished"


@pytest.fixture
def tiny_filesystem(tmp_path):
    """A 1 MiB tmpfs (root only): far too small for the smoke run's dumps."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount)], capture_output=True)
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {made.stderr.decode().strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def test_a_full_disk_ends_the_run_as_failed_with_the_reason(tiny_filesystem):
    runs = tiny_filesystem / "runs"
    proc = subprocess.run(_ctt("run", str(SMOKE), "--runs-dir", str(runs), "--quiet"), capture_output=True,
                          text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == SolverFailed.exit_code
    assert "Traceback" not in proc.stderr and "disk full" in proc.stderr.strip().splitlines()[-1]
    run_dir = next(runs.glob("smoke-*"))
    status = json.loads((run_dir / "status.json").read_text())
    assert status["state"] == "failed" and "disk full" in status["reason"]
    assert not process_alive(status["solver_pid"])
    leftovers = [p.name for p in run_dir.iterdir() if ".tmp" in p.name or p.name == ".reserve"]
    assert leftovers == []
    # what was computed stays readable: the partial test, said to be partial
    (run_dir / "contact_forces.dump").unlink(missing_ok=True)  # room for the summary's files (none: full before shear)
    summarize = subprocess.run(_ctt("summarize", str(run_dir)), capture_output=True, text=True, cwd=ROOT)
    if summarize.returncode == 0:
        assert "did not reach its target strain" in summarize.stderr
        assert json.loads((run_dir / "summary.json").read_text())["reached_target_strain"] is False
    else:  # the disk filled before the shear stage began: said so in one line
        assert "Traceback" not in summarize.stderr and len(summarize.stderr.strip().splitlines()) == 1
