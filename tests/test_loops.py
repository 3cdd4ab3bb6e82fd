"""Closed-loop arms: tree dynamics, closure, assembly and reduced dynamics vs Pinocchio 4.

References: Pinocchio's CRBA of the tree (built depth first) projected on the null space of its
own constraint Jacobian, and ``constraintDynamics`` for accelerations (tests/pin_loops.py); the
parallelogram's closed form; finite differences; energy conservation of the free motion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import dynsimp
from dynsimp import models
from dynsimp.loops import ClosedLoopRobot, Loop
from dynsimp.model import ModelError
from loop_robots import random_loop_arm
from pin_loops import PinLoops

RTOL = 1e-9


def rel(actual, expected, floor=1e-3) -> float:
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape
    return float(np.linalg.norm(actual - expected) / max(np.linalg.norm(expected), floor))


def arms():
    rng = np.random.default_rng(8)
    out = [("fivebar", models.fivebar()), ("palletizer", models.palletizer())]
    for i in range(6):
        out.append((f"parallelogram{i}", random_loop_arm(rng, parallelogram=True)))
        out.append((f"fourbar{i}", random_loop_arm(rng, parallelogram=False)))
    return out


ARMS = arms()


def near_reference(arm: ClosedLoopRobot, rng, count: int, spread: float = 0.3) -> np.ndarray:
    ref = np.asarray(arm.reference)[arm.active_index]
    return ref + rng.uniform(-spread, spread, (count, arm.dof))


@pytest.fixture(scope="module", params=ARMS, ids=[name for name, _ in ARMS])
def arm(request):
    return request.param[1]


def test_tree_gim_matches_pinocchio_crba(arm):
    """The tree GIM as a sum of covering serial chains equals Pinocchio's CRBA of the tree."""
    pin_ref = PinLoops(arm)
    rng = np.random.default_rng(1)
    Q = rng.uniform(-3, 3, (5, arm.tree.dof))
    M = arm.tree.mass_matrix(Q)
    for s in range(len(Q)):
        assert rel(M[s], pin_ref.tree_gim(Q[s])) < RTOL


def test_closure_jacobian_and_rate_by_finite_differences(arm):
    rng = np.random.default_rng(2)
    closure, n = arm.closure, arm.tree.dof
    q, qd = rng.uniform(-2, 2, n), rng.normal(size=n)
    h = 1e-6
    J = closure.jacobian(q[None])[0]
    def residual(x):
        return closure.residual(x[None])[0]

    numeric = np.stack([(residual(q + h * e) - residual(q - h * e)) / (2 * h) for e in np.eye(n)], 1)
    assert rel(J, numeric) < 1e-7
    rate = closure.jacobian_rate(q[None], qd[None])[0]
    numeric_rate = (closure.jacobian((q + h * qd)[None])[0] - closure.jacobian((q - h * qd)[None])[0]) / (2 * h)
    assert rel(rate, numeric_rate) < 1e-7


def test_reduced_gim_matches_pinocchio_null_space(arm):
    pin_ref = PinLoops(arm)
    Qa = near_reference(arm, np.random.default_rng(3), 6)
    Mr = dynsimp.gim(arm, Qa)
    Q = arm.assemble(Qa)
    for s in range(len(Qa)):
        assert rel(Mr[s], pin_ref.reduced_gim(Q[s])) < 1e-8
        assert rel(dynsimp.gim(arm, Qa[s]), Mr[s]) < 1e-9  # single = batch (to the assembly tolerance)


def test_forward_dynamics_matches_pinocchio_constraint_dynamics(arm):
    pin_ref = PinLoops(arm)
    rng = np.random.default_rng(4)
    Qa = near_reference(arm, rng, 4)
    Qda, T = rng.normal(size=Qa.shape), rng.normal(size=Qa.shape) * 5
    Qdda = dynsimp.forward_dynamics(arm, Qa, Qda, T)
    Q = arm.assemble(Qa)
    G = arm.velocity_map(Q)
    for s in range(len(Qa)):
        tau = np.zeros(arm.tree.dof)
        tau[arm.active_index] = T[s]
        qdd = pin_ref.accelerations(Q[s], G[s] @ Qda[s], tau)
        assert rel(Qdda[s], qdd[arm.active_index]) < 1e-6
    tau = dynsimp.inverse_dynamics(arm, Qa, Qda, Qdda)
    assert rel(tau, T) < 1e-10


def test_equation_of_motion_and_skew_coriolis(arm):
    rng = np.random.default_rng(5)
    qa, qda, qdda = near_reference(arm, rng, 1)[0], rng.normal(size=arm.dof), rng.normal(size=arm.dof)
    M, C, g = dynsimp.gim(arm, qa), dynsimp.coriolis_matrix(arm, qa, qda), dynsimp.gravity_torques(arm, qa)
    tau = dynsimp.inverse_dynamics(arm, qa, qda, qdda)
    assert rel(M @ qdda + C @ qda + g, tau) < 1e-9
    h = 1e-6
    Mdot = (dynsimp.gim(arm, qa + h * qda) - dynsimp.gim(arm, qa - h * qda)) / (2 * h)
    S = Mdot - 2 * C
    assert rel(S + S.T, np.zeros_like(S), floor=np.linalg.norm(Mdot)) < 1e-7
    D = dynsimp.gim_derivatives(arm, qa)
    steps = h * np.eye(arm.dof)
    numeric = np.stack([(dynsimp.gim(arm, qa + d) - dynsimp.gim(arm, qa - d)) / (2 * h) for d in steps])
    assert rel(D, numeric) < 1e-7


