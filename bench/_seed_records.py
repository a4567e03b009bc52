"""Finished seed-scale runs kept in the repository, so that the page survives a lost runs/ folder.

A member of bench/validate_seeds.py takes hours; its run directory lives under runs/, which is
never committed and goes with the machine. When the page is written, each finished run leaves a
record beside the page (``docs/validation/seed-runs/<run directory name>.json`` and ``.csv``):
the figures the page takes of it, its shear rows thinned to at most ``ROWS`` (the peak row
always kept) for the series figures, and the digest of its rendered input files. A record
stands for its run only while the current ctt renders the same inputs for that member (the same
check as a finished run directory's, ``RunDir.inputs_match``), so a change of the deck makes the
member run again instead of showing stale numbers.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Optional

import numpy as np
import pandas as pd

from orchestrator.analysis.curves import shear_rows
from orchestrator.core.provenance import Provenance

from orchestrator.run.rundir import json_text

#: the table columns the page's figures and the Mohr fit read
COLUMNS = ("step", "stage", "eps_a", "eps_v", "q", "p", "sigma_a", "sigma_r")
#: shear rows kept per record (enough for a curve on the page; the peak row always kept)
ROWS = 400


def inputs_digest(files: dict[str, str]) -> str:
    """sha256 of the rendered input files (names and texts)."""
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    return h.hexdigest()


def thinned(table: pd.DataFrame) -> pd.DataFrame:
    """The shear rows of ``table`` (the columns of COLUMNS it has), at most ROWS, the peak kept."""
    shear = shear_rows(table)[[c for c in COLUMNS if c in table.columns]]
    if len(shear) <= ROWS:
        return shear
    keep = set(np.linspace(0, len(shear) - 1, ROWS - 1).round().astype(int).tolist())
    keep.add(int(np.argmax(shear["q"].to_numpy())))
    return shear.iloc[sorted(keep)].reset_index(drop=True)


def write(folder: Path, name: str, digest: str, figures: dict[str, Any], table: pd.DataFrame,
          stamp: Provenance) -> None:
    """Record run ``name``: its figures, thinned shear rows and the commit and date of the harvest
    (the run's inputs are those this commit renders: the digest says so)."""
    folder.mkdir(parents=True, exist_ok=True)
    thinned(table).to_csv(folder / f"{name}.csv", index=False)
    record = {"run": name, "inputs_sha256": digest, "figures": figures,
              "recorded": {"commit": stamp.commit, "dirty": stamp.dirty, "date": stamp.date_utc,
                           "machine": f"{stamp.cpu}, {stamp.cores} cores"}}
    (folder / f"{name}.json").write_text(json_text(record))


def read(folder: Path, name: str, digest: str) -> Optional[tuple[dict[str, Any], pd.DataFrame, dict[str, Any]]]:
    """(figures, table, recorded stamp) of run ``name`` if its record matches ``digest``."""
    path = folder / f"{name}.json"
    try:
        record = json.loads(path.read_text())
        table = pd.read_csv(folder / f"{name}.csv")
    except (FileNotFoundError, json.JSONDecodeError):
        return None
    if record.get("inputs_sha256") != digest:
        return None
    return record["figures"], table, record.get("recorded") or {}


def prune(folder: Path, names: set[str]) -> list[str]:
    """Delete the records of runs not in ``names`` (members the page no longer has); their names."""
    gone = []
    for path in sorted(folder.glob("*.json")) if folder.is_dir() else []:
        if path.stem not in names:
            path.unlink()
            path.with_suffix(".csv").unlink(missing_ok=True)
            gone.append(path.stem)
    return gone
