"""Fitted parameters: their spec key, prior range and the internal coordinate the fits use.

Base parameters (sliding friction, contact stiffness) are fitted in log space; effect
parameters linearly on their prior range mapped to [0, 1]. A parameter knows how to write
its value into a spec mapping (``apply``), so the fits never touch spec internals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

from orchestrator.engines import engine
from orchestrator.plan.contact import stated
from orchestrator.spec.model import Spec

SpecDict = dict[str, Any]


def get_path(data: SpecDict, key: str) -> Any:
    """The value at a dotted key path of a spec mapping (None when absent)."""
    node: Any = data
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def set_path(data: SpecDict, key: str, value: Any) -> SpecDict:
    """A copy of ``data`` with the dotted key path set (intermediate mappings created)."""
    head, _, rest = key.partition(".")
    out = dict(data)
    out[head] = set_path(dict(out.get(head) or {}), rest, value) if rest else value
    return out


@dataclass(frozen=True)
class Parameter:
    """One fitted number: prior range [lo, hi], log or linear internal coordinate."""

    name: str
    key: str
    lo: float
    hi: float
    log: bool = False
    unit: str = "-"
    description: str = ""
    apply: Optional[Callable[[SpecDict, float, Spec], SpecDict]] = field(default=None, compare=False, repr=False)

    def to_x(self, value: float) -> float:
        """Internal coordinate of a value (log, or position in the prior range)."""
        if self.log:
            return math.log(value)
        return (value - self.lo) / (self.hi - self.lo)

    def from_x(self, x: float) -> float:
        if self.log:
            return math.exp(x)
        return self.lo + x * (self.hi - self.lo)

    @property
    def x_bounds(self) -> tuple[float, float]:
        return self.to_x(self.lo), self.to_x(self.hi)

    def write(self, data: SpecDict, value: float, base: Spec) -> SpecDict:
        """``data`` with this parameter set to ``value``."""
        if self.apply is not None:
            return self.apply(data, value, base)
        return set_path(data, self.key, float(value))

    def standard_error(self, x: float, var: float) -> float:
        """The standard error of the value at internal coordinate ``x`` whose variance there is ``var``."""
        sx = math.sqrt(max(var, 0.0))
        return self.from_x(x) * sx if self.log else (self.hi - self.lo) * sx


def _set_stiffness(data: SpecDict, value: float, base: Spec) -> SpecDict:
    """kn = value, with ks scaled by the same factor (the kn/ks ratio is kept)."""
    factor = value / stated(base.contact.kn, "contact.kn")
    data = set_path(data, "contact.kn", float(value))
    return set_path(data, "contact.ks", float(f"{stated(base.contact.ks, 'contact.ks') * factor:.9g}"))


#: the prior of sliding friction: mineral and glass grains slide at μ 0.1-0.8 (quartz about 0.5).
#: Above 1 the fit only uses friction to stand in for something else (measured: hidden rolling
#: resistance was "explained" by μ 1.9 plus a membrane restraint of 2272 N/m)
FRICTION_PRIOR = (0.05, 1.0)


def base_parameters(base: Spec, friction_range: tuple[float, float] = FRICTION_PRIOR,
                    stiffness_factor: float = 5.0) -> list[tuple[Parameter, float]]:
    """The base model's own parameters with their starting values: friction and stiffness."""
    mu0 = base.contact.friction
    start_mu = mu0 if mu0 > 0 else 0.1
    lo, hi = min(friction_range[0], start_mu), max(friction_range[1], start_mu)
    out = [(Parameter("friction", "contact.friction", lo, hi, log=True, description="sliding friction μ"), start_mu)]
    if base.contact.law == "linear":
        kn0 = stated(base.contact.kn, "contact.kn")
        lo_k = kn0 / stiffness_factor
        lo_k = max(lo_k, engine(base.engine).contact_stiffness_floor(base))  # what the engine can map
        out.append((Parameter("stiffness", "contact.kn", lo_k, kn0 * stiffness_factor, log=True, unit="N/m",
                              description="normal contact stiffness kn (ks scaled with it)", apply=_set_stiffness),
                    kn0))
    else:
        e0 = stated(base.contact.youngs_modulus, "contact.youngs_modulus")
        out.append((Parameter("stiffness", "contact.youngs_modulus", e0 / stiffness_factor, e0 * stiffness_factor,
                              log=True, unit="Pa", description="grain Young's modulus (Hertz)"), e0))
    return out
