"""The LIGGGHTS deck only formats: its numbers come from orchestrator.engines.liggghts.context, its
file names, columns and markers from the output contract (solver-free)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from orchestrator.api import render_spec
from orchestrator.control.membrane import pressure_coefficient
from orchestrator.core.templating import PACKAGED_DIR, num
from orchestrator.engines import contract, engine
from orchestrator.engines.liggghts.context import clamp, deck_context, pi_expressions
from orchestrator.plan.membrane import membrane_setup
from orchestrator.plan.prepare import prepare
from orchestrator.spec.loading import load_spec, rebuild, spec_to_dict

ROOT = Path(__file__).resolve().parent.parent
TEMPLATE = PACKAGED_DIR / "liggghts" / "in.triaxial.j2"
SMOKE = ROOT / "configs" / "smoke.yaml"
MEMBRANE = ROOT / "configs" / "smoke_membrane.yaml"


def _expressions(text: str) -> list[str]:
    """The Jinja expressions and statements of a template (comments left out)."""
    text = re.sub(r"\{#.*?#\}", "", text, flags=re.DOTALL)
    return re.findall(r"\{\{(.*?)\}\}", text, flags=re.DOTALL) + re.findall(r"\{%(.*?)%\}", text, flags=re.DOTALL)


def _arithmetic(expression: str) -> list[str]:
    """Arithmetic in one Jinja expression: operators outside string literals, math filters, helpers."""
    code = re.sub(r"\"[^\"]*\"|'[^']*'", "''", expression)  # string literals (deck text) are not arithmetic
    found = re.findall(r"[-+*/%]|\*\*|//", code)
    found += re.findall(r"\|\s*(?:abs|round|int|float|sum|max|min)\b", code)
    found += re.findall(r"\b(?:clamp|range|pi|two_pi)\b", code)
    return found


def test_the_template_does_no_arithmetic():
    offenders = [e.strip() for e in _expressions(TEMPLATE.read_text()) if _arithmetic(e)]
    assert offenders == []


def test_the_scanner_finds_arithmetic():
    for expression in ["(t.diameter * plan.initial_scale)|num", "membrane.n_rows - 1", "-x|num",
                       "plan.control_interval // every", "clamp(a, b)", "pi|num", "x|round", "range(1, 19)"]:
        assert _arithmetic(expression), expression
    for expression in ['membrane_update("-f_w_bot[3]", "mem")', "plan.sigma3|num", "files.table_shear",
                       '"shear" ~ loop.index']:
        assert not _arithmetic(expression), expression


def test_the_template_names_no_output_file_marker_or_engine_column():
    text = re.sub(r"\{#.*?#\}", "", TEMPLATE.read_text(), flags=re.DOTALL)
    deck_lines = [line for line in text.splitlines() if not line.lstrip().startswith("#")]
    body = "\n".join(deck_lines)
    data = contract.as_data()
    for name in data["files"].values():
        assert name not in body, name
    for marker in data["markers"].values():
        assert marker not in body, marker
    assert "c_pgs[" not in body


def _deck(spec) -> str:
    return render_spec(spec).files[engine("liggghts").input_file]


def test_the_deck_writes_the_contract():
    deck = _deck(load_spec(SMOKE))
    assert f'title "{" ".join(contract.RAW_COLUMNS)}"' in deck
    assert f'print "{" ".join(contract.RAW_COLUMNS)}" file {contract.TABLE_SHEAR}' in deck
    rename = engine("liggghts").dump_columns
    contacts = next(line for line in deck.splitlines() if line.startswith("dump ") and f" {contract.CONTACTS_DUMP} " in line)
    assert [rename[c] for c in contacts.split()[6:]] == contract.CONTACT_COLUMNS
    # the isotropic state's contacts too, at the start of shear (YADE writes them there as well)
    assert f'write_dump all local {contract.CONTACTS_DUMP} {" ".join(contacts.split()[6:])}"' in deck
    forces = next(line for line in deck.splitlines() if line.startswith("dump d_forces"))
    assert [rename[c] for c in forces.split()[6:]] == contract.FORCE_COLUMNS
    particles = next(line for line in deck.splitlines() if line.startswith("dump d_particles"))
    assert particles.split()[6:] == contract.PARTICLE_COLUMNS
    assert f'print "{contract.DONE}"' in deck and f'print "{contract.STAGE} shear h0' in deck


def test_the_membrane_deck_writes_the_contract_and_the_shared_pressure_coefficient():
    spec = rebuild(load_spec(MEMBRANE), {"engine": "liggghts"})
    deck = _deck(spec)
    rename = engine("liggghts").dump_columns
    forces = next(line for line in deck.splitlines() if line.startswith("dump d_forces"))
    assert [rename[c] for c in forces.split()[6:]] == contract.MEMBRANE_FORCE_COLUMNS
    assert f'print "{" ".join(contract.MEMBRANE_TABLE_COLUMNS)}" file {contract.TABLE_MEMBRANE}' in deck
    plan, packing = prepare(spec)
    membrane = membrane_setup(spec, plan)
    context = deck_context(spec_to_dict(spec), plan, len(packing.diameter), "0" * 8, membrane)
    coefficient = context["membrane"]["pressure_coefficient"]
    assert coefficient == plan.sigma3 * pressure_coefficient(membrane.lattice.n_around)
    assert f"variable mfx atom -{num(coefficient)}*v_mdz*" in deck
    assert context["membrane"]["bond_break_threshold"] == -membrane.bond_force
    assert context["membrane"]["row_intervals"] == membrane.lattice.n_rows - 1


def test_the_numbers_moved_from_the_template_keep_their_values():
    spec = rebuild(load_spec(SMOKE), {"stages": {"shear": {"unload_reload": {"at_axial_strain": 0.02,
                                                                             "amplitude": 0.004}}}})
    plan, packing = prepare(spec)
    context = deck_context(spec_to_dict(spec), plan, len(packing.diameter), "0" * 8)
    assert [t["initial_diameter"] for t in context["sizes"]] == [t.diameter * plan.initial_scale for t in plan.sizes]
    assert [t["growth"] for t in context["sizes"]] == [t.diameter * (1 - plan.initial_scale) for t in plan.sizes]
    assert context["frame_rate"] == -0.5 * plan.strain_rate
    assert [p["frame_rate"] for p in context["shear_phases"]] == [-0.5 * plan.strain_rate * p["direction"]
                                                                  for p in plan.shear_phases]
    assert [p["direction"] for p in context["shear_phases"]] == [1, -1, 1]
    assert context["approach_time"] == plan.approach_steps * plan.timestep
    assert context["samples_per_interval"] * context["sample_every"] == plan.control_interval
    assert context["section_factor"] == math.pi and context["lateral_factor"] == 2 * math.pi
    assert context["lame_rule"] == pi_expressions("v_perr", "v_perr_int", plan.lame_step, plan.lame_integral,
                                                  plan.max_wall_step)
    assert context["iso_budget_steps"] == plan.iso_max_chunks * plan.control_interval
    deck = _deck(spec)
    assert f"variable R equal $(v_R+{context['lame_rule']['output']})" in deck
    assert f"variable perr_int equal $({context['lame_rule']['accept_sum']})" in deck
    platens = context["platen_rules"]
    assert platens["top"] == pi_expressions("v_etop", "v_Stop", plan.platen_gain, plan.platen_integral,
                                            plan.max_wall_speed)
    assert f"variable vtop equal {platens['top']['output']}" in deck
    assert f"variable vbot equal -({platens['bot']['output']})" in deck
    assert f"variable Stop equal $({platens['top']['accept_sum']})" in deck  # the sum, once per interval
    assert f"variable etop equal f_avp[1]-{num(plan.sigma3)}" in deck


@pytest.mark.parametrize("cap", [1.0, 2.5e-3])
def test_clamp_limits_an_expression(cap):
    expr = clamp("v_x", cap)
    for x in (-10 * cap, -cap / 2, 0.0, cap / 3, 10 * cap):
        value = eval(expr.replace("v_x", repr(x)))  # the deck's own arithmetic, in Python
        assert value == pytest.approx(max(-cap, min(cap, x)))
