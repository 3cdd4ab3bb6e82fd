"""The numeric dynamics engine against Pinocchio and against its own defining properties.

Expected values come from an independent engine (Pinocchio, through ``pin_reference.pin_model``
or its own URDF parser), from an independent textbook formulation (``robot_data``: Jacobians at
the mass centres) or from finite differences; never from dynsimp itself.

Agreement is measured norm-wise: ``|actual - expected| <= RTOL * max(|expected|, FLOOR)``, so a
quantity that is zero in the reference is compared with an absolute tolerance ``RTOL * FLOOR``.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import xml.etree.ElementTree as ET
import zlib

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import dynsimp
from dynsimp import models
from dynsimp.model import Robot
from pin_reference import PinReference, pin_model
from random_robots import CONVENTIONS, MAX_DOF, random_robot, random_state
from robot_data import erd_path, reference_gim, reference_gravity

RTOL = 1e-9  # the agreement with Pinocchio
FLOOR = 1e-3  # so the absolute tolerance on a zero reference is 1e-12 (N m, N, rad/s^2)
N_RANDOM_CHAINS = 240
STATES_PER_CHAIN = 4


def relative_error(actual, expected, floor: float = FLOOR) -> float:
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, f"shape {actual.shape} != expected {expected.shape}"
    return float(np.linalg.norm(actual - expected) / max(np.linalg.norm(expected), floor))


def assert_close(actual, expected, what: str, rtol: float = RTOL, floor: float = FLOOR) -> float:
    """Norm-wise relative agreement; returns the error so callers can report the worst one."""
    error = relative_error(actual, expected, floor)
    assert error <= rtol, f"{what}: relative error {error:.3g} > {rtol:g}\nactual={actual}\nexpected={expected}"
    return error


class PinEngine(PinReference):
    """Pinocchio's answers for any Pinocchio model (a URDF model or one built from a Robot).

    ``C(q, qd) qd`` comes from Pinocchio's Coriolis matrix, not from ``nle - g``, so a large
    gravity term does not eat the digits of a small convective term.
    """

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self.data = model.createData()

    @classmethod
    def of(cls, robot: Robot) -> PinEngine:
        return cls(pin_model(robot))

    def coriolis_torques(self, q, qd):
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        return pin.computeCoriolisMatrix(self.model, self.data, q, qd) @ qd

    def kinetic_energy(self, q, qd) -> float:
        return float(pin.computeKineticEnergy(self.model, self.data, np.asarray(q, float), np.asarray(qd, float)))

    def potential_energy(self, q) -> float:
        return float(pin.computePotentialEnergy(self.model, self.data, np.asarray(q, dtype=float)))


def compare_with_pinocchio(robot: Robot, ref: PinEngine, q, qd, x) -> dict[str, float]:
    """Check GIM, inverse and forward dynamics, ``C qd`` and gravity at each state (rows of the
    arrays); ``x`` serves as accelerations for inverse and torques for forward dynamics."""
    worst: dict[str, float] = {}

    def check(what: str, actual, expected) -> None:
        worst[what] = max(worst.get(what, 0.0), assert_close(actual, expected, f"{robot.name} {what}"))

    for qs, qds, xs in zip(np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(x), strict=True):
        check("GIM", dynsimp.gim(robot, qs), ref.gim(qs))
        check("inverse dynamics", dynsimp.inverse_dynamics(robot, qs, qds, xs), ref.rnea(qs, qds, xs))
        check("forward dynamics", dynsimp.forward_dynamics(robot, qs, qds, xs), ref.aba(qs, qds, xs))
        check("C qd", dynsimp.coriolis_matrix(robot, qs, qds) @ qds, ref.coriolis_torques(qs, qds))
        check("gravity", dynsimp.gravity_torques(robot, qs), ref.gravity(qs))
    return worst


def chain(seed: int, n: int | None = None) -> tuple[Robot, np.random.Generator]:
    """The random chain of a seed; conventions cycle so that all three are equally tested."""
    rng = np.random.default_rng([20240917, seed])
    return random_robot(rng, n=n, convention=CONVENTIONS[seed % len(CONVENTIONS)]), rng


# ---------------------------------------------------------------------------------------------
# against Pinocchio


@pytest.mark.parametrize("seed", range(N_RANDOM_CHAINS))
def test_random_chain_matches_pinocchio(seed: int) -> None:
    robot, rng = chain(seed)
    q, qd, x = random_state(rng, robot, count=STATES_PER_CHAIN)
    compare_with_pinocchio(robot, PinEngine.of(robot), q, qd, x)
    # a second, textbook route for the configuration-only terms (Jacobians at the mass centres)
    assert_close(dynsimp.gim(robot, q[0]), reference_gim(robot, q[0]), "GIM vs Jacobian formulation")
    assert_close(dynsimp.gravity_torques(robot, q[0]), reference_gravity(robot, q[0]), "gravity vs Jacobians")


def test_random_chains_cover_the_model_space() -> None:
    """The chains above exercise every feature the generator promises (else the test is weak)."""
    robots = [chain(seed)[0] for seed in range(N_RANDOM_CHAINS)]
    assert {r.dof for r in robots} == set(range(1, MAX_DOF + 1))
    assert {r.convention for r in robots} == set(CONVENTIONS)
    kinds = {t for r in robots for t in r.joint_types}
    assert kinds == {"revolute", "prismatic"}
    assert any(lk.inertial.is_massless for r in robots for lk in r.links[:-1])
    assert not any(r.links[-1].inertial.is_massless for r in robots)
    assert any(j.armature > 0 for r in robots for j in r.joints)
    assert any(r.gravity != (0.0, 0.0, -9.81) for r in robots)
    assert any(not r.base.is_identity for r in robots)


BUILTIN_ARMS = ("saha3", "planar2r", "puma560", "stanford", "scara")


def builtin(name: str) -> Robot:
    if name not in models.names():
        pytest.skip(f"built-in model {name!r} is not shipped yet")
    return models.get(name)


@pytest.mark.parametrize("name", BUILTIN_ARMS)
def test_builtin_arm_matches_pinocchio(name: str) -> None:
    robot = builtin(name)
    rng = np.random.default_rng(zlib.crc32(name.encode()))  # str hash() changes per process
    q, qd, x = random_state(rng, robot, count=20)
    compare_with_pinocchio(robot, PinEngine.of(robot), q, qd, x)


# (case id, file under example-robot-data's robots/, tip for dynsimp, joints Pinocchio locks at 0)
URDF_CASES = [
    ("panda", "panda_description/urdf/panda.urdf", "panda_hand", ("panda_finger_joint1", "panda_finger_joint2")),
    ("ur5", "ur_description/urdf/ur5_robot.urdf", "tool0", ()),
    # Z1 is a chain whose last joint opens the gripper: once with it, once locked at 0
    ("z1", "z1_description/urdf/z1.urdf", None, ()),
    ("z1-gripper-locked", "z1_description/urdf/z1.urdf", "gripperStator", ("jointGripper",)),
    # SO-100 likewise ends with its jaw joint, named "gripper" like the link it moves from
    ("so100", "so_arm_description/urdf/so100.urdf", None, ()),
    ("so100-jaw-locked", "so_arm_description/urdf/so100.urdf", "gripper", ("gripper",)),
]
URDF_DOF = {"panda": 7, "ur5": 6, "z1": 7, "z1-gripper-locked": 6, "so100": 6, "so100-jaw-locked": 5}


def require_urdf_loader() -> None:
    if importlib.util.find_spec("dynsimp.io.urdf") is None:
        pytest.skip("dynsimp.io.urdf (the URDF loader) is not written yet")


def pinocchio_urdf_model(path, locked: tuple[str, ...]) -> pin.Model:
    """Pinocchio's own model of a URDF, with the ``locked`` joints fixed at 0 by model reduction."""
    tree = ET.parse(path)
    link_names = {link.get("name") for link in tree.getroot().iter("link")}
    clashing = {name for name in locked if name in link_names}
    if clashing:
        # buildReducedModel finds a joint's frame by name and fails when a link has the same name
        # (SO-100's "gripper"): rename such locked joints; nothing else refers to them by name
        for joint in tree.getroot().iter("joint"):
            if joint.get("name") in clashing:
                joint.set("name", joint.get("name") + "_locked_joint")
        locked = tuple(name + "_locked_joint" if name in clashing else name for name in locked)
        model = pin.buildModelFromXML(ET.tostring(tree.getroot(), encoding="unicode"))
    else:
        model = pin.buildModelFromUrdf(str(path))
    if locked:
        ids = [model.getJointId(name) for name in locked]
        assert all(i < model.njoints for i in ids), f"no joint {locked} in {path}"
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return model


