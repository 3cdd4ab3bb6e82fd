"""Springs as a design freedom: designs whose gravity + spring energy is constant, checked
independently of dynsimp's spring code.

Serial arms: each spring end is placed with Pinocchio's forward kinematics (the link frame is
Pinocchio's joint frame times the placement's ``post``), gravity's energy is Pinocchio's
``computePotentialEnergy``, the static torques Pinocchio's gravity plus central differences of
that spring energy; and MuJoCo, with the arm written as MJCF here and each spring a spatial
tendon of zero spring length, gives ``qfrc_bias = qfrc_passive`` at rest and a constant
``energy[0]``. Closed-loop arms: the same with the tree in Pinocchio (tests/pin_loops.py), at
states assembled by dynsimp whose closure Pinocchio confirms.
"""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from typer.testing import CliRunner

import dynsimp
from dynsimp.analysis.closed_loop import samples
from dynsimp.cli import app
from dynsimp.synthesis.closed_loop import simplify_closed_loop
from pin_reference import pin_config, pin_model
from test_loops_springs import PinSprings

CONFIGURATIONS = 400


def serial_energy(robot, model, data, q) -> tuple[float, float]:
    """(gravity's energy, the springs' energy) with every end placed by Pinocchio."""
    config = pin_config(model, q)
    pin.forwardKinematics(model, data, config)
    gravity = float(pin.computePotentialEnergy(model, data, config))
    frames = [robot.base.matrix] + [data.oMi[k + 1].homogeneous @ post for k, (_, _, post) in
                                    enumerate(robot.placements)]  # fmt: skip
    index = {robot.base_link: 0, **{name: k + 1 for k, name in enumerate(robot.link_names)}}
    springs = 0.0
    for sp in robot.springs:
        fa, fb = frames[index[sp.link_a]], frames[index[sp.link_b]]
        d = fa[:3, :3] @ np.asarray(sp.point_a) + fa[:3, 3] - fb[:3, :3] @ np.asarray(sp.point_b) - fb[:3, 3]
        springs += 0.5 * sp.stiffness * (np.linalg.norm(d) - sp.free_length) ** 2
    return gravity, springs


def mjcf(robot) -> str:
    """``robot`` as MJCF, each body's frame its link frame, each spring a spatial tendon."""

    def vec(v) -> str:
        return " ".join(repr(float(x)) for x in v)

    def quat(R) -> str:
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
        return vec(q)

    sites: dict[str, list[str]] = {name: [] for name in (robot.base_link, *robot.link_names)}
    tendons = []
    for s, sp in enumerate(robot.springs):
        sites[sp.link_a].append(f'<site name="a{s}" pos="{vec(sp.point_a)}"/>')
        sites[sp.link_b].append(f'<site name="b{s}" pos="{vec(sp.point_b)}"/>')
        tendons.append(f'<spatial stiffness="{sp.stiffness!r}" springlength="{sp.free_length!r}">'
                       f'<site site="a{s}"/><site site="b{s}"/></spatial>')  # fmt: skip
    base = robot.base.matrix
    body = f'<body name="{robot.base_link}" pos="{vec(base[:3, 3])}" quat="{quat(base[:3, :3])}">'
    body += "".join(sites[robot.base_link])
    closing = "</body>"
    for joint, link, (pre, axis, post) in zip(robot.joints, robot.links, robot.placements, strict=True):
        place = pre @ post  # the link frame in its parent's at q = 0
        inverse = np.linalg.inv(post)
        kind = "hinge" if joint.is_revolute else "slide"
        i = link.inertial
        inertia = i.tensor
        body += (
            f'<body name="{link.name}" pos="{vec(place[:3, 3])}" quat="{quat(place[:3, :3])}">'
            f'<joint name="{joint.name}" type="{kind}" pos="{vec(inverse[:3, 3])}" '
            f'axis="{vec(inverse[:3, :3] @ axis)}"/>'
            f'<inertial pos="{vec(i.com)}" mass="{max(i.mass, 1e-9)!r}" fullinertia="'
            f'{vec([inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]])}"/>'
            + "".join(sites[link.name])
        )
        closing += "</body>"
    return (
        f'<mujoco><compiler angle="radian"/><option gravity="{vec(robot.gravity)}"><flag energy="enable"/></option>'
        f"<worldbody>{body}{closing}</worldbody><tendon>{''.join(tendons)}</tendon></mujoco>"
    )


@pytest.fixture(scope="module")
def saha3_design():
    result = dynsimp.simplify(dynsimp.models.saha3(), "balanced", freedom="springs", configurations=CONFIGURATIONS)
    assert result.feasible and result.springs and result.added_mass == 0.0
    return result


