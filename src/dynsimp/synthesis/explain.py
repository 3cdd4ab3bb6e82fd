"""Why a goal cannot be met: the elements whose conditions no realizable body satisfies, and
the kinematic reason, in plain words.

The verdict itself always comes from the convex program (its infeasibility); this module only
finds which requirements cause it (each one alone, else the first conflicting set) and then
recognizes the architecture behind it by sampling the kinematics.
"""

from __future__ import annotations

import numpy as np

from ..core.regressor import joint_frames
from ..model import Robot
from .certify import feasible
from .requirements import Requirement, sample_configurations

_PARALLEL = 1e-9  # |1 - |cos|| below this: parallel axes; |spread of cos| above: varying angle


def culprits(
    robot: Robot, reqs: list[Requirement], freedom: str, locked: frozenset[int], partial: tuple = ()
) -> list[Requirement]:
    """Requirements that are infeasible on their own; failing that, the shortest prefix of the
    list (in its order) that is infeasible, whose last member is the one that breaks it.

    Each question is the feasibility program of :func:`dynsimp.synthesis.certify.feasible`
    (built for Clarabel directly: a dozen programs or more on a 7-joint arm, each a few
    milliseconds instead of a few tenths of a second through cvxpy)."""
    active = [r for r in reqs if len(r.rows)]
    alone = [r for r in active if not feasible(robot, [r], freedom, locked, partial)]
    if alone:
        return alone
    for end in range(1, len(active) + 1):
        if not feasible(robot, active[:end], freedom, locked, partial):
            return active[:end]
    return []


def _axes(robot: Robot, samples: int = 64) -> np.ndarray:
    """Joint axes ``(samples, n, 3)`` at random configurations."""
    e, _, _, _ = joint_frames(robot, sample_configurations(robot, samples, np.random.default_rng(7)))
    return e


def _joints_changing_angle(robot: Robot, i: int, j: int) -> list[int]:
    """1-based joints whose motion alone changes the angle between the axes of joints i and j."""
    rng = np.random.default_rng(11)
    base = sample_configurations(robot, 8, rng)
    moving = []
    for k in range(robot.dof):
        Q = np.repeat(base, 2, axis=0)
        Q[1::2, k] += 0.7
        e, _, _, _ = joint_frames(robot, Q)
        cos = np.einsum("sa,sa->s", e[:, i], e[:, j])
        if np.abs(cos[1::2] - cos[::2]).max() > _PARALLEL:
            moving.append(k + 1)
    return moving


def _links(first: int, robot: Robot) -> str:
    """``links 3..6`` or ``link 6`` (1-based)."""
    return f"link {first}" if first == robot.dof else f"links {first}..{robot.dof}"


def reason(robot: Robot, requirement: Requirement) -> str:
    """A plain-words reason why one requirement cannot be met (0-based internals, 1-based text)."""
    e = _axes(robot)
    types = robot.joint_types
    i, j = requirement.row - 1, requirement.col - 1
    g = np.asarray(robot.gravity, dtype=float)
    if requirement.kind == "balanced":
        if types[i] == "prismatic":
            along = np.abs(e[:, i] @ g).max()
            if along > _PARALLEL * max(np.linalg.norm(g), 1.0):
                return (
                    f"prismatic joint {i + 1} moves along gravity (in some configurations), so it must carry the "
                    f"weight of {_links(i + 1, robot)}: g_{i + 1} cannot vanish without removing that mass"
                )
        return (
            f"no realizable mass distribution puts the mass centre of {_links(i + 1, robot)} on the axis of "
            f"joint {i + 1} in every configuration (g_{i + 1} = 0)"
        )
    cos = np.einsum("sa,sa->s", e[:, i], e[:, j])
    both_revolute = types[i] == types[j] == "revolute"
    if i != j and requirement.kind == "zero" and np.abs(1.0 - np.abs(cos)).max() < _PARALLEL:
        if both_revolute:
            return (
                f"joints {j + 1} and {i + 1} have parallel axes: i_{i + 1}{j + 1} contains the moment of inertia of "
                f"{_links(i + 1, robot)} about the joint-{i + 1} axis, which a real body cannot make zero"
            )
        if types[i] == types[j] == "prismatic":
            return (
                f"prismatic joints {j + 1} and {i + 1} move along parallel directions: i_{i + 1}{j + 1} is the mass "
                f"of {_links(i + 1, robot)}, which cannot be zero"
            )
    if i != j and np.ptp(cos) > _PARALLEL and (both_revolute or requirement.kind == "constant"):
        movers = _joints_changing_angle(robot, i, j)
        joints = ", ".join(str(k) for k in movers) or "the other joints"
        return (
            f"the angle between the axes of joints {j + 1} and {i + 1} changes with joint(s) {joints}, so "
            f"i_{i + 1}{j + 1} cannot be {'zero' if requirement.kind == 'zero' else 'constant'} for a real body"
        )
    if i == j or requirement.kind == "constant":
        for k in range(max(i, j) + 1, robot.dof):
            if types[k] == "prismatic" and types[j] == "revolute":
                off_axis = np.abs(1.0 - np.abs(np.einsum("sa,sa->s", e[:, k], e[:, j]))).max() > _PARALLEL
                if off_axis:
                    return (
                        f"prismatic joint {k + 1} moves {_links(k + 1, robot)} away from the axis of joint "
                        f"{j + 1}, so i_{i + 1}{j + 1} changes with the displacement (squared) of joint {k + 1}"
                    )
    return f"no realizable mass distribution makes {requirement.label} hold"


def explain(
    robot: Robot, reqs: list[Requirement], freedom: str, locked: frozenset[int], partial: tuple = ()
) -> tuple[str, list[str]]:
    """The reason text for an infeasible goal and the labels of the requirements behind it."""
    blamed = culprits(robot, reqs, freedom, locked, partial)
    if not blamed:
        return "the solver could not find a design (numerical difficulty)", []
    if len(blamed) == 1 or all(not feasible(robot, [r], freedom, locked, partial) for r in blamed):
        reasons = list(dict.fromkeys(reason(robot, r) for r in blamed))
        return "; ".join(reasons), [r.label for r in blamed]
    labels = ", ".join(r.label for r in blamed)
    return f"each holds alone, but no realizable design meets all of {labels} together", [r.label for r in blamed]
