"""What a goal asks of the inertial parameters, as linear equations ``B phi = 0``.

Each GIM element and gravity torque is linear in the barycentric parameters ``phi`` (see
:mod:`dynsimp.core.regressor`) with coefficients that are trigonometric polynomials in the
joint angles (and polynomials in prismatic displacements). An element is constant exactly when
``(Y_ij(q) - Y_ij(q_0)) . phi = 0`` for every ``q``, and zero when also ``Y_ij(q_0) . phi = 0``.
Sampling ``q`` at more generic configurations than there are parameters spans the whole space
of these equations; an SVD turns each element's samples into an orthonormal set of rows, its
singular values below the shared relative tolerance being dependences too small to count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.tolerance import RELATIVE_TOLERANCE
from ..core.regressor import gim_regressor, gravity_regressor
from ..model import Robot

GOALS = ("invariant", "decoupled", "balanced")


@dataclass(frozen=True)
class Goal:
    """Which simplifications are asked for: ``decoupled`` implies ``invariant``."""

    invariant: bool = False
    decoupled: bool = False
    balanced: bool = False

    @staticmethod
    def parse(text: str | list[str] | tuple[str, ...]) -> Goal:
        """``"invariant"``, ``"decoupled"``, ``"balanced"`` or a comma-separated combination.

        Example:
            >>> Goal.parse("decoupled,balanced").names
            ['invariant', 'decoupled', 'balanced']
        """
        words = [w.strip() for w in (text.split(",") if isinstance(text, str) else text) if w.strip()]
        unknown = [w for w in words if w not in GOALS]
        if unknown or not words:
            raise ValueError(
                f"unknown goal {', '.join(unknown) or repr(text)}; use {', '.join(GOALS)} or a combination"
            )
        decoupled = "decoupled" in words
        return Goal(invariant=decoupled or "invariant" in words, decoupled=decoupled, balanced="balanced" in words)

    @property
    def names(self) -> list[str]:
        return [name for name in GOALS if getattr(self, name)]


@dataclass(frozen=True)
class Requirement:
    """One element's condition: ``rows @ phi.ravel() == 0`` (rows orthonormal).

    ``kind`` is ``"constant"`` or ``"zero"`` (in every configuration) for GIM element
    ``(row, col)`` (1-based, row >= col),
    or ``"balanced"`` for the gravity torque of joint ``row``. ``scale`` is the element's natural
    size (kg m^2, kg m, N m), used to judge residuals.
    """

    kind: str
    row: int
    col: int
    rows: np.ndarray
    scale: float

    @property
    def label(self) -> str:
        if self.kind == "balanced":
            return f"g_{self.row} = 0"
        return f"i_{self.row}{self.col} {'constant' if self.kind == 'constant' else '= 0'}"


def joint_ranges(robot: Robot) -> np.ndarray:
    """``(n, 2)`` lower and upper value of each joint: its limits, or a full turn (revolute,
    ``+-pi``) and ``+-1 m`` (prismatic) when it has none.

    Example:
        >>> from dynsimp import models
        >>> joint_ranges(models.planar2r()).shape
        (2, 2)
    """
    ranges = []
    for joint in robot.joints:
        default = np.pi if joint.is_revolute else 1.0
        low = joint.limits.lower if joint.limits.lower is not None else -default
        high = joint.limits.upper if joint.limits.upper is not None else default
        if high <= low:
            low, high = -default, default
        ranges.append((low, high))
    return np.array(ranges, dtype=float).reshape(robot.dof, 2)


def sample_configurations(robot: Robot, count: int, rng: np.random.Generator) -> np.ndarray:
    """Random configurations within the joint limits (revolute: a full turn when unlimited;
    prismatic: +-1 m when unlimited), see :func:`joint_ranges`.

    Example:
        >>> from dynsimp import models
        >>> sample_configurations(models.saha3(), 5, np.random.default_rng(0)).shape
        (5, 3)
    """
    ranges = joint_ranges(robot)
    return rng.uniform(ranges[:, 0], ranges[:, 1], size=(count, robot.dof))


def parameter_scales(robot: Robot) -> np.ndarray:
    """``(n, 10)`` natural sizes of the barycentric parameters: mass, mass times length, mass
    times length squared, with the arm's total mass and reach as the units."""
    length = reach(robot)
    unit = np.array([1.0, length, length, length, *([length**2] * 6)]) * total_mass(robot) / robot.dof
    return np.broadcast_to(unit, (robot.dof, 10)).copy()


