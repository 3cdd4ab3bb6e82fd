"""URDF input and output: read a serial chain out of a URDF file, write any :class:`Robot` as URDF.

Reading (:func:`load_urdf`, :func:`parse_urdf`)
    Only the top-level ``<link>`` and ``<joint>`` children of ``<robot>`` count (``<transmission>``
    blocks also contain ``<joint name=...>`` elements; they are ignored). The robot model is the
    chain of moving joints (``revolute``, ``continuous``, ``prismatic``) from the root link to a
    tip link, in root-to-tip order:

    * ``continuous`` becomes ``"revolute"`` without position limits (``lower = upper = None``);
      a missing ``<limit>`` attribute is ``None``; ``<dynamics>`` damping and friction are ignored,
      its non-standard ``armature="..."`` attribute (written by :func:`to_urdf`, which other tools
      ignore) is read.
    * ``links[k]`` is the child link of moving joint ``k``; its :class:`Inertial` is expressed in
      that link's frame (the joint frame after the motion). An ``<inertial><origin rpy>`` is
      rotated into the link frame (``I_link = R I R^T``, ``com = xyz``).
    * Fixed joints inside the chain weld their child to the moving link above them: the child's
      mass and inertia are added (parallel-axis theorem) to that link, which keeps its name and
      frame, and the fixed placement is folded into the next moving joint's ``origin``.
      Fixed joints between the root and the first moving joint are folded into joint 1's
      ``origin``; the links on that fixed base carry no dynamics and are dropped.
    * A tree needs ``tip=`` (a link name). The joints off the root-to-tip path, and all joints
      below the tip, are locked at ``q = 0`` and their subtrees' inertia is lumped into the chain
      link they hang from (a locked ``mimic`` joint is locked too, even if it follows a chain
      joint). Without ``tip`` the moving joints must form a single chain; branches of fixed
      joints only (sensors, tool frames) are merged.
    * Gravity is ``(0, 0, -9.81)`` in the root-link frame, ``base = Origin()`` and ``base_link``
      is the root link's name. The result passes :func:`dynsimp.model.check_robot`.

Writing (:func:`to_urdf`, :func:`save_urdf`)
    The chain is written as one link per moving joint below a massless root link named
    ``robot.base_link``. For ``convention="urdf"`` the joints' origins are written as they are; for
    DH robots each joint's origin is ``post_{k-1} · pre_k`` of :attr:`Robot.placements` and each
    link's inertial data is moved from the DH link frame into the joint frame (the DH frame
    itself, e.g. the distal frame ``n+1`` of standard DH, is not written). A non-identity
    ``robot.base`` is folded into the first joint's origin. Numbers are written with ``repr``, so
    ``parse_urdf(to_urdf(robot)) == robot`` for every URDF-convention robot with identity ``base``
    and default gravity. URDF has no gravity: a non-default gravity is lost (it is noted in an
    XML comment).

    URDF parsers (urdfdom, hence Pinocchio) require ``effort`` and ``velocity`` on every
    ``<limit>`` and a ``<limit>`` on every revolute and prismatic joint. Where the robot does not
    know them, ``0`` is written and the attribute is listed in ``dynsimp:unset`` (namespace
    ``urn:dynsimp``), which reads back as ``None``. A revolute joint without position limits is
    written as ``continuous``; a prismatic joint without them gets no ``lower``/``upper``, which
    other tools read as 0.

Example:
    >>> robot = parse_urdf('''
    ... <robot name="pendulum">
    ...   <link name="base"/>
    ...   <joint name="hinge" type="continuous">
    ...     <parent link="base"/> <child link="rod"/> <axis xyz="0 1 0"/>
    ...   </joint>
    ...   <link name="rod">
    ...     <inertial>
    ...       <origin xyz="0 0 -0.5"/> <mass value="2"/>
    ...       <inertia ixx="0.1" iyy="0.1" izz="0.001" ixy="0" ixz="0" iyz="0"/>
    ...     </inertial>
    ...   </link>
    ... </robot>''')
    >>> robot.joint_types, robot.links[0].inertial.com
    (('revolute',), (0.0, 0.0, -0.5))
    >>> parse_urdf(to_urdf(robot)) == robot
    True
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model import (
    DEFAULT_GRAVITY,
    INERTIA_KEYS,
    MAX_ANGLE,
    MAX_INERTIA,
    MAX_LENGTH,
    MAX_MASS,
    Inertial,
    Joint,
    Limits,
    Link,
    ModelError,
    ModelWarning,
    Origin,
    Robot,
    Source,
    check_inertial,
    check_robot,
    matrix_rpy,
    rpy_matrix,
)
from .strict import decode_xml, read_bytes, strict_number

__all__ = ["AXIS_TOLERANCE", "load_urdf", "parse_urdf", "save_urdf", "to_urdf"]

#: An axis whose length differs from 1 by at most this much is normalized; beyond it is an error.
#: Real files round axes (``0 0.7071 0.7071`` is 2e-5 too long), so this is generous.
AXIS_TOLERANCE = 1e-3

#: Namespace of the marker attribute ``dynsimp:unset`` on ``<limit>`` (see the module docstring).
DYNSIMP_NS = "urn:dynsimp"
_UNSET = f"{{{DYNSIMP_NS}}}unset"

_MOVING = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
_UNSUPPORTED = {"floating", "planar"}  # accepted off the chain only (locked at their zero pose)
_TYPES = {*_MOVING, *_UNSUPPORTED, "fixed"}


# ---------------------------------------------------------------------------------------------
# reading


@dataclass(frozen=True)
class _ULink:
    name: str
    inertial: Inertial | None  # in the link frame; None without <inertial>


@dataclass(frozen=True)
class _UJoint:
    name: str
    type: str  # the URDF type
    parent: str
    child: str
    origin: Origin
    axis: tuple[float, float, float]
    limits: Limits
    armature: float
    mimic: bool

    @property
    def moves(self) -> bool:
        return self.type != "fixed"


def load_urdf(path: str | Path, tip: str | None = None) -> Robot:
    """Read the serial chain of a URDF file (see the module docstring for the rules).

    ``tip`` names the last link of the chain when the URDF is a tree. Errors are
    :class:`~dynsimp.model.ModelError` naming the file, the link or joint and the field.

    Example:
        >>> import tempfile
        >>> text = ('<robot name="r"><link name="b"/><link name="c"/><joint name="j" type="prismatic">'
        ...         '<parent link="b"/><child link="c"/><axis xyz="0 0 1"/></joint></robot>')
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     _ = (Path(tmp) / "r.urdf").write_text(text)
        ...     load_urdf(Path(tmp) / "r.urdf").joints[0].type
        'prismatic'
    """
    # bytes, decoded as the file declares (byte-order mark or XML declaration)
    return _parse(decode_xml(read_bytes(path), file=str(path)), file=str(path), tip=tip)


def parse_urdf(text: str | bytes, *, file: str = "<string>", tip: str | None = None) -> Robot:
    """Read the serial chain of a URDF document given as text; ``file`` is used in error messages.

    Example:
        >>> parse_urdf('<robot name="r"><link name="b"/></robot>', file="r.urdf")
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: r.urdf: joints: no moving joint (revolute, continuous or prismatic) in the model
    """
    return _parse(text, file=file, tip=tip)


def _parse(text: str | bytes, *, file: str, tip: str | None) -> Robot:
    if isinstance(text, bytes):
        text = decode_xml(text, file=file)
    root, tree, problems = _read_document(text, file=file)
    hint = "; this looks like an unexpanded xacro file, run xacro first" if _has_xacro(root) else ""
    if not any(j.moves for js in tree.children.values() for j in js):
        raise ModelError(
            f"no moving joint (revolute, continuous or prismatic) in the model{hint}", file=file, field="joints"
        )
    path = tree.path_to(tip) if tip is not None else tree.single_chain()
    robot = _build(root.get("name") or (Path(file).stem if file != "<string>" else "") or "robot", tree, path)
    if problems:
        _judge(problems, robot, tree, path)
    source = Source("urdf", text, file, tip)
    return check_robot(robot.replace(source=source), file)


def _read_document(text: str, *, file: str) -> tuple[ET.Element, _Tree, dict[str, ModelError]]:
    """The root element, the kinematic tree of links and joints, and the links whose own
    inertial data is not physical (an error or a warning depending on their body, see _judge);
    shared by the chain reader and the tree reader (:mod:`dynsimp.io.urdf_tree`)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelError(f"not a valid XML document ({exc})", file=file) from None
    if root.tag != "robot":
        raise ModelError(f"not a URDF file: the root element is <{root.tag}>, not <robot>", file=file)

    problems: dict[str, ModelError] = {}  # links whose own data is not physical (see _judge)
    links = {name: _ULink(name, _read_inertial(elem.find("inertial"), file=file, link=name, problems=problems))
             for name, elem in _named(root, "link", file)}  # fmt: skip
    joints = [_read_joint(elem, name, links, file=file) for name, elem in _named(root, "joint", file)]

    hint = "; this looks like an unexpanded xacro file, run xacro first" if _has_xacro(root) else ""
    if not links:
        raise ModelError(f"no <link> in the model{hint}", file=file, field="links")
    return root, _Tree(links, joints, file), problems


