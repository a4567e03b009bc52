"""Typed command-line values: each converter refuses what the option cannot mean, in one line."""

from __future__ import annotations

import argparse
import math
from typing import Callable

from orchestrator.core.errors import printable, shown


def _number(text: str, kind: type) -> float:
    try:
        value = kind(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"{shown(text)}: allowed: a{'n integer' if kind is int else ' number'}") from None
    if isinstance(value, float) and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{shown(text)}: allowed: a finite number")
    return value


def at_least(low: float, strict: bool, kind: type = float, what: str = "a number") -> Callable[[str], float]:
    """A finite number above ``low`` (``strict``) or at least ``low``, of type ``kind``."""
    def convert(text: str) -> float:
        value = _number(text, kind)
        if value < low or (strict and value == low):
            raise argparse.ArgumentTypeError(f"{shown(text)}: allowed: {what} {'>' if strict else '>='} {low:g}")
        return value
    convert.__name__ = f"{what} {'>' if strict else '>='} {low:g}"
    return convert


def positive(kind: type = float, what: str = "a number") -> Callable[[str], float]:
    """A finite number > 0."""
    return at_least(0, True, kind, what)


def non_negative(kind: type = float, what: str = "a number") -> Callable[[str], float]:
    """A finite number >= 0."""
    return at_least(0, False, kind, what)


def finite(text: str) -> float:
    """Any finite number."""
    return _number(text, float)


seconds = positive(float, "seconds")
count = positive(int, "a whole number")
pascals = positive(float, "a pressure in Pa")
metres = positive(float, "a length in m")


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2), control characters escaped."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, printable(f"{self.prog}: error: {message} (see {self.prog} --help)") + "\n")


def writable_folder(text: str) -> str:
    """A folder ctt may write into: existing and writable, or creatable below a writable folder
    (nothing is created here)."""
    import os
    from pathlib import Path

    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{shown(text)}: allowed: a folder (this is a file)")
    probe = path.absolute()
    while not probe.exists():
        probe = probe.parent
    trial = probe / f".ctt-write-test-{os.getpid()}"
    try:  # the only sure test: create a file there (root passes every permission bit)
        os.close(os.open(trial, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
        os.unlink(trial)
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"{shown(text)}: allowed: a folder ctt can write ({probe}: "
                                         f"{exc.strerror})") from None
    return text
