"""Tests of the analytic GIM (issue 3) against Pinocchio and against numerical sampling.

Every expected value here comes from an independent computation: Pinocchio's CRBA and
generalized gravity on a model built straight from the Robot (``tests/pin_reference.py``), or
finite sampling of those numbers (vary one joint at a time).
"""

from __future__ import annotations

import glob
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy

from dynsimp.analysis import RELATIVE_TOLERANCE, analyze, resolve_symbolic
from dynsimp.analysis.cli import analyze_command
from dynsimp.analysis.derive import snapped_robot
from dynsimp.model import DHRow, Inertial, Joint, Link, ModelError, Origin, Robot, check_robot

sys.path.insert(0, str(Path(__file__).parent))
from pin_reference import PinReference

# ---------------------------------------------------------------------------------------------
# helpers


def random_inertial(rng: np.random.Generator, massless: bool = False) -> Inertial:
    """Physical inertial data: principal moments from positive second moments, random axes."""
    com = tuple(float(v) for v in rng.uniform(-0.3, 0.3, 3))
    if massless:
        return Inertial(0.0, com, (0.0,) * 6)
    mass = float(rng.uniform(0.3, 4.0))
    s = rng.uniform(1e-3, 2e-2, 3) * mass
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    tensor = q @ np.diag([s[1] + s[2], s[0] + s[2], s[0] + s[1]]) @ q.T
    return Inertial.from_tensor(mass, com, 0.5 * (tensor + tensor.T))


def random_chain(rng: np.random.Generator, n: int, convention: str, p_prismatic: float = 0.35) -> Robot:
    """A random serial chain: revolute and prismatic joints, random placements, sometimes a
    massless link, armature, a tilted gravity and a base placement."""
    joints, links = [], []
    armature = rng.random() < 0.3
    for k in range(n):
        kind = "prismatic" if rng.random() < p_prismatic else "revolute"
        arm = float(rng.uniform(0, 0.05)) if armature else 0.0
        if convention == "urdf":
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            origin = Origin(tuple(float(v) for v in rng.uniform(-0.4, 0.4, 3)),
                            tuple(float(v) for v in rng.uniform(-math.pi, math.pi, 3)))
            joint = Joint(f"j{k + 1}", kind, origin=origin, axis=tuple(float(v) for v in axis), armature=arm)
        else:
            row = DHRow(*(float(v) for v in (rng.uniform(-0.4, 0.4), rng.uniform(-math.pi, math.pi),
                                              rng.uniform(-0.4, 0.4), rng.uniform(-math.pi, math.pi))))
            joint = Joint(f"j{k + 1}", kind, dh=row, armature=arm)
        joints.append(joint)
        links.append(Link(f"l{k + 1}", random_inertial(rng, massless=k < n - 1 and rng.random() < 0.15)))
    gravity = (0.0, 0.0, -9.81) if rng.random() < 0.6 else tuple(float(v) for v in rng.normal(size=3) * 5)
    base = Origin() if rng.random() < 0.5 else Origin(tuple(float(v) for v in rng.uniform(-1, 1, 3)),
                                                       tuple(float(v) for v in rng.uniform(-1, 1, 3)))
    return check_robot(Robot(f"chain{n}{convention[0]}", tuple(joints), tuple(links), convention, gravity, base))


def random_q(rng: np.random.Generator, robot: Robot, count: int) -> np.ndarray:
    span = np.array([math.pi if j.is_revolute else 0.5 for j in robot.joints])
    return rng.uniform(-1, 1, (count, robot.dof)) * span


def lambdified(analysis):
    """Numerical functions of the SymPy expressions (so the *expressions* are what is tested)."""
    args = [*analysis.variables, *analysis.symbols.values()]
    gim = sympy.lambdify(args, analysis.gim_matrix(), "numpy")
    grav = sympy.lambdify(args, list(analysis.gravity_vector()), "numpy")
    values = list(analysis.values.values())
    return (lambda q: np.array(gim(*q, *values), dtype=float)), (lambda q: np.array(grav(*q, *values), dtype=float))


def assert_matches_pinocchio(robot: Robot, analysis, rng, count: int = 6, rtol: float = 1e-9) -> None:
    ref = PinReference(robot)
    M_of, g_of = lambdified(analysis)
    for q in random_q(rng, robot, count):
        M_ref, g_ref = ref.gim(q), ref.gravity(q)
        scale_M = max(np.abs(np.diag(M_ref)).max(), 1e-12)
        scale_g = max(np.abs(g_ref).max(), 1.0)
        np.testing.assert_allclose(M_of(q), M_ref, rtol=0, atol=rtol * scale_M)
        np.testing.assert_allclose(g_of(q), g_ref, rtol=0, atol=rtol * scale_g)


