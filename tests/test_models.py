"""The built-in arms: they load, their DH conventions are right, and their dynamics agree with Pinocchio.

The DH check is independent of dynsimp's placement code: the forward kinematics here is written
straight from the textbook formulas, with its own elementary rotations,

* standard (distal) DH:     frame_k = frame_{k-1} Rz(theta_k) Tz(b_k) Tx(a_k) Rx(alpha_k),
  joint k moves about/along z_{k-1}, link k's inertial data are in frame_k;
* modified (proximal) DH:   frame_k = frame_{k-1} Tx(a_{k-1}) Rx(alpha_{k-1}) Rz(theta_k) Tz(b_k),
  joint k moves about/along z_k, link k's inertial data are in frame_k,

and compared with Pinocchio's forward kinematics of the model built by ``pin_reference.pin_model``.
"""

from __future__ import annotations

import math
import os
import zlib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import dynsimp
from dynsimp import models
from dynsimp.model import DHRow, Inertial, Joint, Link, check_robot
from pin_reference import PinReference, pin_model
from random_robots import random_configuration, random_robot

BUILT_IN = ("saha3", "planar2r", "puma560", "stanford", "scara")
ROOT = Path(__file__).resolve().parent.parent


# ---------------------------------------------------------------------------------------------
# a tiny forward kinematics from the DH formulas (shares no code with dynsimp.model)


def Rz(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def Rx(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def Ry(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]])


def Tx(d):
    t = np.eye(4)
    t[0, 3] = d
    return t


def Tz(d):
    t = np.eye(4)
    t[2, 3] = d
    return t


def base_frame(robot):
    (x, y, z), (roll, pitch, yaw) = robot.base.xyz, robot.base.rpy
    t = Rz(yaw) @ Ry(pitch) @ Rx(roll)
    t[:3, 3] = (x, y, z)
    return t


def dh_kinematics(robot, q):
    """Per joint: (point on the axis, axis direction, link frame), all in the world frame."""
    frame = base_frame(robot)
    out = []
    for joint, qk in zip(robot.joints, q, strict=True):
        row = joint.dh
        theta, b = (row.theta + qk, row.b) if joint.is_revolute else (row.theta, row.b + qk)
        if robot.convention == "standard":
            axis_frame = frame  # joint k moves about z_{k-1}
            frame = frame @ Rz(theta) @ Tz(b) @ Tx(row.a) @ Rx(row.alpha)
        elif robot.convention == "modified":
            frame = frame @ Tx(row.a) @ Rx(row.alpha) @ Rz(theta) @ Tz(b)
            axis_frame = frame  # joint k moves about z_k
        else:
            raise AssertionError(robot.convention)
        out.append((axis_frame[:3, 3].copy(), axis_frame[:3, 2].copy(), frame.copy()))
    return out


def pin_kinematics(robot, q):
    """The same from Pinocchio: joint placement, axis and each link's mass centre in the world."""
    model = pin_model(robot)
    data = model.createData()
    pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
    out = []
    for k in range(1, model.njoints):
        oMi = data.oMi[k]
        axis = np.asarray(robot.placements[k - 1][1], dtype=float)  # the joint's own axis (z for DH)
        com = oMi.act(model.inertias[k].lever)
        out.append((oMi.translation.copy(), oMi.rotation @ axis, com))
    return out


def assert_same_line(p1, d1, p2, d2, tol=1e-12):
    """The two axis lines coincide: same direction, and each point lies on the other's line."""
    np.testing.assert_allclose(d1, d2, atol=tol)
    np.testing.assert_allclose(np.cross(p2 - p1, d1), 0.0, atol=tol)


def dh_robots():
    """The built-in DH arms and random DH chains of both conventions."""
    rng = np.random.default_rng(2024)
    robots = [models.get(n) for n in BUILT_IN]
    robots += [random_robot(rng, convention=c) for c in ("standard", "modified") for _ in range(15)]
    return robots


# ---------------------------------------------------------------------------------------------
# loading


@pytest.mark.parametrize("name", BUILT_IN)
def test_built_in_loads(name):
    robot = getattr(models, name)()
    assert robot.name == name
    assert robot is models.get(name)  # cached, immutable
    assert check_robot(robot) is robot
    assert robot.convention == "standard"
    assert name in models.names()


def test_architectures():
    expected = {"saha3": "RRR", "planar2r": "RR", "puma560": "RRRRRR", "stanford": "RRPRRR", "scara": "RRPR"}
    for name, kinds in expected.items():
        robot = models.get(name)
        assert "".join("R" if j.is_revolute else "P" for j in robot.joints) == kinds


@pytest.mark.parametrize("name", BUILT_IN)
def test_examples_are_relative_symlinks(name):
    link = ROOT / "examples" / f"{name}.yaml"
    assert link.is_symlink()
    assert os.readlink(link) == f"../src/dynsimp/models/data/{name}.yaml"
    assert link.resolve() == models.path(name).resolve()
    assert dynsimp.load(link) == models.get(name)


