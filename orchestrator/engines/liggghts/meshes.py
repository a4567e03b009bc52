"""Wall meshes as ASCII STL text (the square platens; the lateral wall is a primitive cylinder)."""

from __future__ import annotations

import math

Vec = tuple[float, float, float]


def _facet(a: Vec, b: Vec, c: Vec) -> str:
    ux, uy, uz = (b[i] - a[i] for i in range(3))
    vx, vy, vz = (c[i] - a[i] for i in range(3))
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    norm = math.sqrt(nx * nx + ny * ny + nz * nz) or 1.0
    verts = "".join(f"      vertex {p[0]:.9e} {p[1]:.9e} {p[2]:.9e}\n" for p in (a, b, c))
    return (f"  facet normal {nx / norm:.9e} {ny / norm:.9e} {nz / norm:.9e}\n"
            f"    outer loop\n{verts}    endloop\n  endfacet\n")


def stl(name: str, triangles: list[tuple[Vec, Vec, Vec]]) -> str:
    """ASCII STL text of a list of triangles."""
    return f"solid {name}\n" + "".join(_facet(*t) for t in triangles) + f"endsolid {name}\n"


def quad(p0: Vec, p1: Vec, p2: Vec, p3: Vec) -> list[tuple[Vec, Vec, Vec]]:
    """Two triangles covering the quadrilateral p0-p1-p2-p3."""
    return [(p0, p1, p2), (p0, p2, p3)]


def platen_stl(name: str, half: float, z: float) -> str:
    """A horizontal square platen of half-width ``half`` at height ``z``."""
    return stl(name, quad((-half, -half, z), (half, -half, z), (half, half, z), (-half, half, z)))