def sampled_dependence(robot: Robot, rng, bases: int = 3, steps: int = 5):
    """For every element: the set of joints whose variation changes it, and whether it is ever
    non-zero, found with Pinocchio by varying one joint at a time."""
    ref = PinReference(robot)
    n = robot.dof
    deps_M = {(i, j): set() for i in range(n) for j in range(i + 1)}
    deps_g = {i: set() for i in range(n)}
    nonzero_M, nonzero_g = set(), set()
    samples_M, samples_g = [], []
    for q0 in random_q(rng, robot, bases):
        for k in range(n):
            values = np.linspace(-math.pi, math.pi, steps, endpoint=False) + 0.37 if robot.joints[k].is_revolute \
                else np.linspace(-0.6, 0.6, steps)
            Ms, gs = [], []
            for v in values:
                q = q0.copy()
                q[k] = v
                Ms.append(ref.gim(q))
                gs.append(ref.gravity(q))
            samples_M.append(np.array(Ms))
            samples_g.append(np.array(gs))
    scale_M = max(np.abs(np.concatenate(samples_M)).max(), 1e-12)
    # gravity torques may all vanish (a balanced arm): measure them against |g| sqrt(m_total M)
    total_mass = sum(lk.inertial.mass for lk in robot.links)
    weight_scale = np.linalg.norm(robot.gravity) * math.sqrt(total_mass * scale_M)
    scale_g = max(np.abs(np.concatenate(samples_g)).max(), weight_scale, 1e-12)
    threshold = 1e-7
    idx = 0
    for _ in range(bases):
        for k in range(n):
            Ms, gs = samples_M[idx], samples_g[idx]
            idx += 1
            for (i, j) in deps_M:
                col = Ms[:, i, j]
                if np.ptp(col) > threshold * scale_M:
                    deps_M[(i, j)].add(k + 1)
                if np.abs(col).max() > threshold * scale_M:
                    nonzero_M.add((i, j))
            for i in deps_g:
                col = gs[:, i]
                if np.ptp(col) > threshold * scale_g:
                    deps_g[i].add(k + 1)
                if np.abs(col).max() > threshold * scale_g:
                    nonzero_g.add(i)
    return deps_M, deps_g, nonzero_M, nonzero_g


def expected_class(deps: set, nonzero: bool) -> str:
    return "varying" if deps else ("constant" if nonzero else "zero")


def assert_classes_match_sampling(robot: Robot, analysis, rng) -> None:
    deps_M, deps_g, nonzero_M, nonzero_g = sampled_dependence(robot, rng)
    for (i, j), deps in deps_M.items():
        e = analysis.element(i + 1, j + 1)
        assert e.depends_on == tuple(sorted(deps)), f"{robot.name} {e.name}: {e.depends_on} vs sampled {deps}"
        assert e.classification == expected_class(deps, (i, j) in nonzero_M), f"{robot.name} {e.name}"
    for i, deps in deps_g.items():
        e = analysis.gravity[i]
        assert e.depends_on == tuple(sorted(deps)), f"{robot.name} {e.name}: {e.depends_on} vs sampled {deps}"
        assert e.classification == expected_class(deps, i in nonzero_g), f"{robot.name} {e.name}"
    assert analysis.coriolis_vanishes == all(not d for d in deps_M.values())


def dh_robot(rows, kinds, inertials, convention="standard", gravity=(0.0, 0.0, -9.81)) -> Robot:
    pairs = enumerate(zip(rows, kinds, strict=True))
    joints = tuple(Joint(f"j{k + 1}", kind, dh=DHRow(*row)) for k, (row, kind) in pairs)
    links = tuple(Link(f"l{k + 1}", inertial) for k, inertial in enumerate(inertials))
    return check_robot(Robot("dh", joints, links, convention, gravity))


def rod(mass: float, length: float, com) -> Inertial:
    """A thin uniform rod along x of its link frame."""
    across = mass * length**2 / 12
    return Inertial(mass, com, (mass * 1e-4, across, across, 0.0, 0.0, 0.0))


# ---------------------------------------------------------------------------------------------
# random chains


