"""Generated code (issue 9, part A): build the C with the system compiler, load it with ctypes,
run the generated Python, and compare both with dynsimp's engine; count the operations of the C
text with a tokenizer written here, independent of the generator's own count."""

from __future__ import annotations

import ctypes
import dataclasses
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import dynsimp
from dynsimp.cli import app
from no_envelopes import simplify
from random_robots import random_robot, random_state
from robot_data import erd_path

WHAT = "gim,gravity,id,fd,coriolis"
TOLERANCE = 1e-12
CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")


def _robot(name: str):
    if name == "ur5":
        return dynsimp.load(str(erd_path("ur_description/urdf/ur5_robot.urdf")), tip="tool0")
    if name == "panda":
        return dynsimp.load(str(erd_path("panda_description/urdf/panda.urdf")), tip="panda_hand")
    if name == "planar2r-simplified":  # invariant and balanced: I constant, g = 0
        result = simplify(dynsimp.models.planar2r(), "invariant,balanced", freedom="counterweights")
        assert result.feasible
        return result.modified
    return getattr(dynsimp.models, name)()


ARMS = [*dynsimp.models.names(), "ur5", "panda", "planar2r-simplified"]


class Built:
    """The generated C of one arm compiled into a shared library, and its generated Python."""

    def __init__(self, robot, directory: Path) -> None:
        self.robot = robot
        self.code = dynsimp.codegen(robot, WHAT, "c", prefix="arm")
        self.python = dynsimp.codegen(robot, WHAT, "python", prefix="arm")
        self.code.write(directory)
        sources = [str(directory / f) for f in self.code.files if f.endswith(".c")]
        library = directory / "libarm.so"
        subprocess.run([CC, "-std=c99", "-O0", "-Wall", "-Wextra", "-Werror", "-pedantic", "-shared", "-fPIC",
                        "-o", str(library), *sources, "-lm"], check=True, capture_output=True, text=True)
        self.lib = ctypes.CDLL(str(library))
        self.namespace: dict = {}
        exec(self.python.files["arm.py"], self.namespace)

    def call(self, function: str, *arrays: np.ndarray, out_shape: tuple[int, ...]) -> np.ndarray:
        """The batch entry point on stacked states."""
        N = arrays[0].shape[0]
        out = np.zeros((N, *out_shape))
        pointers = [np.ascontiguousarray(a, dtype=np.float64).ctypes.data_as(ctypes.c_void_p) for a in arrays]
        fn = getattr(self.lib, f"arm_{function}_batch")
        fn.restype = None
        fn(ctypes.c_long(N), *pointers, out.ctypes.data_as(ctypes.c_void_p))
        return out

    def single(self, function: str, *arrays: np.ndarray, out_shape: tuple[int, ...]) -> np.ndarray:
        out = np.zeros(out_shape)
        fn = getattr(self.lib, f"arm_{function}")
        fn.restype = None
        fn(*[np.ascontiguousarray(a).ctypes.data_as(ctypes.c_void_p) for a in arrays],
           out.ctypes.data_as(ctypes.c_void_p))
        return out


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    cache: dict[str, Built] = {}

    def get(name: str) -> Built:
        if name not in cache:
            cache[name] = Built(_robot(name), tmp_path_factory.mktemp(name))
        return cache[name]

    return get


def _states(n: int, count: int = 43, seed: int = 3):
    """Random states: 2 blocks of the C batch's 16 lanes and 11 states left over; one angle of
    the first block is beyond the lanes' polynomial range (that block uses the C library)."""
    rng = np.random.default_rng(seed)
    q, qd, x = rng.uniform(-np.pi, np.pi, (3, count, n))
    if count > 10:
        q[9, 0] = 3.0e5 + 0.25
    return q, qd, x


def _close(ours: np.ndarray, reference: np.ndarray, scale: float, tolerance: float = TOLERANCE) -> None:
    error = np.abs(ours - reference).max() / scale
    assert error <= tolerance, f"relative deviation {error:.3g} > {tolerance:g}"


