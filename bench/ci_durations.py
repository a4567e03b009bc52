"""A pytest plugin: the wall time and the CPU time (this process and every child it waited for,
the solvers included) of each test's setup, call and teardown.

    python -m pytest -n 0 -p bench.ci_durations tests/test_terminate.py
    CTT_DURATIONS_JSON=out.json python -m pytest -n 0 -p bench.ci_durations ...

Prints the phases by CPU time at the end of the session (and writes them as JSON if
CTT_DURATIONS_JSON is set). Run it with -n 0: under pytest-xdist the workers' rusage is not seen.
CPU seconds, not wall, are what a 2-core CI machine pays: a solver test that waits (sleeps,
timeouts) costs wall but no CPU, and one that runs two solvers in parallel costs twice its wall.
A child that is never waited for (a dask worker killed at exit) is not counted."""

from __future__ import annotations

import json
import os
import resource
import time

import pytest

_ROWS: list[dict] = []


def _cpu() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _measured(item, phase: str):
    wall, cpu = time.perf_counter(), _cpu()
    yield
    _ROWS.append({"test": item.nodeid, "phase": phase, "wall": time.perf_counter() - wall, "cpu": _cpu() - cpu})


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item):
    yield from _measured(item, "setup")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    yield from _measured(item, "call")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_teardown(item):
    yield from _measured(item, "teardown")


def pytest_terminal_summary(terminalreporter):
    rows = sorted((r for r in _ROWS if r["wall"] >= 0.5 or r["cpu"] >= 0.5), key=lambda r: -r["cpu"])
    terminalreporter.section("CPU and wall seconds per test phase (>= 0.5 s)")
    for r in rows:
        terminalreporter.write_line(f"{r['cpu']:8.1f} cpu {r['wall']:8.1f} wall  {r['phase']:8s} {r['test']}")
    terminalreporter.write_line(f"{sum(r['cpu'] for r in _ROWS):8.1f} cpu "
                                f"{sum(r['wall'] for r in _ROWS):8.1f} wall  total")
    path = os.environ.get("CTT_DURATIONS_JSON")
    if path:
        with open(path, "w") as f:
            json.dump(_ROWS, f, indent=1)
