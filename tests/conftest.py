"""Shared fixtures: one real smoke run per engine and test session."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SMOKE = ROOT / "configs" / "smoke.yaml"

needs_liggghts = pytest.mark.skipif(shutil.which("liggghts") is None, reason="liggghts not installed")
needs_yade = pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")
ENGINE_MARKS = {"liggghts": needs_liggghts, "yade": needs_yade}


def _shared_runs(tmp_path_factory, name: str) -> Path:
    """A runs folder shared by all pytest-xdist workers of this session (each worker's base
    temporary directory is a subfolder of one session folder): the first worker to ask runs the
    test, the others wait on its run lock and reuse the finished run."""
    base = tmp_path_factory.getbasetemp()
    root = base.parent if base.name.startswith("popen-gw") else base
    path = root / f"shared-{name}"
    path.mkdir(exist_ok=True)
    return path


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
