"""What every engine shares: the prepared packing and the plan, made once from the spec."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Optional

import numpy as np

from orchestrator.plan.bonds import BondSet, find_bonds
from orchestrator.plan.packing import PackingError, place_random, place_random_periodic, read_packing_csv
from orchestrator.plan.build import Plan, make_plan
from orchestrator.spec.model import Spec

MAX_TYPES = 16


@dataclass(frozen=True)
class PreparedPacking:
    """Initial sphere centres, full diameters, solver types, and the initial size scale."""

    xyz: np.ndarray
    diameter: np.ndarray
    type_id: np.ndarray
    scale: float
    #: the bonds between touching grains (spec contact.bond), None without
    bonds: Optional[BondSet] = None


def prepare(spec: Spec) -> tuple[Plan, PreparedPacking]:
    """The plan and the initial packing (deterministic for a given spec and seed)."""
    generation = spec.sample.generation
    if generation.method == "file":
        periodic = spec.boundary.type == "periodic"
        frame = read_packing_csv(generation.file, spec.sample.lateral_size / 2, spec.sample.height,  # type: ignore[arg-type]
                                 spec.sample.lateral_size if periodic else None)
        diameters = np.round(frame["diameter"].to_numpy(), 12)
        classes = sorted(set(diameters.tolist()))
        if len(classes) > MAX_TYPES:
            raise PackingError(f"{generation.file}: {len(classes)} distinct diameters; at most {MAX_TYPES} "
                               "size classes are supported")
        counts = [int((diameters == d).sum()) for d in classes]
        plan = make_plan(spec, list(zip(classes, counts)))
        type_id = np.searchsorted(np.array(classes), diameters) + 1
        xyz = frame[["x", "y", "z"]].to_numpy()
        bonds = None
        if spec.contact.bond is not None:
            cell = (spec.sample.lateral_size, spec.sample.lateral_size, spec.sample.height) if periodic else None
            bonds = find_bonds(xyz, diameters, spec.contact.bond, cell)
            if bonds.count == 0:
                raise PackingError(f"{generation.file}: no two grains touch within contact.bond.contact_gap = "
                                   f"{spec.contact.bond.contact_gap:g} (bonds need a consolidated packing)")
        return plan, PreparedPacking(xyz, diameters, type_id, 1.0, bonds)

    plan = make_plan(spec)
    sizes = tuple((t.diameter, t.count, t.type_id) for t in plan.sizes)
    cell = tuple(plan.box[1::2]) if spec.boundary.type == "periodic" else None
    xyz, diameters, type_id = _placed(spec.seed, sizes, plan.initial_scale, plan.radius0, plan.column_height, cell)
    return plan, PreparedPacking(xyz, diameters, type_id, plan.initial_scale)


@lru_cache(maxsize=8)
def _placed(seed: int, sizes: tuple[tuple[float, int, int], ...], scale: float, radius: float,
            column_height: float, cell: tuple[float, ...] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The random loose packing of these grains, in the cylinder or (``cell``: its sides) the
    periodic cell (deterministic; cached, because the members of a series and the checks of ctt
    validate place the same grains again). Arrays are read-only."""
    rng = np.random.default_rng(seed)
    diameters = np.concatenate([np.full(count, d) for d, count, _ in sizes])
    type_id = np.concatenate([np.full(count, t) for _, count, t in sizes])
    order = rng.permutation(len(diameters))
    diameters, type_id = diameters[order], type_id[order]
    if cell is not None:
        xyz = place_random_periodic(diameters * scale / 2, (cell[0], cell[1], cell[2]), rng)
    else:
        xyz = place_random(diameters * scale / 2, radius, 0.0, column_height, rng)
    for array in (xyz, diameters, type_id):
        array.flags.writeable = False
    return xyz, diameters, type_id

