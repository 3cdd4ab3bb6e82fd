"""Generated code of closed-loop arms (issue 17): the reduced GIM, gravity, inverse and forward
dynamics and Coriolis matrix in the actuated coordinates, with the loops' closed-form assembly.

The C of four arms is built in one compiler run (``-Wall -Wextra -Werror -pedantic``), loaded
with ctypes and compared, with the generated Python, to dynsimp's engine on the
``ClosedLoopRobot`` (its reduced dynamics are checked against Pinocchio's constraint dynamics in
``test_loops.py`` and ``test_loops_ground.py``): the five-bar and the palletizer (parallelograms:
a linear closure), a four-bar on the ground (both unknown joints on one branch) and a four-bar
drive on a tilted yawing column (one unknown on each branch). The closed-form assembly is also
checked on the parallelograms with the linear shortcut turned off. A loop without a closed form
is refused by name, and names from the model never become code.
"""

from __future__ import annotations

import ctypes
import math
import re
import shutil
import subprocess

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import dynsimp
from dynsimp.cli import app
from dynsimp.loops.reduced import State
from dynsimp.model import ModelError
from loop_robots import random_loop_arm, three_loop_palletizer
from no_envelopes import LIFTED
from test_codegen import count_c
from test_hostile_outputs import HOSTILE, MARKER, compile_c, import_file, outcome
from test_loops_ground import fourbar

runner = CliRunner()
CC = shutil.which("gcc") or shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None or shutil.which("nm") is None, reason="no C compiler or nm")
WHAT = "gim,gravity,id,fd,coriolis"
FUNCTIONS = ("gim", "gravity", "inverse_dynamics", "forward_dynamics", "coriolis")
TOLERANCE = 1e-12


def _arms(tmp_path) -> dict:
    rng = np.random.default_rng(5)
    return {
        "fivebar": dynsimp.models.fivebar(),
        "palletizer": dynsimp.models.palletizer(),
        "ground": fourbar(tmp_path, -1),
        "column": random_loop_arm(rng, parallelogram=False, column=True),
    }


def _states(arm, count: int = 43, seed: int = 2):
    """Assembled states near the reference (the palletizer's yaw over more than a full turn): two
    blocks of the C batch's 16 lanes and 11 left over."""
    rng = np.random.default_rng(seed)
    q = arm.reference_actuated + rng.uniform(-0.3, 0.3, (count, arm.dof))
    if arm.name == "palletizer":
        q[:, 0] = rng.uniform(-4.0, 4.0, count)
    return q, rng.normal(size=(count, arm.dof)), rng.normal(size=(count, arm.dof))


def _reference(arm, q, qd, x) -> dict:
    """The engine's values and the scale each is compared at (as in ``test_codegen.py``)."""
    tau = dynsimp.inverse_dynamics(arm, q, qd, x)
    torque = np.abs(tau).max()
    return {
        "gim": ((q,), dynsimp.gim(arm, q), None),
        "gravity": ((q,), dynsimp.gravity_torques(arm, q), torque),
        "inverse_dynamics": ((q, qd, x), tau, torque),
        "forward_dynamics": ((q, qd, x), dynsimp.forward_dynamics(arm, q, qd, x), None),
        "coriolis": ((q, qd), dynsimp.coriolis_matrix(arm, q, qd), torque),
    }


def _deviation(ours, expected, scale) -> float:
    scale = np.abs(expected).max() if scale is None else scale
    return float(np.abs(ours - expected).max() / scale)


def _pointer(a: np.ndarray):
    return a.ctypes.data_as(ctypes.c_void_p)


