"""MJCF (MuJoCo's format) in and out, read through the ``mujoco`` package.

Read (:func:`load_mjcf`): MuJoCo compiles the file (every file it names checked first: regular,
at most 32 MiB); from the compiled model come the bodies (a body with one ``hinge`` or
``slide`` joint is a link; a body without joints is welded to its parent, its mass merged),
``<inertial>`` data (or what MuJoCo infers from geoms), gravity (``<option gravity>``, zero with
``<flag gravity="disable"/>``), active ``<equality><connect>`` as ``point`` loops
(``site1``/``site2``, or ``body1``/``body2``/``anchor``: then the anchor is in ``body1`` and its
partner on ``body2`` is where MuJoCo's compiler puts it, the same point at ``qpos0``; a
``connect`` to the world body, or to a body fixed to it, closes the loop on the fixed base,
named ``world``), the joints of ``<actuator>`` elements as the actuated coordinates in actuator order, and the first
``<keyframe>`` as the reference. A joint's ``ref`` (MuJoCo's ``qpos0``) turns its origin by
``-ref``, so that dynsimp's ``q`` is MuJoCo's ``qpos``. A serial file without loops gives a
serial :class:`~dynsimp.model.Robot`. Elements that would change the dynamics dynsimp computes
are refused by name: free and ball joints, several joints in one body, flex, equality
constraints other than ``connect``, actuators on anything but a joint, joint damping, stiffness
and friction loss, gravity compensation, fluid forces (``density``, ``viscosity``, ``wind``).
A ``<tendon><spatial>`` through exactly two sites is a spring (:class:`~dynsimp.model.Spring`):
``stiffness`` in N/m, ``springlength`` its free length (one value, or two equal ones; MuJoCo's
default is the tendon's length at ``qpos0``), an end on the world or a body fixed to it on the
fixed base. MuJoCo's passive force on it is ``-stiffness (length - springlength)``, the linear
spring dynsimp computes. Refused by name: fixed tendons, pulleys, wrapping around geoms, more
sites, tendon limits, friction, armature, a dead band, nonlinear and plastic springs; tendon
damping acts on velocities only and is left out with a warning; a tendon that exerts no force
(no stiffness, damping, limits, friction or armature) is ignored, whatever its path.
Unnamed objects are called ``~body3`` (kind and id, with more ``~`` until no real name clashes).

The link frame of a jointed body sits at its joint's anchor (``pos`` of the joint in the body),
so each joint is an ``origin`` + ``axis`` placement; inertial data and loop points are carried
into that frame.

Write anew (:func:`to_mjcf`, ``dynsimp.save(arm, "arm.mjcf")``): a serial arm not read from MJCF
as a fresh document, one body per link and its springs as spatial tendons.

Write (:func:`save_mjcf`): a design goes back into its source text by span edits: only the
``<inertial>`` of changed bodies is replaced (``pos``, ``mass``, ``fullinertia`` in the body
frame); a spring of the design that the document does not have is added as a ``<site>`` in each
of its two bodies and a ``<spatial>`` tendon, one that it has gets its ``stiffness`` and
``springlength`` set; the declaration, comments and everything else stay byte for byte; relative include and
asset paths are rewritten when the design is written to another folder.

Example:
    >>> arm = parse_mjcf(FIVEBAR_EXAMPLE)
    >>> arm.actuated, [lp.type for lp in arm.loops]
    (('motor1', 'motor2'), ['point'])
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import os
import re
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..model import (
    Inertial,
    Joint,
    Limits,
    Link,
    ModelError,
    ModelWarning,
    Origin,
    Robot,
    Source,
    Spring,
    check_inertial,
    check_robot,
)
from .strict import check_regular, decode_xml, read_bytes

log = logging.getLogger("dynsimp.mjcf")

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
    # bounded read of a regular file, decoded as it declares (byte-order mark or XML declaration);
    # the declaration is kept for the design written back
    text = decode_xml(read_bytes(path), file=str(path), keep_declaration=True)
    return parse_mjcf(text, file=str(path), directory=path.parent)


def _matrix(mujoco, quat) -> np.ndarray:
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, np.asarray(quat, dtype=float))
    return out.reshape(3, 3)


def _homogeneous(rotation, translation) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rotation, translation
    return t


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` about the unit vector ``axis`` (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def _names(mujoco, model, kind, count: int) -> list[str]:
    """The names of ``count`` objects of ``kind``; an unnamed one is called ``~body3`` (its kind
    and id), with more ``~`` until no real name of that kind is the same."""
    real = [mujoco.mj_id2name(model, kind, i) or "" for i in range(count)]
    taken = set(real)
    out = []
    for i, given in enumerate(real):
        if not given:
            given = f"~{kind.name[6:].lower()}{i}"
            while given in taken:
                given = "~" + given
            taken.add(given)
        out.append(given)
    return out


def parse_mjcf(text: str, *, file: str = "<string>", directory: Path | None = None):
    """An MJCF document's robot: a :class:`~dynsimp.loops.ClosedLoopRobot` when it has
    active ``connect`` equalities, else a serial :class:`~dynsimp.model.Robot`.

    With ``directory`` (the file's folder), every file the document names (includes, meshes,
    textures, nested includes) must be a regular file of at most 32 MiB before MuJoCo opens it.
    """
    mujoco = _mujoco()
    model = _compile(mujoco, text, file, directory)
    return _read_model(mujoco, model, text, file)[0]


def _read_model(mujoco, model, text: str, file: str):
    """The robot of a compiled model, and what the writer needs: per link the body ids merged
    into it (the jointed body first) and their frames in the link frame."""

    def fail(message: str, **where):
        raise ModelError(message, file=file, **where)

    OBJ = mujoco.mjtObj
    body_names = _names(mujoco, model, OBJ.mjOBJ_BODY, model.nbody)
    joint_names = _names(mujoco, model, OBJ.mjOBJ_JOINT, model.njnt)
    if model.nflex:
        fail("<flex> changes the dynamics and is not supported", field="flex")
    if np.any(model.body_gravcomp):
        fail("gravcomp changes the dynamics and is not supported", field="gravcomp")
    # fluid forces (MuJoCo's inertia-box or ellipsoid model) act on velocities: not in M, C, g
    for fld, value in (("density", model.opt.density), ("viscosity", model.opt.viscosity)):
        if value != 0:
            fail(f"<option {fld}={value:g}> adds fluid forces, which dynsimp does not model", field=f"option {fld}")
    if np.any(np.asarray(model.opt.wind) != 0):
        fail("<option wind> adds fluid forces, which dynsimp does not model", field="option wind")
    disabled = int(model.opt.disableflags)
    joints: list[Joint] = []
    links: list[Link] = []
    parents: list[int] = []
    body_link: dict[int, int] = {}  # body id -> link index (jointed bodies), welded bodies map to their link
    link_frame: dict[int, np.ndarray] = {}  # body id -> body frame in the link frame (joint anchor)
    joint_of: dict[int, int] = {}  # mujoco joint id -> link index
    inertia_parts: dict[int, list] = {}
    for b in range(1, model.nbody):
        jnum = int(model.body_jntnum[b])
        parent = int(model.body_parentid[b])
        body = body_names[b]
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
        jname = joint_names[j]
        if jtype not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            kind = {0: "free", 1: "ball"}.get(jtype, str(jtype))
            fail(f"{kind} joints are not supported (hinge and slide are)", joint=jname, field="type")
        for fld, values in (("damping", model.dof_damping), ("frictionloss", model.dof_frictionloss)):
            if values[model.jnt_dofadr[j]] != 0:
                fail(f"{fld} changes the dynamics and is not supported", joint=jname, field=fld)
        if model.jnt_stiffness[j] != 0:
            fail("stiffness changes the dynamics and is not supported", joint=jname, field="stiffness")
        anchor = np.asarray(model.jnt_pos[j], dtype=float)
        axis = np.asarray(model.jnt_axis[j], dtype=float) / np.linalg.norm(model.jnt_axis[j])
        hinge = jtype == int(mujoco.mjtJoint.mjJNT_HINGE)
        # MuJoCo moves a joint by qpos - qpos0 (qpos0 = the joint's ref): dynsimp's q = 0 is the
        # body turned (or slid) by -ref from where the file places it, so that q is MuJoCo's qpos
        ref = float(model.qpos0[model.jnt_qposadr[j]])
        undo_ref = _homogeneous(_rotation(axis, -ref), np.zeros(3)) if hinge else _homogeneous(np.eye(3), -ref * axis)
        link_frame[b] = _homogeneous(np.eye(3), -anchor)  # body frame -> link frame at the joint anchor
        at_anchor = T_body @ _homogeneous(np.eye(3), anchor) @ undo_ref
        if parent in body_link:  # placed in the parent's link frame
            parent_index, place = body_link[parent], link_frame[parent] @ at_anchor
        else:  # on the world, or on bodies welded to it
            parent_index, place = -1, _world_pose(mujoco, model, parent) @ at_anchor
        limited = bool(model.jnt_limited[j])
        lower, upper = (float(v) for v in model.jnt_range[j]) if limited else (None, None)
        joints.append(
            Joint(
                jname,
                "revolute" if hinge else "prismatic",
                origin=Origin.from_matrix(place),
                axis=tuple(float(v) for v in axis),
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
    # <flag gravity="disable"/>: MuJoCo applies no gravity at all
    gravity = (0.0, 0.0, 0.0) if disabled & int(mujoco.mjtDisableBit.mjDSBL_GRAVITY) else (
        tuple(float(v) for v in model.opt.gravity)
    )
    springs = _springs(mujoco, model, body_link, link_frame, [lk.name for lk in links], fail)
    source = Source("mjcf", text, file)
    from ..loops import ClosedLoopRobot, Loop, Tree

    tree = Tree(
        _model_name(model, file),
        tuple(joints),
        tuple(links),
        tuple(parents),
        gravity=gravity,
        base_link="world",  # MuJoCo's name of the fixed base (a body may well be called "base")
        springs=springs,
    ).check(file)
    extra = {"parts": inertia_parts, "body_names": body_names}
    loops_spec = []
    equality_names = _names(mujoco, model, OBJ.mjOBJ_EQUALITY, model.neq)
    off = int(mujoco.mjtDisableBit.mjDSBL_EQUALITY) | int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    equalities_on = not disabled & off
    for e in range(model.neq):
        ename = equality_names[e]
        if not (equalities_on and bool(model.eq_active0[e])):
            continue  # inactive (active="false", <flag equality|constraint="disable"/>): MuJoCo ignores it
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
    actuator_names = _names(mujoco, model, OBJ.mjOBJ_ACTUATOR, model.nu)
    for a in range(model.nu):
        aname = actuator_names[a]
        if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            fail("an actuator must drive a joint", field=f"actuator {aname}")
        actuated.append(joints[joint_of[int(model.actuator_trnid[a][0])]].name)
    if not loops_spec:
        if any(p != k - 1 for k, p in enumerate(tree.parents)):
            fail("a branching tree without <connect> loops is not supported; dynsimp reads chains or closed loops")
        # a serial arm's base keeps the name "base"; the springs' ends on the world move to it
        on_base = tuple(
            replace(sp, **{f"link_{e}": "base" for e in "ab" if getattr(sp, f"link_{e}") == "world"}) for sp in springs
        )
        serial = Robot(tree.name, tree.joints, tree.links, gravity=gravity, springs=on_base, source=source)
        return check_robot(serial, file), extra
    if model.nkey == 0:
        fail("a closed-loop model needs a <keyframe> with an assembled configuration (the reference)", field="keyframe")
    qpos = np.asarray(model.key_qpos[0], dtype=float)
    reference = np.zeros(len(joints))
    for j, k in joint_of.items():
        reference[k] = qpos[model.jnt_qposadr[j]]
    kin = tree.kinematics(reference[None, :])
    loops = []
    for ename, ((b1, p1), (b2, p2)), by_site in loops_spec:
        l1, l2 = body_link.get(b1, -1), body_link.get(b2, -1)  # -1: the fixed base
        if not by_site:  # MuJoCo's compiler put body2's point where body1's anchor is at qpos0
            gap = float(np.linalg.norm(kin.point(l1, p1)[0] - kin.point(l2, p2)[0]))
            if gap > 1e-6 * max(1.0, float(np.abs(kin.poses[0, :, :3, 3]).max())):
                fail(
                    f"MuJoCo takes body2's point where the anchor is at qpos0 (every joint at its ref), and with "
                    f"that point the loop is open at the keyframe (gap {gap:.3g} m); set each joint's ref to the "
                    "keyframe, or connect two sites",
                    field=f"equality {ename}",
                )
        point_a, point_b = tuple(map(float, p1)), tuple(map(float, p2))
        ends = [tree.base_link if k < 0 else links[k].name for k in (l1, l2)]
        loops.append(Loop(ename, "point", ends[0], point_a, ends[1], point_b))
    try:
        values = tuple(float(v) for v in reference)
        return ClosedLoopRobot(tree.name, tree, tuple(loops), tuple(actuated), values, source), extra
    except ModelError as exc:
        raise exc.located(file) from None


def _springs(mujoco, model, body_link: dict, link_frame: dict, links: list[str], fail) -> tuple[Spring, ...]:
    """The springs of the compiled model: each spatial tendon through two sites with a linear
    stiffness (MuJoCo's passive force ``-stiffness (length - springlength)`` along it). What would
    act otherwise is refused by name (wrapping, pulleys, more sites, limits, friction, armature,
    a dead band, nonlinear or plastic springs); damping acts on velocities only and is left out
    with a warning. With ``<flag spring="disable"/>`` MuJoCo applies no spring: none is read."""
    if model.ntendon == 0:
        return ()
    names = _names(mujoco, model, mujoco.mjtObj.mjOBJ_TENDON, model.ntendon)
    if int(model.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_SPRING):
        return ()
    site = int(mujoco.mjtWrap.mjWRAP_SITE)
    out = []
    for t, name in enumerate(names):
        where = f"tendon {name}"
        adr, num = int(model.tendon_adr[t]), int(model.tendon_num[t])
        acts = (model.tendon_stiffness[t], model.tendon_damping[t], model.tendon_frictionloss[t],
                model.tendon_armature[t], model.tendon_limited[t], *model.tendon_stiffnesspoly[t],
                *model.tendon_dampingpoly[t])
        if not any(acts):  # no force at all (a tendon drawn or measured only): nothing to read
            continue
        kinds = [int(k) for k in model.wrap_type[adr : adr + num]]
        if any(k != site for k in kinds):
            fail(
                "only a spatial tendon through sites is read (a spring between two points); fixed tendons, "
                "pulleys and wrapping around geoms are not supported",
                field=where,
            )
        if num != 2:
            fail(f"a spring needs exactly two sites, this tendon has {num}", field=where)
        refused = (
            ("limited", bool(model.tendon_limited[t])),
            ("frictionloss", float(model.tendon_frictionloss[t]) != 0),
            ("armature", float(model.tendon_armature[t]) != 0),
            ("a nonlinear stiffness (stiffnesspoly)", bool(np.any(model.tendon_stiffnesspoly[t] != 0))),
            ("springyield or plasticity", model.tendon_springyield[t] != 0 or model.tendon_plasticadr[t] >= 0),
        )
        for what, present in refused:
            if present:
                fail(f"{what} changes the dynamics and is not supported (a linear spring is)", field=where)
        low, high = (float(v) for v in model.tendon_lengthspring[t])
        if low != high:
            fail(f"springlength {low:g} {high:g} is a dead band; a spring has one free length", field=where)
        if float(model.tendon_damping[t]) != 0 or np.any(model.tendon_dampingpoly[t] != 0):
            warnings.warn(
                f"{where}: damping acts on velocities only; dynsimp reads the spring and leaves the damping out",
                ModelWarning,
                3,
            )
        ends = []
        for s in (int(model.wrap_objid[adr]), int(model.wrap_objid[adr + 1])):
            body = int(model.site_bodyid[s])
            # a body fixed to the world is on the fixed base, whose frame is the world's
            T = link_frame[body] if body in body_link else _world_pose(mujoco, model, body)
            point = T[:3, :3] @ np.asarray(model.site_pos[s], dtype=float) + T[:3, 3]
            ends.append(("world" if body not in body_link else links[body_link[body]], tuple(float(v) for v in point)))
        (link_a, point_a), (link_b, point_b) = ends
        out.append(Spring(name, link_a, point_a, link_b, point_b, float(model.tendon_stiffness[t]), max(low, 0.0)))
    return tuple(out)


def _compile(mujoco, text: str, file: str, directory: Path | None):
    """MuJoCo's model of ``text``; what MuJoCo prints on descriptors 1 and 2 meanwhile (its
    ``WARNING:`` lines) goes to the ``dynsimp.mjcf`` logger, not the terminal."""
    if directory is not None:
        check_referenced_files(text, directory, file)
    try:
        with _c_output_captured():
            if directory is None:
                return mujoco.MjModel.from_xml_string(text)
            return _compile_in(mujoco, text, directory)
    except ValueError as exc:
        lines = "; ".join(line.strip() for line in str(exc).splitlines() if line.strip())
        raise ModelError(f"MuJoCo cannot compile it: {lines}", file=file) from None


@contextlib.contextmanager
def _c_output_captured() -> Iterator[None]:
    """Descriptors 1 and 2 pointed at a temporary file for the duration (C code prints there)."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # a closed descriptor: nothing to keep quiet
        yield
        return
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            with contextlib.suppress(OSError, AttributeError):
                ctypes.CDLL(None).fflush(None)
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            sink.seek(0)
            for line in sink.read().decode("utf-8", errors="replace").splitlines():
                if line.strip():
                    log.info("%s", line)


