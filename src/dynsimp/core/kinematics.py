"""Forward kinematics of the DeNOC recursions, one state and a chunk of states ("lanes").

Everything in the core works in the world frame with *point-based* twists, as the DeNOC
formulation does: the twist of body ``i`` is ``t_i = [w_i; v_i]`` with ``v_i`` the velocity of
its origin ``O_i`` (a point on the joint-``i`` axis fixed to body ``i``), and a wrench is
``[n; f]`` with the moment about ``O_i``. The twist-propagation matrix (seed eq. 5a) shifts a
twist from ``O_j`` to ``O_i`` along ``r = O_i - O_j``::

    A_ij = [[1, 0], [-[r]x, 1]]          p_i = [e_i; 0] (revolute), [0; e_i] (prismatic)

(eq. 5b), and its transpose carries wrenches back. Because every vector is in one frame,
``A_ij`` holds only a translation, so each shift costs a few cross products. This module gives
every recursion what it needs of the pose: origins ``O_k`` (or offsets ``r_k = O_k - O_{k-1}``),
axes ``e_k`` and each body's mass data in the world.

The robot arrives packed (see :mod:`dynsimp.core.packing`): ``jtype[k]`` is 0 (revolute) or 1
(prismatic) and ``P[k]`` holds the fixed placement (whose local ``z`` is the joint axis) and the
inertial data of joint and body ``k``. Functions named ``*_one`` handle one configuration with
caller-provided work arrays (:func:`scalar_work`); the lane form (:func:`kinematics_lanes`,
:func:`chunk_kinematics`) is described in :mod:`dynsimp.core.lanes`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .lanes import JIT, LANE_JIT, LANES, cos_sin_lanes, lane_width, transpose_in
from .packing import COM, INERTIA, MASS, POS, ROT


@njit(**JIT)
def forward_kinematics_one(jtype, P, q, Rw, O, e, c, Ic):
    """World rotation ``Rw[k]``, origin ``O[k]``, axis ``e[k]``, mass-centre offset ``c[k]``
    (from ``O[k]``) and central inertia ``Ic[k]`` of every body, for one configuration.

    Packing turned every joint frame so that its axis is the local ``z`` (see
    :mod:`dynsimp.core.packing`), so the motion is ``Rz(q)`` or ``Tz(q)``.
    """
    n = q.shape[0]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    ox, oy, oz = 0.0, 0.0, 0.0
    for k in range(n):
        row = P[k]
        # frame before the motion: previous body frame times the fixed placement
        ox += r00 * row[POS] + r01 * row[POS + 1] + r02 * row[POS + 2]
        oy += r10 * row[POS] + r11 * row[POS + 1] + r12 * row[POS + 2]
        oz += r20 * row[POS] + r21 * row[POS + 1] + r22 * row[POS + 2]
        a00 = r00 * row[0] + r01 * row[3] + r02 * row[6]
        a01 = r00 * row[1] + r01 * row[4] + r02 * row[7]
        a02 = r00 * row[2] + r01 * row[5] + r02 * row[8]
        a10 = r10 * row[0] + r11 * row[3] + r12 * row[6]
        a11 = r10 * row[1] + r11 * row[4] + r12 * row[7]
        a12 = r10 * row[2] + r11 * row[5] + r12 * row[8]
        a20 = r20 * row[0] + r21 * row[3] + r22 * row[6]
        a21 = r20 * row[1] + r21 * row[4] + r22 * row[7]
        a22 = r20 * row[2] + r21 * row[5] + r22 * row[8]
        e[k, 0], e[k, 1], e[k, 2] = a02, a12, a22
        if jtype[k] == 0:  # R = A Rz(q)
            cq, sq = np.cos(q[k]), np.sin(q[k])
            r00, r01, r02 = a00 * cq + a01 * sq, a01 * cq - a00 * sq, a02
            r10, r11, r12 = a10 * cq + a11 * sq, a11 * cq - a10 * sq, a12
            r20, r21, r22 = a20 * cq + a21 * sq, a21 * cq - a20 * sq, a22
        else:  # R = A, origin moves along the axis
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = a00, a01, a02, a10, a11, a12, a20, a21, a22
            ox += a02 * q[k]
            oy += a12 * q[k]
            oz += a22 * q[k]
        Rw[k, 0, 0], Rw[k, 0, 1], Rw[k, 0, 2] = r00, r01, r02
        Rw[k, 1, 0], Rw[k, 1, 1], Rw[k, 1, 2] = r10, r11, r12
        Rw[k, 2, 0], Rw[k, 2, 1], Rw[k, 2, 2] = r20, r21, r22
        O[k, 0], O[k, 1], O[k, 2] = ox, oy, oz
        cx, cy, cz = row[COM], row[COM + 1], row[COM + 2]
        c[k, 0] = r00 * cx + r01 * cy + r02 * cz
        c[k, 1] = r10 * cx + r11 * cy + r12 * cz
        c[k, 2] = r20 * cx + r21 * cy + r22 * cz
        # central inertia in the world frame: R I R^T
        ixx, iyy, izz = row[INERTIA], row[INERTIA + 1], row[INERTIA + 2]
        ixy, ixz, iyz = row[INERTIA + 3], row[INERTIA + 4], row[INERTIA + 5]
        for i in range(3):
            ri0, ri1, ri2 = Rw[k, i, 0], Rw[k, i, 1], Rw[k, i, 2]
            t0 = ri0 * ixx + ri1 * ixy + ri2 * ixz
            t1 = ri0 * ixy + ri1 * iyy + ri2 * iyz
            t2 = ri0 * ixz + ri1 * iyz + ri2 * izz
            for j in range(i, 3):
                v = t0 * Rw[k, j, 0] + t1 * Rw[k, j, 1] + t2 * Rw[k, j, 2]
                Ic[k, i, j] = v
                Ic[k, j, i] = v


@njit(**JIT)
def body_inertia_about_origin(k, P, c, Ic):
    """Rotational inertia of body ``k`` about its origin ``O_k``, ``I_c + m(|c|^2 1 - c c^T)``,
    as its six independent entries ``(xx, xy, xz, yy, yz, zz)``."""
    m = P[k, MASS]
    cx, cy, cz = c[k, 0], c[k, 1], c[k, 2]
    cc = cx * cx + cy * cy + cz * cz
    return (
        Ic[k, 0, 0] + m * (cc - cx * cx),
        Ic[k, 0, 1] - m * cx * cy,
        Ic[k, 0, 2] - m * cx * cz,
        Ic[k, 1, 1] + m * (cc - cy * cy),
        Ic[k, 1, 2] - m * cy * cz,
        Ic[k, 2, 2] + m * (cc - cz * cz),
    )


@njit(**JIT)
def scalar_work(n):
    """Work arrays of :func:`forward_kinematics_one`: ``Rw, O, e, c, Ic``."""
    return np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3, 3))


@njit(**JIT)
def kinematics_single(jtype, P, q):
    """World rotation, origin ``O_k``, axis ``e_k``, mass-centre offset and central inertia.

    Example:
        >>> from dynsimp import models
        >>> from dynsimp.core.packing import pack
        >>> pk = pack(models.planar2r())
        >>> Rw, O, e, c, Ic = kinematics_single(pk.jtype, pk.P, np.zeros(2))
        >>> O.shape, e.shape
        ((2, 3), (2, 3))
    """
    work = scalar_work(q.shape[0])
    forward_kinematics_one(jtype, P, q, *work)
    return work


# ---------------------------------------------------------------------------------------------
# the same over a chunk of states (lanes)


@njit(**LANE_JIT)
def _offset(R, rk, p0, p1, p2, w):
    """``r_k = R_{k-1} p_k``: the fixed placement offset of joint ``k`` in the world."""
    for l in range(w):
        rk[0, l] = R[0, l] * p0 + R[1, l] * p1 + R[2, l] * p2
        rk[1, l] = R[3, l] * p0 + R[4, l] * p1 + R[5, l] * p2
        rk[2, l] = R[6, l] * p0 + R[7, l] * p1 + R[8, l] * p2


@njit(**LANE_JIT)
def _lane_matrix(R, l):
    """Lane ``l`` of the row-major 3x3 lane matrix ``R`` (9, L), as a 9-tuple."""
    return R[0, l], R[1, l], R[2, l], R[3, l], R[4, l], R[5, l], R[6, l], R[7, l], R[8, l]


@njit(**LANE_JIT)
def _product(a, b):
    """``a b`` for two 3x3 matrices given row-major as 9-tuples."""
    return (
        a[0] * b[0] + a[1] * b[3] + a[2] * b[6],
        a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
        a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
        a[3] * b[0] + a[4] * b[3] + a[5] * b[6],
        a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
        a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
        a[6] * b[0] + a[7] * b[3] + a[8] * b[6],
        a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
        a[6] * b[2] + a[7] * b[5] + a[8] * b[8],
    )


@njit(**LANE_JIT)
def _rotate(R, CS, b, w):
    """``R <- R b Rz(q)``, ``b`` the fixed placement rotation (row-major), ``CS`` its cos/sin."""
    place = (b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8])
    for l in range(w):
        a = _product(_lane_matrix(R, l), place)
        cq, sq = CS[0, l], CS[1, l]
        R[0, l], R[1, l], R[2, l] = a[0] * cq + a[1] * sq, a[1] * cq - a[0] * sq, a[2]
        R[3, l], R[4, l], R[5, l] = a[3] * cq + a[4] * sq, a[4] * cq - a[3] * sq, a[5]
        R[6, l], R[7, l], R[8, l] = a[6] * cq + a[7] * sq, a[7] * cq - a[6] * sq, a[8]


@njit(**LANE_JIT)
def _slide(R, x, rk, w):
    """Prismatic joint: its origin moves by ``q e_k`` (``e_k`` = new local ``z``)."""
    for l in range(w):
        rk[0, l] += R[2, l] * x[l]
        rk[1, l] += R[5, l] * x[l]
        rk[2, l] += R[8, l] * x[l]


@njit(**LANE_JIT)
def _body(R, d0, d1, d2, jxx, jyy, jzz, jxy, jxz, jyz, ek, dk, Jk, w):
    """Axis ``e_k``, first moment ``R d`` and inertia about ``O_k``, ``R J R^T``, in the world."""
    inertia = (jxx, jxy, jxz, jxy, jyy, jyz, jxz, jyz, jzz)
    for l in range(w):
        r = _lane_matrix(R, l)
        ek[0, l], ek[1, l], ek[2, l] = r[2], r[5], r[8]
        dk[0, l] = r[0] * d0 + r[1] * d1 + r[2] * d2
        dk[1, l] = r[3] * d0 + r[4] * d1 + r[5] * d2
        dk[2, l] = r[6] * d0 + r[7] * d1 + r[8] * d2
        t = _product(r, inertia)  # R J; then (R J) R^T, its six distinct entries
        Jk[0, l] = t[0] * r[0] + t[1] * r[1] + t[2] * r[2]
        Jk[1, l] = t[3] * r[3] + t[4] * r[4] + t[5] * r[5]
        Jk[2, l] = t[6] * r[6] + t[7] * r[7] + t[8] * r[8]
        Jk[3, l] = t[0] * r[3] + t[1] * r[4] + t[2] * r[5]
        Jk[4, l] = t[0] * r[6] + t[1] * r[7] + t[2] * r[8]
        Jk[5, l] = t[3] * r[6] + t[4] * r[7] + t[5] * r[8]


@njit(**LANE_JIT)
def kinematics_lanes(jtype, P, QT, r, e, d, J, R, CS, w):
    """Forward kinematics of a chunk, as :func:`forward_kinematics_one`:
    ``R_k = R_{k-1} B_k Rz(q_k)`` (or ``Tz``), then the lane arrays ``r``, ``e``, ``d``, ``J``
    described in the module docstring. ``R`` (9, L) and ``CS`` (2, L) are work arrays.

    The inertia about ``O_k`` in the joint frame, ``I_c + m(|c|^2 1 - c c^T)`` (what
    :func:`body_inertia_about_origin` computes in the world), is formed once per chunk.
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
            cos_sin_lanes(QT[k], CS, w)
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


@njit(**LANE_JIT)
def lane_work(n):
    """Lane arrays of full width: constant strides let LLVM vectorize without alias checks."""
    L = LANES
    r, e, d, J = np.empty((n, 3, L)), np.empty((n, 3, L)), np.empty((n, 3, L)), np.empty((n, 6, L))
    return r, e, d, J, np.empty((9, L)), np.empty((2, L))


@njit(**LANE_JIT)
def chunk_kinematics(jtype, P, Q, s0):
    """The start of every chunk: the states ``s0 ..`` of ``Q`` transposed into lanes and their
    kinematics. Returns ``Lc`` (states in the chunk), ``w`` (lanes computed), ``QT`` and the lane
    arrays ``r``, ``e``, ``d``, ``J``. Inlined, so the arrays are allocated in the chunk function."""
    n = Q.shape[1]
    Lc, w = lane_width(Q.shape[0], s0)
    QT = np.empty((n, LANES))
    transpose_in(Q, s0, Lc, QT)
    r, e, d, J, R, CS = lane_work(n)
    kinematics_lanes(jtype, P, QT, r, e, d, J, R, CS, w)
    return Lc, w, QT, r, e, d, J