@pytest.mark.parametrize(("case", "relpath", "tip", "locked"), URDF_CASES, ids=[c[0] for c in URDF_CASES])
def test_urdf_robot_matches_pinocchio(case: str, relpath: str, tip: str | None, locked: tuple[str, ...]) -> None:
    require_urdf_loader()
    path = erd_path(relpath)
    robot = dynsimp.load(path, tip=tip)
    model = pinocchio_urdf_model(path, locked)
    assert model.nq == model.nv == robot.dof == URDF_DOF[case]
    # the same joints in the same order, root to tip
    assert list(robot.joint_names) == list(model.names)[1:]
    rng = np.random.default_rng(zlib.crc32(case.encode()))
    q, qd, x = random_state(rng, robot, count=10)
    compare_with_pinocchio(robot, PinEngine(model), q, qd, x)


# ---------------------------------------------------------------------------------------------
# batches


BATCH_FUNCTIONS = {
    "gim": lambda r, q, qd, x: dynsimp.gim(r, q),
    "inverse_dynamics": lambda r, q, qd, x: dynsimp.inverse_dynamics(r, q, qd, x),
    "forward_dynamics": lambda r, q, qd, x: dynsimp.forward_dynamics(r, q, qd, x),
    "coriolis_matrix": lambda r, q, qd, x: dynsimp.coriolis_matrix(r, q, qd),
    "gravity_torques": lambda r, q, qd, x: dynsimp.gravity_torques(r, q),
    "gim_derivatives": lambda r, q, qd, x: dynsimp.gim_derivatives(r, q),
    "kinetic_energy": lambda r, q, qd, x: dynsimp.kinetic_energy(r, q, qd),
    "potential_energy": lambda r, q, qd, x: dynsimp.potential_energy(r, q),
}


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("function", BATCH_FUNCTIONS)
def test_batch_equals_single_calls(function: str, seed: int) -> None:
    # 150 states: more than two of the kernels' parallel chunks of 64, the last one partial
    robot, rng = chain(seed)
    q, qd, x = random_state(rng, robot, count=150)
    call = BATCH_FUNCTIONS[function]
    batch = np.asarray(call(robot, q, qd, x))
    singles = np.array([call(robot, q[s], qd[s], x[s]) for s in range(len(q))])
    assert batch.shape == singles.shape
    assert singles.shape[1:] == np.shape(call(robot, q[0], qd[0], x[0]))
    # the same compiled code runs per state, so anything beyond rounding is a bug
    np.testing.assert_allclose(batch, singles, rtol=1e-13, atol=1e-13 * max(1.0, np.abs(singles).max()))
    one = np.asarray(call(robot, q[:1], qd[:1], x[:1]))  # a batch of one keeps its batch axis
    assert one.shape == (1, *singles.shape[1:])


