"""The parts of a design both simplifications (serial and closed-loop) share: which links a
``lock`` keeps, what the envelope-growth program reports, the design's inertial data, and the
counterweights that realize added parameters.

Example:
    >>> import numpy as np
    >>> from dynsimp.synthesis.design import realize_counterweights
    >>> [body] = realize_counterweights(np.array([[1.0, 0, 0, 0, 0.1, 0.1, 0.1, 0, 0, 0]]))
    >>> body.mass, [round(v, 6) for v in body.size]     # a uniform 1 kg box with those moments
    (1.0, [0.774597, 0.774597, 0.774597])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.regressor import inertial_from_barycentric, pseudo_inertia
from ..model import Inertial, ModelError, Robot

__all__ = [
    "LOCK_PARTS", "Counterweight", "box_of", "design_inertials", "growth_report", "locks", "realize_counterweights",
]


@dataclass(frozen=True)
class Counterweight:
    """A rigid body added to link ``link`` (1-based): ``mass`` (kg) with its mass centre at
    ``position`` and central inertia ``inertia`` (``ixx, iyy, izz, ixy, ixz, iyz``, kg m^2),
    both in the link frame. It is realized as the uniform box of the same mass, mass centre and
    inertia: sides ``size`` (m) along the principal axes, turned by ``rpy`` from the link frame
    (:func:`realize_counterweights`); its ``density`` is the mass over the box's volume."""

    link: int
    mass: float
    position: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float] = (0.0,) * 6
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def density(self) -> float:
        """The box's uniform density (kg/m^3; ``inf`` for a body flat in some direction)."""
        volume = float(np.prod(self.size))
        return self.mass / volume if volume > 0 else float("inf")

    @property
    def inertial(self) -> Inertial:
        return Inertial(self.mass, self.position, self.inertia)


def box_of(phi) -> tuple[np.ndarray, np.ndarray]:
    """The uniform box with the barycentric parameters ``phi`` (a physical body): its sides
    ``(3,)`` and the rotation ``(3, 3)`` (columns: its axes in the link frame, right-handed).

    A uniform box of mass ``m`` and side ``a`` along an axis has the second moment
    ``m a^2 / 12`` about its centre along it, so the sides are ``sqrt(12 s_i / m)`` for the
    eigenvalues ``s_i`` of the central second moment ``Sigma_c = Sigma - h h^T / m``.

    Example:
        >>> sides, _ = box_of([2.0, 0, 0, 0, *(2 * 0.5**2 / 12 * 2,) * 3, 0, 0, 0])  # a 0.5 m cube
        >>> [round(float(v), 12) for v in sides]
        [0.5, 0.5, 0.5]
    """
    J = pseudo_inertia(np.asarray(phi, dtype=float))
    m = J[3, 3]
    central = J[:3, :3] - np.outer(J[:3, 3], J[:3, 3]) / m
    s, R = np.linalg.eigh(central)
    if np.linalg.det(R) < 0:
        R[:, 0] = -R[:, 0]
    return np.sqrt(12.0 * np.clip(s, 0.0, None) / m), R


LOCK_PARTS = ("mass", "com", "inertia")


def locks(robot: Robot, lock) -> tuple[frozenset[int], tuple[tuple[int, str], ...]]:
    """Whole links (0-based) and ``(link, part)`` pairs named in ``lock``.

    An entry is a link (1-based number or name), or ``LINK.mass``, ``LINK.com`` or
    ``LINK.inertia`` (the central inertia; it keeps the mass centre too).
    """
    names = {lk.name: k for k, lk in enumerate(robot.links)}
    whole, parts = set(), []
    for item in lock or ():
        text = str(item).strip()
        link, _, part = text.rpartition(".") if text.rpartition(".")[2] in LOCK_PARTS else (text, "", "")
        if link.isdigit() and 1 <= int(link) <= robot.dof:
            k = int(link) - 1
        elif link in names:
            k = names[link]
        else:
            raise ModelError(
                f"cannot lock {text!r}: give a link number 1..{robot.dof} or a link name ({', '.join(names)}), "
                f"optionally followed by .{', .'.join(LOCK_PARTS)}",
                field="lock",
            )
        if part:
            parts.append((k, part))
        else:
            whole.add(k)
    return frozenset(whole), tuple(p for p in parts if p[0] not in whole)


