"""LIGGGHTS engine: render a spec into a deck and its data files (pure: spec in, texts out).

The deck's numbers and names come from :func:`orchestrator.engines.liggghts.context.deck_context`;
the template only formats them."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from orchestrator.engines import contract
from orchestrator.engines.liggghts.context import INPUTS, PARK_FACTOR, deck_context
from orchestrator.engines.liggghts.bonds import bond_coeffs, bonds_section
from orchestrator.engines.liggghts.meshes import platen_stl
from orchestrator.plan.bonds import BONDS_JSON
from orchestrator.engines.liggghts.periodic import periodic_context
from orchestrator.plan.membrane import MEMBRANE_JSON, MembraneSetup
from orchestrator.plan.build import Plan
from orchestrator.core.templating import num, render_template
from orchestrator.plan.prepare import PreparedPacking

DECK = "in.triaxial"


def data_file(packing: PreparedPacking, plan: Plan, density: float, membrane: MembraneSetup | None = None,
              n_types: int | None = None) -> str:
    """A LIGGGHTS data file. atom_style granular: ``id type diameter density x y z``; with the
    membrane or bonds between grains, atom_style hybrid granular molecular: ``id type x y z
    diameter density molecule`` (molecule 0 grains; membrane: 1 free membrane spheres, 2 bottom
    row, 3 top row, its parked spheres (:func:`parked_membrane`) after the grains) and a Bonds
    section (the membrane's, or the grains', orchestrator.engines.liggghts.bonds)."""
    lo_hi = plan.box
    n = len(packing.diameter)
    n_types = n_types or plan.n_types + (membrane is not None)
    bonds = packing.bonds
    counts = [f"{n} atoms", f"{n_types} atom types"]
    if membrane is not None:
        counts = [f"{n + membrane.lattice.n_nodes} atoms", f"{len(membrane.lattice.bonds)} bonds",
                  f"{n_types} atom types", f"{len(membrane.bond_types)} bond types"]
    elif bonds is not None:
        counts = [f"{n} atoms", f"{bonds.count} bonds", f"{n_types} atom types", f"{bonds.count} bond types"]
    head = [
        "LIGGGHTS data file written by ctt", "", *counts, "",
        f"{num(lo_hi[0])} {num(lo_hi[1])} xlo xhi", f"{num(lo_hi[2])} {num(lo_hi[3])} ylo yhi",
        f"{num(lo_hi[4])} {num(lo_hi[5])} zlo zhi", "", "Atoms", "",
    ]
    ids = np.arange(1, n + 1)
    diameters = packing.diameter * packing.scale
    if membrane is None and bonds is None:
        rows = np.column_stack([ids, packing.type_id, diameters, np.full(n, density), packing.xyz])
        body = [f"{int(r[0])} {int(r[1])} " + " ".join(repr(float(v)) for v in r[2:]) for r in rows]
        return "\n".join(head + body) + "\n"
    body = [f"{i} {t} {x!r} {y!r} {z!r} {dia!r} {density!r} 0"
            for i, t, (x, y, z), dia in zip(ids.tolist(), packing.type_id.tolist(), packing.xyz.tolist(), diameters.tolist())]
    if membrane is None:
        assert bonds is not None
        return "\n".join(head + body + bonds_section(bonds)) + "\n"
    lat = membrane.lattice
    molecule = np.where(lat.bottom_row, 2, np.where(lat.top_row, 3, 1))
    for k, ((x, y, z), mol) in enumerate(zip(parked_membrane(membrane).tolist(), molecule.tolist())):
        body.append(f"{n + k + 1} {plan.n_types + 1} {x!r} {y!r} {z!r} {lat.diameter!r} {membrane.density!r} {mol}")
    bonds_lines = ["", "Bonds", ""] + [f"{k + 1} {t + 1} {n + i + 1} {n + j + 1}" for k, ((i, j), t) in
                                       enumerate(zip(lat.bonds.tolist(), membrane.bond_type_of.tolist()))]
    return "\n".join(head + body + bonds_lines) + "\n"


def parked_membrane(membrane: MembraneSetup) -> np.ndarray:
    """Membrane centres while the rigid wall holds the sample: the nominal lattice scaled radially
    by PARK_FACTOR, out of reach of the grains (and of the walls, which act on grains only)."""
    parked = np.array(membrane.lattice.positions)
    parked[:, :2] *= PARK_FACTOR
    return parked


def render(spec_dict: dict[str, Any], plan: Plan, packing: PreparedPacking, spec_hash: str,
           membrane: MembraneSetup | None = None) -> dict[str, str]:
    """All input files of a LIGGGHTS run, as {file name: text}."""
    if plan.boundary == "periodic":
        context = periodic_context(spec_dict, plan, len(packing.diameter), spec_hash, packing.bonds)
        return {
            DECK: render_template("liggghts/in.periodic.j2", **context),
            INPUTS["data"]: data_file(packing, plan, spec_dict["particles"]["density"], None, context["n_types"]),
            contract.PLAN_JSON: json.dumps(plan.to_dict(), indent=2) + "\n",
            **bond_files(packing),
        }
    context = deck_context(spec_dict, plan, len(packing.diameter), spec_hash, membrane, packing.bonds)
    deck = render_template("liggghts/in.triaxial.j2", **context)
    files = {
        DECK: deck,
        INPUTS["data"]: data_file(packing, plan, spec_dict["particles"]["density"], membrane, context["n_types"]),
        INPUTS["bottom_mesh"]: platen_stl("bot", plan.platen_half, 0.0),
        INPUTS["top_mesh"]: platen_stl("top", plan.platen_half, plan.column_height),
        contract.PLAN_JSON: json.dumps(plan.to_dict(), indent=2) + "\n",
    }
    if membrane is not None:
        files[MEMBRANE_JSON] = json.dumps(membrane.to_json()) + "\n"
    files.update(bond_files(packing))
    return files


def bond_files(packing: PreparedPacking) -> dict[str, str]:
    """bond_coeffs.in and bonds.json of a bonded sample (none without bonds)."""
    if packing.bonds is None:
        return {}
    return {INPUTS["bond_coeffs"]: bond_coeffs(packing.bonds), BONDS_JSON: json.dumps(packing.bonds.to_json()) + "\n"}
