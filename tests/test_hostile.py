"""Hostile and odd input (issue 11): each example of the issue, as a test that failed before.

A bad input is exit 2 with one line on stderr naming the file (and the link/joint and field
where there is one); nothing is silently read as something else. Expected numbers come from
Pinocchio (tests/pin_reference.py) or from a closed form written here.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import dynsimp
from dynsimp import models
from dynsimp.cli import app
from dynsimp.model import DHRow, Inertial, Joint, Link, ModelError, Origin, Robot
from limited import run_limited

runner = CliRunner()
DYNSIMP = Path(sys.executable).with_name("dynsimp")


def invoke(*args: str):
    return runner.invoke(app, list(args))


def assert_bad_input(result, *needles: str) -> str:
    try:
        text = result.stderr.strip()
    except ValueError:
        text = result.output.strip()
    assert result.exit_code == 2, (result.exit_code, result.output)
    assert len(text.splitlines()) == 1, text
    assert "Traceback" not in result.output
    for needle in needles:
        assert needle in text, (needle, text)
    return text


PLANAR = """name: arm
convention: standard
joints:
  - name: j1
    type: revolute
    dh: {a: 0.5, alpha: 0, b: 0, theta: 0}
    link: {name: l1, mass: MASS, com: [-0.25, 0, 0], inertia: {ixx: 0.001, iyy: 0.02, izz: 0.02}}
