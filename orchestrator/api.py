"""The glue: spec file -> run directory with results (render, execute, parse, analyse).

Parsing, summarizing and writing a run's results is :mod:`orchestrator.results`; ``finish`` is
imported from there (and stays importable from here).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

from orchestrator.plan import plausibility
from orchestrator.engines import MappingError, SolverCommand, check_engine, engine as engine_adapter
from orchestrator.plan.prepare import prepare
from orchestrator.core.errors import CttError, SpecError, WriteFailed, printable
from orchestrator.plan.packing import PackingError
from orchestrator.run.rundir import RunDir, now_iso, run_dir_for
from orchestrator.run.lock import recover_interrupted, run_lock
from orchestrator.run.process import check_stop, describe_failure, execute
from orchestrator.plan.membrane import membrane_setup
from orchestrator.parse.stall import describe as describe_stall, last_state
from orchestrator.results import finish
from orchestrator.spec.model import Spec
from orchestrator.core.templating import template_source
from orchestrator.spec.loading import merge, load_spec, parse_spec, spec_hash, spec_to_dict

DEFAULT_TIMEOUT = 6 * 3600.0


@dataclass(frozen=True)
class Rendered:
    """A spec and its rendered input files (pure; nothing written yet)."""

    spec: Spec
    spec_hash: str
    files: dict[str, str]
    plan: object
    #: where the templates came from: "shipped", or the override folder and its digest
    templates: str = "shipped"


def render_spec(spec: Spec, source: str = "<spec>") -> Rendered:
    """Render all input files of a spec: the one check of everything a run needs, used by
    ``ctt validate`` as by ``ctt run`` (SpecError for an implausible spec, an impossible packing
    or a bad packing file)."""
    plausibility.check_spec(spec, source)
    check_engine(spec, source)
    try:
        plan, packing = prepare(spec)
    except PackingError as exc:
        raise SpecError([printable(f"{source}: sample.generation: {exc}")]) from None
    plausibility.check_plan(spec, plan, source)
    digest = spec_hash(spec)
    templates = template_source()
    if templates.override is not None:  # other templates, other inputs: another run directory
        digest = hashlib.sha256(f"{digest}:{templates.digest}".encode()).hexdigest()[:8]
    try:
        files = engine_adapter(spec.engine).render(spec_to_dict(spec), plan, packing, digest, membrane_setup(spec, plan))
    except MappingError as exc:
        raise SpecError([exc.refusal.line(source)]) from None
    return Rendered(spec, digest, files, plan, templates.describe())


def solver_command(engine: str, np: int = 1) -> SolverCommand:
    """How to start the spec's engine (SolverNotFound, with an install hint, if it is missing)."""
    return engine_adapter(engine).command(np)


def with_engine(spec: Spec, engine: Optional[str], source: str) -> Spec:
    """The spec with its engine replaced (validated again, with the same one-line errors)."""
    if engine is None or engine == spec.engine:
        return spec
    return parse_spec(merge(spec_to_dict(spec), {"engine": engine}), source)


def result_warnings(summary: dict) -> list[str]:
    """Warnings about what a finished run's results show (the solver's own are in its stdout)."""
    out = []
    from orchestrator.analysis.overlap import OVERLAP_WARNING, STRESS_WARNING

    overlap = summary.get("generation_max_overlap") or 0.0
    pressed = summary.get("generation_stress_ratio") or 0.0
    if overlap > OVERLAP_WARNING or pressed > STRESS_WARNING:
        out.append(f"CTT_WARNING generation: at its end the grains overlapped by up to {100 * overlap:.1f} % of their "
                   f"diameter and pressed on the boundary with {pressed:.3g} times sigma3: the sample was packed "
                   "beyond what its container admits (fewer grains, a higher porosity, or a consolidated packing "
                   "file; docs/method.md, densification)")
    from orchestrator.analysis.curves import INITIAL_FIT_POINTS

    points = summary.get("initial_fit_points")
    if isinstance(points, int) and points < INITIAL_FIT_POINTS:
        out.append(f"CTT_WARNING initial modulus: fitted on {points} rows only (at least {INITIAL_FIT_POINTS} wanted): "
                   "q passed a quarter of its peak within them, and the first rows of shear come at most one per "
                   "control interval (a lower stages.shear.inertia_number or a shorter boundary.control_time gives "
                   "more)")
    invaded = summary.get("membrane_invaded_spheres_max", 0)
    if invaded:
        out.append(f"CTT_WARNING membrane: up to {invaded} free membrane spheres sank more than one grain diameter "
                   "into the sample (the bonded lattice opened under the cell pressure: stiffer bonds, smaller "
                   "membrane spheres or a lower sigma3; docs/method.md, flexible membrane)")
    return out


def _say(line: str) -> None:
    """One line for the user on stderr (never fails: the terminal may be gone)."""
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _progress_callback(run: RunDir, target: float, quiet: bool) -> tuple[Optional[Callable[[], None]], Callable[[], None]]:
    if quiet:
        return None, lambda: None
    from orchestrator.run.progress import ProgressBar

    bar = ProgressBar(run.path.name, target, run.path)
    return bar.poll, bar.close


