"""Benchmark read_dump against the ceiling of pandas' C reader on the same data lines.

Writes a ~200 MB synthetic LIGGGHTS ``dump custom`` file (3000 atoms, 15 columns, ``%g``
formatting with trailing spaces) to a temporary directory, then times, interleaved and
best of ``--repeat``, ``read_dump`` on the file and a plain ``pandas.read_csv`` over the
file's data lines with all headers stripped.

    python bench/bench_parse.py [--mb 200] [--repeat 3]
"""

from __future__ import annotations

import argparse
import io
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from orchestrator.parse.dumps import read_dump  # noqa: E402

COLUMNS = "id type x y z vx vy vz fx fy fz omegax omegay omegaz radius"
ATOMS = 3000
ROW_FORMAT = "%d %d " + "%g " * 13 + "\n"  # LIGGGHTS: "%g " per float, trailing space
SCALES = np.array([0.05, 0.05, 0.1, 0.01, 0.01, 0.01, 1e-3, 1e-3, 1e-3, 1.0, 1.0, 1.0])


def write_dump(path: Path, target_bytes: int, seed: int = 0) -> int:
    """Write snapshots until ``target_bytes``; return the number of snapshots."""
    rng = np.random.default_rng(seed)
    ids = list(range(1, ATOMS + 1))
    types = rng.integers(1, 3, ATOMS).tolist()
    radius = rng.uniform(1e-3, 2e-3, (ATOMS, 1))
    size = snapshots = 0
    with open(path, "w") as out:
        while size < target_bytes:
            values = np.hstack([rng.normal(size=(ATOMS, 12)) * SCALES, radius])
            body = "".join(
                ROW_FORMAT % (i, t, *row) for i, t, row in zip(ids, types, values.tolist())
            )
            header = (
                f"ITEM: TIMESTEP\n{snapshots * 1000}\nITEM: NUMBER OF ATOMS\n{ATOMS}\n"
                "ITEM: BOX BOUNDS ff ff ff\n-0.05 0.05\n-0.05 0.05\n0 0.1\n"
                f"ITEM: ATOMS {COLUMNS} \n"
            )
            out.write(header)
            out.write(body)
            size += len(header) + len(body)
            snapshots += 1
    return snapshots


def strip_headers(raw: bytes) -> bytes:
    """The data lines only (each header is 9 lines), for the ceiling measurement."""
    parts = []
    for chunk in raw.split(b"ITEM: TIMESTEP\n")[1:]:
        parts.append(chunk.split(b"\n", 8)[8])
    return b"".join(parts)


def timed(func) -> tuple[float, object]:
    start = time.perf_counter()
    result = func()
    return time.perf_counter() - start, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mb", type=float, default=200.0, help="dump size in MB")
    parser.add_argument("--repeat", type=int, default=3, help="timed runs of each")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.dump"
        snapshots = write_dump(path, int(args.mb * 1e6))
        file_mb = path.stat().st_size / 1e6
        body = strip_headers(path.read_bytes())
        body_mb = len(body) / 1e6
        print(f"dump: {file_mb:.1f} MB, {snapshots} snapshots x {ATOMS} atoms x 15 columns")

        def ceiling() -> pd.DataFrame:
            return pd.read_csv(io.BytesIO(body), sep=" ", header=None, engine="c")

        read_dump(path), ceiling()  # warm-up: page cache, allocator, imports
        dump_times, ceiling_times = [], []
        for _ in range(args.repeat):
            seconds, frame = timed(lambda: read_dump(path))
            dump_times.append(seconds)
            seconds, plain = timed(ceiling)
            ceiling_times.append(seconds)
        assert frame.shape == (snapshots * ATOMS, 16), frame.shape
        assert len(plain) == len(frame)
        dump_rate = file_mb / min(dump_times)
        ceiling_rate = body_mb / min(ceiling_times)
        print(
            "runs (s): read_dump "
            + " ".join(f"{t:.3f}" for t in dump_times)
            + " | read_csv "
            + " ".join(f"{t:.3f}" for t in ceiling_times)
        )
        print(
            f"dump parsing: {dump_rate:.1f} MB/s (pandas C reader ceiling "
            f"{ceiling_rate:.1f} MB/s, ratio {dump_rate / ceiling_rate:.2f})"
        )


if __name__ == "__main__":
    main()
