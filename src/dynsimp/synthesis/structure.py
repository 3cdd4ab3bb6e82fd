"""Goals the architecture rules out, recognized from the kinematics alone, before any SDP.

Each pattern is a statement about every real body (positive mass, positive-semidefinite
pseudo-inertia), so no mass distribution can meet the requirement it names:

* **parallel revolute axes** ``j < i``: ``i_ij`` contains the moment of inertia of links ``i..n``
  about the common axis direction, so it cannot be zero; two parallel prismatic joints: ``i_ij``
  is the mass of links ``i..n``;
* **a changing axis angle**: when the angle between the revolute axes of joints ``j < i``
  changes with the configuration, ``i_ij`` cannot be constant (nor zero);
* **a prismatic joint ``k`` moving mass off a revolute axis ``j < k``**: ``i_jj`` grows with the
  square of the displacement ``q_k`` (the mass of links ``k..n`` times ``sin^2`` of the angle
  between the two axes), so it cannot be constant;
* **a prismatic joint moving along gravity**: ``g_i`` carries the weight of links ``i..n``.

A pattern applies only when the links it names carry mass (a massless tail meets everything) and
when the original data break the requirement. The thresholds are looser than exact arithmetic
(an angle spread of ``1e-6`` in cosine, not round-off), so rounded descriptions are not called
impossible on a technicality; whatever the patterns miss goes to the convex program as before.
:func:`dynsimp.synthesis.simplify` still certifies every obstacle found here with the convex
program (each requirement alone must be infeasible) unless asked not to.

Example:
    >>> from dynsimp import models
    >>> from dynsimp.synthesis.requirements import Goal, requirements
    >>> arm = models.puma560()
    >>> found = obstacles(arm, requirements(arm, Goal.parse("invariant")))
    >>> found[0][0].label
    'i_64 constant'
"""

from __future__ import annotations

import numpy as np

from ..analysis.tolerance import RELATIVE_TOLERANCE
from ..core.regressor import barycentric_parameters, joint_frames
from ..model import Robot
from .explain import reason
from .requirements import Requirement, sample_configurations

#: ``|1 - |cos||`` below this: parallel axes (round-off of a rounded description is ~1e-11).
PARALLEL = 1e-9
#: A cosine that moves by more than this is a changing angle; an angle off parallel by more
#: than this (in ``1 - |cos|``) moves mass off an axis.
CHANGING = 1e-6


def _carries_mass(robot: Robot, first: int) -> bool:
    """Whether links ``first..n`` (0-based ``first``) have mass; the program keeps a positive mass
    positive in every freedom (the realizability margin), a zero one zero (unless ``free``)."""
    return any(lk.inertial.mass > 0.0 for lk in robot.links[first:])


def _blocked(robot: Robot, requirement: Requirement, e: np.ndarray) -> bool:
    """Whether one of the module's patterns rules the requirement out (0-based internally)."""
    types = robot.joint_types
    i, j = requirement.row - 1, requirement.col - 1
    if requirement.kind == "balanced":
        g = np.asarray(robot.gravity, dtype=float)
        along = np.abs(e[:, i] @ g).max() if types[i] == "prismatic" else 0.0
        return along > CHANGING * max(np.linalg.norm(g), 1.0) and _carries_mass(robot, i)
    if i != j:
        cos = np.einsum("sa,sa->s", e[:, i], e[:, j])
        if not _carries_mass(robot, i):
            return False
        parallel = np.abs(1.0 - np.abs(cos)).max() < PARALLEL
        if requirement.kind == "zero" and parallel and types[i] == types[j]:
            return True
        return types[i] == types[j] == "revolute" and np.ptp(cos) > CHANGING
    if types[j] != "revolute":
        return False
    for k in range(j + 1, robot.dof):
        if types[k] == "prismatic" and _carries_mass(robot, k):
            off = np.abs(1.0 - np.abs(np.einsum("sa,sa->s", e[:, k], e[:, j]))).max()
            limits = robot.joints[k].limits
            moves = limits.lower is None or limits.upper is None or limits.upper > limits.lower
            if off > CHANGING and moves:
                return True
    return False


def obstacles(robot: Robot, reqs: list[Requirement], samples: int = 64) -> list[tuple[Requirement, str]]:
    """The requirements the kinematics rules out, each with its reason in plain words."""
    e, _, _, _ = joint_frames(robot, sample_configurations(robot, samples, np.random.default_rng(7)))
    phi = barycentric_parameters(robot).ravel()
    found = []
    for r in reqs:
        if not len(r.rows) or np.abs(r.rows @ phi).max() <= RELATIVE_TOLERANCE:
            continue  # nothing asked, or the original already meets it
        if _blocked(robot, r, e):
            found.append((r, reason(robot, r)))
    return found


#: Least-squares residual (natural units) above which kept data make a requirement unsolvable.
UNREACHABLE = 1e-6


def kept_data_obstacles(
    robot: Robot, reqs: list[Requirement], fixed: np.ndarray, kept: list[str]
) -> list[tuple[Requirement, str]]:
    """Requirements the parameters that stay fixed (``fixed``: an ``(n, 10)`` mask) make
    unsolvable as linear equations alone: no value of the free parameters cancels what the
    fixed ones contribute. Exact (a least-squares residual), and independent of the LMIs, so
    the convex program is infeasible too. ``kept``: the names of the kept links, for the reason.

    Example:
        >>> from dynsimp import models
        >>> from dynsimp.synthesis.requirements import Goal, requirements
        >>> arm = models.saha3()
        >>> fixed = np.zeros((3, 10), dtype=bool); fixed[2] = True   # link 3 kept
        >>> [r.label for r, _ in kept_data_obstacles(arm, requirements(arm, Goal.parse("invariant")), fixed, ["link3"])]
        ['i_11 constant']
    """
    from .requirements import parameter_scales

    scales = parameter_scales(robot).ravel()
    x0 = barycentric_parameters(robot).ravel() / scales
    free = ~fixed.ravel()
    found = []
    for r in reqs:
        if not len(r.rows):
            continue
        A = r.rows * scales  # acting on natural-unit parameters
        target = -A[:, ~free] @ x0[~free]
        if np.linalg.norm(target) <= UNREACHABLE:
            continue
        solution, *_ = np.linalg.lstsq(A[:, free], target, rcond=None)
        residual = float(np.linalg.norm(A[:, free] @ solution - target))
        if residual > UNREACHABLE:
            found.append((r, f"with {', '.join(kept)} kept as they are, {r.label} cannot hold: what the kept data "
                             f"contribute to it changes with the configuration, and no change of the other links "
                             f"cancels it"))
    return found