def _named(root: ET.Element, tag: str, file: str) -> Iterator[tuple[str, ET.Element]]:
    """Each ``<tag>`` element (``link`` or ``joint``) with its name, in the file's order; an
    unnamed one, or a second of one name, is an error naming it."""
    seen: set[str] = set()
    for number, elem in enumerate(root.findall(tag), start=1):
        name = elem.get("name")
        if not name:
            raise ModelError(f"<{tag}> number {number} has no name", file=file, field="name")
        if name in seen:
            raise ModelError(f"two {tag}s have this name", file=file, field="name", **{tag: name})
        seen.add(name)
        yield name, elem


def _has_xacro(root: ET.Element) -> bool:
    return any("xacro" in elem.tag for elem in root.iter() if isinstance(elem.tag, str))


def _numbers(text: str, count: int, *, fld: str, where: dict) -> tuple[float, ...]:
    parts = text.split()
    if len(parts) != count:
        raise ModelError(f"expected {count} numbers, got {text!r}", field=fld, **where)
    try:  # strictly decimal: float() would read "1_0" as 10 and accept "nan" and "inf"
        values = tuple(strict_number(p) for p in parts)
    except ValueError as exc:
        raise ModelError(
            f"{text!r} is not {'a number' if count == 1 else f'{count} numbers'} ({exc})", field=fld, **where
        ) from None
    return values


