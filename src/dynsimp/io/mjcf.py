"""MJCF (MuJoCo's format) in and out, read through the ``mujoco`` package.

Read (:func:`load_mjcf`): MuJoCo compiles the file; from the compiled model come the bodies (a
body with one ``hinge`` or ``slide`` joint is a link; a body without joints is welded to its
parent, its mass merged), ``<inertial>`` data (or what MuJoCo infers from geoms), gravity
(``<option gravity>``), ``<equality><connect>`` as ``point`` loops (``site1``/``site2``, or
``body1``/``body2``/``anchor``: then the anchor is in ``body1`` and its partner on ``body2`` is
taken at the reference, not at ``qpos0``; a ``connect`` to the world body, or to a body fixed to
it, closes the loop on the fixed base, named ``world``), the joints of ``<actuator>`` elements as the actuated
coordinates in actuator order, and the first ``<keyframe>`` as the reference. A serial file
without loops gives a serial :class:`~dynsimp.model.Robot`. Elements that would change the
dynamics dynsimp computes are refused by name: free and ball joints, several joints in one body,
tendons, equality constraints other than ``connect``, actuators on anything but a joint, joint
damping, stiffness and friction loss, gravity compensation.

The link frame of a jointed body sits at its joint's anchor (``pos`` of the joint in the body),
so each joint is an ``origin`` + ``axis`` placement; inertial data and loop points are carried
into that frame.

Write (:func:`save_mjcf`): a design goes back into its source document, only the ``<inertial>``
of changed bodies replaced (``pos``, ``mass``, ``fullinertia`` in the body frame).

Example:
    >>> arm = parse_mjcf(FIVEBAR_EXAMPLE)
    >>> arm.actuated, [lp.type for lp in arm.loops]
    (('motor1', 'motor2'), ['point'])
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..model import Inertial, Joint, Limits, Link, ModelError, Origin, Robot, Source, check_robot
from .strict import decode_xml, read_bytes, strict_number

FIVEBAR_EXAMPLE = """
<mujoco model="fivebar_mjcf">
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="upper_arm" euler="90 0 0">
      <joint name="motor1" type="hinge" axis="0 0 1"/>
      <inertial pos="0.25 0 0" mass="2" diaginertia="0.0004 0.0418667 0.0418667"/>
      <body name="forearm" pos="0.5 0 0">
        <joint name="elbow" type="hinge" axis="0 0 1"/>
        <inertial pos="0.2 0 0" mass="1.6" diaginertia="0.00032 0.0854933 0.0854933"/>
        <site name="rear" pos="-0.2 0 0"/>
      </body>
    </body>
    <body name="crank" euler="90 0 0">
      <joint name="motor2" type="hinge" axis="0 0 1"/>
      <inertial pos="0.1 0 0" mass="0.8" diaginertia="0.00016 0.00274667 0.00274667"/>
      <body name="coupler" pos="0.2 0 0">
        <joint name="knee" type="hinge" axis="0 0 1"/>
        <inertial pos="0.25 0 0" mass="1" diaginertia="0.0002 0.0209333 0.0209333"/>
        <site name="tip" pos="0.5 0 0"/>
      </body>
    </body>
  </worldbody>
  <equality><connect name="parallelogram" site1="tip" site2="rear"/></equality>
  <actuator><motor joint="motor1"/><motor joint="motor2"/></actuator>
  <keyframe><key qpos="1.0471975511965976 -1.5707963267948966 2.6179938779914944 -1.5707963267948966"/></keyframe>