def test_saha3_springs_keep_the_potential_energy_constant_for_pinocchio(saha3_design) -> None:
    robot = saha3_design.modified
    assert [lk.inertial for lk in robot.links] == [lk.inertial for lk in saha3_design.original.links]
    model = pin_model(robot)
    data = model.createData()
    rng = np.random.default_rng(4)
    Q = rng.uniform(-np.pi, np.pi, (60, robot.dof))
    energies = np.array([serial_energy(robot, model, data, q) for q in Q])
    total = energies.sum(axis=1)
    scale = np.ptp(energies[:, 0])  # gravity's own variation: what the springs must cancel
    assert scale > 1.0
    assert np.ptp(total) < 1e-9 * scale
    h = 1e-6
    for q in Q[:5]:  # static torques: Pinocchio's gravity plus the springs' energy gradient
        springs = [(serial_energy(robot, model, data, q + h * e)[1] - serial_energy(robot, model, data, q - h * e)[1])
                   / (2 * h) for e in np.eye(robot.dof)]  # fmt: skip
        held = pin.computeGeneralizedGravity(model, data, pin_config(model, q)) + np.array(springs)
        assert np.abs(held).max() < 1e-6 * scale


def test_saha3_springs_balance_in_mujoco_as_tendons(saha3_design) -> None:
    robot = saha3_design.modified
    model = mujoco.MjModel.from_xml_string(mjcf(robot))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(5)
    potential, bias = [], []
    for q in rng.uniform(-np.pi, np.pi, (40, robot.dof)):
        data.qpos[:] = q
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        potential.append(data.energy[0])
        bias.append(np.abs(data.qfrc_bias).max())
        assert np.abs(data.qfrc_bias - data.qfrc_passive).max() < 1e-9 * max(bias)  # springs hold gravity
    assert max(bias) > 1.0  # gravity is there, the springs cancel it
    assert np.ptp(potential) < 1e-9 * max(bias)
    # the same arm without its springs is not balanced in MuJoCo
    bare = mujoco.MjModel.from_xml_string(mjcf(robot.replace(springs=())))
    bare_data = mujoco.MjData(bare)
    bare_data.qpos[:] = [0.3, 0.7, -0.4]
    mujoco.mj_forward(bare, bare_data)
    assert np.abs(bare_data.qfrc_bias).max() > 1.0


def test_palletizer_balanced_by_springs_without_added_mass_for_pinocchio() -> None:
    arm = dynsimp.models.palletizer()
    result = simplify_closed_loop(arm, "balanced", freedom="springs", configurations=CONFIGURATIONS)
    assert result.feasible and result.added_mass == 0.0
    names = {(sp.link_a, sp.link_b) for sp in result.springs}
    assert any(b == "upper_arm" for _, b in names)  # the shoulder's spring
    design = result.modified
    ref = PinSprings(design)
    Qa, _ = samples(design, 30, seed=11)
    gravity, springs, held = [], [], []
    for q in design.assemble(Qa):
        config = ref.to_pin(q)
        pin.forwardKinematics(ref.model, ref.data, config)
        for _, a, b, pa, pb in ref.constraints:  # Pinocchio sees the loop closed at dynsimp's state
            xa = ref.data.oMi[ref.jid[a]].act(pa) if a >= 0 else pa
            xb = ref.data.oMi[ref.jid[b]].act(pb) if b >= 0 else pb
            assert np.abs(xa - xb).max() < 1e-9
        gravity.append(float(pin.computePotentialEnergy(ref.model, ref.data, config)))
        energy, torques = ref.energy_and_torques(q)
        springs.append(energy)
        # what the actuators hold at rest: G^T (gravity + springs), G from Pinocchio's closure Jacobian
        held.append(ref.velocity_map(q).T @ (ref.gravity(q) + torques))
    gravity, springs = np.array(gravity), np.array(springs)
    scale = np.ptp(gravity)
    assert scale > 100.0  # the palletizer's weight moves a lot
    assert np.ptp(gravity + springs) < 1e-9 * scale
    assert np.abs(held).max() < 1e-8 * scale
    # counterweights cannot do it within the default envelopes; without them they add tens of kilograms
    inside = simplify_closed_loop(arm, "balanced", freedom="counterweights", configurations=CONFIGURATIONS)
    assert not inside.feasible
    weights = simplify_closed_loop(arm, "balanced", freedom="counterweights", configurations=CONFIGURATIONS,
                                   envelopes=False)  # fmt: skip
    assert weights.feasible and weights.added_mass > 10.0


def test_cli_json_names_each_spring_and_urdf_is_refused(tmp_path) -> None:
    runner = CliRunner()
    done = runner.invoke(app, ["simplify", "saha3", "--goal", "balanced", "--freedom", "springs", "--json",
                               "--spring-free-length", "0.05"])  # fmt: skip
    assert done.exit_code == 0, done.output
    data = json.loads(done.output)
    assert data["freedom"] == "springs" and data["added_mass"] == 0.0
    assert {"name", "link_a", "point_a", "link_b", "point_b", "stiffness", "free_length", "peak_tension"} <= set(
        data["springs"][0]
    )
    assert all(row["free_length"] == 0.05 and row["peak_tension"] > 0 for row in data["springs"])
    balance = data["spring_balance"]
    assert balance["free_length"] == 0.05 and balance["zero_free_length_residual"] < 1e-9 * balance["residual"]
    assert balance["residual"] == data["verification"]["max_gravity"] > 0
    refused = runner.invoke(app, ["simplify", "saha3", "--goal", "balanced", "--freedom", "springs", "--out",
                                  str(tmp_path / "d.urdf")])  # fmt: skip
    assert refused.exit_code == 2 and "URDF has no springs" in refused.output
    assert not (tmp_path / "d.urdf").exists()
    wrong = runner.invoke(app, ["simplify", "saha3", "--goal", "invariant", "--freedom", "springs"])
    assert wrong.exit_code == 2 and "must include balanced" in wrong.output


