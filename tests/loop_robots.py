"""Random closed-loop arms for cross-checks: a planar parallelogram or four-bar drive (upper arm,
forearm with a rear extension, crank, coupler), in a random plane, optionally on a yawing column.

The reference configuration is constructed assembled: the upper arm, forearm and crank angles are
drawn and the coupler is made exactly as long as the gap it must bridge (for a parallelogram the
crank is coaxial with the shoulder, as long as the forearm's rear extension and parallel to it; a
four-bar perturbs the crank's pivot, length and angle).
"""

from __future__ import annotations

import math

import numpy as np

from dynsimp.loops import ClosedLoopRobot, Loop, Tree
from dynsimp.model import Joint, Link, Origin
from random_robots import random_inertial, random_origin, random_unit_vector


def _rod(rng, length: float):
    """Random consistent inertial data, mass centre somewhere along a rod of ``length``."""
    inertial = random_inertial(rng)
    com = (float(rng.uniform(0, length)), *rng.uniform(-0.05, 0.05, 2))
    return type(inertial)(inertial.mass, tuple(float(c) for c in com), inertial.inertia)


def random_loop_arm(rng: np.random.Generator, *, parallelogram: bool, column: bool | None = None) -> ClosedLoopRobot:
    column = bool(rng.integers(2)) if column is None else column
    l1, lr = rng.uniform(0.3, 0.8), rng.uniform(0.1, 0.3)
    a1, qe = rng.uniform(0.3, 1.3), rng.uniform(-2.2, -0.9)
    E = l1 * np.array([math.cos(a1), math.sin(a1)])
    R = E - lr * np.array([math.cos(a1 + qe), math.sin(a1 + qe)])
    if parallelogram:
        offset, l2, a2 = np.zeros(2), lr, a1 + qe + math.pi
    else:
        # a perturbed parallelogram: a four-bar drive far from its dead centres
        offset = rng.uniform(-0.05, 0.05, 2)
        l2 = lr * rng.uniform(0.7, 1.3)
        a2 = a1 + qe + math.pi + rng.uniform(-0.3, 0.3)
    K = offset + l2 * np.array([math.cos(a2), math.sin(a2)])
    lc = float(np.linalg.norm(R - K))
    knee = math.atan2(*(R - K)[::-1]) - a2
    joints, links, parents, ref = [], [], [], []
    plane = random_origin(rng)
    if column:
        joints.append(Joint("yaw", "revolute", origin=Origin(), axis=random_unit_vector(rng)))
        links.append(Link("column", random_inertial(rng)))
        parents.append(-1)
        ref.append(float(rng.uniform(-1, 1)))
    root = 0 if column else -1
    x0, y0 = offset

    def add(name, parent, origin, link, length, value):
        joints.append(Joint(name, "revolute", origin=origin, axis=(0.0, 0.0, 1.0)))
        links.append(Link(link, _rod(rng, length)))
        parents.append(parent)
        ref.append(float(value))

    add("shoulder", root, plane, "upper_arm", l1, a1)
    add("elbow", len(links) - 1, Origin((float(l1), 0.0, 0.0)), "forearm", 0.6, qe)
    crank_origin = Origin.from_matrix(plane.matrix @ Origin((float(x0), float(y0), 0.0)).matrix)
    add("crank_motor", root, crank_origin, "crank", l2, a2)
    add("knee", len(links) - 1, Origin((float(l2), 0.0, 0.0)), "coupler", lc, knee)
    tree = Tree("loop_arm", tuple(joints), tuple(links), tuple(parents), gravity=tuple(rng.normal(size=3) * 4))
    loop = Loop("L1", "revolute", "coupler", (lc, 0.0, 0.0), "forearm", (-float(lr), 0.0, 0.0), (0.0, 0.0, 1.0))
    actuated = ("yaw", "shoulder", "crank_motor") if column else ("shoulder", "crank_motor")
    return ClosedLoopRobot("loop_arm", tree.check(), (loop,), actuated, tuple(ref))


