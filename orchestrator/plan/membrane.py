"""The membrane of one test as engine-neutral data: lattice, masses, bonds and their strength.

Both engines build the flexible membrane (seed 000 §3) from this one description, so the
membrane is the same in LIGGGHTS and in YADE:

- a closed hexagonal lattice of equal spheres on the nominal sample (``orchestrator.plan.membrane_lattice``),
  which each engine maps onto the sample as it stands at the end of isotropic compression: the
  same angles, the radius of the rigid wall plus d_m/2, the rows spread evenly between the
  platens (the end rows touch them);
- mass scaling: the membrane density is raised so that a membrane sphere weighs at least the
  lightest grain (``boundary.mass_scale`` overrides), which keeps the grains' critical time
  step: the bond springs (500 N/m) are far softer than the grain contacts, so the grain-membrane
  contact (wall stiffness) on the lightest body sets the step;
- bonds between lattice neighbours with normal stiffness ``bond_kn`` (and ``bond_ks`` where the
  engine has a shear spring), breaking at the force strength × π r_m² (the strength is a stress
  over the sphere's cross-section, seed 000 Table 2);
- grain-membrane contacts: frictionless, undamped, with the spec's wall stiffness;
- while the membrane settles before shear (seed 000 §3d) its end rows move radially with it
  (loaded by their share of the cell pressure) and follow the platens axially; from the start
  of shear they are clamped to the platens (``end_rows`` 'clamped', seed 000's zero lateral
  displacement) or keep sliding radially ('sliding'). Settled: the force balance of the
  equilibration tolerance and a radius that no longer creeps (``creep_limit``: a tenth of the
  shear's strain rate, per control interval);
- while the membrane settles, and only then, a viscous drag F = -b v on the membrane spheres, b = 2 ζ sqrt(k_w m_m) with ζ the grains' damping ratio
  and k_w the grain-membrane contact stiffness: the membrane spheres, heavy after mass scaling
  (at seed 000's scale the membrane outweighs the sample four times), would otherwise ring on
  their undamped contacts. It is removed before shear, so the membrane's own forces in shear
  carry no drag.

``bond_types`` classifies the bonds by their shape on the lattice (horizontal chord, axial
rise): an engine that can only hold one rest length per bond type (LIGGGHTS' harmonic bonds)
gets every bond's installed length as sqrt((s·chord)² + (b·rise)²) from the radial and axial
scale factors s and b of the mapping, exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from orchestrator.plan.membrane_lattice import MembraneLattice, membrane_lattice
from orchestrator.plan.timing import CREEP_FRACTION_OF_SHEAR_RATE
from orchestrator.plan.build import Plan
from orchestrator.spec.model import Spec

#: The file of a run directory that records the membrane (both engines; the parser reads it).
MEMBRANE_JSON = "membrane.json"
#: Relative tolerance when grouping bonds of equal shape into one bond type.
BOND_SHAPE_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class MembraneSetup:
    """The membrane's engine-neutral numbers (SI)."""

    lattice: MembraneLattice
    density: float
    mass_scale: float
    bond_kn: float
    bond_ks: float
    bond_force: float
    contact_kn: float
    contact_ks: float
    equilibration_tolerance: float
    #: viscous drag on the free spheres while the membrane settles, removed before shear (kg/s)
    equilibration_drag: float
    #: the largest change of the inner radius over one control interval of a settled membrane (m)
    creep_limit: float
    #: the end rows in shear: "clamped" (no lateral displacement) or "sliding"
    end_rows: str
    #: per bond type: (horizontal chord, axial rise) on the nominal lattice (m)
    bond_types: list[tuple[float, float]]
    #: (M,) the bond type index (0-based) of every bond
    bond_type_of: np.ndarray

    @property
    def diameter(self) -> float:
        return self.lattice.diameter

    @property
    def sphere_mass(self) -> float:
        return self.density * math.pi / 6 * self.diameter**3

    @property
    def end(self) -> np.ndarray:
        """-1 bottom row, +1 top row, 0 free, per node."""
        return np.where(self.lattice.bottom_row, -1, np.where(self.lattice.top_row, 1, 0))

    def to_json(self) -> dict[str, Any]:
        """What a run directory records of the membrane (membrane.json; the parser reads it)."""
        lat = self.lattice
        theta = np.arctan2(lat.positions[:, 1], lat.positions[:, 0])
        zeta = (lat.positions[:, 2] - lat.z_bottom - lat.diameter / 2) / (lat.z_top - lat.z_bottom - lat.diameter)
        return {
            "diameter": lat.diameter, "n_around": lat.n_around, "n_rows": lat.n_rows,
            "density": self.density, "mass_scale": self.mass_scale,
            "bond_kn": self.bond_kn, "bond_ks": self.bond_ks, "bond_force": self.bond_force,
            "contact_kn": self.contact_kn, "contact_ks": self.contact_ks,
            "equilibration_tolerance": self.equilibration_tolerance,
            "equilibration_drag": self.equilibration_drag,
            "creep_limit": self.creep_limit, "end_rows": self.end_rows,
            "theta": theta.tolist(), "zeta": np.clip(zeta, 0.0, 1.0).tolist(), "end": self.end.tolist(),
            "bonds": lat.bonds.tolist(), "triangles": lat.triangles.tolist(),
            "bond_types": [list(t) for t in self.bond_types], "bond_type_of": self.bond_type_of.tolist(),
        }


