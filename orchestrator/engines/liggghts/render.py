"""LIGGGHTS engine: render a spec into a deck and its data files (pure: spec in, texts out)."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from orchestrator.engines.liggghts.meshes import platen_stl
from orchestrator.plan.membrane import MEMBRANE_JSON, MembraneSetup
from orchestrator.plan.build import Plan
from orchestrator.core.templating import num, render_template
from orchestrator.plan.prepare import PreparedPacking

DECK = "in.triaxial"
#: Raw columns of the table the deck prints (fix print), in order.
TABLE_COLUMNS = ["step", "z_top", "z_bottom", "wall_radius", "force_top", "force_bottom", "force_radial",
                 "contact_ends", "force_sq_sum", "kinetic_energy"]
_TABLE_VARIABLES = ["tstep", "ztop", "zbot", "R", "ftop", "fbot", "frad", "tnc", "tfsq", "tke"]
#: Radius growth is split into this many runs so the neighbour lists follow the radii.
GROWTH_CHUNKS = 10
#: Type-pair matrices of the contact law, as the deck formats them.
PAIR_KEYS = ("kn", "kt", "gamman", "gammat", "friction", "friction_prep", "rolling", "restitution")
#: The parked membrane (before installation) sits at this multiple of its installed radius.
PARK_FACTOR = 1.25
#: The lateral force is sampled every this many steps within a control interval.
SAMPLE_EVERY = 5


def _clamp(expr: str, cap: float) -> str:
    """Equal-style expression limiting ``expr`` to ±cap (no min/max in this LIGGGHTS)."""
    c = num(cap)
    return f"({expr})*(abs({expr})<={c})+{c}*(({expr})>{c})-{c}*(({expr})<-{c})"


def data_file(packing: PreparedPacking, plan: Plan, density: float, membrane: MembraneSetup | None = None,
              n_types: int | None = None) -> str:
    """A LIGGGHTS data file. atom_style granular: ``id type diameter density x y z``; with the
    membrane, atom_style hybrid granular molecular: ``id type x y z diameter density molecule``
    (molecule 0 grains, 1 free membrane spheres, 2 bottom row, 3 top row), its parked spheres
    (:func:`parked_membrane`) after the grains and a Bonds section."""
    lo_hi = plan.box
    n = len(packing.diameter)
    n_types = n_types or plan.n_types + (membrane is not None)
    counts = [f"{n} atoms", f"{n_types} atom types"]
    if membrane is not None:
        counts = [f"{n + membrane.lattice.n_nodes} atoms", f"{len(membrane.lattice.bonds)} bonds",
                  f"{n_types} atom types", f"{len(membrane.bond_types)} bond types"]
    head = [
        "LIGGGHTS data file written by ctt", "", *counts, "",
        f"{num(lo_hi[0])} {num(lo_hi[1])} xlo xhi", f"{num(lo_hi[2])} {num(lo_hi[3])} ylo yhi",
        f"{num(lo_hi[4])} {num(lo_hi[5])} zlo zhi", "", "Atoms", "",
    ]
    ids = np.arange(1, n + 1)
    diameters = packing.diameter * packing.scale
    if membrane is None:
        rows = np.column_stack([ids, packing.type_id, diameters, np.full(n, density), packing.xyz])
        body = [f"{int(r[0])} {int(r[1])} " + " ".join(repr(float(v)) for v in r[2:]) for r in rows]
        return "\n".join(head + body) + "\n"
    body = [f"{i} {t} {x!r} {y!r} {z!r} {dia!r} {density!r} 0"
            for i, t, (x, y, z), dia in zip(ids.tolist(), packing.type_id.tolist(), packing.xyz.tolist(), diameters.tolist())]
    lat = membrane.lattice
    molecule = np.where(lat.bottom_row, 2, np.where(lat.top_row, 3, 1))
    for k, ((x, y, z), mol) in enumerate(zip(parked_membrane(membrane).tolist(), molecule.tolist())):
        body.append(f"{n + k + 1} {plan.n_types + 1} {x!r} {y!r} {z!r} {lat.diameter!r} {membrane.density!r} {mol}")
    bonds = ["", "Bonds", ""] + [f"{k + 1} {t + 1} {n + i + 1} {n + j + 1}" for k, ((i, j), t) in
                                 enumerate(zip(lat.bonds.tolist(), membrane.bond_type_of.tolist()))]
    return "\n".join(head + body + bonds) + "\n"


def parked_membrane(membrane: MembraneSetup) -> np.ndarray:
    """Membrane centres while the rigid wall holds the sample: the nominal lattice scaled radially
    by PARK_FACTOR, out of reach of the grains (and of the walls, which act on grains only)."""
    parked = np.array(membrane.lattice.positions)
    parked[:, :2] *= PARK_FACTOR
    return parked


def _with_extra_type(matrix: list[float], n_types: int, *, copy_of: int | None = None,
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
    deletes the most stretched bond while its tensile force exceeds the breaking force.
    Pressure: fix addforce on the free spheres, F = -sigma3 A_i n_i with n_i the radial unit vector
    and A_i = 2 sin(pi/n) (rho - d/2) dz_row the node's area on the inner surface (chord times row
    spacing): the closest atom-style form of seed 000 Eq. 1 (ctt measures its error against the
    exact triangle formula from the dumped positions).
    """
    lat = membrane.lattice
    d = lat.diameter
    return {
        "type": plan.n_types + 1, "n_grains": n_grains, "n_nodes": lat.n_nodes, "n_bonds": len(lat.bonds),
        "diameter": d, "half": d / 2, "n_rows": lat.n_rows,
        "park_radius": PARK_FACTOR * lat.center_radius, "span": plan.height0 - d,
        "bond_k": membrane.bond_kn / 2, "bond_force": membrane.bond_force,
        "bond_types": [(PARK_FACTOR * chord, rise) for chord, rise in membrane.bond_types],
        "pressure_coefficient": plan.sigma3 * 2 * math.sin(math.pi / lat.n_around),
        "tolerance": membrane.equilibration_tolerance, "drag": membrane.equilibration_drag,
    }


