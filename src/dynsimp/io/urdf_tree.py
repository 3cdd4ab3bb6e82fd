"""A URDF read as a spanning tree (:class:`dynsimp.loops.Tree`), the tree of a closed-loop arm.

The serial reader (:mod:`dynsimp.io.urdf`) keeps one chain and lumps every off-chain branch
into the link it hangs from; a closed-loop arm needs every branch. This reader parses the file
with the serial reader's own machinery (strict decoding, strict numbers, bounds, the link/joint
tree and its checks) and keeps every moving joint:

* every ``revolute``, ``continuous`` or ``prismatic`` joint is a tree joint, in depth-first
  order from the root link (so parents come first), hanging from the body its parent link is
  welded into (``-1``: the fixed base, the root link);
* ``fixed`` joints weld their child into the body above them: its inertial data is added
  (parallel-axis theorem) and its placement folded into the next moving joints' origins, as the
  serial reader does; a welded link stays addressable (:attr:`UrdfTree.welded`) so that a loop
  may name it: its point and axis are carried into the body's frame;
* ``floating``/``planar`` and ``mimic`` joints are refused (express a coupling as a loop).

Gravity is not in a URDF; the model file that names the URDF gives it.

Example:
    >>> text = ('<robot name="vee"><link name="b"/>'
    ...         '<link name="u"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"'
    ...         ' ixy="0" ixz="0" iyz="0"/></inertial></link><link name="v"/><link name="w"/>'
    ...         '<joint name="j1" type="revolute"><parent link="b"/><child link="u"/><axis xyz="0 0 1"/></joint>'
    ...         '<joint name="j2" type="continuous"><parent link="b"/><child link="v"/></joint>'
    ...         '<joint name="fix" type="fixed"><parent link="u"/><child link="w"/>'
    ...         '<origin xyz="0.5 0 0"/></joint></robot>')
    >>> found = parse_urdf_tree(text, file="vee.urdf")
    >>> found.tree.joint_names, found.tree.parents, found.welded["w"][0]
    (('j1', 'j2'), (-1, -1), 'u')
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..loops import Loop, Tree
from ..model import DEFAULT_GRAVITY, Inertial, Link, ModelError, ModelWarning, Origin, Spring, check_inertial
from .strict import decode_xml, read_bytes
from .urdf import _UNSUPPORTED, _chain_joint, _combine, _compose, _read_document, _transform


@dataclass(frozen=True)
class UrdfTree:
    """The tree read from a URDF and, for every URDF link, the tree link it belongs to.

    ``welded[name] = (body, pose)``: URDF link ``name`` is rigidly part of tree link ``body``
    (the base link for the fixed base) at ``pose`` (4x4, in ``body``'s frame; ``None`` for the
    body's own link).
    """

    tree: Tree
    welded: dict[str, tuple[str, np.ndarray | None]]
    file: str

    def loop_in_tree(self, loop: Loop) -> Loop:
        """``loop`` with links welded into a body replaced by that body (points and axis carried
        into the body's frame); a link welded to the root link is on the fixed base, the root."""
        changes: dict = {}
        for end in ("a", "b"):
            name = getattr(loop, f"link_{end}")
            if name not in self.welded:
                continue  # an unknown link: the closure's check names it
            body, pose = self.welded[name]
            if body == name:
                continue
            changes[f"link_{end}"] = body
            if pose is None:  # welded without an offset
                continue
            point = pose[:3, :3] @ np.asarray(getattr(loop, f"point_{end}"), dtype=float) + pose[:3, 3]
            changes[f"point_{end}"] = tuple(float(v) for v in point)
            if end == "a" and loop.axis is not None:
                changes["axis"] = tuple(float(v) for v in pose[:3, :3] @ np.asarray(loop.axis, dtype=float))
        return replace(loop, **changes) if changes else loop


    def spring_in_tree(self, spring: Spring) -> Spring:
        """``spring`` with an end on a link welded into a body carried onto that body (its point
        into the body's frame); an end on a link welded to the root is on the fixed base."""
        changes: dict = {}
        for end in ("a", "b"):
            name = getattr(spring, f"link_{end}")
            if name not in self.welded:
                continue  # an unknown link: the spring check names it
            body, pose = self.welded[name]
            if body == name:
                continue
            changes[f"link_{end}"] = body
            if pose is not None:
                point = pose[:3, :3] @ np.asarray(getattr(spring, f"point_{end}"), dtype=float) + pose[:3, 3]
                changes[f"point_{end}"] = tuple(float(v) for v in point)
        return replace(spring, **changes) if changes else spring


def load_urdf_tree(path: str | Path, *, gravity=DEFAULT_GRAVITY, name: str | None = None) -> UrdfTree:
    """Read the whole tree of a URDF file (bytes decoded as the file declares)."""
    return parse_urdf_tree(decode_xml(read_bytes(path), file=str(path)), file=str(path), gravity=gravity, name=name)


def parse_urdf_tree(
    text: str | bytes, *, file: str = "<string>", gravity=DEFAULT_GRAVITY, name: str | None = None
) -> UrdfTree:
    """Read the whole tree of a URDF document (rules in the module docstring)."""
    if isinstance(text, bytes):
        text = decode_xml(text, file=file)
    root, utree, problems = _read_document(text, file=file)
    joints, parents, bodies = [], [], []  # bodies: the URDF link that moves with each tree joint
    parts: list[list[Inertial]] = []
    welded: dict[str, tuple[int, np.ndarray | None]] = {}
    # depth first (preorder, siblings in document order); an entry is a link, the body and pose of
    # its parent link, and the joint above it: a moving joint is added when its child is reached
    stack: list[tuple[str, int, np.ndarray | None, object]] = [(utree.root, -1, None, None)]
    while stack:
        link, body, pose, above = stack.pop()
        if above is not None and above.moves:
            joints.append(_chain_joint(above, pose, file))
            parents.append(body)
            bodies.append(link)
            parts.append([])
            body, pose = len(joints) - 1, None
        elif above is not None:
            pose = _compose(pose, above.origin)
        welded[link] = (body, pose)
        inertial = utree.links[link].inertial
        if inertial is not None and body >= 0:
            parts[body].append(inertial if pose is None else _transform(inertial, pose))
        for j in reversed(utree.children[link]):
            if j.type in _UNSUPPORTED:
                raise ModelError(
                    f"{j.type} joints are not supported in the tree of a closed-loop arm",
                    file=file,
                    joint=j.name,
                    field="type",
                )
            if j.mimic:
                raise ModelError(
                    "mimic joints are not supported in the tree of a closed-loop arm (express the coupling as a loop)",
                    file=file,
                    joint=j.name,
                    field="mimic",
                )
            stack.append((j.child, body, pose, j))
    if not joints:
        raise ModelError("no moving joint (revolute, continuous or prismatic) in the model", file=file, field="joints")
    links = tuple(Link(child, _combine(p)) for child, p in zip(bodies, parts, strict=True))
    for bad, error in problems.items():  # a non-physical URDF link is an error only if its body is not physical
        body = welded.get(bad, (-1, None))[0]
        if body < 0:
            warnings.warn(f"{error} (ignored: on the fixed base, no tree body uses it)", ModelWarning, 3)
            continue
        try:
            check_inertial(links[body].inertial, link=links[body].name, file=file)
        except ModelError:
            raise error from None
        if bad != links[body].name:
            warnings.warn(f"{error} (welded into {links[body].name}, which is physical)", ModelWarning, 3)
    tree = Tree(
        name=name or root.get("name") or (Path(file).stem if file != "<string>" else "robot"),
        joints=tuple(joints),
        links=links,
        parents=tuple(parents),
        convention="urdf",
        gravity=tuple(float(g) for g in gravity),
        base=Origin(),
        base_link=utree.root,
    )
    try:
        tree.check(file)
    except ModelError as exc:
        raise exc.located(file) from None
    names = {k: (utree.root if k < 0 else links[k].name) for k in range(-1, len(links))}
    return UrdfTree(tree, {link: (names[body], pose) for link, (body, pose) in welded.items()}, file)
