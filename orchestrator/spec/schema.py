"""The spec for editors and new users: its JSON Schema and annotated starting specs.

    python -m orchestrator.spec.schema --write    # docs/spec.schema.json (tests check it is current)
    ctt schema                                    # the same schema on stdout
    ctt init NAME [--engine E] [--boundary B]     # NAME.yaml: a valid spec, every key commented

The schema is pydantic's of :class:`orchestrator.spec.model.Spec`: every field carries its
description and, as ``unit``, its SI unit (:func:`orchestrator.spec.model.doc`). A spec whose first
line is ``# yaml-language-server: $schema=<path to docs/spec.schema.json>`` gets completion, the
descriptions on hover and the checks of types and ranges in editors that use the YAML language
server (VS Code's YAML extension, Neovim, Emacs' lsp-mode). ctt's own validation stays the
authority: the cross-field rules are not in the schema.

``ctt init`` starts from a shipped config that ctt's tests run (``STARTERS``), sets the name and the
engine, checks the result as ``ctt validate`` would, and writes it with the schema line and, after
every key, the first sentence of its description and its unit.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any, Optional

import yaml

from orchestrator.core.errors import SpecError
from orchestrator.core.generated import page_main
from orchestrator.spec import reference
from orchestrator.spec.model import Spec

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "spec.schema.json"
COMMAND = "python -m orchestrator.spec.schema --write"
#: boundary type -> the config a new spec starts from (each one run by the test suite)
STARTERS = {"lame_wall": "demo.yaml", "membrane": "smoke_membrane.yaml", "periodic": "smoke_periodic.yaml"}
#: a comment's description is cut after its first sentence, or at this many characters
COMMENT_CHARS = 100
#: a sentence ends at a full stop before a capital letter, not after an abbreviation ("Eq. 2")
_SENTENCE_END = re.compile(r"(?<!Eq)(?<!Eqs)(?<!Fig)(?<!e\.g)(?<!i\.e)(?<!cf)\.\s+(?=[A-Z(])")


def json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a spec file."""
    schema = Spec.model_json_schema(mode="validation")
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **schema, "title": "ctt experiment spec",
            "description": "One conventional triaxial test (docs/spec-reference.md; SI units, compression "
                           "positive). Cross-field rules are checked by `ctt validate`."}


def render() -> str:
    """docs/spec.schema.json's text."""
    return json.dumps(json_schema(), indent=2, ensure_ascii=False) + "\n"


def _notes() -> dict[tuple[str, str], str]:
    """(key path, branch tag or '') -> 'description [unit]' for every field of the spec."""
    out: dict[tuple[str, str], str] = {}
    for section in reference.sections():
        tag = section.note.removeprefix("type: ") if section.note else ""
        for row in reference.rows(section):
            text = _SENTENCE_END.split(row["description"], maxsplit=1)[0].rstrip(".")
            if len(text) > COMMENT_CHARS:
                text = text[:COMMENT_CHARS - 1].rstrip() + "…"
            unit = f" [{row['unit']}]" if row["unit"] and row["unit"] != "-" else ""
            out.setdefault((row["key"], tag), text + unit)
    return out


def _scalar(value: Any) -> str:
    return yaml.safe_dump(value, default_flow_style=True, allow_unicode=True).strip().removesuffix("...").strip()


def _lines(data: Any, path: str, notes: dict[tuple[str, str], str], tag: str, indent: int) -> list[str]:
    """``data`` (a mapping) as YAML lines, each key followed by its note."""
    pad, out = "  " * indent, []
    for key, value in data.items():
        full = f"{path}.{key}" if path else key
        branch = str(value.get("type", "")) if isinstance(value, dict) and key == "boundary" else tag
        note = notes.get((full, tag)) or notes.get((full, branch)) or notes.get((full, ""), "")
        comment = f"  # {note}" if note else ""
        if isinstance(value, dict) and value:
            out.append(f"{pad}{key}:{comment}")
            out += _lines(value, full, notes, branch, indent + 1)
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            out.append(f"{pad}{key}:{comment}")
            for item in value:
                rows = _lines(item, f"{full}[]", notes, tag, indent + 2)
                out += [f"{pad}  - {rows[0].lstrip()}", *rows[1:]]
        else:
            out.append(f"{pad}{key}: {_scalar(value)}{comment}")
    return out


def starting_spec(name: str, engine: Optional[str] = None, boundary: str = "lame_wall",
                  schema_ref: str = str(PAGE)) -> str:
    """The text of a valid, annotated spec named ``name`` (SpecError if ``name`` or the choice is
    not allowed)."""
    from orchestrator.spec.loading import parse_spec, read_yaml

    if boundary not in STARTERS:
        raise SpecError([f"--boundary = {boundary!r}: allowed: {', '.join(map(repr, STARTERS))}"])
    source = ROOT / "configs" / STARTERS[boundary]
    data = read_yaml(source)
    data["name"] = name
    if engine:
        data["engine"] = engine
    head = [f"# yaml-language-server: $schema={schema_ref}",
            f"# {name}: a conventional triaxial test, started by `ctt init` from configs/{STARTERS[boundary]}.",
            "# SI units, compression positive. Every key: docs/spec-reference.md. Check it with `ctt validate`."]
    text = "\n".join(head + _lines(data, "", _notes(), "", 0)) + "\n"
    parse_spec(yaml.safe_load(text), f"ctt init {name}", source.parent)  # what is written parses back the same
    return text


def write_starting_spec(out: Path, name: str, engine: Optional[str], boundary: str) -> Path:
    """Write :func:`starting_spec` to ``out`` (never over an existing file; SpecError then)."""
    if out.exists():
        raise SpecError([f"{out}: (file): exists: allowed: a new file (ctt init never overwrites)"])
    folder = out.resolve().parent
    inside = folder == ROOT or ROOT in folder.parents  # a relative path only within the repository
    text = starting_spec(name, engine, boundary, os.path.relpath(PAGE, folder) if inside else str(PAGE))
    out.write_text(text, encoding="utf-8")
    return out


def main(argv: Optional[list[str]] = None) -> int:
    return page_main("python -m orchestrator.spec.schema", "docs/spec.schema.json from the spec model",
                     PAGE, render, COMMAND, argv)


if __name__ == "__main__":
    raise SystemExit(main())
