"""The servos: the control interval, the Lamé wall's gains and limits, the platen servo's gain.

The servos update every control interval, ``boundary.control_time`` (default
``CONTROL_CRITICAL_STEPS`` critical time steps) rounded to whole time steps, at least
``MIN_CONTROL_STEPS``. The reference modulus of the packing is M = k_ref / d_mean (order of
magnitude of the constrained modulus of a packing with Z ≈ 6, φ ≈ 0.6: Zφ k/(π d) ≈ 1.1 k/d).

Lamé wall (:mod:`.lame`): R += λ C (σr − σ3) per interval, C the wall's radial compliance. Its
loop gain λ·C·M/R is capped at ``LAME_MAX_LOOP_GAIN`` by lowering λ; an integral term acts over
``LAME_INTEGRAL_INTERVALS`` intervals. The wall moves at most ``boundary.max_speed``, and never
more than half the neighbour-list skin per time step. Platens (:mod:`orchestrator.control.servo`):
proportional gain λ (H/2) / (M T_c), so that an error e asks for the strain λ e / M of the half
height over one interval, and an integral term over ``PLATEN_INTEGRAL_INTERVALS`` intervals.

Periodic cell (:mod:`orchestrator.control.cell`): each side's strain rate (extension positive) is
k_p (e + S / ``CELL_INTEGRAL_INTERVALS``), e = σ − σ3 its mean stress error over the last interval
and S the sum of the errors (with anti-windup), k_p = λ / (M T_c): an error e asks for the strain
λ e / M over one interval T_c, a loop gain λ ≤ 1 of the discrete integrator the cell is. The rate
is capped at ``boundary.max_strain_rate`` (absent: ``CELL_RATE_FACTOR`` times the shear rate and
at least the rate of inertia number ``CELL_MIN_INERTIA``), and so that no side moves more than
half the skin per time step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from orchestrator.plan.lame import lame_compliance
from orchestrator.plan.sizes import Grains
from orchestrator.spec.model import LameWall, PeriodicCell, Spec

#: Integral time of the wall servo, in control intervals (removes the lag behind dilation).
LAME_INTEGRAL_INTERVALS = 10
#: Largest Lamé loop gain estimate λ·C·M/R (M = k/d overestimates the packing stiffness). The wall
#: rule R += λ C (σr − σ3) per interval is a discrete integrator: at a higher gain it over-corrects,
#: and a 6075-grain, D = 24 mm sample's wall locked into a ±max_wall_step limit cycle (gain 4.27;
#: 3.0 did not settle either; 2.5 and 2.0 settled). A higher estimate lowers the relaxation to this.
LAME_MAX_LOOP_GAIN = 2.0
#: Integral time of the platen servo, in control intervals. Its plant is an integrator whose loop
#: gain per interval is g = λ M_true / M, and M = k/d overestimates a compacting packing's tangent
#: modulus up to a hundredfold (seed 000 at 50 kPa: g ≈ 0.005). A PI servo of integral weight w on
#: such a plant has the damping ratio sqrt(g / w) / 2: w = 0.01 keeps it at 0.35 or more down to
#: g = 0.005 and removes a creeping sample's steady error within a few 1/sqrt(g w) ≈ 140 intervals.
PLATEN_INTEGRAL_INTERVALS = 100
#: Integral time of the cell servo, in control intervals (as the Lamé wall's).
CELL_INTEGRAL_INTERVALS = 10
#: The cell servo's default rate cap, as a multiple of the shear strain rate ...
CELL_RATE_FACTOR = 10.0
#: ... and at least the strain rate of this inertia number at σ3 (seed 000 Eq. 2).
CELL_MIN_INERTIA = 1e-3
#: Default servo control period, in critical time steps (spec: boundary.control_time).
CONTROL_CRITICAL_STEPS = 10.0
#: Fewest time steps in one control interval (the YADE sampler reads forces every 5 steps).
MIN_CONTROL_STEPS = 5
#: The packing's bulk density for the compression-wave speed, as a multiple of the grain density.
BULK_DENSITY_FRACTION = 0.6


def rigid_wall(spec: Spec) -> LameWall | None:
    """The rigid Lamé wall of the isotropic stage (and of shear, unless the membrane replaces it);
    None for a periodic cell."""
    if spec.boundary.type == "periodic":
        return None
    return spec.boundary if spec.boundary.type == "lame_wall" else spec.boundary.isotropic_wall


def boundary_control(spec: Spec) -> LameWall | PeriodicCell:
    """The boundary whose servos the control settings (relaxation, control_time) belong to."""
    wall = rigid_wall(spec)
    if wall is not None:
        return wall
    assert isinstance(spec.boundary, PeriodicCell)
    return spec.boundary


@dataclass(frozen=True)
class Servo:
    """The servos' numbers (SI; the control interval in time steps) and the notes on what was capped."""

    modulus: float  # the packing's reference modulus k_ref / d_mean
    crossing_time: float  # a compression wave across the sample
    control_interval: int
    skin: float
    max_wall_speed: float
    lame_outer_radius: float
    lame_compliance: float
    lame_relaxation: float  # λ the wall rule uses: boundary.relaxation, lowered to cap the loop gain
    platen_gain: float
    cell_gain: float = 0.0  # k_p of the cell servo (1/(Pa s)); 0 without a periodic cell
    cell_integral: float = 0.0  # weight of the error sum
    cell_max_rate: float = 0.0  # the cell servo's strain-rate cap (1/s)
    notes: list[str] = field(default_factory=list)


