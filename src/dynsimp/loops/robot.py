"""The immutable closed-loop arm: a spanning tree, loop closures and the actuated joints.

The actuated joints ``q_a`` are the generalized coordinates; the passive ones ``q_p`` follow
from the closure ``phi(q_a, q_p) = 0``. At an assembled configuration the closure Jacobian
``J = [J_a, J_p]`` gives the velocity map

    qd = G qd_a,      G = d q / d q_a = [1; -J_p^+ J_a]

(rows of the actuated joints the identity). ``J_p`` must have full column rank (the actuated
joints determine the passive ones) and ``rank J = n - n_a`` (the mechanism's mobility is the
number of actuated joints); both are checked at the reference configuration, which also picks
the assembly branch.

Example:
    >>> from dynsimp import models
    >>> arm = models.fivebar()
    >>> arm.dof, arm.actuated
    (2, ('motor1', 'motor2'))
    >>> q = arm.assemble([0.9, 2.8])
    >>> bool(abs(arm.closure.residual(q[None]).max()) < 1e-10)
    True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from ..model import ModelError, Source, Spring
from .closure import Closure, Loop
from .tree import Tree

#: Relative singular-value cutoff for the rank of the closure Jacobian.
RANK_TOLERANCE = 1e-8
#: Largest step of an actuated joint (rad or m) in the continuation from the reference.
CONTINUATION_STEP = 0.25
#: Most continuation steps of one assembly: the actuated coordinates may lie at most
#: ``MAX_CONTINUATION_STEPS * CONTINUATION_STEP`` (1000 rad or m) from the reference.
MAX_CONTINUATION_STEPS = 4000
#: Closure residual (m) accepted as closed.
CLOSURE_TOLERANCE = 1e-10


@dataclass(frozen=True)
class ClosedLoopRobot:
    """A closed-loop manipulator: ``tree`` plus ``loops``; ``actuated`` names the joints that are
    the generalized coordinates (in their order), ``reference`` is one assembled configuration of
    every tree joint (tree order), which selects the assembly branch.

    ``dynsimp.gim``, ``inverse_dynamics``, ``forward_dynamics``, ``coriolis_matrix``,
    ``gravity_torques`` and ``static_torques`` take such a robot and actuated coordinates ``(n_a,)`` or ``(N, n_a)``.
    """

    name: str
    tree: Tree
    loops: tuple[Loop, ...]
    actuated: tuple[str, ...]
    reference: tuple[float, ...]
    source: Source | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        names = self.tree.joint_names
        if not self.loops:
            raise ModelError("a closed-loop robot needs at least one loop", field="loops")
        loop_names = [lp.name for lp in self.loops]
        dup = sorted({x for x in loop_names if loop_names.count(x) > 1})
        if dup:
            raise ModelError(f"duplicate loop name(s) {dup}", field="loops")
        for a in self.actuated:
            if a not in names:
                raise ModelError(f"no joint named {a!r} (joints: {', '.join(names)})", field="actuated")
        if len(set(self.actuated)) != len(self.actuated):
            raise ModelError("a joint is listed twice", field="actuated")
        if len(self.reference) != self.tree.dof:
            raise ModelError(
                f"expected {self.tree.dof} joint values (one per tree joint: {', '.join(names)}), "
                f"got {len(self.reference)}",
                field="reference",
            )
        if not all(math.isfinite(float(v)) for v in self.reference):
            raise ModelError("values must be finite numbers", field="reference")
        self._check_reference()

    # -----------------------------------------------------------------------------------------
    # structure

    @property
    def dof(self) -> int:
        """Number of generalized (actuated) coordinates."""
        return len(self.actuated)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The actuated joints, in coordinate order."""
        return self.actuated

    @property
    def gravity(self) -> tuple[float, float, float]:
        return self.tree.gravity

    @property
    def springs(self) -> tuple[Spring, ...]:
        """The tree's springs (:class:`~dynsimp.model.Spring`), between tree links or the base."""
        return self.tree.springs

    def with_springs(self, springs) -> ClosedLoopRobot:
        """A copy whose tree carries ``springs`` (checked: bodies, points, stiffness).

        Example:
            >>> from dynsimp import models
            >>> from dynsimp.model import Spring
            >>> arm = models.fivebar()
            >>> upper = arm.tree.link_names[0]
            >>> sprung = arm.with_springs((Spring("s", "base", (0, 0.2, 0), upper, (0.1, 0, 0), 80.0),))
            >>> [sp.name for sp in sprung.springs], arm.springs
            (['s'], ())
        """
        tree = replace(self.tree, springs=tuple(springs))
        tree.check(self.source.file if self.source else None)
        return replace(self, tree=tree)

    @property
    def reference_actuated(self) -> np.ndarray:
        """The actuated coordinates of the reference configuration."""
        return np.asarray(self.reference, dtype=float)[self.active_index]

    @cached_property
    def active_index(self) -> np.ndarray:
        return np.array([self.tree.joint_names.index(a) for a in self.actuated])

    @cached_property
    def passive_index(self) -> np.ndarray:
        return np.array([k for k in range(self.tree.dof) if k not in set(self.active_index.tolist())], dtype=int)

    @cached_property
    def length(self) -> float:
        """Characteristic length (m): the farthest link origin from the base at the reference."""
        kin = self.tree.kinematics(np.asarray(self.reference)[None, :])
        spread = np.linalg.norm(kin.poses[0, :, :3, 3] - self.tree.base.xyz, axis=1).max()
        return float(spread) if spread > 1e-6 else 1.0

    @cached_property
    def closure(self) -> Closure:
        return Closure(self.tree, self.loops, np.asarray(self.reference, dtype=float), self.length)

    def _check_reference(self) -> None:
        q = np.asarray(self.reference, dtype=float)[None, :]
        closure = self.closure
        gap = closure.residual(q)[0]
        offset = 0
        for loop in self.loops:
            part = gap[offset : offset + loop.rows]
            offset += loop.rows
            if np.abs(part).max() > 1e-6 * self.length:
                raise ModelError(
                    f"loop {loop.name} does not close at the reference configuration "
                    f"(gap {np.linalg.norm(part):.3g} m); give joint values of an assembled configuration",
                    field="reference",
                )
        J = closure.jacobian(q)[0]
        rank = numerical_rank(J)
        mobility = self.tree.dof - rank
        if mobility != self.dof:
            raise ModelError(
                f"the mechanism has mobility {mobility} at the reference (closure Jacobian rank {rank} of "
                f"{self.tree.dof} joints) but {self.dof} actuated joint(s) are given",
                field="actuated",
            )
        Jp = J[:, self.passive_index]
        if numerical_rank(Jp) < len(self.passive_index):
            raise ModelError(
                "the actuated joints do not determine the passive ones at the reference (singular closure); "
                "actuate other joints or choose another reference",
                field="actuated",
            )

    # -----------------------------------------------------------------------------------------
    # assembly and the velocity map

    @cached_property
    def closed_form(self):
        """The loops' closed-form assembly (:class:`~dynsimp.loops.closed_form.ClosedForm`:
        four-bar loops by the triangle solution, on the reference's branches), or ``None`` when
        some loop has none (then :meth:`assemble` uses Newton).

        Example:
            >>> from dynsimp import models
            >>> models.fivebar().closed_form is not None
            True
        """
        from .closed_form import ClosedForm

        return ClosedForm.of(self)

    def assemble(self, q_actuated, *, method: str = "auto") -> np.ndarray:
        """Every tree joint's value for actuated coordinates ``(n_a,)`` or ``(N, n_a)``.

        A straight path in the actuated coordinates is followed from the reference (predictor:
        the velocity map ``G``), so the result stays on the reference's assembly branch; the
        corrector is the closed form of the loops (:attr:`closed_form`) where every loop has one
        (``method="auto"``, or ``"closed-form"`` to insist), else Newton on the closure equations
        (``"newton"``). Raises :class:`~dynsimp.model.ModelError` where a loop cannot close or the
        path passes a singularity of the closure (a dead centre), detected in each loop's own
        frame so that it does not depend on where the loops stand.

        Example:
            >>> import numpy as np
            >>> from dynsimp import models
            >>> arm = models.palletizer()
            >>> q = arm.assemble([-3.0, 0.3, 0.4])      # yawed far from the reference: the same loop
            >>> bool(np.allclose(q[1:], arm.assemble([0.0, 0.3, 0.4])[1:]))
            True
        """
        if method not in ("auto", "newton", "closed-form"):
            raise ValueError(f"method {method!r}: use 'auto', 'newton' or 'closed-form'")
        qa = np.asarray(q_actuated, dtype=float)
        single = qa.ndim == 1
        Qa = np.atleast_2d(qa)
        if Qa.ndim != 2 or Qa.shape[1] != self.dof:
            raise ValueError(f"q has shape {qa.shape}; expected ({self.dof},) or (N, {self.dof}) for {self.name}")
        if not np.all(np.isfinite(Qa)):
            raise ValueError("actuated coordinates must be finite")
        closed = None if method == "newton" else self.closed_form
        if method == "closed-form" and closed is None:
            raise ModelError(f"{self.name}: some loop has no closed form (not a planar four-bar)", field="loops")
        ref = np.asarray(self.reference, dtype=float)
        act = self.active_index
        Q = np.repeat(ref[None, :], Qa.shape[0], axis=0)
        start = Q[:, act].copy()
        distance = float(np.abs(Qa - start).max(initial=0.0))
        if distance > MAX_CONTINUATION_STEPS * CONTINUATION_STEP:  # bounded work: 1e300 would never end
            raise ModelError(
                f"actuated coordinates {distance:.3g} rad or m from the reference: the assembly follows the "
                f"loops at most {MAX_CONTINUATION_STEPS * CONTINUATION_STEP:g} from it",
                field="q",
            )
        steps = max(1, int(np.ceil(distance / CONTINUATION_STEP)))
        kin = self.tree.kinematics(Q)
        J = self.closure.jacobian(Q, kin)
        orientation = self._orientation(J, kin)
        for step in range(1, steps + 1):
            target = start + (Qa - start) * (step / steps)
            # predictor: follow the tangent qd = G qd_a
            G = self._velocity_map(Q, J)
            previous = Q[:, act].copy()
            Q = Q + np.einsum("nij,nj->ni", G, target - Q[:, act])
            Q[:, act] = target
            if closed is not None:
                Q, branches = closed.nearest(Q)
                reference = np.array([s.branch for s in closed.steps])
                changed = (branches != reference[None, :]) & ~np.isnan(branches)
                flipped = np.any(changed, axis=1)
                if step == steps or np.any(np.isnan(Q)):
                    Q = self._checked_closed(Q)
                kin = self.tree.kinematics(Q)
                J = self.closure.jacobian(Q, kin)
            else:
                Q, J, kin = self._newton(Q, final=step == steps)
                flipped = self._orientation(J, kin) != orientation
            if np.any(flipped):
                s = int(np.flatnonzero(flipped)[0])
                where = ""
                if closed is not None:  # the closed form knows which loop changed branch
                    names = [self.loops[closed.steps[k].loop].name for k in np.flatnonzero(changed[s])]
                    where = f" (loop {', '.join(names)})"
                raise ModelError(
                    f"the path from the reference passes a singularity of the closure{where} between actuated "
                    f"coordinates {np.round(previous[s], 6).tolist()} and {np.round(target[s], 6).tolist()} (the "
                    "passive joints are not determined there: a dead centre, where the assembly branch can change)",
                    field="q",
                )
        return Q[0] if single else Q

    def _checked_closed(self, Q: np.ndarray) -> np.ndarray:
        from .closed_form import check_closed

        check_closed(self, Q, CLOSURE_TOLERANCE * max(1.0, self.length))
        return Q

    @cached_property
    def _passive_row_space(self) -> np.ndarray:
        """The rows of the closure (in the loops' own frames) that determine the passive joints
        at the reference."""
        q = np.asarray(self.reference)[None, :]
        kin = self.tree.kinematics(q)
        Jp = self.closure.in_loop_frames(self.closure.jacobian(q, kin), kin)[0][:, self.passive_index]
        U = np.linalg.svd(Jp)[0]
        return U[:, : len(self.passive_index)].T

    def _orientation(self, J: np.ndarray, kin) -> np.ndarray:
        """Sign of ``det(U^T J_p)`` with ``J_p``'s point rows in each loop's root-link frame: it
        changes where the path crosses a singularity of ``J_p``, and not when a loop only turns
        as a whole (in world coordinates a yaw of a planar loop turns ``J_p``'s range, and the
        sign would flip at a quarter turn with no singularity anywhere)."""
        Jp = self.closure.in_loop_frames(J[:, :, self.passive_index], kin)
        return np.sign(np.linalg.det(self._passive_row_space @ Jp))

    def _newton(self, Q: np.ndarray, *, final: bool, iterations: int = 12) -> tuple[np.ndarray, np.ndarray, object]:
        """Newton on the passive joints; returns ``Q``, the closure Jacobian and the kinematics
        there. The final step takes one more iteration past the tolerance (quadratic
        convergence: the result is then exact to rounding, not just to the tolerance)."""
        act, pas = self.active_index, self.passive_index
        closure = self.closure
        tol = CLOSURE_TOLERANCE * max(1.0, self.length)
        polish = 1 if final else 0
        for _ in range(iterations + polish):
            kin = self.tree.kinematics(Q)
            r = closure.residual(Q, kin)
            J = closure.jacobian(Q, kin)
            if np.abs(r).max() <= tol:
                if polish == 0:
                    return Q, J, kin
                polish = 0
            Q[:, pas] -= _least_squares(J[:, :, pas], r[:, :, None], self)[:, :, 0]
        kin = self.tree.kinematics(Q)
        r = closure.residual(Q, kin)
        bad = np.abs(r).max(axis=1) > (tol if final else 1e-6 * self.length)
        if np.any(bad):
            s = int(np.flatnonzero(bad)[0])
            raise ModelError(
                f"the loops cannot close at actuated coordinates {np.round(Q[s, act], 6).tolist()} "
                f"(closure gap {np.abs(r[s]).max():.3g} m): outside the workspace of the reference's branch",
                field="q",
            )
        return Q, closure.jacobian(Q, kin), kin

    def _velocity_map(self, Q: np.ndarray, J: np.ndarray | None = None) -> np.ndarray:
        """``G = dq/dq_a`` ``(N, n, n_a)`` at assembled configurations ``Q``."""
        if J is None:
            J = self.closure.jacobian(Q)
        act, pas = self.active_index, self.passive_index
        G = np.zeros((Q.shape[0], self.tree.dof, self.dof))
        G[:, act, np.arange(self.dof)] = 1.0
        G[:, pas, :] = -_least_squares(J[:, :, pas], J[:, :, act], self)
        return G

    def velocity_map(self, q) -> np.ndarray:
        """``G = dq/dq_a`` at assembled tree configurations ``q`` ``(n,)`` or ``(N, n)``.

        Example:
            >>> from dynsimp import models
            >>> arm = models.fivebar()
            >>> arm.velocity_map(arm.assemble([1.0, 2.5])).shape
            (4, 2)
        """
        q = np.asarray(q, dtype=float)
        G = self._velocity_map(np.atleast_2d(q))
        return G[0] if q.ndim == 1 else G

    def __repr__(self) -> str:
        return (
            f"ClosedLoopRobot({self.name!r}, actuated={self.actuated}, tree joints={self.tree.dof}, "
            f"loops={tuple(lp.name for lp in self.loops)})"
        )