def _model(law: str) -> tuple[str, str]:
    if law == "linear":
        return "hooke/stiffness", " absolute_damping on limitForce on"
    return "hertz", " limitForce on"


def render(spec_dict: dict[str, Any], plan: Plan, packing: PreparedPacking, spec_hash: str,
           membrane: MembraneSetup | None = None) -> dict[str, str]:
    """All input files of a LIGGGHTS run, as {file name: text}."""
    contact = spec_dict["contact"]
    model, model_args = _model(contact["law"])
    rolling = bool(contact.get("rolling_friction"))
    growth_chunks = max(1, min(GROWTH_CHUNKS, plan.growth_steps // plan.control_interval))
    growth_chunk_steps = plan.growth_steps // growth_chunks
    # the chunks' rounding remainder is settled at full size, so that the isotropic stage starts on
    # the control grid: fix ave/time and ave/atom count Nfreq in absolute steps, and off the grid the
    # servo would read averages up to one interval old
    settle_run_steps = plan.settle_steps + plan.growth_steps - growth_chunks * growth_chunk_steps
    n_types = plan.n_types
    pairs = {key: getattr(plan, key) for key in PAIR_KEYS}
    per_type = {"youngs": plan.youngs, "poisson": plan.poisson}
    if membrane is not None:
        # grain-membrane contacts: the wall stiffness, frictionless and undamped (as in YADE)
        values = {"kn": membrane.contact_kn, "kt": membrane.contact_ks, "restitution": 1.0}
        pairs = {key: _with_extra_type(matrix, n_types, value=values.get(key, 0.0)) for key, matrix in pairs.items()}
        per_type = {key: values + [values[-1]] for key, values in per_type.items()}
        n_types += 1
    platen_type = plan.wall_type
    platen_friction = contact["wall"].get("platen_friction")
    if platen_friction is not None:
        # the platens get their own type: the wall's contact law with their own friction
        platen_type = n_types + 1
        pairs = {key: _with_extra_type(matrix, n_types, copy_of=plan.wall_type,
                                       value=platen_friction if key in ("friction", "friction_prep") else None)
                 for key, matrix in pairs.items()}
        per_type = {key: values + [values[plan.wall_type - 1]] if values else values for key, values in per_type.items()}
        n_types += 1
    deck = render_template(
        "liggghts/in.triaxial.j2",
        name=spec_dict["name"], spec_hash=spec_hash, plan=plan, pairs=pairs, per_type=per_type, n_types=n_types,
        platen_type=platen_type,
        membrane=membrane_deck(membrane, plan, len(packing.diameter)) if membrane is not None else None,
        grains="grains" if membrane is not None else "all", law=contact["law"], model=model,
        model_args=model_args, rolling=rolling, rolling_args=" rolling_friction epsd2" if rolling else "",
        pi=math.pi, two_pi=2 * math.pi, clamp=_clamp,
        generation=spec_dict["sample"]["generation"]["method"],
        growth_chunks=growth_chunks, growth_chunk_steps=growth_chunk_steps, settle_run_steps=settle_run_steps,
        sample_every=SAMPLE_EVERY if plan.control_interval % SAMPLE_EVERY == 0 else 1,
        iso_tolerance=spec_dict["stages"]["isotropic"]["tolerance"],
        iso_max_unbalanced=spec_dict["stages"]["isotropic"]["max_unbalanced"],
        table_line=" ".join(f"${{{v}}}" for v in _TABLE_VARIABLES), table_title=" ".join(TABLE_COLUMNS),
    )
    files = {
        DECK: deck,
        "particles.data": data_file(packing, plan, spec_dict["particles"]["density"], membrane, n_types),
        "bot.stl": platen_stl("bot", plan.platen_half, 0.0),
        "top.stl": platen_stl("top", plan.platen_half, plan.column_height),
        "plan.json": json.dumps(plan.to_dict(), indent=2) + "\n",
    }
    if membrane is not None:
        files[MEMBRANE_JSON] = json.dumps(membrane.to_json()) + "\n"
    return files
