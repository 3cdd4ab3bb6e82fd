"""MJCF in and out through the ``mujoco`` package, checked against MuJoCo itself.

Reference: MuJoCo's ``mj_fullM`` (the tree's mass matrix) projected on the null space of its
equality-constraint Jacobian (``efc_J`` rows of the connect constraints) at the same assembled
state — MuJoCo's constraints are soft, so its accelerations are no exact reference, but these
two matrices are.
"""

from __future__ import annotations

import json
import re

import mujoco
import numpy as np
import pytest
from scipy.linalg import null_space
from typer.testing import CliRunner

import dynsimp
from dynsimp.cli import app
from dynsimp.io.mjcf import FIVEBAR_EXAMPLE, parse_mjcf
from dynsimp.loops import ClosedLoopRobot
from dynsimp.model import ModelError


def mujoco_reduced_gim(text: str, q: np.ndarray, actuated_dofs) -> np.ndarray:
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)  # MuJoCo 4 signature
    rows = np.asarray(data.efc_type) == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
    J = np.asarray(data.efc_J).reshape(-1, model.nv)[rows]
    N = null_space(J, rcond=1e-9)
    G = N @ np.linalg.inv(N[list(actuated_dofs)])
    return G.T @ M @ G


def test_fivebar_mjcf_matches_mujoco_and_the_model_file():
    arm = parse_mjcf(FIVEBAR_EXAMPLE)
    assert isinstance(arm, ClosedLoopRobot)
    rng = np.random.default_rng(0)
    Qa = arm.reference_actuated + rng.uniform(-0.4, 0.4, (4, 2))
    ours = dynsimp.gim(arm, Qa)
    for q, Mr in zip(arm.assemble(Qa), ours, strict=True):
        expected = mujoco_reduced_gim(FIVEBAR_EXAMPLE, q, arm.active_index)
        assert np.abs(Mr - expected).max() <= 1e-9 * np.abs(expected).max()
    # the same arm as the built-in model file, up to the 6 digits of the XML's inertias
    assert np.abs(ours - dynsimp.gim(dynsimp.models.fivebar(), Qa)).max() < 1e-6


def test_body_anchor_connect_and_welded_bodies():
    """connect by body1/body2/anchor: MuJoCo's compiler takes body2's point where the anchor is
    at qpos0, so the file must be assembled there (here the keyframe's angles are baked into the
    bodies' euler angles, qpos0 = 0); a geom-less welded body is merged into its link. The same
    connect on the straight layout (open at qpos0) is refused, as MuJoCo would hold a different
    mechanism than the keyframe suggests."""
    connect = '<connect name="parallelogram" body1="coupler" body2="forearm" anchor="0.5 0 0"/>'
    weight = ('<site name="tip" pos="0.5 0 0"/><body name="weight" pos="0.1 0 0">'
              '<inertial pos="0 0 0" mass="0.3" diaginertia="1e-4 1e-4 1e-4"/></body>')  # fmt: skip
    straight = FIVEBAR_EXAMPLE.replace('<connect name="parallelogram" site1="tip" site2="rear"/>', connect)
    with pytest.raises(ModelError, match="equality parallelogram: MuJoCo takes body2's point"):
        parse_mjcf(straight)
    assembled = (
        straight.replace('<body name="upper_arm" euler="90 0 0">', '<body name="upper_arm" euler="90 0 60">')
        .replace('<body name="forearm" pos="0.5 0 0">', '<body name="forearm" pos="0.5 0 0" euler="0 0 -90">')
        .replace('<body name="crank" euler="90 0 0">', '<body name="crank" euler="90 0 150">')
        .replace('<body name="coupler" pos="0.2 0 0">', '<body name="coupler" pos="0.2 0 0" euler="0 0 -90">')
        .replace('<site name="tip" pos="0.5 0 0"/>', weight)
    )
    text = re.sub(r'<key qpos="[^"]*"/>', '<key qpos="0 0 0 0"/>', assembled)
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert abs(data.efc_pos[:3]).max() < 1e-12  # closed at qpos0 in MuJoCo
    arm = parse_mjcf(text)
    assert [lk.name for lk in arm.tree.links] == ["upper_arm", "forearm", "crank", "coupler"]
    assert abs(arm.tree.links[3].inertial.mass - 1.3) < 1e-12
    np.testing.assert_allclose(arm.loops[0].point_b, [-0.2, 0.0, 0.0], atol=1e-12)  # the site "rear"
    for shift in (0.2, -0.15):
        q = arm.assemble(arm.reference_actuated + shift)
        Mr = dynsimp.gim(arm, arm.reference_actuated + shift)
        assert np.abs(Mr - mujoco_reduced_gim(text, q, arm.active_index)).max() <= 1e-9 * np.abs(Mr).max()


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('type="hinge" axis="0 0 1"/>\n      <inertial pos="0.25', 'type="ball"/>\n      <inertial pos="0.25',
         "ball joints"),
        ('name="elbow" type="hinge" axis="0 0 1"/>', 'name="elbow" type="hinge" axis="0 0 1" damping="1"/>',
         "joint elbow: damping"),
        ('<connect name="parallelogram" site1="tip" site2="rear"/>', '<weld name="w" body1="coupler" body2="forearm"/>',
         "equality w: only <connect>"),
        (FIVEBAR_EXAMPLE[FIVEBAR_EXAMPLE.index("<keyframe>"):FIVEBAR_EXAMPLE.index("</keyframe>") + 11],
         "", "keyframe: a closed-loop model needs a <keyframe>"),
        ("<motor joint=\"motor1\"/>", "", "actuated: the mechanism has mobility 2"),
    ],
)
def test_refusals_name_the_element(tmp_path, old, new, message):
    assert old in FIVEBAR_EXAMPLE
    path = tmp_path / "bad.xml"
    path.write_text(FIVEBAR_EXAMPLE.replace(old, new))
    with pytest.raises(ModelError) as info:
        dynsimp.load(path)
    assert str(info.value).startswith(str(path)) and message in str(info.value), str(info.value)
    result = CliRunner().invoke(app, ["gim", str(path)])
    assert result.exit_code == 2