@pytest.mark.parametrize("seed", range(12))
def test_random_chains_match_pinocchio_and_sampling(seed):
    rng = np.random.default_rng(1000 + seed)
    convention = ("standard", "modified", "urdf")[seed % 3]
    robot = random_chain(rng, n=1 + seed % 4, convention=convention)
    analysis = analyze(robot)
    assert_matches_pinocchio(robot, analysis, rng)
    assert_classes_match_sampling(robot, analysis, rng)


def test_five_joint_prismatic_heavy_chain():
    rng = np.random.default_rng(5)
    robot = random_chain(rng, n=5, convention="modified", p_prismatic=0.6)
    analysis = analyze(robot)
    assert_matches_pinocchio(robot, analysis, rng)
    assert_classes_match_sampling(robot, analysis, rng)


# ---------------------------------------------------------------------------------------------
# structured arms whose classes are known from sampling (zero and constant elements occur)


def structured_arms() -> list[Robot]:
    half = math.pi / 2
    cartesian = dh_robot(
        [(0, -half, 0, 0), (0, -half, 0, -half), (0, 0, 0.1, 0)],
        ["prismatic"] * 3,
        [rod(3, 0.5, (0.1, 0.0, 0.05)), rod(2, 0.4, (0, 0.1, 0)), rod(1, 0.3, (0.05, 0.02, 0.0))],
    )
    planar = dh_robot([(0.5, 0, 0, 0), (0.4, 0, 0, 0)], ["revolute"] * 2,
                      [rod(2, 0.5, (-0.25, 0, 0)), rod(1, 0.4, (-0.2, 0, 0))], gravity=(0.0, -9.81, 0.0))
    # the seed's architecture (alpha1 = 90 deg) made configuration-invariant: link 3's mass centre
    # on the joint-3 axis and Ixx = Iyy; links 2+3 balanced about joint 2 (m2 d2 = -m3 a2); and the
    # second moment of links 2 and 3 about the joint-1 axis that still varies with cos^2(q2)
    # (0.24 kg m^2 here, found by analyzing the arm with I2xx = I2yy) cancelled by I2xx - I2yy
    a2, m2, m3 = 0.4, 2.0, 1.0
    simplified = dh_robot(
        [(0.0, half, 0.4, 0), (a2, 0, 0, 0), (0.3, 0, 0, 0)],
        ["revolute"] * 3,
        [Inertial(4.0, (0, -0.2, 0), (0.05, 0.005, 0.05, 0, 0, 0)),
         Inertial(m2, (-a2 - m3 * a2 / m2, 0, 0), (0.26, 0.02, 0.27, 0, 0, 0)),
         Inertial(m3, (-0.3, 0, 0), (0.01, 0.01, 0.004, 0, 0, 0))],
    )
    # a SCARA-like RRP arm: parallel vertical axes, then a vertical prismatic joint
    scara = dh_robot([(0.35, 0, 0.3, 0), (0.3, math.pi, 0, 0), (0, 0, 0.1, 0)],
                     ["revolute", "revolute", "prismatic"],
                     [rod(5, 0.35, (-0.17, 0, 0)), rod(3, 0.3, (-0.15, 0, 0)), rod(1, 0.2, (0, 0, -0.1))])
    return [cartesian, planar, simplified, scara]


@pytest.mark.parametrize("index", range(4))
def test_structured_arms(index):
    rng = np.random.default_rng(77 + index)
    robot = structured_arms()[index]
    analysis = analyze(robot)
    assert_matches_pinocchio(robot, analysis, rng)
    assert_classes_match_sampling(robot, analysis, rng)


def test_structured_classes_that_must_occur():
    cartesian, planar, simplified, scara = (analyze(r) for r in structured_arms())
    assert cartesian.coriolis_vanishes
    assert {e.classification for e in cartesian.elements} <= {"zero", "constant"}
    # two parallel revolute axes never give a zero coupling (seed Section III)
    assert planar.element(2, 1).classification == "varying"
    assert planar.element(2, 2).classification == "constant"
    assert simplified.coriolis_vanishes and simplified.element(2, 1).classification == "zero"
    assert scara.element(3, 1).classification == "zero"
    assert scara.element(3, 3).classification == "constant"


# ---------------------------------------------------------------------------------------------
# built-in arms and real robot descriptions


def builtin_names() -> list[str]:
    try:
        from dynsimp import models

        return models.names()
    except Exception:  # the built-in models are written in parallel
        return []


