"""Each counterweight is written as one uniform box (:func:`dynsimp.synthesis.design.box_of`); this
module keeps that box, all eight of its corners, inside its link's envelope.

**Why the moment bound is not enough.** The envelope bound ``tr(J Q) >= 0`` of Wensing, Kim and
Slotine holds on the *mean* of the quadric over the body's mass. A small box whose centre lies
just inside the envelope meets it, while its corners stick out: the bound says that *some* mass
distribution with these moments fits, not that the box written does.

**Where the corners are.** A uniform box of mass ``m`` with central second moment ``Sigma_c``
(eigenvalues ``s_i``) has half sides ``sqrt(3 s_i / m)``: every corner ``y`` (from the centre
``c``) has ``y^T (Sigma_c / m)^-1 y = 3 + 3 + 3 = 9``. So the box lies in the ellipsoid
``E_c = {c + y : y^T M^-1 y <= 1}``, ``M = 9 Sigma_c / m`` (its corners on ``E_c``'s surface: the
smallest ellipsoid through them); along any direction ``u`` the box reaches at most ``3`` times
its rms extent ``sqrt(u^T Sigma_c u / m)``.

**The exact condition for E_c.** Every quadric of an envelope (:func:`~dynsimp.synthesis.envelopes.quadrics`)
is ``1 - (x - e)^T A (x - e) >= 0`` with ``A = V V^T >= 0`` (an ellipsoid, or a slab or a radial
bound with a singular ``A``). ``E_c`` lies inside it iff some ``lambda`` in ``(0, 1)`` gives
``V^T (M / lambda + d d^T / (1 - lambda)) V <= I`` with ``d = c - e`` (the S-lemma; Boyd and
Vandenberghe, *Convex Optimization*, 8.4). Multiplied by ``m``, with ``h_e = h - m e``:

    ``m I - V^T ((9 / lambda) Sigma_c + h_e h_e^T / ((1 - lambda) m)) V >= 0``.

**Not convex, made convex.** The set of bodies whose box fits is not convex: two small boxes at
the two ends of an envelope each fit, and their sum is a body of the mean mass centre whose
central moment holds both ends' spread, so that its one box is three times longer than the
room. Two things make the condition convex. ``Sigma_c = Sigma_p - m (c - p)(c - p)^T`` for any
point ``p``, with ``Sigma_p`` the second moment about ``p`` (linear in ``J``), so
``Sigma_c <= Sigma_p`` and, for a fixed split ``lambda``, the Schur complement gives the LMI

    ``[[m I - (9 / lambda) V^T Sigma_p V, V^T h_e], [h_e^T V, (1 - lambda) m]] >= 0``

(linear in the pseudo-inertia): *sufficient*, and exact when ``p`` is the box's centre and
``lambda`` the best split. :func:`references` takes both from a solution; the program solves
again with them (a convex-concave procedure: a solution whose box fits stays feasible at its own
references, so each solve is no worse than the last).

**How conservative.** (1) ``E_c`` against the box: exact for a cube in a sphere (its corners are
on the sphere); a box aligned with a slab is held ``sqrt(3)`` times shorter along its normal than
it could be (``3`` rms instead of the half side, ``sqrt(3)`` rms), a thin rod in a sphere the same.
(2) The reference: a body whose centre moves by ``delta`` from ``p`` is treated as spread by
``m delta delta^T`` more; the re-solves bring ``p`` to the centre.

Example:
    >>> from dynsimp.model import Envelope
    >>> cube = [1.0, 0.3, 0, 0, *(2 * 0.1**2 / 12,) * 3, 0, 0, 0]    # a 0.1 m cube, 1 kg, at x = 0.3
    >>> cube[5] += 0.3**2; cube[6] += 0.3**2                          # its inertia about the origin
    >>> room = Envelope("sphere", (0.34,))
    >>> from dynsimp.synthesis.envelopes import needed_scale
    >>> round(needed_scale(np.array(cube), room), 3)   # the moment bound (<= 1) accepts it
    0.895
    >>> round(corner_scale(cube, room), 4)    # its far corners, (0.35, +-0.05, +-0.05), stick out
    1.0502
"""

from __future__ import annotations

import warnings

import numpy as np

from ..core.regressor import pseudo_inertia
from .chatter import captured_stdout
from .design import box_of
from .envelopes import quadrics

__all__ = [
    "BOX_PASSES", "OUTSIDE", "box_corners", "box_lmis", "corner_scale", "fit_counterweights", "fits", "references",
    "seek",
]