def test_decoupled_design_written_back_as_mjcf_is_decoupled_in_mujoco(tmp_path):
    source = tmp_path / "five.xml"
    source.write_text(FIVEBAR_EXAMPLE)
    out = tmp_path / "five-decoupled.xml"
    result = CliRunner().invoke(app, ["simplify", str(source), "--goal", "decoupled", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.output)["feasible"]
    text = out.read_text()
    assert text.count("<site") == 2 and "<connect" in text  # the rest of the document is kept
    design = dynsimp.load(out)
    for qa in design.reference_actuated + np.array([[0.3, -0.2], [-0.3, 0.4]]):
        Mr = mujoco_reduced_gim(text, design.assemble(qa), design.active_index)
        assert abs(Mr[1, 0]) < 1e-9 * abs(Mr).max()


# ---------------------------------------------------------------------------------------------
# MJCF means what MuJoCo means (issue 19): MuJoCo's mj_fullM and qfrc_bias at the same qpos

SERIAL = """<?xml version="1.0" encoding="utf-8"?>
<!-- a serial arm: joint refs, a slide, a welded body, a joint pos from <default>, unnamed bodies -->
<mujoco model="refarm">
  <compiler angle="radian"/>
  <option gravity="0.3 -0.2 -9.81"/>
  <default><joint pos="0 0 0.05"/><default class="off"><joint pos="0.1 0 0"/></default></default>
  <worldbody>
    <body name="upper" pos="0 0 0.2" euler="0.1 0 0">
      <joint name="shoulder" type="hinge" axis="0 1 0" ref="0.7"/>
      <inertial pos="0.2 0.01 0" mass="2" diaginertia="0.01 0.05 0.05"/>
      <body pos="0.4 0 0">
        <joint name="elbow" class="off" type="hinge" axis="0 0 1" ref="-0.4"/>
        <inertial pos="0.15 0 0.02" mass="1.2" fullinertia="0.004 0.02 0.021 0.001 0 0.0005"/>
        <body name="weight" pos="0.3 0 0"><inertial pos="0 0 0" mass="0.5" diaginertia="1e-4 1e-4 1e-4"/></body>
        <body pos="0.3 0 0" euler="0 0.3 0">
          <joint name="slider" type="slide" axis="1 0 0" ref="0.05"/>
          <inertial pos="0.05 0 0" mass="0.4" diaginertia="0.001 0.002 0.002"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def mujoco_dynamics(model, q):
    """MuJoCo's GIM and bias force (gravity at zero rates) at qpos = q."""
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    return M, data.qfrc_bias.copy()


def assert_same_dynamics(arm, model, samples: int = 6, seed: int = 3):
    rng = np.random.default_rng(seed)
    for q in rng.uniform(-1.2, 1.2, (samples, arm.dof)):
        M, bias = mujoco_dynamics(model, q)
        np.testing.assert_allclose(dynsimp.gim(arm, q), M, rtol=0, atol=1e-12 * max(1.0, abs(M).max()))
        g = dynsimp.gravity_torques(arm, q)
        np.testing.assert_allclose(g, bias, rtol=0, atol=1e-12 * max(1.0, abs(bias).max()))


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("", ""),  # as written: refs on every joint, a default pos, a welded body, unnamed bodies
        ('ref="0.7"', 'ref="0"'),
        ('ref="0.05"', 'ref="-0.3"'),
        ('<compiler angle="radian"/>', '<compiler angle="degree"/>'),  # ref in degrees then
        ('<option gravity="0.3 -0.2 -9.81"/>', '<option gravity="0.3 -0.2 -9.81"><flag gravity="disable"/></option>'),
        ('<option gravity="0.3 -0.2 -9.81"/>', '<option gravity="0 0 -9.81" timestep="0.001"/>'),
        ("</worldbody>", '</worldbody><equality><connect body1="upper" body2="weight" anchor="0 0 0" active="false"/>'
         "</equality>"),
        ("</worldbody>", '</worldbody><equality><connect body1="upper" body2="weight" anchor="0 0 0"/></equality>'
         '<option><flag equality="disable"/></option>'),
        ("</worldbody>", '</worldbody><equality><connect body1="upper" body2="weight" anchor="0 0 0"/></equality>'
         '<option><flag constraint="disable"/></option>'),
        ('<body name="weight"', '<body name="~body3"'),  # a real name like a generated one
    ],
)
def test_serial_mjcf_is_what_mujoco_computes(old, new):
    text = SERIAL.replace(old, new) if old else SERIAL
    assert old in SERIAL
    model = mujoco.MjModel.from_xml_string(text)
    arm = parse_mjcf(text)
    assert arm.joint_names == ("shoulder", "elbow", "slider")
    assert_same_dynamics(arm, model)
    if "disable" in new and "gravity" in new:
        assert arm.gravity == (0.0, 0.0, 0.0)
    names = [lk.name for lk in arm.links]
    assert len(set(names)) == 3 and names[0] == "upper"


