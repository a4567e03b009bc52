"""An unload-reload cycle in the shear stage (seed 003 Eqs. 1-2), in both engines."""

from __future__ import annotations

import pandas as pd
import pytest

from orchestrator.analysis.elastic import elastic_parameters
from orchestrator.spec.loading import merge, load_spec, parse_spec, spec_to_dict

from .conftest import ENGINE_MARKS, SMOKE

CYCLE = {"name": "smoke_ur", "stages": {"shear": {
    "target_axial_strain": 0.05, "output_interval": 0.0005,
    "unload_reload": {"at_axial_strain": 0.02, "amplitude": 0.004}}}}


@pytest.mark.solver
@pytest.mark.parametrize("engine", [pytest.param(e, marks=m) for e, m in ENGINE_MARKS.items()])
def test_cycle_gives_a_stiffer_unload_reload_modulus(engine, tmp_path):
    import yaml

    from orchestrator.api import run_spec

    data = merge(spec_to_dict(load_spec(SMOKE)), {**CYCLE, "engine": engine})
    parse_spec(data, "cycle")
    path = tmp_path / "cycle.yaml"
    path.write_text(yaml.safe_dump(data))
    table = pd.read_csv(run_spec(path, tmp_path / "runs", quiet=True).path / "results.csv")
    params = elastic_parameters(table)
    loop = params.loop
    assert loop is not None and loop.closed
    assert loop.eps_a_top == pytest.approx(0.02, abs=0.002)
    assert loop.eps_a_top - loop.eps_a_bottom == pytest.approx(0.004, abs=0.001)
    # unloading and reloading are elastic-dominated: stiffer than the loading that led to the cycle
    # (the virgin curve's secant q_top / εa_top there), and of the order of the initial tangent. On
    # the frictionless-compacted smoke sample E_ur (14-21 MPa) lies below E50 (17-23 MPa): the loop
    # at 2 % sits near the peak, where the fabric has already changed
    assert loop.q_top / loop.eps_a_top < loop.youngs_modulus_combined < 5 * params.youngs_modulus_initial
    assert 0.0 < loop.poisson_ratio_combined < 0.5
    assert table[table["stage"] == "shear"]["eps_a"].iloc[-1] == pytest.approx(0.05, abs=0.002)


def test_cycle_must_lie_inside_the_shear_stage():
    from orchestrator.core.errors import SpecError

    data = merge(spec_to_dict(load_spec(SMOKE)), {"stages": {"shear": {
        "unload_reload": {"at_axial_strain": 0.5, "amplitude": 0.01}}}})
    with pytest.raises(SpecError) as info:
        parse_spec(data, "c.yaml")
    assert "stages.shear.unload_reload.at_axial_strain = 0.5" in str(info.value)
