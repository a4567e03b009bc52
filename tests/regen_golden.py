"""Regenerate the golden rendered decks on purpose: python -m tests.regen_golden"""

from __future__ import annotations

from pathlib import Path

from orchestrator.api import render_spec
from orchestrator.specio import load_spec

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = Path(__file__).resolve().parent / "golden"
CASES = {"smoke": ROOT / "configs" / "smoke.yaml"}
COMPARED = ("in.triaxial", "plan.json", "particles.data", "top.stl", "bot.stl")


def rendered_files(config: Path) -> dict[str, str]:
    files = render_spec(load_spec(config), str(config)).files
    return {name: files[name] for name in COMPARED}


def main() -> None:
    for case, config in CASES.items():
        out = GOLDEN / case
        out.mkdir(parents=True, exist_ok=True)
        for name, text in rendered_files(config).items():
            (out / name).write_text(text)
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
