"""Command line: ctt validate | render | run | series | report | packing | compare | summarize | synth | diagnose."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

from orchestrator.cli import types as T
from orchestrator.core.errors import CttError, SpecError, WriteFailed, printable
from orchestrator.engines import ENGINE_NAMES
from orchestrator.run.process import Terminated, describe_failure, sigterm_stops_solvers


class _Version(argparse.Action):
    """``ctt --version``: ctt's version and each solver's, as ctt would run it (or how to install it)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print("\n".join(version_lines()))
        parser.exit(0)


def version_lines() -> list[str]:
    """One line for ctt, one per engine: its version, or that it is not installed."""
    from orchestrator import __version__
    from orchestrator.engines import engine
    from orchestrator.core.errors import SolverNotFound

    lines = [f"ctt {__version__} (Python {sys.version.split()[0]})"]
    for name in ENGINE_NAMES:
        adapter = engine(name)
        try:
            path = adapter.find()
        except SolverNotFound as exc:
            lines.append(f"{name}: not found: {str(exc).splitlines()[0]}")
            continue
        lines.append(f"{name}: {adapter.solver_version()} ({path})")
    return lines


def _cmd_validate(args: argparse.Namespace) -> int:
    """Every check ctt run makes before its solver starts (the same function: render_spec)."""
    paths = [Path(p) for p in args.spec]
    specs = [q for p in paths for q in (sorted(p.glob("*.yaml")) if p.is_dir() else [p])]
    failed = 0
    for path in specs:
        try:
            print(printable(_validate_one(path)))
        except SpecError as exc:
            failed += 1
            for line in exc.lines:
                print(printable(line), file=sys.stderr)
    return 2 if failed else 0


def _validate_one(path: Path) -> str:
    """Validate and render one spec or series file; the line to print (SpecError otherwise)."""
    from orchestrator.api import render_spec
    from orchestrator.series.sweep import build_series
    from orchestrator.spec.loading import parse_spec, read_yaml

    data = read_yaml(path)
    if isinstance(data, dict) and "series" in data:
        series = build_series(data, str(path), path.parent)
        for member in series.members:
            render_spec(member.spec, f"{path} (series member {member.index}: {member.values})")
        return f"{path}: valid series ({series.name}, {len(series.members)} members)"
    spec = parse_spec(data, str(path), path.parent)
    rendered = render_spec(spec, str(path))
    return f"{path}: valid ({spec.name}, engine {spec.engine}, {rendered.plan.n_particles} grains)"


def _cmd_schema(args: argparse.Namespace) -> int:
    from orchestrator.spec.schema import render

    sys.stdout.write(render())
    return 0


def _cmd_init(args: argparse.Namespace) -> int:
    from orchestrator.spec.schema import write_starting_spec

    out = Path(args.out) if args.out else Path(f"{args.name}.yaml")
    write_starting_spec(out, args.name, args.engine, args.boundary)
    print(f"wrote {out}: edit it, check it with `ctt validate {out}`, run it with `ctt run {out}`")
    return 0


def _cmd_vtk(args: argparse.Namespace) -> int:
    from orchestrator.report.vtk import write_vtk

    for pvd in write_vtk(Path(args.run_dir), Path(args.out) if args.out else None):
        print(f"wrote {pvd} ({pvd.read_text().count('<DataSet ')} snapshots)")
    print("open the .pvd files in ParaView (grains: Point Gaussian, scale by radius) or OVITO")
    return 0


def _cmd_render(args: argparse.Namespace) -> int:
    from orchestrator.api import render_spec
    from orchestrator.spec.loading import load_spec, spec_to_dict
    from orchestrator.run.rundir import RunDir

    spec = load_spec(args.spec)
    rendered = render_spec(spec, str(args.spec))
    RunDir(Path(args.out)).write_inputs(rendered.files, spec_to_dict(spec))
    print(f"rendered {len(rendered.files)} files into {args.out} (spec hash {rendered.spec_hash})")
    return 0


def _figure(value: object, scale: float, digits: int, unit: str) -> str:
    """A summary number for the terminal; 'n/a' where the summary could not compute it (null)."""
    if not isinstance(value, (int, float)) or value != value:
        return "n/a"
    return f"{value / scale:.{digits}f}{unit}"


