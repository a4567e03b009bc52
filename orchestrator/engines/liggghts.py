"""LIGGGHTS engine: render a spec into a deck and its data files (pure: spec in, texts out)."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from ..meshes import platen_stl
from ..plan import Plan
from ..templating import num, render_template
from .common import PreparedPacking

DECK = "in.triaxial"
#: Raw columns of the table the deck prints (fix print), in order.
TABLE_COLUMNS = ["step", "z_top", "z_bottom", "wall_radius", "force_top", "force_bottom", "force_radial",
                 "contact_ends", "force_sq_sum", "kinetic_energy"]
_TABLE_VARIABLES = ["tstep", "ztop", "zbot", "R", "ftop", "fbot", "frad", "tnc", "tfsq", "tke"]
#: Radius growth is split into this many runs so the neighbour lists follow the radii.
GROWTH_CHUNKS = 10
#: The lateral force is sampled every this many steps within a control interval.
SAMPLE_EVERY = 5


def _clamp(expr: str, cap: float) -> str:
    """Equal-style expression limiting ``expr`` to ±cap (no min/max in this LIGGGHTS)."""
    c = num(cap)
    return f"({expr})*(abs({expr})<={c})+{c}*(({expr})>{c})-{c}*(({expr})<-{c})"


def data_file(packing: PreparedPacking, plan: Plan, density: float) -> str:
    """A LIGGGHTS data file for atom_style granular: id type diameter density x y z."""
    lo_hi = plan.box
    head = [
        "LIGGGHTS data file written by ctt", "",
        f"{len(packing.diameter)} atoms", f"{plan.n_types} atom types", "",
        f"{num(lo_hi[0])} {num(lo_hi[1])} xlo xhi", f"{num(lo_hi[2])} {num(lo_hi[3])} ylo yhi",
        f"{num(lo_hi[4])} {num(lo_hi[5])} zlo zhi", "", "Atoms", "",
    ]
    rows = np.column_stack([np.arange(1, len(packing.diameter) + 1), packing.type_id,
                            packing.diameter * packing.scale, np.full(len(packing.diameter), density),
                            packing.xyz])
    body = [f"{int(r[0])} {int(r[1])} " + " ".join(repr(float(v)) for v in r[2:]) for r in rows]
    return "\n".join(head + body) + "\n"


def _model(law: str) -> tuple[str, str]:
    if law == "linear":
        return "hooke/stiffness", " absolute_damping on limitForce on"
    return "hertz", " limitForce on"


def render(spec_dict: dict[str, Any], plan: Plan, packing: PreparedPacking, spec_hash: str) -> dict[str, str]:
    """All input files of a LIGGGHTS run, as {file name: text}."""
    contact = spec_dict["contact"]
    model, model_args = _model(contact["law"])
    rolling = bool(contact.get("rolling_friction"))
    growth_chunks = max(1, min(GROWTH_CHUNKS, plan.growth_steps // plan.control_interval))
    deck = render_template(
        "liggghts/in.triaxial.j2",
        name=spec_dict["name"], spec_hash=spec_hash, plan=plan, law=contact["law"], model=model,
        model_args=model_args, rolling=rolling, rolling_args=" rolling_friction epsd2" if rolling else "",
        pi=math.pi, two_pi=2 * math.pi, clamp=_clamp,
        generation=spec_dict["sample"]["generation"]["method"],
        growth_chunks=growth_chunks, growth_chunk_steps=plan.growth_steps // growth_chunks,
        sample_every=SAMPLE_EVERY if plan.control_interval % SAMPLE_EVERY == 0 else 1,
        iso_tolerance=spec_dict["stages"]["isotropic"]["tolerance"],
        iso_max_unbalanced=spec_dict["stages"]["isotropic"]["max_unbalanced"],
        table_line=" ".join(f"${{{v}}}" for v in _TABLE_VARIABLES), table_title=" ".join(TABLE_COLUMNS),
    )
    return {
        DECK: deck,
        "particles.data": data_file(packing, plan, spec_dict["particles"]["density"]),
        "bot.stl": platen_stl("bot", plan.platen_half, 0.0),
        "top.stl": platen_stl("top", plan.platen_half, plan.column_height),
        "plan.json": json.dumps(plan.to_dict(), indent=2) + "\n",
    }
