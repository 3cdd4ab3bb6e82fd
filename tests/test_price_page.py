"""The price examples of docs/synthesis.md (docs/scripts/make_price_section.py) assert every figure
they print against Pinocchio; this test runs the script into a temporary copy of the page, so that
a claim that stops holding fails here."""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import pytest

from robot_data import erd_path

DOCS = Path(__file__).resolve().parents[1] / "docs"
SCRIPT = DOCS / "scripts" / "make_price_section.py"


@pytest.mark.filterwarnings("ignore:Solution may be inaccurate")
def test_the_price_examples_build_and_their_claims_hold(tmp_path):
    erd_path("ur_description/urdf/ur5_robot.urdf")  # skips when example-robot-data is missing
    spec = importlib.util.spec_from_file_location("make_price_section", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    page = tmp_path / "synthesis.md"
    shutil.copy(DOCS / "synthesis.md", page)
    module.build(page, tmp_path / "figures")  # every claim is an assert inside
    text = page.read_text()
    section = text.split("<!-- price-examples:start -->", 1)[1].split("<!-- price-examples:end -->", 1)[0]
    assert section.count("| joint | speed limit |") == 3 and "The pace matters" in section
    assert text.count("<!-- price-examples:start -->") == 1
    assert (tmp_path / "figures" / "ur5-wrist-invariant-torques.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
