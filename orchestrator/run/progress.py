"""Live progress of a running solver, read from the files it is writing (never raises).

The files, columns and marker lines are the output contract's (orchestrator.engines.contract),
the same for every engine. The stage comes from the ``CTT_STAGE <name>`` lines on the solver's
stdout (generation, isotropic, membrane, shear); in shear, the axial strain comes from the last
complete numeric row of ``table_shear.txt`` and h0 from the ``CTT_STAGE shear h0 ...`` line. A file may be missing,
empty, cut in the middle of a line, or hold a header or the solver's own comment lines for a
while (LIGGGHTS writes ``# Fix print output for fix ...``): every such state is only "no news".
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from orchestrator.engines import contract

TABLE_COLUMNS = len(contract.RAW_COLUMNS)  # the columns of the raw tables every engine writes
PERIODIC_COLUMNS = len(contract.PERIODIC_RAW_COLUMNS)  # ... and of a periodic cell's
#: where the sample height is in a raw row, by its number of columns: z_top - z_bottom, or lz
HEIGHT = {TABLE_COLUMNS: lambda row: row[1] - row[2],
          PERIODIC_COLUMNS: lambda row: row[contract.PERIODIC_RAW_COLUMNS.index("lz")]}
TABLES = {"isotropic": contract.TABLE_ISOTROPIC, "shear": contract.TABLE_SHEAR}
#: the start of a stage line, as bytes
_STAGE = contract.STAGE.encode() + b" "
TAIL_BYTES = 8192


@dataclass(frozen=True)
class Progress:
    """What a running test has reached: its stage, the last table step, εa in shear."""

    stage: str = "starting"
    step: Optional[int] = None
    eps_a: Optional[float] = None


def last_numeric_row(path: Path, columns: int) -> Optional[list[float]]:
    """The last complete line of ``path`` made of ``columns`` finite numbers (None: none yet)."""
    try:
        with open(path, "rb") as handle:
            handle.seek(0, os.SEEK_END)
            size = handle.tell()
            handle.seek(max(0, size - TAIL_BYTES))
            data = handle.read()
    except OSError:
        return None
    lines = data.split(b"\n")
    complete = lines[:-1]  # the part after the last newline may still be being written
    if size > TAIL_BYTES and complete:
        complete = complete[1:]  # the first line read may be cut at its start
    for raw in reversed(complete):
        parts = raw.split()
        if len(parts) != columns:
            continue
        try:
            values = [float(p) for p in parts]
        except ValueError:
            continue
        if all(math.isfinite(v) for v in values):
            return values
    return None


class ProgressReader:
    """Follows one run directory: reads only what was added to stdout since the last call."""

    def __init__(self, run_path: Path):
        self.path = Path(run_path)
        self._offset = 0
        self._partial = b""
        self.stage = "starting"
        self.h0: Optional[float] = None

    def _scan_stdout(self) -> None:
        try:
            with open(self.path / contract.STDOUT, "rb") as handle:
                handle.seek(0, os.SEEK_END)
                if handle.tell() < self._offset:  # truncated: start again
                    self._offset, self._partial = 0, b""
                handle.seek(self._offset)
                data = handle.read()
                self._offset = handle.tell()
        except OSError:
            return
        lines = (self._partial + data).split(b"\n")
        self._partial = lines.pop()
        for line in lines:
            if line.startswith(_STAGE):
                self._stage_line(line.decode(errors="replace").split())

    def _stage_line(self, parts: list[str]) -> None:
        if len(parts) < 2:
            return
        self.stage = parts[1]
        if parts[1] == "shear" and len(parts) >= 4 and parts[2] == "h0":
            try:
                h0 = float(parts[3])
            except ValueError:
                return
            if math.isfinite(h0) and h0 > 0:
                self.h0 = h0

    def read(self) -> Progress:
        """The progress now (never raises)."""
        try:
            self._scan_stdout()
            table = TABLES.get(self.stage)
            row = None
            for columns in HEIGHT if table is not None else ():
                row = last_numeric_row(self.path / str(table), columns)
                if row is not None:
                    break
            if row is None:
                return Progress(self.stage)
            step = int(row[0])
            if self.stage == "shear" and self.h0:
                return Progress(self.stage, step, (self.h0 - HEIGHT[len(row)](row)) / self.h0)
            return Progress(self.stage, step)
        except Exception:  # progress is a convenience: it must never end a run
            return Progress(self.stage)


PRE_SHEAR_FORMAT = "{desc} [{elapsed}]{postfix}"
SHEAR_FORMAT = "{desc} εa {n:5.2f} of {total:.2f} % |{bar}| [{elapsed}<{remaining}]"


class ProgressBar:
    """A tqdm bar for one run: the stage in its description; in shear, εa (%) and a time estimate."""

    def __init__(self, name: str, target_axial_strain: float, run_path: Path):
        from tqdm import tqdm

        self.name = name
        self.total = round(100 * target_axial_strain, 4)
        self.reader = ProgressReader(run_path)
        self.stage = ""
        self.bar = tqdm(total=self.total, desc=f"{name}: starting", bar_format=PRE_SHEAR_FORMAT, file=sys.stderr,
                        leave=True, mininterval=0.2, dynamic_ncols=True)

    def poll(self) -> None:
        """Read the run's files and redraw (never raises)."""
        try:
            progress = self.reader.read()
            if progress.stage != self.stage:
                self.stage = progress.stage
                self.bar.set_description_str(f"{self.name}: {self.stage}", refresh=False)
                if self.stage == "shear":  # the time estimate counts shear only
                    self.bar.bar_format = SHEAR_FORMAT
                    self.bar.set_postfix_str("", refresh=False)
                    self.bar.reset(total=self.total)
            if self.stage == "shear" and progress.eps_a is not None:
                value = min(self.total, max(0.0, round(100 * progress.eps_a, 4)))
                if value > self.bar.n:
                    self.bar.update(value - self.bar.n)
            elif progress.step is not None:
                self.bar.set_postfix_str(f"step {progress.step}", refresh=False)
            self.bar.refresh()
        except Exception:
            pass

    def close(self) -> None:
        try:
            self.bar.close()
        except Exception:
            pass
