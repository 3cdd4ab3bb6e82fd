"""The designs committed in docs/designs (one per real arm, written by
docs/scripts/real_arm_verdicts.py with the command the docs show) still are what the docs say:
read by Pinocchio's own parser, the joint block's GIM is constant with a 1 kg payload at the
last link's frame origin and without it, and every body that differs from the original URDF's is
inside its link's collision-geometry envelope (its pseudo-inertia against quadrics built from the
envelope's centre, axes and sizes, not by dynsimp's code)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import dynsimp
from dynsimp.synthesis.envelopes import link_envelopes
from dynsimp.synthesis.requirements import sample_configurations
from robot_data import erd_path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("real_arm_verdicts", ROOT / "docs" / "scripts" / "real_arm_verdicts.py")
verdicts = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(verdicts)

DESIGNS = {  # file: (arm, first joint, last joint)
    "ur5-invariant-joints5-6.urdf": ("UR5", 5, 6),
    "panda-invariant-joints6-7.urdf": ("Panda", 6, 7),
    "z1-invariant-joints6-7.urdf": ("Z1", 6, 7),
}


@pytest.mark.parametrize("filename", sorted(DESIGNS))
def test_committed_design_is_invariant_and_inside_its_envelopes(filename):
    arm, first, last = DESIGNS[filename]
    relative, tip = verdicts.ARMS[arm]
    urdf = erd_path(relative)
    robot = dynsimp.load(urdf, tip=tip)
    original = verdicts.pin_model(str(urdf), robot)
    design = verdicts.pin_model(str(ROOT / "docs" / "designs" / filename), robot)
    carried = design.copy()
    point = robot.placements[-1][2][:3, 3]
    carried.appendBodyToJoint(design.njoints - 1, pin.Inertia(1.0, point, np.zeros((3, 3))), pin.SE3.Identity())
    Q = sample_configurations(robot, 60, np.random.default_rng(11))
    block = slice(first - 1, last)
    for model in (design, carried, original):
        data = model.createData()
        Ms = np.array([pin.crba(model, data, verdicts.pin_config(model, q)) for q in Q])
        Ms = np.triu(Ms) + np.transpose(np.triu(Ms, 1), (0, 2, 1))
        spread = np.ptp(Ms[:, block, block], axis=0).max() / np.abs(np.diagonal(Ms, axis1=1, axis2=2)).max()
        if model is original:
            assert spread > 1e-5  # the check can fail: the original's block varies
        else:
            assert spread < 1e-8
    changed = 0
    for k, envelope in enumerate(link_envelopes(robot)):
        before, after = original.inertias[k + 1], design.inertias[k + 1]
        if np.allclose(before.toDynamicParameters(), after.toDynamicParameters(), rtol=0, atol=1e-12):
            continue
        changed += 1
        J = verdicts.pseudo_inertia(after, robot.placements[k][2])
        assert min(float(np.sum(J * Q)) for Q in verdicts.envelope_quadrics(envelope)) / J[3, 3] >= -1e-6, k + 1
        # the original body of that link was outside or differently placed: the design changed it
        J0 = verdicts.pseudo_inertia(before, robot.placements[k][2])
        assert not np.allclose(J, J0)
    assert changed >= 1
