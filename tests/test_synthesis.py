"""Simplification synthesis (dynsimp.synthesis.simplify), checked from the outside.

Expected values never come from the code under test:

* arms are *built* to meet a goal (a proof in the comments of each constructor), and the
  construction itself is confirmed with Pinocchio before dynsimp sees it;
* every design dynsimp calls feasible is written to URDF, loaded by Pinocchio's own URDF parser
  and swept over random configurations: GIM spread, Coriolis matrix, off-diagonal elements,
  gravity torques, and positive definiteness of the GIM (a link whose inertia about its own axis
  vanishes makes any goal "reachable" and is no design);
* impossible goals are backed by closed forms checked with Pinocchio (the mean of a coupling
  element over a turn, the second difference of a moment of inertia along a prismatic stroke,
  the weight carried by a prismatic joint along gravity).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest
import sympy

import dynsimp
from dynsimp import models
from dynsimp.model import DHRow, Inertial, Joint, Link, ModelError, Origin, Robot, check_robot, rot_x, rpy_matrix
from no_envelopes import simplify
from pin_reference import pin_config, pin_model
from random_robots import random_inertial, random_origin, random_unit_vector

CONF = 2000  # dynsimp's own verification; Pinocchio checks below use their own samples
TOL = 1e-8  # relative: spread / coupling / torque against the natural size
G = 9.81

# cvxpy warns when SCS (the fallback solver) is inaccurate; the verdicts are what is tested
pytestmark = pytest.mark.filterwarnings("ignore:Solution may be inaccurate")


# ---------------------------------------------------------------------------------------------
# Pinocchio helpers (independent engine)


def random_q(rng: np.random.Generator, types, count: int) -> np.ndarray:
    span = np.array([math.pi if t == "revolute" else 1.0 for t in types])
    return rng.uniform(-1.0, 1.0, (count, len(types))) * span


def pin_sweep(model: pin.Model, types, rng, count: int = 300):
    """GIM (N, n, n), Coriolis matrices (N, n, n) at rates in +-1 and gravity torques (N, n)."""
    data = model.createData()
    Ms, Cs, gs = [], [], []
    for q in random_q(rng, types, count):
        qc = pin_config(model, q)
        v = rng.uniform(-1.0, 1.0, len(types))
        M = pin.crba(model, data, qc).copy()
        Ms.append(np.triu(M) + np.triu(M, 1).T)
        Cs.append(pin.computeCoriolisMatrix(model, data, qc, v).copy())
        gs.append(pin.computeGeneralizedGravity(model, data, qc).copy())
    return np.array(Ms), np.array(Cs), np.array(gs)


def figures(model: pin.Model, types, total_mass: float, rng, count: int = 300) -> dict:
    """Relative figures of merit measured by Pinocchio."""
    M, C, g = pin_sweep(model, types, rng, count)
    n = len(types)
    scale = np.abs(np.diagonal(M, axis1=1, axis2=2)).max()
    off = M[:, ~np.eye(n, dtype=bool)] if n > 1 else np.zeros((len(M), 1))
    return {
        "spread": np.ptp(M, axis=0).max() / scale,
        "coriolis": np.abs(C).max() / scale,
        "offdiagonal": np.abs(off).max() / scale,
        "gravity": np.abs(g).max() / (G * total_mass * 1.0),  # weight of the arm at 1 m
        "min_eig": np.linalg.eigvalsh(M).min() / scale,
    }


def assert_meets(fig: dict, goal: str) -> None:
    words = goal.split(",")
    assert fig["min_eig"] > 1e-6, f"GIM (nearly) singular: a link has no inertia about its axis {fig}"
    if "invariant" in words or "decoupled" in words:
        assert fig["spread"] < TOL, fig
        assert fig["coriolis"] < TOL, fig
    if "decoupled" in words:
        assert fig["offdiagonal"] < TOL, fig
    if "balanced" in words:
        assert fig["gravity"] < TOL, fig


def total_mass(robot: Robot) -> float:
    return sum(lk.inertial.mass for lk in robot.links)


def written(robot: Robot, tmp_path, name: str):
    """Write with dynsimp, read back with Pinocchio's URDF parser (default gravity -9.81 z)."""
    path = tmp_path / f"{name}.urdf"
    dynsimp.save(robot, path)
    model = pin.buildModelFromUrdf(str(path))
    assert np.allclose(model.gravity.linear, robot.gravity)
    return path, model


def check_written_design(result, tmp_path, name: str, goal: str, rng) -> dict:
    """Pinocchio on the written URDF; returns its figures."""
    assert result.feasible, result.reason
    assert result.modified is not None
    path, model = written(result.modified, tmp_path, name)
    fig = figures(model, result.modified.joint_types, total_mass(result.modified), rng)
    assert_meets(fig, goal)
    check_kinematics_kept(result.original, path, model, rng)
    return fig


