"""The design search as a convex program: linear equalities plus pseudo-inertia LMIs.

Variables are each link's ten barycentric parameters (in natural units, see
:func:`~dynsimp.synthesis.requirements.parameter_scales`). A body is *realizable* when its
pseudo-inertia ``J = [[Sigma, h], [h^T, m]]`` is positive semidefinite (Wensing, Kim, Slotine
2017); we ask a little more, ``J >= margin * m * diag(L^2, L^2, L^2, 1)`` with ``L`` the arm's
reach, so that no body degenerates into a line or a plane of mass (a body of finite thickness,
about ``sqrt(margin) * L``). With that margin the infeasibility of the program is a certificate:
no redistribution of mass in real bodies meets the goal.
"""

from __future__ import annotations

import warnings
from contextvars import ContextVar

import numpy as np

from ..core.regressor import barycentric_parameters, pseudo_inertia
from ..model import Robot
from .chatter import captured_stdout
from .cones import TOLERANCES
from .limits import box_coefficient, density_coefficient
from .requirements import Requirement, parameter_scales, reach
from .solution import (  # re-exported: the answer and its checks, shared with the direct construction
    GROWTH_TIE,
    REALIZABILITY_MARGIN,
    Design,
    _about_point,
    _fixed_mask,
    _lock_rows,
    _needed_scales,
    _project,
    _realizable,
    _row_basis,
)


class _Cvxpy:
    """``cvxpy``, imported on first use: it takes a second or two to import, and a verdict that
    solves no program (the original already meets the goal, ``--no-certify``) should not pay it."""

    def __getattr__(self, name: str):
        import cvxpy

        return getattr(cvxpy, name)


cp = _Cvxpy()

FREEDOMS = ("redistribute", "counterweights", "free")
#: What the program minimizes (see :func:`solve_design`); ``feasibility`` only asks whether a
#: design exists (the certificate of an impossible goal).
OBJECTIVES = ("nearest", "inertia", "mass", "feasibility")

#: Re-solves with reweighted spring stiffnesses that make a design with springs use few of them.
SPARSITY_PASSES = 3




def _conic(*args, **kwargs) -> Design | None:
    """:func:`dynsimp.synthesis.conic.solve_direct` (imported on first use: it imports this module)."""
    from .conic import solve_direct

    return solve_direct(*args, **kwargs)


#: Another construction of the same program, called with :func:`solve_design`'s arguments; it
#: returns a :class:`Design`, or ``None`` for what it does not build (cvxpy then models it). By
#: default the program built for Clarabel directly (:mod:`dynsimp.synthesis.conic`); ``None``
#: models every program with cvxpy (the independent construction the tests compare with).
DIRECT: ContextVar = ContextVar("DIRECT", default=_conic)

#: An opt-in memo of :func:`solve_design` (a dict; ``None``: off), keyed by the program's
#: inputs (the numbers, not the objects): ``simplify`` turns it on for a verdict and the fixes it
#: tries, which ask some programs twice (a limit relaxed to see whether it binds, then the fix
#: with that limit lifted).
SOLVES: ContextVar[dict | None] = ContextVar("SOLVES", default=None)


def _pseudo_inertia(phi_k, length: float):
    """Scaled pseudo-inertia ``D J D`` with ``D = diag(1/L, 1/L, 1/L, 1)``, affine in ``phi_k``:
    one constant ``16 x 10`` map (:func:`_pseudo_inertia_map`) and a reshape, so that cvxpy
    canonicalizes two nodes instead of a tree of sixteen scalar entries (most of the modelling
    time of a program)."""
    return cp.reshape(_pseudo_inertia_map(length) @ phi_k, (4, 4), order="C")


def _pseudo_inertia_map(length: float) -> np.ndarray:
    """The matrix ``M`` with ``vec(D J(phi) D) = M phi`` (row by row), from
    :func:`dynsimp.core.regressor.pseudo_inertia` at the unit vectors.

    Example:
        >>> phi = np.arange(1.0, 11.0)
        >>> D = np.diag([0.5, 0.5, 0.5, 1.0])
        >>> bool(np.allclose(_pseudo_inertia_map(2.0) @ phi, (D @ pseudo_inertia(phi) @ D).ravel()))
        True
    """
    D = np.diag([1.0 / length, 1.0 / length, 1.0 / length, 1.0])
    return np.column_stack([(D @ pseudo_inertia(unit) @ D).ravel() for unit in np.eye(10)])


