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

from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

from ..model import Robot

if TYPE_CHECKING:
    from ..loops import ClosedLoopRobot

DATA = Path(__file__).parent / "data"


def names() -> list[str]:
    """Names of the built-in serial models."""
    return sorted(p.stem for p in DATA.glob("*.yaml") if not _closed_loop(p))


def loop_names() -> list[str]:
    """Names of the built-in closed-loop models (see :mod:`dynsimp.loops`)."""
    return sorted(p.stem for p in DATA.glob("*.yaml") if _closed_loop(p))


def _closed_loop(file: Path) -> bool:
    return "\nloops:" in file.read_text()


def path(name: str) -> Path:
    """The model file of a built-in model."""
    file = DATA / f"{name}.yaml"
    if not file.exists():
        raise KeyError(f"no built-in model {name!r}; available: {', '.join(names() + loop_names())}")
    return file


@cache
def get(name: str) -> Robot | ClosedLoopRobot:
    """A built-in model by name (the same immutable object on every call)."""
    from ..io.modelfile import load_model

    return load_model(path(name))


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
