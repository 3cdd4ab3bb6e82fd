"""Which envelope each link's mass must stay in during the synthesis, and how a design sits in it.

:func:`link_envelopes` chooses, per link: a ``--envelope`` override; else the URDF's collision
geometry (:func:`dynsimp.io.geometry.collision_envelopes`); else the model file's ``envelope:``
entry; else :func:`default_envelope`. Massless links get none (nothing of them
can move). ``margin`` grows every envelope (not the overrides) by that many metres.

:func:`needed_scale` is the smallest factor by which an envelope must be scaled about its centre
to admit a body: every constraint quadric is ``1 - d(x)^2`` (see :func:`quadrics`), and
``tr(J Q_s) = tr(J Q) + (s^2 - 1) m``, so ``s^2 = max(1 - tr(J Q) / m)`` over the quadrics.

**The constraints.** The synthesis keeps a link's mass inside its envelope with the constraints of Wensing, Kim and
Slotine (IEEE RA-L 2018): with the pseudo-inertia ``J = ∫ [x; 1][x; 1]^T dm`` and a quadric
``Q`` whose form ``[x; 1]^T Q [x; 1]`` is ``>= 0`` inside a region, a body inside the region has
``tr(J Q) = ∫ [x;1]^T Q [x;1] dm >= 0``. Every quadric here is written as ``1 - d(x)^2`` with
``d`` a normalized distance from the shape's centre, so scaling the shape by ``s`` about its
centre adds ``(s^2 - 1) m`` to ``tr(J Q)``: this is how the smallest growth is found.

* an **ellipsoid** (and a sphere): ``J ⪰ 0`` with ``tr(J Q) >= 0`` is *exact*, i.e. every such
  ``J`` is the pseudo-inertia of some mass distribution inside the ellipsoid;
* a **box**: its bounding ellipsoid (semi-axes ``sqrt(3)`` times the half sizes, the smallest
  one containing the box) plus one slab ``|x_i - c_i| <= e_i`` per axis; a **cylinder**: its
  bounding ellipsoid (radial semi-axes ``sqrt(3/2) r``, axial ``sqrt(3) l/2``), the radial
  quadric ``x^2 + y^2 <= r^2`` and the axial slab. These are *necessary* conditions only: a body
  inside the shape meets them, but a ``J`` that meets them may need a little mass outside it.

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
from ..model import Envelope, ModelError, Origin, Robot, matrix_rpy, rpy_matrix
from .requirements import reach

__all__ = [
    "DEFAULT_RADIUS_FRACTION",
    "default_envelope",
    "envelope_report",
    "exact",
    "joint_points",
    "link_envelopes",
    "needed_scale",
    "quadrics",
    "resolve_link",
]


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
    points its default ellipsoid reaches to, see :func:`default_envelope`) are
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
    wanted = {k for k in range(robot.dof) if k not in chosen}  # meshes of overridden links are not read
    collision = collision_envelopes(robot, wanted) if wanted else (None,) * robot.dof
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
    worst = max(1.0 - float(np.sum(J * Q)) / m for Q, _ in quadrics(envelope))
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
            "exact": exact(envelope),
            "envelope": envelope.to_spec(),
            "scale_original": needed_scale(before[k], envelope),
        }
        if after is not None:
            row["scale_design"] = needed_scale(after[k], envelope)
        rows.append(row)
    return rows

# ---------------------------------------------------------------------------------------------
# the constraints of a shape (Wensing, Kim and Slotine) and the default envelope

#: Radius of the default envelope (an ellipsoid around the segment between a link's joint
#: points) as a fraction of the arm's reach ``L``; see :func:`default_envelope`.
DEFAULT_RADIUS_FRACTION = 0.1


def quadrics(envelope: Envelope) -> list[tuple[np.ndarray, str]]:
    """``[(Q, label), ...]``: 4x4 quadrics, each ``>= 0`` inside; the bounding ellipsoid first.

    Each is ``1 - d(x)^2`` for a normalized distance ``d`` from the shape's centre (see the
    module docstring), so growing the shape by a factor ``s`` adds ``s^2 - 1`` to ``Q[3, 3]``.

    Example:
        >>> J = np.diag([0.001, 0.001, 0.001, 1.0])  # 1 kg, 1 mm^2 spread each way, at the centre
        >>> bool(np.trace(J @ quadrics(Envelope("sphere", (0.1,)))[0][0]) >= 0)
        True
    """
    R, c = envelope.rotation, envelope.centre
    out = [(_quadric(R @ np.diag(1.0 / envelope.semi_axes**2) @ R.T, c), "bounding ellipsoid")]
    if envelope.kind == "box":
        out += _slabs(R, c, np.asarray(envelope.size) / 2.0)
    elif envelope.kind == "cylinder":
        r, length = envelope.size
        out.append((_quadric(R @ np.diag([1.0 / r**2, 1.0 / r**2, 0.0]) @ R.T, c), "radius"))
        out += _slabs(R[:, 2:], c, np.array([length / 2.0]))
    if envelope.box is not None:
        origin, sizes = envelope.box
        out += _slabs(rpy_matrix(origin.rpy), np.asarray(origin.xyz, dtype=float), np.asarray(sizes) / 2.0)
    return out

def exact(envelope: Envelope) -> bool:
    """Whether the constraints characterize the region exactly (ellipsoids and spheres).

    Example:
        >>> exact(Envelope("sphere", (0.1,))), exact(Envelope("box", (0.1, 0.1, 0.1)))
        (True, False)
    """
    return envelope.kind in ("ellipsoid", "sphere") and envelope.box is None


def _quadric(A: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``[x;1]^T Q [x;1] = 1 - (x - c)^T A (x - c)``."""
    Q = np.zeros((4, 4))
    Q[:3, :3] = -A
    Q[:3, 3] = Q[3, :3] = A @ c
    Q[3, 3] = 1.0 - c @ A @ c
    return Q


