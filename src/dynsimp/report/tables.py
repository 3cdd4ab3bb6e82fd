"""Rich tables of a model and of matrices, for the terminal.

Example:
    >>> from dynsimp import models
    >>> [t.title for t in model_tables(models.planar2r())][0]
    'planar2r: 2 joints (standard DH)'
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from rich.markup import escape
from rich.table import Table

from ..io.modelfile import loop_model_dict, model_dict
from ..model import Robot

if TYPE_CHECKING:
    from ..loops import ClosedLoopRobot

__all__ = [
    "closure_check",
    "info_dict",
    "info_tables",
    "loop_info_dict",
    "loop_info_tables",
    "matrix_table",
    "model_dict",
    "model_tables",
]

_CONVENTION = {"standard": "standard DH", "modified": "modified DH", "urdf": "URDF origins"}


def _g(x: float | None, angle: bool = False) -> str:
    if x is None:
        return "-"
    if angle and x != 0:
        return f"{math.degrees(x):.6g}°"
    return f"{x:.6g}"


def _vec(v, digits: int = 6) -> str:
    return "(" + ", ".join(f"{x:.{digits}g}" for x in v) + ")"


def model_tables(robot: Robot) -> list[Table]:
    """Joints with their placement and limits, then the links' inertial data."""
    joints = Table(title=f"{escape(robot.name)}: {robot.dof} joints ({_CONVENTION[robot.convention]})")
    joints.add_column("#", justify="right")
    joints.add_column("joint")
    joints.add_column("type")
    if robot.convention == "urdf":
        joints.add_column("origin xyz [m]")
        joints.add_column("origin rpy")
        joints.add_column("axis")
    else:
        for name in ("a [m]", "alpha", "b [m]", "theta"):
            joints.add_column(name, justify="right")
    joints.add_column("limits")
    joints.add_column("armature", justify="right")
    for k, joint in enumerate(robot.joints, start=1):
        lim = joint.limits
        angular = joint.is_revolute
        limits = f"[{_g(lim.lower, angular)}, {_g(lim.upper, angular)}]"
        if robot.convention == "urdf":
            placement = [_vec(joint.origin.xyz), _vec(joint.origin.rpy), _vec(joint.axis)]
        else:
            row = joint.dh
            placement = [_g(row.a), _g(row.alpha, True), _g(row.b), _g(row.theta, True)]
        joints.add_row(str(k), escape(joint.name), joint.type, *placement, limits, _g(joint.armature))
    frame = {"standard": "distal DH frame k+1", "modified": "proximal DH frame k", "urdf": "child link frame"}
    links = Table(title=f"inertial data (about the mass centre, in the {frame[robot.convention]})")
    for name, justify in (("#", "right"), ("link", "left"), ("mass [kg]", "right"), ("com [m]", "left")):
        links.add_column(name, justify=justify, no_wrap=name == "com [m]")
    for name in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
        links.add_column(name, justify="right")
    for k, link in enumerate(robot.links, start=1):
        i = link.inertial
        links.add_row(str(k), escape(link.name), f"{i.mass:.5g}", _vec(i.com, 4), *(f"{v:.4g}" for v in i.inertia))
    gravity = Table(show_header=False, box=None)
    gravity.add_row("gravity [m/s²]", _vec(robot.gravity), "base link", escape(robot.base_link))
    if robot.springs:
        from ..core.springs import spring_lengths  # imported on use: the numeric engine

        return [joints, links, spring_table(robot.springs, spring_lengths(robot, np.zeros(robot.dof)), "q = 0"),
                gravity]
    return [joints, links, gravity]


def spring_table(springs, lengths: np.ndarray, where: str) -> Table:
    """The springs: their two ends (body and point in its link frame), stiffness, free length,
    and the length and tension at one configuration (``where`` says which).

    Example:
        >>> from dynsimp.model import Spring
        >>> spring_table([Spring("s", "base", (0, 0, 0.3), "l1", (0, 0, 0), 100.0)], np.array([0.3]), "q = 0").title
        'springs (points in their link frames; tension k (l - l0))'
    """
    table = Table(title="springs (points in their link frames; tension k (l - l0))")
    for name in ("spring", "link_a", "point_a [m]", "link_b", "point_b [m]", "stiffness [N/m]", "free length [m]",
                 f"length at {where} [m]", f"tension at {where} [N]"):
        table.add_column(escape(name), justify="left" if name.startswith(("spring", "link", "point")) else "right")
    for sp, length in zip(springs, lengths, strict=True):
        table.add_row(escape(sp.name), escape(sp.link_a), _vec(sp.point_a), escape(sp.link_b), _vec(sp.point_b),
                      f"{sp.stiffness:.6g}", f"{sp.free_length:.6g}", f"{length:.6g}",
                      f"{sp.stiffness * (length - sp.free_length):.6g}")
    return table


