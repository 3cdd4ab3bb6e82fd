"""Simplification synthesis: what the parameters must satisfy for an invariant, decoupled or
balanced arm, the nearest realizable design that does it, and its numerical verification.

The serial synthesis is :mod:`dynsimp.synthesis.simplify`, the closed-loop one
:mod:`dynsimp.synthesis.closed_loop`; :func:`simplify` hands an arm to the one for its type.

Example:
    >>> import dynsimp
    >>> result = dynsimp.simplify(dynsimp.models.planar2r(), "invariant", freedom="counterweights",
    ...                           envelope_margin=0.1)
    >>> result.feasible, result.verification.configurations
    (True, 10000)
    >>> dynsimp.simplify(dynsimp.models.planar2r(), "decoupled").reason  # doctest: +ELLIPSIS
    'joints 1 and 2 have parallel axes: ...'
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..model import Robot
from .price import Price
from .program import FREEDOMS
from .requirements import Goal
from .simplify import SimplifyResult
from .simplify import simplify as simplify_serial

if TYPE_CHECKING:
    from ..loops import ClosedLoopRobot
    from .closed_loop import LoopSimplifyResult

__all__ = ["FREEDOMS", "Goal", "Price", "SimplifyResult", "simplify", "simplify_serial"]

def simplify(
    robot: Robot | ClosedLoopRobot, goal: str | Goal, **options: Any
) -> SimplifyResult | LoopSimplifyResult:
    """Make the arm's dynamics invariant / decoupled, or gravity balanced, by changing inertial
    data only: :func:`dynsimp.synthesis.simplify.simplify` for a serial :class:`~dynsimp.model.Robot`
    (every keyword documented there), :func:`dynsimp.synthesis.closed_loop.simplify_closed_loop`
    for a :class:`~dynsimp.loops.ClosedLoopRobot` (it refuses, naming it, a kinematic change:
    :data:`dynsimp.synthesis.closed_loop.SERIAL_ONLY`; ``certify`` has nothing to certify
    there: closed-loop goals have no structural obstacles).

    Example:
        >>> import dynsimp
        >>> result = dynsimp.simplify(dynsimp.models.fivebar(), "decoupled", configurations=300)
        >>> result.feasible, result.goal.names
        (True, ['invariant', 'decoupled'])
        >>> dynsimp.simplify(dynsimp.models.fivebar(), "invariant", joints="1", configurations=300).goal.label
        'invariant (joints 1)'
    """
    if isinstance(robot, Robot):
        from .verify import MEMO

        if MEMO.get() is not None:  # a caller's memo (the atlas) already shares them
            return simplify_serial(robot, goal, **options)
        # one verification per arm and state count for the whole call: the fixes it tries solve
        # again for the same arm, and measured the same states would give the same figures
        token = MEMO.set({})
        try:
            return simplify_serial(robot, goal, **options)
        finally:
            MEMO.reset(token)
    from ..loops import ClosedLoopRobot

    if not isinstance(robot, ClosedLoopRobot):
        raise TypeError(f"simplify takes a Robot or a ClosedLoopRobot, got {type(robot).__name__}")
    from .closed_loop import refuse_serial_only, simplify_closed_loop

    options = dict(options)
    refuse_serial_only(robot, options)
    options.pop("certify", None)
    return simplify_closed_loop(robot, goal, **options)
