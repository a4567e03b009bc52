"""A run that cannot finish says why (issue 22 item 4): its status and the CLI give the stage,
the stresses against σ3, the unbalanced-force estimate against its limit and the kinetic energy,
and name a run that sits at its target stresses with the unbalanced-force test still failing; a
diagnosis names every failed run with its parameters, test, seed, reason and that state."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from orchestrator.diagnose.parameters import base_parameters
from orchestrator.diagnose.report import failure_lines
from orchestrator.diagnose.runs import Evaluator
from orchestrator.parse.stall import at_target, describe, last_state
from orchestrator.spec.loading import load_spec, rebuild

from .conftest import ROOT, SMOKE, needs_liggghts

pytestmark = [pytest.mark.solver, needs_liggghts]

#: the smoke spec whose isotropic stage reaches σ3 but cannot pass its unbalanced-force test
STUCK = {"stages": {"isotropic": {"max_unbalanced": 1.0e-9, "max_steps": 30000}}}


def test_a_run_stuck_at_its_target_says_so(tmp_path):
    spec = tmp_path / "stuck.yaml"
    data = yaml.safe_load(SMOKE.read_text())
    data["stages"]["isotropic"].update(STUCK["stages"]["isotropic"])
    spec.write_text(yaml.safe_dump(data))
    runs = tmp_path / "runs"
    done = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(spec), "--runs-dir", str(runs),
                           "--quiet"], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode != 0
    run_dir = next(p for p in runs.iterdir() if (p / "status.json").is_file())
    state = last_state(run_dir)
    assert state["stage"] == "isotropic" and at_target(state) and state["unbalanced"] > 1.0e-9
    line = describe(state)
    assert "at its target stresses, but the unbalanced-force test had not passed" in line
    lines = done.stderr.strip().splitlines()
    assert lines[-2] == f"ctt: {line}" and lines[-1].startswith("ctt: error: ")  # where it stood, then the error
    status = yaml.safe_load((run_dir / "status.json").read_text())
    assert status["state"] == "failed" and status["last_state"] == line


def test_a_diagnosis_names_its_failed_runs(tmp_path):
    base = rebuild(load_spec(SMOKE), STUCK)
    params = {p.name: p for p, _ in base_parameters(base)}
    evaluator = Evaluator(base, [1.0e5], [7], tmp_path, params, {}, workers=1)
    (prediction,) = evaluator.evaluate([{"friction": 0.3, "stiffness": 1.0e5}])
    assert not prediction.ok and evaluator.stats.failed == 1
    (failure,) = evaluator.stats.failures
    assert failure["theta"] == {"friction": 0.3, "stiffness": 1.0e5} and failure["seed"] == 7
    assert failure["reason"] and "isotropic" in failure["reason"].lower()
    assert "at its target stresses" in failure["last_state"]
    (line,) = failure_lines(evaluator.stats.failures)
    assert line.startswith(f"{failure['name']} (friction 0.3, stiffness 1e+05; ") and "seed 7" in line
