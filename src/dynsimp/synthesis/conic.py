"""The design program of :func:`dynsimp.synthesis.program.solve_design`, built as a conic
problem and handed to Clarabel directly.

A ``simplify`` verdict solves a dozen convex programs or more (the design, the limits that bind,
the envelope growth, each fix tried: another freedom, a limit lifted, room). Through cvxpy each
costs a few tenths of a second of modelling (canonicalization) for a few milliseconds of
solving. :func:`solve_direct` builds the *same* program row by row:

* the variables: each link's ten parameters in natural units ``x`` (and the counterweights'
  ``added``, the envelope scales ``t`` and their largest, two auxiliaries per density bound);
* the cones, constraint by constraint as ``solve_design`` writes them: equalities (the
  requirement's numerical row space, kept and massless links, the masses under
  ``redistribute``, ``x = x0 + added``, the parts of links locked), the scaled pseudo-inertias
  with the realizability margin (4x4 PSD cones), the structure kept (``keep``), the envelopes'
  ``tr(J Q) >= 0``, the added-mass bound, the density bound of moved mass as one second-order
  cone (``|h|^2 / m <= s``) and one power cone (``c m^(5/3) <= t``), and a counterweight's box
  bound as one PSD cone (``J - diag(t, t, t, 0)``) and one power cone (``c_box m^(5/3) <= t``);
* the objective as Clarabel's quadratic ``1/2 z'Pz + q'z``: the distance to the original
  (re-linearized about the design's mass centres, at most four times, as ``solve_design``
  does), the least added mass (dropping negligible counterweights and solving again), the
  least envelope growth, or nothing (feasibility).

The power cones are Clarabel's own; cvxpy writes ``m^(5/3)`` as a tower of second-order cones,
on which Clarabel can stall (the Panda's ``balanced --freedom free --keep 0``: insufficient
progress at the third re-linearization, then seconds of SCS).

The answer goes through ``solve_design``'s own post-processing (projection onto the equalities
and locks, every body keeping half the margin, the growth each link needs), so a design means
what it means there. What this module does not build (a best effort, the ``inertia``
objective, a payload range, springs) and every outcome of Clarabel other than solved or
infeasible (iteration limit, numerical trouble) returns ``None``: ``solve_design`` then models
the program with cvxpy, exactly as without it. ``solve_design`` calls it first through its
``DIRECT`` hook (set it to ``None`` to model every program with cvxpy).

Example:
    >>> from dynsimp import models
    >>> from dynsimp.synthesis.program import DIRECT, solve_design
    >>> from dynsimp.synthesis.requirements import Goal, requirements
    >>> arm = models.planar2r()
    >>> reqs = requirements(arm, Goal.parse("invariant"))
    >>> fast = solve_direct(arm, reqs, "redistribute", keep=0.5)
    >>> token = DIRECT.set(None)           # cvxpy's modelling of the same program
    >>> slow = solve_design(arm, reqs, "redistribute", keep=0.5)
    >>> DIRECT.reset(token)
    >>> fast.feasible, slow.feasible, bool(abs(fast.phi - slow.phi).max() < 1e-6 * abs(slow.phi).max())
    (True, True, True)
"""

from __future__ import annotations

import numpy as np