def _reference(model, q, qd, x):
    tau = dynsimp.inverse_dynamics(model, q, qd, x)
    torque = np.abs(tau).max()
    return {
        "gim": (dynsimp.gim(model, q), None),
        "gravity": (dynsimp.gravity_torques(model, q), torque),
        "inverse_dynamics": (tau, torque),
        "forward_dynamics": (dynsimp.forward_dynamics(model, q, qd, x), None),
        "coriolis": (dynsimp.coriolis_matrix(model, q, qd), torque / np.pi),
    }


def _tolerance(b: Built) -> float:
    """1e-12, plus the terms the analysis dropped as negligible when its formulas were used (a
    design from ``simplify`` keeps residual couplings of about 1e-10 of an element's scale)."""
    analytic = any("analytic" in f.form or "mixed" in f.form for f in b.code.functions)
    if not analytic:
        return TOLERANCE
    analysis = dynsimp.analyze(b.robot)
    residual = max(e.residual / e.scale if e.scale else 0.0 for e in [*analysis.elements, *analysis.gravity])
    return TOLERANCE + 100 * residual


@needs_cc
@pytest.mark.parametrize("name", ARMS)
def test_generated_c_and_python_match_the_engine(built, name):
    b = built(name)
    n = b.robot.dof
    q, qd, x = _states(n)
    model = b.code.model  # the robot with snapped angles exact: what the code computes
    reference = _reference(model, q, qd, x)
    tolerance = _tolerance(b)
    inputs = {"gim": (q,), "gravity": (q,), "inverse_dynamics": (q, qd, x), "forward_dynamics": (q, qd, x),
              "coriolis": (q, qd)}
    for function, (expected, scale) in reference.items():
        scale = np.abs(expected).max() if scale is None else scale
        shape = expected.shape[1:]
        _close(b.call(function, *inputs[function], out_shape=shape), expected, scale, tolerance)
        _close(b.namespace[function](*inputs[function]), expected, scale, tolerance)
        one = b.single(function, *[a[0] for a in inputs[function]], out_shape=shape)
        _close(one, expected[0], scale, tolerance)
    # the snapped model is the file's model to the rounding of its angles
    if model is not b.robot:
        _close(dynsimp.gim(b.robot, q), reference["gim"][0], np.abs(reference["gim"][0]).max(), 1e-6)


def _check_python(robot, count: int = 7, seed: int = 5, analytic: bool = True) -> None:
    code = dynsimp.codegen(robot, WHAT, "python", prefix="arm", analytic=analytic)
    namespace: dict = {}
    exec(code.files["arm.py"], namespace)
    rng = np.random.default_rng(seed)
    q, qd, x = random_state(rng, code.model, count)
    inputs = {"gim": (q,), "gravity": (q,), "inverse_dynamics": (q, qd, x), "forward_dynamics": (q, qd, x),
              "coriolis": (q, qd)}
    for function, (expected, scale) in _reference(code.model, q, qd, x).items():
        scale = np.abs(expected).max() if scale is None else scale
        _close(namespace[function](*inputs[function]), expected, scale)


@pytest.mark.parametrize("convention", ["urdf", "standard", "modified"])
@pytest.mark.parametrize("n", [1, 3, 5])
def test_random_robots_python(convention, n):
    """Any axis direction, prismatic joints, massless links, armature, base placement, gravity."""
    rng = np.random.default_rng(100 * n + len(convention))
    _check_python(random_robot(rng, n, convention))


@pytest.mark.parametrize("analytic", [True, False])
def test_armature_and_base_placement(analytic):
    arm = dynsimp.models.saha3()
    joints = tuple(dataclasses.replace(j, armature=0.01 * (k + 1)) for k, j in enumerate(arm.joints))
    moved = arm.replace(joints=joints, base=dynsimp.Origin((0.1, -0.2, 0.3), (0.4, 0.0, -0.3)))
    _check_python(moved, analytic=analytic)


@needs_cc
@pytest.mark.parametrize("convention", ["urdf", "modified"])
def test_random_robots_c(tmp_path, convention):
    rng = np.random.default_rng(11 + len(convention))
    b = Built(random_robot(rng, 4, convention), tmp_path)
    q, qd, x = random_state(rng, b.code.model, 19)
    inputs = {"gim": (q,), "gravity": (q,), "inverse_dynamics": (q, qd, x), "forward_dynamics": (q, qd, x),
              "coriolis": (q, qd)}
    for function, (expected, scale) in _reference(b.code.model, q, qd, x).items():
        scale = np.abs(expected).max() if scale is None else scale
        _close(b.call(function, *inputs[function], out_shape=expected.shape[1:]), expected, scale)


