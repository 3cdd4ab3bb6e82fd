"""Rich tables of a model and of matrices, for the terminal.

Example:
    >>> from dynsimp import models
    >>> [t.title for t in model_tables(models.planar2r())][0]
    'planar2r: 2 joints (standard DH)'
"""

from __future__ import annotations

import math

import numpy as np
from rich.markup import escape
from rich.table import Table

from ..io.modelfile import model_dict
from ..model import Robot

__all__ = ["matrix_table", "model_dict", "model_tables"]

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
    return [joints, links, gravity]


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
