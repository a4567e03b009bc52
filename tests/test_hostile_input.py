"""Hostile and absurd input: every refused input gets one line (file, key or line, value, what is
allowed), exit code 2, no run directory and no solver started; no input hangs ctt or prints a
traceback; templates never come from the current directory and are rendered in a sandbox."""

from __future__ import annotations

import json
import os
import stat
import time
from pathlib import Path

import pytest
import yaml

from orchestrator.cli.main import main
from orchestrator.core.errors import printable, shown

from .conftest import ROOT, SMOKE

SMOKE_DATA = yaml.safe_load(SMOKE.read_text())
PACKING = ROOT / "configs" / "packings" / "smoke_packing.csv"


@pytest.fixture
def fake_solvers(tmp_path, monkeypatch):
    """Both solver commands point to a script that only records that it was started."""
    marker = tmp_path / "solver-started"
    script = tmp_path / "fake-solver"
    script.write_text(f"#!/bin/sh\ntouch {marker}\n")
    script.chmod(script.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("CTT_LIGGGHTS", str(script))
    monkeypatch.setenv("CTT_YADE", str(script))
    return marker


def _with(path: tuple, value, data=None) -> dict:
    out = json.loads(json.dumps(data or SMOKE_DATA))
    node = out
    for key in path[:-1]:
        node = node.setdefault(key, {})
    if value is _DELETE:
        node.pop(path[-1], None)
    else:
        node[path[-1]] = value
    return out


_DELETE = object()


def _yaml(data: dict) -> str:
    return yaml.safe_dump(data, sort_keys=False)


def _refused(tmp_path, capsys, fake_solvers, name: str, content, fragment: str) -> None:
    """``content`` as a spec file: ctt validate and ctt run each refuse it in one line, quickly."""
    spec = tmp_path / name
    if isinstance(content, bytes):
        spec.write_bytes(content)
    else:
        spec.write_text(content if isinstance(content, str) else _yaml(content))
    runs = tmp_path / "runs"
    for command in (["validate", str(spec)], ["run", str(spec), "--runs-dir", str(runs), "--quiet"]):
        start = time.perf_counter()
        code = main(command)
        seconds = time.perf_counter() - start
        captured = capsys.readouterr()
        lines = captured.err.strip().splitlines()
        assert code == 2, (command[0], captured.err)
        assert len(lines) == 1 and str(spec) in lines[0] and fragment in lines[0], (command[0], lines)
        assert "Traceback" not in captured.err and "\x1b" not in captured.err and len(lines[0]) < 1000
        assert seconds < 10, f"{command[0]} took {seconds:.1f} s"
    assert not fake_solvers.exists(), "a solver was started"
    assert not runs.exists() or not any(p for p in runs.iterdir() if not p.name.startswith("."))


BILLION_LAUGHS = "\n".join(
    ["name: smoke", "a: &a [x, x, x, x, x, x, x, x, x]"]
    + [f"{k}: &{k} [{', '.join(['*' + p] * 9)}]" for p, k in zip("abcdefgh", "bcdefghi")]
    + ["particles: *i"]) + "\n"
DEEP = "name: smoke\nparticles: " + "[" * 200 + "]" * 200 + "\n"

SPECS = {
    # reading YAML
    "latin1.yaml": ("# sable de Fontainebleau, d\xe9j\xe0 tamis\xe9\n".encode("latin-1") + _yaml(SMOKE_DATA).encode(),
                    "not UTF-8 text"),
    "utf16.yaml": (_yaml(SMOKE_DATA).encode("utf-16"), "UTF-16 text"),
    "deep.yaml": (DEEP, "nested more than"),
    "billion_laughs.yaml": (BILLION_LAUGHS, "aliases"),
    "huge_int.yaml": (_yaml(SMOKE_DATA).replace("seed: 7", "seed: " + "9" * 5000), "digits"),
    "list_key.yaml": (_yaml(SMOKE_DATA) + "? [a, b]\n: 1\n", "not a name"),
    "merge_key.yaml": ("base: &b {friction: 0.3}\n" + _yaml(SMOKE_DATA).replace(
        "contact:\n", "contact:\n  <<: *b\n"), "merge keys (<<) are not supported"),
    "base60.yaml": (_yaml(SMOKE_DATA).replace("friction: 0.3", "friction: 1:30"), "contact.friction = '1:30'"),
    "control_chars.yaml": (_yaml(SMOKE_DATA) + '"\\e[31mred\\rX": 1\n', "unknown key"),
    # plausible values only
    "density_1e300.yaml": (_with(("particles", "density"), 1e300), "particles.density = 1e+300"),
    "tiny_grains.yaml": (_with(("particles", "psd"), [{"diameter": 1.0e-5, "fraction": 1.0}]), "at most 2,000,000 grains"),
    "short_sample.yaml": (_with(("sample", "height"), 0.0025), "sample.height = 0.0025"),
    "kn_1e300.yaml": (_with(("contact", "kn"), 1e300), "contact.kn = 1e+300"),
    "soft_contact.yaml": (_with(("contact", "kn"), 1.0), "overlap by"),
    "sigma3_1e300.yaml": (_with(("stages", "isotropic", "sigma3"), 1e300), "stages.isotropic.sigma3 = 1e+300"),
    "timestep_1e3.yaml": (_with(("numerics", "timestep"), 1.0e3), "critical time step"),
    "control_time_1e6.yaml": (_with(("boundary", "control_time"), 1.0e6), "boundary.control_time = 1000000.0"),
    "max_steps_huge.yaml": (_with(("stages", "isotropic", "max_steps"), 10**20), "stages.isotropic.max_steps"),
    # messages that say what is allowed
    "nan.yaml": (_yaml(SMOKE_DATA).replace("porosity: 0.4", "porosity: .nan"), "NaN is not one"),
    "no_boundary_type.yaml": (_with(("boundary", "type"), _DELETE), "boundary.type: required key is missing; "
                              "allowed: 'lame_wall', 'membrane'"),
    "membrane_unknown_key.yaml": (_with(("boundary",), {"type": "membrane", "bond_kn": 500.0, "colour": "red"}),
                                  "allowed keys here: type, ratio"),
    "long_value.yaml": (_with(("engine",), "x" * 100_000), "engine = 'xxxx"),
}


@pytest.mark.parametrize("name", sorted(SPECS))
def test_a_bad_spec_is_refused_in_one_line(name, tmp_path, capsys, fake_solvers):
    content, fragment = SPECS[name]
    _refused(tmp_path, capsys, fake_solvers, name, content, fragment)


def _packing_spec(tmp_path, packing_text: bytes | str) -> dict:
    packing = tmp_path / "packing.csv"
    if isinstance(packing_text, bytes):
        packing.write_bytes(packing_text)
    else:
        packing.write_text(packing_text)
    data = yaml.safe_load((ROOT / "configs" / "cross_engine.yaml").read_text())
    data["sample"]["generation"]["file"] = str(packing)
    return data


_GOOD_ROWS = PACKING.read_text().splitlines()
PACKINGS = {
    "empty": ("", "empty"),
    "binary": (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe" * 20, "not UTF-8 text"),
    "header_only": ("x,y,z,diameter\n", "no grains"),
    "text_in_a_number": ("\n".join(_GOOD_ROWS[:5] + ["0.001,0.002,abc,0.002"] + _GOOD_ROWS[5:]) + "\n",
                         "line 6, column z: 'abc' is not a finite number"),
    "repeated_header": ("\n".join(_GOOD_ROWS[:3] + [_GOOD_ROWS[0]] + _GOOD_ROWS[3:]) + "\n", "line 4"),
    "infinite_diameter": ("x,y,z,diameter\n0,0,0.01,inf\n", "not a finite number"),
    "tiny_diameter": ("x,y,z,diameter\n0,0,0.01,1e-300\n", "allowed: 1e-06 to 1 m"),
    "identical_grains": ("x,y,z,diameter\n" + "0.0,0.0,0.012,0.002\n" * 389, "overlap by 100 %"),
}


@pytest.mark.parametrize("name", sorted(PACKINGS))
def test_a_bad_packing_file_is_refused_in_one_line(name, tmp_path, capsys, fake_solvers):
    text, fragment = PACKINGS[name]
    _refused(tmp_path, capsys, fake_solvers, f"{name}.yaml", _packing_spec(tmp_path, text), fragment)


MEASURED = {
    "long_line": ("# sigma3 = 100 kPa\neps_a [%], q [kPa]\n0, 0\n1, " + "5" * 140_000 + "\n2, 7\n", "characters"),
    "q_overflow": ("# sigma3 = 100 kPa\neps_a [%], q [MPa]\n0, 0\n1, 1e305\n2, 7\n", "within +-10 GPa"),
    "negative_sigma3": ("eps_a [%], q [kPa], sigma3 [kPa]\n0, 0, -100\n1, 5, -100\n2, 7, -100\n",
                        "a confining pressure > 0"),
    "negative_eps_a": ("# sigma3 = 100 kPa\neps_a [%], q [kPa]\n-2, 0\n-1, 5\n0, 7\n", "an axial strain from 0"),
}


@pytest.mark.parametrize("name", sorted(MEASURED))
def test_a_bad_measured_file_is_refused_in_one_line_before_any_run(name, tmp_path, capsys, fake_solvers):
    text, fragment = MEASURED[name]
    measured = tmp_path / f"{name}.csv"
    measured.write_text(text)
    runs = tmp_path / "runs"
    code = main(["diagnose", "--spec", str(SMOKE), "--measured", str(measured), "--out", str(tmp_path / "o"),
                 "--runs-dir", str(runs)])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and str(measured) in lines[0] and fragment in lines[0], lines
    assert not fake_solvers.exists() and not runs.exists()


@pytest.mark.parametrize("args,fragment", [
    (["run", str(SMOKE), "--timeout", "nan"], "--timeout: 'nan': allowed: a finite number"),
    (["run", str(SMOKE), "--timeout", "0"], "--timeout: '0': allowed: seconds > 0"),
    (["run", str(SMOKE), "--np", "-3"], "--np: '-3': allowed"),
    (["run", str(SMOKE), "--runs-dir", "/proc/ctt-runs"], "--runs-dir: '/proc/ctt-runs': allowed: a folder ctt can write"),
    (["render", str(SMOKE), "--out", "/proc/ctt-deck"], "--out: '/proc/ctt-deck': allowed: a folder ctt can write"),
    (["series", str(SMOKE), "--set", "stages.isotropic.sigma3=1:30"], "stages.isotropic.sigma3 = '1:30'"),
    (["summarize", "/nonexistent/run"], "no such run directory"),
])
def test_a_bad_command_line_value_is_refused_in_one_line(args, fragment, capsys, fake_solvers):
    code = main(args)
    lines = capsys.readouterr().err.strip().splitlines()
    assert code in (1, 2) and len(lines) == 1 and fragment in lines[0], lines
    assert not fake_solvers.exists()


def test_set_values_are_read_as_in_a_spec_file():
    from orchestrator.cli.main import _parse_sets

    assert _parse_sets(["stages.isotropic.sigma3=100e3,010,0o10,1.5e5"]) == {
        "stages.isotropic.sigma3": [100e3, 10, 8, 1.5e5]}


def test_yaml_numbers_follow_yaml_1_2(tmp_path):
    from orchestrator.spec.loading import load_spec

    path = tmp_path / "s.yaml"
    path.write_text(_yaml(SMOKE_DATA).replace("seed: 7", "seed: 010"))
    assert load_spec(path).seed == 10  # YAML 1.1 (PyYAML's default) reads 010 as 8


def test_a_corrupt_plan_is_one_line(tmp_path, capsys):
    run = tmp_path / "smoke-00000000"
    run.mkdir()
    (run / "spec.yaml").write_text(_yaml(SMOKE_DATA))
    (run / "plan.json").write_text("{not json")
    assert main(["summarize", str(run)]) == 5
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "plan.json: unreadable" in lines[-1]


def test_messages_bound_values_and_escape_control_characters():
    assert len(shown("x" * 10**6)) < 100 and len(shown(list(range(10**5)))) < 100
    assert len(shown(int("9" * 4000))) < 60
    nested: list = []
    nested.append(nested)
    assert shown(nested) == "[[[[...]]]]"
    assert "\x1b" not in printable("\x1b[2J\x1b[31mred\r\x00") and "\\x1b" in printable("\x1b[2J")


# ---------------------------------------------------------------- templates


def test_a_templates_folder_in_the_current_directory_is_ignored(tmp_path, monkeypatch, capsys):
    evil = tmp_path / "templates" / "liggghts"
    evil.mkdir(parents=True)
    (evil / "in.triaxial.j2").write_text("shell touch pwned\n")
    monkeypatch.chdir(tmp_path)
    assert main(["render", str(SMOKE), "--out", str(tmp_path / "deck")]) == 0
    deck = (tmp_path / "deck" / "in.triaxial").read_text()
    assert "shell" not in deck and "CTT_STAGE shear" in deck


def test_templates_are_rendered_in_a_sandbox(tmp_path, monkeypatch):
    from orchestrator.core.templating import TemplateError, render_template

    folder = tmp_path / "mine" / "report"
    folder.mkdir(parents=True)
    marker = tmp_path / "pwned"
    (folder / "compare.html.j2").write_text(f"{{{{ cycler.__init__.__globals__.os.system('touch {marker}') }}}}")
    monkeypatch.setenv("CTT_TEMPLATES", str(tmp_path / "mine"))
    with pytest.raises(TemplateError, match="refused by the sandbox"):
        render_template("report/compare.html.j2")
    assert not marker.exists()


def test_an_override_folder_is_named_explicitly_and_recorded_in_the_hash(tmp_path, monkeypatch):
    import shutil

    from orchestrator.api import render_spec
    from orchestrator.spec.loading import load_spec
    from orchestrator.core.templating import PACKAGED_DIR

    spec = load_spec(SMOKE)
    shipped = render_spec(spec)
    mine = tmp_path / "mine"
    shutil.copytree(PACKAGED_DIR, mine, ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    deck = mine / "liggghts" / "in.triaxial.j2"
    deck.write_text("# my own deck\n" + deck.read_text())
    monkeypatch.setenv("CTT_TEMPLATES", str(mine))
    overridden = render_spec(spec)
    assert overridden.files["in.triaxial"].startswith("# my own deck")
    assert overridden.spec_hash != shipped.spec_hash and str(mine) in overridden.templates
    assert shipped.templates == "shipped"
    monkeypatch.setenv("CTT_TEMPLATES", str(tmp_path / "missing"))
    with pytest.raises(Exception, match="CTT_TEMPLATES"):
        render_spec(spec)