"""

URDF = """<?xml version="1.0" encoding="ENCODING"?>
<robot name="NAME">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0 0 -0.5"/><mass value="MASS"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="hinge" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/></joint>
</robot>
"""


def write(tmp_path: Path, name: str, text: str | bytes) -> str:
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return str(path)


# ---------------------------------------------------------------------------------------------
# YAML: aliases, depth, duplicate keys, numbers, mixed keys, encodings


def alias_bomb(levels: int = 9) -> str:
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for k in range(1, levels):
        lines.append(f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 9)}]")
    return "\n".join(lines) + f"\nname: *a{levels - 1}\nconvention: standard\njoints: []\n"


def test_alias_bomb_is_refused_at_once(tmp_path):
    # it used to grow past 2 GiB; in a child process limited to 1 GiB it must fail fast and cleanly
    path = write(tmp_path, "bomb.yaml", alias_bomb())
    run = run_limited("info", path)
    assert run.returncode == 2, run.stderr
    assert "bomb.yaml" in run.stderr and "alias" in run.stderr and len(run.stderr.strip().splitlines()) == 1


def test_deep_nesting(tmp_path):
    path = write(tmp_path, "deep.yaml", "name: " + "[" * 400 + "]" * 400 + "\nconvention: standard\n")
    assert_bad_input(invoke("info", path), "deep.yaml", "nested deeper")


@pytest.mark.parametrize(
    ("first", "second", "key"),
    [("convention: modified", "convention: standard", "convention"), ("mass: -1.0", "mass: 1.0", "mass")],
)
def test_duplicate_keys_are_refused(tmp_path, first, second, key):
    if key == "convention":
        text = PLANAR.replace("MASS", "1.0").replace("convention: standard", f"{first}\n{second}")
        line = 3
    else:
        text = PLANAR.replace("mass: MASS", f"{first}, {second}")
        line = 7
    assert_bad_input(invoke("info", write(tmp_path, "dup.yaml", text)), "dup.yaml", f"'{key}'", f"line {line}")


@pytest.mark.parametrize("mass", ["1" + "0" * 400, "1e400", "1_0", "0x10", ".inf", ".nan", "1:30", "!!float 1_0"])
def test_strict_numbers_in_model_files(tmp_path, mass):
    assert_bad_input(invoke("info", write(tmp_path, "m.yaml", PLANAR.replace("MASS", mass))), "m.yaml", "mass")


def test_yaml_booleans_and_names_are_literal(tmp_path):
    # YAML 1.1 reads "on" as True and "1_0" as 10; names stay what was written
    text = PLANAR.replace("MASS", "1.0").replace("name: arm", "name: on").replace("name: l1", "name: 1_0")
    robot = dynsimp.load(write(tmp_path, "lit.yaml", text))
    assert (robot.name, robot.links[0].name) == ("on", "1_0")


def test_unknown_keys_of_mixed_types(tmp_path):
    text = PLANAR.replace("MASS", "1.0") + "1: x\nfoo: y\n"
    assert_bad_input(invoke("info", write(tmp_path, "mixed.yaml", text)), "mixed.yaml", "'1'", "'foo'")


def test_model_file_not_utf8(tmp_path):
    text = PLANAR.replace("MASS", "1.0").replace("name: arm", "name: bras-é").encode("latin-1")
    message = assert_bad_input(invoke("info", write(tmp_path, "latin.yaml", text)), "latin.yaml", "offset")
    assert "codec" not in message and not message.endswith("'")


def test_model_file_utf16_with_bom(tmp_path):
    text = PLANAR.replace("MASS", "1.0").replace("name: arm", "name: bras-é")
    robot = dynsimp.load(write(tmp_path, "u16.yaml", text.encode("utf-16")))
    assert robot.name == "bras-é"


# ---------------------------------------------------------------------------------------------
# URDF: encodings, strict numbers, paths


@pytest.mark.parametrize("encoding", ["ISO-8859-1", "UTF-16"])
def test_urdf_declared_encodings(tmp_path, encoding):
    text = URDF.replace("ENCODING", encoding).replace("NAME", "pendule-é").replace("MASS", "2")
    robot = dynsimp.load(write(tmp_path, "p.urdf", text.encode(encoding)))
    assert robot.name == "pendule-é"
    assert robot.links[0].inertial.mass == 2.0
    result = invoke("info", str(tmp_path / "p.urdf"), "--json")
    assert result.exit_code == 0 and json.loads(result.stdout)["name"] == "pendule-é"


def test_urdf_undecodable(tmp_path):
    text = URDF.replace("ENCODING", "UTF-8").replace("NAME", "é").replace("MASS", "2").encode("latin-1")
    assert_bad_input(invoke("info", write(tmp_path, "bad.urdf", text)), "bad.urdf", "utf-8", "offset")


@pytest.mark.parametrize("mass", ["1_0", "nan", "inf", "1e400", "0x10", "١"])
def test_strict_numbers_in_urdf(tmp_path, mass):
    text = URDF.replace("ENCODING", "UTF-8").replace("NAME", "p").replace("MASS", mass)
    assert_bad_input(invoke("info", write(tmp_path, "n.urdf", text)), "n.urdf", "arm", "mass")


def test_path_errors(tmp_path):
    (tmp_path / "x.urdf").mkdir()
    assert_bad_input(invoke("info", str(tmp_path / "x.urdf")), "x.urdf", "directory")
    locked = tmp_path / "locked.yaml"
    locked.write_text(PLANAR.replace("MASS", "1.0"))
    locked.chmod(0)
    if os.access(locked, os.R_OK):  # root reads anything: nothing to test there
        return
    assert_bad_input(invoke("info", str(locked)), "locked.yaml", "ermission")


# ---------------------------------------------------------------------------------------------
# magnitudes

HUGE = [
    ("mass", "mass"),
    ("com: [-0.25, 0, 0]", "com"),
    ("a: 0.5", "dh.a"),
    ("alpha: 0", "dh.alpha"),
]


@pytest.mark.parametrize(("where", "field"), HUGE)
def test_huge_values_refused_with_the_field(tmp_path, where, field):
    text = PLANAR.replace("MASS", "1.0")
    text = {
        "mass": text.replace("mass: 1.0", "mass: 1e308"),
        "com": text.replace("com: [-0.25, 0, 0]", "com: [1e308, 0, 0]"),
        "dh.a": text.replace("a: 0.5", "a: 1e308"),
        "dh.alpha": text.replace("alpha: 0", "alpha: 1e308"),
    }[field]
    path = write(tmp_path, "huge.yaml", text)
    for command in ("info", "analyze"):
        assert_bad_input(invoke(command, path), "huge.yaml", field, "physical range")


def test_huge_urdf_origin_and_rpy(tmp_path):
    for attr, field in (('xyz="1e308 0 0"', "origin.xyz"), ('rpy="0 0 1e308"', "origin.rpy")):
        text = URDF.replace("ENCODING", "UTF-8").replace("NAME", "p").replace("MASS", "2")
        text = text.replace('<axis xyz="0 1 0"/>', f'<origin {attr}/><axis xyz="0 1 0"/>')
        assert_bad_input(invoke("simplify", write(tmp_path, "o.urdf", text), "--goal", "invariant"), "hinge", field)


def test_ranges_admit_real_robots():
    for name in models.names():
        dynsimp.model.check_ranges(models.get(name))


# ---------------------------------------------------------------------------------------------
# outputs


def test_gim_q_must_be_finite():
    for q in ("nan,0,0", "inf,0,0", "1e400,0,0", "1_0,0,0"):
        assert_bad_input(invoke("gim", "saha3", "--q", q, "--json"), "--q")


def test_out_checked_before_the_work(tmp_path, monkeypatch):
    import dynsimp.synthesis

    def boom(*args, **kwargs):
        raise AssertionError("the computation ran before --out was checked")

    monkeypatch.setattr(dynsimp.synthesis, "simplify", boom)
    (tmp_path / "dir.urdf").mkdir()
    cases = [(tmp_path / "dir.urdf", "directory"), ("/proc/x.urdf", "virtual"), (tmp_path / "a.txt", "type")]
    for out, needle in cases:
        result = invoke("simplify", "saha3", "--goal", "invariant", "--out", str(out), "--force")
        assert_bad_input(result, "--out", needle)
    (tmp_path / "file").write_text("")
    result = invoke("simplify", "saha3", "--goal", "invariant", "--out", str(tmp_path / "file" / "a.urdf"))
    assert_bad_input(result, "--out", "not a directory")


def test_json_is_standard():
    from dynsimp.io.outputs import NonFiniteOutput, print_json

    with pytest.raises(NonFiniteOutput):
        print_json({"x": float("nan")})


# ---------------------------------------------------------------------------------------------
# numerical safety


def _point_mass_arm() -> Robot:
    """Two intersecting axes (z, then y) and one point mass 0.5 m out along x of link 2: at
    q2 = pi/2 the mass sits on axis 1, so joint 1 carries no inertia and the GIM is singular."""
    joints = (Joint("j1", "revolute", origin=Origin(), axis=(0.0, 0.0, 1.0)),
              Joint("j2", "revolute", origin=Origin(), axis=(0.0, 1.0, 0.0)))  # fmt: skip
    return Robot("rr", joints, (Link("a"), Link("b", Inertial(1.0, (0.5, 0.0, 0.0)))))


def test_forward_dynamics_refuses_a_singular_gim():
    arm = _point_mass_arm()
    q = np.array([0.3, 0.2])
    # off the singularity: M qdd = tau - g, with M in closed form (point mass m at r = 0.5)
    m, r = 1.0, 0.5
    M = np.array([[m * (r * math.cos(q[1])) ** 2, 0.0], [0.0, m * r * r]])
    g = dynsimp.gravity_torques(arm, q)
    assert np.allclose(dynsimp.forward_dynamics(arm, q, [0, 0], [1.0, 1.0]), np.linalg.solve(M, [1.0, 1.0] - g))
    bad = np.array([0.3, math.pi / 2])
    for states in (bad, np.vstack([np.tile(q, (3, 1)), bad]), np.vstack([np.tile(q, (300, 1)), bad])):
        with pytest.raises(ModelError, match="singular") as info:
            dynsimp.forward_dynamics(arm, states, np.zeros_like(states), np.ones_like(states))
        assert info.value.joint == "j1"


def test_forward_dynamics_refuses_a_joint_that_never_carries_inertia():
    # point masses at the DH frame origins: the last one lies on the last joint's axis
    rows = (DHRow(alpha=math.pi / 2, b=0.3), DHRow(a=0.4), DHRow(alpha=math.pi / 2))
    joints = tuple(Joint(f"j{k}", "revolute", dh=row) for k, row in enumerate(rows, start=1))
    arm = Robot("pm", joints, tuple(Link(f"l{k}", Inertial(1.0)) for k in (1, 2, 3)), convention="standard")
    with pytest.raises(ModelError, match="never carry inertia") as info:
        dynsimp.forward_dynamics(arm, [0.1, 0.2, 0.3], [0, 0, 0], [1, 1, 1])
    assert info.value.joint == "j3"
    with_armature = arm.replace(joints=(*joints[:2], Joint("j3", "revolute", dh=rows[2], armature=0.01)))
    assert np.isfinite(dynsimp.forward_dynamics(with_armature, [0.1, 0.2, 0.3], [0, 0, 0], [1, 1, 1])).all()


def test_forward_dynamics_nan_input():
    arm = models.planar2r()
    with pytest.raises(ValueError, match="q holds"):
        dynsimp.forward_dynamics(arm, np.array([np.nan, 0.0]), np.zeros(2), np.zeros(2))


# ---------------------------------------------------------------------------------------------
# URDF trees: validation after welding, and designs written back into the whole file


def test_non_physical_links_no_chain_uses_are_warnings():
    from robot_data import erd_path

    for rel, tip, names in (
        ("tiago_description/robots/tiago_no_hand.urdf", "head_2_link", ["base_antenna_left_link"]),
        ("pr2_description/urdf/pr2.urdf", "head_tilt_link", ["sensor_mount_link", "double_stereo_link"]),
    ):
        path = erd_path(rel)
        with pytest.warns(dynsimp.model.ModelWarning) as caught:
            robot = dynsimp.load(path, tip=tip)
        said = " ".join(str(w.message) for w in caught)
        assert all(name in said for name in names), said
        result = invoke("info", str(path), "--tip", tip, "--json")
        assert result.exit_code == 0, result.output
        assert all(f"dynsimp: warning: {path}: link {name}" in result.stderr for name in names)
        assert json.loads(result.stdout)["name"] == robot.name


def test_a_non_physical_chain_body_is_still_an_error(tmp_path):
    text = URDF.replace("ENCODING", "UTF-8").replace("NAME", "p").replace("MASS", "2")
    text = text.replace('izz="0.001"', 'izz="0.5"')  # 0.5 > 0.1 + 0.1: the only part of the body
    assert_bad_input(invoke("info", write(tmp_path, "t.urdf", text)), "t.urdf", "link arm", "triangle")


WRITE_BACK = [
    ("tiago_description/robots/tiago_no_hand.urdf", "head_2_link"),
    ("so_arm_description/urdf/so101.urdf", "gripper_frame_link"),
    ("talos_data/robots/talos_full_v2.urdf", "gripper_left_base_link"),
    ("baxter_description/urdf/baxter.urdf", "left_gripper"),
]


@pytest.mark.parametrize(("rel", "tip"), WRITE_BACK)
def test_design_written_back_keeps_the_links_behind_locked_joints(rel, tip):
    import xml.etree.ElementTree as ET

    pin = pytest.importorskip("pinocchio")
    from dynsimp.io import urdf as U
    from dynsimp.io.urdf import _body_parts, to_urdf
    from robot_data import erd_path

    path = erd_path(rel)
    with warnings.catch_warnings():  # tiago's antennas (see the test above)
        warnings.simplefilter("ignore", dynsimp.model.ModelWarning)
        robot = dynsimp.load(path, tip=tip)
    # a design: every chain body gains a 10 g point mass 1 cm off its origin (changes each body)
    extra = Inertial(0.01, (0.01, 0.0, 0.0))
    designed = [U._combine([lk.inertial, extra]) for lk in robot.links]
    changed = robot.with_inertials(designed)
    text = to_urdf(changed)
    original, written = ET.parse(path).getroot(), ET.fromstring(text)
    # which links belong to the design (a moving link and what fixed joints weld to it)
    links = {e.get("name"): e for e in original.findall("link")}
    tree_links = {n: U._ULink(n, None) for n in links}
    joints = [U._read_joint(e, e.get("name"), tree_links, file=str(path)) for e in original.findall("joint")]
    tree = U._Tree(tree_links, joints, str(path))
    parts = _body_parts(tree, tree.path_to(tip))
    designed_links = {name for body in parts[1:] for name, _, locked in body if not locked}
    behind_locks = {name for body in parts[1:] for name, _, locked in body if locked}
    assert behind_locks, "the case must have links behind locked joints"
    for name, element in links.items():
        if name in designed_links:
            continue
        before, after = element.find("inertial"), written.find(f"link[@name='{name}']/inertial")
        assert (before is None) == (after is None), name
        if before is not None:
            assert _same(before, after), name
    # Pinocchio reads the written file: the whole robot weighs the original plus the added masses,
    # and its chain (other joints locked at 0) has the dynamics of the design
    full_before = pin.buildModelFromXML(ET.tostring(original, encoding="unicode"))
    full_after = pin.buildModelFromXML(text)
    added = extra.mass * robot.dof
    assert pin.computeTotalMass(full_after) == pytest.approx(pin.computeTotalMass(full_before) + added, rel=1e-12)
    locked = [full_after.getJointId(n) for n in full_after.names[1:] if n not in robot.joint_names]
    chain = pin.buildReducedModel(full_after, locked, pin.neutral(full_after))
    assert tuple(chain.names)[1:] == robot.joint_names
    data = chain.createData()
    rng = np.random.default_rng(11)
    for _ in range(3):
        q = rng.uniform(-1.0, 1.0, robot.dof)
        M = pin.crba(chain, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(M, dynsimp.gim(changed, q), rtol=1e-9, atol=1e-12)


def _same(a, b) -> bool:
    return a.tag == b.tag and a.attrib == b.attrib and len(a) == len(b) and all(map(_same, a, b))


# ---------------------------------------------------------------------------------------------
# solver chatter and the so101 solve


def test_chatter_from_c_on_descriptor_1_is_captured():
    # a child process, so that descriptor 1 is a pipe we read: C's printf and a raw write to fd 1
    code = (
        "import ctypes, os\n"
        "from dynsimp.synthesis.chatter import captured_stdout\n"
        "with captured_stdout() as said:\n"
        "    ctypes.CDLL(None).printf(b'ERROR: from C\\n')\n"
        "    os.write(1, b'raw write\\n')\n"
        "    print('from Python')\n"
        "import sys; sys.stderr.write(repr(said))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout == ""
    assert all(text in run.stderr for text in ("ERROR: from C", "raw write", "from Python"))


def test_so101_invariant_program_gets_a_verdict_from_clarabel():
    """The so101's equalities are nearly dependent (its URDF rounds angles): as given, Clarabel
    stopped at its iteration limit and the SCS fallback printed on stdout. As a well-conditioned
    row basis the primary solver decides (infeasible: axes 1 and 5 change their angle)."""
    from dynsimp.synthesis.program import solve_design
    from dynsimp.synthesis.requirements import Goal, requirements
    from robot_data import erd_path

    robot = dynsimp.load(erd_path("so_arm_description/urdf/so101.urdf"), tip="gripper_frame_link")
    assert solve_design(robot, requirements(robot, Goal.parse("invariant"))).status == "infeasible"


def test_a_joint_that_never_carries_inertia_is_a_warning_at_load(tmp_path):
    text = """name: pm
