"""Generation and isotropic compression at seed-000 scale, both engines, two growth speeds:
write docs/validation/generation.md.

configs/seed000_lame.yaml (2902 balls of 3.2 mm in a 36 x 80 mm Lamé-wall cylinder, kn = 1e7 N/m,
σ3 = 120 kPa) asks for a solid fraction of 0.611, beyond the 0.599 that a random packing reaches
against walls 11 diameters apart. Before the growth column and the wall servo's anti-windup
(issue 19) its grains ended their growth pressing on the wall with 40 σ3 and the wall then ran
away outwards. Here each engine grows the sample at the default rate and at ten times it, and
shears it only to 0.1 % (the dense first rows), and the page gives per run: the growth column,
the steps of growth, settling and isotropic compression, the grains' largest overlap and the
boundary stress after generation, the wall's largest radius during the isotropic stage against
its start, the porosity at the start of shear (seed 000's Table 3: 0.4006, s.d. 9.33e-3) and the
wall time.

    python bench/validate_generation.py [--runs-dir DIR] [--page docs/validation/generation.md] [--reuse]

A rerun with --reuse starts only the runs that have not finished.
"""

from __future__ import annotations

import json
import math
import re
import sys
import time
from pathlib import Path

import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import run_spec  # noqa: E402
from bench._pages import fmt, page_arguments  # noqa: E402
from orchestrator.core import provenance  # noqa: E402
from orchestrator.plan.timing import GROWTH_PER_CRITICAL_STEP  # noqa: E402
from orchestrator.run.process import sigterm_stops_solvers  # noqa: E402

CONFIG = ROOT / "configs" / "seed000_lame.yaml"
PAGE = ROOT / "docs" / "validation" / "generation.md"
WRITER = "python bench/validate_generation.py"
ENGINES = ("liggghts", "yade")
#: growth speeds as multiples of the default rate (5e-4 per critical time step)
SPEEDS = (1.0, 10.0)
#: seed 000 Table 3: porosity of its specimens (mean and Monte Carlo standard deviation)
TABLE3_POROSITY = (0.4006, 9.33e-3)
SETTLED = re.compile(r"CTT_GENERATION_SETTLED step (\d+)")


def variant(speed: float, folder: Path) -> Path:
    """seed000_lame.yaml growing at ``speed`` times the default rate, sheared to 0.1 % only."""
    data = yaml.safe_load(CONFIG.read_text())
    data["name"] = f"seed000-generation-x{speed:g}"
    if speed != 1.0:
        # the default rate of this spec: GROWTH_PER_CRITICAL_STEP / dt_c, dt_c = sqrt(m / kn)
        mass = float(data["particles"]["density"]) * math.pi / 6 * float(data["particles"]["psd"][0]["diameter"]) ** 3
        critical = (mass / max(float(data["contact"]["kn"]), float(data["contact"]["wall"]["kn"]))) ** 0.5
        data["sample"]["generation"]["growth_rate"] = speed * GROWTH_PER_CRITICAL_STEP / critical
    data["stages"]["shear"].update(target_axial_strain=0.001, output_interval=0.0005, snapshot_interval=0.001)
    out = folder / f"{data['name']}.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def figures(run: Path) -> dict[str, object]:
    """What the page reports of one run (n/a where the run did not get there)."""
    status = json.loads((run / "status.json").read_text())
    plan = json.loads((run / "plan.json").read_text())
    out: dict[str, object] = {"state": status.get("state"), "reason": status.get("reason") or "",
                              "seconds": status.get("solver_seconds"), "column": plan["column_height"],
                              "height": plan["height0"], "growth_steps": plan["growth_steps"],
                              "solver": status.get("solver_version") or "unknown"}
    stdout = (run / "stdout.txt").read_text(errors="replace") if (run / "stdout.txt").exists() else ""
    match = SETTLED.search(stdout)
    out["settled_at"] = int(match.group(1)) if match else None
    summary = json.loads((run / "summary.json").read_text()) if (run / "summary.json").exists() else {}
    for key in ("generation_max_overlap", "generation_stress_ratio", "porosity_initial"):
        out[key] = summary.get(key)
    if (run / "results.csv").exists():
        table = pd.read_csv(run / "results.csv")
        iso = table[table["stage"] == "isotropic"]
        shear = table[table["stage"] == "shear"]
        out["iso_steps"] = int(shear["step"].iloc[0] - out["settled_at"]) if len(shear) and out["settled_at"] else None
        out["wall_growth"] = float(iso["wall_radius"].max() / plan["radius0"] - 1) if len(iso) else None
        out["height_start"] = float(shear["height"].iloc[0]) if len(shear) else None
    return out