@needs_cc
def test_generated_c_and_python_match_the_engine(tmp_path):
    arms = _arms(tmp_path)
    codes = {}
    for name, arm in arms.items():
        codes[name] = dynsimp.codegen(arm, WHAT, "c", prefix=name)
        codes[name].write(tmp_path / "gen")
    forms = {name: code.function("gim").form for name, code in codes.items()}
    assert forms["fivebar"].startswith("linear closure") and forms["palletizer"].startswith("linear closure")
    assert forms["ground"].startswith("closed-form") and forms["column"].startswith("closed-form")
    library = tmp_path / "libloops.so"
    subprocess.run([CC, "-std=c99", "-O0", "-Wall", "-Wextra", "-Werror", "-pedantic", "-shared", "-fPIC", "-o",
                    str(library), *map(str, sorted((tmp_path / "gen").glob("*.c"))), "-lm"],
                   check=True, capture_output=True, text=True)
    lib = ctypes.CDLL(str(library))
    for name, arm in arms.items():
        q, qd, x = _states(arm)
        module_code = dynsimp.codegen(arm, WHAT, "python", prefix=name)
        (tmp_path / "py").mkdir(exist_ok=True)
        module_code.write(tmp_path / "py" / name)
        python = import_file(tmp_path / "py" / name / f"{name}.py")
        for function, (inputs, expected, scale) in _reference(codes[name].model, q, qd, x).items():
            shape = expected.shape[1:]
            batch = np.zeros(expected.shape)
            fn = getattr(lib, f"{name}_{function}_batch")
            fn.restype = None
            fn(ctypes.c_long(len(q)), *[_pointer(np.ascontiguousarray(a)) for a in inputs], _pointer(batch))
            one = np.zeros(shape)
            single = getattr(lib, f"{name}_{function}")
            single.restype = None
            single(*[_pointer(np.ascontiguousarray(a[5])) for a in inputs], _pointer(one))
            for label, ours, theirs in (("C batch", batch, expected), ("C single", one, expected[5]),
                                        ("Python", getattr(python, function)(*inputs), expected)):
                error = _deviation(ours, theirs, scale)
                assert error < TOLERANCE, f"{name} {function} ({label}): relative deviation {error:.2g}"
        # the counts the code states are those of its text (square roots count as divisions,
        # arc tangents as trig)
        for f in codes[name].functions:
            text = codes[name].files[f"{f.name}.c"]
            counted = count_c(text, f.name)
            body = text.split(f"void {f.name}(", 1)[1].split("\n}", 1)[0]
            counted["trig"] += len(re.findall(r"\batan2\(", body))
            counted["div"] += len(re.findall(r"\bsqrt\(", body))
            assert counted == {"mul": f.mul, "add": f.add, "trig": f.trig, "div": f.div}, (name, f.name)
    # where a loop cannot close (no triangle: the closed form of dynsimp.loops says NaN) the code
    # gives NaN in that state's lane only
    arm = arms["column"]
    q = arm.reference_actuated + np.stack(np.meshgrid([0.0], np.linspace(-3, 3, 8), [-1.0, 2.0]), -1).reshape(-1, 3)
    Q = np.repeat(np.asarray(arm.reference)[None], len(q), axis=0)
    Q[:, arm.active_index] = q
    unreachable = np.isnan(arm.closed_form.solve(Q)).any(axis=1)
    assert len(q) == 16 and 0 < unreachable.sum() < 16
    batch = np.zeros((16, 3, 3))
    fn = lib.column_gim_batch
    fn.restype = None
    fn(ctypes.c_long(16), _pointer(np.ascontiguousarray(q)), _pointer(batch))
    assert (np.isnan(batch).any(axis=(1, 2)) == unreachable).all()
    good = ~unreachable  # the engine's G^T M G at the closed form's configurations (some lie beyond
    state = State(arm, q[good], Q=arm.closed_form.solve(Q[good]))  # a straight path from the reference)
    assert _deviation(batch[good], state.project(arm.tree.mass_matrix(state.Q)), None) < TOLERANCE
    # the closed form is in the code where it is needed: square roots and arc tangents
    ground = codes["ground"].files["ground_gim.c"]
    assert "sqrt(" in ground and "atan2(" in ground and "sqrt(" not in codes["fivebar"].files["fivebar_gim.c"]


@pytest.mark.parametrize("name", ["fivebar", "palletizer", "three_loops"])
def test_closed_form_assembly_code_on_the_parallelograms(monkeypatch, name):
    """The parallelograms' code without the linear shortcut: the triangle solution on the graph
    (for the palletizer with three parallelograms, loop after loop, each from the ones before),
    its derivative for ``G`` and ``Gd``, against the engine (the Python, the same graph as the C)."""
    from dynsimp.codegen import closed_loop

    monkeypatch.setattr(closed_loop, "linear_assembly", lambda robot: None)
    arm = three_loop_palletizer() if name == "three_loops" else getattr(dynsimp.models, name)()
    code = dynsimp.codegen(arm, WHAT, "python", prefix="arm")
    assert code.function("gim").form.startswith("closed-form") and code.function("gim").div > 0
    q, qd, x = _states(arm, count=20, seed=7)
    namespace: dict = {}
    exec(code.files["arm.py"], namespace)
    for function, (inputs, expected, scale) in _reference(arm, q, qd, x).items():
        error = _deviation(namespace[function](*inputs), expected, scale)
        assert error < TOLERANCE, f"{function}: {error:.2g}"


