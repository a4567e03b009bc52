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
``q_err``  optional  ``Pa``, ``kPa``, ``MPa``  one-sigma uncertainty of q (≥ 0)
``eps_v_err`` optional ``-`` or ``%``        one-sigma uncertainty of εv (≥ 0)
=========  ========  ======================  ==============================

The confining pressure may instead be stated once in a comment line, with its unit:
``# sigma3 = 100 kPa`` (also ``σ3: 0.1 MPa``; ``Pa``, ``kPa`` or ``MPa`` required). With both a
column and a comment, they must agree within 5 %. :attr:`MeasuredData.confining_pressure`
gives the value (column mean, else the comment) and :func:`require_sigma3` a one-line error
when there is none (``ctt diagnose`` needs it).

The sample's height and diameter may be stated the same way, each in a comment line with its
unit: ``# height = 12 mm`` and ``# diameter = 0.012 m`` (also ``sample height: 1.2 cm``;
``m``, ``cm`` or ``mm`` required; a positive value). A grain size (``# grain diameter = 2 mm``)
is not the sample's: only ``height``/``diameter`` at the start of a comment, after a comma or
semicolon, or after ``sample`` count. :attr:`MeasuredData.height` and
:attr:`MeasuredData.diameter` give the values in m, None when the file states none (then
``ctt diagnose`` simulates the base spec's geometry).

A curve that is the mean of several specimens' tests (replicates: the same material, σ3 and
geometry, prepared anew) states how many in a comment line: ``# specimens = 4`` (a whole number
≥ 1; default 1). ``ctt diagnose`` then expects the measured curve to scatter by packing as a
mean of that many specimens (its variance divided by the count), and the stated ``q_err`` /
``eps_v_err`` should hold only the measurement's own uncertainty.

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

from orchestrator.core.errors import SpecError, shown

STRESS_UNITS = {"Pa": 1.0, "kPa": 1.0e3, "MPa": 1.0e6}
STRAIN_UNITS = {"-": 1.0, "%": 1.0e-2}
LENGTH_UNITS = {"m": 1.0, "cm": 1.0e-2, "mm": 1.0e-3}
COLUMNS = {"eps_a": STRAIN_UNITS, "q": STRESS_UNITS, "eps_v": STRAIN_UNITS, "sigma3": STRESS_UNITS,
           "q_err": STRESS_UNITS, "eps_v_err": STRAIN_UNITS}
REQUIRED = ("eps_a", "q")
OPTIONAL = ("eps_v", "sigma3", "q_err", "eps_v_err")
UNCERTAINTIES = {"q_err": "q", "eps_v_err": "eps_v"}
MIN_ROWS = 2
SIGMA3_AGREEMENT = 0.05  # a sigma3 comment and a sigma3 column must agree within this fraction

_SIGMA3_COMMENT = re.compile(r"(?:sigma_?3|σ3|σ_3)\s*[=:]\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*"
                             r"(\[?\s*([A-Za-z]+)\s*\]?)?", re.IGNORECASE)

_NUMBER = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
_LENGTH_COMMENT = {
    name: re.compile(r"(?:^|[#,;(]|\bsample[ _])\s*" + name + r"\s*[=:]\s*" + _NUMBER
                     + r"\s*(\[?\s*([A-Za-z]+)\s*\]?)?", re.IGNORECASE)
    for name in ("height", "diameter")}

_SPECIMENS_COMMENT = re.compile(r"(?:^|[,;(])\s*(?:specimens|replicates)\s*[=:]\s*([^\s,;)]+)", re.IGNORECASE)
MAX_SPECIMENS = 1000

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
    q_err: Optional[np.ndarray] = None  # one-sigma uncertainty of q (Pa), from a q_err column
    eps_v_err: Optional[np.ndarray] = None  # one-sigma uncertainty of εv, from an eps_v_err column
    sigma3_comment: Optional[float] = None  # σ3 (Pa) stated in a '# sigma3 = 100 kPa' comment
    height: Optional[float] = None  # sample height (m) stated in a '# height = 12 mm' comment
    diameter: Optional[float] = None  # sample diameter (m) stated in a '# diameter = 12 mm' comment
    specimens: int = 1  # how many specimens' tests the curve is the mean of ('# specimens = 4')

    @property
    def confining_pressure(self) -> Optional[float]:
        """σ3 in Pa: the mean of the sigma3 column, else the comment's value, else None."""
        if self.sigma3 is not None:
            return float(np.mean(self.sigma3))
        return self.sigma3_comment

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
                                f"required: eps_a [-|%] and q [Pa|kPa|MPa]; optional: eps_v, sigma3, q_err, eps_v_err")
    return columns