</mujoco>
"""


def _mujoco():
    try:
        import mujoco
    except ImportError:  # pragma: no cover - a runtime dependency
        raise ModelError("reading MJCF needs the 'mujoco' package (pip install mujoco)") from None
    return mujoco


def load_mjcf(path: str | Path):
    """Read an MJCF file (schema in the module docstring)."""
    path = Path(path)
    # bounded read, decoded as the file declares (byte-order mark or XML declaration), one-line errors
    text = decode_xml(read_bytes(path), file=str(path))
    return parse_mjcf(text, file=str(path), directory=path.parent)


def _matrix(mujoco, quat) -> np.ndarray:
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, np.asarray(quat, dtype=float))
    return out.reshape(3, 3)


def _homogeneous(rotation, translation) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rotation, translation
    return t


def parse_mjcf(text: str, *, file: str = "<string>", directory: Path | None = None):
    """An MJCF document's robot: a :class:`~dynsimp.loops.ClosedLoopRobot` when it has
    ``connect`` equalities, else a serial :class:`~dynsimp.model.Robot`."""
    mujoco = _mujoco()

    def fail(message: str, **where):
        raise ModelError(message, file=file, **where)

    try:
        model = _compile_in(mujoco, text, directory) if directory is not None else mujoco.MjModel.from_xml_string(text)
    except ValueError as exc:
        fail(f"MuJoCo cannot compile it: {'; '.join(line.strip() for line in str(exc).splitlines() if line.strip())}")
    name = lambda kind, i: mujoco.mj_id2name(model, kind, i) or f"{kind.name[6:].lower()}{i}"  # noqa: E731
    OBJ = mujoco.mjtObj
    for what, count in (("tendon", model.ntendon), ("flex", model.nflex)):
        if count:
            fail(f"<{what}> changes the dynamics and is not supported", field=what)
    if np.any(model.body_gravcomp):
        fail("gravcomp changes the dynamics and is not supported", field="gravcomp")
    joints: list[Joint] = []
    links: list[Link] = []
    parents: list[int] = []
    body_link: dict[int, int] = {}  # body id -> link index (jointed bodies), welded bodies map to their link
    link_frame: dict[int, np.ndarray] = {}  # body id -> link frame in the body frame (joint anchor)
    joint_of: dict[int, int] = {}  # mujoco joint id -> link index
    inertia_parts: dict[int, list] = {}
    for b in range(1, model.nbody):
        jnum = int(model.body_jntnum[b])
        parent = int(model.body_parentid[b])
        body = name(OBJ.mjOBJ_BODY, b)
        T_body = _homogeneous(_matrix(mujoco, model.body_quat[b]), model.body_pos[b])
        if jnum > 1:
            fail(f"body {body} has {jnum} joints; give each joint its own body", link=body, field="joint")
        if jnum == 0:  # welded to its parent: part of the parent's link (or of the fixed base)
            if parent not in body_link:
                continue  # fixed to the world: it never moves
            body_link[b] = body_link[parent]
            link_frame[b] = link_frame[parent] @ T_body  # body frame -> link frame
            inertia_parts[body_link[b]].append((b, link_frame[b]))
            continue
        j = int(model.body_jntadr[b])
        jtype = int(model.jnt_type[j])
        jname = name(OBJ.mjOBJ_JOINT, j)
        if jtype not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            kind = {0: "free", 1: "ball"}.get(jtype, str(jtype))
            fail(f"{kind} joints are not supported (hinge and slide are)", joint=jname, field="type")
        for fld, values in (("damping", model.dof_damping), ("frictionloss", model.dof_frictionloss)):
            if values[model.jnt_dofadr[j]] != 0:
                fail(f"{fld} changes the dynamics and is not supported", joint=jname, field=fld)
        if model.jnt_stiffness[j] != 0:
            fail("stiffness changes the dynamics and is not supported", joint=jname, field="stiffness")
        anchor = np.asarray(model.jnt_pos[j], dtype=float)
        link_frame[b] = _homogeneous(np.eye(3), -anchor)  # body frame -> link frame at the joint anchor
        at_anchor = T_body @ _homogeneous(np.eye(3), anchor)
        if parent in body_link:  # placed in the parent's link frame
            parent_index, place = body_link[parent], link_frame[parent] @ at_anchor
        else:  # on the world, or on bodies welded to it
            parent_index, place = -1, _world_pose(mujoco, model, parent) @ at_anchor
        limited = bool(model.jnt_limited[j])
        lower, upper = (float(v) for v in model.jnt_range[j]) if limited else (None, None)
        joints.append(
            Joint(
                jname,
                "revolute" if jtype == int(mujoco.mjtJoint.mjJNT_HINGE) else "prismatic",
                origin=Origin.from_matrix(place),
                axis=tuple(float(v) for v in np.asarray(model.jnt_axis[j]) / np.linalg.norm(model.jnt_axis[j])),
                limits=Limits(lower, upper),
                armature=float(model.dof_armature[model.jnt_dofadr[j]]),
            )
        )
        index = len(links)
        links.append(Link(body))
        parents.append(parent_index)
        body_link[b], joint_of[j] = index, index
        inertia_parts[index] = [(b, link_frame[b])]
    if not joints:
        fail("no hinge or slide joints", field="joint")
    links = [Link(lk.name, _merged_inertial(mujoco, model, inertia_parts[k])) for k, lk in enumerate(links)]
    gravity = tuple(float(v) for v in model.opt.gravity)
    source = Source("mjcf", text, file)
    from ..loops import ClosedLoopRobot, Loop, Tree

    tree = Tree(
        _model_name(model, file),
        tuple(joints),
        tuple(links),
        tuple(parents),
        gravity=gravity,
        base_link="world",  # MuJoCo's name of the fixed base (a body may well be called "base")
    ).check(file)
    loops_spec = []
    for e in range(model.neq):
        ename = name(OBJ.mjOBJ_EQUALITY, e)
        if int(model.eq_type[e]) != int(mujoco.mjtEq.mjEQ_CONNECT):
            fail("only <connect> equalities are supported (they become loop closures)", field=f"equality {ename}")
        points = []
        for obj, data in ((model.eq_obj1id[e], model.eq_data[e][0:3]), (model.eq_obj2id[e], model.eq_data[e][3:6])):
            if int(model.eq_objtype[e]) == int(OBJ.mjOBJ_SITE):
                body_id = int(model.site_bodyid[obj])
                local = np.asarray(model.site_pos[obj], dtype=float)  # site frame origin in its body
            else:
                body_id, local = int(obj), np.asarray(data, dtype=float)
            # a body fixed to the world is on the tree's fixed base, whose frame is the world's
            T = link_frame[body_id] if body_id in body_link else _world_pose(mujoco, model, body_id)
            points.append((body_id, T[:3, :3] @ local + T[:3, 3]))
        loops_spec.append((ename, points, int(model.eq_objtype[e]) == int(OBJ.mjOBJ_SITE)))
    actuated = []
    for a in range(model.nu):
        aname = name(OBJ.mjOBJ_ACTUATOR, a)
        if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            fail("an actuator must drive a joint", field=f"actuator {aname}")
        actuated.append(joints[joint_of[int(model.actuator_trnid[a][0])]].name)
    if not loops_spec:
        if any(p != k - 1 for k, p in enumerate(tree.parents)):
            fail("a branching tree without <connect> loops is not supported; dynsimp reads chains or closed loops")
        return check_robot(Robot(tree.name, tree.joints, tree.links, gravity=gravity, source=source), file)
    if model.nkey == 0:
        fail("a closed-loop model needs a <keyframe> with an assembled configuration (the reference)", field="keyframe")
    qpos = np.asarray(model.key_qpos[0], dtype=float)
    reference = np.zeros(len(joints))
    for j, k in joint_of.items():
        reference[k] = qpos[model.jnt_qposadr[j]]
    kin = tree.kinematics(reference[None, :])
    loops = []
    for ename, ((b1, p1), (b2, p2)), by_site in loops_spec:
        l1, l2 = body_link.get(b1, -1), body_link.get(b2, -1)
        if not by_site:  # body2's anchor: the same world point at the reference
            world = kin.point(l1, p1)[0]
            T2 = kin.pose(l2)[0]  # l2 = -1: the fixed base
            p2 = T2[:3, :3].T @ (world - T2[:3, 3])
        point_a, point_b = tuple(map(float, p1)), tuple(map(float, p2))
        ends = [tree.base_link if k < 0 else links[k].name for k in (l1, l2)]
        loops.append(Loop(ename, "point", ends[0], point_a, ends[1], point_b))
    try:
        values = tuple(float(v) for v in reference)
        return ClosedLoopRobot(tree.name, tree, tuple(loops), tuple(actuated), values, source)
    except ModelError as exc:
        raise exc.located(file) from None


def _compile_in(mujoco, text: str, directory: Path):
    """Compile with relative asset paths resolved against the file's directory."""
    import os

    here = os.getcwd()
    try:
        os.chdir(directory)
        return mujoco.MjModel.from_xml_string(text)
    finally:
        os.chdir(here)


