"""Springs on closed-loop arms, against Pinocchio's kinematics and constraint dynamics.

The reference places every spring end in the world with Pinocchio's forward kinematics of the
tree (tests/pin_loops.py), takes the spring torques on the tree joints from Pinocchio's point
Jacobians (``T u^T (J_a - J_b)``, checked against central differences of the energy), the
velocity map from the null space of Pinocchio's constraint Jacobian, and the accelerations from
``constraintDynamics`` with the springs' torques subtracted from the motors'.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import null_space

import dynsimp
from dynsimp import models
from dynsimp.model import ModelError, Spring
from loop_robots import random_loop_arm
from pin_loops import PinLoops


def sprung(arm, rng, count: int = 3):
    """``arm`` with ``count`` random springs (one on the base), some with a free length."""
    tree = arm.tree
    bodies = (tree.base_link, *tree.link_names)
    springs = []
    for s in range(count):
        a, b = (0, int(rng.integers(1, len(bodies)))) if s == 0 else rng.choice(len(bodies), 2, replace=False)
        springs.append(
            Spring(
                f"spring{s}",
                bodies[a],
                tuple(float(x) for x in rng.uniform(-0.3, 0.3, 3)),
                bodies[b],
                tuple(float(x) for x in rng.uniform(-0.3, 0.3, 3)),
                float(rng.uniform(50.0, 800.0)),
                float(rng.uniform(0.0, 0.1)) if s == 2 else 0.0,
            )
        )
    return arm.with_springs(springs)


class PinSprings(PinLoops):
    """Pinocchio's view of the springs of a closed-loop arm (tree order)."""

    def _end(self, name: str, local) -> tuple[np.ndarray, np.ndarray]:
        """World position and point Jacobian (tree order) of a point given in a link frame."""
        k = self.robot.tree.link_index(name)
        point = (self.post[k] @ np.r_[local, 1.0])[:3]  # in Pinocchio's joint frame
        if k < 0:
            return point, np.zeros((3, self.model.nv))
        oMi = self.data.oMi[self.jid[k]]
        J = pin.getJointJacobian(self.model, self.data, self.jid[k], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = oMi.rotation @ point
        return oMi.rotation @ point + oMi.translation, J[:3] - pin.skew(r) @ J[3:]

    def energy_and_torques(self, q) -> tuple[float, np.ndarray]:
        pin.computeJointJacobians(self.model, self.data, self.to_pin(q))
        energy, torques = 0.0, np.zeros(self.model.nv)
        for sp in self.robot.springs:
            (xa, Ja), (xb, Jb) = self._end(sp.link_a, sp.point_a), self._end(sp.link_b, sp.point_b)
            d = xa - xb
            length = float(np.linalg.norm(d))
            energy += 0.5 * sp.stiffness * (length - sp.free_length) ** 2
            torques += sp.stiffness * (length - sp.free_length) * (d / length) @ (Ja - Jb)
        return energy, self.from_pin(torques)

    def velocity_map(self, q) -> np.ndarray:
        N = null_space(self.constraint_jacobian(q), rcond=1e-9)
        return N @ np.linalg.inv(N[self.robot.active_index])

    def gravity(self, q) -> np.ndarray:
        return self.from_pin(pin.computeGeneralizedGravity(self.model, self.data, self.to_pin(q)))


def arms():
    rng = np.random.default_rng(17)
    base = [models.fivebar(), models.palletizer(), random_loop_arm(rng, parallelogram=False, column=True)]
    return [sprung(arm, rng) for arm in base]


ARMS = arms()


@pytest.fixture(scope="module", params=ARMS, ids=[arm.name for arm in ARMS])
def arm(request):
    return request.param


def near_reference(arm, rng, count: int) -> np.ndarray:
    return arm.reference_actuated + rng.uniform(-0.3, 0.3, (count, arm.dof))


def test_tree_springs_match_pinocchio(arm):
    pin_ref = PinSprings(arm)
    rng = np.random.default_rng(1)
    Q = rng.uniform(-2, 2, (4, arm.tree.dof))
    energy, torques = arm.tree.spring_energy(Q), arm.tree.spring_torques(Q)
    h = 1e-6
    for s in range(len(Q)):
        expected, gradient = pin_ref.energy_and_torques(Q[s])
        assert energy[s] == pytest.approx(expected, rel=1e-12)
        assert np.allclose(torques[s], gradient, rtol=1e-10, atol=1e-10)
        numeric = [
            (pin_ref.energy_and_torques(Q[s] + h * e)[0] - pin_ref.energy_and_torques(Q[s] - h * e)[0]) / (2 * h)
            for e in np.eye(arm.tree.dof)
        ]
        assert np.allclose(gradient, numeric, rtol=1e-6, atol=1e-6)  # the reference is the energy's gradient
    rigid = arm.tree.inverse_dynamics(Q, 0 * Q, 0 * Q) - torques
    assert np.allclose(rigid, arm.tree.gravity_torques(Q), rtol=1e-12, atol=1e-9)


def test_reduced_static_torques_and_energy(arm):
    pin_ref = PinSprings(arm)
    Qa = near_reference(arm, np.random.default_rng(2), 3)
    held, gravity = dynsimp.static_torques(arm, Qa), dynsimp.gravity_torques(arm, Qa)
    Q = arm.assemble(Qa)
    for s in range(len(Qa)):
        G = pin_ref.velocity_map(Q[s])
        expected = G.T @ (pin_ref.gravity(Q[s]) + pin_ref.energy_and_torques(Q[s])[1])
        assert np.allclose(held[s], expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
        assert np.allclose(gravity[s], G.T @ pin_ref.gravity(Q[s]), rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    # the reduced potential energy (gravity + springs) has the static torques as its gradient
    qa, h = Qa[0], 1e-6
    numeric = [
        (dynsimp.potential_energy(arm, qa + h * e) - dynsimp.potential_energy(arm, qa - h * e)) / (2 * h)
        for e in np.eye(arm.dof)
    ]
    assert np.allclose(held[0], numeric, rtol=1e-6, atol=1e-6 * np.abs(held[0]).max())
    assert dynsimp.potential_energy(arm, qa) == pytest.approx(
        dynsimp.potential_energy(arm.with_springs(()), qa) + arm.tree.spring_energy(Q[:1])[0], rel=1e-12
    )


def test_forward_and_inverse_dynamics_match_pinocchio_constraint_dynamics(arm):
    pin_ref = PinSprings(arm)
    rng = np.random.default_rng(3)
    Qa = near_reference(arm, rng, 3)
    Qda, T = rng.normal(size=Qa.shape), rng.normal(size=Qa.shape) * 5
    Qdda = dynsimp.forward_dynamics(arm, Qa, Qda, T)
    Q = arm.assemble(Qa)
    for s in range(len(Qa)):
        tau = np.zeros(arm.tree.dof)
        tau[arm.active_index] = T[s]
        tau -= pin_ref.energy_and_torques(Q[s])[1]  # the springs act on the tree joints
        qdd = pin_ref.accelerations(Q[s], pin_ref.velocity_map(Q[s]) @ Qda[s], tau)
        assert np.allclose(Qdda[s], qdd[arm.active_index], rtol=1e-9, atol=1e-9 * np.abs(qdd).max())  # 1e-14 seen
    assert np.allclose(dynsimp.inverse_dynamics(arm, Qa, Qda, Qdda), T, rtol=1e-9, atol=1e-9)
    rigid = arm.with_springs(())
    assert not np.allclose(dynsimp.forward_dynamics(rigid, Qa, Qda, T), Qdda, rtol=1e-3)  # the springs matter


def test_spring_errors_name_the_spring():
    arm = models.fivebar()
    with pytest.raises(ModelError, match="spring s: link_b: no body named 'nowhere'"):
        arm.with_springs((Spring("s", "base", (0, 0, 0), "nowhere", (0, 0, 0), 10.0),))
    with pytest.raises(ModelError, match="spring s: stiffness"):
        arm.with_springs((Spring("s", "base", (0, 0, 0), arm.tree.link_names[0], (0, 0, 0), -1.0),))
