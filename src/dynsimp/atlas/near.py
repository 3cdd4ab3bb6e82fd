"""``dynsimp atlas --near MODEL --goal GOAL``: the architectures close to a given arm that reach a goal.

The atlas of the arm's number of joints is computed (or resumed) at the arm's *reach* as the
atlas measures it (:func:`atlas_reach`: the sum of its non-zero lengths and offsets after the
first joint's, plus half of each prismatic stroke), and its feasible architectures
for the goal are listed, nearest first: the number of joints whose type, twist, length or offset
must change (:func:`joint_changes`, the least over the equivalent descriptions of the arm), then
the price. The arm's own architecture, when its DH table is one of the atlas's (twists 0 or
±90°, ``theta = 0``), is marked.

Example:
    >>> from dynsimp import models
    >>> architecture_of(models.saha3()).code
    'R+a R0a R0a'
    >>> round(atlas_reach(models.saha3()), 3)
    0.8
"""

from __future__ import annotations

import math

from ..model import Robot
from .space import Architecture, JointSpec

__all__ = ["architecture_of", "atlas_reach", "joint_changes"]

_ANGLE = 1e-6  # rad: a twist this close to 0 or ±90° is that twist


def architecture_of(robot: Robot) -> Architecture | None:
    """The atlas architecture of a standard-DH arm (canonical), ``None`` when it has none."""
    if robot.convention != "standard":
        return None
    joints = []
    for joint in robot.joints:
        row = joint.dh
        twist = math.degrees(row.alpha)
        near = [t for t in (0, 90, -90) if abs(math.radians(twist - t)) < _ANGLE]
        if not near or abs(row.theta) > _ANGLE:
            return None
        kind = "R" if joint.is_revolute else "P"
        joints.append(JointSpec(kind, near[0], int(abs(row.a) > 0), int(abs(row.b) > 0 and kind == "R")))
    return Architecture(tuple(joints)).canonical()


def atlas_reach(robot: Robot) -> float:
    """The reach as the atlas counts it: its non-zero lengths ``a_k`` and revolute offsets
    ``b_k`` (``k >= 2``) summed, plus half of each prismatic stroke (limits; 1 m without)."""
    total = 0.0
    for k, joint in enumerate(robot.joints):
        row = joint.dh
        total += abs(row.a) if row is not None else 0.0
        if joint.is_revolute and k > 0 and row is not None:
            total += abs(row.b)
        if not joint.is_revolute:
            lo, hi = joint.limits.lower, joint.limits.upper
            total += 0.5 * ((hi - lo) if lo is not None and hi is not None else 1.0)
    return total


def joint_changes(a: Architecture, b: Architecture) -> int:
    """How many joints differ between ``b`` and the nearest description of ``a``."""
    return min(sum(x != y for x, y in zip(m.joints, b.joints, strict=True)) for m in a.orbit())


def near_rows(db: str, robot: Robot, goal: str, top: int) -> tuple[Architecture | None, list[dict]]:
    """The feasible results for ``goal`` in ``db``, nearest to ``robot`` first, then cheapest."""
    from .query import ranked

    own = architecture_of(robot)
    rows = ranked(db, goal, None, 10**9)
    for row in rows:
        arch = Architecture.parse(row["code"])
        row["changes"] = None if own is None else joint_changes(own, arch)
        row["is_model"] = own is not None and own.code == row["code"]
    rows.sort(key=lambda r: (r["changes"] if r["changes"] is not None else 0, r["added_mass"], r["peak_torque_sum"]))
    return own, rows[:top]
