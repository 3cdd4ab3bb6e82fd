"""Test helpers: where the example-robot-data URDFs are, and an independent reference GIM.

The reference dynamics here is deliberately naive and shares no code with ``dynsimp.core``: plain
forward kinematics with 4x4 products and geometric Jacobians at each mass centre,
``M = sum_k (Jv_k^T m_k Jv_k + Jw_k^T I_k Jw_k)``. It uses only :attr:`Robot.placements` from the
model, so it works for DH and URDF robots alike.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path

import numpy as np
import pytest

from dynsimp.model import Robot


@functools.cache
def _erd_root() -> Path | None:
    # example-robot-data 6 ships only files under the installed (cmeel) prefix; search for them
    # instead of hard-coding the Python version in the path
    for prefix in {Path(sys.prefix), Path(sys.base_prefix)}:
        for found in prefix.glob("lib/python*/site-packages/cmeel.prefix/share/example-robot-data/robots"):
            return found
        direct = prefix / "share/example-robot-data/robots"
        if direct.is_dir():
            return direct
    return None


def erd_path(relpath: str) -> Path:
    """Path of a file of example-robot-data's ``robots`` directory; skips the test if it is missing."""
    root = _erd_root()
    if root is None:
        pytest.skip("example-robot-data is not installed")
    path = root / relpath
    if not path.is_file():
        pytest.skip(f"example-robot-data has no {relpath}")
    return path


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def _frames(robot: Robot, q) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, bool]]:
    """Per joint: world axis direction, a point on the axis, the link pose, whether revolute."""
    pose = robot.base.matrix
    out = []
    for (pre, axis, post), joint, qk in zip(robot.placements, robot.joints, np.asarray(q, dtype=float), strict=True):
        at_joint = pose @ pre
        motion = np.eye(4)
        if joint.is_revolute:
            motion[:3, :3] = _rotation(axis, qk)
        else:
            motion[:3, 3] = axis * qk
        pose = at_joint @ motion @ post
        out.append((at_joint[:3, :3] @ axis, at_joint[:3, 3], pose, joint.is_revolute))
    return out


def _jacobians(robot: Robot, q) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Per link: linear and angular Jacobian of its mass centre, its world com and world inertia."""
    frames = _frames(robot, q)
    n = robot.dof
    out = []
    for k, link in enumerate(robot.links):
        pose = frames[k][2]
        com = pose[:3, :3] @ np.asarray(link.inertial.com, dtype=float) + pose[:3, 3]
        jv, jw = np.zeros((3, n)), np.zeros((3, n))
        for j in range(k + 1):
            z, p, _, revolute = frames[j]
            if revolute:
                jv[:, j] = np.cross(z, com - p)
                jw[:, j] = z
            else:
                jv[:, j] = z
        inertia = pose[:3, :3] @ link.inertial.tensor @ pose[:3, :3].T
        out.append((jv, jw, com, inertia))
    return out


def reference_gim(robot: Robot, q) -> np.ndarray:
    """Mass matrix from geometric Jacobians at the mass centres, plus the armature on the diagonal."""
    m = np.diag([float(j.armature) for j in robot.joints])
    for link, (jv, jw, _, inertia) in zip(robot.links, _jacobians(robot, q), strict=True):
        m += link.inertial.mass * jv.T @ jv + jw.T @ inertia @ jw
    return m


def reference_gravity(robot: Robot, q) -> np.ndarray:
    """Joint torques that hold the arm against gravity: ``g(q) = -sum_k m_k Jv_k^T gravity``."""
    gravity = np.asarray(robot.gravity, dtype=float)
    g = np.zeros(robot.dof)
    for link, (jv, _, _, _) in zip(robot.links, _jacobians(robot, q), strict=True):
        g -= link.inertial.mass * jv.T @ gravity
    return g
