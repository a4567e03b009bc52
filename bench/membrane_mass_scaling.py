"""Does mass-scaling the membrane spheres change the result? (issue: flexible membrane)

The membrane spheres are lighter than the grains, so left as they are they would shorten the
critical time step. ctt scales their density so that a membrane sphere weighs as much as the
lightest grain (`boundary.mass_scale: null`), which keeps the grains' time step. This script runs
configs/smoke_membrane.yaml (YADE) twice, side by side, at the same time step (the grains' 0.2 of
critical is still below the critical step of the unscaled membrane spheres at this ratio, so both
are stable and nothing else changes): scaled, and unscaled (mass_scale 1). It prints the
differences of the summary metrics.

Usage: python bench/membrane_mass_scaling.py
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import render_spec, run_loaded  # noqa: E402
from orchestrator.spec.loading import merge, load_spec, parse_spec, spec_to_dict  # noqa: E402

CONFIG = ROOT / "configs" / "smoke_membrane.yaml"


def main() -> None:
    base = load_spec(CONFIG)
    scaled_params = json.loads(render_spec(base, str(CONFIG)).files["params.json"])
    scale = scaled_params["membrane"]["mass_scale"]
    dt = scaled_params["timestep"]
    unscaled = parse_spec(merge(spec_to_dict(base), {
        "name": "smoke_membrane_unscaled", "boundary": {"mass_scale": 1.0}}), "unscaled")
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, spec in (("scaled", base), ("unscaled", unscaled)):
            run = run_loaded(spec, Path(tmp), quiet=True)
            table = pd.read_csv(run.path / "results.csv")
            shear = table[table["stage"] == "shear"]
            summary = json.loads((run.path / "summary.json").read_text())
            status = json.loads((run.path / "status.json").read_text())
            results[label] = {"peak_q": summary["peak_q"], "E_i": summary["youngs_modulus_initial"],
                              "q(5%)": float(np.interp(0.05, shear["eps_a"], shear["q"])),
                              "eps_v(5%)": float(np.interp(0.05, shear["eps_a"], shear["eps_v"])),
                              "seconds": status["solver_seconds"]}
    a, b = results["scaled"], results["unscaled"]
    print(f"membrane mass scale {scale:.3g}; time step {dt:.3g} s in both runs "
          f"({0.2 * math.sqrt(scale):.2f} of the unscaled membrane spheres' critical step)")
    for key in ("peak_q", "E_i", "q(5%)"):
        print(f"  {key}: scaled {a[key]:.4g}, unscaled {b[key]:.4g}, ratio {a[key] / b[key]:.3f}")
    print(f"  eps_v(5%): scaled {a['eps_v(5%)']:.4f}, unscaled {b['eps_v(5%)']:.4f}, "
          f"difference {100 * (a['eps_v(5%)'] - b['eps_v(5%)']):+.2f} %")
    print(f"  solver time: scaled {a['seconds']:.1f} s, unscaled {b['seconds']:.1f} s")


if __name__ == "__main__":
    main()