def test_a_simplified_five_bar_shows_the_simplification():
    """The invariant and balanced five-bar from ``simplify``: its code is ``tau = diag(I) qdd``,
    two multiplications, and still the engine's dynamics of the design (to the terms the analysis
    drops as negligible, at most RELATIVE_TOLERANCE of an element's scale)."""
    result = dynsimp.simplify(dynsimp.models.fivebar(), "invariant,balanced", configurations=300,
                              freedom="counterweights", **LIFTED)  # the limits lifted: a whole link moves
    assert result.feasible
    design = result.modified
    code = dynsimp.codegen(design, "gim,gravity,id", "python")
    assert [(f.mul, f.add, f.trig, f.div) for f in code.functions] == [(0, 0, 0, 0), (0, 0, 0, 0), (2, 0, 0, 0)]
    original = dynsimp.codegen(dynsimp.models.fivebar(), "id", "python").function("id")
    assert original.trig > 0 and original.mul > 2
    namespace: dict = {}
    exec(code.files["fivebar.py"], namespace)
    q, qd, x = _states(design, count=20, seed=9)
    for function, (inputs, expected, scale) in _reference(design, q, qd, x).items():
        if function in namespace:
            assert _deviation(namespace[function](*inputs), expected, scale) < 1e-9, function


def test_linear_closure_is_the_parallelogram_and_not_the_four_bar(tmp_path):
    from dynsimp.codegen.closed_loop import linear_assembly

    G, offset = linear_assembly(dynsimp.models.palletizer())
    # the file's comment: elbow = crank - shoulder - 180 deg, knee = shoulder - crank
    assert G.tolist() == [[0.0, -1.0, 1.0], [0.0, 1.0, -1.0]]
    assert abs(offset[0] + math.pi) < 1e-12 and abs(offset[1]) < 1e-12
    assert linear_assembly(fourbar(tmp_path, 1)) is None


def slider_crank_text() -> str:
    """A slider-crank: a crank, a rod and a piston sliding on the ground, the loop closed at the
    piston pin. Its piston joint is prismatic: no closed form of the four-bar kind."""
    crank = math.radians(60.0)
    pin = (0.2 * math.cos(crank), 0.2 * math.sin(crank))
    slide = pin[0] + math.sqrt(0.25 - pin[1] ** 2)
    knee = math.atan2(-pin[1], slide - pin[0]) - crank

    def rod(mass, length):
        side = mass * length * length / 12
        return {"mass": mass, "com": [length / 2, 0, 0],
                "inertia": {"ixx": 1e-4, "iyy": side, "izz": side, "ixy": 0, "ixz": 0, "iyz": 0}}

    spec = {
        "name": "slider_crank", "convention": "urdf", "gravity": [0, -9.81, 0],
        "joints": [
            {"name": "crank", "type": "revolute", "origin": {"xyz": [0, 0, 0]}, "axis": [0, 0, 1],
             "link": {"name": "crank_link", **rod(1.0, 0.2)}},
            {"name": "knee", "type": "revolute", "origin": {"xyz": [0.2, 0, 0]}, "axis": [0, 0, 1],
             "link": {"name": "rod", **rod(0.5, 0.5)}},
            {"name": "slide", "parent": "base", "type": "prismatic", "origin": {"xyz": [0, 0, 0]},
             "axis": [1, 0, 0], "link": {"name": "piston", **rod(2.0, 0.1)}},
        ],
        "loops": [{"name": "piston_pin", "type": "point", "link_a": "rod", "point_a": [0.5, 0, 0],
                   "link_b": "piston", "point_b": [0, 0, 0]}],
        "actuated": ["crank"],
        "reference": {"crank": crank, "knee": knee, "slide": slide},
    }
    return yaml.safe_dump(spec, sort_keys=False)


def test_a_loop_without_closed_form_is_refused_by_name(tmp_path):
    path = tmp_path / "slider.yaml"
    path.write_text(slider_crank_text(), encoding="utf-8")
    arm = dynsimp.load(path)
    assert dynsimp.gim(arm, [1.0]).shape == (1, 1)  # the engine's Newton assembly handles it
    with pytest.raises(ModelError, match="loop piston_pin has no closed form"):
        dynsimp.codegen(arm, "gim", "c")
    result = runner.invoke(app, ["codegen", str(path), "--out", str(tmp_path / "gen")])
    line = outcome(result)
    assert result.exit_code == 2 and "slider.yaml" in line and "loop piston_pin has no closed form" in line
    assert not (tmp_path / "gen").exists()


