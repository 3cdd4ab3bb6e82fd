"""The immutable robot model: a serial chain of revolute and prismatic joints.

A :class:`Robot` holds ``n`` joints and the ``n`` links they move, numbered 1..n in everything a
user reads (Python tuples are 0-based). Joint ``k`` connects link ``k-1`` (link 0 is the fixed
base) to link ``k``.

Each joint places its axis with respect to the frame of the previous link in one of three ways:

* ``origin`` (URDF style): ``pre = Trans(xyz) · Rot(rpy)``, any unit ``axis``, ``post = 1``;
* a standard (distal) DH row ``(a, alpha, b, theta)``:
  ``frame_{k+1} = frame_k · Rz(theta_k) Tz(b_k) Tx(a_k) Rx(alpha_k)``, so
  ``pre = Tz(b) Rz(theta)``, the motion is about/along ``z`` and ``post = Tx(a) Rx(alpha)``;
* a modified (proximal, Craig/Khalil) DH row ``(a_{k-1}, alpha_{k-1}, b_k, theta_k)``:
  ``pre = Tx(a) Rx(alpha) Tz(b) Rz(theta)``, motion about/along ``z``, ``post = 1``.

The pose of link ``k`` is ``pose_{k-1} · pre_k · motion_k(q_k) · post_k``, and the link's mass
centre and inertia tensor are expressed in that *link frame*: for URDF the joint's child frame,
for standard DH the distal frame ``k+1`` (as in Saha's textbook and Corke's toolbox), for
modified DH the proximal frame ``k`` on the joint-``k`` axis. The joint variable ``q_k`` adds to
``theta`` (revolute) or ``b`` (prismatic) of the DH row.

Example:
    >>> from dynsimp.model import Inertial
    >>> Inertial(2.0, (0.1, 0.0, 0.0), (0.01, 0.02, 0.02, 0.0, 0.0, 0.0)).mass
    2.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any, Literal

import numpy as np

JointType = Literal["revolute", "prismatic"]
Convention = Literal["standard", "modified", "urdf"]
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
INERTIA_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")


class ModelError(ValueError):
    """Bad robot description: says which file, which link or joint and which field.

    Example:
        >>> str(ModelError("mass must be positive", file="arm.urdf", link="link2", field="mass"))
        'arm.urdf: link link2: mass: mass must be positive'
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        link: str | None = None,
        joint: str | None = None,
        field: str | None = None,
        spring: str | None = None,
    ) -> None:
        self.message, self.file, self.link, self.joint, self.field = message, file, link, joint, field
        self.spring = spring
        super().__init__(self._text())

    def _text(self) -> str:
        parts = [self.file] if self.file else []
        if self.link:
            parts.append(f"link {self.link}")
        if self.joint:
            parts.append(f"joint {self.joint}")
        if self.spring:
            parts.append(f"spring {self.spring}")
        if self.field:
            parts.append(self.field)
        return ": ".join([*parts, self.message])

    def located(self, file: str) -> ModelError:
        """The same error, naming ``file`` if it named none."""
        if self.file:
            return self
        return ModelError(
            self.message, file=file, link=self.link, joint=self.joint, field=self.field, spring=self.spring
        )

    def __reduce__(self):  # keep keyword fields through pickling (multiprocessing, pytest-xdist)
        return (_rebuild_model_error, (self.message, self.file, self.link, self.joint, self.field, self.spring))


class ModelWarning(UserWarning):
    """Odd but usable input, e.g. a non-physical URDF link that no chain body uses; the CLI
    prints it as one line on stderr."""


def _rebuild_model_error(message, file, link, joint, field, spring=None) -> ModelError:
    return ModelError(message, file=file, link=link, joint=joint, field=field, spring=spring)


# ---------------------------------------------------------------------------------------------
# elementary transforms (4x4 homogeneous)