#: Most files one document may name through nested includes (each checked before MuJoCo opens it).
MAX_REFERENCED_FILES = 4096
#: Deepest nesting of ``<include>``.
MAX_INCLUDE_DEPTH = 16


def check_referenced_files(text: str, directory: Path, file: str) -> None:
    """Refuse a document that names (``file``, ``fileright``... of any element, nested includes
    too) something that is not a regular file of at most 32 MiB: MuJoCo would block on a FIFO
    and read a 2 GiB mesh whole. Every place MuJoCo may look for a name is checked (the model's
    folder, ``meshdir``, ``texturedir``, ``assetdir``).

    Example:
        >>> check_referenced_files('<mujoco><include file="/dev/zero"/></mujoco>', Path("."), "m.xml")
        ... # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: /dev/zero: cannot read the include of m.xml: it is a character device, ...
    """
    seen: set[str] = set()

    def visit(text: str, where: str, depth: int, dirs: list[Path]) -> None:
        try:
            root = ET.fromstring(text)
        except ET.ParseError as exc:
            raise ModelError(f"not a valid XML document ({exc})", file=where.split(", included by ")[0]) from None
        compiler = root.find("compiler")
        if compiler is not None:
            named = [compiler.get(a) for a in ("meshdir", "texturedir", "assetdir")]
            dirs = dirs + [directory / d for d in named if d]
        for element in root.iter():
            for attr, value in element.attrib.items():
                if not attr.startswith("file") or not value:
                    continue
                what = f" the {element.tag} of {where}"
                for candidate in [Path(value)] if Path(value).is_absolute() else [d / value for d in dirs]:
                    key = str(candidate)
                    if key in seen or not os.path.lexists(candidate):
                        continue
                    seen.add(key)
                    if len(seen) > MAX_REFERENCED_FILES:
                        raise ModelError(f"names more than {MAX_REFERENCED_FILES} files", file=file)
                    check_regular(candidate, what=what)
                    if element.tag == "include":
                        if depth >= MAX_INCLUDE_DEPTH:
                            raise ModelError(f"includes nest deeper than {MAX_INCLUDE_DEPTH}", file=key)
                        inner = decode_xml(read_bytes(candidate, what=what), file=key)
                        visit(inner, f"{key}, included by {where}", depth + 1, dirs)

    visit(re.sub(r"^\s*<\?xml[^>]*\?>", "", text, count=1), file, 0, [directory])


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