def _slabs(R: np.ndarray, c: np.ndarray, halves: np.ndarray) -> list[tuple[np.ndarray, str]]:
    """``1 - ((n . (x - c)) / e)^2 >= 0`` for each column ``n`` of ``R`` and half width ``e``."""
    return [
        (_quadric(np.outer(R[:, i], R[:, i]) / e**2, c), f"slab {'xyz'[i] if R.shape[1] == 3 else 'z'}")
        for i, e in enumerate(halves)
    ]


def joint_points(robot: Robot, k: int) -> tuple[np.ndarray, np.ndarray | None]:
    """Where joint ``k`` (0-based) and joint ``k+1`` put their frame origins, in link ``k``'s frame
    (``None`` for the last link). Both lie on the joints' axes."""
    placements = robot.placements
    post = placements[k][2]
    here = np.linalg.solve(post, np.array([0.0, 0.0, 0.0, 1.0]))[:3]  # link frame = joint frame . post
    if k + 1 == robot.dof:
        return here, None
    return here, placements[k + 1][0][:3, 3].copy()


def default_envelope(robot: Robot, k: int, length: float, ends=None) -> Envelope:
    """The envelope of link ``k`` (0-based) when nothing gives one: an ellipsoid around the segment
    from the point of joint ``k`` to that of joint ``k+1`` (the last link: to the farther of its
    frame origin and its mass centre), with semi-axes ``l/2 + r`` along it and ``r`` across,
    ``ends`` (points in link ``k``'s frame, e.g. a tree link's child joints) replaces joint
    ``k+1``'s point: the segment goes to the farthest of them (none: as for the last link);
    ``r = DEFAULT_RADIUS_FRACTION * length`` (``length`` the arm's reach). When the link's own
    mass distribution is not inside it, the ellipsoid is scaled about its centre by the smallest
    factor that holds it (``s^2 = 1 - tr(J Q)/m``), so the original design is always admitted.

    Example:
        >>> from dynsimp import models
        >>> env = default_envelope(models.planar2r(), 0, 1.0)
        >>> env.kind, [round(v, 3) for v in env.size], env.origin.xyz
        ('ellipsoid', [0.35, 0.1, 0.1], (-0.25, 0.0, 0.0))
    """
    radius = DEFAULT_RADIUS_FRACTION * length
    a, b = joint_points(robot, k)
    inertial = robot.links[k].inertial
    candidates = [np.asarray(p, dtype=float) for p in ends] if ends is not None else ([] if b is None else [b])
    if not candidates:
        candidates = [np.zeros(3), np.asarray(inertial.com, dtype=float)]
    b = max(candidates, key=lambda p: float(np.linalg.norm(p - a)))
    axis = b - a
    half = float(np.linalg.norm(axis)) / 2.0
    rotation = np.eye(3) if half < 1e-12 * max(length, 1e-300) else _frame_along(axis / (2.0 * half))
    env = Envelope(
        "ellipsoid",
        (half + radius, radius, radius),
        Origin(tuple(float(v) for v in (a + b) / 2.0), matrix_rpy(rotation)),
        source="default",
    )
    mass = inertial.mass
    if mass > 0:
        J = pseudo_inertia(barycentric_parameters(robot)[k])
        needed = 1.0 - float(np.trace(J @ quadrics(env)[0][0])) / mass
        if needed > 1.0:
            factor = math.sqrt(needed)
            env = replace(env.scaled(factor * (1 + 1e-9)), source=f"default, scaled {factor:.3g}x to hold the link")
    return env


def _frame_along(u: np.ndarray) -> np.ndarray:
    """A rotation whose x axis is the unit vector ``u``."""
    helper = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = np.cross(helper, u)
    y /= np.linalg.norm(y)
    return np.column_stack([u, y, np.cross(u, y)])
