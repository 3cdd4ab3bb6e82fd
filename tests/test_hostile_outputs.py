"""Hostile names and hostile output places (issue 19, "Security" and "No write loses data").

Each class of the issue with many cases: model text that tries to become Python or C (robot,
link and joint names, the model file's own name), C prefixes that C reserves, output paths that
are or pass a symbolic link, writes that fail half-way (a file-size limit, as on a full disk),
two runs racing for one file, a set of files of which one cannot be written. Each case holds
when dynsimp exits 0 or 2 (never 1) with one line naming the file, no code from the model runs
or compiles, nothing is written outside the folder asked for, and no file is truncated or
replaced after a failed write.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path
from xml.sax.saxutils import quoteattr

import pytest
import yaml
from typer.testing import CliRunner

import dynsimp
from dynsimp.cli import app
from dynsimp.codegen.codegen import check_prefix
from dynsimp.io.outputs import OutputExists, write_output, write_outputs
from dynsimp.model import ModelError

runner = CliRunner()
DYNSIMP = Path(sys.executable).with_name("dynsimp")
CC = shutil.which("gcc") or shutil.which("cc")
NM = shutil.which("nm")
needs_cc = pytest.mark.skipif(CC is None or NM is None, reason="no C compiler or nm")
MARKER = "ran-code"  # the file a name's code would create (relative: the test runs in tmp_path)


def invoke(*args: str):
    return runner.invoke(app, list(args))


def outcome(result) -> str:
    """Exit 0, or exit 2 with exactly one ``dynsimp: error:`` line; never a traceback (1)."""
    assert result.exit_code in (0, 2), (result.exit_code, result.output, result.exception)
    assert "Traceback" not in result.output
    if result.exit_code == 2:
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("dynsimp: error: "), result.stderr
        return lines[0]
    return ""


# --- names that try to be code ------------------------------------------------------------------

#: Names built to end a Python docstring or string, a C comment or line, or to be read as a
#: format or shell string; and plain unusual text (backslashes, Unicode, control characters).
HOSTILE = [
    f'x"""; open("{MARKER}", "w"); """',
    f"x'''; open('{MARKER}', 'w'); '''",
    f'x\nopen("{MARKER}", "w")\n#',
    f'x\r\nopen("{MARKER}", "w") #',
    f'x\u2028open("{MARKER}", "w")\u2029',
    'x */ int injected; /* ',
    '*/\n#include "injected.h"\nint injected = 1;\n/*',
    "x ??/\nint injected;",
    "trailing backslash \\",
    "\\\\ \\n \\x00 \\u2028",
    '"; import os; "',
    "f'{__import__(\"os\").system(\"touch " + MARKER + "\")}'",
    "%s %n {0} $(touch " + MARKER + ")",
    "bras ü — 机器人 🤖",
    "[/] [bold]markup[/bold] [link=file:///etc/passwd]x[/link]",
    "x\x00y",
    "x\tz\x0b\x0c",
]
IDS = [f"name{i}" for i in range(len(HOSTILE))]


def model_text(robot: str = "arm", link: str = "l1", joint: str = "j1") -> str:
    """A one-joint model file; the names as YAML scalars (``yaml.safe_dump`` quotes them)."""
    spec = {
        "name": robot,
        "convention": "standard",
        "joints": [{
            "name": joint, "type": "revolute", "dh": {"a": 0.5, "alpha": 0, "b": 0, "theta": 0},
            "link": {"name": link, "mass": 2.0, "com": [-0.25, 0.01, 0.02],
                     "inertia": {"ixx": 0.001, "iyy": 0.02, "izz": 0.02}},
        }, {
            "name": "j2", "type": "revolute", "dh": {"a": 0.4, "alpha": 1.5707963267948966, "b": 0, "theta": 0},
            "link": {"name": "l2", "mass": 1.0, "com": [-0.2, 0, 0.01],
                     "inertia": {"ixx": 0.001, "iyy": 0.01, "izz": 0.01}},
        }],
    }
    return yaml.safe_dump(spec, allow_unicode=False, default_style=None)


def urdf_text(robot: str = "arm", link: str = "arm_link", joint: str = "hinge") -> str:
    """A one-joint URDF; the names as XML attributes (escaped by ``quoteattr``)."""
    return f"""<?xml version="1.0" encoding="utf-8"?>
