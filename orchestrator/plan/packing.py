"""Grain sizes and loose packings: drawn in Python so both engines start from the same grains."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from orchestrator.core.errors import shown
from orchestrator.spec.model import DIAMETER_RANGE, Spec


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
    volume = spec.sample.volume()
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


def fcc_lattice(cells: int, diameter: float) -> tuple[np.ndarray, float]:
    """A face-centred cubic array of touching equal spheres filling a periodic cube of ``cells``
    unit cells per side (cube side a = d √2, 4 cells³ spheres), shifted by a/4 so that no centre
    lies on a face: (centres, the cell's side). The analytic check of docs/method.md."""
    a = diameter * math.sqrt(2)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    corners = np.array([(i, j, k) for i in range(cells) for j in range(cells) for k in range(cells)], dtype=float)
    centres = ((corners[:, None, :] + basis[None, :, :]).reshape(-1, 3) + 0.25) * a
    return centres, float(cells * a)


def place_random_periodic(radii: np.ndarray, sides: tuple[float, float, float], rng: np.random.Generator,
                          max_tries: int = 2000) -> np.ndarray:
    """Random sequential placement of non-overlapping spheres in a periodic cell [0, sides) (largest
    first): overlaps are tested with the nearest periodic image, over a cell grid that wraps."""
    order = np.argsort(-radii, kind="stable")
    side = np.asarray(sides, dtype=float)
    cells = np.maximum(1, np.floor(side / (2 * float(radii.max())))).astype(int)
    size = side / cells
    grid: dict[tuple[int, ...], list[int]] = {}
    xyz = np.empty((len(radii), 3))
    placed_r = np.empty(len(radii))
    for count, idx in enumerate(order):
        r = radii[idx]
        if 2 * r >= side.min():
            raise PackingError(f"a sphere of diameter {2 * r:.4g} m does not fit in the periodic cell")
        for _ in range(max_tries):
            p = side * rng.random(3)
            key = np.floor(p / size).astype(int) % cells
            neighbours = sorted({j for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
                                 for j in grid.get(tuple(int(v) for v in (key + (dx, dy, dz)) % cells), ())})
            if neighbours:
                delta = xyz[neighbours] - p
                delta -= side * np.round(delta / side)
                if (np.linalg.norm(delta, axis=1) - placed_r[neighbours] - r).min() < 0:
                    continue
            xyz[count], placed_r[count] = p, r
            grid.setdefault(tuple(int(v) for v in key), []).append(count)
            break
        else:
            raise PackingError(f"could not place sphere {count + 1} of {len(radii)} without overlap in the "
                               "periodic cell: lower the count, raise the porosity or lower the initial_scale")
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    return xyz[inverse]


#: the largest overlap of two grains of a packing file, as a fraction of the smaller diameter: the
#: recorded smoke packing (configs/packings/smoke_packing.csv) reaches 3.4 %; repeated grains 100 %
MAX_FILE_OVERLAP = 0.10
MAX_FILE_BYTES = 256 << 20
COLUMNS = ("x", "y", "z", "diameter")


def _numbers(path: Path, frame: pd.DataFrame) -> pd.DataFrame:
    """The four columns as finite floats; PackingError naming the first bad cell otherwise."""
    out = {}
    for name in COLUMNS:
        values = pd.to_numeric(frame[name], errors="coerce")
        bad = ~np.isfinite(values.to_numpy(dtype=float))
        if bad.any():
            row = int(np.argmax(bad))
            raise PackingError(f"{path}: line {row + 2}, column {name}: {shown(frame[name].iloc[row])} is not a "
                               "finite number; allowed: numbers in m")
        out[name] = values.astype(float)
    return pd.DataFrame(out)


def near_pairs(xyz: np.ndarray, reach: float, cell: tuple[float, float, float] | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """The pairs (i < j, sorted) of centres at most ``reach`` apart and their distances; ``cell``:
    the sides of a periodic cell from the origin (distances to the nearest image). The one pair
    search of the packing checks, the bonds (orchestrator.plan.bonds) and the overlap figures
    (orchestrator.analysis.overlap)."""
    from scipy.spatial import cKDTree

    xyz = np.asarray(xyz, dtype=float)
    tree = cKDTree(np.mod(xyz, cell), boxsize=cell) if cell is not None else cKDTree(xyz)
    pairs = tree.query_pairs(r=float(reach), output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=int), np.zeros(0)
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    delta = xyz[pairs[:, 1]] - xyz[pairs[:, 0]]
    if cell is not None:
        sides = np.asarray(cell, dtype=float)
        delta -= sides * np.round(delta / sides)
    return pairs, np.linalg.norm(delta, axis=1)


def check_overlaps(path: Path, frame: pd.DataFrame, periodic: tuple[float, float, float] | None = None) -> None:
    """PackingError if two grains overlap by more than MAX_FILE_OVERLAP of the smaller diameter
    (``periodic``: the cell's sides, the nearest images counting)."""
    xyz, d = frame[["x", "y", "z"]].to_numpy(), frame["diameter"].to_numpy()
    pairs, distance = near_pairs(xyz, float(d.max()), periodic)
    if len(pairs) == 0:
        return
    i, j = pairs[:, 0], pairs[:, 1]
    overlap = (d[i] + d[j]) / 2 - distance
    fraction = overlap / np.minimum(d[i], d[j])
    worst = int(np.argmax(fraction))
    if fraction[worst] > MAX_FILE_OVERLAP:
        a, b = sorted((int(i[worst]), int(j[worst])))
        raise PackingError(f"{path}: grains on lines {a + 2} and {b + 2} overlap by {100 * fraction[worst]:.3g} % of "
                           f"a diameter; allowed: at most {100 * MAX_FILE_OVERLAP:g} % (repeated or misplaced grains?)")


def read_packing_csv(path: Path, cyl_radius: float, height: float, cell_width: float | None = None) -> pd.DataFrame:
    """Read a packing CSV (x, y, z, diameter in m) and check it: numbers, sizes, grains inside
    the sample cylinder (or, with ``cell_width``, centres inside the periodic cell [0, width)² ×
    [0, height)), no grains overlapping by more than MAX_FILE_OVERLAP."""
    from orchestrator.spec.model import MAX_PARTICLES

    path = Path(path)
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise PackingError(f"{path}: {path.stat().st_size} bytes; allowed: at most {MAX_FILE_BYTES}")
        text = path.read_bytes().decode("utf-8-sig")
        frame = pd.read_csv(io.StringIO(text), dtype=str, skipinitialspace=True)
    except UnicodeDecodeError as exc:
        raise PackingError(f"{path}: not UTF-8 text (byte at offset {exc.start}); allowed: a CSV file "
                           "with columns x, y, z, diameter in m") from None
    except pd.errors.EmptyDataError:
        raise PackingError(f"{path}: empty; allowed: a header x, y, z, diameter and one row per grain") from None
    except (pd.errors.ParserError, csv.Error, ValueError) as exc:
        raise PackingError(f"{path}: not a CSV table ({shown(str(exc).splitlines()[0] if str(exc) else exc)})") from None
    except OSError as exc:
        raise PackingError(f"{path}: cannot be read ({exc.strerror})") from None
    frame.columns = [str(c).strip() for c in frame.columns]
    missing = set(COLUMNS) - set(frame.columns)
    if missing:
        raise PackingError(f"{path}: missing columns {sorted(missing)} (need x, y, z, diameter in m)")
    if len(frame) == 0:
        raise PackingError(f"{path}: no grains; allowed: one row per grain after the header")
    if len(frame) > MAX_PARTICLES:
        raise PackingError(f"{path}: {len(frame)} grains; allowed: at most {MAX_PARTICLES:,}")
    frame = _numbers(path, frame)
    d = frame["diameter"]
    small, large = d < DIAMETER_RANGE[0], d > DIAMETER_RANGE[1]
    if (small | large).any():
        row = int(np.argmax((small | large).to_numpy()))
        raise PackingError(f"{path}: line {row + 2}, column diameter: {d.iloc[row]:g} m; allowed: "
                           f"{DIAMETER_RANGE[0]:g} to {DIAMETER_RANGE[1]:g} m")
    r = d / 2
    if cell_width is not None:
        inside = [(frame[c] >= 0) & (frame[c] < side) for c, side in (("x", cell_width), ("y", cell_width),
                                                                       ("z", height))]
        if not (inside[0] & inside[1] & inside[2]).all():
            raise PackingError(f"{path}: grain centres lie outside the periodic cell "
                               f"([0, {cell_width:g}) × [0, {cell_width:g}) × [0, {height:g}) m)")
        check_overlaps(path, frame, (cell_width, cell_width, height))
        return frame
    rho = np.hypot(frame["x"], frame["y"])
    tol = 0.5 * r
    if ((rho + r > cyl_radius + tol) | (frame["z"] - r < -tol) | (frame["z"] + r > height + tol)).any():
        raise PackingError(f"{path}: grains lie outside the sample cylinder "
                           f"(radius {cyl_radius:g} m, height {height:g} m, base at z = 0)")
    check_overlaps(path, frame)
    return frame
