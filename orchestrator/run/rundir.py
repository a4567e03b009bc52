"""Run directories named by a hash of the resolved spec, with a status file that never lies.

``runs/<name>-<hash8>/`` holds spec.yaml (normalized), the rendered inputs, the solver's
stdout/stderr/log and ``status.json`` with state running/finished/failed and why. This module
is the one place that names ctt's own files of a run directory (the solver's are named in
:mod:`orchestrator.engines.contract`) and the one place that reads them back: :class:`RunDir`'s
readers (``spec_data``, ``spec``, ``plan``, ``read_status``, ``results``, ``summary``,
``stdout``) say which file is missing or damaged in a one-line :class:`ParseError`.

Every file ctt writes into a run directory goes through :meth:`RunDir.write_file`: written
to a fresh temporary file (never through a symlink) and renamed over the target, so a reader
sees the old file or the new one, and a failed write leaves neither a half file nor a
temporary one. A small reserve file is kept while a run is live; when the disk fills up it is
given back, so that the status can still say ``failed`` and why.
"""

from __future__ import annotations

import errno
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional, Sequence, Union

import yaml

from orchestrator.core.errors import ParseError
from orchestrator.core.jsondata import json_safe
from orchestrator.engines.contract import PLAN_JSON, STDOUT  # the solver's files: the engines' contract

if TYPE_CHECKING:
    import pandas as pd

    from orchestrator.spec.model import Spec

# --- ctt's own files of a run directory ----------------------------------------------------------
#: the normalized spec (what the directory's hash is made of)
SPEC = "spec.yaml"
STATUS = "status.json"
#: the canonical table (orchestrator.parse.table), the summary of it, and its figure
RESULTS = "results.csv"
#: results.csv's table in Apache Parquet (typed columns, compressed), written when pyarrow is installed
RESULTS_PARQUET = "results.parquet"
SUMMARY = "summary.json"
PLOT = "plot.png"
PLOT_PDF = "plot.pdf"
#: with a membrane: its own table per shear row, and its radius profiles
MEMBRANE_CSV = "membrane.csv"
MEMBRANE_PROFILE_CSV = "membrane_profile.csv"
#: bonded runs: the bonds intact and broken per row of results.csv (orchestrator.parse.bonds)
BONDS_CSV = "bonds.csv"
RESERVE = ".reserve"
RESERVE_BYTES = 256 * 1024  # room for the last status writes of a run on a full disk
_TEXT_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)


def now_iso() -> str:
    """The local time in ISO 8601 with its UTC offset (every time status.json records)."""
    return time.strftime("%Y-%m-%dT%H:%M:%S%z")


def json_text(data: Any) -> str:
    """``data`` as the JSON ctt writes: indented, NaN and infinities as null (never bare NaN)."""
    return json.dumps(json_safe(data), indent=2, default=str, allow_nan=False) + "\n"


def _why(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text[:200]}" if text else type(exc).__name__


def write_file_atomic(path: Path, data: Union[str, bytes]) -> None:
    """Write ``data`` to ``path`` by a temporary file in the same directory and a rename.

    The temporary file is created exclusively (no symlink is followed); the rename replaces a
    symlink at ``path`` instead of writing through it. On any error nothing is left behind.
    """
    path = Path(path)
    payload = data.encode() if isinstance(data, str) else data
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{id(payload):x}")
    try:
        fd = os.open(tmp, _TEXT_FLAGS, 0o644)
        try:
            view = memoryview(payload)
            while view:
                view = view[os.write(fd, view):]
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


