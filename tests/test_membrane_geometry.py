"""Geometry of the flexible sphere membrane (orchestrator.plan.membrane_lattice): lattice closure, pores,
triangle orientation, seed 000 Eq. 1 nodal forces and the enclosed volume. Pure numpy, fast."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.control.membrane import nodal_pressure_forces
from orchestrator.plan.membrane_lattice import (blocks_grains, enclosed_volume, max_pore_radius, membrane_lattice,
                                   radius_profile, triangle_normals_areas, triangle_pore_radii, vertex_normals)

SMOKE = (0.006, 0.0, 0.024)   # R, z_bottom, z_top of the smoke sample
SEED000 = (0.018, 0.0, 0.080)  # seed 000: 36 x 80 mm
CASES = [(SMOKE, 12.0), (SMOKE, 40.0), (SEED000, 40.0), ((0.010, -0.013, 0.021), 35.0)]
IDS = ["smoke-12", "smoke-40", "seed000-40", "offset-35"]


@pytest.fixture(scope="module", params=CASES, ids=IDS)
def lat(request):
    (radius, zb, zt), ratio = request.param
    return membrane_lattice(radius, zb, zt, ratio)


def radial_unit(positions):
    xy = positions[:, :2]
    return xy / np.linalg.norm(xy, axis=1)[:, None]


def test_counts():
    """N spheres for the smoke sample (ratio 12 and 40) and at seed 000 scale (docstring)."""
    got = {ratio: membrane_lattice(*SMOKE, ratio) for ratio in (12.0, 40.0)}
    assert (got[12.0].n_around, got[12.0].n_rows, got[12.0].n_nodes) == (41, 27, 1107)
    assert (got[40.0].n_around, got[40.0].n_rows, got[40.0].n_nodes) == (129, 92, 11868)
    seed = membrane_lattice(*SEED000)
    assert (seed.n_around, seed.n_rows, seed.n_nodes) == (129, 102, 13158)
    assert seed.diameter == pytest.approx(0.8985e-3, abs=1e-7)
    assert len(seed.positions) == len(seed.row) == len(seed.ring) == seed.n_nodes


def test_ring_closes(lat):
    n, d = lat.n_around, lat.diameter
    assert abs(lat.ratio / lat.effective_ratio - 1) < 1 / n  # d_m adjusted by < 1/n_around
    r = np.hypot(lat.positions[:, 0], lat.positions[:, 1])
    np.testing.assert_allclose(r, lat.radius + d / 2, rtol=1e-13)
    lengths = np.linalg.norm(lat.positions[lat.bonds[:, 1]] - lat.positions[lat.bonds[:, 0]], axis=1)
    np.testing.assert_allclose(lengths, lat.rest_lengths, rtol=1e-12)
    same_row = lat.row[lat.bonds[:, 0]] == lat.row[lat.bonds[:, 1]]
    assert same_row.sum() == lat.n_nodes  # n_around ring bonds per row
    np.testing.assert_allclose(lat.rest_lengths[same_row], d, rtol=1e-12)  # touching, incl. seam
    # diagonal bonds: touching when close packed, longer by at most the row stretch
    diag = lat.rest_lengths[~same_row]
    assert np.all(diag >= d * (1 - 1e-12)) and np.all(diag <= d * lat.stretch * (1 + 1e-12))
    # the seam: ring position n-1 bonded to 0 in every row, with the same length
    seam = {(int(lat.node(r_, 0)), int(lat.node(r_, n - 1))) for r_ in range(lat.n_rows)}
    assert seam <= set(map(tuple, lat.bonds.tolist()))


def test_bond_topology(lat):
    bonds = lat.bonds
    assert np.all(bonds[:, 0] < bonds[:, 1])
    assert len(np.unique(bonds, axis=0)) == len(bonds)
    degree = np.bincount(bonds.ravel(), minlength=lat.n_nodes)
    ends = lat.bottom_row | lat.top_row
    assert np.all(degree[ends] == 4) and np.all(degree[~ends] == 6)
    assert len(bonds) == 3 * lat.n_nodes - 2 * lat.n_around
    # the bonds are exactly the triangles' edges
    t = lat.triangles
    edges = np.unique(np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0)
    np.testing.assert_array_equal(edges, np.unique(bonds, axis=0))
    assert len(t) == 2 * lat.n_around * (lat.n_rows - 1)


def test_rows(lat):
    d = lat.diameter
    z, r = radius_profile(lat.positions, lat.row)
    assert len(z) == lat.n_rows
    assert z[0] == pytest.approx(lat.z_bottom + d / 2, abs=1e-15)
    assert z[-1] == pytest.approx(lat.z_top - d / 2, abs=1e-15)
    np.testing.assert_allclose(np.diff(z), lat.row_spacing, rtol=1e-9)
    np.testing.assert_allclose(r, lat.radius + d / 2, rtol=1e-13)
    assert 1.0 - 1e-12 <= lat.stretch < 1.0 + 1.0 / (lat.n_rows - 1)
    assert lat.row_spacing == pytest.approx(d * math.sqrt(3) / 2 * lat.stretch, rel=2 / lat.n_around ** 2)
    assert lat.bottom_row.sum() == lat.top_row.sum() == lat.n_around
    assert np.all(lat.row[lat.bottom_row] == 0) and np.all(lat.row[lat.top_row] == lat.n_rows - 1)
    # alternate rows shifted by half a spacing
    theta = np.arctan2(lat.positions[:, 1], lat.positions[:, 0])
    shift = np.mod(theta - 2 * np.pi * lat.ring / lat.n_around, 2 * np.pi)
    np.testing.assert_allclose(np.where(lat.row % 2 == 1, shift, 0.0),
                               np.where(lat.row % 2 == 1, np.pi / lat.n_around, 0.0), atol=1e-12)


def test_triangles_outward_and_cover(lat):
    normals, areas = triangle_normals_areas(lat.positions, lat.triangles)
    centroid = lat.positions[lat.triangles].mean(axis=1)
    radial = np.sum(normals[:, :2] * radial_unit(centroid), axis=1)
    assert np.all(radial > 0.99)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-12)
    z, _ = radius_profile(lat.positions, lat.row)
    lateral = 2 * np.pi * (lat.radius + lat.diameter / 2) * (z[-1] - z[0])
    assert areas.sum() == pytest.approx(lateral, rel=0.01)
    vn = vertex_normals(lat.positions, lat.triangles)
    assert np.all(np.sum(vn[:, :2] * radial_unit(lat.positions), axis=1) > 0.99)


def test_pores_block_grains():
    smoke = membrane_lattice(*SMOKE, 12.0)  # d_m ~ 1 mm
    assert smoke.diameter == pytest.approx(1e-3, rel=0.01)
    r_pore = max_pore_radius(smoke)
    flat = (1 / math.sqrt(3) - 0.5) * smoke.diameter  # close-packed plane: 0.0774 d_m
    assert flat <= r_pore < 1.15 * flat  # the row stretch (2.7 %) opens the pores a little
    assert blocks_grains(smoke, 2e-3)
    assert blocks_grains(smoke, smoke.diameter)
    assert blocks_grains(smoke, 1.01 * 2 * r_pore) and not blocks_grains(smoke, 0.99 * 2 * r_pore)
    seed = membrane_lattice(*SEED000, 40.0)
    assert max_pore_radius(seed) < 0.09 * seed.diameter
    assert blocks_grains(seed, 3.2e-3)
    # at 10 % hoop strain the pores open, but 3.2 mm grains still cannot pass
    bulged = seed.positions * np.array([1.1, 1.1, 1.0])
    assert max_pore_radius(seed, bulged) > max_pore_radius(seed)
    assert blocks_grains(seed, 3.2e-3, bulged)


def test_pore_radius_obtuse_triangle():
    p = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 0.5, 0.0]])
    assert triangle_pore_radii(p, np.array([[0, 1, 2]]), 1.0)[0] == pytest.approx(2.0 - 0.5)
    p[2] = [2.0, 2.0 * math.sqrt(3), 0.0]  # equilateral, side 4
    assert triangle_pore_radii(p, np.array([[0, 1, 2]]), 1.0)[0] == pytest.approx(4 / math.sqrt(3) - 0.5)


def test_nodal_pressure_forces(lat):
    p = 120e3
    forces = nodal_pressure_forces(lat.positions, lat.triangles, p)
    _, areas = triangle_normals_areas(lat.positions, lat.triangles)
    total = p * areas.sum()
    inward = -np.sum(forces[:, :2] * radial_unit(lat.positions), axis=1)
    assert np.all(inward > 0)
    assert inward.sum() == pytest.approx(total, rel=(np.pi / lat.n_around) ** 2)
    np.testing.assert_allclose(forces.sum(axis=0), 0.0, atol=1e-12 * total)  # the tube is balanced
    # interior nodes: purely radial (mirror symmetry of their six triangles)
    inner = ~(lat.bottom_row | lat.top_row)
    tangential = forces[inner, :2] - (-inward[inner, None]) * radial_unit(lat.positions[inner])
    assert np.abs(tangential).max() < 1e-9 * inward.max()
    assert np.abs(forces[inner, 2]).max() < 1e-9 * inward.max()
    # each triangle's load is counted once: p * A over the membrane, not 3 p A (seed 000 Eq. 1)
    assert np.linalg.norm(forces, axis=1).sum() == pytest.approx(total, rel=0.01)


def test_volume_undeformed(lat):
    h = lat.z_top - lat.z_bottom
    assert lat.volume() == pytest.approx(np.pi * lat.radius ** 2 * h, rel=0.005)
    # faceting bias: the inner polygon is inscribed in R
    assert lat.volume() < np.pi * lat.radius ** 2 * h
    shifted = lat.positions + np.array([0.0, 0.0, 0.05])
    assert enclosed_volume(shifted, lat.triangles, lat.z_bottom + 0.05, lat.z_top + 0.05,
                           lat.diameter / 2) == pytest.approx(lat.volume(), rel=1e-12)


def offset_volume(rc_of_z, z_first, z_last, z_bottom, z_top, offset, n=20001):
    """Volume of revolution inside the inner offset (by ``offset`` along the normal) of the
    centre surface r = rc(z), closed by vertical cylinders down/up to the platens."""
    zc = np.linspace(z_first, z_last, n)
    rc = rc_of_z(zc)
    slope = np.gradient(rc, zc)
    cos_a = 1 / np.sqrt(1 + slope ** 2)
    r_in = rc - offset * cos_a
    z_in = zc + offset * slope * cos_a
    body = np.pi * np.sum(0.5 * (r_in[1:] ** 2 + r_in[:-1] ** 2) * np.diff(z_in))
    ends = np.pi * ((rc[0] - offset) ** 2 * (z_in[0] - z_bottom)
                    + (rc[-1] - offset) ** 2 * (z_top - z_in[-1]))
    return body + ends


@pytest.mark.parametrize("amplitude, axial", [(0.05, 0.0), (0.12, 0.0), (0.10, 0.15), (-0.04, 0.05)])
def test_volume_bulged(lat, amplitude, axial):
    """A barrel r = (R + d/2)(1 + a sin(π (z − zb)/h)) with the platens closed by ``axial``."""
    zb, h0 = lat.z_bottom, lat.z_top - lat.z_bottom
    h = h0 * (1 - axial)
    zt = zb + h
    rc0 = lat.radius + lat.diameter / 2
    pos = lat.positions.copy()
    pos[:, 2] = zb + (pos[:, 2] - zb) * (1 - axial)
    eps = amplitude * np.sin(np.pi * (pos[:, 2] - zb) / h)
    pos[:, :2] *= (1 + eps)[:, None]

    def rc_of_z(z):
        return rc0 * (1 + amplitude * np.sin(np.pi * (z - zb) / h))

    z_rows, r_rows = radius_profile(pos, lat.row)
    np.testing.assert_allclose(r_rows, rc_of_z(z_rows), rtol=1e-12)
    expected = offset_volume(rc_of_z, z_rows[0], z_rows[-1], zb, zt, lat.diameter / 2)
    assert lat.volume(pos, zb, zt) == pytest.approx(expected, rel=0.005)
    assert enclosed_volume(pos, lat.triangles, zb, zt, lat.diameter / 2) == lat.volume(pos, zb, zt)


def test_lattice_is_read_only(lat):
    with pytest.raises(ValueError):
        lat.positions[0, 0] = 0.0


def test_bad_geometry():
    with pytest.raises(ValueError, match="at least 6"):
        membrane_lattice(0.006, 0.0, 0.024, ratio=0.5)
    with pytest.raises(ValueError, match="two rows"):
        membrane_lattice(0.006, 0.0, 0.0012, ratio=12.0)
    with pytest.raises(ValueError, match="positive"):
        membrane_lattice(0.006, 0.01, 0.0)