def test_joint_ref_moves_the_zero_to_mujocos_qpos():
    # without honouring ref, q = 0 would be the pose as written; MuJoCo's qpos = 0 is turned by -ref
    arm = parse_mjcf(SERIAL)
    model = mujoco.MjModel.from_xml_string(SERIAL)
    M0, _ = mujoco_dynamics(model, np.zeros(3))
    Mref, _ = mujoco_dynamics(model, model.qpos0)
    assert abs(M0 - Mref).max() > 1e-3  # the test can tell the two apart
    np.testing.assert_allclose(dynsimp.gim(arm, np.zeros(3)), M0, atol=1e-12)


@pytest.mark.parametrize(
    ("option", "field"),
    [('density="1.2"', "option density"), ('viscosity="1e-5"', "option viscosity"), ('wind="1 0 0"', "option wind"),
     ('density="1000" viscosity="0.001"', "option density")],
)
def test_fluid_options_are_refused_by_name(tmp_path, option, field):
    path = tmp_path / "fluid.xml"
    path.write_text(SERIAL.replace('<option gravity="0.3 -0.2 -9.81"/>', f'<option gravity="0 0 -9.81" {option}/>'))
    result = CliRunner().invoke(app, ["gim", str(path)])
    assert result.exit_code == 2
    line = result.stderr.strip()
    assert len(line.splitlines()) == 1 and str(path) in line and field in line and "fluid" in line, line


