"""What the LIGGGHTS deck says: every number and name it writes, derived here once from the plan.

``templates/liggghts/in.triaxial.j2`` only formats these values (``{{ x|num }}``): it does no
arithmetic of its own. What LIGGGHTS must evaluate at run time (from positions, forces, the step)
stays in the deck as an expression, with its constant coefficients computed here; the servo
expressions (:func:`clamp`) are built here as whole strings. File names, table columns, dump
columns and marker lines come from :mod:`orchestrator.engines.contract`.
"""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

from orchestrator.control import schedule
from orchestrator.control.membrane import pressure_coefficient
from orchestrator.core.templating import num
from orchestrator.engines import contract
from orchestrator.plan.build import Plan
from orchestrator.plan.bonds import BondSet
from orchestrator.plan.membrane import MembraneSetup
from orchestrator.engines.liggghts.bonds import bond_deck

#: LIGGGHTS' largest Young's modulus in SI units without ``hard_particles yes`` (Pa).
HARD_PARTICLE_MODULUS = 1.0e9
#: Radius growth is split into this many runs so the neighbour lists follow the radii.
GROWTH_CHUNKS = 10
#: Type-pair matrices of the contact law, as the deck formats them.
PAIR_KEYS = ("kn", "kt", "gamman", "gammat", "friction", "friction_prep", "rolling", "restitution")
#: The parked membrane (before installation) sits at this multiple of its installed radius.
PARK_FACTOR = 1.25
#: The lateral force is sampled every this many steps within a control interval.
SAMPLE_EVERY = 5
#: Gravity during deposition (m/s², along -z).
STANDARD_GRAVITY = 9.81
#: The deck's variable for each raw table column (contract.RAW_COLUMNS), in the contract's order.
TABLE_VARIABLES = {"step": "tstep", "z_top": "ztop", "z_bottom": "zbot", "wall_radius": "R", "force_top": "ftop",
                   "force_bottom": "fbot", "force_radial": "frad", "contact_ends": "tnc", "force_sq_sum": "tfsq",
                   "kinetic_energy": "tke"}
#: The deck's variable for each column of table_membrane.txt (contract.MEMBRANE_TABLE_COLUMNS).
MEMBRANE_TABLE_VARIABLES = {"step": "tstep", "axial_force": "maxial", "intact_bonds": "mbonds"}
#: LIGGGHTS names a local dump's columns after the compute (pair/gran/local, c_pgs[i]) and cannot
#: rename them: their names in the output contract (Engine.dump_columns)
DUMP_COLUMNS = {f"c_pgs[{i}]": name for i, name in enumerate(contract.CONTACT_COLUMNS, start=1)}
#: compute pgs's last column, after the contract's: the contact's overlap (m), for the settling test
OVERLAP_COLUMN = f"c_pgs[{len(contract.CONTACT_COLUMNS) + 1}]"
#: The input files the deck reads (written by orchestrator.engines.liggghts.render).
INPUTS = {"data": "particles.data", "bottom_mesh": "bot.stl", "top_mesh": "top.stl", "bond_coeffs": "bond_coeffs.in"}


def pi_expressions(error: str, total: str, gain: float, integral: float, bound: float) -> dict[str, str]:
    """orchestrator.control.pi's rule as LIGGGHTS equal-style expressions of the deck's error and
    error-sum variables: ``accept_sum`` (the sum with this error where the anti-windup accepts
    it), ``limit_sum`` (the sum's own limit) and ``output``; applied in this order."""
    kp, ki = num(gain), num(integral)
    trial = f"abs({kp}*({error}+{ki}*({total}+{error})))"
    out = {"accept_sum": f"{total}+{error}*((({trial}<={num(bound)})+({error}*{total}<0))>0)",
           "output": clamp(f"{kp}*({error}+{ki}*{total})", bound)}
    out["limit_sum"] = clamp(total, bound / (gain * integral)) if gain * integral > 0 else total
    return out