def _number(elem: ET.Element, attr: str, *, fld: str, where: dict, default: float | None = None) -> float | None:
    text = elem.get(attr)
    if text is None:
        return default
    return _numbers(text, 1, fld=fld, where=where)[0]


def _origin(elem: ET.Element | None, *, prefix: str, where: dict) -> Origin:
    if elem is None:
        return Origin()
    xyz = _numbers(elem.get("xyz", "0 0 0"), 3, fld=f"{prefix}.xyz", where=where)
    rpy = _numbers(elem.get("rpy", "0 0 0"), 3, fld=f"{prefix}.rpy", where=where)
    # every placement of the file (off the chain too) is composed into the bodies: bound it
    for values, limit, unit, fld in ((xyz, MAX_LENGTH, "m", "xyz"), (rpy, MAX_ANGLE, "rad", "rpy")):
        if not all(abs(v) <= limit for v in values):
            raise ModelError(
                f"{max(map(abs, values)):g} is outside the physical range |{fld}| <= {limit:g} {unit}",
                field=f"{prefix}.{fld}",
                **where,
            )
    return Origin(xyz, rpy)  # type: ignore[arg-type]


def _read_inertial(
    elem: ET.Element | None, *, file: str, link: str, problems: dict[str, ModelError] | None = None
) -> Inertial | None:
    if elem is None:
        return None
    where = {"file": file, "link": link}
    origin = _origin(elem.find("origin"), prefix="inertial.origin", where=where)
    mass_elem = elem.find("mass")
    if mass_elem is None or mass_elem.get("value") is None:
        raise ModelError("<inertial> without <mass value=...>", field="inertial.mass", **where)
    mass = _number(mass_elem, "value", fld="inertial.mass", where=where)
    inertia_elem = elem.find("inertia")
    if inertia_elem is None:
        raise ModelError("<inertial> without <inertia .../>", field="inertia", **where)
    values = []
    for key in INERTIA_KEYS:
        if inertia_elem.get(key) is None:
            raise ModelError(f"<inertia> has no {key}", field=f"inertia.{key}", **where)
        values.append(_number(inertia_elem, key, fld=f"inertia.{key}", where=where))
    inertial = Inertial(mass, origin.xyz, tuple(values))  # type: ignore[arg-type]
    for fld, numbers, limit in (("inertial.mass", [mass], MAX_MASS), ("inertia", values, MAX_INERTIA)):
        if not all(abs(v) <= limit for v in numbers):
            raise ModelError(f"{max(map(abs, numbers)):g} is outside the physical range {limit:g}", field=fld, **where)
    # validate as written, so the message names this URDF link even if it is merged into another;
    # whether a non-physical link is an error depends on the body it ends up in (see _judge)
    try:
        check_inertial(inertial, link=link, file=file)
    except ModelError as exc:
        if problems is None:
            raise
        problems[link] = exc
    if any(origin.rpy):  # the <origin rpy> rotates the principal axes away from the link axes
        r = rpy_matrix(origin.rpy)
        inertial = Inertial.from_tensor(mass, origin.xyz, r @ inertial.tensor @ r.T)
    return inertial


def _read_joint(elem: ET.Element, name: str, links: dict[str, _ULink], *, file: str) -> _UJoint:
    where = {"file": file, "joint": name}
    kind = elem.get("type")
    if kind is None:
        raise ModelError("joint without a type", field="type", **where)
    if kind not in _TYPES:
        raise ModelError(
            f"unknown joint type {kind!r} (expected one of {', '.join(sorted(_TYPES))})", field="type", **where
        )
    ends = {}
    for end in ("parent", "child"):
        e = elem.find(end)
        target = None if e is None else e.get("link")
        if not target:
            raise ModelError(f"joint without <{end} link=...>", field=end, **where)
        if target not in links:
            raise ModelError(f"unknown {end} link {target!r}", field=end, **where)
        ends[end] = target
    origin = _origin(elem.find("origin"), prefix="origin", where=where)

    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)  # the URDF default
    axis_elem = elem.find("axis")
    if axis_elem is not None and kind not in ("fixed", "floating"):  # the only types that have no axis
        axis = _numbers(axis_elem.get("xyz", "1 0 0"), 3, fld="axis", where=where)  # type: ignore[assignment]
        norm = math.sqrt(sum(v * v for v in axis))
        if abs(norm - 1.0) > AXIS_TOLERANCE:
            raise ModelError(
                f"axis {axis_elem.get('xyz')!r} has length {norm:.9g}, not 1 (within {AXIS_TOLERANCE:g})",
                field="axis",
                **where,
            )
        if abs(norm - 1.0) > 1e-12:  # leave axes that are unit up to rounding bit-for-bit as written
            axis = tuple(v / norm for v in axis)  # type: ignore[assignment]

    limits = Limits()
    limit_elem = elem.find("limit")
    if limit_elem is not None:
        unset = set(limit_elem.get(_UNSET, "").split())
        values = {
            attr: None if attr in unset else _number(limit_elem, attr, fld=f"limit.{attr}", where=where)
            for attr in ("lower", "upper", "velocity", "effort")
        }
        if kind == "continuous":  # urdfdom ignores position limits of continuous joints; so do we
            values["lower"] = values["upper"] = None
        limits = Limits(**values)

    armature = 0.0
    dynamics = elem.find("dynamics")
    if dynamics is not None:
        armature = _number(dynamics, "armature", fld="dynamics.armature", where=where, default=0.0)
    return _UJoint(
        name, kind, ends["parent"], ends["child"], origin, axis, limits, armature, elem.find("mimic") is not None
    )