#: Solves again with the corner condition, at most: the first that fits, then better ones.
BOX_PASSES = 4
#: The split ``lambda`` is kept in ``[LAMBDA_MIN, 1 - LAMBDA_MIN]`` (a box of zero size or at the
#: centre exactly would ask for 0 or 1, where the LMI degenerates).
LAMBDA_MIN = 1e-3
#: The status of a program whose counterweight boxes no pass could fit inside the envelopes.
OUTSIDE = "counterweight box outside its envelope"
#: Relative slack of the post-hoc check (the solver meets its LMIs to about 1e-8).
CORNER_TOLERANCE = 1e-6


def box_corners(phi) -> np.ndarray:
    """The eight corners ``(8, 3)`` (link frame) of the uniform box written for a body with
    barycentric parameters ``phi`` (:func:`~dynsimp.synthesis.design.box_of`).

    Example:
        >>> phi = [2.0, 0.2, 0, 0, *(2 * 0.5**2 / 12 * 2,) * 3, 0, 0, 0]   # a 0.5 m cube at x = 0.1
        >>> phi[5] += 2 * 0.1**2; phi[6] += 2 * 0.1**2                     # about the origin
        >>> box_corners(phi).max(axis=0).round(12).tolist()
        [0.35, 0.25, 0.25]
    """
    phi = np.asarray(phi, dtype=float)
    sides, R = box_of(phi)
    centre = phi[1:4] / phi[0]
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    return centre + (signs * sides / 2.0) @ R.T


def corner_scale(phi, envelope) -> float:
    """How far the body's box reaches in ``envelope``: the largest normalized distance ``d(x)`` of
    a corner over the envelope's quadrics (each ``1 - d(x)^2``, :func:`~dynsimp.synthesis.envelopes.quadrics`);
    ``<= 1``: every corner inside (for a box, cylinder or mesh envelope: inside every slab too, i.e.
    inside the shape itself)."""
    points = np.column_stack([box_corners(phi), np.ones(8)])
    worst = max(float(np.max(1.0 - np.einsum("pi,ij,pj->p", points, Q, points))) for Q, _ in quadrics(envelope))
    return float(np.sqrt(max(worst, 0.0)))


def fits(phi, envelope) -> bool:
    """Whether the box of ``phi`` lies inside ``envelope`` (to :data:`CORNER_TOLERANCE`)."""
    return corner_scale(phi, envelope) <= 1.0 + CORNER_TOLERANCE


def _forms(envelope) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(V, e)`` of each quadric ``1 - (x - e)^T V V^T (x - e)`` of the envelope."""
    out = []
    for Q, _ in quadrics(envelope):
        A = -Q[:3, :3]
        w, U = np.linalg.eigh(A)
        keep = w > 1e-12 * w.max()
        V = U[:, keep] * np.sqrt(w[keep])
        out.append((V, np.linalg.pinv(A) @ Q[:3, 3]))  # A e = Q[:3, 3]; e off the range of A does not matter
    return out


def _split(V: np.ndarray, M: np.ndarray, d: np.ndarray) -> tuple[float, float]:
    """The split ``lambda`` minimizing ``lambda_max(V^T (M / lambda + d d^T / (1 - lambda)) V)``
    (convex in ``lambda``) and that value (``<= 1``: ``E_c`` inside the quadric)."""
    from scipy.optimize import minimize_scalar

    A, b = V.T @ M @ V, V.T @ d

    def size(lam: float) -> float:
        return float(np.linalg.eigvalsh(A / lam + np.outer(b, b) / (1.0 - lam)).max())

    if V.shape[1] == 1:  # a slab: a / lambda + b^2 / (1 - lambda) is least at sqrt(a) / (sqrt(a) + |b|)
        ra, rb = np.sqrt(max(float(A[0, 0]), 0.0)), abs(float(b[0]))
        lam = ra / (ra + rb) if ra + rb > 0 else 0.5
    else:
        lam = float(minimize_scalar(size, bounds=(LAMBDA_MIN, 1.0 - LAMBDA_MIN), method="bounded",
                                    options={"xatol": 1e-6}).x)  # fmt: skip
    lam = min(max(lam, LAMBDA_MIN), 1.0 - LAMBDA_MIN)
    return lam, size(lam)


def _spread(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The centre and ``M = 9 Sigma_c / m`` of ``E_c``."""
    J = pseudo_inertia(phi)
    m = J[3, 3]
    centre = J[:3, 3] / m
    return centre, 9.0 * (J[:3, :3] - m * np.outer(centre, centre)) / m


