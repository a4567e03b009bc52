"""Shared fixtures: one real smoke run per engine and test session."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SMOKE = ROOT / "configs" / "smoke.yaml"
SMOKE_MEMBRANE = ROOT / "configs" / "smoke_membrane.yaml"
#: the runs folder (see _shared_runs) of the membrane runs that tests/test_membrane_vs_wall.py and
#: tests/test_membrane_engines.py share
MEMBRANE_RUNS = "membrane"

needs_liggghts = pytest.mark.skipif(shutil.which("liggghts") is None, reason="liggghts not installed")
needs_yade = pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")
ENGINE_MARKS = {"liggghts": needs_liggghts, "yade": needs_yade}
#: The test files that take minutes on a 2-core machine (pytest --durations), longest first. They
#: start first so that no worker is left alone with one of them at the end; bootstrap.sh passes
#: --no-loadscope-reorder, without which pytest-xdist starts the files with the most tests first.
#: The order changes only when a file runs, never what it checks.
LONG_FILES = ("test_diagnose_solver.py", "test_membrane_vs_wall.py", "test_membrane_engines.py",
              "test_gravity_generation.py", "test_first_hour.py", "test_series.py")


def pytest_collection_modifyitems(config, items):
    """Put the long files first (a stable sort: every file keeps its own order)."""
    rank = {name: i for i, name in enumerate(LONG_FILES)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


def _shared_runs(tmp_path_factory, name: str) -> Path:
    """A runs folder shared by all pytest-xdist workers of this session (each worker's base
    temporary directory is a subfolder of one session folder): the first worker to ask runs the
    test, the others wait on its run lock and reuse the finished run."""
    base = tmp_path_factory.getbasetemp()
    root = base.parent if base.name.startswith("popen-gw") else base
    path = root / f"shared-{name}"
    path.mkdir(exist_ok=True)
    return path


def membrane_pair(engine: str, seed: int):
    """configs/smoke_membrane.yaml in ``engine`` with packing ``seed`` and its rigid-wall twin
    (``membrane_and_wall``: both take configs/smoke.yaml's Lame wall for the isotropic stage, so the
    two runs are identical up to the installation of the membrane)."""
    from orchestrator.spec.loading import load_spec, membrane_and_wall, rebuild

    return membrane_and_wall(rebuild(load_spec(SMOKE_MEMBRANE), {"engine": engine, "seed": seed}), load_spec(SMOKE))


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory):
    """A finished smoke run directory (real LIGGGHTS)."""
    from orchestrator.api import run_spec

    return run_spec(SMOKE, _shared_runs(tmp_path_factory, "runs"), quiet=True)


@pytest.fixture(scope="session")
def smoke_yade_run(tmp_path_factory):
    """The smoke spec run in YADE (real binary), from the same YAML with the engine switched."""
    from orchestrator.api import run_spec

    return run_spec(SMOKE, _shared_runs(tmp_path_factory, "runs_yade"), engine="yade", quiet=True)


@pytest.fixture(scope="session", params=[pytest.param(e, marks=m) for e, m in ENGINE_MARKS.items()])
def engine_run(request):
    """The smoke run of each engine in turn (tests using it run once per engine)."""
    name = "smoke_run" if request.param == "liggghts" else "smoke_yade_run"
    return request.getfixturevalue(name)
