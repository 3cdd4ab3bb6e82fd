"""Springs in the dynamics, against Pinocchio's kinematics and dynamics.

The reference puts each spring end in the world with Pinocchio's forward kinematics (the link
frame is Pinocchio's joint frame times the placement's ``post``), takes the energy from there and
its gradient by central differences; the rigid dynamics come from Pinocchio's RNEA and ABA.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

import dynsimp
from dynsimp.core.springs import spring_energy, spring_tensions, spring_torques
from dynsimp.model import ModelError, Spring, check_robot
from pin_reference import pin_config, pin_model
from random_robots import random_robot, random_state


def with_random_springs(rng: np.random.Generator, robot, count: int = 3, free: bool = False):
    bodies = (robot.base_link, *robot.link_names)
    springs = []
    for s in range(count):
        a, b = rng.choice(len(bodies), size=2, replace=False)
        springs.append(
            Spring(
                f"spring{s}",
                bodies[a],
                tuple(rng.uniform(-0.3, 0.3, 3)),
                bodies[b],
                tuple(rng.uniform(-0.3, 0.3, 3)),
                float(rng.uniform(10.0, 500.0)),
                float(rng.uniform(0.0, 0.05)) if free else 0.0,
            )
        )
    return check_robot(robot.replace(springs=tuple(springs)))


def reference_energy(robot, model, data, q) -> float:
    """Elastic energy with every end placed by Pinocchio."""
    pin.forwardKinematics(model, data, pin_config(model, q))
    frames = [robot.base.matrix]
    for k, (_, _, post) in enumerate(robot.placements):
        frames.append(data.oMi[k + 1].homogeneous @ post)
    index = {robot.base_link: 0, **{name: k + 1 for k, name in enumerate(robot.link_names)}}
    energy = 0.0
    for sp in robot.springs:
        fa, fb = frames[index[sp.link_a]], frames[index[sp.link_b]]
        xa = fa[:3, :3] @ np.asarray(sp.point_a) + fa[:3, 3]
        xb = fb[:3, :3] @ np.asarray(sp.point_b) + fb[:3, 3]
        energy += 0.5 * sp.stiffness * (np.linalg.norm(xa - xb) - sp.free_length) ** 2
    return energy


@pytest.mark.parametrize("seed", range(6))
def test_spring_energy_torques_and_dynamics_match_pinocchio(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    robot = with_random_springs(rng, random_robot(rng, n=int(rng.integers(2, 7))), free=seed % 2 == 1)
    model = pin_model(robot)
    data = model.createData()
    q, qd, qdd = random_state(rng, robot)
    assert spring_energy(robot, q) == pytest.approx(reference_energy(robot, model, data, q), rel=1e-12, abs=1e-12)
    h = 1e-6
    gradient = np.array(
        [
            (reference_energy(robot, model, data, q + h * e) - reference_energy(robot, model, data, q - h * e))
            / (2 * h)
            for e in np.eye(robot.dof)
        ]
    )
    assert np.allclose(spring_torques(robot, q), gradient, rtol=1e-6, atol=1e-6)
    config = pin_config(model, q)
    rigid = pin.rnea(model, data, config, qd, qdd)
    assert np.allclose(dynsimp.inverse_dynamics(robot, q, qd, qdd), rigid + gradient, rtol=1e-6, atol=1e-6)
    tau = rng.uniform(-2.0, 2.0, robot.dof)
    expected = pin.aba(model, data, config, qd, tau - spring_torques(robot, q))
    assert np.allclose(dynsimp.forward_dynamics(robot, q, qd, tau), expected, rtol=1e-8, atol=1e-8)
    # a batch gives the rows of single calls, and the energy adds to gravity's
    Q = np.stack([q, q + 0.1])
    assert np.allclose(
        dynsimp.inverse_dynamics(robot, Q, np.stack([qd, qd]), np.stack([qdd, qdd]))[0], rigid + gradient, atol=1e-6
    )
    rigid_energy = dynsimp.potential_energy(robot.replace(springs=()), q)
    assert dynsimp.potential_energy(robot, q) == pytest.approx(rigid_energy + spring_energy(robot, q), rel=1e-12)


def test_zero_free_length_spring_balances_a_pendulum() -> None:
    """A closed form: a link of mass m with its mass centre at distance c from a horizontal axis
    is balanced by a zero-free-length spring from a point a above the axis to a point r along the
    link when k a r = m g c (Herder's condition); then the potential energy is constant."""
    arm = dynsimp.models.planar2r()
    one = arm.replace(joints=arm.joints[:1], links=arm.links[:1])
    inertial, g = one.links[0].inertial, 9.81
    assert inertial.com[1:] == (0.0, 0.0)  # the mass centre on the link's line
    a1 = one.joints[0].dh.a  # standard DH: the link frame sits at the far end, a1 along x
    c = a1 + inertial.com[0]
    height, reach = 0.2, 0.3
    up = one.base.matrix[:3, :3].T @ (-np.asarray(one.gravity) / g)  # "up", in the base frame
    stiffness = inertial.mass * g * c / (height * reach)
    spring = Spring("balance", one.base_link, tuple(height * up), one.link_names[0], (reach - a1, 0.0, 0.0), stiffness)
    balanced = check_robot(one.replace(springs=(spring,)))
    q = np.linspace(-3.0, 3.0, 13)[:, None]
    assert np.ptp(dynsimp.potential_energy(one, q)) > 1.0  # unbalanced without it
    assert np.ptp(dynsimp.potential_energy(balanced, q)) < 1e-12
    assert np.allclose(dynsimp.static_torques(balanced, q), 0.0, atol=1e-12)
    assert np.all(spring_tensions(balanced, q) >= 0.0)
    stretched = one.replace(springs=(replace(spring, stiffness=2 * stiffness),))
    assert np.ptp(dynsimp.potential_energy(stretched, q)) > 1.0


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"link_b": "nowhere"}, "link_b"),
        ({"link_b": "base"}, "link_b"),
        ({"stiffness": -1.0}, "stiffness"),
        ({"stiffness": float("nan")}, "stiffness"),
        ({"point_a": (0.0, float("inf"), 0.0)}, "point_a"),
        ({"free_length": -0.1}, "free_length"),
    ],
)
def test_bad_springs_name_the_spring_and_field(change: dict, field: str) -> None:
    arm = dynsimp.models.planar2r()
    fields = {
        "name": "s1",
        "link_a": "base",
        "point_a": (0.0, 0.0, 0.0),
        "link_b": arm.link_names[1],
        "point_b": (0.0, 0.0, 0.0),
        "stiffness": 10.0,
    }
    fields.update(change)
    with pytest.raises(ModelError) as err:
        check_robot(arm.replace(base_link="base", springs=(Spring(**fields),)))
    assert err.value.field == field
    assert "spring s1" in str(err.value)
