"""The experiment spec: typed, frozen, strictly validated models of one triaxial test.

Units are SI throughout (m, kg, s, N, Pa). Compression is positive for stresses and
strains. Unknown keys are errors. Cross-field rules raise :func:`fail`, which tags the
message with the key path so that :mod:`orchestrator.spec.loading` can name it.

Every field carries a description and its SI unit (:func:`doc`); ``docs/spec-reference.md`` is
generated from them by :mod:`orchestrator.spec.reference` (a test keeps the page in step).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal, Optional, Union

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
DIMENSIONLESS = "-"  # the unit of a ratio, a fraction, a strain or a count


def doc(description: str, unit: Optional[str]) -> Any:
    """Field metadata for the spec reference: what the key means and its SI unit
    (:data:`DIMENSIONLESS` for a pure number, None for what is not a quantity: a name, a choice,
    a path, a mapping). It adds no constraint: the validation stays that of the field's type."""
    return Field(description=description, json_schema_extra={"unit": unit})


def fail(key: str, value: object, allowed: str) -> None:
    """Raise a cross-field validation error for ``key`` (relative to the model)."""
    raise ValueError(f"@{key}{FIELD_SEPARATOR}{shown(value)}{FIELD_SEPARATOR}{allowed}")


class Strict(BaseModel):
    """Base of every spec model: frozen, unknown keys forbidden, no type coercion from str."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, validate_default=True)


class SizeClass(Strict):
    """One row of a size distribution: a diameter and its fraction."""

    diameter: Annotated[Diameter, doc("Diameter of the grains of this size class.", "m")]
    fraction: Annotated[float, Field(gt=0, le=1, allow_inf_nan=False),
                        doc("Share of this size class, by number of grains or by solid mass "
                            "(particles.fraction_basis).", DIMENSIONLESS)]


class Particles(Strict):
    """The grains: density, size distribution and how many."""

    density: Annotated[Density, doc("Density of the grains' solid material (not the bulk density of the "
                                    "sample).", "kg/m³")]
    psd: Annotated[list[SizeClass], Field(min_length=1, max_length=16),
                   doc("Size distribution: one row per size class, distinct diameters, fractions summing to 1. "
                       "The largest diameter is at most a quarter of sample.diameter (sample.width of a periodic cell).", None)]
    fraction_basis: Annotated[Literal["number", "mass"],
                              doc("What the psd fractions count: the number of grains ('number') or their "
                                  "solid mass ('mass').", None)] = "number"
    count: Annotated[Optional[Annotated[int, Field(gt=0, le=MAX_PARTICLES)]],
                     doc("Number of grains. Give count or porosity (exactly one of them), or neither when "
                         "sample.generation.method is 'file'.", DIMENSIONLESS)] = None
    porosity: Annotated[Optional[Fraction01],
                        doc("Porosity n of the generated sample in its initial cylinder (sample.diameter, "
                            "sample.height) or periodic cell (sample.width² × sample.height); it sets the grain count N = (1 − n) V / v̄, with v̄ the number-mean "
                            "grain volume. The isotropic stage then compresses the sample further. Exactly one "
                            "of count or porosity (neither for method 'file').", DIMENSIONLESS)] = None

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

    restitution: Annotated[Optional[Annotated[float, Field(gt=0, le=1)]],
                           doc("Normal coefficient of restitution e of a contact; converted to the damping "
                               "ratio ζ = −ln e / sqrt(π² + ln² e). Exactly one of restitution or ratio.",
                               DIMENSIONLESS)] = None
    ratio: Annotated[Optional[Annotated[float, Field(ge=0, lt=1)]],
                     doc("Critical damping ratio ζ of the contact dashpots, normal and tangential: "
                         "γ = 2 ζ sqrt(m_eff k) (linear law). Exactly one of restitution or ratio.", DIMENSIONLESS)] = None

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

    kn: Annotated[Optional[Stiffness],
                  doc("Normal stiffness of grain–wall contacts (linear law); absent: contact.kn. With engine "
                      "yade less than 2 contact.kn (YADE combines the two bodies' stiffnesses in series).",
                      "N/m")] = None
    ks: Annotated[Optional[Stiffness],
                  doc("Tangential stiffness of grain–wall contacts (linear law); absent: contact.ks. With "
                      "engine yade less than 2 contact.ks.", "N/m")] = None
    youngs_modulus: Annotated[Optional[Modulus],
                              doc("Young's modulus of the walls (hertz law); absent: contact.youngs_modulus.",
                                  "Pa")] = None
    poisson_ratio: Annotated[Optional[PoissonRatio],
                             doc("Poisson's ratio of the walls (hertz law); absent: contact.poisson_ratio.",
                                 DIMENSIONLESS)] = None
    friction: Annotated[NonNegative, doc("Friction coefficient of the grains on the platens and the lateral "
                                         "wall (seed 000 Table 2: frictionless).", DIMENSIONLESS)] = 0.0
    #: Friction of the grains on the two platens (end-platen friction, LIGGGHTS only so far);
    #: None: the same as ``friction``. The lateral wall keeps ``friction``.
    platen_friction: Annotated[Optional[NonNegative],
                               doc("Friction coefficient of the grains on the two platens only (end-platen "
                                   "friction); the lateral wall keeps contact.wall.friction. Absent: "
                                   "contact.wall.friction. With engine yade absent or equal to it.", DIMENSIONLESS)] = None


class Bond(Strict):
    """Bonds between grains (cemented samples, seed 003's contact bonds): a linear normal spring
    between the centres of two grains that touch in the packing file, installed at their distance
    there (no force at installation) and acting in parallel with the contact law; it breaks for
    good when the pair's tension exceeds ``normal_strength`` (and, YADE, when the shear force
    exceeds ``shear_strength`` plus friction). docs/method.md (bonded grains) gives the model and
    what each engine lacks."""

    install: Annotated[Literal["packing"],
                       doc("When the bonds are made: 'packing', at the start of the run, between the grains "
                           "of the packing file (sample.generation.method 'file') whose gap is at most "
                           "contact_gap (the file should be a consolidated packing).", None)] = "packing"
    normal_stiffness: Annotated[Stiffness, doc("Normal stiffness k_b of a bond, in parallel with the contact's "
                                               "kn (LIGGGHTS: a harmonic bond of K = k_b/2).", "N/m")]
    normal_strength: Annotated[Positive, doc("Tensile strength of a bond: it breaks when the pair's normal "
                                             "force is a tension above this (seed 003's contact-bond strength).",
                                             "N")]
    shear_strength: Annotated[Optional[Positive],
                              doc("Cohesive part of a bond's shear strength: it breaks when the shear force "
                                  "exceeds this plus μ times the normal force. Required with engine yade "
                                  "(CohFrictPhys), refused with liggghts (harmonic bonds have no shear part).",
                                  "N")] = None
    bending_stiffness: Annotated[Optional[Positive],
                                 doc("Bending stiffness of a bond (seed 003's parallel-bond idea): a moment "
                                     "-k_r θ against the pair's relative rotation about an axis in the contact "
                                     "plane, elastic while the bond holds (it breaks on its forces only). Engine "
                                     "yade only; absent: none.", "N·m/rad")] = None
    twisting_stiffness: Annotated[Optional[Positive],
                                  doc("Twisting stiffness of a bond: a moment -k_t θ against the pair's relative "
                                      "rotation about the line of centres, elastic while the bond holds. Engine "
                                      "yade only; absent: none.", "N·m/rad")] = None
    contact_gap: Annotated[float, Field(ge=0, le=0.05),
                           doc("Pairs whose centre distance is at most (1 + contact_gap)(r1 + r2) in the "
                               "packing file are bonded (packing files round the centres).",
                               DIMENSIONLESS)] = 1.0e-3


class Contact(Strict):
    """Grain-grain contact law."""

    law: Annotated[Literal["linear", "hertz"],
                   doc("Contact law: 'linear' (spring–dashpot with constant kn, ks; LIGGGHTS hooke/stiffness, "
                       "YADE ViscElPhys) or 'hertz' (Hertz–Mindlin from youngs_modulus, poisson_ratio). The "
                       "membrane boundary needs 'linear'.", None)]
    kn: Annotated[Optional[Stiffness],
                  doc("Normal contact stiffness between grains; required with law 'linear', refused with "
                      "'hertz'. Two of the largest grains carrying σ3 d² may overlap by at most 5 % of d.",
                      "N/m")] = None
    ks: Annotated[Optional[Stiffness],
                  doc("Tangential contact stiffness between grains; required with law 'linear', refused with "
                      "'hertz'.", "N/m")] = None
    youngs_modulus: Annotated[Optional[Modulus],
                              doc("Young's modulus of the grain material; required with law 'hertz', refused "
                                  "with 'linear'.", "Pa")] = None
    poisson_ratio: Annotated[Optional[PoissonRatio],
                             doc("Poisson's ratio of the grain material; required with law 'hertz', refused "
                                 "with 'linear'.", DIMENSIONLESS)] = None
    friction: Annotated[NonNegative,
                        doc("Sliding (Coulomb) friction coefficient μ between grains, from the isotropic stage "
                            "on (generation uses sample.generation.preparation_friction).", DIMENSIONLESS)]
    damping: Annotated[Damping, doc("Contact damping: a restitution coefficient or a critical damping "
                                    "ratio.", None)] = Damping(ratio=0.1)
    rolling_friction: Annotated[Optional[NonNegative],
                                doc("Rolling-resistance coefficient μr (LIGGGHTS' epsd2 model), between grains "
                                    "and on the walls; absent or 0: none. Refused with engine yade (no "
                                    "equivalent model).", DIMENSIONLESS)] = None
    wall: Annotated[WallContact, doc("Grain–wall contacts (the platens and the lateral wall).",
                                     None)] = WallContact()
    bond: Annotated[Optional[Bond], doc("Bonds between the grains of the packing file that touch (cemented "
                                        "samples); absent: none. Needs law 'linear'.", None)] = None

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

    method: Annotated[Literal["radius_growth", "gravity", "file"],
                      doc("'radius_growth': grains placed at random without overlap at initial_scale of their "
                          "size inside the cylinder, then grown to full size; 'gravity': placed loose in a taller "
                          "column and deposited under gravity (9.81 m/s²), then the top platen comes down onto "
                          "the deposit; 'file': the grains of a packing file.", None)] = "radius_growth"
    file: Annotated[Optional[Annotated[Path, Field(strict=False)]],
                    doc("Packing file (CSV, columns x, y, z, diameter in m; relative paths from the spec "
                        "file's folder); required with method 'file', refused otherwise. Its content is hashed "
                        "into the run directory's name.", None)] = None
    initial_scale: Annotated[float, Field(gt=0.2, lt=1),
                             doc("Grain size at placement as a fraction of the final diameter (method "
                                 "'radius_growth' only).", DIMENSIONLESS)] = 0.7
    preparation_friction: Annotated[Optional[NonNegative],
                                    doc("Grain–grain friction coefficient during generation (0 gives a denser "
                                        "packing); absent: contact.friction.", DIMENSIONLESS)] = None
    growth_rate: Annotated[Optional[Positive],
                           doc("Radius growth rate d(ln r)/dt (method 'radius_growth' only); absent: 5e-4 per "
                               "critical time step, so that a contact's overlap grows by about a thousandth of "
                               "a diameter per contact duration, whatever the shear rate. The grains then "
                               "settle until they are still (docs/method.md, Generation).", "1/s")] = None

    @model_validator(mode="after")
    def _check(self) -> "Generation":
        if self.method == "file" and self.file is None:
            fail("file", None, "a CSV path (columns x, y, z, diameter in m), required for method 'file'")
        if self.method != "file" and self.file is not None:
            fail("file", str(self.file), "nothing unless method is 'file'")
        if self.method != "radius_growth" and self.growth_rate is not None:
            fail("growth_rate", self.growth_rate, "nothing unless method is 'radius_growth'")
        return self


class Sample(Strict):
    """The sample's geometry (m): a cylinder (lame_wall, membrane) or a periodic cuboid cell."""

    diameter: Annotated[Optional[Length],
                        doc("Diameter D of the cylindrical sample at generation (the lateral wall's initial "
                            "radius is D/2); at least 4 of the largest grains. Required with the cylindrical "
                            "boundaries (lame_wall, membrane), refused with 'periodic' (which takes width).",
                            "m")] = None
    width: Annotated[Optional[Length],
                     doc("Side of the square cross-section of a periodic cell at generation (boundary "
                         "'periodic' only, required there); at least 4 of the largest grains.", "m")] = None
    height: Annotated[Length, doc("Height H of the sample at generation (the platens' initial gap, or the "
                                  "periodic cell's axial side); at least 4 of the largest grains.", "m")]
    generation: Annotated[Generation, doc("How the loose sample is made and densified.", None)] = Generation()

    @property
    def lateral_size(self) -> float:
        """The cylinder's diameter or the periodic cell's width (m)."""
        size = self.diameter if self.diameter is not None else self.width
        assert size is not None, "the spec's validator requires one of sample.diameter or sample.width"
        return size

    def section_area(self) -> float:
        """Cross-section at generation (m²): π D²/4, or width² for a periodic cell."""
        if self.diameter is not None:
            return math.pi / 4 * self.diameter**2
        return self.lateral_size**2

    def volume(self) -> float:
        """Volume at generation (m³)."""
        return self.section_area() * self.height