# --- operation counts, counted again from the C text ------------------------------------------

_TOKEN = re.compile(r"\d+\.\d*(?:e[+-]?\d+)?|\d+(?:e[+-]?\d+)?|[A-Za-z_]\w*|\S")


def count_c(text: str, function: str) -> dict[str, int]:
    """Operations in the body of ``void function(...)``: ``*``, ``/``, binary ``+``/``-``,
    ``sin(``/``cos(`` (a ``-`` after ``(``, ``=`` or an operator is a sign, not an operation)."""
    body = text.split(f"void {function}(", 1)[1].split("\n}", 1)[0]
    counts = {"mul": 0, "add": 0, "trig": 0, "div": 0}
    for line in body.splitlines():
        if "=" not in line:
            continue
        tokens = _TOKEN.findall(line.split("=", 1)[1])
        previous = "="
        for t in tokens:
            if t == "*":
                counts["mul"] += 1
            elif t == "/":
                counts["div"] += 1
            elif t in "+-" and (previous[0].isalnum() or previous in (")", "]", "_")):
                counts["add"] += 1
            elif t in ("sin", "cos"):
                counts["trig"] += 1
            previous = t
    return counts


@needs_cc
@pytest.mark.parametrize("name", ["saha3", "puma560", "panda", "planar2r-simplified"])
def test_operation_counts_match_the_code(built, name):
    b = built(name)
    for f in b.code.functions:
        text = b.code.files[f"arm_{f.name.removeprefix('arm_')}.c"]
        assert count_c(text, f.name) == {"mul": f.mul, "add": f.add, "trig": f.trig, "div": f.div}
        assert f"{f.mul} mul, {f.add} add, {f.trig} trig (sin/cos), {f.div} div" in text


def test_tokenizer_counts_a_known_line():
    text = "void f(const double *q, double *M)\n{\n    const double t1 = (-1.5e-05) * q[0] - -t2 + sin(t3) / 2.0;\n}\n"
    assert count_c(text, "f") == {"mul": 1, "add": 2, "trig": 1, "div": 1}


@needs_cc
def test_simplified_design_shows_the_simplification(built):
    """Invariant and balanced: the GIM is constant, gravity and Coriolis vanish, and inverse
    dynamics is I qdd (at most n^2 multiplications and n^2 additions), far below the original."""
    simplified, original = built("planar2r-simplified").code, built("planar2r").code
    n = 2
    assert simplified.function("gim").total == 0
    assert simplified.function("gravity").total == 0
    assert simplified.function("coriolis").total == 0
    ident = simplified.function("id")
    assert ident.mul <= n * n and ident.add <= n * n and ident.trig == 0 and ident.div == 0
    assert original.function("id").total > 5 * ident.total
    # the code really is tau = I qdd with the constant I of the design
    lib = built("planar2r-simplified")
    q, qd, x = _states(n, 5)
    M = dynsimp.gim(lib.robot, np.zeros(n))
    tau = lib.call("inverse_dynamics", q, qd, x, out_shape=(n,))
    _close(tau, x @ M.T, np.abs(tau).max(), _tolerance(lib))


def test_structural_zeros_drop_out():
    """PUMA 560: joint 1's angle never enters the GIM (a vertical first axis), so no sine or
    cosine of q1 is computed; the customized inverse dynamics costs a few hundred operations, as
    Khalil and Kleinfinger's SYMORO does, far below a general recursion (about 10^2 per joint)."""
    code = dynsimp.codegen(dynsimp.models.puma560(), "gim,id", "c")
    assert "q[0]" not in code.files["puma560_gim.c"].split("void puma560_gim_batch")[0]
    ident = code.function("id")
    assert 200 <= ident.mul + ident.add <= 600


