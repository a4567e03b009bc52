"""A ctt killed with SIGTERM (``kill``, a batch system's time limit) stops its solver, keeps the run
directory and records why: nothing is left running and nothing already written is lost."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from .conftest import SMOKE, needs_liggghts

pytestmark = [pytest.mark.solver, needs_liggghts]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_sigterm_stops_the_solver_and_records_why(tmp_path):
    # the slow shear: the smoke run itself takes about 1 s of solver time on an idle machine, which
    # the signal, sent 1 s after the solver started, could miss (measured: the run had finished)
    slow = _slow_smoke(tmp_path)
    runs = tmp_path / "runs"
    ctt = subprocess.Popen([sys.executable, "-m", "orchestrator.cli.main", "run", str(slow), "--runs-dir", str(runs),
                            "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    status, deadline = {}, time.time() + 60
    while time.time() < deadline and "solver_pid" not in status:
        time.sleep(0.2)
        found = list(runs.glob("*/status.json"))
        if found:
            try:
                status = json.loads(found[0].read_text())
            except json.JSONDecodeError:  # caught mid-write
                continue
    assert "solver_pid" in status, "the solver did not start"
    run_dir = found[0].parent
    _wait_for_logs([run_dir], 60)  # let it write something
    ctt.send_signal(signal.SIGTERM)
    _, err = ctt.communicate(timeout=30)
    assert ctt.returncode == 143 and "terminated" in err
    final = json.loads((run_dir / "status.json").read_text())
    assert final["state"] == "failed" and final["reason"] == "terminated (SIGTERM)"
    assert not _alive(final["solver_pid"])
    assert (run_dir / "log.liggghts").stat().st_size > 0  # what the solver wrote is kept


def _slow_smoke(tmp_path):
    slow = tmp_path / "slow.yaml"  # a slower shear (I = 1e-4): no member may finish before the signal
    slow.write_text(SMOKE.read_text().replace("inertia_number: 1.0e-3", "inertia_number: 1.0e-4"))
    assert slow.read_text() != SMOKE.read_text()
    return slow


def _solver_pids(runs, count: int, seconds: float) -> dict:
    """{run dir: solver pid} once ``count`` solvers have started under ``runs``."""
    pids, deadline = {}, time.time() + seconds
    while time.time() < deadline and len(pids) < count:
        time.sleep(0.2)
        for path in runs.glob("*/status.json"):
            try:
                status = json.loads(path.read_text())
            except json.JSONDecodeError:  # caught mid-write
                continue
            if "solver_pid" in status:
                pids[path.parent] = status["solver_pid"]
    return pids


def _wait_for_logs(run_dirs, seconds: float) -> None:
    """Poll until every run directory's solver has written to its log (instead of a fixed wait)."""
    deadline = time.time() + seconds
    while time.time() < deadline:
        if all((d / "log.liggghts").exists() and (d / "log.liggghts").stat().st_size > 0 for d in run_dirs):
            return
        time.sleep(0.05)
    raise AssertionError(f"no solver output within {seconds} s in {[d.name for d in run_dirs]}")


def test_sigterm_stops_every_solver_of_a_parallel_series(tmp_path):
    """A series runs its members in worker threads; the signal reaches only the main thread, which
    must stop the workers' solvers too (before, it waited for them to finish: a killed matrix hung
    with its solvers running)."""
    slow, runs = _slow_smoke(tmp_path), tmp_path / "runs"
    ctt = subprocess.Popen([sys.executable, "-m", "orchestrator.cli.main", "series", str(slow), "--sigma3", "6e4", "1.4e5",
                            "--workers", "2", "--runs-dir", str(runs), "--quiet"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    pids = _solver_pids(runs, 2, 90)
    assert len(pids) == 2, "the two solvers did not start"
    _wait_for_logs(list(pids), 60)  # both solvers are computing
    ctt.send_signal(signal.SIGTERM)
    ctt.communicate(timeout=30)  # before the fix: hung until both solvers finished
    assert ctt.returncode != 0
    for run_dir, pid in pids.items():
        final = json.loads((run_dir / "status.json").read_text())
        assert final["state"] == "failed" and final["reason"] == "terminated (SIGTERM)", final
        assert not _alive(pid)


def test_sigterm_stops_the_solvers_of_a_series_on_a_dask_cluster(tmp_path):
    """With --dask the members run in the cluster's worker processes, which no signal of ctt's
    reaches: the client sets the series' stop event and each worker stops its own solver (before,
    ctt exited and the solvers kept running, their status 'running' for ever)."""
    distributed = pytest.importorskip("dask.distributed")
    slow, runs = _slow_smoke(tmp_path), tmp_path / "runs"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        ctt = subprocess.Popen([sys.executable, "-m", "orchestrator.cli.main", "series", str(slow), "--sigma3", "6e4",
                                "1.0e5", "1.4e5", "--dask", cluster.scheduler_address, "--runs-dir", str(runs),
                                "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        pids = _solver_pids(runs, 2, 120)
        assert len(pids) == 2, "the two solvers did not start"
        _wait_for_logs(list(pids), 60)  # both solvers are computing
        ctt.send_signal(signal.SIGTERM)
        ctt.communicate(timeout=60)
        assert ctt.returncode != 0
        deadline = time.time() + 10
        while time.time() < deadline and any(_alive(pid) for pid in pids.values()):
            time.sleep(0.2)
        for run_dir, pid in pids.items():
            assert not _alive(pid)
            final = json.loads((run_dir / "status.json").read_text())
            assert final["state"] == "failed" and final["reason"] == "terminated (SIGTERM)", final
        assert len(list(runs.glob("*/status.json"))) == 2  # the third member never started