def clamp(expr: str, cap: float) -> str:
    """Equal-style expression limiting ``expr`` to ±cap (no min/max in this LIGGGHTS)."""
    c = num(cap)
    return f"({expr})*(abs({expr})<={c})+{c}*(({expr})>{c})-{c}*(({expr})<-{c})"


def print_line(variables: dict[str, str], columns: list[str]) -> str:
    """A fix print / print line of the deck's variables, one per contract column, in order."""
    if list(variables) != list(columns):
        raise AssertionError(f"deck variables {list(variables)} do not follow the contract's columns {columns}")
    return " ".join(f"${{{variables[c]}}}" for c in columns)


def engine_columns(columns: list[str]) -> str:
    """The LIGGGHTS names (dump local of compute pair/gran/local) of contract contact columns."""
    own = {name: engine_name for engine_name, name in DUMP_COLUMNS.items()}
    return " ".join(own[c] for c in columns)


def with_extra_type(matrix: list[float], n_types: int, *, copy_of: int | None = None,
                    value: float | None = None) -> list[float]:
    """A row-major type-pair matrix with one more type: its row and column copy those of type
    ``copy_of`` (1-based), or are filled with ``value``; with both, ``value`` overrides the copy."""
    if not matrix:  # a matrix this contact law does not use
        return matrix
    grid = np.asarray(matrix, dtype=float).reshape(n_types, n_types)
    out = np.zeros((n_types + 1, n_types + 1))
    out[:n_types, :n_types] = grid
    if copy_of is not None:
        k = copy_of - 1
        out[n_types, :n_types], out[:n_types, n_types], out[n_types, n_types] = grid[k], grid[:, k], grid[k, k]
    if value is not None:
        out[n_types, :] = value
        out[:, n_types] = value
    return out.ravel().tolist()


def membrane_deck(membrane: MembraneSetup, plan: Plan, n_grains: int) -> dict[str, Any]:
    """The membrane's numbers as the deck formats them (every one derived here, once).

    Harmonic bonds: E = K (r - r0)^2, so K = kn / 2 gives the normal stiffness kn; one rest length
    per bond type, set at installation from the mapping's scale factors. Bond breaking: the deck
    deletes the most stretched bond while its tensile force (negative in compute bond/local)
    exceeds the breaking force. Pressure: fix addforce on the free spheres, F = -sigma3 A_i n_i
    with n_i the radial unit vector and A_i = 2 sin(pi/n) (rho - d/2) dz_row the node's area on the
    inner surface (chord times row spacing; orchestrator.control.membrane.radial_pressure_load, the
    closest atom-style form of seed 000 Eq. 1; ctt measures its error against the exact triangle
    formula from the dumped positions). The deck evaluates dz_row = (h - d) / row_intervals and
    rho at run time; ``pressure_coefficient`` is sigma3 * 2 sin(pi/n).
    """
    lat = membrane.lattice
    d = lat.diameter
    return {
        "type": plan.n_types + 1, "n_grains": n_grains, "n_nodes": lat.n_nodes, "n_bonds": len(lat.bonds),
        "diameter": d, "half": d / 2, "row_intervals": lat.n_rows - 1,
        "park_radius": PARK_FACTOR * lat.center_radius, "span": plan.height0 - d,
        "bond_k": membrane.bond_kn / 2, "bond_break_threshold": -membrane.bond_force,
        "bond_types": [(PARK_FACTOR * chord, rise) for chord, rise in membrane.bond_types],
        "pressure_coefficient": plan.sigma3 * pressure_coefficient(lat.n_around),
        "tolerance": membrane.equilibration_tolerance, "drag": membrane.equilibration_drag,
        "creep_limit": membrane.creep_limit, "end_rows": membrane.end_rows,
    }


def _model(law: str) -> tuple[str, str]:
    if law == "linear":
        return "hooke/stiffness", " absolute_damping on limitForce on"
    return "hertz", " limitForce on"


