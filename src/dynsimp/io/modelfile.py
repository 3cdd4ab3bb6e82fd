"""The dynsimp model file (YAML): a DH table or URDF-style placements plus inertial data.

Schema (every length in m, mass in kg, inertia in kg·m², angle in rad or as a string such as
``"90deg"``)::

    name: planar2r                  # required
    convention: standard            # required: standard | modified (DH) | urdf (origin + axis)
    gravity: [0, 0, -9.81]          # optional, world frame, m/s^2
    base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}   # optional: link-0 frame in the world frame
    base_link: base                 # optional name of link 0
    description: free text          # optional, kept only in the file
    joints:                         # root to tip
      - name: joint1
        type: revolute              # revolute | prismatic
        dh: {a: 0.5, alpha: 0, b: 0, theta: 0}    # standard: (a_k, alpha_k, b_k, theta_k)
                                                  # modified: (a_{k-1}, alpha_{k-1}, b_k, theta_k)
        # or, with convention urdf:
        # origin: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}
        # axis: [0, 0, 1]
        limits: {lower: -170deg, upper: 170deg, velocity: 3.0, effort: 50.0}   # optional
        armature: 0.0               # optional reflected rotor inertia
        link:
          name: link1
          mass: 2.0
          com: [-0.25, 0, 0]        # mass centre in the link frame
          inertia: {ixx: 0.001, iyy: 0.04, izz: 0.04, ixy: 0, ixz: 0, iyz: 0}  # about the mass centre
          envelope: {type: cylinder, radius: 0.04, length: 0.5,   # optional: where the link's mass
                     origin: {xyz: [-0.25, 0, 0], rpy: [0, 90deg, 0]}}   # may be (link frame)

    springs:                        # optional: linear springs between two bodies
      - name: balancer
        between: [base, link1]      # two bodies: the base (base_link) or moving links
        points: [[0, 0, 0.3], [-0.1, 0, 0]]   # one point per body, in that body's link frame (m)
        stiffness: 250              # N/m
        free_length: 0              # optional (m): tension stiffness * (length - free_length)

The link frame is the frame the joint's motion ends in after ``post`` (see :mod:`dynsimp.model`):
for standard DH the distal frame ``k+1`` of link ``k`` (the one whose x axis runs along the
common normal ``a_k`` and whose origin sits on the joint-``k+1`` axis); for modified DH the
proximal frame ``k`` on the joint-``k`` axis; for ``urdf`` the joint's child frame. The joint
variable adds to ``theta`` (revolute) or ``b`` (prismatic).

**Closed-loop arms**: a spanning tree plus ``loops:``, ``actuated:``, ``reference:``.

A model file describes a closed-loop arm when it has any of the keys ``loops``, ``actuated``,
``reference`` (then it needs all three). The joints are those of a serial model file
(:mod:`dynsimp.io.modelfile`) with one more optional key, ``parent``: the link the joint hangs
from (default: the previous joint's link, the base for the first joint), so the joints form a
tree, parents listed first::

    joints:
      - {name: motor1, type: revolute, origin: ..., link: {name: upper_arm, ...}}
      - {name: elbow, type: revolute, origin: ..., link: {name: forearm, ...}}
      - {name: motor2, parent: base, type: revolute, origin: ..., link: {name: crank, ...}}
      - {name: knee, type: revolute, origin: ..., link: {name: coupler, ...}}
    loops:
      - name: parallelogram
        type: revolute                # revolute: points coincide, axes stay parallel; point: points coincide
        link_a: coupler
        point_a: [0.5, 0, 0]          # in link_a's frame (m)
        link_b: forearm
        point_b: [-0.15, 0, 0]        # in link_b's frame (m)
        axis: [0, 0, 1]               # revolute only: the closing joint's axis in link_a's frame
    actuated: [motor1, motor2]        # the generalized coordinates, in this order
    reference: {motor1: 60deg, motor2: 150deg, elbow: -90deg, knee: -90deg}   # or a list in joint order

The reference is one assembled configuration (every tree joint) and picks the assembly branch.
A loop may close on the fixed base: ``link_b: base`` (or the ``base_link`` name), its point in
the base link's frame. ``springs:`` join tree links or a tree link and the base, as in a serial
file (points in the links' frames; for a tree read from a URDF a spring end on a link welded to a
moving body is carried onto that body, as a loop's is).
"""

