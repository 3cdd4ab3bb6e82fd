"""Envelopes: the region of its link frame a link's mass may occupy.

An :class:`Envelope` is a box, a cylinder, a sphere or an ellipsoid placed by an
:class:`~dynsimp.model.Origin` in the link frame (the URDF ``<collision>`` shapes: a box by its
full ``size``, a cylinder of ``radius`` and ``length`` along its own z axis, a sphere of
``radius``; an ellipsoid by its three semi-axes). A mesh, or several shapes welded into one body,
becomes an ellipsoid that bounds them, optionally with the oriented bounding box of the same
points (``box``) to tighten it.

The synthesis keeps a link's mass inside its envelope with the constraints of Wensing, Kim and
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
    >>> env = Envelope("sphere", (0.1,))
    >>> J = np.diag([0.001, 0.001, 0.001, 1.0])  # 1 kg, 1 mm^2 spread each way, at the centre
    >>> bool(np.trace(J @ env.quadrics()[0][0]) >= 0)
    True
    >>> parse_envelope_option("2:box:0.4,0.1,0.1:-0.2,0,0")
    ('2', Envelope(kind='box', size=(0.4, 0.1, 0.1), origin=Origin(xyz=(-0.2, 0.0, 0.0), rpy=(0.0, 0.0, 0.0))))
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .model import MAX_LENGTH, ModelError, Origin, rpy_matrix

if TYPE_CHECKING:
    from .model import Robot

__all__ = [
    "DEFAULT_RADIUS_FRACTION",
    "KINDS",
    "Envelope",
    "default_envelope",
    "envelope_from_spec",
    "parse_envelope_option",
]

#: Shapes and the number of sizes each takes (box: full sizes x, y, z; cylinder: radius, length;
#: sphere: radius; ellipsoid: the three semi-axes).
KINDS = {"box": 3, "cylinder": 2, "sphere": 1, "ellipsoid": 3}
_SIZE_NAMES = {"box": "size", "cylinder": "radius, length", "sphere": "radius", "ellipsoid": "semi_axes"}

#: Radius of the default envelope (an ellipsoid around the segment between a link's joint
#: points) as a fraction of the arm's reach ``L``; see :func:`default_envelope`.
DEFAULT_RADIUS_FRACTION = 0.1


@dataclass(frozen=True)
class Envelope:
    """A region of the link frame: ``kind`` in :data:`KINDS`, its ``size`` and its placement.

    ``box`` (meshes and unions only) is ``(origin, full sizes)`` of an oriented bounding box of
    the same geometry, whose slabs are added to the ellipsoid's constraint. ``source`` says where
    the envelope came from (``"collision"``, ``"model file"``, ``"default"``, ``"command line"``);
    it is not part of equality.

    Example:
        >>> Envelope("cylinder", (0.05, 0.4)).semi_axes.round(4).tolist()
        [0.0612, 0.0612, 0.3464]
    """

    kind: str
    size: tuple[float, ...]
    origin: Origin = field(default_factory=Origin)
    box: tuple[Origin, tuple[float, float, float]] | None = field(default=None, repr=False)
    source: str = field(default="", compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ModelError(f"unknown envelope type {self.kind!r}; use one of {', '.join(KINDS)}", field="envelope")
        if len(self.size) != KINDS[self.kind]:
            raise ModelError(
                f"a {self.kind} needs {KINDS[self.kind]} size(s) ({_SIZE_NAMES[self.kind]}), got {len(self.size)}",
                field="envelope",
            )
        if not all(math.isfinite(v) and v > 0 for v in self.size):
            raise ModelError(f"{self.kind} sizes must be positive finite numbers, got {self.size}", field="envelope")

    # -- geometry -------------------------------------------------------------------------------

    @property
    def rotation(self) -> np.ndarray:
        return rpy_matrix(self.origin.rpy)

    @property
    def centre(self) -> np.ndarray:
        return np.asarray(self.origin.xyz, dtype=float)

    @property
    def semi_axes(self) -> np.ndarray:
        """Semi-axes of the bounding ellipsoid, in the envelope's own frame."""
        s = np.asarray(self.size, dtype=float)
        if self.kind == "box":
            return math.sqrt(3.0) * s / 2.0  # the smallest ellipsoid through the 8 corners
        if self.kind == "cylinder":
            r, half = s[0], s[1] / 2.0
            # smallest ellipsoid through both rims: minimize a^2 c with r^2/a^2 + half^2/c^2 = 1
            return np.array([math.sqrt(1.5) * r, math.sqrt(1.5) * r, math.sqrt(3.0) * half])
        if self.kind == "sphere":
            return np.full(3, s[0])
        return s

    def grown(self, margin: float) -> Envelope:
        """The envelope with every face moved out by ``margin`` (m): sizes and semi-axes grow by
        ``margin``, full lengths by ``2 margin``."""
        if margin == 0:
            return self
        s = np.asarray(self.size, dtype=float)
        full = {"box": np.full(3, 2.0), "cylinder": np.array([1.0, 2.0])}.get(self.kind, np.ones(len(s)))
        box = None
        if self.box is not None:
            box = (self.box[0], tuple(float(v) + 2.0 * margin for v in self.box[1]))
        return replace(self, size=tuple(float(v) for v in s + full * margin), box=box)

    def scaled(self, factor: float) -> Envelope:
        """The envelope scaled by ``factor`` about its centre (and its box about the box's)."""
        box = None if self.box is None else (self.box[0], tuple(float(v) * factor for v in self.box[1]))
        return replace(self, size=tuple(float(v) * factor for v in self.size), box=box)

    def quadrics(self) -> list[tuple[np.ndarray, str]]:
        """``[(Q, label), ...]``: 4x4 quadrics, each ``>= 0`` inside; the bounding ellipsoid first.

        Each is ``1 - d(x)^2`` for a normalized distance ``d`` from the shape's centre (see the
        module docstring), so growing the shape by a factor ``s`` adds ``s^2 - 1`` to ``Q[3, 3]``.
        """
        R, c = self.rotation, self.centre
        out = [(_quadric(R @ np.diag(1.0 / self.semi_axes**2) @ R.T, c), "bounding ellipsoid")]
        if self.kind == "box":
            out += _slabs(R, c, np.asarray(self.size) / 2.0)
        elif self.kind == "cylinder":
            r, length = self.size
            out.append((_quadric(R @ np.diag([1.0 / r**2, 1.0 / r**2, 0.0]) @ R.T, c), "radius"))
            out += _slabs(R[:, 2:], c, np.array([length / 2.0]))
        if self.box is not None:
            origin, sizes = self.box
            out += _slabs(rpy_matrix(origin.rpy), np.asarray(origin.xyz, dtype=float), np.asarray(sizes) / 2.0)
        return out

    @property
    def exact(self) -> bool:
        """Whether the constraints characterize the region exactly (ellipsoids and spheres)."""
        return self.kind in ("ellipsoid", "sphere") and self.box is None

    def contains(self, points) -> np.ndarray:
        """Whether each point (``(N, 3)``, link frame) lies inside the shape itself (for tests and
        for checking a mesh's bounds)."""
        p = (np.atleast_2d(np.asarray(points, dtype=float)) - self.centre) @ self.rotation
        tol = 1e-9 * max(self.size)
        if self.kind == "box":
            return np.all(np.abs(p) <= np.asarray(self.size) / 2.0 + tol, axis=1)
        if self.kind == "cylinder":
            r, length = self.size
            return (np.hypot(p[:, 0], p[:, 1]) <= r + tol) & (np.abs(p[:, 2]) <= length / 2.0 + tol)
        return np.sum((p / self.semi_axes) ** 2, axis=1) <= 1.0 + 1e-9

    # -- text -----------------------------------------------------------------------------------

    def to_spec(self) -> dict[str, Any]:
        """The model file / JSON form (see :func:`envelope_from_spec`)."""
        spec: dict[str, Any] = {"type": self.kind}
        if self.kind == "box":
            spec["size"] = list(self.size)
        elif self.kind == "cylinder":
            spec["radius"], spec["length"] = self.size
        elif self.kind == "sphere":
            spec["radius"] = self.size[0]
        else:
            spec["semi_axes"] = list(self.size)
        if not self.origin.is_identity:
            spec["origin"] = {"xyz": list(self.origin.xyz), "rpy": list(self.origin.rpy)}
        if self.box is not None:
            origin, sizes = self.box
            spec["box"] = {"size": list(sizes), "origin": {"xyz": list(origin.xyz), "rpy": list(origin.rpy)}}
        return spec

    def describe(self) -> str:
        """One line for reports, e.g. ``ellipsoid 0.3 x 0.08 x 0.08 m at (-0.2, 0, 0)``."""
        sizes = " x ".join(f"{v:.4g}" for v in self.size)
        where = "" if self.origin.is_identity else " at (" + ", ".join(f"{v:.4g}" for v in self.origin.xyz) + ")"
        extra = " with its bounding box" if self.box is not None else ""
        return f"{self.kind} {sizes} m{where}{extra}"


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


