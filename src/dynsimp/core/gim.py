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
from .lanes import CHUNK_JIT, JIT, LANE_JIT, LANES, cross, lane_width, parallel_and_serial, transpose_in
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
def _composite_lane(S, rn, m, di, Ji, ei, W, Mii, shift, revolute, l):
    """One lane of composite body ``i``: eq. (8) carries composite ``i+1`` (``S`` = mt, d, I
    about ``O_{i+1}``) to ``O_i`` (``shift``: not at the tip), eqs. (10-11) weld body ``i`` on
    (mass, first moment and inertia about ``O_i``), then the wrench ``M~_i p_i`` about ``O_i``
    into ``W`` and its projection ``i_ii``."""
    mt, dx, dy, dz = S[0, l], S[1, l], S[2, l], S[3, l]
    i00, i11, i22, i01, i02, i12 = S[4, l], S[5, l], S[6, l], S[7, l], S[8, l], S[9, l]
    if shift:
        rx, ry, rz = rn[0, l], rn[1, l], rn[2, l]
        diag = 2.0 * (rx * dx + ry * dy + rz * dz) + mt * (rx * rx + ry * ry + rz * rz)
        i00 += diag - 2.0 * dx * rx - mt * rx * rx
        i11 += diag - 2.0 * dy * ry - mt * ry * ry
        i22 += diag - 2.0 * dz * rz - mt * rz * rz
        i01 -= dx * ry + rx * dy + mt * rx * ry
        i02 -= dx * rz + rx * dz + mt * rx * rz
        i12 -= dy * rz + ry * dz + mt * ry * rz
        dx, dy, dz = dx + mt * rx, dy + mt * ry, dz + mt * rz
    mt += m
    dx, dy, dz = dx + di[0, l], dy + di[1, l], dz + di[2, l]
    i00, i11, i22 = i00 + Ji[0, l], i11 + Ji[1, l], i22 + Ji[2, l]
    i01, i02, i12 = i01 + Ji[3, l], i02 + Ji[4, l], i12 + Ji[5, l]
    S[0, l], S[1, l], S[2, l], S[3, l] = mt, dx, dy, dz
    S[4, l], S[5, l], S[6, l], S[7, l], S[8, l], S[9, l] = i00, i11, i22, i01, i02, i12
    ex, ey, ez = ei[0, l], ei[1, l], ei[2, l]
    if revolute:  # [I e; -d x e]
        nx = i00 * ex + i01 * ey + i02 * ez
        ny = i01 * ex + i11 * ey + i12 * ez
        nz = i02 * ex + i12 * ey + i22 * ez
        fx, fy, fz = cross(ex, ey, ez, dx, dy, dz)
        Mii[l] = ex * nx + ey * ny + ez * nz
    else:  # [d x e; mt e]
        nx, ny, nz = cross(dx, dy, dz, ex, ey, ez)
        fx, fy, fz = mt * ex, mt * ey, mt * ez
        Mii[l] = ex * fx + ey * fy + ez * fz
    W[0, l], W[1, l], W[2, l], W[3, l], W[4, l], W[5, l] = nx, ny, nz, fx, fy, fz


@njit(**LANE_JIT)
def _composite(S, rn, m, di, Ji, ei, W, Mii, shift, revolute, w):
    """:func:`_composite_lane` over the lanes. Its branches are taken here, outside the loop
    over the lanes, with constant flags for the inlined lane body (see
    :mod:`dynsimp.core.lanes`)."""
    if shift:
        if revolute:
            for l in range(w):
                _composite_lane(S, rn, m, di, Ji, ei, W, Mii, True, True, l)
        else:
            for l in range(w):
                _composite_lane(S, rn, m, di, Ji, ei, W, Mii, True, False, l)
    elif revolute:
        for l in range(w):
            _composite_lane(S, rn, m, di, Ji, ei, W, Mii, False, True, l)
    else:
        for l in range(w):
            _composite_lane(S, rn, m, di, Ji, ei, W, Mii, False, False, l)


@njit(**LANE_JIT)
def _carry_lane(nx, ny, nz, fx, fy, fz, rn, ej, revolute, Mij, l):
    """``A_{j+1,j}^T`` on the wrench (the moment gains ``r_{j+1} x f``), then ``i_ij``: ``e_j . n``
    (revolute ``j``) or ``e_j . f`` (prismatic); a select, not a branch, in the lane loop."""
    mx, my, mz = cross(rn[0, l], rn[1, l], rn[2, l], fx, fy, fz)
    nx, ny, nz = nx + mx, ny + my, nz + mz
    ex, ey, ez = ej[0, l], ej[1, l], ej[2, l]
    Mij[l] = ex * nx + ey * ny + ez * nz if revolute else ex * fx + ey * fy + ez * fz
    return nx, ny, nz


