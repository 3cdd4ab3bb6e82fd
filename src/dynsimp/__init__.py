"""dynsimp: DeNOC dynamics of serial manipulators and dynamic-model simplification.

The public names are imported lazily, so that ``dynsimp --help`` answers without loading the
numeric engine.

Example:
    >>> import dynsimp
    >>> arm = dynsimp.models.saha3()
    >>> dynsimp.gim(arm, [0.1, 0.2, 0.3]).shape
    (3, 3)
"""

from __future__ import annotations

import importlib
import sys
from typing import TYPE_CHECKING, Any

from ._version import __version__ as __version__

_EXPORTS = {
    "Robot": "dynsimp.model",
    "Joint": "dynsimp.model",
    "Link": "dynsimp.model",
    "Inertial": "dynsimp.model",
    "Origin": "dynsimp.model",
    "DHRow": "dynsimp.model",
    "Limits": "dynsimp.model",
    "Spring": "dynsimp.model",
    "ModelError": "dynsimp.model",
    "load": "dynsimp.io",
    "save": "dynsimp.io",
    "gim": "dynsimp.core.dynamics",
    "inverse_dynamics": "dynsimp.core.dynamics",
    "forward_dynamics": "dynsimp.core.dynamics",
    "coriolis_matrix": "dynsimp.core.dynamics",
    "gravity_torques": "dynsimp.core.dynamics",
    "gim_derivatives": "dynsimp.core.dynamics",
    "kinetic_energy": "dynsimp.core.dynamics",
    "potential_energy": "dynsimp.core.dynamics",
    "static_torques": "dynsimp.core.dynamics",
    "denoc_matrices": "dynsimp.core.denoc",
    "analyze": "dynsimp.analysis",
    "simplify": "dynsimp.synthesis",
    "ClosedLoopRobot": "dynsimp.loops",
    "codegen": "dynsimp.codegen",
}
_SUBMODULES = {"models", "core", "io", "analysis", "model", "synthesis", "loops", "control", "report"}

__all__ = sorted([*_EXPORTS, *_SUBMODULES])


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f"dynsimp.{name}")
    else:
        raise AttributeError(f"module 'dynsimp' has no attribute {name!r}")
    globals()[name] = value
    return value


if "IPython" in sys.modules:  # a notebook: dynsimp.report registers the results' views by class name
    from . import report


if TYPE_CHECKING:  # for type checkers and IDEs
    from . import analysis, core, io, model, models, report, synthesis  # noqa: F401
    from .codegen import codegen  # noqa: F401
    from .core.denoc import denoc_matrices  # noqa: F401
    from .core.dynamics import (  # noqa: F401
        coriolis_matrix,
        forward_dynamics,
        gim,
        gim_derivatives,
        gravity_torques,
        inverse_dynamics,
        kinetic_energy,
        potential_energy,
        static_torques,
    )
    from .io import load, save  # noqa: F401
    from .model import DHRow, Inertial, Joint, Limits, Link, ModelError, Origin, Robot, Spring  # noqa: F401
    from .synthesis import simplify  # noqa: F401
