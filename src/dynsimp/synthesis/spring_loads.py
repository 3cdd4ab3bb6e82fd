"""What an arm's springs load: their peak tension, the force at each attachment, the bearing loads.

A spring of tension ``T`` pulls each of its two attachment points toward the other with ``|T|``:
that is the load on the pin or eye it hangs from, so a spring's **peak tension** over the states
is the load its two attachments must carry. A body carrying several spring ends takes their
resultant; and for a serial arm the spring forces on the links beyond joint ``j`` reach the base
through joint ``j``'s bearing, so the **force through joint** ``j`` is the resultant of the
spring forces on links ``j..n`` (a spring between two of those links cancels there; one from
the base to link ``k`` loads joints ``1..k``). It is the force part of the load the springs add
to the bearing (their moments about the axis are the joint torques the springs take or give;
the moments across the axis are not reported). For a closed-loop arm the closure forces share
the load between the tree's joints, so only the springs' tensions and the forces on the bodies
are given.

Every figure is the largest over the states given (the price's sampled configurations and its
reference motion), in N.

Example:
    >>> import numpy as np
    >>> from dynsimp import models
    >>> from dynsimp.model import Spring
    >>> arm = models.planar2r()
    >>> arm = arm.replace(springs=(Spring("s", "base", (0, 0.3, 0), arm.link_names[1], (0, 0, 0), 100.0),))
    >>> loads = spring_loads(arm, np.zeros((1, 2)))
    >>> [round(f, 6) for f in (*loads.peak_tension, *loads.joint_force)]   # 100 N/m x 0.9487 m, both joints
    [94.86833, 94.86833, 94.86833]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..loops.robot import ClosedLoopRobot
from ..loops.tree import Tree
from ..model import Robot


@dataclass(frozen=True)
class SpringLoads:
    """Peak figures of an arm's springs (N): per spring its tension (largest ``|T|``) and the
    least tension (negative: compressed somewhere), per body the resultant spring force on it,
    per joint (serial arms) the spring force through its bearing."""

    springs: tuple[str, ...]
    peak_tension: list[float]
    least_tension: list[float]
    bodies: tuple[str, ...]
    body_force: list[float]
    joint_force: list[float] | None

    def to_dict(self) -> dict:
        """The ``"springs"`` part of the price's JSON.

        Example:
            >>> SpringLoads(("s",), [5.0], [1.0], ("base", "l1"), [5.0, 5.0], [5.0]).to_dict()["peak_tension"]
            {'s': 5.0}
        """
        return {
            "peak_tension": dict(zip(self.springs, self.peak_tension, strict=True)),
            "least_tension": dict(zip(self.springs, self.least_tension, strict=True)),
            "body_force": dict(zip(self.bodies, self.body_force, strict=True)),
            "joint_force": self.joint_force,
        }


def serial_tree(robot: Robot) -> Tree:
    """The serial arm as a :class:`~dynsimp.loops.tree.Tree` (each joint on the previous link),
    for the tree's batched kinematics and spring forces.

    Example:
        >>> from dynsimp import models
        >>> serial_tree(models.planar2r()).parents
        (-1, 0)
    """
    return Tree(
        robot.name, robot.joints, robot.links, tuple(range(-1, robot.dof - 1)), robot.convention, robot.gravity,
        robot.base, robot.base_link, robot.springs,
    )


def spring_loads(robot: Robot | ClosedLoopRobot, Q) -> SpringLoads | None:
    """The springs' peak figures over configurations ``Q`` ``(N, n)`` (a closed-loop arm's:
    actuated coordinates), or ``None`` for an arm without springs (module docstring).

    Example:
        >>> from dynsimp import models
        >>> spring_loads(models.planar2r(), np.zeros((3, 2))) is None
        True
    """
    if not robot.springs:
        return None
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    if isinstance(robot, ClosedLoopRobot):
        tree, Qt = robot.tree, robot.assemble(Q)
    else:
        tree, Qt = serial_tree(robot), Q
    tension = tree.spring_tensions(Qt)
    force = tree.spring_forces(Qt)  # on each spring's b end; the a end takes -force
    on_body = np.zeros((Qt.shape[0], tree.dof + 1, 3))  # index 0: the base, k + 1: link k
    for s, spring in enumerate(tree.springs):
        on_body[:, tree.link_index(spring.link_a) + 1] -= force[:, s]
        on_body[:, tree.link_index(spring.link_b) + 1] += force[:, s]
    joint = None
    if not isinstance(robot, ClosedLoopRobot):  # joint j carries links j..n
        beyond = np.cumsum(on_body[:, :0:-1], axis=1)[:, ::-1]
        joint = np.linalg.norm(beyond, axis=2).max(axis=0).tolist()
    return SpringLoads(
        tuple(sp.name for sp in tree.springs),
        np.abs(tension).max(axis=0).tolist(),
        tension.min(axis=0).tolist(),
        (tree.base_link, *tree.link_names),
        np.linalg.norm(on_body, axis=2).max(axis=0).tolist(),
        joint,
    )
