"""What a solved design program gives, and the checks every answer goes through, whichever way
the program was built (:mod:`dynsimp.synthesis.program` through cvxpy, :mod:`dynsimp.synthesis.conic`
for Clarabel directly, :mod:`dynsimp.synthesis.certify`'s feasibility programs): the
:class:`Design`, the realizability margin, the equalities that keep parts of links, the numerical
row space of the requirements, and the projection and margin check of a solver's answer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.regressor import pseudo_inertia

#: Minimum pseudo-inertia eigenvalue, relative to the body's mass (see :mod:`dynsimp.synthesis.program`).
REALIZABILITY_MARGIN = 1e-6

#: The weight of the counterweights' squared natural parameters in the envelope-growth objective:
#: a strictly convex tie-break, so that the program has one answer whichever way it is built and
#: the scale a counterweight's box needs (:func:`~dynsimp.synthesis.boxfit.corner_scale`, beyond
#: the moments' scale the objective sets) is that answer's.
GROWTH_TIE = 1e-6


@dataclass(frozen=True)
class Design:
    """A solved program: ``status`` from the solver, the parameters ``phi (n, 10)`` (or
    ``None``), the added counterweight parameters (``counterweights`` freedom) and the
    remaining residual ``|B phi|`` in natural units."""

    status: str
    phi: np.ndarray | None
    added: np.ndarray | None
    residual: float
    growth: np.ndarray | None = None  # per link, the envelope scale the design needs (growth=True)
    #: per spring candidate ``(k, k r)`` (SI) with ``springs=`` (:mod:`dynsimp.synthesis.springs`)
    springs: np.ndarray | None = None

    @property
    def feasible(self) -> bool:
        return self.phi is not None and self.status in ("optimal", "optimal_inaccurate", "already met")


def _needed_scales(bodies: np.ndarray, envelopes, fixed: np.ndarray, counterweights: bool) -> np.ndarray:
    """Per link, the scale its envelope needs about its centre for the designed body (the moved
    body, or the counterweight, SI) to fit: the moment bound's
    (:func:`~dynsimp.synthesis.envelopes.needed_scale`), and for a counterweight, written as a box,
    the scale its corners need (:func:`~dynsimp.synthesis.boxfit.corner_scale`); 0 for a link
    without an envelope or kept whole."""
    from .boxfit import corner_scale
    from .envelopes import needed_scale

    needed = np.zeros(len(bodies))
    for k, envelope in enumerate(envelopes):
        if envelope is None or fixed[k].all():
            continue
        needed[k] = needed_scale(bodies[k], envelope)
        if counterweights and needed[k] > 0 and bodies[k, 0] > 0:
            needed[k] = max(needed[k], corner_scale(bodies[k], envelope))
    return needed


def _row_basis(B: np.ndarray, cutoff: float = 1e-9) -> np.ndarray:
    """Orthonormal rows spanning the row space of ``B``, directions with a singular value below
    ``cutoff`` times the largest dropped (the cutoff :func:`_project` uses too): ``B x = 0`` and
    ``_row_basis(B) x = 0`` then agree up to that cutoff, and the second is well conditioned.

    Example:
        >>> B = np.array([[1.0, 0.0], [1.0, 1e-13], [2.0, 0.0]])
        >>> _row_basis(B).round(12).tolist()
        [[-1.0, -0.0]]
    """
    _, sigma, vt = np.linalg.svd(B, full_matrices=False)
    return vt[sigma > cutoff * sigma[0]] if len(sigma) and sigma[0] > 0 else B[:0]


def _about_point(point: np.ndarray) -> np.ndarray:
    """The linear map ``phi -> (m, h, I_p)`` with ``I_p`` the inertia about ``point`` instead of
    the link-frame origin: ``I_p = I_O + m(|p|^2 1 - p p^T) - 2 (h.p) 1 + h p^T + p h^T``."""
    T = np.eye(10)
    p = point
    pp = p @ p
    components = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
    for row, (a, b) in enumerate(components, start=4):
        T[row, 0] = (pp if a == b else 0.0) - p[a] * p[b]
        for c in range(3):  # coefficient of h_c
            T[row, 1 + c] = (-2.0 * p[c] if a == b else 0.0) + (p[b] if c == a else 0.0) + (p[a] if c == b else 0.0)
    return T


def _realizable(phi: np.ndarray, fixed: np.ndarray, masses: np.ndarray, length: float) -> bool:
    """Every designed body keeps at least half the margin on its scaled pseudo-inertia."""
    D = np.diag([1.0 / length, 1.0 / length, 1.0 / length, 1.0])
    for k, p in enumerate(phi):
        if fixed[k].all():
            continue
        smallest = np.linalg.eigvalsh(D @ pseudo_inertia(p) @ D).min()
        if smallest < 0.5 * REALIZABILITY_MARGIN * max(masses[k], 0.0) - 1e-14 * max(masses[k], 1.0):
            return False
    return True


def _fixed_mask(n: int, locked: frozenset[int], masses: np.ndarray, freedom: str) -> np.ndarray:
    fixed = np.zeros((n, 10), dtype=bool)
    for k in range(n):
        if k in locked or (masses[k] == 0.0 and freedom != "free"):
            fixed[k] = True
        elif freedom == "redistribute":
            fixed[k, 0] = True
    return fixed


def _lock_rows(partial, phi0: np.ndarray, scales: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Affine equalities ``L x = l`` (natural units) that keep parts of links as they are.

    With the original mass centre ``c0`` and central inertia ``I_c0``: ``h = m c0`` keeps the
    mass centre, and ``I_O = I_c0 + m (|c0|^2 1 - c0 c0^T)`` the central inertia; both are linear
    in the barycentric parameters for a fixed ``c0``.
    """
    n = len(phi0)
    rows, rhs = [], []

    def row(k: int, entries: dict[int, float], value: float) -> None:
        r = np.zeros(10 * n)
        for p, coefficient in entries.items():
            r[10 * k + p] = coefficient * scales[k, p]
        rows.append(r)
        rhs.append(value)

    for k, part in partial:
        m0 = phi0[k, 0]
        c0 = phi0[k, 1:4] / m0 if m0 > 0 else np.zeros(3)
        if part == "mass":
            row(k, {0: 1.0}, m0)
        if part in ("com", "inertia"):
            for a in range(3):
                row(k, {1 + a: 1.0, 0: -c0[a]}, 0.0)
        if part == "inertia":
            shift = c0 @ c0 * np.eye(3) - np.outer(c0, c0)
            central = (
                np.array(
                    [
                        [phi0[k, 4], phi0[k, 7], phi0[k, 8]],
                        [phi0[k, 7], phi0[k, 5], phi0[k, 9]],
                        [phi0[k, 8], phi0[k, 9], phi0[k, 6]],
                    ]
                )
                - m0 * shift
            )
            for p, (a, b) in enumerate(((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))):
                row(k, {4 + p: 1.0, 0: -shift[a, b]}, central[a, b])
    return (np.array(rows), np.array(rhs)) if rows else (np.zeros((0, 10 * n)), np.zeros(0))


