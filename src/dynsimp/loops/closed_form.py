"""Closed-form assembly of planar four-bar loops: the passive angles by the triangle solution.

A loop whose joints (those on one branch of the loop and not the other) are all revolute about
parallel axes moves in a plane. If, once the actuated joints and the loops solved before it are
known, exactly two of its joints are unknown, the loop is a four-bar in disguise and closes in
closed form: the two unknown joints turn two rigid pieces about two known points (the *pivots*),
and the piece ends must meet. Two cases:

* **split**: one unknown joint on each branch. The closure point ``P`` is at distance ``r_1``
  (fixed) from the first joint's axis and ``r_2`` from the second's: ``P`` is an intersection of
  two circles about the known pivots ``c_1 = o_1``, ``c_2 = o_2``.
* **serial**: both unknown joints on one branch, ``j_1`` above ``j_2``; the other branch's point
  ``T`` is known. Then ``j_2``'s axis point is at ``r_1`` from ``c_1 = o_1`` and at ``r_2`` from
  ``c_2 = T`` (the triangle ``o_1, o_2, T`` of a loop cut next to the ground).

Either way the apex ``X`` of a triangle with base ``c_1 c_2`` (length ``d``) and sides ``r_1``,
``r_2`` (the law of cosines, in the loop's plane with normal ``n``):

    a = (d^2 + r_1^2 - r_2^2) / (2 d),   h = sigma sqrt(r_1^2 - a^2),
    X = c_1 + a x + h (n x x),           x = (c_2 - c_1) / d,

and the joint angles are the signed angles (about each joint's axis) from the pieces' current
directions to the ones through ``X``. ``sigma = +1`` or ``-1`` is the **branch** (the assembly mode
of the four-bar: which side of the line of pivots the apex lies on, seen along ``n``, which is
fixed in the loop's root link, so the branch does not depend on where the loop stands); the
reference configuration chooses it. ``h = 0`` is the four-bar's dead centre (the triangle is flat,
the passive joints are not determined by the actuated ones); ``r_1^2 < a^2`` means the loop
cannot close there.

Loops are solved in an order in which each has exactly two unknown joints (a palletizer's
level-keeping loop after the loops that give its elbow and bell crank). Loops for which no such
order exists (spatial loops, prismatic joints, more than two unknowns) have no closed form and
are assembled by Newton (:meth:`dynsimp.loops.ClosedLoopRobot.assemble`).

:func:`triangle_apex` is the one formula, written in elementary operations (``sqrt``, ``atan2``)
so that code generation can emit it; :class:`ClosedForm` applies it to a robot's loops.

Example:
    >>> import numpy as np
    >>> apex = triangle_apex(np.array([[0.0, 0.0]]), np.array([[2.0, 0.0]]), np.array([1.5]),
    ...                      np.array([1.5]), 1.0)
    >>> np.round(apex, 6).tolist()   # 1.5 from both ends of a base of 2: x = 1, y = +sqrt(1.25)
    [[1.0, 1.118034]]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import ModelError

#: Joint axes whose directions differ by less than this (sine of the angle) count as parallel.
PARALLEL_TOLERANCE = 1e-9


def triangle_apex(c1: np.ndarray, c2: np.ndarray, r1: np.ndarray, r2: np.ndarray, branch) -> np.ndarray:
    """Apex ``(N, 2)`` of the triangles with base ``c1 -> c2`` ``(N, 2)`` and sides ``r1`` (from
    ``c1``) and ``r2`` (from ``c2``), on the left of the base for ``branch = +1``, on the right
    for ``-1``. NaN where no such triangle exists (``|r1 - r2| <= d <= r1 + r2`` fails) or the
    base has zero length.

    Example:
        >>> import numpy as np
        >>> triangle_apex(np.zeros((1, 2)), np.array([[3.0, 0.0]]), np.array([5.0]), np.array([4.0]), -1)
        array([[ 3., -4.]])
    """
    c1, c2 = np.asarray(c1, dtype=float), np.asarray(c2, dtype=float)
    base = c2 - c1
    d = np.hypot(base[:, 0], base[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        a = (d * d + r1 * r1 - r2 * r2) / (2.0 * d)
        h = np.asarray(branch, dtype=float) * np.sqrt(r1 * r1 - a * a)
        x = base / d[:, None]
    normal = np.stack([-x[:, 1], x[:, 0]], axis=1)  # x turned +90 deg: the left of the base
    return c1 + a[:, None] * x + h[:, None] * normal


@dataclass(frozen=True)
class LoopSolution:
    """How one loop closes in closed form: its two unknown tree joints ``first`` and ``second``
    (``serial``: both on the branch to ``end``'s link, ``first`` above ``second``; otherwise
    ``first`` on the branch to ``link_a``, ``second`` on the branch to ``link_b``), the loop's
    plane normal ``normal`` in its root link's frame, and the reference's ``branch`` (+1 or -1)."""

    loop: int
    first: int
    second: int
    serial: bool
    end: str
    normal: tuple[float, float, float]
    branch: int


class ClosedForm:
    """The closed-form assembly of a closed-loop robot, or ``ClosedForm.of(robot) is None``.

    Example:
        >>> from dynsimp import models
        >>> arm = models.fivebar()
        >>> solution = ClosedForm.of(arm)
        >>> [(arm.tree.joint_names[s.first], arm.tree.joint_names[s.second], s.branch) for s in solution.steps]
        [('knee', 'elbow', 1)]
    """

    def __init__(self, robot, steps: tuple[LoopSolution, ...]) -> None:
        self.robot, self.steps = robot, steps

    @staticmethod
    def _order(robot, kin) -> tuple[list[tuple], list[int]]:
        """The loops' plans in an order that solves each from the ones before, and the loops left
        over (none of them has exactly two unknown joints in one plane)."""
        unknown = set(robot.passive_index.tolist())
        pending = list(range(len(robot.loops)))
        plans = []
        while pending:
            for i in pending:
                plan = _plan(robot, i, unknown, kin)
                if plan is not None:
                    break
            else:
                return plans, pending
            pending.remove(i)
            unknown -= {plan[0], plan[1]}
            plans.append((i, *plan))
        return plans, []

    @staticmethod
    def unsolved(robot) -> list[str]:
        """The names of the loops the closed form cannot solve (empty when :meth:`of` succeeds
        on the order of the loops; what a refusal names).

        Example:
            >>> from dynsimp import models
            >>> ClosedForm.unsolved(models.palletizer())
            []
        """
        kin = robot.tree.kinematics(np.asarray(robot.reference, dtype=float)[None, :])
        return [robot.loops[i].name for i in ClosedForm._order(robot, kin)[1]]

    @classmethod
    def of(cls, robot) -> ClosedForm | None:
        """The closed form of ``robot``'s loops, or ``None`` where some loop has none."""
        tree, closure = robot.tree, robot.closure
        reference = np.asarray(robot.reference, dtype=float)[None, :]
        kin = tree.kinematics(reference)
        plans, pending = cls._order(robot, kin)
        solved = {j for plan in plans for j in plan[1:3]}
        if pending or set(robot.passive_index.tolist()) - solved:
            return None
        steps = []
        for i, first, second, serial, end, normal in plans:
            R = kin.pose(closure.roots[i])[0, :3, :3]
            steps.append(LoopSolution(i, first, second, serial, end, tuple(float(v) for v in R.T @ normal), 0))
        solution = cls(robot, tuple(steps))
        # the branches the reference is on
        _, branches = solution._solve(reference.copy(), [None] * len(steps))
        if np.any(np.isnan(branches)):
            return None
        steps = [
            LoopSolution(s.loop, s.first, s.second, s.serial, s.end, s.normal, int(b))
            for s, b in zip(steps, branches[0], strict=True)
        ]
        return cls(robot, tuple(steps))

    def solve(self, Q, branches=None) -> np.ndarray:
        """Every tree joint ``(N, n)`` from configurations ``Q`` whose actuated joints are set, on
        the reference's branches (or ``branches``, one +1/-1 per step); each passive angle is the
        one nearest its value in ``Q``. NaN rows where a loop cannot close.

        Example:
            >>> import numpy as np
            >>> from dynsimp import models
            >>> arm = models.fivebar()
            >>> Q = np.array([arm.reference]); Q[0, arm.active_index] = [1.0, 2.5]
            >>> bool(np.allclose(ClosedForm.of(arm).solve(Q), arm.assemble([1.0, 2.5], method="newton")))
            True
        """
        Q = np.array(np.atleast_2d(Q), dtype=float)
        chosen = [s.branch for s in self.steps] if branches is None else list(branches)
        if len(chosen) != len(self.steps) or any(b not in (1, -1) for b in chosen):
            raise ValueError(f"branches {branches!r}: expected {len(self.steps)} values, each +1 or -1")
        return self._solve(Q, chosen)[0]

    def nearest(self, Q) -> tuple[np.ndarray, np.ndarray]:
        """Like :meth:`solve` but on each loop's branch nearest ``Q`` (a predictor); also returns
        the branches ``(N, loops)`` taken, to compare with the reference's."""
        Q = np.array(np.atleast_2d(Q), dtype=float)
        return self._solve(Q, [None] * len(self.steps))

    def _solve(self, Q: np.ndarray, branches: list) -> tuple[np.ndarray, np.ndarray]:
        """Solve the loops in order (``branches[i]`` None: the branch nearest ``Q``)."""
        tree, closure = self.robot.tree, self.robot.closure
        taken = np.zeros((Q.shape[0], len(self.steps)))
        for k, (step, branch) in enumerate(zip(self.steps, branches, strict=True)):
            kin = tree.kinematics(Q)
            loop = self.robot.loops[step.loop]
            a, b = closure.link_index[step.loop]
            root = kin.pose(closure.roots[step.loop])
            n = root[:, :3, :3] @ np.asarray(step.normal)
            # a basis of the loop's plane, fixed in the root link: 2-D coordinates of the points
            ex = root[:, :3, :3] @ _perpendicular(step.normal)
            ey = np.cross(n, ex)

            def flat(v, ex=ex, ey=ey):
                return np.stack([np.einsum("nc,nc->n", v, ex), np.einsum("nc,nc->n", v, ey)], axis=1)

            o1, o2 = flat(kin.points[:, step.first]), flat(kin.points[:, step.second])
            pa, pb = flat(kin.point(a, loop.point_a)), flat(kin.point(b, loop.point_b))
            # the turning sense of each unknown joint seen along n (its axis is +n or -n)
            s1 = np.sign(np.einsum("nc,nc->n", kin.axes[:, step.first], n))
            s2 = np.sign(np.einsum("nc,nc->n", kin.axes[:, step.second], n))
            if step.serial:
                tip, target = (pa, pb) if step.end == "a" else (pb, pa)
                c1, c2 = o1, target
                r1, r2 = _norm(o2 - o1), _norm(tip - o2)
            else:
                c1, c2 = o1, o2
                r1, r2 = _norm(pa - o1), _norm(pb - o2)
            solutions = [triangle_apex(c1, c2, r1, r2, sign) for sign in (1.0, -1.0)]
            if step.serial:
                moves = [_serial_angles(o1, o2, tip, X, target) for X in solutions]
            else:
                moves = [(_angle(pa - o1, X - o1), _angle(pb - o2, X - o2)) for X in solutions]
            if branch is None:  # nearest the predictor
                cost = [_wrap(d1) ** 2 + _wrap(d2) ** 2 for d1, d2 in moves]
                pick = np.where(cost[1] < cost[0], 1, 0)
            else:
                pick = np.full(Q.shape[0], 0 if branch > 0 else 1)
            d1 = np.where(pick == 0, moves[0][0], moves[1][0])
            d2 = np.where(pick == 0, moves[0][1], moves[1][1])
            Q[:, step.first] += s1 * _wrap(d1)
            Q[:, step.second] += s2 * _wrap(d2)
            taken[:, k] = np.where(np.isnan(d1) | np.isnan(d2), np.nan, np.where(pick == 0, 1.0, -1.0))
        return Q, taken


