"""Pages of docs/ generated from the code (the spec and CLI references): write, check or print."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Callable, Optional


def page_main(prog: str, description: str, page: Path, render: Callable[[], str], command: str,
              argv: Optional[list[str]] = None) -> int:
    """``--write`` the page, ``--check`` that the committed one is current (exit 1 if stale), or
    print it."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--write", action="store_true", help=f"write docs/{page.name}")
    group.add_argument("--check", action="store_true", help="exit 1 if the committed page differs")
    args = parser.parse_args(argv)
    text = render()
    if args.write:
        page.write_text(text, encoding="utf-8")
        print(f"wrote {page}")
    elif args.check:
        if not page.is_file() or page.read_text(encoding="utf-8") != text:
            print(f"{page} is stale: run {command}", file=sys.stderr)
            return 1
    else:
        sys.stdout.write(text)
    return 0
