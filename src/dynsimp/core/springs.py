"""Linear springs between bodies: their energy, tensions and the joint torques they need.

A spring (:class:`~dynsimp.model.Spring`) joins point ``a`` of one body to point ``b`` of
another. With ``x_a``, ``x_b`` the world positions, ``l = |x_a - x_b|`` and tension
``T = k (l - l_0)``, its energy is ``V = k (l - l_0)^2 / 2`` and the joint torques that hold the
arm against it are the gradient::

    dV/dq = T u^T (J_a - J_b),      u = (x_a - x_b) / l

with ``J_x`` the point Jacobian of a body point (column ``j``: ``e_j x (x - O_j)`` for a
revolute joint ``j`` that moves the body, ``e_j`` for a prismatic one, zero otherwise). For a
zero free length ``T u = k (x_a - x_b)``, which stays defined when the ends meet. The equation of
motion becomes ``I qdd + C qd + g + dV/dq = tau`` (:func:`dynsimp.inverse_dynamics` adds the
last term when the robot has springs).

The poses are computed here from the model's placements in plain NumPy (the link frames the
springs' points are given in), apart from the compiled recursions, which carry joint frames.

Example:
    >>> import numpy as np
    >>> from dynsimp import models
    >>> from dynsimp.model import Spring
    >>> arm = models.planar2r()
    >>> upper = arm.links[0].name  # its frame (standard DH: distal) is at (0.5, 0, 0) when q = 0
    >>> arm = arm.replace(springs=(Spring("s", arm.base_link, (0.5, 0, 0.2), upper, (0, 0, 0), 100.0),))
    >>> round(float(spring_energy(arm, [0.0, 0.0])), 6)   # 100 N/m stretched 0.2 m
    2.0
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from ..model import Robot, Spring


def _motions(axis: np.ndarray, values: np.ndarray, revolute: bool) -> np.ndarray:
    """The 4x4 motions ``(N, 4, 4)`` of a joint about (revolute) or along (prismatic) a unit
    ``axis`` by each of ``values``."""
    out = np.repeat(np.eye(4)[None], values.shape[0], axis=0)
    if revolute:
        u = axis / np.linalg.norm(axis)
        W = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
        sin, cos = np.sin(values)[:, None, None], np.cos(values)[:, None, None]
        out[:, :3, :3] = np.eye(3) + sin * W + (1.0 - cos) * (W @ W)  # Rodrigues
    else:
        out[:, :3, 3] = values[:, None] * axis
    return out


def link_frames(robot: Robot, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World poses of the base (index 0) and of each link frame (index ``k + 1``), shape
    ``(n + 1, 4, 4)``, with each joint's axis point ``O_k`` and unit direction ``e_k`` (world);
    for a batch ``q`` of shape ``(N, n)`` each gains a leading ``N``.

    Example:
        >>> from dynsimp import models
        >>> frames, O, e = link_frames(models.planar2r(), [0.0, 0.0])
        >>> frames.shape, O.shape
        ((3, 4, 4), (2, 3))
    """
    single, Q = _batch(robot, q)
    N, n = Q.shape[0], robot.dof
    frames = np.empty((N, n + 1, 4, 4))
    O, e = np.empty((N, n, 3)), np.empty((N, n, 3))
    frames[:, 0] = robot.base.matrix
    for k, ((pre, axis, post), joint) in enumerate(zip(robot.placements, robot.joints, strict=True)):
        before = frames[:, k] @ pre
        O[:, k], e[:, k] = before[:, :3, 3], before[:, :3, :3] @ axis
        frames[:, k + 1] = before @ _motions(axis, Q[:, k], joint.is_revolute) @ post
    return (frames[0], O[0], e[0]) if single else (frames, O, e)


