"""Springs in and out of files: the model file (serial and closed-loop), MJCF tendons read and
written, URDF refused; and MuJoCo's own spring forces against dynsimp's dynamics.

MuJoCo is the reference: a ``<tendon><spatial>`` through two sites with ``stiffness`` and
``springlength`` is its linear spring; ``mj_inverse`` (``qfrc_inverse = M qacc + bias -
passive``) gives a serial arm's joint torques with the springs, ``qfrc_passive`` the tree torques
of a closed-loop arm's springs, and the null space of its constraint Jacobian the velocity map.
"""

from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pytest
from scipy.linalg import null_space
from typer.testing import CliRunner

import dynsimp
from dynsimp.cli import app
from dynsimp.io.mjcf import FIVEBAR_EXAMPLE, parse_mjcf
from dynsimp.io.modelfile import parse_model, to_loop_model_text, to_model_text
from dynsimp.model import ModelError, ModelWarning, Spring
from random_robots import random_inertial, random_robot, random_state
from test_mjcf import SERIAL
from test_springs_core import with_random_springs

# SERIAL (tests/test_mjcf.py: joint refs, a slide, a welded body "weight") with three springs: the
# world to the upper arm, the upper arm to the welded weight (so, to the elbow's link), the
# world to the slider
SITES = {
    '<body name="upper" pos="0 0 0.2" euler="0.1 0 0">': '<site name="w1" pos="0.1 0.3 0.6"/>'
    '<site name="w2" pos="-0.2 0.1 0.1"/>',
    '<inertial pos="0.2 0.01 0" mass="2" diaginertia="0.01 0.05 0.05"/>': '<site name="u1" pos="0.3 0.05 0.02"/>',
    '<inertial pos="0 0 0" mass="0.5" diaginertia="1e-4 1e-4 1e-4"/>': '<site name="k1" pos="0.02 0.03 0"/>',
    '<inertial pos="0.05 0 0" mass="0.4" diaginertia="0.001 0.002 0.002"/>': '<site name="s1" pos="0.1 0 0.01"/>',
}
TENDONS = """<tendon>
    <spatial name="shoulder" stiffness="400"><site site="w1"/><site site="u1"/></spatial>
    <spatial name="weight" stiffness="150" springlength="0.05"><site site="u1"/><site site="k1"/></spatial>
    <spatial name="slide" stiffness="90" springlength="0"><site site="w2"/><site site="s1"/></spatial>
  </tendon>
"""


def sprung_serial() -> str:
    text = SERIAL
    for anchor, site in SITES.items():
        assert anchor in text
        if anchor.startswith("<body"):
            text = text.replace(anchor, site + anchor)
        else:
            text = text.replace(anchor, anchor + site)
    return text.replace("</mujoco>", TENDONS + "</mujoco>")


def mujoco_inverse(model, q, qd, qdd) -> np.ndarray:
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(model, data)
    return data.qfrc_inverse.copy()


def test_serial_mjcf_springs_are_what_mujoco_computes(tmp_path):
    text = sprung_serial()
    model = mujoco.MjModel.from_xml_string(text)
    arm = parse_mjcf(text)
    assert [sp.name for sp in arm.springs] == ["shoulder", "weight", "slide"]
    assert arm.springs[1].link_b == "~body2"  # the welded weight's link: the elbow's body
    assert arm.springs[0].free_length > 0  # no springlength: MuJoCo's length at qpos0
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, qd, qdd = rng.uniform(-1.2, 1.2, 3), rng.normal(size=3), rng.normal(size=3)
        expected = mujoco_inverse(model, q, qd, qdd)
        assert np.allclose(dynsimp.inverse_dynamics(arm, q, qd, qdd), expected, rtol=0, atol=1e-9)
    assert not np.allclose(dynsimp.inverse_dynamics(arm.replace(springs=()), q, qd, qdd), expected, atol=1e-3)
    # the model file carries the same springs: written, read back, the same arm
    path = tmp_path / "arm.yaml"
    dynsimp.save(arm, path)
    assert dynsimp.load(path) == arm