def test_every_number_is_explained():
    """The data files carry their documentation: a comment header, and the sources for PUMA/Stanford."""
    for name in BUILT_IN:
        text = models.path(name).read_text()
        assert text.startswith("#"), name
    puma = models.path("puma560").read_text()
    for needle in ("mdl_puma560.m", "Puma560.py", "Armstrong", "Corke and B. Armstrong-Helouvry", "CORRECTIONS"):
        assert needle in puma
    assert "mdl_stanford.m" in models.path("stanford").read_text()


# ---------------------------------------------------------------------------------------------
# the DH conventions, independently


@pytest.mark.parametrize("robot", dh_robots(), ids=lambda r: r.name)
def test_dh_forward_kinematics_matches_pinocchio(robot):
    rng = np.random.default_rng(zlib.crc32(robot.name.encode()))
    for q in random_configuration(rng, robot, count=4):
        mine, theirs = dh_kinematics(robot, q), pin_kinematics(robot, q)
        for (p, d, frame), (pp, pd, com), link in zip(mine, theirs, robot.links, strict=True):
            assert_same_line(p, d, pp, pd, tol=1e-11)
            if link.inertial.mass == 0:
                continue  # a massless link has no mass centre (Pinocchio keeps none)
            # the link's mass centre is expressed in frame_k (distal for standard, proximal for modified)
            expected_com = frame[:3, :3] @ np.asarray(link.inertial.com) + frame[:3, 3]
            np.testing.assert_allclose(com, expected_com, atol=1e-11)


def test_puma560_zero_pose():
    """At q = 0 the standard-DH PUMA is the toolbox's 'L' pose: upper arm along x0, forearm up z0."""
    frames = [f for _, _, f in dh_kinematics(models.puma560(), np.zeros(6))]
    np.testing.assert_allclose(frames[1][:3, 3], [0.4318, 0, 0], atol=1e-15)  # elbow
    np.testing.assert_allclose(frames[2][:3, 3], [0.4521, -0.15005, 0], atol=1e-15)  # a2 + a3, -d3 along y0
    np.testing.assert_allclose(frames[3][:3, 3], [0.4521, -0.15005, 0.4318], atol=1e-15)  # wrist centre, d4 up
    np.testing.assert_allclose(frames[5][:3, 3], frames[3][:3, 3], atol=1e-15)  # spherical wrist


# ---------------------------------------------------------------------------------------------
# modified and standard DH descriptions of the same arm


def to_modified(robot):
    """The same arm in modified DH: row k = (a_{k-1}, alpha_{k-1}, b_k, theta_k), inertia moved to frame_k.

    The standard link frame F_k = F_{k-1} Rz Tz Tx(a_k) Rx(alpha_k) and the modified one
    G_k = F_{k-1} Rz Tz differ by P_k = Tx(a_k) Rx(alpha_k): com_G = P_k com_F, I_G = R I_F R^T.
    """
    joints, links, prev = [], [], (0.0, 0.0)
    for joint, link in zip(robot.joints, robot.links, strict=True):
        row = joint.dh
        joints.append(
            Joint(
                joint.name,
                joint.type,
                dh=DHRow(prev[0], prev[1], row.b, row.theta),
                limits=joint.limits,
                armature=joint.armature,
            )
        )
        prev = (row.a, row.alpha)
        P = Tx(row.a) @ Rx(row.alpha)
        R = P[:3, :3]
        com = R @ np.asarray(link.inertial.com) + P[:3, 3]
        inertial = Inertial.from_tensor(link.inertial.mass, com, R @ link.inertial.tensor @ R.T)
        links.append(Link(link.name, inertial))
    return check_robot(robot.replace(joints=tuple(joints), links=tuple(links), convention="modified"))


@pytest.mark.parametrize("robot", [r for r in dh_robots() if r.convention == "standard"], ids=lambda r: r.name)
def test_modified_and_standard_give_the_same_gim(robot):
    modified = to_modified(robot)
    rng = np.random.default_rng(7)
    Q = random_configuration(rng, robot, count=20)
    M_std, M_mod = dynsimp.gim(robot, Q), dynsimp.gim(modified, Q)
    scale = np.abs(M_std).max()
    np.testing.assert_allclose(M_mod, M_std, rtol=0, atol=1e-12 * scale)
    g_std, g_mod = dynsimp.gravity_torques(robot, Q), dynsimp.gravity_torques(modified, Q)
    np.testing.assert_allclose(g_mod, g_std, rtol=0, atol=1e-12 * max(np.abs(g_std).max(), 1.0))


def test_modified_conversion_is_not_trivially_equal():
    """The check above can fail: dropping the inertia transfer changes the GIM."""
    robot = models.puma560()
    wrong = to_modified(robot).replace(links=robot.links)
    q = np.array([0.3, -0.4, 0.5, 0.6, -0.7, 0.8])
    assert not np.allclose(dynsimp.gim(wrong, q), dynsimp.gim(robot, q), atol=1e-6)


# ---------------------------------------------------------------------------------------------
# dynamics of the built-ins against Pinocchio