def check_kinematics_kept(original: Robot, path, model: pin.Model, rng) -> None:
    """The written URDF has the input's joints: names, types, limits, placements, axes."""
    back = dynsimp.load(path)
    check_robot(back)
    assert back.joint_names == original.joint_names
    assert back.link_names == original.link_names
    assert back.joint_types == original.joint_types
    for a, b in zip(original.joints, back.joints, strict=True):
        assert a.limits == b.limits
        assert a.armature == b.armature
    if original.convention == "urdf" and original.base.is_identity:
        for a, b in zip(original.joints, back.joints, strict=True):
            assert a.origin == b.origin
            assert a.axis == b.axis
    # any convention: Pinocchio's joint Jacobians (placements and axes) of the input vs the file
    ref = pin_model(original)
    rd, md = ref.createData(), model.createData()
    for q in random_q(rng, original.joint_types, 5):
        Jr = pin.computeJointJacobians(ref, rd, q)
        Jw = pin.computeJointJacobians(model, md, pin_config(model, q))
        assert np.allclose(Jr, Jw, atol=1e-12)
        for i in range(1, original.dof + 1):
            assert np.allclose(rd.oMi[i].translation, md.oMi[i].translation, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# arms that meet a goal by construction


def axisymmetric(mass: float, point, axis, rng, offset: float = 0.0) -> Inertial:
    """A body with its mass centre on the line ``point + s axis`` and an inertia tensor
    symmetric about that direction: transverse moment ``It``, axial ``Ia <= 2 It`` (triangle)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    it = float(rng.uniform(0.01, 0.05)) * mass
    ia = float(rng.uniform(0.2, 1.9)) * it
    tensor = it * (np.eye(3) - np.outer(a, a)) + ia * np.outer(a, a)
    return Inertial.from_tensor(mass, np.asarray(point, dtype=float) + offset * a, tensor)


def rr_intersecting(rng: np.random.Generator, convention: str) -> Robot:
    """Two revolute joints with orthogonal, intersecting axes (a shoulder), balanced and
    decoupled by construction.

    Link 2: mass centre at the intersection point P, inertia symmetric about axis 2. Its pose
    then changes with q2 only by a rotation about its own symmetry axis, so its inertia in the
    link-1 frame is constant: i_11 constant; i_21 = e2 . I2 e1 + m2 v2 . v1 with v2 = 0 (mass
    centre on axis 2) and I2 e1 = It e1 (e1 _|_ axis of symmetry), so i_21 = It e2.e1 = 0;
    i_22 = Ia. Gravity: link 2's mass centre P lies on both axes, link 1's on axis 1, so the
    weight of links 1..2 and of link 2 has no moment about either axis.
    """
    ez = np.array([0.0, 0.0, 1.0])
    m1, m2 = rng.uniform(0.5, 4.0, 2)
    body1 = random_inertial(rng)
    if convention == "urdf":
        e1 = np.array(random_unit_vector(rng))
        u = np.cross(e1, rng.normal(size=3))
        u /= np.linalg.norm(u)
        origin2 = Origin(tuple(float(v) for v in rng.uniform(-0.4, 0.4) * e1), random_origin(rng).rpy)
        a2 = rpy_matrix(origin2.rpy).T @ u  # axis 2 in its own frame, _|_ e1 in link-1 frame
        joints = (
            Joint("j1", "revolute", origin=random_origin(rng), axis=tuple(float(v) for v in e1)),
            Joint("j2", "revolute", origin=origin2, axis=tuple(float(v) for v in a2)),
        )
        axis1, p2, axis2 = e1, np.zeros(3), a2  # P is the origin of link 2's frame
    elif convention == "standard":
        # frame 2 (link 1) has its origin on axis 1 (a1 = 0) and z along axis 2; frame 3
        # (link 2) is on axis 2 (a2 = 0). Axis k-th in its distal frame: Rx(alpha)^T z.
        alpha1 = float(rng.choice([-1.0, 1.0])) * math.pi / 2
        alpha2 = float(rng.uniform(-math.pi, math.pi))
        joints = (
            Joint("j1", "revolute", dh=DHRow(0.0, alpha1, float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-3, 3)))),
            Joint("j2", "revolute", dh=DHRow(0.0, alpha2, float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-3, 3)))),
        )
        axis1, axis2 = rot_x(alpha1).T @ ez, rot_x(alpha2).T @ ez
        # P = origin of frame 2; frame 3's origin is b2 further along axis 2
        p2 = -joints[1].dh.b * axis2
    else:  # modified DH: link k's frame is on axis k, z along it; a1 = 0 makes axis 2 meet axis 1
        alpha1 = float(rng.choice([-1.0, 1.0])) * math.pi / 2
        row1 = DHRow(float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-3, 3)), float(rng.uniform(-0.5, 0.5)), 0.3)
        joints = (
            Joint("j1", "revolute", dh=row1),
            Joint("j2", "revolute", dh=DHRow(0.0, alpha1, float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-3, 3)))),
        )
        # the intersection point is the origin of frame 1; in frame 2 it is at -b2 along z
        axis1 = ez
        p2, axis2 = np.array([0.0, 0.0, -joints[1].dh.b]), ez
    # link 1: any inertia, mass centre anywhere on axis 1 (its frame's origin is on axis 1)
    link1 = Inertial.from_tensor(m1, float(rng.uniform(-0.3, 0.3)) * axis1, body1.tensor * m1 / body1.mass)
    link2 = axisymmetric(m2, p2, axis2, rng)
    robot = Robot(
        f"rr_{convention}",
        joints,
        (Link("l1", link1), Link("l2", link2)),
        convention=convention,
        # URDF: identity base, so that the written joint origins must equal the input's exactly
        base=Origin() if convention == "urdf" else random_origin(rng),
    )
    return check_robot(robot)


def cartesian(rng: np.random.Generator, prismatic: int, revolute: int) -> Robot:
    """``prismatic`` (1..3) mutually orthogonal prismatic joints, then ``revolute`` (0..2)
    coaxial revolute joints (URDF convention, random origins).

    Prismatic joints only translate, so i_ij of two of them is the mass beyond both times
    d_i . d_j = 0 (orthogonal directions). Each revolute link has its mass centre on the common
    axis and an inertia symmetric about it, so neither its mass centre nor its inertia tensor
    in the world changes with any joint angle: the GIM is constant. With one revolute joint it
    is diagonal too (v of its mass centre is zero, and there is no rotation for the prismatic
    joints to couple with); with two, i_nn-1 = Ia_n > 0 (parallel axes).
    """
    directions = np.linalg.qr(rng.normal(size=(3, 3)))[0].T  # rows: orthonormal directions
    joints, links = [], []
    world = np.eye(3)
    base = random_origin(rng)
    world = rpy_matrix(base.rpy)
    for k in range(prismatic):
        origin = random_origin(rng)
        world = world @ rpy_matrix(origin.rpy)
        axis = world.T @ directions[k]
        joints.append(Joint(f"p{k + 1}", "prismatic", origin=origin, axis=tuple(float(v) for v in axis)))
        links.append(Link(f"lp{k + 1}", random_inertial(rng)))
    e_world = np.array(random_unit_vector(rng))
    for k in range(revolute):
        if k == 0:
            origin = random_origin(rng)
        else:  # on the previous axis, any orientation
            previous_axis = np.asarray(joints[-1].axis)
            origin = Origin(tuple(float(v) for v in rng.uniform(-0.4, 0.4) * previous_axis), random_origin(rng).rpy)
        world = world @ rpy_matrix(origin.rpy)  # the revolute motion turns about e_world only
        axis = world.T @ e_world
        joints.append(Joint(f"r{k + 1}", "revolute", origin=origin, axis=tuple(float(v) for v in axis)))
        mass = float(rng.uniform(0.5, 3.0))
        links.append(Link(f"lr{k + 1}", axisymmetric(mass, np.zeros(3), axis, rng, float(rng.uniform(-0.3, 0.3)))))
    return check_robot(Robot(f"cart{prismatic}{revolute}", tuple(joints), tuple(links), base=base))


def perturbed(robot: Robot, rng: np.random.Generator) -> Robot:
    """Same kinematics and masses, random (physical) mass centres and inertia tensors."""
    inertials = []
    for link in robot.links:
        m = link.inertial.mass
        body = random_inertial(rng)
        inertials.append(Inertial.from_tensor(m, body.com, body.tensor * m / body.mass))
    return check_robot(robot.with_inertials(inertials))


# ---------------------------------------------------------------------------------------------
# 1. goals met by construction, then perturbed: simplify must restore them (Pinocchio checks)


@pytest.mark.parametrize("convention", ["urdf", "standard", "modified"])
@pytest.mark.parametrize("seed", [1, 2])
def test_shoulder_decoupled_balanced_by_construction(convention, seed, tmp_path):
    rng = np.random.default_rng(100 * seed + len(convention))
    arm = rr_intersecting(rng, convention)
    # the construction itself, checked independently of dynsimp
    assert_meets(figures(pin_model(arm), arm.joint_types, total_mass(arm), rng), "decoupled,balanced")
    bad = perturbed(arm, rng)
    fig = figures(pin_model(bad), bad.joint_types, total_mass(bad), rng)
    assert fig["spread"] > 1e-3 and fig["offdiagonal"] > 1e-3 and fig["gravity"] > 1e-3
    for goal in ("decoupled,balanced", "invariant"):
        result = simplify(bad, goal, configurations=CONF)
        check_written_design(result, tmp_path, f"{convention}_{goal.replace(',', '_')}", goal, rng)
        back = dynsimp.load(tmp_path / f"{convention}_{goal.replace(',', '_')}.urdf")
        for a, b in zip(bad.links, back.links, strict=True):
            assert b.inertial.mass == pytest.approx(a.inertial.mass, rel=1e-12)


@pytest.mark.parametrize(("prismatic", "revolute"), [(2, 0), (3, 0), (1, 1), (3, 1), (2, 2), (3, 2)])
def test_cartesian_arms(prismatic, revolute, tmp_path):
    rng = np.random.default_rng(10 * prismatic + revolute)
    arm = cartesian(rng, prismatic, revolute)
    goal = "decoupled" if revolute <= 1 else "invariant"
    assert_meets(figures(pin_model(arm), arm.joint_types, total_mass(arm), rng), goal)
    # already met: simplify changes nothing (the nearest design is the arm itself)
    same = simplify(arm, goal, configurations=CONF)
    assert same.feasible
    assert same.changes == []
    for a, b in zip(arm.links, same.modified.links, strict=True):
        assert np.allclose(a.inertial.com, b.inertial.com, atol=1e-6)
        # loose: see test_goal_already_met_keeps_the_design for the exact requirement
        assert np.abs(a.inertial.tensor - b.inertial.tensor).max() <= 1e-3 * np.abs(a.inertial.tensor).max()
    if revolute == 0:
        return  # prismatic links: any mass distribution is already decoupled
    bad = perturbed(arm, rng)
    assert figures(pin_model(bad), bad.joint_types, total_mass(bad), rng)["spread"] > 1e-3
    check_written_design(simplify(bad, goal, configurations=CONF), tmp_path, "cart", goal, rng)


def test_goal_already_met_keeps_the_design():
    rng = np.random.default_rng(32)
    arm = cartesian(rng, 3, 2)
    result = simplify(arm, "invariant", configurations=CONF)
    assert result.feasible
    for a, b in zip(arm.links, result.modified.links, strict=True):
        assert np.abs(a.inertial.tensor - b.inertial.tensor).max() <= 1e-8 * np.abs(a.inertial.tensor).max()


def test_cartesian_coaxial_pair_cannot_be_decoupled():
    rng = np.random.default_rng(5)
    arm = cartesian(rng, 2, 2)
    result = simplify(arm, "decoupled", configurations=CONF)
    assert result.feasible is False
    assert "parallel" in result.reason and "3" in result.reason and "4" in result.reason
    # independently: i_43 = the axial moment of link 4 about the common axis, the same at every q
    M, _, _ = pin_sweep(pin_model(arm), arm.joint_types, rng, 50)
    assert np.allclose(M[:, 3, 2], M[:, 3, 3]) and M[:, 3, 2].min() > 0


@pytest.mark.parametrize(
    ("name", "goal"),
    [
        ("planar2r", "invariant"),
        ("planar2r", "balanced"),
        ("planar2r", "invariant,balanced"),
        ("saha3", "invariant"),
        ("saha3", "balanced"),
        ("saha3", "invariant,balanced"),
    ],
)
def test_builtin_arms_perturbed(name, goal, tmp_path):
    rng = np.random.default_rng(sum(map(ord, name + goal)))
    arm = perturbed(getattr(models, name)(), rng)
    result = simplify(arm, goal, configurations=CONF)
    fig = check_written_design(result, tmp_path, name, goal, rng)
    before = figures(pin_model(arm), arm.joint_types, total_mass(arm), rng)
    assert before["spread" if "invariant" in goal else "gravity"] > 1e-3
    assert result.verification.configurations == CONF
    assert fig["min_eig"] > 1e-6


@pytest.mark.parametrize("seed", [0, 1])
def test_random_planar_3r_invariant(seed, tmp_path):
    rng = np.random.default_rng(seed)
    rows = [DHRow(float(rng.uniform(0.1, 0.6)), 0.0, 0.0, float(rng.uniform(-3, 3))) for _ in range(3)]
    links = []
    for k in range(3):
        body = random_inertial(rng)
        links.append(Link(f"l{k + 1}", body))
    arm = check_robot(
        Robot(
            "planar3r",
            tuple(Joint(f"j{k + 1}", "revolute", dh=row) for k, row in enumerate(rows)),
            tuple(links),
            convention="standard",
            gravity=(0.0, -9.81, 0.0),  # in the plane of motion (axes along z)
        )
    )
    # no gravity in the URDF: write a copy with the default gravity for Pinocchio; the GIM is
    # the same. Balance is also feasible (composite mass centres on the axes).
    for goal in ("invariant", "invariant,balanced"):
        result = simplify(arm, goal, configurations=CONF)
        assert result.feasible, result.reason
        mod = result.modified.replace(gravity=(0.0, 0.0, -9.81))
        model = pin_model(mod)
        model.gravity = pin.Motion(np.array([0.0, -9.81, 0.0]), np.zeros(3))
        fig = figures(model, mod.joint_types, total_mass(mod), rng)
        assert_meets(fig, goal)
        _, from_file = written(mod, tmp_path, f"p3_{goal.replace(',', '_')}")
        assert figures(from_file, mod.joint_types, total_mass(mod), rng)["spread"] < TOL


def test_saha3_decoupled_redistribute_parallel_axes():
    """Joints 2 and 3 are parallel: i_32 holds link 3's moment about axis 3 (see the planar 2R
    test for the closed form), so no real body decouples them."""
    result = simplify(models.saha3(), "decoupled", freedom="redistribute", configurations=CONF)
    assert result.feasible is False  # joints 2 and 3 are parallel
    assert "parallel" in result.reason


def test_saha3_decoupled_free_is_infeasible(tmp_path):
    rng = np.random.default_rng(4)
    result = simplify(models.saha3(), "decoupled", freedom="free", configurations=CONF)
    if result.feasible:  # show what was produced, measured by Pinocchio
        _, model = written(result.modified, tmp_path, "saha3_free")
        fig = figures(model, result.modified.joint_types, total_mass(result.modified), rng)
        assert fig["min_eig"] > 1e-6, f"singular GIM: {fig}"
    assert result.feasible is False
    assert "parallel" in result.reason


# ---------------------------------------------------------------------------------------------
# 2. impossible goals: the verdict, the reason, and an independent argument


def _random_bodies(rng, robot: Robot, count: int = 4):
    for _ in range(count):
        yield perturbed(robot, rng)


def test_planar2r_decoupled_parallel_axes():
    arm = models.planar2r()
    result = simplify(arm, "decoupled", configurations=CONF)
    assert result.feasible is False
    assert result.modified is None
    assert "parallel" in result.reason and "1" in result.reason and "2" in result.reason
    # independently: with parallel axes the mean of i_21 over a turn of q2 is link 2's moment of
    # inertia about axis 2 (the cos/sin q2 terms average out), > 0 for every real body
    rng = np.random.default_rng(0)
    q2 = np.linspace(0.0, 2 * math.pi, 64, endpoint=False)
    for robot in _random_bodies(rng, arm):
        model = pin_model(robot)
        data = model.createData()
        i21 = [pin.crba(model, data, np.array([0.3, a]))[0, 1] for a in q2]
        # closed form: I2 about axis 2 = izz of the central tensor + m2 * (distance of com to axis)^2
        link = robot.links[1].inertial
        # standard DH: link 2 frame is at the distal end, axis 2 at (-a2, 0, 0) along z
        d2 = (link.com[0] + robot.joints[1].dh.a) ** 2 + link.com[1] ** 2
        assert np.mean(i21) == pytest.approx(link.inertia[2] + link.mass * d2, rel=1e-9)
        assert np.mean(i21) > 0


def _slider_on_turntable(axis_z: bool) -> Robot:
    """Revolute about z, then a prismatic joint along z (axis_z) or along x (perpendicular)."""
    rng = np.random.default_rng(8)
    return check_robot(
        Robot(
            "rp",
            (
                Joint("j1", "revolute", origin=Origin((0.0, 0.0, 0.2))),
                Joint("j2", "prismatic", origin=Origin((0.1, 0.0, 0.3)), axis=(0.0, 0.0, 1.0) if axis_z else (1, 0, 0)),
            ),
            (Link("l1", random_inertial(rng)), Link("l2", random_inertial(rng))),
        )
    )


def test_prismatic_along_gravity_cannot_be_balanced():
    arm = _slider_on_turntable(axis_z=True)
    result = simplify(arm, "balanced", configurations=CONF)
    assert result.feasible is False
    assert "gravity" in result.reason and "2" in result.reason
    # independently: g_2 = m2 |g| at every q, whatever the mass distribution
    rng = np.random.default_rng(1)
    for robot in _random_bodies(rng, arm):
        _, _, g = pin_sweep(pin_model(robot), robot.joint_types, rng, 20)
        assert np.allclose(g[:, 1], robot.links[1].inertial.mass * G)


def test_prismatic_perpendicular_to_revolute_cannot_be_invariant():
    arm = _slider_on_turntable(axis_z=False)
    result = simplify(arm, "invariant", configurations=CONF)
    assert result.feasible is False
    assert "prismatic" in result.reason and "2" in result.reason and "i_11" in result.reason
    # independently: i_11(q2) = m2 * (distance of link 2's com from the z axis)^2 + const, and
    # the com moves along x with q2, so d^2 i_11 / d q2^2 = 2 m2 (> 0 for every real body)
    rng = np.random.default_rng(2)
    h = 0.1
    for robot in _random_bodies(rng, arm):
        model = pin_model(robot)
        data = model.createData()
        i11 = [pin.crba(model, data, np.array([0.7, s]))[0, 0] for s in (-h, 0.0, h)]
        second = (i11[0] - 2 * i11[1] + i11[2]) / h**2
        assert second == pytest.approx(2 * robot.links[1].inertial.mass, rel=1e-6)


def _twisted_rrr() -> Robot:
    """Joint 1 vertical, joint 2 horizontal, joint 3 twisted 0.6 rad from joint 2: e1 . e3
    changes with q2."""
    rng = np.random.default_rng(9)
    rows = (DHRow(0.0, math.pi / 2, 0.3, 0.0), DHRow(0.4, 0.6, 0.0, 0.0), DHRow(0.3, 0.0, 0.0, 0.0))
    return check_robot(
        Robot(
            "rrr_twisted",
            tuple(Joint(f"j{k + 1}", "revolute", dh=r) for k, r in enumerate(rows)),
            tuple(Link(f"l{k + 1}", random_inertial(rng)) for k in range(3)),
            convention="standard",
        )
    )


def test_twisted_rrr_angle_really_varies():
    arm = _twisted_rrr()
    rng = np.random.default_rng(3)
    model = pin_model(arm)
    data = model.createData()
    cosines = []
    for q in random_q(rng, arm.joint_types, 20):
        pin.forwardKinematics(model, data, q)
        # joint axes in the world: z of each joint frame (pin_model puts the DH z axis there)
        e1 = data.oMi[1].rotation @ np.array([0.0, 0.0, 1.0])
        e3 = data.oMi[3].rotation @ np.array([0.0, 0.0, 1.0])
        cosines.append(e1 @ e3)
    assert np.ptp(cosines) > 0.5  # closed form: e1 . e3 = -sin(0.6) cos(q2), range 2 sin 0.6
    # and i_31 varies for every real body tried
    for robot in _random_bodies(rng, arm):
        M, _, _ = pin_sweep(pin_model(robot), robot.joint_types, rng, 50)
        assert np.ptp(M[:, 2, 0]) > 1e-3 * np.abs(M[:, 2, 2]).max()


@pytest.mark.parametrize("goal", ["invariant", "decoupled"])
def test_twisted_rrr_infeasible(goal):
    result = simplify(_twisted_rrr(), goal, configurations=CONF)
    assert result.feasible is False
    assert "angle" in result.reason and "changes" in result.reason


# ---------------------------------------------------------------------------------------------
# 3. counterweights and free freedoms


def _bodies_added(inertial: Inertial, counterweights) -> Inertial:
    """Closed form: a body plus rigid bodies, each with its own central inertia (parallel-axis theorem)."""
    parts = [(inertial.mass, np.asarray(inertial.com), inertial.tensor)]
    parts += [(c.mass, np.asarray(c.position), c.inertial.tensor) for c in counterweights]
    m = sum(p[0] for p in parts)
    com = sum(p[0] * p[1] for p in parts) / m
    tensor = sum(I + mu * ((r - com) @ (r - com) * np.eye(3) - np.outer(r - com, r - com)) for mu, r, I in parts)
    return Inertial.from_tensor(m, com, tensor)


@pytest.mark.parametrize(("name", "goal"), [("planar2r", "balanced"), ("saha3", "invariant,balanced")])
def test_counterweights(name, goal, tmp_path):
    arm = getattr(models, name)()
    rng = np.random.default_rng(7)
    result = simplify(arm, goal, freedom="counterweights", configurations=CONF)
    check_written_design(result, tmp_path, f"cw_{name}", goal, rng)
    assert result.counterweights and all(c.mass > 0 for c in result.counterweights)
    assert result.added_mass == pytest.approx(sum(c.mass for c in result.counterweights), rel=1e-12)
    added = total_mass(result.modified) - total_mass(arm)
    assert added == pytest.approx(result.added_mass, rel=1e-6)
    assert result.to_dict()["added_mass"] == pytest.approx(added, rel=1e-6)
    for k, (a, b) in enumerate(zip(arm.links, result.modified.links, strict=True), start=1):
        mine = [c for c in result.counterweights if c.link == k]
        assert b.inertial.mass == pytest.approx(a.inertial.mass + sum(c.mass for c in mine), rel=1e-7)
        combined = _bodies_added(a.inertial, mine)
        assert np.allclose(combined.com, b.inertial.com, atol=1e-7)
        assert np.allclose(combined.tensor, b.inertial.tensor, atol=1e-7)
    # the original's own mass stays (counterweights only add)
    assert all(
        b.inertial.mass >= a.inertial.mass - 1e-12 for a, b in zip(arm.links, result.modified.links, strict=True)
    )


def test_counterweights_needed_only_when_goal_missed():
    """planar2r is unbalanced (Pinocchio): balancing it needs added mass. Its GIM is already
    invariant for a link-2 mass centre on axis 2; saha3 locked entirely cannot take any."""
    arm = models.planar2r()
    rng = np.random.default_rng(0)
    assert figures(pin_model(arm), arm.joint_types, total_mass(arm), rng)["gravity"] > 1e-2
    assert simplify(arm, "balanced", freedom="counterweights", configurations=CONF).added_mass > 0.1
    locked = simplify(models.saha3(), "balanced", freedom="counterweights", lock=["1", "2", "3"], configurations=CONF)
    assert locked.feasible is False and locked.counterweights == [] and locked.added_mass == 0.0


@pytest.mark.parametrize("goal", ["invariant", "balanced"])
def test_free_masses(goal, tmp_path):
    rng = np.random.default_rng(11)
    arm = perturbed(models.saha3(), rng)
    result = simplify(arm, goal, freedom="free", configurations=CONF)
    check_written_design(result, tmp_path, f"free_{goal}", goal, rng)
    assert all(lk.inertial.mass > 0 for lk in result.modified.links)


# ---------------------------------------------------------------------------------------------
# 4. lock


def test_lock_keeps_locked_links_exactly():
    rng = np.random.default_rng(12)
    arm = perturbed(models.saha3(), rng)
    for lock in (["1"], ["link1"], [1]):
        result = simplify(arm, "invariant", lock=lock, configurations=CONF)
        assert result.feasible, result.reason
        kept = result.modified.links[0].inertial
        assert kept.mass == arm.links[0].inertial.mass
        assert np.allclose(kept.com, arm.links[0].inertial.com, rtol=1e-14, atol=0)
        assert np.allclose(kept.inertia, arm.links[0].inertial.inertia, rtol=1e-13, atol=1e-18)
        assert not [c for c in result.changes if c["link"] == 1]
        assert_meets(figures(pin_model(result.modified), arm.joint_types, total_mass(arm), rng), "invariant")


def test_lock_is_bit_exact():
    arm = perturbed(models.saha3(), np.random.default_rng(12))
    result = simplify(arm, "invariant", lock=["1"], configurations=CONF)
    assert result.modified.links[0].inertial == arm.links[0].inertial


def test_lock_the_link_that_must_change_makes_it_infeasible():
    # planar 2R: i_11 constant needs link 2's mass centre on axis 2 (the cos q2 term of i_11 is
    # 2 a1 * first moment of link 2 about axis 2); the original's is not, so locking link 2 fails
    arm = models.planar2r()
    result = simplify(arm, "invariant", lock=["forearm"], configurations=CONF)
    assert result.feasible is False and result.reason
    assert simplify(arm, "invariant", lock=["upper_arm"], configurations=CONF).feasible


@pytest.mark.parametrize("bad", ["nonsense", "0", "4", "link9"])
def test_lock_bad_name(bad):
    with pytest.raises(ModelError, match="lock"):
        simplify(models.saha3(), "invariant", lock=[bad], configurations=CONF)


def test_bad_goal_and_freedom():
    with pytest.raises(ValueError, match="goal"):
        simplify(models.saha3(), "nonsense", configurations=CONF)
    with pytest.raises(ValueError, match="freedom"):
        simplify(models.saha3(), "invariant", freedom="magic", configurations=CONF)


# ---------------------------------------------------------------------------------------------
# 5. best effort


def test_best_effort_reduces_coupling(tmp_path):
    arm = models.planar2r()
    plain = simplify(arm, "decoupled", configurations=CONF)
    assert plain.modified is None
    result = simplify(arm, "decoupled", best_effort=True, configurations=CONF)
    assert result.feasible is False and result.reason
    assert result.modified is not None
    assert result.verification.max_offdiagonal <= result.verification_before.max_offdiagonal
    assert result.verification.max_gim_spread <= result.verification_before.max_gim_spread + 1e-12
    # the same, measured by Pinocchio on the written URDF
    rng = np.random.default_rng(0)
    _, model = written(result.modified, tmp_path, "best")
    after = figures(model, arm.joint_types, total_mass(arm), rng)
    before = figures(pin_model(arm), arm.joint_types, total_mass(arm), rng)
    assert after["offdiagonal"] <= before["offdiagonal"] * (1 + 1e-9)
    assert after["min_eig"] > 1e-6
    for a, b in zip(arm.links, result.modified.links, strict=True):
        assert b.inertial.mass == pytest.approx(a.inertial.mass, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# 6. to_dict and the conditions


def _check_schema(data: dict) -> None:
    assert set(data) >= {
        "goal",
        "freedom",
        "feasible",
        "reason",
        "conditions",
        "alternatives",
        "changes",
        "added_mass",
        "verification",
        "output",
    }
    assert isinstance(data["goal"], list) and all(isinstance(g, str) for g in data["goal"])
    assert isinstance(data["freedom"], str)
    assert isinstance(data["feasible"], bool)
    assert isinstance(data["reason"], str)
    assert data["feasible"] or data["reason"]
    if data.get("structural"):  # ruled out by the kinematics: the symbolic conditions are not computed
        assert data["conditions"] is None and data["alternatives"] is None
        return
    for c in data["conditions"]:
        assert set(c) >= {"equation", "latex", "kind"}
        assert isinstance(c["equation"], str) and isinstance(c["latex"], str)
        assert c["kind"] in ("inertial", "kinematic")
    # the default scope: one analysis, no alternatives; "full": the alternatives too
    assert data["conditions_scope"] in ("goal", "full")
    assert (data["alternatives"] is None) == (data["conditions_scope"] == "goal")
    for alt in data["alternatives"] or []:
        assert isinstance(alt, list) and all("equation" in c for c in alt)
    for ch in data["changes"]:
        assert isinstance(ch["link"], int) and ch["link"] >= 1
        assert isinstance(ch["parameter"], str)
        assert isinstance(ch["from"], float) and isinstance(ch["to"], float)
    assert isinstance(data["added_mass"], float)
    v = data["verification"]
    assert set(v) >= {"configurations", "max_gim_spread", "max_coriolis", "max_offdiagonal", "max_gravity"}
    assert isinstance(v["configurations"], int)
    assert all(isinstance(v[k], float) for k in v if k != "configurations")
    assert data["output"] is None or isinstance(data["output"], str)
    json.loads(json.dumps(data))  # plain JSON types only


def _values(robot: Robot) -> dict[str, float]:
    out = {}
    for k, link in enumerate(robot.links, start=1):
        i = link.inertial
        out[f"m{k}"] = i.mass
        for axis, c in zip("xyz", i.com, strict=True):
            out[f"c{k}{axis}"] = c
        for key, v in zip(("xx", "yy", "zz", "xy", "xz", "yz"), i.inertia, strict=True):
            out[f"I{k}{key}"] = v
    return out


def _relative_residuals(conditions: list[dict], robot: Robot) -> list[float]:
    """|lhs| of each condition over its natural size: every term evaluated with each mass at the
    arm's total mass M, each mass-centre coordinate at 1 m and each inertia at M * 1 m^2."""
    values = _values(robot)
    big = total_mass(robot)
    natural = {name: big if name[0] == "m" else 1.0 if name[0] == "c" else big for name in values}
    found = []
    for c in conditions:
        equation = sympy.sympify(c["equation"])  # the whole string parses, as issue 4 asks
        assert isinstance(equation, sympy.Eq) and equation.rhs == 0
        expr = equation.lhs
        assert {s.name for s in expr.free_symbols} <= set(values)
        subs = {sympy.Symbol(k): v for k, v in values.items()}
        unit = {sympy.Symbol(k): v for k, v in natural.items()}
        terms = sympy.Add.make_args(sympy.expand(expr))
        size = sum(abs(float(t.subs(unit))) for t in terms)
        found.append(abs(float(expr.subs(subs))) / size)
    return found


