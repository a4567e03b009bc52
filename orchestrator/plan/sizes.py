"""The grains of one test: size classes, their solver atom types, counts and masses.

Each size class of the distribution (or of a packing read from a file) is one atom type; the
walls get the type after the last class. Masses are those of spheres, m = ρ π d³ / 6. The
number-mean diameter d_mean and the mass m_mean of a grain of that diameter set the inertia
number (:mod:`.timing`) and the reference modulus of the packing (:mod:`.control`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from orchestrator.plan.packing import class_counts, particle_count
from orchestrator.spec.model import Spec


@dataclass(frozen=True)
class SizeType:
    """One size class mapped to one solver atom type."""

    type_id: int
    diameter: float
    mass: float
    count: int


@dataclass(frozen=True)
class Grains:
    """The size classes as atom types and the sizes and masses derived from them."""

    sizes: list[SizeType]
    n: int  # number of grains
    d_mean: float  # number-mean diameter
    d_min: float
    d_max: float
    m_mean: float  # mass of a grain of diameter d_mean

    @property
    def wall_type(self) -> int:
        """The walls' atom type: the one after the last size class."""
        return len(self.sizes) + 1

    @property
    def masses(self) -> list[float]:
        return [t.mass for t in self.sizes]

    @property
    def m_min(self) -> float:
        return min(self.masses)

    @property
    def solid_volume(self) -> float:
        """The grains' total volume Σ π d³ / 6."""
        return sum(math.pi / 6 * t.diameter**3 * t.count for t in self.sizes)


def size_classes(spec: Spec) -> list[tuple[float, int]]:
    """(diameter, count) of each size class drawn from the spec's distribution."""
    n = particle_count(spec)
    counts = class_counts(spec.particles.number_fractions(), n)
    return [(row.diameter, k) for row, k in zip(spec.particles.psd, counts)]


def grains(spec: Spec, classes: list[tuple[float, int]] | None = None) -> Grains:
    """The grains of the spec's distribution, or of ``classes`` (diameter, count) when given."""
    density = spec.particles.density
    classes = classes if classes is not None else size_classes(spec)
    sizes = [SizeType(i + 1, d, density * math.pi / 6 * d**3, k) for i, (d, k) in enumerate(classes)]
    n = sum(k for _, k in classes)
    d_mean = sum(t.diameter * t.count for t in sizes) / n
    return Grains(sizes, n, d_mean, min(t.diameter for t in sizes), max(t.diameter for t in sizes),
                  density * math.pi / 6 * d_mean**3)
