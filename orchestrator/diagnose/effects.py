"""The candidate-effect library: named physical extensions of a spec, one entry each.

An entry is data: a name, what it models, the signature it leaves on the curves, its
parameter(s) with a prior range, the value used for the sensitivity ("probe") run, and how it
maps onto the model - a dotted spec key (``spec`` effects: new solver runs) or a transform of
the result curves (``transform`` effects, :mod:`.transforms`: no solver run). ``available``
says why an entry cannot be used with a given base spec (contact law, missing key, or what the
spec's engine refuses). Which engine can run an effect is the engine adapter's answer
(:meth:`orchestrator.engines.base.Engine.refusals`), never a list of engine names here: a spec
effect is available when the adapter can represent the base spec with the effect at its probe
value and at both ends of its prior (except the null value, where the base spec stays as it is).
Add an effect by adding one :class:`Effect` to :data:`LIBRARY`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import numpy as np

from orchestrator.core.errors import SpecError
from orchestrator.engines import ENGINE_NAMES, Engine, engine
from orchestrator.plan.contact import stated
from orchestrator.spec.loading import parse_spec, spec_to_dict
from orchestrator.spec.model import Spec, WallContact
from orchestrator.diagnose import transforms
from orchestrator.diagnose.observation import Curve
from orchestrator.diagnose.parameters import Parameter, SpecDict, get_path, set_path

PLATEN_KEY = "platen_friction"


@dataclass(frozen=True)
class Effect:
    """One candidate effect."""

    name: str
    title: str
    description: str
    signature: str
    parameter: Parameter
    probe: float
    kind: str = "spec"  # "spec" or "transform"
    laws: tuple[str, ...] = ("linear", "hertz")
    expensive: bool = False
    null: Callable[[Spec], float] = field(default=lambda spec: 0.0, repr=False)
    transform: Optional[Callable[[Curve, float, Spec], Curve]] = field(default=None, repr=False)
    requires: Optional[Callable[[Spec], Optional[str]]] = field(default=None, repr=False)

    def available(self, spec: Spec) -> Optional[str]:
        """None when usable with this base spec, else the reason why not."""
        if spec.contact.law not in self.laws:
            return f"not with contact law {spec.contact.law}"
        reason = self.requires(spec) if self.requires else None
        if reason:
            return reason
        try:
            variants = self.variants(spec)
        except SpecError as exc:
            return exc.lines[0]
        refused = _refused(variants, engine(spec.engine))
        if refused is None:
            return None
        others = [name for name in ENGINE_NAMES if _refused(variants, engine(name)) is None]
        return f"not with engine {spec.engine}" + (f" (only {', '.join(others)})" if others else "") + f": {refused}"

    def trial_values(self, spec: Spec) -> list[float]:
        """The values an engine must be able to run: the probe and both ends of the prior, except the
        null value (at which the base spec stays as it is)."""
        p, null = self.parameter, self.null_value(spec)
        return [v for v in dict.fromkeys((self.probe, p.lo, p.hi)) if not np.isclose(v, null)]

    def variants(self, spec: Spec) -> list[tuple[str, Spec]]:
        """The base spec with this effect at each trial value, named (none for a transform effect);
        SpecError when one is not a valid spec."""
        if self.kind != "spec":
            return []
        out = []
        for value in self.trial_values(spec):
            source = f"{self.name} = {value:g}"
            out.append((source, parse_spec(self.apply_spec(spec_to_dict(spec), value, spec), source)))
        return out

    def engines_for(self, spec: Spec) -> list[str]:
        """The engines whose adapter can run this base spec with the effect on at every trial value."""
        try:
            variants = self.variants(spec)
        except SpecError:
            return []
        return [name for name in ENGINE_NAMES if _refused(variants, engine(name)) is None]

    def null_value(self, spec: Spec) -> float:
        """The value that means 'effect off' for this base spec."""
        return float(self.null(spec))

    def apply_spec(self, data: SpecDict, value: float, base: Spec) -> SpecDict:
        return data if self.kind != "spec" else self.parameter.write(data, value, base)

    def apply_curve(self, curve: Curve, value: float, base: Spec) -> Curve:
        return curve if self.transform is None else self.transform(curve, value, base)


# --------------------------------------------------------------------------- spec mappings


def _ratio_ks(data: SpecDict, ratio: float, base: Spec) -> SpecDict:
    """ks = kn / ratio (kn as already set in ``data``)."""
    return set_path(data, "contact.ks", float(f"{float(get_path(data, 'contact.kn')) / ratio:.9g}"))


def dispersed_psd(diameter: float, spread: float) -> list[dict[str, float]]:
    """Three equal number fractions at d(1 − s), d, d(1 + s): the same number-mean diameter."""
    if spread < 1e-3:
        return [{"diameter": diameter, "fraction": 1.0}]
    third = 1.0 / 3.0
    return [{"diameter": diameter * (1 - spread), "fraction": third}, {"diameter": diameter, "fraction": third},
            {"diameter": diameter * (1 + spread), "fraction": 1.0 - 2 * third}]


def _psd(data: SpecDict, spread: float, base: Spec) -> SpecDict:
    data = set_path(data, "particles.fraction_basis", "number")
    return set_path(data, "particles.psd", dispersed_psd(base.particles.psd[0].diameter, spread))


def _mono(spec: Spec) -> Optional[str]:
    return None if len(spec.particles.psd) == 1 else "the base psd is not mono-size"


def _cylinder(spec: Spec) -> Optional[str]:
    if spec.boundary.type == "periodic":
        return "the base is a periodic cell: it has no specimen diameter for the membrane correction 4 E_m t_m εa / D"
    return None


def _has_platen_key(spec: Spec) -> Optional[str]:
    if PLATEN_KEY not in WallContact.model_fields:
        return f"this ctt has no contact.wall.{PLATEN_KEY} key yet"
    return None


def _platen_null(spec: Spec) -> float:
    value = getattr(spec.contact.wall, PLATEN_KEY, None)
    return float(spec.contact.wall.friction if value is None else value)


def _membrane_boundary(data: SpecDict, bond_k: float, base: Spec) -> SpecDict:
    wall = dict(get_path(data, "boundary") or {})
    if wall.get("type") == "membrane":
        membrane = wall
    else:
        membrane = {"type": "membrane", "isotropic_wall": wall}
    return set_path(data, "boundary", {**membrane, "bond_kn": float(bond_k), "bond_ks": float(bond_k)})


def _refused(variants: list[tuple[str, Spec]], adapter: Engine) -> Optional[str]:
    """What ``adapter`` refuses in the first variant it cannot run (None: it runs them all)."""
    for source, variant in variants:
        refusals = adapter.refusals(variant)
        if refusals:
            return "; ".join(r.line(source) for r in refusals)
    return None


def _kn_ks(spec: Spec) -> float:
    if spec.contact.law != "linear":
        return 1.0
    return stated(spec.contact.kn, "contact.kn") / stated(spec.contact.ks, "contact.ks")


# --------------------------------------------------------------------------- the library


LIBRARY: dict[str, Effect] = {e.name: e for e in [
    Effect(
        "rolling_resistance", "rolling resistance",
        "Resistance of the grains to rolling (LIGGGHTS epsd2 model, coefficient μr): stands in for angular "
        "grain shapes and surface roughness.",
        "raises q at large strain (critical state) much more than sliding friction can; hardening towards "
        "the end of the test; more dilation",
        Parameter("rolling_friction", "contact.rolling_friction", 0.0, 0.2, description="rolling friction μr"),
        probe=0.03, null=lambda spec: spec.contact.rolling_friction or 0.0),
    Effect(
        "platen_friction", "end-platen friction",
        "Friction between the grains and the top and bottom platens (contact.wall.platen_friction; the lateral "
        "wall keeps contact.wall.friction): restrains the sample ends (barrelling).",
        "stiffer and stronger response, q keeps rising at large strain, less volume change near the ends",
        Parameter("platen_friction", f"contact.wall.{PLATEN_KEY}", 0.0, 0.5, description="platen friction μp"),
        probe=0.2, null=_platen_null, requires=_has_platen_key),
    Effect(
        "stiffness_ratio", "normal-to-shear stiffness ratio kn/ks",
        "The ratio of normal to tangential contact stiffness (seed 000 Fig. 8b); ks = kn / ratio.",
        "lower initial and secant moduli at unchanged strength; more initial contraction",
        Parameter("kn_ks", "contact.ks", 1.0, 4.0, description="kn/ks", apply=_ratio_ks),
        probe=2.5, laws=("linear",), null=_kn_ks),
    Effect(
        "size_dispersion", "particle size dispersion",
        "A spread of grain sizes instead of one size: three equal number fractions at d(1 - s), d, d(1 + s) "
        "with the same number-mean diameter d.",
        "denser packing, different dilatancy and peak, smoother curves",
        Parameter("psd_spread", "particles.psd", 0.0, 0.4, description="relative size spread s", apply=_psd),
        probe=0.25, requires=_mono),
    Effect(
        "membrane_restraint", "membrane restraint (rigid-wall correction)",
        "The rubber membrane's axial stress 4 E_m t_m εa / D (Henkel & Gilbert), added to the rigid-wall model's "
        "q as the lab measures it (post-processing, no solver run).",
        "q grows linearly with strain on top of the model: the gap widens steadily at large strain, εv unchanged",
        # up to 2000 N/m: latex (E_m about 1.4 MPa, ASTM D4767; 0.3-0.6 mm: 420-840 N/m) up to 1.4 mm thick
        Parameter("membrane_em_tm", "transform:membrane", 0.0, 2000.0, unit="N/m",
                  description="membrane modulus × thickness E_m t_m"),
        probe=600.0, kind="transform", requires=_cylinder,
        transform=lambda c, v, spec: transforms.membrane_restraint(c, v, spec.sample.lateral_size)),
    Effect(
        "apparatus_compliance", "apparatus compliance",
        "Deformation of the loading train counted as sample strain: εa_measured = εa + c (q - q0) "
        "(post-processing, no solver run).",
        "softer initial response and later peak at unchanged strength; the curve is stretched along εa",
        Parameter("compliance", "transform:compliance", 0.0, 1.0e-7, unit="1/Pa", description="compliance c"),
        probe=4.0e-8, kind="transform",
        transform=lambda c, v, spec: transforms.apparatus_compliance(c, v)),
    Effect(
        "membrane_boundary", "flexible membrane boundary (expensive)",
        "Replace the rigid Lamé wall by the bonded-sphere membrane (boundary.type membrane) with bond stiffness "
        "bond_kn = bond_ks. Far slower than a rigid wall: not a default candidate.",
        "non-uniform lateral deformation (barrelling), lower peak, stiffer late response from the membrane",
        Parameter("bond_k", "boundary.bond_kn", 100.0, 2000.0, unit="N/m", description="membrane bond stiffness",
                  apply=_membrane_boundary),
        probe=500.0, laws=("linear",), expensive=True,
        null=lambda spec: 100.0),  # at the null value the rigid wall is kept (see Evaluator)
]}


def default_candidates(spec: Spec, include_expensive: bool = False) -> tuple[list[Effect], dict[str, str]]:
    """The usable entries for this base spec, and why each other entry is left out."""
    usable, skipped = [], {}
    for effect in LIBRARY.values():
        reason = effect.available(spec)
        if reason is None and effect.expensive and not include_expensive:
            reason = "expensive: only with --include-expensive"
        if reason:
            skipped[effect.name] = reason
        else:
            usable.append(effect)
    return usable, skipped


def effect_dict(effect: Effect, spec: Spec) -> dict[str, Any]:
    """The entry as plain data (for reports), with the engines that can run it on ``spec``."""
    p = effect.parameter
    return {"name": effect.name, "title": effect.title, "description": effect.description,
            "signature": effect.signature, "kind": effect.kind, "parameter": p.name, "key": p.key,
            "prior": [p.lo, p.hi], "unit": p.unit, "probe": effect.probe, "engines": effect.engines_for(spec),
            "expensive": effect.expensive}
