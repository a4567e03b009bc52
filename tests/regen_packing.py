"""Re-record configs/packings/smoke_packing.csv and smoke_periodic_packing.csv: the grains of a
real LIGGGHTS run of configs/smoke.yaml and configs/smoke_periodic.yaml after generation (radius
growth and settling, before isotropic compression), as x, y, z, diameter (m); and
smoke_consolidated_packing.csv: those of configs/cross_engine.yaml (which starts from
smoke_packing.csv) at the end of its isotropic compression to sigma3, the consolidated packing
that configs/smoke_bonded.yaml bonds.

Both engines import these files in the cross-engine tests (tests/test_cross_engine.py,
tests/test_periodic_engines.py, tests/test_bonds_engines.py), so they start from identical grains.
Run on purpose only: python3 tests/regen_packing.py [spec ...] (smoke_consolidated_packing.csv
after smoke_packing.csv: it depends on it)
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.api import run_spec  # noqa: E402
from orchestrator.parse.dumps import read_dump  # noqa: E402
from orchestrator.parse.packing_export import export_packing  # noqa: E402

PACKINGS = ROOT / "configs" / "packings"
#: spec -> (packing file, number format, the dump it records): a periodic cell's centres keep
#: full precision, so that none rounds onto the cell's upper face (the file check wants them inside
#: [0, side))
RECORDED = {"smoke.yaml": ("smoke_packing.csv", "%.9g", "generated.dump"),
            "smoke_periodic.yaml": ("smoke_periodic_packing.csv", "%.17g", "generated.dump"),
            "cross_engine.yaml": ("smoke_consolidated_packing.csv", "%.17g", "isotropic.dump"),
            "seed003_unbonded_smoke.yaml": ("seed003_smoke_consolidated_packing.csv", "%.17g", "isotropic.dump")}


def record(spec: str, out: Path, float_format: str, dump: str) -> None:
    with tempfile.TemporaryDirectory() as runs:
        run = run_spec(ROOT / "configs" / spec, Path(runs), quiet=True, force=True)
        if dump == "isotropic.dump":
            # the grains as their walls held them at sigma3 (ctt packing): a spec that imports them
            # sets sample.diameter and height to those walls, so that nothing is released
            packing = export_packing(run.path, "isotropic")
            packing.grains.to_csv(out, index=False, float_format=float_format)
            print(f"{out.name}: walls at sigma3: diameter {packing.diameter:.9g} m, height {packing.height:.9g} m")
            print(f"wrote {out} ({len(packing.grains)} grains)")
            return
        grains = read_dump(run.path / dump)
    grains = grains.sort_values("id")
    frame = grains[["x", "y", "z"]].copy()
    frame["diameter"] = 2 * grains["radius"]
    frame.to_csv(out, index=False, float_format=float_format)
    print(f"wrote {out} ({len(frame)} grains)")


def main() -> None:
    wanted = sys.argv[1:] or list(RECORDED)
    for spec in wanted:
        name, float_format, dump = RECORDED[spec]
        record(spec, PACKINGS / name, float_format, dump)


if __name__ == "__main__":
    main()