def _plan(robot, i: int, unknown: set[int], kin) -> tuple | None:
    """``(first, second, serial, end, normal)`` if loop ``i`` is planar with two unknown joints."""
    tree, closure = robot.tree, robot.closure
    loop = robot.loops[i]
    a, b = closure.link_index[i]
    on_a, on_b = tree.path(a) & ~tree.path(b), tree.path(b) & ~tree.path(a)
    members = np.flatnonzero(on_a | on_b)
    if not np.all(tree.revolute[members]):
        return None
    axes = kin.axes[0, members]
    normal = axes[0] / np.linalg.norm(axes[0])
    if np.any(np.linalg.norm(np.cross(axes, normal), axis=1) > PARALLEL_TOLERANCE):
        return None
    if loop.type == "revolute":
        axis = kin.direction(a, np.asarray(loop.axis) / np.linalg.norm(loop.axis))[0]
        if np.linalg.norm(np.cross(axis, normal)) > PARALLEL_TOLERANCE:
            return None
    free = [int(j) for j in members if j in unknown]
    if len(free) != 2:
        return None
    first, second = free  # tree order: a parent before its children
    if on_a[first] and on_a[second]:
        return first, second, True, "a", normal
    if on_b[first] and on_b[second]:
        return first, second, True, "b", normal
    if on_b[first]:
        first, second = second, first
    return first, second, False, "", normal


