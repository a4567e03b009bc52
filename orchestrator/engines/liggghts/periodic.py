"""What the periodic-cell deck says (``templates/liggghts/in.periodic.j2``): every number and
expression, derived here once from the plan.

The cell servo is the rule of :mod:`orchestrator.control.cell`, written as LIGGGHTS expressions
of the deck's variables (``v_e<a>``: the axis' mean stress error over the interval, ``v_S<a>``:
its error sum) with the plan's gain, integral weight and rate cap formatted in; a test evaluates
these expressions against the Python rule.
"""

from __future__ import annotations

from typing import Any, Optional

from orchestrator.control import cell, schedule
from orchestrator.core.templating import num
from orchestrator.engines import contract
from orchestrator.engines.liggghts.context import (INPUTS, SAMPLE_EVERY, _contact_types, _growth, _model,
                                                    engine_columns, first_row_steps, pi_expressions, print_line,
                                                    rest_chunks)
from orchestrator.engines.liggghts.bonds import bond_deck
from orchestrator.plan.bonds import BondSet
from orchestrator.plan.build import Plan

#: The deck's variable for each periodic raw table column (contract.PERIODIC_RAW_COLUMNS).
PERIODIC_TABLE_VARIABLES = {"step": "tstep", "lx": "tlx", "ly": "tly", "lz": "tlz", "sxx": "sxx", "syy": "syy",
                            "szz": "szz", "sxy": "sxy", "sxz": "sxz", "syz": "syz", "contact_ends": "tnc",
                            "force_sq_sum": "tfsq", "kinetic_energy": "tke"}
AXES = "xyz"


def servo_expressions(plan: Plan) -> dict[str, dict[str, str]]:
    """Per axis: the error sum with this interval's error where the anti-windup rule accepts it
    (``accept_sum``), the sum's own limit (``limit_sum``) and the strain rate (``rate``):
    orchestrator.control.pi's rule (context.pi_expressions)."""
    out: dict[str, dict[str, str]] = {"accept_sum": {}, "limit_sum": {}, "rate": {}}
    for a in AXES:
        rule = pi_expressions(f"v_e{a}", f"v_S{a}", plan.cell_gain, plan.cell_integral, plan.cell_max_rate)
        out["accept_sum"][a], out["limit_sum"][a], out["rate"][a] = rule["accept_sum"], rule["limit_sum"], rule["output"]
    return out


def periodic_context(spec_dict: dict[str, Any], plan: Plan, n_grains: int, spec_hash: str,
                     bonds: Optional[BondSet] = None) -> dict[str, Any]:
    """Everything ``templates/liggghts/in.periodic.j2`` formats."""
    contact = spec_dict["contact"]
    model, model_args = _model(contact["law"])
    rolling = bool(contact.get("rolling_friction"))
    iso = spec_dict["stages"]["isotropic"]
    data = contract.as_data()
    sample_every = schedule.sample_period(plan.control_interval, SAMPLE_EVERY)
    phases = [{"chunks": p["chunks"], "direction": p["direction"],
               # the axial velocity gradient per h0/lz: control.cell.axial_rate with h0 = h = 1
               "axial_coefficient": cell.axial_rate(plan.strain_rate, p["direction"], 1.0, 1.0),
               "rest_chunks": rest}
              for p, rest in zip(plan.shear_phases, rest_chunks(plan))]
    return {
        "name": spec_dict["name"], "spec_hash": spec_hash, "plan": plan,
        **_contact_types(spec_dict, plan, None), "bonds": bond_deck(bonds),
        "law": contact["law"], "model": model, "model_args": model_args, "rolling": rolling,
        "rolling_args": " rolling_friction epsd2" if rolling else "",
        "generation": spec_dict["sample"]["generation"]["method"],
        **_growth(plan),
        "servo": servo_expressions(plan), "shear_phases": phases,
        "first_row_steps": first_row_steps(plan),
        "sample_every": sample_every, "samples_per_interval": plan.control_interval // sample_every,
        "iso_tolerance": iso["tolerance"], "iso_max_unbalanced": iso["max_unbalanced"],
        "iso_budget_steps": plan.iso_max_chunks * plan.control_interval,
        "table_line": print_line(PERIODIC_TABLE_VARIABLES, contract.PERIODIC_RAW_COLUMNS),
        "table_title": " ".join(contract.PERIODIC_RAW_COLUMNS),
        "force_columns": engine_columns(contract.FORCE_COLUMNS),
        "contact_columns": engine_columns(contract.CONTACT_COLUMNS),
        "state_columns": " ".join(contract.STATE_COLUMNS),
        "particle_columns": " ".join(contract.PARTICLE_COLUMNS),
        "files": data["files"], "markers": data["markers"], "inputs": INPUTS,
    }
