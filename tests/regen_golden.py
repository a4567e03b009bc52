"""Regenerate the golden rendered inputs on purpose: python -m tests.regen_golden"""

from __future__ import annotations

from pathlib import Path

from orchestrator.api import render_spec, with_engine
from orchestrator.spec.loading import load_spec

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = Path(__file__).resolve().parent / "golden"
SMOKE = ROOT / "configs" / "smoke.yaml"
#: case -> (config, engine)
CASES = {"smoke": (SMOKE, "liggghts"), "smoke_yade": (SMOKE, "yade")}
COMPARED = {
    "liggghts": ("in.triaxial", "plan.json", "particles.data", "top.stl", "bot.stl"),
    "yade": ("params.json", "plan.json"),
}


def package_copies(engine: str) -> dict[str, Path]:
    """Rendered files that are verbatim copies of package code (compared with the package file,
    not with a golden copy): YADE's driver and the control modules it imports."""
    if engine != "yade":
        return {}
    from orchestrator.engines.yade import render

    return {render.SCRIPT: render.DRIVER, **render.control_files()}


def rendered_files(case: str) -> dict[str, str]:
    config, engine = CASES[case]
    spec = with_engine(load_spec(config), engine, str(config))
    files = render_spec(spec, str(config)).files
    return {name: files[name] for name in COMPARED[engine]}


def main() -> None:
    for case in CASES:
        out = GOLDEN / case
        out.mkdir(parents=True, exist_ok=True)
        for name, text in rendered_files(case).items():
            (out / name).write_text(text)
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