def rot_x(angle: float) -> np.ndarray:
    """3x3 rotation about x.

    Example:
        >>> bool(np.allclose(rot_x(math.pi / 2) @ [0, 1, 0], [0, 0, 1]))
        True
    """
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """3x3 rotation about y."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """3x3 rotation about z."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_matrix(rpy: tuple[float, float, float]) -> np.ndarray:
    """URDF roll-pitch-yaw: ``Rz(yaw) Ry(pitch) Rx(roll)`` (fixed axes x, y, z).

    Example:
        >>> bool(np.allclose(rpy_matrix((0, 0, math.pi / 2)), rot_z(math.pi / 2)))
        True
    """
    return rot_z(rpy[2]) @ rot_y(rpy[1]) @ rot_x(rpy[0])


def matrix_rpy(rotation: np.ndarray) -> tuple[float, float, float]:
    """Roll-pitch-yaw of a rotation matrix, the inverse of :func:`rpy_matrix`.

    Example:
        >>> [round(v, 12) for v in matrix_rpy(rpy_matrix((0.1, -0.2, 0.3)))]
        [0.1, -0.2, 0.3]
    """
    r = np.asarray(rotation, dtype=float)
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if math.hypot(r[0, 0], r[1, 0]) < 1e-12:  # gimbal lock: put all of the z rotation in yaw
        return (0.0, pitch, math.atan2(-r[0, 1], r[1, 1]))
    return (math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0]))


def homogeneous(rotation: np.ndarray, translation) -> np.ndarray:
    """4x4 homogeneous transform ``[[R, p], [0, 1]]``."""
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


# ---------------------------------------------------------------------------------------------
# model pieces


@dataclass(frozen=True)
class Origin:
    """A URDF-style placement: translate by ``xyz``, then rotate by roll-pitch-yaw ``rpy``.

    Example:
        >>> float(Origin((0.0, 0.0, 0.333)).matrix[2, 3])
        0.333
    """

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def matrix(self) -> np.ndarray:
        return homogeneous(rpy_matrix(self.rpy), self.xyz)

    @property
    def is_identity(self) -> bool:
        return not any(self.xyz) and not any(self.rpy)

    @staticmethod
    def from_matrix(transform: np.ndarray) -> Origin:
        """The placement of a 4x4 homogeneous transform."""
        t = np.asarray(transform, dtype=float)
        return Origin(tuple(float(v) for v in t[:3, 3]), matrix_rpy(t[:3, :3]))


@dataclass(frozen=True)
class DHRow:
    """One row of a DH table; the joint variable adds to ``theta`` (revolute) or ``b`` (prismatic).

    For ``convention="standard"`` the row of joint k is ``(a_k, alpha_k, b_k, theta_k)``; for
    ``"modified"`` it is ``(a_{k-1}, alpha_{k-1}, b_k, theta_k)`` as in Craig's tables. ``b`` is
    the joint offset that many texts call ``d``.
    """

    a: float = 0.0
    alpha: float = 0.0
    b: float = 0.0
    theta: float = 0.0


@dataclass(frozen=True)
class Limits:
    """Joint limits in SI units (rad or m, rad/s or m/s, N·m or N); ``None`` when not given."""

    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    effort: float | None = None


@dataclass(frozen=True)
class Inertial:
    """A link's mass, mass centre and inertia tensor about the mass centre, in the link frame.

    ``inertia`` is ``(ixx, iyy, izz, ixy, ixz, iyz)`` with the tensor convention
    ``[[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]`` (products of inertia enter with the
    sign URDF uses, i.e. ``ixy = -∫ x y dm``).

    Example:
        >>> Inertial(1.0, (0, 0, 0), (1, 2, 3, 0, 0, 0)).tensor.diagonal().tolist()
        [1.0, 2.0, 3.0]
    """

    mass: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[float, float, float, float, float, float] = (0.0,) * 6

    @property
    def tensor(self) -> np.ndarray:
        ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in self.inertia)
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])

    @staticmethod
    def from_tensor(mass: float, com, tensor: np.ndarray) -> Inertial:
        t = np.asarray(tensor, dtype=float)
        return Inertial(
            float(mass),
            tuple(float(v) for v in com),
            (t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2]),
        )

    @property
    def is_massless(self) -> bool:
        return self.mass == 0.0 and not any(self.inertia)