def _model_name(model, file: str) -> str:
    names = bytes(model.names)
    first = names[: names.index(b"\0")].decode() if b"\0" in names else ""
    return first or Path(file).stem


def _world_pose(mujoco, model, body: int) -> np.ndarray:
    T = np.eye(4)
    chain = []
    while body != 0:
        chain.append(body)
        body = int(model.body_parentid[body])
    for b in reversed(chain):
        T = T @ _homogeneous(_matrix(mujoco, model.body_quat[b]), model.body_pos[b])
    return T


def _merged_inertial(mujoco, model, parts) -> Inertial:
    """Mass, mass centre and central inertia of bodies welded into one link, in its link frame."""
    mass, first, second = 0.0, np.zeros(3), np.zeros((3, 3))
    for b, T in parts:  # T: body frame -> link frame
        m = float(model.body_mass[b])
        if m == 0.0:
            continue
        R = T[:3, :3] @ _matrix(mujoco, model.body_iquat[b])
        c = T[:3, :3] @ model.body_ipos[b] + T[:3, 3]
        Ic = R @ np.diag(model.body_inertia[b]) @ R.T
        mass += m
        first += m * c
        second += Ic + m * (c @ c * np.eye(3) - np.outer(c, c))
    if mass == 0.0:
        return Inertial()
    com = first / mass
    central = second - mass * (com @ com * np.eye(3) - np.outer(com, com))
    return Inertial.from_tensor(mass, com, 0.5 * (central + central.T))


