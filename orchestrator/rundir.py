"""Run directories named by a hash of the resolved spec, with a status file that never lies.

``runs/<name>-<hash8>/`` holds spec.yaml (normalized), the rendered inputs, the solver's
stdout/stderr/log and ``status.json`` with state running/finished/failed and why.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

STATUS = "status.json"


@dataclass(frozen=True)
class RunDir:
    """One run's directory."""

    path: Path

    @property
    def status_path(self) -> Path:
        return self.path / STATUS

    def read_status(self) -> dict[str, Any]:
        """The status, or {} when none was written."""
        try:
            return json.loads(self.status_path.read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            return {}

    def write_status(self, **fields: Any) -> dict[str, Any]:
        """Merge ``fields`` into status.json, atomically."""
        status = {**self.read_status(), **fields, "updated": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        tmp = self.status_path.with_suffix(".tmp")
        tmp.write_text(json.dumps(status, indent=2, default=str) + "\n")
        os.replace(tmp, self.status_path)
        return status

    def is_finished(self) -> bool:
        return self.read_status().get("state") == "finished"

    def inputs_match(self, files: dict[str, str]) -> bool:
        """Whether the stored inputs are exactly ``files`` (same spec rendered by the same ctt)."""
        try:
            return all((self.path / name).read_text() == text for name, text in files.items())
        except FileNotFoundError:
            return False

    def set_aside(self) -> Path:
        """Rename this directory to ``<name>.old-N`` (kept, never deleted) and return the new path."""
        n = 1
        while (target := self.path.with_name(f"{self.path.name}.old-{n}")).exists():
            n += 1
        os.replace(self.path, target)
        return target

    def write_inputs(self, files: dict[str, str], spec_dict: dict[str, Any]) -> None:
        """Write the normalized spec and the rendered files."""
        self.path.mkdir(parents=True, exist_ok=True)
        (self.path / "spec.yaml").write_text(yaml.safe_dump(spec_dict, sort_keys=False))
        for name, text in files.items():
            (self.path / name).write_text(text)


def run_dir_for(runs_root: Path, name: str, spec_hash: str) -> RunDir:
    """The run directory of a spec (not created here)."""
    return RunDir(Path(runs_root) / f"{name}-{spec_hash}")