@pytest.mark.parametrize("pattern", ["PRRRPRRRR", "RPRPRRPRR", "RRRRPRRRP"])
def test_lane_kernels_match_pinocchio_for_each_joint_type_pattern(pattern: str) -> None:
    """The lane kernels run a separate loop over the lanes for each joint type and place (the tip
    or not; the GIM carries each wrench up to four joints a pass, selecting the projection per
    joint type): joint type patterns that put a prismatic joint first, last, and at each place
    of a pass of four, on a batch of two chunks (the second partial), against Pinocchio."""
    rng = np.random.default_rng([20261221, zlib.crc32(pattern.encode())])
    base = random_robot(rng, n=len(pattern), convention="urdf")
    kinds = {"P": "prismatic", "R": "revolute"}
    joints = tuple(dataclasses.replace(j, type=kinds[t]) for j, t in zip(base.joints, pattern, strict=True))
    robot = base.replace(joints=joints)
    assert "".join(j.type[0].upper() for j in robot.joints) == pattern
    q, qd, x = random_state(rng, robot, count=70)
    ref = PinEngine.of(robot)
    M = dynsimp.gim(robot, q)
    tau = dynsimp.inverse_dynamics(robot, q, qd, x)
    qdd = dynsimp.forward_dynamics(robot, q, qd, x)
    for s in (0, 1, 37, 63, 64, 69):  # both chunks, the first and last lanes of each
        assert_close(M[s], ref.gim(q[s]), f"{pattern} GIM, state {s}")
        assert_close(tau[s], ref.rnea(q[s], qd[s], x[s]), f"{pattern} inverse dynamics, state {s}")
        assert_close(qdd[s], ref.aba(q[s], qd[s], x[s]), f"{pattern} forward dynamics, state {s}")


