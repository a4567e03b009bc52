"""Physical plausibility of a valid spec: checks that need several values or the derived plan.

The spec models (:mod:`orchestrator.spec.model`) bound each value on its own; this module refuses
combinations under which a run would mean nothing or never end, before any grain is placed
(:func:`check_spec`) and once the plan is derived (:func:`check_plan`). The ranges and why
are in docs/security.md.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from orchestrator.core.errors import SpecError, shown
from orchestrator.plan.gains import boundary_control
from orchestrator.plan.contact import stated
from orchestrator.plan.packing import particle_count
from orchestrator.spec.model import MAX_PARTICLES, Spec

if TYPE_CHECKING:
    from orchestrator.plan.build import Plan

#: largest contact overlap at σ3 (as a fraction of the grain diameter) under which the linear and
#: Hertz laws still describe grains in contact rather than grains pushed into one another
MAX_OVERLAP_FRACTION = 0.05
#: the sample must be at least this many of its largest grains across and high
MIN_GRAINS_ACROSS = 4
#: the shear stage must see at least this many updates of the wall and platen controllers
MIN_CONTROL_UPDATES = 10
#: the largest number of time steps ctt will plan for one stage (LIGGGHTS counts a run in int32)
MAX_STAGE_STEPS = 2_000_000_000


def _fail(source: str, key: str, value: object, allowed: str) -> None:
    raise SpecError([f"{source}: {key} = {shown(value)}: allowed: {allowed}"])


def contact_overlap_fraction(spec: Spec) -> float:
    """The overlap/diameter of a contact between two of the largest grains carrying σ3 d²
    (the typical force of a grain contact under the cell pressure)."""
    c, d = spec.contact, max(row.diameter for row in spec.particles.psd)
    force = spec.stages.isotropic.sigma3 * d**2
    if c.law == "linear":
        return force / stated(c.kn, "contact.kn") / d
    # Hertz: F = 4/3 E* sqrt(R*) δ^1.5, equal spheres: E* = E / (2 (1 - ν²)), R* = d / 4
    e_star = stated(c.youngs_modulus, "contact.youngs_modulus") / (2 * (1 - stated(c.poisson_ratio, "contact.poisson_ratio") ** 2))
    delta = (3 * force / (4 * e_star * math.sqrt(d / 4))) ** (2 / 3)
    return delta / d


def check_spec(spec: Spec, source: str) -> None:
    """Refuse a spec whose values together make no meaningful test (one SpecError line)."""
    if spec.sample.generation.method != "file":
        n = particle_count(spec)
        if n > MAX_PARTICLES:
            _fail(source, "particles.porosity", spec.particles.porosity,
                  f"a sample of at most {MAX_PARTICLES:,} grains (this size distribution, porosity and sample "
                  f"give {n:,}: larger grains or a smaller sample)")
    d_max = max(row.diameter for row in spec.particles.psd)
    if spec.sample.height < MIN_GRAINS_ACROSS * d_max:
        _fail(source, "sample.height", spec.sample.height,
              f"at least {MIN_GRAINS_ACROSS} of the largest grains ({MIN_GRAINS_ACROSS * d_max:.4g} m): a shorter "
              "sample is a few grains wedged between the platens, not a triaxial specimen")
    overlap = contact_overlap_fraction(spec)
    if overlap > MAX_OVERLAP_FRACTION:
        key = "contact.kn" if spec.contact.law == "linear" else "contact.youngs_modulus"
        value = spec.contact.kn if spec.contact.law == "linear" else spec.contact.youngs_modulus
        _fail(source, key, value,
              f"a contact stiff enough for sigma3 = {spec.stages.isotropic.sigma3:g} Pa: the grains would overlap "
              f"by {100 * overlap:.3g} % of a diameter (at most {100 * MAX_OVERLAP_FRACTION:g} %)")


def check_plan(spec: Spec, plan: "Plan", source: str) -> None:
    """Refuse a plan whose time step or controller cannot work (one SpecError line)."""
    dt, critical = plan.timestep, plan.critical_timestep
    if spec.numerics.timestep is not None and dt > critical:
        _fail(source, "numerics.timestep", dt, f"at most the critical time step {critical:.4g} s of this contact "
              "law and the lightest grain (above it the integration is unstable)")
    control = plan.control_interval
    shear_time = spec.stages.shear.target_axial_strain / plan.strain_rate
    if control * dt > shear_time / MIN_CONTROL_UPDATES:
        b = boundary_control(spec)
        _fail(source, "boundary.control_time", b.control_time if b.control_time is not None else control * dt,
              f"at most a {MIN_CONTROL_UPDATES}th of the shear stage ({shear_time / MIN_CONTROL_UPDATES:.4g} s): "
              "the wall and platen controllers must act during shear")
    shear_steps = plan.shear_steps
    if shear_steps > MAX_STAGE_STEPS:
        _fail(source, "stages.shear", f"{shear_steps:.3g} time steps",
              f"at most {MAX_STAGE_STEPS:.3g} steps (a faster rate: a larger inertia_number or strain_rate)")