<robot name={quoteattr(robot)}>
  <link name="base"/>
  <link name={quoteattr(link)}>
    <inertial><origin xyz="0.1 0 -0.5"/><mass value="1.5"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name={quoteattr(joint)} type="revolute"><parent link="base"/><child link={quoteattr(link)}/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
</robot>
"""


def mjcf_text(robot: str = "arm", link: str = "upper", joint: str = "shoulder") -> str:
    """A two-joint MJCF arm; the model, body and joint names as XML attributes."""
    return f"""<mujoco model={quoteattr(robot)}>
  <worldbody>
    <body name={quoteattr(link)} pos="0 0 0">
      <joint name={quoteattr(joint)} type="hinge" axis="0 1 0"/>
      <inertial pos="0.2 0 0.01" mass="1.5" diaginertia="0.01 0.02 0.02"/>
      <body name="fore" pos="0.4 0 0">
        <joint name="elbow" type="hinge" axis="0 1 0"/>
        <inertial pos="0.15 0 0" mass="0.8" diaginertia="0.005 0.01 0.01"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def model_file(tmp_path: Path, where: str, name: str) -> Path:
    if where == "file name":  # the model file's own name, with a normal content
        safe = name.replace("/", "_").replace("\x00", "_")
        path = tmp_path / f"{safe}.yaml"
        path.write_text(model_text())
        return path
    kind, field = where.split()
    if kind == "mjcf":
        path = tmp_path / "arm.xml"
        path.write_text(mjcf_text(**{field: name}), encoding="utf-8")
    elif kind == "urdf":
        path = tmp_path / "arm.urdf"
        path.write_text(urdf_text(**{field: name}), encoding="utf-8")
    else:
        path = tmp_path / "arm.yaml"
        path.write_text(model_text(**{field: name}), encoding="utf-8")
    return path


PLACES = ["urdf robot", "urdf link", "urdf joint", "yaml robot", "yaml link", "yaml joint", "mjcf robot", "mjcf link",
          "mjcf joint", "file name"]


def compile_c(folder: Path, prefix: str) -> None:
    """Every generated ``.c`` compiles warning-free in strict C99 and C11, and defines no symbol
    beyond the generated functions (a name that became C would add one)."""
    ours = re.compile(rf"{prefix}_(?:(?:gim|gravity|inverse_dynamics|forward_dynamics|coriolis)(?:_batch|_lanes)?"
                      r"|cos_sin|in_range)")
    sources = sorted(folder.glob("*.c"))
    assert sources
    for std in ("c99", "c11"):
        subprocess.run([CC, f"-std={std}", "-O0", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c",
                        *map(str, sources)], cwd=folder, check=True, capture_output=True)
    for obj in folder.glob("*.o"):
        symbols = subprocess.run([NM, "--defined-only", str(obj)], capture_output=True, text=True, check=True).stdout
        names = [line.split()[-1] for line in symbols.splitlines() if line.strip()]
        assert names and all(ours.fullmatch(n) for n in names), names