def three_loop_palletizer(rng: np.random.Generator | None = None) -> ClosedLoopRobot:
    """A palletizer with three parallelograms on a yawing column (9 tree joints, 3 loops, 3 dof).

    In the arm's plane (the frame ``P`` at the shoulder, its z the shoulder axis): the upper arm
    ``S -> E`` (``l1``) and the forearm (rear pivot ``-lr``, wrist at ``l2``); loop 1, the elbow
    drive: a crank ``lr`` from ``S`` and a tie rod ``l1`` to the forearm's rear pivot; loop 2: a
    rod ``l1`` from a column point ``A = S + d u(alpha)`` to a bell crank turning on the elbow axis
    at ``B1 = E + d u(alpha)``, so the bell crank keeps the column's orientation; loop 3: a rod
    ``l2`` from the bell crank's ``B2 = E + f u(beta)`` to the flange's ``F = W + f u(beta)``, so
    the flange keeps it too (level). The reference is built assembled from the parallelograms'
    angle sums (bell = -shoulder, rod1 = shoulder, rod2 = elbow - bell, wrist = -(shoulder +
    elbow), crank = shoulder + elbow + pi, knee = shoulder - crank); loading checks the closure.
    """
    rng = np.random.default_rng(60) if rng is None else rng
    l1, lr, l2, d, f = 1.2, 0.35, 1.4, 0.3, 0.25
    alpha, beta = math.radians(160.0), math.radians(70.0)
    shoulder, elbow, yaw = math.radians(70.0), math.radians(-90.0), 0.0
    plane = Origin((0.25, 0.0, 0.7), (math.pi / 2, 0.0, 0.0))
    ua, ub = (math.cos(alpha), math.sin(alpha)), (math.cos(beta), math.sin(beta))
    crank = shoulder + elbow + math.pi  # parallel to the forearm's rear extension
    bell = -shoulder
    spec = [  # name, parent (index or -1), origin, link, rod length, reference value
        ("yaw", -1, Origin(), "column", 0.5, yaw),
        ("shoulder", 0, plane, "upper_arm", l1, shoulder),
        ("elbow", 1, Origin((l1, 0.0, 0.0)), "forearm", l2, elbow),
        ("wrist", 2, Origin((l2, 0.0, 0.0)), "flange", 0.2, -(shoulder + elbow)),
        ("crank_motor", 0, plane, "crank", lr, crank),
        ("knee", 4, Origin((lr, 0.0, 0.0)), "tie_rod", l1, shoulder - crank),
        ("rod1_pivot", 0, Origin.from_matrix(plane.matrix @ Origin((d * ua[0], d * ua[1], 0.0)).matrix),
         "rod1", l1, shoulder),
        ("bell", 1, Origin((l1, 0.0, 0.0)), "bellcrank", 0.3, bell),
        ("rod2_pivot", 7, Origin((f * ub[0], f * ub[1], 0.0)), "rod2", l2, (shoulder + elbow) - (shoulder + bell)),
    ]
    joints, links, parents, ref = [], [], [], []
    for name, parent, origin, link, length, value in spec:
        joints.append(Joint(name, "revolute", origin=origin, axis=(0.0, 0.0, 1.0)))
        links.append(Link(link, _rod(rng, length)))
        parents.append(parent)
        ref.append(float(value))
    tree = Tree("palletizer3", tuple(joints), tuple(links), tuple(parents), gravity=(0.0, 0.0, -9.81))
    z = (0.0, 0.0, 1.0)
    loops = (
        Loop("elbow_drive", "revolute", "tie_rod", (l1, 0.0, 0.0), "forearm", (-lr, 0.0, 0.0), z),
        Loop("level_upper", "revolute", "rod1", (l1, 0.0, 0.0), "bellcrank", (d * ua[0], d * ua[1], 0.0), z),
        Loop("level_lower", "revolute", "rod2", (l2, 0.0, 0.0), "flange", (f * ub[0], f * ub[1], 0.0), z),
    )
    return ClosedLoopRobot("palletizer3", tree.check(), loops, ("yaw", "shoulder", "crank_motor"), tuple(ref))
