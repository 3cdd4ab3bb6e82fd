"""The control page's generator (docs/scripts/make_control_page.py) asserts every claim it
prints; this test runs it into a temporary folder, so that a claim that stops holding fails here."""

from __future__ import annotations

import importlib.util
import re
import shutil
from pathlib import Path

from robot_data import erd_path

DOCS = Path(__file__).resolve().parents[1] / "docs"
SCRIPT = DOCS / "scripts" / "make_control_page.py"


def test_the_control_page_builds_and_its_claims_hold(tmp_path, monkeypatch):
    import dynsimp.control.cost

    monkeypatch.setattr(dynsimp.control.cost, "TIMED_CALLS", 50)  # no claim rests on the times
    erd_path("ur_description/urdf/ur5_robot.urdf")  # skips when example-robot-data is missing
    spec = importlib.util.spec_from_file_location("make_control_page", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    page = tmp_path / "control.md"
    shutil.copy(DOCS / "control.md", page)
    module.build(page, tmp_path / "figures" / "control")  # every claim is an assert inside
    text = page.read_text()
    assert "## The seed arm: saha3" in text and "## A real arm: UR5's major axes" in text
    linked = re.findall(r"\]\((figures/control/[^)]+\.png)\)", text)
    assert "## A decoupled design: the same PD response everywhere" in text
    assert len(linked) == 5
    for name in linked:
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