def matrix_table(matrix: np.ndarray, title: str) -> Table:
    """A matrix with 1-based row and column labels."""
    table = Table(title=title)
    table.add_column("", justify="right", style="bold")
    for j in range(matrix.shape[1]):
        table.add_column(str(j + 1), justify="right")
    # entries below 1e-13 of the largest are round-off of an exact zero: print them as 0
    floor = 1e-13 * float(np.abs(matrix).max(initial=0.0))
    for i, row in enumerate(matrix):
        table.add_row(str(i + 1), *("0" if abs(v) <= floor else f"{v:.6g}" for v in row))
    return table

def info_dict(robot: Robot | ClosedLoopRobot) -> dict:
    """What ``dynsimp info --json`` prints: the model file content, plus for a closed-loop arm the
    tree, the loops and the closure check (:func:`loop_info_dict`).

    Example:
        >>> from dynsimp import models
        >>> info_dict(models.planar2r())["convention"], "closed_loop" in info_dict(models.fivebar())
        ('standard', True)
    """
    return model_dict(robot) if isinstance(robot, Robot) else loop_info_dict(robot)


def info_tables(robot: Robot | ClosedLoopRobot) -> list[Table]:
    """What ``dynsimp info`` prints: :func:`model_tables`, or :func:`loop_info_tables` for a closed loop.

    Example:
        >>> from dynsimp import models
        >>> len(info_tables(models.fivebar()))
        4
    """
    return model_tables(robot) if isinstance(robot, Robot) else loop_info_tables(robot)

# --- Closed-loop arms -----------------------------------------------------------------------------
# ``dynsimp info`` of a closed-loop arm: the tree, the loops, the actuated joints, the reference.
#
# The JSON is the closed-loop model file's content (:func:`dynsimp.io.modelfile.loop_model_dict`, so it
# reads back with ``yaml.safe_load``) plus a ``"closed_loop"`` section with what loading checked at
# the reference, measured again here: the closure gap per loop, the rank of the closure Jacobian,
# the mobility ``n - rank J`` and the passive joints.


def _parent_name(robot: ClosedLoopRobot, k: int) -> str:
    parent = robot.tree.parents[k]
    return robot.tree.base_link if parent < 0 else robot.tree.links[parent].name


def closure_check(robot: ClosedLoopRobot) -> dict:
    """The closure at the reference, measured: gap per loop (m), rank of ``J``, mobility."""
    from ..loops.robot import RANK_TOLERANCE, numerical_rank  # imported on use: the numeric engine

    q = np.asarray(robot.reference, dtype=float)[None, :]
    gap = robot.closure.residual(q)[0]
    gaps, offset = {}, 0
    for loop in robot.loops:
        gaps[loop.name] = float(np.linalg.norm(gap[offset : offset + loop.rows]))
        offset += loop.rows
    J = robot.closure.jacobian(q)[0]
    rank = numerical_rank(J)
    return {
        "tree_joints": robot.tree.dof,
        "closure_rows": int(J.shape[0]),
        "closure_rank": rank,
        "mobility": robot.tree.dof - rank,
        "actuated": robot.dof,
        "passive_rank": numerical_rank(J[:, robot.passive_index]),
        "closure_gap_m": gaps,
        "how": (
            "at the reference: closure residual per loop; rank of the closure Jacobian J by its singular values "
            f"(relative cutoff {RANK_TOLERANCE:g}); mobility = tree joints - rank J; passive_rank = rank of J's "
            "passive columns (must equal the number of passive joints)"
        ),
    }


