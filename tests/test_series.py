"""Test series: parallel members, reuse, a failing member, and the same series through Dask."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from orchestrator.core.errors import SpecError
from orchestrator.series.sweep import build_series, load_series, run_series
from orchestrator.spec.loading import load_spec, spec_to_dict

from .conftest import SMOKE, needs_liggghts

SIGMA3 = [60e3, 100e3, 140e3]


def _series(**sweep):
    return load_series(SMOKE, sweep=sweep or {"stages.isotropic.sigma3": SIGMA3})


def test_members_are_validated_specs_with_the_swept_values():
    series = _series()
    assert [m.spec.stages.isotropic.sigma3 for m in series.members] == SIGMA3
    assert [m.spec.name for m in series.members] == ["smoke-m01", "smoke-m02", "smoke-m03"]
    grid = _series(**{"stages.isotropic.sigma3": [1e5, 2e5], "contact.friction": [0.2, 0.4]})
    assert len(grid.members) == 4


def test_a_bad_swept_value_is_one_line_naming_its_key():
    data = spec_to_dict(load_spec(SMOKE))
    data["series"] = {"sweep": {"stages.isotropic.sigma3": [1e5, -5.0]}}
    with pytest.raises(SpecError) as info:
        build_series(data, "s.yaml")
    assert "stages.isotropic.sigma3 = -5.0" in str(info.value)
    data["series"] = {"sweep": {"stages.isotropic.sigmaX": [1e5]}}
    with pytest.raises(SpecError) as info:
        build_series(data, "s.yaml")
    assert "stages.isotropic.sigmaX" in str(info.value)


def test_a_series_block_in_the_file_is_read(tmp_path):
    import yaml

    data = spec_to_dict(load_spec(SMOKE))
    data["series"] = {"sweep": {"stages.isotropic.sigma3": [5e4, 8e4]}}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    assert [m.spec.stages.isotropic.sigma3 for m in load_series(path).members] == [5e4, 8e4]


@pytest.fixture(scope="module")
def finished_series(tmp_path_factory):
    runs = tmp_path_factory.mktemp("series")
    return runs, run_series(_series(), runs, workers=2, quiet=True)


@needs_liggghts
@pytest.mark.solver
def test_three_member_series_runs_in_parallel_and_gives_a_friction_angle(finished_series):
    _, out = finished_series
    table = pd.read_csv(out / "members.csv")
    assert list(table["state"]) == ["finished"] * 3
    assert list(table["sigma3"]) == SIGMA3
    assert ((table["friction_angle_peak_deg"] > 15) & (table["friction_angle_peak_deg"] < 40)).all()
    record = json.loads((out / "series.json").read_text())
    assert record["workers"] == 2 and len(record["members"]) == 3
    # the members overlapped in time: the series took less than the members one after another
    assert record["wall_seconds"] < sum(m["seconds"] for m in record["members"])


@needs_liggghts
@pytest.mark.solver
def test_rerun_starts_no_solver(finished_series, monkeypatch):
    import orchestrator.api as api

    runs, out = finished_series
    before = {p: (p / "status.json").stat().st_mtime_ns for p in runs.glob("smoke-m0*") if p.is_dir()}

    def no_solver(*args, **kwargs):
        raise AssertionError("a solver was started")

    monkeypatch.setattr(api, "execute", no_solver)
    again = run_series(_series(), runs, workers=2, quiet=True)
    assert again == out
    assert list(pd.read_csv(again / "members.csv")["state"]) == ["finished"] * 3
    assert {p: (p / "status.json").stat().st_mtime_ns for p in before} == before


@needs_liggghts
@pytest.mark.solver
def test_a_failing_member_is_reported_and_the_others_finish(tmp_path):
    # an impossible time step (far above the critical one) makes one member blow up
    series = load_series(SMOKE, sweep={"numerics.timestep": [None, 1e-3]}, mode="zip")
    out = run_series(series, tmp_path, workers=2, quiet=True)
    table = pd.read_csv(out / "members.csv")
    assert list(table["state"]) == ["finished", "failed"]
    assert isinstance(table["reason"].iloc[1], str) and table["reason"].iloc[1]
    assert json.loads((out / "series.json").read_text())["members"][1]["state"] == "failed"


@needs_liggghts
@pytest.mark.solver
def test_same_series_through_a_local_dask_cluster_gives_identical_tables(finished_series, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    runs, out = finished_series
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dask_out = run_series(_series(), tmp_path, dask=cluster.scheduler_address, quiet=True)
    local = pd.read_csv(out / "members.csv")
    remote = pd.read_csv(dask_out / "members.csv")
    assert list(remote["state"]) == ["finished"] * 3
    for a, b in zip(local["run_dir"], remote["run_dir"]):
        pd.testing.assert_frame_equal(pd.read_csv(f"{a}/results.csv"), pd.read_csv(f"{b}/results.csv"))


@pytest.mark.parametrize("name", ["series_seed000.yaml", "series_seed001.yaml", "series_seed004.yaml"])
def test_seed_series_configs_are_valid(name):
    from .conftest import ROOT

    series = load_series(ROOT / "configs" / name)
    assert len(series.members) == 3
    assert len({m.spec.stages.isotropic.sigma3 for m in series.members}) == 3


@needs_liggghts
@pytest.mark.solver
def test_report_of_a_series_holds_the_numbers_recomputed_from_the_tables(finished_series, tmp_path):
    from orchestrator.analysis.mohr import fit_series
    from orchestrator.report.series_report import build_report

    _, out = finished_series
    report = build_report(out, tmp_path / "report", mc_points=100_000)
    members = pd.read_csv(out / "members.csv")
    triples = [(f"{d}", s3, pd.read_csv(f"{d}/results.csv")) for d, s3 in zip(members["run_dir"], members["sigma3"])]
    fit = fit_series(triples)
    assert report["strength"]["peak"]["friction_angle_deg"] == pytest.approx(fit.peak.friction_angle_deg, rel=1e-12)
    assert report["strength"]["peak"]["cohesion"] == pytest.approx(fit.peak.cohesion, rel=1e-9, abs=1e-9)
    assert 15 < report["strength"]["peak"]["friction_angle_deg"] < 40
    for name in ("series_mohr", "series_curves", "series_stress_paths", "fabric", "porosity"):
        for ext in ("png", "pdf"):
            assert (tmp_path / "report" / f"{name}.{ext}").stat().st_size > 0
    html = (tmp_path / "report" / "report.html").read_text()
    assert "series_mohr.png" in html and "Mohr–Coulomb" in html
    assert len(report["members"]) == 3 and report["members"][0]["grain_snapshots"]
