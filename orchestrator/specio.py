"""Loading spec files: YAML in, a validated :class:`Spec` out, or one clear line per problem."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from .errors import SpecError
from .spec import Spec



class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate keys and reads ``1e7`` as a float (YAML 1.2 style)."""


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    mapping: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node)
        if key in mapping:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark)
        mapping[key] = loader.construct_object(value_node, deep=True)
    return mapping


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:\d+\.\d*|\.\d+|\d+)[eE][-+]?\d+$"),
    list("-+0123456789."),
)


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The model class that owns the last key of ``loc`` (for listing allowed keys)."""
    model: Any = Spec
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part) if isinstance(model, type) and issubclass(model, BaseModel) else None
        if field is None:
            return None
        annotation = field.annotation
        args = [a for a in getattr(annotation, "__args__", ()) if isinstance(a, type)]
        candidates = [annotation] + args
        for arg in list(candidates):
            candidates += [a for a in getattr(arg, "__args__", ()) if isinstance(a, type)]
        model = next((c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None)
        if model is None:
            return None
    return model


def _dotted(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _format_error(source: str, err: dict[str, Any]) -> str:
    loc = tuple(p for p in err["loc"] if p not in ("lame_wall",))
    msg: str = err["msg"]
    value = err.get("input")
    if msg.startswith("Value error, @"):
        key, shown, allowed = msg[len("Value error, @"):].split("|", 2)
        return f"{source}: {_dotted(loc + tuple(key.split('.')))} = {shown}: allowed: {allowed}"
    if err["type"] == "extra_forbidden":
        model = _model_at(loc)
        allowed = ", ".join(model.model_fields) if model else "see the docs"
        return f"{source}: {_dotted(loc)}: unknown key; allowed keys here: {allowed}"
    if err["type"] == "missing":
        return f"{source}: {_dotted(loc)}: required key is missing"
    return f"{source}: {_dotted(loc)} = {value!r}: {msg.removeprefix('Value error, ')}"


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
    """The data of a YAML file (duplicate keys rejected, ``1e7`` a float); SpecError otherwise."""
    path = Path(path)
    if not path.is_file():
        raise SpecError([f"{path}: (file): no such file"])
    try:
        return yaml.load(path.read_text(), Loader=_StrictLoader)  # noqa: S506 (SafeLoader subclass)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SpecError([f"{path}: (yaml){where}: {problem}"]) from None


def load_spec(path: str | Path) -> Spec:
    """Read and validate a YAML spec file."""
    path = Path(path)
    return parse_spec(read_yaml(path), str(path), path.parent)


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


def spec_hash(spec: Spec) -> str:
    """Eight hex digits identifying the resolved spec (and the packing file's content)."""
    data = spec_to_dict(spec)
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
