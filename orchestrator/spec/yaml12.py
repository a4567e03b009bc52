"""Reading YAML safely: YAML 1.2 core-schema scalars, duplicate keys refused, and limits.

PyYAML implements YAML 1.1, where ``010`` is 8 (octal), ``1:30`` is 90 (base 60), ``yes`` is
true and ``1e7`` is a string. Here scalars follow the YAML 1.2 core schema: ``010`` is 10,
``0o10`` is 8, ``0x10`` is 16, ``1e7`` and ``1.0e-3`` are floats, ``.inf``/``.nan`` are floats,
only ``true``/``false`` are booleans, and ``1:30`` or ``yes`` stay strings (which a number or
boolean field then refuses). Merge keys (``<<``) are refused in plain words. Limits keep a
small hostile file from costing minutes: its size, its nesting depth, the number of aliases,
the size of the data once aliases are expanded, and the digits of an integer.
"""

from __future__ import annotations

import re
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.constructor import ConstructorError, SafeConstructor
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.resolver import BaseResolver
from yaml.scanner import Scanner

MAX_BYTES = 1 << 20
MAX_DEPTH = 32
MAX_ALIASES = 64
MAX_NODES = 100_000  # scalars, lists and mappings once every alias is expanded
MAX_DIGITS = 30


class YamlLimitError(yaml.YAMLError):
    """The document breaks one of the limits (or uses a refused feature); ``line`` is 1-based."""

    def __init__(self, problem: str, mark: Any = None):
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = mark


class _Resolver12(BaseResolver):
    """Implicit tags of the YAML 1.2 core schema (plus the merge key, to refuse it by name)."""


_Resolver12.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                                  list("tTfF"))
_Resolver12.add_implicit_resolver("tag:yaml.org,2002:int", re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"),
                                  list("-+0123456789"))
_Resolver12.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"),
    list("-+0123456789."))
_Resolver12.add_implicit_resolver("tag:yaml.org,2002:null", re.compile(r"^(?:~|null|Null|NULL|)$"),
                                  ["~", "n", "N", ""])
_Resolver12.add_implicit_resolver("tag:yaml.org,2002:merge", re.compile(r"^<<$"), ["<"])


class _Composer(Composer):
    """Counts aliases and nesting depth while composing."""

    def __init__(self) -> None:
        super().__init__()
        self._aliases = 0
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise YamlLimitError(f"more than {MAX_ALIASES} aliases (*name): allowed: at most {MAX_ALIASES}",
                                     self.peek_event().start_mark)
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise YamlLimitError(f"nested more than {MAX_DEPTH} levels deep: allowed: at most {MAX_DEPTH}",
                                 self.peek_event().start_mark)
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


class _Constructor(SafeConstructor):
    """Scalars by YAML 1.2 rules; mappings with text keys, no duplicates, no merge keys."""

    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
        text = str(self.construct_scalar(node))
        digits = text.lstrip("+-")
        if len(digits) > MAX_DIGITS:
            raise ConstructorError(None, None, f"an integer of {len(digits)} digits: allowed: at most {MAX_DIGITS}",
                                   node.start_mark)
        if digits.startswith("0o"):
            return int(text.replace("0o", "", 1), 8)
        if digits.startswith("0x"):
            return int(text.replace("0x", "", 1), 16)
        return int(text, 10)

    def construct_yaml_float(self, node: yaml.ScalarNode) -> float:
        text = str(self.construct_scalar(node))
        lowered = text.lower()
        if lowered.endswith(".inf"):
            return float("-inf") if text.startswith("-") else float("inf")
        if lowered == ".nan":
            return float("nan")
        return float(text)

    def construct_yaml_bool(self, node: yaml.ScalarNode) -> bool:
        return str(self.construct_scalar(node)).lower() == "true"

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        if not isinstance(node, yaml.MappingNode):
            raise ConstructorError(None, None, f"expected a mapping, found {node.id}", node.start_mark)
        mapping: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise ConstructorError(None, None, "merge keys (<<) are not supported: write the keys out",
                                       key_node.start_mark)
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, str):
                raise ConstructorError(None, None, f"a key that is a {type(key).__name__}, not a name: allowed: "
                                       "key names (text)", key_node.start_mark)
            if key in mapping:
                raise ConstructorError(None, None, f"duplicate key {key[:60]!r}", key_node.start_mark)
            mapping[key] = self.construct_object(value_node, deep=True)
        return mapping


for _tag, _method in (("int", _Constructor.construct_yaml_int), ("float", _Constructor.construct_yaml_float),
                      ("bool", _Constructor.construct_yaml_bool)):
    _Constructor.add_constructor(f"tag:yaml.org,2002:{_tag}", _method)
_Constructor.add_constructor("tag:yaml.org,2002:map", lambda loader, node: loader.construct_mapping(node))


class Loader12(Reader, Scanner, Parser, _Composer, _Constructor, _Resolver12):
    """PyYAML's safe loading with the YAML 1.2 core schema and the limits of this module."""

    def __init__(self, stream: Any) -> None:
        Reader.__init__(self, stream)
        Scanner.__init__(self)
        Parser.__init__(self)
        _Composer.__init__(self)
        _Constructor.__init__(self)
        _Resolver12.__init__(self)


def _check_expanded_size(data: Any) -> None:
    """Refuse data that aliases blow up (the 'billion laughs' shape): count nodes, stop early."""
    count, stack = 0, [data]
    while stack:
        item = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise YamlLimitError(f"more than {MAX_NODES} values once aliases are expanded: allowed: at most "
                                 f"{MAX_NODES}")
        if isinstance(item, dict):
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)


def load(text: str) -> Any:
    """The data of one YAML document (yaml.YAMLError, with a mark where known, on any problem)."""
    if len(text) > MAX_BYTES:
        raise YamlLimitError(f"{len(text)} characters: allowed: at most {MAX_BYTES}")
    loader = Loader12(text)
    try:
        data = loader.get_single_data()
    finally:
        loader.dispose()
    _check_expanded_size(data)
    return data
