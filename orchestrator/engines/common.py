"""What every engine shares: the prepared packing and the plan, made once from the spec."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..packing import PackingError, place_random, read_packing_csv
from ..plan import Plan, make_plan
from ..spec import Spec

MAX_TYPES = 16


@dataclass(frozen=True)
class PreparedPacking:
    """Initial sphere centres, full diameters, solver types, and the initial size scale."""

    xyz: np.ndarray
    diameter: np.ndarray
    type_id: np.ndarray
    scale: float


def prepare(spec: Spec) -> tuple[Plan, PreparedPacking]:
    """The plan and the initial packing (deterministic for a given spec and seed)."""
    generation = spec.sample.generation
    if generation.method == "file":
        frame = read_packing_csv(generation.file, spec.sample.diameter / 2, spec.sample.height)  # type: ignore[arg-type]
        diameters = np.round(frame["diameter"].to_numpy(), 12)
        classes = sorted(set(diameters.tolist()))
        if len(classes) > MAX_TYPES:
            raise PackingError(f"{generation.file}: {len(classes)} distinct diameters; at most {MAX_TYPES} "
                               "size classes are supported")
        counts = [int((diameters == d).sum()) for d in classes]
        plan = make_plan(spec, list(zip(classes, counts)))
        type_id = np.searchsorted(np.array(classes), diameters) + 1
        return plan, PreparedPacking(frame[["x", "y", "z"]].to_numpy(), diameters, type_id, 1.0)

    plan = make_plan(spec)
    rng = np.random.default_rng(spec.seed)
    diameters = np.concatenate([np.full(t.count, t.diameter) for t in plan.sizes])
    type_id = np.concatenate([np.full(t.count, t.type_id) for t in plan.sizes])
    order = rng.permutation(len(diameters))
    diameters, type_id = diameters[order], type_id[order]
    scale = plan.initial_scale
    radius = plan.radius0
    xyz = place_random(diameters * scale / 2, radius, 0.0, plan.column_height, rng)
    return plan, PreparedPacking(xyz, diameters, type_id, scale)

