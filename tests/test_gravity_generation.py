"""Gravity deposition (seed 000/001 funnel and pluviation procedures) in both engines: the grains
fall from a loose random placement, the top platen comes down onto the deposit, and the
isotropic stage starts from a sample of about the specified size."""

from __future__ import annotations

import pandas as pd
import pytest

from orchestrator.spec.loading import merge, load_spec, parse_spec, spec_to_dict

from .conftest import SMOKE, needs_liggghts, needs_yade

pytestmark = [pytest.mark.solver, needs_liggghts, needs_yade]


@pytest.fixture(scope="module")
def gravity_runs(tmp_path_factory):
    import yaml

    from orchestrator.api import run_spec

    root = tmp_path_factory.mktemp("gravity")
    data = merge(spec_to_dict(load_spec(SMOKE)), {
        "name": "smoke_gravity", "sample": {"generation": {"method": "gravity"}},
        "stages": {"shear": {"target_axial_strain": 0.01, "output_interval": 0.001, "snapshot_interval": 0.01}}})
    parse_spec(data, "gravity")  # valid
    path = root / "gravity.yaml"
    path.write_text(yaml.safe_dump(data))
    return {e: pd.read_csv(run_spec(path, root / "runs", engine=e, quiet=True).path / "results.csv")
            for e in ("liggghts", "yade")}


def test_deposit_is_a_sample_of_the_specified_size(gravity_runs):
    spec = load_spec(SMOKE)
    for engine, table in gravity_runs.items():
        start = table[table["stage"] == "shear"].iloc[0]
        assert 0.8 * spec.sample.height < start["height"] < 1.4 * spec.sample.height, engine
        assert abs(start["wall_radius"] / (spec.sample.diameter / 2) - 1) < 0.1, engine
        assert 0.36 < start["porosity"] < 0.48, engine
        assert abs(start["sigma_r"] / spec.stages.isotropic.sigma3 - 1) < 0.05, engine


def test_engines_deposit_the_same_porosity(gravity_runs):
    # the deposits (first isotropic row) differ by 0.009, and after compression by 0.010 now that the
    # isotropic stage waits for the creep to stop (LIGGGHTS 0.408, YADE 0.418 on this sample)
    n = {e: t[t["stage"] == "shear"].iloc[0]["porosity"] for e, t in gravity_runs.items()}
    assert abs(n["liggghts"] - n["yade"]) < 0.015
