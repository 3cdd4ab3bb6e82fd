"""The built-in catalogue: the model files shipped in ``dynsimp/models/data``, by name.

:func:`dynsimp.io.load` resolves a built-in name through it; :mod:`dynsimp.models` re-exports
it beside the named getters (``models.saha3()``, ...).

Example:
    >>> "saha3" in names(), "fivebar" in loop_names()
    (True, True)
    >>> get("planar2r").dof
    2
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..loops import ClosedLoopRobot
    from ..model import Robot

__all__ = ["DATA", "get", "loop_names", "names", "path"]

DATA = Path(__file__).parent.parent / "models" / "data"  # shipped with dynsimp.models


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
    from .modelfile import load_model  # imported on use: the catalogue itself reads no YAML

    return load_model(path(name))
