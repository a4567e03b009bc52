"""End-platen friction (contact.wall.platen_friction): the platens get their own contact type in
LIGGGHTS; zero friction on them must reproduce the frictionless default exactly, and friction must
restrain the sample ends (higher q at large strain)."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from orchestrator.spec.loading import SpecError, load_spec, merge, parse_spec, rebuild, spec_to_dict

from .conftest import SMOKE, needs_liggghts


def test_platen_friction_is_rejected_for_yade_until_mapped():
    data = merge(spec_to_dict(load_spec(SMOKE)), {"engine": "yade", "contact": {"wall": {"platen_friction": 0.4}}})
    from orchestrator.api import render_spec

    spec = parse_spec(data, "p.yaml")  # a valid spec; the YADE adapter refuses it before anything runs
    with pytest.raises(SpecError) as info:
        render_spec(spec, "p.yaml")
    assert "p.yaml: contact.wall.platen_friction = 0.4: allowed: absent or equal" in str(info.value)


def test_platens_get_their_own_type_with_their_friction():
    from orchestrator.api import render_spec

    files = render_spec(rebuild(load_spec(SMOKE), {"contact": {"wall": {"platen_friction": 0.4}}})).files
    deck = files["in.triaxial"]
    assert "bot.stl type 3 " in deck and "top.stl type 3 " in deck and "primitive type 3 zplane" in deck
    assert "primitive type 2 zcylinder" in deck  # the lateral wall keeps type 2
    assert "3 atom types" in files["particles.data"]
    friction = [line for line in deck.splitlines() if line.startswith("fix m_mu")][-1].split()[-9:]
    assert [float(v) for v in friction] == [0.3, 0.0, 0.4, 0.0, 0.0, 0.4, 0.4, 0.4, 0.4]


@needs_liggghts
@pytest.mark.solver
def test_zero_platen_friction_reproduces_the_default_and_friction_restrains_the_ends(smoke_run, tmp_path):
    from orchestrator.api import run_loaded

    base = pd.read_csv(smoke_run.path / "results.csv")
    results = {}
    for mu in (0.0, 0.5):
        run = run_loaded(rebuild(load_spec(SMOKE), {"contact": {"wall": {"platen_friction": mu}}}), tmp_path, quiet=True)
        results[mu] = pd.read_csv(run.path / "results.csv")
    same = results[0.0]
    pd.testing.assert_series_equal(same["q"], base["q"], check_exact=False, rtol=1e-9)
    shear = {mu: t[t["stage"] == "shear"] for mu, t in results.items()}
    late = lambda t: t[t["eps_a"] > 0.06]["q"].mean()  # noqa: E731
    assert late(shear[0.5]) > 1.15 * late(shear[0.0])
