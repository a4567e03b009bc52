"""Membrane runs: the sample volume from the closed, triangulated membrane and the membrane's own
measures (issue: flexible membrane, seed 000 §3).

With ``boundary: membrane`` the solver dumps the membrane sphere centres at every table row
(``membrane.dump``) and writes ``table_membrane.txt`` (step, the axial force the membrane
carries between the platens, the intact bonds; with an engine that measures them in-process, the
grains' forces on the membrane too: ``Engine.membrane_forces_in_table``, the contract's
MEMBRANE_MEASURED_COLUMNS; otherwise ctt measures them from ``contact_forces.dump``). ctt then
measures, per row:

- V: the volume enclosed by the membrane's inner surface (centres offset inward by d_m/2) and the
  two platens (:func:`orchestrator.plan.membrane_lattice.enclosed_volume`), so that εv is real under bulging;
- R: the equal-volume radius sqrt(V / (π h)), written as ``wall_radius``, so the canonical
  definitions (σa over π R², σr over 2π R h, εv from π R² h) hold unchanged with the membrane;
- the membrane's share of the axial load (seed 000 Fig. 6): its axial force over the deviator
  force q π R²; the broken bonds; the radius profile along the height at chosen strains.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from orchestrator.control.membrane import inner_points, nodal_pressure_forces, radial_components, radial_pressure_load
from orchestrator.core.errors import ParseError
from orchestrator.engines import Engine, contract
from orchestrator.plan.membrane_lattice import enclosed_volume, radius_profile
from orchestrator.plan.membrane import MEMBRANE_JSON
from orchestrator.parse.dumps import read_dump
from orchestrator.parse.outputs import EngineLike, iter_engine_snapshots, resolve


def has_membrane(run_dir: Path) -> bool:
    return (Path(run_dir) / contract.MEMBRANE_DUMP).exists()


def membrane_record(run_dir: Path) -> dict:
    """The run's membrane.json (orchestrator.plan.membrane)."""
    return json.loads((Path(run_dir) / MEMBRANE_JSON).read_text())


def _lattice(run_dir: Path) -> tuple[np.ndarray, float, int]:
    m = membrane_record(run_dir)
    return np.asarray(m["triangles"], dtype=int), float(m["diameter"]), int(m["n_around"])


def _stamp(path: Path) -> tuple[str, int, int]:
    """A cache key for a file's current content: path, modification time, size."""
    stat = path.stat()
    return str(path), stat.st_mtime_ns, stat.st_size


def membrane_positions(run_dir: Path) -> dict[int, np.ndarray]:
    """{step: (N, 3) centres} from membrane.dump (ids 1..N in lattice order). Parsing a run reads
    it for the volume, the measured forces and the profiles: it is parsed once per file content
    (the arrays are shared: do not modify them)."""
    return _positions(*_stamp(Path(run_dir) / contract.MEMBRANE_DUMP))


@lru_cache(maxsize=4)
def _positions(path: str, mtime_ns: int, size: int) -> dict[int, np.ndarray]:
    frame = read_dump(path)
    out = {}
    for step, group in frame.groupby("step"):
        # a step can be dumped twice (the reference row's write_dump, a bond-break run 0): keep the last
        group = group.drop_duplicates("id", keep="last").sort_values("id")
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


def membrane_table(run_dir: Path, table: pd.DataFrame, engine: EngineLike = None) -> pd.DataFrame:
    """Per shear row: the membrane's axial force and its share of the deviator force, the radial
    force of the grains on it, intact and broken bonds (``engine``: as for membrane_forces)."""
    record = membrane_record(run_dir)
    n_bonds = len(record["bonds"])
    own = membrane_forces(run_dir, engine)
    shear = table[table["stage"] == "shear"][["step", "eps_a", "q", "wall_radius"]]
    merged = shear.merge(own, on="step", how="inner")
    deviator_force = merged["q"] * math.pi * merged["wall_radius"] ** 2
    merged["axial_share"] = merged["axial_force"] / deviator_force.where(deviator_force.abs() > 0)
    merged["broken_bonds"] = n_bonds - merged["intact_bonds"]
    merged["invaded_spheres"] = invaded_spheres(run_dir, merged, np.asarray(record["end"]) == 0)
    # the end rows' radial reaction: what the rows held at the platens take of the grains' push
    merged["radial_force_end_rows"] = merged["radial_force"] - merged["radial_force_free"]
    columns = ["step", "eps_a", "axial_force", "axial_share", "grain_force_top_row", "grain_force_bottom_row",
               "radial_force", "radial_force_free", "radial_force_end_rows", "transmitted_pressure", "intact_bonds",
               "broken_bonds", "invaded_spheres"]
    extra = [c for c in ("pressure_error", "pressure_error_rms") if c in merged.columns]
    return merged[columns + extra]