def total_mass(robot: Robot) -> float:
    """The arm's moving mass (kg), at least 1e-12 so that it can serve as a unit."""
    return max(sum(lk.inertial.mass for lk in robot.links), 1e-12)


def weight_at_reach(robot: Robot) -> float:
    """``|g| M L``: the natural size of a gravity torque (N m); zero without gravity."""
    return float(np.linalg.norm(robot.gravity)) * total_mass(robot) * reach(robot)


def reach(robot: Robot) -> float:
    """A characteristic length (m, at least 1 mm): the extent of the joint points and mass
    centres at q = 0.

    Only physical points count (not frame origins, which differ between a DH table and the
    same arm written as URDF), so the length does not depend on the description's format.
    """
    from ..core.regressor import joint_frames

    _, o, R, L = joint_frames(robot, np.zeros((1, robot.dof)))
    centres = [L[0, k] + R[0, k] @ np.asarray(lk.inertial.com, dtype=float) for k, lk in enumerate(robot.links)]
    points = np.vstack([o[0], *centres])
    return max(float(np.ptp(points, axis=0).max()), 1e-3)


def requirements(robot: Robot, goal: Goal, samples: int | None = None, seed: int = 0) -> list[Requirement]:
    """The conditions a goal puts on the parameters, one :class:`Requirement` per element.

    Example:
        >>> from dynsimp import models
        >>> reqs = requirements(models.planar2r(), Goal.parse("invariant"))
        >>> [r.label for r in reqs if len(r.rows)]   # what must change for a constant GIM
        ['i_21 constant', 'i_11 constant']
    """
    n = robot.dof
    count = samples or max(40, 3 * 10 * n)
    rng = np.random.default_rng(seed)
    Q = np.vstack([np.zeros(n), sample_configurations(robot, count, rng)])
    scales = parameter_scales(robot).ravel()
    found: list[Requirement] = []
    Y = gim_regressor(robot, Q).reshape(len(Q), n, n, 10 * n) * scales  # columns in natural units
    diag_size = np.array([np.abs(Y[:, i, i]).sum(axis=1).max() for i in range(n)])
    for i in range(n - 1, -1, -1):
        for j in range(i, -1, -1):
            scale = float(np.sqrt(diag_size[i] * diag_size[j]))
            if goal.decoupled and i != j:  # zero in every configuration
                found.append(Requirement("zero", i + 1, j + 1, _row_space(Y[:, i, j], scale, scales), scale))
            elif goal.invariant:
                found.append(
                    Requirement("constant", i + 1, j + 1, _row_space(Y[1:, i, j] - Y[0, i, j], scale, scales), scale)
                )
    if goal.balanced:
        Yg = gravity_regressor(robot, Q).reshape(len(Q), n, 10 * n) * scales
        scale = weight_at_reach(robot)  # a torque's natural size
        for i in range(n - 1, -1, -1):
            found.append(Requirement("balanced", i + 1, i + 1, _row_space(Yg[:, i], scale, scales), scale))
    return found


def _row_space(samples: np.ndarray, scale: float, scales: np.ndarray) -> np.ndarray:
    """Orthonormal rows spanning the sampled equations, in the original parameter units.

    Directions whose singular value is at most the shared tolerance times the element's scale
    move the element by less than the tolerance for a parameter change of natural size: they
    do not count. The rows returned act on ``phi`` itself (natural units are divided back out)
    and are orthonormal in the natural-unit metric.
    """
    if not samples.size or scale == 0.0:
        return np.zeros((0, scales.size))
    _, sigma, vt = np.linalg.svd(samples, full_matrices=False)
    keep = sigma > RELATIVE_TOLERANCE * scale * np.sqrt(len(samples))
    return vt[keep] / scales
