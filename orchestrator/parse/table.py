"""Any engine's outputs -> the canonical test table (same columns and definitions for every engine).

Every engine writes the files, raw tables and dumps of the output contract
(:mod:`orchestrator.engines.contract`), so this one parser reads them all; the engine's adapter
maps the dump columns it cannot name itself (:mod:`orchestrator.parse.outputs`).

Canonical columns (SI, compression positive; contract.CANONICAL_COLUMNS):
step, time, eps_a, eps_r, eps_v, sigma_a, sigma_r, q, p, stress_ratio, porosity, void_ratio,
coordination, inertia_number, unbalanced, wall_radius, height, stage.

- σa: mean of the top and bottom platen forces over the current cross-section π R².
- σr: the lateral wall's total radial force over its current area 2π R h.
- εa = (h0 - h)/h0, εr = (R0 - R)/R0, εv = (V0 - V)/V0, V = π R² h; h0, R0, V0 at the start
  of shear (end of isotropic consolidation).
- q = σa - σr, p = (σa + 2σr)/3, stress_ratio = σ1/σ3 = σa/σr.
- unbalanced: seed 002 Eq. 7, sqrt(Σ|F_i|²/N_p) / sqrt(Σ|f_c|²/N_c), from the per-particle
  force sum and the contact-force dump of the same step (NaN where no dump exists).
- inertia_number: seed 000 Eq. 2, |dεa/dt| sqrt(m / (σ3 d)).
- coordination: 2 N_c / N_p (grain-grain contacts).

A periodic cell (plan ``boundary`` 'periodic') writes its sides and its Love–Weber stress tensor
(contract.PERIODIC_RAW_COLUMNS); it is read as the cylinder of the same volume and height:
h = lz, R = sqrt(lx ly / π) (the ``wall_radius`` column: the cell's equivalent radius, so that
V = π R² h = lx ly lz exactly), σa = σzz, σr = (σxx + σyy) / 2; εr = (R0 − R)/R0 is then the
mean lateral strain of the cell, and εv is exact.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from orchestrator.core.errors import ParseError
from orchestrator.engines import contract
from orchestrator.parse.dumps import DumpParseError, TruncatedDumpWarning
from orchestrator.parse.outputs import EngineLike, read_engine_dump, resolve

CANONICAL_COLUMNS = contract.CANONICAL_COLUMNS
RAW_COLUMNS = contract.RAW_COLUMNS
_SHEAR_START = re.compile(rf"^{contract.STAGE} shear h0 (\S+) R0 (\S+)", re.MULTILINE)


def read_raw_table(path: Path, columns: list[str] = RAW_COLUMNS) -> pd.DataFrame:
    """A raw table (``columns``: contract.RAW_COLUMNS, or PERIODIC_RAW_COLUMNS of a periodic cell):
    a header line, then numbers; the last line may be cut."""
    if not path.exists():
        raise ParseError(f"{path}: table missing")
    lines = path.read_text().splitlines()
    rows = []
    for line in lines[1:]:
        if line.startswith("#"):
            continue
        parts = line.split()
        if len(parts) != len(columns):
            warnings.warn(f"{path}: dropping incomplete line {line[:60]!r}", TruncatedDumpWarning, stacklevel=2)
            continue
        try:
            rows.append([float(v) for v in parts])
        except ValueError:
            raise ParseError(f"{path}: not a number in line {line[:60]!r}") from None
    frame = pd.DataFrame(rows, columns=columns)
    check_steps_increase(frame["step"].to_numpy(), path)
    # the row at the start of a stage may be written twice (reference row + periodic output)
    return frame.drop_duplicates("step", keep="first").reset_index(drop=True)


def check_steps_increase(steps: np.ndarray, path: Path) -> None:
    """ParseError unless the steps never decrease (a repeated step is allowed: a stage's first row
    may be written twice). Decreasing steps mean two solvers wrote the file, or it is corrupt."""
    if len(steps) < 2:
        return
    back = np.nonzero(np.diff(steps) < 0)[0]
    if len(back):
        i = int(back[0])
        raise ParseError(f"{path}: step {steps[i + 1]:.0f} follows step {steps[i]:.0f} (data row {i + 2}): the "
                         "steps go back, so two solvers wrote this table at once or it is corrupt")


def periodic_as_raw(cell: pd.DataFrame) -> pd.DataFrame:
    """A periodic cell's raw table (contract.PERIODIC_RAW_COLUMNS) as the raw columns of the
    cylinder of the same volume and height (the module docstring says how)."""
    radius = np.sqrt(cell["lx"] * cell["ly"] / math.pi)
    section = math.pi * radius**2
    return pd.DataFrame({
        "step": cell["step"], "z_top": cell["lz"], "z_bottom": 0.0, "wall_radius": radius,
        "force_top": cell["szz"] * section, "force_bottom": cell["szz"] * section,
        "force_radial": 0.5 * (cell["sxx"] + cell["syy"]) * 2 * math.pi * radius * cell["lz"],
        "contact_ends": cell["contact_ends"], "force_sq_sum": cell["force_sq_sum"],
        "kinetic_energy": cell["kinetic_energy"],
    })[RAW_COLUMNS]


def read_stage_table(path: Path, periodic: bool) -> pd.DataFrame:
    """One stage's raw table in contract.RAW_COLUMNS (a periodic cell's converted)."""
    if periodic:
        return periodic_as_raw(read_raw_table(path, contract.PERIODIC_RAW_COLUMNS))
    return read_raw_table(path)


def shear_reference(run_dir: Path) -> tuple[float, float]:
    """(h0, R0) the solver printed on its stdout at the start of shear (``CTT_STAGE shear h0 R0``)."""
    path = Path(run_dir) / contract.STDOUT
    if path.exists():
        match = _SHEAR_START.search(path.read_text(errors="replace"))
        if match:
            return float(match.group(1)), float(match.group(2))
    raise ParseError(f"{run_dir}: no 'CTT_STAGE shear' line: the run did not reach the shear stage")


def unbalanced_ratio(raw: pd.DataFrame, forces: pd.DataFrame | None, n_particles: int) -> np.ndarray:
    """Seed 002 Eq. 7 per table row (NaN where the step has no contact-force snapshot)."""
    out = np.full(len(raw), np.nan)
    if forces is None or forces.empty:
        return out
    fsq = (forces["fx"] ** 2 + forces["fy"] ** 2 + forces["fz"] ** 2).groupby(forces["step"]).mean()
    steps = raw["step"].astype(np.int64).to_numpy()
    mean_sq = fsq.reindex(steps).to_numpy()
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.sqrt(raw["force_sq_sum"].to_numpy() / n_particles) / np.sqrt(mean_sq)
    return out


def canonical_table(raw: pd.DataFrame, stage: str, *, h0: float, r0: float, dt: float, solid_volume: float,
                    n_particles: int, sigma3: float, d_mean: float, m_mean: float,
                    forces: pd.DataFrame | None = None) -> pd.DataFrame:
    """The canonical columns from one stage's raw table."""
    h = raw["z_top"] - raw["z_bottom"]
    radius = raw["wall_radius"]
    area = math.pi * radius**2
    volume = area * h
    v0 = math.pi * r0**2 * h0
    sigma_a = 0.5 * (raw["force_top"] + raw["force_bottom"]) / area
    sigma_r = raw["force_radial"] / (2 * math.pi * radius * h)
    time = raw["step"] * dt
    eps_a = (h0 - h) / h0
    porosity = 1 - solid_volume / volume
    rate = np.abs(np.gradient(eps_a.to_numpy(), time.to_numpy())) if len(raw) > 1 else np.full(len(raw), np.nan)
    table = pd.DataFrame({
        "step": raw["step"].astype(np.int64), "time": time, "eps_a": eps_a, "eps_r": (r0 - radius) / r0,
        "eps_v": (v0 - volume) / v0, "sigma_a": sigma_a, "sigma_r": sigma_r, "q": sigma_a - sigma_r,
        "p": (sigma_a + 2 * sigma_r) / 3, "stress_ratio": sigma_a / sigma_r, "porosity": porosity,
        "void_ratio": porosity / (1 - porosity), "coordination": raw["contact_ends"] / n_particles,
        "inertia_number": rate * math.sqrt(m_mean / (sigma3 * d_mean)),
        "unbalanced": unbalanced_ratio(raw, forces, n_particles), "wall_radius": radius, "height": h,
        "stage": stage,
    })
    return table[CANONICAL_COLUMNS]