# ---------------------------------------------------------------------------------------------
# writing a design back: span edits of the source text, so that everything else stays byte for byte


def _tag_end(data: bytes, start: int) -> int:
    """Index just past the ``>`` of the tag starting at ``start`` (quoted ``>`` skipped)."""
    quote = None
    for i in range(start + 1, len(data)):
        c = data[i : i + 1]
        if quote:
            if c == quote:
                quote = None
        elif c in (b'"', b"'"):
            quote = c
        elif c == b">":
            return i + 1
    raise ValueError("unterminated tag")


class _Element:
    def __init__(self, tag: str, attrs: dict, start: int, parent: _Element | None) -> None:
        self.tag, self.attrs, self.start, self.parent = tag, attrs, start, parent
        self.end = start  # index past the element (end tag included)
        self.tag_end = start  # index past its start tag
        self.children: list[_Element] = []


def _index(data: bytes) -> _Element:
    """The element tree of a UTF-8 document with the byte span of every element."""
    import xml.parsers.expat

    parser = xml.parsers.expat.ParserCreate("utf-8")
    stack: list[_Element] = []
    roots: list[_Element] = []

    def start(tag: str, attrs: dict) -> None:
        at = parser.CurrentByteIndex
        element = _Element(tag, attrs, at, stack[-1] if stack else None)
        element.tag_end = _tag_end(data, at)
        (stack[-1].children if stack else roots).append(element)
        stack.append(element)

    def end(tag: str) -> None:
        element = stack.pop()
        if data[element.tag_end - 2 : element.tag_end] == b"/>":
            element.end = element.tag_end
        else:
            element.end = _tag_end(data, parser.CurrentByteIndex)

    parser.StartElementHandler, parser.EndElementHandler = start, end
    parser.Parse(data, True)
    return roots[0]


