"""How far the grains overlap in a snapshot: the largest and the mean overlap of touching grain
pairs as a fraction of the pair's mean diameter (both engines' state dumps: generated.dump at the
end of generation, isotropic.dump at σ3).

A generation that packs the grains beyond what their container admits leaves them pushed into
one another (issue 19: seed 000 as given); contacts under σ3 overlap by σ3 d / k, well under a
per cent. ``OVERLAP_WARNING`` is the overlap beyond which ctt warns about a run's generation: the
largest overlap at σ3 that the spec checks allow (orchestrator.plan.plausibility).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from orchestrator.plan.packing import near_pairs

#: the largest overlap after generation (fraction of the mean pair diameter) before ctt warns
OVERLAP_WARNING = 0.05
#: the largest boundary stress at the isotropic stage's first row, over σ3, before ctt warns: what
#: matters for stiff grains, whose overlaps stay small while their forces are huge (seed 000 as
#: given: overlaps up to 1.1 % of d, 36 σ3 on the wall)
STRESS_WARNING = 10.0


def overlap_stats(xyz: np.ndarray, radius: np.ndarray, cell: Optional[tuple[float, float, float]] = None
                  ) -> dict[str, float]:
    """``max_overlap`` and ``mean_overlap`` (over touching pairs) as fractions of the pair's mean
    diameter, and ``touching_pairs``; ``cell``: the sides of a periodic cell from the origin."""
    radius = np.asarray(radius, dtype=float)
    none = {"max_overlap": 0.0, "mean_overlap": 0.0, "touching_pairs": 0}
    if len(radius) < 2:
        return none
    pairs, distance = near_pairs(xyz, 2 * float(radius.max()), cell)
    sum_r = radius[pairs[:, 0]] + radius[pairs[:, 1]]
    overlap = (sum_r - distance) / sum_r
    touching = overlap[overlap > 0]
    if len(touching) == 0:
        return none
    return {"max_overlap": float(touching.max()), "mean_overlap": float(touching.mean()),
            "touching_pairs": int(len(touching))}