def _project(
    x: np.ndarray,
    B: np.ndarray,
    x0: np.ndarray,
    fixed: np.ndarray,
    L: np.ndarray | None = None,
    l=None,
    carried: np.ndarray | None = None,
) -> np.ndarray:
    """Remove the solver's round-off from the equalities: the smallest change of the free
    parameters that makes ``B (x + carried) = 0`` (and the locks ``L x = l``) hold to machine
    precision; fixed parameters stay exact."""
    rhs = np.zeros(len(B)) if carried is None or not len(B) else -(B @ carried)
    A = np.vstack([B, L]) if L is not None and len(L) else B
    target = np.concatenate([rhs, l]) if L is not None and len(L) else rhs
    x = x.copy()
    x[fixed] = x0[fixed]
    if not len(A):
        return x
    flat, free = x.ravel(), ~fixed.ravel()
    # pseudo-inverse with a cutoff relative to the whole system: directions the free
    # parameters barely reach (round-off) must not be inverted into large corrections
    u, sigma, vt = np.linalg.svd(A[:, free], full_matrices=False)
    keep = sigma > 1e-9 * np.linalg.norm(A, 2)
    residual = A @ flat - target
    flat[free] -= vt[keep].T @ ((u[:, keep].T @ residual) / sigma[keep])
    return flat.reshape(x.shape)