class LameWall(Strict):
    """Rigid cylindrical wall whose radius follows the Lamé thick-cylinder law (seed 004)."""

    type: Annotated[Literal["lame_wall"], doc("'lame_wall': a rigid cylinder whose radius is servo-controlled "
                                              "by the Lamé thick-cylinder law.", None)]
    youngs_modulus: Annotated[Modulus, doc("Young's modulus E of the virtual thick cylinder whose compliance "
                                           "C = ∂u/∂P sets how far the wall moves per unit of pressure error "
                                           "(a stiffer wall moves less).", "Pa")]
    poisson_ratio: Annotated[PoissonRatio, doc("Poisson's ratio ν of the virtual thick cylinder.", DIMENSIONLESS)]
    thickness: Annotated[Length, doc("Wall thickness of the virtual thick cylinder (outer radius D/2 + "
                                     "thickness).", "m")]
    relaxation: Annotated[float, Field(gt=0, le=1),
                          doc("Under-relaxation factor λ of the wall and platen servos. Every control interval "
                              "the wall moves Δr = λ C (σr − σ3) (plus an integral term of 10 intervals), and the "
                              "platens move at λ (H/2)(σa − σ3)/(M T_c) (plus an integral term of 100 intervals), M = k/d "
                              "the packing's reference modulus and T_c the control interval. If the "
                              "wall's loop gain λ C M / R would exceed 2, ctt lowers λ for the wall and notes it "
                              "in plan.json.", DIMENSIONLESS)] = 0.5
    max_speed: Annotated[Positive, doc("Speed limit of the lateral wall and of the servo-controlled platens (the "
                                       "gravity method's platen approach runs at half of it); also capped at half "
                                       "the neighbour skin per time step.", "m/s")] = 0.05
    #: Physical time between two servo updates of the wall and platens (s). None: ten critical
    #: time steps of the contact law (50 steps at the default timestep_fraction 0.2). It is a time,
    #: not a step count, so that a change of numerics.timestep does not change the controllers.
    control_time: Annotated[Optional[Positive],
                            doc("Time between two servo updates of the wall and the platens, which also average "
                                "their forces over it (at least 5 time steps, at most a tenth of the shear stage). "
                                "Absent: ten critical time steps (50 steps at timestep_fraction 0.2). A time, not a "
                                "step count, so that numerics.timestep does not change the servos.", "s")] = None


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

    type: Annotated[Literal["membrane"], doc("'membrane': a flexible membrane of bonded spheres replaces the "
                                             "rigid wall for shear (needs contact.law 'linear').", None)]
    ratio: Annotated[float, Field(ge=8, le=200),
                     doc("Sample diameter over membrane-sphere diameter, D/d_m.", DIMENSIONLESS)] = 40.0
    bond_kn: Annotated[Positive, doc("Normal stiffness of the bonds between neighbouring membrane spheres "
                                     "(LIGGGHTS: harmonic bonds of K = bond_kn/2).", "N/m")] = 500.0
    bond_ks: Annotated[Positive, doc("Shear stiffness of the bonds (YADE; LIGGGHTS' harmonic bonds have no "
                                     "shear spring).", "N/m")] = 500.0
    bond_strength: Annotated[Positive, doc("Bond strength: a bond breaks at a force of bond_strength · π r_m², "
                                           "r_m the membrane-sphere radius.", "Pa")] = 10.0e6
    mass_scale: Annotated[Optional[Annotated[float, Field(ge=1, le=1e6)]],
                          doc("Membrane-sphere density over the grain density. Absent: the smallest factor "
                              "(at least 1) that makes a membrane sphere as heavy as the lightest grain, which "
                              "keeps the grains' time step.", DIMENSIONLESS)] = None
    equilibration_tolerance: Annotated[float, Field(gt=0, lt=0.5),
                                       doc("Before shear the membrane settles until the net radial force on its "
                                           "spheres is within this fraction of the cell-pressure load on them and "
                                           "its radius no longer creeps (docs/method.md, membrane); at most "
                                           "stages.isotropic.max_steps. The same test in both engines.",
                                           DIMENSIONLESS)] = 0.05
    end_rows: Annotated[Literal["clamped", "sliding"],
                        doc("The membrane's rows at the platens in shear: 'clamped' (no lateral displacement, as "
                            "seed 000 assumes and an O-ring clamps a lab membrane) or 'sliding' (radially free on "
                            "the frictionless platens). While the membrane settles they always move radially "
                            "with it, loaded by their share of the cell pressure, and follow the platens "
                            "axially.", None)] = "clamped"
    isotropic_wall: Annotated[LameWall, doc("The rigid Lamé wall of generation and isotropic compression, "
                                            "which the membrane then replaces.", None)] = LameWall(
        type="lame_wall", youngs_modulus=1.0e10, poisson_ratio=0.3, thickness=2.0e-3)


