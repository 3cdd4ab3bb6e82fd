"""Control under real conditions (dynsimp.control.sampled, dynsimp.control.responses): each effect
checked against a closed form derived here or against what the controller was given.

* A constant diagonal GIM with zero gravity makes PD a linear second-order system per joint,
  ``m ë + Kd ė + Kp e = 0``; with the torque held over each tick of length ``dt`` the plant
  ``m q̈ = u`` is integrated exactly by the recurrence written in the test. The continuous
  limit with ``Kp = m ω²``, ``Kd = 2 m ω`` is ``e = Δ (1 + ω t) e^{-ω t}``: no overshoot,
  settling into a 2% band where ``(1 + ω t) e^{-ω t} = 0.02``.
* Saturation, encoder steps and noise: the torque applied and the positions the controller saw.
* Model error: a payload the controller does not know leaves PD + gravity with the steady-state
  error ``Kp e = m_p g L cos(q_d - e)`` of a one-joint arm.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import dynsimp
from dynsimp.control import make_controller
from dynsimp.control.controllers import Controller
from dynsimp.control.responses import start_configurations, step_responses, step_sizes
from dynsimp.control.sampled import (
    Conditions,
    parse_model_error,
    plant_with_error,
    simulate_sampled,
    step_metrics,
    step_reference,
)
from dynsimp.model import DHRow, Inertial, Joint, Limits, Link, Robot
from pin_reference import PinReference
from test_control import perpendicular_arm

OMEGA, RATE = 20.0, 1000.0


def zoh_pd_error(m: float, kp: float, kd: float, step: float, dt: float, ticks: int) -> np.ndarray:
    """The error of ``m q̈ = u`` under PD held over each tick, exactly: over one tick with
    constant ``u`` the position gains ``dt qd + dt² u / (2 m)`` and the rate ``dt u / m``."""
    e, e_dot, out = step, 0.0, [step]
    for _ in range(ticks):
        u = kp * e + kd * e_dot
        e, e_dot = e + dt * e_dot - dt**2 * u / (2 * m), e_dot - dt * u / m
        out.append(e)
    return np.array(out)


def critically_damped_settling(omega: float, band: float = 0.02) -> float:
    return brentq(lambda t: (1 + omega * t) * math.exp(-omega * t) - band, 1e-6, 10.0 / omega)


def test_pd_on_a_decoupled_invariant_arm_is_one_second_order_response_from_every_start():
    robot = perpendicular_arm()
    M0 = PinReference(robot).gim(np.zeros(2))  # constant and diagonal (test_control checks it)
    starts = start_configurations(robot, 20, seed=3)
    step = step_sizes(robot)
    law = make_controller("pd", robot, omega=OMEGA, tune_at=starts[0])
    np.testing.assert_allclose(law.gains.kp, np.diag(M0) * OMEGA**2, rtol=1e-12)
    conditions = Conditions(rate=RATE, saturation=False)
    run = simulate_sampled(robot, law, step_reference(starts + step), starts, duration=0.6, conditions=conditions)
    ticks = len(run.t) - 1
    for j in range(2):
        exact = zoh_pd_error(M0[j, j], law.gains.kp[j], law.gains.kd[j], step[j], 1 / RATE, ticks)
        np.testing.assert_allclose(run.error[:, :, j], np.repeat(exact[:, None], 20, axis=1), atol=1e-10)
    metrics = step_metrics(run, step)
    assert np.ptp(metrics.settling_time) == 0.0 and np.ptp(metrics.overshoot) < 1e-9  # one response
    # the continuous closed form: the held torque delays by about dt / 2, so within a few ticks
    assert metrics.settling_time[0] == pytest.approx(critically_damped_settling(OMEGA), abs=3 / RATE)
    assert metrics.overshoot.max() < 5e-3


def test_the_same_gains_give_a_different_response_from_each_start_when_the_arm_is_not_simplified():
    robot = perpendicular_arm(link2_com=(-0.3, 0.05, 0.02))  # GIM varies, gravity does not vanish
    row = step_responses(robot, "pd-gravity", conditions=Conditions(saturation=False), count=20, duration=1.0)
    assert row["settling_time"]["settled"] == 1.0
    assert row["settling_time"]["spread"] > 0.02  # tens of milliseconds between starts
    simplified = step_responses(perpendicular_arm(), "pd", conditions=Conditions(saturation=False), count=20)
    assert simplified["settling_time"]["spread"] == 0.0
    assert simplified["settling_time"]["median"] == pytest.approx(critically_damped_settling(OMEGA), abs=3e-3)


def test_computed_torque_with_a_constant_model_matches_the_closed_form_on_the_design():
    from dynsimp.control import ConstantModel

    robot = perpendicular_arm()
    constant = ConstantModel(PinReference(robot).gim(np.zeros(2)), np.zeros(2))
    row = step_responses(robot, "computed-torque", constant, Conditions(saturation=False), count=20)
    assert row["model"] == "constant" and row["settling_time"]["spread"] == 0.0
    assert row["settling_time"]["median"] == pytest.approx(critically_damped_settling(OMEGA), abs=3e-3)


def test_saturation_clips_the_torque_at_the_effort_limits_and_is_counted():
    robot = perpendicular_arm()  # effort 50 on both joints
    law = make_controller("pd", robot, omega=60.0)  # stiff: the step asks for more than 50
    start = np.zeros((1, 2))
    target = start + 0.5
    clipped = simulate_sampled(robot, law, step_reference(target), start, duration=0.3)
    free = simulate_sampled(robot, law, step_reference(target), start, duration=0.3,
                            conditions=Conditions(saturation=False))
    assert np.abs(clipped.tau).max() == pytest.approx(50.0)
    assert np.abs(free.tau).max() > 50.0
    commanded = np.abs(law.gains.kp * (target - clipped.q) + law.gains.kd * (0 - clipped.qd))
    expected = (commanded > 50.0).any(axis=2)[:-1].mean()  # PD recomputed from the recorded states
    assert clipped.saturated == pytest.approx(expected) and 0 < clipped.saturated < 1


class Recording(Controller):
    """PD that keeps every measurement it is given."""

    def __init__(self, inner: Controller) -> None:
        super().__init__(inner.name, inner.gains, inner.model)
        self.seen: list[tuple[np.ndarray, np.ndarray]] = []

    def torque(self, q, qd, reference):
        self.seen.append((np.array(q), np.array(qd)))
        return super().torque(q, qd, reference)


def test_the_controller_sees_encoder_steps_and_seeded_noise():
    robot = perpendicular_arm()
    start = np.array([[0.1234, -0.321]])
    bits = 12
    step = 2 * np.pi / 2**bits
    law = Recording(make_controller("pd", robot))
    simulate_sampled(robot, law, step_reference(start + 0.2), start, duration=0.05,
                     conditions=Conditions(encoder_bits=bits))
    positions = np.array([q for q, _ in law.seen])
    np.testing.assert_allclose(positions / step, np.round(positions / step), atol=1e-9)  # on the grid
    rates = np.array([qd for _, qd in law.seen])
    np.testing.assert_allclose(rates[1:], np.diff(positions, axis=0) * RATE, rtol=1e-12)  # encoder difference

    def noisy(seed):
        rec = Recording(make_controller("pd", robot))
        run = simulate_sampled(robot, rec, step_reference(start + 0.2), start, duration=0.05,
                               conditions=Conditions(noise=1e-3, seed=seed))
        return run, np.array([q for q, _ in rec.seen])

    (a, seen_a), (b, _), (c, _) = noisy(1), noisy(1), noisy(2)
    np.testing.assert_array_equal(a.q, b.q)
    assert np.abs(a.q - c.q).max() > 0
    deviation = seen_a - a.q
    assert deviation.std() == pytest.approx(1e-3, rel=0.15)  # the noise the controller saw


def one_joint_arm(m0=2.0, c=0.3, L=0.5, I0=0.02) -> Robot:
    """One revolute joint, horizontal axis (gravity along -y): a link of mass m0 at c from the
    axis; the payload goes at the link frame's origin, L from the axis."""
    joint = Joint("j1", "revolute", dh=DHRow(a=L, alpha=0.0, b=0.0), limits=Limits(-2.0, 2.0, 2.0, 100.0))
    link = Link("l1", Inertial(m0, (c - L, 0.0, 0.0), (I0, I0, I0, 0.0, 0.0, 0.0)))
    return Robot("pendulum", (joint,), (link,), convention="standard", gravity=(0.0, -9.81, 0.0))