def _headline(summary: dict, modulus: bool = True) -> str:
    """peak q, where, φ_peak (and E_initial): a test that lost its stresses shows n/a, not a crash."""
    line = (f"peak q = {_figure(summary.get('peak_q'), 1e3, 1, ' kPa')} at εa = "
            f"{_figure(summary.get('eps_a_at_peak'), 0.01, 2, ' %')}, "
            f"φ_peak = {_figure(summary.get('friction_angle_peak_deg'), 1, 1, '°')}")
    if modulus:
        line += f", E_initial = {_figure(summary.get('youngs_modulus_initial'), 1e6, 1, ' MPa')}"
    return line


def _cmd_run(args: argparse.Namespace) -> int:
    from orchestrator.api import run_spec
    from orchestrator.run.rundir import PLOT, SUMMARY

    engines = list(ENGINE_NAMES) if args.engine == "both" else [args.engine]
    for engine in engines:
        run = run_spec(Path(args.spec), Path(args.runs_dir), engine=engine, force=args.force, quiet=args.quiet,
                       np=args.np, timeout=args.timeout)
        summary, status = run.summary(), run.read_status()
        print(f"run directory: {run.path} ({status.get('engine')}, {status.get('solver_version')})")
        print(f"  {_headline(summary)}")
        print(f"  summary: {run.path / SUMMARY}")
        print(f"  plot:    {run.path / PLOT}")
        for warning in status.get("warnings") or []:
            print(f"  warning: {warning}", file=sys.stderr)
    return 0


def _cmd_summarize(args: argparse.Namespace) -> int:
    from orchestrator.results import finish
    from orchestrator.run.rundir import SPEC, RunDir
    from orchestrator.run.lock import RunBusy, recover_interrupted, run_lock

    run = RunDir(Path(args.run_dir))
    if not run.path.is_dir():
        raise CttError(f"{run.path}: no such run directory")
    if not (run.path / SPEC).is_file():
        raise CttError(f"{run.path}: not a ctt run directory (no {SPEC})")
    try:
        with run_lock(run, wait=False):
            interrupted = recover_interrupted(run)
    except RunBusy:
        interrupted, running = None, True
    else:
        running = False
    if interrupted:
        print(f"ctt: {run.path}: {interrupted}", file=sys.stderr)
    _, summary = finish(run)
    print(json.dumps(summary, indent=2))
    status = run.read_status()
    state = status.get("state") or "unknown"
    if status.get("reason"):
        state += f" ({status['reason']})"
    if running:
        state = "running (another ctt is running it: a partial summary)"
    print(f"state: {state}", file=sys.stderr)
    if not summary.get("reached_target_strain", True):
        print(f"ctt: {run.path}: the test did not reach its target strain: it ended at εa = "
              f"{100 * summary['eps_a_reached']:.2f} % of {100 * summary['target_axial_strain']:.2f} %", file=sys.stderr)
    return 0


