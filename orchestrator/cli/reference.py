"""``docs/cli.md`` from the command line's argparse parser (:func:`orchestrator.cli.main.build_parser`).

    python -m orchestrator.cli.reference            # print the page
    python -m orchestrator.cli.reference --write    # write docs/cli.md
    python -m orchestrator.cli.reference --check    # exit 1 if the committed page is stale

The parser is built, never run. Every subcommand gets its help line, its usage and a table of its
arguments: the option strings, the value it takes (from the type converter of
:mod:`orchestrator.cli.types`, the choices or the metavar), how many, the default and the help
text. ``tests/test_docs_generated.py`` checks that the committed page equals :func:`render`.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Callable, Optional

from orchestrator.cli.main import build_parser
from orchestrator.core.generated import page_main

PAGE = Path(__file__).resolve().parents[2] / "docs" / "cli.md"
COMMAND = "python -m orchestrator.cli.reference --write"
USAGE_WIDTH = 100  # fixed, so that the page does not depend on the terminal
#: the description of an argument that has no help text in the parser: (command or "*", dest) -> text


def _number(value: Any) -> str:
    if isinstance(value, float):
        text = f"{value:g}"
        return (text if float(text) == value else repr(value)).replace("e+0", "e").replace("e+", "e")
    return str(value)


def _kind(converter: Optional[Callable[..., Any]]) -> str:
    """What a type converter accepts, in words."""
    if converter is None or converter is str:
        return "text"
    names = {int: "a whole number", float: "a number", "writable_folder": "a folder ctt can write",
             "finite": "a finite number"}
    if converter in names:
        return names[converter]  # type: ignore[index]
    name = getattr(converter, "__name__", "")
    if name in names:
        return names[name]
    cells = [c.cell_contents for c in getattr(converter, "__closure__", None) or ()]
    if int in cells and name.startswith("a number"):
        name = "a whole number" + name[len("a number"):]
    return name.replace(">=", "≥") or "text"


def _nargs(action: argparse.Action) -> str:
    nargs = action.nargs
    if isinstance(action, argparse._AppendAction) or isinstance(action, argparse._ExtendAction):
        return "repeatable" + (", one or more each" if nargs == "+" else "")
    return {None: "", "?": "optional", "*": "any number", "+": "one or more"}.get(nargs, str(nargs))  # type: ignore[arg-type]


def _value(action: argparse.Action) -> str:
    if action.nargs == 0:
        return "flag"
    kind = ("one of " + ", ".join(f"`{c}`" for c in action.choices)) if action.choices else _kind(action.type)
    many = _nargs(action)
    return f"{kind} ({many})" if many else kind


def _default(action: argparse.Action) -> str:
    if action.required:
        return "required"
    if action.nargs == 0 or action.default is None or action.default == argparse.SUPPRESS:
        return ""
    return f"`{_number(action.default)}`"


def _name(action: argparse.Action) -> str:
    if action.option_strings:
        metavar = action.metavar or action.dest.upper()
        return ", ".join(f"`{o}`" if action.nargs == 0 else f"`{o} {metavar}`" for o in action.option_strings)
    return f"`{action.metavar or action.dest.upper()}`"


def _help(command: str, action: argparse.Action) -> str:
    return (action.help or "").replace("%%", "%")


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _usage(parser: argparse.ArgumentParser) -> str:
    formatter = parser.formatter_class(prog=parser.prog, width=USAGE_WIDTH)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups, prefix="")
    return formatter.format_help().rstrip()


def subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    """(name, help, parser) of every subcommand, in the order they were added."""
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            out += [(name, helps.get(name, ""), sub) for name, sub in action.choices.items()]
    return out


def render() -> str:
    parser = build_parser()
    commands = subcommands(parser)
    lines = [
        "# Command-line reference",
        "",
        f"Generated from the parser in `orchestrator/cli/main.py` by `{COMMAND}`; do not edit by",
        "hand (`tests/test_docs_generated.py` fails when this page and the parser differ).",
        "",
        f"`{parser.prog}`: {parser.description}. Every command prints one line per problem and exits",
        "with code 2 on a bad spec or option, before anything runs; the exit codes are in",
        "[run-directories.md](run-directories.md#exit-codes). Values are SI (Pa, m, s).",
        "",
        "| command | what it does |",
        "| --- | --- |",
    ]
    lines += [f"| [`{parser.prog} {name}`](#{parser.prog}-{name}) | {_cell(text)} |" for name, text, _ in commands]
    for name, text, sub in commands:
        lines += ["", f"## {parser.prog} {name}", "", f"{text[:1].upper()}{text[1:]}.", "", "```text",
                  _usage(sub), "```", "", "| argument | value | default | description |", "| --- | --- | --- | --- |"]
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            lines.append(f"| {_name(action)} | {_cell(_value(action))} | {_cell(_default(action))} | "
                         f"{_cell(_help(name, action))} |")
    return "\n".join(lines) + "\n"


def main(argv: Optional[list[str]] = None) -> int:
    return page_main("python -m orchestrator.cli.reference", __doc__.split("\n")[0], PAGE, render, COMMAND, argv)


if __name__ == "__main__":
    raise SystemExit(main())
