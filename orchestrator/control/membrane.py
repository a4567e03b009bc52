"""The membrane's rules, written once for both engines and for the parser.

Standard library only, Python 3.9 syntax: YADE's system Python imports this file from the run
directory, ctt imports it as ``orchestrator.control.membrane``.

- The cell pressure on the membrane (seed 000 §3, Eq. 1): :func:`nodal_pressure_forces` is the
  exact rule on the triangles of the inner surface, a third of each triangle's force to each
  vertex (YADE applies it every control interval); :func:`radial_pressure_load` its atom-style
  approximation, a radial force per free sphere (LIGGGHTS' ``fix addforce v_mfx v_mfy``; the
  parser measures its error against the exact rule), with :func:`pressure_coefficient` the part
  the LIGGGHTS deck writes out.
- The "settled" criterion of the membrane stage (spec ``boundary.equilibration_tolerance``):
  the membrane's net radial force (settling drag left out) over the cell-pressure load on it,
  below the tolerance, and its inner radius no longer creeping (:func:`radial_unbalance`,
  :func:`membrane_unbalance`, :func:`membrane_settled`; LIGGGHTS' ``abs(c_mfr/c_mpr)`` and
  ``abs(c_mrho-v_mrp)``).
- :func:`free_height`: the part of the height whose pressure the free rows carry (the table's σr).

Positions and forces are (x, y, z) sequences; the membrane's axis is the z axis.
"""
import math


def pressure_coefficient(n_around):
    """2 sin(π/n): the chord of one sphere's share of a ring of ``n_around`` spheres over its radius."""
    return 2.0 * math.sin(math.pi / n_around)


def radial_pressure_load(inner_rho, n_around, row_rise, sigma3):
    """Inward radial load (N) the cell pressure puts on each free membrane sphere: sigma3 times the
    chord 2 sin(π/n) ρ_inner times the row spacing ``row_rise`` (m).

    ``inner_rho`` is the radius of the membrane's inner surface (sphere centre radius minus half a
    diameter): a float, a numpy array (plain arithmetic, so it broadcasts elementwise) or a list or
    tuple of floats (then a list is returned)."""
    c = sigma3 * pressure_coefficient(n_around) * row_rise
    if isinstance(inner_rho, (list, tuple)):
        return [c * float(r) for r in inner_rho]
    return c * inner_rho


def axial_radius(point):
    """Distance of a point from the z axis."""
    return math.hypot(point[0], point[1])


def inner_points(centres, half):
    """The membrane's inner surface at each sphere: the centre moved towards the axis by ``half``
    (half a sphere diameter), where the cell pressure meets the grains."""
    out = []
    for c in centres:
        rho = axial_radius(c)
        out.append((c[0] - half * c[0] / rho, c[1] - half * c[1] / rho, c[2]))
    return out


def nodal_pressure_forces(points, triangles, sigma3):
    """Seed 000 Eq. 1 with the 1/3: F_i = -sigma3 Σ_j n_j A_j / 3 over the triangles j at vertex i
    (``points`` the inner surface, ``triangles`` vertex index triples oriented outwards); a list
    of (fx, fy, fz), pointing inwards for an outward-oriented surface."""
    nodal = [[0.0, 0.0, 0.0] for _ in points]
    doubled = []  # 2 A n of each triangle
    for i, j, k in triangles:
        p0, p1, p2 = points[i], points[j], points[k]
        a = (p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2])
        b = (p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2])
        doubled.append((a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]))
    for corner in range(3):  # one corner at a time, the triangles in order
        for tri, n in zip(triangles, doubled):
            node = nodal[tri[corner]]
            node[0] += n[0]
            node[1] += n[1]
            node[2] += n[2]
    factor = -sigma3 / 6.0  # (2 A n) / 2 per triangle, a third to each vertex, inward
    return [(f[0] * factor, f[1] * factor, f[2] * factor) for f in nodal]


def radial_components(vectors, centres):
    """Each vector's component along the inward radial unit vector at its sphere's centre (a
    positive value pushes the sphere towards the axis)."""
    return [-(v[0] * c[0] + v[1] * c[1]) / axial_radius(c) for v, c in zip(vectors, centres)]


def radial_unbalance(centres, forces, velocities, drag):
    """The net outward radial force on the given membrane spheres (N): each sphere's resultant
    force with the settling drag ``-drag v`` added back (a membrane moving at its drag-limited
    speed is not in equilibrium), projected on the outward radial unit vector (LIGGGHTS ``c_mfr``)."""
    total = 0.0
    for c, f, v in zip(centres, forces, velocities):
        rho = math.sqrt(c[0] * c[0] + c[1] * c[1]) + 1.0e-300
        total += ((f[0] + drag * v[0]) * c[0] + (f[1] + drag * v[1]) * c[1]) / rho
    return total


def membrane_unbalance(radial_unbalanced, pressure_load):
    """|net radial force on the free membrane spheres| over the cell-pressure load on them
    (LIGGGHTS ``abs(c_mfr/c_mpr)``); inf without load."""
    if pressure_load == 0.0:
        return float("inf")
    return abs(radial_unbalanced / pressure_load)


def membrane_settled(radial_unbalanced, pressure_load, tolerance, radius_change=0.0, creep_limit=float("inf")):
    """The membrane's "settled" criterion: its radial unbalance ratio below ``tolerance`` and its
    inner radius changed by less than ``creep_limit`` (m) over the last control interval (a
    membrane can balance its load while still creeping into the sample)."""
    return membrane_unbalance(radial_unbalanced, pressure_load) < tolerance and abs(radius_change) < creep_limit


def free_height(height, diameter, n_rows):
    """The height of the membrane's free rows' share of the inner surface (m): ``n_rows`` - 2 row
    spacings of (h - d)/(n_rows - 1), the end rows' halves of the first and last spacing left to
    the rows held at the platens. The table's σr is the grains' radial force on the free rows over
    2π R times this height."""
    return (n_rows - 2) * (height - diameter) / (n_rows - 1)
