"""Time: the time step, the shear strain rate, and every stage's length in time steps.

dt = ``numerics.timestep`` or ``timestep_fraction`` · dt_c (:mod:`.contact`); an override above
dt_c is noted. Inertia number, seed 000 Eq. 2: I = ε̇ sqrt(m / (σ3 d)), with d the number-mean
diameter and m the mass of a grain of that diameter. (This is sqrt(π/6) ≈ 0.72 times the GDR
MiDi form ε̇ d sqrt(ρ/σ3); ctt uses the seed's form.) Hence ε̇ = I sqrt(σ3 d / m).

Every stage runs in whole control intervals (chunks, :mod:`.control`): the shear stage as phases
of constant platen velocity (+1 loading, −1 unloading, with an unload-reload cycle); radius
growth at ``GROWTH_RATE_FACTOR`` times the shear strain rate (in ln-radius per second); settling
for 10 control intervals or 5 wave crossings, or after a gravity deposition three free-fall
times of the column; the top platen's approach onto the deposit at half the wall's speed cap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from orchestrator.plan.geometry import Geometry
from orchestrator.plan.sizes import Grains
from orchestrator.spec.model import Spec

#: Radius growth runs at this multiple of the shear strain rate (in ln-radius per second).
GROWTH_RATE_FACTOR = 20.0
#: A gravity deposit's solid fraction, for the height the top platen approaches
DEPOSIT_FRACTION = 0.55
GRAVITY = 9.81


def time_step(spec: Spec, critical: float) -> tuple[float, list[str]]:
    """The time step and a note when an override exceeds the critical step."""
    dt = spec.numerics.timestep or spec.numerics.timestep_fraction * critical
    notes = []
    if dt > critical:
        notes.append(f"timestep override {dt:.3g} s exceeds the critical step {critical:.3g} s")
    return dt, notes


def shear_rate(spec: Spec, grains: Grains) -> tuple[float, float]:
    """(strain rate, inertia number) of the shear stage: the one given, the other derived."""
    shear, sigma3 = spec.stages.shear, spec.stages.isotropic.sigma3
    if shear.strain_rate is not None:
        strain_rate = shear.strain_rate
        return strain_rate, strain_rate * math.sqrt(grains.m_mean / (sigma3 * grains.d_mean))
    inertia = shear.inertia
    return inertia * math.sqrt(sigma3 * grains.d_mean / grains.m_mean), inertia


@dataclass(frozen=True)
class Schedule:
    """Every stage's length in time steps (or control intervals, ``*_chunks``)."""

    initial_scale: float
    growth_steps: int
    settle_steps: int
    approach_steps: int
    iso_max_chunks: int
    shear_steps: int
    shear_chunks: int
    shear_phases: list[dict[str, int]]
    output_steps: int
    snapshot_steps: int


def schedule(spec: Spec, grains: Grains, geo: Geometry, strain_rate: float, dt: float, control: int,
             crossing_time: float, max_wall_speed: float) -> Schedule:
    """The stages' step counts, in whole control intervals of ``control`` time steps."""
    s, shear = spec.sample, spec.stages.shear

    def chunks(steps: float) -> int:
        """Whole control intervals covering ``steps``."""
        return max(1, math.ceil(steps / control))

    shear_chunks = chunks(shear.target_axial_strain / (strain_rate * dt))
    # the shear stage as phases of constant platen velocity: +1 loading, -1 unloading
    if shear.unload_reload is None:
        shear_phases = [{"direction": 1, "chunks": shear_chunks}]
    else:
        cycle = shear.unload_reload
        first = chunks(cycle.at_axial_strain / (strain_rate * dt))
        back = chunks(cycle.amplitude / (strain_rate * dt))
        rest = max(1, shear_chunks - first + back)
        shear_phases = [{"direction": 1, "chunks": first}, {"direction": -1, "chunks": back},
                        {"direction": 1, "chunks": rest}]
        shear_chunks = first + back + rest
    output_steps = chunks(shear.output_interval / (strain_rate * dt)) * control
    snapshot_steps = max(1, round(shear.snapshot_interval / (strain_rate * dt) / output_steps)) * output_steps

    scale = s.generation.initial_scale if s.generation.method == "radius_growth" else 1.0
    growth_rate = GROWTH_RATE_FACTOR * strain_rate
    growth_steps = chunks(math.log(1 / scale) / growth_rate / dt) * control if scale < 1 else 0
    settle_steps = chunks(max(10 * control, 5 * crossing_time / dt)) * control
    approach_steps = 0
    if geo.gravity:
        settle_steps = chunks(3 * math.sqrt(2 * geo.column_height / GRAVITY) / dt) * control
        # after deposition the top platen comes down onto the deposit at up to half the speed cap,
        # to the highest grain centre plus approach_clearance (a largest radius and half a mean diameter)
        deposit = grains.solid_volume / (DEPOSIT_FRACTION * math.pi * geo.radius0**2)
        approach_steps = chunks(max(0.0, geo.column_height - deposit) / (0.5 * max_wall_speed * dt)) * control
    return Schedule(scale, growth_steps, settle_steps, approach_steps, chunks(spec.stages.isotropic.max_steps),
                    shear_chunks * control, shear_chunks, shear_phases, output_steps, snapshot_steps)