from __future__ import annotations

import math
import re
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from ..model import (
    DEFAULT_GRAVITY,
    INERTIA_KEYS,
    DHRow,
    Inertial,
    Joint,
    Limits,
    Link,
    ModelError,
    Origin,
    Robot,
    Source,
    Spring,
    check_robot,
    check_unique_names,
)
from .strict import decode_xml, decode_yaml, load_yaml, read_bytes, strict_number

if TYPE_CHECKING:
    from ..loops import ClosedLoopRobot, Loop, Tree

_ANGLE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(deg|rad)\s*$")
_ANGLE_FIELDS = {"alpha", "theta", "rpy", "lower", "upper"}
#: the top-level keys of a serial model file (a closed-loop one adds LOOP_KEYS)
MODEL_KEYS = {
    "name", "convention", "gravity", "base", "base_link", "joints", "springs", "description", "source", "dynsimp",
}
#: the keys of one ``springs:`` entry
SPRING_KEYS = ("name", "between", "points", "stiffness", "free_length")


class _Reader:
    """Reads one model file, naming the file, joint/link and field in every error."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, message: str, *, link: str | None = None, joint: str | None = None, field: str | None = None):
        raise ModelError(message, file=self.file, link=link, joint=joint, field=field)

    def number(self, value: Any, field: str, *, angle: bool = False, **where) -> float:
        m = _ANGLE.match(value) if isinstance(value, str) else None
        try:
            if m and angle:
                result = strict_number(m.group(1)) * (math.pi / 180.0 if m.group(2) == "deg" else 1.0)
            else:
                result = strict_number(value)
        except ValueError as exc:
            what = "a number (angles may be written as '90deg')" if angle else "a number"
            self.fail(f"expected {what}: {exc}", field=field, **where)
        return result

    def vector(self, value: Any, field: str, *, angle: bool = False, **where) -> tuple[float, float, float]:
        if not isinstance(value, list | tuple) or len(value) != 3:
            self.fail(f"expected a list of 3 numbers, got {value!r}", field=field, **where)
        return tuple(self.number(v, f"{field}[{i}]", angle=angle, **where) for i, v in enumerate(value))

    def convention_and_joints(self, data: dict) -> tuple[str, list]:
        """The model's ``convention`` (given, never guessed) and its non-empty ``joints`` list."""
        convention = data.get("convention")
        if convention not in ("standard", "modified", "urdf"):
            self.fail(
                f"convention must be given as 'standard' or 'modified' (DH) or 'urdf' (origins); got {convention!r}",
                field="convention",
            )
        joints = data.get("joints")
        if not isinstance(joints, list) or not joints:
            self.fail("expected a non-empty list of joints", field="joints")
        return convention, joints

    def mapping(self, value: Any, field: str, allowed: set[str], **where) -> dict:
        if not isinstance(value, dict):
            self.fail(f"expected a mapping, got {value!r}", field=field, **where)
        unknown = set(value) - allowed
        if unknown:
            shown = sorted(str(key) for key in unknown)  # keys may be of mixed types (1:, foo:)
            self.fail(f"unknown key(s) {shown}; allowed: {sorted(allowed)}", field=field, **where)
        return value

    def origin(self, value: Any, field: str, **where) -> Origin:
        spec = self.mapping(value, field, {"xyz", "rpy"}, **where)
        return Origin(
            self.vector(spec.get("xyz", [0, 0, 0]), f"{field}.xyz", **where),
            self.vector(spec.get("rpy", [0, 0, 0]), f"{field}.rpy", angle=True, **where),
        )

    def inertial(self, spec: Any, link: str) -> Inertial:
        spec = self.mapping(spec, "link", {"name", "mass", "com", "inertia", "envelope"}, link=link)
        mass = self.number(spec.get("mass", 0.0), "mass", link=link)
        com = self.vector(spec.get("com", [0, 0, 0]), "com", link=link)
        raw = spec.get("inertia", {})
        if isinstance(raw, list | tuple):
            if len(raw) != 6:
                self.fail("expected 6 numbers [ixx, iyy, izz, ixy, ixz, iyz] or a mapping", link=link, field="inertia")
            raw = dict(zip(INERTIA_KEYS, raw, strict=True))
        raw = self.mapping(raw, "inertia", set(INERTIA_KEYS), link=link)
        inertia = tuple(self.number(raw.get(k, 0.0), f"inertia.{k}", link=link) for k in INERTIA_KEYS)
        return Inertial(mass, com, inertia)

    def envelope(self, spec: Any, link: str):
        from .geometry import envelope_from_spec

        if isinstance(spec, dict) and isinstance(spec.get("origin"), dict):  # angles may be '90deg'
            origin = self.origin(spec["origin"], "envelope.origin", link=link)
            spec = {**spec, "origin": {"xyz": list(origin.xyz), "rpy": list(origin.rpy)}}
        return envelope_from_spec(spec, file=self.file, link=link)

    def springs(self, value: Any, base_link: str, links: list[str]) -> tuple[Spring, ...]:
        """The ``springs:`` list (absent: none); errors name the spring and the field. A body is
        the base (``base_link``, or ``base`` when no link is called so) or a moving link."""
        if value is None:
            return ()
        if not isinstance(value, list):
            self.fail(f"expected a list of springs, got {value!r}", field="springs")
        out = []
        for index, spec in enumerate(value):
            if not isinstance(spec, dict):
                self.fail(f"spring {index + 1} must be a mapping, got {spec!r}", field=f"springs[{index + 1}]")
            name = str(spec.get("name", f"spring{index + 1}"))

            def fail(message: str, fld: str, name: str = name):
                raise ModelError(message, file=self.file, spring=name, field=fld)

            unknown = sorted(str(k) for k in set(spec) - set(SPRING_KEYS))
            if unknown:
                fail(f"unknown key(s) {unknown}; allowed: {list(SPRING_KEYS)}", "springs")
            for key in ("between", "points", "stiffness"):
                if key not in spec:
                    fail(f"'{key}' is missing", key)
            between, points = spec["between"], spec["points"]
            if not isinstance(between, list) or len(between) != 2:
                fail(f"expected the two bodies [link_a, link_b], got {between!r}", "between")
            bodies = []
            for body in map(str, between):
                if body == "base" and "base" not in links:
                    body = base_link
                if body != base_link and body not in links:
                    fail(f"no body named {body!r} (the base {base_link!r} or a moving link)", "between")
                bodies.append(body)
            if not isinstance(points, list) or len(points) != 2:
                fail(f"expected two points [[x, y, z], [x, y, z]], one per body, got {points!r}", "points")
            ends = []
            for k, point in enumerate(points):
                if not isinstance(point, list | tuple) or len(point) != 3:
                    fail(f"expected a list of 3 numbers, got {point!r}", f"points[{k}]")
                try:
                    ends.append(tuple(strict_number(v) for v in point))
                except ValueError as exc:
                    fail(f"expected a number: {exc}", f"points[{k}]")
            numbers = {}
            for key, default in (("stiffness", None), ("free_length", 0.0)):
                try:
                    numbers[key] = strict_number(spec.get(key, default))
                except ValueError as exc:
                    fail(f"expected a number: {exc}", key)
            stiffness, free = numbers["stiffness"], numbers["free_length"]
            out.append(Spring(name, bodies[0], ends[0], bodies[1], ends[1], stiffness, free))
        return tuple(out)

    def joint(self, spec: Any, index: int, convention: str) -> tuple[Joint, Link]:
        if not isinstance(spec, dict):
            self.fail(f"joint {index} must be a mapping, got {spec!r}", field=f"joints[{index}]")
        name = str(spec.get("name", f"joint{index}"))
        allowed = {"name", "type", "dh", "origin", "axis", "limits", "armature", "link"}
        self.mapping(spec, "joint", allowed, joint=name)
        jtype = spec.get("type")
        if jtype == "continuous":
            jtype = "revolute"
        if jtype not in ("revolute", "prismatic"):
            self.fail(f"unsupported joint type {jtype!r}; use revolute or prismatic", joint=name, field="type")
        dh = origin = None
        axis = (0.0, 0.0, 1.0)
        if convention in ("standard", "modified"):
            if "origin" in spec or "axis" in spec:
                self.fail(
                    f"'origin'/'axis' need convention urdf, the file says {convention}",
                    joint=name,
                    field="origin" if "origin" in spec else "axis",
                )
            if "dh" not in spec:
                self.fail(f"{convention} DH model: the joint needs a 'dh' row", joint=name, field="dh")
            row = self.mapping(spec["dh"], "dh", {"a", "alpha", "b", "theta", "d"}, joint=name)
            if "d" in row and "b" in row:
                self.fail("give the joint offset as 'b' (or its alias 'd'), not both", joint=name, field="dh.b")
            dh = DHRow(
                a=self.number(row.get("a", 0.0), "dh.a", joint=name),
                alpha=self.number(row.get("alpha", 0.0), "dh.alpha", angle=True, joint=name),
                b=self.number(row.get("b", row.get("d", 0.0)), "dh.b", joint=name),
                theta=self.number(row.get("theta", 0.0), "dh.theta", angle=True, joint=name),
            )
        else:
            if "dh" in spec:
                self.fail("a 'dh' row needs convention standard or modified", joint=name, field="dh")
            origin = self.origin(spec.get("origin", {}), "origin", joint=name)
            axis = self.vector(spec.get("axis", [0, 0, 1]), "axis", joint=name)
        limits = Limits()
        if "limits" in spec:
            lim = self.mapping(spec["limits"], "limits", {"lower", "upper", "velocity", "effort"}, joint=name)
            angular = jtype == "revolute"
            limits = Limits(
                **{
                    k: None
                    if lim.get(k) is None
                    else self.number(lim[k], f"limits.{k}", angle=angular and k in ("lower", "upper"), joint=name)
                    for k in ("lower", "upper", "velocity", "effort")
                }
            )
        armature = self.number(spec.get("armature", 0.0), "armature", joint=name)
        link_spec = spec.get("link", {})
        link_name = str(link_spec.get("name", f"link{index}")) if isinstance(link_spec, dict) else f"link{index}"
        link = Link(link_name, self.inertial(link_spec, link_name))
        if isinstance(link_spec, dict) and link_spec.get("envelope") is not None:
            link = Link(link_name, link.inertial, self.envelope(link_spec["envelope"], link_name))
        return Joint(name, jtype, origin=origin, axis=axis, dh=dh, limits=limits, armature=armature), link


