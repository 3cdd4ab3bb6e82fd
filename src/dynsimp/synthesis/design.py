"""The parts of a design both simplifications (serial and closed-loop) share: which links a
``lock`` keeps, what the envelope-growth program reports, the design's inertial data, and the
counterweights that realize added parameters.

Example:
    >>> import numpy as np
    >>> from dynsimp.synthesis.design import realize_counterweights
    >>> [round(c.mass, 6) for c in realize_counterweights(np.array([[1.0, 0, 0, 0, 0.1, 0.1, 0.1, 0, 0, 0]]))]
    [0.25, 0.25, 0.25, 0.25]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.regressor import inertial_from_barycentric, pseudo_inertia
from ..model import Inertial, ModelError, Robot

__all__ = ["LOCK_PARTS", "Counterweight", "design_inertials", "growth_report", "locks", "realize_counterweights"]


@dataclass(frozen=True)
class Counterweight:
    """A point mass added to link ``link`` (1-based) at ``position`` in its link frame."""

    link: int
    mass: float
    position: tuple[float, float, float]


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
    """Realize each link's added parameters as four equal point masses.

    Any positive-semidefinite pseudo-inertia ``J = F F^T``; an orthogonal change of the factor's
    columns makes their last entries equal, and a column ``sqrt(mu) (p, 1)`` is a point mass
    ``mu`` at ``p``. So four point masses reproduce the added mass, first moment and inertia.
    """
    found = []
    for k, phi in enumerate(added, start=1):
        if phi[0] <= 1e-12 * max(1.0, abs(phi).max()):
            continue
        w, V = np.linalg.eigh(pseudo_inertia(phi))
        F = V * np.sqrt(np.clip(w, 0.0, None))
        r = F[3]  # last row: sqrt of the mass, spread over the columns
        target = np.full(4, np.linalg.norm(r) / 2.0)
        v = r - target
        H = np.eye(4) - 2.0 * np.outer(v, v) / (v @ v) if v @ v > 1e-30 else np.eye(4)
        G = F @ H  # G[3] == target: every column has the same mass
        for col in G.T:
            mu = float(col[3] ** 2)
            found.append(Counterweight(k, mu, tuple(float(c) for c in col[:3] / col[3])))
    return found