@njit(**LANE_JIT)
def _carry(W, r, e, Mi, jtype, j, steps, w):
    """``steps`` (1 to 4) joints of eqs. (6-7) in one pass over the lanes: the wrench of
    composite ``i`` carried from ``O_{j+1}`` to ``O_j``, ``O_{j-1}``, ... and projected into
    ``Mi[j]``, ``Mi[j-1]``, ...; the wrench stays in registers between the joints."""
    if steps == 4:
        ra, rb, rc, rd = jtype[j] == 0, jtype[j - 1] == 0, jtype[j - 2] == 0, jtype[j - 3] == 0
        for l in range(w):
            nx, ny, nz, fx, fy, fz = W[0, l], W[1, l], W[2, l], W[3, l], W[4, l], W[5, l]
            nx, ny, nz = _carry_lane(nx, ny, nz, fx, fy, fz, r[j + 1], e[j], ra, Mi[j], l)
            nx, ny, nz = _carry_lane(nx, ny, nz, fx, fy, fz, r[j], e[j - 1], rb, Mi[j - 1], l)
            nx, ny, nz = _carry_lane(nx, ny, nz, fx, fy, fz, r[j - 1], e[j - 2], rc, Mi[j - 2], l)
            nx, ny, nz = _carry_lane(nx, ny, nz, fx, fy, fz, r[j - 2], e[j - 3], rd, Mi[j - 3], l)
            W[0, l], W[1, l], W[2, l] = nx, ny, nz
    elif steps == 3:
        ra, rb, rc = jtype[j] == 0, jtype[j - 1] == 0, jtype[j - 2] == 0
        for l in range(w):
            nx, ny, nz, fx, fy, fz = W[0, l], W[1, l], W[2, l], W[3, l], W[4, l], W[5, l]
            nx, ny, nz = _carry_lane(nx, ny, nz, fx, fy, fz, r[j + 1], e[j], ra, Mi[j], l)
            nx, ny, nz = _carry_lane(nx, ny, nz, fx, fy, fz, r[j], e[j - 1], rb, Mi[j - 1], l)
            nx, ny, nz = _carry_lane(nx, ny, nz, fx, fy, fz, r[j - 1], e[j - 2], rc, Mi[j - 2], l)
            W[0, l], W[1, l], W[2, l] = nx, ny, nz
    elif steps == 2:
        ra, rb = jtype[j] == 0, jtype[j - 1] == 0
        for l in range(w):
            nx, ny, nz, fx, fy, fz = W[0, l], W[1, l], W[2, l], W[3, l], W[4, l], W[5, l]
            nx, ny, nz = _carry_lane(nx, ny, nz, fx, fy, fz, r[j + 1], e[j], ra, Mi[j], l)
            nx, ny, nz = _carry_lane(nx, ny, nz, fx, fy, fz, r[j], e[j - 1], rb, Mi[j - 1], l)
            W[0, l], W[1, l], W[2, l] = nx, ny, nz
    else:
        ra = jtype[j] == 0
        for l in range(w):
            nx, ny, nz, fx, fy, fz = W[0, l], W[1, l], W[2, l], W[3, l], W[4, l], W[5, l]
            nx, ny, nz = _carry_lane(nx, ny, nz, fx, fy, fz, r[j + 1], e[j], ra, Mi[j], l)
            W[0, l], W[1, l], W[2, l] = nx, ny, nz


@njit(**CHUNK_JIT)
def _gim_chunk(jtype, P, Q, out, s0):
    """GIM of states ``s0 .. s0 + L - 1`` (fewer at the end), as :func:`gim_one`:
    composite bodies from the tip (eqs. 8-11), each one's wrench ``M~_i p_i`` carried back joint
    by joint and projected (eqs. 6-7), row ``i`` of the lower triangle for all lanes at once."""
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
        rn = r[i + 1] if i < n - 1 else r[i]  # (not read at the tip)
        _composite(S, rn, P[i, MASS], d[i], J[i], e[i], W, MT[i, i], i < n - 1, jtype[i] == 0, w)
        j = i - 1
        while j >= 0:
            steps = min(4, j + 1)
            _carry(W, r, e, MT[i], jtype, j, steps, w)
            j -= steps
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
