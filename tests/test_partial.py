"""Partial goals (--joints, --elements) and payloads, checked with Pinocchio on the written URDF.

* the block or the elements asked for are constant / zero by Pinocchio's CRBA and gravity on
  the written design, while the rest of the GIM still varies (nothing more was imposed);
* links outside a ``--joints`` block keep their data exactly;
* a payload: the design is checked with Pinocchio carrying 0, MASS/2 and MASS at the given
  point (a separate body on a fixed joint, added to the written URDF's model); a payload whose
  own contribution varies is reported infeasible, and Pinocchio shows that contribution varying.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from dynsimp import models
from dynsimp.synthesis.requirements import Goal
from no_envelopes import simplify

CONF = 500
TOL = 1e-8
pytestmark = pytest.mark.filterwarnings("ignore:Solution may be inaccurate")


def sweep(model: pin.Model, count: int = 200, seed: int = 5):
    data = model.createData()
    rng = np.random.default_rng(seed)
    Ms, gs = [], []
    for _ in range(count):
        q = rng.uniform(-math.pi, math.pi, model.nq)
        M = pin.crba(model, data, q)
        Ms.append(np.triu(M) + np.triu(M, 1).T)
        gs.append(pin.computeGeneralizedGravity(model, data, q).copy())
    return np.array(Ms), np.array(gs)


def written(result, tmp_path, name="design"):
    path = tmp_path / f"{name}.urdf"
    result.save(path)
    return pin.buildModelFromUrdf(str(path))


def carrying(model: pin.Model, mass: float, position) -> pin.Model:
    """The Pinocchio model with a point mass on its last joint's body (frame of that body)."""
    out = model.copy()
    out.appendBodyToJoint(model.njoints - 1, pin.Inertia(mass, np.asarray(position, float), np.zeros((3, 3))),
                          pin.SE3.Identity())
    return out


def test_parse_partial_goals():
    assert Goal.parse("invariant", joints="1,3-4").joints == (1, 3, 4)
    assert Goal.parse("decoupled", elements="i_10_2,g3").elements == (("i", 10, 2), ("g", 3, 3))
    with pytest.raises(ValueError, match="joints"):
        Goal.parse("invariant", joints="a-b")
    with pytest.raises(ValueError, match="elements"):
        Goal.parse("invariant", elements="x12")
    with pytest.raises(ValueError, match="joint 4 does not exist"):
        simplify(models.saha3(), "invariant", joints="2-5")


def test_joint_block_invariant_by_pinocchio(tmp_path):
    arm = models.saha3()
    result = simplify(arm, "invariant", joints="2-3", configurations=CONF)
    assert result.feasible, result.reason
    assert result.modified.links[0].inertial == arm.links[0].inertial  # outside the block: kept
    M, _ = sweep(written(result, tmp_path))
    scale = np.abs(np.diagonal(M, axis1=1, axis2=2)).max()
    block = M[:, 1:, 1:]
    assert np.ptp(block, axis=0).max() < TOL * scale
    assert np.ptp(M[:, 0, 0]) > 1e-3 * scale  # i_11 was not asked for, and still varies
    data = result.to_dict()
    assert data["joints"] == [2, 3] and data["feasible"]


def test_elements_by_pinocchio(tmp_path):
    arm = models.saha3()
    result = simplify(arm, "invariant", elements="i33,i32,g3", configurations=CONF)
    assert result.feasible, result.reason
    M, g = sweep(written(result, tmp_path))
    scale = np.abs(np.diagonal(M, axis1=1, axis2=2)).max()
    assert np.ptp(M[:, 2, 2]) < TOL * scale and np.ptp(M[:, 2, 1]) < TOL * scale
    assert np.abs(g[:, 2]).max() < TOL * 9.81 * 7.0
    assert np.ptp(M[:, 1, 1]) > 1e-3 * scale or np.ptp(M[:, 0, 0]) > 1e-3 * scale  # the rest is free
    assert np.abs(g[:, 1]).max() > 1e-3  # g_2 not asked for


def test_payload_on_the_axis_keeps_the_goal(tmp_path):
    # planar2r: link 2's frame sits at its tip (distal DH), so (-0.4, 0, 0) is on the joint-2 axis
    arm = models.planar2r()
    where = (-0.4, 0.0, 0.0)
    result = simplify(arm, "invariant", payload=f"0..2@{','.join(map(str, where))}", configurations=CONF)
    assert result.feasible, result.reason
    checks = result.payload_checks
    assert [c["mass"] for c in checks] == [0.0, 1.0, 2.0] and all(c["meets"] for c in checks)
    model = written(result, tmp_path)
    # the written URDF's joint frame is the frame after the joint motion; the link (DH) frame
    # is ``post`` from there (as in tests/pin_reference.py)
    post = arm.placements[-1][2]
    at = post[:3, :3] @ np.asarray(where) + post[:3, 3]
    for mu in (0.0, 1.0, 2.0):  # both ends and the middle, by Pinocchio
        M, _ = sweep(carrying(model, mu, at) if mu else model)
        assert np.ptp(M, axis=0).max() < TOL * np.abs(M).max(), mu
    assert result.to_dict()["payload"]["mass"] == 2.0


def test_payload_off_the_axis_is_infeasible_and_really_varies(tmp_path):
    arm = models.planar2r()
    result = simplify(arm, "invariant", payload="0..1", configurations=CONF)  # at the tip
    assert not result.feasible and result.structural and "payload itself breaks" in result.reason
    assert "linear in the payload mass" in result.certificate
    # Pinocchio: the payload's own contribution to i_11 changes with q2 (any design of the links)
    model = written(simplify(arm, "invariant", configurations=CONF), tmp_path)
    M0, _ = sweep(model)
    M1, _ = sweep(carrying(model, 1.0, arm.placements[-1][2][:3, 3]))  # the last link frame's origin
    assert np.ptp(M1[:, 0, 0] - M0[:, 0, 0]) > 0.1


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--payload", "heavy"], "--payload must be MASS"),
        (["--payload", "-1"], "positive"),
        (["--joints", "1-9"], "joint 4 does not exist"),
        (["--elements", "q12"], "--elements"),
        (["--objective", "fastest"], "unknown objective"),
    ],
)
def test_cli_bad_partial_options(option, message):
    from typer.testing import CliRunner

    from dynsimp.cli import app

    res = CliRunner().invoke(app, ["simplify", "saha3", "--goal", "invariant", *option])
    assert res.exit_code == 2 and message in res.output, res.output
