"""Which candidate effects a base spec can use is the engine adapter's answer (its refusals of the
spec with the effect on), not a list of engine names in the library."""

from __future__ import annotations

from orchestrator.diagnose.effects import LIBRARY, default_candidates, effect_dict
from orchestrator.spec.loading import load_spec, merge, parse_spec, spec_to_dict

from .conftest import SMOKE


def _with(update: dict):
    return parse_spec(merge(spec_to_dict(load_spec(SMOKE)), update))


def test_an_effect_is_available_where_the_adapter_runs_it_across_its_prior():
    smoke = load_spec(SMOKE)
    usable, skipped = default_candidates(smoke, include_expensive=True)
    assert {e.name for e in usable} == set(LIBRARY) and not skipped  # LIGGGHTS refuses none of them
    yade = _with({"engine": "yade"})
    usable, skipped = default_candidates(yade, include_expensive=True)
    assert {e.name for e in usable} == {"size_dispersion", "membrane_restraint", "apparatus_compliance",
                                        "membrane_boundary"}
    assert skipped["rolling_resistance"].startswith("not with engine yade (only liggghts): rolling_resistance = 0.03: "
                                                    "contact.rolling_friction = 0.03: allowed: 0 or absent")
    assert "contact.wall.platen_friction" in skipped["platen_friction"]
    # the smoke wall (ks 1e5) is not below 2 ks once kn/ks = 2.5 lowers ks to 4e4: YADE cannot map it
    assert "contact.wall.ks" in skipped["stiffness_ratio"]
    soft_wall = _with({"engine": "yade", "contact": {"wall": {"kn": None, "ks": None}}})
    assert LIBRARY["stiffness_ratio"].available(soft_wall) is None  # the wall follows the grains' ks


def test_the_prior_bound_counts_not_only_the_probe():
    """Wall friction equal to the platen probe: YADE could run the probe, but not the rest of the prior."""
    yade = _with({"engine": "yade", "contact": {"wall": {"friction": 0.2}}})
    reason = LIBRARY["platen_friction"].available(yade)
    assert reason is not None and reason.startswith("not with engine yade (only liggghts): platen_friction = 0: ")
    assert LIBRARY["platen_friction"].trial_values(yade) == [0.0, 0.5]  # the null value 0.2 is no trial


def test_invalid_variants_and_the_report_entry():
    hertz = _with({"contact": {"law": "hertz", "kn": None, "ks": None, "youngs_modulus": 7e7, "poisson_ratio": 0.25,
                               "wall": {"kn": None, "ks": None}}})
    assert LIBRARY["stiffness_ratio"].available(hertz) == "not with contact law hertz"
    assert LIBRARY["membrane_restraint"].variants(hertz) == []  # a transform runs no other spec
    smoke = load_spec(SMOKE)
    assert effect_dict(LIBRARY["rolling_resistance"], smoke)["engines"] == ["liggghts"]
    assert effect_dict(LIBRARY["membrane_restraint"], smoke)["engines"] == ["liggghts", "yade"]
