"""Pack a :class:`~dynsimp.model.Robot` into the flat arrays the compiled kernels read.

Each body is described in its *joint frame* ``J_k = pose_{k-1} · pre_k · R_k · motion(q_k)``,
where the constant rotation ``R_k`` turns ``z`` onto the joint axis, so that every motion is a
plain ``Rz(q)`` or ``Tz(q)``. The link frame of the model is ``J_k · R_k^T · post_k``, so the
link's inertial data is carried into ``J_k`` once here, and the placement of joint ``k+1`` seen
from ``J_k`` is ``R_k^T · post_k · pre_{k+1} · R_{k+1}`` (with ``base · pre_1 · R_1`` first).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..model import Robot

# column layout of the packed parameter matrix P (one row per joint): placement rotation (row-major)
# and position in the previous joint frame, then mass, mass centre, central inertia
# (xx, yy, zz, xy, xz, yz) and armature in the joint frame, whose local z is the joint axis
ROT, POS, MASS, COM, INERTIA, ARMATURE = 0, 9, 12, 13, 16, 22
WIDTH = 23
#: The forward dynamics refuse a state whose GIM pivot ``D_i`` (the articulated inertia about, or
#: mass along, joint ``i``'s axis, armature included) is at most this fraction of the trace of the
#: 3x3 block it comes from (``D_i <= trace`` always): the GIM is singular or not positive
#: definite there, and a solve would return round-off divided by round-off. :func:`pack` applies
#: the same test to a joint that can never carry inertia.
PIVOT_TOLERANCE = 1e-10


class Packed(NamedTuple):
    """Kernel inputs: joint types (0 revolute, 1 prismatic), parameter rows, world gravity, the
    shape ``(n,)`` of one configuration, and the name of a joint that moves no inertia at all
    (then the GIM is singular), if any. A tuple, so that a single call unpacks it at once."""

    jtype: np.ndarray
    P: np.ndarray
    gravity: np.ndarray
    shape: tuple[int]
    massless_tip_joint: str | None = None

    @property
    def dof(self) -> int:
        return self.shape[0]


def z_onto(axis) -> np.ndarray:
    """A rotation taking ``z`` onto the unit vector ``axis`` (identity when they coincide).

    Example:
        >>> bool(np.allclose(z_onto([1.0, 0.0, 0.0]) @ [0, 0, 1], [1, 0, 0]))
        True
    """
    u = np.asarray(axis, dtype=float)
    u = u / np.linalg.norm(u)
    z = np.array([0.0, 0.0, 1.0])
    cos = float(u @ z)
    if cos > 1.0 - 1e-15:
        return np.eye(3)
    if cos < -1.0 + 1e-15:  # half turn about x
        return np.diag([1.0, -1.0, -1.0])
    w = np.cross(z, u)
    W = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    return np.eye(3) + W + W @ W / (1.0 + cos)


def pack(robot: Robot) -> Packed:
    """The packed arrays of a robot (cached on the robot by :func:`packed`).

    Example:
        >>> from dynsimp import models
        >>> pack(models.planar2r()).P.shape
        (2, 23)
    """
    n = robot.dof
    P = np.zeros((n, WIDTH))
    previous_post = robot.base.matrix
    for k, ((pre, axis, post), link) in enumerate(zip(robot.placements, robot.links, strict=True)):
        align = np.eye(4)
        align[:3, :3] = z_onto(axis)
        place = previous_post @ pre @ align
        P[k, ROT : ROT + 9] = place[:3, :3].reshape(9)
        P[k, POS : POS + 3] = place[:3, 3]
        to_joint = align.T @ post  # link frame -> joint frame J_k (align is a pure rotation)
        rot = to_joint[:3, :3]
        inertial = link.inertial
        P[k, MASS] = inertial.mass
        P[k, COM : COM + 3] = rot @ np.asarray(inertial.com, dtype=float) + to_joint[:3, 3]
        t = rot @ inertial.tensor @ rot.T
        P[k, INERTIA : INERTIA + 6] = (t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2])
        P[k, ARMATURE] = robot.joints[k].armature
        previous_post = to_joint
    jtype = np.array([0 if j.is_revolute else 1 for j in robot.joints], dtype=np.int64)
    return Packed(jtype, P, np.asarray(robot.gravity, dtype=float), (n,), _massless_tip_joint(robot, jtype, P))


def _massless_tip_joint(robot: Robot, jtype: np.ndarray, P: np.ndarray) -> str | None:
    """The innermost joint that can never carry inertia about its axis and has no armature: its
    distal links are all massless, or (revolute) only its own link has mass and all of it lies
    on the axis (a point mass or a rod on the axis), so the GIM is singular at every state."""
    found = None
    for k in range(len(jtype) - 1, -1, -1):
        if P[k + 1 :, MASS].any() or P[k + 1 :, INERTIA : INERTIA + 3].any():
            break
        m, (cx, cy, cz) = P[k, MASS], P[k, COM : COM + 3]
        ixx, iyy, izz = P[k, INERTIA : INERTIA + 3]
        if jtype[k] == 0:  # about the joint axis z of the joint frame; the trace of the rotational block
            about_axis, trace = izz + m * (cx * cx + cy * cy), ixx + iyy + izz + 2.0 * m * (cx * cx + cy * cy + cz * cz)
        else:
            about_axis, trace = m, 3.0 * m
        if about_axis + P[k, ARMATURE] <= PIVOT_TOLERANCE * (trace + P[k, ARMATURE]):
            found = robot.joints[k].name
    return found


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
