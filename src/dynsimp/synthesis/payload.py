"""A point payload on the last link whose mass may be anything from 0 to ``mass``.

Every GIM element and gravity torque is linear in the barycentric parameters, and a point mass
``mu`` at ``p`` (last link frame) adds ``mu * e_p`` to the last link's parameters, with
``e_p = (1, p, |p|^2 1 - p p^T)``. A requirement ``B phi = 0`` for every payload in the range is
``B (phi + mu e_p) = 0`` for all ``mu`` in ``[0, mass]``: an affine function of ``mu`` vanishes
on an interval exactly when it vanishes at both ends, ``B phi = 0`` and ``B e_p = 0``. The second
does not involve the design: when the payload's own contribution breaks a requirement, no design
of the links meets the goal for every payload mass. The verification then checks the design at
the payload masses 0, ``mass / 2`` and ``mass``.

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
from ..model import Robot


@dataclass(frozen=True)
class Payload:
    """Up to ``mass`` kg at ``position`` (m) in the last link's frame."""

    mass: float
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @staticmethod
    def parse(text: str) -> Payload:
        """``MASS`` or ``MASS@x,y,z``.

        Example:
            >>> Payload.parse("1.5@0,0,0.1")
            Payload(mass=1.5, position=(0.0, 0.0, 0.1))
        """
        mass_text, _, where = text.partition("@")
        try:
            mass = float(mass_text)
            position = tuple(float(v) for v in where.split(",")) if where else (0.0, 0.0, 0.0)
        except ValueError:
            raise ValueError(f"--payload must be MASS or MASS@x,y,z (kg, m), got {text!r}") from None
        if len(position) != 3 or not all(math.isfinite(v) for v in position):
            raise ValueError(f"--payload position must be three finite numbers x,y,z, got {where!r}")
        if not (math.isfinite(mass) and mass > 0):
            raise ValueError(f"--payload mass must be a positive number of kg, got {mass_text!r}")
        return Payload(mass, position)  # type: ignore[arg-type]

    def to_dict(self) -> dict:
        return {"mass": self.mass, "position": list(self.position)}


def unit_point_mass(robot: Robot, position) -> np.ndarray:
    """``(n, 10)``: the barycentric parameters of 1 kg at ``position`` on the last link."""
    p = np.asarray(position, dtype=float)
    tensor = p @ p * np.eye(3) - np.outer(p, p)
    e = np.zeros((robot.dof, 10))
    e[-1] = [1.0, *p, tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2]]
    return e


def with_payload(robot: Robot, mass: float, position) -> Robot:
    """The robot carrying ``mass`` kg at ``position`` on its last link (folded into its data)."""
    phi = barycentric_parameters(robot) + mass * unit_point_mass(robot, position)
    inertials = [lk.inertial for lk in robot.links[:-1]] + [inertial_from_barycentric(phi[-1])]
    return robot.with_inertials(inertials)
