"""What an engine adapter is: how ctt renders, starts, identifies and reads one DEM solver.

Everything engine-specific lives behind :class:`Engine` (one subclass per solver, in its own
folder); code outside ``orchestrator/engines`` asks the adapter, never the engine's name.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Optional

from orchestrator.core.errors import SolverNotFound, printable, shown

if TYPE_CHECKING:
    from orchestrator.plan.build import Plan
    from orchestrator.plan.membrane import MembraneSetup
    from orchestrator.plan.prepare import PreparedPacking
    from orchestrator.spec.model import Spec


@dataclass(frozen=True)
class SolverCommand:
    """How to start one engine on this machine (machine settings, never in the spec)."""

    engine: str
    argv: list[str]
    expected: tuple[str, ...]
    #: variables added to the environment of the solver process
    env: tuple[tuple[str, str], ...] = ()
    #: a line the solver prints when its last stage is done (None: exit code only); a solver
    #: that exits 0 without it stopped early (its writes failed on a full disk, say)
    done_marker: Optional[str] = "CTT_DONE"

    def environment(self) -> dict[str, str]:
        """The solver process's environment: ours, plus ``env`` where we have not set a variable."""
        return {**dict(self.env), **os.environ}


@dataclass(frozen=True)
class Refusal:
    """A spec value an engine cannot represent: the key path, the value, what is allowed."""

    key: str
    value: object
    allowed: str

    def line(self, source: str) -> str:
        return printable(f"{source}: {self.key} = {shown(self.value)}: allowed: {self.allowed}")


class MappingError(ValueError):
    """A value found unrepresentable while rendering (the adapter's checks could not see it sooner)."""

    def __init__(self, key: str, value: object, allowed: str):
        super().__init__(f"{key} = {value!r}: {allowed}")
        self.refusal = Refusal(key, value, allowed)


def find_binary(name: str, install_hint: str) -> str:
    """The solver binary: $CTT_<NAME> or the name on PATH; SolverNotFound with a hint."""
    configured = os.environ.get(f"CTT_{name.upper()}")
    candidate = configured or name
    path = shutil.which(candidate)
    if path is None:
        raise SolverNotFound(f"solver '{candidate}' not found on PATH; {install_hint}")
    return path


class Engine(ABC):
    """One DEM solver: its inputs, its command, its version, its limits, its output names."""

    #: the spec's ``engine`` value
    name: str
    #: the input file the command runs (deck or script)
    input_file: str
    #: how to install the solver (shown when it is missing)
    install_hint: str
    #: the binary (``CTT_<NAME>`` overrides it)
    binary: str
    #: the engine's own column names in dumps, mapped onto orchestrator.engines.contract's names
    dump_columns: dict[str, str] = {}
    #: with a membrane: the engine measures the grains' forces on it in-process and writes them in
    #: table_membrane.txt (contract.MEMBRANE_MEASURED_COLUMNS); False: its table has
    #: contract.MEMBRANE_TABLE_COLUMNS and ctt measures them from contact_forces.dump
    #: (contract.MEMBRANE_FORCE_COLUMNS)
    membrane_forces_in_table: bool = True

    @abstractmethod
    def render(self, spec_dict: dict[str, Any], plan: "Plan", packing: "PreparedPacking", spec_hash: str,
               membrane: "Optional[MembraneSetup]" = None) -> dict[str, str]:
        """All input files of a run, as {file name: text} (pure: nothing is written)."""

    @abstractmethod
    def command(self, np: int = 1) -> SolverCommand:
        """How to start the solver on ``input_file`` (SolverNotFound if it is missing)."""

    def refusals(self, spec: "Spec") -> list[Refusal]:
        """The spec values this engine cannot represent (empty: it runs the spec as written)."""
        return []

    def contact_stiffness_floor(self, spec: "Spec") -> float:
        """The smallest grain contact.kn this engine can map for the spec's wall (N/m; 0: none)."""
        return 0.0

    def find(self) -> str:
        """The solver binary's path."""
        return find_binary(self.binary, self.install_hint)

    #: regex of the version in the solver's start-up output (group 1)
    startup_version: str = ""
    #: the flag that makes the binary print its version, and the regex that finds it there
    version_flag: str = "--version"
    version_pattern: str = ""

    def version_from_output(self, text: str) -> Optional[str]:
        """The version the solver printed at start-up (first lines of its stdout), if any."""
        match = re.search(self.startup_version, text[:4000])
        return self.format_version(match.group(1)) if match else None

    def format_version(self, raw: str) -> str:
        return raw

    def solver_version(self) -> str:
        """The solver's version (best effort: "unknown" when it cannot be asked)."""
        try:
            # in a scratch directory: a solver may write a log where it runs (liggghts -h does)
            with tempfile.TemporaryDirectory(prefix="ctt-version-") as scratch:
                out = subprocess.run([self.find(), self.version_flag], capture_output=True, text=True, timeout=60,
                                     env=self.command_environment(), cwd=scratch, stdin=subprocess.DEVNULL).stdout
        except (OSError, subprocess.TimeoutExpired, SolverNotFound):
            return "unknown"
        match = re.search(self.version_pattern, out)
        return self.format_version(match.group(1)) if match else "unknown"

    def command_environment(self) -> Optional[dict[str, str]]:
        """The environment for asking the version (None: ours)."""
        return None
