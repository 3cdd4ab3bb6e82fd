"""``dynsimp info`` of a closed-loop arm: the tree, the loops, the actuated joints, the reference.

The JSON is the closed-loop model file's content (:func:`dynsimp.io.loops.loop_model_dict`, so it
reads back with ``yaml.safe_load``) plus a ``"closed_loop"`` section with what loading checked at
the reference, measured again here: the closure gap per loop, the rank of the closure Jacobian,
the mobility ``n - rank J`` and the passive joints.

Example:
    >>> from dynsimp import models
    >>> data = info_dict(models.fivebar())
    >>> [(j["joint"], j["parent"]) for j in data["closed_loop"]["tree"]]
    [('motor1', 'base'), ('elbow', 'upper_arm'), ('motor2', 'base'), ('knee', 'crank')]
    >>> data["closed_loop"]["mobility"]["mobility"], data["closed_loop"]["passive"]
    (2, ['elbow', 'knee'])
"""

from __future__ import annotations

import math

import numpy as np
from rich.markup import escape
from rich.table import Table

from .robot import RANK_TOLERANCE, ClosedLoopRobot, _rank


def _parent_name(robot: ClosedLoopRobot, k: int) -> str:
    parent = robot.tree.parents[k]
    return robot.tree.base_link if parent < 0 else robot.tree.links[parent].name


def closure_check(robot: ClosedLoopRobot) -> dict:
    """The closure at the reference, measured: gap per loop (m), rank of ``J``, mobility."""
    q = np.asarray(robot.reference, dtype=float)[None, :]
    gap = robot.closure.residual(q)[0]
    gaps, offset = {}, 0
    for loop in robot.loops:
        gaps[loop.name] = float(np.linalg.norm(gap[offset : offset + loop.rows]))
        offset += loop.rows
    J = robot.closure.jacobian(q)[0]
    rank = _rank(J)
    return {
        "tree_joints": robot.tree.dof,
        "closure_rows": int(J.shape[0]),
        "closure_rank": rank,
        "mobility": robot.tree.dof - rank,
        "actuated": robot.dof,
        "passive_rank": _rank(J[:, robot.passive_index]),
        "closure_gap_m": gaps,
        "how": (
            "at the reference: closure residual per loop; rank of the closure Jacobian J by its singular values "
            f"(relative cutoff {RANK_TOLERANCE:g}); mobility = tree joints - rank J; passive_rank = rank of J's "
            "passive columns (must equal the number of passive joints)"
        ),
    }


def info_dict(robot: ClosedLoopRobot) -> dict:
    """The model file content plus the structure and the closure check (see the module docstring)."""
    from ..io.loops import loop_model_dict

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


def _g(x: float, angle: bool = False) -> str:
    return f"{math.degrees(x):.6g}°" if angle and x != 0 else f"{x:.6g}"


def _vec(v, digits: int = 6) -> str:
    return "(" + ", ".join(f"{x:.{digits}g}" for x in v) + ")"


def info_tables(robot: ClosedLoopRobot) -> list[Table]:
    """The tree (joints with parents, placements, role, reference), the links' inertial data,
    the loops and the closure check at the reference."""
    tree = robot.tree
    actuated = set(robot.actuated)
    joints = Table(title=f"{robot.name}: closed loop, {tree.dof} tree joints, {robot.dof} actuated (URDF origins)")
    for name in ("#", "joint", "type", "parent", "link", "origin xyz [m]", "origin rpy", "axis", "role", "reference"):
        joints.add_column(escape(name), justify="right" if name in ("#", "reference") else "left")
    for k, (joint, link, value) in enumerate(zip(tree.joints, tree.links, robot.reference, strict=True)):
        role = f"actuated q{robot.actuated.index(joint.name) + 1}" if joint.name in actuated else "passive"
        joints.add_row(
            str(k + 1),
            joint.name,
            joint.type,
            _parent_name(robot, k),
            link.name,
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
        links.add_row(link.name, f"{i.mass:.5g}", _vec(i.com, 4), *(f"{v:.4g}" for v in i.inertia))
    loops = Table(title="loop closures (points and axis in their link's frame)")
    for name in ("loop", "type", "link_a", "point_a [m]", "link_b", "point_b [m]", "axis (link_a)"):
        loops.add_column(escape(name))
    for loop in robot.loops:
        axis = "-" if loop.axis is None else _vec(loop.axis)
        loops.add_row(loop.name, loop.type, loop.link_a, _vec(loop.point_a), loop.link_b, _vec(loop.point_b), axis)
    check = closure_check(robot)
    summary = Table(show_header=False, box=None)
    summary.add_row("actuated (coordinates, in order)", ", ".join(robot.actuated))
    gaps = ", ".join(f"{name}: gap {gap:.2g} m" for name, gap in check["closure_gap_m"].items())
    summary.add_row("closure at the reference", gaps)
    summary.add_row(
        "mobility",
        f"{check['mobility']} = {check['tree_joints']} tree joints - rank {check['closure_rank']} of the closure "
        f"Jacobian ({check['closure_rows']} rows, SVD, relative cutoff {RANK_TOLERANCE:g}); passive columns rank "
        f"{check['passive_rank']} of {tree.dof - robot.dof}",
    )
    summary.add_row(escape("gravity [m/s²]"), f"{_vec(robot.gravity)}, base link {tree.base_link}")
    return [joints, links, loops, summary]
