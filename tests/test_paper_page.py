"""The paper page's generator (docs/scripts/make_paper_page.py) asserts every verdict it prints;
these tests run it, into a temporary folder, so that a claim that stops holding fails here too."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "docs" / "scripts" / "make_paper_page.py"


@pytest.fixture(scope="module")
def page():
    spec = importlib.util.spec_from_file_location("make_paper_page", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_whole_page_builds(page, tmp_path):
    out, figures = tmp_path / "paper.md", tmp_path / "figures"
    page.build(out=out, figures_dir=figures)  # every verdict is an assert inside
    text = out.read_text()
    assert "# Part II" in text and "## The verified modified arm" in text
    linked = re.findall(r"\]\(figures/([^)]+\.png)\)", text)
    assert len(linked) == 3
    for name in linked:
        assert (figures / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_printed_steps_are_not_sufficient(page):
    designs = page.paper_designs()
    assert not page.is_invariant(designs["D0"][0])  # the printed Steps 1-6
    assert page.is_invariant(designs["D1"][0])  # Step 6 corrected
    assert not page.is_invariant(designs["D2"][0])  # d2y = 0, which the printed list omits


def test_conditions_solved_symbolically_match_the_readable_set(page):
    solution = page.invariant_solution()
    page.check_readable(solution)
