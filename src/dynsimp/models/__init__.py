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

from ..model import Robot

DATA = Path(__file__).parent / "data"


def names() -> list[str]:
    """Names of the built-in models."""
    return sorted(p.stem for p in DATA.glob("*.yaml"))


def path(name: str) -> Path:
    """The model file of a built-in model."""
    file = DATA / f"{name}.yaml"
    if not file.exists():
        raise KeyError(f"no built-in model {name!r}; available: {', '.join(names())}")
    return file


@cache
def get(name: str) -> Robot:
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
