"""Generalized Inertia Matrix by the composite-body recursion (seed eqs. 6-11), one state and
a chunk of states ("lanes").

Walking from the tip, composite body ``i`` (bodies ``i..n`` welded) is kept as its mass, first
moment and inertia about ``O_i`` (eqs. 10-11); eq. (8) shifts composite ``i+1`` to ``O_i`` and
welds body ``i`` on; eq. (7), ``i_ij = p_i^T M~_i A_ij p_j``, carries the wrench ``M~_i p_i``
back joint by joint (eq. 6) and projects it on each ``p_j``. :func:`gim_one` is the reference;
:func:`_gim_chunk` is the same recursion over a chunk (see :mod:`dynsimp.core.lanes`), run by
:data:`gim_batch` (chunks in parallel) and :data:`gim_serial` (on the calling thread).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .kinematics import forward_kinematics_one, kinematics_lanes, lane_work, scalar_work
from .lanes import CHUNK_JIT, JIT, LANE_JIT, LANES, lane_width, parallel_and_serial, transpose_in
from .packing import ARMATURE, MASS


@njit(**JIT)
def gim_one(jtype, P, q, M, Rw, O, e, c, Ic):
    """GIM of one configuration by the composite-body recursion (seed eqs. 6-11).

    Walking from the tip, composite body ``i`` (bodies ``i..n`` welded) is kept as its mass
    ``mt``, first moment ``d`` and inertia ``I`` about ``O_i`` (eqs. 10-11; six scalars for the
    symmetric ``I``). Eq. (8), ``M~_i = M_i + A_{i+1,i}^T M~_{i+1} A_{i+1,i}``, shifts the previous
    composite from ``O_{i+1}`` to ``O_i`` and adds body ``i``. Then eq. (7),
    ``i_ij = p_i^T M~_i A_ij p_j = p_j^T (A_ij^T M~_i p_i)``: the wrench ``M~_i p_i`` at ``O_i`` is
    carried back joint by joint (``A_ij = A_{i,i-1} ... A_{j+1,j}``, eq. 6) and projected on
    each ``p_j``.
    """
    n = q.shape[0]
    forward_kinematics_one(jtype, P, q, Rw, O, e, c, Ic)
    mt, dx, dy, dz = 0.0, 0.0, 0.0, 0.0
    i00, i01, i02, i11, i12, i22 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for i in range(n - 1, -1, -1):
        if i < n - 1:  # eq. (8): shift composite i+1 from O_{i+1} to O_i (parallel axes)
            rx, ry, rz = O[i + 1, 0] - O[i, 0], O[i + 1, 1] - O[i, 1], O[i + 1, 2] - O[i, 2]
            diag = 2.0 * (rx * dx + ry * dy + rz * dz) + mt * (rx * rx + ry * ry + rz * rz)
            i00 += diag - 2.0 * dx * rx - mt * rx * rx
            i11 += diag - 2.0 * dy * ry - mt * ry * ry
            i22 += diag - 2.0 * dz * rz - mt * rz * rz
            i01 -= dx * ry + rx * dy + mt * rx * ry
            i02 -= dx * rz + rx * dz + mt * rx * rz
            i12 -= dy * rz + ry * dz + mt * ry * rz
            dx, dy, dz = dx + mt * rx, dy + mt * ry, dz + mt * rz
        m = P[i, MASS]
        cx, cy, cz = c[i, 0], c[i, 1], c[i, 2]
        cc = cx * cx + cy * cy + cz * cz
        i00 += Ic[i, 0, 0] + m * (cc - cx * cx)
        i11 += Ic[i, 1, 1] + m * (cc - cy * cy)
        i22 += Ic[i, 2, 2] + m * (cc - cz * cz)
        i01 += Ic[i, 0, 1] - m * cx * cy
        i02 += Ic[i, 0, 2] - m * cx * cz
        i12 += Ic[i, 1, 2] - m * cy * cz
        mt += m
        dx, dy, dz = dx + m * cx, dy + m * cy, dz + m * cz
        # wrench M~_i p_i about O_i: [I e + 0; -d x e] (revolute) or [d x e; mt e] (prismatic)
        ex, ey, ez = e[i, 0], e[i, 1], e[i, 2]
        if jtype[i] == 0:
            nx = i00 * ex + i01 * ey + i02 * ez
            ny = i01 * ex + i11 * ey + i12 * ez
            nz = i02 * ex + i12 * ey + i22 * ez
            fx, fy, fz = ey * dz - ez * dy, ez * dx - ex * dz, ex * dy - ey * dx
        else:
            nx, ny, nz = dy * ez - dz * ey, dz * ex - dx * ez, dx * ey - dy * ex
            fx, fy, fz = mt * ex, mt * ey, mt * ez
        for j in range(i, -1, -1):
            if j < i:  # A_{j+1,j}^T: the moment gains (O_{j+1} - O_j) x f
                rx, ry, rz = O[j + 1, 0] - O[j, 0], O[j + 1, 1] - O[j, 1], O[j + 1, 2] - O[j, 2]
                nx, ny, nz = nx + ry * fz - rz * fy, ny + rz * fx - rx * fz, nz + rx * fy - ry * fx
            if jtype[j] == 0:
                value = e[j, 0] * nx + e[j, 1] * ny + e[j, 2] * nz
            else:
                value = e[j, 0] * fx + e[j, 1] * fy + e[j, 2] * fz
            M[i, j] = value
            M[j, i] = value
        M[i, i] += P[i, ARMATURE]


@njit(**JIT)
def gim_single(jtype, P, q):
    """:func:`gim_one` with its own arrays (no thread launch: lowest latency)."""
    M = np.empty((q.shape[0], q.shape[0]))
    gim_one(jtype, P, q, M, *scalar_work(q.shape[0]))
    return M


# ---------------------------------------------------------------------------------------------
# the same over a chunk of states (lanes)


@njit(**LANE_JIT)
def _shift_composite(S, rn, w):
    """Eq. (8): carry composite ``i+1`` (``S`` = mt, d, I about ``O_{i+1}``) to ``O_i``."""
    for l in range(w):
        mt, dx, dy, dz = S[0, l], S[1, l], S[2, l], S[3, l]
        rx, ry, rz = rn[0, l], rn[1, l], rn[2, l]
        diag = 2.0 * (rx * dx + ry * dy + rz * dz) + mt * (rx * rx + ry * ry + rz * rz)
        S[4, l] += diag - 2.0 * dx * rx - mt * rx * rx
        S[5, l] += diag - 2.0 * dy * ry - mt * ry * ry
        S[6, l] += diag - 2.0 * dz * rz - mt * rz * rz
        S[7, l] -= dx * ry + rx * dy + mt * rx * ry
        S[8, l] -= dx * rz + rx * dz + mt * rx * rz
        S[9, l] -= dy * rz + ry * dz + mt * ry * rz
        S[1, l], S[2, l], S[3, l] = dx + mt * rx, dy + mt * ry, dz + mt * rz


@njit(**LANE_JIT)
def _add_body(S, m, di, Ji, w):
    """Eqs. (10-11): weld body ``i`` (mass, first moment and inertia about ``O_i``) on."""
    for l in range(w):
        S[0, l] += m
        S[1, l] += di[0, l]
        S[2, l] += di[1, l]
        S[3, l] += di[2, l]
        S[4, l] += Ji[0, l]
        S[5, l] += Ji[1, l]
        S[6, l] += Ji[2, l]
        S[7, l] += Ji[3, l]
        S[8, l] += Ji[4, l]
        S[9, l] += Ji[5, l]


@njit(**LANE_JIT)
def _wrench_revolute(S, ei, W, Mii, w):
    """``M~_i p_i`` about ``O_i`` for a revolute joint, and its projection ``i_ii``."""
    for l in range(w):
        dx, dy, dz = S[1, l], S[2, l], S[3, l]
        ex, ey, ez = ei[0, l], ei[1, l], ei[2, l]
        nx = S[4, l] * ex + S[7, l] * ey + S[8, l] * ez
        ny = S[7, l] * ex + S[5, l] * ey + S[9, l] * ez
        nz = S[8, l] * ex + S[9, l] * ey + S[6, l] * ez
        W[0, l], W[1, l], W[2, l] = nx, ny, nz
        W[3, l], W[4, l], W[5, l] = ey * dz - ez * dy, ez * dx - ex * dz, ex * dy - ey * dx
        Mii[l] = ex * nx + ey * ny + ez * nz


@njit(**LANE_JIT)
def _wrench_prismatic(S, ei, W, Mii, w):
    """``M~_i p_i`` about ``O_i`` for a prismatic joint, and its projection ``i_ii``."""
    for l in range(w):
        mt, dx, dy, dz = S[0, l], S[1, l], S[2, l], S[3, l]
        ex, ey, ez = ei[0, l], ei[1, l], ei[2, l]
        W[0, l], W[1, l], W[2, l] = dy * ez - dz * ey, dz * ex - dx * ez, dx * ey - dy * ex
        fx, fy, fz = mt * ex, mt * ey, mt * ez
        W[3, l], W[4, l], W[5, l] = fx, fy, fz
        Mii[l] = ex * fx + ey * fy + ez * fz


@njit(**LANE_JIT)
def _carry_revolute(W, rn, ej, Mij, w):
    """``A_{j+1,j}^T`` on the wrench (the moment gains ``r_{j+1} x f``), then ``e_j . n``."""
    for l in range(w):
        rx, ry, rz = rn[0, l], rn[1, l], rn[2, l]
        fx, fy, fz = W[3, l], W[4, l], W[5, l]
        nx = W[0, l] + ry * fz - rz * fy
        ny = W[1, l] + rz * fx - rx * fz
        nz = W[2, l] + rx * fy - ry * fx
        W[0, l], W[1, l], W[2, l] = nx, ny, nz
        Mij[l] = ej[0, l] * nx + ej[1, l] * ny + ej[2, l] * nz


@njit(**LANE_JIT)
def _carry_prismatic(W, rn, ej, Mij, w):
    """``A_{j+1,j}^T`` on the wrench, then ``e_j . f``."""
    for l in range(w):
        rx, ry, rz = rn[0, l], rn[1, l], rn[2, l]
        fx, fy, fz = W[3, l], W[4, l], W[5, l]
        W[0, l] += ry * fz - rz * fy
        W[1, l] += rz * fx - rx * fz
        W[2, l] += rx * fy - ry * fx
        Mij[l] = ej[0, l] * fx + ej[1, l] * fy + ej[2, l] * fz


@njit(**CHUNK_JIT)
def _gim_chunk(jtype, P, Q, out, s0):
    """GIM of states ``s0 .. s0 + L - 1`` (fewer at the end), as :func:`gim_one`:
    composite bodies from the tip (eqs. 8-11), each one's wrench ``M~_i p_i`` carried back joint
    by joint and projected (eqs. 6-7), column ``i`` of the lower triangle for all lanes at once."""
    n, L = Q.shape[1], LANES
    # the start of chunk_kinematics written out: called from here, that helper made this chunk
    # function about 17% slower on Panda (LLVM codegen; measured, not understood), unlike ID/FD
    Lc, w = lane_width(Q.shape[0], s0)
    QT = np.empty((n, L))
    transpose_in(Q, s0, Lc, QT)
    r, e, d, J, R, CS = lane_work(n)
    kinematics_lanes(jtype, P, QT, r, e, d, J, R, CS, w)
    S, W, MT = np.zeros((10, L)), np.empty((6, L)), np.empty((n, n, L))
    for i in range(n - 1, -1, -1):
        if i < n - 1:
            _shift_composite(S, r[i + 1], w)
        _add_body(S, P[i, MASS], d[i], J[i], w)
        if jtype[i] == 0:
            _wrench_revolute(S, e[i], W, MT[i, i], w)
        else:
            _wrench_prismatic(S, e[i], W, MT[i, i], w)
        for j in range(i - 1, -1, -1):
            if jtype[j] == 0:
                _carry_revolute(W, r[j + 1], e[j], MT[i, j], w)
            else:
                _carry_prismatic(W, r[j + 1], e[j], MT[i, j], w)
    for l in range(Lc):
        M = out[s0 + l]
        for i in range(n):
            for j in range(i):
                v = MT[i, j, l]
                M[i, j] = v
                M[j, i] = v
            M[i, i] = MT[i, i, l] + P[i, ARMATURE]


def _gim_driver(jtype, P, Q, out):
    """``out[s] = gim_one(Q[s])`` for every row, one chunk of ``LANES`` states per task."""
    for chunk in prange((Q.shape[0] + LANES - 1) // LANES):
        _gim_chunk(jtype, P, Q, out, chunk * LANES)


gim_batch, gim_serial = parallel_and_serial(_gim_driver)