def test_a_payload_the_model_does_not_know_leaves_the_closed_form_steady_state_error():
    mp, L, g = 0.5, 0.5, 9.81
    robot = one_joint_arm(L=L)
    starts = np.array([[-1.0], [0.0], [0.7]])
    law = make_controller("pd-gravity", robot, tune_at=np.zeros(1))
    conditions = Conditions(model_error=("payload=0.5",), saturation=False)
    plant = plant_with_error(robot, conditions.model_error)
    target = starts + 0.2
    run = simulate_sampled(plant, law, step_reference(target), starts, duration=2.0, conditions=conditions)
    # at rest at q = target - e: Kp e + g_model(q) = g_plant(q), the difference the payload's
    # m_p g L cos q, so Kp e = m_p g L cos(target - e)
    kp = law.gains.kp[0]
    e_ss = np.array([brentq(lambda e, qt=qt: kp * e - mp * g * L * math.cos(qt - e), -1.0, 1.0)
                     for qt in target[:, 0]])
    np.testing.assert_allclose(run.error[-1, :, 0], e_ss, rtol=1e-3)
    assert np.abs(e_ss).min() > 1e-3  # an error that a test can see


def test_mass_errors_are_seeded_and_shared():
    robot = dynsimp.models.saha3()
    masses = np.array([lk.inertial.mass for lk in robot.links])
    plant = plant_with_error(robot, ["mass=±10%"], seed=4)
    factors = np.array([lk.inertial.mass for lk in plant.links]) / masses
    assert (np.abs(factors - 1) <= 0.1).all() and np.ptp(factors) > 0
    again = plant_with_error(robot, ["mass=±10%"], seed=4)
    assert [lk.inertial for lk in again.links] == [lk.inertial for lk in plant.links]
    ratio = plant.links[0].inertial.inertia[0] / robot.links[0].inertial.inertia[0]
    assert ratio == pytest.approx(factors[0])  # the whole body scales: it stays physical
    minus = plant_with_error(robot, ["mass=-10%"])
    np.testing.assert_allclose([lk.inertial.mass for lk in minus.links], 0.9 * masses)


@pytest.mark.parametrize(("text", "piece"), [("mass=10", "P%"), ("speed=1", "payload=MASS"),
                                             ("payload=-1", "positive"), ("mass=-100%", "no mass")])
def test_bad_model_errors_say_what_is_expected(text, piece):
    with pytest.raises(ValueError, match=piece):
        parse_model_error(text)