class _Tree:
    """The kinematic tree of a URDF: checks that it is one tree and finds the chain in it."""

    def __init__(self, links: dict[str, _ULink], joints: list[_UJoint], file: str) -> None:
        self.links, self.file = links, file
        self.children: dict[str, list[_UJoint]] = {name: [] for name in links}
        self.parent: dict[str, _UJoint] = {}
        for j in joints:
            if j.child in self.parent:
                raise ModelError(
                    f"link {j.child!r} is already the child of joint {self.parent[j.child].name!r}",
                    file=file,
                    joint=j.name,
                    field="child",
                )
            self.parent[j.child] = j
            self.children[j.parent].append(j)
        roots = [name for name in links if name not in self.parent]
        reached = set(self._below(roots[0])) if roots else set()
        loop = [name for name in links if name not in reached and name not in roots]
        if loop:
            raise ModelError(
                f"the joints form a cycle through links {', '.join(loop)}",
                file=file,
                link=loop[0],
                joint=self.parent[loop[0]].name,
                field="child",
            )
        if len(roots) > 1:
            raise ModelError(
                f"several root links ({', '.join(roots)}): all links but one must be the child of a joint",
                file=file,
                link=roots[1],
                field="parent",
            )
        self.root = roots[0]
        # whether a moving joint lies below each link (children before parents: reversed preorder)
        self.moving_below: dict[str, bool] = {}
        for name in reversed(list(self._below(self.root))):
            self.moving_below[name] = any(j.moves or self.moving_below[j.child] for j in self.children[name])

    def _below(self, top: str) -> Iterator[str]:
        """``top`` and every link below it, parents before children (preorder)."""
        stack = [top]
        while stack:
            name = stack.pop()
            yield name
            stack.extend(j.child for j in reversed(self.children[name]))

    def tips(self) -> list[str]:
        """Leaf links with a moving joint between them and the root: the sensible ``tip`` values."""
        found = []
        for name in self._below(self.root):
            if self.children[name]:
                continue
            joint = self.parent.get(name)
            while joint is not None and not joint.moves:
                joint = self.parent.get(joint.parent)
            if joint is not None:
                found.append(name)
        return found

    def single_chain(self) -> list[_UJoint]:
        """The joints from the root down the only branch that holds moving joints."""
        path, name = [], self.root
        while True:
            onward = [j for j in self.children[name] if j.moves or self.moving_below[j.child]]
            if len(onward) > 1:
                raise ModelError(
                    f"the robot is a tree that branches here into {', '.join(j.name for j in onward)}; "
                    f"choose the chain with tip= one of: {', '.join(self.tips())}",
                    file=self.file,
                    link=name,
                    field="tip",
                )
            if not onward:
                return path
            path.append(onward[0])
            name = onward[0].child

    def path_to(self, tip: str) -> list[_UJoint]:
        """The joints from the root to link ``tip``."""
        if tip not in self.links:
            hint = f" ({tip!r} is a joint; its child link is {j.child!r})" if (j := self._joint(tip)) else ""
            raise ModelError(
                f"unknown tip link{hint}; possible tips: {', '.join(self.tips())}",
                file=self.file,
                link=tip,
                field="tip",
            )
        path, name = [], tip
        while name in self.parent:
            path.append(self.parent[name])
            name = self.parent[name].parent
        if not any(j.moves for j in path):
            raise ModelError(
                f"no moving joint between the root link {self.root!r} and the tip",
                file=self.file,
                link=tip,
                field="tip",
            )
        return path[::-1]

    def _joint(self, name: str) -> _UJoint | None:
        return next((j for js in self.children.values() for j in js if j.name == name), None)