def _contact_types(spec_dict: dict[str, Any], plan: Plan, membrane: Optional[MembraneSetup]) -> dict[str, Any]:
    """The atom types and their type-pair matrices: the grains' size classes and the walls (plan),
    then the membrane's type and the platens' own type (wall law, own friction) when present."""
    n_types = plan.n_types
    pairs = {key: getattr(plan, key) for key in PAIR_KEYS}
    per_type = {"youngs": plan.youngs, "poisson": plan.poisson}
    if membrane is not None:
        # grain-membrane contacts: the wall stiffness, frictionless and undamped (as in YADE)
        values = {"kn": membrane.contact_kn, "kt": membrane.contact_ks, "restitution": 1.0}
        pairs = {key: with_extra_type(matrix, n_types, value=values.get(key, 0.0)) for key, matrix in pairs.items()}
        per_type = {key: values + [values[-1]] for key, values in per_type.items()}
        n_types += 1
    platen_type = plan.wall_type
    platen_friction = spec_dict["contact"]["wall"].get("platen_friction")
    if platen_friction is not None:
        # the platens get their own type: the wall's contact law with their own friction
        platen_type = n_types + 1
        pairs = {key: with_extra_type(matrix, n_types, copy_of=plan.wall_type,
                                      value=platen_friction if key in ("friction", "friction_prep") else None)
                 for key, matrix in pairs.items()}
        per_type = {key: values + [values[plan.wall_type - 1]] if values else values for key, values in per_type.items()}
        n_types += 1
    # LIGGGHTS refuses Young's moduli above 1 GPa in SI units unless told the grains are hard
    hard = any(value > HARD_PARTICLE_MODULUS for value in per_type["youngs"])
    return {"pairs": pairs, "per_type": per_type, "n_types": n_types, "platen_type": platen_type,
            "hard_particles": hard}


def _growth(plan: Plan) -> dict[str, Any]:
    """Radius growth in chunks: per size class the initial diameter and the growth to full size."""
    # the chunks' rounding remainder is settled at full size, so that the isotropic stage starts on
    # the control grid: fix ave/time and ave/atom count Nfreq in absolute steps, and off the grid the
    # servo would read averages up to one interval old
    chunks, chunk_steps, remainder = schedule.liggghts_growth(plan.growth_steps, plan.control_interval, GROWTH_CHUNKS)
    settle_run_steps = plan.settle_steps + remainder
    sizes = [{"type_id": t.type_id, "diameter": t.diameter, "initial_diameter": t.diameter * plan.initial_scale,
              "growth": t.diameter * (1 - plan.initial_scale),
              "drag_scale": plan.settle_drag[i] / plan.settle_drag[0]}  # fix viscous' scale of the type
             for i, t in enumerate(plan.sizes)]
    return {"growth_chunks": chunks, "growth_chunk_steps": chunk_steps, "settle_run_steps": settle_run_steps,
            "settle_budget_steps": plan.settle_max_chunks * plan.control_interval, "overlap_column": OVERLAP_COLUMN,
            "sizes": sizes}


def _servos(plan: Plan) -> dict[str, Any]:
    """The wall and platen control expressions (evaluated by LIGGGHTS at run time, from the averaged
    stresses; gains, targets and caps formatted in) and the sampling of the lateral force."""
    sigma3 = num(plan.sigma3)
    sample_every = schedule.sample_period(plan.control_interval, SAMPLE_EVERY)
    # the platens' PI rule (orchestrator/control/servo.py): its speed every step from the
    # window-mean error, its error sum updated once per interval (platen_update)
    platens = {name: pi_expressions(f"v_e{name}", f"v_S{name}", plan.platen_gain,
                                    0.0 if name == "mean" else plan.platen_integral, plan.max_wall_speed)
               for name in ("top", "bot", "mean")}  # the membrane stage's symmetric servo: P only (servo.py)
    return {
        # the Lamé wall's radius step per control interval (orchestrator/control/lame.py: the PI rule
        # of orchestrator/control/pi.py with its anti-windup)
        "lame_rule": pi_expressions("v_perr", "v_perr_int", plan.lame_step, plan.lame_integral, plan.max_wall_step),
        "platen_rules": platens,
        "platen_errors": {"top": f"f_avp[1]-{sigma3}", "bot": f"f_avp[2]-{sigma3}",
                          "mean": f"0.5*(f_avp[1]+f_avp[2])-{sigma3}"},
        "sample_every": sample_every, "samples_per_interval": plan.control_interval // sample_every,
    }


