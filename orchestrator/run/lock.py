"""One run directory, one solver: a lock per run directory, and runs left 'running' by a dead ctt.

The lock is an advisory ``flock`` on ``<runs>/.locks/<run>.lock``, held by the ctt that runs (or
summarizes) the directory for as long as it works in it. The kernel drops it when that ctt dies,
however it dies, so a status that says ``running`` while the lock is free was left by a ctt that
is gone: :func:`recover_interrupted` records it as interrupted and stops a solver left behind.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import signal
import time
from pathlib import Path
from typing import Callable, Iterator, Optional

from orchestrator.core.errors import CttError
from orchestrator.run.rundir import RunDir

WAIT_POLL_SECONDS = 0.5
ORPHAN_EXIT_SECONDS = 5.0


class RunBusy(CttError):
    """Another ctt holds the run directory and this one was asked not to wait."""

    exit_code = 6


def holder(run: RunDir) -> dict:
    """What the lock file says about the ctt that holds (or last held) it: pid, since."""
    try:
        return json.loads(run.lock_path.read_text() or "{}")
    except (OSError, ValueError):
        return {}


def describe_holder(run: RunDir) -> str:
    info = holder(run)
    return f"ctt pid {info.get('pid', '?')} since {info.get('since', '?')}"


@contextlib.contextmanager
def run_lock(run: RunDir, *, wait: bool = True, on_wait: Optional[Callable[[str], None]] = None,
             should_stop: Optional[Callable[[], None]] = None) -> Iterator[None]:
    """Hold the run directory's lock while inside.

    If another ctt holds it: wait for it (``on_wait`` is told once, with who holds it;
    ``should_stop`` is called every poll and may raise to stop waiting), or raise
    :class:`RunBusy` when ``wait`` is False.
    """
    run.lock_path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(run.lock_path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    try:
        told = False
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if not wait:
                    raise RunBusy(f"{run.path} is in use by {describe_holder(run)}; wait for it to end") from None
                if not told and on_wait is not None:
                    on_wait(f"ctt: {run.path} is in use by {describe_holder(run)}; waiting for it to end "
                            "(Ctrl-C stops waiting)")
                    told = True
                if should_stop is not None:
                    should_stop()
                time.sleep(WAIT_POLL_SECONDS)
        with contextlib.suppress(OSError):  # who holds it, for the message of a waiting ctt (best effort)
            os.ftruncate(fd, 0)
            os.pwrite(fd, json.dumps({"pid": os.getpid(), "since": time.strftime("%Y-%m-%dT%H:%M:%S%z")}).encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock


def process_alive(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie, dead but not yet reaped, is not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True  # no /proc: trust the signal test
    return stat[stat.rindex(")") + 2:][:1] not in ("Z", "X")


def _works_in(pid: int, directory: Path) -> bool:
    """Whether process ``pid`` runs in ``directory`` (so that a reused pid is never killed)."""
    try:
        return Path(os.readlink(f"/proc/{pid}/cwd")) == directory.resolve()
    except OSError:
        return False


def stop_orphan(run: RunDir, status: dict) -> Optional[int]:
    """Kill a solver that a dead ctt left running in ``run`` (its process group); its pid, or None."""
    pid = status.get("solver_pid")
    if not isinstance(pid, int) or pid <= 1 or not process_alive(pid) or not _works_in(pid, run.path):
        return None
    group = status.get("solver_pgid")
    try:
        if isinstance(group, int) and group > 1 and os.getpgid(pid) == group:
            os.killpg(group, signal.SIGKILL)
        else:
            os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        return None
    deadline = time.monotonic() + ORPHAN_EXIT_SECONDS
    while process_alive(pid) and _works_in(pid, run.path) and time.monotonic() < deadline:
        time.sleep(0.05)
    return pid


def recover_interrupted(run: RunDir) -> Optional[str]:
    """Call while holding the lock. A status 'running' means the ctt that wrote it is gone: record
    the run as failed (interrupted), stop a solver it left behind, and return the reason (None if
    the run was not left running)."""
    status = run.read_status()
    if status.get("state") != "running":
        return None
    owner = status.get("ctt_pid")
    reason = f"interrupted: ctt{f' (pid {owner})' if owner else ''} ended before the run did"
    orphan = stop_orphan(run, status)
    if orphan is not None:
        reason += f"; its solver (pid {orphan}) was still running and has been stopped"
    run.write_status(state="failed", reason=reason, interrupted=True)
    return reason