def parse_model(text: str, *, file: str = "<string>") -> Robot:
    """Read a model file's text (schema in the module docstring).

    Example:
        >>> arm = parse_model('''
        ... name: slider
        ... convention: urdf
        ... joints:
        ...   - {name: j1, type: prismatic, axis: [1, 0, 0], link: {name: cart, mass: 2.0}}
        ... ''')
        >>> arm.dof, arm.joints[0].axis
        (1, (1.0, 0.0, 0.0))
    """
    reader = _Reader(file)
    data = load_yaml(text, file=file)  # strict: no aliases, bounded depth, unique keys
    if not isinstance(data, dict):
        reader.fail("a model file must be a YAML mapping with 'name', 'convention' and 'joints'")
    if {"loops", "actuated", "reference"} & data.keys():  # a closed-loop arm: parse_loop_model
        return parse_loop_model(data, file=file)
    reader.mapping(data, "model", MODEL_KEYS)
    convention, joints = reader.convention_and_joints(data)
    pairs = [reader.joint(spec, i + 1, convention) for i, spec in enumerate(joints)]
    check_unique_names([j.name for j, _ in pairs], [lk.name for _, lk in pairs], file=file)
    base_link = str(data.get("base_link", "base"))
    links = tuple(lk for _, lk in pairs)
    robot = Robot(
        name=str(data.get("name", Path(file).stem)),
        joints=tuple(j for j, _ in pairs),
        links=links,
        convention=convention,
        gravity=reader.vector(data.get("gravity", list(DEFAULT_GRAVITY)), "gravity"),
        base=reader.origin(data.get("base", {}), "base"),
        base_link=base_link,
        springs=reader.springs(data.get("springs"), base_link, [lk.name for lk in links]),
    )
    return check_robot(robot, file)


