"""Time: the time step, the shear strain rate, and every stage's length in time steps.

dt = ``numerics.timestep`` or ``timestep_fraction`` · dt_c (:mod:`.contact`); an override above
dt_c is noted. Inertia number, seed 000 Eq. 2: I = ε̇ sqrt(m / (σ3 d)), with d the number-mean
diameter and m the mass of a grain of that diameter. (This is sqrt(π/6) ≈ 0.72 times the GDR
MiDi form ε̇ d sqrt(ρ/σ3); ctt uses the seed's form.) Hence ε̇ = I sqrt(σ3 d / m).

Every stage runs in whole control intervals (chunks, :mod:`.control`): the shear stage as phases
of constant platen velocity (+1 loading, −1 unloading, with an unload-reload cycle); radius
growth at ``sample.generation.growth_rate`` (ln-radius per second; absent:
``GROWTH_PER_CRITICAL_STEP`` per critical time step, a rate of the grains' own dynamics that no
shear rate changes); settling for at least 10 control intervals or 5 wave crossings, or after a
gravity deposition three free-fall times of the column, then, under a viscous drag
(``SETTLE_DRAG_INTERVALS``), until the grains are still (:func:`settle_criterion`, at most
``SETTLE_BUDGET_CRITICAL_STEPS`` critical steps, else the run fails); the top platen's approach onto the deposit at half the wall's speed cap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from orchestrator.plan.geometry import Geometry
from orchestrator.plan.sizes import Grains
from orchestrator.spec.model import Spec

#: Default radius growth: this increase of ln r per critical time step dt_c (a contact lasts about
#: 2-3 dt_c: its overlap grows by about 1e-3 of a diameter while it lasts).
GROWTH_PER_CRITICAL_STEP = 5e-4
#: The generation is settled when the grains' r.m.s. speed is below this fraction of the default
#: growth speed d_mean · GROWTH_PER_CRITICAL_STEP / dt_c ...
SETTLE_SPEED_FRACTION = 0.1
#: ... and no two grains overlap by more than this fraction of the smallest diameter.
SETTLE_MAX_OVERLAP = 0.01
#: While it waits for stillness the generation damps the grains' motion by a viscous drag of
#: relaxation time m/b = this many control intervals (a loose, unloaded packing would otherwise
#: cool as a granular gas, by Haff's law: speed ~ 1/t).
SETTLE_DRAG_INTERVALS = 4
#: The settling's step budget, in critical time steps: a generation still moving after it fails.
SETTLE_BUDGET_CRITICAL_STEPS = 2e5
#: A stage that consolidates at constant stress is over when the sample creeps at less than this
#: fraction of the shear's axial strain rate (the isotropic stage: the height over a control
#: interval; the membrane's settling: its radius): a tenth of the test's own rate.
CREEP_FRACTION_OF_SHEAR_RATE = 0.1
#: The shear stage's first rows are dense: EARLY_ROWS rows over the first EARLY_STRAIN of axial
#: strain (one per control interval at least, never sparser than output_interval: within an
#: interval the lateral servo does not act, and rows every 5 steps gave membrane/Lamé-wall E_i
#: 0.74 on the mean of five smoke packings against 1.04 at whole intervals), so that the
#: initial modulus is a tangent fitted on many points where the curve is straight (the cost:
#: EARLY_ROWS extra table rows and contact-force snapshots).
EARLY_ROWS = 20
EARLY_STRAIN = 1e-3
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
    settle_steps: int  # the settling's first run (at least), before the stillness test
    settle_max_chunks: int  # then at most this many control intervals until the grains are still
    settle_speed: float  # m/s: the r.m.s. grain speed below which they are still ...
    settle_overlap: float  # m: ... with no grain-grain overlap above this
    growth_rate: float  # 1/s: d(ln r)/dt of the radius growth (0 without)
    settle_drag: list[float]  # N s/m: each size class's drag b = m / (SETTLE_DRAG_INTERVALS control intervals)
    approach_steps: int
    iso_max_chunks: int
    shear_steps: int
    shear_chunks: int
    shear_phases: list[dict[str, int]]
    output_steps: int
    snapshot_steps: int
    early_output_steps: int  # the dense first rows: one every early_output_steps steps ...
    early_chunks: int  # ... over the first early_chunks control intervals of shear (0: no dense rows)


def growth_rate(spec: Spec, critical: float) -> float:
    """d(ln r)/dt of the radius growth: the spec's, or ``GROWTH_PER_CRITICAL_STEP`` per dt_c."""
    given = spec.sample.generation.growth_rate
    return given if given is not None else GROWTH_PER_CRITICAL_STEP / critical


def settle_criterion(grains: Grains, critical: float) -> tuple[float, float]:
    """(r.m.s. speed, largest overlap) under which the generated grains count as still (SI)."""
    speed = SETTLE_SPEED_FRACTION * grains.d_mean * GROWTH_PER_CRITICAL_STEP / critical
    return speed, SETTLE_MAX_OVERLAP * grains.d_min


def schedule(spec: Spec, grains: Grains, geo: Geometry, strain_rate: float, dt: float, control: int,
             crossing_time: float, max_wall_speed: float, critical: float) -> Schedule:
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
    early_output_steps = output_steps  # EARLY_ROWS 0: no dense rows (bench/validate_initial_modulus.py's cost)
    if EARLY_ROWS > 0:
        early_output_steps = min(output_steps, chunks(EARLY_STRAIN / EARLY_ROWS / (strain_rate * dt)) * control)
    early_chunks = 0
    if early_output_steps < output_steps:
        early_chunks = min(shear_phases[0]["chunks"], EARLY_ROWS * early_output_steps // control)
    snapshot_steps = max(1, round(shear.snapshot_interval / (strain_rate * dt) / output_steps)) * output_steps

    scale = s.generation.initial_scale if s.generation.method == "radius_growth" else 1.0
    rate = growth_rate(spec, critical) if scale < 1 else 0.0
    growth_steps = chunks(math.log(1 / scale) / rate / dt) * control if scale < 1 else 0
    settle_steps = chunks(max(10 * control, 5 * crossing_time / dt)) * control
    approach_steps = 0
    if geo.gravity:
        settle_steps = chunks(3 * math.sqrt(2 * geo.column_height / GRAVITY) / dt) * control
        # after deposition the top platen comes down onto the deposit at up to half the speed cap,
        # to the highest grain centre plus approach_clearance (a largest radius and half a mean diameter)
        deposit = grains.solid_volume / (DEPOSIT_FRACTION * math.pi * geo.radius0**2)
        approach_steps = chunks(max(0.0, geo.column_height - deposit) / (0.5 * max_wall_speed * dt)) * control
    speed, overlap = settle_criterion(grains, critical)
    drag = [t.mass / (SETTLE_DRAG_INTERVALS * control * dt) for t in grains.sizes]
    # a packing file is consolidated already (its contacts carry load): no stillness test
    budget = 0 if s.generation.method == "file" else chunks(SETTLE_BUDGET_CRITICAL_STEPS * critical / dt)
    return Schedule(scale, growth_steps, settle_steps, budget, speed,
                    overlap, rate, drag, approach_steps, chunks(spec.stages.isotropic.max_steps),
                    shear_chunks * control, shear_chunks, shear_phases, output_steps, snapshot_steps,
                    early_output_steps, early_chunks)