convention: standard
joints:
  - {name: j1, type: revolute, dh: {alpha: 90deg, b: 0.3}, link: {name: l1, mass: 1.0}}
  - {name: j2, type: revolute, dh: {a: 0.4}, link: {name: l2, mass: 1.0}}
  - {name: j3, type: revolute, dh: {alpha: 90deg}, link: {name: l3, mass: 1.0}}
"""
    path = write(tmp_path, "pm.yaml", text)
    with pytest.warns(dynsimp.model.ModelWarning, match="joint j3: can never carry inertia"):
        robot = dynsimp.load(path)
    from dynsimp.core.packing import pack

    assert dynsimp.model.inertia_free_joint(robot) == pack(robot).massless_tip_joint == "j3"
    result = invoke("info", path)
    assert result.exit_code == 0 and "dynsimp: warning:" in result.stderr and "j3" in result.stderr


# ---------------------------------------------------------------------------------------------
# bounded work, one clear line (issue 19): special and huge files everywhere a file is read,
# bounded durations and assemblies. Each case runs in a child process with bounded memory; its
# timeout is a hang guard (a FIFO blocked forever before), not a measure of speed.

HANG_GUARD = 60.0


def refused_once(run: subprocess.CompletedProcess, *needles: str) -> str:
    """Exit 2 with exactly one ``dynsimp: error:`` line holding every needle; nothing else on stderr."""
    assert run.returncode == 2, (run.returncode, run.stderr[-2000:])
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr[-2000:]
    assert lines[0].startswith("dynsimp: error: "), lines
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def special_file(tmp_path: Path, name: str, kind: str) -> Path:
    """A FIFO, a 2000 MiB sparse file, a directory, a symlink to a FIFO, or /dev/zero under ``name``."""
    path = tmp_path / name
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "sparse":
        with open(path, "wb") as handle:
            handle.truncate(2000 * 2**20)
    elif kind == "directory":
        path.mkdir()
    elif kind == "link-to-fifo":
        os.mkfifo(tmp_path / f"target-{name}")
        path.symlink_to(tmp_path / f"target-{name}")
    elif kind == "dev-zero":
        path.symlink_to("/dev/zero")
    return path


KINDS = {"fifo": "FIFO", "sparse": "larger than 32 MiB", "directory": "directory", "link-to-fifo": "FIFO",
         "dev-zero": "character device"}  # fmt: skip


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("name", ["m.yaml", "m.urdf", "m.xml", "m.mjcf"])
def test_special_model_files_are_refused_at_once(tmp_path, kind, name):
    path = special_file(tmp_path, name, kind)
    refused_once(run_limited("info", str(path), timeout=HANG_GUARD), str(path), KINDS[kind])


MJCF_WITH = """<mujoco model="m">
  <compiler meshdir="meshes"/>
  INCLUDE
  <asset>MESH</asset>
  <worldbody><body name="a"><joint name="j" type="hinge" axis="0 1 0"/>
    <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>GEOM</body></worldbody>