def _cmd_packing(args: argparse.Namespace) -> int:
    from orchestrator.parse.packing_export import export_packing

    packing = export_packing(Path(args.run_dir), args.stage)
    out = Path(args.out)
    try:
        out.write_text(packing.csv())
    except OSError as exc:
        raise WriteFailed(f"{out}: cannot write: {exc.strerror or exc}") from None
    print(f"wrote {out} ({len(packing.grains)} grains at the end of the {args.stage} stage)")
    print(f"a spec that imports it: sample.diameter: {packing.diameter:.9g}, sample.height: {packing.height:.9g} "
          "(the walls that held them), sample.generation: {method: file, file: ...}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from orchestrator.report.compare import build_report

    out = Path(args.out)
    runs = [Path(d) for d in args.run_dirs]
    if args.reference:  # the reference first, whatever order the shell's glob gave the others
        reference = Path(args.reference)
        runs = [reference] + [r for r in runs if r.resolve() != reference.resolve()]
    report = build_report(runs, [Path(m) for m in args.measured or []], out)
    for run in report["runs"]:
        s = run["summary"]
        print(f"{run['label']}: {_headline(s, modulus=False)}")
    for m in report["misfit"]:
        rms = (f"RMS q = {m['rms_q'] / 1e3:.2f} kPa over {m['n_points']} points" if m["n_points"]
               else "no common strain range")
        print(f"{m['run']} vs {m['measured']}: {rms}, peak q error = {m['peak_q_error'] / 1e3:+.1f} kPa")
    for warning in report["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    print(f"report: {out / 'report.html'}")
    return 0


def _parse_sets(items: list[str]) -> dict[str, list]:
    """--set KEY=V1,V2 ... -> {KEY: [V1, V2]}; each value is read exactly as the same text in a spec
    file would be (YAML 1.2 scalars: ``100e3`` is a number, ``010`` is 10)."""
    from orchestrator.spec.loading import load_yaml_text

    sweep: dict[str, list] = {}
    for item in items:
        key, sep, values = item.partition("=")
        if not sep or not key.strip() or not values:
            raise SpecError([printable(f"--set {item[:200]}: allowed: KEY=V1,V2,... (a dotted spec key and its values)")])
        sweep[key.strip()] = [load_yaml_text(v, f"--set {key.strip()[:100]}") for v in values.split(",")]
    return sweep


def _cmd_series(args: argparse.Namespace) -> int:
    import pandas as pd

    from orchestrator.series.sweep import load_series, run_series

    sweep = _parse_sets(args.set or [])
    if args.sigma3:
        sweep["stages.isotropic.sigma3"] = list(args.sigma3)
    series = load_series(Path(args.spec), sweep=sweep or None, mode=args.mode, engine=args.engine)
    out = run_series(series, Path(args.runs_dir), workers=args.workers, np=args.np, timeout=args.timeout,
                     force=args.force, dask=args.dask, quiet=args.quiet)
    table = pd.read_csv(out / "members.csv")
    for row in table.itertuples():
        detail = (f"peak q = {row.peak_q / 1e3:.1f} kPa, φ_peak = {row.friction_angle_peak_deg:.1f}°"
                  if row.state == "finished" else f"{row.reason}")
        print(f"  member {row.member} (σ3 = {row.sigma3 / 1e3:g} kPa): {row.state}: {detail}")
    print(f"series directory: {out}")
    failed = int((table["state"] != "finished").sum())
    if failed:
        print(f"{failed} of {len(table)} members failed (see members.csv); a rerun runs only those")
        return 4
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from orchestrator.report.series_report import build_report, cli_summary

    report = build_report(Path(args.path), Path(args.out), mc_points=args.mc_points)
    for line in cli_summary(report):
        print(line)
    print(f"report: {Path(args.out) / 'report.html'} (analysis {report['analysis_seconds']:.1f} s)")
    return 0


def _cmd_synth(args: argparse.Namespace) -> int:
    from orchestrator.diagnose.synth import parse_effects, parse_noise, synth
    from orchestrator.spec.loading import load_spec

    base = load_spec(args.spec)
    truth = synth(base, parse_effects(args.effect or [], base), args.sigma3, Path(args.out), Path(args.runs_dir),
                  parse_noise(args.noise), seed=args.seed, scale=args.scale, every=args.every, rng_seed=args.rng_seed,
                  workers=args.workers, truth_path=Path(args.truth) if args.truth else None, heights=args.height,
                  specimens=args.specimens)
    for path in truth["files"]:
        print(f"measured: {path}")
    print(f"truth (not for diagnose): {args.truth or Path(args.out) / 'truth.json'} "
          f"(seed {truth['seed']}, {truth['particle_counts'][0]} grains)")
    return 0


def _cmd_diagnose(args: argparse.Namespace) -> int:
    from orchestrator.diagnose.report import cli_lines, write_report
    from orchestrator.diagnose.workflow import Options, diagnose
    from orchestrator.spec.loading import load_spec

    options = Options(seeds=args.seeds, iterations=args.iterations, refit_iterations=args.refit_iterations,
                      top=args.top, effects=args.effects, exclude=args.exclude or (),
                      include_expensive=args.include_expensive, bic_threshold=args.bic_threshold,
                      pairs=args.pairs, confirm_seeds=args.confirm_seeds, max_seeds=args.max_seeds,
                      gap_seeds=args.gap_seeds, resolution_scale=args.resolution_scale,
                      workers=args.workers, dask=args.dask, timeout=args.timeout)
    result = diagnose(load_spec(args.spec), args.measured, Path(args.runs_dir), options)
    for line in cli_lines(write_report(result, Path(args.out))):
        print(line)
    print(f"report: {Path(args.out) / 'report.html'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = T.Parser(prog="ctt", description="Virtual conventional triaxial tests with DEM solvers")
    parser.add_argument("--version", action=_Version, help="ctt's version and the solvers' (found or not)")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("validate", help="check spec files (or every *.yaml of a folder) as ctt run would")
    p.add_argument("spec", nargs="+", help="spec files, or folders whose spec and series files are all checked")
    p.set_defaults(func=_cmd_validate)
    p = sub.add_parser("init", help="write a new, valid spec with every key commented (from a shipped config)")
    p.add_argument("name", help="the test's name (letters, digits, _ . -), also the file name NAME.yaml")
    p.add_argument("--engine", choices=ENGINE_NAMES, default=None, help="the solver (default: the starter's)")
    p.add_argument("--boundary", choices=["lame_wall", "membrane", "periodic"], default="lame_wall",
                   help="the lateral boundary: Lamé wall (configs/demo.yaml), membrane or periodic cell")
    p.add_argument("--out", default=None, help="the file to write (default NAME.yaml; never overwritten)")
    p.set_defaults(func=_cmd_init)
    p = sub.add_parser("schema", help="print the spec's JSON Schema (for editor completion and checks)")
    p.set_defaults(func=_cmd_schema)
    p = sub.add_parser("render", help="write the solver inputs of a spec without running")
    p.add_argument("spec", help="the spec file (YAML)")
    p.add_argument("--out", required=True, type=T.writable_folder, help="the output folder (made if missing)")
    p.set_defaults(func=_cmd_render)
    p = sub.add_parser("run", help="run a test: render, solve, parse, summarize")
    p.add_argument("spec", help="the spec file (YAML)")
    p.add_argument("--runs-dir", default="runs", type=T.writable_folder, help="the folder that holds the run directories")
    p.add_argument("--force", action="store_true", help="rerun even if an identical run finished")
    p.add_argument("--quiet", action="store_true", help="no progress bar (CI)")
    p.add_argument("--engine", choices=[*ENGINE_NAMES, "both"], default=None,
                   help="override the spec's engine (both: one run per engine)")
    p.add_argument("--np", type=T.count, default=1, help="MPI ranks for LIGGGHTS")
    p.add_argument("--timeout", type=T.seconds, default=6 * 3600.0, help="seconds before the solver is killed")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("series", help="run a test series (sweep of sigma3 or any spec value), in parallel")
    p.add_argument("spec", help="the spec file (YAML)")
    p.add_argument("--sigma3", type=T.pascals, nargs="+", help="confining pressures (Pa) to sweep")
    p.add_argument("--set", action="append", metavar="KEY=V1,V2", help="sweep any spec value (dotted key)")
    p.add_argument("--mode", choices=["product", "zip"], default=None, help="how several sweeps combine")
    p.add_argument("--workers", type=T.count, default=None, help="parallel members (default: number of cores)")
    p.add_argument("--dask", metavar="ADDRESS", default=None, help="submit members to this Dask scheduler")
    p.add_argument("--engine", choices=list(ENGINE_NAMES), default=None, help="override the spec's engine")
    p.add_argument("--runs-dir", default="runs", type=T.writable_folder, help="the folder that holds the run directories")
    p.add_argument("--force", action="store_true", help="rerun members even if finished")
    p.add_argument("--quiet", action="store_true", help="no progress bar (CI)")
    p.add_argument("--np", type=T.count, default=1, help="MPI ranks per LIGGGHTS member")
    p.add_argument("--timeout", type=T.seconds, default=6 * 3600.0, help="seconds before a member's solver is killed")
    p.set_defaults(func=_cmd_series)
    p = sub.add_parser("report", help="HTML report of a run or series: parameters, grain scale, figures")
    p.add_argument("path", help="a run directory or a series directory")
    p.add_argument("--out", required=True, type=T.writable_folder, help="the output folder (made if missing)")
    p.add_argument("--mc-points", type=T.count, default=10**7, help="Monte Carlo points per porosity snapshot")
    p.set_defaults(func=_cmd_report)
    p = sub.add_parser("summarize", help="(re)parse a run directory into results.csv, summary.json, plot.png")
    p.add_argument("run_dir", help="a run directory")
    p.set_defaults(func=_cmd_summarize)
    p = sub.add_parser("vtk", help="write ParaView/OVITO files of a run: grains, membrane, walls per snapshot")
    p.add_argument("run_dir", help="a run directory")
    p.add_argument("--out", default=None, help="the output folder (default RUN_DIR/vtk)")
    p.set_defaults(func=_cmd_vtk)
    p = sub.add_parser("packing", help="write a packing file of a run's grains (with the walls that held them)")
    p.add_argument("run_dir", help="a run directory (boundary lame_wall)")
    p.add_argument("--out", required=True, help="the CSV to write (x, y, z, diameter in m)")
    p.add_argument("--stage", choices=["isotropic", "generated"], default="isotropic",
                   help="the grains at the end of this stage (default: isotropic, a consolidated packing)")
    p.set_defaults(func=_cmd_packing)
    p = sub.add_parser("compare", help="compare runs (and measured lab data) in an HTML report")
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR",
                   help="run directories; the first is the reference unless --reference names one")
    p.add_argument("--reference", metavar="RUN_DIR", help="the run the others are compared with (added if not listed)")
    p.add_argument("--measured", action="extend", nargs="+", metavar="FILE.csv",
                   help="measured lab data (CSV, units in the header) to overlay and fit")
    p.add_argument("--out", required=True, metavar="DIR", type=T.writable_folder, help="directory for report.html and its files")
    p.set_defaults(func=_cmd_compare)
    _add_diagnose_parsers(sub)
    return parser


def _add_diagnose_parsers(sub: argparse._SubParsersAction) -> None:
    """ctt synth and ctt diagnose (orchestrator/diagnose)."""
    p = sub.add_parser("synth", help="hidden-effect 'measured' curves from a truth spec (truth stored apart)")
    p.add_argument("--spec", required=True, help="the truth spec (effects may also be set with --effect)")
    p.add_argument("--effect", action="append", metavar="NAME=VALUE", help="switch a library effect on")
    p.add_argument("--sigma3", type=T.pascals, nargs="+", required=True, help="confining pressures (Pa), one file each")
    p.add_argument("--height", type=T.metres, nargs="+", default=None, metavar="H",
                   help="sample heights (m): one test per sigma3 and height (cross product); each file states "
                        "its height; default: the spec's sample, no height stated")
    p.add_argument("--noise", default="q=1%,eps_v=1e-4,corr=0.01", help="q=<Pa|%%>,eps_v=<strain>,corr=<strain>")
    p.add_argument("--seed", type=T.count, default=None, help="packing seed of the truth (default: spec seed + 1000)")
    p.add_argument("--scale", type=T.positive(), default=None,
                   help="sample size factor of the truth (other grain count; default: twice the grains)")
    p.add_argument("--specimens", type=T.count, default=1, metavar="R",
                   help="replicate specimens per test (truth packings seed .. seed+R-1); each file holds "
                        "their mean curve and states '# specimens = R' (default 1)")
    p.add_argument("--every", type=T.count, default=2, help="keep every n-th output row")
    p.add_argument("--rng-seed", type=T.non_negative(int), default=0, help="seed of the noise")
    p.add_argument("--truth", default=None, help="where to write the truth (default OUT/truth.json)")
    p.add_argument("--out", required=True, type=T.writable_folder, help="the output folder (made if missing)")
    p.add_argument("--runs-dir", default="runs", type=T.writable_folder, help="the folder that holds the run directories")
    p.add_argument("--workers", type=T.count, default=None, help="parallel solver runs (default: number of cores)")
    p.set_defaults(func=_cmd_synth)
    p = sub.add_parser("diagnose", help="calibrate, find and add the missing effect, report the gap")
    p.add_argument("--spec", required=True, help="the base spec")
    p.add_argument("--measured", action="extend", nargs="+", required=True, metavar="FILE.csv",
                   help="measured tests, one file each (its sigma3 and, if stated, its sample height and diameter)")
    p.add_argument("--out", required=True, type=T.writable_folder, help="the output folder (made if missing)")
    p.add_argument("--runs-dir", default="runs", type=T.writable_folder, help="the folder that holds the run directories")
    p.add_argument("--seeds", type=T.count, default=2, help="packing seeds per model point (scatter estimate)")
    p.add_argument("--iterations", type=T.non_negative(int), default=2, help="Gauss-Newton steps of the base calibration")
    p.add_argument("--refit-iterations", type=T.non_negative(int), default=3, help="Gauss-Newton steps of each candidate refit")
    p.add_argument("--top", type=T.count, default=2, help="candidates refitted")
    p.add_argument("--effects", nargs="+", default=None, help="only these library effects")
    p.add_argument("--exclude", nargs="+", default=None, help="leave these library effects out")
    p.add_argument("--include-expensive", action="store_true", help="also the expensive effects (membrane)")
    p.add_argument("--bic-threshold", type=T.finite, default=6.0, help="the ΔBIC an effect must beat, before the DEM-noise margin is added")
    p.add_argument("--confirm-seeds", type=T.non_negative(int), default=2, help="fresh seeds for the final decisions")
    p.add_argument("--gap-seeds", type=T.non_negative(int), default=12,
                   help="with an effect named, rerun the base and the extended model up to this many seeds "
                        "for the gaps of the report (0: the decision's seeds only)")
    p.add_argument("--max-seeds", type=T.non_negative(int), default=10,
                   help="a decision that fails only the DEM-noise margin may add fresh seeds up to this many "
                        "per point (0: never)")
    p.add_argument("--resolution-scale", type=T.non_negative(), default=1.26,
                   help="also run the base with its sample this much larger (1.26: twice the grains); the change "
                        "of its mean is the model's resolution discrepancy in the noise (0: off)")
    p.add_argument("--pairs", action="store_true", help="also refit the two best accepted effects together")
    p.add_argument("--workers", type=T.count, default=None, help="parallel solver runs (default: number of cores)")
    p.add_argument("--dask", metavar="ADDRESS", default=None, help="submit the runs to this Dask scheduler")
    p.add_argument("--timeout", type=T.seconds, default=3600.0, help="seconds before a run's solver is killed")
    p.set_defaults(func=_cmd_diagnose)


def _print_last_state(run_dir: Path | None) -> None:
    """A failed run's last table row, as its status records it (orchestrator.parse.stall)."""
    from orchestrator.run.rundir import RunDir

    if run_dir is None:
        return
    with contextlib.suppress(Exception):
        state = RunDir(Path(run_dir)).read_status().get("last_state")
        if state:
            print(printable(f"ctt: {state}"), file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as done:  # --help, or a bad option (one line already printed): its exit code
        return int(done.code or 0)
    try:
        with sigterm_stops_solvers():  # a killed ctt stops its solver, status says why
            return args.func(args)
    except SpecError as exc:
        for line in exc.lines:
            print(printable(line), file=sys.stderr)
        return exc.exit_code
    except CttError as exc:
        _print_last_state(getattr(exc, "run_dir", None))  # where it stood, then the error: the last word
        print(printable(f"ctt: error: {exc}"), file=sys.stderr)
        return exc.exit_code
    except OSError as exc:  # a write outside a run (a report, a series record): one line, no traceback
        print(printable(f"ctt: error: {describe_failure(exc)}"), file=sys.stderr)
        return WriteFailed.exit_code
    except KeyboardInterrupt as stop:  # the running solver was stopped and its status says why
        terminated = isinstance(stop, Terminated)
        with contextlib.suppress(OSError, ValueError):  # after SIGHUP the terminal may be gone
            print(f"ctt: {'terminated' if terminated else 'interrupted'}; the run directory keeps its files "
                  "and status", file=sys.stderr)
        return stop.exit_code if isinstance(stop, Terminated) else 130


if __name__ == "__main__":
    sys.exit(main())