def test_designed_springs_written_into_mjcf_are_what_mujoco_computes(tmp_path):
    source = tmp_path / "arm.xml"
    source.write_text(sprung_serial())
    arm = dynsimp.load(source)
    first, *rest = arm.springs
    design = arm.replace(
        springs=(
            Spring(first.name, first.link_a, first.point_a, first.link_b, first.point_b, 610.0, 0.0),
            *rest,
            Spring("added", "base", (0.0, -0.2, 0.4), arm.link_names[2], (0.03, 0.01, -0.02), 75.0, 0.01),
        )
    )
    out = tmp_path / "design.xml"
    dynsimp.save(design, out)
    written = out.read_text()
    assert written.count("<spatial") == 4 and 'stiffness="610"' in written
    back = dynsimp.load(out)
    for got, want in zip(back.springs, design.springs, strict=True):  # points through the body frames
        assert (got.name, got.link_a, got.link_b, got.stiffness, got.free_length) == (
            want.name, want.link_a, want.link_b, want.stiffness, want.free_length
        )
        assert np.allclose([*got.point_a, *got.point_b], [*want.point_a, *want.point_b], rtol=0, atol=1e-15)
    model = mujoco.MjModel.from_xml_string(written)
    q, qd, qdd = np.array([0.3, -0.7, 0.1]), np.array([0.2, 0.1, -0.3]), np.array([1.0, -0.5, 0.2])
    assert np.allclose(dynsimp.inverse_dynamics(design, q, qd, qdd), mujoco_inverse(model, q, qd, qdd), atol=1e-9)
    moved = design.replace(springs=(Spring(first.name, "base", (0, 0, 0), first.link_b, first.point_b, 1.0), *rest))
    with pytest.raises(ValueError, match="spring shoulder: the design moves"):  # ModelError or its text
        dynsimp.save(moved, tmp_path / "moved.xml")
    with pytest.raises(ValueError, match="spring weight: the design drops"):
        dynsimp.save(design.replace(springs=design.springs[:1]), tmp_path / "dropped.xml")


FOURBAR_TENDONS = """<tendon>
    <spatial name="lift" stiffness="300"><site site="top"/><site site="mid"/></spatial>
    <spatial name="tie" stiffness="120" springlength="0.1"><site site="rear"/><site site="crank_end"/></spatial>
  </tendon>
"""


def sprung_fivebar() -> str:
    text = FIVEBAR_EXAMPLE.replace("<worldbody>", '<worldbody>\n    <site name="top" pos="0.1 -0.3 0.4"/>')
    for inertial, site in (('<inertial pos="0.25 0 0" mass="2"', '<site name="mid" pos="0.3 0.02 0"/>'),
                           ('<inertial pos="0.1 0 0" mass="0.8"', '<site name="crank_end" pos="0.2 0 0.01"/>')):
        assert inertial in text
        text = text.replace(inertial, site + inertial)
    return text.replace("</mujoco>", FOURBAR_TENDONS + "</mujoco>")


