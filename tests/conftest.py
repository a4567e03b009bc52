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


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory):
    """A finished smoke run directory (real LIGGGHTS)."""
    from orchestrator.api import run_spec

    runs = tmp_path_factory.mktemp("runs")
    return run_spec(SMOKE, runs, quiet=True)


@pytest.fixture(scope="session")
def smoke_yade_run(tmp_path_factory):
    """The smoke spec run in YADE (real binary), from the same YAML with the engine switched."""
    from orchestrator.api import run_spec

    runs = tmp_path_factory.mktemp("runs_yade")
    return run_spec(SMOKE, runs, engine="yade", quiet=True)


@pytest.fixture(scope="session", params=[pytest.param(e, marks=m) for e, m in ENGINE_MARKS.items()])
def engine_run(request):
    """The smoke run of each engine in turn (tests using it run once per engine)."""
    name = "smoke_run" if request.param == "liggghts" else "smoke_yade_run"
    return request.getfixturevalue(name)