def _walk(element: _Element):
    yield element
    for child in element.children:
        yield from _walk(child)


def _quote(value: str) -> str:
    return value.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;")


def _set_attribute(data: bytes, element: _Element, name: str, value: str) -> tuple[int, int, bytes]:
    """The edit that sets one attribute of ``element``'s start tag, the rest of the tag untouched."""
    tag = data[element.start : element.tag_end]
    found = re.search(rb"""\s%s\s*=\s*("[^"]*"|'[^']*')""" % re.escape(name.encode()), tag)
    if found:
        a, b = found.span(1)
        return element.start + a, element.start + b, f'"{_quote(value)}"'.encode()
    at = element.tag_end - (2 if tag.endswith(b"/>") else 1)
    return at, at, f' {name}="{_quote(value)}"'.encode()


def _number(value: float) -> str:
    """15 significant digits: what was written as 0.075 and came back as 0.07499999999999997 is 0.075."""
    return f"{float(value):.15g}"


def _subtract(total: Inertial, part: Inertial) -> Inertial:
    """The inertial that, merged with ``part``, gives ``total`` (same frame)."""
    def moments(i: Inertial):
        c = np.asarray(i.com, dtype=float)
        return i.mass, i.mass * c, i.tensor + i.mass * (c @ c * np.eye(3) - np.outer(c, c))

    (m1, h1, J1), (m2, h2, J2) = moments(total), moments(part)
    mass, first, second = m1 - m2, h1 - h2, J1 - J2
    if mass <= 0.0:
        return Inertial(mass, (0.0, 0.0, 0.0), (0.0,) * 6)
    com = first / mass
    central = second - mass * (com @ com * np.eye(3) - np.outer(com, com))
    return Inertial.from_tensor(mass, com, 0.5 * (central + central.T))


