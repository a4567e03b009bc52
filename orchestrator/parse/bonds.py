"""The bonds between grains of a bonded run (spec ``contact.bond``): table_bonds.txt, which both
engines write (contract.BOND_TABLE_COLUMNS), as bonds.csv beside results.csv, and its figures
for summary.json."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from orchestrator.core.errors import ParseError
from orchestrator.engines import contract
from orchestrator.plan.bonds import BONDS_JSON


def has_bonds(run_dir: Path) -> bool:
    return (Path(run_dir) / BONDS_JSON).exists()


def installed_bonds(run_dir: Path) -> int:
    """The number of bonds installed (bonds.json, written by ctt)."""
    return int(json.loads((Path(run_dir) / BONDS_JSON).read_text())["count"])


def read_bond_table(run_dir: Path) -> pd.DataFrame:
    """table_bonds.txt as written, one row per step (the last where a step repeats)."""
    from orchestrator.parse.table import check_steps_increase

    path = Path(run_dir) / contract.TABLE_BONDS
    if not path.exists():
        raise ParseError(f"{path}: missing: the solver wrote no bond table (did it reach the isotropic stage?)")
    table = pd.read_csv(path, sep=r"\s+", comment="#")
    missing = [c for c in contract.BOND_TABLE_COLUMNS if c not in table.columns]
    if missing:
        raise ParseError(f"{path}: lacks the output contract's columns {missing}")
    check_steps_increase(table["step"].to_numpy(), path)
    return table.drop_duplicates("step", keep="last").reset_index(drop=True)


def bond_table(run_dir: Path, table: pd.DataFrame) -> pd.DataFrame:
    """bonds.csv: per row of results.csv (by step), its stage and εa, and the bonds intact and
    broken (in tension, in shear) by then; counts carried forward from the last bond row."""
    bonds = read_bond_table(run_dir).sort_values("step")
    rows = table[["step", "stage", "eps_a"]].sort_values("step")
    merged = pd.merge_asof(rows, bonds, on="step", direction="backward")
    installed = installed_bonds(run_dir)
    merged = merged.fillna({"intact": installed, "broken_tension": 0, "broken_shear": 0})
    for column in ("intact", "broken_tension", "broken_shear"):
        merged[column] = merged[column].astype(int)
    return merged.reset_index(drop=True)


def bond_summary(bonds: pd.DataFrame, installed: int) -> dict[str, Any]:
    """summary.json's bond figures: installed, broken before shear (installation and isotropic
    compression), and intact and broken at the end of the test."""
    shear = bonds[bonds["stage"] == "shear"]
    before = shear.iloc[0] if not shear.empty else bonds.iloc[-1]
    end = bonds.iloc[-1]
    return {"bonds_installed": installed,
            "bonds_broken_before_shear": int(before["broken_tension"] + before["broken_shear"]),
            "bonds_intact": int(end["intact"]), "bonds_broken_tension": int(end["broken_tension"]),
            "bonds_broken_shear": int(end["broken_shear"])}
