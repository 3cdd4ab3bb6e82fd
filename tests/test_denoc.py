"""The explicit DeNOC matrices (seed eqs. 2-6) against Pinocchio and their own algebra."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import dynsimp
from pin_reference import PinReference, pin_model
from random_robots import random_robot

ROBOTS = [("saha3", None), ("puma560", None), ("stanford", None)] + [("random", seed) for seed in range(12)]


def robot_for(name: str, seed: int | None):
    if name == "random":
        return random_robot(np.random.default_rng(seed), n=int(np.random.default_rng(seed).integers(1, 8)))
    return dynsimp.models.get(name)


@pytest.mark.parametrize(("name", "seed"), ROBOTS)
def test_decomposition_gives_pinocchio_gim(name, seed):
    robot = robot_for(name, seed)
    rng = np.random.default_rng(99 if seed is None else seed)
    ref = PinReference(robot)
    armature = np.diag([j.armature for j in robot.joints])
    for _ in range(3):
        q = rng.uniform(-2.0, 2.0, robot.dof)
        D = dynsimp.denoc_matrices(robot, q)
        expected = ref.gim(q)
        assert np.allclose(D.T_d.T @ D.T_l.T @ D.M @ D.T_l @ D.T_d + armature, expected, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize(("name", "seed"), ROBOTS)
def test_stacked_twists_are_pinocchio_velocities(name, seed):
    """``N qd`` stacks ``[w_i; v(O_i)]``; Pinocchio's joint velocity, world-aligned at the joint
    frame origin, is the same twist with the linear part first."""
    robot = robot_for(name, seed)
    model = pin_model(robot)
    data = model.createData()
    rng = np.random.default_rng(7 if seed is None else seed + 1)
    q, qd = rng.uniform(-2.0, 2.0, (2, robot.dof))
    pin.forwardKinematics(model, data, q, qd)
    twists = (dynsimp.denoc_matrices(robot, q).N @ qd).reshape(robot.dof, 6)
    for k in range(robot.dof):
        v = pin.getVelocity(model, data, k + 1, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        assert np.allclose(twists[k, :3], v.angular, atol=1e-12)
        assert np.allclose(twists[k, 3:], v.linear, atol=1e-12)


def test_propagation_matrices_compose_and_invert():
    """Seed eq. (6): A_ik A_kj = A_ij, A_ii = 1, and A_ij^-1 is the shift back."""
    robot = robot_for("random", 3)
    D = dynsimp.denoc_matrices(robot, np.random.default_rng(1).uniform(-2, 2, robot.dof))
    n = robot.dof
    for i in range(n):
        assert np.array_equal(D.A[i, i], np.eye(6))
        for j in range(i + 1):
            for k in range(j, i + 1):
                assert np.allclose(D.A[i, k] @ D.A[k, j], D.A[i, j], atol=1e-14)
            back = dynsimp.core.denoc.twist_propagation(D.origins[j] - D.origins[i])
            assert np.allclose(back @ D.A[i, j], np.eye(6), atol=1e-14)
