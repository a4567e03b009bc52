"""Fast reader for LAMMPS/LIGGGHTS text dumps (``dump custom`` and ``dump local``).

A dump is a sequence of snapshots, each a header followed by one line per atom or entry::

    ITEM: TIMESTEP
    1000
    ITEM: NUMBER OF ATOMS          (dump local: ITEM: NUMBER OF ENTRIES)
    3
    ITEM: BOX BOUNDS ff ff ff
    -0.05 0.05
    -0.05 0.05
    0 0.1
    ITEM: ATOMS id type x y z      (dump local: ITEM: ENTRIES c_pgl[1] c_pgl[2] ...)
    1 1 0.1 0.2 0.3
    ...

The file is memory-mapped and scanned once for its headers (a few Python operations per
snapshot, none per line). The data lines of all snapshots are then streamed, headers
skipped, through ONE call of pandas' C reader, so parsing runs at the C reader's speed.

A last snapshot cut short (the solver was killed while writing) is dropped with a
:class:`TruncatedDumpWarning`; anything else that is inconsistent raises
:class:`DumpParseError`. Fields beyond the columns named in the header are ignored.
"""

from __future__ import annotations

import mmap
import os
import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from orchestrator.core.errors import ParseError

__all__ = [
    "INT_COLUMNS",
    "DumpParseError",
    "SnapshotNotFound",
    "TruncatedDumpWarning",
    "iter_snapshots",
    "read_dump",
    "read_snapshot",
    "snapshot_steps",
]

#: Columns (after renaming) stored as int64 when all their values are integral.
INT_COLUMNS = frozenset({"step", "id", "type", "mol", "proc", "index", "id1", "id2"})

_TIMESTEP = b"ITEM: TIMESTEP"
_DATA_ITEMS = (b"ATOMS", b"ENTRIES")
_WHITESPACE = frozenset(b" \t\r\n")
_MAX_HEADER_LINES = 64
_COUNT_CHUNK = 1 << 20


class DumpParseError(ParseError):
    """A dump file is missing, empty or malformed; the message names the file."""

    def __init__(self, path: str | os.PathLike[str], reason: str):
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"cannot read dump {self.path}: {reason}")

    def __str__(self) -> str:  # KeyError (see SnapshotNotFound) would quote the message
        return str(self.args[0])


class SnapshotNotFound(DumpParseError, KeyError):
    """The dump has no snapshot at the requested step."""


class TruncatedDumpWarning(UserWarning):
    """The last snapshot of a dump was cut short and has been dropped."""


@dataclass(frozen=True)
class _Snapshot:
    step: int
    count: int  # rows declared by ITEM: NUMBER OF ...
    start: int  # byte offset of the first data line
    end: int  # byte offset just past the last data line


@dataclass(frozen=True)
class _Layout:
    item: str  # "ATOMS" or "ENTRIES"
    names: tuple[str, ...]


@dataclass
class _Index:
    layout: _Layout | None  # None only when no header is complete
    snapshots: list[_Snapshot]
    truncation: str | None  # why the last snapshot was dropped, if it was


# --------------------------------------------------------------------------- public API


def read_dump(
    path: str | os.PathLike[str], columns: Mapping[str, str] | None = None, missing_ok: bool = False
) -> pd.DataFrame:
    """All snapshots as one long DataFrame: ``step`` first, then the data columns.

    ``columns`` renames file columns, e.g. ``{"c_pgl[1]": "id1"}``; every key must exist, unless
    ``missing_ok`` (a whole renaming, such as an engine's ``dump_columns``, applied to a dump that
    has some of its columns).
    """
    with _indexed(path) as (buf, index):
        _warn_truncation(path, index)
        if index.layout is None:
            return pd.DataFrame({"step": pd.Series(dtype=np.int64)})
        names = _final_names(path, index.layout, columns, missing_ok)
        if "step" in names:
            raise DumpParseError(path, "a data column is named 'step'; rename it via columns=")
        frame = _parse_body(path, buf, index.snapshots, names)
    steps = [snap.step for snap in index.snapshots]
    counts = [snap.count for snap in index.snapshots]
    frame.insert(0, "step", np.repeat(np.asarray(steps, dtype=np.int64), counts))
    return frame


