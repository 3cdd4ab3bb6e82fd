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

import functools

import numpy as np

from ..core.regressor import pseudo_inertia
from .design import box_of
from .envelopes import quadrics

__all__ = [
    "BOX_PASSES", "OUTSIDE", "box_blocks", "box_corners", "corner_scale", "counterweight_alone", "fit_counterweights",
    "fits", "references", "seek",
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


def _forms(envelope) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """``(V, e)`` of each quadric ``1 - (x - e)^T V V^T (x - e)`` of the envelope (kept per
    envelope, as the box fit asks for them at every pass, unless its data is not hashable)."""
    try:
        return _kept_forms(envelope)
    except TypeError:
        return _forms_of(envelope)


def _forms_of(envelope) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    out = []
    for Q, _ in quadrics(envelope):
        A = -Q[:3, :3]
        w, U = np.linalg.eigh(A)
        keep = w > 1e-12 * w.max()
        V = U[:, keep] * np.sqrt(w[keep])
        e = np.linalg.pinv(A) @ Q[:3, 3]  # A e = Q[:3, 3]; e off the range of A does not matter
        V.flags.writeable = e.flags.writeable = False  # (shared by every caller)
        out.append((V, e))
    return tuple(out)


_kept_forms = functools.lru_cache(maxsize=256)(_forms_of)


def _split(V: np.ndarray, M: np.ndarray, d: np.ndarray) -> tuple[float, float]:
    """The split ``lambda`` minimizing ``lambda_max(V^T (M / lambda + d d^T / (1 - lambda)) V)``
    (convex in ``lambda``) and that value (``<= 1``: ``E_c`` inside the quadric)."""
    lam, size = _best_splits(V.T @ M @ V, (V.T @ d)[None])
    return float(lam[0]), float(size[0])


#: Splits tried per round of :func:`_best_splits`, and its rounds (each on the two steps around
#: the last one's best): ``lambda`` to about ``4 / 47^3 = 4e-5``.
SPLIT_GRID, SPLIT_ROUNDS = 48, 3


def _best_splits(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_split` for ``N`` centres at once, ``A = V^T M V`` ``(r, r)`` and ``b = (c - e) V``
    ``(N, r)``: the best splits ``(N,)`` and their values ``(N,)``. A slab's is closed-form
    (``a / lambda + b^2 / (1 - lambda)`` is least at ``sqrt(a) / (sqrt(a) + |b|)``); otherwise
    a grid refined in rounds (the function is convex: its least value on a grid brackets the
    minimizer between the grid's neighbours), every value a true one, no less than the least."""
    count = len(b)
    if A.shape[0] == 1:
        ra, rb = np.sqrt(max(float(A[0, 0]), 0.0)), np.abs(b[:, 0])
        lam = np.clip(np.where(ra + rb > 0, ra / np.maximum(ra + rb, 1e-300), 0.5), LAMBDA_MIN, 1.0 - LAMBDA_MIN)
        return lam, A[0, 0] / lam + b[:, 0] ** 2 / (1.0 - lam)
    lo, hi = np.full(count, LAMBDA_MIN), np.full(count, 1.0 - LAMBDA_MIN)
    outer = b[:, None, :, None] * b[:, None, None, :]  # (N, 1, r, r)
    rows = np.arange(count)
    for _ in range(SPLIT_ROUNDS):
        lam = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, SPLIT_GRID)[None, :]  # (N, K)
        sizes = np.linalg.eigvalsh(A / lam[:, :, None, None] + outer / (1.0 - lam)[:, :, None, None])[..., -1]
        best = np.argmin(sizes, axis=1)
        step = (hi - lo) / (SPLIT_GRID - 1)
        chosen, value = lam[rows, best], sizes[rows, best]
        lo, hi = np.maximum(chosen - step, LAMBDA_MIN), np.minimum(chosen + step, 1.0 - LAMBDA_MIN)
    return chosen, value


def _spread(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The centre and ``M = 9 Sigma_c / m`` of ``E_c``."""
    J = pseudo_inertia(phi)
    m = J[3, 3]
    centre = J[:3, 3] / m
    return centre, 9.0 * (J[:3, :3] - m * np.outer(centre, centre)) / m


def references(phi, envelope) -> tuple[np.ndarray, list[float]]:
    """The reference point ``p`` and the split ``lambda`` per quadric of :func:`box_blocks`, from a
    solution's counterweight ``phi``: its box's centre when ``E_c`` fits; else the farthest point
    towards it from the envelope's centre at which ``E_c`` (same shape) fits, or the centre itself
    when it fits nowhere (the program must then shrink the box); each ``lambda`` the best split there.

    Example:
        >>> from dynsimp.model import Envelope
        >>> p, splits = references([1.0, 0.0, 0, 0, *(2e-4,) * 3, 0, 0, 0], Envelope("sphere", (0.1,)))
        >>> p.tolist(), [round(s, 3) for s in splits]                   # centred: all split to the spread
        ([0.0, 0.0, 0.0], [0.999])
    """
    phi = np.asarray(phi, dtype=float)
    centre, M = _spread(phi)
    forms = _forms(envelope)
    p = centre
    if not _fits_at(centre[None], M, forms)[0]:
        middle = envelope.centre
        if not _fits_at(middle[None], M, forms)[0]:
            p = middle
        else:  # the last point that fits before the first that does not, on the segment from the middle
            lo, hi = 0.0, 1.0
            for _ in range(2):  # (to 1 / SCAN_POINTS^2 of the segment)
                t = np.linspace(lo, hi, SCAN_POINTS + 1)
                inside = _fits_at(middle + t[:, None] * (centre - middle), M, forms)
                first_out = int(np.argmin(inside)) if not inside.all() else len(t) - 1
                lo, hi = t[max(first_out - 1, 0)], t[first_out]
            p = middle + lo * (centre - middle)
    return p, [_split(V, M, p - e)[0] for V, e in forms]


#: Points of each of the two scans of :func:`references` along a segment.
SCAN_POINTS = 64


def _fits_at(points: np.ndarray, M: np.ndarray, forms) -> np.ndarray:
    """Whether ``E_c`` of shape ``M`` centred at each of ``points`` ``(N, 3)`` lies inside every
    quadric: its best split's value ``<= 1`` (:func:`_best_splits`; a value found is a true one,
    so a point said to fit does)."""
    ok = np.ones(len(points), dtype=bool)
    for V, e in forms:
        ok &= _best_splits(V.T @ M @ V, (points - e) @ V)[1] <= 1.0
    return ok


def box_blocks(envelope, reference: tuple[np.ndarray, list[float]], mass_scale: float) -> list[np.ndarray]:
    """The corner condition on one counterweight, as linear maps of its SI parameters ``a``: per
    quadric ``(V, e)`` of ``envelope`` an array ``B`` ``(r, r, 10)`` with ``B @ a`` to be positive
    semidefinite. With the split ``lambda`` of ``reference = (c0, splits)`` (:func:`references`;
    ``c0`` the centre it is linearized at), ``kappa = 9 / lambda - 1 / (1 - lambda)`` and

    * ``kappa <= 0`` (``lambda >= 0.9``): ``[[m I - (9 / lambda) V^T Sigma_e V, g], [g^T, m]]``
      with ``g = sqrt(|kappa|) V^T h_e``, the exact condition for that split (no linearization);
    * ``kappa > 0``: ``m I - V^T ((9 / lambda) Sigma_e - kappa T) V`` with
      ``T = h_e c^T + c h_e^T - m c c^T``, ``c = c0 - e``: the tangent of ``h_e h_e^T / m`` at
      ``c0``, below it, so the condition is sufficient, exact for a body centred at ``c0``.

    Every entry is divided by ``mass_scale`` (kg) to be of order one.

    Example:
        >>> from dynsimp.model import Envelope
        >>> room, phi = Envelope("sphere", (0.1,)), np.array([1.0, 0.01, 0, 0, 2e-4, 3e-4, 3e-4, 0, 0, 0])
        >>> blocks = box_blocks(room, references(phi, room), 1.0)    # a 1 kg body 1 cm off the centre
        >>> [B.shape for B in blocks], [bool(np.linalg.eigvalsh(B @ phi).min() >= 0) for B in blocks]
        ([(3, 3, 10)], [True])
    """
    return [np.moveaxis(block, 0, -1) for block in _blocks(_UNIT_BODIES, envelope, reference, mass_scale)]


#: The pseudo-inertias of the ten unit parameter vectors ``(10, 4, 4)``: a linear map's columns.
_UNIT_BODIES = np.stack([pseudo_inertia(unit) for unit in np.eye(10)])


def _blocks(J: np.ndarray, envelope, reference: tuple[np.ndarray, list[float]], mass_scale: float) -> list[np.ndarray]:
    """The matrices of :func:`box_blocks` at the pseudo-inertias ``J`` ``(N, 4, 4)``: per quadric ``(N, r, r)``."""
    c0, splits = reference
    m = J[:, 3, 3]
    out = []
    for (V, e), lam in zip(_forms(envelope), splits, strict=True):
        r = V.shape[1]
        about_e = V.T @ np.hstack([np.eye(3), -e[:, None]])  # [Sigma_e, h_e; h_e^T, m] = T J T^T, T = [I, -e]
        sigma_e = np.einsum("ai,nij,bj->nab", about_e, J, about_e)
        h_e = np.einsum("ai,ni->na", about_e, J[:, :, 3])
        kappa = 9.0 / lam - 1.0 / (1.0 - lam)
        block = m[:, None, None] * np.eye(r) - (9.0 / lam) * sigma_e
        if kappa > 0:
            c = V.T @ (np.asarray(c0, dtype=float) - e)
            tangent = h_e[:, :, None] * c[None, None, :]
            block = block + kappa * (tangent + np.swapaxes(tangent, 1, 2) - m[:, None, None] * np.outer(c, c))
        elif kappa < -1e-9:  # block - |kappa| h_e h_e^T / m >= 0, by Schur's complement
            g = np.sqrt(-kappa) * h_e
            block = np.concatenate([np.concatenate([block, g[:, :, None]], axis=2),
                                    np.concatenate([g[:, None, :], m[:, None, None]], axis=2)], axis=1)  # fmt: skip
        block = block / mass_scale
        out.append(0.5 * (block + np.swapaxes(block, 1, 2)))
    return out


#: The split of the first pass when the answer's own references admit nothing: ``kappa = 0``,
#: the exact condition of a box held to ``sqrt(1 - 0.9)`` of the room off each quadric's centre.
SAFE_SPLIT = 0.9


#: Points tried along the segment from an envelope's centre to a box's (:func:`seek`).
SEEK_POINTS = 16


def seek(rows: np.ndarray, rhs: np.ndarray, envelope, phi, box: float | None, mass_scale: float):
    """References (:func:`references`) from which the program can find a box that fits, for a
    counterweight ``phi`` whose box sticks out, or ``None``. The linearization of
    :func:`box_blocks` only lets the centre move a little from its point, and a box sticking out
    must move in: so this solves the link's counterweight alone (``rows @ a = rhs``: the
    requirements with the other links as they are, ``a`` its SI parameters; its mass least) with
    the point tried at :data:`SEEK_POINTS` places from the box's centre towards the envelope's,
    the split leaving the spread the room the point leaves, and returns the references of the
    first that fits (a small conic program each, :class:`~dynsimp.synthesis.cones.ConicProgram`).
    ``box``: the density limit's ``c_box`` (:func:`dynsimp.synthesis.limits.box_coefficient`;
    ``None``: no density limit)."""
    from .cones import ConicProgram, status

    phi = np.asarray(phi, dtype=float)
    centre, middle = phi[1:4] / phi[0], envelope.centre
    forms = _forms(envelope)
    size = 10 if box is None else 11  # a, then the density bound's t
    eye = np.eye(size)
    J = np.concatenate([np.moveaxis(_UNIT_BODIES, 0, -1), np.zeros((4, 4, size - 10))], axis=-1)  # J = unit @ a
    base = ConicProgram(size)
    base.psd(J, np.zeros((4, 4)))
    base.nonnegative(eye[0], np.zeros(1))
    if len(rows):
        base.zero(np.hstack([rows, np.zeros((len(rows), size - 10))]), -np.asarray(rhs, dtype=float))
    if box is not None:  # J - t diag(1, 1, 1, 0) >= 0 and t >= c_box m^(5/3): (t / c_box)^(3/5) >= m
        spread = J.copy()
        spread[:, :, 10] -= np.diag([1.0, 1.0, 1.0, 0.0])
        base.psd(spread, np.zeros((4, 4)))
        base.add(np.vstack([eye[10] / box, np.zeros(size), eye[0]]), np.array([0.0, 1.0, 0.0]), "power", 0.6)
    q = eye[0] / mass_scale
    for fraction in np.linspace(1.0, 0.0, SEEK_POINTS, endpoint=False):
        point = middle + fraction * (centre - middle)
        offsets = [float(np.linalg.norm(V.T @ (point - e))) for V, e in forms]
        if max(offsets) >= 1.0:
            continue
        splits = [min(max(1.0 - u, 0.02), 0.98) for u in offsets]
        corners = ConicProgram(size)
        for B in box_blocks(envelope, (point, splits), mass_scale):
            corners.psd(np.concatenate([B, np.zeros((*B.shape[:2], size - 10))], axis=-1), np.zeros(B.shape[:2]))
        solution = base.solve(np.zeros((size, size)), q, corners.blocks, tolerances={})  # Clarabel's defaults
        a = np.asarray(solution.x)[:10]
        if status(solution) in ("optimal", "optimal_inaccurate") and a[0] > 0:
            return references(a, envelope)
    return None


def counterweight_alone(R: np.ndarray | None, c: np.ndarray, unknowns: np.ndarray, k: int, x0_k: np.ndarray,
                        scales_k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Link ``k``'s counterweight alone, as :func:`seek` takes it: the requirement rows
    ``R u + R c = 0`` (``R``: their orthonormal basis, ``None``: no requirement) with every other
    unknown of ``u`` held at ``unknowns`` (natural units), as rows and a right-hand side on the
    counterweight's SI parameters ``a`` (link ``k``'s ``x = x0_k + a / scales_k``)."""
    if R is None:
        return np.zeros((0, 10)), np.zeros(0)
    cols = slice(10 * k, 10 * k + 10)
    rest = R @ unknowns - R[:, cols] @ unknowns[cols]
    return R[:, cols] / scales_k, -(R @ c) - rest - R[:, cols] @ x0_k


def fit_counterweights(solve, counterweights, answer, envelopes, links, mass_scales, status: str,
                       refine: bool = True, alone=None, box: float | None = None,
                       interior=None) -> tuple[str, object]:  # fmt: skip
    """Solve again until every counterweight's box is inside its envelope; returns the solver
    status and the answer chosen, or :data:`OUTSIDE` (and ``None``) when no pass found one that
    fits.

    ``solve(extra)`` solves the program with the corner conditions ``extra`` added, a list of
    ``(k, blocks)`` (link ``k``'s counterweight's SI parameters ``a`` with ``B @ a >= 0`` for each
    ``B`` of ``blocks``, :func:`box_blocks`), and returns its status, objective value and answer
    (``None``: none found; what the caller keeps of a solve, its variables' values: this returns
    the one chosen); ``counterweights(answer)`` is the answer's counterweights' SI
    parameters ``(n, 10)``; ``answer`` the program's answer so far (with its ``status``);
    ``links`` the links that may carry one; ``alone(k, answer)`` the rows and right-hand side of
    link ``k``'s counterweight alone (:func:`seek`, with ``box``, the density limit's ``c_box``);
    ``interior(extra)`` solves the program without its objective (a feasibility problem: the
    solver's answer lies inside the feasible set, its boxes usually well inside their envelopes).

    When no pass fits and ``interior`` is given, the same passes are made on the feasibility
    problem from its own answer; a design of it whose boxes fit is kept (a design, if not the
    objective's best) unless one last pass with the objective, at that design's own references
    (where it stays feasible), fits too: so the objective's program finds a design whenever the
    feasibility one (the binding limits' and the fixes' test) does.

    The links whose box sticks out get :func:`box_blocks`: first at the references :func:`seek`
    finds (else :func:`references` of the answer); if that admits nothing, at :data:`SAFE_SPLIT`
    (no linearization). Once a box fits,
    with ``refine``, passes at the fitting answer's own references (where it stays feasible: each
    no worse) while the objective improves by more than ``1e-3`` (relative), :data:`BOX_PASSES`
    solves in all.
    """
    if answer is None:
        return status, answer
    current = counterweights(answer)

    def sticking_out(phi: np.ndarray) -> list[int]:
        # any body written as a counterweight (design.realize_counterweights' threshold)
        return [k for k in links if envelopes[k] is not None and phi[k, 0] > 1e-12 * max(1.0, np.abs(phi[k]).max())
                and not fits(phi[k], envelopes[k])]  # fmt: skip

    if not sticking_out(current):
        return status, answer
    chosen = set(sticking_out(current))
    sought = {}
    for k in sorted(chosen) if alone is not None else ():
        found = seek(*alone(k, answer), envelopes[k], current[k], box, mass_scales[k])
        if found is not None:
            sought[k] = found
    best = None  # (objective, status, answer) of the best fitting answer
    safe = False
    for _ in range(BOX_PASSES):
        refs = {}
        for k in sorted(chosen):
            n_forms = len(_forms(envelopes[k]))
            if safe or current[k, 0] <= 1e-12 * max(1.0, np.abs(current[k]).max()):
                refs[k] = (envelopes[k].centre, [SAFE_SPLIT] * n_forms)
            else:
                refs[k] = sought.pop(k, None) or references(current[k], envelopes[k])
        extra = [(k, box_blocks(envelopes[k], ref, mass_scales[k])) for k, ref in refs.items()]
        again, objective, solved = solve(extra)
        found = counterweights(solved) if again in ("optimal", "optimal_inaccurate") and solved is not None else None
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
            best = (objective, again, solved)
        current, safe = found, False
        if not refine or not improved:
            break
    if best is None and interior is not None:
        best = _from_interior(solve, counterweights, envelopes, links, mass_scales, interior, alone, box)
    if best is None:
        return OUTSIDE, None
    return best[1], best[2]


def _from_interior(solve, counterweights, envelopes, links, mass_scales, interior, alone, box):
    """The last resort of :func:`fit_counterweights`: a design of the feasibility problem whose
    boxes fit (the same passes, from its answer), then the objective at that design's own
    references when they admit it (its ellipsoids ``E_c`` inside too); ``None`` if none."""
    def carrying(phi: np.ndarray) -> list[int]:
        return [k for k in links if envelopes[k] is not None and phi[k, 0] > 1e-12 * max(1.0, np.abs(phi[k]).max())]

    status, _, answer = interior([])
    if status not in ("optimal", "optimal_inaccurate") or answer is None:
        return None
    # the same passes on the feasibility problem, from its own answer (the first box that fits)
    status, answer = fit_counterweights(interior, counterweights, answer, envelopes, links, mass_scales, status,
                                        refine=False, alone=alone, box=box)  # fmt: skip
    if status == OUTSIDE or answer is None:
        return None
    found = counterweights(answer)
    if not all(fits(found[k], envelopes[k]) for k in carrying(found)):
        return None
    fallback = (float("inf"), status, answer)
    if not all(_ellipsoid_fits(found[k], envelopes[k]) for k in carrying(found)):
        return fallback
    extra = [(k, box_blocks(envelopes[k], references(found[k], envelopes[k]), mass_scales[k])) for k in carrying(found)]
    again, objective, better_answer = solve(extra)
    ok = again in ("optimal", "optimal_inaccurate") and better_answer is not None
    better = counterweights(better_answer) if ok else None
    if better is None or not all(fits(better[k], envelopes[k]) for k in carrying(better)):
        return fallback
    return objective, again, better_answer


def _ellipsoid_fits(phi, envelope) -> bool:
    """Whether ``E_c`` of ``phi`` (the ellipsoid through its box's corners) is inside ``envelope``:
    then the LMIs at its own :func:`references` admit it."""
    centre, M = _spread(np.asarray(phi, dtype=float))
    return all(_split(V, M, centre - e)[1] <= 1.0 for V, e in _forms(envelope))
