"""Error classes, split by phase as in ASE: before a run, during it, after it."""

from __future__ import annotations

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
