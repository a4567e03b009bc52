"""ctt compare: the measured-data reader, the misfit, and a report on two real runs."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from orchestrator.cli.main import main
from orchestrator.report.compare import MISFIT_COLUMNS, build_report, load_runs, misfit
from orchestrator.core.errors import SpecError
from orchestrator.analysis.measured import MeasuredData, MeasuredDataError, read_measured
from orchestrator.parse.table import CANONICAL_COLUMNS

from .conftest import SMOKE, needs_liggghts

DATA = Path(__file__).resolve().parent / "data"
DENSE = DATA / "measured_dense_sand.csv"
FIGURES = ("q_eps_a.png", "eps_v_eps_a.png", "sigma_r_eps_a.png", "porosity_eps_a.png")


# --------------------------------------------------------------------------- measured reader


def test_reader_converts_kpa_and_percent_to_si():
    m = read_measured(DENSE)
    assert m.units == {"eps_a": "%", "q": "kPa", "eps_v": "%", "sigma3": "kPa"}
    assert len(m.eps_a) == 17
    assert m.eps_a[1] == pytest.approx(0.005) and m.eps_a[-1] == pytest.approx(0.08)
    assert m.q[1] == pytest.approx(35.14e3) and m.q[-1] == pytest.approx(100.0e3)
    assert m.eps_v[3] == pytest.approx(0.0025) and m.eps_v[-1] == pytest.approx(-0.017)  # contraction +
    assert m.sigma3[0] == pytest.approx(99.7e3)
    assert m.peak_q == pytest.approx(115.0e3) and m.eps_a_at_peak == pytest.approx(0.03)


def test_reader_minimal_file_mpa_fraction_any_order_and_case():
    m = read_measured(DATA / "measured_minimal.csv")
    np.testing.assert_allclose(m.eps_a, [0.0, 0.01, 0.02, 0.03])
    np.testing.assert_allclose(m.q, [0.0, 50e3, 80e3, 90e3])
    assert m.eps_v is None and m.sigma3 is None


BAD = [
    ("measured_bad_no_unit.csv", ["line 1, column 1 'eps_a'", "no unit in [brackets]", "'eps_a [%]'"]),
    ("measured_bad_unknown_unit.csv", ["column q", "unit [psi]", "allowed: [Pa], [kPa], [MPa]"]),
    ("measured_bad_strain_unit.csv", ["column eps_a", "unit [kPa]", "allowed: [-], [%]"]),
    ("measured_bad_missing_q.csv", ["column q", "required column is missing"]),
    ("measured_bad_unknown_column.csv", ["'epsv [%]'", "unknown column", "eps_a, q, eps_v, sigma3"]),
    ("measured_bad_not_increasing.csv", ["line 5, column eps_a", "0.4", "strictly increasing"]),
    ("measured_bad_not_a_number.csv", ["line 4, column q", "'n/a' is not a number", "[kPa]"]),
    ("measured_bad_short_row.csv", ["line 3", "2 values", "allowed: 3"]),
    ("measured_bad_one_row.csv", ["1 data row", "at least 2"]),
    ("measured_does_not_exist.csv", ["no such file"]),
]


@pytest.mark.parametrize("name,expected", BAD, ids=[b[0] for b in BAD])
def test_reader_bad_file_gives_one_clear_line(name, expected):
    with pytest.raises(MeasuredDataError) as info:
        read_measured(DATA / name)
    assert isinstance(info.value, SpecError)
    assert len(info.value.lines) == 1 and "\n" not in info.value.lines[0]
    line = info.value.lines[0]
    assert line.startswith(f"{DATA / name}: ")
    for part in expected:
        assert part in line, (part, line)
    assert "allowed" in line or "required" in line


def test_cli_bad_measured_file_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "report"
    code = main(["compare", str(tmp_path / "run-a"), "--measured", str(DATA / "measured_bad_unknown_unit.csv"),
                 "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "unit [psi]" in err[0]
    assert not out.exists()


# --------------------------------------------------------------------------- synthetic runs


def _synthetic_run(root: Path, name: str, *, slope: float, seed: int = 7, friction: float = 0.3,
                   eps_start: float = 0.01, engine: str = "liggghts") -> Path:
    """A run directory with a linear shear curve q = slope·εa, εv = 0.1·εa (two isotropic rows first)."""
    path = root / name
    path.mkdir(parents=True)
    eps = np.linspace(eps_start, 0.10, 10)
    rows = []
    for i, (stage, e) in enumerate([("isotropic", 0.0), ("isotropic", 0.0)] + [("shear", e) for e in eps]):
        q = 9.9e9 if stage == "isotropic" else slope * e  # absurd isotropic q: must never be used
        sigma_r = 1.0e5
        rows.append({
            "step": 100 * i, "time": 1e-3 * i, "eps_a": e, "eps_r": 0.0, "eps_v": 0.1 * e,
            "sigma_a": sigma_r + q, "sigma_r": sigma_r, "q": q, "p": sigma_r + q / 3, "stress_ratio": 1 + q / sigma_r,
            "porosity": 0.40 - 0.1 * e, "void_ratio": 0.0, "coordination": 4.0, "inertia_number": 1e-3,
            "unbalanced": 0.01, "wall_radius": 0.006, "height": 0.024 * (1 - e), "stage": stage,
        })
    pd.DataFrame(rows, columns=CANONICAL_COLUMNS).to_csv(path / "results.csv", index=False)
    spec = {"name": name, "engine": engine, "seed": seed,
            "particles": {"psd": [{"diameter": 0.002, "fraction": 1.0}]}, "contact": {"friction": friction}}
    (path / "spec.yaml").write_text(yaml.safe_dump(spec, sort_keys=False))
    (path / "status.json").write_text(json.dumps({"state": "finished", "engine": engine, "solver_version": "X 1.0",
                                                  "spec_hash": name[-8:], "np": 1}))
    return path


def test_misfit_of_a_linear_curve_against_a_measured_line(tmp_path):
    # run: q = 1e6·εa on εa in [0.01, 0.10]; measured: q = 9e5·εa at 0, 0.025, 0.05, 0.08, 0.12
    (run,) = load_runs([_synthetic_run(tmp_path, "lin", slope=1.0e6)])
    eps = np.array([0.0, 0.025, 0.05, 0.08, 0.12])
    measured = MeasuredData(path=Path("line.csv"), eps_a=eps, q=9.0e5 * eps, eps_v=0.1 * eps + 0.001,
                            sigma3=np.full(5, 1.0e5))
    row = misfit(run, measured)
    assert row["n_points"] == 3  # 0 and 0.12 are outside the common range [0.01, 0.10]
    assert row["eps_a_min"] == pytest.approx(0.01) and row["eps_a_max"] == pytest.approx(0.10)
    # residuals (1e6 - 9e5)·εa = 2500, 5000, 8000 Pa
    assert row["rms_q"] == pytest.approx(math.sqrt((2500 ** 2 + 5000 ** 2 + 8000 ** 2) / 3))
    assert row["rms_q_rel"] == pytest.approx(row["rms_q"] / 108e3)
    assert row["rms_eps_v"] == pytest.approx(0.001)
    # peaks of the whole curves: run 1e5 at 0.10, measured 1.08e5 at 0.12
    assert row["peak_q_run"] == pytest.approx(1.0e5) and row["peak_q_measured"] == pytest.approx(1.08e5)
    assert row["peak_q_error"] == pytest.approx(-8.0e3)
    assert row["peak_q_rel_error"] == pytest.approx(-8.0e3 / 1.08e5)
    assert row["eps_a_at_peak_error"] == pytest.approx(-0.02)
    assert row["sigma_r_mean_run"] == pytest.approx(1.0e5) and row["sigma3_mean_measured"] == pytest.approx(1.0e5)
    assert set(row) == set(MISFIT_COLUMNS)


def test_misfit_without_eps_v_or_overlap(tmp_path):
    (run,) = load_runs([_synthetic_run(tmp_path, "lin", slope=1.0e6)])
    far = MeasuredData(path=Path("far.csv"), eps_a=np.array([0.2, 0.3]), q=np.array([1.0, 2.0]))
    row = misfit(run, far)
    assert row["n_points"] == 0 and math.isnan(row["rms_q"]) and math.isnan(row["rms_eps_v"])
    assert math.isnan(row["sigma3_mean_measured"])


def test_report_on_synthetic_runs(tmp_path):
    a = _synthetic_run(tmp_path / "runs", "soft-00000001", slope=1.0e6)
    b = _synthetic_run(tmp_path / "runs", "stiff-00000002", slope=1.5e6, seed=8, friction=0.5, engine="yade")
    out = tmp_path / "cmp"
    report = build_report([a, b], [DATA / "measured_minimal.csv"], out)
    labels = ["soft-00000001 (liggghts)", "stiff-00000002 (yade)"]
    assert [r["label"] for r in report["runs"]] == labels and report["reference"] == labels[0]
    peak = {r["run"]: r for r in report["metrics"] if r["metric"] == "peak_q"}
    assert peak[labels[0]]["value"] == pytest.approx(1.0e5) and peak[labels[0]]["abs_diff"] == 0
    assert peak[labels[1]]["abs_diff"] == pytest.approx(0.5e5) and peak[labels[1]]["rel_diff"] == pytest.approx(0.5)
    diffs = {d["key"]: d["values"] for d in report["spec_differences"]}
    assert diffs == {"name": ["soft-00000001", "stiff-00000002"], "engine": ["liggghts", "yade"],
                     "seed": [7, 8], "contact.friction": [0.3, 0.5]}
    assert [m["run"] for m in report["misfit"]] == labels
    def no_nan(token):
        raise AssertionError(f"report.json holds {token}; strict JSON has none")

    on_disk = json.loads((out / "report.json").read_text(), parse_constant=no_nan)
    assert on_disk["misfit"][0]["rms_eps_v"] is None  # not measured: null, not NaN
    assert (out / "metrics.csv").is_file() and len(pd.read_csv(out / "misfit.csv")) == 2
    html = (out / "report.html").read_text()
    for name in FIGURES:
        assert (out / name).stat().st_size > 1000 and f'src="{name}"' in html
    assert "stiff-00000002 (yade)" in html and "contact.friction" in html and "X 1.0" in html


def test_reference_option_puts_the_named_run_first_whatever_the_order(tmp_path, capsys):
    a = _synthetic_run(tmp_path / "runs", "soft-00000001", slope=1.0e6)
    b = _synthetic_run(tmp_path / "runs", "stiff-00000002", slope=1.5e6, seed=8)
    out = tmp_path / "cmp"
    assert main(["compare", str(a), str(b), "--reference", str(b), "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["reference"] == "stiff-00000002 (liggghts)"
    assert [r["label"] for r in report["runs"]] == ["stiff-00000002 (liggghts)", "soft-00000001 (liggghts)"]
    peak = {r["run"]: r for r in report["metrics"] if r["metric"] == "peak_q"}
    assert peak["soft-00000001 (liggghts)"]["abs_diff"] == pytest.approx(-0.5e5)
    # a reference not among the listed runs is added to them
    assert main(["compare", str(a), "--reference", str(b), "--out", str(tmp_path / "cmp2")]) == 0
    assert len(json.loads((tmp_path / "cmp2" / "report.json").read_text())["runs"]) == 2


def test_missing_run_directory_is_one_line(tmp_path):
    with pytest.raises(SpecError) as info:
        build_report([tmp_path / "nope"], [], tmp_path / "out")
    assert len(info.value.lines) == 1 and "no such directory" in info.value.lines[0]


# --------------------------------------------------------------------------- two real runs


@pytest.fixture(scope="module")
def second_run(tmp_path_factory):
    """The smoke test with another seed and a shorter shear (6 %): a second real LIGGGHTS run."""
    from orchestrator.api import run_spec

    text = SMOKE.read_text()
    assert "seed: 7\n" in text and "target_axial_strain: 0.10\n" in text
    text = text.replace("seed: 7\n", "seed: 8\n").replace("target_axial_strain: 0.10\n", "target_axial_strain: 0.06\n")
    folder = tmp_path_factory.mktemp("second")
    (folder / "smoke8.yaml").write_text(text)
    return run_spec(folder / "smoke8.yaml", folder / "runs", quiet=True)


def _recomputed(run_path: Path) -> dict[str, float]:
    table = pd.read_csv(run_path / "results.csv")
    shear = table[table["stage"] == "shear"]
    i = shear["q"].to_numpy().argmax()
    return {
        "peak_q": shear["q"].max(), "eps_a_at_peak": shear["eps_a"].to_numpy()[i],
        "q_final": shear["q"].to_numpy()[-1], "eps_a_final": shear["eps_a"].to_numpy()[-1],
        "eps_v_final": shear["eps_v"].to_numpy()[-1], "max_contraction_eps_v": shear["eps_v"].max(),
        "porosity_initial": shear["porosity"].to_numpy()[0], "porosity_final": shear["porosity"].to_numpy()[-1],
        "sigma_r_mean": shear["sigma_r"].mean(),
        "stress_ratio_at_peak": shear["sigma_a"].to_numpy()[i] / shear["sigma_r"].to_numpy()[i],
    }


@pytest.mark.solver
@needs_liggghts
def test_compare_two_real_runs(smoke_run, second_run, tmp_path, capsys):
    out = tmp_path / "report"
    code = main(["compare", str(smoke_run.path), str(second_run.path), "--measured", str(DENSE), "--out", str(out)])
    assert code == 0
    assert f"report: {out / 'report.html'}" in capsys.readouterr().out
    report = json.loads((out / "report.json").read_text())
    names = [smoke_run.path.name, second_run.path.name]
    labels = [f"{n} (liggghts)" for n in names]
    assert [r["label"] for r in report["runs"]] == labels
    assert all("3.8.0" in r["solver_version"] and r["engine"] == "liggghts" for r in report["runs"])

    # metrics: equal to the numbers recomputed from each run's results.csv, differences vs the first
    metrics = pd.read_csv(out / "metrics.csv")
    expected = [_recomputed(smoke_run.path), _recomputed(second_run.path)]
    for label, exp in zip(labels, expected):
        for key, value in exp.items():
            row = metrics[(metrics["run"] == label) & (metrics["metric"] == key)]
            assert len(row) == 1, key
            assert row["value"].iloc[0] == pytest.approx(value, rel=1e-12), (label, key)
            assert row["reference_value"].iloc[0] == pytest.approx(expected[0][key], rel=1e-12)
            assert row["abs_diff"].iloc[0] == pytest.approx(value - expected[0][key], rel=1e-9, abs=1e-12)
            if expected[0][key] != 0:
                assert row["rel_diff"].iloc[0] == pytest.approx((value - expected[0][key]) / abs(expected[0][key]),
                                                                rel=1e-9, abs=1e-12)
        in_json = {r["metric"]: r["value"] for r in report["metrics"] if r["run"] == label}
        assert in_json["peak_q"] == pytest.approx(exp["peak_q"], rel=1e-12)
    stored = json.loads((smoke_run.path / "summary.json").read_text())
    assert report["runs"][0]["summary"]["peak_q"] == pytest.approx(stored["peak_q"], rel=1e-12)

    # misfit: np.interp of each run's shear curve at the measured strains in the common range
    measured = pd.read_csv(DENSE, comment="#", skipinitialspace=True)
    eps_m, q_m, v_m = measured["eps_a [%]"] / 100, measured["q [kPa]"] * 1e3, measured["eps_v [%]"] / 100
    mis = pd.read_csv(out / "misfit.csv")
    assert len(mis) == 2 and list(mis["measured"]) == ["measured_dense_sand"] * 2
    for run, label, exp in zip((smoke_run, second_run), labels, expected):
        shear = pd.read_csv(run.path / "results.csv").query("stage == 'shear'")
        lo, hi = max(shear["eps_a"].iloc[0], eps_m.iloc[0]), min(shear["eps_a"].iloc[-1], eps_m.iloc[-1])
        inside = (eps_m >= lo) & (eps_m <= hi)
        q_sim = np.interp(eps_m[inside], shear["eps_a"], shear["q"])
        v_sim = np.interp(eps_m[inside], shear["eps_a"], shear["eps_v"])
        row = mis[mis["run"] == label].iloc[0]
        assert row["n_points"] == inside.sum() > 5
        assert row["rms_q"] == pytest.approx(np.sqrt(np.mean((q_sim - q_m[inside]) ** 2)), rel=1e-9)
        assert row["rms_eps_v"] == pytest.approx(np.sqrt(np.mean((v_sim - v_m[inside]) ** 2)), rel=1e-9)
        assert row["peak_q_error"] == pytest.approx(exp["peak_q"] - 115e3, rel=1e-9)
        assert row["eps_a_at_peak_error"] == pytest.approx(exp["eps_a_at_peak"] - 0.03, rel=1e-9, abs=1e-12)

    # spec differences: exactly the two keys changed; the HTML references every figure
    diffs = {d["key"]: d["values"] for d in report["spec_differences"]}
    assert diffs == {"seed": [7, 8], "stages.shear.target_axial_strain": [0.10, 0.06]}
    html = (out / "report.html").read_text()
    for name in FIGURES:
        assert (out / name).stat().st_size > 1000
        assert f'src="{name}"' in html
    assert all(f in {f["file"] for f in report["figures"]} for f in FIGURES)
    assert len(re.findall(r"LIGGGHTS-PUBLIC 3\.8\.0", html)) == 2 and labels[1] in html
