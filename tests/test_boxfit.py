"""Counterweight boxes inside their envelopes (issue 15): the corners of every written box.

References, each independent of the code: a uniform box's inertia in closed form
(``m (b^2 + c^2) / 12`` about its own axes, moved by the parallel-axis theorem), its eight corners
``p + R (+-a/2, +-b/2, +-c/2)`` and the envelope's own inequality (``|R^T (x - c) / s| <= 1`` for
an ellipsoid, ``|R^T (x - c)| <= size / 2`` for a box), all written here; the written box is read
from the URDF file (its fixed joint's pose and its visual's size).
"""

from __future__ import annotations

import numpy as np
import pytest

import dynsimp
from dynsimp import models
from dynsimp.model import Envelope, Origin
from dynsimp.synthesis import boxfit
from dynsimp.synthesis.limits import Limits, violations
from urdf_boxes import SIGNS, rotation, written_boxes

CONF = 300


def box_parameters(m: float, sides, R: np.ndarray, p) -> np.ndarray:
    """(m, m p, I about the origin) of a uniform box: closed-form central inertia, parallel axis."""
    a, b, c = sides
    p = np.asarray(p, dtype=float)
    central = R @ np.diag([m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12]) @ R.T
    I = central + m * (p @ p * np.eye(3) - np.outer(p, p))
    return np.array([m, *(m * p), I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])


def inside_ellipsoid(points: np.ndarray, semi, centre, R: np.ndarray | None = None) -> np.ndarray:
    local = (np.asarray(points) - np.asarray(centre)) @ (np.eye(3) if R is None else R)
    return np.sum((local / np.asarray(semi)) ** 2, axis=1) <= 1 + 1e-9


def mean_inside_ellipsoid(phi: np.ndarray, semi, centre) -> bool:
    """The moment bound (Wensing): the mass-weighted mean of |(x - c) / s|^2 is at most 1, by hand:
    E|x_i - c_i|^2 = Sigma_ii / m - 2 c_i h_i / m + c_i^2 with Sigma = tr(I)/2 - I."""
    m, h = phi[0], phi[1:4]
    I = np.array([[phi[4], phi[7], phi[8]], [phi[7], phi[5], phi[9]], [phi[8], phi[9], phi[6]]])
    sigma = np.trace(I) / 2 * np.eye(3) - I
    c = np.asarray(centre)
    mean = np.diag(sigma) / m - 2 * c * h / m + c * c
    return float(np.sum(mean / np.asarray(semi) ** 2)) <= 1.0


def test_corners_of_a_turned_box_and_a_box_the_moment_bound_accepts_that_sticks_out():
    R = rotation(0.3, -0.7, 1.1)
    sides, centre = (0.08, 0.05, 0.12), np.array([0.25, -0.04, 0.03])
    phi = box_parameters(3.0, sides, R, centre)
    corners = centre + (SIGNS * np.asarray(sides) / 2) @ R.T
    found = boxfit.box_corners(phi)
    assert np.abs(np.sort(found, axis=0) - np.sort(corners, axis=0)).max() < 1e-12
    # a sphere around the origin through which the box's centre shows but its far corners do not
    radius = float(np.linalg.norm(corners, axis=1).max()) * 0.97
    room = Envelope("sphere", (radius,))
    assert mean_inside_ellipsoid(phi, (radius,) * 3, (0, 0, 0))  # what the old bound accepted
    assert not inside_ellipsoid(corners, (radius,) * 3, (0, 0, 0)).all()
    assert not boxfit.fits(phi, room)
    assert boxfit.corner_scale(phi, room) == pytest.approx(1 / 0.97)
    # the verification's limits check says so for a counterweight (and accepts it in a larger room)
    original = np.zeros((1, 10))
    broken = violations(original, phi[None], phi[None], np.array([True]), (room,), Limits(density=None), 1.0)
    assert any("sticks out" in text for text in broken)
    larger = Envelope("sphere", (radius / 0.96,))
    assert inside_ellipsoid(corners, (radius / 0.96,) * 3, (0, 0, 0)).all()
    assert violations(original, phi[None], phi[None], np.array([True]), (larger,), Limits(density=None), 1.0) == []


def test_the_corner_condition_is_sufficient_on_bodies_it_accepts():
    """Every body the LMIs accept (at any references) has its box inside: random boxes in a turned
    box envelope, the LMIs evaluated at each, the corners of those accepted checked here."""
    rng = np.random.default_rng(5)
    env = Envelope("box", (0.3, 0.2, 0.15), Origin((0.1, 0.0, 0.05), (0.2, 0.0, 0.4)))
    R_env = rotation(0.2, 0.0, 0.4)
    accepted = 0
    for _ in range(200):
        R = rotation(*rng.uniform(-np.pi, np.pi, 3))
        sides = rng.uniform(0.005, 0.08, 3)
        centre = env.centre + R_env @ (rng.uniform(-0.5, 0.5, 3) * np.array([0.3, 0.2, 0.15]))
        phi = box_parameters(rng.uniform(0.1, 5.0), sides, R, centre)
        # the references the program would take (at the body), moved at random: any must be safe
        point, splits = boxfit.references(phi, env)
        reference = (point + rng.uniform(-0.01, 0.01, 3), [min(max(s + rng.uniform(-0.1, 0.1), 0.01), 0.99)
                                                           for s in splits])  # fmt: skip
        # the linear maps a program is given, at this body
        ok = all(np.linalg.eigvalsh(B @ phi).min() >= -1e-12 for B in boxfit.box_blocks(env, reference, 1.0))
        if ok:
            accepted += 1
            corners = centre + (SIGNS * sides / 2) @ R.T
            local = (corners - env.centre) @ R_env
            assert (np.abs(local) <= np.array([0.3, 0.2, 0.15]) / 2 + 1e-9).all()
    assert accepted >= 20, accepted  # the check saw bodies the condition accepts


