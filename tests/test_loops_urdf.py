"""A closed-loop model file whose tree comes from a URDF (``urdf: arm.urdf``).

The five-bar of examples/fivebar.yaml written here as a URDF (its base rotation as a fixed joint
from ``world``) must give the same reduced GIM and gravity as the model file's own tree. With the
forearm split into two URDF links welded by a fixed joint (the loop closing on the welded one),
the reference is the linearity of ``M_r`` and ``g_r`` in each body's inertial data: the welded
body's part, moved into the forearm's frame by the offset alone (a translation leaves the inertia
about the mass centre unchanged), adds its own contribution.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import dynsimp
from dynsimp import models
from dynsimp.cli import app
from dynsimp.model import Inertial, ModelError

ROD = (
    '<inertial><origin xyz="{c} 0 0"/><mass value="{m}"/>'
    '<inertia ixx="{ixx}" iyy="{iyy}" izz="{iyy}" ixy="0" ixz="0" iyz="0"/></inertial>'
)


def rod(m: float, c: float, length: float, r: float = 0.02) -> str:
    return ROD.format(m=m, c=c, ixx=repr(m * r * r / 2), iyy=repr(m * (3 * r * r + length * length) / 12))


def joint(name, parent, child, xyz="0 0 0", rpy="0 0 0", kind="revolute") -> str:
    axis = '<axis xyz="0 0 1"/>' if kind != "fixed" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/>{axis}</joint>'
    )


def fivebar_urdf(forearm: str | None = None, extra: str = "", elbow_xyz: str = "0.5 0 0") -> str:
    """examples/fivebar.yaml's numbers (uniform rods, r = 2 cm) as a URDF."""
    forearm = rod(1.6, 0.2, 0.8) if forearm is None else forearm
    return (
        '<?xml version="1.0"?><robot name="fivebar_urdf"><link name="world"/><link name="base"/>'
        f'<link name="upper_arm">{rod(2.0, 0.25, 0.5)}</link><link name="forearm">{forearm}</link>'
        f'<link name="crank">{rod(0.8, 0.1, 0.2)}</link><link name="coupler">{rod(1.0, 0.25, 0.5)}</link>'
        + joint("mount", "world", "base", rpy=repr(math.pi / 2) + " 0 0", kind="fixed")
        + joint("motor1", "base", "upper_arm")
        + joint("elbow", "upper_arm", "forearm", xyz=elbow_xyz)
        + joint("motor2", "base", "crank")
        + joint("knee", "crank", "coupler", xyz="0.2 0 0")
        + extra
        + "</robot>"
    )


def model_text(urdf: str = "arm.urdf", link_b: str = "forearm", point_b: str = "[-0.2, 0, 0]", more: str = "") -> str:
    return f"""name: fivebar_from_urdf
urdf: {urdf}
gravity: [0, 0, -9.81]
{more}loops:
  - {{name: parallelogram, type: revolute, link_a: coupler, point_a: [0.5, 0, 0],
     link_b: {link_b}, point_b: {point_b}, axis: [0, 0, 1]}}
actuated: [motor1, motor2]
reference: {{motor1: 60deg, elbow: -90deg, motor2: 150deg, knee: -90deg}}
"""


def write(tmp_path: Path, urdf: str, model: str) -> Path:
    (tmp_path / "sub").mkdir(exist_ok=True)
    (tmp_path / "sub" / "arm.urdf").write_text(urdf)
    path = tmp_path / "sub" / "arm.yaml"
    path.write_text(model)
    return path


def states(arm, n: int = 25) -> np.ndarray:
    rng = np.random.default_rng(3)
    return arm.reference_actuated + rng.uniform(-0.5, 0.5, (n, arm.dof))


def test_tree_from_urdf_equals_model_file_tree(tmp_path, monkeypatch):
    path = write(tmp_path, fivebar_urdf(), model_text())
    monkeypatch.chdir(tmp_path)  # the URDF path is relative to the model file, not to the working directory
    arm, reference = dynsimp.load(path), models.fivebar()
    assert arm.tree.joint_names == reference.tree.joint_names and arm.tree.parents == reference.tree.parents
    Qa = states(reference)
    M, M_ref = dynsimp.gim(arm, Qa), dynsimp.gim(reference, Qa)
    assert np.abs(M - M_ref).max() <= 1e-12 * np.abs(M_ref).max()
    g, g_ref = dynsimp.gravity_torques(arm, Qa), dynsimp.gravity_torques(reference, Qa)
    assert np.abs(g - g_ref).max() <= 1e-12 * np.abs(g_ref).max()
    # the command line reads it too, and info shows the tree
    result = CliRunner().invoke(app, ["info", str(path), "--json"])
    assert result.exit_code == 0, result.output
    assert "crank" in result.output and '"parent": "world"' in result.output


