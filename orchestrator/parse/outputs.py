"""A run directory's solver outputs, read by the output contract (:mod:`orchestrator.engines.contract`).

Every engine writes the contract's files, tables and columns. Where an engine cannot choose a dump
column's name, its adapter maps its names onto the contract's (``Engine.dump_columns``: LIGGGHTS'
compute names; none for YADE, which writes the contract's names); the parsers never look at the
columns to tell the engines apart. Which engine wrote a run directory is read here, in one place
(:func:`run_engine`: ``status.json``, else ``spec.yaml``); a parser given an engine (an adapter or
its name) uses that instead.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Optional, Union

import pandas as pd

from orchestrator.core.errors import ParseError
from orchestrator.engines import ENGINE_NAMES, Engine, engine as engine_adapter
from orchestrator.parse.dumps import DumpParseError, iter_snapshots, read_dump
from orchestrator.run.rundir import RunDir

#: an engine adapter, its name (the spec's ``engine``), or None: the run directory's own
EngineLike = Optional[Union[Engine, str]]


def run_engine(run_dir: Union[str, Path]) -> Engine:
    """The adapter of the engine that wrote ``run_dir``: status.json's ``engine``, else spec.yaml's
    (ParseError naming the file when neither says)."""
    run = RunDir(Path(run_dir))
    name = run.read_status().get("engine")
    if name is None:
        name = run.spec_data().get("engine")
    if name not in ENGINE_NAMES:
        raise ParseError(f"{run.path}: engine {name!r} in status.json / spec.yaml: allowed: "
                         f"{', '.join(ENGINE_NAMES)}: not a ctt run directory?")
    return engine_adapter(name)


def resolve(run_dir: Union[str, Path], engine: EngineLike = None) -> Engine:
    """``engine`` as an adapter; None: the engine that wrote ``run_dir``."""
    if engine is None:
        return run_engine(run_dir)
    return engine_adapter(engine) if isinstance(engine, str) else engine


def _check(path: Path, engine: Engine, names: Sequence[str], required: Sequence[str]) -> None:
    missing = [c for c in required if c not in names]
    if missing:
        raise DumpParseError(path, f"lacks the output contract's columns {missing} after {engine.name}'s "
                                   f"renaming (it has {list(names)}): written by another version of ctt?")


def read_engine_dump(path: Union[str, Path], engine: Engine, required: Sequence[str] = ()) -> pd.DataFrame:
    """A dump with the contract's column names (the engine's renaming applied); DumpParseError if a
    ``required`` contract column is missing."""
    frame = read_dump(path, columns=engine.dump_columns, missing_ok=True)
    if len(frame.columns) > 1:  # an empty dump has no columns to check
        _check(Path(path), engine, list(frame.columns), required)
    return frame


def iter_engine_snapshots(path: Union[str, Path], engine: Engine,
                          required: Sequence[str] = ()) -> Iterator[tuple[int, pd.DataFrame]]:
    """``(step, frame)`` per snapshot, with the contract's column names (as :func:`read_engine_dump`)."""
    for step, frame in iter_snapshots(path, columns=engine.dump_columns, missing_ok=True):
        _check(Path(path), engine, list(frame.columns), required)
        yield step, frame
