"""A run's results from its solver outputs: parse, summarize, write (``ctt run`` and ``ctt summarize``).

- :func:`parse_outputs`: the solver's files -> the canonical table (and, with a membrane, its
  own tables); ParseError when there is nothing to summarize;
- :func:`summarize_run`: the tables -> ``summary.json``'s numbers (the test's metrics, whether it
  reached its target strain, the membrane's figures);
- :func:`write_results`: results.csv, membrane.csv and membrane_profile.csv, plot.png and
  summary.json into the run directory (each atomically; JSON without bare NaN).

:func:`finish` is the three in turn. It sits above parse, analysis and report (it draws the plot),
beside :mod:`orchestrator.api`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Optional

import pandas as pd

from orchestrator.analysis import curves as analysis
from orchestrator.core.errors import CttError, ParseError, shown
from orchestrator.engines.contract import DONE
from orchestrator.parse.outputs import run_engine
from orchestrator.parse.table import parse_run
from orchestrator.report import plots
from orchestrator.run.rundir import (BONDS_CSV, MEMBRANE_CSV, MEMBRANE_PROFILE_CSV, PLOT, PLOT_PDF, RESULTS,
                                     RESULTS_PARQUET, SPEC, SUMMARY, RunDir)

#: what a damaged or foreign directory makes the parser or the analysis raise
_DAMAGED = (OSError, ValueError, KeyError, TypeError, IndexError)


@dataclass(frozen=True)
class Outputs:
    """A run's parsed outputs: the canonical table and, with a flexible membrane, the membrane's
    own table per shear row (membrane.csv) and its radius profiles (membrane_profile.csv)."""

    table: pd.DataFrame
    membrane: Optional[pd.DataFrame] = None
    membrane_profile: Optional[pd.DataFrame] = None
    #: bonds between grains (spec contact.bond): bonds.csv, and the number installed
    bonds: Optional[pd.DataFrame] = None
    bonds_installed: int = 0


def _no_shear(run: RunDir) -> ParseError:
    return ParseError(f"{run.path}: no shear rows: the test did not reach the shear stage")


def _damaged(run: RunDir, exc: BaseException) -> ParseError:
    return ParseError(f"{run.path}: cannot be summarized: {type(exc).__name__}: {shown(str(exc))}")


def parse_outputs(run: RunDir) -> Outputs:
    """Parse the solver's outputs; ParseError (nothing written) when they cannot be read or hold
    no shear rows, so a good summary is never replaced by an error record."""
    from orchestrator.parse.bonds import bond_table, has_bonds, installed_bonds
    from orchestrator.parse.membrane import has_membrane, membrane_profiles, membrane_table

    try:
        engine = run_engine(run.path)  # read once, for every parser below
        table = parse_run(run.path, engine)
        if analysis.shear_rows(table).empty:
            raise _no_shear(run)
    except CttError:
        raise
    except _DAMAGED as exc:
        raise _damaged(run, exc) from None
    bonds, installed = None, 0
    if has_bonds(run.path):
        try:
            bonds, installed = bond_table(run.path, table), installed_bonds(run.path)
        except CttError:
            raise
        except _DAMAGED as exc:
            raise _damaged(run, exc) from None
    if not has_membrane(run.path):
        return Outputs(table, bonds=bonds, bonds_installed=installed)
    return Outputs(table, membrane_table(run.path, table, engine), membrane_profiles(run.path, table), bonds, installed)


def summarize_run(run: RunDir, outputs: Outputs, stdout: Optional[str] = None) -> dict[str, Any]:
    """summary.json's content: the test's metrics (:func:`orchestrator.analysis.curves.summarize`),
    how far the shear got against the spec's target strain, and the membrane's figures.
    ``stdout``: the solver's stdout if the caller has read it already."""
    from orchestrator.parse.membrane import membrane_summary

    try:
        summary = analysis.summarize(outputs.table)
    except _DAMAGED as exc:
        raise _damaged(run, exc) from None
    if "error" in summary:
        raise _no_shear(run)
    summary.update(analysis.completion(outputs.table, target_strain(run), shear_done(run, stdout)))
    summary.update(unload_reload_summary(outputs.table))
    summary.update(generation_overlap(run))
    summary.update(generation_stress(outputs.table, run))
    if outputs.membrane is not None:
        summary.update(membrane_summary(outputs.membrane, summary))
    if outputs.bonds is not None:
        from orchestrator.parse.bonds import bond_summary

        summary.update(bond_summary(outputs.bonds, outputs.bonds_installed))
    return self_described(run, summary)


