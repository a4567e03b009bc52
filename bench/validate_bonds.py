"""Bonded grains in both engines: run the cases, write docs/validation/bonds.md.

1. The bonded smoke sample (configs/smoke_bonded.yaml, smoke_bonded_yade.yaml) against the same
   sample unbonded, each engine: peak q, moduli, E and ν of the load-unload cycle (seed 003
   Eqs. 1-2, Eq. 2's sign corrected), bonds installed, broken before shear and at the end.
2. Seed 003 at its own sample size (35 x 70 mm, 2618 grains, configs/seed003_*.yaml): unbonded
   (both engines), contact-bonded (LIGGGHTS: normal bonds; YADE: with a shear strength), and
   parallel-bonded (YADE: with moments), beside seed 003's Table 3 and its E = 230.8 MPa.
3. Quasi-static evidence for every seed-003 row: the same test at half the inertia number
   (peak q's change) and the median unbalanced force over the shear rows.

Every figure is read here from the runs' summary.json, with the stamp of the measurement
(orchestrator.core.provenance). Fourteen solver runs: several minutes on two cores.

    python bench/validate_bonds.py [--runs-dir DIR] [--page docs/validation/bonds.md] [--reuse]
"""

from __future__ import annotations

import json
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
from orchestrator.run.process import sigterm_stops_solvers  # noqa: E402

CONFIGS = ROOT / "configs"
PAGE = ROOT / "docs" / "validation" / "bonds.md"
WRITER = "python bench/validate_bonds.py"
SMOKE = {"liggghts": CONFIGS / "smoke_bonded.yaml", "yade": CONFIGS / "smoke_bonded_yade.yaml"}
#: seed 003's cases: (label, config, engine, Table 3's peak deviator stress in Pa or None)
SEED003 = [("no bond", "seed003_unbonded.yaml", "liggghts", 1.672e6),
           ("no bond", "seed003_unbonded.yaml", "yade", 1.672e6),
           ("contact bond (normal only)", "seed003_bonded.yaml", "liggghts", None),
           ("contact bond (normal and shear)", "seed003_bonded_yade.yaml", "yade", None),
           ("parallel bond (with moments)", "seed003_parallel_yade.yaml", "yade", 3.630e6)]
TABLE3_CONTACT = "3.235 MPa (strength 0.05 MN), 5.833 MPa (0.10 MN)"
SEED003_E = 230.8e6


def unbonded(path: Path, folder: Path) -> Path:
    """The same spec without its bonds (its packing file by absolute path)."""
    data = yaml.safe_load(path.read_text())
    del data["contact"]["bond"]
    data["name"] = data["name"].replace("bonded", "unbonded")
    data["sample"]["generation"]["file"] = str(path.parent / data["sample"]["generation"]["file"])
    out = folder / f"{data['name']}.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def half_inertia(path: Path, folder: Path) -> Path:
    """The same spec at half its inertia number (its packing file, if any, by absolute path)."""
    data = yaml.safe_load(path.read_text())
    shear = data["stages"]["shear"]
    shear["inertia_number"] = 0.5 * float(shear.get("inertia_number") or 1e-4)
    data["name"] = f"{data['name']}-half-I"
    generation = data["sample"]["generation"]
    if generation.get("file"):
        generation["file"] = str(path.parent / generation["file"])
    out = folder / f"{data['name']}.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out



def bond_cells(s: dict) -> str:
    if "bonds_installed" not in s:
        return "–"
    return (f"{s['bonds_installed']} / {s['bonds_broken_before_shear']} / {s['bonds_broken_tension']} t, "
            f"{s['bonds_broken_shear']} s")