def _psd(expr) -> cp.Constraint:
    return 0.5 * (expr + expr.T) >> 0


def solve_design(
    robot: Robot,
    requirements: list[Requirement],
    freedom: str = "redistribute",
    locked: frozenset[int] = frozenset(),
    best_effort: bool = False,
    partial: tuple[tuple[int, str], ...] = (),
    objective: str | None = None,
    max_added_mass: float | None = None,
    inertia_joints: tuple[int, ...] | None = None,
    envelopes: tuple | None = None,
    growth: bool = False,
    length: float | None = None,
    keep: float | tuple[float, ...] = 0.0,
    density: float | None = None,
    carried: np.ndarray | None = None,
    carried_range: np.ndarray | None = None,
    inertia_regressor: np.ndarray | None = None,
    springs=None,
) -> Design:
    """Find the nearest realizable parameters that satisfy every requirement.

    ``freedom``: ``redistribute`` keeps each link's mass, ``free`` lets masses change,
    ``counterweights`` adds a rigid body of any realizable shape to each unlocked link and
    minimizes the total added mass. ``locked`` holds 0-based link indices that keep their data;
    ``partial`` holds ``(k, part)`` pairs that keep one part of link ``k``: ``"mass"``, ``"com"``
    (the mass centre) or ``"inertia"`` (the central inertia, which implies the mass centre).
    With ``best_effort`` the requirements become the objective (least squares) instead of
    constraints, so there is always an answer.

    ``objective``: ``nearest`` (the design closest to the original, see
    :func:`_design_distance`; the default except with counterweights), ``mass`` (the least
    added mass: the default with ``counterweights``; with ``free``, the least total mass),
    ``inertia`` (the smallest largest diagonal GIM element ``i_jj(0)`` over ``inertia_joints``,
    0-based, default all: with a constant GIM the fastest arm that meets the goal), or
    ``feasibility`` (no objective: only whether a design exists). ``mass`` and ``inertia`` keep
    ``1e-6`` times the nearest-design distance as a tie-break. ``max_added_mass`` (kg) bounds
    the added mass (counterweights) or the growth of the total mass (``free``).

    ``envelopes`` (one :class:`~dynsimp.model.Envelope` or ``None`` per link) keeps each
    designed body -- with ``counterweights``, each added body -- inside its link's envelope:
    ``tr(J Q) >= 0`` for every quadric of the envelope (Wensing, Kim, Slotine 2018). With
    ``growth`` the envelopes may grow: link ``k``'s quadrics get ``+ (t_k - 1) m_k`` (``m_k`` the
    link's own mass; for ``redistribute`` exactly the scale ``s_k = sqrt(t_k)`` about the centre)
    and the program minimizes the largest ``t_k`` (plus ``1e-3`` times their sum, so each link
    reports its own); ``Design.growth`` is then the scale each link's design needs.

    The limits of :mod:`dynsimp.synthesis.limits`: each designed link is ``keep`` times its
    original (a float, or one per link) plus a moved body (physical, inside the envelope; with ``counterweights`` the
    original is kept whole and the counterweight is the moved body), and with ``density``
    (kg/m^3, ``None``: no cap) every moved body and counterweight obeys the density bound. The
    defaults here lift both (the program's maths alone); :func:`dynsimp.synthesis.simplify.simplify`
    passes its limits (:data:`~dynsimp.synthesis.limits.KEEP`, :data:`~dynsimp.synthesis.limits.DENSITY`).

    ``carried`` (``(n, 10)`` barycentric parameters, SI) are fixed bodies on the links that the
    design cannot change but the goal must hold with (a fixed tool, the parts behind locked
    joints): the requirements become ``B (phi + carried) = 0``. ``carried_range`` (``(n, 10)``)
    is a second set the requirements must also hold with; with ``best_effort`` the worse of
    the two residuals is minimized (a payload range: the worst case is at one of its ends).

    ``springs`` (a :class:`~dynsimp.synthesis.springs.SpringProgram`) adds candidate springs'
    ``(k, k r)`` as unknowns: requirements may then have rows on them too (columns after the
    links'; narrower rows act on the links only), and ``Design.springs`` holds the solution.

    Example:
        >>> from dynsimp import models
        >>> from dynsimp.synthesis.requirements import Goal, requirements
        >>> arm = models.planar2r()
        >>> design = solve_design(arm, requirements(arm, Goal.parse("invariant")))
        >>> design.feasible
        True
    """
    if freedom not in FREEDOMS:
        raise ValueError(f"unknown freedom {freedom!r}; use one of {', '.join(FREEDOMS)}")
    objective = objective or ("mass" if freedom == "counterweights" else "nearest")
    if objective not in OBJECTIVES:
        raise ValueError(f"unknown objective {objective!r}; use one of {', '.join(OBJECTIVES[:3])}")
    if objective == "mass" and freedom == "redistribute":
        raise ValueError("objective mass needs --freedom counterweights or free (redistribute keeps every mass)")
    arguments = (robot, requirements, freedom, locked, best_effort, partial, objective, max_added_mass, inertia_joints,
                 envelopes, growth, length, keep, density, carried, carried_range, inertia_regressor, springs)
    memo = SOLVES.get()
    key = None
    if memo is not None and springs is None and inertia_regressor is None and objective != "inertia":
        key = _memo_key(*arguments[:-2])
        if key in memo:
            return memo[key]
    design = _solve_design(*arguments)
    if key is not None:
        memo[key] = design
    return design


