"""How much the damping model changes a quasi-static triaxial result in YADE.

ctt maps LIGGGHTS' viscous contact damping exactly onto YADE's ViscElPhys dashpots. The usual
YADE alternative is no contact dashpot and Cundall's local non-viscous damping in the
NewtonIntegrator. This script runs the cross-engine spec (configs/cross_engine.yaml, one packing)
in YADE three ways, side by side, and prints each metric relative to the viscous mapping:

  viscous      contact dashpots with the spec's damping ratio (what ctt renders)
  local 0.2    no dashpots, NewtonIntegrator(damping=0.2)
  local 0.4    no dashpots, NewtonIntegrator(damping=0.4)

Usage: python bench/yade_damping_effect.py
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.analysis.curves import summarize  # noqa: E402
from orchestrator.api import render_spec, with_engine  # noqa: E402
from orchestrator.parse.table import parse_run  # noqa: E402
from orchestrator.run.rundir import RunDir  # noqa: E402
from orchestrator.engines import engine  # noqa: E402
from orchestrator.run.process import execute  # noqa: E402
from orchestrator.spec.loading import load_spec, spec_to_dict  # noqa: E402

CONFIG = ROOT / "configs" / "cross_engine.yaml"
VARIANTS = {"viscous": None, "local 0.2": 0.2, "local 0.4": 0.4}


def run_variant(root: Path, name: str, local: float | None) -> dict[str, float]:
    spec = with_engine(load_spec(CONFIG), "yade", str(CONFIG))
    files = dict(render_spec(spec, str(CONFIG)).files)
    if local is not None:
        params = json.loads(files["params.json"])
        for material in params["materials"]:
            material["cn"] = material["cs"] = 0.0
        params["newton_damping"] = local
        files["params.json"] = json.dumps(params)
    run = RunDir(root / name.replace(" ", "_"))
    run.write_inputs(files, spec_to_dict(spec))
    execute(run, engine("yade").command(), timeout=3600)
    table = parse_run(run.path)
    shear = table[table["stage"] == "shear"]
    summary = summarize(table)
    return {"E_i": summary["youngs_modulus_initial"], "peak q": summary["peak_q"],
            "q(5%)": float(np.interp(0.05, shear["eps_a"], shear["q"])),
            "eps_v(5%)": float(np.interp(0.05, shear["eps_a"], shear["eps_v"])),
            "phi_peak": summary["friction_angle_peak_deg"]}


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        results = {name: run_variant(Path(tmp), name, local) for name, local in VARIANTS.items()}
    frame = pd.DataFrame(results).T
    base = frame.loc["viscous"]
    print("YADE, configs/cross_engine.yaml; values, then ratio to the viscous mapping "
          "(eps_v: difference in strain):")
    for name, row in frame.iterrows():
        parts = [f"E_i {row['E_i'] / 1e6:.2f} MPa ({row['E_i'] / base['E_i']:.3f})",
                 f"peak q {row['peak q'] / 1e3:.1f} kPa ({row['peak q'] / base['peak q']:.3f})",
                 f"q(5%) {row['q(5%)'] / 1e3:.1f} kPa ({row['q(5%)'] / base['q(5%)']:.3f})",
                 f"eps_v(5%) {100 * row['eps_v(5%)']:.2f} % ({100 * (row['eps_v(5%)'] - base['eps_v(5%)']):+.2f} %)",
                 f"phi {row['phi_peak']:.1f} deg"]
        print(f"  {name:10s} " + ", ".join(parts))


if __name__ == "__main__":
    main()