def iter_snapshots(
    path: str | os.PathLike[str], columns: Mapping[str, str] | None = None, missing_ok: bool = False
) -> Iterator[tuple[int, pd.DataFrame]]:
    """Yield ``(step, frame)`` per snapshot, parsing one snapshot at a time (``columns`` and
    ``missing_ok`` as for :func:`read_dump`)."""
    with _indexed(path) as (buf, index):
        _warn_truncation(path, index)
        if index.layout is None:
            return
        names = _final_names(path, index.layout, columns, missing_ok)
        for snap in index.snapshots:
            yield snap.step, _parse_body(path, buf, [snap], names)


def snapshot_steps(path: str | os.PathLike[str]) -> list[int]:
    """Timesteps of the complete snapshots, in file order (no data is parsed)."""
    with _indexed(path) as (_, index):
        _warn_truncation(path, index)
        return [snap.step for snap in index.snapshots]


def read_snapshot(
    path: str | os.PathLike[str], step: int, columns: Mapping[str, str] | None = None
) -> pd.DataFrame:
    """The data of the (first) snapshot at ``step``; raises :class:`SnapshotNotFound`."""
    with _indexed(path) as (buf, index):
        _warn_truncation(path, index)
        snap = next((s for s in index.snapshots if s.step == step), None)
        if snap is None or index.layout is None:
            raise SnapshotNotFound(path, f"no complete snapshot at step {step}")
        names = _final_names(path, index.layout, columns)
        return _parse_body(path, buf, [snap], names)


# --------------------------------------------------------------------------- file access


@contextmanager
def _indexed(path: str | os.PathLike[str]) -> Iterator[tuple[mmap.mmap, _Index]]:
    """Map the file read-only and index its snapshots."""
    try:
        handle = open(path, "rb")
    except FileNotFoundError:
        raise DumpParseError(path, "file not found") from None
    except OSError as exc:
        raise DumpParseError(path, exc.strerror or str(exc)) from None
    with handle:
        if os.fstat(handle.fileno()).st_size == 0:
            raise DumpParseError(path, "file is empty")
        with mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ) as buf:
            yield buf, _scan(path, buf)


def _warn_truncation(path: str | os.PathLike[str], index: _Index) -> None:
    """Warn (pointing at the caller of the public function) about a dropped snapshot."""
    if index.truncation is not None:
        message = f"{path}: last snapshot dropped, {index.truncation}"
        warnings.warn(message, TruncatedDumpWarning, stacklevel=3)


# --------------------------------------------------------------------------- indexing


def _scan(path: str | os.PathLike[str], buf: mmap.mmap) -> _Index:
    """Locate every snapshot; drop a truncated last one, raise on any other defect."""
    starts = _header_offsets(path, buf)
    if buf[: starts[0]].strip():
        raise DumpParseError(path, "unexpected text before the first 'ITEM: TIMESTEP'")
    snapshots: list[_Snapshot] = []
    layout: _Layout | None = None
    for k, start in enumerate(starts):
        last = k == len(starts) - 1
        limit = len(buf) if last else starts[k + 1]
        header = _parse_header(path, buf, start, limit)
        if header is None:
            if last:
                return _Index(layout, snapshots, f"its header at byte {start} is incomplete")
            raise DumpParseError(path, f"incomplete snapshot header at byte {start}")
        step, count, snap_layout, data_start = header
        if snapshots and step < snapshots[-1].step:
            raise DumpParseError(path, f"step {step} follows step {snapshots[-1].step}: the steps go back, so two "
                                       "solvers wrote this dump at once or it is corrupt")
        layout = layout or snap_layout
        if snap_layout != layout:
            raise DumpParseError(
                path,
                f"snapshot at step {step} has columns {_describe(snap_layout)}, "
                f"the first one has {_describe(layout)}",
            )
        end, complete = _data_end(buf, data_start, limit)
        snap = _Snapshot(step, count, data_start, end)
        if not last:
            snapshots.append(snap)
            continue
        kept, truncation = _check_last(path, buf, snap, complete)
        return _Index(layout, snapshots + ([kept] if kept else []), truncation)
    raise AssertionError("unreachable: the last snapshot returns")


def _header_offsets(path: str | os.PathLike[str], buf: mmap.mmap) -> list[int]:
    """Byte offsets of all ``ITEM: TIMESTEP`` lines.

    Numeric data lines hold no capital I, so a memchr-speed search for b"I" visits only
    the header lines; if the data turn out to be text, switch to the full needle.
    """
    offsets: list[int] = []
    needle, misses = b"I", 0
    pos = buf.find(needle)
    while pos >= 0:
        if buf[pos : pos + len(_TIMESTEP)] == _TIMESTEP:
            if pos > 0 and buf[pos - 1] != ord("\n"):
                raise DumpParseError(
                    path,
                    f"'ITEM: TIMESTEP' in the middle of a line at byte {pos} "
                    "(a snapshot was cut and the file appended to?)",
                )
            offsets.append(pos)
            pos += len(_TIMESTEP)
        else:
            misses += 1
            if misses > 64 + 8 * len(offsets):
                needle = _TIMESTEP
            pos += 1
        pos = buf.find(needle, pos)
    if not offsets:
        raise DumpParseError(path, "no 'ITEM: TIMESTEP' line: not a LAMMPS/LIGGGHTS text dump")
    return offsets


