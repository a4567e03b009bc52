"""ParaView and OVITO files of a run: the grains, the membrane spheres and the walls per snapshot.

``ctt vtk RUN`` writes ``RUN/vtk/``:

- ``grains_NNNN.vtu``: one vertex per grain of the shear snapshots (particles.dump), with
  ``radius`` (m), ``velocity`` (m/s), ``force`` (N, the grain's resultant), ``angular_velocity``
  (rad/s), ``id`` and ``type``; in ParaView show them with the *Point Gaussian* representation
  scaled by ``radius`` (or the Glyph filter, sphere, scale array radius, factor 2);
- ``membrane_NNNN.vtu``: the membrane spheres at the same steps (membrane.dump), with ``radius``;
- ``walls_NNNN.vtu``: the lateral wall (a cylinder of the wall radius; none with a membrane) and
  the two platens (discs of 1.05 times that radius), as quads and polygons; a periodic cell: its
  box (hexahedron);
- ``grains.pvd``, ``membrane.pvd``, ``walls.pvd``: the time series (time in s), which ParaView
  opens as one animated data set each.

Laboratory frame: the frame in which the platens' midpoint is at rest, the symmetric test of
seed 000 step e. YADE runs in it; LIGGGHTS shears in the bottom platen's frame (docs/method.md),
and its positions and velocities are carried back here, so both engines' files look alike:
z' = z − (z_mid − z_mid,0), v' = v − dz_mid/dt, z_mid the platens' midpoint in the table.

Written with meshio (VTK XML unstructured grids, read by ParaView, OVITO and VisIt); the .pvd
collection is a short XML file written here.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Optional
from xml.sax.saxutils import quoteattr

import numpy as np
import pandas as pd

from orchestrator.core.errors import ParseError
from orchestrator.engines import contract

#: facets around the lateral wall and the platens
WALL_SEGMENTS = 48
VTK_FOLDER = "vtk"


def _pvd(entries: list[tuple[float, str]]) -> str:
    rows = "\n".join(f'    <DataSet timestep="{t!r}" group="" part="0" file={quoteattr(name)}/>'
                     for t, name in entries)
    return ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n")


def _cylinder_walls(radius: float, z_bottom: float, z_top: float,
                    lateral: bool = True) -> tuple[np.ndarray, list[tuple[str, np.ndarray]]]:
    """Points and cells of the lateral wall (quads; not with a membrane, ``lateral`` False) and the
    two platens (polygons, radius 1.05 R)."""
    angles = np.linspace(0.0, 2 * math.pi, WALL_SEGMENTS, endpoint=False)
    ring = np.column_stack([np.cos(angles), np.sin(angles)])
    n = WALL_SEGMENTS
    bottom = np.column_stack([radius * ring, np.full(n, z_bottom)])
    top = np.column_stack([radius * ring, np.full(n, z_top)])
    plate = 1.05 * radius * ring
    lower = np.column_stack([plate, np.full(n, z_bottom)])
    upper = np.column_stack([plate, np.full(n, z_top)])
    points = np.vstack([bottom, top, lower, upper])
    i = np.arange(n)
    quads = np.column_stack([i, (i + 1) % n, n + (i + 1) % n, n + i])
    platens = ("polygon", np.vstack([2 * n + i, 3 * n + i]))
    return points, [("quad", quads), platens] if lateral else [platens]


def _cell_box(lx: float, ly: float, lz: float) -> tuple[np.ndarray, list[tuple[str, np.ndarray]]]:
    corners = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
                       dtype=float) * [lx, ly, lz]
    return corners, [("hexahedron", np.arange(8)[None, :])]


def _frame_shift(raw: pd.DataFrame, dt: float) -> tuple[pd.Series, pd.Series]:
    """Per table step: the platens' midpoint's displacement since the start of shear and its
    velocity, in the solver's frame (zero in YADE's symmetric frame)."""
    mid = 0.5 * (raw["z_top"].to_numpy() + raw["z_bottom"].to_numpy())
    time = raw["step"].to_numpy() * dt
    speed = np.gradient(mid, time) if len(mid) > 1 else np.zeros_like(mid)
    steps = raw["step"].astype(int).to_numpy()
    return pd.Series(mid - mid[0], index=steps), pd.Series(speed, index=steps)


def _write_series(folder: Path, name: str, frames: list[tuple[float, Any]]) -> Path:
    import meshio

    entries = []
    for k, (time, mesh) in enumerate(frames):
        file = f"{name}_{k:04d}.vtu"
        meshio.write(folder / file, mesh, file_format="vtu", binary=True, compression=None)
        entries.append((time, file))
    pvd = folder / f"{name}.pvd"
    pvd.write_text(_pvd(entries))
    return pvd


def write_vtk(run_dir: Path, out: Optional[Path] = None) -> list[Path]:
    """Write the VTK files of the finished (or partly finished) run at ``run_dir``; the .pvd files."""
    import meshio

    from orchestrator.parse.outputs import read_engine_dump, resolve
    from orchestrator.parse.table import periodic_as_raw, read_particles, read_plan, read_raw_table

    run_dir = Path(run_dir)
    out = Path(out) if out is not None else run_dir / VTK_FOLDER
    plan = read_plan(run_dir)  # ParseError naming plan.json outside a run directory
    periodic, n, dt = plan.get("boundary") == "periodic", int(plan["n_particles"]), float(plan["timestep"])
    if not (run_dir / contract.PARTICLES_DUMP).exists():
        raise ParseError(f"{run_dir / contract.PARTICLES_DUMP}: missing: the run wrote no grain snapshot yet")
    grains = read_particles(run_dir)
    grains = grains[grains["id"] <= n]
    table_path = run_dir / contract.TABLE_SHEAR
    cell = read_raw_table(table_path, contract.PERIODIC_RAW_COLUMNS) if periodic else None
    raw = periodic_as_raw(cell) if periodic else read_raw_table(table_path)
    if raw.empty:
        raise ParseError(f"{table_path}: no rows")
    shift, speed = _frame_shift(raw, dt)
    rows = raw.set_index(raw["step"].astype(int))
    sides = cell.set_index("step") if periodic else None
    membrane = None
    if (run_dir / contract.MEMBRANE_DUMP).exists():
        membrane = read_engine_dump(run_dir / contract.MEMBRANE_DUMP, resolve(run_dir), contract.STATE_COLUMNS)
    out.mkdir(parents=True, exist_ok=True)
    series: dict[str, list[tuple[float, Any]]] = {"grains": [], "membrane": [], "walls": []}
    for step, snap in grains.groupby("step", sort=True):
        step = int(step)
        if step not in rows.index:
            continue  # a snapshot without its table row (a cut table): no walls to draw
        dz, vz = (0.0, 0.0) if periodic else (float(shift[step]), float(speed[step]))
        time = step * dt
        points = snap[["x", "y", "z"]].to_numpy() - [0.0, 0.0, dz]
        velocity = snap[["vx", "vy", "vz"]].to_numpy() - [0.0, 0.0, vz]
        data = {"radius": snap["radius"].to_numpy(), "velocity": velocity, "force": snap[["fx", "fy", "fz"]].to_numpy(),
                "angular_velocity": snap[["wx", "wy", "wz"]].to_numpy(), "id": snap["id"].to_numpy(np.int64),
                "type": snap["type"].to_numpy(np.int64)}
        series["grains"].append((time, meshio.Mesh(points, [("vertex", np.arange(len(points))[:, None])],
                                                   point_data=data)))
        if membrane is not None:
            spheres = membrane[membrane["step"] == step]
            if len(spheres):
                centres = spheres[["x", "y", "z"]].to_numpy() - [0.0, 0.0, dz]
                series["membrane"].append((time, meshio.Mesh(centres, [("vertex", np.arange(len(centres))[:, None])],
                                                             point_data={"radius": spheres["radius"].to_numpy()})))
        row = rows.loc[step]
        if periodic:
            side = sides.loc[step]
            wall_points, wall_cells = _cell_box(float(side["lx"]), float(side["ly"]), float(side["lz"]))
        else:
            wall_points, wall_cells = _cylinder_walls(float(row["wall_radius"]), float(row["z_bottom"]) - dz,
                                                      float(row["z_top"]) - dz, lateral=membrane is None)
        series["walls"].append((time, meshio.Mesh(wall_points, wall_cells)))
    if not series["grains"]:
        raise ParseError(f"{run_dir / contract.PARTICLES_DUMP}: no snapshot at a step of {table_path.name}")
    return [_write_series(out, name, frames) for name, frames in series.items() if frames]