def growth_report(robot: Robot, envelopes, scales: np.ndarray, freedom: str) -> dict:
    """What the growth program found: the smallest uniform scale of the envelopes about their
    centres that admits a design, and per link the scale its part of that design needs."""
    links = []
    for k, (envelope, s) in enumerate(zip(envelopes, scales, strict=True)):
        if envelope is None or s <= 1.0 + 1e-6:
            continue
        links.append(
            {
                "link": k + 1,
                "name": robot.links[k].name,
                "scale": float(s),
                "envelope": envelope.to_spec(),
                "envelope_needed": envelope.scaled(float(s)).to_spec(),
                "said": f"{envelope.describe()} -> {envelope.scaled(float(s)).describe()}",
            }
        )
    links.sort(key=lambda row: -row["scale"])
    largest = max((row["scale"] for row in links), default=1.0)
    said = "; ".join(
        f"link {row['link']} ({row['name']}) needs its envelope scaled {row['scale']:.3g}x about its centre "
        f"({row.pop('said')})"
        for row in links
    )
    reason = "the goal needs mass outside the envelopes" + (f": {said}" if links else "")
    return {
        "scale": float(largest),
        "links": links,
        "minimal": freedom == "redistribute",
        "reason": reason,
    }


def design_inertials(robot: Robot, phi: np.ndarray, locked: frozenset[int], freedom: str, partial=()) -> list[Inertial]:
    """The design's inertial data; locked and massless-kept links keep their very numbers, and
    ``redistribute`` or a mass lock keeps a mass exactly (likewise locked mass centres and
    central inertias: the program met them to round-off, this restores the very numbers)."""
    parts = {(k, part) for k, part in partial}
    out = []
    for k, (link, p) in enumerate(zip(robot.links, phi, strict=True)):
        original = link.inertial
        if k in locked or (original.mass == 0.0 and freedom != "free"):
            out.append(original)
            continue
        new = inertial_from_barycentric(p)
        mass = original.mass if freedom == "redistribute" or (k, "mass") in parts else new.mass
        com = original.com if (k, "com") in parts or (k, "inertia") in parts else new.com
        inertia = original.inertia if (k, "inertia") in parts else new.inertia
        out.append(Inertial(mass, com, inertia))
    return out


def realize_counterweights(added: np.ndarray) -> list[Counterweight]:
    """Realize each link's added parameters as one rigid body: the uniform box of
    :func:`box_of` (same mass, mass centre and inertia). With the density limit the program
    keeps every principal second moment at least that of a cube no denser than the limit
    (:func:`dynsimp.synthesis.limits.box_coefficient`), so the box is no denser either."""
    from ..model import matrix_rpy

    found = []
    for k, phi in enumerate(added, start=1):
        if phi[0] <= 1e-12 * max(1.0, abs(phi).max()):
            continue
        body = inertial_from_barycentric(phi)
        sides, R = box_of(phi)
        # the box's own inertia (equal to the body's up to the solver's rounding, which may leave a
        # point mass's principal moments at -1e-10): what is written is exactly that box
        a2 = sides**2
        principal = body.mass / 12.0 * np.diag([a2[1] + a2[2], a2[0] + a2[2], a2[0] + a2[1]])
        box = Inertial.from_tensor(body.mass, body.com, R @ principal @ R.T)
        found.append(
            Counterweight(k, float(body.mass), tuple(float(c) for c in body.com), tuple(float(v) for v in box.inertia),
                          tuple(float(v) for v in sides), matrix_rpy(R))
        )
    return found
