"""The designs committed in docs/designs (one per real arm, written by
docs/scripts/real_arm_verdicts.py with the command the docs show) still are what the docs say:
read by Pinocchio's own parser, the joint block's GIM is constant (``invariant``) or its gravity
torques vanish (``balanced``) with a 1 kg payload at the last link's frame origin and without it,
and every body that differs from the original URDF's keeps its structure: the moved part (the
design less half the original with ``redistribute``, less all of it with counterweights) is a
physical body inside its link's collision-geometry envelope (its pseudo-inertia against quadrics
built from the envelope's centre, axes and sizes, not by dynsimp's code), no denser than steel."""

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

DESIGNS = {  # file: (arm, goal, first joint, last joint, the fraction of the original kept)
    "panda-invariant-joints6-7.urdf": ("Panda", "invariant", 6, 7, 0.5),
}
STEEL = 7850.0


@pytest.mark.parametrize("filename", sorted(DESIGNS))
def test_committed_design_meets_its_goal_and_keeps_its_structure(filename):
    arm, goal, first, last, keep = DESIGNS[filename]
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
        if goal == "invariant":
            Ms = np.array([pin.crba(model, data, verdicts.pin_config(model, q)) for q in Q])
            Ms = np.triu(Ms) + np.transpose(np.triu(Ms, 1), (0, 2, 1))
            left = np.ptp(Ms[:, block, block], axis=0).max() / np.abs(np.diagonal(Ms, axis1=1, axis2=2)).max()
        else:
            gs = np.array([pin.computeGeneralizedGravity(model, data, verdicts.pin_config(model, q)) for q in Q])
            left = np.abs(gs[:, block]).max() / (9.81 * sum(i.mass for i in model.inertias))
        if model is original:
            assert left > 1e-5  # the check can fail: the original misses the goal
        else:
            assert left < 1e-8
    changed = 0
    for k, envelope in enumerate(link_envelopes(robot)):
        before, after = original.inertias[k + 1], design.inertias[k + 1]
        if np.allclose(before.toDynamicParameters(), after.toDynamicParameters(), rtol=0, atol=1e-12):
            continue
        changed += 1
        J0 = verdicts.pseudo_inertia(before, robot.placements[k][2])
        moved = verdicts.pseudo_inertia(after, robot.placements[k][2]) - keep * J0
        m = moved[3, 3]
        assert m > 0 and np.linalg.eigvalsh(moved).min() >= -1e-6 * m, k + 1
        assert min(float(np.sum(moved * Q)) for Q in verdicts.envelope_quadrics(envelope)) / m >= -1e-6, k + 1
        # no denser than steel: tr(Sigma_c) at least a steel ball's (3/5) m r^2, r = (3 m / (4 pi rho))^(1/3)
        central = np.trace(moved[:3, :3]) - moved[:3, 3] @ moved[:3, 3] / m
        assert central >= 0.6 * m * (3 * m / (4 * np.pi * STEEL)) ** (2 / 3) * (1 - 1e-6), k + 1
    assert changed >= 1
