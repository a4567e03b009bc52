"""The experiment spec: typed, frozen, strictly validated models of one triaxial test.

Units are SI throughout (m, kg, s, N, Pa). Compression is positive for stresses and
strains. Unknown keys are errors. Cross-field rules raise :func:`fail`, which tags the
message with the key path so that :mod:`orchestrator.spec.loading` can name it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, model_validator

from orchestrator.core.errors import shown

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Fraction01 = Annotated[float, Field(gt=0, lt=1, allow_inf_nan=False)]
PoissonRatio = Annotated[float, Field(gt=-1, lt=0.5, allow_inf_nan=False)]
# Names end up in file and directory names: keep them to a safe alphabet.
SafeName = Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")]

FRACTION_SUM_TOLERANCE = 1e-6
#: the most grains a sample may have (given as particles.count or implied by a porosity)
MAX_PARTICLES = 2_000_000
# Physical ranges (docs/security.md says why): values outside them are typos or wrong units.
Density = Annotated[float, Field(ge=10, le=25_000, allow_inf_nan=False)]  # kg/m³: EPS beads .. osmium
DIAMETER_RANGE = (1e-6, 1.0)  # m: fine powders .. boulders (also for packing files)
Diameter = Annotated[float, Field(ge=DIAMETER_RANGE[0], le=DIAMETER_RANGE[1], allow_inf_nan=False)]
Stiffness = Annotated[float, Field(gt=0, le=1e12, allow_inf_nan=False)]  # N/m
Modulus = Annotated[float, Field(ge=1e3, le=2e12, allow_inf_nan=False)]  # Pa: soft gels .. diamond
Pressure = Annotated[float, Field(ge=1, le=1e9, allow_inf_nan=False)]  # Pa: 1 Pa .. 1 GPa (grain crushing)
Length = Annotated[float, Field(ge=1e-6, le=100.0, allow_inf_nan=False)]  # m
FIELD_SEPARATOR = "\x1f"  # between the key, the value and the rule in a cross-field error


def fail(key: str, value: object, allowed: str) -> None:
    """Raise a cross-field validation error for ``key`` (relative to the model)."""
    raise ValueError(f"@{key}{FIELD_SEPARATOR}{shown(value)}{FIELD_SEPARATOR}{allowed}")


class Strict(BaseModel):
    """Base of every spec model: frozen, unknown keys forbidden, no type coercion from str."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, validate_default=True)


class SizeClass(Strict):
    """One row of a size distribution: a diameter and its fraction."""

    diameter: Diameter
    fraction: Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)]


class Particles(Strict):
    """The grains: density, size distribution and how many."""

    density: Density
    psd: Annotated[list[SizeClass], Field(min_length=1, max_length=16)]
    fraction_basis: Literal["number", "mass"] = "number"
    count: Optional[Annotated[int, Field(gt=0, le=MAX_PARTICLES)]] = None
    porosity: Optional[Fraction01] = None

    @model_validator(mode="after")
    def _check(self) -> "Particles":
        total = sum(row.fraction for row in self.psd)
        if abs(total - 1.0) > FRACTION_SUM_TOLERANCE:
            fail("psd", f"fractions sum to {total:.6g}", "fractions summing to 1")
        diameters = [row.diameter for row in self.psd]
        if len(set(diameters)) != len(diameters):
            fail("psd", diameters, "distinct diameters")
        if self.count is not None and self.porosity is not None:
            fail("count", self.count, "at most one of particles.count or particles.porosity")
        return self

    def number_fractions(self) -> list[float]:
        """Number fraction of each size class, whatever the basis the spec used."""
        if self.fraction_basis == "number":
            return [row.fraction for row in self.psd]
        weights = [row.fraction / row.diameter**3 for row in self.psd]
        total = sum(weights)
        return [w / total for w in weights]

    def mean_volume(self) -> float:
        """Number-mean particle volume."""
        return sum(f * math.pi / 6 * row.diameter**3 for f, row in zip(self.number_fractions(), self.psd))

    def mean_diameter(self) -> float:
        """Number-mean diameter."""
        return sum(f * row.diameter for f, row in zip(self.number_fractions(), self.psd))


class Damping(Strict):
    """Contact damping: a coefficient of restitution or a critical damping ratio."""

    restitution: Optional[Annotated[float, Field(gt=0, le=1)]] = None
    ratio: Optional[Annotated[float, Field(ge=0, lt=1)]] = None

    @model_validator(mode="after")
    def _check(self) -> "Damping":
        if (self.restitution is None) == (self.ratio is None):
            fail("restitution", self.restitution, "exactly one of damping.restitution or damping.ratio")
        return self

    def critical_ratio(self) -> float:
        """Damping ratio ζ; from restitution e: ζ = -ln e / sqrt(π² + ln² e)."""
        if self.ratio is not None:
            return self.ratio
        log_e = math.log(self.restitution)  # type: ignore[arg-type]
        return -log_e / math.sqrt(math.pi**2 + log_e**2)


