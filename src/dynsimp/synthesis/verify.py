"""Numerical verification of a design with the engine, over many random configurations.

Nothing is claimed before it is measured here: the spread of every GIM element, the largest
Coriolis-matrix entry (joint rates up to 1 rad/s or 1 m/s), the largest off-diagonal element,
the largest gravity torque (with the springs' torques, when the arm has springs: the static
torque) and the smallest GIM eigenvalue (on a subset of 500 states), each
judged against the shared relative tolerance times the natural size of the quantity (the
largest diagonal GIM element; the arm's weight at its reach).
"""

from __future__ import annotations

from contextvars import ContextVar
from dataclasses import asdict, dataclass, field

import numpy as np

from ..analysis.tolerance import RELATIVE_TOLERANCE
from ..core.dynamics import coriolis_matrix, gim, static_torques
from ..model import Robot
from .requirements import Goal, sample_configurations, weight_at_reach

CONFIGURATIONS = 10_000

#: An opt-in memo of :func:`verify` (a dict; ``None``: off), for a caller that measures one robot
#: object many times: the atlas verifies the same arm once per goal and freedom. Keyed by the
#: robot object itself (its identity), the number of states and the seed.
MEMO: ContextVar[dict | None] = ContextVar("MEMO", default=None)


@dataclass(frozen=True)
class Verification:
    """Measured figures of one robot over ``configurations`` random states."""

    configurations: int
    max_gim_spread: float
    max_coriolis: float
    max_offdiagonal: float
    max_gravity: float
    min_gim_eigenvalue: float
    gim_scale: float
    gravity_scale: float
    #: per element ``(n, n)``: spread and largest magnitude of ``i_ij``; per joint: largest ``|g_i|``
    element_spread: np.ndarray | None = field(default=None, repr=False, compare=False)
    element_max: np.ndarray | None = field(default=None, repr=False, compare=False)
    gravity_max: np.ndarray | None = field(default=None, repr=False, compare=False)

    def meets(self, goal: Goal, tolerance: float = RELATIVE_TOLERANCE) -> bool:
        """Whether the figures show the goal met, within ``tolerance`` of the natural sizes.

        A partial goal is judged on its own elements (:meth:`Goal.entries`); the Coriolis
        matrix then is not asked to vanish (the rest of the GIM may vary)."""
        ok = self.min_gim_eigenvalue > tolerance * self.gim_scale  # a GIM that is positive definite
        if goal.partial:
            for kind, row, col in goal.entries(len(self.gravity_max)):
                i, j = row - 1, col - 1
                if kind == "constant":
                    ok &= self.element_spread[i, j] <= tolerance * self.gim_scale
                elif kind == "zero":
                    ok &= self.element_max[i, j] <= tolerance * self.gim_scale
                else:
                    ok &= self.gravity_max[i] <= tolerance * self.gravity_scale
            return bool(ok)
        if goal.invariant:
            ok &= self.max_gim_spread <= tolerance * self.gim_scale
            ok &= self.max_coriolis <= tolerance * self.gim_scale
        if goal.decoupled:
            ok &= self.max_offdiagonal <= tolerance * self.gim_scale
        if goal.balanced:
            ok &= self.max_gravity <= tolerance * self.gravity_scale
        return bool(ok)

    def to_dict(self) -> dict:
        data = asdict(self)
        for name in ("gim_scale", "gravity_scale", "element_spread", "element_max", "gravity_max"):
            data.pop(name)
        return data


def verify(robot: Robot, configurations: int = CONFIGURATIONS, seed: int = 1) -> Verification:
    """Measure a robot's GIM variation, coupling, Coriolis terms and gravity torques.

    Example:
        >>> from dynsimp import models
        >>> v = verify(models.planar2r(), configurations=200)
        >>> v.max_gim_spread > 0, v.max_gravity > 0
        (True, True)
    """
    memo = MEMO.get()
    if memo is not None:
        hit = memo.get((id(robot), configurations, seed))
        if hit is not None and hit[0] is robot:
            return hit[1]
    rng = np.random.default_rng(seed)
    Q = sample_configurations(robot, configurations, rng)
    Qd = rng.uniform(-1.0, 1.0, Q.shape)
    M = gim(robot, Q)
    C = coriolis_matrix(robot, Q, Qd)
    g = static_torques(robot, Q)  # gravity, and the springs' dV/dq when the arm has springs
    n = robot.dof
    off = M[:, ~np.eye(n, dtype=bool)] if n > 1 else np.zeros((len(Q), 1))
    measured = Verification(
        configurations=configurations,
        max_gim_spread=float(np.ptp(M, axis=0).max()),
        max_coriolis=float(np.abs(C).max()),
        max_offdiagonal=float(np.abs(off).max()),
        max_gravity=float(np.abs(g).max()),
        min_gim_eigenvalue=float(np.linalg.eigvalsh(M[:: max(1, len(M) // 500)]).min()),
        gim_scale=float(np.abs(np.diagonal(M, axis1=1, axis2=2)).max()),
        gravity_scale=weight_at_reach(robot),
        element_spread=np.ptp(M, axis=0),
        element_max=np.abs(M).max(axis=0),
        gravity_max=np.abs(g).max(axis=0),
    )
    if memo is not None:  # the robot is held too, so that its id cannot be reused while the memo lives
        memo[(id(robot), configurations, seed)] = (robot, measured)
    return measured
