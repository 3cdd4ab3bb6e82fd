"""Code generation: straight-line C and Python dynamics of one arm, with operation counts (issue 9).

See :mod:`dynsimp.codegen.codegen` for :func:`codegen` and the stable interface of its result.

Example:
    >>> import dynsimp
    >>> dynsimp.codegen(dynsimp.models.planar2r(), "gravity", "c").function("gravity").trig  # cos, sin of q1, q2
    4
"""

from __future__ import annotations

from .._callable import make_callable
from .codegen import LANGS, WHATS, FunctionCount, Generated, codegen

__all__ = ["LANGS", "WHATS", "FunctionCount", "Generated", "codegen"]

make_callable(__name__, "dynsimp.codegen.codegen:codegen")  # dynsimp.codegen(...) is codegen(...)
