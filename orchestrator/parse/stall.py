"""Where a run that did not finish stood: the last row of its latest raw table, read as the stop
test reads it (control.unbalance; the stresses against σ3 and the stage's tolerances).

A run killed by its timeout, or failed by its stage budget, says in status.json (``last_state``)
and in a diagnosis report what it was doing: which stage, at which step, how far the platens and
the wall were from σ3, the unbalanced-force estimate against its stop limit and the kinetic
energy, and whether it sat at its target stresses with the unbalanced-force test still failing
(a run stuck in front of its stop test, not a slow one).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Optional

from orchestrator.control.unbalance import mean_stress, unbalanced_estimate
from orchestrator.engines import contract
from orchestrator.parse.table import read_plan, read_stage_table
from orchestrator.run.rundir import RunDir


def last_state(run_dir: Path) -> Optional[dict[str, Any]]:
    """The last table row's stage, step, stresses (Pa), unbalanced estimate and kinetic energy,
    with σ3 and the isotropic stop test's limits; None without a table row."""
    run_dir = Path(run_dir)
    try:
        plan = read_plan(run_dir)
        spec = RunDir(run_dir).spec_data()
        periodic = plan.get("boundary") == "periodic"
        for stage, name in (("shear", contract.TABLE_SHEAR), ("isotropic", contract.TABLE_ISOTROPIC)):
            path = run_dir / name
            if path.exists():
                raw = read_stage_table(path, periodic)
                if len(raw):
                    break
        else:
            return None
    except Exception:  # a damaged or foreign directory: nothing to say
        return None
    row = raw.iloc[-1]
    radius, height = float(row["wall_radius"]), float(row["z_top"] - row["z_bottom"])
    area = math.pi * radius**2
    top, bottom = float(row["force_top"]) / area, float(row["force_bottom"]) / area
    radial = float(row["force_radial"]) / (2 * math.pi * radius * height)
    pressure = mean_stress(top, bottom, radial)
    unbalanced = unbalanced_estimate(float(row["force_sq_sum"]), int(plan["n_particles"]),
                                     0.5 * float(row["contact_ends"]), float(plan["d_mean"]), pressure, area, height)
    iso = spec["stages"]["isotropic"]
    return {"stage": stage, "step": int(row["step"]), "sigma_top": top, "sigma_bottom": bottom, "sigma_r": radial,
            "unbalanced": unbalanced, "kinetic_energy": float(row["kinetic_energy"]), "sigma3": float(iso["sigma3"]),
            "tolerance": float(iso["tolerance"]), "max_unbalanced": float(iso["max_unbalanced"])}


def at_target(state: dict[str, Any]) -> bool:
    """Whether the stresses were within the isotropic tolerance of σ3."""
    s3, tol = state["sigma3"], state["tolerance"]
    return all(abs(state[k] / s3 - 1) < tol for k in ("sigma_top", "sigma_bottom", "sigma_r"))


def describe(state: Optional[dict[str, Any]]) -> str:
    """One line on ``state`` (:func:`last_state`), or '' without one."""
    if not state:
        return ""
    s3 = state["sigma3"]
    line = (f"last row: {state['stage']} stage, step {state['step']}: sigma_a/sigma3 {state['sigma_top'] / s3:.4f} "
            f"(top) {state['sigma_bottom'] / s3:.4f} (bottom), sigma_r/sigma3 {state['sigma_r'] / s3:.4f} "
            f"(tolerance {state['tolerance']:g}), unbalanced {state['unbalanced']:.3g} (stop below "
            f"{state['max_unbalanced']:g}), kinetic energy {state['kinetic_energy']:.3g} J")
    if state["stage"] == "isotropic" and at_target(state) and state["unbalanced"] >= state["max_unbalanced"]:
        line += ": at its target stresses, but the unbalanced-force test had not passed"
    return line