@pytest.mark.parametrize(
    ("name", "goal", "freedom"),
    [
        ("planar2r", "invariant", "redistribute"),
        ("planar2r", "balanced", "redistribute"),
        ("saha3", "invariant", "redistribute"),
        ("saha3", "invariant,balanced", "free"),
        ("planar2r", "balanced", "counterweights"),
    ],
)
def test_to_dict_and_conditions(name, goal, freedom):
    arm = getattr(models, name)()
    result = simplify(arm, goal, freedom=freedom, configurations=CONF)
    data = result.to_dict(output="x.urdf", conditions="full")
    _check_schema(data)
    assert data["conditions_scope"] == "full" and isinstance(data["alternatives"], list)
    assert data["output"] == "x.urdf" and result.to_dict()["output"] is None
    assert data["goal"] == goal.split(",") and data["freedom"] == freedom
    assert data["feasible"] is True and data["verification"]["configurations"] == CONF
    assert data["conditions"], "a goal the original misses must come with conditions"
    before = _relative_residuals(data["conditions"], arm)
    after = _relative_residuals(data["conditions"], result.modified)
    assert max(before) > 1e-4, before
    assert max(after) < 1e-7, after
    # the changes list the numbers that moved, from the original to the modified design
    moved = {(c["link"], c["parameter"]): (c["from"], c["to"]) for c in data["changes"]}
    assert moved
    for (k, parameter), (old, new) in moved.items():
        a, b = arm.links[k - 1].inertial, result.modified.links[k - 1].inertial

        def pick(i: Inertial, parameter=parameter):
            if parameter == "mass":
                return i.mass
            group, key = parameter.split(".")
            return (
                i.com["xyz".index(key)]
                if group == "com"
                else i.inertia[("ixx", "iyy", "izz", "ixy", "ixz", "iyz").index(key)]
            )

        assert old == pytest.approx(pick(a), abs=1e-12) and new == pytest.approx(pick(b), abs=1e-12)