def numerical_rank(J: np.ndarray) -> int:
    """Rank of ``J`` by its singular values, relative cutoff :data:`RANK_TOLERANCE`.

    Example:
        >>> numerical_rank(np.array([[1.0, 0.0], [2.0, 1e-12]]))
        1
    """
    s = np.linalg.svd(J, compute_uv=False)
    return int((s > RANK_TOLERANCE * max(s.max(initial=0.0), 1e-300)).sum()) if s.size else 0


def _least_squares(Jp: np.ndarray, rhs: np.ndarray, robot: ClosedLoopRobot) -> np.ndarray:
    """``J_p^+ rhs`` for a batch, by the normal equations (``J_p`` has full column rank away
    from singularities; redundant rows, as the out-of-plane rows of a planar loop, are fine).
    Raises where ``J_p`` loses rank: the actuated joints no longer determine the passive ones."""
    JtJ = np.einsum("nmi,nmj->nij", Jp, Jp)
    scale = np.einsum("nii->n", JtJ)
    eig = np.linalg.eigvalsh(JtJ)
    singular = eig[:, 0] <= RANK_TOLERANCE * np.maximum(scale, 1e-300)
    if np.any(singular):
        raise ModelError(
            "the closure is singular on the way (the passive joints are not determined by the actuated "
            "ones there: a dead-centre or change of assembly branch)",
            field="q",
        )
    return np.linalg.solve(JtJ, np.einsum("nmi,nmk->nik", Jp, rhs))


def refuse_closed_loop(robot: object, what: str) -> None:
    """Refuse a closed-loop arm where ``what`` handles serial chains only (a
    :class:`~dynsimp.model.ModelError` naming the arm: one line and exit code 2 on the command line).

    Example:
        >>> from dynsimp import models
        >>> refuse_closed_loop(models.planar2r(), "codegen")  # a serial arm passes
        >>> refuse_closed_loop(models.fivebar(), "codegen")
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: fivebar is a closed-loop arm: codegen handles serial chains only so far
    """
    if isinstance(robot, ClosedLoopRobot):
        raise ModelError(f"{robot.name} is a closed-loop arm: {what} handles serial chains only so far")
