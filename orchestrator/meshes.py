"""Wall meshes as ASCII STL text: square platens and the vertical panels of the lateral wall.

The rigid lateral wall is a regular prism of ``n`` flat vertical panels tangent to the
circle of radius R (the apothem). Panels are wider than the prism side, so they overlap at
the corners and stay closed while the wall expands (meshes do not touch each other). The
cross-section is A = n a² tan(π/n) for apothem a; ctt reports the equivalent radius
sqrt(A/π) as ``wall_radius``.
"""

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


def panel_angle(k: int, n: int) -> float:
    """Angle of the outward normal of panel ``k`` of ``n``."""
    return 2 * math.pi * k / n


def panel_stl(name: str, k: int, n: int, apothem: float, width: float, z0: float, z1: float) -> str:
    """Panel ``k`` of ``n``: a vertical rectangle at distance ``apothem`` from the axis."""
    theta = panel_angle(k, n)
    cx, cy = apothem * math.cos(theta), apothem * math.sin(theta)
    tx, ty = -math.sin(theta) * width / 2, math.cos(theta) * width / 2
    a, b = (cx - tx, cy - ty), (cx + tx, cy + ty)
    return stl(name, quad((a[0], a[1], z0), (b[0], b[1], z0), (b[0], b[1], z1), (a[0], a[1], z1)))


def prism_area(apothem: float, n: int) -> float:
    """Cross-section area of the regular n-gon with the given apothem."""
    return n * apothem**2 * math.tan(math.pi / n)


def prism_perimeter(apothem: float, n: int) -> float:
    """Perimeter of the regular n-gon with the given apothem."""
    return 2 * n * apothem * math.tan(math.pi / n)


def apothem_for_radius(radius: float, n: int) -> float:
    """Apothem whose n-gon has the area of a circle of ``radius``."""
    return radius * math.sqrt(math.pi / (n * math.tan(math.pi / n)))
