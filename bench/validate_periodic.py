"""The periodic cell in both engines: run the checks, write docs/validation/periodic.md.

1. The FCC analytic check (configs/fcc_check.yaml at μ = 0.1 and 0.3): the peak σ1/σ3 against
   Thornton's 2(1 + μ)/(1 − μ).
2. One packing in both engines (configs/cross_engine_periodic.yaml): initial modulus and peak q,
   YADE − LIGGGHTS.
3. For every run: the servo's hold on the lateral stress after εa = 0.5 % (mean and largest
   deviation of σr from σ3) and the largest relative difference between the table's normal
   stresses and the Love–Weber sum over contacts.dump.

Every figure is computed here from the runs' tables and dumps, with the stamp of the measurement
(orchestrator.core.provenance). Six small solver runs: a few minutes on two cores.

    python bench/validate_periodic.py [--runs-dir DIR] [--page docs/validation/periodic.md] [--reuse]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import run_spec  # noqa: E402
from bench._pages import page_arguments  # noqa: E402
from orchestrator.core import provenance  # noqa: E402
from orchestrator.engines import contract  # noqa: E402
from orchestrator.parse.table import read_contacts, read_raw_table  # noqa: E402
from orchestrator.run.process import sigterm_stops_solvers  # noqa: E402

ENGINES = ("liggghts", "yade")
FCC = ROOT / "configs" / "fcc_check.yaml"
CROSS = ROOT / "configs" / "cross_engine_periodic.yaml"
FRICTIONS = (0.1, 0.3)
PAGE = ROOT / "docs" / "validation" / "periodic.md"
WRITER = "python bench/validate_periodic.py"


def fcc_spec(folder: Path, friction: float) -> Path:
    data = yaml.safe_load(FCC.read_text())
    data["name"] = f"fcc_mu{friction}"
    data["contact"]["friction"] = friction
    data["sample"]["generation"]["file"] = str(FCC.parent / data["sample"]["generation"]["file"])
    path = folder / f"fcc_mu{friction}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def shear(run: Path) -> pd.DataFrame:
    table = pd.read_csv(run / "results.csv")
    return table[table["stage"] == "shear"]


def servo_hold(run: Path) -> tuple[float, float]:
    """(mean, largest |σr/σ3 − 1|) after εa = 0.5 %."""
    rows = shear(run)
    sigma3 = json.loads((run / contract.PLAN_JSON).read_text())["sigma3"]
    error = rows[rows["eps_a"] > 0.005]["sigma_r"] / sigma3 - 1
    return float(error.mean()), float(error.abs().max())


def love_weber_gap(run: Path) -> float:
    """The largest relative difference of a normal stress between the table and (1/V) Σ f ⊗ l."""
    contacts = read_contacts(run)
    cell = read_raw_table(run / contract.TABLE_SHEAR, contract.PERIODIC_RAW_COLUMNS).set_index("step")
    worst = 0.0
    for step, group in contacts.groupby("step"):
        sides = cell.loc[float(step), ["lx", "ly", "lz"]].to_numpy()
        force, branch = group[["fx", "fy", "fz"]].to_numpy(), group[["lx", "ly", "lz"]].to_numpy()
        stress = -np.einsum("ci,cj->ij", force, branch) / np.prod(sides)
        table = cell.loc[float(step), ["sxx", "syy", "szz"]].to_numpy()
        worst = max(worst, float(np.max(np.abs(np.diag(stress) / table - 1))))
    return worst


def main(argv: list[str] | None = None) -> int:
    args, stamp = page_arguments(WRITER, __doc__.split("\n")[0], ROOT / "runs" / "validate-periodic", PAGE, ROOT, argv)
    start = time.perf_counter()
    runs: dict[tuple[str, str], Path] = {}
    with sigterm_stops_solvers():
        for friction in FRICTIONS:
            spec = fcc_spec(args.runs_dir, friction)
            for engine in ENGINES:
                runs[(f"fcc {friction}", engine)] = run_spec(spec, args.runs_dir, engine=engine, quiet=True,
                                                             force=not args.reuse).path
        for engine in ENGINES:
            runs[("cross", engine)] = run_spec(CROSS, args.runs_dir, engine=engine, quiet=True,
                                               force=not args.reuse).path
    solvers = {}
    for (_, engine), run in runs.items():
        solvers[engine] = json.loads((run / "status.json").read_text()).get("solver_version") or "unknown"
    stamp = provenance.Provenance.from_dict({**stamp.to_dict(), "solvers": solvers})

    body = ["## FCC array along a cube axis (configs/fcc_check.yaml)", "",
            "108 touching equal spheres, linear contacts; peak σ1/σ3 on the shear rows against Thornton's "
            "2(1 + μ)/(1 − μ) (docs/method.md). tests/test_periodic_engines.py requires 3 %.", "",
            "| μ | theory | LIGGGHTS | error | YADE | error |", "| --- | --- | --- | --- | --- | --- |"]
    for friction in FRICTIONS:
        theory = 2 * (1 + friction) / (1 - friction)
        cells = [f"{friction:g}", f"{theory:.4f}"]
        for engine in ENGINES:
            rows = shear(runs[(f"fcc {friction}", engine)])
            ratio = float((rows["sigma_a"] / rows["sigma_r"]).max())
            cells += [f"{ratio:.4f}", f"{100 * (ratio / theory - 1):+.2f} %"]
        body.append("| " + " | ".join(cells) + " |")
    summaries = {e: json.loads((runs[("cross", e)] / "summary.json").read_text()) for e in ENGINES}
    body += ["", "## One packing in both engines (configs/cross_engine_periodic.yaml)", "",
             "The 222 grains of configs/packings/smoke_periodic_packing.csv, Hertz–Mindlin. YADE − LIGGGHTS, relative "
             "to LIGGGHTS; tests/test_periodic_engines.py requires 10 %.", "",
             "| metric | LIGGGHTS | YADE | relative |", "| --- | --- | --- | --- |"]
    for key, label, scale, unit in (("youngs_modulus_initial", "initial modulus E_i", 1e-6, "MPa"),
                                    ("peak_q", "peak q", 1e-3, "kPa")):
        a, b = summaries["liggghts"][key], summaries["yade"][key]
        body.append(f"| {label} ({unit}) | {a * scale:.4g} | {b * scale:.4g} | {100 * (b / a - 1):+.1f} % |")
    body += ["", "## Servo and stress measure, every run", "",
             "σr against σ3 after εa = 0.5 % (mean and largest relative deviation); the largest relative "
             "difference of σxx, σyy, σzz between the table and the Love–Weber sum over contacts.dump.", "",
             "| run | engine | mean σr/σ3 − 1 | largest \\|σr/σ3 − 1\\| | table against Love–Weber |",
             "| --- | --- | --- | --- | --- |"]
    for (case, engine), run in runs.items():
        mean, worst = servo_hold(run)
        body.append(f"| {case} | {engine} | {100 * mean:+.2f} % | {100 * worst:.2f} % | "
                    f"{100 * love_weber_gap(run):.3f} % |")
    extra = [("wall time", f"{time.perf_counter() - start:.0f} s for the six runs"),
             ("runs", "reused where finished (--reuse)" if args.reuse else "fresh (--force)")]
    page = provenance.write_page(args.page, "The periodic cell: analytic check and cross-engine agreement", WRITER,
                                 body, stamp, extra)
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
