"""The contact law's numbers: the critical time step, the reference stiffness and the type-pair tables.

Critical time step, linear law: dt_c = sqrt(m_min / k_max) (k_max the larger of the grain and
wall kn); Hertz: the Rayleigh step dt_R = π r_min sqrt(ρ/G) / (0.1631 ν + 0.8766). The
reference stiffness k_ref is kn (linear) or the Hertz tangent stiffness of two mean grains
carrying σ3 d_mean² (:func:`hertz_tangent_stiffness`); it sets the packing modulus of the servos
(:mod:`.control`).

The solver takes every contact property as a row-major matrix over the atom-type pairs (the
size classes, then the wall type, :func:`pair_matrix`): stiffness (the wall's for a pair with
the wall), viscous damping γ = 2 ζ sqrt(m_eff k) (linear law; the wall's mass infinite),
friction (during the isotropic and shear stages, and during generation), restitution, the
Young's moduli and Poisson's ratios (Hertz) and rolling friction. The restitution of damping
ratio ζ is e = exp(−π ζ / sqrt(1 − ζ²)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

from orchestrator.plan.sizes import Grains
from orchestrator.spec.model import Contact, Spec

Combine = Callable[[int, int, float, float], float]


def stated(value: Optional[float], key: str) -> float:
    """A contact value the law requires (the spec model refuses a spec of that law without it)."""
    if value is None:
        raise ValueError(f"{key}: no value, but the contact law needs one")
    return float(value)


def pair_matrix(values: list[float], wall: float, combine: Combine) -> list[float]:
    """Row-major type-pair matrix for particle types (values) plus one wall type."""
    per_type = values + [wall]
    return [combine(i, j, a, b) for i, a in enumerate(per_type) for j, b in enumerate(per_type)]


def hertz_tangent_stiffness(youngs: float, poisson: float, d: float, force: float) -> float:
    """Tangent normal stiffness dF/dδ of a Hertz contact of two equal spheres at ``force``."""
    e_star = youngs / (2 * (1 - poisson**2))
    r_star = d / 4
    # F = 4/3 E* sqrt(R*) δ^1.5  ->  k = 2 E* sqrt(R* δ)
    delta = (3 * force / (4 * e_star * math.sqrt(r_star))) ** (2 / 3)
    return 2 * e_star * math.sqrt(r_star * delta)


def restitution(zeta: float) -> float:
    """The restitution coefficient of damping ratio ζ (1 without damping)."""
    return math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)) if zeta > 0 else 1.0


@dataclass(frozen=True)
class ContactLaw:
    """The law's critical time step and reference stiffness, the wall's normal and tangential
    stiffness (linear law; 0 for Hertz) and the per-type Young's moduli and Poisson's ratios
    (Hertz; zeros for the linear law), the wall type last."""

    critical_timestep: float
    stiffness_ref: float
    kn_wall: float
    ks_wall: float
    youngs: list[float]
    poisson: list[float]


def contact_law(spec: Spec, grains: Grains) -> ContactLaw:
    """The numbers of the spec's contact law for these grains."""
    c, n_types = spec.contact, len(grains.sizes) + 1
    if c.law == "linear":
        kn, ks = stated(c.kn, "contact.kn"), stated(c.ks, "contact.ks")
        kn_w = c.wall.kn if c.wall.kn is not None else kn
        ks_w = c.wall.ks if c.wall.ks is not None else ks
        critical = math.sqrt(grains.m_min / max(kn, kn_w))
        return ContactLaw(critical, kn, kn_w, ks_w, [0.0] * n_types, [0.0] * n_types)
    youngs, nu = stated(c.youngs_modulus, "contact.youngs_modulus"), stated(c.poisson_ratio, "contact.poisson_ratio")
    e_w = c.wall.youngs_modulus or youngs
    nu_w = c.wall.poisson_ratio if c.wall.poisson_ratio is not None else nu
    shear_mod = youngs / (2 * (1 + nu))
    critical = math.pi * grains.d_min / 2 * math.sqrt(spec.particles.density / shear_mod) / (0.1631 * nu + 0.8766)
    sigma3 = spec.stages.isotropic.sigma3
    k_ref = hertz_tangent_stiffness(youngs, nu, grains.d_mean, sigma3 * grains.d_mean**2)
    return ContactLaw(critical, k_ref, 0.0, 0.0, [youngs] * len(grains.sizes) + [float(e_w)],
                      [nu] * len(grains.sizes) + [float(nu_w)])


@dataclass(frozen=True)
class PairTables:
    """The per-type-pair contact properties (row-major, the wall type last); the stiffness and
    damping tables are empty for the Hertz law (the solver derives them)."""

    kn: list[float]
    kt: list[float]
    gamman: list[float]
    gammat: list[float]
    friction: list[float]
    friction_prep: list[float]
    restitution: list[float]
    rolling: list[float]


def _by_wall(grain: float, wall: float, wall_type: int) -> Combine:
    """The wall's value for a pair with the wall, else the grains'."""
    return lambda i, j, a, b: float(wall if wall_type in (i + 1, j + 1) else grain)


def _damping(c: Contact, grains: Grains, stiffness: Combine, zeta: float) -> Combine:
    """γ = 2 ζ sqrt(m_eff k) per pair (the wall's mass infinite; 0 wall-wall and for Hertz)."""
    wall_type, masses = grains.wall_type, grains.masses

    def combine(i: int, j: int, a: float, b: float) -> float:
        if c.law != "linear" or (i + 1 == wall_type and j + 1 == wall_type):
            return 0.0
        mi = masses[i] if i + 1 != wall_type else math.inf
        mj = masses[j] if j + 1 != wall_type else math.inf
        m_eff = 1 / (1 / mi + 1 / mj)
        k = stiffness(i, j, 0, 0)
        return 2 * zeta * math.sqrt(m_eff * k)

    return combine


def pair_tables(spec: Spec, grains: Grains, law: ContactLaw) -> PairTables:
    """Every per-type-pair table of the spec's contact for these grains."""
    c, s = spec.contact, spec.sample
    wall_type = grains.wall_type
    zeta = c.damping.critical_ratio()
    e = restitution(zeta)
    types = [0.0] * len(grains.sizes)
    prep_mu = s.generation.preparation_friction
    prep_mu = c.friction if prep_mu is None else prep_mu
    rolling = c.rolling_friction or 0.0
    if c.law == "linear":
        normal = _by_wall(stated(c.kn, "contact.kn"), law.kn_wall, wall_type)
        tangential = _by_wall(stated(c.ks, "contact.ks"), law.ks_wall, wall_type)
        kn, kt = pair_matrix(types, 0.0, normal), pair_matrix(types, 0.0, tangential)
        gamman = pair_matrix(types, 0.0, _damping(c, grains, normal, zeta))
        gammat = pair_matrix(types, 0.0, _damping(c, grains, tangential, zeta))
    else:
        kn, kt, gamman, gammat = [], [], [], []
    return PairTables(kn, kt, gamman, gammat,
                      friction=pair_matrix(types, 0.0, _by_wall(c.friction, c.wall.friction, wall_type)),
                      friction_prep=pair_matrix(types, 0.0, _by_wall(prep_mu, c.wall.friction, wall_type)),
                      restitution=pair_matrix(types, 0.0, lambda i, j, a, b: e),
                      rolling=pair_matrix(types, 0.0, lambda i, j, a, b: float(rolling)))