def _bond_shapes(lattice: MembraneLattice) -> tuple[list[tuple[float, float]], np.ndarray]:
    p = lattice.positions
    i, j = lattice.bonds[:, 0], lattice.bonds[:, 1]
    chord = np.hypot(p[i, 0] - p[j, 0], p[i, 1] - p[j, 1])
    rise = np.abs(p[i, 2] - p[j, 2])
    types: list[tuple[float, float]] = []
    of = np.empty(len(chord), dtype=int)
    scale = lattice.diameter
    for k, (c, r) in enumerate(zip(chord, rise)):
        for t, (ct, rt) in enumerate(types):
            if abs(c - ct) <= BOND_SHAPE_TOLERANCE * scale and abs(r - rt) <= BOND_SHAPE_TOLERANCE * scale:
                of[k] = t
                break
        else:
            types.append((float(c), float(r)))
            of[k] = len(types) - 1
    return types, of


def membrane_setup(spec: Spec, plan: Plan) -> MembraneSetup | None:
    """The membrane of ``spec`` (None unless ``boundary.type`` is 'membrane')."""
    b = spec.boundary
    if b.type != "membrane":
        return None
    lattice = membrane_lattice(plan.radius0, 0.0, plan.height0, b.ratio)
    d = lattice.diameter
    m_min = min(t.mass for t in plan.sizes)
    m_plain = spec.particles.density * math.pi / 6 * d**3
    scale = b.mass_scale if b.mass_scale is not None else max(1.0, m_min / m_plain)
    k_w = plan.kn[-1] if plan.kn else plan.stiffness_ref
    k_ws = plan.kt[-1] if plan.kt else plan.stiffness_ref
    types, of = _bond_shapes(lattice)
    density = spec.particles.density * scale
    sphere_mass = density * math.pi / 6 * d**3
    drag = 2.0 * spec.contact.damping.critical_ratio() * math.sqrt(k_w * sphere_mass)
    return MembraneSetup(
        lattice=lattice, density=density, mass_scale=scale,
        bond_kn=b.bond_kn, bond_ks=b.bond_ks, bond_force=b.bond_strength * math.pi * (d / 2) ** 2,
        contact_kn=k_w, contact_ks=k_ws, equilibration_tolerance=b.equilibration_tolerance,
        equilibration_drag=drag,
        creep_limit=CREEP_FRACTION_OF_SHEAR_RATE * plan.strain_rate * plan.control_time * plan.radius0,
        end_rows=b.end_rows, bond_types=types, bond_type_of=of,
    )