def _memo_key(robot, requirements, freedom, locked, best_effort, partial, objective, max_added_mass, inertia_joints,
              envelopes, growth, length, keep, density, carried, carried_range) -> tuple:
    """What a program is made of, as numbers (the arm's parameters and reach, the requirement
    rows, the envelopes' data and every option); ``keep`` does not enter a counterweights
    program (the link is kept whole)."""

    def data(array) -> tuple | None:
        return None if array is None else (np.shape(array), np.asarray(array, dtype=float).tobytes())

    rows = tuple(data(r.rows) for r in requirements)
    # every field that shapes the quadrics (an Envelope's repr leaves its bounding box out)
    envelope_data = None if envelopes is None else tuple(
        None if e is None else (e.kind, tuple(e.size), repr(e.origin), repr(e.box)) for e in envelopes
    )
    keep = 0.0 if freedom == "counterweights" else tuple(np.broadcast_to(np.asarray(keep, dtype=float), (robot.dof,)))
    return (data(barycentric_parameters(robot)), reach(robot) if length is None else float(length), rows, freedom,
            tuple(sorted(locked)), best_effort, tuple(partial), objective, max_added_mass, inertia_joints,
            envelope_data, growth, keep, density, data(carried), data(carried_range))


def _solve_design(robot, requirements, freedom, locked, best_effort, partial, objective, max_added_mass,
                  inertia_joints, envelopes, growth, length, keep, density, carried, carried_range, inertia_regressor,
                  springs) -> Design:
    """:func:`solve_design` once its arguments are checked and the memo asked."""
    direct = DIRECT.get()
    if direct is not None:
        design = direct(
            robot, requirements, freedom, locked, best_effort, partial, objective, max_added_mass, inertia_joints,
            envelopes, growth, length, keep, density, carried, carried_range, inertia_regressor, springs,
        )
        if design is not None:
            return design
    n = robot.dof
    phi0 = barycentric_parameters(robot)
    scales = parameter_scales(robot)
    length = reach(robot) if length is None else float(length)  # given for a closed-loop arm's stand-in
    x0 = phi0 / scales
    extra = 0 if springs is None else springs.size  # the springs' unknowns, after the links'
    width = 10 * n + extra
    B = np.vstack([_widened(r.rows, width) for r in requirements]) if requirements else np.zeros((0, width))
    all_scales = scales.ravel() if springs is None else np.concatenate([scales.ravel(), springs.scales])
    B_nat = B * all_scales  # acting on natural-unit parameters x (and springs z)
    c_nat = np.zeros(width) if carried is None else _widened((np.asarray(carried, dtype=float) / scales).ravel(), width)
    # the other end of a payload range: B (x + c2) = 0 too, which differs from B (x + c) = 0 by
    # B (c2 - c), fixed data the caller has checked; it matters only to a best effort
    c2_nat = (
        None if carried_range is None else _widened((np.asarray(carried_range, dtype=float) / scales).ravel(), width)
    )
    masses = phi0[:, 0]
    # a link that no requirement involves keeps its data exactly (nothing to gain by moving it)
    size = np.linalg.norm(B_nat) if len(B_nat) else 0.0
    untouched = {k for k in range(n) if np.linalg.norm(B_nat[:, 10 * k : 10 * k + 10]) <= 1e-12 * size}
    locked = frozenset(locked | untouched)
    z = cp.Variable(extra) if extra else None

    keeps = np.broadcast_to(np.asarray(keep, dtype=float), (n,))
    x = cp.Variable((n, 10))
    constraints: list[cp.Constraint] = []
    added = None
    stretch = cp.Variable(n) if growth and envelopes is not None else None  # t_k: squared scales
    if freedom == "counterweights":
        added = cp.Variable((n, 10))
        for k in range(n):
            if k in locked:
                constraints.append(added[k] == 0)
                continue
            a = cp.multiply(added[k], scales[k])
            # a counterweight is written as one uniform box (design.realize_counterweights): with
            # the density limit, every principal second moment at least a cube's no denser than
            # it, so that box is no denser either (stronger than the trace bound of moved mass)
            constraints += _box_dense_enough(a, density, length)
            constraints += _inside(_pseudo_inertia(a, length), envelopes, k, length, masses, stretch)
            # keep the counterweight near the link origin: its mass-weighted mean square distance
            # tr(Sigma)/m is at most one reach squared
            constraints.append((a[4] + a[5] + a[6]) / 2 <= length**2 * a[0])
        constraints.append(x == x0 + added)
    for k in range(n):
        if k in locked or (masses[k] == 0.0 and freedom != "free"):
            constraints.append(x[k] == x0[k])
            continue
        if freedom == "redistribute":
            constraints.append(x[k, 0] == x0[k, 0])
        J = _pseudo_inertia(cp.multiply(x[k], scales[k]), length)
        margin = REALIZABILITY_MARGIN * max(masses[k], 0.0)
        constraints.append(_psd(J - margin * np.eye(4)))
        if added is None:
            # the structure kept: the design is keep * original + a moved physical body, and only
            # the moved body must fit the envelope and the density (the kept part is the link)
            kept = float(keeps[k])
            moved = cp.multiply(x[k] - kept * x0[k], scales[k]) if kept > 0 else cp.multiply(x[k], scales[k])
            J_moved = _pseudo_inertia(moved, length) if kept > 0 else J
            if kept > 0:
                constraints.append(_psd(J_moved))
                # no mass, no moments: a moved body of zero mass is nothing (mean square distance
                # from the link origin at most twice the reach, squared, which no real link nears)
                constraints.append((moved[4] + moved[5] + moved[6]) / 2 <= 4 * length**2 * moved[0])
            moved_mass = (1.0 - kept) * masses if freedom == "redistribute" else masses
            constraints += _inside(J_moved, envelopes, k, length, moved_mass, stretch)
            constraints += _dense_enough(moved, density, length)
    unknowns = cp.vec(x, order="C") if z is None else cp.hstack([cp.vec(x, order="C"), z])
    if z is not None:
        constraints += springs.constraints(z, cp)
    violation = B_nat @ (unknowns + c_nat) if len(B_nat) else None
    violation_other = B_nat @ (unknowns + c2_nat) if len(B_nat) and c2_nat is not None else None
    if violation is not None and not best_effort:
        # as constraints, the rows' numerical row space: rounded input numbers (1.5708 for a right
        # angle) make rows nearly dependent, and such a system stalls the interior-point solver
        R = _row_basis(B_nat)
        constraints.append(R @ unknowns == -(R @ c_nat))
    L_rows, L_rhs = _lock_rows(partial, phi0, scales)
    L_rows = _widened(L_rows, width)
    if len(L_rows):
        constraints.append(L_rows @ unknowns == L_rhs)
    if max_added_mass is not None:
        mass_growth = cp.sum(cp.multiply(x[:, 0] - x0[:, 0], scales[:, 0]))
        constraints.append(mass_growth <= float(max_added_mass))
    largest_diagonal = (
        _largest_diagonal(robot, x, scales, inertia_joints, inertia_regressor) if objective == "inertia" else None
    )
    centres = np.array([p[1:4] / p[0] if p[0] > 0 else np.zeros(3) for p in phi0])
    status = "not solved"
    largest = None
    if stretch is not None:
        largest = cp.Variable()
        constraints += [stretch >= 1, stretch <= largest]
    # (the program before negligible counterweights are dropped: the box fit's last resort uses it)
    constraints_before, locked_before = len(constraints), locked
    for _ in range(4):  # re-linearize the central inertia about the design's mass centres
        distance = _design_distance(x, x0, phi0, scales, centres) if objective != "feasibility" else None
        if objective == "feasibility":
            cost = cp.Constant(0.0)
        elif objective == "mass" and added is not None:
            cost = cp.sum(added[:, 0]) + 1e-6 * cp.sum_squares(added)
        elif objective == "mass":
            cost = cp.sum(x[:, 0]) + 1e-6 * distance
        elif objective == "inertia":
            cost = largest_diagonal + 1e-6 * distance
        else:
            cost = distance
        if best_effort and violation is not None:
            worst = cp.sum_squares(violation)
            if violation_other is not None:  # a payload range: the worse of its two ends
                worst = cp.maximum(worst, cp.sum_squares(violation_other))
            cost = 1e6 * worst + cost
        if largest is not None:  # the smallest growth of the envelopes that admits a design
            cost = largest + 1e-3 * cp.sum(stretch)
            if added is not None:  # one counterweight of the many as good (the scale its box needs is its own)
                cost = cost + GROWTH_TIE * cp.sum_squares(added)
        plain = cost
        if z is not None and objective != "feasibility":  # among equal designs, the softest springs
            cost = cost + springs.cost(z, cp)
        status = _solve(cp.Problem(cp.Minimize(cost), constraints))
        if x.value is None or objective == "feasibility" or largest is not None:
            break
        if added is not None:
            # a counterweight of negligible mass is no counterweight: drop it and solve again
            negligible = [
                k for k in range(n) if k not in locked and added.value[k, 0] * scales[k, 0] <= 1e-6 * scales[k, 0]
            ]
            if not negligible:
                break
            constraints += [added[k] == 0 for k in negligible]
            locked = locked | frozenset(negligible)
            continue
        if objective != "nearest":
            break
        phi_now = x.value * scales
        moved = np.array([p[1:4] / p[0] if p[0] > 0 else np.zeros(3) for p in phi_now])
        if np.abs(moved - centres).max() <= 1e-9 * length:
            break
        centres = moved
    if z is not None and x.value is not None and objective != "feasibility" and largest is None:
        # the total stiffness has many minimizers (several springs can store the same energy);
        # reweighted l1 (Candes, Wakin, Boyd 2008) picks one with few springs
        for _ in range(SPARSITY_PASSES):
            stiff = np.clip(z.value[0::4], 0.0, None)
            weights = 1.0 / (stiff + 1e-3 * max(float(stiff.max(initial=0.0)), 1e-12))
            weights *= len(weights) / weights.sum()
            again = _solve(cp.Problem(cp.Minimize(plain + springs.cost(z, cp, weights)), constraints))
            if z.value is None:
                break
            status = again
    if added is not None and envelopes is not None and largest is None and not best_effort and x.value is not None:
        # each counterweight is written as one uniform box: solve again until its corners are
        # inside the envelope (boxfit: a sufficient LMI per quadric, at references from the last answer)
        from .boxfit import OUTSIDE, counterweight_alone, fit_counterweights

        final_cost, final_constraints = cost, list(constraints)
        kept = [v for v in (x, added, z) if v is not None]  # what an answer is: their values

        def corners(extra: list) -> list[cp.Constraint]:
            return [_psd(cp.reshape(B.reshape(-1, 10) @ cp.multiply(added[k], scales[k]), B.shape[:2], order="C"))
                    for k, blocks in extra for B in blocks]  # fmt: skip

        def answer() -> list | None:
            return None if any(v.value is None for v in kept) else [np.array(v.value) for v in kept]

        def again(extra: list) -> tuple[str, float, list | None]:
            problem = cp.Problem(cp.Minimize(final_cost), final_constraints + corners(extra))
            return _solve(problem), problem.value, answer()

        def interior(extra: list) -> tuple[str, float, list | None]:
            problem = cp.Problem(cp.Minimize(cp.Constant(0.0)), final_constraints[:constraints_before] + corners(extra))
            return _solve(problem), problem.value, answer()

        def alone(k: int, values: list) -> tuple[np.ndarray, np.ndarray]:
            now = np.concatenate([values[0].ravel(), [] if z is None else values[2]])
            return counterweight_alone(R if violation is not None else None, c_nat, now, k, x0[k], scales[k])

        status, chosen = fit_counterweights(
            again, lambda values: values[1] * scales, answer(),
            envelopes, [k for k in range(n) if k not in locked_before], scales[:, 0], status,
            refine=objective != "feasibility", alone=alone,
            box=None if density is None else box_coefficient(density),
            interior=interior if objective != "feasibility" else None,
        )  # fmt: skip
        if status == OUTSIDE:
            return Design(status, None, None, float("inf"))
        for variable, value in zip(kept, chosen or (), strict=False):  # (None: the answer as it is)
            variable.value = value
    if x.value is None or (z is not None and z.value is None):
        return Design(status, None, None, float("inf"))
    fixed = _fixed_mask(n, locked, masses, freedom)
    if z is not None:  # x and z projected together; unused springs stay exactly at zero
        unused = np.repeat(~springs.used(z.value * springs.scales), 4)
        start = np.concatenate([x.value.ravel(), z.value])
        origin = np.concatenate([x0.ravel(), np.zeros(extra)])
        both = _project(start, B_nat if not best_effort else B_nat[:0], origin,
                        np.concatenate([fixed.ravel(), unused]), L_rows, L_rhs, c_nat)  # fmt: skip
        x_value, z_value = both[: 10 * n].reshape(n, 10), both[10 * n :]
    else:
        x_value = _project(x.value, B_nat if not best_effort else B_nat[:0], x0, fixed, L_rows, L_rhs, c_nat)
        z_value = np.zeros(0)
    phi = x_value * scales
    if not best_effort and not _realizable(phi, fixed, masses, length):
        # the solver's answer sits on (or beyond) the realizability margin: not shown feasible
        return Design("not realizable", None, None, float("inf"))
    solution = np.concatenate([x_value.ravel(), z_value])
    residual = float(np.linalg.norm(B_nat @ (solution + c_nat))) if len(B_nat) else 0.0
    scales_needed = None
    if stretch is not None:
        scales_needed = _needed_scales(phi - phi0 if added is not None else phi, envelopes, fixed, added is not None)
    sprung = None if z is None else (z_value * springs.scales).reshape(-1, 4)
    return Design(status, phi, phi - phi0 if added is not None else None, residual, scales_needed, sprung)


