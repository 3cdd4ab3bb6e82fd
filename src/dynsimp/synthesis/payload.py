"""A point payload on the last link: a known tool of fixed mass, or any mass in a range.

Every GIM element and gravity torque is linear in the barycentric parameters, and a point mass
``mu`` at ``p`` (last link frame) adds ``mu * e_p`` to the last link's parameters, with
``e_p = (1, p, |p|^2 1 - p p^T)``.

**A fixed tool** (``MASS@x,y,z``): the design is made for the arm carrying it. The requirements
become ``B (phi + M e_p) = 0`` -- the tool enters the convex program as a fixed, known body
(``carried`` in :func:`~dynsimp.synthesis.program.solve_design`) -- and the design is verified
with the tool attached. How far the goal degrades when the tool is off by +-50% is measured at
``0.5 M`` and ``1.5 M`` (the sensitivity).

**A range** (``LO..HI@x,y,z``): the goal must hold for every payload mass from ``LO`` to ``HI``.
An affine function of ``mu`` vanishes on an interval exactly when it vanishes at both ends, so
``B (phi + LO e_p) = 0`` and ``B e_p = 0``. The second does not involve the design: when the
payload's own contribution breaks a requirement, no design of the links meets the goal for
every payload mass in the range. The verification checks the design at ``LO``, the middle and
``HI``; a best effort minimizes the worse of the two ends (the residual is convex in ``mu``).

Example:
    >>> from dynsimp import models
    >>> arm = models.planar2r()
    >>> carried = with_payload(arm, 1.0, (0.0, 0.0, 0.0))
    >>> carried.links[-1].inertial.mass - arm.links[-1].inertial.mass
    1.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.regressor import barycentric_parameters, inertial_from_barycentric
from ..loops.robot import ClosedLoopRobot
from ..model import Robot


@dataclass(frozen=True)
class Payload:
    """``mass`` kg at ``position`` (m) in the last link's frame: a fixed tool when ``low`` is
    ``None``, else every mass from ``low`` to ``mass``."""

    mass: float
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    low: float | None = None

    @property
    def fixed(self) -> bool:
        return self.low is None

    @property
    def masses(self) -> tuple[float, ...]:
        """The masses the design is verified at: the tool and +-50% (fixed), or the range's
        ends and middle."""
        if self.low is None:
            return (0.5 * self.mass, self.mass, 1.5 * self.mass)
        return (self.low, (self.low + self.mass) / 2, self.mass)

    def describe(self) -> str:
        where = ", ".join(f"{v:g}" for v in self.position)
        if self.low is None:
            return f"a {self.mass:g} kg tool at ({where}) m"
        return f"a payload of {self.low:g} to {self.mass:g} kg at ({where}) m"

    @staticmethod
    def parse(text: str) -> Payload:
        """``MASS[@x,y,z]`` (a fixed tool) or ``LO..HI[@x,y,z]`` (any mass in the range).

        Example:
            >>> Payload.parse("1.5@0,0,0.1")
            Payload(mass=1.5, position=(0.0, 0.0, 0.1), low=None)
            >>> Payload.parse("0..2").low
            0.0
        """
        mass_text, _, where = text.partition("@")
        low_text, dots, high_text = mass_text.partition("..")
        form = "MASS[@x,y,z] or LO..HI[@x,y,z] (kg, m)"
        try:
            mass = float(high_text if dots else mass_text)
            low = float(low_text) if dots else None
            position = tuple(float(v) for v in where.split(",")) if where else (0.0, 0.0, 0.0)
        except ValueError:
            raise ValueError(f"--payload must be {form}, got {text!r}") from None
        if len(position) != 3 or not all(math.isfinite(v) for v in position):
            raise ValueError(f"--payload position must be three finite numbers x,y,z, got {where!r}")
        if not (math.isfinite(mass) and mass > 0):
            raise ValueError(f"--payload mass must be a positive number of kg, got {mass_text!r}")
        if low is not None and not (math.isfinite(low) and 0 <= low < mass):
            raise ValueError(f"--payload range LO..HI needs 0 <= LO < HI (kg), got {mass_text!r}")
        return Payload(mass, position, low)  # type: ignore[arg-type]

    def to_dict(self) -> dict:
        return {
            "mass": self.mass,
            "position": list(self.position),
            "fixed": self.fixed,
            "low": self.low,
        }


def unit_point_mass(robot: Robot, position) -> np.ndarray:
    """``(n, 10)``: the barycentric parameters of 1 kg at ``position`` on the last link."""
    p = np.asarray(position, dtype=float)
    tensor = p @ p * np.eye(3) - np.outer(p, p)
    e = np.zeros((robot.dof, 10))
    e[-1] = [1.0, *p, tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2]]
    return e


def with_payload(robot, mass: float, position):
    """The robot carrying ``mass`` kg at ``position`` on its last link (folded into its data); a
    :class:`~dynsimp.loops.ClosedLoopRobot` carries it on its tree's last link (its frame).

    Example:
        >>> from dynsimp import models
        >>> arm = with_payload(models.fivebar(), 0.5, (0.0, 0.0, 0.0))
        >>> arm.tree.links[-1].name, arm.tree.links[-1].inertial.mass   # the coupler: 1 kg + 0.5 kg
        ('coupler', 1.5)
    """
    if isinstance(robot, ClosedLoopRobot):
        tree = robot.tree
        serial = Robot(tree.name, tree.joints, tree.links, tree.convention, tree.gravity, tree.base, tree.base_link)
        inertials = [lk.inertial for lk in with_payload(serial, mass, position).links]
        return ClosedLoopRobot(
            robot.name, tree.with_inertials(inertials), robot.loops, robot.actuated, robot.reference, robot.source
        )
    phi = barycentric_parameters(robot) + mass * unit_point_mass(robot, position)
    inertials = [lk.inertial for lk in robot.links[:-1]] + [inertial_from_barycentric(phi[-1])]
    return robot.with_inertials(inertials)


def carried_bodies(robot: Robot, payload: Payload | None) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The fixed bodies the convex program designs with (``carried``, ``carried_range`` of
    :func:`~dynsimp.synthesis.program.solve_design`): the tool, or the range's two ends."""
    if payload is None:
        return None, None
    e = unit_point_mass(robot, payload.position)
    if payload.fixed:
        return payload.mass * e, None
    return payload.low * e, payload.mass * e


