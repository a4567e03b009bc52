"""Membrane runs: the sample volume from the closed, triangulated membrane and the membrane's own
measures (issue: flexible membrane, seed 000 §3).

With ``boundary: membrane`` the solver dumps the membrane sphere centres at every table row
(``membrane.dump``) and writes ``table_membrane.txt`` (step, the axial force the membrane
carries between the platens, the radial force of the grains on it, the intact bonds). ctt then
measures, per row:

- V: the volume enclosed by the membrane's inner surface (centres offset inward by d_m/2) and the
  two platens (:func:`orchestrator.membrane.enclosed_volume`), so that εv is real under bulging;
- R: the equal-volume radius sqrt(V / (π h)), written as ``wall_radius``, so the canonical
  definitions (σa over π R², σr over 2π R h, εv from π R² h) hold unchanged with the membrane;
- the membrane's share of the axial load (seed 000 Fig. 6): its axial force over the deviator
  force q π R²; the broken bonds; the radius profile along the height at chosen strains.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..membrane import enclosed_volume, radius_profile
from .dumps import read_dump

MEMBRANE_DUMP = "membrane.dump"
MEMBRANE_TABLE = "table_membrane.txt"


def has_membrane(run_dir: Path) -> bool:
    return (Path(run_dir) / MEMBRANE_DUMP).exists()


def _lattice(run_dir: Path) -> tuple[np.ndarray, float, int]:
    params = json.loads((Path(run_dir) / "params.json").read_text())
    m = params["membrane"]
    return np.asarray(m["triangles"], dtype=int), float(m["diameter"]), int(m["n_around"])


def membrane_positions(run_dir: Path) -> dict[int, np.ndarray]:
    """{step: (N, 3) centres} from membrane.dump (ids 1..N in lattice order)."""
    frame = read_dump(Path(run_dir) / MEMBRANE_DUMP)
    out = {}
    for step, group in frame.groupby("step"):
        group = group.sort_values("id")
        out[int(step)] = group[["x", "y", "z"]].to_numpy()
    return out


def equal_volume_radii(run_dir: Path, raw: pd.DataFrame) -> np.ndarray:
    """R = sqrt(V/(π h)) per raw table row, V from the membrane at that step (NaN if not dumped)."""
    triangles, d, _ = _lattice(run_dir)
    positions = membrane_positions(run_dir)
    radii = np.full(len(raw), np.nan)
    for k, row in enumerate(raw.itertuples(index=False)):
        pos = positions.get(int(row.step))
        if pos is None:
            continue
        h = row.z_top - row.z_bottom
        volume = enclosed_volume(pos, triangles, row.z_bottom, row.z_top, 0.5 * d)
        radii[k] = math.sqrt(volume / (math.pi * h))
    return radii


def membrane_table(run_dir: Path, table: pd.DataFrame) -> pd.DataFrame:
    """Per shear row: the membrane's axial force and its share of the deviator force, the radial
    force of the grains on it, intact and broken bonds."""
    params = json.loads((Path(run_dir) / "params.json").read_text())
    n_bonds = len(params["membrane"]["bonds"])
    own = pd.read_csv(Path(run_dir) / MEMBRANE_TABLE, sep=r"\s+")
    shear = table[table["stage"] == "shear"][["step", "eps_a", "q", "wall_radius"]]
    merged = shear.merge(own, on="step", how="inner")
    deviator_force = merged["q"] * math.pi * merged["wall_radius"] ** 2
    merged["axial_share"] = merged["axial_force"] / deviator_force.where(deviator_force.abs() > 0)
    merged["broken_bonds"] = n_bonds - merged["intact_bonds"]
    return merged[["step", "eps_a", "axial_force", "axial_share", "radial_force", "transmitted_pressure",
                   "intact_bonds", "broken_bonds"]]


def membrane_profiles(run_dir: Path, table: pd.DataFrame, strains: tuple[float, ...] = (0.0, 0.05, 0.10, 0.15)
                      ) -> pd.DataFrame:
    """The membrane's inner radius along the height at the rows nearest the given axial strains."""
    _, d, n_around = _lattice(run_dir)
    positions = membrane_positions(run_dir)
    shear = table[table["stage"] == "shear"]
    shear = shear[shear["step"].isin(positions)]
    rows = []
    for target in strains:
        if shear.empty or target > shear["eps_a"].max() + 1e-9:
            continue
        hit = shear.iloc[int(np.argmin(np.abs(shear["eps_a"].to_numpy() - target)))]
        pos = positions[int(hit["step"])]
        row_index = np.arange(len(pos)) // n_around
        z, r = radius_profile(pos, row_index)
        rows += [{"eps_a": float(hit["eps_a"]), "step": int(hit["step"]), "z": float(zi), "radius": float(ri - d / 2)}
                 for zi, ri in zip(z, r)]
    return pd.DataFrame(rows)