def _judge(problems: dict[str, ModelError], robot: Robot, tree: _Tree, path: list[_UJoint]) -> None:
    """Links whose own inertial data is not physical: an error if the chain body they are welded
    into is not physical either (the link's own message, which says what is wrong where); a
    warning if that body is physical or if no chain body uses them (they sit on the fixed base)."""
    bodies = _body_links(tree, path)
    for k, names in enumerate(bodies):
        bad = [name for name in names if name in problems]
        if not bad:
            continue
        if k == 0:
            for name in bad:
                warnings.warn(f"{problems[name]} (ignored: on the fixed base, no chain body uses it)", ModelWarning, 3)
            continue
        body = robot.links[k - 1]
        try:
            check_inertial(body.inertial, link=body.name, file=tree.file)
        except ModelError:
            raise problems[bad[0]] from None
        for name in bad:
            if name != body.name:
                warnings.warn(f"{problems[name]} (welded into {body.name}, which is physical)", ModelWarning, 3)


def _body_links(tree: _Tree, path: list[_UJoint]) -> list[list[str]]:
    """The URDF links welded into each chain body (body 0 is the fixed base), the moving link
    first: the same walk as :func:`_build`."""
    return [[name for name, _, _ in body] for body in _body_parts(tree, path)]


def _build(name: str, tree: _Tree, path: list[_UJoint]) -> Robot:
    """Robot from the chain ``path``: weld fixed and locked joints, lump off-chain subtrees."""
    chain = {j.name: k for k, j in enumerate((j for j in path if j.moves), start=1)}
    joints: list[Joint] = []
    parts: list[list[Inertial]] = [[] for _ in range(len(chain) + 1)]  # body 0 is the fixed base
    # depth-first walk; each entry: link, its body, its pose in the body frame (None = identity)
    stack: list[tuple[str, int, np.ndarray | None]] = [(tree.root, 0, None)]
    while stack:
        link, body, pose = stack.pop()
        inertial = tree.links[link].inertial
        if inertial is not None:
            parts[body].append(inertial if pose is None else _transform(inertial, pose))
        for j in reversed(tree.children[link]):
            if j.name in chain:
                joints.append(_chain_joint(j, pose, tree.file))
                stack.append((j.child, chain[j.name], None))
            else:  # fixed, or locked at q = 0 (which is the identity motion for every joint type)
                stack.append((j.child, body, _compose(pose, j.origin)))
    # the walk is depth-first from the root, but siblings off the chain may come first: sort
    joints.sort(key=lambda jt: chain[jt.name])
    links = tuple(Link(j.child, _combine(parts[chain[j.name]])) for j in path if j.name in chain)
    return Robot(
        name=name,
        joints=tuple(joints),
        links=links,
        convention="urdf",
        gravity=DEFAULT_GRAVITY,
        base=Origin(),
        base_link=tree.root,
    )


def _chain_joint(j: _UJoint, pose: np.ndarray | None, file: str) -> Joint:
    where = {"file": file, "joint": j.name}
    if j.type in _UNSUPPORTED:
        raise ModelError(f"{j.type} joints are not supported on the chain", field="type", **where)
    if j.mimic:
        raise ModelError(
            "mimic joints are not supported on the chain (choose a tip above it to lock it)", field="mimic", **where
        )
    # fixed joints between the previous moving link and this joint fold into its origin
    origin = j.origin if pose is None else Origin.from_matrix(pose @ j.origin.matrix)
    return Joint(j.name, _MOVING[j.type], origin=origin, axis=j.axis, limits=j.limits, armature=j.armature)


def _compose(pose: np.ndarray | None, origin: Origin) -> np.ndarray | None:
    if origin.is_identity:  # keep "identity" symbolic, so numbers pass through without rounding
        return pose
    return origin.matrix if pose is None else pose @ origin.matrix


def _transform(inertial: Inertial, pose: np.ndarray) -> Inertial:
    """Inertial data given in a frame at ``pose`` (4x4), re-expressed in the reference frame."""
    r, p = pose[:3, :3], pose[:3, 3]
    com = r @ np.asarray(inertial.com, dtype=float) + p
    return Inertial.from_tensor(inertial.mass, com, r @ inertial.tensor @ r.T)


def _combine(parts: list[Inertial]) -> Inertial:
    """One rigid body from several, all in the same frame (parallel-axis theorem)."""
    if len(parts) == 1:  # the common case; return it untouched so that numbers round-trip exactly
        return parts[0]
    massive = [p for p in parts if not p.is_massless]
    if len(massive) <= 1:
        return massive[0] if massive else (parts[0] if parts else Inertial())
    mass = sum(p.mass for p in massive)
    com = sum(p.mass * np.asarray(p.com, dtype=float) for p in massive) / mass
    tensor = np.zeros((3, 3))
    for p in massive:
        d = np.asarray(p.com, dtype=float) - com
        tensor += p.tensor + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return Inertial.from_tensor(mass, com, tensor)


# ---------------------------------------------------------------------------------------------
# writing


