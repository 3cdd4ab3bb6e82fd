"""Which envelope each link's mass must stay in during the synthesis, and how a design sits in it.

:func:`link_envelopes` chooses, per link: a ``--envelope`` override; else the URDF's collision
geometry (:func:`dynsimp.io.geometry.collision_envelopes`); else the model file's ``envelope:``
entry; else :func:`dynsimp.envelope.default_envelope`. Massless links get none (nothing of them
can move). ``margin`` grows every envelope (not the overrides) by that many metres.

:func:`needed_scale` is the smallest factor by which an envelope must be scaled about its centre
to admit a body: every constraint quadric is ``1 - d(x)^2`` (see :mod:`dynsimp.envelope`), and
``tr(J Q_s) = tr(J Q) + (s^2 - 1) m``, so ``s^2 = max(1 - tr(J Q) / m)`` over the quadrics.

Example:
    >>> from dynsimp import models
    >>> envs = link_envelopes(models.planar2r())
    >>> [e.source for e in envs]
    ['default', 'default']
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from ..core.regressor import barycentric_parameters, pseudo_inertia
from ..envelope import Envelope, default_envelope
from ..model import ModelError, Robot
from .requirements import reach

__all__ = ["envelope_report", "link_envelopes", "needed_scale", "resolve_link"]


def resolve_link(robot: Robot, name: str) -> int:
    """0-based index of a link given as a number 1..n or a name (``--envelope LINK:...``)."""
    names = {lk.name: k for k, lk in enumerate(robot.links)}
    if name.isdigit() and 1 <= int(name) <= robot.dof:
        return int(name) - 1
    if name in names:
        return names[name]
    raise ModelError(
        f"{name!r} names no link: give a number 1..{robot.dof} or a link name ({', '.join(names)})",
        field="--envelope",
    )


def link_envelopes(
    robot: Robot,
    margin: float = 0.0,
    overrides: Mapping[str | int, Envelope | None] | None = None,
    *,
    length: float | None = None,
    ends=None,
) -> tuple[Envelope | None, ...]:
    """The envelope of every link (``None``: the link is massless, or an override removed it).

    ``length`` (default :func:`~dynsimp.synthesis.requirements.reach`) and ``ends`` (per link, the
    points its default ellipsoid reaches to, see :func:`~dynsimp.envelope.default_envelope`) are
    for arms whose links are not one chain (the tree of a closed-loop arm, :mod:`dynsimp.loops`).
    """
    from ..io.geometry import collision_envelopes

    if not math.isfinite(margin) or margin < 0:
        raise ModelError(f"must be a non-negative number of metres, got {margin!r}", field="--envelope-margin")
    if overrides is not None and not isinstance(overrides, Mapping):
        raise TypeError(
            f"envelope_overrides must map a link number or name to an Envelope or None, got {type(overrides).__name__}"
        )
    chosen: dict[int, Envelope | None] = {}
    for name, envelope in (overrides or {}).items():
        if envelope is not None and not isinstance(envelope, Envelope):
            raise TypeError(f"envelope_overrides[{name!r}] must be an Envelope or None, got {type(envelope).__name__}")
        chosen[resolve_link(robot, str(name))] = envelope  # a number is 1-based, as users write it
    collision = collision_envelopes(robot) if len(chosen) < robot.dof else (None,) * robot.dof
    length = reach(robot) if length is None else length
    out = []
    for k, link in enumerate(robot.links):
        if k in chosen:
            out.append(chosen[k])
            continue
        if link.inertial.mass == 0.0:
            out.append(None)
            continue
        envelope = collision[k] or link.envelope
        if envelope is not None and not envelope.source:
            envelope = replace(envelope, source="model file")
        if envelope is None:
            try:
                envelope = default_envelope(robot, k, length, None if ends is None else ends[k])
            except ModelError as exc:  # a body no finite ellipsoid holds: say which and why
                raise ModelError(
                    f"mass {link.inertial.mass!r} kg is too small for the link's inertia (its radius of gyration is "
                    f"not a finite length), so no envelope can hold it ({exc.message})",
                    file=robot.source.file if robot.source is not None else None,
                    link=link.name,
                    field="mass",
                ) from None
        out.append(envelope.grown(margin) if margin else envelope)
    return tuple(out)


def needed_scale(phi: np.ndarray, envelope: Envelope) -> float:
    """The smallest scale of ``envelope`` about its centre whose constraints admit a body with
    barycentric parameters ``phi`` (``<= 1``: the body meets them as they are)."""
    m = float(phi[0])
    if m <= 0:
        return 0.0
    J = pseudo_inertia(phi)
    worst = max(1.0 - float(np.sum(J * Q)) / m for Q, _ in envelope.quadrics())
    return math.sqrt(max(worst, 0.0))


def envelope_report(robot: Robot, envelopes, designed: Robot | None = None) -> list[dict]:
    """Per link with an envelope: where it came from, its shape, whether its constraints are
    exact, and the scale the original (and the design) need (``<= 1``: inside)."""
    rows = []
    before = barycentric_parameters(robot)
    after = barycentric_parameters(designed) if designed is not None else None
    for k, envelope in enumerate(envelopes or ()):
        if envelope is None:
            continue
        row = {
            "link": k + 1,
            "name": robot.links[k].name,
            "source": envelope.source,
            "exact": envelope.exact,
            "envelope": envelope.to_spec(),
            "scale_original": needed_scale(before[k], envelope),
        }
        if after is not None:
            row["scale_design"] = needed_scale(after[k], envelope)
        rows.append(row)
    return rows
