"""Geometry of a flexible membrane of bonded spheres (seed 000 §3, after de Bono et al. 2012 and
Qu et al. 2019): a closed hexagonal packing of equal spheres on the lateral surface of the
cylindrical sample, its triangulation, the confining-pressure nodal forces (seed 000 Eq. 1) and
the volume the membrane encloses with the two platens.

Pure numpy geometry: no solver, no units beyond SI lengths (m) and pressures (Pa).

Conventions: the sample axis is z; node ``i = row * n_around + ring``; ring position ``k`` of
row ``r`` sits at the angle ``2πk/n + (r % 2)·π/n``; triangles are oriented so that their
normals point outward (away from the axis).

Seed 000 scale (R = 18 mm, h = 80 mm, ratio 40)::

    >>> lat = membrane_lattice(0.018, 0.0, 0.080)
    >>> lat.n_around, lat.n_rows, lat.n_nodes, round(lat.diameter * 1e3, 4)
    (129, 102, 13158, 0.8985)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

DEFAULT_RATIO = 40.0  # sample diameter / membrane-sphere diameter (seed 000; Qu et al.: 35-120)


@dataclass(frozen=True, eq=False)
class MembraneLattice:
    """An installed (undeformed) membrane: equal spheres on a closed hexagonal lattice.

    ``radius``, ``z_bottom``, ``z_top``: the sample; ``ratio``: the target sample/sphere diameter
    ratio; ``diameter``: the adjusted sphere diameter d_m. ``positions`` (N, 3) sphere centres,
    on the radius ``radius + diameter/2``; ``row`` and ``ring`` (N,) the row (0 at the bottom)
    and ring-position indices; ``bonds`` (M, 2) each node to its 6 lattice neighbours (4 in the
    end rows), each pair once, ``i < j``; ``rest_lengths`` (M,) the installed bond lengths;
    ``triangles`` (T, 3) outward oriented; ``bottom_row`` / ``top_row`` (N,) the rows touching
    the platens (seed 000: no lateral displacement, they follow the platens axially).
    ``row_spacing`` is the axial distance between rows and ``stretch`` its ratio to the
    close-packed spacing (>= 1, see :func:`membrane_lattice`). The arrays are read-only.
    """

    radius: float
    z_bottom: float
    z_top: float
    ratio: float
    diameter: float
    n_around: int
    n_rows: int
    row_spacing: float
    stretch: float
    positions: FloatArray
    row: IntArray
    ring: IntArray
    bonds: IntArray
    rest_lengths: FloatArray
    triangles: IntArray
    bottom_row: BoolArray
    top_row: BoolArray

    def __post_init__(self) -> None:
        for value in vars(self).values():
            if isinstance(value, np.ndarray):
                value.flags.writeable = False

    @property
    def n_nodes(self) -> int:
        """Number of membrane spheres."""
        return self.n_around * self.n_rows

    @property
    def effective_ratio(self) -> float:
        """Sample diameter over the adjusted sphere diameter, 2R/d_m (``ratio`` was the target)."""
        return 2.0 * self.radius / self.diameter

    @property
    def center_radius(self) -> float:
        """Radius of the sphere centres, ``radius + diameter/2``."""
        return self.radius + 0.5 * self.diameter

    def node(self, row: int | IntArray, ring: int | IntArray) -> int | IntArray:
        """Node index of (row, ring position), the ring position taken modulo ``n_around``."""
        return np.asarray(row) * self.n_around + np.mod(ring, self.n_around)

    def volume(self, positions: FloatArray | None = None, z_bottom: float | None = None,
               z_top: float | None = None) -> float:
        """:func:`enclosed_volume` of these (or the installed) positions, offset d_m/2 inward."""
        return enclosed_volume(self.positions if positions is None else positions, self.triangles,
                               self.z_bottom if z_bottom is None else z_bottom,
                               self.z_top if z_top is None else z_top, 0.5 * self.diameter)


def membrane_lattice(radius: float, z_bottom: float, z_top: float,
                     ratio: float = DEFAULT_RATIO) -> MembraneLattice:
    """The membrane of a cylindrical sample of ``radius`` between ``z_bottom`` and ``z_top``.

    ``ratio`` is the sample diameter over the membrane-sphere diameter (seed 000: 40; Qu et al.
    2019: 35-120 keep the stress-strain error below 5 %). The target diameter is
    ``d0 = 2R/ratio`` and the ring has ``n_around = round(π(2R + d0)/d0)`` spheres. The diameter is
    then adjusted so that the ring closes exactly, neighbours touching along the chord with no
    gap or overlap at the seam: ``d_m = 2(R + d_m/2)·sin(π/n)``, i.e.
    ``d_m = 2R·sin(π/n)/(1 − sin(π/n))``; the relative change from ``d0`` is below
    ``1/n_around``. The centres stay on ``R + d_m/2`` so that the inner surface touches ``R``.

    Rows alternate by half a spacing (π/n). Close packed, a sphere touches its two neighbours
    of the next row at the axial distance ``dz0 = sqrt(d_m² − (2(R + d_m/2)·sin(π/2n))²)``
    (≈ d_m·√3/2). The first row is at ``z_bottom + d_m/2``; the number of rows puts the last one at
    or just below ``z_top − d_m/2``, and the row spacing is then stretched (``stretch`` =
    spacing/dz0 >= 1, below ``1 + 1/(n_rows − 1)``) so that the last row is exactly there. Ring
    bonds have length d_m; the diagonal bonds are longer by the stretch (a tiny gap); the
    rest lengths are the installed lengths.
    """
    height = z_top - z_bottom
    if radius <= 0 or height <= 0 or ratio <= 0:
        raise ValueError(f"membrane: radius, height and ratio must be positive "
                         f"(radius={radius}, height={height}, ratio={ratio})")
    d0 = 2.0 * radius / ratio
    n = int(round(math.pi * (2.0 * radius + d0) / d0))
    if n < 6:
        raise ValueError(f"membrane: ratio={ratio} gives {n} spheres around; at least 6 are needed")
    s = math.sin(math.pi / n)
    d = 2.0 * radius * s / (1.0 - s)
    rc = radius + 0.5 * d
    dz0 = math.sqrt(d * d - (2.0 * rc * math.sin(0.5 * math.pi / n)) ** 2)
    span = height - d  # z_last − z_first
    n_gaps = int(math.floor(span / dz0 * (1.0 + 1e-12)))
    if n_gaps < 1:
        raise ValueError(f"membrane: height {height} holds fewer than two rows of spheres of "
                         f"diameter {d} (row spacing {dz0})")
    n_rows = n_gaps + 1
    dz = span / n_gaps

    row = np.repeat(np.arange(n_rows), n)
    ring = np.tile(np.arange(n), n_rows)
    theta = (2.0 * ring + (row % 2)) * (math.pi / n)
    z = z_bottom + 0.5 * d + row * dz
    positions = np.column_stack([rc * np.cos(theta), rc * np.sin(theta), z])

    # Band between row r and r+1: a_k = (r, k); b_k = (r+1, k + r%2) lies between a_k and a_{k+1}.
    r = np.repeat(np.arange(n_rows - 1), n)
    k = np.tile(np.arange(n), n_rows - 1)
    a0 = r * n + k
    a1 = r * n + (k + 1) % n
    b0 = (r + 1) * n + (k + r % 2) % n
    b1 = (r + 1) * n + (k + 1 + r % 2) % n
    triangles = np.concatenate([np.column_stack([a0, a1, b0]), np.column_stack([a1, b1, b0])])

    all_nodes = np.arange(n * n_rows)
    ring_bonds = np.column_stack([all_nodes, row * n + (ring + 1) % n])
    bonds = np.concatenate([ring_bonds, np.column_stack([a0, b0]), np.column_stack([a1, b0])])
    bonds = np.sort(bonds, axis=1)
    rest = np.linalg.norm(positions[bonds[:, 1]] - positions[bonds[:, 0]], axis=1)
    return MembraneLattice(
        radius=float(radius), z_bottom=float(z_bottom), z_top=float(z_top), ratio=float(ratio),
        diameter=d, n_around=n, n_rows=n_rows, row_spacing=dz, stretch=dz / dz0, positions=positions,
        row=row, ring=ring, bonds=bonds, rest_lengths=rest, triangles=triangles.astype(np.int64),
        bottom_row=row == 0, top_row=row == n_rows - 1)


def triangle_normals_areas(positions: FloatArray, triangles: IntArray) -> tuple[FloatArray, FloatArray]:
    """Unit normals (T, 3) (right-hand rule on the vertex order) and areas (T,) of triangles."""
    p = np.asarray(positions, dtype=float)
    t = np.asarray(triangles)
    cross = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    double_area = np.linalg.norm(cross, axis=1)
    return cross / double_area[:, None], 0.5 * double_area


def _nodal_sum(values: FloatArray, triangles: IntArray, n_nodes: int) -> FloatArray:
    """Sum of per-triangle vectors (T, 3) onto each of the triangle's 3 vertices -> (N, 3)."""
    index = np.asarray(triangles).ravel()  # vertex-major: triangle j's corners at 3j, 3j+1, 3j+2
    return np.column_stack([np.bincount(index, weights=np.repeat(values[:, c], 3), minlength=n_nodes)
                            for c in range(values.shape[1])])


