"""The glue: spec file -> run directory with results (render, execute, parse, analyse)."""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

import pandas as pd

from . import analysis, plots
from .engines import liggghts, yade
from .engines.common import prepare
from .errors import CttError, SpecError
from .packing import PackingError
from .parsing.liggghts import parse_run
from .rundir import RunDir, run_dir_for
from .runner import (SolverCommand, execute, liggghts_command, solver_version, tail_last_line, version_from_output,
                     yade_command)
from .jsondata import json_safe
from .membrane_setup import membrane_setup
from .spec import Spec
from .specio import merge, load_spec, parse_spec, spec_hash, spec_to_dict

DEFAULT_TIMEOUT = 6 * 3600.0


@dataclass(frozen=True)
class Rendered:
    """A spec and its rendered input files (pure; nothing written yet)."""

    spec: Spec
    spec_hash: str
    files: dict[str, str]
    plan: object


def render_spec(spec: Spec, source: str = "<spec>") -> Rendered:
    """Render all input files of a spec (raises SpecError for an impossible packing)."""
    try:
        plan, packing = prepare(spec)
    except PackingError as exc:
        raise SpecError([f"{source}: sample: {exc}"]) from None
    digest = spec_hash(spec)
    renderer = liggghts.render if spec.engine == "liggghts" else yade.render
    try:
        files = renderer(spec_to_dict(spec), plan, packing, digest, membrane_setup(spec, plan))
    except yade.MappingError as exc:
        raise SpecError([f"{source}: {exc.key} = {exc.value!r}: allowed: {exc.allowed}"]) from None
    return Rendered(spec, digest, files, plan)


def solver_command(engine: str, np: int = 1) -> SolverCommand:
    """How to start the spec's engine (SolverNotFound, with an install hint, if it is missing)."""
    if engine == "liggghts":
        return liggghts_command(liggghts.DECK, np=np)
    if np > 1:
        raise CttError("--np > 1 is for LIGGGHTS (MPI); YADE runs one process")
    return yade_command(yade.SCRIPT)


def with_engine(spec: Spec, engine: Optional[str], source: str) -> Spec:
    """The spec with its engine replaced (validated again, with the same one-line errors)."""
    if engine is None or engine == spec.engine:
        return spec
    return parse_spec(merge(spec_to_dict(spec), {"engine": engine}), source)


def result_warnings(summary: dict) -> list[str]:
    """Warnings about what a finished run's results show (the solver's own are in its stdout)."""
    out = []
    invaded = summary.get("membrane_invaded_spheres_max", 0)
    if invaded:
        out.append(f"CTT_WARNING membrane: up to {invaded} free membrane spheres sank more than one grain diameter "
                   "into the sample (the bonded lattice opened under the cell pressure: stiffer bonds, smaller "
                   "membrane spheres or a lower sigma3; README, flexible membrane)")
    return out


def finish(run: RunDir) -> tuple[pd.DataFrame, dict]:
    """Parse a run directory and write results.csv, summary.json and plot.png."""
    table = parse_run(run.path)
    table.to_csv(run.path / "results.csv", index=False)
    summary = analysis.summarize(table)
    (run.path / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plots.save_test_plot(table, run.path / "plot.png", run.path.name)
    from .parsing.membrane import has_membrane, membrane_profiles, membrane_summary, membrane_table

    if has_membrane(run.path):
        own = membrane_table(run.path, table)
        own.to_csv(run.path / "membrane.csv", index=False)
        membrane_profiles(run.path, table).to_csv(run.path / "membrane_profile.csv", index=False)
        summary.update(membrane_summary(own, summary))
        (run.path / "summary.json").write_text(json.dumps(json_safe(summary), indent=2) + "\n")
    return table, summary


def _progress_callback(run: RunDir, target: float, quiet: bool) -> tuple[Optional[Callable[[], None]], Callable[[], None]]:
    if quiet:
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=round(100 * target, 2), unit="% εa", desc=run.path.name, leave=True)
    h0: list[float] = []

    def poll() -> None:
        if not h0:
            text = (run.path / "stdout.txt").read_text(errors="replace") if (run.path / "stdout.txt").exists() else ""
            marker = text.find("CTT_STAGE shear h0 ")
            if marker < 0:
                return
            h0.append(float(text[marker:].split()[3]))
        line = tail_last_line(run.path / "table_shear.txt")
        if not line or line.startswith("step"):
            return
        parts = line.split()
        eps = (h0[0] - (float(parts[1]) - float(parts[2]))) / h0[0]
        bar.n = round(min(100 * target, 100 * eps), 2)
        bar.refresh()

    return poll, bar.close


def run_spec(spec_path: Path, runs_root: Path, *, engine: Optional[str] = None, force: bool = False,
             quiet: bool = False, np: int = 1, timeout: float = DEFAULT_TIMEOUT) -> RunDir:
    """Validate, render, run and analyse one spec; a finished identical run is reused.

    ``engine`` overrides the spec's engine (the run directory's hash changes with it).
    """
    spec = with_engine(load_spec(spec_path), engine, str(spec_path))
    return run_loaded(spec, runs_root, source=str(spec_path), force=force, quiet=quiet, np=np, timeout=timeout)


def run_loaded(spec: Spec, runs_root: Path, *, source: str = "<spec>", force: bool = False, quiet: bool = False,
               np: int = 1, timeout: float = DEFAULT_TIMEOUT) -> RunDir:
    """Render, run and analyse a validated spec (see :func:`run_spec`)."""
    rendered = render_spec(spec, source)
    command = solver_command(spec.engine, np)  # SolverNotFound before any directory exists
    run = run_dir_for(runs_root, spec.name, rendered.spec_hash)
    if run.is_finished() and not force:
        if run.inputs_match(rendered.files):
            return run
        # same spec, different inputs: this ctt renders it differently, so the old numbers are stale
        old = run.set_aside()
        print(f"ctt: {run.path.name} was made by another version of ctt; kept as {old.name}, running again",
              file=sys.stderr)
    run.write_inputs(rendered.files, spec_to_dict(spec))
    run.write_status(state="running", engine=spec.engine, solver_version=None,
                     spec_hash=rendered.spec_hash, np=np, created=time.time())
    poll, close = _progress_callback(run, spec.stages.shear.target_axial_strain, quiet)
    wall_start = time.perf_counter()
    try:
        solver_seconds = execute(run, command, timeout, on_poll=poll)
    finally:
        close()
    try:
        _, summary = finish(run)
    except CttError as exc:
        run.write_status(state="failed", reason=f"parsing failed: {exc}")
        raise
    stdout = (run.path / "stdout.txt").read_text(errors="replace")
    # the version the solver printed as it started (asking it again would cost a second launch)
    version = version_from_output(spec.engine, stdout) or solver_version(spec.engine)
    run.write_status(solver_version=version)
    warnings = [line.strip() for line in stdout.splitlines() if line.startswith(("CTT_WARNING", "WARNING"))]
    warnings += result_warnings(summary)
    run.write_status(state="finished", reason=None, solver_seconds=solver_seconds, warnings=warnings,
                     total_seconds=time.perf_counter() - wall_start)
    return run