def read_contact_forces(run_dir: Path, n_particles: int | None = None, engine: EngineLike = None
                        ) -> pd.DataFrame | None:
    """The per-row contact-force dump (step, fx, fy, fz per contact), or None. Where the dump also
    has the pair ids (contract.MEMBRANE_FORCE_COLUMNS), only grain-grain contacts (ids <=
    n_particles) are kept."""
    path = Path(run_dir) / contract.CONTACT_FORCES_DUMP
    if not path.exists() or path.stat().st_size == 0:
        return None
    try:
        frame = read_engine_dump(path, resolve(run_dir, engine), contract.FORCE_COLUMNS)
    except DumpParseError:
        return None
    if not set(contract.FORCE_COLUMNS) <= set(frame.columns):
        return None
    if n_particles is not None and {"id1", "id2"} <= set(frame.columns):
        frame = frame[(frame["id1"] <= n_particles) & (frame["id2"] <= n_particles)]
    return frame[["step", *contract.FORCE_COLUMNS]].reset_index(drop=True)


PLAN_KEYS = ("sizes", "timestep", "n_particles", "sigma3", "d_mean", "m_mean")


def read_plan(run_dir: Path) -> dict:
    """plan.json of a run directory, checked for the keys the parser needs (ParseError otherwise)."""
    path = Path(run_dir) / contract.PLAN_JSON
    try:
        plan = json.loads(path.read_text())
    except FileNotFoundError:
        raise ParseError(f"{path}: missing: not a ctt run directory?") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ParseError(f"{path}: unreadable ({type(exc).__name__}): the run directory is damaged") from None
    missing = [key for key in PLAN_KEYS if not isinstance(plan, dict) or key not in plan]
    if missing:
        raise ParseError(f"{path}: lacks {', '.join(missing)}: the run directory is damaged")
    return plan