def vertex_normals(positions: FloatArray, triangles: IntArray) -> FloatArray:
    """Unit vertex normals (N, 3): the area-weighted mean of the adjacent triangles' normals."""
    normals, areas = triangle_normals_areas(positions, triangles)
    acc = _nodal_sum(normals * areas[:, None], np.asarray(triangles), len(positions))
    return acc / np.linalg.norm(acc, axis=1)[:, None]


def _boundary_edges(triangles: IntArray) -> IntArray:
    """Directed edges (E, 2) used by one triangle only, in that triangle's vertex order."""
    t = np.asarray(triangles)
    edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    key = edges.min(axis=1) * (int(t.max()) + 1) + edges.max(axis=1)
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    return edges[counts[inverse] == 1]


def _flux(p0: FloatArray, p1: FloatArray, p2: FloatArray) -> float:
    """Σ of the flux of F = (x, y, 0)/2 (div F = 1) through flat triangles (exact: F is linear)."""
    vector_area = 0.5 * np.cross(p1 - p0, p2 - p0)
    centroid = (p0 + p1 + p2) / 3.0
    return float(0.5 * np.sum(centroid[:, 0] * vector_area[:, 0] + centroid[:, 1] * vector_area[:, 1]))


def enclosed_volume(positions: FloatArray, triangles: IntArray, z_bottom: float, z_top: float,
                    inner_offset: float) -> float:
    """Volume enclosed by the membrane's inner surface and the platen planes z_bottom, z_top.

    Each node is moved ``inner_offset`` (d_m/2 for the sphere membrane) inward along its vertex
    normal; the end-row nodes (on the open boundary of the triangulation) move horizontally
    only, so that their rings stay parallel to the platens. The open boundary edges are
    extruded vertically to the nearer platen plane, and the volume is the flux of
    ``F = (x, y, 0)/2`` (div F = 1) through the offset triangles and the extruded quads; the
    horizontal platen caps carry no flux. Exact for the faceted surface; triangles must be
    outward oriented. For the installed lattice the inner nodes lie on R, so the facets
    under-estimate π R² h by about (2π/n)²/6 (0.04 % at n = 129, 0.4 % at n = 41).
    """
    p = np.asarray(positions, dtype=float)
    t = np.asarray(triangles)
    normals = vertex_normals(p, t)
    edges = _boundary_edges(t)
    on_boundary = np.zeros(len(p), dtype=bool)
    on_boundary[edges.ravel()] = True
    normals[on_boundary, 2] = 0.0
    normals[on_boundary] /= np.linalg.norm(normals[on_boundary], axis=1)[:, None]
    q = p - inner_offset * normals

    volume = _flux(q[t[:, 0]], q[t[:, 1]], q[t[:, 2]])
    u, v = q[edges[:, 0]], q[edges[:, 1]]
    mid_z = 0.5 * (u[:, 2] + v[:, 2])
    plane = np.where(np.abs(mid_z - z_bottom) <= np.abs(mid_z - z_top), z_bottom, z_top)
    u_p, v_p = u.copy(), v.copy()
    u_p[:, 2] = plane
    v_p[:, 2] = plane
    # The face across boundary edge u->v runs v->u: the planar quad (v, u, u', v').
    volume += _flux(v, u, u_p) + _flux(v, u_p, v_p)
    return volume


