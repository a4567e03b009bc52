"""Measured (laboratory) triaxial data from a CSV file, converted to SI and compression positive.

Format
------
A comma-separated text file. Lines that start with ``#`` are comments (put the sample's
description there) and blank lines are skipped. The first other line is the header: one name
per column, each followed by its unit in square brackets. The rest are data rows, one
number per column.

=========  ========  ======================  ==============================
column     needed    units allowed           meaning
=========  ========  ======================  ==============================
``eps_a``  required  ``-`` or ``%``          axial strain, strictly increasing
``q``      required  ``Pa``, ``kPa``, ``MPa``  deviator stress σ1 − σ3
``eps_v``  optional  ``-`` or ``%``          volumetric strain, contraction > 0
``sigma3`` optional  ``Pa``, ``kPa``, ``MPa``  cell (radial) pressure σ3
=========  ========  ======================  ==============================

Names are case-insensitive; each column may appear once; any other column is an error (so a
misspelt ``eps_v`` is not silently dropped). Example::

    # dense sand, drained, sigma3 = 100 kPa
    eps_a [%], q [kPa], eps_v [%], sigma3 [kPa]
    0.0, 0.0, 0.0, 100
    0.5, 62.1, 0.12, 100
    1.0, 95.3, 0.15, 100

Sign convention as everywhere in ctt: compression positive, so εa grows during the test and
a contracting sample has εv > 0 (a dilating one εv < 0). Strains are measured from the start
of shear, as in a run's ``results.csv``. Stresses are converted to Pa and strains to
fractions (``%`` / 100).

Every problem raises :class:`MeasuredDataError` with one line naming the file, the line or
column, and what is allowed.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from .errors import SpecError

STRESS_UNITS = {"Pa": 1.0, "kPa": 1.0e3, "MPa": 1.0e6}
STRAIN_UNITS = {"-": 1.0, "%": 1.0e-2}
COLUMNS = {"eps_a": STRAIN_UNITS, "q": STRESS_UNITS, "eps_v": STRAIN_UNITS, "sigma3": STRESS_UNITS}
REQUIRED = ("eps_a", "q")
MIN_ROWS = 2

_HEADER = re.compile(r"^\s*([^\[\]]*?)\s*\[\s*([^\[\]]*?)\s*\]\s*$")


class MeasuredDataError(SpecError):
    """A measured-data CSV file is malformed (one line: file, where, what is allowed)."""

    def __init__(self, line: str):
        super().__init__([line])


@dataclass(frozen=True)
class MeasuredData:
    """One measured test in SI units (Pa, strain as a fraction), compression positive."""

    path: Path
    eps_a: np.ndarray
    q: np.ndarray
    eps_v: Optional[np.ndarray] = None
    sigma3: Optional[np.ndarray] = None
    units: dict[str, str] = field(default_factory=dict)  # the units as written in the file

    @property
    def label(self) -> str:
        return self.path.stem

    @property
    def peak_index(self) -> int:
        return int(np.argmax(self.q))

    @property
    def peak_q(self) -> float:
        return float(self.q[self.peak_index])

    @property
    def eps_a_at_peak(self) -> float:
        return float(self.eps_a[self.peak_index])


def _allowed_units(units: dict[str, float]) -> str:
    return ", ".join(f"[{u}]" for u in units)


def _parse_header(path: Path, lineno: int, cells: list[str]) -> list[tuple[str, str]]:
    columns: list[tuple[str, str]] = []
    for number, cell in enumerate(cells, start=1):
        match = _HEADER.match(cell)
        if not match:
            name = cell.strip()
            known = name.lower() in COLUMNS
            hint = ("allowed: " + " or ".join(f"'{name} [{u}]'" for u in COLUMNS[name.lower()]) if known
                    else "allowed: a name with its unit in brackets, e.g. 'q [kPa]'")
            raise MeasuredDataError(f"{path}: line {lineno}, column {number} {cell.strip()!r}: "
                                    f"no unit in [brackets]; {hint}")
        name, unit = match.group(1).lower(), match.group(2)
        if name not in COLUMNS:
            raise MeasuredDataError(f"{path}: line {lineno}, column {number} {cell.strip()!r}: unknown column; "
                                    f"allowed columns: {', '.join(COLUMNS)}")
        if unit not in COLUMNS[name]:
            raise MeasuredDataError(f"{path}: column {name}: unit [{unit}] is not known; "
                                    f"allowed: {_allowed_units(COLUMNS[name])}")
        if name in (c for c, _ in columns):
            raise MeasuredDataError(f"{path}: column {name}: appears twice; allowed: each column once")
        columns.append((name, unit))
    missing = [name for name in REQUIRED if name not in (c for c, _ in columns)]
    if missing:
        raise MeasuredDataError(f"{path}: column {missing[0]}: required column is missing; "
                                f"required: eps_a [-|%] and q [Pa|kPa|MPa]; optional: eps_v, sigma3")
    return columns


def read_measured(path: str | Path) -> MeasuredData:
    """Read and check one measured-data CSV file (see the module docstring for the format)."""
    path = Path(path)
    if not path.is_file():
        raise MeasuredDataError(f"{path}: (file): no such file; allowed: a CSV file of measured data")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise MeasuredDataError(f"{path}: (file): cannot be read as UTF-8 text ({exc.__class__.__name__})") from None
    rows = [(lineno, cells) for lineno, cells in enumerate(csv.reader(text.splitlines()), start=1)
            if cells and any(c.strip() for c in cells) and not cells[0].lstrip().startswith("#")]
    if not rows:
        raise MeasuredDataError(f"{path}: (file): no header line; allowed: a header such as 'eps_a [%], q [kPa]'")
    header_line, header = rows[0]
    columns = _parse_header(path, header_line, header)
    data: dict[str, list[float]] = {name: [] for name, _ in columns}
    for lineno, cells in rows[1:]:
        if len(cells) != len(columns):
            raise MeasuredDataError(f"{path}: line {lineno}: {len(cells)} values; allowed: {len(columns)} "
                                    f"(one per header column)")
        for (name, unit), cell in zip(columns, cells):
            try:
                value = float(cell)
            except ValueError:
                value = float("nan")
            if not math.isfinite(value):
                raise MeasuredDataError(f"{path}: line {lineno}, column {name}: {cell.strip()!r} is not a number; "
                                        f"allowed: a finite number in [{unit}]")
            data[name].append(value * COLUMNS[name][unit])
    if len(data["eps_a"]) < MIN_ROWS:
        raise MeasuredDataError(f"{path}: (file): {len(data['eps_a'])} data row(s); allowed: at least {MIN_ROWS}")
    eps_a = np.asarray(data["eps_a"])
    steps = np.diff(eps_a)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        lineno, cells = rows[1 + i]
        shown = cells[[name for name, _ in columns].index("eps_a")].strip()
        raise MeasuredDataError(f"{path}: line {lineno}, column eps_a: {shown} does not increase; "
                                f"allowed: strictly increasing axial strain (compression positive)")
    units = {name: unit for name, unit in columns}
    optional = {name: (np.asarray(data[name]) if name in data else None) for name in ("eps_v", "sigma3")}
    return MeasuredData(path=path, eps_a=eps_a, q=np.asarray(data["q"]), units=units, **optional)
