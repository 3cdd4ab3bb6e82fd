"""Random serial chains for property tests and cross-checks against other engines.

Every robot made here is physically consistent (it passes :func:`dynsimp.model.check_robot`) and
has a positive-definite GIM almost surely: all placements are drawn from continuous
distributions, so no two axes are exactly parallel or coincident unless by measure-zero chance.

Usage::

    rng = np.random.default_rng(7)
    robot = random_robot(rng)                       # any n in 1..12, any convention
    q, qd, qdd = random_state(rng, robot, count=3)  # three states, each (3, n)
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from dynsimp.model import DHRow, Inertial, Joint, Link, Origin, Robot, check_robot

CONVENTIONS = ("urdf", "standard", "modified")
MAX_DOF = 12

# Sizes of a table-top to industrial arm, so that errors are measured at realistic magnitudes.
LENGTH = 0.5  # m: placements and mass-centre offsets are within +-LENGTH
MASS_RANGE = (0.2, 5.0)  # kg
SECOND_MOMENT_RANGE = (1e-3, 5e-2)  # kg m^2 per principal axis of the mass distribution
P_MASSLESS = 0.12  # chance that a link other than the last one is massless (as tool0, ee_link)
P_ARMATURE = 0.3  # chance that a robot has rotor inertia on its joints
P_GRAVITY = 0.3  # chance of a random gravity vector instead of the default
P_BASE = 0.5  # chance of a random base placement


def random_unit_vector(rng: np.random.Generator) -> tuple[float, float, float]:
    """Uniform on the unit sphere (a normalized Gaussian)."""
    while True:
        v = rng.normal(size=3)
        norm = float(np.linalg.norm(v))
        if norm > 1e-3:
            return tuple(float(x) for x in v / norm)


def random_origin(rng: np.random.Generator) -> Origin:
    """A random placement: translation within +-LENGTH, any orientation (rpy in +-pi)."""
    xyz = tuple(float(x) for x in rng.uniform(-LENGTH, LENGTH, 3))
    rpy = (
        float(rng.uniform(-math.pi, math.pi)),
        float(rng.uniform(-math.pi / 2, math.pi / 2)),
        float(rng.uniform(-math.pi, math.pi)),
    )
    return Origin(xyz, rpy)


def random_inertial(rng: np.random.Generator, *, massless: bool = False) -> Inertial:
    """Random physically consistent inertial data (mass, mass centre, central inertia tensor).

    The principal moments come from the second moments ``s_x, s_y, s_z > 0`` of a mass
    distribution, ``I_x = s_y + s_z`` etc., which is exactly the set of moments obeying the
    triangle inequalities; the principal axes get a uniformly random rotation.
    """
    com = tuple(float(x) for x in rng.uniform(-LENGTH, LENGTH, 3))
    if massless:
        return Inertial(0.0, com, (0.0,) * 6)
    mass = float(rng.uniform(*MASS_RANGE))
    s = rng.uniform(*SECOND_MOMENT_RANGE, 3) * mass
    principal = np.diag([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
    rot = Rotation.random(random_state=rng).as_matrix()
    tensor = rot @ principal @ rot.T
    return Inertial.from_tensor(mass, com, 0.5 * (tensor + tensor.T))


def random_dh_row(rng: np.random.Generator) -> DHRow:
    return DHRow(
        a=float(rng.uniform(-LENGTH, LENGTH)),
        alpha=float(rng.uniform(-math.pi, math.pi)),
        b=float(rng.uniform(-LENGTH, LENGTH)),
        theta=float(rng.uniform(-math.pi, math.pi)),
    )


def random_robot(rng: np.random.Generator, n: int | None = None, convention: str | None = None) -> Robot:
    """A random serial chain with ``n`` joints (random in 1..12 if None) placed by ``convention``
    (``"urdf"``, ``"standard"`` or ``"modified"``; random if None).

    Joint types are random; URDF joints get random unit axes and origins, DH joints random rows.
    Sometimes: massless intermediate links, armature, a random gravity, a random base placement.
    """
    n = int(rng.integers(1, MAX_DOF + 1)) if n is None else n
    convention = str(rng.choice(CONVENTIONS)) if convention is None else convention
    if convention not in CONVENTIONS:
        raise ValueError(f"convention must be one of {CONVENTIONS}, not {convention!r}")
    with_armature = rng.random() < P_ARMATURE
    joints, links = [], []
    for k in range(1, n + 1):
        jtype = "revolute" if rng.random() < 0.7 else "prismatic"
        armature = float(rng.uniform(0.0, 0.05)) if with_armature else 0.0
        if convention == "urdf":
            joint = Joint(
                f"joint{k}", jtype, origin=random_origin(rng), axis=random_unit_vector(rng), armature=armature
            )
        else:
            joint = Joint(f"joint{k}", jtype, dh=random_dh_row(rng), armature=armature)
        # the last link always carries mass, so that the last joint has inertia to move
        massless = k < n and rng.random() < P_MASSLESS
        joints.append(joint)
        links.append(Link(f"link{k}", random_inertial(rng, massless=massless)))
    gravity = (0.0, 0.0, -9.81)
    if rng.random() < P_GRAVITY:
        gravity = tuple(float(g) for g in np.asarray(random_unit_vector(rng)) * rng.uniform(0.0, 15.0))
    base = random_origin(rng) if rng.random() < P_BASE else Origin()
    robot = Robot(
        name=f"random{n}{convention[0]}",
        joints=tuple(joints),
        links=tuple(links),
        convention=convention,  # type: ignore[arg-type]
        gravity=gravity,
        base=base,
    )
    return check_robot(robot)


def random_configuration(rng: np.random.Generator, robot: Robot, count: int | None = None) -> np.ndarray:
    """Joint positions: angles in +-pi for revolute joints, +-LENGTH m for prismatic ones."""
    shape = (robot.dof,) if count is None else (count, robot.dof)
    revolute = np.array([j.is_revolute for j in robot.joints])
    span = np.where(revolute, math.pi, LENGTH)
    return rng.uniform(-1.0, 1.0, shape) * span


def random_state(
    rng: np.random.Generator, robot: Robot, count: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(q, qd, x)``: a configuration, velocities in +-2 (rad/s or m/s) and a third vector in +-2
    for an acceleration or a torque; each ``(n,)``, or ``(count, n)`` if ``count`` is given."""
    shape = (robot.dof,) if count is None else (count, robot.dof)
    q = random_configuration(rng, robot, count)
    return q, rng.uniform(-2.0, 2.0, shape), rng.uniform(-2.0, 2.0, shape)
