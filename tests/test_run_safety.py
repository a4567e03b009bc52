"""Run directories without a solver: atomic writes that never follow symlinks and leave nothing
behind, the full-disk reserve, the lock, runs left 'running' by a dead ctt, out-of-order tables,
series members sharing a directory."""

from __future__ import annotations

import errno
import json
import os
import subprocess
import threading
import time

import pytest

from orchestrator.run import rundir as rundir_module
from orchestrator.core.errors import ParseError, SpecError
from orchestrator.parse.dumps import DumpParseError, read_dump
from orchestrator.parse.table import RAW_COLUMNS, read_raw_table
from orchestrator.run.rundir import RESERVE, RunDir, write_file_atomic
from orchestrator.run.lock import RunBusy, process_alive, recover_interrupted, run_lock
from orchestrator.series.sweep import build_series, run_series
from orchestrator.spec.loading import read_yaml

from .conftest import SMOKE


def _row(step: int) -> str:
    return " ".join([str(step)] + ["1.0"] * (len(RAW_COLUMNS) - 1))


def test_a_table_whose_steps_go_back_is_rejected(tmp_path):
    path = tmp_path / "table_shear.txt"
    # what two solvers appending to one table leave: the second one's steps start again
    path.write_text("# Fix print output for fix t_shear\n" + "\n".join(_row(s) for s in (0, 100, 200, 100, 300)) + "\n")
    with pytest.raises(ParseError, match="step 100 follows step 200"):
        read_raw_table(path)


def test_a_repeated_first_row_is_kept_once(tmp_path):
    path = tmp_path / "table_shear.txt"
    path.write_text("header\n" + "\n".join(_row(s) for s in (0, 0, 100, 200)) + "\n")
    assert read_raw_table(path)["step"].tolist() == [0, 100, 200]


def test_a_dump_whose_steps_go_back_is_rejected(tmp_path):
    def snapshot(step: int) -> str:
        return (f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
                "ITEM: ATOMS id x\n1 0.5\n")

    path = tmp_path / "particles.dump"
    path.write_text(snapshot(0) + snapshot(200) + snapshot(100) + snapshot(300))
    with pytest.raises(DumpParseError, match="step 100 follows step 200"):
        read_dump(path)


def test_writes_replace_a_symlink_instead_of_writing_through_it(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    run = RunDir(tmp_path / "run")
    run.path.mkdir()
    (run.path / "status.json").symlink_to(victim)
    run.write_status(state="running")
    assert victim.read_text() == "precious\n"
    assert not (run.path / "status.json").is_symlink()
    assert run.read_status()["state"] == "running"


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "summary.json"
    target.write_text("good\n")

    def full(fd, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(rundir_module.os, "write", full)
    with pytest.raises(OSError):
        write_file_atomic(target, "new\n")
    monkeypatch.undo()
    assert target.read_text() == "good\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def test_a_full_disk_gives_back_the_reserve_so_the_status_can_say_failed(tmp_path, monkeypatch):
    run = RunDir(tmp_path / "run")
    run.path.mkdir()
    run.reserve_space()
    real = rundir_module.write_file_atomic
    calls = []

    def full_until_reserve_freed(path, data):
        calls.append(path.name)
        if (run.path / RESERVE).exists():
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        real(path, data)

    monkeypatch.setattr(rundir_module, "write_file_atomic", full_until_reserve_freed)
    run.write_status(state="failed", reason="disk full")
    assert calls == ["status.json", "status.json"]
    assert run.read_status()["state"] == "failed" and not (run.path / RESERVE).exists()


def test_the_lock_keeps_a_second_ctt_out_and_says_who_holds_it(tmp_path):
    run = RunDir(tmp_path / "runs" / "smoke-12345678")
    inside, release = threading.Event(), threading.Event()

    def first() -> None:
        with run_lock(run):
            inside.set()
            release.wait(10)

    worker = threading.Thread(target=first)
    worker.start()
    assert inside.wait(10)
    try:
        with pytest.raises(RunBusy, match=f"in use by ctt pid {os.getpid()}"):
            with run_lock(run, wait=False):
                pass
        told: list[str] = []

        def second() -> None:
            with run_lock(run, on_wait=told.append):
                pass

        waiter = threading.Thread(target=second)
        waiter.start()
        time.sleep(0.3)
        assert waiter.is_alive() and told and "waiting" in told[0]
    finally:
        release.set()
        worker.join()
    waiter.join(5)
    assert not waiter.is_alive()  # it got the lock once the first let go
    assert run.lock_path.exists() and run.lock_path.parent.name == ".locks"  # beside the runs, not in one


def _dead_pid() -> int:
    proc = subprocess.Popen(["true"])
    proc.wait()
    return proc.pid


def test_a_run_left_running_by_a_dead_ctt_is_recorded_as_interrupted_and_its_solver_stopped(tmp_path):
    run = RunDir(tmp_path / "smoke-12345678")
    run.path.mkdir()
    orphan = subprocess.Popen(["sleep", "60"], cwd=run.path, start_new_session=True)
    elsewhere = subprocess.Popen(["sleep", "60"], cwd=tmp_path)  # same pid, other directory: never killed
    try:
        run.write_status(state="running", ctt_pid=_dead_pid(), solver_pid=orphan.pid, solver_pgid=orphan.pid)
        with run_lock(run):
            reason = recover_interrupted(run)
        orphan.wait(5)
        assert reason.startswith("interrupted: ctt (pid") and f"solver (pid {orphan.pid})" in reason
        status = run.read_status()
        assert status["state"] == "failed" and status["interrupted"] is True
        run.write_status(state="running", solver_pid=elsewhere.pid, solver_pgid=None)
        with run_lock(run):
            reason = recover_interrupted(run)
        assert "still running" not in reason and process_alive(elsewhere.pid)
        with run_lock(run):
            assert recover_interrupted(run) is None  # failed already: nothing to recover
    finally:
        for proc in (orphan, elsewhere):
            proc.kill()
            proc.wait()


def test_series_members_sharing_a_run_directory_are_refused_before_anything_runs(tmp_path):
    series = build_series(read_yaml(SMOKE), str(SMOKE), SMOKE.parent, sweep={"name": ["a", "a"]})
    runs = tmp_path / "runs"
    with pytest.raises(SpecError) as info:
        run_series(series, runs)
    line = str(info.value)
    assert "series members 1" in line and "and 2" in line and "same test" in line
    assert not runs.exists()


def test_cli_summarize_of_a_missing_directory_is_one_line(tmp_path):
    from orchestrator.cli.main import main

    assert main(["summarize", str(tmp_path / "nope")]) == 1