def test_closed_loop_mjcf_springs_are_what_mujoco_computes():
    text = sprung_fivebar()
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)
    arm = parse_mjcf(text)
    assert [sp.name for sp in arm.springs] == ["lift", "tie"] and arm.springs[0].link_a == "world"
    rng = np.random.default_rng(12)
    Qa = arm.reference_actuated + rng.uniform(-0.3, 0.3, (3, arm.dof))
    held = dynsimp.static_torques(arm, Qa)
    for qa, ours in zip(Qa, held, strict=True):
        q = arm.assemble(qa)
        data.qpos[:], data.qvel[:] = q, 0.0
        mujoco.mj_forward(model, data)
        passive = data.qfrc_passive.copy()  # the springs' forces on the tree joints
        assert np.allclose(arm.tree.spring_torques(q[None])[0], -passive, rtol=0, atol=1e-10)
        rows = np.asarray(data.efc_type) == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        N = null_space(np.asarray(data.efc_J).reshape(-1, model.nv)[rows], rcond=1e-9)
        G = N @ np.linalg.inv(N[arm.active_index])
        expected = G.T @ (data.qfrc_bias - passive)  # at rest: gravity less the springs' help
        assert np.allclose(ours, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


def test_closed_loop_design_springs_written_into_mjcf(tmp_path):
    source = tmp_path / "fivebar.xml"
    source.write_text(sprung_fivebar())
    arm = dynsimp.load(source)
    extra = Spring("extra", "world", (0.2, 0.1, 0.5), "coupler", (0.3, 0, 0.01), 55.0)
    design = arm.with_springs((*arm.springs, extra))
    dynsimp.save(design, tmp_path / "design.xml")
    text = (tmp_path / "design.xml").read_text()
    assert [sp.name for sp in dynsimp.load(tmp_path / "design.xml").springs] == ["lift", "tie", "extra"]
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)
    q = arm.assemble(arm.reference_actuated + 0.1)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    assert np.allclose(design.tree.spring_torques(q[None])[0], -data.qfrc_passive, rtol=0, atol=1e-10)


LIFT = '<spatial name="lift" stiffness="300">'
TOP_MID = '<site site="top"/><site site="mid"/>'


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (TOP_MID, TOP_MID + '<site site="rear"/>', "exactly two sites, this tendon has 3"),
        (LIFT + TOP_MID + "</spatial>", '<fixed name="lift" stiffness="3"><joint joint="motor1" coef="1"/></fixed>',
         "tendon lift: only a spatial tendon"),
        (TOP_MID, TOP_MID + '<pulley divisor="2"/><site site="rear"/><site site="crank_end"/>',
         "tendon lift: only a spatial tendon"),
        (LIFT, LIFT[:-1] + ' limited="true" range="0 1">', "tendon lift: limited"),
        ('springlength="0.1"', 'springlength="0.1 0.2"', "tendon tie: springlength 0.1 0.2 is a dead band"),
        (LIFT, LIFT[:-1] + ' frictionloss="1">', "tendon lift: frictionloss"),
    ],
)
def test_mjcf_tendons_that_are_not_springs_are_refused(tmp_path, old, new, message):
    text = sprung_fivebar()
    assert old in text
    path = tmp_path / "bad.xml"
    path.write_text(text.replace(old, new))
    with pytest.raises(ModelError) as info:
        dynsimp.load(path)
    assert str(info.value).startswith(str(path)) and message in str(info.value), str(info.value)
    result = CliRunner().invoke(app, ["info", str(path)])
    assert result.exit_code == 2 and result.output.count("\n") <= 2


def test_tendon_damping_is_left_out_with_a_warning():
    text = sprung_fivebar().replace('name="lift" stiffness="300"', 'name="lift" stiffness="300" damping="2"')
    with pytest.warns(ModelWarning, match="tendon lift: damping"):
        arm = parse_mjcf(text)
    assert arm.springs[0].stiffness == 300.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        off = parse_mjcf(text.replace("<worldbody>", '<option><flag spring="disable" damper="disable"/></option>'
                                      "<worldbody>"))
    assert off.springs == ()  # MuJoCo applies no spring then
    inert = '<fixed name="drawn"><joint joint="motor1" coef="1"/></fixed>'  # no force: not a spring, not refused
    with pytest.warns(ModelWarning, match="tendon lift: damping"):
        arm = parse_mjcf(text.replace("</tendon>", inert + "</tendon>"))
    assert [sp.name for sp in arm.springs] == ["lift", "tie"]