def references(phi, envelope, pull: float = 1.0) -> tuple[np.ndarray, list[float]]:
    """The reference point ``p`` and the split ``lambda`` per quadric of :func:`box_lmis`, from a
    solution's counterweight ``phi``: its box's centre when ``E_c`` fits; else the farthest point
    towards it from the envelope's centre at which ``E_c`` (same shape) fits, or the centre itself
    when it fits nowhere (the program must then shrink the box); each ``lambda`` the best split there.
    ``pull`` (``< 1``) moves a point found so towards the envelope's centre (after a pass that
    found nothing).

    Example:
        >>> from dynsimp.model import Envelope
        >>> p, splits = references([1.0, 0.0, 0, 0, *(2e-4,) * 3, 0, 0, 0], Envelope("sphere", (0.1,)))
        >>> p.tolist(), [round(s, 3) for s in splits]                   # centred: all split to the spread
        ([0.0, 0.0, 0.0], [0.999])
    """
    phi = np.asarray(phi, dtype=float)
    centre, M = _spread(phi)
    forms = _forms(envelope)

    def worst(p: np.ndarray) -> float:
        return max(_split(V, M, p - e)[1] for V, e in forms)

    p = centre
    if worst(centre) > 1.0:
        middle = envelope.centre
        if worst(middle) > 1.0:
            p = middle
        else:  # bisect on the segment from the envelope's centre to the box's
            lo, hi = 0.0, 1.0
            for _ in range(30):
                t = 0.5 * (lo + hi)
                lo, hi = (t, hi) if worst(middle + t * (centre - middle)) <= 1.0 else (lo, t)
            p = middle + pull * lo * (centre - middle)
    return p, [_split(V, M, p - e)[0] for V, e in forms]


def box_lmis(J, envelope, reference: tuple[np.ndarray, list[float]], mass_scale: float) -> list:
    """The corner condition on one counterweight: for each quadric ``(V, e)`` of ``envelope`` with
    the split ``lambda`` of ``reference = (c0, splits)`` (:func:`references`; ``c0`` the centre
    it is linearized at), ``kappa = 9 / lambda - 1 / (1 - lambda)`` and

    * ``kappa <= 0`` (``lambda >= 0.9``): ``[[m I - (9 / lambda) V^T Sigma_e V, g], [g^T, m]] >= 0``
      with ``g = sqrt(|kappa|) V^T h_e``, the exact condition for that split (no linearization);
    * ``kappa > 0``: ``m I - V^T ((9 / lambda) Sigma_e - kappa T) V >= 0`` with
      ``T = h_e c^T + c h_e^T - m c c^T``, ``c = c0 - e``: the tangent of ``h_e h_e^T / m`` at
      ``c0``, below it, so the condition is sufficient, exact for a body centred at ``c0``.

    ``J`` is the body's 4x4 pseudo-inertia (a cvxpy expression, SI); everything is divided by
    ``mass_scale`` (kg) to be of order one."""
    import cvxpy as cp

    c0, splits = reference
    m = J[3, 3]
    out = []
    for (V, e), lam in zip(_forms(envelope), splits, strict=True):
        r = V.shape[1]
        about_e = np.hstack([np.eye(3), -e[:, None]])  # [Sigma_e, h_e; h_e^T, m] = T J T^T
        sigma_e = V.T @ (about_e @ J @ about_e.T) @ V
        h_e = V.T @ (about_e @ J[:, 3])
        kappa = 9.0 / lam - 1.0 / (1.0 - lam)
        top = m * np.eye(r) - (9.0 / lam) * sigma_e
        if kappa > 0:
            c = V.T @ (np.asarray(c0, dtype=float) - e)
            tangent = cp.reshape(h_e, (r, 1), order="C") @ c[None, :]
            top = top + kappa * (tangent + tangent.T - m * np.outer(c, c))
            block = top
        elif kappa < -1e-9:  # top - |kappa| h_e h_e^T / m >= 0, by Schur's complement
            g = np.sqrt(-kappa) * h_e
            block = cp.bmat([[top, cp.reshape(g, (r, 1), order="C")],
                             [cp.reshape(g, (1, r), order="C"), cp.reshape(m, (1, 1), order="C")]])  # fmt: skip
        else:
            block = top
        block = block / mass_scale
        out.append(0.5 * (block + block.T) >> 0)
    return out


