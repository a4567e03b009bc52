"""Rendered decks match the golden files (regenerate with python -m tests.regen_golden)."""

from __future__ import annotations

import pytest

from orchestrator.api import render_spec, with_engine
from orchestrator.spec.loading import load_spec

from .regen_golden import CASES, GOLDEN, package_copies, rendered_files


@pytest.mark.parametrize("case", sorted(CASES))
def test_render_matches_golden(case):
    for name, text in rendered_files(case).items():
        expected = (GOLDEN / case / name).read_text()
        assert text == expected, f"{case}/{name} differs from golden: rerun python -m tests.regen_golden if intended"


@pytest.mark.parametrize("case", sorted(CASES))
def test_rendered_package_code_is_the_package_file_verbatim(case):
    config, engine = CASES[case]
    files = render_spec(with_engine(load_spec(config), engine, str(config)), str(config)).files
    copies = package_copies(engine)
    for name, source in copies.items():
        assert files[name] == source.read_text(), f"{case}/{name} is not {source} verbatim"
    if engine == "yade":
        assert "triaxial.py" in copies and "ctt_control_stop.py" in copies
        # every rendered file is either golden or package code
        assert set(files) == set(copies) | set(rendered_files(case)), sorted(files)


def test_render_is_pure_and_deterministic():
    first = rendered_files("smoke")
    second = rendered_files("smoke")
    assert first == second


def test_undefined_template_variable_fails():
    import jinja2

    from orchestrator.core.templating import environment

    with pytest.raises(jinja2.UndefinedError):
        environment().from_string("{{ missing }}").render()