def _comment_value(path: Path, text: str, pattern: re.Pattern, name: str, units: dict[str, float],
                   example: str, positive: str) -> Optional[float]:
    """The first comment line's value of a quantity (SI), its unit required: '# name = value unit'."""
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.lstrip().startswith("#"):
            continue
        match = pattern.search(line.lstrip()[1:])
        if not match:
            continue
        unit = match.group(3)
        if unit not in units:
            shown = f"[{unit}]" if unit else "no unit"
            raise MeasuredDataError(f"{path}: line {lineno}: {name} comment {match.group(0).strip(' ,;(')!r} has "
                                    f"{shown}; allowed: a value with its unit, e.g. '# {example}' "
                                    f"({', '.join(units)})")
        value = float(match.group(1)) * units[unit]
        if not value > 0:
            raise MeasuredDataError(f"{path}: line {lineno}: {name} = {match.group(1)} {unit}; allowed: {positive}")
        return value
    return None


def _comment_sigma3(path: Path, text: str) -> Optional[float]:
    """σ3 (Pa) from the first comment line that states it, with its unit (required)."""
    return _comment_value(path, text, _SIGMA3_COMMENT, "sigma3", STRESS_UNITS, "sigma3 = 100 kPa",
                          "a positive confining pressure")


def _comment_length(path: Path, text: str, name: str) -> Optional[float]:
    """The sample's height or diameter (m) from the first comment line that states it, with its
    unit (required)."""
    return _comment_value(path, text, _LENGTH_COMMENT[name], name, LENGTH_UNITS, f"{name} = 12 mm",
                          f"a positive sample {name}")


def _comment_specimens(path: Path, text: str) -> int:
    """The number of specimens the curve is the mean of, from a '# specimens = 4' comment (1 without)."""
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.lstrip().startswith("#"):
            continue
        match = _SPECIMENS_COMMENT.search(line.lstrip()[1:])
        if match is None:
            continue
        raw = match.group(1)
        if not raw.isdigit() or not 1 <= int(raw) <= MAX_SPECIMENS:
            raise MeasuredDataError(f"{path}: line {lineno}: specimens = {raw!r}; allowed: a whole number of "
                                    f"specimens from 1 to {MAX_SPECIMENS}, e.g. '# specimens = 4'")
        return int(raw)
    return 1


def require_sigma3(data: MeasuredData) -> float:
    """The confining pressure of a measured test (Pa); a one-line error when the file has none."""
    value = data.confining_pressure
    if value is None or not value > 0:
        raise MeasuredDataError(f"{data.path}: sigma3: no confining pressure; allowed: a 'sigma3 [kPa]' column "
                                f"or a comment line such as '# sigma3 = 100 kPa'")
    return value


MAX_BYTES = 32 << 20
MAX_LINE = 10_000
#: what each column may hold once in SI (Pa, strain as a fraction); outside, a value is a typo or a
#: wrong unit, never a triaxial test: stresses up to 10 GPa, strains within +-100 %
VALUE_RANGES = {
    "eps_a": (0.0, 1.0, "an axial strain from 0 to 100 % (compression positive, from the start of shear)"),
    "q": (-1e10, 1e10, "a deviator stress within +-10 GPa"),
    "eps_v": (-1.0, 1.0, "a volumetric strain within +-100 %"),
    "sigma3": (1e-300, 1e10, "a confining pressure > 0 and at most 10 GPa"),
    "q_err": (-1e10, 1e10, "an uncertainty from 0 to 10 GPa"),  # below 0: 'negative uncertainty' below
    "eps_v_err": (-1.0, 1.0, "an uncertainty from 0 to 100 %"),
}


