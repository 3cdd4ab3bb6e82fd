"""Springs kept through what is done to an arm, and used by the commands: transformations
(payload, a design's inertial data, a URDF tree's welded links), the price's spring loads, the
controllers' compensation, ``info``, ``codegen``.

References: Pinocchio's forward kinematics for the spring ends and forces (the loads), the same
spring described on the original bodies (welded links), and the simulated arm itself (a
controller that compensates the springs holds it still, one that does not lets it sag).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from typer.testing import CliRunner

import dynsimp
from dynsimp.cli import app
from dynsimp.control import FullModel, make_controller, simulate
from dynsimp.control.controllers import Controller
from dynsimp.control.trajectory import hold
from dynsimp.model import Spring
from dynsimp.synthesis.payload import with_payload
from dynsimp.synthesis.price import design_price
from dynsimp.synthesis.spring_loads import spring_loads
from pin_reference import pin_config, pin_model
from random_robots import random_robot
from test_loops_urdf import fivebar_urdf, joint, model_text, write
from test_springs_core import with_random_springs


def sprung_planar():
    arm = dynsimp.models.planar2r()
    upper, fore = arm.link_names
    return arm.replace(
        springs=(
            Spring("lift", arm.base_link, (0.0, 0.3, 0.0), upper, (-0.2, 0.0, 0.0), 120.0),
            Spring("elbow", upper, (-0.1, 0.05, 0.0), fore, (-0.3, 0.0, 0.0), 60.0, 0.02),
        )
    )


def test_transformations_keep_the_springs():
    arm = sprung_planar()
    assert with_payload(arm, 1.5, (0.0, 0.0, 0.0)).springs == arm.springs
    assert arm.with_inertials([lk.inertial for lk in arm.links]).springs == arm.springs
    loop = dynsimp.models.fivebar()
    sprung = loop.with_springs((Spring("s", "base", (0, 0.2, 0), loop.tree.link_names[1], (0.1, 0, 0), 40.0),))
    assert sprung.tree.with_inertials([lk.inertial for lk in sprung.tree.links]).springs == sprung.springs


def test_springs_on_welded_urdf_links_move_onto_their_bodies(tmp_path):
    """A closed-loop model file over a URDF: a spring end on the tool (welded to the forearm 0.4 m
    out) and one on the URDF's base link (welded to the root, turned by the mount) land on the
    tree's forearm and fixed base; its energy is that of the same spring on the built-in five-bar."""
    extra = '<link name="tool"/>' + joint("tool_mount", "forearm", "tool", "0.4 0 0", kind="fixed")
    spec = "{name: s, between: [base, tool], points: [[0.1, 0.0, 0.3], [-0.6, 0.02, 0]], stiffness: 90}"
    springs = f"springs:\n  - {spec}\n"
    arm = dynsimp.load(write(tmp_path, fivebar_urdf(extra=extra), model_text(more=springs)))
    (spring,) = arm.springs
    assert (spring.link_a, spring.link_b) == (arm.tree.base_link, "forearm")
    assert np.allclose(spring.point_b, (-0.2, 0.02, 0.0))
    builtin = dynsimp.models.fivebar()
    same = builtin.with_springs((Spring("s", "base", (0.1, 0.0, 0.3), "forearm", (-0.2, 0.02, 0.0), 90.0),))
    Q = builtin.assemble(builtin.reference_actuated + np.array([[0.0, 0.0], [0.3, -0.2], [-0.4, 0.1]]))
    assert np.allclose(arm.tree.spring_energy(Q), same.tree.spring_energy(Q), rtol=1e-12)
    assert np.allclose(dynsimp.static_torques(arm, Q[:, arm.active_index]),
                       dynsimp.static_torques(same, Q[:, same.active_index]), rtol=1e-9, atol=1e-9)


def test_spring_loads_match_pinocchio_kinematics():
    rng = np.random.default_rng(5)
    robot = with_random_springs(rng, random_robot(rng, n=4), count=3, free=True)
    model = pin_model(robot)
    data = model.createData()
    Q = rng.uniform(-2, 2, (6, robot.dof))
    index = {robot.base_link: 0, **{name: k + 1 for k, name in enumerate(robot.link_names)}}
    tensions, through = [], []
    for q in Q:
        pin.forwardKinematics(model, data, pin_config(model, q))
        frames = [robot.base.matrix] + [data.oMi[k + 1].homogeneous @ post for k, (_, _, post) in
                                        enumerate(robot.placements)]
        on_body = np.zeros((robot.dof + 1, 3))
        row = []
        for sp in robot.springs:
            fa, fb = frames[index[sp.link_a]], frames[index[sp.link_b]]
            xa, xb = fa[:3, :3] @ sp.point_a + fa[:3, 3], fb[:3, :3] @ sp.point_b + fb[:3, 3]
            length = np.linalg.norm(xa - xb)
            T = sp.stiffness * (length - sp.free_length)
            row.append(T)
            pull = T * (xa - xb) / length  # pulls b toward a, a toward b
            on_body[index[sp.link_b]] += pull
            on_body[index[sp.link_a]] -= pull
        tensions.append(row)
        through.append([np.linalg.norm(on_body[j + 1:].sum(axis=0)) for j in range(robot.dof)])
    loads = spring_loads(robot, Q)
    assert np.allclose(loads.peak_tension, np.abs(tensions).max(axis=0), rtol=1e-12)
    assert np.allclose(loads.least_tension, np.min(tensions, axis=0), rtol=1e-12)
    assert np.allclose(loads.joint_force, np.max(through, axis=0), rtol=1e-12, atol=1e-12)
    price = design_price(robot, robot, configurations=50)
    springs = price.to_dict()["springs"]
    assert set(springs["before"]["peak_tension"]) == {sp.name for sp in robot.springs}
    assert design_price(dynsimp.models.planar2r(), None, configurations=20).to_dict()["springs"]["before"] is None


def test_compensating_the_springs_holds_the_arm_still():
    arm = sprung_planar()
    q0 = np.array([0.4, -0.6])
    held = simulate(arm, make_controller("pd-gravity", arm), hold(q0, 0.5), samples=11)
    assert np.abs(held.error).max() < 1e-9
    gravity_only = Controller("pd-gravity", held.controller.gains, FullModel(arm.replace(springs=())))
    sagged = simulate(arm, gravity_only, hold(q0, 0.5), samples=11)
    assert np.abs(sagged.error[-1]).max() > 1e-3  # the springs pull it away


def test_info_lists_and_codegen_includes_springs(tmp_path):
    arm = sprung_planar()
    path = tmp_path / "arm.yaml"
    dynsimp.save(arm, path)
    result = CliRunner().invoke(app, ["info", str(path)])
    assert result.exit_code == 0 and "lift" in result.output and "tension" in result.output, result.output
    result = CliRunner().invoke(app, ["codegen", str(path), "--what", "gravity", "--lang", "python",
                                      "--out", str(tmp_path / "py")])
    assert result.exit_code == 0, result.output
    namespace: dict = {}
    exec((tmp_path / "py" / "planar2r.py").read_text(), namespace)
    q = np.array([0.4, -0.6])  # the generated gravity holds the springs too: the static torques
    assert np.allclose(namespace["gravity"](q), dynsimp.static_torques(arm, q), rtol=1e-12, atol=1e-12)
    assert not np.allclose(namespace["gravity"](q), dynsimp.gravity_torques(arm, q), rtol=1e-3)
    code = dynsimp.codegen(arm, ["gim"], "python")  # the GIM does not see springs
    assert code.verify()["gim"] < 1e-12
