"""Grain-scale analysis of a finished run, from its particle and contact snapshots alone.

Both engines write the same dumps (``particles.dump``, ``contacts.dump``), so this works for
LIGGGHTS and YADE runs alike. The z axis is the sample (axial) axis; compression positive; SI.
Contacts are grain-grain only (the dumps hold no grain-wall contacts).

Definitions, and where the source papers are ambiguous or wrong:

- Fabric tensor (seed 002 Eq. 8): H = Σ n⊗n / N over the unit normals of a contact set, so
  tr H = 1. Eq. 8 as printed sums over the N_s strong contacts but divides by N_c (all
  contacts), which gives tr H = N_s/N_c; we divide by N_s. The fabric ratio below is a ratio
  of components and does not depend on this normalization.
- Strong contacts (seed 002 Eq. 9): |f| > f_a with f_a = sqrt(Σ|f^k|²/N_c) over all contacts of
  the same step. The text calls f_a the "average" contact force; the formula is the RMS (we use
  the formula). Eq. 9 uses the total force; by default we compare the *normal* force with the
  RMS of the normal forces (``component="normal"``, the usual strong/weak network split);
  ``component="total"`` uses |f| on both sides, as printed.
- Fabric ratio (seed 002 Eq. 10, called "deviatoric fabric" there): H_d = (H_11 - H_33)/H_33
  with 1 the axial (vertical, major) and 3 the lateral direction. Here H_d = (H_zz - H_r)/H_r
  with H_r = (H_xx + H_yy)/2: the axisymmetric sample has two equivalent lateral directions.
  We also report the plain deviator H_zz - H_r (``fabric_deviator``).
- Normalized deviatoric stress: seed 002 defines σ_d = (σ1 - σ3)/σ3 = q/σ_r, and Eq. 11 reads
  H_d = 1.35 σ_d (a line through the origin). We fit H_d against σ_d (the paper's variable)
  and against q/p, each with numpy polyfit (slope, intercept) and as a line through the
  origin (the slope to compare with 1.35).
- Coordination: Z = 2 N_c / N_p; mechanical (Thornton 2000) Z_m = (2 N_c - N_1)/(N_p - N_0 - N_1),
  with N_0, N_1 the grains with 0 or 1 contact (rattlers). Grains that touch only walls count
  as rattlers here, since wall contacts are not in the dump.
- Maximum contact forces (seed 001 Table 4): max |f_n| and max |f_t| at the last snapshot.
- Porosity by Monte Carlo (seed 000): random points in a cube; a point is void unless it lies
  inside a sphere; n = N_void/N with the binomial standard error sqrt(n(1-n)/N). Seed 000 takes
  a central cube of edge a = 4.5 d and 10^7 points.
- Auvinet-Bouvard (seed 000 Eqs. 3-4): Eq. 3 as printed, σ_n/sqrt(n(n-1)) = 1.4 [a S_3/(4n(1-n))]^(3/2),
  is wrong twice: sqrt(n(n-1)) is imaginary for 0 < n < 1, and the exponent must be -3/2
  (the spread must fall as the measuring cube grows; a variance ∝ 1/a³). The corrected
  σ_n = 1.4 sqrt(n(1-n)) [a S_3/(4n(1-n))]^(-3/2), with Eq. 4 as printed,
  S_3 = 3/(2n) E_3V{1/d}, reproduces seed 000 Table 3 (n = 0.4006, a = 4.5 d -> 9.33e-3;
  n = 0.4046 -> 9.55e-3). E_3V{1/d} is read as the by-volume mean of 1/d (the "3V" subscript;
  the text only says "mean value"); for one grain size the weighting does not matter.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal, Optional, Union

import numpy as np
import pandas as pd

from orchestrator.core.jsondata import json_safe
from orchestrator.engines.contract import CONTACTS_DUMP, ISOTROPIC_DUMP
from orchestrator.parse.dumps import read_dump, snapshot_steps
from orchestrator.parse.table import parse_run, read_contacts, read_particles
from orchestrator.run.rundir import RESULTS

try:  # optional: a k-d tree makes the Monte Carlo porosity several times faster
    from scipy.spatial import cKDTree
except ImportError:  # pragma: no cover - exercised through use_scipy=False in the tests
    cKDTree = None

ArrayLike = Union[np.ndarray, list, tuple]
Rng = Union[np.random.Generator, int, None]
Component = Literal["normal", "total"]

EDGE_FACTOR = 4.5  # seed 000: measuring cube edge a = 4.5 d
N_POINTS = 10**7  # seed 000: "10^7 or more" random points
EQ11_SLOPE = 1.35  # seed 002 Eq. 11: H_d = 1.35 σ_d

_FORCE_COLUMNS = {"normal": ("fnx", "fny", "fnz"), "tangential": ("ftx", "fty", "ftz"), "total": ("fx", "fy", "fz")}


# --------------------------------------------------------------------------- fabric


def fabric_tensor(normals: ArrayLike, weights: Optional[ArrayLike] = None) -> np.ndarray:
    """H = Σ w n⊗n / Σ w over unit normals (N×3); plain mean (tr H = 1) without weights.

    The rows are normalized first; zero rows are ignored. NaN matrix for an empty set.
    """
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    length = np.linalg.norm(n, axis=1)
    keep = length > 0
    w = np.ones(len(n)) if weights is None else np.asarray(weights, dtype=float).reshape(-1)
    if len(w) != len(n):
        raise ValueError(f"{len(w)} weights for {len(n)} normals")
    n, w = n[keep] / length[keep, None], w[keep]
    total = w.sum()
    if len(n) == 0 or total == 0:
        return np.full((3, 3), np.nan)
    return np.einsum("k,ki,kj->ij", w, n, n) / total


def force_magnitude(contacts: pd.DataFrame, part: str = "normal") -> np.ndarray:
    """|f| per contact of the ``normal``, ``tangential`` or ``total`` force."""
    return np.linalg.norm(contacts[list(_FORCE_COLUMNS[part])].to_numpy(dtype=float), axis=1)


def strong_contacts(contacts: pd.DataFrame, component: Component = "normal") -> pd.Series:
    """Seed 002 Eq. 9: True where |f| > sqrt(mean |f|²) over the contacts of the same step.

    ``component`` picks the force compared on both sides (normal by default, total as printed).
    Works on one step or many (the threshold is per ``step`` when that column exists).
    """
    mag = pd.Series(force_magnitude(contacts, component), index=contacts.index)
    if "step" in contacts.columns:
        rms = np.sqrt((mag**2).groupby(contacts["step"]).transform("mean"))
    else:
        rms = np.sqrt((mag**2).mean())
    return mag > rms


def rms_force(contacts: pd.DataFrame, component: Component = "normal") -> float:
    """f_a of seed 002 Eq. 9 (RMS contact force) for one step."""
    mag = force_magnitude(contacts, component)
    return float(np.sqrt(np.mean(mag**2))) if len(mag) else math.nan


def fabric_ratio(h: np.ndarray) -> float:
    """Seed 002 Eq. 10 with z axial: (H_zz - H_r)/H_r, H_r = (H_xx + H_yy)/2."""
    lateral = 0.5 * (h[0, 0] + h[1, 1])
    return float((h[2, 2] - lateral) / lateral) if lateral > 0 else math.nan


def fabric_deviator(h: np.ndarray) -> float:
    """H_zz - (H_xx + H_yy)/2 of a trace-one fabric tensor (0 when isotropic)."""
    return float(h[2, 2] - 0.5 * (h[0, 0] + h[1, 1]))


def linear_fit(x: ArrayLike, y: ArrayLike) -> dict[str, float]:
    """y against x: polyfit slope and intercept, slope of the line through 0, R², point count."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    out = {"slope": math.nan, "intercept": math.nan, "slope_through_origin": math.nan, "r2": math.nan,
           "n": int(len(x))}
    if len(x) >= 1 and np.dot(x, x) > 0:
        out["slope_through_origin"] = float(np.dot(x, y) / np.dot(x, x))
    if len(x) >= 2 and np.ptp(x) > 0:
        slope, intercept = np.polyfit(x, y, 1)
        resid = y - (slope * x + intercept)
        ss = np.sum((y - y.mean()) ** 2)
        out.update(slope=float(slope), intercept=float(intercept),
                   r2=float(1 - np.sum(resid**2) / ss) if ss > 0 else math.nan)
    return out


