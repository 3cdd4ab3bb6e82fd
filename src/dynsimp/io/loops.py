"""Closed-loop arms in the model file: a spanning tree plus ``loops:``, ``actuated:``, ``reference:``.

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

Example:
    >>> from dynsimp import models
    >>> arm = models.fivebar()
    >>> parse_loop_model(yaml.safe_load(to_loop_model_text(arm))) == arm
    True
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from ..loops import ClosedLoopRobot, Loop, Tree
from ..model import DEFAULT_GRAVITY, ModelError, Robot
from . import modelfile

#: Top-level keys that make a model file a closed-loop one.
LOOP_KEYS = frozenset({"loops", "actuated", "reference"})


def parse_loop_model(data: dict, *, file: str = "<string>") -> ClosedLoopRobot:
    """A closed-loop arm from a model file's parsed YAML mapping (schema in the module docstring)."""
    reader = modelfile._Reader(file)
    if isinstance(data, dict) and "urdf" in data:  # the tree comes from a URDF
        return _parse_urdf_loop_model(reader, data, file)
    reader.mapping(data, "model", modelfile.MODEL_KEYS | LOOP_KEYS)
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
    from .urdf_tree import load_urdf_tree

    allowed = {"name", "urdf", "gravity", "description", "source", "dynsimp"}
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
    from ..model import Source
    from .strict import decode_xml, read_bytes

    urdf = Source("urdf", decode_xml(read_bytes(path), file=str(path)), str(path))  # its collision geometry
    try:
        tree = found.tree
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
    serial = Robot(tree.name, tree.joints, tree.links, tree.convention, tree.gravity, tree.base, tree.base_link)
    data = modelfile.model_dict(serial)
    for k, (spec, parent) in enumerate(zip(data["joints"], tree.parents, strict=True)):
        if parent != k - 1:
            name = tree.base_link if parent < 0 else tree.links[parent].name
            data["joints"][k] = {"name": spec.pop("name"), "parent": name, **spec}
    data["loops"] = []
    for loop in robot.loops:
        spec = {"name": loop.name, "type": loop.type, "link_a": loop.link_a}
        spec["point_a"] = [modelfile._num(v) for v in loop.point_a]
        spec["link_b"] = loop.link_b
        spec["point_b"] = [modelfile._num(v) for v in loop.point_b]
        if loop.axis is not None:
            spec["axis"] = [modelfile._num(v) for v in loop.axis]
        data["loops"].append(spec)
    data["actuated"] = list(robot.actuated)
    data["reference"] = {
        j.name: modelfile._angle(v) if j.is_revolute else modelfile._num(v)
        for j, v in zip(tree.joints, robot.reference, strict=True)
    }
    return data


def to_loop_model_text(robot: ClosedLoopRobot) -> str:
    """The model file text of a closed-loop arm."""
    header = "# dynsimp closed-loop model file (schema: dynsimp.io.loops)\n"
    return header + yaml.dump(loop_model_dict(robot), Dumper=modelfile._FlowLists, sort_keys=False, width=120)


def save_loop_model(robot: ClosedLoopRobot, path: str | Path) -> None:
    """Write a closed-loop model file."""
    from .outputs import write_output

    write_output(path, to_loop_model_text(robot), force=True)
