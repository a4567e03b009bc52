"""Test series: one base spec swept over confining pressures or any other spec values.

A series file is a spec with a ``series:`` block::

    series:
      sweep:                                  # dotted key paths of the spec -> values
        stages.isotropic.sigma3: [50.0e3, 80.0e3, 120.0e3]
      mode: product                           # or zip (equal-length lists, taken together)

``ctt series spec.yaml --sigma3 50e3 80e3 120e3`` is the same sweep given on the command line
(``--set KEY=V1,V2`` sweeps any other value). Every member is validated as a whole spec before
anything runs, so a bad value is a one-line error naming its key path.

Each member is an ordinary run directory (``runs/<name>-mNN-<hash>/``), so a finished member is
never recomputed and a rerun only runs what is missing or failed. Members run in parallel: in
threads of this process (each thread waits on its own solver process; ``--workers``, default the
number of cores), or on a Dask cluster (``--dask ADDRESS``, dask.distributed). A failed member is
recorded with its reason and never stops the others. The series directory
``runs/<name>-series-<hash>/`` holds ``series.json`` (what was run and how each member ended) and
``members.csv`` (one row per member: swept values, state, summary metrics).
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import os
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Literal, Optional, Sequence, Union

import pandas as pd
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from orchestrator.core.errors import CttError, SpecError
from orchestrator.run.rundir import RunDir, json_text, run_dir_for
from orchestrator.run.process import StopRequest, clear_stop, request_stop, stop_reason, thread_stop
from orchestrator.spec.model import Spec
from orchestrator.engines import check_engine
from orchestrator.spec.loading import merge, nested, parse_spec, read_yaml, spec_to_dict

Scalar = Union[float, int, str, bool]
DASK_STOP_POLL_SECONDS = 1.0  # how often a member on a Dask worker looks for the series' stop
DASK_STOP_WAIT_SECONDS = 60.0  # how long a stopped series waits for its Dask members to stop


class SeriesBlock(BaseModel):
    """The ``series:`` block of a spec file."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    sweep: dict[str, list[Scalar]] = Field(min_length=1)
    mode: Literal["product", "zip"] = "product"


@dataclass(frozen=True)
class Member:
    """One member of a series: its index, the swept values and the validated spec."""

    index: int
    values: dict[str, Scalar]
    spec: Spec


@dataclass
class Series:
    """A validated series: the base spec, the sweep and the members."""

    name: str
    source: str
    sweep: dict[str, list[Scalar]]
    mode: str
    members: list[Member] = field(default_factory=list)

    @property
    def digest(self) -> str:
        from orchestrator.spec.loading import spec_hash

        text = "".join(spec_hash(m.spec) for m in self.members)
        return hashlib.sha256(text.encode()).hexdigest()[:8]


def _combinations(sweep: dict[str, list[Scalar]], mode: str, source: str) -> list[dict[str, Scalar]]:
    keys = list(sweep)
    if mode == "zip":
        lengths = {len(v) for v in sweep.values()}
        if len(lengths) != 1:
            raise SpecError([f"{source}: series.sweep = {dict((k, len(v)) for k, v in sweep.items())}: "
                             "allowed: lists of equal length with mode zip"])
        rows = zip(*sweep.values())
    else:
        rows = itertools.product(*sweep.values())
    return [dict(zip(keys, row)) for row in rows]


def build_series(data: dict[str, Any], source: str, base_dir: Optional[Path] = None,
                 sweep: Optional[dict[str, list[Scalar]]] = None, mode: Optional[str] = None,
                 engine: Optional[str] = None) -> Series:
    """Validate a spec mapping with an optional ``series`` block (``sweep``/``mode`` override it)."""
    data = dict(data)
    block_data = data.pop("series", None)
    block = None
    if block_data is not None:
        try:
            block = SeriesBlock.model_validate(block_data)
        except ValidationError as exc:
            lines = [f"{source}: series.{'.'.join(str(p) for p in e['loc'])} = {e.get('input')!r}: "
                     f"allowed: {e['msg']}" for e in exc.errors()]
            raise SpecError(lines) from None
    final_sweep = dict(block.sweep) if block else {}
    if sweep:
        final_sweep.update(sweep)
    final_mode = mode or (block.mode if block else "product")
    if not final_sweep:
        raise SpecError([f"{source}: series = None: allowed: a series.sweep block in the file, or --sigma3 / --set"])
    if engine:
        data["engine"] = engine
    base = parse_spec(data, source, base_dir)
    base_dict = spec_to_dict(base)
    series = Series(base.name, source, final_sweep, final_mode)
    for i, values in enumerate(_combinations(final_sweep, final_mode, source)):
        update: dict[str, Any] = {"name": f"{base.name[:56]}-m{i + 1:02d}"}
        for key, value in values.items():
            update = merge(update, nested(key, value))
        label = f"{source} (series member {i + 1}: {values})"
        member = parse_spec(merge(base_dict, update), label)
        check_engine(member, label)
        series.members.append(Member(i + 1, values, member))
    return series