def load_model(path: str | Path) -> Robot:
    """Read a model file from disk."""
    return parse_model(decode_yaml(read_bytes(path), file=str(path)), file=str(path))


# ---------------------------------------------------------------------------------------------
# writing


def _num(x: float) -> float | int:
    return int(x) if float(x).is_integer() and abs(x) < 1e15 else float(x)


def _angle(x: float) -> float | str | int:
    """Write an angle as ``'90deg'`` when that string reads back as the very same float."""
    deg = round(math.degrees(x), 9)
    if deg != 0:
        text = f"{_num(deg)!r}deg"  # repr, not :g (6 digits), so the check below tests what is written
        if float(text[:-3]) * (math.pi / 180.0) == x:
            return text
    return _num(x)


def model_dict(robot: Robot) -> dict:
    """The model file content of a robot as plain data (round-trips exactly)."""
    joints = []
    for joint, link in zip(robot.joints, robot.links, strict=True):
        spec: dict[str, Any] = {"name": joint.name, "type": joint.type}
        if joint.dh is not None and robot.convention != "urdf":
            spec["dh"] = {
                "a": _num(joint.dh.a),
                "alpha": _angle(joint.dh.alpha),
                "b": _num(joint.dh.b),
                "theta": _angle(joint.dh.theta),
            }
        else:
            spec["origin"] = {"xyz": [_num(v) for v in joint.origin.xyz], "rpy": [_angle(v) for v in joint.origin.rpy]}
            spec["axis"] = [_num(v) for v in joint.axis]
        lim = {k: v for k, v in vars(joint.limits).items() if v is not None}
        if lim:
            angular = joint.is_revolute
            spec["limits"] = {k: _angle(v) if angular and k in ("lower", "upper") else _num(v) for k, v in lim.items()}
        if joint.armature:
            spec["armature"] = _num(joint.armature)
        inertial = link.inertial
        spec["link"] = {
            "name": link.name,
            "mass": _num(inertial.mass),
            "com": [_num(v) for v in inertial.com],
            "inertia": {k: _num(v) for k, v in zip(INERTIA_KEYS, inertial.inertia, strict=True)},
        }
        if link.envelope is not None:
            spec["link"]["envelope"] = _envelope_spec(link.envelope)
        joints.append(spec)
    data: dict[str, Any] = {"name": robot.name, "convention": robot.convention}
    data["gravity"] = [_num(v) for v in robot.gravity]
    if not robot.base.is_identity:
        data["base"] = {"xyz": [_num(v) for v in robot.base.xyz], "rpy": [_angle(v) for v in robot.base.rpy]}
    data["base_link"] = robot.base_link
    data["joints"] = joints
    if robot.springs:
        data["springs"] = springs_spec(robot.springs)
    return data