class PeriodicCell(Strict):
    """A periodic cuboid cell without walls (seed 002): the cell's three sides are strain-rate
    controlled by one stress servo (orchestrator/control/cell.py), on all three axes in the
    isotropic stage and on the two lateral axes in shear, while the axial side shortens at the
    prescribed strain rate. The stress is the Love–Weber average over the contacts."""

    type: Annotated[Literal["periodic"], doc("'periodic': a periodic cuboid cell (sample.width × sample.width × "
                                             "sample.height) whose sides a stress servo drives; no walls.", None)]
    relaxation: Annotated[float, Field(gt=0, le=1),
                          doc("Loop gain λ of the cell servo: a stress error e asks for the strain λ e / M "
                              "over one control interval (M = k/d the packing's reference modulus), plus an "
                              "integral term of 10 intervals with anti-windup.", DIMENSIONLESS)] = 0.5
    max_strain_rate: Annotated[Optional[Positive],
                               doc("Largest strain rate the servo gives a side of the cell. Absent: 10 times "
                                   "the shear strain rate, and at least the rate of inertia number 1e-3 at σ3. "
                                   "Also capped so that a side moves at most half the neighbour skin per time "
                                   "step.", "1/s")] = None
    control_time: Annotated[Optional[Positive],
                            doc("Time between two servo updates of the cell, which also averages the stresses "
                                "over it (at least 5 time steps, at most a tenth of the shear stage). Absent: ten "
                                "critical time steps.", "s")] = None


