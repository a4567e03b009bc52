"""Rendered decks match the golden files (regenerate with python -m tests.regen_golden)."""

from __future__ import annotations

import pytest

from .regen_golden import CASES, GOLDEN, rendered_files


@pytest.mark.parametrize("case", sorted(CASES))
def test_render_matches_golden(case):
    for name, text in rendered_files(case).items():
        expected = (GOLDEN / case / name).read_text()
        assert text == expected, f"{case}/{name} differs from golden: rerun python -m tests.regen_golden if intended"


def test_render_is_pure_and_deterministic():
    first = rendered_files("smoke")
    second = rendered_files("smoke")
    assert first == second


def test_undefined_template_variable_fails():
    import jinja2

    from orchestrator.core.templating import environment

    with pytest.raises(jinja2.UndefinedError):
        environment().from_string("{{ missing }}").render()