def main(argv: list[str] | None = None) -> int:
    args, stamp = page_arguments(WRITER, __doc__.split("\n")[0], ROOT / "runs" / "validate-bonds", PAGE, ROOT, argv)
    start = time.perf_counter()
    runs: dict[tuple[str, str], Path] = {}
    with sigterm_stops_solvers():
        for engine, config in SMOKE.items():
            for label, spec in (("bonded", config), ("unbonded", unbonded(config, args.runs_dir))):
                runs[(f"smoke {label}", engine)] = run_spec(spec, args.runs_dir, engine=engine, quiet=True,
                                                            force=not args.reuse).path
        for label, config, engine, _ in SEED003:
            runs[(label, engine)] = run_spec(CONFIGS / config, args.runs_dir, engine=engine, quiet=True,
                                             force=not args.reuse).path
            runs[(f"{label} half I", engine)] = run_spec(half_inertia(CONFIGS / config, args.runs_dir), args.runs_dir,
                                                         engine=engine, quiet=True, force=not args.reuse).path
    summaries = {key: json.loads((run / "summary.json").read_text()) for key, run in runs.items()}
    solvers = {engine: json.loads((run / "status.json").read_text()).get("solver_version") or "unknown"
               for (_, engine), run in runs.items()}
    stamp = provenance.Provenance.from_dict({**stamp.to_dict(), "solvers": solvers})

    body = ["## The bonded smoke sample against the same sample unbonded", "",
            "configs/smoke_bonded.yaml (LIGGGHTS, normal bonds) and smoke_bonded_yade.yaml (YADE, with a shear "
            "strength): 389 grains of 2 mm consolidated at 100 kPa (configs/packings/smoke_consolidated_packing.csv), "
            "bonds of k_b = 1e5 N/m and 1 N; the unbonded runs are the same specs without contact.bond. E_ur and "
            "ν_ur: the secant over the load-unload cycle at εa = 0.4 %. Bonds: installed / broken before shear / "
            "broken at 5 % in tension (t) and shear (s). tests/test_bonds_engines.py requires the bonded peak above "
            "1.2 times the unbonded one and no bond broken before shear.", "",
            "| engine | sample | peak q (kPa) | εa at peak (%) | E_i (MPa) | E_ur (MPa) | ν_ur | bonds |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for engine in SMOKE:
        for label in ("bonded", "unbonded"):
            s = summaries[(f"smoke {label}", engine)]
            body.append(f"| {engine} | {label} | {fmt(s['peak_q'], 1e-3, 4)} | {fmt(s['eps_a_at_peak'], 100)} | "
                        f"{fmt(s['youngs_modulus_initial'], 1e-6)} | {fmt(s.get('ur_youngs_modulus_secant'), 1e-6)} | "
                        f"{fmt(s.get('ur_poisson_ratio_secant'), 1)} | {bond_cells(s)} |")
        ratio = summaries[("smoke bonded", engine)]["peak_q"] / summaries[("smoke unbonded", engine)]["peak_q"]
        body.append(f"| {engine} | bonded / unbonded peak | {ratio:.3f} | | | | | |")
    body += ["", "## Seed 003 at its sample size (35 x 70 mm, 2618 grains)", "",
             "configs/seed003_*.yaml: a uniform sand scaled up 5.5 times (2.5/3.0/3.5 mm), kn = 1e6 N/m (from seed 003's "
             "E), μ = 0.5, σ3 = 0.8 MPa (which Table 3's unbonded peak implies for φ near 30°; seed 003 gives none), "
             "I = 1e-3, to 5 %. The bonded samples start from the unbonded sample's isotropic state "
             "(configs/packings/seed003_consolidated_packing.csv); bonds of k_b = 1e6 N/m and 20 N (seed 003's "
             "strengths cannot be forces on its grains: docs/method.md). Seed 003's contact-bonded peaks: "
             f"{TABLE3_CONTACT}; its E from the load-unload test: {SEED003_E / 1e6:.1f} MPa.", "",
             "| case | engine | Table 3 peak (MPa) | peak q (MPa) | εa at peak (%) | φ_peak (°) | E_i (MPa) | "
             "E_ur (MPa) | ν_ur | bonds |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for label, _, engine, paper in SEED003:
        s = summaries[(label, engine)]
        body.append(f"| {label} | {engine} | {fmt(paper, 1e-6, 4) if paper else 'see above'} | "
                    f"{fmt(s['peak_q'], 1e-6, 4)} | {fmt(s['eps_a_at_peak'], 100)} | "
                    f"{fmt(s['friction_angle_peak_deg'], 1)} | {fmt(s['youngs_modulus_initial'], 1e-6)} | "
                    f"{fmt(s.get('ur_youngs_modulus_secant'), 1e-6)} | {fmt(s.get('ur_poisson_ratio_secant'), 1)} | "
                    f"{bond_cells(s)} |")
    body += ["", "### Quasi-static evidence", "",
             "Each seed-003 case again at half its inertia number (I = 5e-4): the change of peak q, and the median "
             "unbalanced-force index (seed 002 Eq. 7, results.csv `unbalanced`) over the shear rows at both rates "
             "(seed 002 takes 0.02 as quasi-static).", "",
             "| case | engine | peak q at I (MPa) | at I/2 (MPa) | change | median unbalanced at I | at I/2 |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for label, _, engine, _ in SEED003:
        full, half = summaries[(label, engine)], summaries[(f"{label} half I", engine)]
        unbalanced = []
        for key in ((label, engine), (f"{label} half I", engine)):
            table = pd.read_csv(runs[key] / "results.csv")
            unbalanced.append(float(table[table["stage"] == "shear"]["unbalanced"].median()))
        body.append(f"| {label} | {engine} | {fmt(full['peak_q'], 1e-6, 4)} | {fmt(half['peak_q'], 1e-6, 4)} | "
                    f"{100 * (half['peak_q'] / full['peak_q'] - 1):+.1f} % | {unbalanced[0]:.3f} | {unbalanced[1]:.3f} |")
    body += ["", "A peak at the end of the test (εa ≈ 5 %) means the sample was still hardening. The seed-scale "
             "ν_ur are negative: over a cycle of 0.05 % the radial strain follows the Lamé wall's servo rather than "
             "the sample's elasticity (to be resolved with the seed-reproduction page, issue 19)."]
    extra = [("wall time", f"{time.perf_counter() - start:.0f} s for the {len(runs)} runs"),
             ("runs", "reused where finished (--reuse)" if args.reuse else "fresh (--force)")]
    page = provenance.write_page(args.page, "Bonded grains: bonded against unbonded, and seed 003 at its size",
                                 WRITER, body, stamp, extra)
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
