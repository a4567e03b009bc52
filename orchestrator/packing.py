"""Grain sizes and loose packings: drawn in Python so both engines start from the same grains."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .spec import Spec


class PackingError(ValueError):
    """A packing cannot be made or read (too dense to place, grains outside the cylinder...)."""


@dataclass(frozen=True)
class Packing:
    """Sphere centres (m) and diameters (m), with the size-class index of each sphere."""

    xyz: np.ndarray
    diameter: np.ndarray
    size_class: np.ndarray

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame({"x": self.xyz[:, 0], "y": self.xyz[:, 1], "z": self.xyz[:, 2],
                             "diameter": self.diameter})

    @property
    def solid_volume(self) -> float:
        return float(np.sum(math.pi / 6 * self.diameter**3))


def particle_count(spec: Spec) -> int:
    """Number of grains: given, or from the target porosity n: N = (1 - n) V / mean volume."""
    p = spec.particles
    if p.count is not None:
        return p.count
    volume = math.pi / 4 * spec.sample.diameter**2 * spec.sample.height
    return max(1, round((1 - p.porosity) * volume / p.mean_volume()))  # type: ignore[operator]


def class_counts(number_fractions: list[float], total: int) -> list[int]:
    """Split ``total`` into integer counts by largest remainder (sums exactly to total)."""
    raw = [f * total for f in number_fractions]
    counts = [math.floor(r) for r in raw]
    order = sorted(range(len(raw)), key=lambda i: raw[i] - counts[i], reverse=True)
    for i in order[: total - sum(counts)]:
        counts[i] += 1
    return counts


def place_random(radii: np.ndarray, cyl_radius: float, z_low: float, z_high: float,
                 rng: np.random.Generator, max_tries: int = 2000) -> np.ndarray:
    """Random sequential placement of non-overlapping spheres inside a cylinder (largest first).

    Uses a uniform cell grid so each trial checks only neighbouring cells.
    """
    order = np.argsort(-radii, kind="stable")
    cell = 2 * float(radii.max())
    grid: dict[tuple[int, int, int], list[int]] = {}
    xyz = np.empty((len(radii), 3))
    placed_r = np.empty(len(radii))
    for count, idx in enumerate(order):
        r = radii[idx]
        room, height = cyl_radius - r, (z_high - r) - (z_low + r)
        if room <= 0 or height <= 0:
            raise PackingError(f"a sphere of diameter {2 * r:.4g} m does not fit in the cylinder")
        for _ in range(max_tries):
            rho, phi = room * math.sqrt(rng.random()), 2 * math.pi * rng.random()
            p = np.array([rho * math.cos(phi), rho * math.sin(phi), z_low + r + height * rng.random()])
            key = tuple(int(v) for v in np.floor(p / cell))
            neighbours = [j for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
                          for j in grid.get((key[0] + dx, key[1] + dy, key[2] + dz), ())]
            if neighbours:
                gap = np.linalg.norm(xyz[neighbours] - p, axis=1) - placed_r[neighbours] - r
                if gap.min() < 0:
                    continue
            xyz[count], placed_r[count] = p, r
            grid.setdefault(key, []).append(count)  # type: ignore[arg-type]
            break
        else:
            raise PackingError(f"could not place sphere {count + 1} of {len(radii)} without overlap: "
                               "lower the count, raise the porosity or the height")
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    return xyz[inverse]


def read_packing_csv(path: Path, cyl_radius: float, height: float) -> pd.DataFrame:
    """Read a packing CSV (x, y, z, diameter in m) and check it fits the sample cylinder."""
    frame = pd.read_csv(path)
    missing = {"x", "y", "z", "diameter"} - set(frame.columns)
    if missing:
        raise PackingError(f"{path}: missing columns {sorted(missing)} (need x, y, z, diameter in m)")
    if len(frame) == 0 or frame[["x", "y", "z", "diameter"]].isna().any().any():
        raise PackingError(f"{path}: empty packing or missing values")
    if (frame["diameter"] <= 0).any():
        raise PackingError(f"{path}: diameters must be > 0")
    r = frame["diameter"] / 2
    rho = np.hypot(frame["x"], frame["y"])
    tol = 0.5 * r
    if ((rho + r > cyl_radius + tol) | (frame["z"] - r < -tol) | (frame["z"] + r > height + tol)).any():
        raise PackingError(f"{path}: grains lie outside the sample cylinder "
                           f"(radius {cyl_radius:g} m, height {height:g} m, base at z = 0)")
    return frame[["x", "y", "z", "diameter"]].astype(float)
