"""Built-in arms, shipped as model files in ``dynsimp/models/data`` (also linked from
``examples/``). Each file documents where every number comes from.

Example:
    >>> from dynsimp import models
    >>> "saha3" in models.names()
    True
    >>> models.planar2r().dof
    2
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..io.builtin import DATA, get, loop_names, names, path

if TYPE_CHECKING:
    from ..loops import ClosedLoopRobot
    from ..model import Robot

__all__ = [
    "DATA",
    "fivebar",
    "get",
    "loop_names",
    "names",
    "palletizer",
    "path",
    "planar2r",
    "puma560",
    "saha3",
    "scara",
    "stanford",
]

def saha3() -> Robot:
    """The seed paper's 3-link spatial arm (Fig. 3), with documented illustrative numbers."""
    return get("saha3")


def planar2r() -> Robot:
    """A planar two-link arm moving in a vertical plane (uniform rods)."""
    return get("planar2r")


def puma560() -> Robot:
    """PUMA 560, standard DH, published inertial parameters (see the file for the source)."""
    return get("puma560")


def stanford() -> Robot:
    """The Stanford arm (RRPRRR), standard DH."""
    return get("stanford")


def scara() -> Robot:
    """A SCARA arm (RRPR), standard DH."""
    return get("scara")


def fivebar() -> ClosedLoopRobot:
    """A five-bar parallel-drive arm with two coaxial base motors (a parallelogram), closed loop."""
    return get("fivebar")


def palletizer() -> ClosedLoopRobot:
    """A palletizer: base yaw plus a parallelogram-driven shoulder and elbow, closed loop."""
    return get("palletizer")