# ---------------------------------------------------------------------------------------------
# reading


def envelope_from_spec(spec: Any, *, file: str | None = None, link: str | None = None) -> Envelope:
    """An envelope from its model-file mapping.

    ``{type: box, size: [x, y, z]}``, ``{type: cylinder, radius: r, length: l}``,
    ``{type: sphere, radius: r}``, ``{type: ellipsoid, semi_axes: [a, b, c]}``, each with an
    optional ``origin: {xyz: [...], rpy: [...]}`` in the link frame (cylinder along its own z).

    Example:
        >>> envelope_from_spec({"type": "cylinder", "radius": 0.05, "length": 0.4}).size
        (0.05, 0.4)
        >>> envelope_from_spec({"type": "cone"}, file="arm.yaml", link="link2")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: arm.yaml: link link2: envelope.type: unknown envelope type 'cone'; use one of ...
    """

    def fail(message: str, fld: str) -> None:
        raise ModelError(message, file=file, link=link, field=fld)

    def number(value: Any, fld: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            fail(f"expected a number, got {value!r}", fld)
        from .io.strict import strict_number  # decimal text only, as every reader (no "1_0")

        try:
            result = strict_number(value)
        except ValueError:
            fail(f"expected a number, got {value!r}", fld)
        if not 0 < result <= MAX_LENGTH:
            fail(f"expected a positive length of at most {MAX_LENGTH:g} m, got {value!r}", fld)
        return result

    def numbers(value: Any, fld: str, count: int) -> tuple[float, ...]:
        if not isinstance(value, list | tuple) or len(value) != count:
            fail(f"expected a list of {count} numbers, got {value!r}", fld)
        return tuple(number(v, f"{fld}[{i}]") for i, v in enumerate(value))

    if not isinstance(spec, dict):
        fail(f"expected a mapping with 'type', got {spec!r}", "envelope")
    kind = spec.get("type")
    if kind not in KINDS:
        fail(f"unknown envelope type {kind!r}; use one of {', '.join(KINDS)}", "envelope.type")
    keys = {"box": {"size"}, "cylinder": {"radius", "length"}, "sphere": {"radius"}, "ellipsoid": {"semi_axes"}}[kind]
    unknown = set(spec) - keys - {"type", "origin", "box"}
    if unknown:
        fail(f"unknown key(s) {sorted(unknown)} for a {kind}; allowed: {sorted(keys | {'type', 'origin'})}", "envelope")
    missing = sorted(keys - set(spec))
    if missing:
        fail(f"a {kind} needs {', '.join(missing)}", f"envelope.{missing[0]}")
    if kind == "box":
        size = numbers(spec["size"], "envelope.size", 3)
    elif kind == "cylinder":
        size = (number(spec["radius"], "envelope.radius"), number(spec["length"], "envelope.length"))
    elif kind == "sphere":
        size = (number(spec["radius"], "envelope.radius"),)
    else:
        size = numbers(spec["semi_axes"], "envelope.semi_axes", 3)
    origin = _spec_origin(spec.get("origin"), "envelope.origin", fail)
    box = None
    if spec.get("box") is not None:
        raw = spec["box"]
        if not isinstance(raw, dict) or "size" not in raw:
            fail(f"expected a mapping with 'size' (and 'origin'), got {raw!r}", "envelope.box")
        box_origin = _spec_origin(raw.get("origin"), "envelope.box.origin", fail)
        box = (box_origin, numbers(raw["size"], "envelope.box.size", 3))
    return Envelope(kind, size, origin, box, source="model file")


def _spec_origin(raw: Any, fld: str, fail) -> Origin:
    if raw is None:
        return Origin()
    if not isinstance(raw, dict) or set(raw) - {"xyz", "rpy"}:
        fail(f"expected a mapping with 'xyz' and/or 'rpy', got {raw!r}", fld)
    parts = []
    for key in ("xyz", "rpy"):
        value = raw.get(key, [0.0, 0.0, 0.0])
        if not isinstance(value, list | tuple) or len(value) != 3:
            fail(f"expected a list of 3 numbers, got {value!r}", f"{fld}.{key}")
        from .io.strict import strict_number

        try:
            vec = tuple(strict_number(v) for v in value)
        except (TypeError, ValueError):
            fail(f"expected a list of 3 numbers, got {value!r}", f"{fld}.{key}")
        if not all(map(math.isfinite, vec)):
            fail(f"values must be finite, got {value!r}", f"{fld}.{key}")
        parts.append(vec)
    return Origin(*parts)


def parse_envelope_option(text: str) -> tuple[str, Envelope | None]:
    """``LINK:TYPE:SIZES[:X,Y,Z[:ROLL,PITCH,YAW]]`` (the ``--envelope`` option) or ``LINK:none``.

    ``LINK`` is a link number 1..n or a link name; ``SIZES`` are comma-separated: ``box:X,Y,Z``
    (full sizes), ``cylinder:R,LENGTH`` (along the envelope's z), ``sphere:R``,
    ``ellipsoid:A,B,C`` (semi-axes); then the centre in the link frame and the roll-pitch-yaw
    of the shape (rad). ``none`` removes the link's envelope. Returns ``(LINK, envelope)``.

    Example:
        >>> parse_envelope_option("link3:sphere:0.1")[1].size
        (0.1,)
        >>> parse_envelope_option("2:box:0.4,0.1")
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: --envelope: '2:box:0.4,0.1': a box needs 3 size(s) (size), got 2
    """
    parts = text.strip().split(":")

    def fail(message: str) -> None:
        raise ModelError(f"{text!r}: {message}", field="--envelope")

    if len(parts) == 2 and parts[1].strip().lower() == "none" and parts[0]:
        return parts[0].strip(), None
    if len(parts) < 3 or len(parts) > 5 or not parts[0]:
        fail("expected LINK:TYPE:SIZES[:X,Y,Z[:ROLL,PITCH,YAW]] (TYPE box, cylinder, sphere or ellipsoid) or LINK:none")
    link, kind = parts[0].strip(), parts[1].strip().lower()
    if kind not in KINDS:
        fail(f"unknown envelope type {kind!r}; use one of {', '.join(KINDS)}")

    def numbers(chunk: str, what: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in chunk.split(",") if v.strip())
        except ValueError:
            fail(f"{what} must be comma-separated numbers, got {chunk!r}")
        if not all(map(math.isfinite, values)):
            fail(f"{what} must be finite numbers, got {chunk!r}")
        return values

    size = numbers(parts[2], "the sizes")
    xyz = numbers(parts[3], "the centre") if len(parts) > 3 else (0.0, 0.0, 0.0)
    rpy = numbers(parts[4], "the roll, pitch, yaw") if len(parts) > 4 else (0.0, 0.0, 0.0)
    if len(xyz) != 3 or len(rpy) != 3:
        fail("the centre and the roll, pitch, yaw need 3 numbers each")
    try:
        return link, Envelope(kind, size, Origin(xyz, rpy), source="command line")
    except ModelError as exc:
        fail(exc.message)
        raise  # unreachable


# ---------------------------------------------------------------------------------------------
# the default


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
    from .core.regressor import barycentric_parameters, pseudo_inertia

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
    from .model import matrix_rpy

    env = Envelope(
        "ellipsoid",
        (half + radius, radius, radius),
        Origin(tuple(float(v) for v in (a + b) / 2.0), matrix_rpy(rotation)),
        source="default",
    )
    mass = inertial.mass
    if mass > 0:
        J = pseudo_inertia(barycentric_parameters(robot)[k])
        needed = 1.0 - float(np.trace(J @ env.quadrics()[0][0])) / mass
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