def _widened(rows: np.ndarray, width: int) -> np.ndarray:
    """Rows (or a vector) padded with zero columns to ``width``: what acts on the links only
    acts on no spring."""
    rows = np.asarray(rows, dtype=float)
    missing = width - rows.shape[-1]
    if missing <= 0:
        return rows
    return np.concatenate([rows, np.zeros((*rows.shape[:-1], missing))], axis=-1)


def _dense_enough(body, density: float | None, length: float) -> list[cp.Constraint]:
    """The density bound of :mod:`dynsimp.synthesis.limits` on a body given by its ten
    barycentric parameters (SI, affine expressions): ``tr(Sigma) >= |h|^2 / m + c_rho m^(5/3)``,
    as ``tr(Sigma) >= s + t``, ``s >= |h|^2 / m`` (quadratic over linear) and
    ``t >= c_rho m^(5/3)`` (a power), everything divided by the reach squared to be of order one."""
    if density is None:
        return []
    c = density_coefficient(density)
    m = body[0]
    trace_sigma = (body[4] + body[5] + body[6]) / 2
    L2 = length**2
    return [trace_sigma / L2 >= cp.quad_over_lin(body[1:4] / length, m) + (c / L2) * cp.power(m, 5.0 / 3.0)]


def _box_dense_enough(body, density: float | None, length: float) -> list[cp.Constraint]:
    """A physical body whose uniform box (same mass, mass centre and inertia) is no denser than
    ``density``: ``Sigma_c >= t I`` with ``t >= c_box m^(5/3)``
    (:func:`~dynsimp.synthesis.limits.box_coefficient`), i.e. the LMI ``J - diag(t, t, t, 0) >= 0``
    (Schur: ``Sigma - t I - h h^T / m >= 0``) and a power cone; without a density,
    ``J >= margin m I`` (scaled, with the links' realizability margin: a body of finite thickness,
    not a rod or a plate at the cone's edge, which the answer's projection onto the equalities
    could push out of it)."""
    J = _pseudo_inertia(body, length)
    if density is None:
        return [_psd(J - REALIZABILITY_MARGIN * J[3, 3] * np.eye(4))]
    t = cp.Variable(nonneg=True)  # t / L^2, the smallest principal second moment allowed
    c = box_coefficient(density) / length**2
    return [_psd(J - cp.multiply(t, np.diag([1.0, 1.0, 1.0, 0.0]))), t >= c * cp.power(body[0], 5.0 / 3.0)]