class WallContact(Strict):
    """Grain-wall contacts (platens and lateral wall). Seed 000 Table 2: frictionless."""

    kn: Optional[Stiffness] = None
    ks: Optional[Stiffness] = None
    youngs_modulus: Optional[Modulus] = None
    poisson_ratio: Optional[PoissonRatio] = None
    friction: NonNegative = 0.0
    #: Friction of the grains on the two platens (end-platen friction, LIGGGHTS only so far);
    #: None: the same as ``friction``. The lateral wall keeps ``friction``.
    platen_friction: Optional[NonNegative] = None


class Contact(Strict):
    """Grain-grain contact law."""

    law: Literal["linear", "hertz"]
    kn: Optional[Stiffness] = None
    ks: Optional[Stiffness] = None
    youngs_modulus: Optional[Modulus] = None
    poisson_ratio: Optional[PoissonRatio] = None
    friction: NonNegative
    damping: Damping = Damping(ratio=0.1)
    rolling_friction: Optional[NonNegative] = None
    wall: WallContact = WallContact()

    @model_validator(mode="after")
    def _check(self) -> "Contact":
        if self.law == "linear":
            for key in ("kn", "ks"):
                if getattr(self, key) is None:
                    fail(key, None, "a stiffness in N/m (> 0), required for law 'linear'")
            for key in ("youngs_modulus", "poisson_ratio"):
                if getattr(self, key) is not None:
                    fail(key, getattr(self, key), "nothing: law 'linear' takes kn and ks")
        else:
            for key in ("youngs_modulus", "poisson_ratio"):
                if getattr(self, key) is None:
                    fail(key, None, "a value, required for law 'hertz'")
            for key in ("kn", "ks"):
                if getattr(self, key) is not None:
                    fail(key, getattr(self, key), "nothing: law 'hertz' takes youngs_modulus and poisson_ratio")
        return self


class Generation(Strict):
    """How the loose sample is made and densified."""

    method: Literal["radius_growth", "gravity", "file"] = "radius_growth"
    file: Optional[Annotated[Path, Field(strict=False)]] = None
    initial_scale: Annotated[float, Field(gt=0.2, lt=1)] = 0.7
    preparation_friction: Optional[NonNegative] = None

    @model_validator(mode="after")
    def _check(self) -> "Generation":
        if self.method == "file" and self.file is None:
            fail("file", None, "a CSV path (columns x, y, z, diameter in m), required for method 'file'")
        if self.method != "file" and self.file is not None:
            fail("file", str(self.file), "nothing unless method is 'file'")
        return self


class Sample(Strict):
    """Cylindrical sample geometry (m)."""

    diameter: Length
    height: Length
    generation: Generation = Generation()


class LameWall(Strict):
    """Rigid cylindrical wall whose radius follows the Lamé thick-cylinder law (seed 004)."""

    type: Literal["lame_wall"]
    youngs_modulus: Modulus
    poisson_ratio: PoissonRatio
    thickness: Length
    relaxation: Annotated[float, Field(gt=0, le=1)] = 0.5
    max_speed: Positive = 0.05
    #: Physical time between two servo updates of the wall and platens (s). None: ten critical
    #: time steps of the contact law (50 steps at the default timestep_fraction 0.2). It is a time,
    #: not a step count, so that a change of numerics.timestep does not change the controllers.
    control_time: Optional[Positive] = None


class Membrane(Strict):
    """Flexible membrane of bonded spheres (seed 000 §3, after de Bono et al. 2012, Qu et al. 2019).

    The sample is generated and compressed isotropically inside the rigid ``isotropic_wall``
    (seed 000 §3a-b); the wall is then replaced by a closed hexagonal packing of equal spheres
    (``ratio`` = sample diameter / membrane-sphere diameter), bonded to their neighbours with
    normal and shear stiffness ``bond_kn``, ``bond_ks`` (N/m) and a bond strength (Pa, over the
    sphere's cross-section), loaded by the cell pressure (seed 000 Eq. 1 with the 1/3).
    Membrane-grain contacts are frictionless, with the wall stiffness of ``contact.wall``.
    ``mass_scale``: membrane-sphere density over the grain density (None: the smallest factor
    that keeps the grains' time step).
    """

    type: Literal["membrane"]
    ratio: Annotated[float, Field(ge=8, le=200)] = 40.0
    bond_kn: Positive = 500.0
    bond_ks: Positive = 500.0
    bond_strength: Positive = 10.0e6
    mass_scale: Optional[Annotated[float, Field(ge=1, le=1e6)]] = None
    equilibration_tolerance: Annotated[float, Field(gt=0, lt=0.5)] = 0.05
    isotropic_wall: LameWall = LameWall(type="lame_wall", youngs_modulus=1.0e10, poisson_ratio=0.3,
                                        thickness=2.0e-3)


