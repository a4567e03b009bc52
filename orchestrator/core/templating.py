"""The Jinja environment: sandboxed, strict (undefined variables fail), one tested number filter.

Templates come from the package (the top-level templates/ folder of a checkout). A folder of
replacement templates is used only when named explicitly, with the environment variable
``CTT_TEMPLATES``; the current directory is never searched, so running ctt inside a downloaded
folder never runs that folder's templates. Templates are rendered in Jinja's immutable sandbox:
a template can format the values it is given, not call into Python.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Optional

import jinja2
import jinja2.sandbox

from orchestrator.core.errors import CttError

TEMPLATES_VARIABLE = "CTT_TEMPLATES"


class TemplateError(CttError):
    """A template could not be found or rendered, or tried something the sandbox forbids."""


def _packaged_dir() -> Path:
    """The templates shipped with the package (top-level templates/ in a checkout)."""
    try:
        import importlib.util

        found = importlib.util.find_spec("orchestrator.templates")
        if found and found.submodule_search_locations:
            return Path(list(found.submodule_search_locations)[0])
    except ModuleNotFoundError:
        pass
    return Path(__file__).resolve().parents[2] / "templates"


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


@dataclass(frozen=True)
class TemplateSource:
    """Where templates come from: the shipped ones, or an explicitly named override folder first."""

    override: Optional[Path] = None
    #: sha256 of the override folder's templates (relative names and contents); None: shipped only
    digest: Optional[str] = None

    def describe(self) -> str:
        return "shipped" if self.override is None else f"{self.override} (sha256 {self.digest})"


def folder_digest(folder: Path) -> str:
    """sha256 over the relative names and contents of every ``*.j2`` file below ``folder``."""
    h = hashlib.sha256()
    for path in sorted(folder.rglob("*.j2")):
        h.update(str(path.relative_to(folder)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def template_source() -> TemplateSource:
    """The template source in force: ``$CTT_TEMPLATES`` if set (it must name a folder), else shipped."""
    named = os.environ.get(TEMPLATES_VARIABLE)
    if not named:
        return TemplateSource()
    folder = Path(named)
    if not folder.is_dir():
        raise TemplateError(f"{TEMPLATES_VARIABLE} = {named[:200]!r}: allowed: an existing folder of templates "
                            "(unset it to use the shipped ones)")
    folder = folder.resolve()
    return TemplateSource(folder, folder_digest(folder))


@lru_cache(maxsize=4)
def environment(source: TemplateSource = TemplateSource()) -> jinja2.Environment:
    """A strict, sandboxed environment; an override folder shadows the packaged templates."""
    paths = [str(p) for p in (source.override, PACKAGED_DIR) if p is not None and p.is_dir()]
    env = jinja2.sandbox.ImmutableSandboxedEnvironment(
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
    """Render one template with the strict, sandboxed environment."""
    source = template_source()
    try:
        return environment(source).get_template(template).render(**context)
    except jinja2.exceptions.SecurityError as exc:
        raise TemplateError(f"template {template} ({source.describe()}): refused by the sandbox: {exc}") from None
    except jinja2.exceptions.TemplateNotFound:
        raise TemplateError(f"template {template}: not found ({source.describe()})") from None
    except jinja2.exceptions.TemplateSyntaxError as exc:
        raise TemplateError(f"template {exc.filename or template} line {exc.lineno}: {exc.message}") from None
