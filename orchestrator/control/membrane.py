"""The membrane's rules, written once for both engines and for the parser.

The standard library and numpy, Python 3.9 syntax: YADE's system Python imports this file from the
run directory (Debian's yade depends on python3-numpy), ctt imports it as
``orchestrator.control.membrane``. The surface rules are vectorised: at seed 000's scale YADE
applies them to 13 158 spheres and 26 000 triangles every control interval.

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

Positions and forces are (x, y, z) rows (sequences or (N, 3) arrays); the membrane's axis is the
z axis.
"""
import math

import numpy as np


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
    """The membrane's inner surface at each sphere (an (N, 3) array): the centre moved towards the
    axis by ``half`` (half a sphere diameter), where the cell pressure meets the grains."""
    c = np.array(centres, dtype=float)
    rho = np.hypot(c[:, 0], c[:, 1])
    c[:, :2] -= half * c[:, :2] / rho[:, None]
    return c


def nodal_pressure_forces(points, triangles, sigma3):
    """Seed 000 Eq. 1 with the 1/3: F_i = -sigma3 Σ_j n_j A_j / 3 over the triangles j at vertex i
    (``points`` the inner surface, ``triangles`` vertex index triples oriented outwards), an (N, 3)
    array pointing inwards for an outward-oriented surface.

    Each triangle's load sigma3 A_j is shared equally by its three vertices. Seed 000 Eq. 1 writes
    F_i = sigma3 Σ n_j A_j without the 1/3: summed over the nodes that counts every triangle three
    times. The forces of a closed tube sum to zero; the total radial force is sigma3 × area."""
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    doubled = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])  # 2 A n of each triangle
    index = t.ravel()  # triangle j's corners at 3j, 3j + 1, 3j + 2
    nodal = np.column_stack([np.bincount(index, weights=np.repeat(doubled[:, k], 3), minlength=len(p))
                             for k in range(3)])
    return nodal * (-sigma3 / 6.0)  # (2 A n) / 2 per triangle, a third to each vertex, inward


def radial_components(vectors, centres):
    """Each vector's component along the inward radial unit vector at its sphere's centre (an (N,)
    array; a positive value pushes the sphere towards the axis)."""
    v = np.asarray(vectors, dtype=float)
    c = np.asarray(centres, dtype=float)
    return -(v[:, 0] * c[:, 0] + v[:, 1] * c[:, 1]) / np.hypot(c[:, 0], c[:, 1])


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
