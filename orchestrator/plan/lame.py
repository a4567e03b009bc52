"""The Lamé thick-cylinder law that drives the rigid lateral wall (seed 004).

Seed 004 names the method but gives no formula. For a thick elastic cylinder (inner radius
r1, outer radius r2, modulus E, Poisson's ratio ν, plane stress) loaded by an inner pressure
P1 and an outer pressure P2, the radial displacement of the inner face is

    u(r1) = r1 [(1-ν)(P1 r1² - P2 r2²) + (1+ν)(P1 - P2) r2²] / [E (r2² - r1²)].

This is a *total* displacement from the unstressed state: at P1 = P2 = P it is
-(1-ν) P r1 / E, not zero. Applied as a per-interval increment, as a servo needs, it would
keep shrinking the wall at equilibrium. ctt therefore uses the increment caused by the
pressure *excess* ΔP = P1 - P2 (superposition of an inner load ΔP on the equilibrium state),

    Δr = C ΔP,   C = ∂u/∂P1 = r1 [(1-ν) r1² + (1+ν) r2²] / [E (r2² - r1²)],

which vanishes at the target, scaled by an under-relaxation factor and capped in speed.
"""

from __future__ import annotations


def lame_displacement(p1: float, p2: float, r1: float, r2: float, youngs: float, poisson: float) -> float:
    """Total inner-face radial displacement u(r1) of a thick cylinder (positive outward)."""
    num = (1 - poisson) * (p1 * r1**2 - p2 * r2**2) + (1 + poisson) * (p1 - p2) * r2**2
    return r1 * num / (youngs * (r2**2 - r1**2))


def lame_compliance(r1: float, r2: float, youngs: float, poisson: float) -> float:
    """C = ∂u(r1)/∂P1 (m/Pa): the wall's radial compliance under inner pressure."""
    return r1 * ((1 - poisson) * r1**2 + (1 + poisson) * r2**2) / (youngs * (r2**2 - r1**2))


def wall_step(p1: float, p2: float, compliance: float, relaxation: float, max_step: float) -> float:
    """Radial wall displacement for one control interval: λ C (P1 - P2), clipped to ±max_step."""
    step = relaxation * compliance * (p1 - p2)
    return max(-max_step, min(max_step, step))