def loop_info_dict(robot: ClosedLoopRobot) -> dict:
    """The model file content plus the structure and the closure check (the section comment above).

    Example:
        >>> from dynsimp import models
        >>> data = loop_info_dict(models.fivebar())
        >>> [(j["joint"], j["parent"]) for j in data["closed_loop"]["tree"]]
        [('motor1', 'base'), ('elbow', 'upper_arm'), ('motor2', 'base'), ('knee', 'crank')]
        >>> data["closed_loop"]["mobility"]["mobility"], data["closed_loop"]["passive"]
        (2, ['elbow', 'knee'])
    """
    data = loop_model_dict(robot)
    actuated = set(robot.actuated)
    tree = [
        {
            "joint": joint.name,
            "type": joint.type,
            "parent": _parent_name(robot, k),
            "link": link.name,
            "role": "actuated" if joint.name in actuated else "passive",
            "reference": float(value),
        }
        for k, (joint, link, value) in enumerate(zip(robot.tree.joints, robot.tree.links, robot.reference, strict=True))
    ]
    data["closed_loop"] = {
        "tree": tree,
        "actuated": list(robot.actuated),
        "passive": [robot.tree.joint_names[k] for k in robot.passive_index],
        "mobility": closure_check(robot),
    }
    return data


def loop_info_tables(robot: ClosedLoopRobot) -> list[Table]:
    """The tree (joints with parents, placements, role, reference), the links' inertial data,
    the loops and the closure check at the reference."""
    from ..loops.robot import RANK_TOLERANCE
    tree = robot.tree
    actuated = set(robot.actuated)
    title = f"{escape(robot.name)}: closed loop, {tree.dof} tree joints, {robot.dof} actuated (URDF origins)"
    joints = Table(title=title)
    for name in ("#", "joint", "type", "parent", "link", "origin xyz [m]", "origin rpy", "axis", "role", "reference"):
        joints.add_column(escape(name), justify="right" if name in ("#", "reference") else "left")
    for k, (joint, link, value) in enumerate(zip(tree.joints, tree.links, robot.reference, strict=True)):
        role = f"actuated q{robot.actuated.index(joint.name) + 1}" if joint.name in actuated else "passive"
        joints.add_row(
            str(k + 1),
            escape(joint.name),
            joint.type,
            escape(_parent_name(robot, k)),
            escape(link.name),
            _vec(joint.origin.xyz),
            _vec(joint.origin.rpy),
            _vec(joint.axis),
            role,
            _g(value, joint.is_revolute),
        )
    links = Table(title="inertial data (about the mass centre, in the child link frame)")
    for name in ("link", "mass [kg]", "com [m]", "ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
        links.add_column(escape(name), justify="left" if name in ("link", "com [m]") else "right")
    for link in tree.links:
        i = link.inertial
        links.add_row(escape(link.name), f"{i.mass:.5g}", _vec(i.com, 4), *(f"{v:.4g}" for v in i.inertia))
    loops = Table(title="loop closures (points and axis in their link's frame)")
    for name in ("loop", "type", "link_a", "point_a [m]", "link_b", "point_b [m]", "axis (link_a)"):
        loops.add_column(escape(name))
    for loop in robot.loops:
        axis = "-" if loop.axis is None else _vec(loop.axis)
        loops.add_row(escape(loop.name), loop.type, escape(loop.link_a), _vec(loop.point_a), escape(loop.link_b),
                      _vec(loop.point_b), axis)
    check = closure_check(robot)
    summary = Table(show_header=False, box=None)
    summary.add_row("actuated (coordinates, in order)", escape(", ".join(robot.actuated)))
    gaps = ", ".join(f"{name}: gap {gap:.2g} m" for name, gap in check["closure_gap_m"].items())
    summary.add_row("closure at the reference", escape(gaps))
    summary.add_row(
        "mobility",
        f"{check['mobility']} = {check['tree_joints']} tree joints - rank {check['closure_rank']} of the closure "
        f"Jacobian ({check['closure_rows']} rows, SVD, relative cutoff {RANK_TOLERANCE:g}); passive columns rank "
        f"{check['passive_rank']} of {tree.dof - robot.dof}",
    )
    summary.add_row(escape("gravity [m/s²]"), escape(f"{_vec(robot.gravity)}, base link {tree.base_link}"))
    if robot.springs:
        lengths = tree.spring_lengths(np.asarray(robot.reference, dtype=float)[None, :])[0]
        return [joints, links, loops, spring_table(robot.springs, lengths, "the reference"), summary]
    return [joints, links, loops, summary]