# --------------------------------------------------------------------------- contacts


def coordination_numbers(contacts: pd.DataFrame, particle_ids: ArrayLike) -> dict[str, float]:
    """Z = 2 N_c/N_p and the mechanical Z_m = (2 N_c - N_1)/(N_p - N_0 - N_1) of one step."""
    ids = np.asarray(particle_ids)
    n_p, n_c = len(ids), len(contacts)
    ends = np.concatenate([contacts["id1"].to_numpy(), contacts["id2"].to_numpy()])
    uniq, counts = np.unique(ends, return_counts=True)
    per_grain = np.zeros(n_p, dtype=np.int64)
    pos = np.searchsorted(uniq, ids)
    found = (pos < len(uniq)) & (uniq[np.minimum(pos, len(uniq) - 1)] == ids) if len(uniq) else np.zeros(n_p, bool)
    per_grain[found] = counts[pos[found]]
    n0, n1 = int(np.sum(per_grain == 0)), int(np.sum(per_grain == 1))
    rest = n_p - n0 - n1
    return {"coordination": 2 * n_c / n_p if n_p else math.nan,
            "mechanical_coordination": (2 * n_c - n1) / rest if rest > 0 else math.nan,
            "n_rattlers": n0 + n1}


def max_contact_forces(contacts: pd.DataFrame) -> dict[str, float]:
    """Seed 001 Table 4: the largest normal and tangential contact-force magnitudes (N)."""
    if contacts.empty:
        return {"max_normal_force": math.nan, "max_tangential_force": math.nan}
    return {"max_normal_force": float(force_magnitude(contacts, "normal").max()),
            "max_tangential_force": float(force_magnitude(contacts, "tangential").max())}


