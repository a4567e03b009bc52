"""Loading spec files: YAML in, a validated :class:`Spec` out, or one clear line per problem."""

from __future__ import annotations

import copy
import hashlib
import json
import math
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from orchestrator.spec import yaml12
from orchestrator.core.errors import SpecError, printable, shown
from orchestrator.spec.model import FIELD_SEPARATOR, Spec



def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The model classes an annotation may hold (through Optional, Union, Annotated, list)."""
    found, stack = [], [annotation]
    while stack:
        item = stack.pop(0)
        if isinstance(item, type) and issubclass(item, BaseModel):
            found.append(item)
        stack.extend(getattr(item, "__args__", ()))
    return list(dict.fromkeys(found))


def _tag_of(model: type[BaseModel]) -> Any:
    field = model.model_fields.get("type")
    args = getattr(field.annotation, "__args__", ()) if field else ()
    return args[0] if len(args) == 1 else None


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The model class that owns the last key of ``loc`` (pydantic's raw location, in which a
    discriminated union adds its tag, e.g. boundary.membrane.x)."""
    model: Any = Spec
    parts = [p for p in loc[:-1] if not isinstance(p, int)]
    i = 0
    while i < len(parts):
        field = model.model_fields.get(parts[i])
        if field is None:
            return None
        candidates = _models_in(field.annotation)
        if not candidates:
            return None
        model = candidates[0]
        if len(candidates) > 1 and i + 1 < len(parts):
            tagged = [c for c in candidates if _tag_of(c) == parts[i + 1]]
            if tagged:
                model, i = tagged[0], i + 1
        i += 1
    return model


def _union_tags(loc: tuple[Any, ...]) -> list[Any]:
    """The ``type`` values a discriminated union at ``loc`` accepts."""
    owner = _model_at(loc)
    field = owner.model_fields.get(loc[-1]) if owner is not None and loc else None
    return [_tag_of(m) for m in _models_in(field.annotation)] if field is not None else []