Boundary = Annotated[Union[LameWall, Membrane], Field(discriminator="type")]


class Isotropic(Strict):
    """Servo-controlled isotropic compression to σ3."""

    sigma3: Pressure
    tolerance: Annotated[float, Field(gt=0, lt=0.5)] = 0.02
    max_unbalanced: Annotated[float, Field(gt=0, lt=1)] = 0.02
    max_steps: Annotated[int, Field(gt=0, le=2_000_000_000)] = 2_000_000


class UnloadReload(Strict):
    """One unload-reload cycle in the shear stage (seed 003 Eqs. 1-2): at ``at_axial_strain`` the
    platens reverse until the axial strain has fallen by ``amplitude``, then loading resumes."""

    at_axial_strain: Annotated[float, Field(gt=0, lt=1)]
    amplitude: Annotated[float, Field(gt=0, lt=1)]


class Shear(Strict):
    """Strain-controlled shear at constant cell pressure."""

    target_axial_strain: Annotated[float, Field(gt=0, lt=1)]
    inertia_number: Optional[Annotated[float, Field(gt=0, le=0.1)]] = None
    strain_rate: Optional[Positive] = None
    output_interval: Annotated[float, Field(gt=0, lt=1)] = 0.001
    snapshot_interval: Annotated[float, Field(gt=0, lt=1)] = 0.01
    unload_reload: Optional[UnloadReload] = None

    @model_validator(mode="after")
    def _check(self) -> "Shear":
        if self.inertia_number is not None and self.strain_rate is not None:
            fail("strain_rate", self.strain_rate, "at most one of shear.strain_rate or shear.inertia_number")
        if self.output_interval >= self.target_axial_strain:
            fail("output_interval", self.output_interval, "a strain interval smaller than target_axial_strain")
        cycle = self.unload_reload
        if cycle is not None:
            if cycle.at_axial_strain >= self.target_axial_strain:
                fail("unload_reload.at_axial_strain", cycle.at_axial_strain, "a strain below target_axial_strain")
            if cycle.amplitude > cycle.at_axial_strain:
                fail("unload_reload.amplitude", cycle.amplitude, "at most unload_reload.at_axial_strain")
        return self

    @property
    def inertia(self) -> float:
        """The inertia number used when no strain rate is given (default 1e-4, seed 000)."""
        return self.inertia_number if self.inertia_number is not None else 1e-4


class Stages(Strict):
    """The loading stages after generation."""

    isotropic: Isotropic
    shear: Shear


class Numerics(Strict):
    """Time step and neighbour settings."""

    timestep_fraction: Annotated[float, Field(gt=0, le=1)] = 0.2
    timestep: Optional[Positive] = None
    skin_fraction: Annotated[float, Field(gt=0, le=1)] = 0.1


class Spec(Strict):
    """A whole conventional triaxial test."""

    name: SafeName
    engine: Literal["liggghts", "yade"] = "liggghts"
    seed: Annotated[int, Field(ge=1, le=2**31 - 1)] = 12345
    particles: Particles
    contact: Contact
    sample: Sample
    boundary: Boundary
    stages: Stages
    numerics: Numerics = Numerics()

    @model_validator(mode="after")
    def _check(self) -> "Spec":
        d_max = max(row.diameter for row in self.particles.psd)
        if d_max * 4 > self.sample.diameter:
            fail("particles.psd", d_max, f"diameters at most a quarter of sample.diameter ({self.sample.diameter})")
        from_file = self.sample.generation.method == "file"
        given = self.particles.count is not None or self.particles.porosity is not None
        if from_file and given:
            fail("particles.count", self.particles.count or self.particles.porosity,
                 "neither count nor porosity when the packing comes from a file")
        if not from_file and not given:
            fail("particles.count", None, "one of particles.count or particles.porosity")
        if self.stages.shear.snapshot_interval < self.stages.shear.output_interval:
            fail("stages.shear.snapshot_interval", self.stages.shear.snapshot_interval,
                 "a strain interval no smaller than stages.shear.output_interval")
        if self.boundary.type == "membrane":
            if self.contact.law != "linear":
                fail("contact.law", self.contact.law, "'linear' with the membrane boundary")
        return self
