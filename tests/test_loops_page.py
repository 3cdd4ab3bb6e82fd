"""The closed-loop page's generator (docs/scripts/make_loops_page.py) asserts every claim it
prints; this test runs it into a temporary file, so that a claim that stops holding fails here."""

from __future__ import annotations

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "docs" / "scripts" / "make_loops_page.py"


def test_the_loops_page_builds(tmp_path):
    spec = importlib.util.spec_from_file_location("make_loops_page", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text = module.build(out=tmp_path / "loops-paper.md")  # every claim is an assert inside
    for heading in ("## 1.", "## 2.", "## 3.", "## 4."):
        assert heading in text
    assert "the transmission ratio of loop fourbar changes with the configuration" in text
