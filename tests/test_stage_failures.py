"""A stage that cannot converge fails the run with a clear reason, in both engines (issue 19):
the isotropic stage of configs/smoke.yaml given a step budget it cannot meet ends the run with an
ERROR line naming stages.isotropic.max_steps and the last stresses; the run directory keeps its
status (failed, with that line) and what it computed (the isotropic table)."""

from __future__ import annotations

import json

import pytest
import yaml

from orchestrator.core.errors import SolverFailed
from orchestrator.engines import contract

from .conftest import ENGINE_MARKS, ROOT

pytestmark = [pytest.mark.solver]


@pytest.mark.parametrize("engine", [pytest.param(e, marks=m) for e, m in ENGINE_MARKS.items()])
def test_an_isotropic_stage_out_of_steps_fails_the_run_and_says_why(engine, tmp_path):
    from orchestrator.api import run_spec

    data = yaml.safe_load((ROOT / "configs" / "smoke.yaml").read_text())
    data["name"] = "iso_budget"
    data["stages"]["isotropic"]["max_steps"] = 500  # ten control intervals: the servo needs hundreds
    spec = tmp_path / "iso_budget.yaml"
    spec.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(SolverFailed) as failed:
        run_spec(spec, tmp_path / "runs", engine=engine, quiet=True)
    assert "isotropic stage did not converge within stages.isotropic.max_steps" in str(failed.value)
    (run,) = [p for p in (tmp_path / "runs").iterdir() if not p.name.startswith(".")]
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "failed"
    assert "isotropic stage did not converge" in status["reason"] and "after 500 steps" in status["reason"]
    rows = (run / contract.TABLE_ISOTROPIC).read_text().splitlines()
    assert len(rows) > 1 and not (run / contract.TABLE_SHEAR).exists()