def _shear(plan: Plan) -> dict[str, Any]:
    """The shear stage in the bottom platen's frame: the frame velocity per unit height, -ε̇/2 (the
    symmetric test's platens move at ∓ε̇ h0/2), for the start and for each phase's direction."""
    phases = [{"chunks": p["chunks"], "direction": p["direction"],
               "frame_rate": -0.5 * plan.strain_rate * p["direction"], "rest_chunks": rest}
              for p, rest in zip(plan.shear_phases, rest_chunks(plan))]
    return {"frame_rate": -0.5 * plan.strain_rate, "shear_phases": phases, "first_row_steps": first_row_steps(plan)}


def rest_chunks(plan: Plan) -> list[int]:
    """Each shear phase's control intervals after the dense first rows (which open phase 1)."""
    return [p["chunks"] - (plan.early_chunks if i == 0 else 0) for i, p in enumerate(plan.shear_phases)]


def first_row_steps(plan: Plan) -> int:
    """The shear rows' interval at the start of shear: the dense rows', or the output interval."""
    return plan.early_output_steps if plan.early_chunks else plan.output_steps


def deck_context(spec_dict: dict[str, Any], plan: Plan, n_grains: int, spec_hash: str,
                 membrane: Optional[MembraneSetup] = None, bonds: Optional[BondSet] = None) -> dict[str, Any]:
    """Everything ``templates/liggghts/in.triaxial.j2`` formats."""
    contact = spec_dict["contact"]
    model, model_args = _model(contact["law"])
    rolling = bool(contact.get("rolling_friction"))
    iso = spec_dict["stages"]["isotropic"]
    data = contract.as_data()
    membrane_context = None
    if membrane is not None:
        membrane_context = {
            **membrane_deck(membrane, plan, n_grains),
            "table_title": " ".join(contract.MEMBRANE_TABLE_COLUMNS),
            "table_line": print_line(MEMBRANE_TABLE_VARIABLES, contract.MEMBRANE_TABLE_COLUMNS),
        }
    return {
        "name": spec_dict["name"], "spec_hash": spec_hash, "plan": plan,
        **_contact_types(spec_dict, plan, membrane),
        "membrane": membrane_context, "bonds": bond_deck(bonds),
        "grains": "grains" if membrane is not None else "all", "law": contact["law"], "model": model,
        "model_args": model_args, "rolling": rolling, "rolling_args": " rolling_friction epsd2" if rolling else "",
        "generation": spec_dict["sample"]["generation"]["method"],
        **_growth(plan), **_servos(plan), **_shear(plan),
        # the platens' cross-section pi R^2 and the lateral wall's area 2 pi R h, as coefficients of
        # the live radius and height
        "section_factor": math.pi, "lateral_factor": 2 * math.pi,
        "gravity": STANDARD_GRAVITY, "approach_time": plan.approach_steps * plan.timestep,
        "iso_tolerance": iso["tolerance"], "iso_max_unbalanced": iso["max_unbalanced"],
        "iso_budget_steps": plan.iso_max_chunks * plan.control_interval,
        "table_line": print_line(TABLE_VARIABLES, contract.RAW_COLUMNS),
        "table_title": " ".join(contract.RAW_COLUMNS),
        # contact_forces.dump: the forces (seed 002 Eq. 7); with the membrane also both centres and
        # ids, from which ctt measures the grains' forces on the membrane
        "force_columns": engine_columns(contract.MEMBRANE_FORCE_COLUMNS if membrane is not None
                                        else contract.FORCE_COLUMNS),
        "contact_columns": engine_columns(contract.CONTACT_COLUMNS),
        "state_columns": " ".join(contract.STATE_COLUMNS),
        "particle_columns": " ".join(contract.PARTICLE_COLUMNS),
        "files": data["files"], "markers": data["markers"], "inputs": INPUTS,
    }