@pytest.mark.parametrize("name", BUILT_IN)
def test_gim_and_gravity_match_pinocchio(name):
    robot = models.get(name)
    ref = PinReference(robot)
    rng = np.random.default_rng(11)
    for q in random_configuration(rng, robot, count=25):
        M = dynsimp.gim(robot, q)
        np.testing.assert_allclose(M, ref.gim(q), rtol=0, atol=1e-10 * np.abs(M).max())
        g = dynsimp.gravity_torques(robot, q)
        np.testing.assert_allclose(g, ref.gravity(q), rtol=0, atol=1e-10 * max(np.abs(g).max(), 1.0))


def test_puma560_inverse_dynamics_matches_pinocchio():
    robot = models.puma560()
    ref = PinReference(robot)
    rng = np.random.default_rng(560)
    for _ in range(25):
        q, qd, qdd = (rng.uniform(-math.pi, math.pi, 6) for _ in range(3))
        tau = dynsimp.inverse_dynamics(robot, q, qd, qdd)
        np.testing.assert_allclose(tau, ref.rnea(q, qd, qdd), rtol=0, atol=1e-10 * np.abs(tau).max())


# ---------------------------------------------------------------------------------------------
# PUMA 560: the documented numbers and corrections


def test_puma560_armature_is_jm_g_squared():
    jm = [200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6]  # mdl_puma560.m, Jm
    gear = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686]  # mdl_puma560.m, G
    armature = [j.armature for j in models.puma560().joints]
    np.testing.assert_allclose(armature, [j * g**2 for j, g in zip(jm, gear, strict=True)], rtol=1e-12)


def test_puma560_limits_in_degrees():
    limits = [(j.limits.lower, j.limits.upper) for j in models.puma560().joints]
    expected = [(-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266)]
    np.testing.assert_allclose(np.degrees(limits), expected, rtol=1e-14)


def test_puma560_link3_correction_is_the_smallest():
    """izz of link 3 raised from 0.0125 to 0.086 - 0.066 = 0.020: the triangle inequality holds with equality."""
    ixx, iyy, izz = models.puma560().links[2].inertial.inertia[:3]
    assert (ixx, iyy) == (0.066, 0.086)
    assert izz == pytest.approx(iyy - ixx, rel=1e-12)


def test_puma560_link1_correction_changes_no_torque():
    """Link 1's added mass and transverse inertia (published: m = 0, I = (0, 0.35, 0)) do not enter the dynamics."""
    robot = models.puma560()
    inertial = robot.links[0].inertial
    assert inertial.inertia[1] == 0.35 and inertial.com == (0.0, 0.0, 0.0)
    others = [
        Inertial(5.0, (0.0, 0.3, 0.0), (0.3, 0.35, 0.3, 0.0, 0.0, 0.0)),  # heavier, centre elsewhere on the axis
        Inertial(0.01, (0.0, -0.2, 0.0), (0.2, 0.35, 0.15, 0.0, 0.0, 0.0)),
    ]
    rng = np.random.default_rng(1)
    q, qd, qdd = (rng.uniform(-2, 2, (10, 6)) for _ in range(3))
    tau = dynsimp.inverse_dynamics(robot, q, qd, qdd)
    M = dynsimp.gim(robot, q)
    for other in others:
        variant = robot.with_inertials([other, *(lk.inertial for lk in robot.links[1:])])
        np.testing.assert_allclose(dynsimp.inverse_dynamics(variant, q, qd, qdd), tau, rtol=0, atol=1e-12)
        np.testing.assert_allclose(dynsimp.gim(variant, q), M, rtol=0, atol=1e-12)
    # ...whereas a mass centre off the joint-1 axis would change it (the test can fail)
    off_axis = Inertial(5.0, (0.2, 0.0, 0.0), (0.175, 0.35, 0.175, 0.0, 0.0, 0.0))
    variant = robot.with_inertials([off_axis, *(lk.inertial for lk in robot.links[1:])])
    assert not np.allclose(dynsimp.gim(variant, q), M, atol=1e-6)


def test_docs_worked_example():
    """The three descriptions of planar2r in docs/models.md (standard, modified, urdf) are the same arm."""
    import re

    from dynsimp.io.modelfile import parse_model

    text = (ROOT / "docs" / "models.md").read_text()
    text = text[text.index("### Worked example") : text.index("## 3.")]
    blocks = [b for b in re.findall(r"```yaml\n(.*?)```", text, flags=re.S) if b.startswith("name: planar2r")]
    arms = [parse_model(b, file="docs/models.md") for b in blocks]
    assert sorted(a.convention for a in arms) == ["modified", "standard", "urdf"]
    reference = models.planar2r()
    Q = random_configuration(np.random.default_rng(3), reference, count=10)
    for arm in arms:
        np.testing.assert_allclose(dynsimp.gim(arm, Q), dynsimp.gim(reference, Q), rtol=0, atol=1e-14)
        np.testing.assert_allclose(dynsimp.gravity_torques(arm, Q), dynsimp.gravity_torques(reference, Q), atol=1e-12)