def _perpendicular(normal) -> np.ndarray:
    n = np.asarray(normal, dtype=float)
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    v = np.cross(n, helper)
    return v / np.linalg.norm(v)


def _norm(v: np.ndarray) -> np.ndarray:
    return np.hypot(v[:, 0], v[:, 1])


def _angle(v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Signed angle (counter-clockwise in the plane) from 2-D vectors ``v`` to ``w``."""
    return np.arctan2(v[:, 0] * w[:, 1] - v[:, 1] * w[:, 0], v[:, 0] * w[:, 0] + v[:, 1] * w[:, 1])


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % (2.0 * np.pi) - np.pi


def _serial_angles(o1, o2, tip, X, target) -> tuple[np.ndarray, np.ndarray]:
    """Turns of ``j_1`` (taking ``o_2`` to ``X``) and then ``j_2`` (taking the tip to ``target``)."""
    d1 = _angle(o2 - o1, X - o1)
    c, s = np.cos(d1), np.sin(d1)
    v = tip - o2
    turned = np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], axis=1)
    return d1, _angle(turned, target - X)


def check_closed(robot, Q: np.ndarray, tolerance: float) -> None:
    """Raise where the closed form's configurations do not close (a loop outside its reach)."""
    bad = np.any(np.isnan(Q), axis=1)
    if not np.any(bad):
        gap = np.abs(robot.closure.residual(Q)).max(axis=1)
        bad = gap > tolerance
    if np.any(bad):
        s = int(np.flatnonzero(bad)[0])
        raise ModelError(
            f"the loops cannot close at actuated coordinates {np.round(Q[s, robot.active_index], 6).tolist()}: "
            "outside the workspace of the reference's branch",
            field="q",
        )