def test_gravity_is_the_potential_gradient(arm):
    qa = near_reference(arm, np.random.default_rng(6), 1)[0]
    h = 1e-6
    def potential(x):
        return dynsimp.potential_energy(arm, x)

    grad = [(potential(qa + h * e) - potential(qa - h * e)) / (2 * h) for e in np.eye(arm.dof)]
    assert rel(dynsimp.gravity_torques(arm, qa), grad) < 1e-7


def test_free_motion_conserves_energy():
    arm = models.fivebar()
    q0 = np.asarray(arm.reference)[arm.active_index]

    def rhs(_, x):
        return np.r_[x[2:], dynsimp.forward_dynamics(arm, x[:2], x[2:], np.zeros(2))]

    sol = solve_ivp(rhs, (0.0, 0.4), np.r_[q0, 0.8, -0.6], rtol=1e-11, atol=1e-12, t_eval=[0.0, 0.2, 0.4])
    energy = [dynsimp.kinetic_energy(arm, x[:2], x[2:]) + dynsimp.potential_energy(arm, x[:2]) for x in sol.y.T]
    assert abs(sol.y[0, -1] - q0[0]) > 0.05  # it did move
    assert np.ptp(energy) < 1e-8 * max(abs(e) for e in energy)


def test_parallelogram_assembles_in_closed_form():
    """elbow = motor2 - motor1 - pi and knee = motor1 - motor2, far from the reference too."""
    arm = models.fivebar()
    Qa = np.array([[1.0, 2.6], [-0.4, 1.0], [2.5, 4.0], [0.3, 3.1]])
    Q = arm.assemble(Qa)
    names = arm.tree.joint_names
    elbow, knee = Q[:, names.index("elbow")], Q[:, names.index("knee")]
    wrap = lambda x: (x + math.pi) % (2 * math.pi) - math.pi  # noqa: E731
    assert np.allclose(wrap(elbow - (Qa[:, 1] - Qa[:, 0] - math.pi)), 0, atol=1e-10)
    assert np.allclose(wrap(knee - (Qa[:, 0] - Qa[:, 1])), 0, atol=1e-10)
    assert np.abs(arm.closure.residual(Q)).max() < 1e-10


def test_dead_centre_on_the_path_is_refused():
    """The parallelogram flattens where the crank lines up with the upper arm (motor2 = motor1):
    there the passive joints are not determined and the linkage may fold to the other branch."""
    arm = models.fivebar()
    arm.assemble([1.0, 1.3])  # before the dead centre: fine
    with pytest.raises(ModelError, match="passes a singularity of the closure") as info:
        arm.assemble([[1.0, 1.3], [1.0, 0.6]])
    assert info.value.field == "q"


def _fivebar_parts():
    arm = models.fivebar()
    return arm, arm.tree, arm.loops[0]


def test_errors_name_the_loop_and_field():
    arm, tree, loop = _fivebar_parts()
    bad = Loop("parallelogram", "revolute", "nowhere", loop.point_a, loop.link_b, loop.point_b, loop.axis)
    with pytest.raises(ModelError, match="loop parallelogram: no link named 'nowhere'") as info:
        ClosedLoopRobot("x", tree, (bad,), arm.actuated, arm.reference)
    assert info.value.field == "link_a"
    with pytest.raises(ModelError, match="does not close at the reference") as info:
        ClosedLoopRobot("x", tree, arm.loops, arm.actuated, (0.0, 0.0, 0.0, 0.0))
    assert info.value.field == "reference"
    with pytest.raises(ModelError, match=r"mobility 2 .* 1 actuated") as info:
        ClosedLoopRobot("x", tree, arm.loops, ("motor1",), arm.reference)
    assert info.value.field == "actuated"
    with pytest.raises(ModelError, match="do not determine the passive"):  # elbow + knee = -pi always
        ClosedLoopRobot("x", tree, arm.loops, ("elbow", "knee"), arm.reference)
    with pytest.raises(ValueError, match=r"expected \(2,\) or \(N, 2\) actuated"):
        dynsimp.gim(arm, [0.1, 0.2, 0.3])


def test_model_file_round_trip_and_errors(tmp_path):
    arm = models.fivebar()
    path = tmp_path / "five.yaml"
    dynsimp.save(arm, path)
    again = dynsimp.load(path)
    assert again == arm
    assert np.allclose(dynsimp.gim(again, [1.0, 2.5]), dynsimp.gim(arm, [1.0, 2.5]))
    text = models.path("fivebar").read_text()
    cases = {
        "link_b: forearm": ("link_b: fore", "loop parallelogram: no link named 'fore'"),
        "actuated: [motor1, motor2]": ("actuated: [motor1]", "actuated: the mechanism has mobility 2"),
        "knee: -90deg}": ("knee: -80deg}", "reference: loop parallelogram does not close"),
        "    type: revolute\n    link_a": ("    type: hinge\n    link_a", "loop parallelogram: unknown type"),
        "motor2\n    parent: base": ("motor2\n    parent: nothing", "joint motor2: parent: no link 'nothing'"),
    }
    for old, (new, message) in cases.items():
        assert old in text, old
        bad = tmp_path / "bad.yaml"
        bad.write_text(text.replace(old, new))
        with pytest.raises(ModelError) as info:
            dynsimp.load(bad)
        assert str(info.value).startswith(str(bad)), str(info.value)
        assert message in str(info.value), str(info.value)


def test_serial_models_unchanged():
    """The dispatch hook leaves serial robots on the core path."""
    arm = models.planar2r()
    assert dynsimp.gim(arm, [0.1, 0.2]).shape == (2, 2)