def _same(a: Inertial, b: Inertial) -> bool:
    """Equal up to the round-off of a computation that did not mean to change them."""
    x = np.array([a.mass, *a.com, *a.inertia], dtype=float)
    y = np.array([b.mass, *b.com, *b.inertia], dtype=float)
    return bool(np.allclose(x, y, rtol=1e-12, atol=1e-14 * max(1.0, np.abs(y).max())))


def save_mjcf(robot, path: str | Path) -> None:
    """Write a design into the MJCF document it was read from, editing only the ``<inertial>``
    of the bodies whose data changed; comments, the XML declaration, every other element and
    number stay as written. A link's welded (jointless) bodies keep theirs: the jointed body gets
    the design's inertial minus theirs. Relative ``<include>`` files and asset folders are
    rewritten relative to the new location when the design is written elsewhere."""
    source = getattr(robot, "source", None)
    if source is None or source.format != "mjcf":
        raise ValueError(f"{path}: only a robot read from MJCF can be written as MJCF")
    file = source.file
    mujoco = _mujoco()
    folder = Path(file).parent if file != "<string>" else None
    model = _compile(mujoco, source.text, file, folder)
    original, extra = _read_model(mujoco, model, source.text, file)
    parts, body_names = extra["parts"], extra["body_names"]
    data = source.text.encode("utf-8")
    root = _index(data)
    compiler = next((e for e in root.children if e.tag == "compiler"), None)
    if compiler is not None and compiler.attrs.get("fusestatic") == "true":
        raise ModelError("<compiler fusestatic=\"true\"> merges bodies; dynsimp cannot write a design into it",
                         file=file, field="compiler fusestatic")
    bodies = [e for e in _walk(root) if e.tag == "body"]
    # compiled body ids follow the document's bodies depth first, when the main document holds them all
    in_order = len(bodies) == model.nbody - 1 and all(
        e.attrs.get("name") in (None, "", body_names[b]) for b, e in enumerate(bodies, start=1)
    )
    by_name = {e.attrs["name"]: e for e in bodies if e.attrs.get("name")}
    new_links = robot.tree.links if hasattr(robot, "tree") else robot.links
    old_links = original.tree.links if hasattr(original, "tree") else original.links
    edits: list[tuple[int, int, bytes]] = []
    for k, (link, old) in enumerate(zip(new_links, old_links, strict=True)):
        if _same(link.inertial, old.inertial):
            continue
        (b, frame), *welded = parts[k]
        element = bodies[b - 1] if in_order else by_name.get(body_names[b])
        if element is None:
            raise ModelError(
                "the body is not in the main document (an <include> or <replicate> makes it); "
                "dynsimp writes designs into the main document only",
                file=file,
                link=link.name,
            )
        inertial = link.inertial
        if welded:  # the welded bodies keep their own inertials: the jointed body carries the rest
            inertial = _subtract(inertial, _merged_inertial(mujoco, model, welded))
            try:
                check_inertial(inertial, link=link.name, file=file)
            except ModelError as exc:
                raise ModelError(
                    f"the design minus the bodies welded to it ({', '.join(body_names[w] for w, _ in welded)}) "
                    f"is not a physical body ({exc.message})",
                    file=file,
                    link=link.name,
                ) from None
        # link frame -> body frame: the jointed body's frame is the link frame moved to the anchor
        to_body = np.linalg.inv(frame)
        com = to_body[:3, :3] @ np.asarray(inertial.com) + to_body[:3, 3]
        t = to_body[:3, :3] @ inertial.tensor @ to_body[:3, :3].T
        text = '<inertial pos="{}" mass="{}" fullinertia="{}"/>'.format(
            " ".join(_number(v) for v in com),
            _number(inertial.mass),
            " ".join(_number(v) for v in (t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2])),
        ).encode()
        old_inertials = [c for c in element.children if c.tag == "inertial"]
        if old_inertials:
            edits.append((old_inertials[0].start, old_inertials[0].end, text))
        else:
            line_start = data.rfind(b"\n", 0, element.start) + 1
            indent = re.match(rb"[ \t]*", data[line_start : element.start]).group(0) + b"  "
            edits.append((element.tag_end, element.tag_end, b"\n" + indent + text))
    edits += _spring_edits(data, root, robot, original, parts, body_names, bodies if in_order else None, by_name, file)
    if compiler is not None and compiler.attrs.get("inertiafromgeom") == "true":
        edits.append(_set_attribute(data, compiler, "inertiafromgeom", "auto"))  # so that the written <inertial> counts
    edits += _moved_paths(data, root, compiler, folder, Path(path))
    for start, end, text in sorted(edits, key=lambda e: e[0], reverse=True):
        data = data[:start] + text + data[end:]
    Path(path).write_bytes(data)