def read_measured(path: str | Path) -> MeasuredData:
    """Read and check one measured-data CSV file (see the module docstring for the format)."""
    path = Path(path)
    if not path.is_file():
        raise MeasuredDataError(f"{path}: (file): no such file; allowed: a CSV file of measured data")
    try:
        if path.stat().st_size > MAX_BYTES:
            raise MeasuredDataError(f"{path}: (file): {path.stat().st_size} bytes; allowed: at most {MAX_BYTES}")
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise MeasuredDataError(f"{path}: (file): cannot be read as UTF-8 text ({exc.__class__.__name__})") from None
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        if len(line) > MAX_LINE:
            raise MeasuredDataError(f"{path}: line {lineno}: {len(line)} characters; allowed: at most {MAX_LINE}")
        try:
            cells = next(csv.reader([line]), [])
        except csv.Error as exc:
            raise MeasuredDataError(f"{path}: line {lineno}: not CSV ({exc}); allowed: comma-separated values") from None
        if cells and any(c.strip() for c in cells) and not cells[0].lstrip().startswith("#"):
            rows.append((lineno, cells))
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
                raise MeasuredDataError(f"{path}: line {lineno}, column {name}: {shown(cell.strip())} is not a number; "
                                        f"allowed: a finite number in [{unit}]")
            value *= COLUMNS[name][unit]
            low, high, what = VALUE_RANGES[name]
            if not (math.isfinite(value) and low <= value <= high):
                raise MeasuredDataError(f"{path}: line {lineno}, column {name}: {shown(cell.strip())} [{unit}]; "
                                        f"allowed: {what}")
            data[name].append(value)
    if len(data["eps_a"]) < MIN_ROWS:
        raise MeasuredDataError(f"{path}: (file): {len(data['eps_a'])} data row(s); allowed: at least {MIN_ROWS}")
    eps_a = np.asarray(data["eps_a"])
    steps = np.diff(eps_a)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        lineno, cells = rows[1 + i]
        cell = shown(cells[[name for name, _ in columns].index("eps_a")].strip())
        raise MeasuredDataError(f"{path}: line {lineno}, column eps_a: {cell} does not increase; "
                                f"allowed: strictly increasing axial strain (compression positive)")
    units = {name: unit for name, unit in columns}
    optional = {name: (np.asarray(data[name]) if name in data else None) for name in OPTIONAL}
    for name, of in UNCERTAINTIES.items():
        values = optional[name]
        if values is None:
            continue
        if of not in data:
            raise MeasuredDataError(f"{path}: column {name}: uncertainty without its column {of}; "
                                    f"allowed: {name} only together with {of}")
        if np.any(values < 0):
            i = int(np.argmax(values < 0))
            raise MeasuredDataError(f"{path}: line {rows[1 + i][0]}, column {name}: negative uncertainty; "
                                    f"allowed: a one-sigma uncertainty >= 0 in [{units[name]}]")
    comment = _comment_sigma3(path, text)
    if comment is not None and optional["sigma3"] is not None:
        column = float(np.mean(optional["sigma3"]))
        if abs(column - comment) > SIGMA3_AGREEMENT * comment:
            raise MeasuredDataError(f"{path}: column sigma3: mean {column / 1e3:.4g} kPa disagrees with the comment's "
                                    f"sigma3 = {comment / 1e3:.4g} kPa; allowed: values within "
                                    f"{100 * SIGMA3_AGREEMENT:g} % of each other")
    return MeasuredData(path=path, eps_a=eps_a, q=np.asarray(data["q"]), units=units, sigma3_comment=comment,
                        height=_comment_length(path, text, "height"),
                        diameter=_comment_length(path, text, "diameter"),
                        specimens=_comment_specimens(path, text), **optional)