def load_series(path: Path, sweep: Optional[dict[str, list[Scalar]]] = None, mode: Optional[str] = None,
                engine: Optional[str] = None) -> Series:
    """Read a series file (YAML: a spec plus an optional ``series:`` block)."""
    path = Path(path)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise SpecError([f"{path}: (top level) = {type(data).__name__}: allowed: a mapping of keys"])
    return build_series(data, str(path), path.parent, sweep, mode, engine)


def run_member_task(spec_data: dict[str, Any], runs_root: str, np: int, timeout: float,
                    force: bool, figures: bool = True, stop_event: Optional[str] = None) -> dict[str, Any]:
    """Run one member (in a thread or on a Dask worker); never raises, reports how it ended.
    ``stop_event``: the name of the series' Dask stop event (:func:`_watch_dask_stop`)."""
    with contextlib.ExitStack() as stack:
        if stop_event:
            request = stack.enter_context(_watch_dask_stop(stop_event))
            if request.event.is_set():  # the series was stopped before this member started
                return {"state": "not started", "reason": request.reason, "run_dir": None, "seconds": 0.0}
        return _run_member(spec_data, runs_root, np, timeout, force, figures)


@contextlib.contextmanager
def _watch_dask_stop(name: str) -> Iterator[StopRequest]:
    """On a Dask worker: while inside, a watcher thread waits on the series' distributed Event
    ``name`` and, when the client sets it (SIGTERM or Ctrl-C there), stops this task's solver with
    the reason the client stored in the Variable of the same name. Only this task's solver: the
    worker may be running other clients' tasks."""
    from dask.distributed import Event, Variable

    request, done = StopRequest(), threading.Event()
    event, reason = Event(name), Variable(name)

    def stopped(wait: float) -> bool:
        if not event.wait(timeout=wait):
            return False
        request.reason = str(reason.get(timeout=5))
        request.event.set()
        return True

    def watch() -> None:
        try:
            while not done.is_set() and not stopped(DASK_STOP_POLL_SECONDS):
                pass
        except Exception:  # the scheduler went away: nothing more to watch
            return

    stopped(0)
    watcher = threading.Thread(target=watch, daemon=True)
    with thread_stop(request):
        if not request.event.is_set():
            watcher.start()
        try:
            yield request
        finally:
            done.set()


def _run_member(spec_data: dict[str, Any], runs_root: str, np: int, timeout: float, force: bool,
                figures: bool) -> dict[str, Any]:
    from orchestrator.api import run_loaded

    spec = Spec.model_validate(spec_data)
    start = time.time()
    try:
        run = run_loaded(spec, Path(runs_root), source=spec.name, quiet=True, np=np, timeout=timeout, force=force,
                         figures=figures)
        status = run.read_status()
        return {"state": status.get("state", "unknown"), "reason": status.get("reason"), "run_dir": str(run.path),
                "seconds": time.time() - start}
    except CttError as exc:
        run_dir = getattr(exc, "run_dir", None)
        return {"state": "failed", "reason": str(exc).splitlines()[0], "run_dir": str(run_dir) if run_dir else None,
                "seconds": time.time() - start}
    except Exception as exc:  # a member must never stop the others
        return {"state": "failed", "reason": f"{type(exc).__name__}: {exc}", "run_dir": None,
                "seconds": time.time() - start}


