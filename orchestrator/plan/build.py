"""The physics plan: every number derived from the spec, computed once and recorded.

Templates only format these numbers. The plan is written to ``plan.json`` in the run
directory, so a run tells exactly what time step, rates, gains and step counts it used.

Definitions (SI, compression positive):
- critical time step, linear law: dt_c = sqrt(m_min / k_max); Hertz: the Rayleigh step
  dt_R = π r_min sqrt(ρ/G) / (0.1631 ν + 0.8766). dt = timestep_fraction · dt_c.
- inertia number, seed 000 Eq. 2: I = ε̇ sqrt(m / (σ3 d)), with d the number-mean diameter
  and m the mass of a grain of that diameter. (This is sqrt(π/6) ≈ 0.72 times the GDR MiDi
  form ε̇ d sqrt(ρ/σ3); ctt uses the seed's form.) Hence ε̇ = I sqrt(σ3 d / m).
- reference modulus of the packing for the platen servo: M = k_ref / d (order of magnitude
  of the constrained modulus of a packing with Z ≈ 6, φ ≈ 0.6: Zφ k/(π d) ≈ 1.1 k/d).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from orchestrator.plan.lame import lame_compliance
from orchestrator.plan.packing import class_counts, particle_count
from orchestrator.spec.model import Spec

#: Solid fraction of the random loose placement before gravity deposition, counted in the volume
#: that grain centres can reach (radius R - d_max/2, height H - d_max): random sequential
#: addition of full-size spheres stalls well below 0.38 in a narrow cylinder.
GRAVITY_LOOSE_FRACTION = 0.25
#: Radius growth runs at this multiple of the shear strain rate (in ln-radius per second).
GROWTH_RATE_FACTOR = 20.0
#: Integral time of the wall servo, in control intervals (removes the lag behind dilation).
LAME_INTEGRAL_INTERVALS = 10
#: Largest Lamé loop gain estimate λ·C·M/R (M = k/d overestimates the packing stiffness). The wall
#: rule R += λ C (σr − σ3) per interval is a discrete integrator: at a higher gain it over-corrects,
#: and a 6075-grain, D = 24 mm sample's wall locked into a ±max_wall_step limit cycle (gain 4.27;
#: 3.0 did not settle either; 2.5 and 2.0 settled). A higher estimate lowers the relaxation to this.
LAME_MAX_LOOP_GAIN = 2.0
#: Default servo control period, in critical time steps (spec: boundary.control_time).
CONTROL_CRITICAL_STEPS = 10.0
#: Fewest time steps in one control interval (the YADE sampler reads forces every 5 steps).
MIN_CONTROL_STEPS = 5
#: The simulation box leaves room for this radial expansion of the lateral wall.
WALL_MAX_EXPANSION = 0.5


@dataclass(frozen=True)
class SizeType:
    """One size class mapped to one solver atom type."""

    type_id: int
    diameter: float
    mass: float
    count: int


@dataclass(frozen=True)
class Plan:
    """Derived numbers for one test (SI)."""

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
    # platen servo
    platen_gain: float
    # generation
    initial_scale: float
    growth_steps: int
    settle_steps: int
    gravity: bool
    approach_steps: int
    approach_clearance: float
    # isotropic
    sigma3: float
    iso_max_chunks: int
    # shear
    strain_rate: float
    inertia_number: float
    shear_steps: int
    shear_chunks: int
    shear_phases: list[dict[str, int]]
    output_steps: int
    snapshot_steps: int
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _pair(values: list[float], wall: float, combine) -> list[float]:
    """Row-major type-pair matrix for particle types (values) plus one wall type."""
    per_type = values + [wall]
    return [combine(i, j, a, b) for i, a in enumerate(per_type) for j, b in enumerate(per_type)]


def _hertz_tangent_stiffness(youngs: float, poisson: float, d: float, force: float) -> float:
    """Tangent normal stiffness dF/dδ of a Hertz contact of two equal spheres at ``force``."""
    e_star = youngs / (2 * (1 - poisson**2))
    r_star = d / 4
    # F = 4/3 E* sqrt(R*) δ^1.5  ->  k = 2 E* sqrt(R* δ)
    delta = (3 * force / (4 * e_star * math.sqrt(r_star))) ** (2 / 3)
    return 2 * e_star * math.sqrt(r_star * delta)


def size_classes(spec: Spec) -> list[tuple[float, int]]:
    """(diameter, count) of each size class drawn from the spec's distribution."""
    n = particle_count(spec)
    counts = class_counts(spec.particles.number_fractions(), n)
    return [(row.diameter, k) for row, k in zip(spec.particles.psd, counts)]