def test_inactive_loop_is_no_loop_and_an_active_one_is():
    active = FIVEBAR_EXAMPLE.replace('site2="rear"/>', 'site2="rear" active="true"/>')
    assert isinstance(parse_mjcf(active), ClosedLoopRobot)
    inactive = FIVEBAR_EXAMPLE.replace('site2="rear"/>', 'site2="rear" active="false"/>')
    with pytest.raises(ModelError, match="branching tree without <connect> loops"):
        parse_mjcf(inactive)  # the two open chains are a tree: refused, not read as a loop


# the format comes from the root element, not from words in a comment
URDF_SAYING_MUJOCO = """<?xml version="1.0"?>
<!-- converted from <mujoco model="x"> by hand -->
<robot name="pendulum">
  <link name="base"/>
  <link name="rod"><inertial><origin xyz="0 0 -0.5"/><mass value="2"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="rod"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1.5" effort="3" velocity="2"/></joint>
</robot>
"""


@pytest.mark.parametrize("suffix", [".xml", ".urdf"])
def test_format_from_the_root_element(tmp_path, suffix):
    urdf = tmp_path / f"pendulum{suffix}"
    urdf.write_text(URDF_SAYING_MUJOCO)
    robot = dynsimp.load(urdf)
    assert robot.source.format == "urdf" and robot.joints[0].limits.upper == 1.5  # the URDF reader, limits kept
    mjcf = tmp_path / f"five{suffix}"
    mjcf.write_text("<!-- not a <robot> file -->\n" + FIVEBAR_EXAMPLE.strip())
    assert dynsimp.load(mjcf).source.format == "mjcf"
    other = tmp_path / f"other{suffix}"
    other.write_text("<!-- <robot> <mujoco> --><sdf/>")
    with pytest.raises(ModelError, match="root element is <sdf>") as info:
        dynsimp.load(other)
    assert info.value.file == str(other)


# ---------------------------------------------------------------------------------------------
# designs written back into MJCF: re-read by MuJoCo, goal met there, the rest byte for byte

PLANAR = """<?xml version="1.0" encoding="utf-8"?>
<!-- planar arm: refs, a welded weight, joint pos from <default>, unnamed bodies, an include -->
<mujoco model="planar">
  <compiler angle="radian" meshdir="../assets"/>
  <option gravity="0 0 -9.81"/>
  <default><joint pos="0 0 0.02"/></default>
  <include file="parts.xml"/>
  <worldbody>
    <body pos="0 0 0.1">
      <joint name="j1" type="hinge" axis="0 0 1" ref="0.7"/>
      <inertial pos="0.2 0.01 0" mass="2" diaginertia="0.01 0.05 0.05"/>
      <body pos="0.4 0 0">
        <joint name="j2" type="hinge" axis="0 0 1" ref="-0.4"/>
        <inertial pos="0.15 0 0.02" mass="1.2" fullinertia="0.004 0.02 0.021 0.001 0 0.0005"/>
        <body name="weight" pos="0.3 0 0"><inertial pos="0 0 0" mass="0.075" diaginertia="1e-4 1e-4 1e-4"/></body>
        <geom type="mesh" mesh="tet" mass="0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def planar_files(tmp_path):
    import trimesh

    (tmp_path / "src").mkdir()
    (tmp_path / "assets").mkdir()
    tet = trimesh.Trimesh(vertices=[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]],
                          faces=[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])  # fmt: skip
    tet.export(tmp_path / "assets" / "tet.stl")
    (tmp_path / "src" / "parts.xml").write_text('<mujoco><asset><mesh name="tet" file="tet.stl"/></asset></mujoco>')
    source = tmp_path / "src" / "planar.xml"
    source.write_text(PLANAR)
    return source


def gim_spread(model, dof: int, seed: int = 5) -> tuple[np.ndarray, float, float]:
    """MuJoCo's GIM over random qpos: the mean, the largest deviation of an element, the scale."""
    rng = np.random.default_rng(seed)
    Ms = np.array([mujoco_dynamics(model, q)[0] for q in rng.uniform(-3, 3, (40, dof))])
    return Ms, float(np.abs(Ms - Ms.mean(axis=0)).max()), float(np.abs(Ms).max())