#: Shapes and the number of sizes each takes (box: full sizes x, y, z; cylinder: radius, length;
#: sphere: radius; ellipsoid: the three semi-axes).
KINDS = {"box": 3, "cylinder": 2, "sphere": 1, "ellipsoid": 3}
_SIZE_NAMES = {"box": "size", "cylinder": "radius, length", "sphere": "radius", "ellipsoid": "semi_axes"}


@dataclass(frozen=True)
class Envelope:
    """A region of the link frame: ``kind`` in :data:`KINDS`, its ``size`` and its placement.

    An :class:`Envelope` is a box, a cylinder, a sphere or an ellipsoid placed by an
    :class:`~dynsimp.model.Origin` in the link frame (the URDF ``<collision>`` shapes: a box by its
    full ``size``, a cylinder of ``radius`` and ``length`` along its own z axis, a sphere of
    ``radius``; an ellipsoid by its three semi-axes). A mesh, or several shapes welded into one body,
    becomes an ellipsoid that bounds them, optionally with the oriented bounding box of the same
    points (``box``) to tighten it.

    The constraints that keep a design's mass inside are :func:`dynsimp.synthesis.envelopes.quadrics`.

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


@dataclass(frozen=True)
class Link:
    """A moving link: its name and inertial data (in its link frame), and optionally the region
    of the link frame its mass may occupy (:class:`Envelope`, from a model file's
    ``envelope:`` entry; ``None``: none given)."""

    name: str
    inertial: Inertial = field(default_factory=Inertial)
    envelope: Envelope | None = None


@dataclass(frozen=True)
class Joint:
    """A joint: its type, the placement of its axis, limits and armature.

    Exactly one of ``origin`` (URDF style, with ``axis``) and ``dh`` (a DH row, axis ``z``) is set.
    ``armature`` is the reflected rotor inertia (kg·m² or kg) added to the GIM diagonal.
    """

    name: str
    type: JointType
    origin: Origin | None = None
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    dh: DHRow | None = None
    limits: Limits = field(default_factory=Limits)
    armature: float = 0.0

    @property
    def is_revolute(self) -> bool:
        return self.type == "revolute"


@dataclass(frozen=True)
class Source:
    """The description a robot was read from (``format`` ``"urdf"``: the document's text and
    the ``tip`` used), so that a changed design can be written back into that same description,
    every link and joint of it kept."""

    format: str
    text: str
    file: str
    tip: str | None = None


@dataclass(frozen=True)
class Spring:
    """A linear spring between a point of one body and a point of another.

    ``link_a``/``link_b`` name a moving link or the fixed base (``Robot.base_link``); the points
    are given in those bodies' link frames (the frames their inertial data uses). The spring's
    tension is ``stiffness * (length - free_length)`` (N, stiffness in N/m), its energy
    ``stiffness * (length - free_length)**2 / 2``. A zero free length (the default) is the
    classical balancing spring of Herder, and of Streit and Shin: its energy is a quadratic
    form in the two attachment points.

    Example:
        >>> Spring("shoulder", "base", (0.0, 0.0, 0.3), "upper_arm", (0.1, 0.0, 0.0), 250.0).free_length
        0.0
    """

    name: str
    link_a: str
    point_a: tuple[float, float, float]
    link_b: str
    point_b: tuple[float, float, float]
    stiffness: float
    free_length: float = 0.0


@dataclass(frozen=True)
class Robot:
    """An immutable serial manipulator: ``joints[k]`` moves ``links[k]``.

    ``convention`` says how joints are placed: ``"standard"`` or ``"modified"`` DH, or ``"urdf"``
    for origin/axis placements. ``base`` places the frame of link 0 (the fixed base) in the world
    frame, in which ``gravity`` is given. ``springs`` are linear springs between its bodies
    (:class:`Spring`). ``source`` (not part of equality) remembers the file the robot came from.

    Example:
        >>> from dynsimp import models
        >>> robot = models.planar2r()
        >>> robot.dof, robot.joint_types
        (2, ('revolute', 'revolute'))
    """

    name: str
    joints: tuple[Joint, ...]
    links: tuple[Link, ...]
    convention: Convention = "urdf"
    gravity: tuple[float, float, float] = DEFAULT_GRAVITY
    base: Origin = field(default_factory=Origin)
    base_link: str = "base"
    springs: tuple[Spring, ...] = ()
    source: Source | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if len(self.joints) != len(self.links):
            raise ModelError(f"{len(self.joints)} joints but {len(self.links)} links", field="links")
        if not self.joints:
            raise ModelError("a robot needs at least one moving joint", field="joints")

    @property
    def dof(self) -> int:
        """Number of joints ``n``."""
        return len(self.joints)

    @property
    def joint_types(self) -> tuple[str, ...]:
        return tuple(j.type for j in self.joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def link_names(self) -> tuple[str, ...]:
        return tuple(lk.name for lk in self.links)

    def replace(self, **changes) -> Robot:
        """A copy with some fields changed (the model itself never changes)."""
        return replace(self, **changes)

    def with_inertials(self, inertials) -> Robot:
        """A copy whose links carry ``inertials`` (one :class:`Inertial` per link)."""
        links = tuple(replace(lk, inertial=i) for lk, i in zip(self.links, inertials, strict=True))
        return replace(self, links=links)

    @cached_property
    def placements(self) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]:
        """Per joint ``(pre, axis, post)``: 4x4 transforms around the motion and the unit axis.

        ``pose_k = pose_{k-1} · pre_k · motion_k(q_k) · post_k`` with the motion a rotation about
        or a translation along ``axis`` (in the frame after ``pre``).
        """
        return tuple(joint_placement(j, self.convention) for j in self.joints)

    def __repr__(self) -> str:
        kinds = "".join("R" if j.is_revolute else "P" for j in self.joints)
        mass = sum(lk.inertial.mass for lk in self.links)
        return (
            f"Robot({self.name!r}, dof={self.dof}, joints={kinds}, convention={self.convention!r}, "
            f"mass={mass:.6g} kg, gravity={self.gravity})"
        )


def joint_placement(joint: Joint, convention: Convention) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(pre, axis, post)`` of a joint under a placement convention (see the module docstring).

    Example:
        >>> pre, axis, post = joint_placement(Joint("j", "revolute", dh=DHRow(a=0.5)), "standard")
        >>> float(post[0, 3]), axis.tolist()
        (0.5, [0.0, 0.0, 1.0])
    """
    if convention == "urdf":
        if joint.origin is None:
            raise ModelError("URDF-style joint without an origin", joint=joint.name, field="origin")
        return joint.origin.matrix, np.asarray(joint.axis, dtype=float), np.eye(4)
    if joint.dh is None:
        raise ModelError(f"{convention} DH robot, but the joint has no DH row", joint=joint.name, field="dh")
    row, z = joint.dh, np.array([0.0, 0.0, 1.0])
    if convention == "standard":
        return homogeneous(rot_z(row.theta), (0.0, 0.0, row.b)), z, homogeneous(rot_x(row.alpha), (row.a, 0.0, 0.0))
    if convention == "modified":
        tx_rx = homogeneous(rot_x(row.alpha), (row.a, 0.0, 0.0))
        return tx_rx @ homogeneous(rot_z(row.theta), (0.0, 0.0, row.b)), z, np.eye(4)
    raise ModelError(f"unknown convention {convention!r}", field="convention")