def env_forms(env: Envelope) -> list:
    from dynsimp.synthesis.envelopes import quadrics

    return quadrics(env)


def test_written_counterweight_box_lies_in_its_envelope_and_a_sticking_out_one_is_never_verified(tmp_path, monkeypatch):
    arm = models.planar2r()
    # the forearm's counterweight must sit behind the elbow, at the envelope's tip: with 10 cm
    # more room a steel cube fits there
    result = dynsimp.simplify(arm, "invariant", freedom="counterweights", configurations=CONF, envelope_margin=0.1,
                              fixes=False)  # fmt: skip
    assert result.feasible, result.reason
    path = tmp_path / "cw.urdf"
    result.save(path)
    boxes = written_boxes(path, arm)
    assert boxes
    for k, corners in boxes.items():
        env = result.envelopes[k]
        assert env.kind == "ellipsoid"
        assert inside_ellipsoid(corners, env.size, env.origin.xyz, rotation(*env.origin.rpy)).all()
    # without the corner condition (the program as it was) the design of 2 cm more room is a 2.7 kg
    # cube whose corners stick out although its moments meet the envelope bound; the verification
    # reports it, never "verified"
    monkeypatch.setattr(boxfit, "fit_counterweights", lambda *args, **kwargs: (args[6], args[2]))
    old = dynsimp.simplify(arm, "invariant", freedom="counterweights", configurations=CONF, envelope_margin=0.02,
                           fixes=False)  # fmt: skip
    assert not old.feasible and "sticks out" in old.reason
    [cw] = old.counterweights
    env = old.envelopes[cw.link - 1]
    corners = np.asarray(cw.position) + (SIGNS * np.asarray(cw.size) / 2) @ rotation(*cw.rpy).T
    assert not inside_ellipsoid(corners, env.size, env.origin.xyz).all()
    monkeypatch.undo()
    # with it, no design with 2 cm (a steel cube of the first moment needed does not fit there):
    # infeasible, and the room it needs is a proved fix
    now = dynsimp.simplify(arm, "invariant", freedom="counterweights", configurations=CONF, envelope_margin=0.02,
                           fixes="room")
    assert not now.feasible
    assert any(fix["feasible"] and fix["kind"] == "room" for fix in now.fixes), now.fixes


def test_a_counterweight_without_a_density_limit_is_a_body_of_finite_thickness():
    """With the density lifted nothing bounds a counterweight's thinness but realizability, and
    the cone's edge is a rod or a plate: the Panda's balanced counterweights, density and added
    mass lifted, were a 1,147 kg counterweight on link 2 of about 10 um thickness. The program
    holds each counterweight to ``J >= margin m diag(L^2, L^2, L^2, 1)``; then its box's sides,
    ``sqrt(12 s_i / m)`` of its central second moments, are at least about ``sqrt(12 margin) L``
    (``Sigma_c >= margin m L^2 I - h h^T margin / ((1 - margin) m)``, Schur's complement), checked
    here from the written box of every design found (or there is none)."""
    from dynsimp.synthesis.requirements import reach
    from dynsimp.synthesis.solution import REALIZABILITY_MARGIN
    from robot_data import erd_path

    robot = dynsimp.load(erd_path("panda_description/urdf/panda.urdf"), tip="panda_link7")
    result = dynsimp.simplify(robot, "balanced", freedom="counterweights", density=None, max_added_mass=None,
                              configurations=CONF, fixes=False)  # fmt: skip
    L = reach(robot)
    for cw in result.counterweights if result.feasible else ():
        offset = float(np.linalg.norm(cw.position))  # |h| / m: the Schur term's share
        floor = max(REALIZABILITY_MARGIN * (L**2 - offset**2 / (1 - REALIZABILITY_MARGIN)), 0.0)
        assert min(cw.size) >= 0.99 * np.sqrt(12 * floor), (cw.link, cw.size)
    # the lines above ran on a design, or the verdict says why none is real
    assert result.feasible or result.reason


def test_the_best_split_is_the_minimum_of_the_s_lemma_size():
    """The split of the S-lemma condition (``lambda_max(A / lambda + b b^T / (1 - lambda))``, convex
    in ``lambda``) against SciPy's bounded scalar minimization of the same function written here,
    on random ellipsoids and offsets; and E_c said to fit does (its value is a true one)."""
    from scipy.optimize import minimize_scalar

    rng = np.random.default_rng(3)
    for _ in range(100):
        r = int(rng.integers(2, 4))
        V, X, d = rng.normal(size=(3, r)), rng.normal(size=(3, 3)), rng.normal(size=3) * 0.3
        M = 0.01 * X @ X.T
        A, b = V.T @ M @ V, V.T @ d

        def size(lam: float, A=A, b=b) -> float:
            return float(np.linalg.eigvalsh(A / lam + np.outer(b, b) / (1 - lam)).max())

        best = minimize_scalar(size, bounds=(1e-3, 1 - 1e-3), method="bounded", options={"xatol": 1e-10}).fun
        lam, value = boxfit._split(V, M, d)
        assert value == pytest.approx(size(lam), rel=1e-12)  # the value is that of its split
        assert best * (1 - 1e-12) <= value <= best * (1 + 1e-6)