def main(argv: list[str] | None = None) -> int:
    args, stamp = page_arguments(WRITER, __doc__.split("\n")[0], ROOT / "runs" / "validate-generation", PAGE, ROOT, argv)
    start = time.perf_counter()
    runs: dict[tuple[str, float], Path] = {}
    with sigterm_stops_solvers():
        for speed in SPEEDS:
            spec = variant(speed, args.runs_dir)
            for engine in ENGINES:
                try:
                    runs[(engine, speed)] = run_spec(spec, args.runs_dir, engine=engine, quiet=True,
                                                     force=not args.reuse).path
                except Exception as exc:  # a failed run keeps its directory: the page says why
                    print(f"{engine} x{speed:g}: {exc}", file=sys.stderr)
                    found = sorted(args.runs_dir.glob(f"seed000-generation-x{speed:g}-*"))
                    found = [p for p in found if json.loads((p / "status.json").read_text()).get("engine") == engine]
                    if found:
                        runs[(engine, speed)] = found[-1]
    rows = {key: figures(run) for key, run in runs.items()}
    stamp = provenance.Provenance.from_dict({**stamp.to_dict(),
                                             "solvers": {e: r["solver"] for (e, _), r in rows.items()}})
    body = ["configs/seed000_lame.yaml (2902 balls, 36 x 80 mm, σ3 = 120 kPa) grown at the default rate "
            "(5e-4 ln r per critical time step) and at ten times it, sheared to 0.1 % only. Growth column: the "
            "height the grains grow in (docs/method.md, Generation); settled at: the step of the stillness test; "
            "isotropic steps: from there to the start of shear; overlap: the largest grain-grain overlap at the end "
            "of generation over d; boundary stress: at the isotropic stage's first row over σ3; wall growth: the "
            "wall's largest radius during the isotropic stage over its start, minus one (the runaway that this page "
            f"guards against moved it by +14 %). Seed 000's Table 3 porosity: {TABLE3_POROSITY[0]} "
            f"(s.d. {TABLE3_POROSITY[1]}).", "",
            "| engine | growth | state | column (mm) | H at shear (mm) | growth steps | settled at | isotropic steps "
            "| overlap (% d) | boundary stress (σ3) | wall growth (%) | porosity at shear | solver time (s) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (engine, speed), r in sorted(rows.items()):
        state = r["state"] if not r["reason"] else f"{r['state']}: {str(r['reason'])[:80]}"
        body.append(f"| {engine} | x{speed:g} | {state} | {fmt(r['column'], 1e3, 4)} | "
                    f"{fmt(r.get('height_start'), 1e3, 4)} | {r['growth_steps']} | {r['settled_at'] or 'n/a'} | "
                    f"{r.get('iso_steps') or 'n/a'} | {fmt(r['generation_max_overlap'], 100)} | "
                    f"{fmt(r['generation_stress_ratio'])} | {fmt(r.get('wall_growth'), 100)} | "
                    f"{fmt(r['porosity_initial'], 1, 4)} | {fmt(r['seconds'], 1, 4)} |")
    extra = [("wall time", f"{time.perf_counter() - start:.0f} s for the {len(runs)} runs"),
             ("runs", "reused where finished (--reuse)" if args.reuse else "fresh (--force)")]
    page = provenance.write_page(args.page, "Generation and isotropic compression at seed-000 scale", WRITER, body,
                                 stamp, extra)
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