#: summary.json's layout: flat metrics, then ``complete``, ``conditions`` and ``units``
SUMMARY_SCHEMA = "ctt-summary-2"


def self_described(run: RunDir, metrics: dict[str, Any]) -> dict[str, Any]:
    """The metrics with what a reader needs to take them alone: ``complete`` (the shear stage
    ran to its target strain), the test's ``conditions`` (σ3, engine and versions, grains,
    initial porosity, inertia number and strain rate, target and reached strain) and the
    ``units`` of every value (orchestrator.analysis.units)."""
    from orchestrator.analysis.units import units_of

    conditions = conditions_of(run, metrics)
    return {"schema": SUMMARY_SCHEMA, **metrics, "complete": bool(metrics.get("reached_target_strain")),
            "conditions": conditions, "units": units_of([*metrics, "complete", *conditions])}


def conditions_of(run: RunDir, metrics: dict[str, Any]) -> dict[str, Any]:
    """The conditions of the test in ``run`` (each None where the run directory cannot tell)."""
    from orchestrator import __version__
    from orchestrator.engines.contract import PLAN_JSON

    out: dict[str, Any] = dict.fromkeys(("sigma3", "engine", "solver_version", "boundary", "n_grains",
                                         "inertia_number", "strain_rate"))
    out.update(ctt_version=__version__, porosity_initial=metrics.get("porosity_initial"),
               target_axial_strain=metrics.get("target_axial_strain"), eps_a_reached=metrics.get("eps_a_reached"))
    try:
        spec = run.spec_data()
        out.update(sigma3=float(spec["stages"]["isotropic"]["sigma3"]), engine=spec.get("engine"),
                   boundary=spec["boundary"]["type"])
    except (CttError, KeyError, TypeError, ValueError):
        pass
    try:
        plan = json.loads((run.path / PLAN_JSON).read_text())
        out.update(n_grains=int(plan["n_particles"]), inertia_number=plan.get("inertia_number"),
                   strain_rate=plan.get("strain_rate"))
    except (OSError, KeyError, TypeError, ValueError):
        pass
    out["solver_version"] = run.read_status().get("solver_version")
    return out


def generation_overlap(run: RunDir) -> dict[str, Any]:
    """The grains' largest and mean overlap at the end of generation (generated.dump), as
    fractions of the pair's mean diameter (orchestrator.analysis.overlap); nothing without the
    dump."""
    from orchestrator.analysis.overlap import overlap_stats
    from orchestrator.engines.contract import GENERATED_DUMP, PLAN_JSON
    from orchestrator.parse.dumps import read_dump

    dump = run.path / GENERATED_DUMP
    if not dump.exists():
        return {}
    try:
        grains = read_dump(dump)
        plan = json.loads((run.path / PLAN_JSON).read_text())
    except _DAMAGED:
        return {}
    grains = grains[grains["step"] == grains["step"].max()]
    box = plan.get("box") or []
    cell = (box[1], box[3], box[5]) if plan.get("boundary") == "periodic" and len(box) == 6 else None
    stats = overlap_stats(grains[["x", "y", "z"]].to_numpy(), grains["radius"].to_numpy(), cell)
    return {"generation_max_overlap": stats["max_overlap"], "generation_mean_overlap": stats["mean_overlap"]}


def generation_stress(table: pd.DataFrame, run: RunDir) -> dict[str, Any]:
    """The largest of σa and σr over σ3 at the first row of the isotropic stage: how hard the
    generation left the grains pressed against the boundary (1 is σ3 already; seed 000 as given
    starts at 36)."""
    rows = table[table["stage"] == "isotropic"]
    try:
        sigma3 = float(run.spec_data()["stages"]["isotropic"]["sigma3"])
    except (CttError, KeyError, TypeError, ValueError):
        return {}
    if rows.empty or not sigma3 > 0:
        return {}
    first = rows.iloc[0]
    return {"generation_stress_ratio": float(max(first["sigma_a"], first["sigma_r"]) / sigma3)}