# ---------------------------------------------------------------------------------------------
# physical validity

#: Relative slack for the physical-consistency checks, so that rounded published numbers (a
#: triangle inequality met with equality, printed to 6 digits) are accepted.
VALIDATION_TOLERANCE = 1e-9


def check_unique_names(joint_names, link_names, file: str | None = None) -> None:
    """Joint names, and link names, must each be unique (the first duplicate is named)."""
    for kind, names in (("joint", list(joint_names)), ("link", list(link_names))):
        dup = sorted({x for x in names if names.count(x) > 1})
        if dup:
            raise ModelError(f"duplicate {kind} name(s) {dup}", file=file, field="name", **{kind: dup[0]})


def check_inertial(inertial: Inertial, *, link: str, file: str | None = None) -> None:
    """Raise :class:`ModelError` unless the inertial data is physical.

    A massless link (mass 0 and inertia 0) is accepted; otherwise the mass must be positive, the
    rotational inertia about the mass centre positive semidefinite and its principal moments must
    obey the triangle inequalities (the pseudo-inertia condition of Wensing et al., 2017).

    Example:
        >>> check_inertial(Inertial(1.0, (0, 0, 0), (1, 1, 3, 0, 0, 0)), link="l1")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: link l1: inertia: principal moments [1, 1, 3] break the triangle ...
    """

    def fail(message: str, fld: str) -> None:
        raise ModelError(message, file=file, link=link, field=fld)

    values = [inertial.mass, *inertial.com, *inertial.inertia]
    if not all(math.isfinite(float(v)) for v in values):
        fld = (
            "mass"
            if not math.isfinite(inertial.mass)
            else "com"
            if not all(map(math.isfinite, inertial.com))
            else "inertia"
        )
        fail("values must be finite numbers", fld)
    if inertial.mass < 0:
        fail(f"mass {inertial.mass:g} is negative", "mass")
    if inertial.mass == 0:
        if any(inertial.inertia):
            fail("inertia without mass: a massless link must have zero inertia", "inertia")
        return
    moments = np.linalg.eigvalsh(inertial.tensor)
    scale = max(abs(moments).max(), 1e-300)
    slack = VALIDATION_TOLERANCE * scale
    shown = ", ".join(f"{v:.6g}" for v in moments)
    if moments[0] < -slack:
        fail(f"inertia tensor is not positive semidefinite (principal moments [{shown}])", "inertia")
    big = moments[2]
    if big > moments[0] + moments[1] + slack:
        fail(
            f"principal moments [{shown}] break the triangle inequality "
            f"({big:.6g} > {moments[0]:.6g} + {moments[1]:.6g})",
            "inertia",
        )