def make_plan(spec: Spec, classes: list[tuple[float, int]] | None = None) -> Plan:
    """Derive the plan. ``classes`` (diameter, count) overrides the spec's distribution,
    for a packing read from a file."""
    p, c, s = spec.particles, spec.contact, spec.sample
    # the rigid Lamé wall of the isotropic stage (and of shear, unless the membrane replaces it)
    b = spec.boundary if spec.boundary.type == "lame_wall" else spec.boundary.isotropic_wall
    iso, shear = spec.stages.isotropic, spec.stages.shear
    classes = classes if classes is not None else size_classes(spec)
    n = sum(k for _, k in classes)
    sizes = [SizeType(i + 1, d, p.density * math.pi / 6 * d**3, k) for i, (d, k) in enumerate(classes)]
    wall_type = len(sizes) + 1
    masses = [t.mass for t in sizes]
    d_mean = sum(t.diameter * t.count for t in sizes) / n
    d_min = min(t.diameter for t in sizes)
    m_min = min(masses)
    m_mean = p.density * math.pi / 6 * d_mean**3
    sigma3 = iso.sigma3
    zeta = c.damping.critical_ratio()
    restitution = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)) if zeta > 0 else 1.0

    if c.law == "linear":
        kn_w = c.wall.kn if c.wall.kn is not None else c.kn
        ks_w = c.wall.ks if c.wall.ks is not None else c.ks
        k_max = max(c.kn, kn_w)  # type: ignore[type-var]
        critical = math.sqrt(m_min / k_max)
        k_ref = float(c.kn)  # type: ignore[arg-type]
        youngs = [0.0] * (len(sizes) + 1)
        poisson = [0.0] * (len(sizes) + 1)
    else:
        e_w = c.wall.youngs_modulus or c.youngs_modulus
        nu_w = c.wall.poisson_ratio if c.wall.poisson_ratio is not None else c.poisson_ratio
        shear_mod = c.youngs_modulus / (2 * (1 + c.poisson_ratio))  # type: ignore[operator]
        critical = math.pi * d_min / 2 * math.sqrt(p.density / shear_mod) / (0.1631 * c.poisson_ratio + 0.8766)
        k_ref = _hertz_tangent_stiffness(c.youngs_modulus, c.poisson_ratio, d_mean, sigma3 * d_mean**2)  # type: ignore[arg-type]
        kn_w = ks_w = 0.0
        youngs = [float(c.youngs_modulus)] * len(sizes) + [float(e_w)]  # type: ignore[arg-type]
        poisson = [float(c.poisson_ratio)] * len(sizes) + [float(nu_w)]  # type: ignore[arg-type]
    dt = spec.numerics.timestep or spec.numerics.timestep_fraction * critical
    notes: list[str] = []
    if dt > critical:
        notes.append(f"timestep override {dt:.3g} s exceeds the critical step {critical:.3g} s")

    def stiff(kind: str):
        grain, wall = (c.kn, kn_w) if kind == "n" else (c.ks, ks_w)
        return lambda i, j, a, b: float(wall if wall_type in (i + 1, j + 1) else grain)

    def gamma(kind: str):
        def combine(i: int, j: int, a: float, b: float) -> float:
            if c.law != "linear" or (i + 1 == wall_type and j + 1 == wall_type):
                return 0.0
            mi = masses[i] if i + 1 != wall_type else math.inf
            mj = masses[j] if j + 1 != wall_type else math.inf
            m_eff = 1 / (1 / mi + 1 / mj)
            k = stiff(kind)(i, j, 0, 0)
            return 2 * zeta * math.sqrt(m_eff * k)
        return combine

    def mu(grain: float, wall_mu: float):
        return lambda i, j, a, b: float(wall_mu if wall_type in (i + 1, j + 1) else grain)

    rolling = c.rolling_friction or 0.0
    prep_mu = s.generation.preparation_friction
    prep_mu = c.friction if prep_mu is None else prep_mu
    types = [0.0] * len(sizes)

    # geometry
    radius0 = s.diameter / 2
    gravity = s.generation.method == "gravity"
    column = s.height
    d_max = max(t.diameter for t in sizes)
    if gravity:
        solids = sum(math.pi / 6 * t.diameter**3 * t.count for t in sizes)
        reach = math.pi * (radius0 - d_max / 2) ** 2
        column = max(s.height, solids / (GRAVITY_LOOSE_FRACTION * reach) + d_max)
    margin = 2 * d_max
    half = radius0 * (1 + WALL_MAX_EXPANSION) + margin
    box = [-half, half, -half, half, -margin - d_max, column + 2 * margin]

    # rates
    if shear.strain_rate is not None:
        strain_rate = shear.strain_rate
        inertia = strain_rate * math.sqrt(m_mean / (sigma3 * d_mean))
    else:
        inertia = shear.inertia
        strain_rate = inertia * math.sqrt(sigma3 * d_mean / m_mean)

    # servo control: interval from the compression-wave crossing time of the sample
    modulus = k_ref / d_mean
    bulk_density = p.density * 0.6
    crossing = s.diameter / math.sqrt(modulus / bulk_density)
    control_time = b.control_time if b.control_time is not None else CONTROL_CRITICAL_STEPS * critical
    control = max(MIN_CONTROL_STEPS, round(control_time / dt))
    if control * dt > 1.5 * control_time:
        notes.append(f"boundary.control_time {control_time:.3g} s is shorter than {MIN_CONTROL_STEPS} time steps: "
                     f"the servo updates every {control * dt:.3g} s")
    skin = spec.numerics.skin_fraction * d_min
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
    shear_steps = shear_chunks * control
    output_steps = chunks(shear.output_interval / (strain_rate * dt)) * control
    snapshot_steps = max(1, round(shear.snapshot_interval / (strain_rate * dt) / output_steps)) * output_steps

    scale = s.generation.initial_scale if s.generation.method == "radius_growth" else 1.0
    growth_rate = GROWTH_RATE_FACTOR * strain_rate
    growth_steps = chunks(math.log(1 / scale) / growth_rate / dt) * control if scale < 1 else 0
    settle_steps = chunks(max(10 * control, 5 * crossing / dt)) * control
    approach_steps = 0
    if gravity:
        settle_steps = chunks(3 * math.sqrt(2 * column / 9.81) / dt) * control
        # after deposition the top platen comes down onto the deposit at up to half the speed cap,
        # to the highest grain centre plus approach_clearance (a largest radius and half a mean diameter)
        deposit = solids / (0.55 * math.pi * radius0**2)
        approach_steps = chunks(max(0.0, column - deposit) / (0.5 * max_speed * dt)) * control
    iso_chunks = chunks(iso.max_steps)

    return Plan(
        n_particles=n, sizes=sizes, wall_type=wall_type, n_types=wall_type, d_mean=d_mean, d_min=d_min,
        m_mean=m_mean, timestep=dt, critical_timestep=critical, stiffness_ref=k_ref, skin=skin,
        neighbor_bin=d_max + skin,
        kn=_pair(types, 0.0, stiff("n")) if c.law == "linear" else [],
        kt=_pair(types, 0.0, stiff("s")) if c.law == "linear" else [],
        gamman=_pair(types, 0.0, gamma("n")) if c.law == "linear" else [],
        gammat=_pair(types, 0.0, gamma("s")) if c.law == "linear" else [],
        friction=_pair(types, 0.0, mu(c.friction, c.wall.friction)),
        friction_prep=_pair(types, 0.0, mu(prep_mu, c.wall.friction)),
        restitution=_pair(types, 0.0, lambda i, j, a, b_: restitution),
        youngs=youngs, poisson=poisson,
        rolling=_pair(types, 0.0, lambda i, j, a, b_: float(rolling)),
        radius0=radius0, height0=s.height, column_height=column, box=box, platen_half=half * 0.98,
        lame_outer_radius=outer, lame_compliance=compliance, control_interval=control,
        control_time=control * dt,
        max_wall_speed=max_speed, max_wall_step=max_speed * control * dt,
        lame_step=lame_relaxation * compliance, lame_integral=1.0 / LAME_INTEGRAL_INTERVALS,
        lame_relaxation=lame_relaxation, lame_loop_gain=lame_relaxation * compliance * modulus / radius0,
        platen_gain=platen_gain,
        initial_scale=scale, growth_steps=growth_steps, settle_steps=settle_steps, gravity=gravity,
        approach_steps=approach_steps, approach_clearance=0.5 * d_mean + 0.5 * d_max,
        sigma3=sigma3, iso_max_chunks=iso_chunks,
        strain_rate=strain_rate, inertia_number=inertia, shear_steps=shear_steps, shear_chunks=shear_chunks,
        shear_phases=shear_phases,
        output_steps=output_steps, snapshot_steps=snapshot_steps, notes=notes,
    )
