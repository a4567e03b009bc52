"""The physics plan: every number derived from the spec, computed once and recorded.

Templates only format these numbers. The plan is written to ``plan.json`` in the run
directory, so a run tells exactly what time step, rates, gains and step counts it used.
:func:`make_plan` composes one module per concern, each with its definitions (SI, compression
positive):

- :mod:`.sizes`: size classes as atom types, counts, masses, mean and extreme diameters;
- :mod:`.contact`: the critical time step, the reference stiffness and the type-pair tables;
- :mod:`.timing`: the time step, the strain rate and inertia number, every stage's step counts;
- :mod:`.control`: the control interval, the Lamé wall's and the platens' gains and limits;
- :mod:`.geometry`: the sample, the deposition column, the box and the platens.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from orchestrator.plan.contact import contact_law, pair_tables
from orchestrator.plan.gains import LAME_INTEGRAL_INTERVALS, LAME_MAX_LOOP_GAIN, PLATEN_INTEGRAL_INTERVALS, servo
from orchestrator.plan.geometry import geometry
from orchestrator.plan.sizes import SizeType, grains, size_classes
from orchestrator.plan.timing import CREEP_FRACTION_OF_SHEAR_RATE, schedule, shear_rate, time_step
from orchestrator.spec.model import Spec

__all__ = ["LAME_MAX_LOOP_GAIN", "Plan", "SizeType", "make_plan", "size_classes"]


@dataclass(frozen=True)
class Plan:
    """Derived numbers for one test (SI)."""

    #: the spec's boundary.type: 'lame_wall', 'membrane' or 'periodic'
    boundary: str
    n_particles: int
    sizes: list[SizeType]
    wall_type: int
    n_types: int
    d_mean: float
    d_min: float
    m_mean: float
    timestep: float
    critical_timestep: float
    stiffness_ref: float
    skin: float
    #: neighbour-list bin size, one cutoff (d_max + skin): the list is rebuilt at every control
    #: interval, and one-cutoff bins (27-bin stencil) build fastest for these samples
    neighbor_bin: float
    # damping / law parameters per type pair (row-major n_types x n_types)
    kn: list[float]
    kt: list[float]
    gamman: list[float]
    gammat: list[float]
    friction: list[float]
    friction_prep: list[float]
    restitution: list[float]
    youngs: list[float]
    poisson: list[float]
    rolling: list[float]
    # geometry
    radius0: float
    height0: float
    column_height: float
    box: list[float]
    platen_half: float
    # Lamé wall control
    lame_outer_radius: float
    lame_compliance: float
    control_interval: int
    control_time: float
    max_wall_speed: float
    max_wall_step: float
    lame_step: float
    lame_integral: float
    lame_relaxation: float  # λ the wall rule uses: boundary.relaxation, lowered to cap the loop gain
    lame_loop_gain: float  # the loop gain estimate λ·C·M/R at that λ (at most LAME_MAX_LOOP_GAIN)
    # platen servo (orchestrator/control/servo.py): v = platen_gain (e + platen_integral S)
    platen_gain: float
    platen_integral: float
    # periodic cell servo (orchestrator/control/cell.py; zeros without a periodic cell): the strain
    # rate of a side (extension positive) is cell_gain (e + cell_integral S), limited to cell_max_rate
    cell_gain: float
    cell_integral: float
    cell_max_rate: float
    # generation
    initial_scale: float
    growth_steps: int
    settle_steps: int
    #: then at most settle_max_chunks control intervals until the grains are still: r.m.s. speed
    #: below settle_speed (m/s) and no grain-grain overlap above settle_overlap (m); else the run fails
    settle_max_chunks: int
    settle_speed: float
    settle_overlap: float
    growth_rate: float  # d(ln r)/dt of the radius growth (1/s; 0 without growth)
    settle_drag: list[float]  # each size class's viscous drag b (N s/m) while the generation settles
    gravity: bool
    approach_steps: int
    approach_clearance: float
    # isotropic
    sigma3: float
    iso_max_chunks: int
    #: the isotropic stage is over only once the height changes over a control interval by less than
    #: this (m): CREEP_FRACTION_OF_SHEAR_RATE of what shear will do to it (control.stop.isotropic_done)
    iso_creep_limit: float
    # shear
    strain_rate: float
    inertia_number: float
    shear_steps: int
    shear_chunks: int
    shear_phases: list[dict[str, int]]
    output_steps: int
    snapshot_steps: int
    #: the dense first rows of shear (timing.EARLY_ROWS): every early_output_steps steps over the
    #: first early_chunks control intervals (0: the output interval is already that dense)
    early_output_steps: int
    early_chunks: int
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def make_plan(spec: Spec, classes: list[tuple[float, int]] | None = None) -> Plan:
    """Derive the plan. ``classes`` (diameter, count) overrides the spec's distribution,
    for a packing read from a file."""
    g = grains(spec, classes)
    law = contact_law(spec, g)
    dt, notes = time_step(spec, law.critical_timestep)
    tables = pair_tables(spec, g, law)
    geo = geometry(spec, g)
    strain_rate, inertia = shear_rate(spec, g)
    ctl = servo(spec, g, law.stiffness_ref, law.critical_timestep, dt, geo.radius0, strain_rate)
    stages = schedule(spec, g, geo, strain_rate, dt, ctl.control_interval, ctl.crossing_time, ctl.max_wall_speed,
                      law.critical_timestep)
    control = ctl.control_interval
    return Plan(
        boundary=spec.boundary.type, n_particles=g.n, sizes=g.sizes, wall_type=g.wall_type, n_types=g.wall_type, d_mean=g.d_mean, d_min=g.d_min,
        m_mean=g.m_mean, timestep=dt, critical_timestep=law.critical_timestep, stiffness_ref=law.stiffness_ref,
        skin=ctl.skin, neighbor_bin=g.d_max + ctl.skin,
        kn=tables.kn, kt=tables.kt, gamman=tables.gamman, gammat=tables.gammat, friction=tables.friction,
        friction_prep=tables.friction_prep, restitution=tables.restitution, youngs=law.youngs, poisson=law.poisson,
        rolling=tables.rolling,
        radius0=geo.radius0, height0=geo.height0, column_height=geo.column_height, box=geo.box,
        platen_half=geo.platen_half,
        lame_outer_radius=ctl.lame_outer_radius, lame_compliance=ctl.lame_compliance, control_interval=control,
        control_time=control * dt,
        max_wall_speed=ctl.max_wall_speed, max_wall_step=ctl.max_wall_speed * control * dt,
        lame_step=ctl.lame_relaxation * ctl.lame_compliance, lame_integral=1.0 / LAME_INTEGRAL_INTERVALS,
        lame_relaxation=ctl.lame_relaxation,
        lame_loop_gain=ctl.lame_relaxation * ctl.lame_compliance * ctl.modulus / geo.radius0,
        platen_gain=ctl.platen_gain, platen_integral=1.0 / PLATEN_INTEGRAL_INTERVALS,
        cell_gain=ctl.cell_gain, cell_integral=ctl.cell_integral, cell_max_rate=ctl.cell_max_rate,
        initial_scale=stages.initial_scale, growth_steps=stages.growth_steps, settle_steps=stages.settle_steps,
        settle_max_chunks=stages.settle_max_chunks, settle_speed=stages.settle_speed,
        settle_overlap=stages.settle_overlap, growth_rate=stages.growth_rate, settle_drag=stages.settle_drag,
        gravity=geo.gravity, approach_steps=stages.approach_steps, approach_clearance=geo.approach_clearance,
        sigma3=spec.stages.isotropic.sigma3, iso_max_chunks=stages.iso_max_chunks,
        iso_creep_limit=CREEP_FRACTION_OF_SHEAR_RATE * strain_rate * control * dt * geo.height0,
        strain_rate=strain_rate, inertia_number=inertia, shear_steps=stages.shear_steps,
        shear_chunks=stages.shear_chunks, shear_phases=stages.shear_phases,
        output_steps=stages.output_steps, snapshot_steps=stages.snapshot_steps,
        early_output_steps=stages.early_output_steps, early_chunks=stages.early_chunks, notes=notes + ctl.notes,
    )
