"""Re-record configs/packings/smoke_packing.csv and smoke_periodic_packing.csv: the grains of a
real LIGGGHTS run of configs/smoke.yaml and configs/smoke_periodic.yaml after generation (radius
growth and settling, before isotropic compression), as x, y, z, diameter (m).

Both engines import these files in the cross-engine tests (tests/test_cross_engine.py,
tests/test_periodic_engines.py), so they start from identical grains. Run on purpose only:
python3 tests/regen_packing.py
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import run_spec  # noqa: E402
from orchestrator.parse.dumps import read_dump  # noqa: E402

PACKINGS = ROOT / "configs" / "packings"
#: spec -> (packing file, number format): a periodic cell's centres keep full precision, so that
#: none rounds onto the cell's upper face (the file check wants them inside [0, side))
RECORDED = {"smoke.yaml": ("smoke_packing.csv", "%.9g"),
            "smoke_periodic.yaml": ("smoke_periodic_packing.csv", "%.17g")}


def record(spec: str, out: Path, float_format: str) -> None:
    with tempfile.TemporaryDirectory() as runs:
        run = run_spec(ROOT / "configs" / spec, Path(runs), quiet=True, force=True)
        grains = read_dump(run.path / "generated.dump")
    grains = grains.sort_values("id")
    frame = grains[["x", "y", "z"]].copy()
    frame["diameter"] = 2 * grains["radius"]
    frame.to_csv(out, index=False, float_format=float_format)
    print(f"wrote {out} ({len(frame)} grains)")


def main() -> None:
    wanted = sys.argv[1:] or list(RECORDED)
    for spec in wanted:
        name, float_format = RECORDED[spec]
        record(spec, PACKINGS / name, float_format)


if __name__ == "__main__":
    main()
