"""The candidate-effect library, the transforms, the run specs and synth's file format (no solver)."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.diagnose.effects import LIBRARY, PLATEN_KEY, default_candidates, dispersed_psd
from orchestrator.diagnose.observation import Curve, mean_curve
from orchestrator.diagnose.parameters import base_parameters, get_path
from orchestrator.diagnose.runs import Condition, Evaluator
from orchestrator.diagnose.synth import (Noise, apparatus_effects, parse_effects, parse_noise, synth, synth_conditions,
                                         truth_specs, write_measured)
from orchestrator.diagnose.transforms import apparatus_compliance, membrane_restraint
from orchestrator.core.errors import SpecError
from orchestrator.analysis.measured import read_measured
from orchestrator.plan.packing import particle_count
from orchestrator.spec.model import WallContact
from orchestrator.spec.loading import load_spec, merge, parse_spec, spec_to_dict

from .conftest import SMOKE
from .diagnose_curves import peaked_curve

REQUIRED = ("rolling_resistance", "platen_friction", "stiffness_ratio", "size_dispersion", "membrane_restraint",
            "apparatus_compliance", "membrane_boundary")


def test_library_has_every_required_entry_as_data():
    assert set(REQUIRED) <= set(LIBRARY)
    for e in LIBRARY.values():
        p = e.parameter
        assert e.description and e.signature and e.title
        assert p.lo < p.hi and p.lo <= e.probe <= p.hi
        assert e.kind in ("spec", "transform")
        assert (e.transform is not None) == (e.kind == "transform")


def test_every_usable_spec_effect_writes_its_key_and_stays_a_valid_spec():
    base = load_spec(SMOKE)
    usable, skipped = default_candidates(base)
    names = {e.name for e in usable}
    assert "rolling_resistance" in names and "membrane_boundary" in skipped  # YADE-only and expensive
    assert ("platen_friction" in names) == (PLATEN_KEY in WallContact.model_fields)
    for e in usable:
        if e.kind != "spec":
            continue
        data = e.apply_spec(spec_to_dict(base), e.probe, base)
        spec = parse_spec(data, e.name)
        assert spec_to_dict(spec) != spec_to_dict(base), e.name
    rolled = parse_spec(LIBRARY["rolling_resistance"].apply_spec(spec_to_dict(base), 0.05, base))
    assert rolled.contact.rolling_friction == 0.05
    ratio = parse_spec(LIBRARY["stiffness_ratio"].apply_spec(spec_to_dict(base), 2.0, base))
    assert ratio.contact.kn / ratio.contact.ks == pytest.approx(2.0)


def test_unavailable_entries_say_why():
    yade = parse_spec(merge(spec_to_dict(load_spec(SMOKE)), {"engine": "yade"}))
    assert "liggghts" in LIBRARY["rolling_resistance"].available(yade)
    psd = parse_spec(merge(spec_to_dict(load_spec(SMOKE)), {"particles": {"psd": dispersed_psd(2e-3, 0.2)}}))
    assert "mono-size" in LIBRARY["size_dispersion"].available(psd)
    if PLATEN_KEY not in WallContact.model_fields:
        assert "no contact.wall.platen_friction" in LIBRARY["platen_friction"].available(load_spec(SMOKE))


def test_size_dispersion_keeps_the_number_mean_diameter():
    for spread in (0.1, 0.3):
        psd = dispersed_psd(2e-3, spread)
        mean = sum(r["diameter"] * r["fraction"] for r in psd)
        assert mean == pytest.approx(2e-3) and sum(r["fraction"] for r in psd) == pytest.approx(1.0)
        assert max(r["diameter"] for r in psd) == pytest.approx(2e-3 * (1 + spread))
    assert dispersed_psd(2e-3, 0.0) == [{"diameter": 2e-3, "fraction": 1.0}]


def test_transforms():
    curve = peaked_curve(n=51)
    m = membrane_restraint(curve, 500.0, 0.012)
    np.testing.assert_allclose(m.q - curve.q, 4 * 500.0 * curve.eps_a / 0.012)
    np.testing.assert_array_equal(m.eps_v, curve.eps_v)
    c = apparatus_compliance(curve, 5e-8)
    assert np.all(np.diff(c.eps_a) > 0)
    i = len(c.eps_a) // 4
    j = int(np.argmin(np.abs(curve.q - c.q[i])))
    assert c.eps_a[i] == pytest.approx(curve.eps_a[j] + 5e-8 * (curve.q[j] - curve.q[0]), rel=1e-6)
    spiky = Curve(np.array([0.0, 0.01, 0.02, 0.03]), np.array([0.0, 1e6, 0.0, 1e6]), None)
    assert np.all(np.diff(apparatus_compliance(spiky, 1e-7).eps_a) > 0)  # non-increasing points dropped


def test_base_parameters_and_run_specs(tmp_path):
    base = load_spec(SMOKE)
    params = dict((p.name, (p, v)) for p, v in base_parameters(base))
    assert set(params) == {"friction", "stiffness"}
    stiff = params["stiffness"][0]
    assert stiff.from_x(stiff.to_x(3.0e5)) == pytest.approx(3.0e5)
    ev = Evaluator(base, [60e3, 140e3], [7, 8], tmp_path, {n: p for n, (p, _) in params.items()},
                   {e.name: e for e in LIBRARY.values() if e.available(base) is None})
    theta = {"friction": 0.45, "stiffness": 2.0e5, "rolling_friction": 0.0}
    a, b = ev.spec(theta, 60e3, 7), ev.spec(theta, 60e3, 7)
    assert a.name == b.name and a.name.startswith("dg-smoke-")  # stable names: the cache finds them
    assert a.contact.friction == 0.45 and a.contact.kn == 2.0e5 and a.contact.ks == 2.0e5
    assert a.contact.rolling_friction is None  # at its null value the effect is left off
    other = ev.spec({**theta, "rolling_friction": 0.02}, 140e3, 8)
    assert other.stages.isotropic.sigma3 == 140e3 and other.seed == 8 and other.contact.rolling_friction == 0.02
    assert other.name != a.name
    assert not list(tmp_path.iterdir())  # nothing is run or written by building specs


def test_each_test_is_simulated_with_its_own_geometry(tmp_path):
    base = load_spec(SMOKE)
    params = {p.name: p for p, _ in base_parameters(base)}
    tests = [Condition(60e3), Condition(60e3, height=0.012), Condition(140e3, height=0.012, diameter=0.01)]
    ev = Evaluator(base, tests, [7], tmp_path, params, {})
    theta = {"friction": 0.4, "stiffness": 1.0e5}
    plain, short, narrow = (ev.spec(theta, t, 7) for t in tests)
    # a file without a geometry: the very spec (name, hash) of a plain σ3, so old caches stay valid
    assert ev.spec_data(theta, Condition(60e3), 7) == ev.spec_data(theta, 60e3, 7)
    assert plain.sample.height == base.sample.height and plain.sample.diameter == base.sample.diameter
    assert short.sample.height == 0.012 and short.sample.diameter == base.sample.diameter
    assert short.particles == base.particles and short.name != plain.name  # grains unchanged, own run
    assert narrow.sample.diameter == 0.01 and narrow.stages.isotropic.sigma3 == 140e3
    assert ev.sigma3 == [60e3, 60e3, 140e3]


def test_synth_heights_make_the_cross_product_at_the_grain_size_and_scale():
    base = load_spec(SMOKE)
    specs = truth_specs(base, {"platen_friction": 0.3}, [60e3, 140e3], seed=base.seed + 1000, scale=1.26,
                        heights=[0.024, 0.012])
    assert [(s.stages.isotropic.sigma3, s.sample.height) for s in specs] == [
        (60e3, pytest.approx(0.024 * 1.26)), (60e3, pytest.approx(0.012 * 1.26)),
        (140e3, pytest.approx(0.024 * 1.26)), (140e3, pytest.approx(0.012 * 1.26))]
    for s in specs:  # the same slenderness as the nominal test, the same grains, the truth's own scale
        assert s.sample.diameter == pytest.approx(base.sample.diameter * 1.26)
        assert s.particles == base.particles and s.contact.wall.platen_friction == 0.3
    assert len({s.name for s in specs}) == 4
    assert synth_conditions([60e3], None) == [(60e3, None)]
    with pytest.raises(SpecError, match="--height"):
        synth_conditions([60e3], [0.0])


def test_synth_truth_specs_differ_in_seed_and_count():
    base = load_spec(SMOKE)
    specs = truth_specs(base, {"rolling_resistance": 0.04}, [60e3, 100e3], seed=base.seed + 1000, scale=1.1)
    assert [s.stages.isotropic.sigma3 for s in specs] == [60e3, 100e3]
    assert all(s.seed != base.seed and s.contact.rolling_friction == 0.04 for s in specs)
    assert particle_count(specs[0]) > 1.2 * particle_count(base)


def test_synth_replicate_specimens_differ_only_in_seed_and_their_mean_is_written(tmp_path):
    base = load_spec(SMOKE)
    first, second = (truth_specs(base, {}, [60e3], base.seed + 1000, 1.26, [0.012], r)[0] for r in (0, 1))
    assert (first.seed, second.seed) == (base.seed + 1000, base.seed + 1001) and first.name != second.name
    assert first.sample == second.sample and first.stages == second.stages
    a = Curve(np.array([0.0, 0.01, 0.02, 0.03]), np.array([0.0, 10e3, 20e3, 30e3]), np.zeros(4))
    b = Curve(np.array([0.0, 0.02, 0.025]), np.array([0.0, 30e3, 35e3]), np.full(3, 1e-3))
    mean = mean_curve([a, b])  # on the first's strains, up to the shorter curve's end (no extrapolation)
    np.testing.assert_allclose(mean.eps_a, [0.0, 0.01, 0.02])
    np.testing.assert_allclose(mean.q, [0.0, 12.5e3, 25e3])
    np.testing.assert_allclose(mean.eps_v, 5e-4)
    write_measured(tmp_path / "r.csv", mean, 60e3, 1e3, 1e-4, "test", specimens=4)
    assert read_measured(tmp_path / "r.csv").specimens == 4
    with pytest.raises(SpecError, match="--specimens"):
        synth(base, {}, [60e3], tmp_path / "o", tmp_path / "runs", specimens=0)
    assert not (tmp_path / "runs").exists()


def test_synth_applies_apparatus_effects_on_the_nominal_sample():
    """The truth's sample is scaled up, but the measured file describes the nominal sample: the
    membrane correction uses the nominal diameter, so the model can recover the hidden E_m t_m."""
    base = load_spec(SMOKE)
    truth = truth_specs(base, {"membrane_restraint": 2000.0}, [1e5], base.seed + 1000, 1.59)[0]
    assert truth.sample.diameter == pytest.approx(1.59 * base.sample.diameter)
    curve = Curve(np.array([0.0, 0.05, 0.1]), np.array([0.0, 1e5, 1.2e5]), np.zeros(3))
    measured = apparatus_effects(curve, {"membrane_restraint": 2000.0, "rolling_resistance": 0.1}, base)
    added = 4 * 2000.0 * curve.eps_a / base.sample.diameter  # rolling resistance is a spec effect: no change here
    np.testing.assert_allclose(measured.q - curve.q, added)
    assert measured.q[-1] - curve.q[-1] > 4 * 2000.0 * 0.1 / truth.sample.diameter * 1.5


def test_synth_options_and_file_format(tmp_path):
    assert parse_noise("q=2%,eps_v=1e-4,corr=0.02") == Noise(0.02, True, 1e-4, 0.02)
    assert parse_noise("q=1500") == Noise(1500.0, False, 1e-4, 0.01)
    for bad in ("q=-1", "x=1", "eps_v=1%", "corr=abc"):
        with pytest.raises(SpecError):
            parse_noise(bad)
    base = load_spec(SMOKE)
    with pytest.raises(SpecError, match="prior range"):
        parse_effects(["rolling_resistance=5"], base)
    with pytest.raises(SpecError, match="allowed: NAME=VALUE"):
        parse_effects(["friction_bump=1"], base)
    curve = peaked_curve(n=11)
    path = tmp_path / "s.csv"
    write_measured(path, curve, 80e3, 1.5e3, 2e-4, "test")
    m = read_measured(path)
    assert m.confining_pressure == pytest.approx(80e3) and m.sigma3 is None and m.height is None
    write_measured(tmp_path / "h.csv", curve, 80e3, 1.5e3, 2e-4, "test", height=0.012)
    assert read_measured(tmp_path / "h.csv").height == pytest.approx(0.012)
    np.testing.assert_allclose(m.q, curve.q, rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(m.q_err, 1.5e3) and np.testing.assert_allclose(m.eps_v_err, 2e-4)
    assert get_path({"a": {"b": 1}}, "a.b") == 1 and get_path({"a": {}}, "a.c") is None


def test_validation_matrix_has_the_two_height_platen_cases():
    """End-platen friction is hidden on two heights (H/D = 2 and 1) with finer grains, at two
    strengths; a null case shares the design; no single-height platen case (unidentifiable)."""
    from orchestrator.diagnose.matrix import FINE_GRAIN_FACTOR, cases
    from orchestrator.spec.loading import rebuild

    base = load_spec(SMOKE)
    by_label = {c.label: c for c in cases(base)}
    two = ["null-two-heights", "platen_friction-weak-two-heights", "platen_friction-strong-two-heights"]
    for label in two:
        case = by_label[label]
        assert case.heights == [base.sample.height, base.sample.height / 2]
        fine = rebuild(base, case.base_update)
        assert fine.particles.psd[0].diameter == pytest.approx(FINE_GRAIN_FACTOR * base.particles.psd[0].diameter)
    assert by_label["platen_friction-weak-two-heights"].effects["platen_friction"] < \
        by_label["platen_friction-strong-two-heights"].effects["platen_friction"]
    assert not any(c.effects.get("platen_friction") and not c.heights for c in by_label.values())
    assert by_label["null-a"].heights is None and not by_label["null-a"].base_update


def test_the_matrix_counts_truths_inside_the_intervals_and_its_page_reports_the_coverage(tmp_path):
    """Issue 22 item 1: the matrix records, per correctly named case, how many of the hidden effect's
    parameters have their true value inside their 95 % intervals (the base's friction is not counted)."""
    import json
    from types import SimpleNamespace

    import pandas as pd

    from orchestrator.diagnose import matrix
    from orchestrator.diagnose.intervals import Interval
    from orchestrator.diagnose.parameters import Parameter

    params = {"friction": Parameter("friction", "contact.friction", 0.05, 1.0),
              "rolling_friction": Parameter("rolling_friction", "contact.rolling_friction", 0.0, 0.2)}
    case = matrix.Case("rolling-strong", {"rolling_resistance": 0.15})

    def result_of(intervals):
        return SimpleNamespace(parameters=params, intervals=SimpleNamespace(intervals=intervals))

    intervals = {"friction": Interval("friction", 0.31, 0.25, 0.36, False, False),
                 "rolling_friction": Interval("rolling_friction", 0.1, 0.05, 0.12, False, False)}  # misses 0.15
    assert matrix.interval_coverage(result_of(intervals), case, True) == (0, 1)
    intervals["rolling_friction"] = Interval("rolling_friction", 0.14, 0.1, 0.2, False, False)
    result = result_of(intervals)
    assert matrix.interval_coverage(result, case, True) == (1, 1)  # the hidden effect's parameter only
    assert matrix.interval_coverage(result, case, False) == (0, 0)  # a wrong name: not counted
    out = tmp_path / "m"
    out.mkdir()
    row = {"case": "rolling-strong", "kind": "effect", "true": "rolling_resistance=0.15", "excluded": "",
           "named": "rolling_resistance", "verdict": "effect", "confidence": "high", "outcome": "correct",
           "intervals_inside": 1, "intervals_fitted": 2, "rms_q_base_kPa": 5.0, "rms_q_final_kPa": 2.0,
           "q_gap_shrink": 0.6, "rms_q_noise_kPa": 1.0, "runs_started": 10, "diagnose_s": 100.0}
    pd.DataFrame([row]).to_csv(out / "matrix.csv", index=False)
    from orchestrator.core import provenance

    stamp = provenance.collect(tmp_path)
    (out / "provenance.json").write_text(json.dumps({"stamp": stamp.to_dict(), "settings": {}}))
    page = matrix.docs_page(tmp_path / "page.md", out).read_text()
    assert "| 1 of 2 |" in page and "inside for 1 of 2 hidden-effect parameters" in page