@pytest.mark.parametrize("function", BATCH_FUNCTIONS)
def test_strided_and_fortran_inputs_give_the_same_results(function: str) -> None:
    """Views a user may pass (a column slice, Fortran order, one row of either) are read correctly."""
    robot, rng = chain(3, n=5)
    q, qd, x = random_state(rng, robot, count=70)
    call = BATCH_FUNCTIONS[function]
    expected = np.asarray(call(robot, q, qd, x))
    expected_row = np.asarray(call(robot, q[5].copy(), qd[5].copy(), x[5].copy()))

    def strided(a: np.ndarray) -> np.ndarray:
        wide = np.zeros((a.shape[0], 2 * a.shape[1]))
        wide[:, ::2] = a
        return wide[:, ::2]

    for layout in (strided, np.asfortranarray):
        views = [layout(a) for a in (q, qd, x)]
        np.testing.assert_array_equal(call(robot, *views), expected)
        # the same data through the same code path: bit for bit
        np.testing.assert_array_equal(call(robot, *(v[5] for v in views)), expected_row)


# ---------------------------------------------------------------------------------------------
# properties


PROPERTY_SEEDS = range(1000, 1024)


@pytest.mark.parametrize("seed", PROPERTY_SEEDS)
def test_gim_is_symmetric_positive_definite(seed: int) -> None:
    robot, rng = chain(seed)
    M = dynsimp.gim(robot, random_state(rng, robot, count=8)[0])
    np.testing.assert_allclose(M, np.swapaxes(M, 1, 2), rtol=0, atol=1e-14 * np.abs(M).max())
    assert np.linalg.eigvalsh(M).min() > 0.0
    np.linalg.cholesky(M)  # raises LinAlgError if not positive definite


@pytest.mark.parametrize("seed", PROPERTY_SEEDS)
def test_inverse_dynamics_undoes_forward_dynamics(seed: int) -> None:
    robot, rng = chain(seed)
    q, qd, tau = random_state(rng, robot, count=8)
    for qs, qds, taus in zip(q, qd, tau, strict=True):
        qdd = dynsimp.forward_dynamics(robot, qs, qds, taus)
        assert_close(dynsimp.inverse_dynamics(robot, qs, qds, qdd), taus, "ID(FD(tau))")
        tau_back = dynsimp.inverse_dynamics(robot, qs, qds, taus)  # taus read as accelerations
        assert_close(dynsimp.forward_dynamics(robot, qs, qds, tau_back), taus, "FD(ID(qdd))")


