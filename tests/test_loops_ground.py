"""Loops on the ground link, the closed-form assembly of four-bars, and rigid-motion invariance.

The textbook four-bar (ground pivots ``O2 = (0, 0)`` and ``O4 = (a, 0)``, crank ``b``, coupler
``c``, rocker ``d``) is written as a chain crank -> coupler -> rocker whose far end closes on the
ground (``link_b: base``). References, none of them dynsimp's kinematics:

* its passive angles by the law of cosines in the triangle ``B, C, O4`` written here, and
  Freudenstein's equation ``K1 cos(phi) - K2 cos(theta2) + K3 = cos(theta2 - phi)`` of the joint
  values;
* Pinocchio 4 (CRBA on its constraint Jacobian's null space; ``constraintDynamics``) with the
  loop closing on its universe joint; MuJoCo's ``mj_fullM`` on the null space of ``efc_J`` for the
  MJCF file with ``connect`` to the world body or to a site on a body fixed to the world;
* rigid motions: a loop turned as a whole (a yawing column, the whole arm on a moved base) must
  assemble to the same passive angles, with the same reduced GIM, and with the gravity torques
  of the unmoved arm under the gravity vector turned back.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

import dynsimp
from dynsimp import models
from dynsimp.cli import app
from dynsimp.loops import ClosedLoopRobot
from dynsimp.model import ModelError, Origin
from loop_robots import random_loop_arm, three_loop_palletizer
from pin_loops import PinLoops
from test_mjcf import mujoco_reduced_gim

A, B, C, D = 0.6, 0.2, 0.55, 0.45  # ground, crank, coupler, rocker (m): Grashof crank-rocker
RODS = {  # link: (mass, com x, length); inertia of a rod of radius 2 cm
    "crank": (0.5, 0.1, B),
    "coupler": (1.1, 0.3, C),
    "rocker": (0.8, 0.2, D),
}


def rod_inertia(mass: float, length: float, r: float = 0.02) -> tuple[float, float]:
    return mass * r * r / 2, mass * (3 * r * r + length * length) / 12


def triangle(theta2: np.ndarray, branch: int) -> tuple[np.ndarray, np.ndarray]:
    """Absolute coupler angle theta3 and the absolute angle of C -> O4 by the law of cosines."""
    bx, by = B * np.cos(theta2), B * np.sin(theta2)
    ex, ey = A - bx, -by
    e = np.hypot(ex, ey)
    theta3 = np.arctan2(ey, ex) + branch * np.arccos((C * C + e * e - D * D) / (2 * C * e))
    cx, cy = bx + C * np.cos(theta3), by + C * np.sin(theta3)
    return theta3, np.arctan2(-cy, A - cx)


def joint_values(theta2, branch: int) -> np.ndarray:
    theta2 = np.asarray(theta2, dtype=float)
    theta3, theta4 = triangle(theta2, branch)
    return np.stack([theta2, theta3 - theta2, theta4 - theta3], axis=-1)


def listed(values) -> str:
    return ", ".join(repr(float(v)) for v in values)


def fourbar_text(branch: int = 1, theta2: float = 1.0, link_b: str = "base") -> str:
    ref = joint_values(np.array(theta2), branch)
    joints = []
    for (name, parent, x), link in zip(
        (("crank", "base", 0.0), ("coupler_joint", None, B), ("rocker_joint", None, C)), RODS, strict=True
    ):
        m, c, length = RODS[link]
        ixx, iyy = rod_inertia(m, length)
        where = f"parent: {parent}, " if parent else ""
        joints.append(
            f"  - {{name: {name}, {where}type: revolute, origin: {{xyz: [{x}, 0, 0]}}, axis: [0, 0, 1],\n"
            f"     link: {{name: {link}, mass: {m}, com: [{c}, 0, 0],\n"
            f"            inertia: {{ixx: {ixx!r}, iyy: {iyy!r}, izz: {iyy!r}, ixy: 0, ixz: 0, iyz: 0}}}}}}"
        )
    point_b = "[0, 0, 0]" if link_b != "base" else f"[{A}, 0, 0]"
    return (
        "name: fourbar_ground\nconvention: urdf\ngravity: [0, -9.81, 0]\njoints:\n"
        + "\n".join(joints)
        + f"\nloops:\n  - {{name: ground, type: revolute, link_a: rocker, point_a: [{D}, 0, 0],"
        f" link_b: {link_b}, point_b: {point_b}, axis: [0, 0, 1]}}\n"
        "actuated: [crank]\n"
        f"reference: [{listed(ref)}]\n"
    )


def fourbar(tmp_path, branch: int = 1) -> ClosedLoopRobot:
    path = tmp_path / f"fourbar{branch}.yaml"
    path.write_text(fourbar_text(branch))
    return dynsimp.load(path)


def rel(actual, expected, floor=1e-3) -> float:
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    return float(np.abs(actual - expected).max() / max(np.abs(expected).max(), floor))


def wrap(x):
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


# ---------------------------------------------------------------------------------------------
# the four-bar on the ground: model file, Pinocchio, the closed form


@pytest.mark.parametrize("branch", [1, -1])
def test_ground_fourbar_matches_pinocchio(tmp_path, branch):
    arm = fourbar(tmp_path, branch)
    assert arm.loops[0].link_b == "base" and arm.dof == 1
    pin_ref = PinLoops(arm)
    theta2 = 1.0 + np.linspace(-3.0, 3.0, 13)[:, None]  # the crank turns fully
    Q = arm.assemble(theta2)
    Mr = dynsimp.gim(arm, theta2)
    rng = np.random.default_rng(1)
    qd, tau = rng.normal(size=theta2.shape), rng.normal(size=theta2.shape)
    qdd = dynsimp.forward_dynamics(arm, theta2, qd, tau)
    G = arm.velocity_map(Q)
    for s in range(len(theta2)):
        assert rel(Mr[s], pin_ref.reduced_gim(Q[s])) < 1e-10
        full = np.zeros(3)
        full[arm.active_index] = tau[s]
        assert rel(qdd[s], pin_ref.accelerations(Q[s], G[s] @ qd[s], full)[arm.active_index]) < 1e-6
    # and written back: the loop still closes on the base
    dynsimp.save(arm, tmp_path / "again.yaml")
    assert dynsimp.load(tmp_path / "again.yaml") == arm


@pytest.mark.parametrize("branch", [1, -1])
def test_closed_form_matches_newton_law_of_cosines_and_freudenstein(tmp_path, branch):
    arm = fourbar(tmp_path, branch)
    solution = arm.closed_form
    assert solution is not None and [s.serial for s in solution.steps] == [True]
    theta2 = 1.0 + np.random.default_rng(2).uniform(-3.0, 3.0, (300, 1))
    closed, newton = arm.assemble(theta2, method="closed-form"), arm.assemble(theta2, method="newton")
    assert np.abs(closed - newton).max() < 1e-12
    assert np.abs(wrap(closed - joint_values(theta2[:, 0], branch))).max() < 1e-12
    phi = closed.sum(axis=1) + np.pi  # the rocker's angle, from O4 towards C
    k1, k2, k3 = A / B, A / D, (A * A + B * B - C * C + D * D) / (2 * B * D)
    t2 = theta2[:, 0]
    assert np.abs(k1 * np.cos(phi) - k2 * np.cos(t2) + k3 - np.cos(t2 - phi)).max() < 1e-12
    # the other branch is the mirror image: not what this reference chose
    other = joint_values(t2, -branch)
    assert np.abs(wrap(closed - other)).max() > 0.1


def random_arms():
    rng = np.random.default_rng(17)
    return [random_loop_arm(rng, parallelogram=False, column=bool(i % 2)) for i in range(6)]


@pytest.mark.parametrize("arm", random_arms(), ids=lambda a: f"fourbar_dof{a.dof}")
def test_closed_form_matches_newton_on_both_branches(arm):
    """Split four-bar drives (one unknown joint on each branch), and the same arms assembled on
    the other branch (their reference: the closed form's mirror solution at the reference)."""
    solution = arm.closed_form
    assert solution is not None and [s.serial for s in solution.steps] == [False]
    mirrored = solution.solve(np.array([arm.reference]), [-solution.steps[0].branch])[0]
    other = ClosedLoopRobot(arm.name, arm.tree, arm.loops, arm.actuated, tuple(mirrored))
    assert other.closed_form.steps[0].branch == -solution.steps[0].branch
    rng = np.random.default_rng(3)
    for robot in (arm, other):  # the mirror branch may reach less far
        Qa = robot.reference_actuated + rng.uniform(-0.1, 0.1, (200, robot.dof))
        closed, newton = robot.assemble(Qa, method="closed-form"), robot.assemble(Qa, method="newton")
        assert np.abs(closed - newton).max() < 1e-12
        assert np.abs(robot.closure.residual(closed)).max() < 1e-12
    assert np.abs(wrap(np.asarray(other.reference) - arm.reference)[arm.passive_index]).max() > 0.05


def test_three_loop_palletizer_closed_form_and_pinocchio():
    arm = three_loop_palletizer()
    assert arm.tree.dof == 9 and arm.dof == 3
    assert [arm.loops[s.loop].name for s in arm.closed_form.steps] == ["elbow_drive", "level_upper", "level_lower"]
    Qa = arm.reference_actuated + np.random.default_rng(4).uniform(-0.4, 0.4, (100, 3))
    closed, newton = arm.assemble(Qa), arm.assemble(Qa, method="newton")
    assert np.abs(closed - newton).max() < 1e-12
    names = arm.tree.joint_names
    # the level-keeping parallelograms keep the flange at the column's orientation
    pitch = closed[:, [names.index(j) for j in ("shoulder", "elbow", "wrist")]].sum(axis=1)
    assert np.abs(wrap(pitch)).max() < 1e-12
    pin_ref = PinLoops(arm)
    Mr = dynsimp.gim(arm, Qa[:4])
    for s in range(4):
        assert rel(Mr[s], pin_ref.reduced_gim(closed[s])) < 1e-9


# ---------------------------------------------------------------------------------------------
# rigid-motion invariance


def with_gravity(arm: ClosedLoopRobot, gravity) -> ClosedLoopRobot:
    from dataclasses import replace

    tree = replace(arm.tree, gravity=tuple(float(g) for g in gravity))
    return ClosedLoopRobot(arm.name, tree, arm.loops, arm.actuated, arm.reference)


def check_yaw_invariance(arm: ClosedLoopRobot, yaws: np.ndarray, rest: np.ndarray, method: str) -> None:
    """``arm``'s first joint is the yaw (at the world origin): yawing assembles the same passive
    joints and the same reduced GIM; gravity torques are those at the reference yaw with the
    gravity vector turned back by the yaw."""
    k = arm.tree.joint_names.index(arm.actuated[0])
    assert k == 0 and arm.tree.joints[0].origin.is_identity
    yaw0 = arm.reference_actuated[0]
    Qa = np.column_stack([yaws, np.repeat(rest[None, :], len(yaws), axis=0)])
    Q0 = np.r_[yaw0, rest][None, :]
    Q = arm.assemble(Qa, method=method)
    still = arm.assemble(Q0, method=method)[0]
    assert np.abs(Q[:, 1:] - still[1:]).max() < 1e-12
    M = dynsimp.gim(arm, Qa)
    assert rel(M, np.broadcast_to(dynsimp.gim(arm, Q0[0]), M.shape)) < 1e-12
    axis = np.asarray(arm.tree.joints[0].axis, dtype=float)
    axis /= np.linalg.norm(axis)
    g = dynsimp.gravity_torques(arm, Qa)
    for s, yaw in enumerate(yaws):
        back = Rotation.from_rotvec(-(yaw - yaw0) * axis).as_matrix() @ np.asarray(arm.gravity)
        assert rel(g[s], dynsimp.gravity_torques(with_gravity(arm, back), Q0[0])) < 1e-11


YAWS = np.linspace(-2.2 * math.tau, 2.2 * math.tau, 23)  # full turns, both signs


@pytest.mark.parametrize("method", ["newton", "closed-form"])
def test_fourbar_on_a_yawing_column_through_full_turns(method):
    rng = np.random.default_rng(5)
    for _ in range(3):
        arm = random_loop_arm(rng, parallelogram=False, column=True)
        check_yaw_invariance(arm, YAWS, arm.reference_actuated[1:] + rng.uniform(-0.2, 0.2, 2), method)


@pytest.mark.parametrize("method", ["newton", "closed-form"])
def test_palletizers_at_every_yaw(method):
    for arm in (models.palletizer(), three_loop_palletizer()):
        check_yaw_invariance(arm, YAWS, arm.reference_actuated[1:] + np.array([-0.3, 0.2]), method)
    arm = models.palletizer()
    q = arm.assemble([-3.0, 1.2, 2.8], method=method)  # refused before: a yaw of more than pi/2
    assert np.allclose(q[1:], arm.assemble([0.0, 1.2, 2.8], method=method)[1:], atol=1e-12)


def moved(arm: ClosedLoopRobot, base: Origin) -> ClosedLoopRobot:
    from dataclasses import replace

    return ClosedLoopRobot(arm.name, replace(arm.tree, base=base), arm.loops, arm.actuated, arm.reference)


@pytest.mark.parametrize("method", ["newton", "closed-form"])
def test_whole_arm_on_a_moved_base(tmp_path, method):
    """Every arm (loops on the ground included) on a base turned and shifted anywhere: the same
    assembly and reduced GIM; gravity as the unmoved arm's under the gravity turned into the base."""
    rng = np.random.default_rng(6)
    for arm in (fourbar(tmp_path), models.fivebar(), three_loop_palletizer()):
        Qa = arm.reference_actuated + rng.uniform(-0.4, 0.4, (20, arm.dof))
        for _ in range(3):
            T = Origin(tuple(rng.uniform(-1, 1, 3)), tuple(rng.uniform(-math.pi, math.pi, 3)))
            there = moved(arm, Origin.from_matrix(T.matrix @ arm.tree.base.matrix))
            assert np.abs(there.assemble(Qa, method=method) - arm.assemble(Qa, method=method)).max() < 1e-12
            assert rel(dynsimp.gim(there, Qa), dynsimp.gim(arm, Qa)) < 1e-12
            R = T.matrix[:3, :3]
            expected = dynsimp.gravity_torques(with_gravity(arm, R.T @ np.asarray(arm.gravity)), Qa)
            assert rel(dynsimp.gravity_torques(there, Qa), expected) < 1e-11


@pytest.mark.parametrize("method", ["newton", "closed-form"])
def test_true_dead_centre_refused_at_every_yaw(method):
    """A parallelogram on a yawing column flattens where the crank lines up with the upper arm
    (their angles in the arm's plane equal, mod pi); driven across it, refused at any yaw."""
    rng = np.random.default_rng(7)
    arm = random_loop_arm(rng, parallelogram=True, column=True)
    names = arm.tree.joint_names
    shoulder, crank = (arm.reference[names.index(j)] for j in ("shoulder", "crank_motor"))
    assert 0.1 < crank - shoulder < math.pi - 0.1  # the reference is between two dead centres
    for yaw in (-math.tau - 1.0, -2.5, 0.0, 2.5, math.tau + 1.0):
        arm.assemble([yaw, shoulder, shoulder + 0.05], method=method)  # just before: fine
        with pytest.raises(ModelError, match="passes a singularity of the closure"):
            arm.assemble([yaw, shoulder, shoulder - 0.2], method=method)


def test_palletizer_dead_centre_on_the_path_is_true():
    """``gim palletizer --q -3.0,0.3,0.2`` asks for crank - shoulder = -0.1 rad from the
    reference's +90 deg: every path crosses crank = shoulder, where the tie rod lies along the
    upper arm (a true dead centre); refused there, at the last step, not at a quarter turn."""
    arm = models.palletizer()
    for method in ("newton", "closed-form"):
        with pytest.raises(ModelError, match=r"between actuated coordinates \[-2\.75, .*\] and \[-3\.0, 0\.3, 0\.2\]"):
            arm.assemble([-3.0, 0.3, 0.2], method=method)
    runner = CliRunner()
    result = runner.invoke(app, ["gim", "palletizer", "--q", "-3.0,0.3,0.4"])
    assert result.exit_code == 0, result.output
    result = runner.invoke(app, ["gim", "palletizer", "--q", "-3.0,0.3,0.2"])
    assert result.exit_code == 2 and "dead centre" in result.output


# ---------------------------------------------------------------------------------------------
# other descriptions of a loop on the ground


def fourbar_mjcf(connect: str, branch: int = 1) -> str:
    # The bodies are written assembled (each turned by its reference angle, the joint's ref the same
    # angle): MuJoCo's compiler takes body2's point of a body connect at qpos0, so the file's own
    # configuration must close the loop; MuJoCo's qpos is then the joint angle itself.
    ref = joint_values(np.array(1.0), branch)
    bodies = ""
    joints_and_links = zip((("crank", 0.0), ("coupler_joint", B), ("rocker_joint", C)), RODS, strict=True)
    for ((name, x), link), angle in zip(joints_and_links, np.ravel(ref), strict=True):
        m, c, length = RODS[link]
        ixx, iyy = rod_inertia(m, length)
        site = f'<site name="tip" pos="{D} 0 0"/>' if link == "rocker" else ""
        quat = f"{float(np.cos(angle / 2))!r} 0 0 {float(np.sin(angle / 2))!r}"
        bodies += (
            f'<body name="{link}" pos="{x} 0 0" quat="{quat}">'
            f'<joint name="{name}" type="hinge" axis="0 0 1" ref="{float(angle)!r}"/>'
            f'<inertial pos="{c} 0 0" mass="{m}" diaginertia="{ixx!r} {iyy!r} {iyy!r}"/>{site}'
        )
    return (
        '<mujoco model="fourbar_ground"><compiler angle="radian"/><option gravity="0 -9.81 0"/><worldbody>'
        f'<body name="frame" pos="{A / 2} 0 0"><site name="pivot" pos="{A / 2} 0 0"/></body>'
        + bodies
        + "</body></body></body></worldbody>"
        f"<equality>{connect}</equality>"
        '<actuator><motor joint="crank"/></actuator>'
        f'<keyframe><key qpos="{listed(ref).replace(",", "")}"/></keyframe></mujoco>'
    )


CONNECTS = {
    "body2 world": f'<connect name="ground" body1="rocker" body2="world" anchor="{D} 0 0"/>',
    "site on a world-fixed body": '<connect name="ground" site1="tip" site2="pivot"/>',
    "body1 world": f'<connect name="ground" body1="world" body2="rocker" anchor="{A} 0 0"/>',
    "body1 world-fixed": f'<connect name="ground" body1="frame" body2="rocker" anchor="{A / 2} 0 0"/>',
}


@pytest.mark.parametrize("how", list(CONNECTS))
def test_ground_fourbar_from_mjcf(tmp_path, how):
    text = fourbar_mjcf(CONNECTS[how])
    (tmp_path / "fourbar.xml").write_text(text)
    arm = dynsimp.load(tmp_path / "fourbar.xml")
    assert "world" in (arm.loops[0].link_a, arm.loops[0].link_b)
    theta2 = 1.0 + np.linspace(-2.5, 2.5, 7)[:, None]
    Mr = dynsimp.gim(arm, theta2)
    reference = fourbar(tmp_path)  # the model file's four-bar, checked against Pinocchio above
    assert rel(Mr, dynsimp.gim(reference, theta2)) < 1e-12
    assert rel(dynsimp.gravity_torques(arm, theta2), dynsimp.gravity_torques(reference, theta2)) < 1e-12
    dynsimp.save(arm, tmp_path / "fourbar.yaml")  # a model file whose loop closes on "world"
    assert rel(dynsimp.gim(dynsimp.load(tmp_path / "fourbar.yaml"), theta2), Mr) < 1e-12
    for q, M in zip(arm.assemble(theta2), Mr, strict=True):
        assert rel(M, mujoco_reduced_gim(text, q, arm.active_index)) < 1e-9


def test_ground_fourbar_from_a_urdf_tree(tmp_path):
    """The loop closes on the URDF's root link, on a link welded to it, or on ``base``."""
    links = '<link name="ground"/><link name="pivot_frame"/>'
    joints = (
        '<joint name="fix" type="fixed"><parent link="ground"/><child link="pivot_frame"/>'
        f'<origin xyz="{A} 0 0"/></joint>'
    )
    parent = "ground"
    for (name, x), link in zip((("crank", 0.0), ("coupler_joint", B), ("rocker_joint", C)), RODS, strict=True):
        m, c, length = RODS[link]
        ixx, iyy = rod_inertia(m, length)
        links += (
            f'<link name="{link}"><inertial><origin xyz="{c} 0 0"/><mass value="{m}"/>'
            f'<inertia ixx="{ixx!r}" iyy="{iyy!r}" izz="{iyy!r}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        )
        joints += (
            f'<joint name="{name}" type="continuous"><parent link="{parent}"/><child link="{link}"/>'
            f'<origin xyz="{x} 0 0"/><axis xyz="0 0 1"/></joint>'
        )
        parent = link
    (tmp_path / "fourbar.urdf").write_text(f'<robot name="fourbar">{links}{joints}</robot>')
    reference = fourbar(tmp_path)
    theta2 = 1.0 + np.linspace(-2.5, 2.5, 7)[:, None]
    ref = joint_values(np.array(1.0), 1)
    for link_b, point_b in (("ground", f"[{A}, 0, 0]"), ("pivot_frame", "[0, 0, 0]"), ("base", f"[{A}, 0, 0]")):
        (tmp_path / "arm.yaml").write_text(
            "urdf: fourbar.urdf\ngravity: [0, -9.81, 0]\n"
            f"loops:\n  - {{name: ground, type: revolute, link_a: rocker, point_a: [{D}, 0, 0], link_b: {link_b},"
            f" point_b: {point_b}, axis: [0, 0, 1]}}\n"
            f"actuated: [crank]\nreference: [{listed(ref)}]\n"
        )
        arm = dynsimp.load(tmp_path / "arm.yaml")
        assert rel(dynsimp.gim(arm, theta2), dynsimp.gim(reference, theta2)) < 1e-12, link_b


def test_ground_loop_errors(tmp_path):
    text = fourbar_text()
    cases = {
        "link_a: rocker": ("link_a: base", "loop ground: both ends are on the fixed base"),
        "link_b: base": ("link_b: basement", "loop ground: no link named 'basement'"),
        f"point_b: [{A}, 0, 0]": ("point_b: [0.7, 0, 0]", "loop ground does not close"),
    }
    for old, (new, message) in cases.items():
        assert old in text, old
        bad = tmp_path / "bad.yaml"
        bad.write_text(text.replace(old, new))
        result = CliRunner().invoke(app, ["gim", str(bad)])
        assert result.exit_code == 2, result.output
        assert message in result.output and result.output.startswith("dynsimp: error:"), result.output
