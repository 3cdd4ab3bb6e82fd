"""The Coriolis matrix ``C(q, qd)`` of seed eq. (1) and the partial derivatives of the GIM.

Eq. (8) gives all composite bodies (:func:`composites_one`); joint ``k`` turns the unit twists
and composite inertias distal to it rigidly, so every ``dI_ij/dq_k`` comes analytically from them
(:func:`gim_derivatives_one`), and ``C`` from the Christoffel symbols of the first kind
(:func:`coriolis_one`). The batches run the reference per state, chunks in parallel.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .kinematics import forward_kinematics_one, scalar_work
from .lanes import CHUNK, JIT
from .packing import MASS


@njit(**JIT)
def composites_one(jtype, P, q, mt, d, It, Rw, O, e, c, Ic):
    """All composite bodies (eqs. 8-11): mass ``mt[i]``, first moment ``d[i]`` and inertia
    ``It[i]`` of bodies ``i..n`` about ``O_i``, world frame."""
    n = q.shape[0]
    forward_kinematics_one(jtype, P, q, Rw, O, e, c, Ic)
    for i in range(n - 1, -1, -1):
        m = P[i, MASS]
        for a in range(3):
            d[i, a] = m * c[i, a]
            for b in range(3):
                It[i, a, b] = Ic[i, a, b] - m * c[i, a] * c[i, b]
        cc = c[i, 0] ** 2 + c[i, 1] ** 2 + c[i, 2] ** 2
        for a in range(3):
            It[i, a, a] += m * cc
        mt[i] = m
        if i < n - 1:
            r0, r1, r2 = O[i + 1, 0] - O[i, 0], O[i + 1, 1] - O[i, 1], O[i + 1, 2] - O[i, 2]
            r = (r0, r1, r2)
            dn = (d[i + 1, 0], d[i + 1, 1], d[i + 1, 2])
            rd = r0 * dn[0] + r1 * dn[1] + r2 * dn[2]
            rr = r0 * r0 + r1 * r1 + r2 * r2
            m1 = mt[i + 1]
            for a in range(3):
                for b in range(3):
                    It[i, a, b] += It[i + 1, a, b] - dn[a] * r[b] - r[a] * dn[b] - m1 * r[a] * r[b]
                It[i, a, a] += 2.0 * rd + m1 * rr
                d[i, a] += dn[a] + m1 * r[a]
            mt[i] += m1


@njit(**JIT)
def _motion_at(jtype, e, O, j, k, out):
    """``A_kj p_j``: the unit twist of joint ``j`` seen at ``O_k`` (Pluecker coordinates)."""
    if jtype[j] == 0:
        sx, sy, sz = O[k, 0] - O[j, 0], O[k, 1] - O[j, 1], O[k, 2] - O[j, 2]
        out[0], out[1], out[2] = e[j, 0], e[j, 1], e[j, 2]
        out[3] = e[j, 1] * sz - e[j, 2] * sy
        out[4] = e[j, 2] * sx - e[j, 0] * sz
        out[5] = e[j, 0] * sy - e[j, 1] * sx
    else:
        out[0], out[1], out[2] = 0.0, 0.0, 0.0
        out[3], out[4], out[5] = e[j, 0], e[j, 1], e[j, 2]


@njit(**JIT)
def _cross_motion(a, b, out):
    """Twist cross product ``a x b = [wa x wb; wa x vb + va x wb]``."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    out[3] = a[1] * b[5] - a[2] * b[4] + a[4] * b[2] - a[5] * b[1]
    out[4] = a[2] * b[3] - a[0] * b[5] + a[5] * b[0] - a[3] * b[2]
    out[5] = a[0] * b[4] - a[1] * b[3] + a[3] * b[1] - a[4] * b[0]


