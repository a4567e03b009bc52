"""Grain-scale analysis (orchestrator.analysis.grains): hand-built cases, lattices, and one real run per engine."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pandas as pd
import pytest

from orchestrator.analysis import grains
from orchestrator.analysis.grains import (auvinet_bouvard_std, coordination_numbers, fabric_deviator, fabric_ratio,
                                 fabric_tensor, grain_analysis, linear_fit, max_contact_forces, measuring_cube,
                                 monte_carlo_porosity, strong_contacts)

SC_POROSITY = 1 - math.pi / 6  # simple cubic packing of touching spheres
HAS_SCIPY = grains.cKDTree is not None
LOCATORS = [pytest.param(True, marks=pytest.mark.skipif(not HAS_SCIPY, reason="scipy not installed"), id="kdtree"),
            pytest.param(False, id="numpy-grid")]


def lattice(n: int | tuple[int, int, int], d: float = 2e-3) -> pd.DataFrame:
    """Touching spheres of diameter d on a simple cubic lattice, centres at (i + 1/2) d."""
    shape = (n, n, n) if isinstance(n, int) else n
    idx = np.array(list(itertools.product(*(range(k) for k in shape))), dtype=float)
    xyz = (idx + 0.5) * d
    return pd.DataFrame({"id": np.arange(1, len(xyz) + 1), "x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2],
                         "radius": 0.5 * d})


def contacts_frame(fn, ft=None, step=None, normals=None) -> pd.DataFrame:
    fn = np.asarray(fn, float)
    ft = np.zeros_like(fn) if ft is None else np.asarray(ft, float)
    n = np.tile([0.0, 0.0, 1.0], (len(fn), 1)) if normals is None else np.asarray(normals, float)
    frame = pd.DataFrame({"id1": np.arange(len(fn)), "id2": np.arange(len(fn)) + 100,
                          "fnx": fn * n[:, 0], "fny": fn * n[:, 1], "fnz": fn * n[:, 2],
                          "ftx": ft, "fty": 0.0, "ftz": 0.0, "nx": n[:, 0], "ny": n[:, 1], "nz": n[:, 2]})
    frame["fx"], frame["fy"], frame["fz"] = (frame[f"fn{a}"] + frame[f"ft{a}"] for a in "xyz")
    if step is not None:
        frame.insert(0, "step", step)
    return frame


# --------------------------------------------------------------------------- fabric


def test_fabric_tensor_of_isotropic_normals_is_a_third_of_identity():
    normals = np.random.default_rng(1).normal(size=(200_000, 3))  # normalized inside
    h = fabric_tensor(normals)
    assert np.allclose(h, np.eye(3) / 3, atol=4e-3)
    assert np.trace(h) == pytest.approx(1.0)
    assert abs(fabric_ratio(h)) < 0.02 and abs(fabric_deviator(h)) < 4e-3


def test_fabric_tensor_by_hand():
    normals = [[1, 0, 0], [0, 0, 1], [0, 0, -2], [1, 1, 0]]  # lengths other than 1 are normalized
    expected = np.array([[1.5, 0.5, 0], [0.5, 0.5, 0], [0, 0, 2]]) / 4
    h = fabric_tensor(normals)
    assert np.allclose(h, expected)
    assert fabric_ratio(h) == pytest.approx((0.5 - 0.25) / 0.25)
    assert fabric_deviator(h) == pytest.approx(0.25)
    # weights: only the z normals count
    assert np.allclose(fabric_tensor(normals, weights=[0, 1, 3, 0]), np.diag([0.0, 0.0, 1.0]))
    assert np.isnan(fabric_tensor(np.zeros((0, 3)))).all()


def test_strong_contacts_by_hand():
    # |fn| = 1, 2, 3, 4: RMS = sqrt(30/4) = 2.74 -> the last two are strong
    # with |ft| = 3 on the second contact, |f| = 1, 3.61, 3, 4: RMS = sqrt(39/4) = 3.12 -> 2nd and 4th
    frame = contacts_frame([1, 2, 3, 4], ft=[0, 3, 0, 0])
    assert strong_contacts(frame).tolist() == [False, False, True, True]
    assert strong_contacts(frame, "total").tolist() == [False, True, False, True]
    assert grains.rms_force(frame) == pytest.approx(math.sqrt(7.5))
    # the threshold is per step: the same forces scaled by 10 at another step select the same contacts
    both = pd.concat([contacts_frame([1, 2, 3, 4], step=10), contacts_frame([10, 20, 30, 40], step=20)],
                     ignore_index=True)
    assert strong_contacts(both).tolist() == [False, False, True, True] * 2


def test_linear_fit_and_eq11_slope():
    x = np.array([0.0, 0.2, 0.5, 1.0, np.nan])
    fit = linear_fit(x, 2 * x + 1)
    assert (fit["slope"], fit["intercept"], fit["r2"], fit["n"]) == pytest.approx((2, 1, 1, 4))
    assert linear_fit(x, 1.35 * x)["slope_through_origin"] == pytest.approx(1.35)
    assert math.isnan(linear_fit([1.0], [2.0])["slope"])


# --------------------------------------------------------------------------- contacts


def test_coordination_numbers_by_hand():
    contacts = pd.DataFrame({"id1": [1, 2, 3, 3], "id2": [2, 3, 1, 4]})
    out = coordination_numbers(contacts, [1, 2, 3, 4, 5])  # contacts per grain: 2, 2, 3, 1, 0
    assert out["coordination"] == pytest.approx(8 / 5)
    assert out["mechanical_coordination"] == pytest.approx((8 - 1) / (5 - 2))
    assert out["n_rattlers"] == 2


def test_max_contact_forces_by_hand():
    frame = contacts_frame([1.0, 5.0, 2.0], ft=[0.5, -0.2, 0.1])
    assert max_contact_forces(frame) == pytest.approx({"max_normal_force": 5.0, "max_tangential_force": 0.5})


# --------------------------------------------------------------------------- porosity


@pytest.mark.parametrize("use_scipy", LOCATORS)
@pytest.mark.parametrize("centre, edge", [((6e-3, 6e-3, 6e-3), 8e-3),  # cube on the lattice cells
                                          ((6.274e-3, 5.742e-3, 6.1e-3), 6e-3)])  # shifted: off-lattice
def test_monte_carlo_porosity_of_simple_cubic_lattice(use_scipy, centre, edge):
    # any cube whose edge is a whole number of lattice spacings holds exactly π/6 of solid
    n, se = monte_carlo_porosity(lattice(6), centre, edge, n_points=200_000, rng=3, use_scipy=use_scipy)
    assert se == pytest.approx(math.sqrt(n * (1 - n) / 200_000))
    assert abs(n - SC_POROSITY) < 3 * se


def test_locators_agree_with_brute_force_for_mixed_sizes():
    rng = np.random.default_rng(5)
    spheres = pd.DataFrame(rng.uniform(0, 1e-2, (60, 3)), columns=["x", "y", "z"])
    spheres["radius"] = rng.uniform(2e-4, 1.5e-3, 60)
    centre, edge, n_points = (5e-3, 5e-3, 5e-3), 8e-3, 20_000
    points = np.asarray(centre) - edge / 2 + edge * np.random.default_rng(9).random((n_points, 3))
    d2 = ((points[:, None, :] - spheres[["x", "y", "z"]].to_numpy()[None]) ** 2).sum(axis=2)
    expected = 1 - np.any(d2 < spheres["radius"].to_numpy() ** 2, axis=1).mean()
    for use_scipy in ([True, False] if HAS_SCIPY else [False]):
        for chunk in (1 << 19, 7_000):  # chunked draws continue the same random stream
            n, _ = monte_carlo_porosity(spheres, centre, edge, n_points, rng=9, chunk=chunk, use_scipy=use_scipy)
            assert n == pytest.approx(expected, abs=1e-12)
    assert monte_carlo_porosity(spheres, (1, 1, 1), 1e-3, 1000, rng=0) == (1.0, 0.0)  # no grain near


def test_auvinet_bouvard_reproduces_seed000_table3():
    d = 3.2e-3  # seed 000's steel balls; a = 4.5 d
    assert auvinet_bouvard_std(0.4006, 4.5 * d, d) == pytest.approx(9.33e-3, rel=5e-3)
    assert auvinet_bouvard_std(0.4046, 4.5 * d, [d, d]) == pytest.approx(9.55e-3, rel=5e-3)
    assert auvinet_bouvard_std(0.4, 9 * d, d) < auvinet_bouvard_std(0.4, 4.5 * d, d)  # bigger cube, less spread


def test_measuring_cube_is_central_and_fits_the_sample():
    centre, edge = measuring_cube(lattice(6, d=1.0))
    assert np.allclose(centre, 3.0) and edge == pytest.approx(4.5)
    centre, edge = measuring_cube(lattice((3, 3, 10), d=1.0))  # narrow column: the cube shrinks
    assert np.allclose(centre, [1.5, 1.5, 5.0]) and edge == pytest.approx(math.sqrt(2) * (math.sqrt(2) + 0.5 - 0.5))


# --------------------------------------------------------------------------- whole analysis


def test_analyse_snapshots_on_synthetic_frames_is_json_safe():
    grains_ = lattice(4)
    particles = pd.concat([grains_.assign(step=s) for s in (100, 200)], ignore_index=True)
    xyz = grains_[["x", "y", "z"]].to_numpy()
    dist = np.linalg.norm(xyz[:, None] - xyz[None], axis=2)
    pairs = np.argwhere(np.triu(np.isclose(dist, 2e-3), 1))  # touching neighbours
    normals = (xyz[pairs[:, 1]] - xyz[pairs[:, 0]]) / 2e-3
    frames = []
    # step 100: equal forces, so none is above the RMS; step 200: |fn| = 3 along z, 2.5 along x, 1 along y
    for step, fz, fx in ((100, 1.0, 1.0), (200, 3.0, 2.5)):
        fn = np.select([np.abs(normals[:, 2]) > 0.5, np.abs(normals[:, 0]) > 0.5], [fz, fx], 1.0)
        c = contacts_frame(fn, step=step, normals=normals)
        c["id1"], c["id2"] = pairs[:, 0] + 1, pairs[:, 1] + 1
        frames.append(c)
    table = pd.DataFrame({"step": [50, 100, 200], "stage": ["isotropic", "shear", "shear"],
                          "eps_a": [0, 0, 0.01], "q": [0, 0, 5e4], "p": [1e5, 1e5, 1.2e5],
                          "sigma_r": [1e5] * 3, "porosity": [0.5] * 3})
    out = grains.analyse_snapshots(particles, pd.concat(frames, ignore_index=True), table, n_points=20_000)
    json.dumps(out, allow_nan=False)
    first, last = out["snapshots"]
    assert first["coordination"] == pytest.approx(2 * len(pairs) / 64)
    assert first["n_strong"] == 0 and first["fabric_ratio"] is None  # all forces equal: nothing above RMS
    # strong at step 200: the z and x contacts (RMS = sqrt((9 + 6.25 + 1)/3) = 2.33), equally many
    assert last["n_strong"] == 2 * len(pairs) // 3
    assert (last["H_xx"], last["H_yy"], last["H_zz"]) == pytest.approx((0.5, 0.0, 0.5))
    assert last["fabric_ratio"] == pytest.approx(1.0) and last["fabric_deviator"] == pytest.approx(0.25)
    assert last["max_normal_force"] == pytest.approx(3.0) and last["sigma_d"] == pytest.approx(0.5)
    assert first["mc_porosity"] == pytest.approx(SC_POROSITY, abs=0.02)
    assert out["end_of_test"]["step"] == 200


@pytest.mark.solver
def test_grain_analysis_of_a_real_run(engine_run):
    result = grain_analysis(engine_run.path, n_points=200_000)
    json.dumps(result, allow_nan=False)
    snaps = pd.DataFrame(result["snapshots"])
    table = pd.read_csv(engine_run.path / "results.csv")
    start = table[table["stage"] == "shear"].iloc[0]
    first = snaps.iloc[0]
    assert first["step"] == start["step"] and abs(first["eps_a"]) < 1e-9

    # Central cube vs the table: the table's porosity is the whole sample, 1 - V_solid/(π R² h),
    # which includes the loose layers against the lateral wall and the platens (the smoke sample is
    # only 6 grains across, so about 30 % of its volume lies within d/2 of the wall). The central
    # cube is denser: measured 0.045-0.050 below the table, so a 0.05 bound would be flaky. We
    # require the sign and a 0.08 bound ...
    assert 0 < start["porosity"] - first["mc_porosity"] < 0.08
    assert 0.3 < first["mc_porosity"] < 0.45
    # ... and check the Monte Carlo itself against the table exactly: a cube holding the whole
    # sample gives V_solid, hence the table's porosity within 3 of its own standard errors.
    particles = grains.read_snapshot_positions(engine_run.path, int(start["step"]))
    centre, _ = measuring_cube(particles)
    side = 1.01 * float(start["height"])
    n_box, se_box = monte_carlo_porosity(particles, centre, side, n_points=200_000, rng=1)
    volume = math.pi * start["wall_radius"] ** 2 * start["height"]
    n_sample = 1 - (1 - n_box) * side**3 / volume
    assert abs(n_sample - start["porosity"]) < 3 * se_box * side**3 / volume

    with_contacts = snaps[snaps["coordination"].notna()]
    assert len(with_contacts) >= 4
    assert with_contacts["coordination"].between(3, 8).all()
    assert (with_contacts["mechanical_coordination"] >= with_contacts["coordination"]).all()
    # contact normals turn towards the axis (compression) during shear
    assert with_contacts["fabric_ratio"].iloc[-1] > with_contacts["fabric_ratio"].iloc[0] > -0.5
    assert with_contacts["fabric_deviator"].iloc[-1] > with_contacts["fabric_deviator"].iloc[0]
    assert result["fit_sigma_d"]["slope"] > 0 and result["fit_sigma_d"]["r2"] > 0.5
    end = result["end_of_test"]
    assert end["step"] == snaps["step"].max()
    assert end["max_normal_force"] > end["max_tangential_force"] > 0