def refuse_springs(robot) -> None:
    """Refuse a robot with springs, which URDF cannot describe (it has no element for a force
    between two bodies, and writing the design without them would hand on a different arm).

    Example:
        >>> from dynsimp import models
        >>> from dynsimp.model import Spring
        >>> arm = models.planar2r()
        >>> refuse_springs(arm)  # none: fine
        >>> sprung = arm.replace(springs=(Spring("s", "base", (0, 0, 0.3), arm.links[0].name, (0, 0, 0), 50.0),))
        >>> refuse_springs(sprung)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: spring s: springs: URDF cannot describe springs; ...
    """
    springs = getattr(robot, "springs", ())
    if springs:
        raise ModelError(
            "URDF cannot describe springs; write the design as a model file (.yaml) or as MJCF (.mjcf, or .xml "
            "for an arm read from MJCF: each spring a <tendon><spatial>)",
            spring=springs[0].name,
            field="springs",
        )


def to_urdf(robot: Robot, extra_bodies: tuple[tuple[int, str, Inertial], ...] = ()) -> str:
    """The robot as a URDF document (see the module docstring for what is and is not kept).

    A robot read from a URDF (``robot.source``) with unchanged kinematics is written back into
    that document: every link and joint is kept, and only the inertial data of the bodies whose
    data changed is replaced (the whole body's data goes to its moving link, the links welded to
    it lose theirs). ``extra_bodies`` are ``(k, name, inertial)``: a rigid body, e.g. a
    counterweight, fixed to link ``k`` (1-based) with its data in that link's frame; each becomes
    a link and a fixed joint of that name. ``(k, name, inertial, pose, box)``: the body's frame
    sits at ``pose`` (4x4, in link ``k``'s frame), its data are in that frame, and it is drawn as
    a box of sides ``box`` centred there (a ``<visual>``: what a counterweight is made of).

    Example:
        >>> from dynsimp.model import DHRow
        >>> arm = Robot("arm", (Joint("j1", "revolute", dh=DHRow(a=0.5)),), (Link("l1", Inertial(1.0)),),
        ...             convention="standard")
        >>> twin = parse_urdf(to_urdf(arm))
        >>> twin.convention, twin.links[0].inertial.com   # the mass centre, now in the joint frame
        ('urdf', (0.5, 0.0, 0.0))
    """
    refuse_springs(robot)
    _check_names(robot)
    written = _into_source(robot)
    root = written if written is not None else _fresh_document(robot)
    posts = [post for _, _, post in _placements(robot)] if written is None else [None] * robot.dof
    for k, name, inertial, *shape in extra_bodies:
        pose, box = shape if shape else (None, None)
        if pose is None:
            if posts[k - 1] is not None:  # DH link frame -> the written link (joint) frame
                inertial = _transform(inertial, posts[k - 1])
            pose = np.eye(4)
        elif posts[k - 1] is not None:
            pose = posts[k - 1] @ pose
        joint = ET.SubElement(root, "joint", name=f"{name}_joint", type="fixed")
        ET.SubElement(joint, "parent", link=robot.links[k - 1].name)
        ET.SubElement(joint, "child", link=name)
        ET.SubElement(joint, "origin", xyz=_fmt(pose[:3, 3]), rpy=_fmt(matrix_rpy(pose[:3, :3])))
        body = ET.SubElement(root, "link", name=name)
        _write_inertial(body, inertial)
        if box is not None:
            visual = ET.SubElement(body, "visual")
            ET.SubElement(visual, "origin", xyz="0.0 0.0 0.0", rpy="0.0 0.0 0.0")
            ET.SubElement(ET.SubElement(visual, "geometry"), "box", size=_fmt(box))
    ET.indent(root, "  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _into_source(robot: Robot) -> ET.Element | None:
    """The robot's own URDF document with the changed inertial data, or ``None`` when the robot
    has no URDF source or its kinematics differ from it."""
    src = robot.source
    if src is None or src.format != "urdf":
        return None
    with warnings.catch_warnings():  # said when the file was read
        warnings.simplefilter("ignore", ModelWarning)
        original = _parse(src.text, file=src.file, tip=src.tip)
    if original.joints != robot.joints or original.link_names != robot.link_names or robot.base != original.base:
        return None
    root = ET.fromstring(src.text, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True)))
    elements = {elem.get("name"): elem for elem in root.findall("link")}
    links, joints = {}, []
    for elem in root.findall("link"):
        name = elem.get("name")
        links[name] = _ULink(name, _read_inertial(elem.find("inertial"), file=src.file, link=name, problems={}))
    for elem in root.findall("joint"):
        joints.append(_read_joint(elem, elem.get("name"), links, file=src.file))
    tree = _Tree(links, joints, src.file)
    path = tree.path_to(src.tip) if src.tip is not None else tree.single_chain()
    for k, (before, after) in enumerate(zip(original.links, robot.links, strict=True), start=1):
        if before.inertial == after.inertial:
            continue
        (moving, _, _), *welded = _body_parts(tree, path)[k]
        # links behind a locked moving joint are bodies of their own in the file: they keep their
        # data, and the moving link takes the design's body less theirs
        kept = [(name, pose) for name, pose, locked in welded if locked and links[name].inertial is not None]
        for name, _, locked in welded:
            old = elements[name].find("inertial")
            if old is not None and not locked:
                elements[name].remove(old)
                elements[name].append(ET.Comment(f" inertial data moved into {moving} by dynsimp "))
        inertial = after.inertial
        if kept:
            parts = [links[name].inertial if pose is None else _transform(links[name].inertial, pose)
                     for name, pose in kept]  # fmt: skip
            inertial = _remainder(inertial, parts, link=moving, kept=[name for name, _ in kept], file=src.file)
        target = elements[moving]
        old = target.find("inertial")
        index = list(target).index(old) if old is not None else 0
        if old is not None:
            target.remove(old)
        node = ET.Element("inertial")
        _write_inertial(node, inertial)
        target.insert(index, node.find("inertial"))
    return root