def _inside(J, envelopes, k: int, length: float, masses: np.ndarray, stretch) -> list[cp.Constraint]:
    """``tr(J Q) >= 0`` for each quadric of link ``k``'s envelope, with ``J`` the program's scaled
    pseudo-inertia ``D J D`` (so ``Q`` is scaled by ``D^-1``); with ``stretch`` (growth) the
    quadric's constant grows by ``(t_k - 1)`` times the link's mass."""
    envelope = None if envelopes is None else envelopes[k]
    if envelope is None:
        return []
    from .envelopes import quadrics

    D_inv = np.diag([length, length, length, 1.0])
    out = []
    for Q, _ in quadrics(envelope):
        form = cp.sum(cp.multiply(J, D_inv @ Q @ D_inv))
        if stretch is not None:
            form = form + (stretch[k] - 1.0) * max(masses[k], 0.0)
        out.append(form >= 0)
    return out


def _largest_diagonal(robot: Robot, x, scales: np.ndarray, joints: tuple[int, ...] | None, regressor=None):
    """``max_j i_jj(q = 0)`` over ``joints`` (0-based), affine in the natural-unit parameters,
    divided by the original's largest one so that the objective is of order one. ``regressor``
    ``(n_a, n_a, 10 n)``: the GIM's regressor where it is measured instead (a closed-loop arm's
    reduced one at its reference; the serial stand-in's own kinematics are not the arm's)."""
    from ..core.regressor import gim_regressor

    if regressor is None:
        n = robot.dof
        regressor = gim_regressor(robot, np.zeros((1, n))).reshape(n, n, 10 * n)
    n = regressor.shape[0]
    Y = np.asarray(regressor) * scales.ravel()
    joints = tuple(range(n)) if joints is None else tuple(joints)
    rows = np.array([Y[j, j] for j in joints])
    size = max(float(np.abs(rows @ (barycentric_parameters(robot) / scales).ravel()).max()), 1e-300)
    return cp.max(rows @ cp.vec(x, order="C")) / size


