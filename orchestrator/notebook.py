"""ctt from Python (notebooks, scripts): run a test, a series or a comparison and get objects.

    import orchestrator.notebook as ctt

    run = ctt.run("configs/smoke.yaml", stages__isotropic__sigma3=2.0e5)   # or a dict, or a Spec
    run.table            # results.csv as a DataFrame (SI, compression positive)
    run.summary          # summary.json (metrics, conditions, units)
    run.status           # status.json (state, reason, solver version, times)
    run.plot()           # the four-panel figure (matplotlib Figure)

    series = ctt.series("configs/smoke.yaml", {"stages.isotropic.sigma3": [1e5, 2e5]})
    series.table, series.runs, series.plot()
    ctt.compare([series.runs[0], series.runs[1]], out="/tmp/cmp").table

(``orchestrator.run`` is the run-directory layer, so the API is its own module.) Overrides: keyword arguments whose name spells a spec key path with ``__`` for the dots
(``stages__shear__inertia_number=5e-4``), or a top-level key with a mapping, merged into the
spec. The result is validated again, as a spec file would be: a bad value raises SpecError with
the one-line message ``ctt validate`` prints. Everything goes through the same functions as the
CLI: run directories are reused when finished, set aside when stale.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Sequence, Union

import pandas as pd

from orchestrator.api import DEFAULT_TIMEOUT, run_loaded
from orchestrator.run.rundir import RunDir
from orchestrator.spec.loading import merge, nested, parse_spec, read_yaml, spec_to_dict
from orchestrator.spec.model import Spec

SpecLike = Union[str, Path, dict, Spec]


def spec_data(spec: SpecLike, overrides: dict[str, Any]) -> tuple[dict[str, Any], str, Optional[Path]]:
    """(the spec's data with ``overrides`` merged in, its source name, the folder its paths are
    relative to)."""
    if isinstance(spec, Spec):
        data, source, base = spec_to_dict(spec), spec.name, None
    elif isinstance(spec, dict):
        data, source, base = dict(spec), "<dict>", None
    else:
        path = Path(spec)
        data, source, base = read_yaml(path), str(path), path.parent
    for key, value in overrides.items():
        data = merge(data, nested(key.replace("__", "."), value))
    return data, source, base


@dataclass(frozen=True)
class Run:
    """A run directory, read on demand (its files can change while a run is under way)."""

    path: Path

    @property
    def name(self) -> str:
        return self.path.name

    @property
    def table(self) -> pd.DataFrame:
        """results.csv: one row per output step of every stage (docs/outputs.md)."""
        return RunDir(self.path).results()

    @property
    def summary(self) -> dict[str, Any]:
        return RunDir(self.path).summary()

    @property
    def status(self) -> dict[str, Any]:
        return RunDir(self.path).read_status()

    def plot(self) -> Any:
        """The test's four panels (q–εa with the peak, εv–εa, σ1/σ3, p–q) as a matplotlib Figure."""
        from orchestrator.report import plots
        from orchestrator.results import plot_conditions

        return plots.lab_figure(self.table, plots.plot_title(self.name, plot_conditions(self.summary)))

    def vtk(self, out: Optional[Path] = None) -> list[Path]:
        """Write the ParaView/OVITO files (orchestrator.report.vtk); the .pvd files."""
        from orchestrator.report.vtk import write_vtk

        return write_vtk(self.path, out)

    def __repr__(self) -> str:
        status = self.status
        return f"Run({str(self.path)!r}, state={status.get('state')!r}, engine={status.get('engine')!r})"


def open_run(path: Union[str, Path]) -> Run:
    """The run at ``path`` (ParseError naming it if it is not a run directory)."""
    from orchestrator.core.errors import ParseError
    from orchestrator.run.rundir import STATUS

    path = Path(path)
    if not (path / STATUS).is_file():
        raise ParseError(f"{path}: not a ctt run directory (no {STATUS})")
    return Run(path)


def run(spec: SpecLike, *, runs_dir: Union[str, Path] = "runs", engine: Optional[str] = None, force: bool = False,
        quiet: bool = True, np: int = 1, timeout: float = DEFAULT_TIMEOUT, **overrides: Any) -> Run:
    """Validate, run and summarize one test (as ``ctt run``); a finished identical run is reused."""
    if engine is not None:
        overrides["engine"] = engine
    data, source, base = spec_data(spec, overrides)
    loaded = parse_spec(data, source, base)
    return Run(run_loaded(loaded, Path(runs_dir), source=source, force=force, quiet=quiet, np=np,
                          timeout=timeout).path)


@dataclass(frozen=True)
class SeriesResult:
    """A finished series: its folder (members.csv, series.json) and its members' runs."""

    path: Path
    runs: list[Optional[Run]] = field(default_factory=list)  # None for a member that did not finish

    @property
    def table(self) -> pd.DataFrame:
        """members.csv: one row per member (swept values, state, summary metrics)."""
        return pd.read_csv(self.path / "members.csv")

    def plot(self) -> Any:
        """q–εa of every finished member on one axis, labelled by member and σ3."""
        from orchestrator.report.plots import plot_stress_strain, pyplot

        plt = pyplot()
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for row, member in zip(self.table.itertuples(), self.runs):
            if member is not None:
                plot_stress_strain(member.table, ax, label=f"member {row.member} (σ3 = {row.sigma3 / 1e3:g} kPa)")
        ax.legend()
        return fig


def series(spec: SpecLike, sweep: dict[str, Sequence[Any]], *, mode: str = "product",
           runs_dir: Union[str, Path] = "runs", workers: Optional[int] = None, quiet: bool = True,
           **overrides: Any) -> SeriesResult:
    """Run a sweep of spec values (as ``ctt series``: dotted keys, ``product`` or ``zip``)."""
    from orchestrator.series.sweep import build_series, run_series

    data, source, base = spec_data(spec, overrides)
    built = build_series(data, source, base, {k: list(v) for k, v in sweep.items()}, mode)
    out = run_series(built, Path(runs_dir), workers=workers, quiet=quiet)
    table = pd.read_csv(out / "members.csv")
    runs = [Run(Path(d)) if s == "finished" and isinstance(d, str) else None
            for s, d in zip(table["state"], table["run_dir"])]
    return SeriesResult(out, runs)


@dataclass(frozen=True)
class Comparison:
    """A written comparison report (report.html, report.json) and its metric table."""

    path: Path
    report: dict[str, Any]

    @property
    def table(self) -> pd.DataFrame:
        """One row per (metric, run): value, the reference's, and their differences."""
        return pd.DataFrame(self.report["metrics"])

    @property
    def html(self) -> Path:
        return self.path / "report.html"


def compare(runs: Sequence[Union[Run, str, Path]], *, out: Union[str, Path] = "compare",
            measured: Sequence[Union[str, Path]] = ()) -> Comparison:
    """Compare runs (the first is the reference) and measured files, as ``ctt compare``."""
    from orchestrator.report.compare import build_report

    paths = [r.path if isinstance(r, Run) else Path(r) for r in runs]
    return Comparison(Path(out), build_report(paths, [Path(m) for m in measured], Path(out)))
