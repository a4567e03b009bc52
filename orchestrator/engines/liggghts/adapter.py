"""The LIGGGHTS adapter: Debian's ``liggghts`` binary on a rendered deck (``liggghts -in in.triaxial``)."""

from __future__ import annotations

import os
import shutil
from typing import TYPE_CHECKING, Any, Optional

from orchestrator.core.errors import SolverNotFound
from orchestrator.engines import contract
from orchestrator.engines.base import Engine, Refusal, SolverCommand
from orchestrator.engines.liggghts import render
from orchestrator.engines.liggghts.context import DUMP_COLUMNS

if TYPE_CHECKING:
    from orchestrator.spec.model import Spec

#: Open MPI settings for a single-process run: no helper daemon, and only the self transport (one
#: process talks to nobody). Open MPI's default start probes the machine's hardware and network
#: for about 0.3 s; with these it takes about 0.03 s. Other MPI libraries ignore OMPI_* variables,
#: and a variable the user has set is left alone.
SINGLE_PROCESS_MPI_ENV = (("OMPI_MCA_ess_singleton_isolated", "1"), ("OMPI_MCA_pml", "ob1"),
                          ("OMPI_MCA_btl", "self"))
#: the log file LIGGGHTS writes beside the deck
LOG = "log.liggghts"


class Liggghts(Engine):
    name = "liggghts"
    input_file = render.DECK
    binary = "liggghts"
    install_hint = ("install it with: sudo apt-get update && sudo apt-get install -y liggghts "
                    "(or set CTT_LIGGGHTS to the binary)")
    dump_columns = DUMP_COLUMNS
    #: the deck cannot tell a membrane sphere's grain forces from its bond forces in-process
    membrane_forces_in_table = False
    startup_version = r"LIGGGHTS \(Version ([^)]*)\)"
    version_flag = "-h"
    version_pattern = r"LIGGGHTS \(Version ([^)]*)\)"

    def render(self, spec_dict: dict[str, Any], plan: Any, packing: Any, spec_hash: str,
               membrane: Any = None) -> dict[str, str]:
        return render.render(spec_dict, plan, packing, spec_hash, membrane)

    def refusals(self, spec: "Spec") -> list[Refusal]:
        """What Debian's LIGGGHTS 3.8 cannot represent: a bond's shear part and moments (its only
        bonds are harmonic, a normal spring)."""
        bond = spec.contact.bond
        if bond is None:
            return []
        out = []
        for key, part in (("shear_strength", "shear part"), ("bending_stiffness", "bending moment"),
                          ("twisting_stiffness", "twisting moment")):
            value = getattr(bond, key)
            if value is not None:
                out.append(Refusal(f"contact.bond.{key}", value,
                                   f"absent with engine liggghts (Debian's LIGGGHTS 3.8 has only harmonic bonds: a "
                                   f"normal spring with no {part}; engine yade has one)"))
        return out

    def command(self, np: int = 1, deck: Optional[str] = None) -> SolverCommand:
        """`liggghts -in deck`, under mpirun when np > 1; stdout line-buffered so errors survive."""
        argv = [self.find(), "-in", deck or self.input_file]
        if np > 1:
            mpirun = shutil.which("mpirun")
            if mpirun is None:
                raise SolverNotFound("mpirun not found for --np > 1; install openmpi-bin")
            argv = [mpirun, "--allow-run-as-root", "--oversubscribe", "-np", str(np), *argv]
        stdbuf = shutil.which("stdbuf")
        if stdbuf:
            argv = [stdbuf, "-oL", *argv]
        return SolverCommand(self.name, argv, (contract.TABLE_SHEAR, LOG),
                             env=SINGLE_PROCESS_MPI_ENV if np == 1 else ())

    def command_environment(self) -> dict[str, str]:
        return {**dict(SINGLE_PROCESS_MPI_ENV), **os.environ}


LIGGGHTS = Liggghts()