def _design_distance(x, x0: np.ndarray, phi0: np.ndarray, scales: np.ndarray, centres: np.ndarray):
    """How far a design is from the original, in natural units: its mass, first moment, and
    its inertia about ``centres`` (the design's mass centres, as estimated so far) against the
    original *central* inertia -- so that moving a mass centre does not by itself count as a
    change of the body's shape. The central inertia is not linear in the parameters; the
    caller re-solves with updated ``centres`` until they settle."""
    terms = []
    for k in range(len(x0)):
        m = phi0[k, 0]
        original_centre = phi0[k, 1:4] / m if m > 0 else np.zeros(3)
        target = _about_point(original_centre) @ phi0[k]  # (m, h, central inertia)
        A = _about_point(centres[k]) * scales[k][None, :]  # natural units in
        terms.append(cp.sum_squares(cp.multiply(A @ x[k] - target, 1.0 / scales[k])))
    return cp.sum(terms)


def _solve(problem: cp.Problem) -> str:
    """Clarabel first (interior point, accurate); SCS, at tight tolerances, if Clarabel fails
    outright. The caller checks realizability of whatever comes back."""
    tight_scs = {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 200_000}
    for solver, options in (("CLARABEL", TOLERANCES), ("SCS", tight_scs)):
        try:
            # "may be inaccurate": the caller checks the answer itself; the solvers' own printing
            # (SCS's C code writes to descriptor 1) must not reach a --json stdout
            with warnings.catch_warnings(), captured_stdout():
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=solver, **options)
            return str(problem.status)
        except cp.SolverError:
            continue
    return "solver_error"

