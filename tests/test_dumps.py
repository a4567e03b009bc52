"""Tests of orchestrator.parse.dumps on small dumps written in LIGGGHTS's exact format."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from orchestrator.core.errors import ParseError
from orchestrator.parse.dumps import (
    DumpParseError,
    SnapshotNotFound,
    TruncatedDumpWarning,
    iter_snapshots,
    read_dump,
    read_snapshot,
    snapshot_steps,
)

ATOM_COLUMNS = ["id", "type", "x", "y", "z", "vx", "radius"]
LOCAL_COLUMNS = ["c_pgl[1]", "c_pgl[2]", "c_pgl[3]", "c_fc[1]", "c_fc[2]"]
LOCAL_NAMES = {"c_pgl[1]": "id1", "c_pgl[2]": "id2", "c_pgl[3]": "periodic"}

Row = Sequence[int | float]


def fmt(value: int | float) -> str:
    """LIGGGHTS's formats: %d for integer properties, %g for doubles."""
    return "%d" % value if isinstance(value, (int, np.integer)) else "%g" % value


def snapshot_text(
    step: int, columns: Sequence[str], rows: Sequence[Row], local: bool = False
) -> str:
    """One snapshot exactly as LIGGGHTS's dump custom / dump local writes it."""
    kind = "ENTRIES" if local else "ATOMS"
    header = (
        f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF {kind}\n{len(rows)}\n"
        "ITEM: BOX BOUNDS ff ff ff\n-0.05 0.05\n-0.05 0.05\n0 0.1\n"
        f"ITEM: {kind} {' '.join(columns)} \n"
    )
    return header + "".join("".join(fmt(v) + " " for v in row) + "\n" for row in rows)


def write_dump(
    path: Path, snapshots: Sequence[tuple[int, Sequence[Row]]], columns=ATOM_COLUMNS, local=False
) -> Path:
    path.write_text("".join(snapshot_text(s, columns, rows, local) for s, rows in snapshots))
    return path


def atom_rows(seed: int, n: int = 4) -> list[list[int | float]]:
    rng = np.random.default_rng(seed)
    rows = []
    for i in range(n):
        x, y, z = rng.uniform(-0.05, 0.05, 3)
        rows.append([i + 1, 1 + i % 2, x, y, z, rng.normal() * 1e-3, rng.uniform(1e-3, 2e-3)])
    return rows


def expected_frame(snapshots, columns=ATOM_COLUMNS) -> pd.DataFrame:
    """What read_dump should return: values as printed (%g), step first."""
    records = [
        [step] + [float(fmt(v)) if isinstance(v, float) else v for v in row]
        for step, rows in snapshots
        for row in rows
    ]
    return pd.DataFrame(records, columns=["step", *columns])


SNAPSHOTS = [(0, atom_rows(0)), (1000, atom_rows(1)), (2000, atom_rows(2))]


@pytest.fixture
def dump3(tmp_path: Path) -> Path:
    return write_dump(tmp_path / "atoms.dump", SNAPSHOTS)


# ----------------------------------------------------------------------------- round trip


def test_read_dump_round_trips_values_and_dtypes(dump3: Path):
    frame = read_dump(dump3)
    assert list(frame.columns) == ["step", *ATOM_COLUMNS]
    assert frame["step"].dtype == np.int64
    assert frame["id"].dtype == np.int64 and frame["type"].dtype == np.int64
    assert all(frame[c].dtype == np.float64 for c in ["x", "y", "z", "vx", "radius"])
    pd.testing.assert_frame_equal(frame, expected_frame(SNAPSHOTS), check_exact=True)


def test_lines_without_trailing_space_parse_too(tmp_path: Path):
    text = snapshot_text(5, ATOM_COLUMNS, atom_rows(3)).replace(" \n", "\n")
    path = tmp_path / "lammps.dump"
    path.write_text(text)
    pd.testing.assert_frame_equal(read_dump(path), expected_frame([(5, atom_rows(3))]))