def servo(spec: Spec, grains: Grains, stiffness_ref: float, critical: float, dt: float, radius0: float,
          strain_rate: float = 0.0) -> Servo:
    """The control interval, the Lamé wall's gains and limits and the platen gain, or the cell
    servo's gain and cap (``strain_rate``: the shear stage's, for the cell's default cap)."""
    b, s = boundary_control(spec), spec.sample
    notes: list[str] = []
    # servo control: interval from the compression-wave crossing time of the sample
    modulus = stiffness_ref / grains.d_mean
    bulk_density = spec.particles.density * BULK_DENSITY_FRACTION
    crossing = s.lateral_size / math.sqrt(modulus / bulk_density)
    control_time = b.control_time if b.control_time is not None else CONTROL_CRITICAL_STEPS * critical
    control = max(MIN_CONTROL_STEPS, round(control_time / dt))
    if control * dt > 1.5 * control_time:
        notes.append(f"boundary.control_time {control_time:.3g} s is shorter than {MIN_CONTROL_STEPS} time steps: "
                     f"the servo updates every {control * dt:.3g} s")
    skin = spec.numerics.skin_fraction * grains.d_min
    if isinstance(b, PeriodicCell):
        sigma3 = spec.stages.isotropic.sigma3
        default_cap = max(CELL_RATE_FACTOR * strain_rate,
                          CELL_MIN_INERTIA * math.sqrt(sigma3 * grains.d_mean / grains.m_mean))
        cap = b.max_strain_rate if b.max_strain_rate is not None else default_cap
        longest = max(s.lateral_size, s.height)
        skin_cap = 0.5 * skin / dt / longest
        if skin_cap < cap:
            notes.append(f"cell servo: strain-rate cap {cap:.3g} 1/s lowered to {skin_cap:.3g} 1/s (a side moves at "
                         "most half the skin per time step)")
            cap = skin_cap
        gain = b.relaxation / (modulus * control * dt)
        return Servo(modulus, crossing, control, skin, cap * longest, 0.0, 0.0, 0.0, 0.0,
                     gain, 1.0 / CELL_INTEGRAL_INTERVALS, cap, notes)
    max_speed = min(b.max_speed, 0.5 * skin / dt)
    outer = radius0 + b.thickness
    compliance = lame_compliance(radius0, outer, b.youngs_modulus, b.poisson_ratio)
    loop_gain = b.relaxation * compliance * modulus / radius0
    lame_relaxation = b.relaxation
    if loop_gain > LAME_MAX_LOOP_GAIN:
        lame_relaxation = b.relaxation * LAME_MAX_LOOP_GAIN / loop_gain
        notes.append(f"Lamé loop gain λ·C·M/R ≈ {loop_gain:.2f} (estimate) is above {LAME_MAX_LOOP_GAIN:g}: the wall "
                     f"servo uses relaxation {lame_relaxation:.3g} instead of {b.relaxation:g} (it would oscillate)")
    platen_gain = b.relaxation * (s.height / 2) / modulus / (control * dt)
    return Servo(modulus, crossing, control, skin, max_speed, outer, compliance, lame_relaxation, platen_gain,
                 notes=notes)
