"""``docs/spec-reference.md`` from the spec model: every key, its type, unit, default, range and meaning.

    python -m orchestrator.spec.reference            # print the page
    python -m orchestrator.spec.reference --write    # write docs/spec-reference.md
    python -m orchestrator.spec.reference --check    # exit 1 if the committed page is stale

The page is generated from :mod:`orchestrator.spec.model` alone: the key paths and the order
from the models' fields (through nested models, lists of models and the boundary's discriminated
union), the types, defaults, bounds, lengths, patterns and choices from the annotations, the
text and the unit from each field's :func:`orchestrator.spec.model.doc`. ``tests/test_docs_generated.py``
checks that the committed page equals :func:`render` and that every field has a description.
"""

from __future__ import annotations

import inspect
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Literal, Optional, Union

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from orchestrator.spec.model import Spec
from orchestrator.core.generated import page_main

PAGE = Path(__file__).resolve().parents[2] / "docs" / "spec-reference.md"
COMMAND = "python -m orchestrator.spec.reference --write"
_BOUNDS = (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤"))


@dataclass(frozen=True)
class Section:
    """One mapping of the spec: its key path, the model that validates it, and a heading note."""

    path: str  # "" for the top level; "particles.psd[]" for the rows of a list
    model: type[BaseModel]
    note: str = ""  # e.g. "type: membrane" for one branch of a union


def _strip_annotated(annotation: Any) -> tuple[Any, list[Any]]:
    """The bare type of ``annotation`` and the metadata of its Annotated layers."""
    metadata: list[Any] = []
    while typing.get_origin(annotation) is typing.Annotated:
        args = typing.get_args(annotation)
        annotation, metadata = args[0], metadata + list(args[1:])
    return annotation, metadata


def _flatten(metadata: list[Any]) -> list[Any]:
    """Constraint objects, with those inside nested FieldInfo objects."""
    out: list[Any] = []
    for item in metadata:
        if isinstance(item, FieldInfo):
            out += _flatten(list(item.metadata))
        else:
            out.append(item)
    return out


def _optional(annotation: Any) -> tuple[Any, bool]:
    """(the type inside Optional[...], whether None is allowed)."""
    if typing.get_origin(annotation) is Union:
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(annotation)) == 2:
            return args[0], True
    return annotation, False


def _models(annotation: Any) -> list[type[BaseModel]]:
    """The models a (bare) annotation holds: a model, a list of models, a union of models."""
    annotation, _ = _strip_annotated(annotation)
    annotation, _ = _optional(annotation)
    annotation, _ = _strip_annotated(annotation)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    origin = typing.get_origin(annotation)
    if origin is list:
        return _models(typing.get_args(annotation)[0])
    if origin is Union:
        return [m for a in typing.get_args(annotation) for m in _models(a)]
    return []


def number(value: Any) -> str:
    """A bound or a default as one would write it in the YAML file (1e-6, 25000, 2e12)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        text = f"{value:g}"
        if float(text) != value:
            text = repr(value)
        return text.replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")
    return str(value)


def _tag(model: type[BaseModel]) -> Optional[str]:
    field = model.model_fields.get("type")
    args = typing.get_args(field.annotation) if field is not None else ()
    return args[0] if len(args) == 1 and isinstance(args[0], str) else None


def _describe_type(annotation: Any, metadata: list[Any]) -> tuple[str, str]:
    """(type, allowed values) of a field's annotation (Optional already removed)."""
    annotation, inner = _strip_annotated(annotation)
    constraints = _flatten(metadata + inner)
    bare, _ = _strip_annotated(annotation)
    origin = typing.get_origin(bare)
    allowed: list[str] = []
    if origin is Literal:
        choices = typing.get_args(bare)
        return "text", (f"`{choices[0]}`" if len(choices) == 1 else "one of " + ", ".join(f"`{c}`" for c in choices))
    if origin is list:
        lengths = {k: getattr(c, k) for c in constraints for k in ("min_length", "max_length")
                   if getattr(c, k, None) is not None}
        low, high = lengths.get("min_length"), lengths.get("max_length")
        rows = "rows" if _models(bare) else "items"
        if low is not None and high is not None:
            allowed.append(f"{low} to {high} {rows}")
        elif low is not None:
            allowed.append(f"at least {low} {rows}")
        elif high is not None:
            allowed.append(f"at most {high} {rows}")
        return ("list of mappings" if _models(bare) else "list"), "; ".join(allowed)
    models = _models(bare)
    if models:
        if len(models) > 1:
            return "mapping", "`type`: " + ", ".join(f"`{_tag(m)}`" for m in models)
        return "mapping", ""
    names = {float: "number", int: "integer", str: "text", bool: "true or false", Path: "path"}
    kind = names.get(bare, getattr(bare, "__name__", str(bare)))
    bounds = {k: getattr(c, k) for c in constraints for k, _ in _BOUNDS if getattr(c, k, None) is not None}
    low = next(((k, bounds[k]) for k in ("gt", "ge") if k in bounds), None)
    high = next(((k, bounds[k]) for k in ("lt", "le") if k in bounds), None)
    symbol = dict(_BOUNDS)
    if low and high:
        left = "<" if low[0] == "gt" else "≤"
        allowed.append(f"{number(low[1])} {left} x {symbol[high[0]]} {number(high[1])}")
    elif low or high:
        op, value = low or high  # type: ignore[misc]
        allowed.append(f"{symbol[op]} {number(value)}")
    patterns = [getattr(c, "pattern", None) for c in constraints if getattr(c, "pattern", None)]
    allowed += [f"matching `{p}`" for p in patterns]
    return kind, "; ".join(allowed)