def triangle_pore_radii(positions: FloatArray, triangles: IntArray, diameter: float) -> FloatArray:
    """Per triangle (T,): radius of the largest sphere passing between its three vertex spheres.

    The farthest point of the triangle from its vertices is the circumcentre (acute triangle,
    distance = circumradius) or the middle of the longest edge (obtuse); the pore radius is that
    distance minus ``diameter/2`` (negative: overlapping spheres, closed pore).
    """
    p = np.asarray(positions, dtype=float)
    t = np.asarray(triangles)
    a = np.linalg.norm(p[t[:, 1]] - p[t[:, 2]], axis=1)
    b = np.linalg.norm(p[t[:, 2]] - p[t[:, 0]], axis=1)
    c = np.linalg.norm(p[t[:, 0]] - p[t[:, 1]], axis=1)
    _, area = triangle_normals_areas(p, t)
    circum = a * b * c / (4.0 * area)
    sides = np.sort(np.column_stack([a, b, c]), axis=1)
    obtuse = sides[:, 2] ** 2 > sides[:, 0] ** 2 + sides[:, 1] ** 2
    reach = np.where(obtuse, 0.5 * sides[:, 2], circum)
    return reach - 0.5 * diameter


def max_pore_radius(lattice: MembraneLattice, positions: FloatArray | None = None) -> float:
    """Radius of the largest sphere that fits through a membrane pore (installed or at
    ``positions``). Flat close packing: (1/√3 − 1/2)·d_m ≈ 0.0774·d_m."""
    p = lattice.positions if positions is None else positions
    return float(np.max(triangle_pore_radii(p, lattice.triangles, lattice.diameter)))


