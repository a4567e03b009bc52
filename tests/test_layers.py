"""The package's layers, as the folders show them: data flows one way, and only the engine
adapters know which engine they are.

spec → plan → engine (render) → run → parse → analyse → report → api → series → diagnose → cli, notebook.
A module may import from its own layer and the layers below it, never from a layer above.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "orchestrator"
#: lowest first; a layer may import from the layers before it
LAYERS = [
    ("core",),
    ("spec", "control"),
    ("plan",),
    ("engines",),
    ("run",),
    ("parse",),
    ("analysis",),
    ("report",),
    ("api", "results", "templates"),
    ("series",),
    ("diagnose",),
    ("cli", "notebook"),
]
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}
ENGINES = ("liggghts", "yade")


def _modules() -> list[tuple[str, Path]]:
    return [(".".join(("orchestrator",) + p.relative_to(PACKAGE).with_suffix("").parts), p)
            for p in sorted(PACKAGE.rglob("*.py"))]


def _imports(path: Path) -> list[tuple[int, str]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out += [(node.lineno, node.module)] + [(node.lineno, f"{node.module}.{a.name}") for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level:
            out.append((node.lineno, "relative"))
        elif isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
    return [(line, name) for line, name in out if name == "relative" or name.split(".")[0] == "orchestrator"]


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] != "__init__" else "core"


def test_every_folder_of_the_package_has_a_layer():
    folders = {p.name for p in PACKAGE.iterdir() if p.is_dir() and not p.name.startswith("__")}
    modules = {p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__"}
    assert folders | modules <= set(RANK), f"no layer for {sorted((folders | modules) - set(RANK))}"


@pytest.mark.parametrize("module, path", _modules(), ids=lambda v: v if isinstance(v, str) else "")
def test_imports_go_down_the_layers(module, path):
    own = RANK[_layer(module)]
    for line, name in _imports(path):
        assert name != "relative", f"{path.name}:{line}: relative import (the package uses absolute ones)"
        if name == "orchestrator" or _layer(name) not in RANK:
            continue  # `from orchestrator import __version__`, or a name inside a top-level module
        target = RANK[_layer(name)]
        assert target <= own, f"{module}:{line} imports {name}: layer {_layer(name)} is above {_layer(module)}"


@pytest.mark.parametrize("module, path", _modules(), ids=lambda v: v if isinstance(v, str) else "")
def test_one_engine_adapter_never_imports_the_other(module, path):
    parts = module.split(".")
    if parts[1:2] != ["engines"] or len(parts) < 3 or parts[2] not in ENGINES:
        return
    other = next(e for e in ENGINES if e != parts[2])
    for line, name in _imports(path):
        assert not name.startswith(f"orchestrator.engines.{other}"), f"{module}:{line} imports {name}"


@pytest.mark.parametrize("module, path", _modules(), ids=lambda v: v if isinstance(v, str) else "")
def test_only_the_adapters_ask_which_engine_it_is(module, path):
    """No comparison with an engine's name outside orchestrator/engines (``engine == "yade"``)."""
    if module.startswith("orchestrator.engines"):
        return
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Compare):
            names = [n.value for n in [node.left, *node.comparators] if isinstance(n, ast.Constant)]
            assert not set(names) & set(ENGINES), f"{module}:{node.lineno} compares with an engine's name"
