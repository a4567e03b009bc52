"""Bonds between grains in a LIGGGHTS deck (spec ``contact.bond``; orchestrator.plan.bonds).

Debian's LIGGGHTS 3.8 has no breakable granular bond: a bond is a harmonic bond of the data file,
E = K (r - r0)², so K = k_b / 2 and the force is k_b (r - r0) along the line of centres. Each bond
gets its own bond type, so that its rest length r0 is its installed distance exactly (no force
at installation); the coefficients are an included file (bond_coeffs.in), which keeps the deck
short (every ``jump SELF`` re-reads the deck). ``special_bonds lj 1 1 1`` keeps bonded pairs in
the neighbour lists, so their contact law acts beside the bond. The deck breaks bonds itself
(templates/liggghts/_bonds.j2): after every control interval, while the most stretched bond's
tension exceeds the strength, that bond is deleted and counted.
"""

from __future__ import annotations

from typing import Any, Optional

from orchestrator.core.templating import num
from orchestrator.engines import contract
from orchestrator.plan.bonds import BondSet


def bond_coeffs(bonds: BondSet) -> str:
    """bond_coeffs.in: ``bond_coeff <type> <K> <r0>``, one type per bond."""
    k = num(bonds.normal_stiffness / 2)
    return "".join(f"bond_coeff {t + 1} {k} {float(r)!r}\n" for t, r in enumerate(bonds.distance.tolist()))


def bonds_section(bonds: BondSet, offset: int = 0) -> list[str]:
    """The data file's Bonds section (bond k has type k; grains numbered from offset + 1)."""
    return ["", "Bonds", ""] + [f"{k + 1} {k + 1} {offset + i + 1} {offset + j + 1}"
                                for k, (i, j) in enumerate(bonds.pairs.tolist())]


def bond_deck(bonds: Optional[BondSet]) -> Optional[dict[str, Any]]:
    """The bond numbers the deck formats (None without bonds)."""
    if bonds is None:
        return None
    return {"n_bonds": bonds.count, "break_threshold": -bonds.normal_strength,
            "table_title": " ".join(contract.BOND_TABLE_COLUMNS),
            "table_line": "${tstep} ${bintact} ${bbroken} 0"}
