"""What every part that moves an arm shares: each joint's range of motion and the minimum-jerk
profile. The synthesis samples and prices designs over these ranges, and the controllers track
these profiles, so both use this one definition.

Example:
    >>> import dynsimp
    >>> from dynsimp.motion import joint_ranges, min_jerk_profile
    >>> joint_ranges(dynsimp.models.planar2r()).shape
    (2, 2)
    >>> [float(v) for v in min_jerk_profile(0.5)]   # half-way: half the stroke, peak rate 15/8
    [0.5, 1.875, 0.0]
"""

from __future__ import annotations

import numpy as np

from .model import Robot


def joint_range(joint) -> tuple[float, float]:
    """Lower and upper value of one joint: its limits, or a full turn (revolute, ``+-pi``) and
    ``+-1 m`` (prismatic) when it has none (or when they are empty). A revolute joint whose limits
    span more than any float (``+-1e308``) gets a full turn too: it repeats after one, and the span
    would overflow every sampler; such a prismatic joint is an error."""
    from .model import ModelError

    default = np.pi if joint.is_revolute else 1.0
    low = joint.limits.lower if joint.limits.lower is not None else -default
    high = joint.limits.upper if joint.limits.upper is not None else default
    if high <= low:
        low, high = -default, default
    if not np.isfinite(high - low):
        if not joint.is_revolute:
            raise ModelError(
                f"limits {low:g}..{high:g} are too wide to sample (their span is no finite number of metres)",
                joint=joint.name,
                field="limit",
            )
        low, high = -default, default
    return float(low), float(high)


def joint_ranges(robot: Robot) -> np.ndarray:
    """``(n, 2)`` lower and upper value of each joint (:func:`joint_range`)."""
    return np.array([joint_range(j) for j in robot.joints], dtype=float).reshape(robot.dof, 2)


def min_jerk_profile(u):
    """The minimum-jerk rest-to-rest profile ``s(u) = 10u^3 - 15u^4 + 6u^5`` on ``u`` in [0, 1]
    and its first two derivatives with respect to ``u``: ``(s, s', s'')``.

    It minimises the integral of the squared jerk with rest at both ends: the Euler-Lagrange
    equation ``s^(6) = 0`` makes it a quintic, and ``s(0) = 0``, ``s(1) = 1`` with ``s'`` and
    ``s''`` zero at both ends fix its six coefficients. Divide ``s'`` by the move's duration
    ``T`` and ``s''`` by ``T^2`` for rates in time.
    """
    u = np.asarray(u, dtype=float)
    return (
        10 * u**3 - 15 * u**4 + 6 * u**5,
        30 * u**2 - 60 * u**3 + 30 * u**4,
        60 * u - 180 * u**2 + 120 * u**3,
    )