# --------------------------------------------------------------------------- porosity


class _TreeLocator:
    """Inside-any-sphere test as one nearest-neighbour query in 4-D.

    Lift centre c_i to (c_i, sqrt(R² - r_i²)) with R = max r_i and a point p to (p, 0): the squared
    4-D distance is |p - c_i|² - r_i² + R², so p lies in some sphere iff its nearest lifted
    centre is closer than R (exact for any size distribution).
    """

    def __init__(self, centres: np.ndarray, radii: np.ndarray):
        self.r_max = float(radii.max())
        lift = np.sqrt(np.maximum(self.r_max**2 - radii**2, 0.0))
        self.tree = cKDTree(np.column_stack([centres, lift]))

    def inside(self, points: np.ndarray) -> np.ndarray:
        lifted = np.column_stack([points, np.zeros(len(points))])
        dist, _ = self.tree.query(lifted, k=1, distance_upper_bound=self.r_max, workers=-1)
        return np.isfinite(dist)


class _GridLocator:
    """Inside-any-sphere test with numpy only: a cell grid over the cube, padded candidate lists."""

    SUBCHUNK = 1 << 16

    def __init__(self, centres: np.ndarray, radii: np.ndarray, lo: np.ndarray, edge: float):
        self.lo = lo
        self.cells = int(min(128, max(1, math.floor(edge / radii.max()))))
        self.h = edge / self.cells
        first = np.clip(np.floor((centres - radii[:, None] - lo) / self.h).astype(np.int64), 0, self.cells - 1)
        last = np.clip(np.floor((centres + radii[:, None] - lo) / self.h).astype(np.int64), 0, self.cells - 1)
        span = int((last - first).max()) + 1
        cell_ids, sphere_ids = [], []
        for off in np.ndindex(span, span, span):
            cell = first + np.asarray(off)
            ok = np.all(cell <= last, axis=1)
            cell_ids.append(np.ravel_multi_index(cell[ok].T, (self.cells,) * 3))
            sphere_ids.append(np.flatnonzero(ok))
        cell_ids, sphere_ids = np.concatenate(cell_ids), np.concatenate(sphere_ids)
        order = np.argsort(cell_ids, kind="stable")
        cell_ids, sphere_ids = cell_ids[order], sphere_ids[order]
        counts = np.bincount(cell_ids, minlength=self.cells**3)
        start = np.concatenate([[0], np.cumsum(counts)[:-1]])
        sentinel = len(radii)  # a dummy sphere with r² = -1 that contains nothing
        self.table = np.full((self.cells**3, max(1, int(counts.max()))), sentinel, dtype=np.int64)
        self.table[cell_ids, np.arange(len(cell_ids)) - start[cell_ids]] = sphere_ids
        self.centres = np.vstack([centres, np.zeros(3)])
        self.r2 = np.concatenate([radii**2, [-1.0]])

    def inside(self, points: np.ndarray) -> np.ndarray:
        out = np.empty(len(points), dtype=bool)
        for s in range(0, len(points), self.SUBCHUNK):
            p = points[s:s + self.SUBCHUNK]
            cell = np.clip(np.floor((p - self.lo) / self.h).astype(np.int64), 0, self.cells - 1)
            cand = self.table[np.ravel_multi_index(cell.T, (self.cells,) * 3)]
            d2 = np.sum((p[:, None, :] - self.centres[cand]) ** 2, axis=2)
            out[s:s + self.SUBCHUNK] = np.any(d2 < self.r2[cand], axis=1)
        return out


