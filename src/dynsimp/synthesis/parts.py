"""The parts of a link the design cannot change: bodies welded to it behind locked joints in its
URDF (a gripper's jaw). A design written back into the file keeps them as they are, so the convex
program designs only the rest of each link and takes them as fixed, known bodies (like a fixed
tool, ``carried`` in :func:`~dynsimp.synthesis.program.solve_design`): every design found can
then be written.

Example:
    >>> from dynsimp import models
    >>> locked_parameters(models.saha3()) is None   # a model file has no such parts
    True
"""

from __future__ import annotations

import numpy as np

from ..model import Robot


def locked_parameters(robot: Robot) -> np.ndarray | None:
    """``(n, 10)`` barycentric parameters of each link's locked parts (zero rows where there are
    none), or ``None`` when the robot has none."""
    from ..core.regressor import barycentric_parameters
    from ..io.urdf import locked_parts

    parts = locked_parts(robot)
    if parts is None:
        return None
    rows = np.zeros((robot.dof, 10))
    for k, part in enumerate(parts):
        if part is not None:
            rows[k] = barycentric_parameters(robot.with_inertials([part] * robot.dof))[k]
    return rows


def own_bodies(robot: Robot, parts: np.ndarray) -> Robot:
    """The robot with each link's body less its locked parts (what the program designs)."""
    from ..core.regressor import barycentric_parameters, inertial_from_barycentric

    own = barycentric_parameters(robot) - parts
    return robot.with_inertials([inertial_from_barycentric(p) for p in own])