def import_file(path: Path):
    spec = importlib.util.spec_from_file_location(f"generated_{abs(hash(path))}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@needs_cc
@pytest.mark.parametrize("where", PLACES)
@pytest.mark.parametrize("name", HOSTILE, ids=IDS)
def test_names_never_become_code(tmp_path, monkeypatch, where, name):
    monkeypatch.chdir(tmp_path)
    path = model_file(tmp_path, where, name)
    result = invoke("codegen", str(path), "--what", "gim,id", "--out", "gen")  # the table runs the Python too
    line = outcome(result)
    assert not (tmp_path / MARKER).exists()
    if line:  # refused by the reader: fine, the case holds by refusal (and names the file)
        assert str(path) in line or path.name in line, line
        return
    robot = dynsimp.load(path)
    compile_c(tmp_path / "gen", dynsimp.codegen(robot, "gim", "c").prefix)
    code = dynsimp.codegen(robot, "gim,gravity,id", "python", prefix="arm")
    module_path = write_output(tmp_path / "py" / "arm.py", code.files["arm.py"])
    text = module_path.read_text(encoding="utf-8")
    assert text.isascii()  # the name is in ROBOT as an ASCII literal, nowhere else
    module = import_file(module_path)
    assert robot.name == module.ROBOT
    assert not (tmp_path / MARKER).exists()
    q = [0.3, -0.4][: robot.dof]
    assert abs(module.gim(q) - dynsimp.gim(robot, q)).max() < 1e-12


@pytest.mark.parametrize("controller", ["pd-gravity", "computed-torque"])
@pytest.mark.parametrize("name", HOSTILE[:5], ids=IDS[:5])
def test_simulate_never_runs_a_name(tmp_path, monkeypatch, controller, name):
    monkeypatch.chdir(tmp_path)
    path = model_file(tmp_path, "urdf robot", name)
    result = invoke("simulate", str(path), "--controller", controller, "--duration", "0.05", "--json")
    outcome(result)
    assert not (tmp_path / MARKER).exists()


MARKUP = "[/] [bold]x[/bold] [link=file:///etc/passwd]y[/link] [red"


@pytest.mark.parametrize("command", [["info"], ["analyze"], ["gim", "--q", "0.1,0.2"],
                                     ["simplify", "--goal", "invariant", "--no-certify"]])
def test_names_print_as_text_not_markup(tmp_path, command):
    """Rich reads ``[...]`` as markup: a name printed in a table or summary must not be."""
    path = tmp_path / "arm.yaml"
    path.write_text(model_text(robot=MARKUP, link=MARKUP, joint=MARKUP + " j"), encoding="utf-8")
    result = invoke(command[0], str(path), *command[1:])
    assert outcome(result) == "", result.output
    assert "[/]" in result.stdout


@pytest.mark.parametrize("command", [["info"], ["analyze"]])
def test_closed_loop_names_print_as_text_not_markup(tmp_path, command):
    from dynsimp.io.modelfile import to_loop_model_text

    data = yaml.safe_load(to_loop_model_text(dynsimp.models.fivebar()))
    data["name"] = MARKUP
    data["loops"][0]["name"] = MARKUP + " loop"
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    result = invoke(command[0], str(path), *command[1:])
    assert outcome(result) == "", result.output
    assert "[/]" in result.stdout


def test_c_comment_keeps_a_plain_name():
    code = dynsimp.codegen(dynsimp.models.planar2r(), "gim", "c")
    assert "of the arm 'planar2r' (2 joints)" in code.files["planar2r.h"]


# --- C prefixes -----------------------------------------------------------------------------------


@pytest.mark.parametrize("prefix", ["_MATH", "_M", "__x", "_x", "__", "_", "int", "_Bool", "restrict", "typeof",
                                    "inline", "_Static_assert", "bool", "2arm", "a-b", "a b", "ä", "", "x\n"])
def test_prefix_refused_by_c_rules(prefix):
    with pytest.raises(ValueError, match="--prefix"):
        check_prefix(prefix)
    result = invoke("codegen", "planar2r", "--what", "gim", "--prefix", prefix, "--count-only")
    assert outcome(result).startswith("dynsimp: error: --prefix: ")


@needs_cc
@pytest.mark.parametrize("prefix", ["class", "math", "M", "x_", "new", "template", "arm2"])
def test_prefix_accepted_compiles(tmp_path, prefix):
    dynsimp.codegen(dynsimp.models.planar2r(), "gim,fd", "c", prefix=prefix).write(tmp_path)
    compile_c(tmp_path, prefix)


@needs_cc
@pytest.mark.parametrize("name", ["int", "_Bool", "__MATH_H", "_math", "7dof", "--", "while"])
def test_default_prefix_from_a_name_is_valid_c(tmp_path, name):
    robot = dynsimp.models.planar2r().replace(name=name)
    code = dynsimp.codegen(robot, "gim", "c")
    check_prefix(code.prefix)
    code.write(tmp_path)
    compile_c(tmp_path, code.prefix)


# --- symbolic links in the output place -----------------------------------------------------------


def dangling(folder: Path, name: str, victim: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    link = folder / name
    link.symlink_to(victim)
    return link


@pytest.mark.parametrize("force", [False, True])
@pytest.mark.parametrize("which", ["planar2r.h", "planar2r_gim.c", "planar2r_coriolis.c"])
def test_codegen_refuses_a_link_in_the_out_folder(tmp_path, force, which):
    victim = tmp_path / "victim"
    dangling(tmp_path / "d", which, victim)
    result = invoke("codegen", "planar2r", "--out", str(tmp_path / "d"), *(["--force"] if force else []))
    line = outcome(result)
    assert result.exit_code == 2 and which in line and "symbolic link" in line
    assert not victim.exists()
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == [which]  # nothing else written either


@pytest.mark.parametrize("force", [False, True])
@pytest.mark.parametrize("which", ["torque.png", "tracking_error.svg"])
def test_simulate_refuses_a_link_in_the_out_folder(tmp_path, force, which):
    victim = tmp_path / "victim"
    dangling(tmp_path / "d", which, victim)
    result = invoke("simulate", "planar2r", "--duration", "0.05", "--out", str(tmp_path / "d"),
                    *(["--force"] if force else []))
    line = outcome(result)
    assert result.exit_code == 2 and which in line
    assert not victim.exists()
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == [which]


@pytest.mark.parametrize("force", [False, True])
def test_simplify_refuses_a_link_for_its_figure(tmp_path, force):
    victim = tmp_path / "victim.png"
    dangling(tmp_path / "d", "keep-torques.png", victim)
    result = invoke("simplify", "planar2r", "--goal", "invariant", "--out", str(tmp_path / "d" / "keep.yaml"),
                    *(["--force"] if force else []))
    line = outcome(result)
    assert result.exit_code == 2 and "keep-torques.png" in line
    assert not victim.exists() and not (tmp_path / "d" / "keep.yaml").exists()


@pytest.mark.parametrize("which", ["design.yaml", "design-torques.png"])
def test_closed_loop_simplify_refuses_links_before_the_work(tmp_path, which):
    victim = tmp_path / "victim"
    dangling(tmp_path / "d", which, victim)
    result = invoke("simplify", "fivebar", "--goal", "decoupled", "--out", str(tmp_path / "d" / "design.yaml"),
                    "--force")
    line = outcome(result)
    assert result.exit_code == 2 and which in line
    assert not victim.exists() and sorted(p.name for p in (tmp_path / "d").iterdir()) == [which]


@pytest.mark.parametrize("force", [False, True])
@pytest.mark.parametrize("command", [["simplify", "planar2r", "--goal", "invariant"], ["report", "planar2r"]])
def test_main_out_that_is_a_link_is_refused(tmp_path, force, command):
    victim = tmp_path / "victim"
    victim.write_text("the user's file")
    suffix = ".yaml" if command[0] == "simplify" else ".html"
    link = dangling(tmp_path / "d", f"out{suffix}", victim)
    result = invoke(*command, "--out", str(link), *(["--force"] if force else []))
    line = outcome(result)
    assert result.exit_code == 2 and str(link) in line
    assert victim.read_text() == "the user's file"


def test_a_linked_folder_the_user_named_is_written_into(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "named").symlink_to(real, target_is_directory=True)
    result = invoke("codegen", "planar2r", "--what", "gim", "--out", str(tmp_path / "named"), "--json")
    assert outcome(result) == ""
    assert sorted(p.name for p in real.iterdir()) == ["planar2r.h", "planar2r_gim.c"]
    assert all(p.is_file() and not p.is_symlink() for p in real.iterdir())


def test_a_link_made_while_writing_is_not_followed(tmp_path):
    """A symbolic link that appears at the target between the check and the rename (a race)."""
    victim = tmp_path / "victim"
    target = tmp_path / "d" / "arm.h"

    def sneak(temporary: Path) -> None:
        temporary.write_text("generated\n")
        target.symlink_to(victim)

    for force in (False, True):
        with pytest.raises(ModelError, match=r"arm\.h"):
            write_outputs({target: sneak}, force=force)
        assert not victim.exists() and target.is_symlink()
        assert [p.name for p in target.parent.iterdir()] == ["arm.h"]  # no temporary file left
        target.unlink()


# --- failed writes: the old file stays whole ------------------------------------------------------


#: The batch kernels' driver fixed (one thread): left to choose by the load, a run could take the
#: other driver than the warm-up run and compile it anew, and Numba's cache of it is a write too.
ONE_THREAD = {**os.environ, "DYNSIMP_THREADS": "1"}


def limited_run(args: list[str], cwd: Path, limit: int) -> subprocess.CompletedProcess:
    """``dynsimp ARGS`` with files limited to ``limit`` bytes (``ulimit -f``: a full disk)."""
    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return subprocess.run([str(DYNSIMP), *args], cwd=cwd, capture_output=True, text=True, preexec_fn=cap,
                          timeout=600, env=ONE_THREAD)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.parametrize("command, files", [
    (["codegen", "saha3", "--out", "out", "--force"],
     ["saha3.h", "saha3_gim.c", "saha3_gravity.c", "saha3_inverse_dynamics.c", "saha3_forward_dynamics.c",
      "saha3_coriolis.c"]),
    (["simplify", "planar2r", "--goal", "invariant", "--keep", "0", "--out", "out/keep.yaml", "--force"],
     ["keep.yaml", "keep-torques.png"]),
    (["simulate", "planar2r", "--duration", "0.05", "--out", "out", "--force"],
     ["torque.png", "torque.svg", "tracking_error.png", "tracking_error.svg"]),
    (["report", "planar2r", "--out", "out/r.html", "--force"], ["r.html"]),
    (["simplify", "arm.xml", "--goal", "invariant", "--keep", "0", "--out", "out/keep.xml", "--force"],
     ["keep.xml", "keep-torques.png"]),  # an MJCF design written back into its document
])
def test_a_full_disk_leaves_the_old_files(tmp_path, command, files):
    # the same command once without the limit, elsewhere: what the libraries keep between runs
    # (Numba's compiled kernels, Matplotlib's font list) is then on disk, so that under the limit
    # only the command's own outputs are written (a kernel compiled in the limited run failed to
    # save its cache: "File too large", no file named)
    warm = tmp_path / "warm"
    (warm / "out").mkdir(parents=True)
    (warm / "arm.xml").write_text(mjcf_text())
    subprocess.run([str(DYNSIMP), *command], cwd=warm, capture_output=True, timeout=600, check=True, env=ONE_THREAD)
    (tmp_path / "arm.xml").write_text(mjcf_text())
    out = tmp_path / "out"
    out.mkdir()
    for k, name in enumerate(files):  # the user's files: short, so they fit under the limit
        (out / name).write_bytes(f"the user's {name}, version {k}\n".encode())
    before = snapshot(out)
    run = limited_run(command, tmp_path, limit=600)
    assert run.returncode == 2, (run.returncode, run.stderr)
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dynsimp: error: "), run.stderr
    assert "File too large" in lines[0] and any(name in lines[0] for name in files), lines[0]
    assert snapshot(out) == before  # byte for byte, and no temporary file left behind


def test_a_set_is_written_whole_or_not_at_all(tmp_path, monkeypatch):
    """A rename that fails half-way through a set puts back the files already renamed."""
    folder = tmp_path / "gen"
    folder.mkdir()
    (folder / "a.h").write_text("old a.h\n")
    (folder / "a_id.c").write_text("old a_id.c\n")
    files = {folder / "a.h": "new a.h\n", folder / "a_gim.c": "new a_gim.c\n", folder / "a_id.c": "new a_id.c\n"}
    real_replace, calls = os.replace, []

    def failing_replace(src, dst, **kwargs):
        calls.append(dst)
        if dst == "a_id.c":
            raise OSError(28, "No space left on device")
        return real_replace(src, dst, **kwargs)

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(ModelError, match=r"a_id\.c: cannot be written: No space left on device"):
        write_outputs(files, force=True)
    monkeypatch.undo()
    assert calls[:2] == ["a.h", "a_id.c"]  # a.h was replaced, then put back; a_gim.c was made, then removed
    assert snapshot(folder) == {"a.h": b"old a.h\n", "a_id.c": b"old a_id.c\n"}


def test_a_failing_file_of_a_set_leaves_the_others_unwritten(tmp_path):
    folder = tmp_path / "gen"
    folder.mkdir()
    (folder / "a.h").write_text("old a.h\n")

    def fails(temporary: Path) -> None:
        raise OSError(27, "File too large", str(temporary))

    with pytest.raises(ModelError, match=r"b\.c: cannot be written: File too large"):
        write_outputs({folder / "a.h": "new", folder / "a.c": "new", folder / "b.c": fails}, force=True)
    assert snapshot(folder) == {"a.h": b"old a.h\n"}


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes in a read-only folder")
def test_no_permission_is_one_line(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        line = outcome(invoke("codegen", "planar2r", "--what", "gim", "--out", str(folder)))
        assert "planar2r" in line and "ro" in line
    finally:
        folder.chmod(0o700)


@pytest.mark.parametrize("error", [(13, "Permission denied"), (28, "No space left on device"),
                                   (27, "File too large"), (122, "Disk quota exceeded")])
def test_a_failed_write_is_one_line_naming_the_file(tmp_path, monkeypatch, error):
    """``os.write`` failing as the system would (run as root, a read-only folder is no test)."""
    out = tmp_path / "gen"
    out.mkdir()
    (out / "planar2r.h").write_text("the user's header\n")

    def refuse(fd, data):
        raise OSError(*error)

    monkeypatch.setattr(os, "write", refuse)
    line = outcome(invoke("codegen", "planar2r", "--what", "gim", "--out", str(out), "--force"))
    monkeypatch.undo()
    assert line == f"dynsimp: error: {out / 'planar2r.h'}: cannot be written: {error[1]}"
    assert snapshot(out) == {"planar2r.h": b"the user's header\n"}


def test_force_keeps_the_permissions_of_the_replaced_file(tmp_path):
    target = tmp_path / "arm.urdf"
    target.write_text("old")
    target.chmod(0o640)
    write_output(target, "new", force=True)
    assert target.read_text() == "new" and (target.stat().st_mode & 0o777) == 0o640


# --- races: two runs, one file --------------------------------------------------------------------

_RACER = """
import sys, time
from pathlib import Path
from dynsimp.io.outputs import write_output
from dynsimp.model import ModelError
go, target, tag = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
go.with_name("ready-" + tag).touch()
while not go.exists():
    time.sleep(0.001)
try:
    write_output(target, (tag * 200_000).encode(), force=False)
except ModelError as exc:
    print(exc, file=sys.stderr)
    sys.exit(2)
"""


def test_two_writers_race_exactly_one_wins(tmp_path):
    target, go = tmp_path / "out" / "design.urdf", tmp_path / "go"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    racers = [subprocess.Popen([sys.executable, "-c", _RACER, str(go), str(target), tag], env=env,
                               stderr=subprocess.PIPE, text=True) for tag in "AB"]
    deadline = time.monotonic() + 300
    while not all((tmp_path / f"ready-{tag}").exists() for tag in "AB") and time.monotonic() < deadline:
        time.sleep(0.01)  # both loaded and waiting at the line
    go.touch()
    codes = [(r.wait(timeout=120), r.stderr.read()) for r in racers]
    assert sorted(c for c, _ in codes) == [0, 2], codes
    loser = next(err for c, err in codes if c == 2)
    assert "design.urdf exists" in loser
    data = target.read_bytes()
    assert data in (b"A" * 200_000, b"B" * 200_000)  # one writer's file, whole
    assert sorted(p.name for p in target.parent.iterdir()) == ["design.urdf"]  # no temporary file left


def test_a_file_made_during_the_write_is_not_replaced(tmp_path):
    """The name is taken by another program after the check, before the rename."""
    target = tmp_path / "keep.urdf"

    def other_program_wins(temporary: Path) -> None:
        temporary.write_text("ours")
        target.write_text("theirs, whole")

    with pytest.raises(OutputExists, match=r"keep\.urdf exists"):
        write_outputs({target: other_program_wins}, force=False)
    assert target.read_text() == "theirs, whole"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.urdf"]


def test_codegen_runs_race(tmp_path):
    """Two ``dynsimp codegen`` runs into one folder: one writes the set, the other refuses."""
    runs = [subprocess.Popen([str(DYNSIMP), "codegen", "planar2r", "--what", "gim,id", "--out", "gen", "--json"],
                             cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for _ in range(2)]
    done = [(r.wait(timeout=600), r.stdout.read(), r.stderr.read()) for r in runs]
    assert sorted(c for c, _, _ in done) == [0, 2], done
    winner = next(out for c, out, _ in done if c == 0)
    expected = dynsimp.codegen(dynsimp.models.planar2r(), "gim,id", "c").files
    assert {Path(f).name for f in json.loads(winner)["files"]} == set(expected)
    assert snapshot(tmp_path / "gen") == {k: v.encode() for k, v in sorted(expected.items())}
    for code, _, err in done:
        if code == 2:
            assert len(err.strip().splitlines()) == 1 and "exists" in err


# --- every writer goes through the atomic writer --------------------------------------------------

_WRITES = re.compile(r"\.write_text\(|\.write_bytes\(|\bopen\([^)]*[\"'][wax]b?\+?[\"']|np\.save|\.to_csv\(|"
                     r"savetxt\(|\.savefig\((?!buffer)")
#: ``io/mjcf.py`` writes its MJCF design with ``write_text``, but only ever to the temporary
#: file that :func:`dynsimp.io.design_content` hands it (kept while that module is reworked).
_ALLOWED = {"io/outputs.py", "io/mjcf.py"}


def test_every_writer_uses_the_atomic_writer():
    root = Path(dynsimp.__file__).parent
    offenders = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if rel in _ALLOWED:
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("#")[0]
            if _WRITES.search(code) and ">>>" not in line and "..." not in line.lstrip()[:4]:
                offenders.append(f"{rel}:{number}: {line.strip()}")
    assert not offenders, offenders