def _execute(series: Series, runs_root: Path, workers: int, np: int, timeout: float, force: bool,
             dask: Optional[str], quiet: bool, figures: bool) -> list[dict[str, Any]]:
    payloads = [(spec_to_dict(m.spec), str(runs_root.resolve()), np, timeout, force, figures)
                for m in series.members]
    results: list[Optional[dict[str, Any]]] = [None] * len(payloads)
    bar = None
    if not quiet:
        from tqdm import tqdm

        bar = tqdm(total=len(payloads), unit="member", desc=series.name)
    if dask:
        from dask.distributed import Client, Event, Variable, as_completed as dask_completed, wait

        with Client(dask) as client:
            name = f"ctt-stop-{uuid.uuid4().hex}"
            stop, reason = Event(name, client=client), Variable(name, client=client)
            futures = {client.submit(run_member_task, *p, stop_event=name, pure=False): i
                       for i, p in enumerate(payloads)}
            try:
                for future in dask_completed(futures):
                    results[futures[future]] = future.result()
                    if bar:
                        bar.update()
            except KeyboardInterrupt as interrupted:  # stop the solvers on the workers too, and record why
                reason.set(stop_reason(interrupted))
                stop.set()
                # running members stop their solvers within a poll; members not started return at once
                wait(list(futures), timeout=DASK_STOP_WAIT_SECONDS)
                raise
    else:
        with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
            futures = {pool.submit(run_member_task, *p): i for i, p in enumerate(payloads)}
            try:
                for future in as_completed(futures):
                    results[futures[future]] = future.result()
                    if bar:
                        bar.update()
            except KeyboardInterrupt as stop:  # SIGTERM or Ctrl-C reach this thread only: stop the workers' solvers
                request_stop(stop_reason(stop))
                pool.shutdown(wait=True, cancel_futures=True)
                clear_stop()  # every worker has stopped; later runs in this process may start again
                raise
    if bar:
        bar.close()
    return [r for r in results if r is not None]


def member_rows(series: Series, results: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """One row per member: index, name, swept values, state, reason, run dir, summary metrics."""
    rows = []
    for member, result in zip(series.members, results):
        row: dict[str, Any] = {"member": member.index, "name": member.spec.name, "engine": member.spec.engine,
                               "sigma3": member.spec.stages.isotropic.sigma3, **member.values,
                               "state": result["state"], "reason": result.get("reason"),
                               "run_dir": result.get("run_dir")}
        run_dir = result.get("run_dir")
        if result["state"] == "finished" and run_dir:
            run = RunDir(Path(run_dir))
            row.update(run.summary_metrics())
            row["solver_seconds"] = run.read_status().get("solver_seconds")
        rows.append(row)
    return pd.DataFrame(rows)


def check_distinct_directories(series: Series, runs_root: Path) -> None:
    """SpecError (before anything runs) if two members would share one run directory: the same
    spec twice, e.g. ``--set name=a,a``; one directory must never hold two solvers."""
    from orchestrator.spec.loading import spec_hash

    seen: dict[Path, Member] = {}
    for member in series.members:
        path = run_dir_for(runs_root, member.spec.name, spec_hash(member.spec)).path
        if path in seen:
            first = seen[path]
            raise SpecError([f"{series.source}: series members {first.index} ({first.values}) and {member.index} "
                             f"({member.values}) are the same test (run directory {path}): allowed: distinct members"])
        seen[path] = member


def run_series(series: Series, runs_root: Path, *, workers: Optional[int] = None, np: int = 1,
               timeout: float = 6 * 3600.0, force: bool = False, dask: Optional[str] = None,
               quiet: bool = False, figures: bool = True) -> Path:
    """Run every member (missing or failed ones only, unless ``force``); write the series directory.
    ``figures``: False skips each member's plot.png and plot.pdf."""
    workers = workers or os.cpu_count() or 1
    runs_root = Path(runs_root)
    check_distinct_directories(series, runs_root)
    out = runs_root / f"{series.name}-series-{series.digest}"
    out.mkdir(parents=True, exist_ok=True)
    start = time.time()
    results = _execute(series, runs_root, workers, np, timeout, force, dask, quiet, figures)
    table = member_rows(series, results)
    table.to_csv(out / "members.csv", index=False)
    record = {
        "name": series.name, "source": series.source, "sweep": series.sweep, "mode": series.mode,
        "workers": None if dask else workers, "dask": dask, "np": np, "wall_seconds": time.time() - start,
        "members": [{"member": m.index, "values": m.values, **r} for m, r in zip(series.members, results)],
    }
    (out / "series.json").write_text(json_text(record))  # strict JSON: NaN as null
    return out
