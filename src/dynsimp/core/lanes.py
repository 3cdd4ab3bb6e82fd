"""Batch kernels that run the DeNOC recursions over a chunk of states at once ("lanes").

The reference kernels of :mod:`dynsimp.core.kernels` (``forward_kinematics_one``, ``gim_one``,
``inverse_dynamics_one``, ``forward_dynamics_one``) walk the chain for one state. Here a chunk of
up to ``LANES`` (= ``kernels.CHUNK``) states is transposed so that each quantity of the
recursion is a row of ``LANES`` numbers, one per state, and every step of the recursion is a
small loop over the lanes with no data-dependent branch inside: LLVM turns those loops into
SIMD code. The equations and the order of the recursions are those of the reference kernels (seed eqs. 4-11
and the articulated-body form of the DeNOC forward algorithm); what differs is only

* ``cos``/``sin`` of the joint angles come from :func:`cos_sin`, a branch-free polynomial
  (fdlibm's kernels, max error 1.1e-16 against ``np.cos``/``np.sin``; for ``|q| > 1e5`` the
  chunk falls back to ``np.cos``/``np.sin``);
* each body's inertia about its origin ``O_k`` and first moment are rotated into the world from
  their constant values in the joint frame, instead of being shifted from the mass centre per
  state (the parallel-axis theorem, applied once per chunk);
* positions enter only as offsets ``r_k = O_k - O_{k-1}`` (``r_0 = 0``: the base origin's
  position does not matter), computed directly rather than as differences of origins;
* the 6x6 symmetric articulated inertias of the forward dynamics are kept as 21 numbers and
  shifted between origins in closed form.

The lane code is also compiled with ``fastmath={"contract"}``: multiplies and adds may fuse into
FMA instructions (one rounding instead of two); no other fast-math assumption is made, so NaN and
infinity propagate as usual. So the results equal the reference kernels' up to rounding (~1e-15
relative). Every ``*_batch`` function runs chunks in parallel (``prange``); every ``*_serial``
one runs the same chunk code on the calling thread, for batches too small to be worth waking the
thread pool.

Lane arrays are laid out ``[body, component, lane]``: ``r``, ``e``, ``d`` are ``(n, 3, L)``
(offset, axis, first moment ``m_k c_k``) and ``J`` is ``(n, 6, L)`` holding the inertia about
``O_k`` as ``(xx, yy, zz, xy, xz, yz)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .kernels import ARMATURE, CHUNK, COM, INERTIA, MASS, PIVOT_TOLERANCE, POS, ROT

LANES = CHUNK
_opts = {"cache": True, "nogil": True, "error_model": "numpy", "fastmath": {"contract"}}
# the small loops over the lanes are inlined (Numba IR) into the chunk functions that allocate the
# lane arrays: there LLVM sees constant strides and distinct arrays, and vectorizes every loop
_lane = {"cache": True, "error_model": "numpy", "inline": "always", "fastmath": {"contract"}}

# Cody-Waite split of pi/2 and the minimax polynomials of fdlibm's __kernel_sin / __kernel_cos
_P1, _P2, _P3 = 1.57079632673412561417e00, 6.07710050630396597660e-11, 2.02226624871116645580e-21
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
_BIG = 1e5  # beyond this the three-part reduction loses digits: use the library functions


@njit(**_lane)
def cos_sin(x):
    """``(cos x, sin x)`` without branches: reduce by the nearest multiple ``k`` of pi/2, evaluate
    both polynomials on ``[-pi/4, pi/4]`` and pick/sign them by ``k mod 4``. For ``|x| <= 1e5``."""
    k = np.floor(x * 0.636619772367581343076 + 0.5)
    r = ((x - k * _P1) - k * _P2) - k * _P3
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6))))))
    q = np.int64(k) & 3
    odd = (q & 1) == 1
    sn = c if odd else s
    cs = s if odd else c
    return cs * (1.0 - ((q + 1) & 2)), sn * (1.0 - (q & 2))


# ---------------------------------------------------------------------------------------------
# kinematics (as kernels.forward_kinematics_one)


@njit(**_lane)
def _transpose_in(X, s0, Lc, XT):
    """``XT[k, l] = X[s0 + l, k]``; lanes past ``Lc`` are zero (they are computed, never stored)."""
    XT[:, :] = 0.0
    for l in range(Lc):
        for k in range(X.shape[1]):
            XT[k, l] = X[s0 + l, k]


@njit(**_lane)
def _cos_sin_lanes(x, CS, w):
    """``CS = (cos x, sin x)`` over the lanes by :func:`cos_sin`, or by the library functions
    when some angle of the chunk is beyond its range."""
    big = False
    for l in range(w):
        big |= abs(x[l]) > _BIG
    if big:
        for l in range(w):
            CS[0, l], CS[1, l] = np.cos(x[l]), np.sin(x[l])
    else:
        for l in range(w):
            CS[0, l], CS[1, l] = cos_sin(x[l])


@njit(**_lane)
def _offset(R, rk, p0, p1, p2, w):
    """``r_k = R_{k-1} p_k``: the fixed placement offset of joint ``k`` in the world."""
    for l in range(w):
        rk[0, l] = R[0, l] * p0 + R[1, l] * p1 + R[2, l] * p2
        rk[1, l] = R[3, l] * p0 + R[4, l] * p1 + R[5, l] * p2
        rk[2, l] = R[6, l] * p0 + R[7, l] * p1 + R[8, l] * p2


@njit(**_lane)
def _rotate(R, CS, b, w):
    """``R <- R b Rz(q)``, ``b`` the fixed placement rotation (row-major), ``CS`` its cos/sin."""
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8]
    for l in range(w):
        r00, r01, r02 = R[0, l], R[1, l], R[2, l]
        r10, r11, r12 = R[3, l], R[4, l], R[5, l]
        r20, r21, r22 = R[6, l], R[7, l], R[8, l]
        a00 = r00 * b00 + r01 * b10 + r02 * b20
        a01 = r00 * b01 + r01 * b11 + r02 * b21
        a02 = r00 * b02 + r01 * b12 + r02 * b22
        a10 = r10 * b00 + r11 * b10 + r12 * b20
        a11 = r10 * b01 + r11 * b11 + r12 * b21
        a12 = r10 * b02 + r11 * b12 + r12 * b22
        a20 = r20 * b00 + r21 * b10 + r22 * b20
        a21 = r20 * b01 + r21 * b11 + r22 * b21
        a22 = r20 * b02 + r21 * b12 + r22 * b22
        cq, sq = CS[0, l], CS[1, l]
        R[0, l], R[1, l], R[2, l] = a00 * cq + a01 * sq, a01 * cq - a00 * sq, a02
        R[3, l], R[4, l], R[5, l] = a10 * cq + a11 * sq, a11 * cq - a10 * sq, a12
        R[6, l], R[7, l], R[8, l] = a20 * cq + a21 * sq, a21 * cq - a20 * sq, a22


@njit(**_lane)
def _slide(R, x, rk, w):
    """Prismatic joint: its origin moves by ``q e_k`` (``e_k`` = new local ``z``)."""
    for l in range(w):
        rk[0, l] += R[2, l] * x[l]
        rk[1, l] += R[5, l] * x[l]
        rk[2, l] += R[8, l] * x[l]


@njit(**_lane)
def _body(R, d0, d1, d2, jxx, jyy, jzz, jxy, jxz, jyz, ek, dk, Jk, w):
    """Axis ``e_k``, first moment ``R d`` and inertia about ``O_k``, ``R J R^T``, in the world."""
    for l in range(w):
        r00, r01, r02 = R[0, l], R[1, l], R[2, l]
        r10, r11, r12 = R[3, l], R[4, l], R[5, l]
        r20, r21, r22 = R[6, l], R[7, l], R[8, l]
        ek[0, l], ek[1, l], ek[2, l] = r02, r12, r22
        dk[0, l] = r00 * d0 + r01 * d1 + r02 * d2
        dk[1, l] = r10 * d0 + r11 * d1 + r12 * d2
        dk[2, l] = r20 * d0 + r21 * d1 + r22 * d2
        t00 = r00 * jxx + r01 * jxy + r02 * jxz
        t01 = r00 * jxy + r01 * jyy + r02 * jyz
        t02 = r00 * jxz + r01 * jyz + r02 * jzz
        t10 = r10 * jxx + r11 * jxy + r12 * jxz
        t11 = r10 * jxy + r11 * jyy + r12 * jyz
        t12 = r10 * jxz + r11 * jyz + r12 * jzz
        t20 = r20 * jxx + r21 * jxy + r22 * jxz
        t21 = r20 * jxy + r21 * jyy + r22 * jyz
        t22 = r20 * jxz + r21 * jyz + r22 * jzz
        Jk[0, l] = t00 * r00 + t01 * r01 + t02 * r02
        Jk[1, l] = t10 * r10 + t11 * r11 + t12 * r12
        Jk[2, l] = t20 * r20 + t21 * r21 + t22 * r22
        Jk[3, l] = t00 * r10 + t01 * r11 + t02 * r12
        Jk[4, l] = t00 * r20 + t01 * r21 + t02 * r22
        Jk[5, l] = t10 * r20 + t11 * r21 + t12 * r22


@njit(**_lane)
def kinematics_lanes(jtype, P, QT, r, e, d, J, R, CS, w):
    """Forward kinematics of a chunk, as :func:`dynsimp.core.kernels.forward_kinematics_one`:
    ``R_k = R_{k-1} B_k Rz(q_k)`` (or ``Tz``), then the lane arrays ``r``, ``e``, ``d``, ``J``
    described in the module docstring. ``R`` (9, L) and ``CS`` (2, L) are work arrays.

    The inertia about ``O_k`` in the joint frame, ``I_c + m(|c|^2 1 - c c^T)`` (what
    ``kernels.body_inertia_about_origin`` computes in the world), is formed once per chunk.
    """
    n = QT.shape[0]
    R[:, :] = 0.0
    R[0, :], R[4, :], R[8, :] = 1.0, 1.0, 1.0
    for k in range(n):
        row = P[k]
        if k == 0:
            r[0, :, :] = 0.0
        else:
            _offset(R, r[k], row[POS], row[POS + 1], row[POS + 2], w)
        if jtype[k] == 0:
            _cos_sin_lanes(QT[k], CS, w)
        else:
            CS[0, :], CS[1, :] = 1.0, 0.0
        _rotate(R, CS, row[ROT : ROT + 9], w)
        if jtype[k] != 0 and k > 0:
            _slide(R, QT[k], r[k], w)
        m, cx, cy, cz = row[MASS], row[COM], row[COM + 1], row[COM + 2]
        cc = cx * cx + cy * cy + cz * cz
        _body(
            R,
            m * cx,
            m * cy,
            m * cz,
            row[INERTIA] + m * (cc - cx * cx),
            row[INERTIA + 1] + m * (cc - cy * cy),
            row[INERTIA + 2] + m * (cc - cz * cz),
            row[INERTIA + 3] - m * cx * cy,
            row[INERTIA + 4] - m * cx * cz,
            row[INERTIA + 5] - m * cy * cz,
            e[k],
            d[k],
            J[k],
            w,
        )


@njit(**_opts)
def _lane_width(N, s0):
    """States in the chunk at ``s0`` and the lane count to compute: that many rounded up to a
    multiple of 8 (the lanes past the states hold zeros and are never stored)."""
    Lc = min(N, s0 + LANES) - s0
    return Lc, min(LANES, (Lc + 7) // 8 * 8)


@njit(**_lane)
def _kinematic_work(n):
    """Lane arrays of full width: constant strides let LLVM vectorize without alias checks."""
    L = LANES
    r, e, d, J = np.empty((n, 3, L)), np.empty((n, 3, L)), np.empty((n, 3, L)), np.empty((n, 6, L))
    return r, e, d, J, np.empty((9, L)), np.empty((2, L))


# ---------------------------------------------------------------------------------------------
# GIM (as kernels.gim_one)


@njit(**_lane)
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


@njit(**_lane)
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


@njit(**_lane)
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


@njit(**_lane)
def _wrench_prismatic(S, ei, W, Mii, w):
    """``M~_i p_i`` about ``O_i`` for a prismatic joint, and its projection ``i_ii``."""
    for l in range(w):
        mt, dx, dy, dz = S[0, l], S[1, l], S[2, l], S[3, l]
        ex, ey, ez = ei[0, l], ei[1, l], ei[2, l]
        W[0, l], W[1, l], W[2, l] = dy * ez - dz * ey, dz * ex - dx * ez, dx * ey - dy * ex
        fx, fy, fz = mt * ex, mt * ey, mt * ez
        W[3, l], W[4, l], W[5, l] = fx, fy, fz
        Mii[l] = ex * fx + ey * fy + ez * fz


@njit(**_lane)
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


@njit(**_lane)
def _carry_prismatic(W, rn, ej, Mij, w):
    """``A_{j+1,j}^T`` on the wrench, then ``e_j . f``."""
    for l in range(w):
        rx, ry, rz = rn[0, l], rn[1, l], rn[2, l]
        fx, fy, fz = W[3, l], W[4, l], W[5, l]
        W[0, l] += ry * fz - rz * fy
        W[1, l] += rz * fx - rx * fz
        W[2, l] += rx * fy - ry * fx
        Mij[l] = ej[0, l] * fx + ej[1, l] * fy + ej[2, l] * fz


@njit(**_opts)
def _gim_chunk(jtype, P, Q, out, s0):
    """GIM of states ``s0 .. s0 + L - 1`` (fewer at the end), as :func:`kernels.gim_one`:
    composite bodies from the tip (eqs. 8-11), each one's wrench ``M~_i p_i`` carried back joint
    by joint and projected (eqs. 6-7), column ``i`` of the lower triangle for all lanes at once."""
    n, L = Q.shape[1], LANES
    Lc, w = _lane_width(Q.shape[0], s0)
    QT = np.empty((n, L))
    _transpose_in(Q, s0, Lc, QT)
    r, e, d, J, R, CS = _kinematic_work(n)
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


@njit(parallel=True, **_opts)
def gim_batch(jtype, P, Q, out):
    """``out[s] = gim_one(Q[s])`` for every row, chunks of ``LANES`` states in parallel."""
    for chunk in prange((Q.shape[0] + LANES - 1) // LANES):
        _gim_chunk(jtype, P, Q, out, chunk * LANES)


@njit(**_opts)
def gim_serial(jtype, P, Q, out):
    """:func:`gim_batch` on the calling thread."""
    for chunk in range((Q.shape[0] + LANES - 1) // LANES):
        _gim_chunk(jtype, P, Q, out, chunk * LANES)


# ---------------------------------------------------------------------------------------------
# inverse dynamics (as kernels.inverse_dynamics_one)


@njit(**_lane)
def _accelerate(V, rk, ek, qd, qdd, revolute, w):
    """Eq. (4) and its rate: ``V`` = (w, alpha, acceleration of the origin) of body ``i-1`` becomes
    that of body ``i`` (the origin's acceleration gains ``alpha x r + w x (w x r)``)."""
    for l in range(w):
        wx, wy, wz, ax, ay, az = V[0, l], V[1, l], V[2, l], V[3, l], V[4, l], V[5, l]
        lx, ly, lz = V[6, l], V[7, l], V[8, l]
        rx, ry, rz = rk[0, l], rk[1, l], rk[2, l]
        wrx, wry, wrz = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
        lx += ay * rz - az * ry + wy * wrz - wz * wry
        ly += az * rx - ax * rz + wz * wrx - wx * wrz
        lz += ax * ry - ay * rx + wx * wry - wy * wrx
        ex, ey, ez = ek[0, l], ek[1, l], ek[2, l]
        a, v = qdd[l], qd[l]
        if revolute:
            V[3, l] = ax + ex * a + (wy * ez - wz * ey) * v
            V[4, l] = ay + ey * a + (wz * ex - wx * ez) * v
            V[5, l] = az + ez * a + (wx * ey - wy * ex) * v
            V[0, l], V[1, l], V[2, l] = wx + ex * v, wy + ey * v, wz + ez * v
            V[6, l], V[7, l], V[8, l] = lx, ly, lz
        else:
            V[6, l] = lx + ex * a + 2.0 * (wy * ez - wz * ey) * v
            V[7, l] = ly + ey * a + 2.0 * (wz * ex - wx * ez) * v
            V[8, l] = lz + ez * a + 2.0 * (wx * ey - wy * ex) * v


@njit(**_lane)
def _newton_euler(V, m, di, Ji, Wi, w):
    """Body ``i``'s wrench about ``O_i``: ``n = J alpha + w x J w + d x l``,
    ``f = m l + alpha x d + w x (w x d)``."""
    for l in range(w):
        wx, wy, wz, ax, ay, az = V[0, l], V[1, l], V[2, l], V[3, l], V[4, l], V[5, l]
        lx, ly, lz = V[6, l], V[7, l], V[8, l]
        j00, j11, j22, j01, j02, j12 = Ji[0, l], Ji[1, l], Ji[2, l], Ji[3, l], Ji[4, l], Ji[5, l]
        dx, dy, dz = di[0, l], di[1, l], di[2, l]
        hx = j00 * wx + j01 * wy + j02 * wz
        hy = j01 * wx + j11 * wy + j12 * wz
        hz = j02 * wx + j12 * wy + j22 * wz
        Wi[0, l] = j00 * ax + j01 * ay + j02 * az + wy * hz - wz * hy + dy * lz - dz * ly
        Wi[1, l] = j01 * ax + j11 * ay + j12 * az + wz * hx - wx * hz + dz * lx - dx * lz
        Wi[2, l] = j02 * ax + j12 * ay + j22 * az + wx * hy - wy * hx + dx * ly - dy * lx
        wdx, wdy, wdz = wy * dz - wz * dy, wz * dx - wx * dz, wx * dy - wy * dx
        Wi[3, l] = m * lx + ay * dz - az * dy + wy * wdz - wz * wdy
        Wi[4, l] = m * ly + az * dx - ax * dz + wz * wdx - wx * wdz
        Wi[5, l] = m * lz + ax * dy - ay * dx + wx * wdy - wy * wdx


@njit(**_lane)
def _gather(F, Wi, rn, ek, off, arm, qdd, tau, w):
    """``F <- A_{i+1,i}^T F + w_i`` (``rn = r_{i+1}``, zero at the tip), ``tau_i = p_i^T F``."""
    for l in range(w):
        nx, ny, nz, fx, fy, fz = F[0, l], F[1, l], F[2, l], F[3, l], F[4, l], F[5, l]
        rx, ry, rz = rn[0, l], rn[1, l], rn[2, l]
        nx += ry * fz - rz * fy
        ny += rz * fx - rx * fz
        nz += rx * fy - ry * fx
        F[0, l], F[1, l], F[2, l] = nx + Wi[0, l], ny + Wi[1, l], nz + Wi[2, l]
        F[3, l], F[4, l], F[5, l] = fx + Wi[3, l], fy + Wi[4, l], fz + Wi[5, l]
        tau[l] = ek[0, l] * F[off, l] + ek[1, l] * F[off + 1, l] + ek[2, l] * F[off + 2, l] + arm * qdd[l]


@njit(**_opts)
def _inverse_dynamics_chunk(jtype, P, gravity, Q, Qd, Qdd, out, s0):
    """Inverse dynamics of one chunk, as :func:`kernels.inverse_dynamics_one`: twists and their
    rates outwards (eq. 4, the base accelerating at ``-g``), Newton-Euler wrenches about the
    ``O_i``, then wrenches back by the transpose of eq. (4) and ``tau_i = p_i^T w_i``."""
    n, L = Q.shape[1], LANES
    Lc, w = _lane_width(Q.shape[0], s0)
    QT, QdT, QddT, TT = np.empty((n, L)), np.empty((n, L)), np.empty((n, L)), np.empty((n, L))
    _transpose_in(Q, s0, Lc, QT)
    _transpose_in(Qd, s0, Lc, QdT)
    _transpose_in(Qdd, s0, Lc, QddT)
    r, e, d, J, R, CS = _kinematic_work(n)
    kinematics_lanes(jtype, P, QT, r, e, d, J, R, CS, w)
    V, Wb, F, Z = np.zeros((9, L)), np.empty((n, 6, L)), np.zeros((6, L)), np.zeros((3, L))
    V[6, :], V[7, :], V[8, :] = -gravity[0], -gravity[1], -gravity[2]
    for i in range(n):
        _accelerate(V, r[i], e[i], QdT[i], QddT[i], jtype[i] == 0, w)
        _newton_euler(V, P[i, MASS], d[i], J[i], Wb[i], w)
    for i in range(n - 1, -1, -1):
        rn = r[i + 1] if i < n - 1 else Z
        _gather(F, Wb[i], rn, e[i], 0 if jtype[i] == 0 else 3, P[i, ARMATURE], QddT[i], TT[i], w)
    for l in range(Lc):
        for k in range(n):
            out[s0 + l, k] = TT[k, l]


@njit(parallel=True, **_opts)
def inverse_dynamics_batch(jtype, P, gravity, Q, Qd, Qdd, out):
    """``out[s] = inverse_dynamics_one(Q[s], Qd[s], Qdd[s])``, chunks in parallel."""
    for chunk in prange((Q.shape[0] + LANES - 1) // LANES):
        _inverse_dynamics_chunk(jtype, P, gravity, Q, Qd, Qdd, out, chunk * LANES)


@njit(**_opts)
def inverse_dynamics_serial(jtype, P, gravity, Q, Qd, Qdd, out):
    """:func:`inverse_dynamics_batch` on the calling thread."""
    for chunk in range((Q.shape[0] + LANES - 1) // LANES):
        _inverse_dynamics_chunk(jtype, P, gravity, Q, Qd, Qdd, out, chunk * LANES)


# ---------------------------------------------------------------------------------------------
# forward dynamics (as kernels.forward_dynamics_one)
#
# A symmetric 6x6 inertia [[A, B], [B^T, C]] about a point is kept as 21 lane rows:
# A (00 01 02 11 12 22), B (row-major 00 .. 22), C (00 01 02 11 12 22).


@njit(**_lane)
def _bias_terms(Wv, rk, ek, qd, m, di, Ji, sr, sp, Zi, IAi, bAi, w):
    """Outward pass: velocity-product twist rate ``Z_i``, body ``i``'s 6x6 inertia about ``O_i``
    (eq. 10) into ``IA_i`` and its bias ``bA_i``; ``Wv`` carries the angular velocity.
    ``sr``/``sp`` are 1/0 for a revolute joint, 0/1 for a prismatic one."""
    for l in range(w):
        wx, wy, wz = Wv[0, l], Wv[1, l], Wv[2, l]
        rx, ry, rz = rk[0, l], rk[1, l], rk[2, l]
        ex, ey, ez = ek[0, l], ek[1, l], ek[2, l]
        v = qd[l]
        wrx, wry, wrz = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
        cx_, cy_, cz_ = (wy * ez - wz * ey) * v, (wz * ex - wx * ez) * v, (wx * ey - wy * ex) * v
        Zi[0, l], Zi[1, l], Zi[2, l] = sr * cx_, sr * cy_, sr * cz_
        Zi[3, l] = wy * wrz - wz * wry + 2.0 * sp * cx_
        Zi[4, l] = wz * wrx - wx * wrz + 2.0 * sp * cy_
        Zi[5, l] = wx * wry - wy * wrx + 2.0 * sp * cz_
        wx, wy, wz = wx + sr * ex * v, wy + sr * ey * v, wz + sr * ez * v
        Wv[0, l], Wv[1, l], Wv[2, l] = wx, wy, wz
        j00, j11, j22, j01, j02, j12 = Ji[0, l], Ji[1, l], Ji[2, l], Ji[3, l], Ji[4, l], Ji[5, l]
        dx, dy, dz = di[0, l], di[1, l], di[2, l]
        IAi[0, l], IAi[1, l], IAi[2, l], IAi[3, l], IAi[4, l], IAi[5, l] = j00, j01, j02, j11, j12, j22
        IAi[6, l], IAi[7, l], IAi[8, l] = 0.0, -dz, dy  # B = [d]x
        IAi[9, l], IAi[10, l], IAi[11, l] = dz, 0.0, -dx
        IAi[12, l], IAi[13, l], IAi[14, l] = -dy, dx, 0.0
        IAi[15, l], IAi[16, l], IAi[17, l], IAi[18, l], IAi[19, l], IAi[20, l] = m, 0.0, 0.0, m, 0.0, m
        hx = j00 * wx + j01 * wy + j02 * wz
        hy = j01 * wx + j11 * wy + j12 * wz
        hz = j02 * wx + j12 * wy + j22 * wz
        bAi[0, l], bAi[1, l], bAi[2, l] = wy * hz - wz * hy, wz * hx - wx * hz, wx * hy - wy * hx
        wdx, wdy, wdz = wy * dz - wz * dy, wz * dx - wx * dz, wx * dy - wy * dx
        bAi[3, l], bAi[4, l], bAi[5, l] = wy * wdz - wz * wdy, wz * wdx - wx * wdz, wx * wdy - wy * wdx


@njit(**_lane)
def _articulate(IAi, bAi, Zi, ek, tau, arm, sr, sp, Ui, Du, IAp, bAp, rk, shift, w):
    """Backward pass at joint ``i``: ``U_i = IA_i p_i``, ``D_i = p_i^T U_i + armature``,
    ``u_i = tau_i - p_i^T bA_i``; then (``shift``: ``i > 0``) ``Ia = IA - U U^T / D`` and
    ``ba = bA + Ia Z + U u / D`` are carried to ``O_{i-1}`` and added to ``IA_{i-1}``, ``bA_{i-1}``:
    ``A^T Ia A`` in closed form (``B' = B + [r]x C``, ``A' = A - B' [r]x - ([B [r]x)^T``), as
    ``kernels._shift_add`` does with 6x6 products."""
    for l in range(w):
        a00, a01, a02, a11, a12, a22 = IAi[0, l], IAi[1, l], IAi[2, l], IAi[3, l], IAi[4, l], IAi[5, l]
        b00, b01, b02 = IAi[6, l], IAi[7, l], IAi[8, l]
        b10, b11, b12 = IAi[9, l], IAi[10, l], IAi[11, l]
        b20, b21, b22 = IAi[12, l], IAi[13, l], IAi[14, l]
        c00, c01, c02, c11, c12, c22 = IAi[15, l], IAi[16, l], IAi[17, l], IAi[18, l], IAi[19, l], IAi[20, l]
        ex, ey, ez = ek[0, l], ek[1, l], ek[2, l]
        pw0, pw1, pw2, pv0, pv1, pv2 = sr * ex, sr * ey, sr * ez, sp * ex, sp * ey, sp * ez
        u0 = a00 * pw0 + a01 * pw1 + a02 * pw2 + b00 * pv0 + b01 * pv1 + b02 * pv2
        u1 = a01 * pw0 + a11 * pw1 + a12 * pw2 + b10 * pv0 + b11 * pv1 + b12 * pv2
        u2 = a02 * pw0 + a12 * pw1 + a22 * pw2 + b20 * pv0 + b21 * pv1 + b22 * pv2
        u3 = b00 * pw0 + b10 * pw1 + b20 * pw2 + c00 * pv0 + c01 * pv1 + c02 * pv2
        u4 = b01 * pw0 + b11 * pw1 + b21 * pw2 + c01 * pv0 + c11 * pv1 + c12 * pv2
        u5 = b02 * pw0 + b12 * pw1 + b22 * pw2 + c02 * pv0 + c12 * pv1 + c22 * pv2
        D = pw0 * u0 + pw1 * u1 + pw2 * u2 + pv0 * u3 + pv1 * u4 + pv2 * u5 + arm
        # a pivot below PIVOT_TOLERANCE times the trace of its block: the GIM is singular here;
        # NaN then runs into every joint's result (joint 1's included), as the caller tests
        if not PIVOT_TOLERANCE * (sr * (a00 + a11 + a22) + sp * (c00 + c11 + c22) + arm) < D:
            D = np.nan
        g0, g1, g2, g3, g4, g5 = bAi[0, l], bAi[1, l], bAi[2, l], bAi[3, l], bAi[4, l], bAi[5, l]
        u = tau[l] - (pw0 * g0 + pw1 * g1 + pw2 * g2 + pv0 * g3 + pv1 * g4 + pv2 * g5)
        Ui[0, l], Ui[1, l], Ui[2, l], Ui[3, l], Ui[4, l], Ui[5, l] = u0, u1, u2, u3, u4, u5
        Du[0, l], Du[1, l] = D, u
        if shift:
            inv = 1.0 / D
            a00 -= u0 * u0 * inv
            a01 -= u0 * u1 * inv
            a02 -= u0 * u2 * inv
            a11 -= u1 * u1 * inv
            a12 -= u1 * u2 * inv
            a22 -= u2 * u2 * inv
            b00 -= u0 * u3 * inv
            b01 -= u0 * u4 * inv
            b02 -= u0 * u5 * inv
            b10 -= u1 * u3 * inv
            b11 -= u1 * u4 * inv
            b12 -= u1 * u5 * inv
            b20 -= u2 * u3 * inv
            b21 -= u2 * u4 * inv
            b22 -= u2 * u5 * inv
            c00 -= u3 * u3 * inv
            c01 -= u3 * u4 * inv
            c02 -= u3 * u5 * inv
            c11 -= u4 * u4 * inv
            c12 -= u4 * u5 * inv
            c22 -= u5 * u5 * inv
            z0, z1, z2, z3, z4, z5 = Zi[0, l], Zi[1, l], Zi[2, l], Zi[3, l], Zi[4, l], Zi[5, l]
            k = u * inv
            n0 = g0 + a00 * z0 + a01 * z1 + a02 * z2 + b00 * z3 + b01 * z4 + b02 * z5 + u0 * k
            n1 = g1 + a01 * z0 + a11 * z1 + a12 * z2 + b10 * z3 + b11 * z4 + b12 * z5 + u1 * k
            n2 = g2 + a02 * z0 + a12 * z1 + a22 * z2 + b20 * z3 + b21 * z4 + b22 * z5 + u2 * k
            f0 = g3 + b00 * z0 + b10 * z1 + b20 * z2 + c00 * z3 + c01 * z4 + c02 * z5 + u3 * k
            f1 = g4 + b01 * z0 + b11 * z1 + b21 * z2 + c01 * z3 + c11 * z4 + c12 * z5 + u4 * k
            f2 = g5 + b02 * z0 + b12 * z1 + b22 * z2 + c02 * z3 + c12 * z4 + c22 * z5 + u5 * k
            rx, ry, rz = rk[0, l], rk[1, l], rk[2, l]
            bAp[0, l] += n0 + ry * f2 - rz * f1  # A^T ba: the moment gains r x f
            bAp[1, l] += n1 + rz * f0 - rx * f2
            bAp[2, l] += n2 + rx * f1 - ry * f0
            bAp[3, l] += f0
            bAp[4, l] += f1
            bAp[5, l] += f2
            # B' = B + [r]x C: column b of [r]x C is r x C[:, b]
            q00 = b00 + ry * c02 - rz * c01
            q10 = b10 + rz * c00 - rx * c02
            q20 = b20 + rx * c01 - ry * c00
            q01 = b01 + ry * c12 - rz * c11
            q11 = b11 + rz * c01 - rx * c12
            q21 = b21 + rx * c11 - ry * c01
            q02 = b02 + ry * c22 - rz * c12
            q12 = b12 + rz * c02 - rx * c22
            q22 = b22 + rx * c12 - ry * c02
            # A' = A - B' [r]x - (B [r]x)^T: row a of X [r]x is X[a, :] x r
            k00 = q01 * rz - q02 * ry
            k01 = q02 * rx - q00 * rz
            k02 = q00 * ry - q01 * rx
            k11 = q12 * rx - q10 * rz
            k12 = q10 * ry - q11 * rx
            k22 = q20 * ry - q21 * rx
            h00 = b01 * rz - b02 * ry
            h10 = b11 * rz - b12 * ry
            h20 = b21 * rz - b22 * ry
            h11 = b12 * rx - b10 * rz
            h21 = b22 * rx - b20 * rz
            h22 = b20 * ry - b21 * rx
            IAp[0, l] += a00 - k00 - h00
            IAp[1, l] += a01 - k01 - h10
            IAp[2, l] += a02 - k02 - h20
            IAp[3, l] += a11 - k11 - h11
            IAp[4, l] += a12 - k12 - h21
            IAp[5, l] += a22 - k22 - h22
            IAp[6, l] += q00
            IAp[7, l] += q01
            IAp[8, l] += q02
            IAp[9, l] += q10
            IAp[10, l] += q11
            IAp[11, l] += q12
            IAp[12, l] += q20
            IAp[13, l] += q21
            IAp[14, l] += q22
            IAp[15, l] += c00
            IAp[16, l] += c01
            IAp[17, l] += c02
            IAp[18, l] += c11
            IAp[19, l] += c12
            IAp[20, l] += c22


@njit(**_lane)
def _solve_joint(T, rk, Zi, Ui, Du, ek, sr, sp, acc, w):
    """Forward pass at joint ``i``: ``T <- A_{i,i-1} T + Z_i`` (``r_0 = 0``),
    ``qdd_i = (u_i - U_i^T T) / D_i``, then ``T += p_i qdd_i``."""
    for l in range(w):
        t0, t1, t2, t3, t4, t5 = T[0, l], T[1, l], T[2, l], T[3, l], T[4, l], T[5, l]
        rx, ry, rz = rk[0, l], rk[1, l], rk[2, l]
        t3 += t1 * rz - t2 * ry
        t4 += t2 * rx - t0 * rz
        t5 += t0 * ry - t1 * rx
        t0, t1, t2 = t0 + Zi[0, l], t1 + Zi[1, l], t2 + Zi[2, l]
        t3, t4, t5 = t3 + Zi[3, l], t4 + Zi[4, l], t5 + Zi[5, l]
        s = Ui[0, l] * t0 + Ui[1, l] * t1 + Ui[2, l] * t2 + Ui[3, l] * t3 + Ui[4, l] * t4 + Ui[5, l] * t5
        a = (Du[1, l] - s) / Du[0, l]
        acc[l] = a
        ex, ey, ez = ek[0, l] * a, ek[1, l] * a, ek[2, l] * a
        T[0, l], T[1, l], T[2, l] = t0 + sr * ex, t1 + sr * ey, t2 + sr * ez
        T[3, l], T[4, l], T[5, l] = t3 + sp * ex, t4 + sp * ey, t5 + sp * ez


@njit(**_opts)
def _forward_dynamics_chunk(jtype, P, gravity, Q, Qd, Tau, out, s0):
    """Forward dynamics of one chunk, as :func:`kernels.forward_dynamics_one`: the
    articulated-body recursion about the ``O_i`` (outward bias terms, backward articulated
    inertias ``IA_i`` and biases ``bA_i``, outward solve with the base accelerating at ``-g``)."""
    n, L = Q.shape[1], LANES
    Lc, w = _lane_width(Q.shape[0], s0)
    QT, QdT, TauT, AT = np.empty((n, L)), np.empty((n, L)), np.empty((n, L)), np.empty((n, L))
    _transpose_in(Q, s0, Lc, QT)
    _transpose_in(Qd, s0, Lc, QdT)
    _transpose_in(Tau, s0, Lc, TauT)
    r, e, d, J, R, CS = _kinematic_work(n)
    kinematics_lanes(jtype, P, QT, r, e, d, J, R, CS, w)
    Wv, Z, IA, bA = np.zeros((3, L)), np.empty((n, 6, L)), np.empty((n, 21, L)), np.empty((n, 6, L))
    U, Du, T = np.empty((n, 6, L)), np.empty((n, 2, L)), np.zeros((6, L))
    for i in range(n):
        sr = 1.0 if jtype[i] == 0 else 0.0
        _bias_terms(Wv, r[i], e[i], QdT[i], P[i, MASS], d[i], J[i], sr, 1.0 - sr, Z[i], IA[i], bA[i], w)
    for i in range(n - 1, -1, -1):
        sr = 1.0 if jtype[i] == 0 else 0.0
        ip = i - 1 if i > 0 else 0
        _articulate(
            IA[i], bA[i], Z[i], e[i], TauT[i], P[i, ARMATURE], sr, 1.0 - sr, U[i], Du[i], IA[ip], bA[ip], r[i], i > 0, w
        )
    T[3, :], T[4, :], T[5, :] = -gravity[0], -gravity[1], -gravity[2]
    for i in range(n):
        sr = 1.0 if jtype[i] == 0 else 0.0
        _solve_joint(T, r[i], Z[i], U[i], Du[i], e[i], sr, 1.0 - sr, AT[i], w)
    for l in range(Lc):
        for k in range(n):
            out[s0 + l, k] = AT[k, l]


@njit(parallel=True, **_opts)
def forward_dynamics_batch(jtype, P, gravity, Q, Qd, Tau, out):
    """``out[s] = forward_dynamics_one(Q[s], Qd[s], Tau[s])``, chunks in parallel."""
    for chunk in prange((Q.shape[0] + LANES - 1) // LANES):
        _forward_dynamics_chunk(jtype, P, gravity, Q, Qd, Tau, out, chunk * LANES)


@njit(**_opts)
def forward_dynamics_serial(jtype, P, gravity, Q, Qd, Tau, out):
    """:func:`forward_dynamics_batch` on the calling thread."""
    for chunk in range((Q.shape[0] + LANES - 1) // LANES):
        _forward_dynamics_chunk(jtype, P, gravity, Q, Qd, Tau, out, chunk * LANES)
