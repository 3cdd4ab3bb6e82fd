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
from .robot import ClosedLoopRobot
from .tree import Tree

__all__ = ["ClosedLoopRobot", "Loop", "Tree"]
