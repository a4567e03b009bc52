"""What every engine shares: the prepared packing and the plan, made once from the spec."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from orchestrator.plan.packing import PackingError, place_random, read_packing_csv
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
    sizes = tuple((t.diameter, t.count, t.type_id) for t in plan.sizes)
    xyz, diameters, type_id = _placed(spec.seed, sizes, plan.initial_scale, plan.radius0, plan.column_height)
    return plan, PreparedPacking(xyz, diameters, type_id, plan.initial_scale)


@lru_cache(maxsize=8)
def _placed(seed: int, sizes: tuple[tuple[float, int, int], ...], scale: float, radius: float,
            column_height: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The random loose packing of these grains (deterministic; cached, because the members of a
    series and the checks of ctt validate place the same grains again). Arrays are read-only."""
    rng = np.random.default_rng(seed)
    diameters = np.concatenate([np.full(count, d) for d, count, _ in sizes])
    type_id = np.concatenate([np.full(count, t) for _, count, t in sizes])
    order = rng.permutation(len(diameters))
    diameters, type_id = diameters[order], type_id[order]
    xyz = place_random(diameters * scale / 2, radius, 0.0, column_height, rng)
    for array in (xyz, diameters, type_id):
        array.flags.writeable = False
    return xyz, diameters, type_id