Boundary = Annotated[Union[LameWall, Membrane, PeriodicCell], Field(discriminator="type")]


class Isotropic(Strict):
    """Servo-controlled isotropic compression to σ3."""

    sigma3: Annotated[Pressure, doc("Cell pressure σ3: the servos bring the platens and the lateral wall to it "
                                    "in the isotropic stage; the lateral boundary holds it during shear.", "Pa")]
    tolerance: Annotated[float, Field(gt=0, lt=0.5),
                         doc("The isotropic stage ends when both platen stresses and the wall's radial stress, "
                             "each averaged over a control interval, are within this relative error of σ3 "
                             "(|σ/σ3 − 1| < tolerance) and the unbalanced force is below max_unbalanced.",
                             DIMENSIONLESS)] = 0.02
    max_unbalanced: Annotated[float, Field(gt=0, lt=1),
                              doc("Largest unbalanced-force ratio at which the isotropic stage (and the "
                                  "membrane's settling in LIGGGHTS) may end: the root mean square of the grains' "
                                  "net forces over the mean contact force that the mean stress implies (seed 002 "
                                  "Eq. 7; results.csv column unbalanced), averaged over a control interval.",
                                  DIMENSIONLESS)] = 0.02
    max_steps: Annotated[int, Field(gt=0, le=2_000_000_000),
                         doc("Most time steps of the isotropic stage (and of the membrane's settling), in whole "
                             "control intervals. An isotropic stage that has not converged by then fails the run with an "
                             "ERROR line that gives its last stresses (its tables and dumps so far are kept); the "
                             "membrane's settling prints CTT_WARNING and the test goes on to shear.", DIMENSIONLESS)] = 2_000_000


