"""The bonds of a cemented sample (spec ``contact.bond``), found once in Python from the packing.

Both engines get the same list: the pairs of grains whose centre distance is at most
(1 + contact_gap)(r1 + r2) in the packing file, each with its installed distance (the bond's rest
length, so that a bond carries no force when it is made). docs/method.md (bonded grains) gives
the model; the engines' adapters map it (LIGGGHTS: harmonic bonds, one bond type per bond;
YADE: CohFrictPhys on the pair's interaction).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from orchestrator.plan.packing import near_pairs

#: bonds.json in the run directory: the bonds as installed (both engines)
BONDS_JSON = "bonds.json"


@dataclass(frozen=True)
class BondSet:
    """Bonded pairs (0-based grain indices, i < j), their installed centre distances (m) and
    overlaps (m, r1 + r2 - distance: positive when the grains overlap), and the bond's constants."""

    pairs: np.ndarray
    distance: np.ndarray
    overlap: np.ndarray
    normal_stiffness: float
    normal_strength: float
    shear_strength: Optional[float]
    #: the bond's moments (N·m/rad; None: none)
    bending_stiffness: Optional[float] = None
    twisting_stiffness: Optional[float] = None

    @property
    def count(self) -> int:
        return len(self.pairs)

    def to_json(self) -> dict[str, Any]:
        return {"count": self.count, "normal_stiffness": self.normal_stiffness,
                "normal_strength": self.normal_strength, "shear_strength": self.shear_strength,
                "bending_stiffness": self.bending_stiffness, "twisting_stiffness": self.twisting_stiffness,
                "pairs": self.pairs.tolist(), "distance": self.distance.tolist(), "overlap": self.overlap.tolist()}


def touching_pairs(xyz: np.ndarray, diameter: np.ndarray, gap: float,
                   cell: Optional[tuple[float, float, float]] = None) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i < j) with centre distance <= (1 + gap)(r_i + r_j), and their distances; ``cell``:
    the sides of a periodic cell whose origin is (0, 0, 0) (minimum-image distances)."""
    radius = np.asarray(diameter, dtype=float) / 2
    pairs, distance = near_pairs(xyz, (1 + gap) * 2 * float(radius.max()), cell)
    keep = distance <= (1 + gap) * (radius[pairs[:, 0]] + radius[pairs[:, 1]])
    return pairs[keep], distance[keep]


def find_bonds(xyz: np.ndarray, diameter: np.ndarray, bond: Any,
               cell: Optional[tuple[float, float, float]] = None) -> BondSet:
    """The bonds the spec's ``contact.bond`` makes in this packing."""
    pairs, distance = touching_pairs(xyz, diameter, bond.contact_gap, cell)
    radius = np.asarray(diameter, dtype=float) / 2
    overlap = radius[pairs[:, 0]] + radius[pairs[:, 1]] - distance if len(pairs) else np.zeros(0)
    for array in (pairs, distance, overlap):
        array.flags.writeable = False
    def optional(value: Any) -> Optional[float]:
        return None if value is None else float(value)

    return BondSet(pairs, distance, overlap, float(bond.normal_stiffness), float(bond.normal_strength),
                   optional(bond.shear_strength), optional(bond.bending_stiffness), optional(bond.twisting_stiffness))