def test_model_file_springs_round_trip_and_errors(tmp_path):
    arm = dynsimp.models.planar2r()
    arm = arm.replace(springs=(Spring("s", "base", (0.0, 0.2, 0.1), arm.link_names[0], (0.1, 0.0, 0.0), 100.0, 0.05),))
    assert parse_model(to_model_text(arm)) == arm
    loop = dynsimp.models.fivebar()
    loop = loop.with_springs((Spring("lift", "base", (0.0, 0.2, 0.0), loop.tree.link_names[1], (0.1, 0, 0), 80.0),))
    text = to_loop_model_text(loop)
    assert parse_model(text) == loop
    # "base" names the fixed base whatever base_link is called
    renamed = text.replace("base_link: base", "base_link: ground").replace("parent: base", "parent: ground")
    assert parse_model(renamed).springs[0].link_a == "ground"
    good = to_model_text(dynsimp.models.planar2r())
    ends = "name: x, between: [base, forearm], points: [[0,0,0],[0,0,0]]"
    cases = {
        "{between: [base], points: [[0,0,0],[0,0,0]], stiffness: 1}": "spring spring1: between: expected the two",
        "{name: x, between: [base, nowhere], points: [[0,0,0],[0,0,0]], stiffness: 1}": "spring x: between: no body",
        "{name: x, between: [base, forearm], points: [[0,0,0]], stiffness: 1}": "spring x: points: expected two",
        "{name: x, between: [base, forearm], points: [[0,0,0],[0,0,'a']], stiffness: 1}": "spring x: points[1]:",
        f"{{{ends}, stiffness: -1}}": "spring x: stiffness:",
        f"{{{ends}}}": "spring x: stiffness: 'stiffness' is missing",
        f"{{{ends}, stiffness: 1, free_length: -2}}": "spring x: free_length:",
        f"{{{ends}, stiffness: 1, damping: 1}}": "spring x: springs: unknown key(s)",
    }
    for spec, message in cases.items():
        path = tmp_path / "bad.yaml"
        path.write_text(good + f"springs: [{spec}]\n")
        result = CliRunner().invoke(app, ["info", str(path)])
        assert result.exit_code == 2, result.output
        assert result.output.startswith(f"dynsimp: error: {path}: {message}"), result.output


@pytest.mark.parametrize("seed", range(3))
def test_new_mjcf_of_an_arm_with_springs_is_what_mujoco_computes(tmp_path, seed):
    rng = np.random.default_rng(300 + seed)
    robot = with_random_springs(rng, random_robot(rng, n=int(rng.integers(2, 6))), free=seed == 1)
    path = tmp_path / "arm.mjcf"
    massless = [lk.name for lk in robot.links if lk.inertial.mass == 0]
    if massless:  # MuJoCo takes no moving body without mass: refused, naming the link
        with pytest.raises(ModelError, match=f"link {massless[0]}: inertial: MuJoCo needs mass"):
            dynsimp.save(robot, path)
        robot = robot.with_inertials([random_inertial(rng) for _ in robot.links])
    dynsimp.save(robot, path)
    model = mujoco.MjModel.from_xml_string(path.read_text())
    for _ in range(3):
        q, qd, qdd = random_state(rng, robot)
        expected = mujoco_inverse(model, q, qd, qdd)
        assert np.allclose(dynsimp.inverse_dynamics(robot, q, qd, qdd), expected, rtol=0, atol=1e-9)
    back = dynsimp.load(path)
    assert [sp.name for sp in back.springs] == [sp.name for sp in robot.springs]
    assert np.allclose(dynsimp.inverse_dynamics(back, q, qd, qdd), expected, rtol=0, atol=1e-9)
    with pytest.raises(ModelError, match="closed-loop arm: a new MJCF document is written for serial arms only"):
        dynsimp.save(dynsimp.models.fivebar(), tmp_path / "fivebar.mjcf")


def test_urdf_refuses_springs(tmp_path):
    arm = dynsimp.models.planar2r()
    arm = arm.replace(springs=(Spring("s", "base", (0.0, 0.2, 0.1), arm.link_names[0], (0.1, 0.0, 0.0), 100.0),))
    with pytest.raises(ModelError, match="spring s: springs: URDF cannot describe springs; write the design as"):
        dynsimp.save(arm, tmp_path / "arm.urdf")
    assert not (tmp_path / "arm.urdf").exists()
