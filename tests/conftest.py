"""Shared fixtures: one real LIGGGHTS smoke run per test session."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SMOKE = ROOT / "configs" / "smoke.yaml"

needs_liggghts = pytest.mark.skipif(shutil.which("liggghts") is None, reason="liggghts not installed")


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory):
    """A finished smoke run directory (real LIGGGHTS)."""
    from orchestrator.api import run_spec

    runs = tmp_path_factory.mktemp("runs")
    return run_spec(SMOKE, runs, quiet=True)
