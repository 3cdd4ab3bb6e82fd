"""Generated code of arms with springs (issue 17): gravity (static torques), ID and FD include the
springs' ``dV/dq``. The C is built with the system compiler and both languages are compared with
dynsimp's engine and with Pinocchio: the rigid terms from its RNEA/ABA/gravity, the springs' from
its point Jacobians, ``k (l - l_0) u^T (J_a - J_b)``, written here (serial) or in
``test_loops_springs.PinSprings`` (closed loops)."""

from __future__ import annotations

import ctypes
import subprocess
import warnings

import numpy as np
import pinocchio as pin
import pytest

import dynsimp
from dynsimp.core.springs import spring_lengths
from dynsimp.model import Spring, check_robot
from pin_reference import pin_config, pin_model
from random_robots import random_robot
from test_codegen import CC, count_c, needs_cc
from test_hostile_outputs import HOSTILE, MARKER, compile_c
from test_loops_springs import ARMS as LOOP_ARMS
from test_loops_springs import PinSprings
from test_springs_core import with_random_springs

WHAT = "gravity,id,fd"
FUNCTIONS = {"gravity": ("q",), "inverse_dynamics": ("q", "qd", "x"), "forward_dynamics": ("q", "qd", "x")}


def pin_spring_torques(robot, model, data, q) -> np.ndarray:
    """``sum k (l - l_0) u^T (J_a - J_b)`` with Pinocchio's frames and joint Jacobians."""
    pin.computeJointJacobians(model, data, pin_config(model, q))
    index = {robot.base_link: 0, **{name: k + 1 for k, name in enumerate(robot.link_names)}}

    def end(link: str, local) -> tuple[np.ndarray, np.ndarray]:
        k = index[link]
        if k == 0:
            return robot.base.matrix[:3, :3] @ np.asarray(local) + robot.base.matrix[:3, 3], np.zeros((3, robot.dof))
        post = robot.placements[k - 1][2]
        point = (post @ np.r_[local, 1.0])[:3]  # in Pinocchio's joint frame
        oMi = data.oMi[k]
        J = pin.getJointJacobian(model, data, k, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = oMi.rotation @ point
        return r + oMi.translation, J[:3] - pin.skew(r) @ J[3:]

    out = np.zeros(robot.dof)
    for sp in robot.springs:
        (xa, Ja), (xb, Jb) = end(sp.link_a, sp.point_a), end(sp.link_b, sp.point_b)
        d = xa - xb
        length = float(np.linalg.norm(d))
        out += sp.stiffness * (length - sp.free_length) * (d / length) @ (Ja - Jb)
    return out


def pin_reference(robot, q, qd, x) -> dict[str, np.ndarray]:
    """Static torques, ID and FD of a serial arm with springs, by Pinocchio state by state."""
    model = pin_model(robot)
    data = model.createData()
    out = {name: np.empty_like(q) for name in FUNCTIONS}
    for s in range(len(q)):
        config = pin_config(model, q[s])
        springs = pin_spring_torques(robot, model, data, q[s])
        out["gravity"][s] = pin.computeGeneralizedGravity(model, data, config) + springs
        out["inverse_dynamics"][s] = pin.rnea(model, data, config, qd[s], x[s]) + springs
        out["forward_dynamics"][s] = pin.aba(model, data, config, qd[s], x[s] - springs)
    return out


def build(code, folder, prefix: str) -> ctypes.CDLL:
    code.write(folder)
    library = folder / f"lib{prefix}.so"
    subprocess.run([CC, "-std=c99", "-O0", "-Wall", "-Wextra", "-Werror", "-pedantic", "-shared", "-fPIC", "-o",
                    str(library), *map(str, sorted(folder.glob("*.c"))), "-lm"], check=True, capture_output=True,
                   text=True)
    return ctypes.CDLL(str(library))


def run_c(lib, prefix: str, function: str, *arrays: np.ndarray) -> np.ndarray:
    """The batch entry point (lane blocks and the single-state function) on stacked states."""
    out = np.zeros_like(arrays[0])
    fn = getattr(lib, f"{prefix}_{function}_batch")
    fn.restype = None
    fn(ctypes.c_long(len(out)), *[np.ascontiguousarray(a).ctypes.data_as(ctypes.c_void_p) for a in arrays],
       out.ctypes.data_as(ctypes.c_void_p))
    return out


def run_python(code, function: str, *arrays: np.ndarray) -> np.ndarray:
    namespace: dict = {}
    exec(next(iter(code.files.values())), namespace)
    return namespace[function](*arrays)


def engine(robot, q, qd, x) -> dict[str, np.ndarray]:
    return {"gravity": dynsimp.static_torques(robot, q), "inverse_dynamics": dynsimp.inverse_dynamics(robot, q, qd, x),
            "forward_dynamics": dynsimp.forward_dynamics(robot, q, qd, x)}


def deviation(ours: np.ndarray, expected: np.ndarray) -> float:
    return float(np.abs(ours - expected).max() / np.abs(expected).max())


def serial_arms() -> list:
    """Random arms (DH standard, modified, URDF) with three springs, zero and nonzero free lengths."""
    arms = []
    for seed, convention in enumerate(("standard", "modified", "urdf", "urdf")):
        rng = np.random.default_rng(300 + seed)
        robot = random_robot(rng, n=3 + seed % 3, convention=convention)
        arms.append(with_random_springs(rng, robot, free=seed % 2 == 1))
    return arms


@needs_cc
@pytest.mark.parametrize("index", range(4))
def test_serial_c_and_python_match_the_engine_and_pinocchio(tmp_path, index):
    robot = serial_arms()[index]
    rng = np.random.default_rng(index)
    count = 43  # two blocks of the C batch's 16 lanes and 11 states left over
    q, qd, x = rng.uniform(-np.pi, np.pi, (3, count, robot.dof))
    c = dynsimp.codegen(robot, WHAT, "c", prefix="arm")
    python = dynsimp.codegen(robot, WHAT, "python")
    lib = build(c, tmp_path, "arm")
    ours = engine(robot, q, qd, x)
    theirs = pin_reference(robot, q, qd, x)
    rigid = engine(robot.replace(springs=()), q, qd, x)
    # accelerations: 1e-12 up to a GIM condition number of 1e3, then in proportion (the rigid
    # arms' code deviates so too: 1.2e-12 at 2.9e4, the springs' 2.4e-12)
    conditioned = max(1.0, float(np.linalg.cond(dynsimp.gim(robot, q)).max()) / 1e3)
    for function, inputs in FUNCTIONS.items():
        arrays = [{"q": q, "qd": qd, "x": x}[a] for a in inputs]
        tolerance = 1e-12 * (conditioned if function == "forward_dynamics" else 1.0)
        for generated in (run_c(lib, "arm", function, *arrays), run_python(python, function, *arrays)):
            assert deviation(generated, ours[function]) < tolerance, function
            assert deviation(generated, theirs[function]) < 1e-9, function
        assert deviation(rigid[function], ours[function]) > 1e-3  # the springs matter here
    assert python.verify()["fd"] < 1e-12 * conditioned


def test_zero_free_length_code_has_no_square_root_and_meeting_ends_push_nowhere():
    """k/2 |x_a - x_b|^2 is a polynomial: no square root or division beyond the rigid code's. A
    spring with a free length whose ends meet (``l = 0``) exerts no force, as the engine says,
    with no NaN and no NumPy warning."""
    arm = dynsimp.models.planar2r()
    upper, a1 = arm.link_names[0], arm.joints[0].dh.a  # standard DH: the link frame is at (a1, 0, 0) at q = 0
    zero = check_robot(arm.replace(springs=(Spring("z", arm.base_link, (0.0, 0.3, 0.0), upper, (0, 0, 0), 90.0),)))
    rigid, sprung = (dynsimp.codegen(r, "gravity", "c").function("gravity") for r in (arm, zero))
    assert sprung.div == rigid.div and sprung.mul > rigid.mul
    assert "sqrt" not in "".join(dynsimp.codegen(zero, WHAT, "c").files.values())
    meet = Spring("meet", arm.base_link, tuple(arm.base.matrix[:3, :3].T @ np.array([a1, 0.0, 0.0])), upper,
                  (0, 0, 0), 90.0, 0.1)
    meeting = check_robot(arm.replace(springs=(meet,)))
    q = np.array([[0.0, 0.3], [0.2, -0.4]])
    assert spring_lengths(meeting, q[:1])[0, 0] < 1e-15
    code = dynsimp.codegen(meeting, WHAT, "python")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        held = run_python(code, "gravity", q)
    assert np.all(np.isfinite(held))
    assert np.allclose(held, dynsimp.static_torques(meeting, q), rtol=1e-12, atol=1e-12)
    assert np.allclose(held[0], dynsimp.gravity_torques(arm, q[0]), rtol=1e-12, atol=1e-12)  # no spring force
    assert code.verify()["gravity"] < 1e-12


@needs_cc
def test_c_where_the_ends_meet(tmp_path):
    arm = dynsimp.models.planar2r()
    upper, a1 = arm.link_names[0], arm.joints[0].dh.a
    meet = Spring("meet", arm.base_link, tuple(arm.base.matrix[:3, :3].T @ np.array([a1, 0.0, 0.0])), upper,
                  (0, 0, 0), 90.0, 0.1)
    meeting = check_robot(arm.replace(springs=(meet,)))
    lib = build(dynsimp.codegen(meeting, "gravity", "c", prefix="meet"), tmp_path, "meet")
    q = np.zeros((17, 2))  # a block of lanes and one more state: both forms at l = 0
    q[:, 1] = np.linspace(-1.0, 1.0, 17)
    held = run_c(lib, "meet", "gravity", q)
    assert np.all(np.isfinite(held))
    assert np.allclose(held, dynsimp.gravity_torques(arm, q), rtol=1e-12, atol=1e-12)


@needs_cc
def test_closed_loop_c_and_python_match_the_engine_and_pinocchio(tmp_path):
    for i, arm in enumerate(LOOP_ARMS):
        rng = np.random.default_rng(40 + i)
        q = arm.reference_actuated + rng.uniform(-0.3, 0.3, (19, arm.dof))
        qd, x = rng.normal(size=(2, *q.shape))
        prefix = f"loop{i}"
        folder = tmp_path / prefix
        folder.mkdir()
        lib = build(dynsimp.codegen(arm, WHAT, "c", prefix=prefix), folder, prefix)
        python = dynsimp.codegen(arm, WHAT, "python")
        ours = engine(arm, q, qd, x)
        pin_ref = PinSprings(arm)
        tree_q = arm.assemble(q)
        held = np.array([pin_ref.velocity_map(Q).T @ (pin_ref.gravity(Q) + pin_ref.energy_and_torques(Q)[1])
                         for Q in tree_q])
        for function, inputs in FUNCTIONS.items():
            arrays = [{"q": q, "qd": qd, "x": x}[a] for a in inputs]
            for generated in (run_c(lib, prefix, function, *arrays), run_python(python, function, *arrays)):
                assert deviation(generated, ours[function]) < 1e-11, (arm.name, function)
                if function == "gravity":
                    assert deviation(generated, held) < 1e-9, arm.name
        assert deviation(engine(arm.with_springs(()), q, qd, x)["gravity"], ours["gravity"]) > 1e-3


def test_operation_counts_match_the_code_and_grow_with_the_springs():
    robot = serial_arms()[1]  # free lengths: square roots and guarded divisions
    code = dynsimp.codegen(robot, WHAT, "c", prefix="arm")
    rigid = dynsimp.codegen(robot.replace(springs=()), WHAT, "c", prefix="arm")
    for f, r in zip(code.functions, rigid.functions, strict=True):
        text = code.files[f"{f.name}.c"]
        counted = count_c(text, f.name)  # its divisions; the square roots counted here
        counted["div"] += text.split(f"void {f.name}(", 1)[1].split("\n}", 1)[0].count("sqrt(")
        assert counted == {"mul": f.mul, "add": f.add, "trig": f.trig, "div": f.div}
        assert f.total > r.total and f.div >= r.div + len(robot.springs)  # a sqrt and a T/l per spring
        assert "dV/dq" in text


@needs_cc
def test_hostile_spring_names_never_become_code(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    arm = dynsimp.models.planar2r()
    bodies = (arm.base_link, *arm.link_names)
    springs = tuple(Spring(name, bodies[s % 2], (0.1 * s, 0.2, 0.0), bodies[1 + s % 2], (0.0, 0.1, 0.0), 50.0 + s,
                           0.05 * (s % 2)) for s, name in enumerate(HOSTILE))
    robot = check_robot(arm.replace(springs=springs))
    for lang in ("c", "python"):
        code = dynsimp.codegen(robot, "gim,gravity,id,fd,coriolis", lang, prefix="arm")
        text = "".join(code.files.values())
        for name in HOSTILE:
            assert name not in text
        assert MARKER not in text and "injected" not in text
        code.write(tmp_path / lang)
    compile_c(tmp_path / "c", "arm")
    namespace: dict = {}
    exec((tmp_path / "python" / "arm.py").read_text(), namespace)
    assert not (tmp_path / MARKER).exists()
    q = np.array([0.3, -0.5])
    assert np.allclose(namespace["gravity"](q), dynsimp.static_torques(robot, q), rtol=1e-12, atol=1e-12)


def test_controllers_of_a_sprung_arm_are_counted_on_its_generated_code():
    """The full-model controllers of ``dynsimp simulate`` evaluate (and count) the generated code:
    with springs, its gravity is the static torques the engine's controller compensates."""
    from dynsimp.control import make_controller
    from dynsimp.control.cost import GeneratedModel, controller_cost

    robot = serial_arms()[0]
    q = np.random.default_rng(9).uniform(-np.pi, np.pi, (5, robot.dof))
    generated = GeneratedModel(robot)
    assert np.allclose(generated.gravity(q), dynsimp.static_torques(robot, q), rtol=1e-12, atol=1e-12)
    cost = controller_cost(robot, make_controller("pd-gravity", robot))
    rigid = controller_cost(robot.replace(springs=()), make_controller("pd-gravity", robot.replace(springs=())))
    gravity = dynsimp.codegen(robot, "gravity", "python").function("gravity")
    assert cost.counted and cost.ops - rigid.ops == gravity.total - dynsimp.codegen(
        robot.replace(springs=()), "gravity", "python").function("gravity").total