def _ends(robot: Robot, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[tuple[int, int]]]:
    """World positions ``(N, s, 3)`` of every spring's two ends in a batch of ``frames``, and the
    body index (0 = base) of each end."""
    index = {robot.base_link: 0, **{name: k + 1 for k, name in enumerate(robot.link_names)}}
    N = frames.shape[0]
    xa, xb = np.empty((N, len(robot.springs), 3)), np.empty((N, len(robot.springs), 3))
    bodies = []
    for s, spring in enumerate(robot.springs):
        ia, ib = index[spring.link_a], index[spring.link_b]
        xa[:, s] = frames[:, ia, :3, :3] @ np.asarray(spring.point_a, dtype=float) + frames[:, ia, :3, 3]
        xb[:, s] = frames[:, ib, :3, :3] @ np.asarray(spring.point_b, dtype=float) + frames[:, ib, :3, 3]
        bodies.append((ia, ib))
    return xa, xb, bodies


def _batch(robot: Robot, q) -> tuple[bool, np.ndarray]:
    Q = np.asarray(q, dtype=float)
    if Q.shape[-1:] != (robot.dof,) or Q.ndim not in (1, 2):
        raise ValueError(f"q has shape {Q.shape}; expected ({robot.dof},) or (N, {robot.dof}) for {robot.name}")
    return Q.ndim == 1, np.atleast_2d(Q)


# --- the formulas of one set of springs, shared with the spanning tree of a closed-loop arm
# (dynsimp.loops.tree), which finds the ends and the joints' axes by its own kinematics


def tensions(springs: Sequence[Spring], lengths: np.ndarray) -> np.ndarray:
    """Tension ``k (l - l_0)`` of each of ``springs`` at ``lengths`` (``(..., s)``, m).

    Example:
        >>> tensions([Spring("s", "base", (0, 0, 0), "l", (0, 0, 0), 100.0, 0.1)], np.array([0.3])).round(9)
        array([20.])
    """
    stiffness = np.array([sp.stiffness for sp in springs])
    free = np.array([sp.free_length for sp in springs])
    return stiffness * (lengths - free)


def energy(springs: Sequence[Spring], lengths: np.ndarray) -> np.ndarray:
    """Elastic energy ``sum k (l - l_0)^2 / 2`` (J) of ``springs`` at ``lengths`` (``(..., s)``, m),
    shape ``(...)``.

    Example:
        >>> round(float(energy([Spring("s", "base", (0, 0, 0), "l", (0, 0, 0), 100.0)], np.array([0.2]))), 9)
        2.0
    """
    stiffness = np.array([sp.stiffness for sp in springs])
    free = np.array([sp.free_length for sp in springs])
    return 0.5 * ((lengths - free) ** 2) @ stiffness


def end_force(spring: Spring, xa: np.ndarray, xb: np.ndarray) -> np.ndarray:
    """The force ``T u`` ``(N, 3)`` (N) that ``spring`` with ends at ``xa``, ``xb`` ``(N, 3)`` exerts
    on its ``b`` end, ``u = (x_a - x_b) / l`` (on its ``a`` end: the opposite force).

    Example:
        >>> spring = Spring("s", "base", (0, 0, 0), "l", (0, 0, 0), 100.0, 0.1)
        >>> end_force(spring, np.array([[0.0, 0.0, 0.3]]), np.zeros((1, 3))).round(9).tolist()   # 100 x 0.2 along +z
        [[0.0, 0.0, 20.0]]
    """
    d = xa - xb
    if spring.free_length == 0.0:
        return spring.stiffness * d  # T u, defined even when the ends meet
    # ends that meet: a real spring pushes in no defined direction, no force
    length = np.linalg.norm(d, axis=1, keepdims=True)
    safe = np.where(length > 0.0, length, 1.0)
    return np.where(length > 0.0, spring.stiffness * (length - spring.free_length) * d / safe, 0.0)


