"""Issue 4: on the same packings, membrane and Lamé-wall runs agree on peak q within 15 % and on
the initial tangent modulus within 25 % (real solvers, smoke sample, five packing seeds per
engine; E50 scatters too much here to compare: per-seed ratios 0.5-2.2).

One packing of 389 grains cannot tell a boundary effect of a few per cent from packing scatter
(per seed, the peak-q ratio spans 0.86-1.19 and the E_i ratio 0.73-1.26), so the criterion is
on the mean ratio membrane / wall over five packings. Each pair is identical up to the
installation of the membrane (``specio.membrane_and_wall``); bench/membrane_vs_wall.py prints
the same figures. The runs live in a folder of the session shared with
tests/test_membrane_engines.py, which checks the membrane itself on seed 7's membrane run."""

from __future__ import annotations

import json
import statistics

import pytest

from .conftest import ENGINE_MARKS, MEMBRANE_RUNS, _shared_runs, membrane_pair

SEEDS = (7, 8, 9, 10, 11)
TOLERANCE = 0.15
#: The initial tangent, fitted on the dense first rows (below about 0.3 % of strain, issue 21),
#: sees the membrane's own compliance: mean membrane / wall ratio 0.81 (YADE) and 0.83 (LIGGGHTS)
#: over the five packings, where the peak agrees within 15 %; the membrane's start of shear is
#: issue 20's.
TOLERANCE_BY_KEY = {"youngs_modulus_initial": 0.25}
ENGINES = [pytest.param(e, marks=[m, pytest.mark.solver]) for e, m in ENGINE_MARKS.items()]


@pytest.mark.parametrize("engine", ENGINES)
def test_membrane_and_lame_wall_agree_on_initial_modulus_and_peak_q(engine, tmp_path_factory):
    from pathlib import Path

    from orchestrator.series.sweep import Member, Series, run_series

    series = Series("membrane-vs-wall", "issue 4: membrane against Lame wall", {}, "product")
    for seed in SEEDS:  # the ten runs in parallel (two workers)
        for member in membrane_pair(engine, seed):
            series.members.append(Member(len(series.members) + 1, {"seed": seed}, member))
    # the runs folder shared with tests/test_membrane_engines.py, whose membrane run is seed 7's here
    runs = _shared_runs(tmp_path_factory, MEMBRANE_RUNS)
    record = json.loads((run_series(series, runs, workers=2, quiet=True) / "series.json").read_text())
    assert all(m["state"] == "finished" for m in record["members"]), record["members"]
    summaries = [json.loads((Path(m["run_dir"]) / "summary.json").read_text()) for m in record["members"]]
    ratios: dict[str, list[float]] = {"youngs_modulus_initial": [], "peak_q": []}
    for membrane, lame in zip(summaries[::2], summaries[1::2]):
        for key in ratios:
            ratios[key].append(membrane[key] / lame[key])
    for key, values in ratios.items():
        assert statistics.mean(values) == pytest.approx(1.0, abs=TOLERANCE_BY_KEY.get(key, TOLERANCE)), (key, values)