def test_welded_link_in_the_tree_and_in_a_loop(tmp_path):
    part_a = Inertial(1.0, (0.1, 0.0, 0.0), (2e-4, 0.03, 0.03, 0.0, 0.0, 0.0))
    part_b = Inertial(0.6, (0.05, 0.01, 0.0), (1e-3, 2e-3, 2.5e-3, 0.0, 0.0, 0.0))

    def inertial_xml(p: Inertial) -> str:
        ixx, iyy, izz, ixy, ixz, iyz = p.inertia
        return (
            f'<inertial><origin xyz="{" ".join(map(repr, p.com))}"/><mass value="{p.mass!r}"/>'
            f'<inertia ixx="{ixx!r}" iyy="{iyy!r}" izz="{izz!r}" ixy="{ixy!r}" ixz="{ixz!r}" iyz="{iyz!r}"/></inertial>'
        )

    extra = f'<link name="tool">{inertial_xml(part_b)}</link>'
    extra += joint("tool_mount", "forearm", "tool", "0.4 0 0", kind="fixed")
    # the loop closes on the welded link: forearm's (-0.2, 0, 0) is tool's (-0.6, 0, 0)
    path = write(tmp_path, fivebar_urdf(inertial_xml(part_a), extra), model_text(link_b="tool", point_b="[-0.6, 0, 0]"))
    arm = dynsimp.load(path)
    assert arm.tree.link_names == ("upper_arm", "forearm", "crank", "coupler")
    assert arm.loops[0].link_b == "forearm" and np.allclose(arm.loops[0].point_b, (-0.2, 0, 0))
    # linearity in the forearm body: M_r(A + B) = M_r(A) + M_r(B moved by the offset) - M_r(massless)
    base = models.fivebar()
    k = base.tree.link_names.index("forearm")

    def with_forearm(inertial):
        links = [lk.inertial for lk in base.tree.links]
        links[k] = inertial
        tree = base.tree.with_inertials(links)
        return type(base)(base.name, tree, base.loops, base.actuated, base.reference)

    moved_b = Inertial(part_b.mass, (part_b.com[0] + 0.4, part_b.com[1], part_b.com[2]), part_b.inertia)
    arms = [with_forearm(part_a), with_forearm(moved_b), with_forearm(Inertial())]
    Qa = states(base)
    for f in (dynsimp.gim, dynsimp.gravity_torques):
        expected = f(arms[0], Qa) + f(arms[1], Qa) - f(arms[2], Qa)
        assert np.abs(f(arm, Qa) - expected).max() <= 1e-11 * np.abs(expected).max()


def test_errors_name_the_file_and_field(tmp_path):
    cases = [
        (fivebar_urdf(), model_text(urdf="missing.urdf"), "arm.yaml", "urdf", "no URDF file"),
        (fivebar_urdf(elbow_xyz="0.5 0 nan"), model_text(), "arm.urdf", "origin.xyz", "not 3 numbers"),
        (fivebar_urdf(), model_text(more="joints: []\n"), "arm.yaml", "joints", "comes from the URDF"),
        # the root link is the fixed base: a loop may close on it, but this one does not close there
        (fivebar_urdf(), model_text(link_b="world"), "arm.yaml", "reference", "loop parallelogram does not close"),
        (fivebar_urdf(), model_text(link_b="nowhere"), "arm.yaml", "link_b", "no link named 'nowhere'"),
        (
            fivebar_urdf(),
            model_text().replace("motor1: 60deg,", "motor1: 60deg, mount: 0,"),
            "arm.yaml",
            "reference",
            "no joint(s) ['mount']",
        ),
    ]
    for urdf, model, file, field, message in cases:
        path = write(tmp_path, urdf, model)
        with pytest.raises(ModelError) as info:
            dynsimp.load(path)
        error = info.value
        assert Path(error.file).name == file and error.field == field and message in str(error), str(error)
    result = CliRunner().invoke(app, ["info", str(path)])
    assert result.exit_code == 2 and "mount" in result.output