class UnloadReload(Strict):
    """One unload-reload cycle in the shear stage (seed 003 Eqs. 1-2): at ``at_axial_strain`` the
    platens reverse until the axial strain has fallen by ``amplitude``, then loading resumes."""

    at_axial_strain: Annotated[float, Field(gt=0, lt=1),
                               doc("Axial strain εa at which the platens reverse; below "
                                   "stages.shear.target_axial_strain.", DIMENSIONLESS)]
    amplitude: Annotated[float, Field(gt=0, lt=1),
                         doc("Axial strain unloaded before loading resumes; at most at_axial_strain.", DIMENSIONLESS)]


class Shear(Strict):
    """Strain-controlled shear at constant cell pressure."""

    target_axial_strain: Annotated[float, Field(gt=0, lt=1),
                                   doc("Axial strain εa, from the start of shear, at which the test ends.",
                                       DIMENSIONLESS)]
    inertia_number: Annotated[Optional[Annotated[float, Field(gt=0, le=0.1)]],
                              doc("Inertia number I (seed 000 Eq. 2) that sets the shear strain rate, "
                                  "ε̇ = I sqrt(σ3 d / m), d the number-mean diameter and m the mass of a grain of "
                                  "that size. Absent: 1e-4, unless strain_rate is given (at most one of the "
                                  "two).", DIMENSIONLESS)] = None
    strain_rate: Annotated[Optional[Positive],
                           doc("Axial strain rate of the shear stage, instead of inertia_number (at most one of "
                               "the two).", "1/s")] = None
    output_interval: Annotated[float, Field(gt=0, lt=1),
                               doc("Axial strain between two rows of results.csv (and of the contact-force dump), "
                                   "in whole control intervals; the isotropic stage writes its rows at the same "
                                   "number of time steps. Smaller than target_axial_strain.", DIMENSIONLESS)] = 0.001
    snapshot_interval: Annotated[float, Field(gt=0, lt=1),
                                 doc("Axial strain between two grain-scale snapshots (particles.dump, "
                                     "contacts.dump; read by ctt report), rounded to a whole multiple of "
                                     "output_interval and no smaller than it.", DIMENSIONLESS)] = 0.01
    unload_reload: Annotated[Optional[UnloadReload],
                             doc("One unload–reload cycle in the shear stage (for E_ur and ν_ur); absent: "
                                 "none.", None)] = None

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

    isotropic: Annotated[Isotropic, doc("Servo-controlled isotropic compression to σ3.", None)]
    shear: Annotated[Shear, doc("Strain-controlled shear at constant cell pressure.", None)]


