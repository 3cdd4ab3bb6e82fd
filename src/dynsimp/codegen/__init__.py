"""Code generation: straight-line C and Python dynamics of one arm, with operation counts (issue 9).

See :mod:`dynsimp.codegen.codegen` for :func:`codegen` and the stable interface of its result.

Example:
    >>> import dynsimp
    >>> dynsimp.codegen(dynsimp.models.planar2r(), "gravity", "c").function("gravity").trig  # cos, sin of q1, q2
    4
"""

from __future__ import annotations

import sys
import types

from .codegen import LANGS, WHATS, FunctionCount, Generated, codegen

__all__ = ["LANGS", "WHATS", "FunctionCount", "Generated", "codegen"]


class _CallableModule(types.ModuleType):
    """``dynsimp.codegen`` is both this package and the function: importing a submodule
    (``dynsimp.codegen.graph``) binds the package to the name ``dynsimp.codegen``, so the package
    itself answers a call."""

    def __call__(self, *args, **kwargs) -> Generated:
        return codegen(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