@pytest.mark.parametrize("name", builtin_names() or ["<none>"])
def test_builtin_arms(name):
    if name == "<none>":
        pytest.skip("dynsimp.models has no built-in arms yet")
    from dynsimp import models

    robot = models.get(name)
    analysis = analyze(robot)
    exact = snapped_robot(robot, analysis.snapped)
    rng = np.random.default_rng(3)
    assert_matches_pinocchio(exact, analysis, rng)
    assert_classes_match_sampling(exact, analysis, rng)


def robots_dir() -> Path | None:
    found = glob.glob(sys.prefix + "/**/share/example-robot-data/robots", recursive=True)
    return Path(found[0]) if found else None


URDFS = [
    ("ur_description/urdf/ur5_robot.urdf", None),
    ("panda_description/urdf/panda.urdf", "panda_hand"),
    ("so_arm_description/urdf/so100.urdf", None),
]


@pytest.mark.parametrize(("relative", "tip"), URDFS, ids=["ur5", "panda", "so100"])
def test_example_robot_data(relative, tip):
    try:
        from dynsimp.io.urdf import load_urdf
    except ImportError:
        pytest.skip("dynsimp.io.urdf is not importable yet")
    root = robots_dir()
    if root is None or not (root / relative).exists():
        pytest.skip("example-robot-data is not installed")
    robot = load_urdf(root / relative, tip=tip)
    analysis = analyze(robot)
    rng = np.random.default_rng(11)
    exact = snapped_robot(robot, analysis.snapped)
    assert_matches_pinocchio(exact, analysis, rng, count=4)
    # against the file's own (rounded) numbers the difference is of the order of the rounding
    worst = max((abs(s.value - s.exact) for s in analysis.snapped), default=0.0)
    assert_matches_pinocchio(robot, analysis, rng, count=2, rtol=max(1e-9, 20 * worst))
    assert_classes_match_sampling(exact, analysis, rng)


# ---------------------------------------------------------------------------------------------
# symbolic parameters


def assert_substitution_equals_numeric(robot: Robot, symbolic, rng) -> None:
    numeric = analyze(robot)
    sym = analyze(robot, symbolic)
    assert sym.symbolic, "some parameters should be symbolic"
    M_sym, g_sym = lambdified(sym)
    M_num, g_num = lambdified(numeric)
    for q in random_q(rng, robot, 4):
        M = M_num(q)
        np.testing.assert_allclose(M_sym(q), M, rtol=0, atol=1e-10 * np.abs(np.diag(M)).max())
        np.testing.assert_allclose(g_sym(q), g_num(q), rtol=0, atol=1e-10 * max(np.abs(g_num(q)).max(), 1))
    # a symbolic element can only depend on more joints than its numeric instance
    for key, e in numeric.gim.items():
        assert set(e.depends_on) <= set(sym.gim[key].depends_on)


@pytest.mark.parametrize("seed", range(4))
def test_symbolic_substitution_random(seed):
    rng = np.random.default_rng(200 + seed)
    convention = ("standard", "modified", "urdf", "standard")[seed]
    robot = random_chain(rng, n=3, convention=convention)
    assert_substitution_equals_numeric(robot, "all" if seed < 3 else ["alpha1", "alpha2", "m3", "I2"], rng)


def test_symbolic_substitution_seed_arm():
    from dynsimp import models

    rng = np.random.default_rng(9)
    assert_substitution_equals_numeric(models.saha3(), "all", rng)


def test_symbolic_seed_arm_elements_are_the_textbook_ones():
    """i_33 of the seed arm: link 3's inertia about the joint-3 axis, derived by hand here from
    the parallel-axis theorem (the mass centre sits at c3 + (a3, 0, 0) from O_3)."""
    from dynsimp import models

    a = analyze(models.saha3(), "all")
    m3, a3, c3x, c3y, i3zz = sympy.symbols("m3 a3 c3x c3y I3zz")
    expected = i3zz + m3 * ((a3 + c3x) ** 2 + c3y**2)
    assert sympy.expand(a.element(3, 3).expression - expected) == 0
    assert a.element(3, 3).classification == "constant"
    assert a.element(3, 2).depends_on == (3,)