def _body_parts(tree: _Tree, path: list[_UJoint]) -> list[list[tuple[str, np.ndarray | None, bool]]]:
    """Per chain body (body 0 is the fixed base), the URDF links welded into it, the moving link
    first: ``(name, pose in the body frame or None for identity, behind a locked moving joint)``."""
    chain = {j.name: k for k, j in enumerate((j for j in path if j.moves), start=1)}
    bodies: list[list[tuple[str, np.ndarray | None, bool]]] = [[] for _ in range(len(chain) + 1)]
    stack: list[tuple[str, int, np.ndarray | None, bool]] = [(tree.root, 0, None, False)]
    while stack:
        link, body, pose, locked = stack.pop()
        bodies[body].append((link, pose, locked))
        for j in reversed(tree.children[link]):
            if j.name in chain:
                stack.append((j.child, chain[j.name], None, False))
            else:
                stack.append((j.child, body, _compose(pose, j.origin), locked or j.moves))
    return bodies


def _remainder(total: Inertial, parts: list[Inertial], *, link: str, kept: list[str], file: str) -> Inertial:
    """The rigid body that, with ``parts`` (same frame), makes ``total``: the inverse of
    :func:`_combine`; ``ModelError`` when no real body is left."""
    mass = total.mass - sum(p.mass for p in parts)

    def about_origin(p: Inertial) -> np.ndarray:
        c = np.asarray(p.com, dtype=float)
        return p.tensor + p.mass * (c @ c * np.eye(3) - np.outer(c, c))

    first = total.mass * np.asarray(total.com, dtype=float) - sum(p.mass * np.asarray(p.com, float) for p in parts)
    rest = about_origin(total) - sum(about_origin(p) for p in parts)
    mass = max(mass, 0.0)
    com = first / mass if mass > 0 else np.zeros(3)
    remainder = Inertial.from_tensor(mass, com, rest - mass * (com @ com * np.eye(3) - np.outer(com, com)))
    try:
        if mass <= 1e-12 * total.mass:
            raise ModelError("no mass left", link=link)
        check_inertial(remainder, link=link, file=file)
    except ModelError as exc:
        raise ModelError(
            f"the design cannot be written into the whole file: with the links behind locked joints "
            f"({', '.join(kept)}) kept as they are, what is left for this link is not physical ({exc.message})",
            file=file,
            link=link,
            field="inertial",
        ) from None
    return remainder


def _fresh_document(robot: Robot) -> ET.Element:
    root = ET.Element("robot", name=robot.name)
    if any(_unset(j.limits, _urdf_type(j)) for j in robot.joints):
        root.set("xmlns:dynsimp", DYNSIMP_NS)
    if tuple(robot.gravity) != DEFAULT_GRAVITY:
        root.append(
            # "--" may not appear inside an XML comment
            ET.Comment(
                f" gravity {tuple(robot.gravity)} in the frame of {robot.base_link} (not kept by URDF) ".replace(
                    "--", "- -"
                )
            )
        )
    ET.SubElement(root, "link", name=robot.base_link)
    parent = robot.base_link
    for joint, link, (origin, axis, post) in zip(robot.joints, robot.links, _placements(robot), strict=True):
        kind = _urdf_type(joint)
        elem = ET.SubElement(root, "joint", name=joint.name, type=kind)
        ET.SubElement(elem, "parent", link=parent)
        ET.SubElement(elem, "child", link=link.name)
        ET.SubElement(elem, "origin", xyz=_fmt(origin.xyz), rpy=_fmt(origin.rpy))
        ET.SubElement(elem, "axis", xyz=_fmt(axis))
        _write_limit(elem, joint.limits, kind)
        if joint.armature:
            # urdfdom rejects a <dynamics> without damping or friction; 0 is their default anyway
            ET.SubElement(elem, "dynamics", damping="0.0", friction="0.0", armature=_fmt([joint.armature]))
        link_elem = ET.SubElement(root, "link", name=link.name)
        inertial = link.inertial if post is None else _transform(link.inertial, post)
        if inertial != Inertial():  # a massless link with its com somewhere still round-trips
            _write_inertial(link_elem, inertial)
        parent = link.name
    return root


