"""Where and when a measurement was made: the stamp of every page under ``docs/validation/``.

A measured figure in the docs is written by a script, never pasted by hand, and its page says
what produced it: the commit (and whether tracked files differed from it), the date (UTC), the
machine (CPU model, cores, operating system), the solvers' versions and the command.
:func:`collect` takes the stamp (call it when the measurement starts, so that it names the code
that ran), :func:`write_page` writes a page with it.

This module sits in the core layer: it asks git and the operating system, never a solver. The
callers pass the solver versions they know (from a run's ``status.json``, or from the engine
adapters).
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence

#: dirty files named on a page at most (a longer list is counted)
MAX_DIRTY_NAMES = 12


@dataclass(frozen=True)
class Provenance:
    """The stamp of one measurement."""

    commit: str  # short hash of HEAD, or "unknown" outside a git checkout
    dirty_files: tuple[str, ...]  # tracked files that differed from the commit (untracked ones ignored)
    date_utc: str  # when the measurement started, "YYYY-MM-DD HH:MM UTC"
    cpu: str
    cores: int
    os: str
    python: str
    solvers: dict[str, str] = field(default_factory=dict)  # engine -> version
    command: str = ""

    @property
    def dirty(self) -> bool:
        return bool(self.dirty_files)

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["dirty_files"] = list(self.dirty_files)
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Provenance":
        return cls(**{**data, "dirty_files": tuple(data.get("dirty_files", ())), "solvers": dict(data.get("solvers", {}))})


def _git(root: Path, *args: str) -> Optional[str]:
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=30,
                              stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout if done.returncode == 0 else None


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith(("model name", "hardware", "cpu model")):
                return " ".join(line.split(":", 1)[1].split())
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def _os_name() -> str:
    pretty = ""
    try:
        for line in Path("/etc/os-release").read_text().splitlines():
            if line.startswith("PRETTY_NAME="):
                pretty = line.split("=", 1)[1].strip().strip('"')
    except OSError:
        pass
    kernel = f"{platform.system()} {platform.release()}".strip()
    return f"{pretty} ({kernel})" if pretty else kernel


def collect(root: Path, solvers: Optional[Mapping[str, str]] = None, command: str = "") -> Provenance:
    """The stamp for a measurement made now with the checkout at ``root``."""
    commit = (_git(root, "rev-parse", "--short", "HEAD") or "unknown").strip() or "unknown"
    status = _git(root, "status", "--porcelain", "--untracked-files=no") or ""
    dirty = tuple(line[3:].strip() for line in status.splitlines() if line.strip())
    return Provenance(
        commit=commit, dirty_files=dirty, date_utc=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        cpu=_cpu_model(), cores=os.cpu_count() or 0, os=_os_name(),
        python=f"{platform.python_implementation()} {platform.python_version()}",
        solvers=dict(solvers or {}), command=command or " ".join(sys.argv))


def stamp_lines(stamp: Provenance, extra: Sequence[tuple[str, str]] = ()) -> list[str]:
    """The stamp as a Markdown bullet list (plus ``extra`` (label, text) rows)."""
    if stamp.dirty:
        names = ", ".join(f"`{n}`" for n in stamp.dirty_files[:MAX_DIRTY_NAMES])
        more = len(stamp.dirty_files) - MAX_DIRTY_NAMES
        tree = (f"dirty: {len(stamp.dirty_files)} tracked file(s) differed from the commit ({names}"
                f"{f' and {more} more' if more > 0 else ''})")
    else:
        tree = "clean"
    solvers = ", ".join(f"{name}: {version}" for name, version in sorted(stamp.solvers.items())) or "none recorded"
    rows = [("commit", f"`{stamp.commit}`, working tree {tree}"), ("date", stamp.date_utc),
            ("machine", f"{stamp.cpu}, {stamp.cores} cores, {stamp.os}"), ("solvers", solvers),
            ("Python", stamp.python), ("command", f"`{stamp.command}`" if stamp.command else "—"), *extra]
    return [f"- {label}: {text}" for label, text in rows]


def write_page(path: Path, title: str, writer: str, body: Sequence[str], stamp: Optional[Provenance] = None,
               extra: Sequence[tuple[str, str]] = ()) -> Path:
    """Write a measured page: a title, a line naming the script that writes it, the stamp
    (none for a page that holds no measurement yet), then ``body`` (Markdown lines)."""
    lines = [f"# {title}", "", f"Written by `{writer}`; do not edit by hand (rerun it instead).", ""]
    if stamp is not None:
        lines += ["Measured:", "", *stamp_lines(stamp, extra), ""]
    lines += list(body)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines).rstrip("\n") + "\n", encoding="utf-8")
    return path