def test_symbolic_names_and_errors():
    from dynsimp import models

    arm = models.saha3()
    assert resolve_symbolic(arm, "c3, I3xx") == ("c3x", "c3y", "c3z", "I3xx")
    assert "alpha2" in resolve_symbolic(arm, ["alpha2"])
    assert "alpha2" not in resolve_symbolic(arm, "all")
    with pytest.raises(ModelError, match="unknown symbolic parameter 'd7'"):
        analyze(arm, ["d7"])
    with pytest.raises(ModelError):
        analyze(arm, ["theta2"])  # a revolute joint's angle is its variable, not a parameter


# ---------------------------------------------------------------------------------------------
# tolerance, snapping, output formats


def test_sub_tolerance_dependence_is_absent_but_measured():
    rng = np.random.default_rng(4)
    # the simplified seed architecture: link 3's mass centre on the joint-3 axis makes i_32
    # constant; moving it off the axis (across the link) couples i_32 with q3
    simplified = structured_arms()[2]
    m3 = simplified.links[2].inertial
    for off, expect in ((1e-13, "constant"), (1e-5, "varying")):
        robot = simplified.with_inertials([*[lk.inertial for lk in simplified.links[:2]],
                                           Inertial(m3.mass, (m3.com[0], off, m3.com[2]), m3.inertia)])
        e = analyze(robot).element(3, 2)
        assert e.classification == expect
        if expect == "constant":
            assert 0 < e.residual < RELATIVE_TOLERANCE * e.scale
            assert set(e.residual_by_joint) == {3}
            assert e.full_expression.has(sympy.Symbol("q3")) and not e.expression.has(sympy.Symbol("q3"))
        else:
            assert e.depends_on == (3,)
            assert_matches_pinocchio(robot, analyze(robot), rng, count=2)


def test_rounded_right_angles_snap():
    half = 1.5708
    arm = dh_robot([(0.0, half, 0.4, 0), (0.4, 0, 0, 0), (0.3, 0, 0, 0)], ["revolute"] * 3,
                   [structured_arms()[2].links[k].inertial for k in range(3)])
    analysis = analyze(arm)
    assert [s.field for s in analysis.snapped] == ["alpha"]
    assert analysis.snapped[0].step == 6
    assert analysis.coriolis_vanishes  # exactly the simplified design once 1.5708 means pi/2
    assert analysis.element(2, 1).classification == "zero"


def test_json_output_schema_and_parse():
    from dynsimp import models

    arm = models.saha3()
    analysis = analyze(arm, ["m2", "c3", "a2"])
    data = json.loads(json.dumps(analysis.to_dict()))
    assert list(data) == ["robot", "dof", "joints", "gim", "gravity", "coriolis_vanishes"]
    assert data["dof"] == 3 and [j["index"] for j in data["joints"]] == [1, 2, 3]
    assert [(e["row"], e["col"]) for e in data["gim"]] == [(1, 1), (2, 1), (2, 2), (3, 1), (3, 2), (3, 3)]
    assert all(set(e) == {"row", "col", "class", "depends_on", "expression", "latex"} for e in data["gim"])
    assert all(set(e) == {"joint", "class", "depends_on", "expression", "latex"} for e in data["gravity"])
    names = {s: sympy.Symbol(s) for s in ["q1", "q2", "q3", *analysis.symbolic]}
    for e in data["gim"]:
        parsed = sympy.sympify(e["expression"], locals=names)
        assert sympy.simplify(parsed - analysis.element(e["row"], e["col"]).expression) == 0
        assert parsed.free_symbols <= set(names.values())


def test_cli_command_outputs(capsys):
    assert analyze_command("saha3", None, "m3,c3", as_json=True, as_latex=False) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["robot"] == "saha3" and len(data["gim"]) == 6
    assert analyze_command("saha3", None, None, as_json=False, as_latex=True) == 0
    assert capsys.readouterr().out.startswith("\\begin{aligned}")
    assert analyze_command("saha3", None, None, as_json=False, as_latex=False) == 0
    assert "i_33" in capsys.readouterr().out
    with pytest.raises(ModelError):
        analyze_command("no-such-model.urdf", None, None, as_json=True, as_latex=False)


def test_renderers():
    from dynsimp import models

    analysis = analyze(models.saha3(), "m3")
    assert analysis._repr_latex_().startswith("$$\\begin{aligned}")
    assert "m_{3}" in analysis.element(3, 3).latex and "\\theta_{3}" in analysis.element(2, 2).latex
    from rich.console import Console

    console = Console(record=True, width=120)
    console.print(analysis.to_table())
    assert "coriolis" in console.export_text().lower()
    assert "3x3 GIM" in repr(analysis)