@njit(**JIT)
def _inertia_quadratic(mt, d, It, k, a, b):
    """``a^T M~_k b`` for the composite mass matrix of eq. (10) about ``O_k``."""
    hx = It[k, 0, 0] * b[0] + It[k, 0, 1] * b[1] + It[k, 0, 2] * b[2] + d[k, 1] * b[5] - d[k, 2] * b[4]
    hy = It[k, 1, 0] * b[0] + It[k, 1, 1] * b[1] + It[k, 1, 2] * b[2] + d[k, 2] * b[3] - d[k, 0] * b[5]
    hz = It[k, 2, 0] * b[0] + It[k, 2, 1] * b[1] + It[k, 2, 2] * b[2] + d[k, 0] * b[4] - d[k, 1] * b[3]
    lx = mt[k] * b[3] - (d[k, 1] * b[2] - d[k, 2] * b[1])
    ly = mt[k] * b[4] - (d[k, 2] * b[0] - d[k, 0] * b[2])
    lz = mt[k] * b[5] - (d[k, 0] * b[1] - d[k, 1] * b[0])
    return a[0] * hx + a[1] * hy + a[2] * hz + a[3] * lx + a[4] * ly + a[5] * lz


@njit(**JIT)
def gim_derivatives_one(jtype, P, q, dM, Rw, O, e, c, Ic):
    """``dM[k, i, j] = dM_ij/dq_k`` from the composite bodies, all at once.

    Joint ``k`` turns the unit twists ``S`` and composite inertias distal to it rigidly, so for
    ``i >= j``: zero when ``k <= j``; ``S_i^T M~_i (S_j x S_k)`` when ``j < k <= i``; and
    ``(S_i x S_k)^T M~_k S_j + S_i^T M~_k (S_j x S_k)`` when ``k > i``.
    """
    n = q.shape[0]
    mt, d, It = np.empty(n), np.empty((n, 3)), np.empty((n, 3, 3))
    composites_one(jtype, P, q, mt, d, It, Rw, O, e, c, Ic)
    si, sj, sk, x, y = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    dM[:, :, :] = 0.0
    for i in range(n):
        for j in range(i + 1):
            for k in range(j + 1, n):
                at = i if k <= i else k
                _motion_at(jtype, e, O, i, at, si)
                _motion_at(jtype, e, O, j, at, sj)
                _motion_at(jtype, e, O, k, at, sk)
                _cross_motion(sj, sk, x)
                value = _inertia_quadratic(mt, d, It, at, si, x)
                if k > i:
                    _cross_motion(si, sk, y)
                    value += _inertia_quadratic(mt, d, It, at, y, sj)
                dM[k, i, j] = value
                dM[k, j, i] = value


@njit(**JIT)
def coriolis_one(jtype, P, q, qd, C, Rw, O, e, c, Ic, dM):
    """Coriolis matrix from Christoffel symbols of the first kind:
    ``C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k``, so ``dM/dt - 2C`` is
    skew-symmetric and ``C qd`` are the convective inertia torques."""
    n = q.shape[0]
    gim_derivatives_one(jtype, P, q, dM, Rw, O, e, c, Ic)
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += (dM[k, i, j] + dM[j, i, k] - dM[i, j, k]) * qd[k]
            C[i, j] = 0.5 * s


@njit(**JIT)
def coriolis_single(jtype, P, q, qd):
    """:func:`coriolis_one` with its own arrays (no thread launch: lowest latency)."""
    n = q.shape[0]
    C = np.empty((n, n))
    coriolis_one(jtype, P, q, qd, C, *scalar_work(n), np.empty((n, n, n)))
    return C


@njit(parallel=True, **JIT)
def coriolis_batch(jtype, P, Q, Qd, out):
    """``out[s] = coriolis_one(Q[s], Qd[s])``, chunks of ``CHUNK`` states in parallel."""
    n, N = Q.shape[1], Q.shape[0]
    for chunk in prange((N + CHUNK - 1) // CHUNK):
        work = scalar_work(n)
        dM = np.empty((n, n, n))
        for s in range(chunk * CHUNK, min(N, (chunk + 1) * CHUNK)):
            coriolis_one(jtype, P, Q[s], Qd[s], out[s], *work, dM)


@njit(parallel=True, **JIT)
def gim_derivatives_batch(jtype, P, Q, out):
    """``out[s] = gim_derivatives_one(Q[s])``, chunks of ``CHUNK`` states in parallel."""
    n, N = Q.shape[1], Q.shape[0]
    for chunk in prange((N + CHUNK - 1) // CHUNK):
        work = scalar_work(n)
        for s in range(chunk * CHUNK, min(N, (chunk + 1) * CHUNK)):
            gim_derivatives_one(jtype, P, Q[s], out[s], *work)