def springs_spec(springs) -> list[dict]:
    """The ``springs:`` entries of a model file (round-trip exactly).

    Example:
        >>> springs_spec([Spring("s", "base", (0, 0, 0.3), "link1", (0.1, 0, 0), 250.0)])
        [{'name': 's', 'between': ['base', 'link1'], 'points': [[0, 0, 0.3], [0.1, 0, 0]], 'stiffness': 250}]
    """
    out = []
    for sp in springs:
        spec: dict[str, Any] = {"name": sp.name, "between": [sp.link_a, sp.link_b]}
        spec["points"] = [[_num(v) for v in sp.point_a], [_num(v) for v in sp.point_b]]
        spec["stiffness"] = _num(sp.stiffness)
        if sp.free_length:
            spec["free_length"] = _num(sp.free_length)
        out.append(spec)
    return out


def _envelope_spec(envelope) -> dict:
    spec = envelope.to_spec()
    for key in ("size", "semi_axes"):
        if key in spec:
            spec[key] = [_num(v) for v in spec[key]]
    for key in ("radius", "length"):
        if key in spec:
            spec[key] = _num(spec[key])
    for holder in (spec, spec.get("box", {})):
        if "origin" in holder:
            o = holder["origin"]
            holder["origin"] = {"xyz": [_num(v) for v in o["xyz"]], "rpy": [_angle(v) for v in o["rpy"]]}
    if "box" in spec:
        spec["box"]["size"] = [_num(v) for v in spec["box"]["size"]]
    return spec


