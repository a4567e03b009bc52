"""Re-record configs/packings/smoke_packing.csv: the grains of a real LIGGGHTS smoke run after
generation (radius growth and settling, before isotropic compression), as x, y, z, diameter (m).

Both engines import this file in the cross-engine test (tests/test_cross_engine.py), so they start
from identical grains. Run on purpose only: python3 tests/regen_packing.py
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import run_spec  # noqa: E402
from orchestrator.parse.dumps import read_dump  # noqa: E402

OUT = ROOT / "configs" / "packings" / "smoke_packing.csv"


def main() -> None:
    with tempfile.TemporaryDirectory() as runs:
        run = run_spec(ROOT / "configs" / "smoke.yaml", Path(runs), quiet=True, force=True)
        grains = read_dump(run.path / "generated.dump")
    grains = grains.sort_values("id")
    frame = grains[["x", "y", "z"]].copy()
    frame["diameter"] = 2 * grains["radius"]
    frame.to_csv(OUT, index=False, float_format="%.9g")
    print(f"wrote {OUT} ({len(frame)} grains)")


if __name__ == "__main__":
    main()
