"""URDF reading and writing (dynsimp.io.urdf).

Expected values come from Pinocchio (an independent URDF parser and dynamics engine), from the
naive Jacobian-based reference in ``robot_data``, from the example-robot-data files themselves, or
from small cases worked by hand in the comments; never from the code under test.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from dynsimp.io.urdf import load_urdf, parse_urdf, save_urdf, to_urdf
from dynsimp.model import DHRow, Inertial, Joint, Limits, Link, ModelError, Origin, Robot
from robot_data import erd_path, reference_gim, reference_gravity


def pinocchio():
    """Pinocchio, the independent engine; only the tests that compare with it skip without it."""
    return pytest.importorskip("pinocchio")


# ---------------------------------------------------------------------------------------------
# generators


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    return q if np.linalg.det(q) > 0 else -q


def random_inertial(rng: np.random.Generator, massless_chance: float = 0.15) -> Inertial:
    """Physically consistent by construction: moments from second moments of a mass cloud."""
    com = tuple(float(v) for v in rng.uniform(-0.3, 0.3, 3))
    if rng.random() < massless_chance:
        return Inertial(0.0, com if rng.random() < 0.5 else (0.0, 0.0, 0.0), (0.0,) * 6)
    mass = float(rng.uniform(0.1, 5.0))
    sx, sy, sz = rng.uniform(0.0, 0.05, 3)  # ∫x², ∫y², ∫z² per unit mass along principal axes
    principal = mass * np.diag([sy + sz, sx + sz, sx + sy])
    r = random_rotation(rng)
    return Inertial.from_tensor(mass, com, r @ principal @ r.T)


def random_unit(rng: np.random.Generator) -> tuple[float, float, float]:
    v = rng.normal(size=3)
    return tuple(float(x) for x in v / np.linalg.norm(v))


def random_limits(rng: np.random.Generator) -> Limits:
    def maybe(lo: float, hi: float) -> float | None:
        return None if rng.random() < 0.35 else float(rng.uniform(lo, hi))

    return Limits(maybe(-3.0, -0.1), maybe(0.1, 3.0), maybe(0.5, 5.0), maybe(1.0, 100.0))


def random_urdf_robot(rng: np.random.Generator) -> Robot:
    n = int(rng.integers(1, 9))
    joints, links = [], []
    for k in range(1, n + 1):
        joints.append(
            Joint(
                f"joint{k}",
                "revolute" if rng.random() < 0.7 else "prismatic",
                origin=Origin(tuple(rng.uniform(-0.5, 0.5, 3)), tuple(rng.uniform(-math.pi, math.pi, 3))),
                axis=random_unit(rng),
                limits=random_limits(rng),
                armature=0.0 if rng.random() < 0.5 else float(rng.uniform(0.0, 0.2)),
            )
        )
        links.append(Link(f"link{k}", random_inertial(rng)))
    return Robot(f"random{n}", tuple(joints), tuple(links), convention="urdf", base_link=f"root{n}")


def random_dh_robot(rng: np.random.Generator, convention: str) -> Robot:
    n = int(rng.integers(1, 7))
    joints = tuple(
        Joint(
            f"j{k}",
            "revolute" if rng.random() < 0.7 else "prismatic",
            dh=DHRow(*(float(v) for v in rng.uniform([-0.5, -math.pi, -0.5, -math.pi], [0.5, math.pi, 0.5, math.pi]))),
            armature=float(rng.uniform(0.0, 0.1)),
        )
        for k in range(1, n + 1)
    )
    links = tuple(Link(f"l{k}", random_inertial(rng, massless_chance=0.0)) for k in range(1, n + 1))
    base = Origin(tuple(rng.uniform(-1, 1, 3)), tuple(rng.uniform(-1, 1, 3)))
    return Robot("dh", joints, links, convention=convention, base=base)


def pin_q(model, q: np.ndarray) -> np.ndarray:
    """Pinocchio configuration of joint angles/displacements (continuous joints are cos, sin)."""
    out = []
    for joint, qk in zip(list(model.joints)[1:], q, strict=True):
        out += [math.cos(qk), math.sin(qk)] if joint.nq == 2 else [qk]
    return np.array(out)


def pin_dynamics(model, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pin = pinocchio()
    data = model.createData()
    qp = pin_q(model, q)
    m = pin.crba(model, data, qp)
    m = np.triu(m) + np.triu(m, 1).T  # crba fills the upper triangle only
    return m, pin.computeGeneralizedGravity(model, data, qp).copy()


def pin_model(text: str, locked: list[str] = ()):
    pin = pinocchio()
    model = pin.buildModelFromXML(text)
    if locked:
        model = pin.buildReducedModel(model, [model.getJointId(name) for name in locked], pin.neutral(model))
    return model


def assert_same_dynamics(robot: Robot, model, rng: np.random.Generator, trials: int = 5) -> None:
    """Our robot (through the reference formula) against a Pinocchio model, at random q."""
    assert tuple(model.names)[1:] == robot.joint_names
    armature = np.diag([j.armature for j in robot.joints])  # Pinocchio's URDF parser has none
    for _ in range(trials):
        q = rng.uniform(-2.0, 2.0, robot.dof)
        m, g = pin_dynamics(model, q)
        np.testing.assert_allclose(reference_gim(robot, q) - armature, m, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(reference_gravity(robot, q), g, rtol=1e-9, atol=1e-10)


# ---------------------------------------------------------------------------------------------
# round trips


@pytest.mark.parametrize("seed", range(40))
def test_round_trip_is_exact(seed: int) -> None:
    robot = random_urdf_robot(np.random.default_rng(seed))
    text = to_urdf(robot)
    assert parse_urdf(text) == robot
    # and the text is a URDF that another parser reads as the same robot
    assert_same_dynamics(robot, pin_model(text), np.random.default_rng(seed + 1000), trials=2)


def test_save_and_load(tmp_path) -> None:
    robot = random_urdf_robot(np.random.default_rng(7))
    save_urdf(robot, tmp_path / "arm.urdf")
    assert load_urdf(tmp_path / "arm.urdf") == robot
    assert load_urdf(str(tmp_path / "arm.urdf")) == robot


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("seed", range(10))
def test_dh_robot_written_as_urdf_keeps_its_dynamics(convention: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    robot = random_dh_robot(rng, convention)
    text = to_urdf(robot)
    twin = parse_urdf(text)
    assert twin.convention == "urdf" and twin.joint_names == robot.joint_names
    assert twin.link_names == robot.link_names and [j.armature for j in twin.joints] == [
        j.armature for j in robot.joints
    ]
    for _ in range(5):
        q = rng.uniform(-2.0, 2.0, robot.dof)
        np.testing.assert_allclose(reference_gim(twin, q), reference_gim(robot, q), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(reference_gravity(twin, q), reference_gravity(robot, q), rtol=1e-10, atol=1e-10)
    assert_same_dynamics(robot, pin_model(text), rng, trials=3)


def test_non_identity_base_is_folded_into_the_first_joint() -> None:
    rng = np.random.default_rng(3)
    robot = random_urdf_robot(rng).replace(base=Origin((0.1, -0.2, 0.3), (0.4, 0.5, -0.6)))
    twin = parse_urdf(to_urdf(robot))
    assert twin.base == Origin() and twin.joints[1:] == robot.joints[1:]
    q = rng.uniform(-2, 2, robot.dof)
    np.testing.assert_allclose(reference_gim(twin, q), reference_gim(robot, q), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(reference_gravity(twin, q), reference_gravity(robot, q), rtol=1e-10, atol=1e-10)


def test_gravity_is_not_kept_but_noted() -> None:
    robot = random_urdf_robot(np.random.default_rng(4)).replace(gravity=(0.0, -9.81, 0.0))
    text = to_urdf(robot)
    assert "gravity (0.0, -9.81, 0.0)" in text
    assert parse_urdf(text) == robot.replace(gravity=(0.0, 0.0, -9.81))


def test_unknown_effort_and_velocity_read_back_as_none() -> None:
    # urdfdom needs effort and velocity on every <limit>: placeholders must not become numbers
    joint = Joint("slide", "prismatic", origin=Origin(), axis=(0.0, 0.0, 1.0), limits=Limits(-0.1, 0.2))
    robot = Robot("r", (joint,), (Link("l", Inertial(1.0, (0, 0, 0), (1, 1, 1, 0, 0, 0))),))
    text = to_urdf(robot)
    pin_model(text)  # loads
    assert parse_urdf(text).joints[0].limits == Limits(-0.1, 0.2, None, None)


def test_to_urdf_rejects_duplicate_names() -> None:
    robot = random_urdf_robot(np.random.default_rng(5))
    with pytest.raises(ModelError) as err:
        to_urdf(robot.replace(base_link=robot.links[0].name))
    assert err.value.link == robot.links[0].name and err.value.field == "name"
    twice = robot.replace(joints=(robot.joints[0], robot.joints[0]), links=robot.links[:1] * 2)
    with pytest.raises(ModelError) as err:
        to_urdf(twice)
    assert err.value.field == "name"


# ---------------------------------------------------------------------------------------------
# reading semantics, on small hand-worked cases

INERTIA_111 = '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>'


def urdf(body: str, name: str = "t") -> str:
    return f'<robot name="{name}">{body}</robot>'


def link(name: str, inertial: str = "") -> str:
    return f'<link name="{name}">{inertial}</link>'


def inertial(mass="1", xyz="0 0 0", rpy="0 0 0", inertia=INERTIA_111) -> str:
    return f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/>{inertia}</inertial>'


def joint(name: str, kind: str, parent: str, child: str, extra: str = "") -> str:
    return f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>{extra}</joint>'


def test_inertial_origin_rpy_rotates_the_inertia_into_the_link_frame() -> None:
    # principal moments (1, 2, 3) on axes turned by +90° about z: link x is the principal y axis
    inertia = '<inertia ixx="1" iyy="2" izz="3" ixy="0" ixz="0" iyz="0"/>'
    text = urdf(
        link("b")
        + joint("j", "revolute", "b", "c", '<limit effort="1" velocity="1" lower="-1" upper="1"/>')
        + link("c", inertial("2", "0.1 0.2 0.3", f"0 0 {math.pi / 2}", inertia))
    )
    got = parse_urdf(text).links[0].inertial
    assert got.mass == 2.0 and got.com == (0.1, 0.2, 0.3)
    np.testing.assert_allclose(got.tensor, np.diag([2.0, 1.0, 3.0]), atol=1e-15)


def test_fixed_child_is_merged_by_the_parallel_axis_theorem() -> None:
    # two unit point masses at x = 0 and x = 1: m = 2, com = (0.5, 0, 0), I = diag(0, 0.5, 0.5)
    point = '<inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>'
    text = urdf(
        link("b")
        + joint("j", "continuous", "b", "c", '<axis xyz="0 0 1"/>')
        + link("c", inertial(inertia=point))
        + joint("weld", "fixed", "c", "d", '<origin xyz="1 0 0" rpy="0.3 0.2 0.1"/>')
        + link("d", inertial(inertia=point))
    )
    robot = parse_urdf(text)
    assert robot.dof == 1 and robot.link_names == ("c",)
    got = robot.links[0].inertial
    assert got.mass == 2.0
    np.testing.assert_allclose(got.com, (0.5, 0.0, 0.0), atol=1e-15)
    np.testing.assert_allclose(got.tensor, np.diag([0.0, 0.5, 0.5]), atol=1e-15)


def test_fixed_joints_before_the_first_moving_joint_fold_into_its_origin() -> None:
    text = urdf(
        link("world")
        + joint("w", "fixed", "world", "base", '<origin xyz="0 0 1" rpy="0 0 1.5707963267948966"/>')
        + link("base", inertial("7"))
        + joint("j1", "revolute", "base", "l1", '<origin xyz="0.5 0 0"/><limit effort="1" velocity="1"/>')
        + link("l1", inertial("1"))
    )
    robot = parse_urdf(text)
    assert robot.base_link == "world" and robot.base == Origin()
    assert sum(lk.inertial.mass for lk in robot.links) == 1.0  # the 7 kg base is dropped
    # x of the base is y of the world after the 90° yaw: the joint sits at (0, 0.5, 1)
    np.testing.assert_allclose(robot.joints[0].origin.xyz, (0.0, 0.5, 1.0), atol=1e-15)
    np.testing.assert_allclose(robot.joints[0].origin.rpy, (0.0, 0.0, math.pi / 2), atol=1e-15)


def test_fixed_joints_inside_the_chain_fold_into_the_next_origin() -> None:
    text = urdf(
        link("b")
        + joint("j1", "prismatic", "b", "l1", '<limit effort="1" velocity="1"/>')
        + link("l1")
        + joint("f", "fixed", "l1", "spacer", '<origin xyz="0 0 0.25"/>')
        + link("spacer")
        + joint("j2", "prismatic", "spacer", "l2", '<origin xyz="0 0 0.5"/><limit effort="1" velocity="1"/>')
        + link("l2")
    )
    robot = parse_urdf(text)
    assert robot.joint_names == ("j1", "j2") and robot.joints[1].origin == Origin((0.0, 0.0, 0.75))


def test_joint_details() -> None:
    text = urdf(
        link("b")
        + joint("free", "continuous", "b", "l1", '<limit effort="5" velocity="2" lower="-1" upper="1"/>')
        + link("l1")
        + joint(
            "slide",
            "prismatic",
            "l1",
            "l2",
            '<limit lower="0" upper="0.3" effort="10" velocity="0.5"/>'
            '<dynamics damping="0.7" friction="0.1" armature="0.25"/>',
        )
        + link("l2")
        + joint("bare", "revolute", "l2", "l3", '<limit upper="1"/>')
        + link("l3")
    )
    first, second, third = parse_urdf(text).joints
    assert first.type == "revolute" and first.axis == (1.0, 0.0, 0.0)  # the URDF default axis
    assert first.limits == Limits(None, None, 2.0, 5.0)  # continuous: no position limits
    assert second.type == "prismatic" and second.limits == Limits(0.0, 0.3, 0.5, 10.0) and second.armature == 0.25
    assert third.limits == Limits(None, 1.0, None, None) and third.armature == 0.0


@pytest.mark.parametrize("written", ["0 0.6 0.8000001", "0 0.7071 0.7071"])
def test_axes_close_to_unit_are_normalized(written: str) -> None:
    text = urdf(link("b") + joint("j", "continuous", "b", "c", f'<axis xyz="{written}"/>') + link("c"))
    axis = np.array(parse_urdf(text).joints[0].axis)
    raw = np.array([float(v) for v in written.split()])
    assert abs(np.linalg.norm(axis) - 1.0) < 1e-15 and np.allclose(axis, raw / np.linalg.norm(raw), atol=1e-15)


def test_massless_links_are_legal() -> None:
    zero = '<inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>'
    text = urdf(
        link("b")
        + joint("j1", "continuous", "b", "l1")
        + link("l1")
        + joint("j2", "continuous", "l1", "l2")
        + link("l2", inertial("0", inertia=zero))
    )
    robot = parse_urdf(text)
    assert all(lk.inertial.is_massless for lk in robot.links)


def test_transmission_joints_are_ignored() -> None:
    text = urdf(
        link("b")
        + joint("j", "continuous", "b", "c")
        + link("c")
        + '<transmission name="t"><joint name="j"><hardwareInterface>x</hardwareInterface></joint>'
        '<joint name="ghost"/></transmission>'
    )
    assert parse_urdf(text).joint_names == ("j",)


def test_fixed_only_branches_do_not_make_a_tree_ambiguous() -> None:
    text = urdf(
        link("b")
        + joint("camera_mount", "fixed", "b", "camera")
        + link("camera", inertial("3"))
        + joint("j", "continuous", "b", "c")
        + link("c", inertial("1"))
        + joint("sensor_mount", "fixed", "c", "sensor", '<origin xyz="0 0 1"/>')
        + link("sensor", inertial("1"))
        + joint("tool_mount", "fixed", "c", "tool", '<origin xyz="0 0 -1"/>')
        + link("tool", inertial("2"))
    )
    robot = parse_urdf(text)
    got = robot.links[0].inertial
    assert robot.dof == 1 and got.mass == 4.0  # the camera sits on the fixed base
    np.testing.assert_allclose(got.com, (0.0, 0.0, -0.25), atol=1e-15)
    assert parse_urdf(text, tip="tool") == robot == parse_urdf(text, tip="c")


def test_off_chain_joints_are_locked_at_zero_and_lumped() -> None:
    # a finger at x = 1 on a mimic prismatic joint along x, and a free-floating object: at q = 0
    # they weigh on link c as point masses at x = 1 and z = 2
    point = '<inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>'
    text = urdf(
        link("b")
        + joint("j", "continuous", "b", "c", '<axis xyz="0 0 1"/>')
        + link("c", inertial("1", inertia=point))
        + joint("f1", "prismatic", "c", "finger1", '<origin xyz="1 0 0"/><limit effort="1" velocity="1"/>')
        + link("finger1", inertial("1", inertia=point))
        + joint(
            "f2",
            "prismatic",
            "c",
            "finger2",
            '<origin xyz="1 0 0"/><limit effort="1" velocity="1"/><mimic joint="f1"/>',
        )
        + link("finger2", inertial("1", inertia=point))
        + joint("lid", "floating", "c", "object", '<origin xyz="0 0 2"/>')
        + link("object", inertial("1", inertia=point))
    )
    robot = parse_urdf(text, tip="c")
    got = robot.links[0].inertial
    assert robot.dof == 1 and got.mass == 4.0
    np.testing.assert_allclose(got.com, (0.5, 0.0, 0.5), atol=1e-15)


def fmt(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def random_tree_urdf(rng: np.random.Generator) -> tuple[str, str, list[str], float, float]:
    """A random URDF tree: ``(text, tip, joints to lock, total mass, mass on the fixed base)``."""
    parts: list[str] = []
    locked: list[str] = []
    masses = {"total": 0.0, "base": 0.0}
    count = iter(range(10**6))

    def add_link(name: str, on_base: bool = False) -> None:
        if rng.random() < 0.2:
            parts.append(f'<link name="{name}"/>')
            return
        mass = float(rng.uniform(0.1, 3.0))
        sx, sy, sz = (float(v) for v in rng.uniform(0.0, 0.05, 3))
        ixx, iyy, izz = mass * (sy + sz), mass * (sx + sz), mass * (sx + sy)
        xyz, rpy = rng.uniform(-0.3, 0.3, 3), rng.uniform(-math.pi, math.pi, 3)
        parts.append(
            f'<link name="{name}"><inertial><origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>'
            f'<mass value="{mass!r}"/><inertia ixx="{ixx!r}" iyy="{iyy!r}" izz="{izz!r}" ixy="0" ixz="0" iyz="0"/>'
            "</inertial></link>"
        )
        masses["total"] += mass
        if on_base:
            masses["base"] += mass

    def add_joint(kind: str, parent: str, child: str) -> str:
        name = f"{kind}{next(count)}"
        xyz, rpy = rng.uniform(-0.5, 0.5, 3), rng.uniform(-math.pi, math.pi, 3)
        extra = f'<origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>'
        if kind != "fixed":
            extra += f'<axis xyz="{fmt(random_unit(rng))}"/>'
            extra += '<limit lower="-2" upper="2" effort="1" velocity="1"/>' if kind != "continuous" else ""
        parts.append(joint(name, kind, parent, child, extra))
        return name

    current = "root"
    add_link(current, on_base=True)
    for _ in range(int(rng.integers(0, 3))):  # a fixed stack on the base, with a side sensor
        nxt = f"base{next(count)}"
        add_joint("fixed", current, nxt)
        add_link(nxt, on_base=True)
        if rng.random() < 0.5:
            side = f"basesensor{next(count)}"
            add_joint("fixed", current, side)
            add_link(side, on_base=True)
        current = nxt
    for k in range(1, int(rng.integers(1, 7)) + 1):
        for _ in range(int(rng.integers(0, 3))):  # spacers welded between moving joints
            spacer = f"spacer{next(count)}"
            add_joint("fixed", current, spacer)
            add_link(spacer, on_base=k == 1)  # below joint 1, a spacer is still on the fixed base
            current = spacer
        child = f"link{k}"
        add_joint(str(rng.choice(["revolute", "continuous", "prismatic"])), current, child)
        add_link(child)
        current = child
        if rng.random() < 0.5:  # a welded side body, with a grandchild
            side = f"side{next(count)}"
            add_joint("fixed", current, side)
            add_link(side)
            grand = f"grand{next(count)}"
            add_joint("fixed", side, grand)
            add_link(grand)
        if rng.random() < 0.4:  # a moving branch off the chain, which must be locked
            branch = f"branch{next(count)}"
            locked.append(add_joint(str(rng.choice(["revolute", "prismatic"])), current, branch))
            add_link(branch)
            leaf = f"leaf{next(count)}"
            add_joint("fixed", branch, leaf)
            add_link(leaf)
    tip = current
    if rng.random() < 0.5:  # the tip may be a welded tool frame
        tip = "tool"
        add_joint("fixed", current, tip)
        add_link(tip)
    if rng.random() < 0.5:  # and there may be a gripper joint below it
        locked.append(add_joint("prismatic", tip, "finger"))
        add_link("finger")
    return urdf("".join(parts), "tree"), tip, locked, masses["total"], masses["base"]


@pytest.mark.parametrize("seed", range(30))
def test_random_trees_match_pinocchio(seed: int) -> None:
    rng = np.random.default_rng(seed)
    text, tip, locked, total, on_base = random_tree_urdf(rng)
    robot = parse_urdf(text, tip=tip)
    assert sum(lk.inertial.mass for lk in robot.links) + on_base == pytest.approx(total, rel=1e-12)
    assert_same_dynamics(robot, pin_model(text, locked), rng)
    # written back into its own document (every link kept), and as a fresh single chain
    assert parse_urdf(to_urdf(robot), tip=tip) == robot
    assert parse_urdf(to_urdf(robot.replace(source=None))) == robot


# ---------------------------------------------------------------------------------------------
# real robot descriptions (example-robot-data)

ERD_CASES = {
    # relpath, tip, joints Pinocchio must lock, links on the fixed base, dof
    "panda": (
        "panda_description/urdf/panda.urdf",
        "panda_hand",
        ["panda_finger_joint1", "panda_finger_joint2"],
        ["panda_link0"],
        7,
    ),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None, [], ["world", "base_link", "base"], 6),
    "z1": ("z1_description/urdf/z1.urdf", None, [], ["world", "link00"], 7),
    "z1-arm": ("z1_description/urdf/z1.urdf", "link06", ["jointGripper"], ["world", "link00"], 6),
    "so100": ("so_arm_description/urdf/so100.urdf", None, [], ["base"], 6),
}


def urdf_masses(path) -> dict[str, float]:
    """Mass of every top-level link, read directly from the file."""
    masses = {}
    for elem in ET.parse(path).getroot().findall("link"):
        mass = elem.find("inertial/mass")
        masses[elem.get("name")] = 0.0 if mass is None else float(mass.get("value"))
    return masses


@pytest.mark.parametrize("case", ERD_CASES)
def test_example_robot_data(case: str) -> None:
    relpath, tip, locked, base_links, dof = ERD_CASES[case]
    path = erd_path(relpath)
    robot = load_urdf(path, tip=tip)
    assert robot.dof == dof and robot.convention == "urdf"
    masses = urdf_masses(path)
    ours = sum(lk.inertial.mass for lk in robot.links)
    assert ours + sum(masses[name] for name in base_links) == pytest.approx(sum(masses.values()), rel=1e-12)
    pin = pinocchio()
    model = pin.buildModelFromUrdf(str(path))
    if locked:
        model = pin.buildReducedModel(model, [model.getJointId(name) for name in locked], pin.neutral(model))
    assert_same_dynamics(robot, model, np.random.default_rng(len(case)), trials=10)
    assert parse_urdf(to_urdf(robot), tip=tip) == robot  # written back into its own document
    assert parse_urdf(to_urdf(robot.replace(source=None))) == robot


def test_panda_hand_and_fingers_are_lumped_into_link7() -> None:
    path = erd_path("panda_description/urdf/panda.urdf")
    robot = load_urdf(path, tip="panda_hand")
    masses = urdf_masses(path)
    below = ["panda_link7", "panda_link8", "panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger"]
    assert robot.links[-1].name == "panda_link7"
    assert robot.links[-1].inertial.mass == pytest.approx(sum(masses[name] for name in below), rel=1e-12)
    assert masses["panda_leftfinger"] > 0  # the test means something
    # any tip rigidly attached to link 7 gives the same chain
    assert load_urdf(path, tip="panda_link8") == robot == load_urdf(path, tip="panda_hand_tcp")


def test_panda_without_tip_names_the_branch_and_the_tips() -> None:
    path = erd_path("panda_description/urdf/panda.urdf")
    with pytest.raises(ModelError) as err:
        load_urdf(path)
    assert err.value.file == str(path) and err.value.link == "panda_hand" and err.value.field == "tip"
    for tip in ("panda_leftfinger", "panda_rightfinger", "panda_hand_tcp"):
        assert tip in str(err.value)


def test_gim_engine_matches_pinocchio() -> None:
    try:
        from dynsimp.core.dynamics import gim
    except ImportError:  # pragma: no cover - the engine is developed alongside
        pytest.skip("dynsimp.core.dynamics.gim is not available")
    path = erd_path("ur_description/urdf/ur5_robot.urdf")
    robot = load_urdf(path)
    pin = pinocchio()
    model = pin.buildModelFromUrdf(str(path))
    rng = np.random.default_rng(11)
    for _ in range(5):
        q = rng.uniform(-2, 2, robot.dof)
        np.testing.assert_allclose(gim(robot, q), pin_dynamics(model, q)[0], rtol=1e-9, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# bad input: each error names the file, the link or joint, and the field

CHAIN = link("b") + joint("j", "continuous", "b", "c") + link("c")


def error_of(text: str, tip: str | None = None) -> ModelError:
    with pytest.raises(ModelError) as err:
        parse_urdf(text, file="bad.urdf", tip=tip)
    assert err.value.file == "bad.urdf" and str(err.value).startswith("bad.urdf: ")
    return err.value


def test_not_xml() -> None:
    assert "XML" in error_of("<robot name='x'><link></robot>").message


def test_not_a_robot() -> None:
    assert "<robot>" in error_of("<sdf><model/></sdf>").message


def test_load_names_the_path(tmp_path) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text("not xml")
    with pytest.raises(ModelError) as err:
        load_urdf(path)
    assert err.value.file == str(path)


@pytest.mark.parametrize(
    ("body", "link_name", "joint_name", "fld"),
    [
        ("<link/>" + CHAIN, None, None, "name"),
        (CHAIN + link("c"), "c", None, "name"),
        (CHAIN + '<joint type="fixed"><parent link="b"/><child link="c"/></joint>', None, None, "name"),
        (CHAIN + link("d") + joint("j", "fixed", "c", "d"), None, "j", "name"),
        (CHAIN + link("d") + joint("k", "fixed", "nowhere", "d"), None, "k", "parent"),
        (CHAIN + joint("k", "fixed", "c", "nowhere"), None, "k", "child"),
        (CHAIN + link("d") + '<joint name="k" type="fixed"><child link="d"/></joint>', None, "k", "parent"),
        (CHAIN + link("d") + joint("k", "fixed", "b", "c"), None, "k", "child"),
        (
            CHAIN + link("d") + link("e") + joint("k1", "fixed", "d", "e") + joint("k2", "fixed", "e", "d"),
            "d",
            "k2",
            "child",
        ),
        (CHAIN + link("d"), "d", None, "parent"),
        (CHAIN + link("d") + joint("k", "ball", "c", "d"), None, "k", "type"),
        (CHAIN + link("d") + '<joint name="k"><parent link="c"/><child link="d"/></joint>', None, "k", "type"),
    ],
    ids=[
        "link-no-name",
        "link-twice",
        "joint-no-name",
        "joint-twice",
        "unknown-parent",
        "unknown-child",
        "no-parent",
        "two-parents",
        "cycle",
        "two-roots",
        "unknown-type",
        "no-type",
    ],
)
def test_structure_errors(body: str, link_name: str | None, joint_name: str | None, fld: str) -> None:
    err = error_of(urdf(body))
    assert (err.link, err.joint, err.field) == (link_name, joint_name, fld)
    for name in (link_name, joint_name, fld):
        assert name is None or name in str(err)


@pytest.mark.parametrize(
    ("kind", "extra", "fld", "words"),
    [
        ("floating", "", "type", "floating joints are not supported"),
        ("planar", '<axis xyz="0 0 1"/>', "type", "planar joints are not supported"),
        ("prismatic", '<limit effort="1" velocity="1"/><mimic joint="j"/>', "mimic", "mimic joints are not supported"),
    ],
)
def test_unsupported_joints_on_the_chain(kind: str, extra: str, fld: str, words: str) -> None:
    err = error_of(urdf(CHAIN + link("d") + joint("k", kind, "c", "d", extra)))
    assert (err.joint, err.field) == ("k", fld) and words in err.message


def test_two_arms_without_tip() -> None:
    text = urdf(CHAIN + link("d") + joint("k", "prismatic", "b", "d", '<limit effort="1" velocity="1"/>'))
    err = error_of(text)
    assert (err.link, err.field) == ("b", "tip") and "tip= one of: c, d" in err.message
    assert parse_urdf(text, tip="d").joint_names == ("k",)


def test_no_moving_joint() -> None:
    err = error_of(urdf(link("b") + joint("f", "fixed", "b", "c") + link("c")))
    assert err.field == "joints" and "no moving joint" in err.message


def test_unexpanded_xacro_gets_a_hint() -> None:
    text = '<robot name="r" xmlns:xacro="http://wiki.ros.org/xacro"><xacro:include filename="arm.xacro"/></robot>'
    assert "xacro" in error_of(text).message


@pytest.mark.parametrize(
    ("tip", "words"),
    [("nowhere", "possible tips: c"), ("j", "'j' is a joint; its child link is 'c'"), ("b", "no moving joint")],
)
def test_bad_tip(tip: str, words: str) -> None:
    err = error_of(urdf(CHAIN), tip=tip)
    assert (err.link, err.field) == (tip, "tip") and words in err.message


@pytest.mark.parametrize(
    ("where", "element", "fld"),
    [
        ("joint", '<origin xyz="0 0 x"/>', "origin.xyz"),
        ("joint", '<origin rpy="0 0"/>', "origin.rpy"),
        ("joint", '<origin xyz="0 0 nan"/>', "origin.xyz"),
        ("joint", '<axis xyz="0 0 one"/>', "axis"),
        ("joint", '<axis xyz="0 0 0"/>', "axis"),
        ("joint", '<axis xyz="0 0 2"/>', "axis"),
        ("joint", '<axis xyz="0 0.5 0.5"/>', "axis"),
        ("joint", '<limit lower="-1" upper="one" effort="1" velocity="1"/>', "limit.upper"),
        ("joint", '<dynamics armature="lots"/>', "dynamics.armature"),
        ("joint", '<dynamics armature="-0.1"/>', "armature"),
        ("link", inertial(mass="heavy"), "inertial.mass"),
        ("link", inertial(xyz="0 0"), "inertial.origin.xyz"),
        ("link", inertial(inertia=INERTIA_111.replace('ixy="0"', 'ixy="0,1"')), "inertia.ixy"),
        ("link", inertial(inertia=INERTIA_111.replace('iyz="0"', "")), "inertia.iyz"),
        ("link", '<inertial><mass value="1"/></inertial>', "inertia"),
        ("link", f"<inertial>{INERTIA_111}</inertial>", "inertial.mass"),
        ("link", inertial(mass="-1"), "mass"),
        ("link", inertial(inertia=INERTIA_111.replace('izz="1"', 'izz="-1"')), "inertia"),
        ("link", inertial(inertia=INERTIA_111.replace('izz="1"', 'izz="3"')), "inertia"),
        ("link", inertial(mass="0"), "inertia"),
    ],
    ids=[
        "xyz-word",
        "rpy-count",
        "xyz-nan",
        "axis-word",
        "axis-zero",
        "axis-long",
        "axis-rounded",
        "limit",
        "armature-word",
        "armature-negative",
        "mass-word",
        "com-count",
        "ixy-comma",
        "iyz-missing",
        "no-inertia",
        "no-mass",
        "negative-mass",
        "not-psd",
        "triangle",
        "inertia-without-mass",
    ],
)
def test_field_errors(where: str, element: str, fld: str) -> None:
    if where == "joint":
        text = urdf(link("b") + joint("j", "revolute", "b", "c", element) + link("c"))
    else:
        text = urdf(link("b") + joint("j", "continuous", "b", "c") + link("c", element))
    err = error_of(text)
    assert err.field == fld and fld in str(err)
    assert (err.joint, err.link) == (("j", None) if where == "joint" else (None, "c"))


def test_bad_inertia_of_a_merged_link_names_that_link() -> None:
    text = urdf(CHAIN + joint("weld", "fixed", "c", "tool") + link("tool", inertial(mass="-2")))
    err = error_of(text)
    assert (err.link, err.field) == ("tool", "mass")


def _same_element(a: ET.Element, b: ET.Element) -> bool:
    """Same tag, attributes (as written) and children, whatever the indentation."""
    return (
        a.tag == b.tag
        and a.attrib == b.attrib
        and len(a) == len(b)
        and all(_same_element(x, y) for x, y in zip(a, b, strict=True))
    )


def _assert_close_inertial(a: Inertial, b: Inertial) -> None:
    assert a.mass == pytest.approx(b.mass, rel=1e-12)
    assert np.allclose(a.com, b.com, rtol=0, atol=1e-12)
    assert np.allclose(a.inertia, b.inertia, rtol=0, atol=1e-12)


def test_changed_design_is_written_back_into_its_own_document() -> None:
    """Only the changed bodies' inertial data moves; every link and joint of the file stays."""
    path = erd_path("panda_description/urdf/panda.urdf")
    robot = load_urdf(path, tip="panda_hand")
    inertials = [lk.inertial for lk in robot.links]
    inertials[2] = Inertial(inertials[2].mass, (0.01, -0.02, 0.05), (0.03, 0.02, 0.025, 0.001, 0.0, 0.0))
    inertials[6] = Inertial(inertials[6].mass + 0.5, (0.0, 0.0, 0.08), (0.02, 0.02, 0.01, 0.0, 0.0, 0.0))
    changed = robot.with_inertials(inertials)
    extra = ((4, "counterweight_a", Inertial(0.3, (0.1, 0.0, -0.05), (0.0,) * 6)),)
    text = to_urdf(changed, extra_bodies=extra)
    original, written = ET.parse(path).getroot(), ET.fromstring(text)
    names = {(e.tag, e.get("name")) for e in original if e.tag in ("link", "joint")}
    assert names | {("link", "counterweight_a"), ("joint", "counterweight_a_joint")} == {
        (e.tag, e.get("name")) for e in written if e.tag in ("link", "joint")
    }
    # bodies whose data did not change keep their elements as they were, number for number
    for name in ("panda_link1", "panda_link2", "panda_link4", "panda_link6"):
        before = original.find(f"link[@name='{name}']/inertial")
        after = written.find(f"link[@name='{name}']/inertial")
        assert _same_element(before, after)
    # the links welded by fixed joints into a changed body hand their data to its moving link;
    # the fingers, behind locked moving joints, are bodies of their own and keep theirs (issue 11)
    assert original.find("link[@name='panda_hand']/inertial") is not None
    assert written.find("link[@name='panda_hand']/inertial") is None
    for name in ("panda_leftfinger", "panda_rightfinger"):
        kept = written.find(f"link[@name='{name}']/inertial")
        assert _same_element(original.find(f"link[@name='{name}']/inertial"), kept)
    # reading it back gives the changed robot plus the counterweight, and Pinocchio agrees
    back = parse_urdf(text, tip="panda_hand")
    assert back.links[2].inertial == changed.links[2].inertial
    _assert_close_inertial(back.links[6].inertial, changed.links[6].inertial)
    w = Inertial(0.3, (0.1, 0.0, -0.05), (0.0,) * 6)
    c4 = changed.links[3].inertial
    mass = c4.mass + w.mass
    com = (np.asarray(c4.com) * c4.mass + np.asarray(w.com) * w.mass) / mass
    assert back.links[3].inertial.mass == pytest.approx(mass, rel=1e-14)
    assert np.allclose(back.links[3].inertial.com, com, atol=1e-14)
    pin = pinocchio()
    model = pin.buildModelFromXML(text)
    finger_ids = [model.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    model = pin.buildReducedModel(model, finger_ids, pin.neutral(model))
    assert_same_dynamics(back, model, np.random.default_rng(5), trials=5)
