"""How hard generation left the grains packed (issue 19): the overlap statistics of a snapshot and
the warning a run gets when its generation overpacked it."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.analysis.overlap import OVERLAP_WARNING, STRESS_WARNING, overlap_stats
from orchestrator.api import result_warnings


def test_overlaps_are_fractions_of_the_pair_diameter_over_touching_pairs_only():
    # three grains of radius 1 on a line: 0-1 overlap by 0.1 (of 2), 1-2 by 0.3, 0-2 apart
    xyz = np.array([[0.0, 0, 0], [1.9, 0, 0], [3.6, 0, 0]])
    stats = overlap_stats(xyz, np.ones(3))
    assert stats["touching_pairs"] == 2
    assert stats["max_overlap"] == pytest.approx(0.15) and stats["mean_overlap"] == pytest.approx(0.10)
    assert overlap_stats(xyz * 10, np.ones(3))["touching_pairs"] == 0


def test_a_periodic_cell_counts_the_overlap_across_its_faces():
    xyz = np.array([[0.05, 0.5, 0.5], [0.95, 0.5, 0.5]])  # 0.1 apart through the face x = 0
    stats = overlap_stats(xyz, np.full(2, 0.075), cell=(1.0, 1.0, 1.0))
    assert stats["max_overlap"] == pytest.approx((0.15 - 0.1) / 0.15)
    assert overlap_stats(xyz, np.full(2, 0.075))["touching_pairs"] == 0


@pytest.mark.parametrize("overlap, pressed, warned", [(0.01, 1.0, False), (OVERLAP_WARNING * 1.2, 1.0, True),
                                                      (0.011, 40.6, True), (0.0, STRESS_WARNING * 0.9, False)])
def test_an_overpacked_generation_is_warned_about(overlap, pressed, warned):
    lines = result_warnings({"generation_max_overlap": overlap, "generation_stress_ratio": pressed})
    assert any(line.startswith("CTT_WARNING generation:") for line in lines) is warned