def parse_run(run_dir: Path, engine: EngineLike = None) -> pd.DataFrame:
    """The canonical table of a run directory of any engine (isotropic rows, then shear rows).
    ``engine``: the adapter or name of the engine that wrote it (None: read from the directory)."""
    from orchestrator.control.membrane import free_height
    from orchestrator.parse.membrane import equal_volume_radii, has_membrane, membrane_forces, membrane_record

    run_dir = Path(run_dir)
    plan = read_plan(run_dir)
    engine = resolve(run_dir, engine)
    h0, r0 = shear_reference(run_dir)
    periodic = plan.get("boundary") == "periodic"
    shear = read_stage_table(run_dir / contract.TABLE_SHEAR, periodic)
    if has_membrane(run_dir) and len(shear):
        # the sample volume comes from the triangulated membrane: its equal-volume radius
        shear["wall_radius"] = equal_volume_radii(run_dir, shear)
        r0 = float(shear["wall_radius"].iloc[0])
        # σr: the grains' radial force on the free rows, the part of the membrane that stands for
        # the cell, over their share of the height (control.membrane.free_height), written as the
        # force over the whole height that gives the same σr = F / (2π R h); the end rows' radial
        # reaction, held by the platens, is membrane.csv's radial_force_end_rows. σa also counts
        # the grains' load on the end rows (the membrane's own axial load is reported apart).
        record = membrane_record(run_dir)
        forces = membrane_forces(run_dir, engine).set_index("step")
        height = shear["z_top"] - shear["z_bottom"]
        share = height / free_height(height, float(record["diameter"]), int(record["n_rows"]))
        shear["force_radial"] = (shear["step"].map(forces["radial_force_free"]) * share).to_numpy()
        shear["force_top"] += shear["step"].map(forces["grain_force_top_row"]).fillna(0.0).to_numpy()
        shear["force_bottom"] += shear["step"].map(forces["grain_force_bottom_row"]).fillna(0.0).to_numpy()
    solids = sum(math.pi / 6 * t["diameter"] ** 3 * t["count"] for t in plan["sizes"])
    common = dict(h0=h0, r0=r0, dt=plan["timestep"], solid_volume=solids, n_particles=plan["n_particles"],
                  sigma3=plan["sigma3"], d_mean=plan["d_mean"], m_mean=plan["m_mean"])
    frames = []
    iso_path = run_dir / contract.TABLE_ISOTROPIC
    if iso_path.exists():
        iso = read_stage_table(iso_path, periodic)
        if len(iso):
            frames.append(canonical_table(iso, "isotropic", **common))
    if len(shear):
        forces = read_contact_forces(run_dir, plan["n_particles"], engine)
        frames.append(canonical_table(shear, "shear", forces=forces, **common))
    if not frames:
        raise ParseError(f"{run_dir}: no table rows")
    return pd.concat(frames, ignore_index=True)