def test_rounded_angles_count_as_structural_zeros_and_generic_ones_do_not():
    """A twist of 1.5708 (URDF-style rounding) snaps to a quarter turn and costs nothing more than
    an exact one; a twist of 1.5 is a real rotation and costs multiplications."""
    from dynsimp.model import DHRow

    arm = dynsimp.models.saha3()

    def with_alpha(alpha):
        joints = list(arm.joints)
        joints[0] = dataclasses.replace(joints[0], dh=dataclasses.replace(joints[0].dh, alpha=alpha))
        return arm.replace(joints=tuple(joints))

    assert isinstance(arm.joints[0].dh, DHRow)
    exact = dynsimp.codegen(with_alpha(np.pi / 2), "id", analytic=False).function("id")
    rounded = dynsimp.codegen(with_alpha(1.5708), "id", analytic=False).function("id")
    generic = dynsimp.codegen(with_alpha(1.5), "id", analytic=False).function("id")
    assert rounded == exact
    assert generic.mul > exact.mul + 5


def test_python_module_is_numpy_only():
    text = dynsimp.codegen(dynsimp.models.saha3(), WHAT, "python").files["saha3.py"]
    imports = [line for line in text.splitlines() if line.startswith(("import ", "from "))]
    assert imports == ["import numpy as np"]


# --- interface ------------------------------------------------------------------------------


def test_bad_names_and_prefix():
    arm = dynsimp.models.planar2r()
    with pytest.raises(ValueError, match="--what: unknown 'jacobian'"):
        dynsimp.codegen(arm, "gim,jacobian")
    with pytest.raises(ValueError, match="--lang"):
        dynsimp.codegen(arm, "gim", "fortran")
    with pytest.raises(ValueError, match="not a C identifier"):
        dynsimp.codegen(arm, "gim", "c", prefix="2arm")


def test_massless_joint_fd_is_refused():
    arm = dynsimp.models.planar2r()
    massless = arm.with_inertials([arm.links[0].inertial, dynsimp.Inertial()])
    with pytest.raises(dynsimp.ModelError, match="massless"):
        dynsimp.codegen(massless, "fd")
    assert dynsimp.codegen(massless, "gim").function("gim").name == "planar2r_gim"


def test_cli_json_files_and_no_overwrite(tmp_path):
    runner = CliRunner()
    out = tmp_path / "gen"
    result = runner.invoke(app, ["codegen", "saha3", "--what", "gim,id", "--lang", "c", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert list(data) == ["robot", "lang", "files", "functions"]
    assert data["robot"] == "saha3" and data["lang"] == "c"
    assert sorted(Path(f).name for f in data["files"]) == ["saha3.h", "saha3_gim.c", "saha3_inverse_dynamics.c"]
    assert all(Path(f).is_file() for f in data["files"])
    assert [list(f) for f in data["functions"]] == [["name", "what", "mul", "add", "trig", "div"]] * 2
    assert [f["name"] for f in data["functions"]] == ["saha3_gim", "saha3_inverse_dynamics"]
    (out / "saha3.h").write_text("mine")
    again = runner.invoke(app, ["codegen", "saha3", "--what", "gim,id", "--out", str(out)])
    assert again.exit_code == 2 and "--force" in again.output
    assert (out / "saha3.h").read_text() == "mine"
    forced = runner.invoke(app, ["codegen", "saha3", "--what", "gim,id", "--out", str(out), "--force"])
    assert forced.exit_code == 0 and "deviation" in forced.output
    assert (out / "saha3.h").read_text() != "mine"


def test_cli_count_only_and_bad_input(tmp_path):
    runner = CliRunner()
    result = runner.invoke(app, ["codegen", "planar2r", "--what", "gravity", "--lang", "python", "--count-only",
                                 "--out", str(tmp_path)])
    assert result.exit_code == 0
    assert result.stdout.strip() == "gravity: {mul} mul, {add} add, {trig} trig, {div} div".format(
        **dynsimp.codegen(dynsimp.models.planar2r(), "gravity", "python").function("gravity").to_dict())
    assert not list(tmp_path.iterdir())
    bad = runner.invoke(app, ["codegen", "planar2r", "--what", "gim,mass"])
    assert bad.exit_code == 2 and "--what: unknown 'mass'" in bad.output
    bad = runner.invoke(app, ["codegen", "planar2r", "--lang", "rust"])
    assert bad.exit_code == 2 and "--lang: unknown 'rust'" in bad.output