def invaded_spheres(run_dir: Path, rows: pd.DataFrame, free: np.ndarray) -> np.ndarray:
    """Per row (``step``, ``wall_radius``): the free membrane spheres whose centres lie more than one
    mean grain diameter inside the sample's equal-volume radius. Pressed into the boundary grains, a
    membrane dimples by up to about half a grain; deeper, the lattice has opened and spheres are
    sinking into the sample's pores (the bonds are too soft for the cell pressure; the membrane no
    longer confines). ``free``: the mask of the spheres not in the end rows. NaN where the
    membrane was not dumped."""
    d_grain = float(json.loads((Path(run_dir) / contract.PLAN_JSON).read_text())["d_mean"])
    positions = membrane_positions(run_dir)
    out = np.full(len(rows), np.nan)
    for k, (step, radius) in enumerate(zip(rows["step"].to_numpy(), rows["wall_radius"].to_numpy())):
        pos = positions.get(int(step))
        if pos is not None:
            out[k] = float(np.count_nonzero(np.hypot(pos[free, 0], pos[free, 1]) < radius - d_grain))
    return out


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


def membrane_forces(run_dir: Path, engine: EngineLike = None) -> pd.DataFrame:
    """Per shear row, one convention for every engine: ``axial_force``, the axial force the
    membrane itself carries between the platens (its bonds' pull on the end rows, N, compression
    positive); ``grain_force_top_row`` / ``grain_force_bottom_row``, the grains' axial load on the
    end rows, which belongs to the sample's axial stress; ``radial_force``,
    ``transmitted_pressure``, ``intact_bonds`` (and, where ctt measures them, the
    pressure-approximation errors).

    ``engine`` (adapter or name; None: the run directory's) says who splits the end rows' forces:
    an engine with ``membrane_forces_in_table`` (YADE) does it in-process; otherwise (LIGGGHTS) the
    table has the end rows' total axial force, and the grains' part comes from the contact dump
    and is taken off here."""
    engine = resolve(run_dir, engine)
    own = read_membrane_table(run_dir, engine)
    if engine.membrane_forces_in_table:
        return own
    own = own.merge(measured_membrane_forces(run_dir, engine), on="step", how="inner")
    own["axial_force"] -= 0.5 * (own["grain_force_top_row"] + own["grain_force_bottom_row"])
    return own


def read_membrane_table(run_dir: Path, engine: EngineLike = None) -> pd.DataFrame:
    """table_membrane.txt as written, one row per step (contract.MEMBRANE_MEASURED_COLUMNS from an
    engine with ``membrane_forces_in_table``, else contract.MEMBRANE_TABLE_COLUMNS, with the end
    rows' total axial force): read it through membrane_forces. ParseError if a column is missing."""
    from orchestrator.parse.table import check_steps_increase

    engine = resolve(run_dir, engine)
    path = Path(run_dir) / contract.TABLE_MEMBRANE
    own = pd.read_csv(path, sep=r"\s+", comment="#")
    expected = contract.MEMBRANE_MEASURED_COLUMNS if engine.membrane_forces_in_table else contract.MEMBRANE_TABLE_COLUMNS
    missing = [c for c in expected if c not in own.columns]
    if missing:
        raise ParseError(f"{path}: lacks the output contract's columns {missing} ({engine.name} writes "
                         f"{' '.join(expected)}; it has {' '.join(map(str, own.columns))})")
    check_steps_increase(own["step"].to_numpy(), path)
    return own.drop_duplicates("step", keep="last").reset_index(drop=True)


def measured_membrane_forces(run_dir: Path, engine: EngineLike = None) -> pd.DataFrame:
    """Per dumped step of a membrane run whose engine leaves these to ctt (LIGGGHTS; an engine with
    ``membrane_forces_in_table`` measures them in-process), from contact_forces.dump
    (contract.MEMBRANE_FORCE_COLUMNS):

    - ``radial_force``: the grains' outward radial force on all membrane spheres (N), from the
      grain-membrane contacts of contact_forces.dump; ``radial_force_free``: on the free rows only;
    - ``grain_force_top_row`` / ``grain_force_bottom_row``: the grains' axial force on the end rows
      (N, pushing the top row up / the bottom row down): load the sample puts on the platens
      through the rows fixed to them, not load the membrane carries;
    - ``transmitted_pressure``: sigma3 times the grains' radial force on the free rows over the
      cell-pressure load applied to those rows (Pa), as YADE reports it;
    - ``pressure_error``: the applied (atom-style) load on the free rows over the exact seed 000
      Eq. 1 load (triangles of the inner surface, a third to each vertex), minus 1;
    - ``pressure_error_rms``: RMS over free spheres of |F_applied - F_exact| / mean |F_exact|.

    Parsing a run needs these twice (σr of the table, membrane.csv): they are computed once per
    content of the files they come from."""
    run_dir = Path(run_dir)
    files = [run_dir / name for name in (MEMBRANE_JSON, contract.PLAN_JSON, contract.TABLE_SHEAR,
                                         contract.CONTACT_FORCES_DUMP, contract.MEMBRANE_DUMP)]
    return _measured_forces(str(run_dir), resolve(run_dir, engine), tuple(_stamp(f) for f in files)).copy()