#: The physical range of the numbers of a model (documented in docs/models.md): beyond these no
#: manipulator is described, and products of such numbers (inertia ~ mass · length², the
#: polynomials of the analysis) could overflow downstream. Lengths are positions (m), angles the
#: placement angles (rpy, DH alpha and theta, rad), inertia in kg·m², gravity in m/s².
MAX_LENGTH = 1e3
MAX_MASS = 1e6
MAX_ANGLE = 1e3
MAX_INERTIA = MAX_MASS * MAX_LENGTH**2
MAX_GRAVITY = 1e3


def check_ranges(robot: Robot, file: str | None = None) -> None:
    """Raise :class:`ModelError`, naming the field, for a number outside the physical range.

    Example:
        >>> from dynsimp import models
        >>> arm = models.planar2r()
        >>> heavy = arm.with_inertials([Inertial(1e308), arm.links[1].inertial])
        >>> check_ranges(heavy)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: link upper_arm: mass: 1e+308 is outside the physical range |mass| <= 1e+06 kg
    """

    def bound(values, limit: float, unit: str, fld: str, **where) -> None:
        for value in values:
            if not abs(float(value)) <= limit:  # also catches NaN
                raise ModelError(
                    f"{float(value):g} is outside the physical range |{fld.split('.')[-1]}| <= {limit:g} {unit}",
                    file=file,
                    field=fld,
                    **where,
                )

    for joint, link in zip(robot.joints, robot.links, strict=True):
        where = {"joint": joint.name}
        if joint.origin is not None:
            bound(joint.origin.xyz, MAX_LENGTH, "m", "origin.xyz", **where)
            bound(joint.origin.rpy, MAX_ANGLE, "rad", "origin.rpy", **where)
        if joint.dh is not None:
            bound((joint.dh.a,), MAX_LENGTH, "m", "dh.a", **where)
            bound((joint.dh.b,), MAX_LENGTH, "m", "dh.b", **where)
            bound((joint.dh.alpha,), MAX_ANGLE, "rad", "dh.alpha", **where)
            bound((joint.dh.theta,), MAX_ANGLE, "rad", "dh.theta", **where)
        if joint.is_revolute:
            bound((joint.armature,), MAX_INERTIA, "kg·m²", "armature", **where)
        else:  # a prismatic joint's limits are lengths; revolute limits such as 1e16 mean "none"
            bound((joint.armature,), MAX_MASS, "kg", "armature", **where)
            limits = [v for v in (joint.limits.lower, joint.limits.upper) if v is not None]
            bound(limits, MAX_LENGTH, "m", "limits", **where)
        inertial, at = link.inertial, {"link": link.name}
        bound((inertial.mass,), MAX_MASS, "kg", "mass", **at)
        bound(inertial.com, MAX_LENGTH, "m", "com", **at)
        bound(inertial.inertia, MAX_INERTIA, "kg·m²", "inertia", **at)
    bound(robot.gravity, MAX_GRAVITY, "m/s²", "gravity")
    bound(robot.base.xyz, MAX_LENGTH, "m", "base.xyz")
    bound(robot.base.rpy, MAX_ANGLE, "rad", "base.rpy")


