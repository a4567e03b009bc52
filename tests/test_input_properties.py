"""Property-based input checking (hypothesis): specs and measured files made by mutating valid
ones either pass or get a clean refusal (exit code 2, one line per problem, no traceback), and
never take more than a few seconds."""

from __future__ import annotations

import json
import time

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from orchestrator.cli.main import main
from orchestrator.analysis.measured import MeasuredDataError, read_measured

from .conftest import ROOT, SMOKE

SMOKE_DATA = yaml.safe_load(SMOKE.read_text())
MEASURED = (ROOT / "tests" / "data" / "measured_dense_sand.csv").read_text()
SETTINGS = settings(max_examples=200, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
SECONDS = 5.0


def _paths(data, prefix=()):
    if isinstance(data, dict):
        for key, value in data.items():
            yield prefix + (key,)
            yield from _paths(value, prefix + (key,))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield prefix + (i,)
            yield from _paths(value, prefix + (i,))


PATHS = list(_paths(SMOKE_DATA))
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-10**40, max_value=10**40),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=40),
    st.sampled_from(["1:30", "010", "0x1F", "yes", "1e400", "-0", ".inf", "\x1b[31m", "${x}", "{{ 7*7 }}",
                     "run 1\nshell rm -rf /", "0.4; shell id", "a" * 5000]))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                      | st.dictionaries(st.text(max_size=10), inner, max_size=4), max_leaves=8)


def _mutated(path, value, delete: bool) -> dict:
    data = json.loads(json.dumps(SMOKE_DATA))
    node = data
    for key in path[:-1]:
        node = node[key]
    if delete and isinstance(node, dict):
        node.pop(path[-1])
    else:
        node[path[-1]] = value
    return data


def _validate(tmp_path, capsys, text: str | bytes) -> None:
    spec = tmp_path / "spec.yaml"
    (spec.write_bytes if isinstance(text, bytes) else spec.write_text)(text)
    start = time.perf_counter()
    code = main(["validate", str(spec)])
    seconds = time.perf_counter() - start
    captured = capsys.readouterr()
    assert code in (0, 2), captured.err
    assert "Traceback" not in captured.err and "\x1b" not in captured.err
    if code == 2:
        assert captured.err.strip() and all(line.startswith(str(spec)) for line in captured.err.strip().splitlines())
    assert seconds < SECONDS, f"{seconds:.1f} s"


@SETTINGS
@given(path=st.sampled_from(PATHS), value=values, delete=st.booleans())
def test_a_spec_with_one_value_changed_passes_or_is_refused_cleanly(tmp_path, capsys, path, value, delete):
    try:
        text = yaml.safe_dump(_mutated(path, value, delete), sort_keys=False, allow_unicode=True)
    except yaml.YAMLError:
        return
    _validate(tmp_path, capsys, text)


@SETTINGS
@given(edits=st.lists(st.tuples(st.integers(min_value=0), st.integers(min_value=0, max_value=8),
                                st.binary(max_size=6)), min_size=1, max_size=4))
def test_a_spec_file_with_random_byte_edits_passes_or_is_refused_cleanly(tmp_path, capsys, edits):
    raw = bytearray(SMOKE.read_bytes())
    for at, cut, insert in edits:
        at %= len(raw) + 1
        raw[at:at + cut] = insert
    _validate(tmp_path, capsys, bytes(raw))


@SETTINGS
@given(edits=st.lists(st.tuples(st.integers(min_value=0), st.integers(min_value=0, max_value=6),
                                st.text(alphabet=st.characters(codec="utf-8"), max_size=6)), min_size=1, max_size=4))
def test_a_measured_file_with_random_edits_is_read_or_refused_cleanly(tmp_path, edits):
    text = MEASURED
    for at, cut, insert in edits:
        at %= len(text) + 1
        text = text[:at] + insert + text[at + cut:]
    path = tmp_path / "measured.csv"
    path.write_text(text)
    start = time.perf_counter()
    try:
        data = read_measured(path)
    except MeasuredDataError as exc:
        assert str(path) in str(exc) and "\n" not in str(exc) and len(str(exc)) < 1000
    else:
        assert len(data.eps_a) >= 2 and all(abs(v) <= 1e10 for v in data.q)
    assert time.perf_counter() - start < SECONDS