def _parse_header(
    path: str | os.PathLike[str], buf: mmap.mmap, start: int, limit: int
) -> tuple[int, int, _Layout, int] | None:
    """``(step, count, layout, data_start)`` of the header at ``start``; None if cut short."""
    pos, item = start, b""
    step = count = None
    for _ in range(_MAX_HEADER_LINES):
        eol = buf.find(b"\n", pos, limit)
        if eol < 0:
            return None
        line = buf[pos:eol].strip()
        pos = eol + 1
        if line.startswith(b"ITEM:"):
            item = line[5:].strip()
            words = item.split()
            if words and words[0] in _DATA_ITEMS:
                break
        elif item == b"TIMESTEP" and step is None:
            step = _header_int(path, line, start)
        elif item.startswith(b"NUMBER OF") and count is None:
            count = _header_int(path, line, start)
    else:
        raise DumpParseError(path, f"no 'ITEM: ATOMS' or 'ITEM: ENTRIES' line after byte {start}")
    if step is None or count is None or len(words) < 2:
        raise DumpParseError(path, f"header at byte {start} lacks the timestep, count or columns")
    layout = _Layout(words[0].decode(), tuple(w.decode() for w in words[1:]))
    return step, count, layout, pos


def _header_int(path: str | os.PathLike[str], line: bytes, start: int) -> int:
    """A header value line as an int."""
    try:
        return int(line)
    except ValueError:
        raise DumpParseError(path, f"bad header value {line!r} in header at byte {start}") from None


def _data_end(buf: mmap.mmap, start: int, end: int) -> tuple[int, bool]:
    """End of the data lines in ``[start, end)`` without trailing blank lines.

    The flag is False when the last line lacks its newline (the file was cut mid-line).
    """
    stop = end
    while stop > start and buf[stop - 1] in _WHITESPACE:
        stop -= 1
    if stop == start:
        return start, True
    eol = buf.find(b"\n", stop, end)
    if eol < 0:
        return end, False
    return eol + 1, True


def _check_last(
    path: str | os.PathLike[str], buf: mmap.mmap, snap: _Snapshot, complete: bool
) -> tuple[_Snapshot | None, str | None]:
    """The last snapshot if it is whole (else None) and why the file looks truncated."""
    truncation = None
    if not complete:
        eol = buf.rfind(b"\n", snap.start, snap.end)
        line_start = snap.start if eol < 0 else eol + 1
        if not _TIMESTEP.startswith(buf[line_start : snap.end]):
            return None, f"step {snap.step} ends in the middle of a line"
        # Cut inside the next snapshot's "ITEM: TIMESTEP" line: this snapshot may be whole.
        snap = replace(snap, end=_data_end(buf, snap.start, line_start)[0])
        truncation = f"the header after step {snap.step} is incomplete"
    lines = _count_newlines(buf, snap.start, snap.end)
    if lines > snap.count:
        raise DumpParseError(path, _count_mismatch(snap, lines))
    if lines < snap.count:
        return None, f"step {snap.step} has {lines} of {snap.count} data lines"
    return snap, truncation


def _count_newlines(buf: mmap.mmap, start: int, end: int) -> int:
    """Newlines in ``buf[start:end]``, counted in cache-sized slices."""
    return sum(
        buf[pos : min(pos + _COUNT_CHUNK, end)].count(b"\n")
        for pos in range(start, end, _COUNT_CHUNK)
    )


def _describe(layout: _Layout | None) -> str:
    return "?" if layout is None else f"'ITEM: {layout.item} {' '.join(layout.names)}'"


def _count_mismatch(snap: _Snapshot, lines: int) -> str:
    return f"snapshot at step {snap.step} declares {snap.count} rows but has {lines} data lines"


