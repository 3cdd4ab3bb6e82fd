"""Closed-loop arms: a spanning tree of joints, loop closures and the actuated joints.

A layer over the serial core: the tree's dynamics are sums of the core's serial chains
(:mod:`dynsimp.loops.tree`), the closure gives the velocity map ``G = dq/dq_a``
(:mod:`dynsimp.loops.robot`), and the dynamics in the actuated coordinates are projections
``M_r = G^T M G``, ``g_r = G^T g`` (:mod:`dynsimp.loops.reduced`). ``dynsimp.gim`` and the other
dynamics functions accept a :class:`ClosedLoopRobot` with actuated coordinates.

Example:
    >>> import dynsimp
    >>> arm = dynsimp.models.fivebar()
    >>> isinstance(arm, ClosedLoopRobot), arm.dof
    (True, 2)
"""

from __future__ import annotations

from .closure import Loop
from .robot import ClosedLoopRobot, refuse_closed_loop
from .tree import Tree

__all__ = ["ClosedLoopRobot", "Loop", "Tree", "refuse_closed_loop"]


def _reduced_dynamics(robot: ClosedLoopRobot):
    """The algorithms ``dynsimp.gim`` & co. hand a closed-loop robot to: the core lies below this
    package and does not import it, so it asks the model; the hook is attached here, where both
    the model and :mod:`dynsimp.loops.reduced` are known (imported on first use: numeric engine)."""
    from . import reduced

    return reduced


# Python runs this file before any dynsimp.loops module, so every ClosedLoopRobot has the hook.
ClosedLoopRobot.reduced_dynamics = property(_reduced_dynamics)  # type: ignore[attr-defined]