def test_many_chunks_round_trip(tmp_path: Path):
    """Several MB: the data stream crosses pandas' read chunks and snapshot boundaries."""
    rng = np.random.default_rng(7)
    n = 2500
    snapshots = []
    for step in range(0, 12000, 1000):
        values = rng.normal(size=(n, 5)) * [0.05, 0.05, 0.05, 1e-3, 1e3]
        snapshots.append((step, [[i + 1, 1, *v] for i, v in enumerate(values.tolist())]))
    columns = ["id", "type", "x", "y", "z", "vx", "fx"]
    path = write_dump(tmp_path / "big.dump", snapshots, columns)
    assert path.stat().st_size > 1_000_000
    frame = read_dump(path)
    pd.testing.assert_frame_equal(frame, expected_frame(snapshots, columns), check_exact=True)


def test_iter_snapshots_and_steps(dump3: Path):
    pairs = list(iter_snapshots(dump3))
    assert [step for step, _ in pairs] == [0, 1000, 2000]
    assert snapshot_steps(dump3) == [0, 1000, 2000]
    expected = expected_frame(SNAPSHOTS)
    for step, frame in pairs:
        want = expected[expected["step"] == step].drop(columns="step").reset_index(drop=True)
        pd.testing.assert_frame_equal(frame, want)


def test_read_snapshot_by_step(dump3: Path):
    frame = read_snapshot(dump3, 1000)
    assert frame["x"].tolist() == [float(fmt(r[2])) for r in atom_rows(1)]
    assert list(frame.columns) == ATOM_COLUMNS


def test_read_snapshot_missing_step(dump3: Path):
    with pytest.raises(SnapshotNotFound, match="step 1500") as info:
        read_snapshot(dump3, 1500)
    assert isinstance(info.value, KeyError) and isinstance(info.value, DumpParseError)
    assert str(dump3) in str(info.value)


# ----------------------------------------------------------------------------- dump local


def local_rows(seed: int, n: int) -> list[list[float]]:
    rng = np.random.default_rng(seed)
    # compute pair/gran/local writes ids as doubles with %g, like every other value
    return [[float(1 + i), float(2 + i), 0.0, *rng.normal(size=2).tolist()] for i in range(n)]


def test_local_dump_with_renaming(tmp_path: Path):
    snapshots = [(0, local_rows(0, 3)), (500, local_rows(1, 5))]
    path = write_dump(tmp_path / "pairs.dump", snapshots, LOCAL_COLUMNS, local=True)
    assert "ITEM: ENTRIES c_pgl[1]" in path.read_text()
    frame = read_dump(path, columns=LOCAL_NAMES)
    assert list(frame.columns) == ["step", "id1", "id2", "periodic", "c_fc[1]", "c_fc[2]"]
    assert frame["id1"].dtype == np.int64 and frame["id2"].dtype == np.int64
    assert frame["periodic"].dtype == np.float64
    assert frame["step"].tolist() == [0] * 3 + [500] * 5
    assert frame["id2"].tolist() == [2, 3, 4, 2, 3, 4, 5, 6]
    want = [float(fmt(r[3])) for _, rows in snapshots for r in rows]
    assert frame["c_fc[1]"].tolist() == want


def test_ids_written_in_exponent_form_become_int64(tmp_path: Path):
    rows = [[1e6, 2e6, 0.0, 1.5, -2.5]]  # %g prints "1e+06 2e+06"
    path = write_dump(tmp_path / "pairs.dump", [(0, rows)], LOCAL_COLUMNS, local=True)
    assert "1e+06 2e+06" in path.read_text()
    frame = read_dump(path, columns=LOCAL_NAMES)
    assert frame["id1"].dtype == np.int64
    assert frame[["id1", "id2"]].values.tolist() == [[1_000_000, 2_000_000]]


def test_unknown_rename_key_raises(dump3: Path):
    with pytest.raises(DumpParseError, match="c_pgl"):
        read_dump(dump3, columns={"c_pgl[1]": "id1"})


# ----------------------------------------------------------------------------- zero rows


def test_zero_entry_snapshots(tmp_path: Path):
    snapshots = [(0, local_rows(0, 2)), (100, []), (200, local_rows(2, 1)), (300, [])]
    path = write_dump(tmp_path / "pairs.dump", snapshots, LOCAL_COLUMNS, local=True)
    frame = read_dump(path, columns=LOCAL_NAMES)
    assert frame["step"].tolist() == [0, 0, 200]
    assert snapshot_steps(path) == [0, 100, 200, 300]
    sizes = {step: len(df) for step, df in iter_snapshots(path)}
    assert sizes == {0: 2, 100: 0, 200: 1, 300: 0}
    empty = read_snapshot(path, 100, columns=LOCAL_NAMES)
    assert list(empty.columns) == ["id1", "id2", "periodic", "c_fc[1]", "c_fc[2]"]
    assert empty["id1"].dtype == np.int64