def inertia_free_joint(robot: Robot, tolerance: float = 1e-10) -> str | None:
    """The innermost joint that can never carry inertia about its axis, if any: every link beyond
    it is massless and its own link's inertia about the joint axis (a line, for a revolute joint;
    the mass, for a prismatic one) is at most ``tolerance`` of its size, and it has no armature.
    The GIM is then singular at every configuration (forward dynamics refuse it).

    Example:
        >>> from dynsimp import models
        >>> arm = models.planar2r()
        >>> inertia_free_joint(arm) is None
        True
        >>> on_the_axis = Inertial(1.0, (-0.4, 0.0, 0.0))  # standard DH: the link frame is distal
        >>> inertia_free_joint(arm.with_inertials([arm.links[0].inertial, on_the_axis]))
        'elbow'
    """
    found = None
    for k in range(robot.dof - 1, -1, -1):
        if any(not lk.inertial.is_massless for lk in robot.links[k + 1 :]):
            break
        inertial, joint = robot.links[k].inertial, robot.joints[k]
        _, axis, post = robot.placements[k]
        back = np.linalg.inv(post)  # the joint frame after the motion, seen from the link frame
        u, point = back[:3, :3] @ np.asarray(axis, dtype=float), back[:3, 3]
        d = np.asarray(inertial.com, dtype=float) - point
        about_line = inertial.tensor + inertial.mass * (d @ d * np.eye(3) - np.outer(d, d))
        if joint.is_revolute:
            carried, size = float(u @ about_line @ u), float(np.trace(about_line))
        else:
            carried, size = inertial.mass, 3.0 * inertial.mass
        if carried + joint.armature <= tolerance * (size + joint.armature):
            found = joint.name
    return found


