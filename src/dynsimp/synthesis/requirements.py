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
from ..motion import joint_ranges

GOALS = ("invariant", "decoupled", "balanced")


@dataclass(frozen=True)
class Goal:
    """Which simplifications are asked for: ``decoupled`` implies ``invariant``.

    A *partial* goal names the part of the GIM and gravity vector it applies to: ``joints``
    (1-based) restricts it to that block of the GIM and those gravity torques; ``elements``
    lists single ones, ``("i", 2, 1)`` for ``i_21`` (its kind from the goal: zero when decoupled
    and off the diagonal, else constant) and ``("g", 2, 2)`` for ``g_2 = 0``.
    """

    invariant: bool = False
    decoupled: bool = False
    balanced: bool = False
    joints: tuple[int, ...] = ()
    elements: tuple[tuple[str, int, int], ...] = ()

    @staticmethod
    def parse(text: str | list[str] | tuple[str, ...], joints: str | None = None, elements: str | None = None) -> Goal:
        """``"invariant"``, ``"decoupled"``, ``"balanced"`` or a comma-separated combination;
        ``joints`` like ``"1-3"`` or ``"1,2,3"``; ``elements`` like ``"i11,i22,i21,g2"``
        (``i_10_2`` for two-digit joint numbers).

        Example:
            >>> Goal.parse("decoupled,balanced").names
            ['invariant', 'decoupled', 'balanced']
            >>> Goal.parse("invariant", joints="1-3").joints, Goal.parse("invariant", elements="i21,g2").elements
            ((1, 2, 3), (('i', 2, 1), ('g', 2, 2)))
        """
        words = [w.strip() for w in (text.split(",") if isinstance(text, str) else text) if w.strip()]
        unknown = [w for w in words if w not in GOALS]
        if unknown or not words:
            raise ValueError(
                f"unknown goal {', '.join(unknown) or repr(text)}; use {', '.join(GOALS)} or a combination"
            )
        decoupled = "decoupled" in words
        return Goal(
            invariant=decoupled or "invariant" in words,
            decoupled=decoupled,
            balanced="balanced" in words,
            joints=_parse_joints(joints) if joints else (),
            elements=tuple(_parse_element(e) for e in elements.split(",") if e.strip()) if elements else (),
        )

    @property
    def names(self) -> list[str]:
        return [name for name in GOALS if getattr(self, name)]

    @property
    def partial(self) -> bool:
        return bool(self.joints or self.elements)

    def entries(self, n: int) -> list[tuple[str, int, int]]:
        """What the goal asks of an ``n``-joint arm: ``(kind, row, col)`` 1-based, ``kind`` one of
        ``constant``, ``zero``, ``balanced`` (in the order :func:`requirements` uses).

        Example:
            >>> Goal.parse("decoupled", joints="2-3").entries(3)
            [('constant', 3, 3), ('zero', 3, 2), ('constant', 2, 2)]
        """
        for number in (*self.joints, *(k for e in self.elements for k in e[1:])):
            if not 1 <= number <= n:
                raise ValueError(f"joint {number} does not exist: the arm has joints 1..{n}")
        block = set(self.joints) if self.joints else set(range(1, n + 1))
        out = []
        for i in range(n, 0, -1):
            for j in range(i, 0, -1):
                kind = "zero" if self.decoupled and i != j else "constant" if self.invariant else None
                if self.elements:
                    if ("i", i, j) in self.elements:
                        out.append(("zero" if self.decoupled and i != j else "constant", i, j))
                elif kind and i in block and j in block:
                    out.append((kind, i, j))
        for i in range(n, 0, -1):
            if (("g", i, i) in self.elements) if self.elements else (self.balanced and i in block):
                out.append(("balanced", i, i))
        return out

    @property
    def label(self) -> str:
        """``invariant`` or ``invariant (joints 1-3)`` or ``invariant (i11, g2)``."""
        text = " + ".join(self.names)
        if self.joints:
            text += f" (joints {','.join(str(j) for j in self.joints)})"
        if self.elements:
            text += f" ({', '.join(f'{k}{r}{c}' if k == 'i' else f'g{r}' for k, r, c in self.elements)})"
        return text


def _parse_joints(text: str) -> tuple[int, ...]:
    found: list[int] = []
    try:
        for part in text.replace(" ", "").split(","):
            if "-" in part:
                first, last = (int(v) for v in part.split("-"))
                found += range(first, last + 1)
            elif part:
                found.append(int(part))
    except ValueError:
        raise ValueError(f"--joints must look like 1-3 or 1,2,3, got {text!r}") from None
    if not found:
        raise ValueError(f"--joints names no joint: {text!r}")
    return tuple(sorted(set(found)))


def _parse_element(text: str) -> tuple[str, int, int]:
    word = text.strip().lower().replace("i_", "i").replace("g_", "g")
    kind, rest = word[:1], word[1:]
    try:
        if kind == "g":
            return ("g", int(rest), int(rest))
        if kind == "i":
            row, col = (int(v) for v in rest.split("_")) if "_" in rest else (int(rest[0]), int(rest[1:]))
            return ("i", max(row, col), min(row, col))
    except ValueError:
        pass
    raise ValueError(f"--elements: cannot read {text!r}; use i11, i21, ... (GIM elements) or g2 (a gravity torque)")


@dataclass(frozen=True)
class Requirement:
    """One element's condition: ``rows @ phi.ravel() == 0`` (rows orthonormal).

    ``kind`` is ``"constant"`` or ``"zero"`` (in every configuration) for GIM element
    ``(row, col)`` (1-based, row >= col),
    or ``"balanced"`` for the gravity torque of joint ``row``, or ``"energy"`` (rows on the links'
    parameters and the springs', :mod:`dynsimp.synthesis.springs`) for the whole arm's potential
    energy constant. ``scale`` is the element's natural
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
        if self.kind == "energy":  # gravity and springs together (dynsimp.synthesis.springs)
            return "gravity + spring energy constant"
        return f"i_{self.row}{self.col} {'constant' if self.kind == 'constant' else '= 0'}"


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
    entries = goal.entries(n)
    for kind, row, col in entries:
        i, j = row - 1, col - 1
        scale = float(np.sqrt(diag_size[i] * diag_size[j]))
        if kind == "zero":  # zero in every configuration
            found.append(Requirement("zero", row, col, row_space(Y[:, i, j], scale, scales), scale))
        elif kind == "constant":
            found.append(Requirement("constant", row, col, row_space(Y[1:, i, j] - Y[0, i, j], scale, scales), scale))
    if any(kind == "balanced" for kind, _, _ in entries):
        Yg = gravity_regressor(robot, Q).reshape(len(Q), n, 10 * n) * scales
        scale = weight_at_reach(robot)  # a torque's natural size
        for kind, row, _ in entries:
            if kind == "balanced":
                found.append(Requirement("balanced", row, row, row_space(Yg[:, row - 1], scale, scales), scale))
    return found


def row_space(samples: np.ndarray, scale: float, scales: np.ndarray) -> np.ndarray:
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
