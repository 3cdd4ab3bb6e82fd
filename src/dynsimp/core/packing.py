"""Pack a :class:`~dynsimp.model.Robot` into the flat arrays the compiled kernels read.

Each body is described in its *joint frame* ``J_k = pose_{k-1} · pre_k · motion_k(q_k)``, the
frame right after the motion; the link frame of the model is ``J_k · post_k``, so the link's
inertial data is carried into ``J_k`` once here, and the placement of joint ``k+1`` seen from
``J_k`` is ``post_k · pre_{k+1}`` (``base · pre_1`` for the first joint).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Robot
from . import kernels as K


@dataclass(frozen=True)
class Packed:
    """Kernel inputs: joint types (0 revolute, 1 prismatic), parameter rows, world gravity."""

    jtype: np.ndarray
    P: np.ndarray
    gravity: np.ndarray

    @property
    def dof(self) -> int:
        return int(self.jtype.shape[0])


def pack(robot: Robot) -> Packed:
    """The packed arrays of a robot (cached on the robot by :func:`packed`).

    Example:
        >>> from dynsimp import models
        >>> pack(models.planar2r()).P.shape
        (2, 26)
    """
    n = robot.dof
    P = np.zeros((n, K.WIDTH))
    previous_post = robot.base.matrix
    for k, ((pre, axis, post), link) in enumerate(zip(robot.placements, robot.links, strict=True)):
        place = previous_post @ pre
        P[k, K.ROT : K.ROT + 9] = place[:3, :3].reshape(9)
        P[k, K.POS : K.POS + 3] = place[:3, 3]
        P[k, K.AXIS : K.AXIS + 3] = axis / np.linalg.norm(axis)
        inertial = link.inertial
        rot = post[:3, :3]
        P[k, K.MASS] = inertial.mass
        P[k, K.COM : K.COM + 3] = rot @ np.asarray(inertial.com, dtype=float) + post[:3, 3]
        t = rot @ inertial.tensor @ rot.T
        P[k, K.INERTIA : K.INERTIA + 6] = (t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2])
        P[k, K.ARMATURE] = robot.joints[k].armature
        previous_post = post
    jtype = np.array([0 if j.is_revolute else 1 for j in robot.joints], dtype=np.int64)
    return Packed(jtype, P, np.asarray(robot.gravity, dtype=float))


_CACHE: dict[int, tuple[Robot, Packed]] = {}


def packed(robot: Robot) -> Packed:
    """:func:`pack`, memoized per robot object (robots are immutable)."""
    hit = _CACHE.get(id(robot))
    if hit is not None and hit[0] is robot:
        return hit[1]
    if len(_CACHE) > 256:
        _CACHE.clear()
    result = pack(robot)
    _CACHE[id(robot)] = (robot, result)
    return result
