"""The engines ctt drives, each behind one adapter (:class:`orchestrator.engines.base.Engine`).

``engine(name)`` is the only place that turns the spec's ``engine`` value into code.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from orchestrator.core.errors import SpecError
from orchestrator.engines.base import Engine, MappingError, Refusal, SolverCommand

if TYPE_CHECKING:
    from orchestrator.spec.model import Spec

__all__ = ["Engine", "MappingError", "Refusal", "SolverCommand", "ENGINE_NAMES", "engine", "check_engine"]

ENGINE_NAMES = ("liggghts", "yade")


def engine(name: str) -> Engine:
    """The adapter of the engine called ``name`` (the spec's ``engine``)."""
    if name == "liggghts":
        from orchestrator.engines.liggghts.adapter import LIGGGHTS

        return LIGGGHTS
    if name == "yade":
        from orchestrator.engines.yade.adapter import YADE

        return YADE
    raise ValueError(f"unknown engine {name!r}: allowed: {', '.join(ENGINE_NAMES)}")


def check_engine(spec: "Spec", source: str) -> None:
    """SpecError (one line per value) if the spec's engine cannot represent the spec."""
    refusals = engine(spec.engine).refusals(spec)
    if refusals:
        raise SpecError([r.line(source) for r in refusals])
