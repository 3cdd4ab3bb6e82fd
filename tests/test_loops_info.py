"""``dynsimp info`` of a closed-loop arm: tree, loops, actuated joints, reference, mobility.

References: the tree's parents as the example file declares them (read here with plain YAML),
the mobility of a planar parallelogram by Gruebler's count, and the closure gap of the five-bar
from its planar kinematics written out in the test.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import yaml
from typer.testing import CliRunner

from dynsimp import models
from dynsimp.cli import app

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def declared_parents(path: Path) -> list[tuple[str, str]]:
    """(joint, parent link) as the file says: 'parent' or the previous joint's link."""
    data = yaml.safe_load(path.read_text())
    out, previous = [], data.get("base_link", "base")
    for spec in data["joints"]:
        out.append((spec["name"], spec.get("parent", previous)))
        previous = spec["link"]["name"]
    return out


def test_info_json_fivebar_and_palletizer():
    runner = CliRunner()
    for name in ("fivebar", "palletizer"):
        result = runner.invoke(app, ["info", name, "--json"])
        assert result.exit_code == 0, result.output
        data = json.loads(result.output)
        tree = data["closed_loop"]["tree"]
        assert [(j["joint"], j["parent"]) for j in tree] == declared_parents(EXAMPLES / f"{name}.yaml")
        raw = yaml.safe_load((EXAMPLES / f"{name}.yaml").read_text())
        assert data["closed_loop"]["actuated"] == raw["actuated"]
        assert [j["role"] == "actuated" for j in tree] == [j["name"] in raw["actuated"] for j in raw["joints"]]
        assert [lp["name"] for lp in data["loops"]] == [lp["name"] for lp in raw["loops"]]
        # one planar loop (3 independent rows) closes 4 of the joints: Gruebler, 5 bars and 5 revolute
        # pairs in the plane give mobility 3 (5 - 1) - 2 * 5 = 2; the palletizer's yaw adds one
        check = data["closed_loop"]["mobility"]
        assert check["mobility"] == {"fivebar": 2, "palletizer": 3}[name] == len(raw["actuated"])
        assert check["passive_rank"] == len(tree) - len(raw["actuated"])
        # the JSON is the model file: it loads back as the same arm
        from dynsimp.io.modelfile import parse_loop_model

        del data["closed_loop"]
        assert parse_loop_model(data) == models.get(name)


def test_info_fivebar_closure_gap_from_planar_kinematics():
    arm = models.fivebar()
    q1, qe, q2, qk = arm.reference  # motor1, elbow, motor2, knee (tree order of the file)
    rear = 0.5 * np.array([math.cos(q1), math.sin(q1)]) - 0.2 * np.array([math.cos(q1 + qe), math.sin(q1 + qe)])
    tip = 0.2 * np.array([math.cos(q2), math.sin(q2)]) + 0.5 * np.array([math.cos(q2 + qk), math.sin(q2 + qk)])
    expected = float(np.linalg.norm(rear - tip))
    result = CliRunner().invoke(app, ["info", "fivebar", "--json"])
    gap = json.loads(result.output)["closed_loop"]["mobility"]["closure_gap_m"]["parallelogram"]
    assert expected < 1e-12 and gap < 1e-12
    # the text output names the tree, the loop, the roles and how mobility was measured
    text = CliRunner().invoke(app, ["info", "fivebar"])
    assert text.exit_code == 0, text.output
    for piece in ("parent", "upper_arm", "actuated q2", "passive", "parallelogram", "rank 2", "-90°", "mass [kg]"):
        assert piece in text.output, piece