@pytest.mark.parametrize("where", ["elsewhere", "beside"])
def test_invariant_design_written_elsewhere_is_invariant_in_mujoco(tmp_path, monkeypatch, where):
    source = planar_files(tmp_path)
    original = mujoco.MjModel.from_xml_path(str(source))
    assert gim_spread(original, 2)[1] > 1e-3  # the arm as given is not invariant
    out_dir = tmp_path / "designs" if where == "elsewhere" else source.parent
    out_dir.mkdir(exist_ok=True)
    out = out_dir / "planar-invariant.xml"
    result = CliRunner().invoke(app, ["simplify", str(source), "--goal", "invariant", "--keep", "0", "--out", str(out)])
    assert result.exit_code == 0, result.output
    monkeypatch.chdir(tmp_path / "assets")  # run from another folder: the paths must still hold
    model = mujoco.MjModel.from_xml_path(str(out))
    _, spread, scale = gim_spread(model, 2)
    assert spread <= 1e-9 * scale, spread  # the welded weight counted once, the default pos honoured
    design = dynsimp.load(out)
    for q in np.random.default_rng(2).uniform(-2, 2, (4, 2)):
        np.testing.assert_allclose(dynsimp.gim(design, q), mujoco_dynamics(model, q)[0], atol=1e-12)
    written, before = out.read_text(), source.read_text()
    # declaration, comments and the untouched elements byte for byte; only the jointed body's inertial changed
    changed = [line for line in before.splitlines() if line not in written.splitlines()]
    expected = ['        <inertial pos="0.15 0 0.02" mass="1.2" fullinertia="0.004 0.02 0.021 0.001 0 0.0005"/>']
    if where == "elsewhere":
        expected.append('  <include file="parts.xml"/>')
    assert sorted(changed) == sorted(expected), changed
    assert written.startswith('<?xml version="1.0" encoding="utf-8"?>\n<!-- planar arm')
    assert 'mass="0.075" diaginertia="1e-4 1e-4 1e-4"' in written
    assert written.count("<inertial") == before.count("<inertial")


def test_unnamed_bodies_survive_simplify_of_a_closed_loop(tmp_path):
    text = FIVEBAR_EXAMPLE
    for name in ("upper_arm", "forearm", "crank", "coupler"):
        text = text.replace(f'<body name="{name}"', "<body")
    text = text.replace("<worldbody>", '<worldbody><body name="~body1" pos="0 0 -1"/>')  # a real name like ours
    source = tmp_path / "anonymous.xml"
    source.write_text(text)
    arm = dynsimp.load(source)
    names = [lk.name for lk in arm.tree.links]
    assert len(set(names)) == 4 and "~body1" not in names
    out = tmp_path / "anonymous-decoupled.xml"
    result = CliRunner().invoke(app, ["simplify", str(source), "--goal", "decoupled", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    design = dynsimp.load(out)
    written = out.read_text()
    for qa in design.reference_actuated + np.array([[0.3, -0.2], [-0.3, 0.4], [0.1, 0.1]]):
        Mr = mujoco_reduced_gim(written, design.assemble(qa), design.active_index)
        assert abs(Mr[1, 0]) < 1e-9 * abs(Mr).max()


def test_welded_design_that_cannot_be_split_is_refused(tmp_path):
    from dynsimp.io.mjcf import save_mjcf
    from dynsimp.model import Inertial

    arm = parse_mjcf(SERIAL, file=str(tmp_path / "arm.xml"))
    light = arm.with_inertials([arm.links[0].inertial, Inertial(0.1), arm.links[2].inertial])
    with pytest.raises(ModelError, match="welded to it") as info:
        save_mjcf(light, tmp_path / "out.xml")  # 0.1 kg is less than the welded 0.5 kg weight
    assert info.value.link == arm.links[1].name
    assert not (tmp_path / "out.xml").exists()


def test_duplicate_names_are_refused_naming_the_file(tmp_path):
    path = tmp_path / "dup.xml"
    path.write_text(SERIAL.replace('<body name="weight"', '<body name="upper"'))
    result = CliRunner().invoke(app, ["info", str(path)])
    assert result.exit_code == 2
    line = result.stderr.strip()
    assert len(line.splitlines()) == 1 and line.startswith(f"dynsimp: error: {path}") and "upper" in line, line