class _FlowLists(yaml.SafeDumper):
    """Short lists and small mappings on one line, as people write model files."""


def _represent_list(dumper: yaml.SafeDumper, value: list):
    flow = all(not isinstance(v, dict | list) for v in value)  # [x, y, z] inline; the joint list in blocks
    return dumper.represent_sequence("tag:yaml.org,2002:seq", value, flow_style=flow)


def _represent_dict(dumper: yaml.SafeDumper, value: dict):
    flow = all(not isinstance(v, dict | list) for v in value.values()) and len(value) <= 6
    return dumper.represent_mapping("tag:yaml.org,2002:map", value.items(), flow_style=flow)


_FlowLists.add_representer(list, _represent_list)
_FlowLists.add_representer(dict, _represent_dict)


def to_model_text(robot: Robot) -> str:
    """The model file text of a robot.

    Example:
        >>> from dynsimp import models
        >>> arm = models.planar2r()
        >>> parse_model(to_model_text(arm)) == arm
        True
    """
    header = "# dynsimp model file (schema: dynsimp.io.modelfile)\n"
    return header + yaml.dump(model_dict(robot), Dumper=_FlowLists, sort_keys=False, width=120)


def save_model(robot: Robot, path: str | Path) -> None:
    """Write a model file (atomically; a symbolic link at ``path`` is refused)."""
    from .outputs import write_output

    write_output(path, to_model_text(robot), force=True)


# ---------------------------------------------------------------------------------------------
# closed-loop arms: the serial schema plus parent, loops, actuated, reference

#: Top-level keys that make a model file a closed-loop one.
LOOP_KEYS = frozenset({"loops", "actuated", "reference"})


def parse_loop_model(data: dict, *, file: str = "<string>") -> ClosedLoopRobot:
    """A closed-loop arm from a model file's parsed YAML mapping (schema in the module docstring, closed-loop section).

    Example:
        >>> from dynsimp import models
        >>> arm = models.fivebar()
        >>> parse_loop_model(yaml.safe_load(to_loop_model_text(arm))) == arm
        True
    """
    from ..loops import ClosedLoopRobot, Tree  # imported on use: the serial reader needs no closed-loop model
    reader = _Reader(file)
    if isinstance(data, dict) and "urdf" in data:  # the tree comes from a URDF
        return _parse_urdf_loop_model(reader, data, file)
    reader.mapping(data, "model", MODEL_KEYS | LOOP_KEYS)
    for key in sorted(LOOP_KEYS - data.keys()):
        reader.fail(f"a closed-loop model needs 'loops', 'actuated' and 'reference'; '{key}' is missing", field=key)
    convention, specs = reader.convention_and_joints(data)
    base_link = str(data.get("base_link", "base"))
    joints, links, parents = [], [], []
    for i, spec in enumerate(specs):
        spec = dict(spec) if isinstance(spec, dict) else spec
        parent = spec.pop("parent", None) if isinstance(spec, dict) else None
        joint, link = reader.joint(spec, i + 1, convention)
        if parent is None:
            parents.append(len(links) - 1)
        elif str(parent) == base_link:
            parents.append(-1)
        else:
            names = [lk.name for lk in links]
            if str(parent) not in names:
                reader.fail(
                    f"no link {parent!r} before this joint (the base is {base_link!r}; parents come first)",
                    joint=joint.name,
                    field="parent",
                )
            parents.append(names.index(str(parent)))
        joints.append(joint)
        links.append(link)
    try:
        tree = Tree(
            name=str(data.get("name", Path(file).stem)),
            joints=tuple(joints),
            links=tuple(links),
            parents=tuple(parents),
            convention=convention,
            gravity=reader.vector(data.get("gravity", list(DEFAULT_GRAVITY)), "gravity"),
            base=reader.origin(data.get("base", {}), "base"),
            base_link=base_link,
            springs=reader.springs(data.get("springs"), base_link, [lk.name for lk in links]),
        ).check(file)
        loops = tuple(_loop(reader, spec, i) for i, spec in enumerate(_list(reader, data["loops"], "loops")))
        actuated = tuple(str(a) for a in _list(reader, data["actuated"], "actuated"))
        reference = _reference(reader, data["reference"], tree)
        return ClosedLoopRobot(tree.name, tree, loops, actuated, reference)
    except ModelError as exc:
        raise exc.located(file) from None