def to_mjcf(robot: Robot) -> str:
    """A new MJCF document of a serial arm, its springs as spatial tendons (for an arm not read
    from MJCF; one that was goes back into its own document, :func:`save_mjcf`).

    Each link is a ``<body>`` whose frame is its joint's frame (the placement's ``pre``: the joint
    at the body's origin, its ``axis`` there), placed in its parent's body by the parent's ``post``
    and its own ``pre`` (``xyaxes``, exact); the link frame's inertial data and spring points are
    carried into the body frame; limits become ``range``, the armature ``armature``; each spring a
    ``<site>`` in each of its two bodies (the world body for the base) and a ``<spatial>`` through
    them with its ``stiffness`` and ``springlength``. Angles are radians (``<compiler
    angle="radian">``). Reading it back gives the same dynamics (``tests/test_springs_io.py``:
    MuJoCo's ``mj_inverse`` against dynsimp's inverse dynamics).

    Example:
        >>> from dynsimp import models
        >>> text = to_mjcf(models.planar2r())
        >>> text.count("<body"), '<compiler angle="radian"/>' in text
        (2, True)
    """
    if not isinstance(robot, Robot):
        raise ModelError(
            f"{robot.name} is a closed-loop arm: a new MJCF document is written for serial arms only; write it as a "
            "model file (.yaml), or into the MJCF document it was read from",
            field="format",
        )

    def numbers(values) -> str:
        return " ".join(_number(v) for v in values)

    def placement(T: np.ndarray) -> str:
        R = T[:3, :3]
        return f'pos="{numbers(T[:3, 3])}" xyaxes="{numbers([*R[:, 0], *R[:, 1]])}"'

    ends: dict[int, list[str]] = {}  # body index (0: the world) -> its <site> lines
    index = {robot.base_link: 0, **{name: k + 1 for k, name in enumerate(robot.link_names)}}
    posts = [np.eye(4), *(post for _, _, post in robot.placements)]
    base = robot.base.matrix
    tendons = []
    for sp in robot.springs:
        sites = []
        for end in ("a", "b"):
            body = index[getattr(sp, f"link_{end}")]
            frame = base if body == 0 else posts[body]  # the link frame in its body's (world's) frame
            point = frame[:3, :3] @ np.asarray(getattr(sp, f"point_{end}"), dtype=float) + frame[:3, 3]
            site = f"{sp.name}_{end}"
            sites.append(site)
            ends.setdefault(body, []).append(f'<site name="{_quote(site)}" pos="{numbers(point)}"/>')
        tendons.append(
            f'<spatial name="{_quote(sp.name)}" stiffness="{_number(sp.stiffness)}" '
            f'springlength="{_number(sp.free_length)}"><site site="{_quote(sites[0])}"/>'
            f'<site site="{_quote(sites[1])}"/></spatial>'
        )
    lines = [f'<mujoco model="{_quote(robot.name)}">', '  <compiler angle="radian"/>',
             f'  <option gravity="{numbers(robot.gravity)}"/>', "  <worldbody>"]
    lines += [f"    {site}" for site in ends.get(0, [])]
    parent = base
    for k, (joint, link, (pre, axis, post)) in enumerate(zip(robot.joints, robot.links, robot.placements,
                                                                strict=True)):
        pad = "  " * (k + 2)
        lines.append(f'{pad}<body name="{_quote(link.name)}" {placement(parent @ pre)}>')
        kind = "hinge" if joint.is_revolute else "slide"
        attrs = f'name="{_quote(joint.name)}" type="{kind}" axis="{numbers(axis / np.linalg.norm(axis))}"'
        lim = joint.limits
        if lim.lower is not None and lim.upper is not None:
            attrs += f' limited="true" range="{_number(lim.lower)} {_number(lim.upper)}"'
        if joint.armature:
            attrs += f' armature="{_number(joint.armature)}"'
        lines.append(f"{pad}  <joint {attrs}/>")
        inertial = link.inertial
        if inertial.mass < 1e-15 or np.linalg.eigvalsh(inertial.tensor)[0] < 1e-15:  # MuJoCo's mjMINVAL
            raise ModelError(
                "MuJoCo needs mass and inertia on every moving body, and this link has none (or no inertia): "
                "give it some, or write the arm as a model file (.yaml)",
                link=link.name,
                field="inertial",
            )
        R = post[:3, :3]
        com = R @ np.asarray(inertial.com, dtype=float) + post[:3, 3]
        t = R @ inertial.tensor @ R.T
        full = numbers((t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2]))
        mass = _number(inertial.mass)
        lines.append(f'{pad}  <inertial pos="{numbers(com)}" mass="{mass}" fullinertia="{full}"/>')
        lines += [f"{pad}  {site}" for site in ends.get(k + 1, [])]
        parent = post  # the next body is placed from this link's frame
    lines += ["  " * (k + 2) + "</body>" for k in reversed(range(robot.dof))]
    lines.append("  </worldbody>")
    if tendons:
        lines += ["  <tendon>", *(f"    {t}" for t in tendons), "  </tendon>"]
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