def worst(figures: list):
    """One :class:`~dynsimp.synthesis.verify.Verification` holding the worst of several
    (largest spreads, couplings and torques, smallest eigenvalue): a goal it meets, each meets."""
    from dataclasses import replace

    first = figures[0]
    largest = ("max_gim_spread", "max_coriolis", "max_offdiagonal", "max_gravity")
    arrays = ("element_spread", "element_max", "gravity_max")
    changes = {name: max(getattr(v, name) for v in figures) for name in largest}
    changes["min_gim_eigenvalue"] = min(v.min_gim_eigenvalue for v in figures)
    changes["gim_scale"] = min(v.gim_scale for v in figures)
    changes["gravity_scale"] = min(v.gravity_scale for v in figures)
    for name in arrays:
        changes[name] = np.max([getattr(v, name) for v in figures], axis=0)
    return replace(first, **changes)


def verify_carrying(robot: Robot, payload: Payload | None, configurations: int):
    """The verification the verdict rests on: the robot with the tool attached (fixed), the worse
    of the range's two ends (range), or the robot alone."""
    from .verify import verify

    if payload is None:
        return verify(robot, configurations)
    if payload.fixed:
        return verify(with_payload(robot, payload.mass, payload.position), configurations)
    ends = (payload.low, payload.mass)
    return worst([verify(with_payload(robot, mu, payload.position), configurations) for mu in ends])