def _parse_urdf_loop_model(reader, data: dict, file: str) -> ClosedLoopRobot:
    """``urdf: arm.urdf`` (relative to the model file) gives the tree; the model file adds the
    loops, the actuated joints, the reference and optionally ``name`` and ``gravity``."""
    from ..loops import ClosedLoopRobot
    from .urdf_tree import load_urdf_tree

    allowed = {"name", "urdf", "gravity", "springs", "description", "source", "dynsimp"}
    for key in sorted(set(data) & {"joints", "convention", "base", "base_link"}):
        reader.fail(f"'{key}' comes from the URDF named by 'urdf'; remove it from the model file", field=key)
    reader.mapping(data, "model", allowed | LOOP_KEYS)
    for key in sorted(LOOP_KEYS - data.keys()):
        reader.fail(f"a closed-loop model needs 'loops', 'actuated' and 'reference'; '{key}' is missing", field=key)
    if not isinstance(data["urdf"], str) or not data["urdf"].strip():
        reader.fail(f"expected the path of a URDF file, got {data['urdf']!r}", field="urdf")
    where = Path(file).parent if file != "<string>" else Path.cwd()
    path = where / data["urdf"]
    if not path.is_file():
        reader.fail(f"no URDF file {str(path)!r} (the path is relative to the model file)", field="urdf")
    gravity = reader.vector(data.get("gravity", list(DEFAULT_GRAVITY)), "gravity")
    name = str(data["name"]) if "name" in data else None
    found = load_urdf_tree(path, gravity=gravity, name=name)  # errors name the URDF file

    urdf = Source("urdf", decode_xml(read_bytes(path), file=str(path)), str(path))  # its collision geometry
    try:
        tree = found.tree
        if data.get("springs") is not None:  # ends on any URDF link, carried onto the tree bodies
            springs = reader.springs(data["springs"], tree.base_link, [*found.welded])
            tree = replace(tree, springs=tuple(found.spring_in_tree(sp) for sp in springs)).check(file)
        loops = tuple(
            found.loop_in_tree(_loop(reader, spec, i)) for i, spec in enumerate(_list(reader, data["loops"], "loops"))
        )
        actuated = tuple(str(a) for a in _list(reader, data["actuated"], "actuated"))
        reference = _reference(reader, data["reference"], tree)
        return ClosedLoopRobot(tree.name, tree, loops, actuated, reference, urdf)
    except ModelError as exc:
        raise exc.located(file) from None


def _list(reader, value: Any, field: str) -> list:
    if not isinstance(value, list) or not value:
        reader.fail("expected a non-empty list", field=field)
    return value