class Numerics(Strict):
    """Time step and neighbour settings."""

    timestep_fraction: Annotated[float, Field(gt=0, le=1),
                                 doc("Time step as a fraction of the critical time step (linear law: "
                                     "sqrt(m_min / k_max); hertz: the Rayleigh step); unused when timestep is "
                                     "given.", DIMENSIONLESS)] = 0.2
    timestep: Annotated[Optional[Positive],
                        doc("A fixed time step instead of timestep_fraction; at most the critical time step.",
                            "s")] = None
    skin_fraction: Annotated[float, Field(gt=0, le=1),
                             doc("Neighbour-list skin as a fraction of the smallest grain diameter; the walls "
                                 "move at most half a skin per time step.", DIMENSIONLESS)] = 0.1


class Spec(Strict):
    """A whole conventional triaxial test."""

    name: Annotated[SafeName, doc("Name of the test: the run directory is runs/<name>-<hash8>/.", None)]
    engine: Annotated[Literal["liggghts", "yade"],
                      doc("The DEM solver that runs the test (ctt run --engine overrides it).", None)] = "liggghts"
    seed: Annotated[int, Field(ge=1, le=2**31 - 1),
                    doc("Seed of the random grain placement: runs that differ only in seed are different "
                        "packings of the same material (unused with a packing file).", None)] = 12345
    particles: Annotated[Particles, doc("The grains: density, size distribution and how many.", None)]
    contact: Annotated[Contact, doc("The contact law between grains and with the walls.", None)]
    sample: Annotated[Sample, doc("The cylindrical sample and how it is generated.", None)]
    boundary: Annotated[Boundary, doc("The lateral boundary that applies the cell pressure, chosen by its "
                                      "type: 'lame_wall', 'membrane' or 'periodic'.", None)]
    stages: Annotated[Stages, doc("The loading stages after generation.", None)]
    numerics: Annotated[Numerics, doc("Time step and neighbour settings.", None)] = Numerics()

    @model_validator(mode="after")
    def _check(self) -> "Spec":
        sample = self.sample
        if self.boundary.type == "periodic":
            if sample.width is None:
                fail("sample.width", None, "the side of the periodic cell in m, required with boundary 'periodic'")
            if sample.diameter is not None:
                fail("sample.diameter", sample.diameter, "nothing with boundary 'periodic' (its cell takes "
                     "sample.width)")
            if sample.generation.method == "gravity":
                fail("sample.generation.method", "gravity", "'radius_growth' or 'file' with boundary 'periodic' "
                     "(a periodic cell has no floor to deposit on)")
            if self.contact.wall.platen_friction is not None:
                fail("contact.wall.platen_friction", self.contact.wall.platen_friction,
                     "nothing with boundary 'periodic' (a periodic cell has no platens)")
        else:
            if sample.diameter is None:
                fail("sample.diameter", None, f"the sample's diameter in m, required with boundary "
                     f"'{self.boundary.type}'")
            if sample.width is not None:
                fail("sample.width", sample.width, "nothing unless boundary is 'periodic' (a cylinder takes "
                     "sample.diameter)")
        d_max = max(row.diameter for row in self.particles.psd)
        size_key = "sample.width" if self.boundary.type == "periodic" else "sample.diameter"
        if d_max * 4 > sample.lateral_size:
            fail("particles.psd", d_max, f"diameters at most a quarter of {size_key} ({sample.lateral_size})")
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
        if self.contact.bond is not None:
            if self.contact.law != "linear":
                fail("contact.law", self.contact.law, "'linear' with contact.bond (the bond adds a linear "
                     "spring to the contact's)")
            if not from_file:
                fail("sample.generation.method", self.sample.generation.method, "'file' with contact.bond "
                     "install 'packing' (the bonds join the grains of the packing file that touch)")
            if self.boundary.type == "membrane":
                fail("contact.bond", "membrane", "a boundary other than 'membrane' (the membrane's own bonds "
                     "and the grains' are not combined yet)")
        return self
