"""LIGGGHTS outputs -> the canonical test table (same columns and definitions for every engine).

Canonical columns (SI, compression positive), shared with the YADE engine:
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
from orchestrator.parse.dumps import DumpParseError, TruncatedDumpWarning, read_dump

CANONICAL_COLUMNS = ["step", "time", "eps_a", "eps_r", "eps_v", "sigma_a", "sigma_r", "q", "p", "stress_ratio",
                     "porosity", "void_ratio", "coordination", "inertia_number", "unbalanced", "wall_radius",
                     "height", "stage"]
RAW_COLUMNS = ["step", "z_top", "z_bottom", "wall_radius", "force_top", "force_bottom", "force_radial",
               "contact_ends", "force_sq_sum", "kinetic_energy"]
CONTACT_COLUMNS = {f"c_pgs[{i}]": name for i, name in enumerate(
    ["x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "periodic", "fx", "fy", "fz",
     "fnx", "fny", "fnz", "ftx", "fty", "ftz"], start=1)}
FORCE_COLUMNS = {"c_pgs[10]": "fx", "c_pgs[11]": "fy", "c_pgs[12]": "fz"}
_SHEAR_START = re.compile(r"^CTT_STAGE shear h0 (\S+) R0 (\S+)", re.MULTILINE)


def read_raw_table(path: Path) -> pd.DataFrame:
    """A table written by the deck's fix print (header line, then numbers; last line may be cut)."""
    if not path.exists():
        raise ParseError(f"{path}: table missing")
    lines = path.read_text().splitlines()
    rows = []
    for line in lines[1:]:
        if line.startswith("#"):
            continue
        parts = line.split()
        if len(parts) != len(RAW_COLUMNS):
            warnings.warn(f"{path}: dropping incomplete line {line[:60]!r}", TruncatedDumpWarning, stacklevel=2)
            continue
        try:
            rows.append([float(v) for v in parts])
        except ValueError:
            raise ParseError(f"{path}: not a number in line {line[:60]!r}") from None
    frame = pd.DataFrame(rows, columns=RAW_COLUMNS)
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


def shear_reference(run_dir: Path) -> tuple[float, float]:
    """(h0, R0) printed by the deck at the start of shear."""
    for name in ("log.liggghts", "stdout.txt"):
        path = run_dir / name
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


def read_contact_forces(run_dir: Path, n_particles: int | None = None) -> pd.DataFrame | None:
    """The per-row contact-force dump (fx, fy, fz per contact), or None. Where the dump also has
    the pair ids (LIGGGHTS membrane runs), only grain-grain contacts (ids <= n_particles) are kept."""
    path = run_dir / "contact_forces.dump"
    if not path.exists() or path.stat().st_size == 0:
        return None
    try:
        frame = read_dump(path)
    except DumpParseError:
        return None
    if n_particles is not None and "c_pgs[7]" in frame.columns:
        frame = frame[(frame["c_pgs[7]"] <= n_particles) & (frame["c_pgs[8]"] <= n_particles)]
    if not set(FORCE_COLUMNS) <= set(frame.columns):
        return None
    return frame[["step", *FORCE_COLUMNS]].rename(columns=FORCE_COLUMNS).reset_index(drop=True)


PLAN_KEYS = ("sizes", "timestep", "n_particles", "sigma3", "d_mean", "m_mean")


def read_plan(run_dir: Path) -> dict:
    """plan.json of a run directory, checked for the keys the parser needs (ParseError otherwise)."""
    path = Path(run_dir) / "plan.json"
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


def parse_run(run_dir: Path) -> pd.DataFrame:
    """The canonical table of a LIGGGHTS run directory (isotropic rows, then shear rows)."""
    from orchestrator.parse.membrane import equal_volume_radii, has_membrane, membrane_forces

    plan = read_plan(run_dir)
    h0, r0 = shear_reference(run_dir)
    shear = read_raw_table(run_dir / "table_shear.txt")
    if has_membrane(run_dir) and len(shear):
        # the sample volume comes from the triangulated membrane: its equal-volume radius
        shear["wall_radius"] = equal_volume_radii(run_dir, shear)
        r0 = float(shear["wall_radius"].iloc[0])
        # σr from the grains' force on the membrane; σa also counts the grains' load on the end
        # rows, which are fixed to the platens (the membrane's own load is reported apart)
        forces = membrane_forces(run_dir).set_index("step")
        shear["force_radial"] = shear["step"].map(forces["radial_force"]).to_numpy()
        shear["force_top"] += shear["step"].map(forces["grain_force_top_row"]).fillna(0.0).to_numpy()
        shear["force_bottom"] += shear["step"].map(forces["grain_force_bottom_row"]).fillna(0.0).to_numpy()
    solids = sum(math.pi / 6 * t["diameter"] ** 3 * t["count"] for t in plan["sizes"])
    common = dict(h0=h0, r0=r0, dt=plan["timestep"], solid_volume=solids, n_particles=plan["n_particles"],
                  sigma3=plan["sigma3"], d_mean=plan["d_mean"], m_mean=plan["m_mean"])
    frames = []
    iso_path = run_dir / "table_isotropic.txt"
    if iso_path.exists():
        iso = read_raw_table(iso_path)
        if len(iso):
            frames.append(canonical_table(iso, "isotropic", **common))
    if len(shear):
        frames.append(canonical_table(shear, "shear", forces=read_contact_forces(run_dir, plan["n_particles"]),
                                      **common))
    if not frames:
        raise ParseError(f"{run_dir}: no table rows")
    return pd.concat(frames, ignore_index=True)


PARTICLE_COLUMNS = {"x": "x", "y": "y", "z": "z", "radius": "radius", "vx": "vx", "vy": "vy", "vz": "vz",
                    "fx": "fx", "fy": "fy", "fz": "fz", "omegax": "wx", "omegay": "wy", "omegaz": "wz"}


def read_particles(run_dir: Path) -> pd.DataFrame:
    """Per-particle snapshots: step, id, type, x, y, z, radius, vx.., fx.., wx.. (SI)."""
    return read_dump(run_dir / "particles.dump", columns=PARTICLE_COLUMNS)


def read_contacts(run_dir: Path) -> pd.DataFrame:
    """Grain-grain contact snapshots: step, id1, id2, total/normal/tangential force, branch vector
    and unit normal (grain-membrane contacts of LIGGGHTS membrane runs are left out, as in YADE's dumps)."""
    frame = read_dump(run_dir / "contacts.dump", columns=CONTACT_COLUMNS)
    plan_path = run_dir / "plan.json"
    if plan_path.exists():
        n = json.loads(plan_path.read_text())["n_particles"]
        frame = frame[(frame["id1"] <= n) & (frame["id2"] <= n)].reset_index(drop=True)
    branch = frame[["x2", "y2", "z2"]].to_numpy() - frame[["x1", "y1", "z1"]].to_numpy()
    length = np.linalg.norm(branch, axis=1)
    frame["lx"], frame["ly"], frame["lz"] = branch.T
    unit = branch / np.where(length > 0, length, 1.0)[:, None]
    frame["nx"], frame["ny"], frame["nz"] = unit.T
    return frame.drop(columns=["periodic"])
