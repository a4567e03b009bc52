"""The observation vector: curve features and curve points of every measured test, in one layout.

For each measured test (one confining pressure and sample geometry, a :class:`Block`) the vector holds its curve
features (:mod:`.features`) and its q and εv at the measured strains inside the common strain
range (the curve rows; εa = 0 is left out). A simulated test is sampled at the same strains
(linear interpolation), so measured and simulated vectors line up row by row.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from orchestrator.analysis.measured import MeasuredData, require_sigma3
from orchestrator.diagnose.features import FEATURES, curve_features

MIN_CURVE_POINTS = 3


@dataclass(frozen=True)
class Curve:
    """One shear curve: εa (increasing), q and optionally εv; SI, compression positive."""

    eps_a: np.ndarray
    q: np.ndarray
    eps_v: Optional[np.ndarray] = None

    def on(self, grid: np.ndarray) -> "Curve":
        """The curve sampled at ``grid`` (edge values held outside its strain range)."""
        q = np.interp(grid, self.eps_a, self.q)
        eps_v = None if self.eps_v is None else np.interp(grid, self.eps_a, self.eps_v)
        return Curve(np.asarray(grid, dtype=float), q, eps_v)


def mean_curve(curves: Sequence[Curve], grid: Optional[np.ndarray] = None) -> Curve:
    """The point-wise mean of several curves at ``grid`` (default: the first curve's strains up to
    the shortest curve's end, so no curve is extrapolated)."""
    if grid is None:
        end = min(float(c.eps_a[-1]) for c in curves)
        grid = curves[0].eps_a[curves[0].eps_a <= end * (1 + 1e-9)]
    q = np.mean([np.interp(grid, c.eps_a, c.q) for c in curves], axis=0)
    with_v = [(c.eps_a, c.eps_v) for c in curves if c.eps_v is not None]
    v = np.mean([np.interp(grid, e, ev) for e, ev in with_v], axis=0) if len(with_v) == len(curves) else None
    return Curve(np.asarray(grid, dtype=float), q, v)


@dataclass(frozen=True)
class Block:
    """One measured test: its label, σ3, comparison strains, feature names and the sample height
    and diameter its file states (None: the base spec's)."""

    label: str
    sigma3: float
    grid: np.ndarray
    features: tuple[str, ...]
    has_eps_v: bool
    height: Optional[float] = None
    diameter: Optional[float] = None
    specimens: int = 1  # the measured curve is the mean of this many specimens' tests

    @property
    def title(self) -> str:
        """σ3 and the stated geometry, for report labels."""
        out = f"σ3 = {self.sigma3 / 1e3:.4g} kPa"
        if self.height is not None:
            out += f", H = {self.height * 1e3:.4g} mm"
        if self.diameter is not None:
            out += f", D = {self.diameter * 1e3:.4g} mm"
        if self.specimens > 1:
            out += f", mean of {self.specimens} specimens"
        return out

    @property
    def curve_mask(self) -> np.ndarray:
        return self.grid > 1e-12


@dataclass(frozen=True)
class Row:
    """One row of the observation vector."""

    block: int
    kind: str  # "feature", "q" or "eps_v"
    name: str  # feature name, or the strain of a curve point
    eps_a: float = float("nan")


@dataclass(frozen=True)
class Layout:
    """Which rows the observation vector has, block by block."""

    blocks: tuple[Block, ...]
    rows: tuple[Row, ...]

    @property
    def n(self) -> int:
        return len(self.rows)

    def mask(self, *, block: Optional[int] = None, kind: Optional[str] = None) -> np.ndarray:
        """Rows of one block and/or kind."""
        return np.array([(block is None or r.block == block) and (kind is None or r.kind == kind)
                         for r in self.rows], dtype=bool)

    def block_vector(self, index: int, curve: Curve) -> np.ndarray:
        """The rows of block ``index`` for a curve (sampled at the block's strains first)."""
        block = self.blocks[index]
        sampled = curve.on(block.grid)
        eps_v = sampled.eps_v if block.has_eps_v else None
        if block.has_eps_v and eps_v is None:
            raise ValueError(f"{block.label}: the measured test has eps_v, the model curve has none")
        feats = curve_features(sampled.eps_a, sampled.q, eps_v)
        parts = [np.array([feats[name] for name in block.features])]
        keep = block.curve_mask
        parts.append(sampled.q[keep])
        if eps_v is not None:
            parts.append(eps_v[keep])
        return np.concatenate(parts)

    def vector(self, curves: Sequence[Curve]) -> np.ndarray:
        """The whole observation vector, one curve per block."""
        return np.concatenate([self.block_vector(i, c) for i, c in enumerate(curves)])


def measured_curve(data: MeasuredData) -> Curve:
    return Curve(data.eps_a, data.q, data.eps_v)


def build_layout(measured: Sequence[MeasuredData], model_end: Optional[float] = None) -> Layout:
    """The layout for these measured tests; ``model_end`` caps the common strain range."""
    blocks, rows = [], []
    for b, data in enumerate(measured):
        end = data.eps_a[-1] if model_end is None else min(data.eps_a[-1], model_end * (1 + 1e-6))
        grid = data.eps_a[data.eps_a <= end]
        if int(np.sum(grid > 1e-12)) < MIN_CURVE_POINTS:
            from orchestrator.analysis.measured import MeasuredDataError

            raise MeasuredDataError(f"{data.path}: eps_a: fewer than {MIN_CURVE_POINTS} points inside the simulated "
                                    f"strain range (up to {100 * (model_end or 0):.3g} %); allowed: a test that "
                                    f"overlaps the model's shear stage")
        has_v = data.eps_v is not None
        feats = curve_features(grid, data.q[: len(grid)], None if data.eps_v is None else data.eps_v[: len(grid)])
        names = tuple(n for n in FEATURES if np.isfinite(feats[n]) and (has_v or not FEATURES[n].needs_eps_v))
        block = Block(data.label, require_sigma3(data), grid, names, has_v, data.height, data.diameter, data.specimens)
        blocks.append(block)
        rows += [Row(b, "feature", n) for n in names]
        points = grid[block.curve_mask]
        rows += [Row(b, "q", f"q@{100 * e:.3g}%", float(e)) for e in points]
        if has_v:
            rows += [Row(b, "eps_v", f"eps_v@{100 * e:.3g}%", float(e)) for e in points]
    return Layout(tuple(blocks), tuple(rows))
