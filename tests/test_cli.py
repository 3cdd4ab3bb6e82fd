"""The ``dynsimp`` command line (dynsimp.cli), through Typer's runner and as a real process.

Expected numbers come from Pinocchio (tests/pin_reference.py) or from the input files; exit
codes and messages from the CLI conventions of the issues: 0 when the work ran, 2 with a
one-line message naming the file (link, field) on bad input, and no overwrite without --force.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import dynsimp
from dynsimp import models
from dynsimp.cli import app
from dynsimp.io.modelfile import parse_model
from pin_reference import PinReference
from robot_data import erd_path

runner = CliRunner()
DYNSIMP = Path(sys.executable).with_name("dynsimp")


def invoke(*args: str):
    return runner.invoke(app, list(args))


def error_text(result) -> str:
    """What the user saw on stderr (Click >= 8.2 keeps it apart; older runners mix it in)."""
    try:
        return result.stderr
    except ValueError:
        return result.output


def assert_bad_input(result, *needles: str) -> str:
    assert result.exit_code == 2, (result.exit_code, result.output)
    text = error_text(result).strip()
    assert text, "a bad input needs a message"
    assert len(text.splitlines()) == 1, text
    assert "Traceback" not in result.output
    for needle in needles:
        assert needle in text, (needle, text)
    return text


# ---------------------------------------------------------------------------------------------
# help and info


def test_help_lists_commands():
    result = invoke("--help")
    assert result.exit_code == 0
    for command in ("info", "gim", "analyze", "simplify"):
        assert command in result.output


@pytest.mark.parametrize("command", ["info", "gim", "analyze", "simplify"])
def test_command_help(command):
    result = invoke(command, "--help")
    assert result.exit_code == 0 and "model" in result.output.lower()


def test_info_builtin():
    result = invoke("info", "saha3")
    assert result.exit_code == 0, result.output
    for name in ("saha3", "joint1", "joint2", "joint3", "link1", "link3", "standard"):
        assert name in result.output


def test_info_panda_tip():
    path = erd_path("panda_description/urdf/panda.urdf")
    result = invoke("info", str(path), "--tip", "panda_hand")
    assert result.exit_code == 0, result.output
    assert "7 joints" in result.output
    for k in range(1, 8):
        assert f"panda_joint{k}" in result.output
    assert "finger" not in result.output.split("inertial")[0]  # finger joints are not in the chain


def test_info_panda_tree_without_tip():
    path = erd_path("panda_description/urdf/panda.urdf")
    text = assert_bad_input(invoke("info", str(path)), "panda.urdf", "tip")
    assert "panda_leftfinger" in text or "panda_hand" in text


@pytest.mark.parametrize("name", ["saha3", "planar2r", "puma560"])
def test_info_json_round_trips(name):
    result = invoke("info", name, "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["name"] == name
    assert parse_model(yaml.safe_dump(data)) == models.get(name)


def test_info_json_panda_round_trips():
    path = erd_path("panda_description/urdf/panda.urdf")
    result = invoke("info", str(path), "--tip", "panda_hand", "--json")
    data = json.loads(result.output)
    assert len(data["joints"]) == 7
    assert parse_model(yaml.safe_dump(data)) == dynsimp.load(path, tip="panda_hand")


# ---------------------------------------------------------------------------------------------
# gim


def test_gim_json_matches_pinocchio():
    result = invoke("gim", "saha3", "--q", "0.1,0.2,0.3", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["dof"] == 3 and data["q"] == [0.1, 0.2, 0.3]
    expected = PinReference(models.saha3()).gim([0.1, 0.2, 0.3])
    assert np.allclose(data["gim"], expected, rtol=1e-12, atol=1e-14)


def test_gim_panda_json_matches_pinocchio():
    path = erd_path("panda_description/urdf/panda.urdf")
    q = [0.1, -0.4, 0.3, -1.9, 0.2, 1.4, -0.6]
    result = invoke("gim", str(path), "--tip", "panda_hand", "--q", ",".join(map(str, q)), "--json")
    assert result.exit_code == 0, result.output
    expected = PinReference(dynsimp.load(path, tip="panda_hand")).gim(q)
    assert np.allclose(json.loads(result.output)["gim"], expected, rtol=1e-10, atol=1e-12)


def test_gim_table():
    result = invoke("gim", "saha3", "--q", "0.1,0.2,0.3")
    assert result.exit_code == 0
    expected = PinReference(models.saha3()).gim([0.1, 0.2, 0.3])
    assert f"{expected[0, 0]:.4f}"[:5] in result.output


@pytest.mark.parametrize("q", ["0.1,0.2", "0.1,0.2,0.3,0.4", "a,b,c"])
def test_gim_wrong_q(q):
    assert_bad_input(invoke("gim", "saha3", "--q", q), "--q")


def test_missing_file(tmp_path):
    missing = tmp_path / "nothere.urdf"
    for command in (["info"], ["gim"], ["simplify", "--goal", "invariant"]):
        assert_bad_input(invoke(command[0], str(missing), *command[1:]), "nothere.urdf")


# ---------------------------------------------------------------------------------------------
# malformed input names the file, the link and the field

URDF_BAD_MASS = """<?xml version="1.0"?>
<robot name="bad">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0 0 0"/><mass value="-1.0"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
</robot>
"""

YAML_BAD_INERTIA = """
name: bad
convention: standard
joints:
  - name: j1
    type: revolute
    dh: {a: 0.5, alpha: 0, b: 0, theta: 0}
    link: {name: forearm, mass: 1.0, com: [0, 0, 0], inertia: {ixx: 1, iyy: 1, izz: 3, ixy: 0, ixz: 0, iyz: 0}}