def run_spec(spec_path: Path, runs_root: Path, *, engine: Optional[str] = None, force: bool = False,
             quiet: bool = False, np: int = 1, timeout: float = DEFAULT_TIMEOUT) -> RunDir:
    """Validate, render, run and analyse one spec; a finished identical run is reused.

    ``engine`` overrides the spec's engine (the run directory's hash changes with it).
    """
    spec = with_engine(load_spec(spec_path), engine, str(spec_path))
    return run_loaded(spec, runs_root, source=str(spec_path), force=force, quiet=quiet, np=np, timeout=timeout)


def run_loaded(spec: Spec, runs_root: Path, *, source: str = "<spec>", force: bool = False, quiet: bool = False,
               np: int = 1, timeout: float = DEFAULT_TIMEOUT, wait: bool = True, figures: bool = True) -> RunDir:
    """Render, run and analyse a validated spec (see :func:`run_spec`; ``figures``: False skips
    plot.png and plot.pdf, as a diagnosis does for its many runs).

    The run directory is locked while ctt works in it: another ctt on the same spec waits for it
    (or, with ``wait=False``, RunBusy). A directory that is not reused (failed, interrupted, made
    by another ctt, or ``force``) is kept as ``<dir>.old-N`` and the test starts in a new one.
    """
    rendered = render_spec(spec, source)
    command = solver_command(spec.engine, np)  # SolverNotFound before any directory exists
    run = run_dir_for(runs_root, spec.name, rendered.spec_hash)
    try:
        with run_lock(run, wait=wait, on_wait=_say, should_stop=check_stop):
            return _run_locked(run, spec, rendered, command, force=force, quiet=quiet, np=np, timeout=timeout,
                               figures=figures)
    except OSError as exc:
        raise WriteFailed(f"{describe_failure(exc)} (run directory kept: {run.path})") from None


def _fresh_directory(run: RunDir, rendered: Rendered, force: bool) -> bool:
    """Make ``run`` a new empty directory, setting aside what was there; False: reuse the finished run."""
    recover_interrupted(run)  # a run left 'running' by a dead ctt: failed (interrupted), set aside below
    if not os.path.lexists(run.path):
        run.create()
        return True
    status = run.read_status()
    finished = status.get("state") == "finished" and run.path.is_dir() and not run.path.is_symlink()
    if finished and not force and run.inputs_match(rendered.files):
        return False
    if finished:
        why = "--force" if force else "made by another version of ctt, so its numbers are stale"
    else:
        why = f"{status.get('state') or 'no status'}: {status.get('reason') or 'unknown reason'}"
    old = run.set_aside()
    _say(f"ctt: {run.path.name} ({why}) kept as {old.name}; running again")
    run.create()
    return True


def _run_locked(run: RunDir, spec: Spec, rendered: Rendered, command: SolverCommand, *, force: bool, quiet: bool,
                np: int, timeout: float, figures: bool) -> RunDir:
    if not _fresh_directory(run, rendered, force):
        return run
    close: Callable[[], None] = lambda: None
    try:
        run.reserve_space()
        run.write_inputs(rendered.files, spec_to_dict(spec))
        run.write_status(state="running", engine=spec.engine, solver_version=None, spec_hash=rendered.spec_hash,
                         templates=rendered.templates, np=np, created=now_iso(), ctt_pid=os.getpid())
        poll, close = _progress_callback(run, spec.stages.shear.target_axial_strain, quiet)
        wall_start = time.perf_counter()
        solver_seconds = execute(run, command, timeout, on_poll=poll)
        close()
        stdout = run.stdout() or ""
        # the version the solver printed as it started (asking it again would cost a second launch),
        # recorded before the summary, whose conditions give it
        adapter = engine_adapter(spec.engine)
        version = adapter.version_from_output(stdout) or adapter.solver_version()
        run.write_status(solver_version=version)
        try:
            _, summary = finish(run, stdout, figures)
        except CttError as exc:
            run.write_status(state="failed", reason=f"parsing failed: {exc}")
            raise
        warnings = [line.strip() for line in stdout.splitlines() if line.startswith(("CTT_WARNING", "WARNING"))]
        warnings += result_warnings(summary)
        run.write_status(state="finished", reason=None, solver_seconds=solver_seconds,
                         warnings=warnings, total_seconds=time.perf_counter() - wall_start)
        return run
    except BaseException as exc:
        close()
        if run.state() == "running":  # the solver's own failures are recorded by execute
            with contextlib.suppress(OSError):
                run.write_status(state="failed", reason=describe_failure(exc))
        with contextlib.suppress(OSError):  # where it stood: stage, stresses, stop test (parse.stall)
            run.write_status(last_state=describe_stall(last_state(run.path)) or None)
        raise
    finally:
        run.release_reserve()