def add_end_torques(
    out: np.ndarray,
    force: np.ndarray,
    ends: Iterable[tuple[np.ndarray, Iterable[int]]],
    points: np.ndarray,
    axes: np.ndarray,
    revolute: Sequence[bool],
) -> None:
    """Add to the joint torques ``out`` ``(N, n)`` a spring's ``T u^T (J_a - J_b)``: ``force``
    ``(N, 3)`` is :func:`end_force`, ``ends`` its two ends ``(x_a, joints moving a)``, ``(x_b,
    joints moving b)``, with the point Jacobians' columns ``e_j x (x - O_j)`` (revolute) or ``e_j``
    (prismatic) from the joints' ``points`` ``O`` and unit ``axes`` ``e`` ``(N, n, 3)`` (world).

    Example:
        >>> out = np.zeros((1, 1))   # one revolute joint about z at the origin; end a at (1, 0, 0) on its body
        >>> add_end_torques(out, np.array([[0.0, 2.0, 0.0]]), [(np.array([[1.0, 0, 0]]), [0]), (np.zeros((1, 3)), [])],
        ...                 np.zeros((1, 1, 3)), np.array([[[0.0, 0, 1]]]), [True])
        >>> out.tolist()   # e x (x - O) . T u = (0, 1, 0) . (0, 2, 0)
        [[2.0]]
    """
    for (x, joints), sign in zip(ends, (1.0, -1.0), strict=True):
        for j in joints:
            column = np.cross(axes[:, j], x - points[:, j]) if revolute[j] else axes[:, j]
            out[:, j] += sign * np.einsum("ni,ni->n", force, column)


def spring_lengths(robot: Robot, q) -> np.ndarray:
    """Length of each spring (m), shape ``(s,)`` or ``(N, s)``.

    Example:
        >>> from dynsimp import models
        >>> spring_lengths(models.planar2r(), [0.0, 0.0]).shape   # no springs
        (0,)
    """
    single, Q = _batch(robot, q)
    xa, xb, _ = _ends(robot, link_frames(robot, Q)[0])
    out = np.linalg.norm(xa - xb, axis=2)
    return out[0] if single else out


def spring_tensions(robot: Robot, q) -> np.ndarray:
    """Tension ``k (l - l_0)`` of each spring (N; negative: compressed), shape ``(s,)`` or ``(N, s)``.

    Example:
        >>> from dynsimp import models
        >>> spring_tensions(models.planar2r(), [0.0, 0.0]).shape
        (0,)
    """
    return tensions(robot.springs, spring_lengths(robot, q))


def spring_energy(robot: Robot, q) -> np.ndarray | float:
    """Elastic energy ``sum k (l - l_0)^2 / 2`` of the springs (J).

    Example:
        >>> from dynsimp import models
        >>> spring_energy(models.planar2r(), [0.0, 0.0])
        0.0
    """
    total = energy(robot.springs, spring_lengths(robot, q))
    return float(total) if np.ndim(total) == 0 else total


def spring_torques(robot: Robot, q) -> np.ndarray:
    """Joint torques ``dV/dq`` that hold the arm against its springs, shape ``(n,)`` or ``(N, n)``.

    Example:
        >>> import numpy as np
        >>> from dynsimp import models
        >>> from dynsimp.model import Spring
        >>> arm = models.planar2r()
        >>> arm = arm.replace(springs=(Spring("s", arm.base_link, (0, 0.3, 0), arm.links[0].name, (0, 0, 0), 100.0),))
        >>> q = np.array([0.3, -0.2]); h = 1e-6
        >>> step = np.array([h, 0.0])
        >>> numeric = (spring_energy(arm, q + step) - spring_energy(arm, q - step)) / (2 * h)
        >>> bool(abs(spring_torques(arm, q)[0] - numeric) < 1e-6)
        True
    """
    single, Q = _batch(robot, q)
    out = np.zeros_like(Q)
    revolute = [j.is_revolute for j in robot.joints]
    frames, O, e = link_frames(robot, Q)
    xa, xb, bodies = _ends(robot, frames)
    for s, (spring, (ia, ib)) in enumerate(zip(robot.springs, bodies, strict=True)):
        # joints 1..body move a body (index j moves link j + 1)
        ends = ((xa[:, s], range(ia)), (xb[:, s], range(ib)))
        add_end_torques(out, end_force(spring, xa[:, s], xb[:, s]), ends, O, e, revolute)
    return out[0] if single else out