@dataclass(frozen=True)
class RunDir:
    """One run's directory."""

    path: Path

    @property
    def status_path(self) -> Path:
        return self.path / STATUS

    @property
    def lock_path(self) -> Path:
        """The lock of this run directory: beside it, in ``<runs>/.locks/`` (it must outlive a
        rename of the directory to ``.old-N``, and must not match ``runs/<name>-*`` globs)."""
        return self.path.parent / ".locks" / f"{self.path.name}.lock"

    def read_status(self) -> dict[str, Any]:
        """The status, or {} when none was written (or it is damaged: the next write replaces it)."""
        try:
            status = json.loads(self.status_path.read_text())
        except (FileNotFoundError, NotADirectoryError, json.JSONDecodeError, UnicodeDecodeError):
            return {}
        return status if isinstance(status, dict) else {}

    # ------------------------------------------------------------------ readers
    def _read_text(self, name: str) -> tuple[Path, str]:
        path = self.path / name
        try:
            return path, path.read_text()
        except (FileNotFoundError, NotADirectoryError):
            raise ParseError(f"{path}: missing: not a ctt run directory?") from None
        except (OSError, ValueError) as exc:
            raise ParseError(f"{path}: unreadable ({_why(exc)}): the run directory is damaged") from None

    def _read_mapping(self, name: str) -> dict[str, Any]:
        path, text = self._read_text(name)
        try:
            data = yaml.safe_load(text) if name.endswith((".yaml", ".yml")) else json.loads(text)
        except (ValueError, yaml.YAMLError) as exc:
            raise ParseError(f"{path}: unreadable ({_why(exc)}): the run directory is damaged") from None
        if not isinstance(data, dict):
            raise ParseError(f"{path}: unreadable (holds {type(data).__name__}, not a mapping): "
                             "the run directory is damaged")
        return data

    def spec_data(self) -> dict[str, Any]:
        """The normalized spec.yaml as written, a mapping (ParseError naming the file otherwise)."""
        return self._read_mapping(SPEC)

    def spec(self) -> "Spec":
        """spec.yaml as a validated :class:`~orchestrator.spec.model.Spec` (ParseError when the
        file is missing, damaged, or no longer a valid spec)."""
        from pydantic import ValidationError

        from orchestrator.spec.model import Spec

        data = self.spec_data()
        try:
            return Spec.model_validate(data)
        except ValidationError as exc:
            first = exc.errors()[0]
            where = ".".join(str(p) for p in first["loc"]) or "(top level)"
            raise ParseError(f"{self.path / SPEC}: not a valid spec ({where}: {first['msg']}): "
                             "made by another version of ctt?") from None

    def plan(self) -> dict[str, Any]:
        """plan.json, a mapping (ParseError naming the file otherwise)."""
        return self._read_mapping(PLAN_JSON)

    def summary(self) -> dict[str, Any]:
        """summary.json, a mapping (ParseError naming the file otherwise; ``ctt summarize`` writes it)."""
        return self._read_mapping(SUMMARY)

    def summary_metrics(self) -> dict[str, Any]:
        """summary.json's flat values (metrics and flags), without its schema and its nested
        ``conditions`` and ``units``."""
        return {k: v for k, v in self.summary().items() if k != "schema" and not isinstance(v, dict)}

    def results(self, columns: Sequence[str] = ()) -> "pd.DataFrame":
        """results.csv, the canonical table; ParseError naming the file when it is missing,
        damaged, or lacks one of ``columns``."""
        import pandas as pd

        path = self.path / RESULTS
        try:
            table = pd.read_csv(path)
        except (FileNotFoundError, NotADirectoryError):
            raise ParseError(f"{path}: missing: not a ctt run directory? (re-parse with: ctt summarize "
                             f"{self.path})") from None
        except (OSError, ValueError) as exc:
            raise ParseError(f"{path}: unreadable ({_why(exc)}): the run directory is damaged") from None
        missing = [c for c in columns if c not in table.columns]
        if missing:
            raise ParseError(f"{path}: column {missing[0]} is missing (not a ctt results table)")
        return table

    def stdout(self) -> Optional[str]:
        """The solver's stdout (undecodable bytes replaced), or None when there is none."""
        try:
            return (self.path / STDOUT).read_text(errors="replace")
        except OSError:
            return None

    # ------------------------------------------------------------------ writers
    def write_file(self, name: str, data: Union[str, bytes]) -> Path:
        """Write one file of the run directory atomically (never through a symlink)."""
        target = self.path / name
        write_file_atomic(target, data)
        return target

    def write_json(self, name: str, data: Any) -> Path:
        """Write ``data`` as strict JSON (NaN and infinities as null), atomically."""
        return self.write_file(name, json_text(data))

    def write_status(self, **fields: Any) -> dict[str, Any]:
        """Merge ``fields`` into status.json, atomically. On a full disk the reserve is given back
        and the write tried once more (so that a run can still be recorded as failed)."""
        status = json_safe({**self.read_status(), **fields, "updated": now_iso()})
        text = json_text(status)
        try:
            self.write_file(STATUS, text)
        except OSError as exc:
            if exc.errno not in (errno.ENOSPC, errno.EDQUOT) or not self.release_reserve():
                raise
            self.write_file(STATUS, text)
        return status

    def state(self) -> str:
        return str(self.read_status().get("state", ""))

    def is_finished(self) -> bool:
        return self.state() == "finished"

    def inputs_match(self, files: dict[str, str]) -> bool:
        """Whether the stored inputs are exactly ``files`` (same spec rendered by the same ctt)."""
        try:
            return all((self.path / name).read_text() == text for name, text in files.items())
        except (FileNotFoundError, NotADirectoryError, UnicodeDecodeError):
            return False

    def set_aside(self) -> Path:
        """Rename this directory to ``<name>.old-N`` (kept, never deleted) and return the new path."""
        n = 1
        while os.path.lexists(target := self.path.with_name(f"{self.path.name}.old-{n}")):
            n += 1
        os.rename(self.path, target)
        return target

    def create(self) -> None:
        """Make the directory, new and empty (an existing one must have been set aside first)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.path.mkdir()

    def write_inputs(self, files: dict[str, str], spec_dict: dict[str, Any]) -> None:
        """Write the normalized spec and the rendered files."""
        self.path.mkdir(parents=True, exist_ok=True)
        self.write_file(SPEC, yaml.safe_dump(spec_dict, sort_keys=False))
        for name, text in files.items():
            self.write_file(name, text)

    def reserve_space(self) -> None:
        """Keep a small file that a full disk can take back (see :meth:`write_status`)."""
        write_file_atomic(self.path / RESERVE, b"\0" * RESERVE_BYTES)

    def release_reserve(self) -> bool:
        """Give the reserve back; True if there was one."""
        try:
            os.unlink(self.path / RESERVE)
        except FileNotFoundError:
            return False
        return True


def run_dir_for(runs_root: Path, name: str, spec_hash: str) -> RunDir:
    """The run directory of a spec (not created here)."""
    return RunDir(Path(runs_root) / f"{name}-{spec_hash}")
