"""The YADE adapter: Debian's ``yade`` binary on a Python script (``yade -n -x triaxial.py``).

YADE runs its own system Python, which cannot import ctt: the script gets every number as data
(``params.json``) and never pasted code.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from orchestrator.core.errors import CttError
from orchestrator.engines import contract
from orchestrator.engines.base import Engine, Refusal, SolverCommand
from orchestrator.engines.yade import render

if TYPE_CHECKING:
    from orchestrator.spec.model import Spec


class Yade(Engine):
    name = "yade"
    input_file = render.SCRIPT
    binary = "yade"
    install_hint = "install it with: sudo apt-get update && sudo apt-get install -y yade (or set CTT_YADE)"
    startup_version = r"Welcome to Yade (\S+)"
    version_pattern = r"Yade version: (\S+)"

    def format_version(self, raw: str) -> str:
        return f"YADE {raw}"

    def render(self, spec_dict: dict[str, Any], plan: Any, packing: Any, spec_hash: str,
               membrane: Any = None) -> dict[str, str]:
        return render.render(spec_dict, plan, packing, spec_hash, membrane)

    def command(self, np: int = 1) -> SolverCommand:
        """`yade -n -x script` (no GUI, exit when the script ends); YADE runs one process."""
        if np > 1:
            raise CttError("--np > 1 is for LIGGGHTS (MPI); YADE runs one process")
        return SolverCommand(self.name, [self.find(), "-n", "-x", self.input_file], (contract.TABLE_SHEAR,))

    def refusals(self, spec: "Spec") -> list[Refusal]:
        """What the mapping onto YADE's classes (orchestrator.engines.yade.render) cannot represent."""
        contact = spec.contact
        out = []
        platen = contact.wall.platen_friction
        if platen is not None and platen != contact.wall.friction:
            out.append(Refusal("contact.wall.platen_friction", platen,
                               "absent or equal to contact.wall.friction with engine yade (not mapped yet)"))
        if contact.rolling_friction:
            out.append(Refusal("contact.rolling_friction", contact.rolling_friction,
                               "0 or absent with engine yade (ViscElPhys has no equivalent of LIGGGHTS' epsd2 "
                               "rolling model)"))
        if contact.bond is not None and spec.boundary.type == "periodic":
            out.append(Refusal("contact.bond", "periodic", "a cylindrical boundary with engine yade (bonds across "
                               "the periodic cell's faces are not mapped yet; engine liggghts has them)"))
        if contact.bond is not None and contact.bond.shear_strength is None:
            out.append(Refusal("contact.bond.shear_strength", None,
                               "a force in N with engine yade (CohFrictPhys bonds carry shear up to their shear "
                               "strength plus friction)"))
        if contact.law == "linear":
            for key in ("kn", "ks"):
                grain = getattr(contact, key)
                wall = getattr(contact.wall, key) or grain
                if wall >= 2 * grain:
                    out.append(Refusal(f"contact.wall.{key}", wall,
                                       f"less than 2 contact.{key} = {2 * grain:g} with engine yade "
                                       "(ViscElPhys combines the two bodies' stiffnesses in series)"))
        return out

    def contact_stiffness_floor(self, spec: "Spec") -> float:
        """ViscElPhys' series rule needs the wall's kn and ks below 2 kn (with a margin)."""
        kn = float(spec.contact.kn or 0.0)
        return 0.51 * max(spec.contact.wall.kn or kn, spec.contact.wall.ks or kn)


YADE = Yade()