def _anchor_offset(anchor: ET.Element, file: str, joint: str) -> np.ndarray:
    """A joint's ``pos`` in its body, read strictly (finite decimal numbers only)."""
    text = anchor.get("pos") or "0 0 0"
    try:
        values = [strict_number(v) for v in text.split()]
    except ValueError as exc:
        raise ModelError(f"{text!r} is not 3 numbers ({exc})", file=file, joint=joint, field="pos") from None
    if len(values) != 3:
        raise ModelError(f"expected 3 numbers, got {text!r}", file=file, joint=joint, field="pos")
    return np.array(values)


def save_mjcf(robot, path: str | Path) -> None:
    """Write a design into the MJCF document it was read from, replacing only the ``<inertial>``
    of links whose data changed (welded bodies merged into a link keep theirs only if unchanged)."""
    source = getattr(robot, "source", None)
    if source is None or source.format != "mjcf":
        raise ValueError(f"{path}: only a robot read from MJCF can be written as MJCF")
    original = parse_mjcf(source.text, file=source.file)
    root = ET.fromstring(source.text)
    bodies = {b.get("name"): b for b in root.iter("body")}
    new_links = robot.tree.links if hasattr(robot, "tree") else robot.links
    old_links = original.tree.links if hasattr(original, "tree") else original.links
    old_joints = original.tree.joints if hasattr(original, "tree") else original.joints
    for link, old, joint in zip(new_links, old_links, old_joints, strict=True):
        if link.inertial == old.inertial:
            continue
        body = bodies.get(link.name)
        if body is None:
            raise ValueError(f"{path}: body {link.name} not found in the source document")
        anchor = next((j for j in body.findall("joint") if j.get("name") == joint.name), None)
        offset = _anchor_offset(anchor, source.file, joint.name) if anchor is not None else 0.0
        for old_inertial in body.findall("inertial"):
            body.remove(old_inertial)
        i = link.inertial
        t = i.tensor
        element = ET.Element(
            "inertial",
            pos=" ".join(repr(float(v)) for v in np.asarray(i.com) + offset),
            mass=repr(float(i.mass)),
            fullinertia=" ".join(repr(float(v)) for v in (t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2])),
        )
        body.insert(0, element)
    compiler = root.find("compiler")
    if compiler is not None and compiler.get("inertiafromgeom") == "true":
        compiler.set("inertiafromgeom", "auto")  # so that the written <inertial> counts
    Path(path).write_text(ET.tostring(root, encoding="unicode"))