def skew_defect(gim_rate: np.ndarray, C: np.ndarray) -> float:
    """``|N + N^T| / (|dM/dt| + 2|C|)`` for ``N = dM/dt - 2C``: zero iff N is skew-symmetric."""
    N = gim_rate - 2.0 * C
    return float(np.linalg.norm(N + N.T) / max(np.linalg.norm(gim_rate) + 2.0 * np.linalg.norm(C), FLOOR))


@pytest.mark.parametrize("seed", PROPERTY_SEEDS)
def test_gim_rate_minus_twice_coriolis_is_skew_pinocchio_rate(seed: int) -> None:
    robot, rng = chain(seed)
    ref = PinEngine.of(robot)
    q, qd, _ = random_state(rng, robot, count=4)
    for qs, qds in zip(q, qd, strict=True):
        C = dynsimp.coriolis_matrix(robot, qs, qds)
        assert skew_defect(ref.gim_rate(qs, qds), C) <= RTOL


@pytest.mark.parametrize("seed", PROPERTY_SEEDS)
def test_gim_rate_minus_twice_coriolis_is_skew_finite_differences(seed: int) -> None:
    robot, rng = chain(seed)
    q, qd, _ = random_state(rng, robot, count=4)
    h = 1e-6  # central differences: truncation ~h^2, rounding ~1e-16/h, both far below the bound
    for qs, qds in zip(q, qd, strict=True):
        M_plus, M_minus = dynsimp.gim(robot, np.stack([qs + h * qds, qs - h * qds]))
        rate = (M_plus - M_minus) / (2.0 * h)
        assert skew_defect(rate, dynsimp.coriolis_matrix(robot, qs, qds)) <= 1e-7


@pytest.mark.parametrize("seed", PROPERTY_SEEDS)
def test_gim_derivatives_match_finite_differences(seed: int) -> None:
    robot, rng = chain(seed)
    n, h = robot.dof, 1e-6
    for qs in random_state(rng, robot, count=3)[0]:
        steps = h * np.eye(n)
        M_plus, M_minus = dynsimp.gim(robot, qs + steps), dynsimp.gim(robot, qs - steps)
        assert_close(dynsimp.gim_derivatives(robot, qs), (M_plus - M_minus) / (2.0 * h), "dM/dq", rtol=1e-7)


@pytest.mark.parametrize("seed", PROPERTY_SEEDS)
def test_potential_energy_gradient_is_gravity(seed: int) -> None:
    robot, rng = chain(seed)
    n, h = robot.dof, 1e-6
    for qs in random_state(rng, robot, count=3)[0]:
        steps = h * np.eye(n)
        gradient = (dynsimp.potential_energy(robot, qs + steps) - dynsimp.potential_energy(robot, qs - steps)) / (2 * h)
        # rounding of V (~1e-16 |V| / h) sets the floor; V is tens of joules at most here
        assert_close(dynsimp.gravity_torques(robot, qs), gradient, "dV/dq", rtol=1e-7, floor=1.0)


@pytest.mark.parametrize("seed", PROPERTY_SEEDS)
def test_energies_match_pinocchio(seed: int) -> None:
    robot, rng = chain(seed)
    armature = np.array([j.armature for j in robot.joints])
    # the rotors' energy is added by hand: Pinocchio 4.1's computeKineticEnergy leaves out the
    # armature of JointModelRevoluteUnaligned joints (but not of prismatic ones), so it gets none
    ref = PinEngine.of(with_armature(robot, np.zeros(robot.dof)))
    q, qd, _ = random_state(rng, robot, count=4)
    for qs, qds in zip(q, qd, strict=True):
        rotor = 0.5 * float(armature @ qds**2)
        assert_close(dynsimp.kinetic_energy(robot, qs, qds), ref.kinetic_energy(qs, qds) + rotor, "kinetic energy")
        assert_close(dynsimp.potential_energy(robot, qs), ref.potential_energy(qs), "potential energy")