def save_urdf(robot: Robot, path: str | Path) -> None:
    """Write :func:`to_urdf` of the robot to ``path`` (UTF-8), replacing any file there.

    Example:
        >>> import tempfile
        >>> robot = parse_urdf('<robot name="r"><link name="b"/><link name="c"/><joint name="j" '
        ...                    'type="continuous"><parent link="b"/><child link="c"/></joint></robot>')
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     save_urdf(robot, Path(tmp) / "r.urdf")
        ...     load_urdf(Path(tmp) / "r.urdf") == robot
        True
    """
    from .outputs import write_output

    write_output(path, to_urdf(robot), force=True)  # atomic; a symbolic link there is refused


def _check_names(robot: Robot) -> None:
    seen = {robot.base_link}
    for link in robot.links:
        if link.name in seen:
            raise ModelError(
                "two links have this name (the base link is named too); URDF needs unique names",
                link=link.name,
                field="name",
            )
        seen.add(link.name)
    joint_names: set[str] = set()
    for joint in robot.joints:
        if joint.name in joint_names:
            raise ModelError("two joints have this name; URDF needs unique names", joint=joint.name, field="name")
        joint_names.add(joint.name)


def _placements(robot: Robot) -> Iterator[tuple[Origin, tuple[float, ...], np.ndarray | None]]:
    """Per joint: its URDF origin, axis, and the transform from joint frame to link frame (or None)."""
    if robot.convention == "urdf":
        for k, joint in enumerate(robot.joints):
            origin = joint.origin
            if origin is None:
                raise ModelError("URDF-style joint without an origin", joint=joint.name, field="origin")
            if k == 0 and not robot.base.is_identity:
                origin = Origin.from_matrix(robot.base.matrix @ origin.matrix)
            yield origin, tuple(joint.axis), None
        return
    before = robot.base.matrix  # what lies between the previous joint frame and this joint's pre
    for pre, axis, post in robot.placements:
        yield Origin.from_matrix(before @ pre), tuple(float(v) for v in axis), None if _is_eye(post) else post
        before = post


def _is_eye(t: np.ndarray) -> bool:
    return bool(np.array_equal(t, np.eye(4)))


def _urdf_type(joint: Joint) -> str:
    if joint.is_revolute and joint.limits.lower is None and joint.limits.upper is None:
        return "continuous"
    return joint.type


def _unset(limits: Limits, kind: str) -> list[str]:
    """The ``<limit>`` attributes that urdfdom requires but the robot does not know."""
    has_limit = kind != "continuous" or limits.velocity is not None or limits.effort is not None
    return [a for a in ("effort", "velocity") if has_limit and getattr(limits, a) is None]


def _write_limit(elem: ET.Element, limits: Limits, kind: str) -> None:
    unset = _unset(limits, kind)
    attrs = {}
    for attr in ("lower", "upper", "effort", "velocity"):
        value = getattr(limits, attr)
        if value is not None and not (kind == "continuous" and attr in ("lower", "upper")):
            attrs[attr] = _fmt([value])
        elif attr in unset:
            attrs[attr] = "0"
    if not attrs:
        return
    if unset:
        attrs["dynsimp:unset"] = " ".join(unset)
    ET.SubElement(elem, "limit", attrs)


def _write_inertial(elem: ET.Element, inertial: Inertial) -> None:
    node = ET.SubElement(elem, "inertial")
    ET.SubElement(node, "origin", xyz=_fmt(inertial.com), rpy="0.0 0.0 0.0")
    ET.SubElement(node, "mass", value=_fmt([inertial.mass]))
    ET.SubElement(node, "inertia", {key: _fmt([v]) for key, v in zip(INERTIA_KEYS, inertial.inertia, strict=True)})


def _fmt(values) -> str:
    # repr of a float is the shortest text that reads back as the same float
    return " ".join(repr(float(v)) for v in values)


def locked_parts(robot: Robot) -> list[Inertial | None] | None:
    """Per chain link, the bodies welded to it behind locked moving joints (a gripper's jaw when
    the chain ends at the gripper), combined, in the link's frame: what a design written back into
    the file keeps as it is (:func:`to_urdf`). ``None`` when the robot has no URDF source or no
    such parts; a link without any gets ``None``.

    The synthesis designs only the rest of each link (the parts enter its program as fixed, known
    bodies), so that every design found can be written.
    """
    src = robot.source
    if src is None or src.format != "urdf":
        return None
    root = ET.fromstring(src.text)
    links = {}
    for elem in root.findall("link"):
        name = elem.get("name")
        links[name] = _ULink(name, _read_inertial(elem.find("inertial"), file=src.file, link=name, problems={}))
    joints = [_read_joint(elem, elem.get("name"), links, file=src.file) for elem in root.findall("joint")]
    tree = _Tree(links, joints, src.file)
    path = tree.path_to(src.tip) if src.tip is not None else tree.single_chain()
    bodies = _body_parts(tree, path)
    found: list[Inertial | None] = []
    for k in range(1, robot.dof + 1):
        _, *welded = bodies[k]
        parts = [links[name].inertial if pose is None else _transform(links[name].inertial, pose)
                 for name, pose, locked in welded if locked and links[name].inertial is not None]  # fmt: skip
        found.append(_combine(parts) if parts else None)
    return found if any(p is not None for p in found) else None
