"""The generated reference pages never go stale, and the measured pages say how they were made.

- docs/spec-reference.md is exactly what orchestrator.spec.reference renders from the spec
  model, and every field of every spec model has a description and a declared unit;
- docs/cli.md is exactly what orchestrator.cli.reference renders from the argparse parser, and
  every argument has a description;
- no page of docs/ is a measured page unless a script wrote it (docs/validation/), and each
  measured page names the script that writes it.

A failure here means: regenerate (the command is in the message), and commit the page.
"""

from __future__ import annotations

import typing

import pytest
from pydantic import BaseModel

from orchestrator.spec import reference as spec_reference
from orchestrator.spec.model import Spec

from .conftest import ROOT

DOCS = ROOT / "docs"


def _all_models(model: type[BaseModel] = Spec, seen: set | None = None) -> list[type[BaseModel]]:
    seen = set() if seen is None else seen
    if model in seen:
        return []
    seen.add(model)
    out = [model]
    for field in model.model_fields.values():
        stack = [field.annotation]
        while stack:
            item = stack.pop()
            if isinstance(item, type) and issubclass(item, BaseModel):
                out += _all_models(item, seen)
            stack.extend(typing.get_args(item))
    return out


def test_spec_reference_is_generated_from_the_model():
    page = DOCS / "spec-reference.md"
    assert page.is_file(), f"missing: run {spec_reference.COMMAND}"
    assert page.read_text(encoding="utf-8") == spec_reference.render(), \
        f"docs/spec-reference.md is stale: run {spec_reference.COMMAND} and commit it"


@pytest.mark.parametrize("model", _all_models(), ids=lambda m: m.__name__)
def test_every_spec_field_has_a_description_and_a_unit(model):
    for name, field in model.model_fields.items():
        where = f"{model.__name__}.{name}"
        assert field.description and len(field.description.split()) >= 4, f"{where}: no meaningful description"
        extra = field.json_schema_extra
        assert isinstance(extra, dict) and "unit" in extra, f"{where}: no unit declared (doc(text, unit))"


def test_the_reference_lists_every_key_path_of_both_boundaries():
    keys = {row["key"] for section in spec_reference.sections() for row in spec_reference.rows(section)}
    for key in ("boundary.relaxation", "boundary.bond_kn", "boundary.isotropic_wall.control_time",
                "particles.psd[].diameter", "stages.shear.unload_reload.amplitude",
                "stages.shear.output_interval", "stages.isotropic.max_unbalanced"):
        assert key in keys
    page = spec_reference.render()
    assert "## `boundary` (type: lame_wall)" in page and "## `boundary` (type: membrane)" in page


def test_cli_reference_is_generated_from_the_parser():
    from orchestrator.cli import reference as cli_reference

    page = DOCS / "cli.md"
    assert page.is_file(), f"missing: run {cli_reference.COMMAND}"
    assert page.read_text(encoding="utf-8") == cli_reference.render(), \
        f"docs/cli.md is stale: run {cli_reference.COMMAND} and commit it"


def test_every_cli_argument_is_described():
    import argparse

    from orchestrator.cli import reference as cli_reference
    from orchestrator.cli.main import build_parser

    for name, _, sub in cli_reference.subcommands(build_parser()):
        for action in sub._actions:
            if not isinstance(action, argparse._HelpAction):
                assert cli_reference._help(name, action), f"ctt {name} {action.dest}: no description"


def test_measured_pages_name_the_script_that_wrote_them():
    pages = sorted((DOCS / "validation").glob("*.md"))
    measured = [p for p in pages if p.name != "README.md"]
    assert measured, "docs/validation/ holds no measured page"
    for page in measured:
        text = page.read_text(encoding="utf-8")
        assert "Written by `" in text.split("\n\n")[1], f"{page.name}: no line naming its script"
        if "Not yet measured" not in text:
            assert "- commit: `" in text and "- date: " in text and "- machine: " in text, f"{page.name}: no stamp"
