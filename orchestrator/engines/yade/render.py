"""YADE rendering: the driver and the control rules (package files, copied verbatim) plus
params.json (every number, and the output contract).

YADE runs its own system Python, which cannot import ctt, so the driver only reads data:
params.json holds the plan's numbers mapped onto YADE's classes, the grains and the output
contract (orchestrator.engines.contract.as_data()). The run directory gets the driver
(orchestrator/engines/yade/driver.py) as ``triaxial.py`` and each control module
(orchestrator/control/<name>.py) as ``ctt_control_<name>.py``, which the driver imports; no
spec value is ever pasted into code.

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

Hertz law (LIGGGHTS `hertz`): YADE's ``Ip2_FrictMat_FrictMat_MindlinPhys`` and
``Law2_ScGeom_MindlinPhys_Mindlin`` use the same effective moduli E* and G* and the same
shear coefficient 8 G* sqrt(R* δ), the same damping (β_n = -sqrt(5/6) ln e /
sqrt(ln² e + π²) of the tangent stiffness, against the grain's mass at a wall) and clip the
normal force at zero. One difference: at a wall YADE takes R* = R/2 (the wall as a sphere of
the grain's radius) where LIGGGHTS takes R* = R. ctt therefore gives the YADE wall effective
elastic constants (E', ν') that reproduce LIGGGHTS' grain-wall coefficients exactly
(:func:`hertz_wall_material`); ν' is a mapping parameter, not a physical Poisson's ratio.

The lateral wall is a regular polygon of ``WALL_PANELS`` thin boxes whose inner faces are at the
apothem a; YADE reports the equal-area radius R = a sqrt(N tan(π/N)/π) as wall_radius, so
π R² h is the polygon's volume exactly and 2π R h its lateral area to within 0.07 %.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from orchestrator import control
from orchestrator.control import schedule
from orchestrator.engines import contract
from orchestrator.engines.base import MappingError
from orchestrator.plan.bonds import BONDS_JSON, BondSet
from orchestrator.plan.membrane import MEMBRANE_JSON, MembraneSetup
from orchestrator.plan.build import Plan
from orchestrator.plan.prepare import PreparedPacking
from orchestrator.spec.model import Damping

SCRIPT = "triaxial.py"
PARAMS = "params.json"
#: the driver, copied into the run directory as SCRIPT
DRIVER = Path(__file__).with_name("driver.py")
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


def hertz_wall_material(e_grain: float, nu_grain: float, e_wall: float, nu_wall: float) -> tuple[float, float]:
    """(E', ν') of YADE's wall material giving LIGGGHTS' Hertz grain-wall coefficients.

    Both engines: F_n = 4/3 E* sqrt(R*) δ^1.5 and k_t = 8 G* sqrt(R* δ), with
    1/E* = Σ (1-ν²)/E and 1/G* = Σ (2-ν)/G (YADE 2023.02 uses this combination too, as the
    probe test shows). At a wall LIGGGHTS takes R* = R and YADE R* = R/2, so YADE's wall
    needs E*' = sqrt2 E* and G*' = sqrt2 G*. With A = (1-ν'²)/E' and C = (2-ν')/G' from those,
    C/A = r gives 2(2-ν')/(1-ν') = r, so ν' = (r-4)/(r-2) and E' = (1-ν'²)/A.
    """
    def pair(e1: float, nu1: float, e2: float, nu2: float) -> tuple[float, float]:
        g1, g2 = e1 / (2 * (1 + nu1)), e2 / (2 * (1 + nu2))
        return 1 / ((1 - nu1**2) / e1 + (1 - nu2**2) / e2), 1 / ((2 - nu1) / g1 + (2 - nu2) / g2)

    e_star, g_star = pair(e_grain, nu_grain, e_wall, nu_wall)
    g_grain = e_grain / (2 * (1 + nu_grain))
    a = 1 / (math.sqrt(2) * e_star) - (1 - nu_grain**2) / e_grain
    c = 1 / (math.sqrt(2) * g_star) - (2 - nu_grain) / g_grain
    if a <= 0 or c <= 0:
        raise MappingError("contact.wall.youngs_modulus", e_wall, "a softer wall for engine yade: YADE takes "
                           "R* = R/2 at a wall, so it matches LIGGGHTS' wall contact only while the wall's "
                           "E/(1-ν²) and G/(2-ν) stay below (1+sqrt2) times the grain's")
    ratio = c / a
    nu = (ratio - 4) / (ratio - 2)
    if not -1 < nu < 1:
        raise MappingError("contact.wall.poisson_ratio", nu_wall, "a value for which YADE's Mindlin wall contact "
                           f"can match LIGGGHTS' (needs an effective ratio in (-1, 1), got {nu:.3g})")
    return (1 - nu**2) / a, nu


def hertz_damping_ratio(restitution: float) -> float:
    """YADE's β_n (of the tangent stiffness) equal to LIGGGHTS' Hertz damping for restitution e."""
    if restitution >= 1.0:
        return 0.0
    log_e = math.log(restitution)
    return -math.sqrt(5 / 6) * log_e / math.sqrt(log_e**2 + math.pi**2)


def hertz_materials(plan: Plan) -> dict[str, Any]:
    """FrictMat parameters per size class and for the wall, and the damping ratio."""
    grains = plan.n_types - 1
    e_g, nu_g = plan.youngs[0], plan.poisson[0]
    e_w, nu_w = hertz_wall_material(e_g, nu_g, plan.youngs[-1], plan.poisson[-1])
    mats = [{"young": e_g, "poisson": nu_g} for _ in range(grains)] + [{"young": e_w, "poisson": nu_w}]
    return {"materials": mats, "betan": hertz_damping_ratio(plan.restitution[0])}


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


def params(spec_dict: dict[str, Any], plan: Plan, packing: PreparedPacking, spec_hash: str,
           membrane: MembraneSetup | None = None) -> dict[str, Any]:
    """Everything the YADE script needs, as plain JSON data."""
    iso = spec_dict["stages"]["isotropic"]
    law = spec_dict["contact"]["law"]
    if law == "linear":
        mats = materials(plan)
        betan = 0.0
    else:
        mats = hertz_materials(plan)
        mats["damping_mismatch"] = 0.0
        betan = mats["betan"]
    factor = equal_area_factor()
    growth_calls = schedule.growth_calls(plan.growth_steps, GROWTH_CALLS, SAMPLE_EVERY)
    return {
        "name": spec_dict["name"], "spec_hash": spec_hash,
        "timestep": plan.timestep, "verlet_distance": plan.skin, "density": spec_dict["particles"]["density"],
        "grains": [[float(x), float(y), float(z), float(d * packing.scale / 2), int(t) - 1]
                   for (x, y, z), d, t in zip(packing.xyz, packing.diameter, packing.type_id)],
        "initial_scale": packing.scale,
        "law": law, "materials": mats["materials"], "damping_mismatch": mats["damping_mismatch"],
        "hertz_damping_ratio": betan,
        # YADE's local non-viscous damping stays off: the contact dashpots carry LIGGGHTS' damping
        "newton_damping": 0.0,
        "friction_prep": friction_pairs(plan.friction_prep, plan.n_types),
        "friction": friction_pairs(plan.friction, plan.n_types),
        "radius0": plan.radius0, "column_height": plan.column_height,
        "wall_panels": WALL_PANELS, "equal_area_factor": factor,
        "panel_thickness": plan.d_mean, "panel_height": plan.box[5] - plan.box[4],
        "panel_z0": plan.box[4],
        "growth_steps": plan.growth_steps, "growth_calls": growth_calls,
        "settle_steps": plan.settle_steps, "settle_max_chunks": plan.settle_max_chunks,
        "settle_speed": plan.settle_speed, "settle_overlap": plan.settle_overlap, "gravity": plan.gravity,
        "settle_drag": plan.settle_drag, "class_radii": [t.diameter / 2 for t in plan.sizes],
        "approach_steps": plan.approach_steps, "approach_clearance": plan.approach_clearance,
        "control_interval": plan.control_interval,
        "sample_every": schedule.sample_period(plan.control_interval, SAMPLE_EVERY),
        "output_steps": plan.output_steps, "snapshot_steps": plan.snapshot_steps,
        "early_output_steps": plan.early_output_steps, "early_chunks": plan.early_chunks,
        "iso_max_chunks": plan.iso_max_chunks, "shear_chunks": plan.shear_chunks,
        "shear_phases": plan.shear_phases,
        "sigma3": plan.sigma3, "iso_tolerance": iso["tolerance"], "iso_max_unbalanced": iso["max_unbalanced"],
        "platen_gain": plan.platen_gain, "platen_integral": plan.platen_integral,
        "iso_creep_limit": plan.iso_creep_limit, "max_wall_speed": plan.max_wall_speed,
        "lame_step": plan.lame_step, "lame_integral": plan.lame_integral, "max_wall_step": plan.max_wall_step,
        "strain_rate": plan.strain_rate, "d_mean": plan.d_mean, "n_particles": plan.n_particles,
        "box": plan.box,
        # a periodic cell: its initial sides and the cell servo's numbers (control.cell)
        "periodic": plan.boundary == "periodic", "cell": plan.box[1::2],
        "cell_gain": plan.cell_gain, "cell_integral": plan.cell_integral, "cell_max_rate": plan.cell_max_rate,
        "membrane": membrane_params(membrane, plan),
        "bonds": bond_params(packing.bonds),
        "frictvisco": frictvisco_params(spec_dict, plan) if plan.boundary == "periodic" and law == "linear" else None,
        "contract": contract.as_data(),
    }


def frictvisco_params(spec_dict: dict[str, Any], plan: Plan) -> dict[str, Any]:
    """The linear spring-dashpot of a periodic cell as YADE's FrictVisco law (FrictViscoMat,
    Ip2_FrictViscoMat_FrictViscoMat_FrictViscoPhys, Law2_ScGeom_FrictViscoPhys_CundallStrackVisco).

    Not ViscElPhys: Law2_ScGeom_ViscElPhys_Basic adds the periodic image's shift velocity with the
    wrong sign (relative velocity v1 - v2 + shiftVel instead of - shiftVel), so every contact
    across a face of a deforming cell slides spuriously (an FCC array then peaks at σ1/σ3 = 2.39
    for μ = 0.3 instead of 3.71; docs/engines.md). FrictVisco takes its relative velocity from
    ScGeom. Per grain pair: LIGGGHTS' kn and kt/kn of the plan's tables (MatchMaker), and the
    spec's critical damping ratio as betan (the plan's gamman = 2 ζ sqrt(m_eff kn)). It has no
    tangential dashpot."""
    n = plan.n_types
    grains = n - 1  # the last type is the walls'
    kn, kratio = [], []
    for i in range(grains):
        for j in range(i, grains):
            k = plan.kn[i * n + j]
            kn.append([i, j, k])
            kratio.append([i, j, plan.kt[i * n + j] / k])
    return {"kn": kn, "kratio": kratio, "betan": Damping(**spec_dict["contact"]["damping"]).critical_ratio()}


def bond_params(bonds: BondSet | None) -> dict[str, Any] | None:
    """The bonds between grains for the driver (None without): the pairs (0-based body ids),
    each pair's installed overlap (m, r1 + r2 - distance) and the bond's constants."""
    if bonds is None:
        return None
    return {"pairs": bonds.pairs.tolist(), "overlap": bonds.overlap.tolist(),
            "normal_stiffness": bonds.normal_stiffness, "normal_strength": bonds.normal_strength,
            "shear_strength": bonds.shear_strength,
            "bending_stiffness": bonds.bending_stiffness or 0.0, "twisting_stiffness": bonds.twisting_stiffness or 0.0}


def membrane_params(setup: MembraneSetup | None, plan: Plan) -> dict[str, Any] | None:
    """The membrane (orchestrator.plan.membrane) with YADE's material numbers added.

    Membrane spheres: CohFrictMat; bonds between lattice neighbours with the spec's kn, ks and the
    breaking force as normal and shear adhesion (moment transfer off: no bending, seed 000 Table 2).
    Grain-membrane contacts: frictionless FrictPhys with the spec's wall stiffness (young = k/R per
    material, so YADE's 2 E1R1 E2R2/(E1R1 + E2R2) is exactly k).
    """
    if setup is None:
        return None
    data = setup.to_json()
    d = setup.diameter
    data.update({
        "young": setup.contact_kn / (d / 2), "poisson": setup.contact_ks / setup.contact_kn,
        "grain_young": [setup.contact_kn / (t.diameter / 2) for t in plan.sizes],
        "grain_poisson": setup.contact_ks / setup.contact_kn,
    })
    return data


def render(spec_dict: dict[str, Any], plan: Plan, packing: PreparedPacking, spec_hash: str,
           membrane: MembraneSetup | None = None) -> dict[str, str]:
    """All input files of a YADE run, as {file name: text}."""
    files = {
        SCRIPT: DRIVER.read_text(),
        **package_copies(),
        PARAMS: json.dumps(params(spec_dict, plan, packing, spec_hash, membrane), indent=1) + "\n",
        contract.PLAN_JSON: json.dumps(plan.to_dict(), indent=2) + "\n",
    }
    if membrane is not None:
        files[MEMBRANE_JSON] = json.dumps(membrane.to_json()) + "\n"
    if packing.bonds is not None:
        files[BONDS_JSON] = json.dumps(packing.bonds.to_json()) + "\n"
    return files


def control_files() -> dict[str, Path]:
    """{run-directory name: package file} of the control modules the driver imports."""
    folder = Path(control.__file__).parent
    return {f"{control.RUN_DIR_PREFIX}{name}.py": folder / f"{name}.py" for name in control.MODULES}


def package_copies() -> dict[str, str]:
    """The control modules as run-directory files (the driver itself is SCRIPT)."""
    return {name: path.read_text() for name, path in control_files().items()}