def check_robot(robot: Robot, file: str | None = None) -> Robot:
    """Validate a whole robot (joint types, unit axes, finite numbers, physical inertia).

    Returns the robot, so loaders can ``return check_robot(robot, path)``.

    Example:
        >>> from dynsimp import models
        >>> check_robot(models.planar2r()).dof
        2
    """
    check_ranges(robot, file)  # first: the checks below compute with the numbers
    for joint, link in zip(robot.joints, robot.links, strict=True):
        if joint.type not in ("revolute", "prismatic"):
            raise ModelError(f"unsupported joint type {joint.type!r}", file=file, joint=joint.name, field="type")
        axis = np.asarray(joint.axis, dtype=float)
        if not np.all(np.isfinite(axis)) or abs(np.linalg.norm(axis) - 1.0) > 1e-9:
            raise ModelError(
                f"axis {tuple(joint.axis)} is not a unit vector", file=file, joint=joint.name, field="axis"
            )
        numbers = [joint.armature]
        if joint.origin is not None:
            numbers += [*joint.origin.xyz, *joint.origin.rpy]
        if joint.dh is not None:
            numbers += [joint.dh.a, joint.dh.alpha, joint.dh.b, joint.dh.theta]
        if not all(math.isfinite(float(v)) for v in numbers):
            raise ModelError("placement values must be finite numbers", file=file, joint=joint.name, field="origin")
        if joint.armature < 0:
            raise ModelError(f"armature {joint.armature:g} is negative", file=file, joint=joint.name, field="armature")
        check_inertial(link.inertial, link=link.name, file=file)
    if not all(math.isfinite(float(g)) for g in robot.gravity):
        raise ModelError("gravity must be finite", file=file, field="gravity")
    check_springs(robot, file)
    return robot


#: The largest spring stiffness a model may hold (N/m): stiffer than any balancing spring made.
MAX_STIFFNESS = 1e9


def check_springs(robot: Robot, file: str | None = None) -> None:
    """Raise :class:`ModelError`, naming the spring and field, unless every spring joins two
    different bodies of the robot with finite points, a stiffness in ``[0, MAX_STIFFNESS]`` and
    a non-negative free length.

    Example:
        >>> from dynsimp import models
        >>> arm = models.planar2r()
        >>> bad = arm.replace(springs=(Spring("s", "base", (0, 0, 0), "nowhere", (0, 0, 0), 10.0),))
        >>> check_springs(bad)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: spring s: link_b: no body named 'nowhere' ...
    """
    bodies = (robot.base_link, *robot.link_names)
    names = [sp.name for sp in robot.springs]
    for spring in robot.springs:
        where = {"file": file, "spring": spring.name}
        if names.count(spring.name) > 1:
            raise ModelError("duplicate spring name", field="name", **where)
        for fld in ("link_a", "link_b"):
            if getattr(spring, fld) not in bodies:
                raise ModelError(
                    f"no body named {getattr(spring, fld)!r} (the base {robot.base_link!r} or a moving link)",
                    field=fld,
                    **where,
                )
        if spring.link_a == spring.link_b:
            raise ModelError("both ends are on one body, so the spring does nothing", field="link_b", **where)
        for fld in ("point_a", "point_b"):
            point = getattr(spring, fld)
            if len(point) != 3 or not all(math.isfinite(float(v)) and abs(float(v)) <= MAX_LENGTH for v in point):
                raise ModelError(f"must be 3 finite coordinates within {MAX_LENGTH:g} m", field=fld, **where)
        if not (math.isfinite(spring.stiffness) and 0.0 <= spring.stiffness <= MAX_STIFFNESS):
            raise ModelError(
                f"stiffness {spring.stiffness:g} N/m is outside [0, {MAX_STIFFNESS:g}]", field="stiffness", **where
            )
        if not (math.isfinite(spring.free_length) and 0.0 <= spring.free_length <= MAX_LENGTH):
            raise ModelError(
                f"free length {spring.free_length:g} m must be in [0, {MAX_LENGTH:g}]", field="free_length", **where
            )