def _default(field: FieldInfo) -> str:
    if field.is_required():
        return "required"
    value = field.get_default(call_default_factory=True)
    if value is None:
        return "absent"
    if isinstance(value, BaseModel):
        changed = value.model_dump(mode="json", exclude_defaults=True)
        if not changed:
            return "the defaults below"
        return "`{" + ", ".join(f"{k}: {number(v)}" for k, v in changed.items()) + "}`"
    return f"`{number(value)}`"


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _key(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def sections(model: type[BaseModel] = Spec, path: str = "", note: str = "") -> Iterator[Section]:
    """The spec's mappings, depth first in field order (a union: one section per branch)."""
    yield Section(path, model, note)
    for name, field in model.model_fields.items():
        bare, _ = _optional(_strip_annotated(field.annotation)[0])
        is_list = typing.get_origin(_strip_annotated(bare)[0]) is list
        key = _key(path, name) + ("[]" if is_list else "")
        children = _models(field.annotation)
        for child in children:
            tag = _tag(child) if len(children) > 1 else None
            yield from sections(child, key, f"type: {tag}" if tag else "")


def rows(section: Section) -> list[dict[str, str]]:
    """One row per field of a section: key, type, unit, default, allowed, description."""
    out = []
    for name, field in section.model.model_fields.items():
        bare, nullable = _optional(field.annotation)
        kind, allowed = _describe_type(bare, list(field.metadata))
        extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
        unit = extra.get("unit")
        out.append({"key": _key(section.path, name), "type": kind, "unit": str(unit) if unit else "",
                    "default": _default(field), "allowed": allowed, "description": field.description or "",
                    "nullable": "yes" if nullable else ""})
    return out


def _heading(section: Section) -> str:
    title = f"`{section.path}`" if section.path else "Top level"
    return f"## {title}" + (f" ({section.note})" if section.note else "")


def _anchor(section: Section) -> str:
    """GitHub's anchor of the section's heading."""
    text = _heading(section)[3:].lower()
    keep = "".join(ch for ch in text if ch.isalnum() or ch in " -_")
    return keep.replace(" ", "-")


def render() -> str:
    """The whole page."""
    all_sections = list(sections())
    lines = [
        "# Spec reference",
        "",
        f"Generated from `orchestrator/spec/model.py` by `{COMMAND}`; do not edit by hand",
        "(`tests/test_docs_generated.py` fails when this page and the model differ).",
        "",
        "A spec is one YAML 1.2 file. SI units throughout (m, kg, s, N, Pa), compression positive.",
        "- **unit**: the SI unit of the value; `-` is a pure number (a ratio, a fraction, a strain,",
        "  a count); blank: not a quantity (a name, a choice, a path, a mapping).",
        "- **default**: `required` keys must be given; `absent` keys may be left out (or written",
        "  `null`), and the description says what absence means; the others take the default shown.",
        "- **allowed**: the range a value must lie in (x is the value), the choices, or the",
        "  number of rows. Numbers must be finite, written as numbers: `1e5`, not `\"1e5\"`",
        "  (no conversion from text), and `true`/`false` are not numbers. An integer may stand",
        "  for a number, not the reverse.",
        "- Unknown keys are refused, with the list of allowed keys. Rules that join several keys",
        "  are given in the descriptions; the physical plausibility checks of whole specs",
        "  (grain count, overlap under σ3, time step, controller period) are in",
        "  [security.md](security.md), and `ctt validate` runs them all.",
        "",
        "Sections:",
        "",
    ]
    lines += [f"- [{_heading(s)[3:]}](#{_anchor(s)})" for s in all_sections]
    for section in all_sections:
        doc = inspect.cleandoc(section.model.__doc__ or "").split("\n\n")[0]
        lines += ["", _heading(section), "", " ".join(doc.split()), "",
                  "| key | type | unit | default | allowed | description |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for row in rows(section):
            kind = row["type"] + (" or null" if row["nullable"] else "")
            lines.append(f"| `{row['key']}` | {kind} | {_cell(row['unit'])} | {_cell(row['default'])} | "
                         f"{_cell(row['allowed'])} | {_cell(row['description'])} |")
    return "\n".join(lines) + "\n"


def main(argv: Optional[list[str]] = None) -> int:
    return page_main("python -m orchestrator.spec.reference", __doc__.split("\n")[0], PAGE, render, COMMAND, argv)


if __name__ == "__main__":
    raise SystemExit(main())
