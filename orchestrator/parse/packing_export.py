"""A packing file from a run's grains (``ctt packing``): the grains at the end of generation or of
isotropic compression, with the walls that held them, for a spec that starts from them (bonded
samples above all: docs/method.md, bonded grains)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from orchestrator.core.errors import CttError
from orchestrator.engines import contract
from orchestrator.parse.dumps import read_dump
from orchestrator.parse.table import read_raw_table
from orchestrator.run.rundir import RunDir

#: stage -> the dump that holds the grains then
STAGE_DUMPS = {"generated": contract.GENERATED_DUMP, "isotropic": contract.ISOTROPIC_DUMP}


@dataclass(frozen=True)
class ExportedPacking:
    """The grains (x, y, z, diameter in m; the bottom platen at z = 0) and the walls that held
    them: the spec's sample.diameter and sample.height for a test that imports them."""

    grains: pd.DataFrame
    diameter: float
    height: float

    def csv(self) -> str:
        return self.grains.to_csv(index=False, float_format="%.17g")


def _walls(run: RunDir, stage: str) -> tuple[float, float, float]:
    """(z_bottom, z_top, wall radius) when the stage's dump was written: the shear stage's first
    row (written right after isotropic.dump, without a step between) or the stage's last row."""
    shear = run.path / contract.TABLE_SHEAR
    if stage == "isotropic" and shear.exists():
        rows = read_raw_table(shear)
        if len(rows):
            first = rows.iloc[0]
            return float(first["z_bottom"]), float(first["z_top"]), float(first["wall_radius"])
    if stage == "isotropic":
        rows = read_raw_table(run.path / contract.TABLE_ISOTROPIC)
        if len(rows):
            last = rows.iloc[-1]
            return float(last["z_bottom"]), float(last["z_top"]), float(last["wall_radius"])
        raise CttError(f"{run.path}: no isotropic rows to take the walls from")
    spec = run.spec()
    return 0.0, spec.sample.height, spec.sample.lateral_size / 2


def export_packing(run_dir: Path, stage: str = "isotropic") -> ExportedPacking:
    """The run's grains at the end of ``stage`` ('generated' or 'isotropic'); CttError for a run
    that has not got there, or a periodic cell (whose sides a cylinder's spec cannot take)."""
    run = RunDir(Path(run_dir))
    if stage not in STAGE_DUMPS:
        raise CttError(f"stage {stage!r}: allowed: {', '.join(STAGE_DUMPS)}")
    spec = run.spec()
    if spec.boundary.type != "lame_wall":
        raise CttError(f"{run.path}: boundary {spec.boundary.type!r}: ctt packing takes a run with the Lamé wall "
                       "(a membrane's or a periodic cell's sides are not a cylinder's spec)")
    dump = run.path / STAGE_DUMPS[stage]
    if not dump.exists():
        raise CttError(f"{dump}: missing: the run has not finished its {stage} stage")
    grains = read_dump(dump).sort_values("id")
    z_bottom, z_top, radius = _walls(run, stage)
    frame = pd.DataFrame({"x": grains["x"].to_numpy(), "y": grains["y"].to_numpy(),
                          "z": grains["z"].to_numpy() - z_bottom, "diameter": 2 * grains["radius"].to_numpy()})
    return ExportedPacking(frame, 2 * radius, z_top - z_bottom)
