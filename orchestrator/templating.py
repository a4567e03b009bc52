"""The Jinja environment: strict (undefined variables fail), one tested number filter.

Templates are searched first in ``./templates`` (a user's override folder, or this repo's
top-level folder when working from a checkout), then in the packaged copy.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import jinja2



def _packaged_dir() -> Path:
    """The templates shipped with the package (top-level templates/ in a checkout)."""
    try:
        import importlib.util

        found = importlib.util.find_spec("orchestrator.templates")
        if found and found.submodule_search_locations:
            return Path(list(found.submodule_search_locations)[0])
    except ModuleNotFoundError:
        pass
    return Path(__file__).resolve().parent.parent / "templates"


PACKAGED_DIR = _packaged_dir()


def num(value: float | int) -> str:
    """Format a number for a solver input: full precision, never inf/nan, never a bare token."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"num filter expects a number, got {type(value).__name__}: {value!r}")
    if isinstance(value, int):
        return str(value)
    if not math.isfinite(value):
        raise ValueError(f"non-finite number in a solver input: {value!r}")
    text = repr(float(value))
    return text


def nums(values: list[float]) -> str:
    """Space-separated numbers."""
    return " ".join(num(v) for v in values)


@lru_cache(maxsize=4)
def environment(search_first: str | None = None) -> jinja2.Environment:
    """A strict environment; ``search_first`` (default ./templates) shadows the packaged one."""
    first = Path(search_first) if search_first else Path.cwd() / "templates"
    paths = [str(p) for p in (first, PACKAGED_DIR) if p.is_dir()]
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(paths),
        undefined=jinja2.StrictUndefined,
        autoescape=False,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["num"] = num
    env.filters["nums"] = nums
    return env


def render_template(template: str, **context: object) -> str:
    """Render one template with the strict environment."""
    return environment().get_template(template).render(**context)