def blocks_grains(lattice: MembraneLattice, d_min: float, positions: FloatArray | None = None) -> bool:
    """True if no grain of diameter ``d_min`` passes any pore: max pore radius < d_min/2."""
    return max_pore_radius(lattice, positions) < 0.5 * d_min


def radius_profile(positions: FloatArray, row: IntArray) -> tuple[FloatArray, FloatArray]:
    """Per row, in row order: the mean z and the mean distance from the axis (membrane shape)."""
    p = np.asarray(positions, dtype=float)
    row = np.asarray(row)
    counts = np.bincount(row)
    z = np.bincount(row, weights=p[:, 2]) / counts
    r = np.bincount(row, weights=np.hypot(p[:, 0], p[:, 1])) / counts
    return z, r


def lattice_modulus(kn: float, ks: float) -> float:
    """The 2-D Young's modulus (N/m) of a triangular lattice of bonds with normal stiffness kn and
    shear stiffness ks (N/m), any spacing: from the lattice's Lamé constants λ = √3 (kn − ks)/4,
    μ = √3 (kn + ks)/4, E_2D = 4μ(λ + μ)/(λ + 2μ) = 2√3 kn (kn + ks)/(3 kn + ks).

    Harmonic bonds (LIGGGHTS, ks = 0) give 2 kn/√3 with ν = 1/3; kn = ks (YADE's cohesive bonds,
    seed 000) gives √3 kn with ν = 0. The membrane's own axial force under an axial strain εa
    then follows compression-shell theory (Henkel & Gilbert 1952): 2π R E_2D εa, i.e. an axial
    stress 4 E_2D εa / D on the sample.

        >>> round(lattice_modulus(500.0, 0.0), 1), round(lattice_modulus(500.0, 500.0), 1)
        (577.4, 866.0)
    """
    return 2.0 * math.sqrt(3.0) * kn * (kn + ks) / (3.0 * kn + ks)