@lru_cache(maxsize=4)
def _measured_forces(run_dir_text: str, engine: Engine, stamps: tuple) -> pd.DataFrame:
    from orchestrator.parse.table import read_raw_table

    run_dir = Path(run_dir_text)
    record = membrane_record(run_dir)
    raw = read_raw_table(run_dir / contract.TABLE_SHEAR)
    plan = json.loads((run_dir / contract.PLAN_JSON).read_text())
    n_grains, sigma3 = int(plan["n_particles"]), float(plan["sigma3"])
    d, n_around, n_rows = float(record["diameter"]), int(record["n_around"]), int(record["n_rows"])
    triangles = np.asarray(record["triangles"], dtype=int)
    free = np.asarray(record["end"]) == 0
    # one frame per step (a step dumped twice, by the reference row's write_dump and the periodic
    # dump, would count its contacts twice): the last frame of each step
    frames = dict(iter_engine_snapshots(run_dir / contract.CONTACT_FORCES_DUMP, engine,
                                        contract.MEMBRANE_FORCE_COLUMNS))
    contacts = pd.concat([f.assign(step=s) for s, f in frames.items()], ignore_index=True)
    ids1, ids2 = contacts["id1"].to_numpy(), contacts["id2"].to_numpy()
    first_is_membrane = (ids1 > n_grains) & (ids2 <= n_grains)
    second_is_membrane = (ids2 > n_grains) & (ids1 <= n_grains)
    keep = first_is_membrane | second_is_membrane
    c = contacts[keep]
    m1 = first_is_membrane[keep]
    force_on_membrane = np.where(m1[:, None], 1.0, -1.0) * c[contract.FORCE_COLUMNS].to_numpy()
    xy = np.where(m1[:, None], c[["x1", "y1"]].to_numpy(), c[["x2", "y2"]].to_numpy())
    node = np.where(m1, c["id1"].to_numpy(), c["id2"].to_numpy()).astype(int) - n_grains - 1
    radial = (force_on_membrane[:, 0] * xy[:, 0] + force_on_membrane[:, 1] * xy[:, 1]) / np.hypot(xy[:, 0], xy[:, 1])
    ends = np.asarray(record["end"])[node]
    per_step = pd.DataFrame({"step": c["step"].to_numpy(), "radial": radial, "free": free[node],
                             "top": np.where(ends > 0, force_on_membrane[:, 2], 0.0),
                             "bottom": np.where(ends < 0, -force_on_membrane[:, 2], 0.0)})
    total = per_step.groupby("step")["radial"].sum()
    on_free = per_step[per_step["free"]].groupby("step")["radial"].sum()
    end_rows = per_step.groupby("step")[["top", "bottom"]].sum()
    positions = membrane_positions(run_dir)
    heights = raw.drop_duplicates("step").set_index("step")
    rows = []
    for step, pos in positions.items():
        if step not in heights.index or step not in total.index:
            continue
        h = float(heights.at[step, "z_top"] - heights.at[step, "z_bottom"])
        rho = np.hypot(pos[:, 0], pos[:, 1])
        applied = radial_pressure_load(rho - 0.5 * d, n_around, (h - d) / (n_rows - 1), sigma3)
        exact_vec = nodal_pressure_forces(inner_points(pos, 0.5 * d), triangles, sigma3)
        applied_vec = np.zeros_like(exact_vec)
        applied_vec[:, :2] = -applied[:, None] * pos[:, :2] / rho[:, None]
        exact_radial = radial_components(exact_vec, pos)
        load_free = float(applied[free].sum())
        error = np.linalg.norm((applied_vec - exact_vec)[free], axis=1)
        rows.append({
            "step": step, "radial_force": float(total[step]), "radial_force_free": float(on_free.get(step, 0.0)),
            "grain_force_top_row": float(end_rows.at[step, "top"]),
            "grain_force_bottom_row": float(end_rows.at[step, "bottom"]),
            "transmitted_pressure": sigma3 * float(on_free.get(step, 0.0)) / load_free,
            "pressure_error": load_free / float(exact_radial[free].sum()) - 1.0,
            "pressure_error_rms": float(np.sqrt(np.mean(error**2)) / np.mean(np.linalg.norm(exact_vec[free], axis=1))),
        })
    return pd.DataFrame(rows)


def membrane_summary(own: pd.DataFrame, summary: dict) -> dict:
    """The membrane's figures for summary.json: bonds broken by the end, the membrane's share of the
    axial load at the peak deviator (seed 000 Fig. 6), the mean pressure it transmits to the grains."""
    if own.empty:
        return {}
    peak_strain = summary.get("eps_a_at_peak", float("nan"))
    at_peak = own.iloc[int(np.argmin(np.abs(own["eps_a"].to_numpy() - peak_strain)))]
    out = {
        "membrane_broken_bonds": int(own["broken_bonds"].iloc[-1]),
        "membrane_axial_share_at_peak": float(at_peak["axial_share"]),
        "membrane_transmitted_pressure_mean": float(own["transmitted_pressure"].mean()),
        "membrane_invaded_spheres_max": int(np.nan_to_num(own["invaded_spheres"].max())),
    }
    if "pressure_error" in own.columns:
        out["membrane_pressure_error_max"] = float(own["pressure_error"].abs().max())
        out["membrane_pressure_error_rms_mean"] = float(own["pressure_error_rms"].mean())
    return out
