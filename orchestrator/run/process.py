"""Running a solver: argument list (no shell), timeout, logs to files, live progress, checks.

A run counts as failed unless the exit code is 0, no ``ERROR`` line was printed and the
expected outputs exist (atomate2's rule). Failed, killed and timed-out runs keep their
directory and a status that says why.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import shutil
import subprocess
import threading
import time
from pathlib import Path
from typing import Callable, Iterator, Optional

from orchestrator.core.errors import SolverFailed
from orchestrator.engines.base import SolverCommand
from orchestrator.run.rundir import RunDir, now_iso
from orchestrator.engines import contract

_ERROR = re.compile(r"^ERROR.*$", re.MULTILINE)


_solver_start_hooks: list[Callable[[], None]] = []


def add_solver_start_hook(hook: Callable[[], None]) -> None:
    """Call ``hook()`` each time a solver process has started (work to overlap with the solver,
    e.g. imports needed after it; a hook must return at once, starting a thread if it has more to do)."""
    if hook not in _solver_start_hooks:
        _solver_start_hooks.append(hook)


#: below this many free bytes on the run directory's filesystem a running solver is stopped
MIN_FREE_BYTES = 64 * 1024


def disk_free(path: Path) -> int:
    """Bytes free for an unprivileged writer on the filesystem of ``path`` (a large number if unknown)."""
    try:
        stat = os.statvfs(path)
    except OSError:
        return 1 << 62
    return stat.f_bavail * stat.f_frsize


def find_errors(*texts: str) -> list[str]:
    """Solver ERROR lines in the given texts."""
    return [m.group(0).strip() for text in texts for m in _ERROR.finditer(text)]


class Terminated(KeyboardInterrupt):
    """Raised in ctt's main thread on SIGTERM (``kill``, a batch system's time limit) or SIGHUP
    (the terminal closed), so that a terminated ctt stops its solver and records why, as for Ctrl-C."""

    def __init__(self, signal_name: str = "SIGTERM"):
        super().__init__(signal_name)
        self.signal_name = signal_name

    @property
    def exit_code(self) -> int:
        """The shell's code for death by this signal (128 + its number)."""
        return 128 + int(getattr(signal, self.signal_name, signal.SIGTERM))


class Stopped(KeyboardInterrupt):
    """Raised in a thread running a solver when a stop was requested (:func:`request_stop`)."""


