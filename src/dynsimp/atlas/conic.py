"""The atlas's speed: its programs built for Clarabel directly, and one verification per arm.

The builder itself lives below the atlas, in :mod:`dynsimp.synthesis.conic`, and
``solve_design`` uses it by default (every ``simplify`` gains from it, not only the atlas's
tasks); :func:`direct_programs` makes sure of it for a block of code, whatever a caller set, and
:func:`shared_verifications` turns on the memo of :func:`dynsimp.synthesis.verify.verify`.

Example:
    >>> from dynsimp import models, simplify
    >>> with direct_programs(), shared_verifications():
    ...     simplify(models.planar2r(), "invariant", keep=0.0, fixes=False).feasible
    True
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from ..synthesis.conic import solve_direct

__all__ = ["direct_programs", "shared_verifications", "solve_direct"]


@contextmanager
def direct_programs() -> Iterator[None]:
    """Within the block, ``solve_design`` builds the programs it can for Clarabel directly
    (:func:`dynsimp.synthesis.conic.solve_direct`, the default).

    Example:
        >>> from dynsimp import models, simplify
        >>> with direct_programs():
        ...     simplify(models.planar2r(), "invariant", keep=0.0, fixes=False).feasible
        True
    """
    from ..synthesis.program import DIRECT

    token = DIRECT.set(solve_direct)
    try:
        yield
    finally:
        DIRECT.reset(token)


@contextmanager
def shared_verifications() -> Iterator[None]:
    """Within the block, :func:`dynsimp.synthesis.verify.verify` measures each robot object once
    (the same states, so the same figures): an atlas task verifies its arm once per goal and
    freedom.

    Example:
        >>> from dynsimp import models
        >>> from dynsimp.synthesis.verify import verify
        >>> arm = models.planar2r()
        >>> with shared_verifications():
        ...     verify(arm, 200) is verify(arm, 200)
        True
    """
    from ..synthesis.verify import MEMO

    token = MEMO.set({})
    try:
        yield
    finally:
        MEMO.reset(token)
