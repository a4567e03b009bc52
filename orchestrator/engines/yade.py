"""YADE rendering: a self-contained script (template) plus params.json (every number).

YADE runs its own system Python, which cannot import ctt, so the script only reads data:
params.json holds the plan's numbers mapped onto YADE's classes, and the grains.

Contact law mapping (linear law; LIGGGHTS `hooke/stiffness` with absolute viscous damping):
YADE's ``ViscElMat``/``ViscElPhys`` is the same spring-dashpot with a Coulomb cap, its normal
force also clipped at zero (LIGGGHTS `limitForce on`). Its Ip2 functor combines the material
values of the two bodies in series, k = k1 k2 / (k1 + k2), so

- grain materials get k_mat = 2 k (any pair of grains then has exactly k),
- the wall material gets k_w = 1 / (1/k_wall - 1/(2k)), exact for every grain-wall pair
  (requires k_wall < 2 k, checked by the spec),
- damping: c_mat = 2 γ_ii per size class (exact for equal-class pairs and, through the wall
  material, for class-1 grain-wall pairs); mixed-class pairs get the series value, whose
  largest relative deviation from LIGGGHTS' per-pair γ is recorded as ``damping_mismatch``,
- friction: a ``MatchMaker`` with atan(μ_ij) for every material pair, so grain-wall friction
  is exactly the spec's wall friction (YADE's default would take the smaller angle).

The lateral wall is a regular polygon of ``WALL_PANELS`` thin boxes whose inner faces are at the
apothem a; YADE reports the equal-area radius R = a sqrt(N tan(π/N)/π) as wall_radius, so
π R² h is the polygon's volume exactly and 2π R h its lateral area to within 0.07 %.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from ..plan import Plan
from ..templating import render_template
from .common import PreparedPacking

SCRIPT = "triaxial.py"
PARAMS = "params.json"
#: Number of flat panels of the polygonal lateral wall.
WALL_PANELS = 48
#: Growth is applied in this many multiplicative steps (utils.growParticles).
GROWTH_CALLS = 100
#: The wall and platen forces are sampled every this many steps within a control interval.
SAMPLE_EVERY = 5


def equal_area_factor(panels: int = WALL_PANELS) -> float:
    """R_equal_area / apothem of a regular polygon with ``panels`` sides."""
    return math.sqrt(panels * math.tan(math.pi / panels) / math.pi)


def _matrix(flat: list[float], n: int) -> np.ndarray:
    return np.asarray(flat, dtype=float).reshape(n, n)


def series_partner(target: float, known: float) -> float:
    """The material value x with known*x/(known+x) == target (YADE's series rule)."""
    if target <= 0.0:
        return 0.0
    if target >= known:
        raise ValueError(f"series combination cannot reach {target:g} with a partner of {known:g}")
    return target * known / (known - target)


def _damping_partner(target: float, known: float) -> float:
    """Wall damping: exact when reachable; otherwise the closest (a near-rigid partner).

    A zero material value means "absent" to YADE's series rule (the pair would get the other
    body's value), so an unreachable or zero target is approached with a huge value instead.
    """
    if target <= 0.0 or known <= 0.0:
        return 0.0
    if target < known:
        return series_partner(target, known)
    return 1e300


def materials(plan: Plan) -> dict[str, Any]:
    """ViscElMat parameters per size class (indices 0..n-1) and for the wall (index n)."""
    n = plan.n_types
    kn, kt = _matrix(plan.kn, n), _matrix(plan.kt, n)
    gn, gt = _matrix(plan.gamman, n), _matrix(plan.gammat, n)
    grains = n - 1
    out = []
    for i in range(grains):
        out.append({"kn": 2 * kn[i, i], "ks": 2 * kt[i, i], "cn": 2 * gn[i, i], "cs": 2 * gt[i, i]})
    w = grains
    wall = {
        "kn": series_partner(kn[0, w], out[0]["kn"]), "ks": series_partner(kt[0, w], out[0]["ks"]),
        "cn": _damping_partner(gn[0, w], out[0]["cn"]), "cs": _damping_partner(gt[0, w], out[0]["cs"]),
    }
    out.append(wall)
    mismatch = 0.0
    for i in range(n):
        for j in range(i, n):
            if i == w and j == w:
                continue
            a, b = out[i]["cn"], out[j]["cn"]
            got = _series(a, b)
            if gn[i, j] > 0:
                mismatch = max(mismatch, abs(got - gn[i, j]) / gn[i, j])
    return {"materials": out, "damping_mismatch": mismatch}


def _series(a: float, b: float) -> float:
    """YADE's contactParameterCalculation: series rule, a zero value counting as absent."""
    inv = (1 / a if a else 0.0) + (1 / b if b else 0.0)
    return 1 / inv if inv else 0.0


def friction_pairs(flat: list[float], n: int) -> list[list[float]]:
    """[[mat_i, mat_j, friction angle], ...] for YADE's MatchMaker."""
    mu = _matrix(flat, n)
    return [[i, j, math.atan(mu[i, j])] for i in range(n) for j in range(i, n)]


def params(spec_dict: dict[str, Any], plan: Plan, packing: PreparedPacking, spec_hash: str) -> dict[str, Any]:
    """Everything the YADE script needs, as plain JSON data."""
    iso = spec_dict["stages"]["isotropic"]
    mats = materials(plan)
    factor = equal_area_factor()
    growth_calls = max(1, min(GROWTH_CALLS, plan.growth_steps // SAMPLE_EVERY)) if plan.growth_steps else 0
    return {
        "name": spec_dict["name"], "spec_hash": spec_hash,
        "timestep": plan.timestep, "verlet_distance": plan.skin, "density": spec_dict["particles"]["density"],
        "grains": [[float(x), float(y), float(z), float(d * packing.scale / 2), int(t) - 1]
                   for (x, y, z), d, t in zip(packing.xyz, packing.diameter, packing.type_id)],
        "initial_scale": packing.scale,
        "materials": mats["materials"], "damping_mismatch": mats["damping_mismatch"],
        # YADE's local non-viscous damping stays off: the contact dashpots carry LIGGGHTS' damping
        "newton_damping": 0.0,
        "friction_prep": friction_pairs(plan.friction_prep, plan.n_types),
        "friction": friction_pairs(plan.friction, plan.n_types),
        "radius0": plan.radius0, "column_height": plan.column_height,
        "wall_panels": WALL_PANELS, "equal_area_factor": factor,
        "panel_thickness": plan.d_mean, "panel_height": plan.box[5] - plan.box[4],
        "panel_z0": plan.box[4],
        "growth_steps": plan.growth_steps, "growth_calls": growth_calls,
        "settle_steps": plan.settle_steps, "gravity": plan.gravity,
        "control_interval": plan.control_interval,
        "sample_every": SAMPLE_EVERY if plan.control_interval % SAMPLE_EVERY == 0 else 1,
        "output_steps": plan.output_steps, "snapshot_steps": plan.snapshot_steps,
        "iso_max_chunks": plan.iso_max_chunks, "shear_chunks": plan.shear_chunks,
        "sigma3": plan.sigma3, "iso_tolerance": iso["tolerance"], "iso_max_unbalanced": iso["max_unbalanced"],
        "platen_gain": plan.platen_gain, "max_wall_speed": plan.max_wall_speed,
        "lame_step": plan.lame_step, "lame_integral": plan.lame_integral, "max_wall_step": plan.max_wall_step,
        "strain_rate": plan.strain_rate, "d_mean": plan.d_mean, "n_particles": plan.n_particles,
        "box": plan.box,
    }


def render(spec_dict: dict[str, Any], plan: Plan, packing: PreparedPacking, spec_hash: str) -> dict[str, str]:
    """All input files of a YADE run, as {file name: text}."""
    script = render_template("yade/triaxial.py.j2", name=spec_dict["name"], spec_hash=spec_hash, params=PARAMS)
    return {
        SCRIPT: script,
        PARAMS: json.dumps(params(spec_dict, plan, packing, spec_hash), indent=1) + "\n",
        "plan.json": json.dumps(plan.to_dict(), indent=2) + "\n",
    }