def _dotted(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _did_you_mean(key: str, allowed: list[str]) -> str:
    """' (did you mean 'x'?)' for the allowed key closest to a mistyped one, or ''."""
    import difflib

    close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
    if not close:  # a case slip or a separator slip: sigma_3, Sigma3, target-axial-strain
        normal = {k.replace("_", "").lower(): k for k in allowed}
        found = normal.get(key.replace("_", "").replace("-", "").lower())
        close = [found] if found else []
    return f" (did you mean {close[0]!r}?)" if close else ""


def _format_error(source: str, err: dict[str, Any]) -> str:
    loc = tuple(p for p in err["loc"] if p not in ("lame_wall", "membrane"))
    msg: str = err["msg"]
    value = err.get("input")
    if msg.startswith("Value error, @"):
        key, value_text, allowed = msg[len("Value error, @"):].split(FIELD_SEPARATOR, 2)
        return printable(f"{source}: {_dotted(loc + tuple(key.split('.')))} = {value_text}: allowed: {allowed}")
    if err["type"] == "extra_forbidden":
        model = _model_at(err["loc"])
        allowed = ", ".join(model.model_fields) if model else "see the docs"
        hint = _did_you_mean(str(loc[-1]) if loc else "", list(model.model_fields) if model else [])
        return printable(f"{source}: {_dotted(loc)}: unknown key{hint}; allowed keys here: {allowed}")
    if err["type"] == "missing":
        return printable(f"{source}: {_dotted(loc)}: required key is missing")
    if err["type"] in ("union_tag_not_found", "union_tag_invalid"):
        tags = ", ".join(repr(t) for t in _union_tags(err["loc"]))
        if err["type"] == "union_tag_not_found":
            return printable(f"{source}: {_dotted(loc)}.type: required key is missing; allowed: {tags}")
        return printable(f"{source}: {_dotted(loc)}.type = {shown(err['ctx'].get('tag'))}: allowed: {tags}")
    if isinstance(value, float) and math.isnan(value):
        return printable(f"{source}: {_dotted(loc)} = nan: allowed: a number (NaN is not one)")
    return printable(f"{source}: {_dotted(loc)} = {shown(value)}: {msg.removeprefix('Value error, ')}")


def parse_spec(data: Any, source: str = "<spec>", base_dir: Path | None = None) -> Spec:
    """Validate a mapping into a :class:`Spec`; raise :class:`SpecError` with one line per problem."""
    if not isinstance(data, dict):
        raise SpecError([f"{source}: (top level) = {type(data).__name__}: allowed: a mapping of keys"])
    try:
        spec = Spec.model_validate(data)
    except ValidationError as exc:
        raise SpecError([_format_error(source, e) for e in exc.errors()]) from None
    generation = spec.sample.generation
    if generation.file is not None:
        path = generation.file if generation.file.is_absolute() else (base_dir or Path.cwd()) / generation.file
        if not path.is_file():
            raise SpecError([f"{source}: sample.generation.file = {str(generation.file)!r}: "
                             f"allowed: an existing CSV file (looked for {path})"])
        spec = rebuild(spec, {"sample": {"generation": {"file": str(path.resolve())}}})
    return spec


def read_yaml(path: str | Path) -> Any:
    """The data of a YAML spec file: UTF-8 text, YAML 1.2 scalars, duplicate keys, merge keys and
    oversized or over-aliased documents refused (:mod:`orchestrator.spec.yaml12`); SpecError otherwise."""
    path = Path(path)
    if not path.is_file():
        raise SpecError([printable(f"{path}: (file): no such file")])
    try:
        size = path.stat().st_size
        if size > yaml12.MAX_BYTES:
            raise SpecError([printable(f"{path}: (file): {size} bytes: allowed: a spec of at most "
                                       f"{yaml12.MAX_BYTES} bytes")])
        raw = path.read_bytes()
    except OSError as exc:
        raise SpecError([printable(f"{path}: (file): cannot be read: {exc.strerror}")]) from None
    return load_yaml_text(decode_utf8(raw, str(path)), str(path))


def decode_utf8(raw: bytes, source: str) -> str:
    """UTF-8 text (a BOM allowed); SpecError naming the first bad byte otherwise."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        kind = "UTF-16" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else "not UTF-8"
        raise SpecError([printable(f"{source}: (file): {kind} text (byte 0x{raw[exc.start]:02x} at offset "
                                   f"{exc.start}): allowed: a UTF-8 text file")]) from None


def load_yaml_text(text: str, source: str) -> Any:
    """The data of YAML text (see :func:`read_yaml`), or SpecError with one line."""
    try:
        return yaml12.load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SpecError([printable(f"{source}: (yaml){where}: {problem}")]) from None
    except (RecursionError, MemoryError, ValueError) as exc:  # defensive: the limits should come first
        raise SpecError([printable(f"{source}: (yaml): {type(exc).__name__}: {shown(str(exc))}")]) from None


def load_spec(path: str | Path) -> Spec:
    """Read and validate a YAML spec file."""
    path = Path(path)
    return parse_spec(read_yaml(path), str(path), path.parent)


def nested(key: str, value: Any) -> dict[str, Any]:
    """``{"a": {"b": value}}`` for the dotted key ``"a.b"`` (an update for :func:`merge`)."""
    out: Any = value
    for part in reversed(key.split(".")):
        out = {part: out}
    return out


def merge(base: dict[str, Any], update: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``update`` merged in recursively (nested mappings merged, other values replaced)."""
    out = dict(base)
    for key, value in update.items():
        out[key] = merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def rebuild(spec: Spec, update: dict[str, Any]) -> Spec:
    """A new spec with ``update`` merged in, validated again (model_copy would not validate)."""
    return Spec.model_validate(merge(spec_to_dict(spec), update))


def spec_to_dict(spec: Spec) -> dict[str, Any]:
    """The normalized spec as plain JSON-able data (defaults filled in)."""
    return spec.model_dump(mode="json")


#: keys added to the spec model after specs without them were run: left out of the hash while
#: unset (None), so that a spec that does not use them keeps its hash, its run directory's name
#: and its finished runs across the upgrade
UNHASHED_WHEN_UNSET = (("sample", "width"), ("contact", "bond"), ("sample", "generation", "growth_rate"))


def identity_data(data: dict[str, Any]) -> dict[str, Any]:
    """A spec mapping as its identity hashes see it: the UNHASHED_WHEN_UNSET keys that are None
    left out (a copy; ``data`` is not changed)."""
    data = copy.deepcopy(data)
    for path in UNHASHED_WHEN_UNSET:
        parent: Any = data
        for key in path[:-1]:
            parent = parent.get(key) if isinstance(parent, dict) else None
        if isinstance(parent, dict) and path[-1] in parent and parent[path[-1]] is None:
            del parent[path[-1]]
    return data


def spec_hash(spec: Spec) -> str:
    """Eight hex digits identifying the resolved spec (and the packing file's content)."""
    data = identity_data(spec_to_dict(spec))
    generation = data["sample"]["generation"]
    if generation.get("file"):
        generation["file"] = hashlib.sha256(Path(generation["file"]).read_bytes()).hexdigest()
    blob = json.dumps(data, sort_keys=True, separators=(",", ":")).encode()
    return hashlib.sha256(blob).hexdigest()[:8]


def membrane_and_wall(membrane: Spec, wall: Spec) -> tuple[Spec, Spec]:
    """A membrane test and its rigid-wall twin on the same packing: both take ``wall``'s Lamé
    wall (the membrane run as its isotropic wall), so the two runs are identical up to the
    installation of the membrane; the twin is named ``<name>_wall``."""
    lame = spec_to_dict(wall)["boundary"]
    data = spec_to_dict(membrane)
    data["boundary"]["isotropic_wall"] = lame
    return (parse_spec(data, "membrane copy"),
            parse_spec(dict(data, name=data["name"] + "_wall", boundary=lame), "wall copy"))