def test_a_stiffness_bound_too_low_is_infeasible_and_says_so() -> None:
    result = dynsimp.simplify(dynsimp.models.saha3(), "balanced", freedom="springs", max_stiffness=1.0,
                              configurations=CONFIGURATIONS, fixes=False)  # fmt: skip
    assert not result.feasible and "each at most 1 N/m" in result.reason


def test_a_design_with_springs_written_as_mjcf_is_balanced_in_mujoco(tmp_path) -> None:
    source = tmp_path / "saha3.xml"
    source.write_text(mjcf(dynsimp.models.saha3()))  # an MJCF arm with no tendons
    robot = dynsimp.load(source)
    result = dynsimp.simplify(robot, "balanced", freedom="springs", configurations=CONFIGURATIONS)
    assert result.feasible and result.springs
    result.save(tmp_path / "design.xml")  # springio's writer: each spring a <tendon><spatial>
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "design.xml"))
    assert model.ntendon == len(result.springs)
    data = mujoco.MjData(model)
    bias, potential = [], []
    for q in np.random.default_rng(6).uniform(-np.pi, np.pi, (30, robot.dof)):
        data.qpos[:] = q
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        bias.append(np.abs(data.qfrc_bias).max())
        potential.append(data.energy[0])
        assert np.abs(data.qfrc_bias - data.qfrc_passive).max() < 1e-9 * max(bias)
    assert max(bias) > 1.0 and np.ptp(potential) < 1e-9 * max(bias)
    done = CliRunner().invoke(app, ["simplify", str(source), "--goal", "balanced", "--freedom", "springs", "--out",
                                    str(tmp_path / "cli.yaml")])  # fmt: skip
    assert done.exit_code == 0, done.output
    written = {sp.name: sp for sp in dynsimp.load(tmp_path / "cli.yaml").springs}
    for sp in dynsimp.load(tmp_path / "design.xml").springs:  # the same design through both writers
        assert (written[sp.name].link_a, written[sp.name].link_b) == (sp.link_a, sp.link_b)
        assert written[sp.name].stiffness == pytest.approx(sp.stiffness, rel=1e-6)


def pinocchio_energy_spread(robot, count: int = 40) -> tuple[float, float]:
    """(spread of gravity + spring energy, spread of gravity's alone) at random configurations."""
    model = pin_model(robot)
    data = model.createData()
    Q = np.random.default_rng(8).uniform(-np.pi, np.pi, (count, robot.dof))
    energies = np.array([serial_energy(robot, model, data, q) for q in Q])
    return float(np.ptp(energies.sum(axis=1))), float(np.ptp(energies[:, 0]))


def test_stiff_springs_refused_leave_the_rest_to_counterweights() -> None:
    arm = dynsimp.models.saha3()
    options = {"envelopes": False, "configurations": CONFIGURATIONS, "fixes": False}
    weights = dynsimp.simplify(arm, "balanced", freedom="counterweights", **options)
    both = dynsimp.simplify(arm, "balanced", freedom="springs+counterweights", max_stiffness=20.0, **options)
    assert weights.feasible and both.feasible and both.springs
    assert all(sp.stiffness <= 20.0 * (1 + 1e-9) for sp in both.springs)
    assert 0.0 < both.added_mass < weights.added_mass  # the springs take part of the weight
    total, gravity = pinocchio_energy_spread(both.modified)
    assert gravity > 1.0 and total < 1e-9 * gravity


def test_fivebar_decoupled_and_balanced_with_springs_for_pinocchio() -> None:
    arm = dynsimp.models.fivebar()
    assert not simplify_closed_loop(arm, "decoupled,balanced", configurations=CONFIGURATIONS).feasible
    result = simplify_closed_loop(arm, "decoupled,balanced", freedom="springs", configurations=CONFIGURATIONS)
    assert result.feasible and result.springs and result.changes  # mass moved for the GIM, springs for gravity
    design = result.modified
    ref = PinSprings(design)
    Qa, _ = samples(design, 20, seed=12)
    energy, off = [], []
    for q in design.assemble(Qa):
        config = ref.to_pin(q)
        springs, _ = ref.energy_and_torques(q)
        energy.append(float(pin.computePotentialEnergy(ref.model, ref.data, config)) + springs)
        off.append(abs(ref.reduced_gim(q)[0, 1]))
    scale = float(np.abs(ref.reduced_gim(design.assemble(Qa[:1])[0])).max())
    assert max(off) < 1e-9 * scale
    weight = 9.81 * sum(lk.inertial.mass for lk in design.tree.links) * design.length
    assert np.ptp(energy) < 1e-9 * weight