def unload_reload_summary(table: pd.DataFrame) -> dict[str, Any]:
    """E and ν of the shear stage's unload–reload loop (seed 003 Eqs. 1–2, with the sign of Eq. 2
    corrected: orchestrator.analysis.elastic): the secant over the loop's top and bottom, and the
    least-squares slopes over both branches; nothing without a loop."""
    from orchestrator.analysis.elastic import unload_reload

    loop = unload_reload(table)
    if loop is None:
        return {}
    return {"ur_youngs_modulus_secant": loop.youngs_modulus_secant, "ur_poisson_ratio_secant": loop.poisson_ratio_secant,
            "ur_youngs_modulus_combined": loop.youngs_modulus_combined,
            "ur_poisson_ratio_combined": loop.poisson_ratio_combined,
            "ur_eps_a_top": loop.eps_a_top, "ur_eps_a_bottom": loop.eps_a_bottom, "ur_closed": loop.closed}


def write_results(run: RunDir, outputs: Outputs, summary: dict[str, Any], figures: bool = True) -> None:
    """Write results.csv, the membrane's tables, plot.png and plot.pdf (unless ``figures`` is
    False) and summary.json (in this order, each atomically; summary.json last, so that it is there
    only with the files it summarizes)."""
    files: dict[str, str | bytes] = {RESULTS: outputs.table.to_csv(index=False)}
    parquet = parquet_bytes(outputs.table)
    if parquet is not None:
        files[RESULTS_PARQUET] = parquet
    if outputs.membrane is not None:
        files[MEMBRANE_CSV] = outputs.membrane.to_csv(index=False)
    if outputs.membrane_profile is not None:
        files[MEMBRANE_PROFILE_CSV] = outputs.membrane_profile.to_csv(index=False)
    if outputs.bonds is not None:
        files[BONDS_CSV] = outputs.bonds.to_csv(index=False)
    if figures:
        drawn = plots.figure_files(outputs.table, plots.plot_title(run.path.name, plot_conditions(summary)))
        files[PLOT], files[PLOT_PDF] = drawn["png"], drawn["pdf"]
    for name, data in files.items():
        run.write_file(name, data)
    run.write_json(SUMMARY, summary)


def parquet_bytes(table: pd.DataFrame) -> Optional[bytes]:
    """The table as Parquet, or None without pyarrow (CSV is always written)."""
    import importlib.util
    import io

    if importlib.util.find_spec("pyarrow") is None:
        return None
    buffer = io.BytesIO()
    table.to_parquet(buffer, index=False, engine="pyarrow")
    return buffer.getvalue()


def plot_conditions(summary: dict[str, Any]) -> dict[str, Any]:
    """What the plot's title gives of the test (summary.json's conditions): σ3, engine, grain
    count, initial porosity, inertia number (each None when the run directory cannot tell)."""
    c = summary.get("conditions") or {}
    return {"porosity": c.get("porosity_initial"), "sigma3": c.get("sigma3"), "engine": c.get("engine"),
            "inertia_number": c.get("inertia_number"), "grains": c.get("n_grains")}


def finish(run: RunDir, stdout: Optional[str] = None, figures: bool = True) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Parse a run directory and write results.csv, summary.json and plot.png (and, with a
    membrane, membrane.csv and membrane_profile.csv); return the table and the summary. Without
    ``figures`` no plot.png and plot.pdf (the runs of a diagnosis: `ctt summarize RUN` draws them).

    Raises ParseError (and writes nothing) when the run has no shear rows to summarize.
    """
    outputs = parse_outputs(run)
    summary = summarize_run(run, outputs, stdout)
    write_results(run, outputs, summary, figures)
    return outputs.table, summary


def target_strain(run: RunDir) -> float:
    """The target axial strain, from the run's normalized spec.yaml (ParseError naming it otherwise)."""
    data = run.spec_data()
    try:
        return float(data["stages"]["shear"]["target_axial_strain"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ParseError(f"{run.path / SPEC}: unreadable (no stages.shear.target_axial_strain: "
                         f"{type(exc).__name__}): not a ctt run directory?") from None


def shear_done(run: RunDir, stdout: Optional[str] = None) -> bool:
    """Whether the solver printed the end of its shear stage (both engines print ``CTT_DONE``);
    ``stdout``: its text if the caller has read it already."""
    if stdout is None:
        stdout = run.stdout() or ""
    return any(line.startswith(DONE) for line in stdout.splitlines())