def _loop(reader, spec: Any, index: int) -> Loop:
    from ..loops import Loop
    if not isinstance(spec, dict):
        reader.fail(f"loop {index + 1} must be a mapping, got {spec!r}", field=f"loops[{index + 1}]")
    name = str(spec.get("name", f"loop{index + 1}"))
    where = f"loop {name}"
    unknown = set(spec) - {"name", "type", "link_a", "point_a", "link_b", "point_b", "axis"}
    if unknown:
        reader.fail(f"{where}: unknown key(s) {sorted(unknown)}", field="loops")
    for key in ("type", "link_a", "link_b"):
        if key not in spec:
            reader.fail(f"{where}: '{key}' is missing", field=key)
    kind = spec["type"]
    if kind not in ("revolute", "point"):
        reader.fail(f"{where}: unknown type {kind!r}; use revolute or point", field="type")
    if kind == "point" and "axis" in spec:
        reader.fail(f"{where}: a point closure has no axis (use type revolute)", field="axis")
    if kind == "revolute" and "axis" not in spec:
        reader.fail(f"{where}: a revolute closure needs the axis (in link_a's frame)", field="axis")

    def vec(key: str):
        return reader.vector(spec.get(key, [0, 0, 0]), f"{where}: {key}")

    return Loop(
        name,
        kind,
        str(spec["link_a"]),
        vec("point_a"),
        str(spec["link_b"]),
        vec("point_b"),
        vec("axis") if kind == "revolute" else None,
    )


def _reference(reader, value: Any, tree: Tree) -> tuple[float, ...]:
    names = tree.joint_names
    if isinstance(value, dict):
        unknown = sorted(set(map(str, value)) - set(names))
        if unknown:
            reader.fail(f"no joint(s) {unknown} in the tree", field="reference")
        missing = [n for n in names if n not in value]
        if missing:
            reader.fail(f"every tree joint needs a value; missing {missing}", field="reference")
        items = [(n, value[n]) for n in names]
    elif isinstance(value, list):
        if len(value) != len(names):
            reader.fail(
                f"expected {len(names)} values (joints {', '.join(names)}), got {len(value)}", field="reference"
            )
        items = list(zip(names, value, strict=True))
    else:
        reader.fail("expected a mapping joint: value, or a list in joint order", field="reference")
    return tuple(
        reader.number(v, f"reference.{n}", angle=tree.joints[names.index(n)].is_revolute) for n, v in items
    )


# ---------------------------------------------------------------------------------------------
# writing


def loop_model_dict(robot: ClosedLoopRobot) -> dict:
    """The model file content of a closed-loop arm as plain data (round-trips exactly)."""
    tree = robot.tree
    serial = Robot(
        tree.name, tree.joints, tree.links, tree.convention, tree.gravity, tree.base, tree.base_link, tree.springs
    )
    data = model_dict(serial)
    springs = data.pop("springs", None)  # after the loops, as a reader expects them
    for k, (spec, parent) in enumerate(zip(data["joints"], tree.parents, strict=True)):
        if parent != k - 1:
            name = tree.base_link if parent < 0 else tree.links[parent].name
            data["joints"][k] = {"name": spec.pop("name"), "parent": name, **spec}
    data["loops"] = []
    for loop in robot.loops:
        spec = {"name": loop.name, "type": loop.type, "link_a": loop.link_a}
        spec["point_a"] = [_num(v) for v in loop.point_a]
        spec["link_b"] = loop.link_b
        spec["point_b"] = [_num(v) for v in loop.point_b]
        if loop.axis is not None:
            spec["axis"] = [_num(v) for v in loop.axis]
        data["loops"].append(spec)
    data["actuated"] = list(robot.actuated)
    data["reference"] = {
        j.name: _angle(v) if j.is_revolute else _num(v)
        for j, v in zip(tree.joints, robot.reference, strict=True)
    }
    if springs:
        data["springs"] = springs
    return data


def to_loop_model_text(robot: ClosedLoopRobot) -> str:
    """The model file text of a closed-loop arm."""
    header = "# dynsimp closed-loop model file (schema: dynsimp.io.modelfile)\n"
    return header + yaml.dump(loop_model_dict(robot), Dumper=_FlowLists, sort_keys=False, width=120)


def save_loop_model(robot: ClosedLoopRobot, path: str | Path) -> None:
    """Write a closed-loop model file."""
    from .outputs import write_output

    write_output(path, to_loop_model_text(robot), force=True)
