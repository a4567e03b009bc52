"""What the validation scripts that write a docs/validation page share: their command line
(--runs-dir, --page, --reuse), the stamp of the measurement, and the number format of the tables."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from orchestrator.core import provenance


def page_arguments(writer: str, description: str, runs_dir: Path, page: Path, root: Path,
                   argv: list[str] | None) -> tuple[argparse.Namespace, provenance.Provenance]:
    """The parsed --runs-dir/--page/--reuse arguments (runs_dir created) and the measurement's stamp."""
    parser = argparse.ArgumentParser(prog=writer, description=description)
    parser.add_argument("--runs-dir", type=Path, default=runs_dir)
    parser.add_argument("--page", type=Path, default=page)
    parser.add_argument("--reuse", action="store_true", help="reuse finished identical runs instead of rerunning")
    args = parser.parse_args(argv)
    command = " ".join([writer, *(argv if argv is not None else sys.argv[1:])])
    args.runs_dir.mkdir(parents=True, exist_ok=True)
    return args, provenance.collect(root, command=command)


def fmt(value: object, scale: float = 1.0, digits: int = 3) -> str:
    """``value`` times ``scale`` to ``digits`` significant digits; n/a for a missing number."""
    if not isinstance(value, (int, float)) or value != value:
        return "n/a"
    return f"{value * scale:.{digits}g}"