def test_all_snapshots_empty(tmp_path: Path):
    path = write_dump(tmp_path / "pairs.dump", [(0, []), (10, [])], LOCAL_COLUMNS, local=True)
    frame = read_dump(path)
    assert frame.empty and list(frame.columns) == ["step", *LOCAL_COLUMNS]
    assert frame["step"].dtype == np.int64


# ----------------------------------------------------------------------------- truncation


def _after(marker: str, extra: int = 0):
    return lambda last: last.index(marker) + len(marker) + extra


CUTS = {
    "inside ITEM: TIMESTEP line": lambda last: 6,
    "after ITEM: TIMESTEP line": _after("ITEM: TIMESTEP\n"),
    "inside the step value": _after("ITEM: TIMESTEP\n", 2),
    "inside NUMBER OF ATOMS": _after("ITEM: NUMBER OF"),
    "inside box bounds": _after("BOX BOUNDS ff ff ff\n-0.05 0.05\n-0."),
    "inside ITEM: ATOMS line": _after("ITEM: ATOMS id type x"),
    "right after ITEM: ATOMS line": _after("radius \n"),
    "after two whole data lines": lambda last: _nth_line_end(last, 11),
    "mid-number in a data line": lambda last: _nth_line_end(last, 10) + 8,
    "after a field's trailing space": lambda last: last.index(" ", _nth_line_end(last, 11)) + 1,
    "last line without its newline": lambda last: len(last) - 1,
}


def _nth_line_end(text: str, n: int) -> int:
    """Offset just past the n-th newline (1-based) of text."""
    pos = -1
    for _ in range(n):
        pos = text.index("\n", pos + 1)
    return pos + 1


@pytest.mark.parametrize("cut", list(CUTS.values()), ids=list(CUTS))
def test_truncated_last_snapshot_is_dropped_with_warning(tmp_path: Path, cut):
    whole = "".join(snapshot_text(s, ATOM_COLUMNS, rows) for s, rows in SNAPSHOTS)
    last_start = whole.rindex("ITEM: TIMESTEP")
    path = tmp_path / "cut.dump"
    path.write_text(whole[: last_start + cut(whole[last_start:])])
    with pytest.warns(TruncatedDumpWarning, match="last snapshot dropped") as record:
        frame = read_dump(path)
    assert record[0].filename == __file__  # points at the caller, not at dumps.py
    pd.testing.assert_frame_equal(frame, expected_frame(SNAPSHOTS[:2]))
    with pytest.warns(TruncatedDumpWarning):
        assert snapshot_steps(path) == [0, 1000]
    with pytest.warns(TruncatedDumpWarning):
        assert [step for step, _ in iter_snapshots(path)] == [0, 1000]


def test_cut_inside_next_header_keeps_last_complete_snapshot(tmp_path: Path):
    path = write_dump(tmp_path / "cut.dump", SNAPSHOTS)
    with open(path, "a") as fh:
        fh.write("ITEM: TIMES")
    with pytest.warns(TruncatedDumpWarning, match="header after step 2000"):
        frame = read_dump(path)
    pd.testing.assert_frame_equal(frame, expected_frame(SNAPSHOTS))


def test_only_snapshot_truncated_gives_empty_frame(tmp_path: Path):
    path = tmp_path / "cut.dump"
    path.write_text(snapshot_text(0, ATOM_COLUMNS, atom_rows(0))[:-20])
    with pytest.warns(TruncatedDumpWarning):
        frame = read_dump(path)
    assert frame.empty and list(frame.columns) == ["step", *ATOM_COLUMNS]


