"""The price of a design (dynsimp.synthesis.price), checked against Pinocchio.

* peak and RMS torques: Pinocchio's RNEA on the same reference motion, for the original (a
  model built by tests/pin_reference.py) and the design (the written URDF read by Pinocchio's
  own parser, counterweight links included);
* the reference motion: its velocities and accelerations against finite differences of its
  positions, its end points against 10% and 90% of each joint's range;
* reflected inertia: Pinocchio's CRBA diagonal over the same sampled configurations;
* masses: summed from the written URDF's links by Pinocchio;
* the motion's pace: its speeds and accelerations (finite differences) against the joints' limits;
* effort limits and payload capacity: Pinocchio's RNEA with the payload added as a point mass, on
  saha3 and UR5, and a one-joint arm whose torque is written in closed form here.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pinocchio as pin
import pytest
from typer.testing import CliRunner

from dynsimp import models
from dynsimp.cli import app
from dynsimp.model import DHRow, Inertial, Joint, Limits, Link, Robot
from dynsimp.synthesis.price import REFERENCE_DURATION, design_price, reference_motion
from dynsimp.synthesis.requirements import sample_configurations
from no_envelopes import simplify
from pin_reference import PinReference, pin_config, pin_model
from robot_data import erd_path

CONF = 300
pytestmark = pytest.mark.filterwarnings("ignore:Solution may be inaccurate")


def pin_torques(model: pin.Model, motion) -> np.ndarray:
    data = model.createData()
    states = zip(motion.q, motion.qd, motion.qdd, strict=True)
    return np.array([pin.rnea(model, data, pin_config(model, q), v, a) for q, v, a in states])


def time_weighted_rms(t, tau):
    """sqrt((1/T) * integral of tau^2 dt) on uniform samples: the trapezoid rule written out."""
    dt, T = t[1] - t[0], t[-1] - t[0]
    squares = tau**2
    return np.sqrt((squares.sum(axis=0) - 0.5 * (squares[0] + squares[-1])) * dt / T)


def with_pin_payload(model: pin.Model, robot, mass: float, position) -> pin.Model:
    """A copy of ``model`` (built by pin_model from ``robot``) with a point mass on the last
    body, at ``position`` in the robot's last link frame (placed through the robot's placements)."""
    model = pin.Model(model)
    post = robot.placements[-1][2]
    point = post[:3, :3] @ np.asarray(position, dtype=float) + post[:3, 3]
    model.appendBodyToJoint(model.njoints - 1, pin.Inertia(mass, point, np.zeros((3, 3))), pin.SE3.Identity())
    return model


def test_reference_motion_is_consistent_and_documented():
    arm = models.puma560()
    motion = reference_motion(arm, samples=2001)
    assert motion.duration == pytest.approx(REFERENCE_DURATION)
    dt = motion.t[1] - motion.t[0]
    # derivatives by central differences of the positions (second order in dt); the jerk
    # changes sign at the turn (sample 1000), where the difference is only first order
    inner = np.r_[1:999, 1002:2000]
    for x, dx in ((motion.q, motion.qd), (motion.qd, motion.qdd)):
        assert np.allclose(np.gradient(x, dt, axis=0)[inner], dx[inner], atol=1e-4 * np.abs(dx).max())
    for k, joint in enumerate(arm.joints):
        low = joint.limits.lower if joint.limits.lower is not None else -math.pi
        high = joint.limits.upper if joint.limits.upper is not None else math.pi
        assert motion.q[0, k] == pytest.approx(low + 0.1 * (high - low))
        assert motion.q[:, k].max() == pytest.approx(low + 0.9 * (high - low))
        assert motion.q[-1, k] == pytest.approx(motion.q[0, k])
    assert np.allclose(motion.qd[[0, 1000, -1]], 0.0) and np.allclose(motion.qdd[[0, 1000, -1]], 0.0)


@pytest.mark.parametrize(("speed", "accel"), [(None, None), (0.5, None), (None, 3.0), (4.0, 3.0)])
def test_reference_motion_is_as_fast_as_the_limits_allow(speed, accel):
    arm = models.saha3()  # velocity limit 2 rad/s on every joint
    motion = reference_motion(arm, samples=4001, max_speed=speed, max_accel=accel)
    dt = motion.t[1] - motion.t[0]
    rate = np.gradient(motion.q, dt, axis=0)  # by finite differences, not the profile's formula
    accel_fd = np.gradient(rate, dt, axis=0)
    v_limit = 2.0 if speed is None else speed
    assert np.abs(rate).max() <= v_limit * (1 + 1e-5)
    if accel is not None:
        assert np.abs(accel_fd[2:-2]).max() <= accel * (1 + 1e-3)
    # the fastest such motion: some joint reaches one of its limits
    reached = [np.abs(rate).max() / v_limit] + ([np.abs(accel_fd[2:-2]).max() / accel] if accel else [])
    assert max(reached) == pytest.approx(1.0, rel=2e-3)
    assert motion.speed_limit == (v_limit,) * 3 and motion.accel_limit == (accel,) * 3
    np.testing.assert_allclose(motion.peak_speed, np.abs(rate).max(axis=0), rtol=1e-5)


def test_reference_motion_of_ur5_is_within_its_velocity_limits():
    from dynsimp import load

    arm = load(str(erd_path("ur_description/urdf/ur5_robot.urdf")), tip="tool0")
    limits = np.array([j.limits.velocity for j in arm.joints])
    motion = reference_motion(arm, samples=2001)
    rate = np.gradient(motion.q, motion.t[1] - motion.t[0], axis=0)
    assert (np.abs(rate).max(axis=0) <= limits * (1 + 1e-5)).all()
    assert (np.abs(rate).max(axis=0) / limits).max() == pytest.approx(1.0, rel=1e-4)
    price = design_price(arm, arm, configurations=50)
    model = pin.buildModelFromUrdf(str(erd_path("ur_description/urdf/ur5_robot.urdf")))
    tau = pin_torques(model, price.motion)
    effort = np.array([model.effortLimit[model.joints[k].idx_v] for k in range(1, model.njoints)])
    np.testing.assert_allclose(price.effort_limit, effort)
    np.testing.assert_allclose(price.peak_to_limit(0), np.abs(tau).max(axis=0) / effort, rtol=1e-8)
    assert price.within_limits(0) == bool((np.abs(tau).max(axis=0) <= effort).all())


@pytest.mark.parametrize(("name", "goal", "freedom"), [("saha3", "invariant", "redistribute"),
                                                       ("puma560", "balanced", "counterweights")])
def test_price_matches_pinocchio(name, goal, freedom, tmp_path):
    arm = getattr(models, name)()
    result = simplify(arm, goal, freedom=freedom, configurations=CONF)
    assert result.feasible
    price = result.price
    assert price is result.price  # computed once
    path = tmp_path / "design.urdf"
    result.save(path)
    design = pin.buildModelFromUrdf(str(path))
    design.armature = np.array([j.armature for j in arm.joints])  # URDF has no armature (puma560 has)
    motion = reference_motion(arm)
    before = pin_torques(PinReference(arm).model, motion)
    after = pin_torques(design, motion)
    for tau, peak, rms in ((before, *(p[0] for p in (price.peak_torque, price.rms_torque))),
                           (after, *(p[1] for p in (price.peak_torque, price.rms_torque)))):
        size = np.abs(tau).max()
        assert np.allclose(peak, np.abs(tau).max(axis=0), atol=1e-9 * size)
        assert np.allclose(rms, time_weighted_rms(motion.t, tau), atol=1e-9 * size)
    # the design really changed the torques (the comparison above can tell them apart)
    assert np.abs(before - after).max() > 1e-3 * np.abs(before).max()
    # masses from the written URDF (counterweights are links of their own there)
    design_mass = sum(inertia.mass for inertia in design.inertias)
    assert price.total_mass[1] == pytest.approx(design_mass, rel=1e-9)
    assert price.total_mass[0] == pytest.approx(sum(lk.inertial.mass for lk in arm.links), rel=1e-12)
    assert price.added_mass == pytest.approx(design_mass - price.total_mass[0], abs=1e-9 * design_mass)
    if freedom == "counterweights":
        assert price.added_mass > 0


def test_reflected_inertia_and_gravity_match_pinocchio(tmp_path):
    arm = models.saha3()
    result = simplify(arm, "invariant", configurations=CONF)
    path = tmp_path / "design.urdf"
    result.save(path)
    design = pin.buildModelFromUrdf(str(path))
    design.armature = np.array([j.armature for j in arm.joints])
    Q = sample_configurations(arm, CONF, np.random.default_rng(1))  # the verification's states
    for model, ranges, gravity in ((PinReference(arm).model, *(p[0] for p in (result.price.reflected_inertia,
                                                                              result.price.max_gravity))),
                                   (design, *(p[1] for p in (result.price.reflected_inertia,
                                                             result.price.max_gravity)))):
        data = model.createData()
        diag = np.array([np.diag(pin.crba(model, data, pin_config(model, q))) for q in Q])
        g = np.array([pin.computeGeneralizedGravity(model, data, pin_config(model, q)) for q in Q])
        assert np.allclose(ranges[:, 0], diag.min(axis=0), rtol=1e-10)
        assert np.allclose(ranges[:, 1], diag.max(axis=0), rtol=1e-10)
        assert gravity == pytest.approx(np.abs(g).max(), rel=1e-10)
    after = result.price.reflected_inertia[1]
    assert np.allclose(after[:, 0], after[:, 1], rtol=1e-8)  # an invariant design: constant i_jj
    before = result.price.reflected_inertia[0]
    assert (before[:, 1] - before[:, 0]).max() > 1e-3 * before.max()


def test_price_without_a_design():
    result = simplify(models.planar2r(), "decoupled", configurations=CONF)
    assert not result.feasible and result.modified is None
    data = result.to_dict()["price"]
    assert data["total_mass"][1] is None and data["reflected_inertia"]["after"] is None
    assert data["reference_motion"]["peak_torque"]["after"] is None
    assert len(data["reference_motion"]["peak_torque"]["before"]) == 2


def test_price_json_schema_and_figure(tmp_path):
    out = tmp_path / "saha3.urdf"
    res = CliRunner().invoke(
        app, ["simplify", "saha3", "--goal", "invariant", "--no-envelope", "--out", str(out), "--json"]
    )
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    price = data["price"]
    assert set(price) == {"total_mass", "added_mass", "reflected_inertia", "max_gravity", "reference_motion",
                          "effort_limit", "peak_to_limit", "within_limits", "payload_capacity", "torque_ratio",
                          "springs"}
    assert price["springs"] == {"before": None, "after": None}  # saha3 has none
    assert set(price["reference_motion"]) == {"duration", "peak_speed", "speed_limit", "accel_limit",
                                              "peak_torque", "rms_torque"}
    assert len(price["reflected_inertia"]["before"]) == 3 and len(price["reflected_inertia"]["after"][0]) == 2
    # saha3: 2 rad/s on every joint; joint 1 sweeps 80% of +-170 deg: 2 x 15/8 x 4.747 / 2 s
    stroke = 0.8 * 2 * math.radians(170)
    assert price["reference_motion"]["duration"] == pytest.approx(2 * 15 / 8 * stroke / 2.0, rel=1e-4)
    assert max(price["reference_motion"]["peak_speed"]) == pytest.approx(2.0, rel=1e-9)
    assert price["effort_limit"] == [60.0, 60.0, 30.0]
    assert price["within_limits"] == {"before": True, "after": True}
    before, after = (price["reference_motion"]["peak_torque"][k] for k in ("before", "after"))
    assert price["torque_ratio"]["peak"] == pytest.approx([a / b for a, b in zip(after, before, strict=True)])
    assert price["peak_to_limit"]["after"] == pytest.approx([a / e for a, e in zip(after, [60, 60, 30], strict=True)])
    assert price["payload_capacity"]["before"] > 0 and price["payload_capacity"]["position"] == [0.0, 0.0, 0.0]
    figure = tmp_path / "saha3-torques.png"
    assert data["price_figure"] == str(figure)
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # a second run does not overwrite the figure without --force
    out.unlink()
    res = CliRunner().invoke(app, ["simplify", "saha3", "--goal", "invariant", "--no-envelope", "--out", str(out)])
    assert res.exit_code == 2 and "torques.png exists" in res.output
    table = CliRunner().invoke(app, ["simplify", "saha3", "--goal", "invariant", "--no-envelope"])
    assert "the price" in table.output and "peak | RMS torque" in table.output


def test_design_price_is_the_same_for_the_same_robot():
    arm = models.saha3()
    price = design_price(arm, arm, configurations=50)
    assert np.array_equal(price.peak_torque[0], price.peak_torque[1])
    assert price.added_mass == 0.0


@pytest.mark.parametrize("name", ["saha3", "puma560"])
def test_payload_capacity_matches_pinocchio_with_the_payload_added(name):
    arm = getattr(models, name)()
    if name == "puma560":  # Corke's PUMA has no effort limits here: give it some
        efforts = [250, 300, 150, 20, 20, 20]
        arm = arm.replace(joints=tuple(
            dataclasses.replace(j, limits=Limits(j.limits.lower, j.limits.upper, j.limits.velocity, e))
            for j, e in zip(arm.joints, efforts, strict=True)))
    position = (0.0, 0.0, 0.05)
    price = design_price(arm, arm, configurations=50, payload_position=position)
    capacity = price.payload_capacity[0]
    assert capacity is not None and 0 < capacity < math.inf
    effort = np.array(price.effort_limit, dtype=float)
    model = pin_model(arm)

    def peak_over_limit(mass):
        tau = pin_torques(with_pin_payload(model, arm, mass, position), price.motion)
        return (np.abs(tau).max(axis=0) / effort).max()

    assert peak_over_limit(0.0) < 1.0
    assert peak_over_limit(capacity) == pytest.approx(1.0, rel=1e-9)  # a joint exactly at its limit
    assert peak_over_limit(capacity * 1.01) > 1.0


def one_joint_arm(effort: float, m0=2.0, c=0.3, L=0.5, I0=0.02) -> Robot:
    """A link on one revolute joint with a horizontal axis (gravity along -y, the axis z):
    mass ``m0`` at ``c`` from the axis, inertia ``I0`` about its centre; the link frame (standard
    DH, a = L) has its origin at ``L`` from the axis, where the payload goes."""
    joint = Joint("j1", "revolute", dh=DHRow(a=L, alpha=0.0, b=0.0), limits=Limits(-1.0, 1.0, 1.5, effort))
    link = Link("l1", Inertial(m0, (c - L, 0.0, 0.0), (I0, I0, I0, 0.0, 0.0, 0.0)))
    return Robot("pendulum", (joint,), (link,), convention="standard", gravity=(0.0, -9.81, 0.0))


def test_payload_capacity_of_a_one_joint_arm_in_closed_form():
    m0, c, L, I0, g, effort = 2.0, 0.3, 0.5, 0.02, 9.81, 12.0
    arm = one_joint_arm(effort, m0, c, L, I0)
    price = design_price(arm, None, configurations=50)
    motion = price.motion
    # the stroke is 80% of [-1, 1]; at 1.5 rad/s the minimum-jerk half takes 15/8 x 1.6 / 1.5 s
    assert motion.duration == pytest.approx(2 * 15 / 8 * 1.6 / 1.5)
    q, qdd = motion.q[:, 0], motion.qdd[:, 0]

    def tau(mu):  # Lagrange: (I0 + m0 c^2 + mu L^2) qdd + (m0 c + mu L) g cos q
        return (I0 + m0 * c**2 + mu * L**2) * qdd + (m0 * c + mu * L) * g * np.cos(q)

    np.testing.assert_allclose(price.torques[0][:, 0], tau(0.0), rtol=1e-12, atol=1e-12)
    assert price.peak_to_limit(0)[0] == pytest.approx(np.abs(tau(0.0)).max() / effort)
    low, high = 0.0, 100.0  # bisection on "every sample within the limit"
    for _ in range(200):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if np.abs(tau(mid)).max() <= effort else (low, mid)
    assert price.payload_capacity[0] == pytest.approx(low, rel=1e-12)
    # 12 N m holds about (12 / 9.81 - 0.6) / 0.5 = 1.25 kg statically; the motion takes some of it
    assert 0.5 < low < (effort / g - m0 * c) / L
    assert price.within_limits(0) is True
    weak = design_price(one_joint_arm(5.0, m0, c, L, I0), None, configurations=50)  # 5 < m0 c g = 5.9
    assert weak.within_limits(0) is False and weak.payload_capacity[0] is None
    assert weak.to_dict()["within_limits"] == {"before": False, "after": None}


def test_an_arm_over_its_effort_limits_is_flagged_in_the_terminal():
    fast = CliRunner().invoke(app, ["simplify", "saha3", "--goal", "invariant", "--no-envelope",
                                    "--max-joint-speed", "20"])
    assert fast.exit_code == 0, fast.output
    assert "over its effort limits" in fast.output and "the original" in fast.output
    data = json.loads(CliRunner().invoke(app, ["simplify", "saha3", "--goal", "invariant", "--no-envelope",
                                               "--max-joint-speed", "20", "--json"]).output)
    assert data["price"]["within_limits"]["before"] is False
    assert max(data["price"]["reference_motion"]["peak_speed"]) == pytest.approx(20.0)
    bad = CliRunner().invoke(app, ["simplify", "saha3", "--goal", "invariant", "--max-joint-speed", "-1"])
    assert bad.exit_code == 2 and "--max-joint-speed must be positive" in bad.output
