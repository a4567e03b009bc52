"""The Python API for notebooks (issue 21 item 6): orchestrator.notebook's run, series and compare
return objects with the table, summary, status and figures, through the CLI's own functions."""

from __future__ import annotations

import pytest

import orchestrator.notebook as ctt
from orchestrator.core.errors import SpecError

from .conftest import SMOKE, _shared_runs, needs_liggghts

pytestmark = [pytest.mark.solver, needs_liggghts]


def test_run_reuses_a_finished_run_and_reads_its_files(smoke_run, tmp_path_factory):
    run = ctt.run(SMOKE, runs_dir=_shared_runs(tmp_path_factory, "runs"))
    assert run.path == smoke_run.path  # the CLI's finished run, reused
    assert run.status["state"] == "finished"
    assert run.summary["peak_q"] == run.table["q"][run.table["stage"] == "shear"].max()
    fig = run.plot()
    assert len(fig.axes) == 4 and "σ3 = 100 kPa" in fig._suptitle.get_text()
    assert ctt.open_run(run.path) == run


def test_overrides_series_and_compare(tmp_path):
    runs = tmp_path / "runs"
    high = ctt.run(SMOKE, runs_dir=runs, stages__isotropic__sigma3=1.5e5, stages={"shear": {"target_axial_strain": 0.02}})
    assert high.summary["conditions"]["sigma3"] == 1.5e5 and high.summary["target_axial_strain"] == 0.02
    series = ctt.series(SMOKE, {"stages.isotropic.sigma3": [1.0e5, 1.5e5]}, runs_dir=runs, workers=2,
                        stages__shear__target_axial_strain=0.02)
    assert list(series.table["state"]) == ["finished", "finished"] and all(series.runs)
    assert series.runs[1].summary["peak_q"] > series.runs[0].summary["peak_q"]  # stronger at the higher σ3
    assert len(series.plot().axes[0].lines) >= 2
    comparison = ctt.compare(series.runs, out=tmp_path / "cmp")
    assert comparison.html.is_file()
    peak = comparison.table[comparison.table["metric"] == "peak_q"]
    assert peak["rel_diff"].iloc[1] > 0 and peak["unit"].iloc[0] == "Pa"


def test_a_bad_override_is_the_spec_error_ctt_validate_gives(tmp_path):
    with pytest.raises(SpecError, match=r"contact\.fricton: unknown key \(did you mean 'friction'\?\)"):
        ctt.run(SMOKE, runs_dir=tmp_path / "runs", contact__fricton=0.3)
    assert not (tmp_path / "runs").exists()
