"""MJCF in and out through the ``mujoco`` package, checked against MuJoCo itself.

Reference: MuJoCo's ``mj_fullM`` (the tree's mass matrix) projected on the null space of its
equality-constraint Jacobian (``efc_J`` rows of the connect constraints) at the same assembled
state — MuJoCo's constraints are soft, so its accelerations are no exact reference, but these
two matrices are.
"""

from __future__ import annotations

import json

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
    """connect by body1/body2/anchor (body2's anchor taken at the keyframe, not at qpos0), a
    geom-less welded body merged into its link, a joint away from its body's origin."""
    text = FIVEBAR_EXAMPLE.replace(
        '<connect name="parallelogram" site1="tip" site2="rear"/>',
        '<connect name="parallelogram" body1="coupler" body2="forearm" anchor="0.5 0 0"/>',
    ).replace(
        '<site name="tip" pos="0.5 0 0"/>',
        '<site name="tip" pos="0.5 0 0"/><body name="weight" pos="0.1 0 0">'
        '<inertial pos="0 0 0" mass="0.3" diaginertia="1e-4 1e-4 1e-4"/></body>',
    )
    arm = parse_mjcf(text)
    assert [lk.name for lk in arm.tree.links] == ["upper_arm", "forearm", "crank", "coupler"]
    assert abs(arm.tree.links[3].inertial.mass - 1.3) < 1e-12
    q = arm.assemble(arm.reference_actuated + 0.2)
    Mr = dynsimp.gim(arm, arm.reference_actuated + 0.2)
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