class StopRequest:
    """A stop every solver of this process obeys, whichever thread runs it (a series runs its
    members in worker threads, and a signal reaches only the main thread)."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.reason = ""


_STOP = StopRequest()
_THREAD = threading.local()  # a stop request for the solvers of one thread only (:func:`thread_stop`)


def request_stop(reason: str) -> None:
    """Stop every running solver at its next poll (and start no new one); their status records ``reason``."""
    _STOP.reason = reason
    _STOP.event.set()


def clear_stop() -> None:
    """Withdraw a stop request (once every solver it concerned has stopped)."""
    _STOP.event.clear()


@contextlib.contextmanager
def thread_stop(request: "StopRequest") -> Iterator["StopRequest"]:
    """While inside, the solvers this thread runs also obey ``request`` (set its ``event`` from any
    thread, with its ``reason``): a stop meant for one task, not for every solver of the process
    (a Dask worker runs other clients' tasks too)."""
    previous = getattr(_THREAD, "request", None)
    _THREAD.request = request
    try:
        yield request
    finally:
        _THREAD.request = previous


def _stop_requested() -> Optional[str]:
    """The reason of a pending stop request for this thread's solver (None: none)."""
    if _STOP.event.is_set():
        return _STOP.reason
    local = getattr(_THREAD, "request", None)
    if local is not None and local.event.is_set():
        return local.reason
    return None


def check_stop() -> None:
    """Raise :class:`Stopped` if a stop was requested for this thread's solvers (for waits)."""
    pending = _stop_requested()
    if pending is not None:
        raise Stopped(pending)


def stop_reason(stop: BaseException) -> str:
    """The status reason for a stop: SIGTERM, Ctrl-C, or a stop requested from another thread."""
    if isinstance(stop, Stopped):
        return str(stop)
    if isinstance(stop, Terminated):
        return f"terminated ({stop.signal_name})"
    return "interrupted by the user"


#: the signals that end ctt cleanly: its solvers are stopped and their status says why
STOP_SIGNALS = ("SIGTERM", "SIGHUP")


def raise_terminated(signum: int, frame: object) -> None:
    """A SIGTERM/SIGHUP handler (installed by the CLI): solvers in every thread stop, the main thread raises."""
    name = signal.Signals(signum).name
    request_stop(f"terminated ({name})")
    raise Terminated(name)


@contextlib.contextmanager
def sigterm_stops_solvers() -> Iterator[None]:
    """While inside, SIGTERM and SIGHUP raise :class:`Terminated` in the main thread, so running
    solvers are stopped and their status says why (the previous handlers are restored on exit;
    outside the main thread nothing is installed)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    clear_stop()
    previous = {name: signal.signal(getattr(signal, name), raise_terminated) for name in STOP_SIGNALS}
    try:
        yield
    finally:
        for name, handler in previous.items():
            signal.signal(getattr(signal, name), handler)
        clear_stop()


def supervised(argv: list[str]) -> list[str]:
    """``argv`` started so that the solver dies with the thread that started it, even when ctt is
    killed with SIGKILL: Linux's parent-death signal, set by util-linux's ``setpriv`` (Essential
    on Debian) before it execs the solver. Without setpriv the argv is unchanged, and a solver
    left behind is found and stopped by the next ctt that takes its run directory."""
    setpriv = shutil.which("setpriv")
    return [setpriv, "--pdeathsig", "KILL", *argv] if setpriv else list(argv)


def kill_group(proc: subprocess.Popen) -> None:
    """Kill the solver and everything it started (it leads its own process group), then reap it."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        proc.kill()
    proc.wait()


def describe_failure(exc: BaseException) -> str:
    """A status reason for an exception that ended a run inside ctt (not the solver's own failure)."""
    if isinstance(exc, KeyboardInterrupt):
        return stop_reason(exc)
    if isinstance(exc, OSError):
        where = f": {exc.filename}" if exc.filename else ""
        return f"write error: {exc.strerror or exc}{where}"
    return f"ctt error: {type(exc).__name__}: {exc}"


def execute(run: RunDir, command: SolverCommand, timeout: float,
            on_poll: Optional[Callable[[], None]] = None, poll_seconds: float = 0.5) -> float:
    """Run the solver in ``run.path``; return its wall time. Raise SolverFailed on any failure."""
    stdout_path, stderr_path = run.path / contract.STDOUT, run.path / contract.STDERR
    pending = _stop_requested()
    if pending is not None:
        run.write_status(state="failed", reason=pending)
        raise Stopped(pending)
    run.write_status(state="running", command=command.argv, started=now_iso(), reason=None)
    start = time.perf_counter()
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
    with open(os.open(stdout_path, flags, 0o644), "w") as out, open(os.open(stderr_path, flags, 0o644), "w") as err:
        # its own process group (killed as a whole, and a Ctrl-C reaches ctt only, which stops it)
        proc = subprocess.Popen(supervised(command.argv), cwd=run.path, stdout=out, stderr=err,
                                stdin=subprocess.DEVNULL, env=command.environment(), start_new_session=True)
        # A thread blocks in wait() so that the exit is seen at once (Popen.wait(timeout) polls, up to
        # 50 ms late); this thread polls the progress and the timeout meanwhile.
        exited = threading.Event()
        threading.Thread(target=lambda: (proc.wait(), exited.set()), daemon=True).start()
        try:
            run.write_status(solver_pid=proc.pid, solver_pgid=proc.pid)
            for hook in _solver_start_hooks:
                hook()
            while not exited.wait(poll_seconds):
                pending = _stop_requested()
                if pending is not None:
                    raise Stopped(pending)
                if on_poll:
                    on_poll()
                free = disk_free(run.path)
                if free < MIN_FREE_BYTES:  # the solver's writes are failing: stop it now, not hours later
                    kill_group(proc)
                    reason = f"disk full: {free} bytes free on the filesystem of the run directory"
                    run.write_status(state="failed", reason=reason, solver_seconds=time.perf_counter() - start)
                    raise SolverFailed(f"{command.engine} stopped: {reason}", run.path)
                if time.perf_counter() - start > timeout:
                    kill_group(proc)
                    elapsed = time.perf_counter() - start
                    run.write_status(state="failed", reason=f"timed out after {timeout:g} s",
                                     solver_seconds=elapsed)
                    raise SolverFailed(f"{command.engine} timed out after {timeout:g} s", run.path)
        except SolverFailed:
            raise
        except BaseException as exc:  # a signal, a stop request or any error in ctt: the solver goes too
            kill_group(proc)
            run.write_status(state="failed", reason=describe_failure(exc), solver_seconds=time.perf_counter() - start)
            raise
    elapsed = time.perf_counter() - start
    if on_poll:
        on_poll()
    texts = [stdout_path.read_text(errors="replace"), stderr_path.read_text(errors="replace")]
    errors = find_errors(*texts)
    missing = [name for name in command.expected if not (run.path / name).exists()]
    reason = None
    if errors:
        reason = f"solver error: {errors[0]}"
    elif proc.returncode != 0:
        reason = f"solver exited with code {proc.returncode}"
    elif missing:
        reason = f"expected outputs missing: {', '.join(missing)}"
    elif command.done_marker and not any(line.startswith(command.done_marker) for line in texts[0].splitlines()):
        reason = f"the solver exited before its last stage was done (no {command.done_marker} line in its output)"
    free = disk_free(run.path) if reason else None
    if free is not None and free < MIN_FREE_BYTES:
        reason += f"; the disk of the run directory is full ({free} bytes free)"
    if reason:
        run.write_status(state="failed", reason=reason, returncode=proc.returncode, solver_seconds=elapsed)
        raise SolverFailed(f"{command.engine} failed: {reason}", run.path)
    run.write_status(returncode=0, solver_seconds=elapsed)
    return elapsed