def _insert_into(data: bytes, element: _Element, text: str) -> tuple[int, int, bytes]:
    """The edit that puts ``text`` (one line, indented one level) as ``element``'s last child."""
    line_start = data.rfind(b"\n", 0, element.start) + 1
    indent = re.match(rb"[ \t]*", data[line_start : element.start]).group(0)
    if element.end == element.tag_end:  # self-closing: <tendon/> becomes <tendon>...</tendon>
        tag = data[element.start : element.tag_end - 2].rstrip()
        body = tag + b">\n" + indent + b"  " + text.encode() + b"\n" + indent + f"</{element.tag}>".encode()
        return element.start, element.end, body
    close = data.rfind(b"</", 0, element.end)
    return close, close, b"  " + text.encode() + b"\n" + indent


def _spring_edits(data, root, robot, original, parts, body_names, in_order, by_name, file) -> list:
    """Edits that give the document the design's springs: a spring it has (by name, same ends)
    gets its ``stiffness`` and ``springlength``; a new one a ``<site>`` in each of its bodies and
    a ``<spatial>`` tendon through them. A spring removed or moved is refused (its sites may be
    shared with other elements)."""
    new, old = {sp.name: sp for sp in robot.springs}, {sp.name: sp for sp in original.springs}
    elements = list(_walk(root))
    for name in old:
        if name not in new:
            raise ModelError("the design drops this spring; dynsimp does not remove tendons from an MJCF document",
                             file=file, spring=name)
    edits: list[tuple[int, int, bytes]] = []
    tendons = {e.attrs.get("name"): e for e in elements if e.tag == "spatial"}
    sites = {e.attrs.get("name") for e in elements if e.tag == "site"}
    added = []
    links = robot.tree.link_names if hasattr(robot, "tree") else robot.link_names
    for name, sp in new.items():
        length = f'{_number(sp.free_length)}'
        if name in old:
            before = old[name]
            moved = (before.link_a, before.link_b) != (sp.link_a, sp.link_b) or not np.allclose(
                [*before.point_a, *before.point_b], [*sp.point_a, *sp.point_b], rtol=0, atol=1e-12
            )
            if moved:
                raise ModelError("the design moves this spring's ends; dynsimp does not move sites in an MJCF document",
                                 file=file, spring=name)
            if (before.stiffness, before.free_length) == (sp.stiffness, sp.free_length):
                continue
            element = tendons.get(name)
            if element is None:
                raise ModelError(
                    "the tendon is not in the main document (an <include> makes it)", file=file, spring=name
                )
            edits.append(_set_attribute(data, element, "stiffness", _number(sp.stiffness)))
            edits.append(_set_attribute(data, element, "springlength", length))
            continue
        ends = []
        for end in ("a", "b"):
            link, point = getattr(sp, f"link_{end}"), np.asarray(getattr(sp, f"point_{end}"), dtype=float)
            site = f"{name}_{end}"
            while site in sites:  # a name of its own
                site = "~" + site
            sites.add(site)
            if link not in links:  # the fixed base: the world body, whose frame the base's is
                holder = next((e for e in elements if e.tag == "worldbody"), None)
                local = point
            else:
                (b, frame), *_ = parts[links.index(link)]
                holder = in_order[b - 1] if in_order is not None else by_name.get(body_names[b])
                to_body = np.linalg.inv(frame)  # link frame -> the jointed body's frame
                local = to_body[:3, :3] @ point + to_body[:3, 3]
            if holder is None:
                raise ModelError("the body is not in the main document; dynsimp writes designs into it only",
                                 file=file, spring=name)
            text = f'<site name="{_quote(site)}" pos="{" ".join(_number(v) for v in local)}"/>'
            edits.append(_insert_into(data, holder, text))
            ends.append(site)
        added.append(
            f'<spatial name="{_quote(name)}" stiffness="{_number(sp.stiffness)}" springlength="{length}">'
            f'<site site="{_quote(ends[0])}"/><site site="{_quote(ends[1])}"/></spatial>'
        )
    if added:
        holder = next((e for e in root.children if e.tag == "tendon"), None)
        if holder is not None:
            edits.extend(_insert_into(data, holder, text) for text in added)
        else:
            inner = "\n".join(f"    {text}" for text in added)
            edits.append(_insert_into(data, root, f"<tendon>\n{inner}\n  </tendon>"))
    return edits