def test_to_dict_infeasible():
    result = simplify(models.planar2r(), "decoupled,balanced", configurations=CONF)
    data = result.to_dict()
    _check_schema(data)
    assert data["feasible"] is False and data["reason"]
    assert data["changes"] == [] and data["added_mass"] == 0.0
    assert data["goal"] == ["invariant", "decoupled", "balanced"]
    # the conditions (JSON null: the kinematics rules the goal out; the attribute computes them)
    # still parse, and the original violates at least one of them
    assert data["structural"] and data["conditions"] is None
    assert max(_relative_residuals(result.conditions, models.planar2r())) > 1e-4


def test_counterweights_are_written_as_links_of_the_original_urdf(tmp_path):
    """UR5, balanced by counterweights: the written file is the original document plus one
    link per counterweight (a rigid body: one per link), and Pinocchio finds it balanced."""
    import xml.etree.ElementTree as ET

    from robot_data import erd_path

    path = erd_path("ur_description/urdf/ur5_robot.urdf")
    arm = dynsimp.load(path)
    result = simplify(arm, "balanced", freedom="counterweights", configurations=CONF)
    assert result.feasible and result.counterweights
    out = tmp_path / "ur5_balanced.urdf"
    result.save(out)
    before = {(e.tag, e.get("name")) for e in ET.parse(path).getroot() if e.tag in ("link", "joint")}
    after = {(e.tag, e.get("name")) for e in ET.parse(out).getroot() if e.tag in ("link", "joint")}
    assert before <= after and len(after - before) == 2 * len(result.counterweights)
    model = pin.buildModelFromUrdf(str(out))
    fig = figures(model, arm.joint_types, total_mass(arm) + result.added_mass, np.random.default_rng(3))
    assert_meets(fig, "balanced")
    with pytest.raises(FileExistsError):
        result.save(out)


