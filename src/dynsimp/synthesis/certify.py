"""The feasibility program of a set of requirements, built as a conic problem and handed to
Clarabel directly: the certificate of a structural obstacle (:func:`confirm_infeasible`) and the
questions :func:`dynsimp.synthesis.explain.culprits` asks (:func:`feasible`).

:func:`dynsimp.synthesis.simplify.simplify` confirms every obstacle the kinematics rules out
(:mod:`.structure`) with the convex program, one requirement at a time:
``solve_design(robot, [requirement], freedom, objective="feasibility")``. Through cvxpy each of
those programs costs a few tenths of a second of modelling (canonicalization), for a solve of a
few milliseconds; a 7-joint arm has a dozen obstacles or more. :func:`confirm_infeasible` builds
the *same* program without the modelling layer:

* the variables are the free parameters of the links the requirement involves, in natural units.
  ``solve_design`` holds every other parameter at its original value with an equality (a link the
  requirement does not involve, a massless link, the mass under ``redistribute``); here those
  values are substituted, which leaves the feasible set as it is;
* the equalities are the requirements' numerical row space (``program._row_basis``, the rows
  ``solve_design`` uses) and the rows that keep parts of links (``program._lock_rows``), the
  substituted parameters moved to the right-hand side; a locked link is substituted whole;
* the LMIs are the scaled pseudo-inertias with the realizability margin, as in ``solve_design``,
  one 4x4 positive-semidefinite cone per free link.

A solution is checked as ``solve_design`` checks it (projection onto the equalities and the locks, then every
body keeps half the margin), so the verdict "infeasible" has the same meaning as before: the
interior-point solver found the program infeasible, or the point it returned is not a
realizable design. Any other outcome of Clarabel (iteration limit, numerical trouble), and the
``counterweights`` freedom, go to ``solve_design`` itself, so nothing is confirmed on weaker
grounds than today.

Example:
    >>> from dynsimp import models
    >>> from dynsimp.synthesis.requirements import Goal, requirements
    >>> from dynsimp.synthesis.structure import obstacles
    >>> arm = models.puma560()
    >>> found = obstacles(arm, requirements(arm, Goal.parse("invariant")))
    >>> confirm_infeasible(arm, found[0][0], "redistribute")
    True
"""

from __future__ import annotations

import numpy as np

from ..core.regressor import barycentric_parameters, pseudo_inertia
from ..model import Robot
from .program import REALIZABILITY_MARGIN, _fixed_mask, _lock_rows, _project, _realizable, _row_basis, solve_design
from .requirements import Requirement, parameter_scales, reach


def confirm_infeasible(robot: Robot, requirement: Requirement, freedom: str = "redistribute") -> bool:
    """Whether the convex program finds no realizable design meeting ``requirement`` alone:
    what ``not solve_design(robot, [requirement], freedom, objective="feasibility").feasible``
    says, computed without cvxpy where possible (see the module docstring)."""
    return not feasible(robot, [requirement], freedom)


def feasible(
    robot: Robot,
    reqs: list[Requirement],
    freedom: str = "redistribute",
    locked: frozenset[int] = frozenset(),
    partial: tuple[tuple[int, str], ...] = (),
) -> bool:
    """Whether the convex program has a realizable design meeting every requirement of ``reqs``
    (with the links ``locked`` and the parts ``partial`` kept): what
    ``solve_design(robot, reqs, freedom, locked, partial=partial, objective="feasibility").feasible``
    says, built for Clarabel directly where possible (see the module docstring; the locked
    links and parts are substituted or kept by equalities, as there).

    Example:
        >>> from dynsimp import models
        >>> from dynsimp.synthesis.requirements import Goal, requirements
        >>> arm = models.planar2r()
        >>> feasible(arm, requirements(arm, Goal.parse("invariant")))
        True
    """
    rows = [r for r in reqs if len(r.rows)]
    if freedom in ("redistribute", "free") and rows:
        verdict = _clarabel_verdict(robot, rows, freedom, frozenset(locked), tuple(partial))
        if verdict is not None:
            return verdict
    # counterweights, nothing to meet, or not a clear answer: the modelled program decides
    return solve_design(robot, list(reqs), freedom, locked, partial=partial, objective="feasibility").feasible


def _clarabel_verdict(
    robot: Robot, reqs: list[Requirement], freedom: str, locked: frozenset[int], partial: tuple
) -> bool | None:
    """``True`` (a realizable design exists), ``False`` (none) or ``None`` (Clarabel gave no
    clear answer)."""
    from .cones import ConicProgram, status

    n = robot.dof
    phi0 = barycentric_parameters(robot)
    scales = parameter_scales(robot)
    length = reach(robot)
    x0 = phi0 / scales
    masses = phi0[:, 0]
    B_nat = np.vstack([r.rows for r in reqs]) * scales.ravel()
    size = np.linalg.norm(B_nat)
    untouched = {k for k in range(n) if np.linalg.norm(B_nat[:, 10 * k : 10 * k + 10]) <= 1e-12 * size}
    fixed = _fixed_mask(n, frozenset(locked | untouched), masses, freedom)
    free = ~fixed.ravel()
    columns = np.flatnonzero(free)  # the variables: free parameters, natural units
    if not len(columns):
        return None
    R = _row_basis(B_nat)
    L_rows, L_rhs = _lock_rows(partial, phi0, scales)
    flat0 = x0.ravel()
    program = ConicProgram(len(columns))
    for E, e in ((R, np.zeros(len(R))), (L_rows, L_rhs)):
        if len(E):  # E x = e with the fixed parameters moved to the right-hand side
            program.zero(E[:, free], -(e - E[:, ~free] @ flat0[~free]))
    D = np.diag([1.0 / length, 1.0 / length, 1.0 / length, 1.0])
    index = {c: i for i, c in enumerate(columns)}
    for k in range(n):
        if fixed[k].all():
            continue
        # D J(phi) D is linear in phi = x * scales: its value at the fixed part, plus one matrix
        # per free parameter
        constant = np.where(fixed[k], x0[k], 0.0) * scales[k]
        M0 = D @ pseudo_inertia(constant) @ D - REALIZABILITY_MARGIN * max(masses[k], 0.0) * np.eye(4)
        M = np.zeros((4, 4, len(columns)))
        for p in range(10):
            if not fixed[k, p]:
                M[:, :, index[10 * k + p]] = D @ pseudo_inertia(np.eye(10)[p] * scales[k, p]) @ D
        program.psd(M, M0)
    m = len(columns)
    solution = program.solve(np.zeros((m, m)), np.zeros(m))
    outcome = status(solution)
    if outcome in ("infeasible", "infeasible_inaccurate"):
        return False
    if outcome not in ("optimal", "optimal_inaccurate"):
        return None
    x = x0.copy().ravel()
    x[columns] = np.asarray(solution.x)
    x = _project(x.reshape(n, 10), B_nat, x0, fixed, L_rows, L_rhs)
    return _realizable(x * scales, fixed, masses, length)