def with_armature(robot: Robot, values) -> Robot:
    joints = tuple(dataclasses.replace(j, armature=float(a)) for j, a in zip(robot.joints, values, strict=True))
    return robot.replace(joints=joints)


def energy_robots() -> list[tuple[str, Robot]]:
    urdf6, _ = chain(7, n=6)
    return [
        ("planar2r", models.planar2r()),
        ("saha3", models.saha3()),
        ("random-urdf-6-armature", with_armature(urdf6, np.linspace(0.01, 0.05, 6))),
        ("random-standard-5", chain(11, n=5)[0]),
        ("random-modified-4", chain(5, n=4)[0]),
    ]


@pytest.mark.parametrize(("name", "robot"), energy_robots(), ids=[name for name, _ in energy_robots()])
def test_energy_is_conserved_in_a_free_swing(name: str, robot: Robot) -> None:
    """tau = 0 with gravity: a high-accuracy integration of forward dynamics keeps T + V."""
    n = robot.dof
    rng = np.random.default_rng(3)
    q0, qd0 = rng.uniform(-1.0, 1.0, n), rng.uniform(-1.0, 1.0, n)
    zero = np.zeros(n)

    def rate(_t: float, y: np.ndarray) -> np.ndarray:
        return np.concatenate([y[n:], dynsimp.forward_dynamics(robot, y[:n], y[n:], zero)])

    sol = solve_ivp(rate, (0.0, 2.0), np.concatenate([q0, qd0]), method="DOP853", rtol=1e-11, atol=1e-12)
    assert sol.success, sol.message
    q, qd = sol.y[:n].T, sol.y[n:].T
    kinetic = dynsimp.kinetic_energy(robot, q, qd)
    energy = kinetic + dynsimp.potential_energy(robot, q)
    # relative to the kinetic energy reached: T + V has an arbitrary zero, T does not
    drift = np.abs(energy - energy[0]).max() / kinetic.max()
    assert kinetic.max() > 0 and np.ptp(kinetic) > 1e-3 * kinetic.max()  # it really swung
    assert drift < 1e-7, f"{name}: energy drift {drift:.3g}"


# ---------------------------------------------------------------------------------------------
# bad input


def _bad_shape_cases() -> list:
    n = 3
    good, batch = np.zeros(n), np.zeros((5, n))
    cases = [
        ("gim", (np.zeros(n + 1),)),
        ("gim", (np.zeros((2, 2, n)),)),
        ("gim", (0.5,)),
        ("gim", (np.zeros((n, 1)),)),
        ("gravity_torques", (np.zeros((5, n - 1)),)),
        ("gim_derivatives", (np.zeros(n - 1),)),
        ("potential_energy", (np.zeros(n + 1),)),
        ("inverse_dynamics", (good, np.zeros(n + 1), good)),
        ("inverse_dynamics", (batch, batch, np.zeros((6, n)))),
        ("forward_dynamics", (good, good, np.zeros((1, n)))),
        ("forward_dynamics", (batch, good, batch)),
        ("coriolis_matrix", (good, batch)),
        ("kinetic_energy", (np.zeros(n + 1), np.zeros(n + 1))),
        ("kinetic_energy", (good, np.zeros(n + 1))),
        ("kinetic_energy", (good, batch)),
        ("kinetic_energy", (batch, good)),
    ]
    return cases


@pytest.mark.parametrize(("function", "args"), _bad_shape_cases())
def test_bad_shapes_raise_value_error(function: str, args: tuple) -> None:
    robot = models.saha3()
    assert robot.dof == 3
    # the message names the argument and its shape
    with pytest.raises(ValueError, match=r"\b(q|qd|qdd|tau) has shape"):
        getattr(dynsimp, function)(robot, *args)


def test_functions_accept_lists_and_integers() -> None:
    robot = models.planar2r()
    expected = dynsimp.gim(robot, np.array([0.0, 1.0]))
    np.testing.assert_array_equal(dynsimp.gim(robot, [0, 1]), expected)
    assert math.isfinite(dynsimp.potential_energy(robot, [0, 1]))