#: The split of the first pass when the answer's own references admit nothing: ``kappa = 0``,
#: the exact condition of a box held to ``sqrt(1 - 0.9)`` of the room off each quadric's centre.
SAFE_SPLIT = 0.9


#: Points tried along the segment from an envelope's centre to a box's (:func:`seek`).
SEEK_POINTS = 16


def seek(rows: np.ndarray, rhs: np.ndarray, envelope, phi, box: float | None, mass_scale: float):
    """References (:func:`references`) from which the program can find a box that fits, for a
    counterweight ``phi`` whose box sticks out, or ``None``. The linearization of
    :func:`box_lmis` only lets the centre move a little from its point, and a box sticking out
    must move in: so this solves the link's counterweight alone (``rows @ a = rhs``: the
    requirements with the other links as they are, ``a`` its SI parameters; its mass least) with
    the point tried at :data:`SEEK_POINTS` places from the box's centre towards the envelope's,
    the split leaving the spread the room the point leaves, and returns the references of the
    first that fits (a small program each). ``box``: the density limit's ``c_box``
    (:func:`dynsimp.synthesis.limits.box_coefficient`; ``None``: no density limit)."""
    import cvxpy as cp

    phi = np.asarray(phi, dtype=float)
    centre, middle = phi[1:4] / phi[0], envelope.centre
    forms = _forms(envelope)
    a = cp.Variable(10)
    unit = np.column_stack([pseudo_inertia(v).ravel() for v in np.eye(10)])  # vec(J) = unit @ a
    J = cp.reshape(unit @ a, (4, 4), order="C")
    base = [0.5 * (J + J.T) >> 0, a[0] >= 0]
    if len(rows):
        base.append(rows @ a == rhs)
    if box is not None:
        t = cp.Variable(nonneg=True)
        base += [0.5 * (J + J.T) - t * np.diag([1.0, 1.0, 1.0, 0.0]) >> 0,
                 t >= box * cp.power(a[0], 5.0 / 3.0)]  # fmt: skip
    for fraction in np.linspace(1.0, 0.0, SEEK_POINTS, endpoint=False):
        point = middle + fraction * (centre - middle)
        offsets = [float(np.linalg.norm(V.T @ (point - e))) for V, e in forms]
        if max(offsets) >= 1.0:
            continue
        splits = [min(max(1.0 - u, 0.02), 0.98) for u in offsets]
        problem = cp.Problem(cp.Minimize(a[0] / mass_scale), base + box_lmis(J, envelope, (point, splits), mass_scale))
        try:
            with warnings.catch_warnings(), captured_stdout():  # (the caller checks the answer)
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver="CLARABEL")
        except cp.SolverError:
            continue
        if problem.status in ("optimal", "optimal_inaccurate") and a.value is not None and a.value[0] > 0:
            return references(a.value, envelope)
    return None