def _final_names(
    path: str | os.PathLike[str], layout: _Layout, columns: Mapping[str, str] | None, missing_ok: bool = False
) -> list[str]:
    """Column names after renaming; unknown keys (unless ``missing_ok``) and duplicate results raise."""
    columns = columns or {}
    unknown = sorted(set(columns) - set(layout.names))
    if unknown and not missing_ok:
        raise DumpParseError(
            path, f"columns {unknown} are not in the dump (it has {list(layout.names)})"
        )
    names = [columns.get(name, name) for name in layout.names]
    if len(set(names)) != len(names):
        raise DumpParseError(path, f"duplicate column names {names}")
    return names


# --------------------------------------------------------------------------- parsing


class _BodyStream:
    """Read-only file object serving the data lines of ``snapshots`` back to back.

    It never returns bytes of two snapshots in one read, and counts the newlines it serves
    per snapshot, so line counts are checked without another pass over the file.
    """

    def __init__(self, buf: mmap.mmap, snapshots: Sequence[_Snapshot]):
        self._buf = buf
        self._snapshots = snapshots
        self._k = 0
        self._pos = snapshots[0].start if snapshots else 0
        self.newlines = [0] * len(snapshots)

    def read(self, size: int | None = -1) -> bytes:
        while self._k < len(self._snapshots):
            end = self._snapshots[self._k].end
            if self._pos < end:
                stop = end if size is None or size < 0 else min(end, self._pos + size)
                chunk = self._buf[self._pos : stop]
                self._pos = stop
                self.newlines[self._k] += chunk.count(b"\n")
                return chunk
            self._k += 1
            if self._k < len(self._snapshots):
                self._pos = self._snapshots[self._k].start
        return b""


def _parse_body(
    path: str | os.PathLike[str], buf: mmap.mmap, snapshots: Sequence[_Snapshot], names: list[str]
) -> pd.DataFrame:
    """Data lines of ``snapshots`` as one DataFrame with columns ``names``."""
    if all(snap.start == snap.end for snap in snapshots):
        frame, newlines = _empty_frame(names), [0] * len(snapshots)
    else:
        frame, newlines = _read_numbers(path, buf, snapshots, names)
    for snap, lines in zip(snapshots, newlines):
        if lines != snap.count:
            raise DumpParseError(path, _count_mismatch(snap, lines))
    if len(frame) != sum(newlines):
        raise DumpParseError(path, "blank lines among the data lines")
    frame.columns = names
    return _integer_columns(frame)


def _read_numbers(
    path: str | os.PathLike[str], buf: mmap.mmap, snapshots: Sequence[_Snapshot], names: list[str]
) -> tuple[pd.DataFrame, list[int]]:
    """Parse the data lines; also return the newline count of each snapshot."""
    # Single spaces (what LIGGGHTS writes) parse fastest; padded or tab-separated
    # columns mis-split into NaNs or strings there, so retry those with any whitespace.
    frame, newlines = _read_csv(buf, snapshots, names, sep=" ")
    if frame is None or _has_nan(frame):
        frame, newlines = _read_csv(buf, snapshots, names, sep=r"\s+")
    if frame is None:
        raise DumpParseError(path, "non-numeric or malformed data lines")
    return frame, newlines


def _read_csv(
    buf: mmap.mmap, snapshots: Sequence[_Snapshot], names: list[str], sep: str
) -> tuple[pd.DataFrame | None, list[int]]:
    """One pandas C-reader pass; frame None if the text does not parse as numbers."""
    stream = _BodyStream(buf, snapshots)
    dtype = {i: np.float64 for i, name in enumerate(names) if name not in INT_COLUMNS}
    try:
        frame = pd.read_csv(
            stream, sep=sep, header=None, engine="c", usecols=range(len(names)), dtype=dtype
        )
    except ValueError:  # includes pandas' ParserError and EmptyDataError
        return None, stream.newlines
    if any(dt.kind not in "if" for dt in frame.dtypes):
        return None, stream.newlines
    return frame, stream.newlines


def _has_nan(frame: pd.DataFrame) -> bool:
    return any(
        np.isnan(frame[col].to_numpy()).any() for col in frame if frame[col].dtype.kind == "f"
    )


def _integer_columns(frame: pd.DataFrame) -> pd.DataFrame:
    """Cast id/type-like float columns holding only whole numbers to int64."""
    for name in INT_COLUMNS.intersection(frame.columns):
        values = frame[name].to_numpy()
        if values.dtype.kind == "f" and np.isfinite(values).all() and (values % 1 == 0).all():
            frame[name] = values.astype(np.int64)
    return frame


def _empty_frame(names: list[str]) -> pd.DataFrame:
    return pd.DataFrame(
        {
            name: pd.Series(dtype=np.int64 if name in INT_COLUMNS else np.float64)
            for name in names
        }
    )
