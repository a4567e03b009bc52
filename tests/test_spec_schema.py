"""The spec for editors and new users (issue 21 item 5): docs/spec.schema.json is current and
accepts every shipped spec, rejects a mistyped key like ctt does; `ctt init` writes a valid,
commented spec and never overwrites a file."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import yaml

from orchestrator.cli.main import main
from orchestrator.spec import schema
from orchestrator.spec.loading import load_spec, read_yaml

from .conftest import ROOT

SPECS = sorted(p for p in (ROOT / "configs").glob("*.yaml") if "series" not in read_yaml(p))


def _validator() -> jsonschema.Draft202012Validator:
    document = json.loads(schema.PAGE.read_text())
    jsonschema.Draft202012Validator.check_schema(document)
    return jsonschema.Draft202012Validator(document)


def test_the_committed_schema_is_current():
    assert schema.PAGE.read_text() == schema.render(), f"stale: run {schema.COMMAND}"


@pytest.mark.parametrize("path", SPECS, ids=lambda p: p.name)
def test_every_shipped_spec_satisfies_the_schema(path: Path):
    errors = [e.message for e in _validator().iter_errors(read_yaml(path))]
    assert not errors, errors


def test_the_schema_refuses_what_ctt_refuses():
    data = read_yaml(ROOT / "configs" / "smoke.yaml")
    data["contact"]["fricton"] = 0.3
    data["stages"]["isotropic"]["sigma3"] = -1.0
    messages = " | ".join(e.message for e in _validator().iter_errors(data))
    assert "'fricton' was unexpected" in messages and "-1.0" in messages


def test_every_schema_property_has_a_description_and_a_unit_slot():
    document = json.loads(schema.PAGE.read_text())
    for name, model in document["$defs"].items():
        for key, prop in model.get("properties", {}).items():
            target = prop.get("$ref", "").rsplit("/", 1)[-1]  # a mapping: its own model's description
            assert prop.get("description") or document["$defs"].get(target, {}).get("description"), (name, key)
            assert "unit" in prop, (name, key)  # null for a name, a choice or a mapping


@pytest.mark.parametrize("boundary", sorted(schema.STARTERS))
@pytest.mark.parametrize("engine", ["liggghts", "yade"])
def test_ctt_init_writes_a_valid_commented_spec(boundary: str, engine: str, tmp_path: Path, capsys):
    out = tmp_path / "my_sand.yaml"
    assert main(["init", "my_sand", "--engine", engine, "--boundary", boundary, "--out", str(out)]) == 0
    assert "ctt validate" in capsys.readouterr().out
    text = out.read_text()
    assert text.startswith(f"# yaml-language-server: $schema={schema.PAGE}")
    spec = load_spec(out)
    assert spec.name == "my_sand" and spec.engine == engine and spec.boundary.type == boundary
    assert not list(_validator().iter_errors(yaml.safe_load(text)))
    keys = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    assert all("  # " in line for line in keys), [line for line in keys if "  # " not in line]
    assert "[Pa]" in text and "[m]" in text  # units in the comments


def test_ctt_init_never_overwrites_and_refuses_a_bad_name(tmp_path: Path, capsys):
    out = tmp_path / "taken.yaml"
    out.write_text("mine\n")
    assert main(["init", "taken", "--out", str(out)]) == 2
    assert out.read_text() == "mine\n" and "never overwrites" in capsys.readouterr().err
    bad = tmp_path / "x.yaml"
    assert main(["init", "rm -rf;x", "--out", str(bad)]) == 2
    assert not bad.exists() and "name = " in capsys.readouterr().err