def fit_counterweights(solve, value, body, envelopes, links, mass_scales, status: str, variables=(),
                       refine: bool = True, alone=None, box: float | None = None,
                       interior=None) -> str:  # fmt: skip
    """Solve again until every counterweight's box is inside its envelope; returns the solver
    status, or :data:`OUTSIDE` when no pass found one that fits.

    ``solve(extra)`` solves the program with the constraints ``extra`` added and returns its
    status and objective value; ``value()`` is the counterweights' SI parameters ``(n, 10)``
    (``None``: none found); ``body(k)`` link ``k``'s counterweight pseudo-inertia (a cvxpy
    expression, SI); ``links`` the links that may carry one; ``variables`` the cvxpy variables the
    caller reads (put back to the best fitting answer when a later pass is worse or fails);
    ``alone(k)`` the rows and right-hand side of link ``k``'s counterweight alone (:func:`seek`,
    with ``box``, the density limit's ``c_box``);
    ``interior(extra)`` solves the program without its objective (a feasibility problem: the
    solver's answer lies inside the feasible set, its boxes usually well inside their envelopes).

    When no pass fits and ``interior`` is given, the same passes are made on the feasibility
    problem from its own answer; a design of it whose boxes fit is kept (a design, if not the
    objective's best) unless one last pass with the objective, at that design's own references
    (where it stays feasible), fits too: so the objective's program finds a design whenever the
    feasibility one (the binding limits' and the fixes' test) does.

    The links whose box sticks out get :func:`box_lmis`: first at the references :func:`seek`
    finds (else :func:`references` of the answer); if that admits nothing, at :data:`SAFE_SPLIT`
    (no linearization). Once a box fits,
    with ``refine``, passes at the fitting answer's own references (where it stays feasible: each
    no worse) while the objective improves by more than ``1e-3`` (relative), :data:`BOX_PASSES`
    solves in all.
    """
    current = value()
    if current is None:
        return status

    def sticking_out(phi: np.ndarray) -> list[int]:
        # any body written as a counterweight (design.realize_counterweights' threshold)
        return [k for k in links if envelopes[k] is not None and phi[k, 0] > 1e-12 * max(1.0, np.abs(phi[k]).max())
                and not fits(phi[k], envelopes[k])]  # fmt: skip

    if not sticking_out(current):
        return status
    chosen = set(sticking_out(current))
    sought = {}
    for k in sorted(chosen) if alone is not None else ():
        found = seek(*alone(k), envelopes[k], current[k], box, mass_scales[k])
        if found is not None:
            sought[k] = found
    best = None  # (objective, status, the variables' values) of the best fitting answer
    safe = False
    for _ in range(BOX_PASSES):
        refs = {}
        for k in sorted(chosen):
            n_forms = len(quadrics(envelopes[k]))
            if safe or current[k, 0] <= 1e-12 * max(1.0, np.abs(current[k]).max()):
                refs[k] = (envelopes[k].centre, [SAFE_SPLIT] * n_forms)
            else:
                refs[k] = sought.pop(k, None) or references(current[k], envelopes[k])
        extra = [c for k, ref in refs.items() for c in box_lmis(body(k), envelopes[k], ref, mass_scales[k])]
        again, objective = solve(extra)
        found = value() if again in ("optimal", "optimal_inaccurate") else None
        if found is not None and sticking_out(found):  # (the solver's tolerance): constrain those too
            chosen |= set(sticking_out(found))
            current = found
            continue
        if found is None:
            if best is not None or safe:
                break
            safe = True  # the answer's references admit nothing: the safe split, then refine
            continue
        improved = best is None or objective < best[0] - 1e-3 * abs(best[0])
        if improved:
            best = (objective, again, [None if v.value is None else np.array(v.value) for v in variables])
        current, safe = found, False
        if not refine or not improved:
            break
    if best is None and interior is not None:
        best = _from_interior(solve, value, body, envelopes, links, mass_scales, variables, interior, alone, box)
    if best is None:
        return OUTSIDE
    for variable, saved in zip(variables, best[2], strict=True):
        variable.value = saved
    return best[1]


def _from_interior(solve, value, body, envelopes, links, mass_scales, variables, interior, alone, box):
    """The last resort of :func:`fit_counterweights`: a design of the feasibility problem whose
    boxes fit (the same passes, from its answer), then the objective at that design's own
    references when they admit it (its ellipsoids ``E_c`` inside too); ``None`` if none."""
    def carrying(phi: np.ndarray) -> list[int]:
        return [k for k in links if envelopes[k] is not None and phi[k, 0] > 1e-12 * max(1.0, np.abs(phi[k]).max())]

    def saved() -> list:
        return [None if v.value is None else np.array(v.value) for v in variables]

    status, _ = interior([])
    if status not in ("optimal", "optimal_inaccurate") or value() is None:
        return None
    # the same passes on the feasibility problem, from its own answer (the first box that fits)
    status = fit_counterweights(lambda extra: interior(extra), value, body, envelopes, links, mass_scales, status,
                                variables, refine=False, alone=alone, box=box)  # fmt: skip
    found = value()
    if status == OUTSIDE or found is None or not all(fits(found[k], envelopes[k]) for k in carrying(found)):
        return None
    fallback = (float("inf"), status, saved())
    if not all(_ellipsoid_fits(found[k], envelopes[k]) for k in carrying(found)):
        return fallback
    refs = {k: references(found[k], envelopes[k]) for k in carrying(found)}
    lmis = [c for k, ref in refs.items() for c in box_lmis(body(k), envelopes[k], ref, mass_scales[k])]
    again, objective = solve(lmis)
    better = value() if again in ("optimal", "optimal_inaccurate") else None
    if better is None or not all(fits(better[k], envelopes[k]) for k in carrying(better)):
        return fallback
    return objective, again, saved()


def _ellipsoid_fits(phi, envelope) -> bool:
    """Whether ``E_c`` of ``phi`` (the ellipsoid through its box's corners) is inside ``envelope``:
    then the LMIs at its own :func:`references` admit it."""
    centre, M = _spread(np.asarray(phi, dtype=float))
    return all(_split(V, M, centre - e)[1] <= 1.0 for V, e in _forms(envelope))