def test_cli_codegen_fivebar(tmp_path):
    result = runner.invoke(app, ["codegen", "fivebar", "--what", "gim,id", "--out", str(tmp_path), "--json"])
    assert result.exit_code == 0, result.output
    out = yaml.safe_load(result.stdout)
    assert [f["name"] for f in out["functions"]] == ["fivebar_gim", "fivebar_inverse_dynamics"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fivebar.h", "fivebar_gim.c", "fivebar_inverse_dynamics.c"]
    table = runner.invoke(app, ["codegen", "palletizer", "--what", "id", "--lang", "python", "--out", str(tmp_path)])
    assert table.exit_code == 0 and "linear closure" in table.stdout


def _hostile_fivebar(name: str) -> str:
    """The five-bar's model file with the robot, the loop, a link and a passive joint named ``name``."""
    from dynsimp.io.modelfile import to_loop_model_text

    data = yaml.safe_load(to_loop_model_text(dynsimp.models.fivebar()))
    data["name"] = name
    data["loops"][0]["name"] = name + " loop"
    for joint in data["joints"]:
        if joint["link"]["name"] == "coupler":
            joint["link"]["name"] = name + " link"
        if joint["name"] == "knee":
            joint["name"] = name + " joint"
    data["loops"][0]["link_a"] = name + " link"
    reference = data["reference"]
    if isinstance(reference, dict):
        data["reference"] = {(name + " joint" if k == "knee" else k): v for k, v in reference.items()}
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


@needs_cc
@pytest.mark.parametrize("name", [HOSTILE[0], HOSTILE[6], HOSTILE[7], HOSTILE[13]], ids=["py", "c", "splice", "utf"])
def test_closed_loop_names_never_become_code(tmp_path, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "arm.yaml"
    path.write_text(_hostile_fivebar(name), encoding="utf-8")
    result = runner.invoke(app, ["codegen", str(path), "--what", "gim,id", "--out", "gen"])  # the table runs the Python
    assert outcome(result) == "", result.output
    assert not (tmp_path / MARKER).exists()
    robot = dynsimp.load(path)
    assert robot.name == name and robot.loops[0].name == name + " loop"
    compile_c(tmp_path / "gen", dynsimp.codegen(robot, "gim", "c").prefix)
    code = dynsimp.codegen(robot, "gim,gravity,id", "python", prefix="arm")
    code.write(tmp_path / "py")
    text = (tmp_path / "py" / "arm.py").read_text(encoding="utf-8")
    assert text.isascii()
    module = import_file(tmp_path / "py" / "arm.py")
    assert name == module.ROBOT and not (tmp_path / MARKER).exists()
    q = robot.reference_actuated + 0.1
    assert np.abs(module.gim(q) - dynsimp.gim(robot, q)).max() < 1e-12


def test_closed_loop_controllers_are_counted_on_their_generated_code():
    """``simulate``'s cost per cycle: the law plus the generated model code, timed on that code
    (before, a closed-loop arm's ops were not counted); a loop without a closed form stays uncounted."""
    from dynsimp.control import make_controller
    from dynsimp.control.cost import GeneratedModel, controller_cost

    arm = dynsimp.models.palletizer()
    law = make_controller("computed-torque", arm)
    cost = controller_cost(arm, law)
    model = dynsimp.codegen(arm, "id", "python").function("id")
    n = arm.dof
    assert cost.counted and cost.ops == 2 * n + 4 * n + model.total  # servo: 2n mul, 4n add
    q, qd, x = _states(arm, count=5)
    assert np.abs(GeneratedModel(arm).inverse_dynamics(q, qd, x) - dynsimp.inverse_dynamics(arm, q, qd, x)).max() < 1e-9


def test_a_loop_without_closed_form_has_no_controller_count(tmp_path):
    from dynsimp.control import make_controller
    from dynsimp.control.cost import controller_cost

    path = tmp_path / "slider.yaml"
    path.write_text(slider_crank_text(), encoding="utf-8")
    arm = dynsimp.load(path)
    assert controller_cost(arm, make_controller("pd-gravity", arm)).ops is None
