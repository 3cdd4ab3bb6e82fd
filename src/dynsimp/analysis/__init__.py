"""Analytic GIM elements and gravity torques, and the joints each one depends on (issue 3).

:func:`analyze` writes every lower-triangle element ``i_ij`` of the Generalized Inertia Matrix and
every gravity torque ``g_i`` of a serial arm as a compact formula, derived exactly from the DeNOC
composite-body form (seed eqs. 7-12; see :mod:`dynsimp.analysis.derive`), classifies it as
``zero``, ``constant`` or ``varying`` and lists the joints whose variable it contains.

* Joint variables are ``q1..qn`` in expressions (``\\theta_k`` for revolute, ``b_k`` for
  prismatic joints in LaTeX).
* ``symbolic`` keeps model parameters as symbols: ``None``, a list of names such as
  ``["a2", "m3", "c3", "I3"]`` (a vector or tensor name means all its components), a string of
  names, or a keyword ``"inertial"``, ``"kinematic"`` or ``"all"``. The names are listed in
  :mod:`dynsimp.analysis.parameters`: ``m3``; ``c3x c3y c3z`` (mass centre in the link frame);
  ``I3xx I3yy I3zz I3xy I3xz I3yz`` (inertia about the mass centre); DH ``a3``, ``alpha3``,
  ``b3`` (revolute), ``theta3`` (prismatic); URDF ``r3x r3y r3z`` (joint origin).
* Numbers of the model are made exact (``0.425`` is ``17/40``; angles within
  ``ANGLE_SNAP_TOLERANCE`` of a multiple of ``pi/12`` become that multiple) and a term counts
  only above ``RELATIVE_TOLERANCE`` times the element's scale: see
  :mod:`dynsimp.analysis.tolerance`.

Example:
    >>> from dynsimp import models
    >>> from dynsimp.analysis import analyze
    >>> a = analyze(models.saha3(), symbolic=["m3", "c3", "I3", "a3"])
    >>> a.element(3, 3).expression
    I3zz + a3**2*m3 + 2*a3*c3x*m3 + c3x**2*m3 + c3y**2*m3
    >>> a.element(3, 1).classification, a.element(2, 2).depends_on
    ('varying', (3,))
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ..model import Robot
from .tolerance import ANGLE_SNAP_TOLERANCE, RELATIVE_TOLERANCE

if TYPE_CHECKING:
    from ..loops import ClosedLoopRobot
    from .derive import SnappedAngle
    from .parameters import parameter_table, resolve_symbolic
    from .result import Analysis, Element

# The symbolic machinery (sympy) loads on first use: a command that needs only the tolerances
# (a structural verdict, the numeric core) should not pay its import.
_LAZY = {
    "SnappedAngle": "derive",
    "parameter_table": "parameters",
    "resolve_symbolic": "parameters",
    "Analysis": "result",
    "Element": "result",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def analyze(robot: Robot | ClosedLoopRobot, symbolic: str | list[str] | tuple[str, ...] | None = None) -> Analysis:
    """Analyze every GIM element and gravity torque of ``robot`` (see the module docstring).

    Raises :class:`~dynsimp.model.ModelError` for an unknown symbolic parameter name.

    Example:
        >>> from dynsimp import models
        >>> analyze(models.planar2r()).coriolis_vanishes
        False
    """
    if not isinstance(robot, Robot):  # a closed-loop arm: the reduced dynamics' analysis
        from ..loops import ClosedLoopRobot

        if not isinstance(robot, ClosedLoopRobot):
            raise TypeError(f"analyze takes a Robot or a ClosedLoopRobot, got {type(robot).__name__}")
        if symbolic:
            raise ValueError(f"{robot.name} is a closed-loop arm: symbolic parameters are not supported for it yet")
        from .closed_loop import analyze_closed_loop

        return analyze_closed_loop(robot)
    from . import derive as derivation  # the module (looked up on use: tests count its calls)
    from .parameters import resolve_symbolic
    from .result import Analysis

    names = resolve_symbolic(robot, symbolic)
    return Analysis(robot, derivation.derive(robot, names))


def analyze_gravity(robot: Robot, symbolic: str | list[str] | tuple[str, ...] | None = None) -> Analysis:
    """The gravity torques of ``analyze(robot, symbolic)`` -- the same polynomials, terms and
    classes -- without its GIM elements (``gim`` is empty): what a goal on the gravity torques
    alone (``balanced``) needs, a fraction of the symbolic work with every parameter symbolic.

    A gravity torque's tolerance scale uses the size of the diagonal GIM element (see
    :mod:`dynsimp.analysis.tolerance`), which this derivation bounds from above instead of
    deriving (:func:`dynsimp.analysis.derive.derive_gravity`): when every term of every torque
    is larger than the tolerance times the scale that bound gives, the full analysis keeps every
    term too and the two agree; otherwise (a term near the tolerance) the full analysis is
    derived and returned. The gravity elements' ``scale`` is then the bound's, not the exact one.

    Example:
        >>> from dynsimp import models
        >>> arm = models.saha3()
        >>> [g.expression for g in analyze_gravity(arm, "all").gravity] == [
        ...     g.expression for g in analyze(arm, "all").gravity]
        True
    """
    from . import derive as derivation
    from .parameters import resolve_symbolic
    from .result import Analysis

    if not isinstance(robot, Robot):  # a closed-loop arm: its own analysis
        return analyze(robot, symbolic)
    names = resolve_symbolic(robot, symbolic)
    result = Analysis(robot, derivation.derive_gravity(robot, names))
    if any(g.residual or len(g.polynomial) != len(g.full_polynomial) for g in result.gravity):
        return analyze(robot, list(names))  # a term at the bound's tolerance: the exact scale decides
    return result


def with_values(analysis: Analysis, symbolic: str | list[str] | tuple[str, ...] | None = None) -> Analysis:
    """``analyze(analysis.robot, symbolic)`` -- the parameters not in ``symbolic`` numbers --
    from an analysis that keeps more of them symbolic, without a second derivation (the same
    exact polynomials: :func:`dynsimp.analysis.derive.with_values`); ``symbolic=None``: every
    parameter a number. Derived again only when ``symbolic`` asks for a parameter the analysis
    does not keep.

    Example:
        >>> from dynsimp import models
        >>> arm = models.planar2r()
        >>> with_values(analyze(arm, symbolic="inertial")).element(2, 1).expression == analyze(arm).element(
        ...     2, 1).expression
        True
        >>> every = analyze(arm, symbolic="all")   # lengths and twists too: the alternatives' analysis
        >>> with_values(every, "inertial").element(2, 1).expression == analyze(arm, "inertial").element(
        ...     2, 1).expression
        True
    """
    from . import derive as derivation
    from .parameters import resolve_symbolic
    from .result import Analysis

    names = resolve_symbolic(analysis.robot, symbolic)
    numeric = derivation.with_values(analysis._derivation, analysis.robot, names)
    return analyze(analysis.robot, list(names)) if numeric is None else Analysis(analysis.robot, numeric)


__all__ = [
    "ANGLE_SNAP_TOLERANCE",
    "RELATIVE_TOLERANCE",
    "Analysis",
    "Element",
    "SnappedAngle",
    "analyze",
    "analyze_gravity",
    "parameter_table",
    "resolve_symbolic",
    "with_values",
]