def test_complete_file_does_not_warn(dump3: Path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(read_dump(dump3)) == 12


def test_trailing_blank_lines_are_not_truncation(tmp_path: Path):
    path = write_dump(tmp_path / "atoms.dump", SNAPSHOTS)
    with open(path, "a") as fh:
        fh.write("\n \n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(read_dump(path)) == 12


# ----------------------------------------------------------------------------- other formats


def test_padded_columns_and_nan_values(tmp_path: Path):
    """dump_modify format with padding, and the nan/-nan a blown-up run prints."""
    text = snapshot_text(0, ["id", "type", "x", "fx"], [[1, 1, 0.5, 2.0], [2, 1, 0.25, 3.0]])
    text = text.replace("1 1 0.5 2 \n", "   1  1    0.5   nan\n")
    text = text.replace("2 1 0.25 3 \n", "   2  1   0.25  -nan\n")
    path = tmp_path / "padded.dump"
    path.write_text(text)
    frame = read_dump(path)
    assert frame["id"].tolist() == [1, 2] and frame["id"].dtype == np.int64
    assert frame["x"].tolist() == [0.5, 0.25]
    assert frame["fx"].isna().all()


# ----------------------------------------------------------------------------- errors


def test_missing_file_raises(tmp_path: Path):
    path = tmp_path / "nope.dump"
    with pytest.raises(DumpParseError, match="file not found") as info:
        read_dump(path)
    assert str(path) in str(info.value) and info.value.path == path
    assert isinstance(info.value, ParseError)


@pytest.mark.parametrize("func", [read_dump, snapshot_steps, lambda p: list(iter_snapshots(p))])
def test_empty_file_raises(tmp_path: Path, func):
    path = tmp_path / "empty.dump"
    path.write_bytes(b"")
    with pytest.raises(DumpParseError, match="empty") as info:
        func(path)
    assert str(path) in str(info.value)


def test_not_a_dump_raises(tmp_path: Path):
    path = tmp_path / "log.liggghts"
    path.write_text("LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0)\nrun 1000\n")
    with pytest.raises(DumpParseError, match="ITEM: TIMESTEP"):
        read_dump(path)


def test_changed_columns_raise(tmp_path: Path):
    path = tmp_path / "mixed.dump"
    path.write_text(
        snapshot_text(0, ATOM_COLUMNS, atom_rows(0))
        + snapshot_text(10, ["id", "type", "x"], [[1, 1, 0.5]])
    )
    with pytest.raises(DumpParseError, match="step 10 has columns"):
        read_dump(path)


def test_interior_count_mismatch_raises(tmp_path: Path):
    """Two wrong counts that add up: only the per-snapshot check catches it."""
    text = "".join(
        snapshot_text(step, ATOM_COLUMNS, atom_rows(step, n))
        for step, n in [(0, 4), (10, 2), (20, 1)]
    )
    text = text.replace("ITEM: NUMBER OF ATOMS\n4\n", "ITEM: NUMBER OF ATOMS\n3\n", 1)
    text = text.replace("ITEM: NUMBER OF ATOMS\n2\n", "ITEM: NUMBER OF ATOMS\n3\n", 1)
    path = tmp_path / "bad.dump"
    path.write_text(text)
    with pytest.raises(DumpParseError, match="step 0 declares 3 rows but has 4"):
        read_dump(path)


def test_non_numeric_data_raises(tmp_path: Path):
    text = snapshot_text(0, ["id", "element", "x"], [[1, 1, 0.5]]).replace("1 1 0.5", "1 Si 0.5")
    path = tmp_path / "text.dump"
    path.write_text(text)
    with pytest.raises(DumpParseError, match="non-numeric"):
        read_dump(path)


def test_appended_after_cut_line_raises(tmp_path: Path):
    first = snapshot_text(0, ATOM_COLUMNS, atom_rows(0))[:-10]  # cut mid-line ...
    path = tmp_path / "appended.dump"
    path.write_text(first + snapshot_text(10, ATOM_COLUMNS, atom_rows(1)))  # ... then appended
    with pytest.raises(DumpParseError, match="middle of a line"):
        read_dump(path)


def test_last_snapshot_with_extra_lines_raises(tmp_path: Path):
    text = snapshot_text(0, ATOM_COLUMNS, atom_rows(0, 3)).replace(
        "ITEM: NUMBER OF ATOMS\n3\n", "ITEM: NUMBER OF ATOMS\n2\n"
    )
    path = tmp_path / "long.dump"
    path.write_text(text)
    with pytest.raises(DumpParseError, match="declares 2 rows but has 3"):
        read_dump(path)


def test_directory_raises(tmp_path: Path):
    with pytest.raises(DumpParseError) as info:
        read_dump(tmp_path)
    assert str(tmp_path) in str(info.value)