def cell_sides(run_dir: Path, steps: np.ndarray) -> np.ndarray:
    """A periodic cell's sides (lx, ly, lz) at each of ``steps``, from its shear table (ParseError
    if a step has no row)."""
    cell = read_raw_table(Path(run_dir) / contract.TABLE_SHEAR, contract.PERIODIC_RAW_COLUMNS).set_index("step")
    sides = cell[["lx", "ly", "lz"]].reindex(steps.astype(float)).to_numpy()
    if np.isnan(sides).any():
        raise ParseError(f"{run_dir}: a contact snapshot's step has no row in {contract.TABLE_SHEAR}")
    return sides


def minimum_image(branch: np.ndarray, sides: np.ndarray) -> np.ndarray:
    """Branch vectors across a periodic cell as the shortest images (sides per row or one row)."""
    return branch - sides * np.round(branch / sides)


#: the particles frame calls the angular velocities wx, wy, wz (contract: omegax, omegay, omegaz)
ANGULAR_VELOCITY = {"omegax": "wx", "omegay": "wy", "omegaz": "wz"}


def read_particles(run_dir: Path, engine: EngineLike = None) -> pd.DataFrame:
    """Per-particle snapshots: step, id, type, x, y, z, radius, vx.., fx.., wx.. (SI)."""
    frame = read_engine_dump(Path(run_dir) / contract.PARTICLES_DUMP, resolve(run_dir, engine),
                             contract.PARTICLE_COLUMNS)
    return frame.rename(columns=ANGULAR_VELOCITY)


def read_contacts(run_dir: Path, engine: EngineLike = None) -> pd.DataFrame:
    """Grain-grain contact snapshots: step, id1, id2, total/normal/tangential force, branch vector
    and unit normal (contacts with membrane spheres, ids above the grains', are left out)."""
    run_dir = Path(run_dir)
    frame = read_engine_dump(run_dir / contract.CONTACTS_DUMP, resolve(run_dir, engine), contract.CONTACT_COLUMNS)
    plan_path = run_dir / contract.PLAN_JSON
    periodic = False
    if plan_path.exists():
        plan = json.loads(plan_path.read_text())
        n, periodic = plan["n_particles"], plan.get("boundary") == "periodic"
        frame = frame[(frame["id1"] <= n) & (frame["id2"] <= n)].reset_index(drop=True)
    branch = frame[["x2", "y2", "z2"]].to_numpy() - frame[["x1", "y1", "z1"]].to_numpy()
    if periodic and len(frame):
        branch = minimum_image(branch, cell_sides(run_dir, frame["step"].to_numpy()))
    length = np.linalg.norm(branch, axis=1)
    frame["lx"], frame["ly"], frame["lz"] = branch.T
    unit = branch / np.where(length > 0, length, 1.0)[:, None]
    frame["nx"], frame["ny"], frame["nz"] = unit.T
    return frame.drop(columns=["periodic"])