def _spheres(particles: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    if "step" in particles.columns and particles["step"].nunique() > 1:
        raise ValueError("particles of one step expected")
    return particles[["x", "y", "z"]].to_numpy(dtype=float), particles["radius"].to_numpy(dtype=float)


def monte_carlo_porosity(particles: pd.DataFrame, centre: ArrayLike, edge: float, n_points: int = N_POINTS,
                         rng: Rng = None, *, chunk: int = 1 << 19,
                         use_scipy: Optional[bool] = None) -> tuple[float, float]:
    """Porosity of an axis-aligned cube (centre, edge) by random points: (n, sqrt(n(1-n)/N)).

    A point is solid if it lies inside any sphere (x, y, z, radius of one step). Points are drawn
    in chunks, so memory stays bounded for 10^7 points. scipy's cKDTree is used when available
    (``use_scipy=None``), else a numpy cell grid (same answer for the same ``rng``).
    """
    if n_points < 1 or not edge > 0:
        raise ValueError("n_points >= 1 and edge > 0 required")
    rng = np.random.default_rng(rng)
    centres, radii = _spheres(particles)
    lo = np.asarray(centre, dtype=float).reshape(3) - 0.5 * edge
    near = np.all(np.abs(centres - (lo + 0.5 * edge)) <= 0.5 * edge + radii[:, None], axis=1) & (radii > 0)
    centres, radii = centres[near], radii[near]
    locator = None
    if len(radii):
        tree = cKDTree is not None if use_scipy is None else use_scipy
        if tree and cKDTree is None:
            raise ImportError("scipy is not installed")
        locator = _TreeLocator(centres, radii) if tree else _GridLocator(centres, radii, lo, edge)
    solid = 0
    for start in range(0, n_points, chunk):
        m = min(chunk, n_points - start)
        points = lo + edge * rng.random((m, 3))
        if locator is not None:
            solid += int(np.count_nonzero(locator.inside(points)))
    n = 1.0 - solid / n_points
    return n, math.sqrt(n * (1 - n) / n_points)


def auvinet_bouvard_std(porosity: float, edge: float, diameters: Union[float, ArrayLike]) -> float:
    """Seed 000 Eqs. 3-4, corrected: σ_n = 1.4 sqrt(n(1-n)) [a S_3/(4n(1-n))]^(-3/2).

    S_3 = 3/(2n) E_3V{1/d}, with E_3V{1/d} the by-volume mean of 1/d over ``diameters``.
    """
    n = float(porosity)
    d = np.asarray(diameters, dtype=float).reshape(-1)
    if not 0 < n < 1 or len(d) == 0 or np.any(d <= 0):
        return math.nan
    inv_d = float(np.sum(d**2) / np.sum(d**3))  # Σ d³ (1/d) / Σ d³
    s3 = 3.0 / (2.0 * n) * inv_d
    return float(1.4 * math.sqrt(n * (1 - n)) * (edge * s3 / (4 * n * (1 - n))) ** -1.5)


def measuring_cube(particles: pd.DataFrame, edge_factor: float = EDGE_FACTOR) -> tuple[np.ndarray, float]:
    """A central cube (centre, edge) for one snapshot of a cylindrical sample, z axial.

    Centre: the middle of the grain centres' extent. Edge: a = edge_factor · d (mean diameter),
    reduced if needed so that the cube stays half a mean diameter inside the outer surfaces of
    the grains (cube half-diagonal ≤ R - d/2 across, a ≤ h - d along the axis).
    """
    xyz, r = _spheres(particles)
    centre = 0.5 * (xyz.min(axis=0) + xyz.max(axis=0))
    d = 2 * float(r.mean())
    radius = float(np.max(np.hypot(xyz[:, 0] - centre[0], xyz[:, 1] - centre[1]) + r))
    height = float(np.max(xyz[:, 2] + r) - np.min(xyz[:, 2] - r))
    edge = min(edge_factor * d, math.sqrt(2) * (radius - 0.5 * d), height - d)
    return centre, edge


# --------------------------------------------------------------------------- one run


def analyse_snapshots(particles: pd.DataFrame, contacts: pd.DataFrame, table: pd.DataFrame, *,
                      contact_steps: Optional[ArrayLike] = None, n_points: int = N_POINTS, rng: Rng = 0,
                      edge: Optional[float] = None, component: Component = "normal",
                      mc_at: Literal["ends", "all"] = "ends") -> dict[str, Any]:
    """The grain-scale quantities per shear snapshot (pure; see :func:`grain_analysis`).

    ``mc_at``: the Monte Carlo porosity (10^7 points take about 1.5 s) at the first and last
    shear snapshots only ("ends", the default: the table has the porosity of every row), or at
    every snapshot ("all").

    ``table`` is the canonical table (results.csv); snapshots before its first shear row are
    skipped. ``contact_steps`` lists the steps that have a contact snapshot (default: the steps
    present in ``contacts``); the contact quantities of other steps are NaN (None in the output).
    """
    rng = np.random.default_rng(rng)
    shear = table[table["stage"] == "shear"]
    start = int(shear["step"].iloc[0]) if len(shear) else None
    rows_by_step = shear.drop_duplicates("step").set_index("step")
    have_contacts = set(np.asarray(contact_steps if contact_steps is not None else contacts["step"].unique()).tolist())
    groups = dict(tuple(contacts.groupby("step"))) if len(contacts) else {}
    empty = contacts.iloc[:0]
    records = []
    shear_steps = sorted(int(k) for k in particles["step"].unique() if start is None or int(k) >= start)
    mc_steps = set(shear_steps) if mc_at == "all" else {shear_steps[0], shear_steps[-1]} if shear_steps else set()
    for step, grains in particles.groupby("step", sort=True):
        step = int(step)
        if start is not None and step < start:
            continue
        rec: dict[str, Any] = {"step": step, "n_particles": len(grains)}
        row = rows_by_step.loc[step] if step in rows_by_step.index else None
        for key in ("eps_a", "q", "p", "sigma_r", "porosity"):
            rec[key if key != "porosity" else "porosity_table"] = float(row[key]) if row is not None else math.nan
        rec["q_over_p"] = rec["q"] / rec["p"] if rec["p"] else math.nan
        rec["sigma_d"] = rec["q"] / rec["sigma_r"] if rec["sigma_r"] else math.nan
        if step in have_contacts:
            cs = groups.get(step, empty)
            normals = cs[["nx", "ny", "nz"]].to_numpy()
            strong = strong_contacts(cs, component).to_numpy()
            h_all, h_strong = fabric_tensor(normals), fabric_tensor(normals[strong])
            rec.update(n_contacts=len(cs), **coordination_numbers(cs, grains["id"].to_numpy()),
                       strong_threshold=rms_force(cs, component), n_strong=int(strong.sum()),
                       fabric_ratio=fabric_ratio(h_strong), fabric_deviator=fabric_deviator(h_strong),
                       fabric_ratio_all=fabric_ratio(h_all), fabric_deviator_all=fabric_deviator(h_all),
                       **{f"H_{a}{b}": float(h_strong[i, j]) for i, j, a, b in
                          [(0, 0, "x", "x"), (1, 1, "y", "y"), (2, 2, "z", "z"), (0, 1, "x", "y"),
                           (0, 2, "x", "z"), (1, 2, "y", "z")]},
                       **max_contact_forces(cs))
        if step in mc_steps:
            centre, a = measuring_cube(grains)
            if edge is not None:
                a = float(edge)
            n, se = monte_carlo_porosity(grains, centre, a, n_points, rng)
            rec.update(mc_porosity=n, mc_stderr=se, mc_edge=a, mc_centre=centre.tolist(),
                       mc_std_auvinet_bouvard=auvinet_bouvard_std(n, a, 2 * grains["radius"].to_numpy()))
        records.append(rec)
    keys = list(dict.fromkeys(k for rec in records for k in rec))
    records = [{k: rec.get(k, math.nan) for k in keys} for rec in records]  # same keys in every record
    frame = pd.DataFrame(records)
    with_fabric = frame[frame["fabric_ratio"].notna()] if "fabric_ratio" in frame else frame.iloc[:0]
    with_contacts = frame[frame["n_contacts"].notna()] if "n_contacts" in frame else frame.iloc[:0]
    last = with_contacts.iloc[-1] if len(with_contacts) else None
    return json_safe({
        "snapshots": records,
        "start_of_shear_step": start,
        "fit_sigma_d": linear_fit(with_fabric.get("sigma_d", []), with_fabric.get("fabric_ratio", [])),
        "fit_q_over_p": linear_fit(with_fabric.get("q_over_p", []), with_fabric.get("fabric_ratio", [])),
        "eq11_slope_paper": EQ11_SLOPE,
        "end_of_test": None if last is None else {
            "step": int(last["step"]), "eps_a": last["eps_a"], "max_normal_force": last["max_normal_force"],
            "max_tangential_force": last["max_tangential_force"]},
        "settings": {"strong_component": component, "n_points": n_points, "edge_factor": EDGE_FACTOR,
                     "edge": edge, "mc_at": mc_at},
    })


def grain_analysis(run_dir: Union[str, Path], *, n_points: int = N_POINTS, rng: Rng = 0,
                   edge: Optional[float] = None, component: Component = "normal",
                   mc_at: Literal["ends", "all"] = "ends") -> dict[str, Any]:
    """Grain-scale analysis of a finished run directory (either engine); writes nothing.

    Returns a JSON-safe dict: ``snapshots`` (one record per shear snapshot: step, eps_a, q, p,
    q_over_p, sigma_d, porosity_table, coordination, mechanical_coordination, strong-contact
    fabric H_ij, fabric_ratio (Eq. 10), fabric_deviator, max forces, mc_porosity, mc_stderr,
    mc_std_auvinet_bouvard, ...; ``pd.DataFrame(result["snapshots"])`` is the table),
    ``fit_sigma_d`` / ``fit_q_over_p`` (Eq. 11) and ``end_of_test`` (seed 001 Table 4).
    If the particle dump has no snapshot at the start of shear but ``isotropic.dump`` does (the
    LIGGGHTS deck), that step gets the porosity only.
    """
    run_dir = Path(run_dir)
    results = run_dir / RESULTS
    table = pd.read_csv(results) if results.exists() else parse_run(run_dir)
    particles = read_particles(run_dir)
    shear = table[table["stage"] == "shear"]
    if len(shear):
        start = int(shear["step"].iloc[0])
        if start not in set(particles["step"].tolist()):
            first = read_snapshot_positions(run_dir, start, particles)
            if len(first):
                particles = pd.concat([first, particles], ignore_index=True)
    return analyse_snapshots(particles, read_contacts(run_dir), table,
                             contact_steps=snapshot_steps(run_dir / CONTACTS_DUMP),
                             n_points=n_points, rng=rng, edge=edge, component=component, mc_at=mc_at)


def read_snapshot_positions(run_dir: Union[str, Path], step: int,
                            particles: Optional[pd.DataFrame] = None) -> pd.DataFrame:
    """step, id, type, x, y, z, radius of the grains at ``step``, from particles.dump or isotropic.dump.

    ``particles``: the already parsed particles.dump, if at hand. Empty if neither dump has the step.
    """
    run_dir = Path(run_dir)
    columns = ["step", "id", "type", "x", "y", "z", "radius"]
    if particles is None:
        particles = read_particles(run_dir)
    found = particles[particles["step"] == step]
    if len(found) == 0 and (run_dir / ISOTROPIC_DUMP).exists():
        iso = read_dump(run_dir / ISOTROPIC_DUMP, columns={c: c for c in columns[1:]})
        found = iso[iso["step"] == step]
    return found[columns].reset_index(drop=True)
