"""Control in simulation: the physics a closed loop must show, each checked against something
other than the simulator itself (a closed-form response, Pinocchio's dynamics and energies)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import dynsimp
from dynsimp.control import (
    ConstantModel,
    Controller,
    Gains,
    default_motion,
    hold,
    load_csv,
    make_controller,
    min_jerk,
    pole_spread,
    simulate,
)
from dynsimp.model import DHRow, Inertial, Joint, Limits, Link, ModelError, Robot
from no_envelopes import simplify
from pin_reference import PinReference

TIGHT = 1e-7  # what an rtol 1e-10 integration tracks to, with margin


def perpendicular_arm(link2_com=(-0.4, 0.0, 0.0)) -> Robot:
    """Two revolute joints with perpendicular, intersecting axes (standard DH, alpha_1 = 90 deg).

    Link 1 sits on the vertical joint-1 axis; link 2's mass centre is at the joint-2 origin (the
    axes' intersection: a2 = 0.4 back along x of frame 3) and its inertia is symmetric about the
    joint-2 axis. Then the GIM is constant and diagonal and gravity is zero at every q (checked
    with Pinocchio below); moving link 2's mass centre off the axes breaks all three.
    """
    limits = Limits(-math.pi, math.pi, 2.0, 50.0)
    joints = (
        Joint("j1", "revolute", dh=DHRow(a=0.0, alpha=math.pi / 2, b=0.3), limits=limits),
        Joint("j2", "revolute", dh=DHRow(a=0.4, alpha=0.0, b=0.0), limits=limits),
    )
    links = (
        Link("l1", Inertial(3.0, (0.0, -0.15, 0.0), (0.03, 0.005, 0.03, 0.0, 0.0, 0.0))),
        Link("l2", Inertial(2.0, link2_com, (0.05, 0.05, 0.03, 0.0, 0.0, 0.0))),
    )
    return Robot("perpendicular2r", joints, links, convention="standard")


class PinModel:
    """A controller model evaluated by Pinocchio: a perfect model of the arm, independent of the
    engine that integrates the plant."""

    def __init__(self, robot: Robot) -> None:
        self.ref = PinReference(robot)

    def gim(self, q):
        return self.ref.gim(q)

    def gravity(self, q):
        return self.ref.gravity(q)

    def inverse_dynamics(self, q, qd, qdd):
        return self.ref.rnea(q, qd, qdd)


def test_the_perpendicular_arm_is_invariant_decoupled_and_balanced_by_pinocchio():
    ref = PinReference(perpendicular_arm())
    rng = np.random.default_rng(1)
    M0 = ref.gim(np.zeros(2))
    assert abs(M0[0, 1]) < 1e-15 and M0[0, 0] > 0 and M0[1, 1] > 0
    for q in rng.uniform(-np.pi, np.pi, (50, 2)):
        np.testing.assert_allclose(ref.gim(q), M0, atol=1e-14)
        np.testing.assert_allclose(ref.gravity(q), 0.0, atol=1e-13)
    off = PinReference(perpendicular_arm(link2_com=(-0.3, 0.05, 0.0)))
    assert not np.allclose(off.gim(np.zeros(2)), off.gim(np.array([0.0, 1.0])), atol=1e-6)


def step_errors(robot: Robot, starts: np.ndarray, step: np.ndarray, omega: float, duration: float):
    controller = make_controller("pd", robot, omega=omega)
    runs = [
        simulate(robot, controller, hold(q0 + step, duration), q0=q0, qd0=np.zeros(2), samples=101) for q0 in starts
    ]
    return runs[0].t, np.array([run.error for run in runs]), controller


def test_pd_on_a_decoupled_balanced_design_has_the_same_step_response_everywhere():
    robot, omega, step = perpendicular_arm(), 20.0, np.array([0.3, -0.2])
    starts = np.random.default_rng(2).uniform(-2.5, 2.5, (4, 2))
    t, errors, controller = step_errors(robot, starts, step, omega, 0.5)
    # The gains are tuned for the nominal inertia, here the constant diagonal itself, so every
    # joint is critically damped: m e'' + 2 m w e' + m w^2 e = 0, e(0) = step, e'(0) = 0, whose
    # solution is e(t) = step (1 + w t) exp(-w t).
    closed_form = step[None, :] * ((1 + omega * t) * np.exp(-omega * t))[:, None]
    for error in errors:
        np.testing.assert_allclose(error, closed_form, atol=TIGHT)
    np.testing.assert_allclose(controller.gains.nominal_inertia, np.diagonal(PinReference(robot).gim(np.zeros(2))))


def test_pd_step_response_depends_on_where_it_starts_when_the_design_is_not_simplified():
    robot, step = perpendicular_arm(link2_com=(-0.3, 0.05, 0.02)), np.array([0.3, -0.2])
    starts = np.array([[0.0, 0.0], [0.0, 1.5]])
    _, errors, _ = step_errors(robot, starts, step, 20.0, 0.5)
    assert np.abs(errors[0] - errors[1]).max() > 1e-3


@pytest.mark.parametrize("name", ["saha3", "puma560"])
def test_computed_torque_with_a_perfect_model_tracks_to_integration_tolerance(name):
    robot = dynsimp.models.get(name)
    controller = make_controller("computed-torque", robot, model=PinModel(robot))
    run = simulate(robot, controller, default_motion(robot, 0.4), samples=81)
    assert run.peak_error.max() < TIGHT
    assert run.peak_torque.max() > 0.1  # it did drive the arm


def test_computed_torque_with_the_constant_gim_of_a_simplified_design_is_exact_for_it():
    original = dynsimp.models.saha3()
    design = simplify(original, "invariant,balanced").modified
    ref = PinReference(design)
    constant = ConstantModel(ref.gim(np.zeros(3)), np.zeros(3))  # Pinocchio's GIM at q = 0
    trajectory = default_motion(original, 0.4)
    def run(robot):
        return simulate(robot, make_controller("computed-torque", robot, model=constant), trajectory, samples=81)

    on_design = run(design)
    assert on_design.peak_error.max() < TIGHT
    on_original = run(original)
    assert on_original.peak_error.max() > 1e-3  # the same model is wrong for the original arm
    np.testing.assert_allclose(ConstantModel.of(design).M, constant.M, rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="not constant"):
        ConstantModel.of(original)


@pytest.mark.parametrize("name", ["saha3", "planar2r"])
def test_energy_is_conserved_with_zero_torque_and_no_damping(name):
    robot = dynsimp.models.get(name)
    zero = Gains(np.zeros(robot.dof), np.zeros(robot.dof), 1.0, 0.0, np.ones(robot.dof))
    q0, qd0 = np.full(robot.dof, 0.3), np.linspace(1.0, -1.0, robot.dof)
    run = simulate(robot, Controller("pd", zero), hold(q0, 1.0), q0=q0, qd0=qd0, samples=51)
    ref = PinReference(robot)

    def energy(q, qd):
        return pin.computeKineticEnergy(ref.model, ref.data, q, qd) + pin.computePotentialEnergy(ref.model, ref.data, q)

    states = list(zip(run.q, run.qd, strict=True))
    energies = np.array([energy(q, qd) for q, qd in states])
    kinetic = np.array([pin.computeKineticEnergy(ref.model, ref.data, q, qd) for q, qd in states])
    assert np.ptp(kinetic) > 0.1  # energy does change form during the run
    assert np.abs(energies - energies[0]).max() < 1e-8 * max(1.0, abs(energies[0]))
    assert np.abs(run.tau).max() == 0.0


def test_min_jerk_rates_and_accelerations_are_the_derivatives_of_its_positions():
    ref = min_jerk([0.0, 1.0], [1.0, -1.0], 2.0)
    t = np.linspace(0.0, 2.0, 4001)
    q, qd, qdd = ref.sample(t)
    np.testing.assert_allclose(np.gradient(q, t, axis=0)[5:-5], qd[5:-5], atol=1e-6)
    np.testing.assert_allclose(np.gradient(qd, t, axis=0)[5:-5], qdd[5:-5], atol=1e-5)
    np.testing.assert_allclose(q[[0, -1]], [[0.0, 1.0], [1.0, -1.0]])
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-15)
    np.testing.assert_allclose(qdd[[0, -1]], 0.0, atol=1e-14)
    q_after, qd_after, _ = ref(5.0)
    np.testing.assert_allclose(q_after, [1.0, -1.0])
    assert not qd_after.any()


def test_pole_spread_is_zero_for_a_constant_diagonal_and_measures_the_inertia_range():
    assert pole_spread(perpendicular_arm(), make_controller("pd", perpendicular_arm())) == 0.0
    arm = dynsimp.models.planar2r()
    pd = make_controller("pd", arm, omega=10.0)
    # i_11 = A + B cos q2 over q2 in the joint range (+-150 deg), from Pinocchio on a fine grid.
    ref = PinReference(arm)
    values = [ref.gim(np.array([0.0, q2]))[0, 0] for q2 in np.radians(np.linspace(-150, 150, 3001))]
    poles = np.concatenate(
        [np.roots([m, pd.gains.kd[0], pd.gains.kp[0]]) for m in np.linspace(min(values), max(values), 301)]
    )
    expected = np.abs(poles[:, None] - poles[None, :]).max() / 10.0
    assert pole_spread(arm, pd) == pytest.approx(expected, rel=2e-2)


def write(path, text):
    path.write_text(text)
    return path


def test_csv_trajectory_passes_through_its_samples(tmp_path):
    arm = dynsimp.models.planar2r()
    file = write(tmp_path / "ref.csv", "# a move\nt,q1,q2\n0,0,0\n0.5,0.2,-0.1\n\n1.0,0.4,-0.3\n")
    ref = load_csv(file, arm)
    assert ref.duration == 1.0 and ref.name == str(file)
    np.testing.assert_allclose(ref(0.5)[0], [0.2, -0.1])
    np.testing.assert_allclose(ref(1.0)[0], [0.4, -0.3])
    np.testing.assert_allclose(ref(0.0)[1], 0.0, atol=1e-15)  # clamped: starts at rest
    by_name = write(tmp_path / "named.csv", "t,shoulder,elbow\n0,0,0\n2,0.1,0.1\n")  # planar2r's joints
    assert load_csv(by_name, arm).duration == 2.0


@pytest.mark.parametrize(
    ("text", "pieces"),
    [
        ("", ["empty"]),
        ("t,q1\n0,0\n1,1\n", ["line 1", "header"]),
        ("t,q1,q2\n0,0,0\n1,0.1\n", ["line 3", "row", "expected 3"]),
        ("t,q1,q2\n0,0,0\n1,abc,0\n", ["line 3", "q1", "'abc'"]),
        ("t,q1,q2\n0,0,0\n1,nan,0\n", ["line 3", "q1"]),
        ("t,q1,q2\n0,0,0\n0,0.1,0\n", ["line 3", ": t:", "does not increase"]),
        ("t,q1,q2\n0.5,0,0\n1,0.1,0\n", ["line 2", "first time"]),
        ("t,q1,q2\n0,0,0\n", ["at least two"]),
    ],
)
def test_bad_csv_names_the_file_line_and_field(tmp_path, text, pieces):
    file = write(tmp_path / "bad.csv", text)
    with pytest.raises(ModelError) as info:
        load_csv(file, dynsimp.models.planar2r())
    message = str(info.value)
    assert message.startswith(str(file))
    for piece in pieces:
        assert piece in message


def test_csv_position_outside_the_joint_limits_names_the_joint(tmp_path):
    arm = dynsimp.models.saha3()  # joint2 within +-120 deg
    file = write(tmp_path / "far.csv", "t,q1,q2,q3\n0,0,0,0\n1,0,2.5,0\n")
    with pytest.raises(ModelError, match=r"joint joint2: q2: line 3: 2.5 is outside"):
        load_csv(file, arm)


def test_controller_cost_of_a_decoupled_balanced_design_is_the_law_and_a_diagonal_product():
    from dynsimp.control.cost import controller_cost

    robot, n = perpendicular_arm(), 2
    # By hand: the servo acceleration v = qdd_d + Kp e + Kd ė takes 2n multiplications and 4n
    # additions; the design's inverse dynamics is M v with M constant and diagonal (n products);
    # its gravity is zero, so PD + gravity costs the PD law and the n additions of a zero vector.
    assert controller_cost(robot, make_controller("computed-torque", robot)).ops == 2 * n + 4 * n + n
    assert controller_cost(robot, make_controller("pd-gravity", robot)).ops == 2 * n + 4 * n
    assert controller_cost(robot, make_controller("pd", robot)).ops == 2 * n + 3 * n
    original = dynsimp.models.saha3()
    assert controller_cost(original, make_controller("computed-torque", original)).trig > 0  # cos, sin of q


def test_computed_torque_on_the_generated_code_tracks_the_engine_plant():
    from dynsimp.control.cost import GeneratedModel

    robot = dynsimp.models.saha3()
    controller = make_controller("computed-torque", robot, model=GeneratedModel(robot))
    run = simulate(robot, controller, default_motion(robot, 0.3), samples=61)
    assert run.peak_error.max() < TIGHT