from ..core.regressor import barycentric_parameters, pseudo_inertia
from ..model import Robot
from .cones import ConicProgram
from .cones import status as status_of
from .limits import box_coefficient, density_coefficient
from .requirements import Requirement, parameter_scales, reach
from .solution import (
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

__all__ = ["solve_direct"]

def solve_direct(
    robot: Robot,
    requirements: list[Requirement],
    freedom: str = "redistribute",
    locked: frozenset[int] = frozenset(),
    best_effort: bool = False,
    partial: tuple = (),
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
) -> Design | None:
    """``solve_design(...)`` (same arguments) without cvxpy, or ``None`` where this module does not
    build the program or Clarabel gives no clear answer (see the module docstring)."""
    objective = objective or ("mass" if freedom == "counterweights" else "nearest")
    if best_effort or objective not in ("nearest", "mass", "feasibility") or carried_range is not None:
        return None
    if springs is not None or (requirements and requirements[0].rows.shape[-1] != 10 * robot.dof):
        return None  # the springs' unknowns: cvxpy models them (synthesis.springs)
    n = robot.dof
    phi0 = barycentric_parameters(robot)
    scales = parameter_scales(robot)
    length = reach(robot) if length is None else float(length)
    x0 = phi0 / scales
    B = np.vstack([r.rows for r in requirements]) if requirements else np.zeros((0, 10 * n))
    B_nat = B * scales.ravel()
    c_nat = np.zeros(10 * n) if carried is None else (np.asarray(carried, dtype=float) / scales).ravel()
    masses = phi0[:, 0]
    size = np.linalg.norm(B_nat) if len(B_nat) else 0.0
    untouched = {k for k in range(n) if np.linalg.norm(B_nat[:, 10 * k : 10 * k + 10]) <= 1e-12 * size}
    locked = frozenset(locked | untouched)
    keeps = np.broadcast_to(np.asarray(keep, dtype=float), (n,))
    counterweights = freedom == "counterweights"
    stretching = growth and envelopes is not None

    # the variables: x (n x 10), added (n x 10), t (n), largest, then two per density bound
    X, ADDED = 0, 10 * n
    T = ADDED + (10 * n if counterweights else 0)
    LARGEST = T + (n if stretching else 0)
    AUX = LARGEST + (1 if stretching else 0)
    dense_bodies = 0 if density is None else n  # one body per link: the moved one, or the counterweight
    size_z = AUX + 2 * dense_bodies
    program = ConicProgram(size_z)
    aux = iter(range(AUX, size_z, 2))
    eye = np.eye(size_z)
    D = np.diag([1.0 / length, 1.0 / length, 1.0 / length, 1.0])
    basis = np.stack([D @ pseudo_inertia(np.eye(10)[p]) @ D for p in range(10)], axis=-1)  # (4, 4, 10)

    def body(start: int, k: int, kept: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """SI parameters ``(G, g)`` (10 x z, 10) of ``(v[k] - kept x0[k]) * scales[k]``."""
        G = eye[start + 10 * k : start + 10 * k + 10] * scales[k][:, None]
        return G, -kept * x0[k] * scales[k]

    def pseudo(G: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The scaled pseudo-inertia ``D J D`` of the body ``G z + g``: (4, 4, z), (4, 4)."""
        return np.tensordot(basis, G, axes=([2], [0])), basis @ g

    def inside(J: tuple[np.ndarray, np.ndarray], k: int, mass: np.ndarray) -> None:
        envelope = None if envelopes is None else envelopes[k]
        if envelope is None:
            return
        from ..synthesis.envelopes import quadrics

        D_inv = np.diag([length, length, length, 1.0])
        for Q, _ in quadrics(envelope):
            W = D_inv @ Q @ D_inv
            G, g = np.einsum("ijz,ij->z", J[0], W), float(np.sum(J[1] * W))
            if stretching:  # + (t_k - 1) m_k
                G = G + max(mass[k], 0.0) * eye[T + k]
                g -= max(mass[k], 0.0)
            program.nonnegative(G, g)

    def spread(G: np.ndarray, g: np.ndarray, bound: float) -> None:
        """``tr(Sigma) = (I_xx + I_yy + I_zz) / 2 <= bound * m``."""
        program.nonnegative(bound * G[0] - G[4:7].sum(axis=0) / 2, bound * g[0] - g[4:7].sum() / 2)

    def dense_enough(G: np.ndarray, g: np.ndarray) -> None:
        """``tr(Sigma) / L^2 >= |h / L|^2 / m + (c / L^2) m^(5/3)`` as ``tr(Sigma) / L^2 >= s + t``,
        ``|h / L|^2 <= s m`` (a second-order cone) and ``(c / L^2) m^(5/3) <= t`` (a power cone)."""
        if density is None:
            return
        s = next(aux)
        t = s + 1
        L2 = length**2
        c = density_coefficient(density) / L2
        program.nonnegative(G[4:7].sum(axis=0) / 2 / L2 - eye[s] - eye[t], g[4:7].sum() / 2 / L2)
        # (s + m, s - m, 2 h / L): |(s - m, 2 h / L)| <= s + m  <=>  |h / L|^2 <= s m, s, m >= 0
        rows = np.vstack([eye[s] + G[0], eye[s] - G[0], 2 * G[1:4] / length])
        program.add(rows, np.concatenate([[g[0], -g[0]], 2 * g[1:4] / length]), "soc")
        power(t, c, G, g)

    def power(t: int, c: float, G: np.ndarray, g: np.ndarray) -> None:
        """``c m^(5/3) <= z_t`` as the power cone ``(z_t / c)^(3/5) 1^(2/5) >= |m|``."""
        program.add(np.vstack([eye[t] / c, np.zeros(size_z), G[0]]), np.array([0.0, 1.0, g[0]]), "power", 0.6)

    def box_dense_enough(G: np.ndarray, g: np.ndarray) -> None:
        """A counterweight (written as one uniform box) no denser than ``density``, as
        ``program._box_dense_enough`` writes it: ``D J D - diag(t, t, t, 0) >= 0`` and
        ``t >= (c_box / L^2) m^(5/3)``; without a density, ``D J D >= margin m I``."""
        M, M0 = pseudo(G, g)
        if density is None:  # J >= margin m I, as program._box_dense_enough writes it
            eye4 = np.eye(4)
            program.psd(M - REALIZABILITY_MARGIN * eye4[:, :, None] * M[3, 3][None, None, :],
                        M0 - REALIZABILITY_MARGIN * M0[3, 3] * eye4)  # fmt: skip
            return
        t = next(aux)
        program.zero(eye[t + 1], np.zeros(1))  # the pair's second slot is unused here
        M = M.copy()
        M[:, :, t] -= np.diag([1.0, 1.0, 1.0, 0.0])
        program.psd(M, M0)
        program.nonnegative(eye[t], np.zeros(1))
        power(t, box_coefficient(density) / length**2, G, g)

    if counterweights:
        for k in range(n):
            if k in locked:
                program.zero(eye[ADDED + 10 * k : ADDED + 10 * k + 10], np.zeros(10))
                continue
            G, g = body(ADDED, k)
            box_dense_enough(G, g)
            inside(pseudo(G, g), k, masses)
            # the counterweight near the link origin: tr(Sigma) <= L^2 m
            spread(G, g, length**2)
        program.zero(eye[X : X + 10 * n] - eye[ADDED : ADDED + 10 * n], -x0.ravel())
    for k in range(n):
        rows = eye[X + 10 * k : X + 10 * k + 10]
        if k in locked or (masses[k] == 0.0 and freedom != "free"):
            program.zero(rows, -x0[k])
            continue
        if freedom == "redistribute":
            program.zero(rows[0], -x0[k, 0])
        G, g = body(X, k)
        M, M0 = pseudo(G, g)
        program.psd(M, M0 - REALIZABILITY_MARGIN * max(masses[k], 0.0) * np.eye(4))
        if not counterweights:
            kept = float(keeps[k])
            moved = body(X, k, kept)
            J_moved = pseudo(*moved)
            if kept > 0:
                program.psd(*J_moved)
                spread(*moved, 4 * length**2)
            moved_mass = (1.0 - kept) * masses if freedom == "redistribute" else masses
            inside(J_moved, k, moved_mass)
            dense_enough(*moved)
    if len(B_nat) and not best_effort:
        R = _row_basis(B_nat)
        program.zero(R @ eye[X : X + 10 * n], R @ c_nat)
    L_rows, L_rhs = _lock_rows(partial, phi0, scales)
    if len(L_rows):
        program.zero(L_rows @ eye[X : X + 10 * n], -L_rhs)
    if max_added_mass is not None:
        growth_row = sum(scales[k, 0] * eye[X + 10 * k] for k in range(n))
        program.nonnegative(-growth_row, float(max_added_mass) + float(scales[:, 0] @ x0[:, 0]))
    if stretching:
        program.nonnegative(eye[T : T + n], -np.ones(n))
        program.nonnegative(eye[LARGEST] - eye[T : T + n], np.zeros(n))

    centres = np.array([p[1:4] / p[0] if p[0] > 0 else np.zeros(3) for p in phi0])
    status, z, kept_status = "not solved", None, "not solved"
    # (the program before negligible counterweights are dropped: the box fit's last resort uses it)
    blocks_before, locked_before = len(program.blocks), locked
    for _ in range(4):  # re-linearize the central inertia about the design's mass centres
        P, q, constant = np.zeros((size_z, size_z)), np.zeros(size_z), 0.0
        if stretching:
            q[LARGEST] = 1.0
            q[T : T + n] = 1e-3
            if counterweights:
                P[ADDED : ADDED + 10 * n, ADDED : ADDED + 10 * n] = 2 * GROWTH_TIE * np.eye(10 * n)
        elif objective == "mass" and counterweights:
            q[[ADDED + 10 * k for k in range(n)]] = 1.0
            P[ADDED : ADDED + 10 * n, ADDED : ADDED + 10 * n] = 2e-6 * np.eye(10 * n)
        elif objective in ("nearest", "mass"):
            P, q, constant = _distance(x0, phi0, scales, centres, size_z, 1e-6 if objective == "mass" else 1.0)
            if objective == "mass":
                q[[X + 10 * k for k in range(n)]] += 1.0
        solution = program.solve(P, q)
        status = status_of(solution)
        if status is None and z is not None and objective == "nearest":
            # a re-linearization Clarabel stalls on (insufficient progress where the optimum is
            # degenerate: the Panda's balanced --freedom free --keep 0 drives three links' masses
            # to a fraction of a gram, every cone of those bodies at its apex): the design of
            # the previous linearization is a point of the same feasible set, and it is checked
            # like any other (projection, margin, verification, limits)
            status = kept_status
            break
        if status is None:
            return None
        z = np.asarray(solution.x) if status.startswith("optimal") else None
        kept_status = status
        if z is None or objective == "feasibility" or stretching:
            break
        if counterweights:
            # a counterweight of negligible mass is no counterweight: drop it and solve again
            negligible = [
                k for k in range(n)
                if k not in locked and z[ADDED + 10 * k] * scales[k, 0] <= 1e-6 * scales[k, 0]
            ]
            if not negligible:
                break
            for k in negligible:
                program.zero(eye[ADDED + 10 * k : ADDED + 10 * k + 10], np.zeros(10))
            locked = locked | frozenset(negligible)
            continue
        if objective != "nearest":
            break
        phi_now = z[X : X + 10 * n].reshape(n, 10) * scales
        moved_centres = np.array([p[1:4] / p[0] if p[0] > 0 else np.zeros(3) for p in phi_now])
        if np.abs(moved_centres - centres).max() <= 1e-9 * length:
            break
        centres = moved_centres
    if z is not None and counterweights and envelopes is not None and not stretching:
        # each counterweight is written as one uniform box: solve again until its corners are inside
        # the envelope (boxfit, as program.solve_design does it)
        status, z = _fit_boxes(program, P, q, constant, status, z, envelopes, blocks_before, ADDED,
                               [k for k in range(n) if k not in locked_before], scales, x0, c_nat,
                               R if len(B_nat) else None, X, density, objective == "feasibility")  # fmt: skip
    if z is None:
        return Design(status, None, None, float("inf"))
    fixed = _fixed_mask(n, locked, masses, freedom)
    x_value = _project(z[X : X + 10 * n].reshape(n, 10), B_nat, x0, fixed, L_rows, L_rhs, c_nat)
    phi = x_value * scales
    if not _realizable(phi, fixed, masses, length):
        return Design("not realizable", None, None, float("inf"))
    residual = float(np.linalg.norm(B_nat @ (x_value.ravel() + c_nat))) if len(B_nat) else 0.0
    needed = None
    if stretching:
        needed = _needed_scales(phi - phi0 if counterweights else phi, envelopes, fixed, counterweights)
    return Design(status, phi, phi - phi0 if counterweights else None, residual, needed)


def _fit_boxes(program: ConicProgram, P: np.ndarray, q: np.ndarray, constant: float, status: str, z: np.ndarray,
               envelopes: tuple, blocks_before: int, added: int, links: list[int], scales: np.ndarray,
               x0: np.ndarray, c_nat: np.ndarray, R: np.ndarray | None, X: int,
               density: float | None, feasibility: bool) -> tuple[str, np.ndarray | None]:  # fmt: skip
    """:func:`dynsimp.synthesis.boxfit.fit_counterweights` on the program built: its status and
    answer ``z``, or ``boxfit.OUTSIDE`` and ``None``. ``added``: where the counterweights'
    natural parameters start in ``z``; ``R``: the requirement rows (``R x + R c = 0``);
    ``feasibility``: the program has no objective (no refining passes, no last resort)."""
    from .boxfit import OUTSIDE, counterweight_alone, fit_counterweights

    n = len(x0)
    size_z = program.size

    def corners(extra: list) -> list:
        rows = ConicProgram(size_z)
        for k, blocks in extra:
            G = np.zeros((10, size_z))  # the SI parameters a = scales[k] * z[added + 10 k : ...]
            G[:, added + 10 * k : added + 10 * k + 10] = np.diag(scales[k])
            for B in blocks:
                rows.psd(np.tensordot(B, G, axes=([2], [0])), np.zeros(B.shape[:2]))
        return rows.blocks

    def solved(solution) -> tuple[str, float, np.ndarray | None]:
        outcome = status_of(solution) or "solver_error"
        if not outcome.startswith("optimal"):
            return outcome, float("inf"), None
        return outcome, float(solution.obj_val) + constant, np.asarray(solution.x)

    def again(extra: list) -> tuple[str, float, np.ndarray | None]:
        return solved(program.solve(P, q, corners(extra)))

    def interior(extra: list) -> tuple[str, float, np.ndarray | None]:
        before = ConicProgram(size_z)
        before.blocks = program.blocks[:blocks_before]
        outcome, _, answer = solved(before.solve(np.zeros((size_z, size_z)), np.zeros(size_z), corners(extra)))
        return outcome, 0.0, answer

    def alone(k: int, answer: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return counterweight_alone(R, c_nat, answer[X : X + 10 * n], k, x0[k], scales[k])

    status, z = fit_counterweights(
        again, lambda answer: answer[added : added + 10 * n].reshape(n, 10) * scales, z, envelopes, links,
        scales[:, 0], status, refine=not feasibility, alone=alone,
        box=None if density is None else box_coefficient(density), interior=None if feasibility else interior,
    )  # fmt: skip
    return status, None if status == OUTSIDE else z


def _distance(
    x0: np.ndarray, phi0: np.ndarray, scales: np.ndarray, centres: np.ndarray, size_z: int, weight: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """``weight`` times ``program._design_distance`` as ``1/2 z'Pz + q'z + constant``: per link
    ``|(A_k x_k - target_k) / scales_k|^2``."""
    n = len(x0)
    P, q, constant = np.zeros((size_z, size_z)), np.zeros(size_z), 0.0
    for k in range(n):
        m = phi0[k, 0]
        original_centre = phi0[k, 1:4] / m if m > 0 else np.zeros(3)
        target = _about_point(original_centre) @ phi0[k] / scales[k]
        W = _about_point(centres[k]) * scales[k][None, :] / scales[k][:, None]
        block = slice(10 * k, 10 * k + 10)
        P[block, block] = 2 * weight * W.T @ W
        q[block] = -2 * weight * W.T @ target
        constant += weight * float(target @ target)
    return P, q, constant
