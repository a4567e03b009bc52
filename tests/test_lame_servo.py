"""The Lamé wall servo is a discrete integrator, R += λ C (σr − σ3) per control interval: its loop
gain λ·C·M/R must stay low enough that the wall settles instead of over-correcting into a
limit cycle (found: a 6075-grain sample at gain 4.27 crept until a platen left the box; tiny
calibration runs with stiff contacts, gain 6.9-9.5, never finished their isotropic stage)."""

from __future__ import annotations

import json

import pytest

from orchestrator.plan.build import LAME_MAX_LOOP_GAIN, make_plan
from orchestrator.spec.loading import load_spec, rebuild

from .conftest import SMOKE, needs_liggghts

#: a calibration run of the diagnose workflow that timed out (recorded: dg-smoke-f2ec271892,
#: gain estimate 8.85): the smoke sample with stiff contacts at 140 kPa
STIFF = {"contact": {"kn": 457292.288, "ks": 457292.288, "friction": 0.292172981, "rolling_friction": 0.0454000819},
         "stages": {"isotropic": {"sigma3": 140e3}}}


def test_a_high_loop_gain_is_capped_by_lowering_the_relaxation():
    smoke = load_spec(SMOKE)
    plain = make_plan(smoke)
    assert plain.lame_relaxation == smoke.boundary.relaxation and plain.lame_loop_gain < LAME_MAX_LOOP_GAIN
    stiff = rebuild(smoke, STIFF)
    plan = make_plan(stiff)
    assert plan.lame_loop_gain == pytest.approx(LAME_MAX_LOOP_GAIN)
    # the gain is λ C M / R with M = k/d: the same C and R, a stiffer packing, hence a smaller λ
    uncapped = plain.lame_loop_gain * stiff.contact.kn / smoke.contact.kn
    assert uncapped > 8.0
    assert plan.lame_relaxation == pytest.approx(smoke.boundary.relaxation * LAME_MAX_LOOP_GAIN / uncapped)
    assert plan.lame_step == pytest.approx(plan.lame_relaxation * plan.lame_compliance)
    assert any("loop gain" in note and "relaxation" in note for note in plan.notes)


@needs_liggghts
@pytest.mark.solver
def test_a_stiff_tiny_sample_settles_in_its_isotropic_stage(tmp_path):
    """Before the cap this run's wall flipped by ±max_wall_step every interval and the isotropic
    stage never converged (it timed out at 60 s; with 100 000 steps allowed it reaches them)."""
    from orchestrator.api import run_loaded
    import pandas as pd

    spec = rebuild(load_spec(SMOKE), STIFF | {"stages": {"isotropic": {"sigma3": 140e3, "max_steps": 100_000},
                                                         "shear": {"target_axial_strain": 0.01}}})
    run = run_loaded(spec, tmp_path / "runs", quiet=True, timeout=300)
    status = json.loads((run.path / "status.json").read_text())
    assert status["state"] == "finished"
    assert not [w for w in status["warnings"] if "max_steps" in w], status["warnings"]
    iso = pd.read_csv(run.path / "results.csv").query("stage == 'isotropic'")
    plan = json.loads((run.path / "plan.json").read_text())
    assert plan["lame_loop_gain"] <= LAME_MAX_LOOP_GAIN + 1e-9
    assert iso["sigma_r"].iloc[-1] == pytest.approx(140e3, rel=0.05), iso["sigma_r"].tolist()
    assert int(iso["step"].iloc[-1]) < 50_000  # a few thousand steps, not 100 000
