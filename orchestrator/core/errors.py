"""Error classes, split by phase as in ASE: before a run, during it, after it."""

from __future__ import annotations

import re
import reprlib
from pathlib import Path


class CttError(Exception):
    """Base of all ctt errors; the CLI prints them as one line."""

    exit_code = 1


class SpecError(CttError):
    """A spec file is malformed: raised before anything is created or started."""

    exit_code = 2

    def __init__(self, lines: list[str]):
        self.lines = lines
        super().__init__("\n".join(lines))


class SolverNotFound(CttError):
    """The solver binary is not on PATH (or where CTT_LIGGGHTS / CTT_YADE point)."""

    exit_code = 3


class SolverFailed(CttError):
    """The solver ran and failed: non-zero exit, an ERROR line, a timeout or missing outputs."""

    exit_code = 4

    def __init__(self, message: str, run_dir: Path):
        self.run_dir = run_dir
        super().__init__(f"{message} (run directory kept: {run_dir})")


class ParseError(CttError):
    """A solver output file could not be read."""

    exit_code = 5


class WriteFailed(CttError):
    """ctt could not write a file of a run (a full disk, a read-only place): the run is failed."""

    exit_code = 7


_SHOWN = reprlib.Repr()
_SHOWN.maxstring, _SHOWN.maxother, _SHOWN.maxlong = 80, 80, 40
_SHOWN.maxlist = _SHOWN.maxtuple = _SHOWN.maxdict = _SHOWN.maxset = 6
_SHOWN.maxlevel = 3
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")


def shown(value: object) -> str:
    """A value as an error message may print it: a bounded repr (long strings, lists, deep or
    self-referencing data and huge numbers are cut with '...'), control characters escaped."""
    try:
        text = _SHOWN.repr(value)
    except Exception:  # a value whose repr fails must not turn an error line into a traceback
        text = f"<{type(value).__name__}>"
    return printable(text)


def printable(text: str, limit: int = 2000) -> str:
    """``text`` safe for a terminal: control characters (escape sequences, carriage returns,
    NULs) shown as \\xNN, and at most ``limit`` characters."""
    text = _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", str(text))
    return text if len(text) <= limit else text[: limit - 3] + "..."