def _moved_paths(data: bytes, root: _Element, compiler: _Element | None, folder: Path | None, out: Path):
    """Edits that keep relative ``<include file>`` and asset folders pointing at the same files
    from the design's folder."""
    if folder is None:
        return []
    old, new = folder.resolve(), out.resolve().parent
    if old == new:
        return []

    def moved(value: str) -> str:
        return value if os.path.isabs(value) else os.path.relpath(old / value, new)

    edits = []
    for element in _walk(root):
        if element.tag == "include" and element.attrs.get("file"):
            edits.append(_set_attribute(data, element, "file", moved(element.attrs["file"])))
    assets = any(
        any(a.startswith("file") for a in e.attrs) for e in _walk(root) if e.tag not in ("include", "compiler")
    )
    attrs = dict(compiler.attrs) if compiler is not None else {}
    wanted = {a: moved(attrs[a]) for a in ("meshdir", "texturedir", "assetdir") if attrs.get(a)}
    if assets:
        for a in ("meshdir", "texturedir"):
            if a not in attrs and "assetdir" not in attrs:
                wanted[a] = moved(".")
    if not wanted:
        return edits
    if compiler is not None:
        return edits + [_set_attribute(data, compiler, a, v) for a, v in wanted.items()]
    text = "<compiler " + " ".join(f'{a}="{_quote(v)}"' for a, v in wanted.items()) + "/>"
    return [*edits, (root.tag_end, root.tag_end, text.encode())]