def test_partial_locks_keep_those_numbers():
    """``LINK.mass``, ``LINK.com``, ``LINK.inertia``: exactly those numbers survive the design."""
    arm = models.saha3()
    kept_mass = simplify(arm, "invariant", freedom="free", lock=["1.mass"], configurations=CONF)
    assert kept_mass.feasible
    assert kept_mass.modified.links[0].inertial.mass == arm.links[0].inertial.mass
    assert any(c["link"] == 2 and c["parameter"] == "mass" for c in kept_mass.changes)  # others may change
    # i_32 needs link 3's mass centre on the joint-3 axis (its cos q3 coefficient is m3 a2 (c3x + a3)),
    # which the original does not have: locking it makes the goal impossible, and the reason says so
    assert arm.links[2].inertial.com[0] != -arm.joints[2].dh.a
    stuck = simplify(arm, "invariant", freedom="free", lock=["link3.com"], configurations=CONF)
    assert not stuck.feasible and "com of link3 locked" in stuck.reason
    # keeping link 1's central inertia and mass centre costs nothing here: link 1 is on the base axis
    shaped = simplify(arm, "invariant", lock=["1.inertia"], configurations=CONF)
    assert shaped.feasible
    assert shaped.modified.links[0].inertial.com == arm.links[0].inertial.com
    assert shaped.modified.links[0].inertial.inertia == arm.links[0].inertial.inertia
    with pytest.raises(ModelError, match="lock"):
        simplify(arm, "invariant", lock=["2.colour"], configurations=CONF)