</mujoco>
"""


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("where", ["include", "nested include", "mesh", "texture"])
def test_special_files_named_by_an_mjcf_are_refused(tmp_path, kind, where):
    pytest.importorskip("mujoco")
    (tmp_path / "meshes").mkdir()
    include = mesh = geom = ""
    if where == "include":
        special_file(tmp_path, "part.xml", kind)
        include = '<include file="part.xml"/>'
    elif where == "nested include":
        special_file(tmp_path, "inner.xml", kind)
        (tmp_path / "outer.xml").write_text('<mujoco><include file="inner.xml"/></mujoco>')
        include = '<include file="outer.xml"/>'
    elif where == "mesh":
        special_file(tmp_path / "meshes", "part.stl", kind)
        mesh, geom = '<mesh name="p" file="part.stl"/>', '<geom type="mesh" mesh="p" mass="0"/>'
    else:
        special_file(tmp_path, "sky.png", kind)
        mesh = '<texture name="sky" type="skybox" file="sky.png"/>'
    path = tmp_path / "arm.xml"
    path.write_text(MJCF_WITH.replace("INCLUDE", include).replace("MESH", mesh).replace("GEOM", geom))
    refused_once(run_limited("info", str(path), timeout=HANG_GUARD), "arm.xml", KINDS[kind])


def test_an_mjcf_include_must_be_a_regular_file_in_python_too(tmp_path):
    special_file(tmp_path, "part.xml", "fifo")
    path = tmp_path / "arm.xml"
    path.write_text(MJCF_WITH.replace("INCLUDE", '<include file="part.xml"/>').replace("MESH", "").replace("GEOM", ""))
    with pytest.raises(ModelError, match="FIFO") as info:
        dynsimp.load(path)
    assert info.value.file == str(tmp_path / "part.xml") and "arm.xml" in str(info.value)


@pytest.mark.parametrize("kind", list(KINDS))
def test_special_collision_meshes_are_refused(tmp_path, kind):
    from dynsimp.io.geometry import collision_envelopes

    special_file(tmp_path, "part.stl", kind)
    text = URDF.replace("ENCODING", "UTF-8").replace("NAME", "p").replace("MASS", "2")
    mesh = '<collision><geometry><mesh filename="part.stl"/></geometry></collision>'
    text = text.replace("</inertial>", "</inertial>" + mesh)
    robot = dynsimp.load(write(tmp_path, "mesh.urdf", text))
    with pytest.raises(ModelError, match="cannot find" if kind == "directory" else KINDS[kind]) as info:
        collision_envelopes(robot)  # a folder is no mesh: not found there
    assert info.value.file.endswith("mesh.urdf") and info.value.link == "arm" and "part.stl" in str(info.value)


@pytest.mark.parametrize("kind", list(KINDS))
def test_special_trajectories_are_refused(tmp_path, kind):
    path = special_file(tmp_path, "ref.csv", kind)
    run = run_limited("simulate", "planar2r", "--trajectory", str(path), "--json", timeout=HANG_GUARD)
    refused_once(run, str(path), KINDS[kind])


@pytest.mark.parametrize(
    ("cell", "needle"),
    [("0_1", "'0_1'"), ("nan", "'nan'"), ("inf", "'inf'"), ("-inf", "'-inf'"), ("1e400", "'1e400'"), ("0x1", "'0x1'"),
     ("١", "'١'"), ("1 000", "'1 000'"), ("", "''"), ("1" * 60, "is not a finite decimal")],
)
def test_trajectory_numbers_are_strict(tmp_path, cell, needle):
    path = write(tmp_path, "ref.csv", f"t,q1,q2\n0,0,0\n0.5,{cell},0.1\n1,0.2,0.2\n")
    result = invoke("simulate", "planar2r", "--trajectory", path, "--json")
    assert_bad_input(result, "ref.csv", "line 3", needle)


@pytest.mark.parametrize("last", ["1e9", "601", "1e-5"])
def test_trajectory_time_is_bounded(tmp_path, last):
    path = write(tmp_path, "long.csv", f"t,q1,q2\n0,0,0\n{last},0.1,0.1\n")
    assert_bad_input(invoke("simulate", "planar2r", "--trajectory", path, "--json"), "long.csv", "line 3", "600")


@pytest.mark.parametrize("duration", ["inf", "-inf", "nan", "1e9", "1e5", "601", "1e-300", "0", "-1", "1e-4"])
def test_simulate_duration_is_bounded(duration):
    run = run_limited("simulate", "planar2r", "--duration", duration, "--json", timeout=HANG_GUARD)
    refused_once(run, "--duration", "between 0.001 and 600 s")


def test_simulate_bounds_hold_in_python():
    from dynsimp.control import make_controller, min_jerk, simulate
    from dynsimp.control.simulate import MAX_SAMPLES

    arm = models.planar2r()
    law = make_controller("pd", arm)
    ref = min_jerk([0.0, 0.0], [0.1, 0.1], 0.1)
    for bad in (float("inf"), 1e9, 1e-300):
        with pytest.raises(ValueError, match="between"):
            simulate(arm, law, ref, duration=bad)
    for samples in (0, 1, MAX_SAMPLES + 1, 2.5):
        with pytest.raises(ValueError, match="samples"):
            simulate(arm, law, ref, samples=samples)


def test_a_diverging_closed_loop_says_so(tmp_path):
    """A controller that pushes away from the reference (negative gains): the tracking diverges,
    and the message says so (it blamed a singular GIM at q = 1e114 before) and names the file."""
    from dynsimp.control import controllers, min_jerk, simulate
    from dynsimp.control.cli import compare_arms
    from dynsimp.control.simulate import TrackingDiverged

    arm = models.planar2r()
    law = controllers.make_controller("pd", arm)

    class Away:
        gains = law.gains

        def torque(self, q, qd, ref):
            return 1e3 * (np.asarray(q) + 1.0) + 1e2 * np.asarray(qd)  # positive feedback

    with pytest.raises(TrackingDiverged, match="diverged"):
        simulate(arm, Away(), min_jerk([0.0, 0.0], [0.1, 0.1], 1.0), duration=5.0)
    original = controllers.make_controller
    try:
        controllers.make_controller = lambda name, robot: Away()
        with pytest.raises(ModelError, match="tracking diverged") as info:
            compare_arms([("arm", arm)], "pd", min_jerk([0.0, 0.0], [0.1, 0.1], 1.0), 5.0, sources=["arm.yaml"])
    finally:
        controllers.make_controller = original
    assert info.value.file == "arm.yaml" and "singular" not in str(info.value)


@pytest.mark.parametrize("q", ["1e300,1e300", "1e4,0", "-2000,1"])
@pytest.mark.parametrize("model", ["fivebar", "FILE"])
def test_closed_loop_assembly_is_bounded(tmp_path, q, model):
    if model == "FILE":  # the built-in arm as a model file of the user's
        model = str(tmp_path / "fivebar.yaml")
        dynsimp.save(models.get("fivebar"), model)
    run = run_limited("gim", model, "--q", q, timeout=HANG_GUARD)
    refused_once(run, model, "at most 1000")


def test_errors_and_no_runtime_warnings_before_them(tmp_path):
    # an overflowing trajectory used to print NumPy RuntimeWarnings before the error
    run = run_limited("simulate", "planar2r", "--duration", "1e-300", timeout=HANG_GUARD)
    refused_once(run, "--duration")
    assert "RuntimeWarning" not in run.stderr


def test_c_output_of_mujoco_is_captured(capfd):
    import ctypes

    from dynsimp.io.mjcf import _c_output_captured

    with _c_output_captured():
        libc = ctypes.CDLL(None)
        os.write(2, b"WARNING: from C on fd 2\n")
        libc.printf(b"WARNING: from C on fd 1\n")
    out, err = capfd.readouterr()
    assert "WARNING" not in out and "WARNING" not in err