"""


def test_malformed_urdf(tmp_path):
    path = tmp_path / "badmass.urdf"
    path.write_text(URDF_BAD_MASS)
    assert_bad_input(invoke("info", str(path)), "badmass.urdf", "arm", "mass")
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    assert_bad_input(invoke("gim", str(broken)), "broken.urdf")


def test_malformed_yaml(tmp_path):
    path = tmp_path / "badinertia.yaml"
    path.write_text(YAML_BAD_INERTIA)
    assert_bad_input(invoke("info", str(path)), "badinertia.yaml", "forearm", "inertia")
    syntax = tmp_path / "syntax.yaml"
    syntax.write_text("name: [unclosed\n")
    assert_bad_input(invoke("info", str(syntax)), "syntax.yaml")
    nodh = tmp_path / "noconv.yaml"
    nodh.write_text("name: x\njoints: []\n")
    assert_bad_input(invoke("info", str(nodh)), "noconv.yaml", "convention")


# ---------------------------------------------------------------------------------------------
# simplify


def test_simplify_writes_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "x.urdf"
    result = invoke("simplify", "saha3", "--goal", "invariant", "--json", "--out", str(out), "--no-envelope")
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["feasible"] is True and data["goal"] == ["invariant"]
    assert data["output"] == str(out)
    assert out.is_file()
    written = dynsimp.load(out)
    assert written.joint_names == models.saha3().joint_names
    # the file's GIM is constant, measured by Pinocchio on the design read back from the file
    ref = PinReference(written)
    Ms = np.array([ref.gim(q) for q in np.random.default_rng(0).uniform(-3, 3, (50, 3))])
    assert np.ptp(Ms, axis=0).max() < 1e-8 * np.abs(Ms).max()

    before_bytes, before_mtime = out.read_bytes(), out.stat().st_mtime_ns
    again = invoke("simplify", "saha3", "--goal", "invariant,balanced", "--json", "--out", str(out))
    assert_bad_input(again, "x.urdf", "--force")
    assert out.read_bytes() == before_bytes and out.stat().st_mtime_ns == before_mtime

    forced = invoke(
        "simplify", "saha3", "--goal", "invariant,balanced", "--json", "--out", str(out), "--force", "--no-envelope"
    )
    assert forced.exit_code == 0, forced.output
    assert json.loads(forced.output)["goal"] == ["invariant", "balanced"]
    assert out.read_bytes() != before_bytes


def test_simplify_yaml_out(tmp_path):
    out = tmp_path / "sub" / "arm.yaml"
    result = invoke("simplify", "planar2r", "--goal", "balanced", "--out", str(out), "--no-envelope")
    assert result.exit_code == 0, result.output
    arm = dynsimp.load(out)
    g = [PinReference(arm).gravity(q) for q in np.random.default_rng(1).uniform(-3, 3, (20, 2))]
    assert np.abs(g).max() < 1e-8 * 9.81 * 3.0


@pytest.mark.parametrize(
    "args",
    [
        ["--goal", "nonsense"],
        ["--goal", "invariant", "--freedom", "magic"],
        ["--goal", "invariant", "--lock", "link9"],
    ],
)
def test_simplify_bad_options(args, tmp_path):
    out = tmp_path / "never.urdf"
    assert_bad_input(invoke("simplify", "saha3", *args, "--out", str(out)))
    assert not out.exists()


def test_simplify_infeasible(tmp_path):
    out = tmp_path / "none.urdf"
    result = invoke("simplify", "planar2r", "--goal", "decoupled", "--json", "--out", str(out))
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["feasible"] is False and "parallel" in data["reason"]
    assert data["output"] is None and not out.exists()


def test_simplify_best_effort_writes(tmp_path):
    out = tmp_path / "best.urdf"
    result = invoke("simplify", "planar2r", "--goal", "decoupled", "--best-effort", "--json", "--out", str(out))
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["feasible"] is False and data["output"] == str(out) and out.exists()
    assert data["verification"]["max_offdiagonal"] <= data["verification_before"]["max_offdiagonal"]


def test_simplify_lock_and_summary():
    result = invoke("simplify", "saha3", "--goal", "invariant", "--lock", "1", "--lock", "link2,")
    assert result.exit_code == 0, result.output
    assert "saha3" in result.output and "invariant" in result.output


# ---------------------------------------------------------------------------------------------
# analyze


def test_analyze_json():
    try:
        import dynsimp.analysis  # noqa: F401
    except ImportError as exc:  # pragma: no cover - the analysis package is another issue
        pytest.skip(f"dynsimp.analysis does not import: {exc}")
    result = invoke("analyze", "saha3", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert isinstance(data, dict) and data


# ---------------------------------------------------------------------------------------------
# the installed console script, as a real process


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    exe = [str(DYNSIMP)] if DYNSIMP.exists() else [sys.executable, "-m", "dynsimp.cli"]
    env = {**os.environ, "COLUMNS": "120"}
    return subprocess.run([*exe, *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=120)


def test_console_script_gim(tmp_path):
    proc = _run("gim", "saha3", "--q", "0.1,0.2,0.3", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    expected = PinReference(models.saha3()).gim([0.1, 0.2, 0.3])
    assert np.allclose(json.loads(proc.stdout)["gim"], expected, rtol=1e-12, atol=1e-14)


def test_console_script_bad_input(tmp_path):
    proc = _run("gim", "saha3", "--q", "0.1", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert len(proc.stderr.strip().splitlines()) == 1 and "--q" in proc.stderr
    proc = _run("simplify", "saha3", "--goal", "nonsense", cwd=tmp_path)
    assert proc.returncode == 2 and "nonsense" in proc.stderr and "Traceback" not in proc.stderr
