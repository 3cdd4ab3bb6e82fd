"""Forward dynamics: the articulated-body form of the DeNOC forward recursion, O(n), one state
and a chunk of states ("lanes").

The DeNOC forward algorithm factors the GIM of eq. (7) recursively; written with the
twist-propagation matrices of eq. (5) it is the articulated-body recursion about the points
``O_i``: an outward pass forms each body's mass matrix (eq. 10) and velocity-product terms, a
backward pass reduces each subtree to an articulated inertia ``IA_i`` and bias ``bA_i``, shifted
as in eq. (8) with ``A_{i,i-1}^T (.) A_{i,i-1}``, and a forward pass solves one joint at a time
(the base accelerating at ``-g``). A pivot at most ``PIVOT_TOLERANCE`` of its block's trace
gives NaN, which the caller tests. :func:`forward_dynamics_one` is the reference;
:func:`_forward_dynamics_chunk` the same over a chunk (see :mod:`dynsimp.core.lanes`).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .kinematics import body_inertia_about_origin, chunk_kinematics, forward_kinematics_one, scalar_work
from .lanes import CHUNK_JIT, JIT, LANE_JIT, LANES, cross, parallel_and_serial, store, transposed
from .packing import ARMATURE, MASS, PIVOT_TOLERANCE


@njit(**JIT)
def _shift_add(X, r, out, scratch):
    """``out += A^T X A`` for ``A = [[1, 0], [-[r]x, 1]]`` (6x6 about one point to another);
    ``scratch`` is a (6, 6) work array."""
    S, QS, RS = scratch[:3, :3], scratch[:3, 3:], scratch[3:, :3]
    S[0, 0], S[0, 1], S[0, 2] = 0.0, -r[2], r[1]
    S[1, 0], S[1, 1], S[1, 2] = r[2], 0.0, -r[0]
    S[2, 0], S[2, 1], S[2, 2] = -r[1], r[0], 0.0
    QS[:, :] = 0.0  # Q S, Q = top-right block
    RS[:, :] = 0.0  # R S, R = bottom-right block
    for a in range(3):
        for b in range(3):
            for k in range(3):
                QS[a, b] += X[a, 3 + k] * S[k, b]
                RS[a, b] += X[3 + a, 3 + k] * S[k, b]
    for a in range(3):
        for b in range(3):
            s_qt, s_rs, s_r = 0.0, 0.0, 0.0
            for k in range(3):
                s_qt += S[a, k] * X[3 + k, b]  # S Q^T
                s_rs += S[a, k] * RS[k, b]  # S R S
                s_r += S[a, k] * X[3 + k, 3 + b]  # S R
            out[a, b] += X[a, b] - QS[a, b] + s_qt - s_rs
            out[a, 3 + b] += X[a, 3 + b] + s_r
            out[3 + a, b] += X[3 + a, b] - RS[a, b]
            out[3 + a, 3 + b] += X[3 + a, 3 + b]


@njit(**JIT)
def forward_dynamics_one(jtype, P, gravity, q, qd, tau, qdd, Rw, O, e, c, Ic, IA, bA, U, Z, Wk, scratch):
    """Recursive O(n) forward dynamics: the articulated-body form of the DeNOC recursion.

    The DeNOC forward algorithm factors the GIM recursively; written with the twist-propagation
    matrices it is the articulated-body recursion about the points ``O_i``: a backward pass
    reduces each subtree to an articulated inertia ``IA_i`` and bias ``bA_i`` (shifted with
    ``A_{i,i-1}^T (.) A_{i,i-1}``), a forward pass solves one joint at a time. ``Z`` holds the
    velocity-product twist rates, ``Wk`` the angular velocities, ``U`` the columns ``IA_i p_i``;
    ``scratch`` is a (3, 6, 6) work array.
    """
    n = q.shape[0]
    forward_kinematics_one(jtype, P, q, Rw, O, e, c, Ic)
    wx, wy, wz = 0.0, 0.0, 0.0
    for i in range(n):
        rx, ry, rz = 0.0, 0.0, 0.0
        if i > 0:
            rx, ry, rz = O[i, 0] - O[i - 1, 0], O[i, 1] - O[i - 1, 1], O[i, 2] - O[i - 1, 2]
        ex, ey, ez = e[i, 0], e[i, 1], e[i, 2]
        wrx, wry, wrz = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
        Z[i, 3] = wy * wrz - wz * wry
        Z[i, 4] = wz * wrx - wx * wrz
        Z[i, 5] = wx * wry - wy * wrx
        cx_, cy_, cz_ = (wy * ez - wz * ey) * qd[i], (wz * ex - wx * ez) * qd[i], (wx * ey - wy * ex) * qd[i]
        if jtype[i] == 0:
            Z[i, 0], Z[i, 1], Z[i, 2] = cx_, cy_, cz_
            wx, wy, wz = wx + ex * qd[i], wy + ey * qd[i], wz + ez * qd[i]
        else:
            Z[i, 0], Z[i, 1], Z[i, 2] = 0.0, 0.0, 0.0
            Z[i, 3] += 2.0 * cx_
            Z[i, 4] += 2.0 * cy_
            Z[i, 5] += 2.0 * cz_
        Wk[i, 0], Wk[i, 1], Wk[i, 2] = wx, wy, wz
        # body mass matrix about O_i (eq. 10) and its bias W M E t
        j00, j01, j02, j11, j12, j22 = body_inertia_about_origin(i, P, c, Ic)
        m = P[i, MASS]
        dx, dy, dz = m * c[i, 0], m * c[i, 1], m * c[i, 2]
        IA[i, 0, 0], IA[i, 0, 1], IA[i, 0, 2] = j00, j01, j02
        IA[i, 1, 0], IA[i, 1, 1], IA[i, 1, 2] = j01, j11, j12
        IA[i, 2, 0], IA[i, 2, 1], IA[i, 2, 2] = j02, j12, j22
        for a in range(3):
            for b in range(3):
                IA[i, 3 + a, 3 + b] = 0.0
            IA[i, 3 + a, 3 + a] = m
        IA[i, 0, 3], IA[i, 0, 4], IA[i, 0, 5] = 0.0, -dz, dy
        IA[i, 1, 3], IA[i, 1, 4], IA[i, 1, 5] = dz, 0.0, -dx
        IA[i, 2, 3], IA[i, 2, 4], IA[i, 2, 5] = -dy, dx, 0.0
        for a in range(3):
            for b in range(3):
                IA[i, 3 + a, b] = IA[i, b, 3 + a]
        hx = j00 * wx + j01 * wy + j02 * wz
        hy = j01 * wx + j11 * wy + j12 * wz
        hz = j02 * wx + j12 * wy + j22 * wz
        bA[i, 0], bA[i, 1], bA[i, 2] = wy * hz - wz * hy, wz * hx - wx * hz, wx * hy - wy * hx
        wdx, wdy, wdz = wy * dz - wz * dy, wz * dx - wx * dz, wx * dy - wy * dx
        bA[i, 3], bA[i, 4], bA[i, 5] = wy * wdz - wz * wdy, wz * wdx - wx * wdz, wx * wdy - wy * wdx
    Ia, ba, r, tw = scratch[0], scratch[1, 0], scratch[1, 1, :3], scratch[1, 2]
    for i in range(n - 1, -1, -1):
        off = 0 if jtype[i] == 0 else 3
        for a in range(6):
            U[i, a] = IA[i, a, off] * e[i, 0] + IA[i, a, off + 1] * e[i, 1] + IA[i, a, off + 2] * e[i, 2]
        D = U[i, off] * e[i, 0] + U[i, off + 1] * e[i, 1] + U[i, off + 2] * e[i, 2] + P[i, ARMATURE]
        # the pivot test of the GIM (see PIVOT_TOLERANCE): NaN then reaches qdd[0], which the caller tests
        trace = IA[i, off, off] + IA[i, off + 1, off + 1] + IA[i, off + 2, off + 2] + P[i, ARMATURE]
        if not PIVOT_TOLERANCE * trace < D:
            D = np.nan
        u = tau[i] - (bA[i, off] * e[i, 0] + bA[i, off + 1] * e[i, 1] + bA[i, off + 2] * e[i, 2])
        qdd[i] = u  # holds u_i until the forward pass
        if i > 0:
            for a in range(6):
                for b in range(6):
                    Ia[a, b] = IA[i, a, b] - U[i, a] * U[i, b] / D
            for a in range(6):
                s = bA[i, a] + U[i, a] * u / D
                for b in range(6):
                    s += Ia[a, b] * Z[i, b]
                ba[a] = s
            for a in range(3):
                r[a] = O[i, a] - O[i - 1, a]
            _shift_add(Ia, r, IA[i - 1], scratch[2])
            # A^T ba: the moment gains r x force
            bA[i - 1, 0] += ba[0] + r[1] * ba[5] - r[2] * ba[4]
            bA[i - 1, 1] += ba[1] + r[2] * ba[3] - r[0] * ba[5]
            bA[i - 1, 2] += ba[2] + r[0] * ba[4] - r[1] * ba[3]
            for a in range(3, 6):
                bA[i - 1, a] += ba[a]
        Wk[i, 0] = D  # the angular velocities are no longer needed: keep D_i
    # forward pass: the base accelerates at -g
    tw[0], tw[1], tw[2] = 0.0, 0.0, 0.0
    tw[3], tw[4], tw[5] = -gravity[0], -gravity[1], -gravity[2]
    for i in range(n):
        if i > 0:  # A_{i,i-1} tdot_{i-1}: v gains alpha x r
            rx, ry, rz = O[i, 0] - O[i - 1, 0], O[i, 1] - O[i - 1, 1], O[i, 2] - O[i - 1, 2]
            tw[3] += tw[1] * rz - tw[2] * ry
            tw[4] += tw[2] * rx - tw[0] * rz
            tw[5] += tw[0] * ry - tw[1] * rx
        s = 0.0
        for a in range(6):
            tw[a] += Z[i, a]
            s += U[i, a] * tw[a]
        acc = (qdd[i] - s) / Wk[i, 0]
        qdd[i] = acc
        off = 0 if jtype[i] == 0 else 3
        tw[off] += e[i, 0] * acc
        tw[off + 1] += e[i, 1] * acc
        tw[off + 2] += e[i, 2] * acc


@njit(**JIT)
def forward_dynamics_single(jtype, P, gravity, q, qd, tau):
    """:func:`forward_dynamics_one` with its own arrays (no thread launch: lowest latency)."""
    n = q.shape[0]
    qdd = np.empty(n)
    IA, bA, U, Z, Wk = np.empty((n, 6, 6)), np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 3))
    forward_dynamics_one(jtype, P, gravity, q, qd, tau, qdd, *scalar_work(n), IA, bA, U, Z, Wk, np.empty((3, 6, 6)))
    return qdd


# ---------------------------------------------------------------------------------------------
# the same over a chunk of states (lanes)


@njit(**LANE_JIT)
def _outward_lane(Wv, rk, ek, qd, revolute, Zi, Wi, l):
    """Outward pass, one lane: the velocity-product twist rate ``Z_i`` and body ``i``'s angular
    velocity, kept in ``Wi`` for the backward pass; ``Wv`` carries it to the next body."""
    wx, wy, wz = Wv[0, l], Wv[1, l], Wv[2, l]
    ex, ey, ez = ek[0, l], ek[1, l], ek[2, l]
    v = qd[l]
    wrx, wry, wrz = cross(wx, wy, wz, rk[0, l], rk[1, l], rk[2, l])
    z3, z4, z5 = cross(wx, wy, wz, wrx, wry, wrz)  # w x (w x r)
    cx_, cy_, cz_ = cross(wx, wy, wz, ex * v, ey * v, ez * v)  # w x p qd
    if revolute:
        Zi[0, l], Zi[1, l], Zi[2, l] = cx_, cy_, cz_
        Zi[3, l], Zi[4, l], Zi[5, l] = z3, z4, z5
        wx, wy, wz = wx + ex * v, wy + ey * v, wz + ez * v
        Wv[0, l], Wv[1, l], Wv[2, l] = wx, wy, wz
    else:
        Zi[0, l], Zi[1, l], Zi[2, l] = 0.0, 0.0, 0.0
        Zi[3, l], Zi[4, l], Zi[5, l] = z3 + 2.0 * cx_, z4 + 2.0 * cy_, z5 + 2.0 * cz_
    Wi[0, l], Wi[1, l], Wi[2, l] = wx, wy, wz


@njit(**LANE_JIT)
def _outward(Wv, rk, ek, qd, revolute, Zi, Wi, w):
    """:func:`_outward_lane` over the lanes, the joint type tested outside the loop (see
    :mod:`dynsimp.core.lanes`: a branch inside a large lane loop leaves it scalar)."""
    if revolute:
        for l in range(w):
            _outward_lane(Wv, rk, ek, qd, True, Zi, Wi, l)
    else:
        for l in range(w):
            _outward_lane(Wv, rk, ek, qd, False, Zi, Wi, l)


@njit(**LANE_JIT)
def _articulate_lane(C, G, Wi, Ji, di, m, Zi, ek, tau, arm, revolute, Ui, Du, rk, shift, l):
    """Backward pass at joint ``i``, one lane. ``C``/``G`` hold the articulated inertia and bias
    of subtree ``i+1`` carried to ``O_i`` (zero at the tip); body ``i``'s own mass matrix about
    ``O_i`` (eq. 10) and bias ``W M E t`` are added to them here: ``IA_i``, ``bA_i``. Then
    ``U_i = IA_i p_i``, ``D_i = p_i^T U_i + armature``, ``u_i = tau_i - p_i^T bA_i``, and
    (``shift``: ``i > 0``) ``Ia = IA - U U^T / D`` and ``ba = bA + Ia Z + U u / D`` are carried to
    ``O_{i-1}`` into ``C``/``G``: ``A^T Ia A`` in closed form (``B' = B + [r]x C``,
    ``A' = A - B' [r]x - (B [r]x)^T``), as :func:`_shift_add` does with 6x6 products. The 6x6
    symmetric ``IA = [[A, B], [B^T, C]]`` is kept as 21 numbers: ``A`` and ``C`` by their upper
    triangles, ``B`` row by row."""
    j00, j11, j22, j01, j02, j12 = Ji[0, l], Ji[1, l], Ji[2, l], Ji[3, l], Ji[4, l], Ji[5, l]
    dx, dy, dz = di[0, l], di[1, l], di[2, l]
    wx, wy, wz = Wi[0, l], Wi[1, l], Wi[2, l]
    hx = j00 * wx + j01 * wy + j02 * wz
    hy = j01 * wx + j11 * wy + j12 * wz
    hz = j02 * wx + j12 * wy + j22 * wz
    g0, g1, g2 = cross(wx, wy, wz, hx, hy, hz)  # body bias: w x J w ...
    wdx, wdy, wdz = cross(wx, wy, wz, dx, dy, dz)
    g3, g4, g5 = cross(wx, wy, wz, wdx, wdy, wdz)  # ... and w x (w x d)
    g0, g1, g2 = g0 + G[0, l], g1 + G[1, l], g2 + G[2, l]
    g3, g4, g5 = g3 + G[3, l], g4 + G[4, l], g5 + G[5, l]
    a00, a01, a02 = j00 + C[0, l], j01 + C[1, l], j02 + C[2, l]
    a11, a12, a22 = j11 + C[3, l], j12 + C[4, l], j22 + C[5, l]
    b00, b01, b02 = C[6, l], C[7, l] - dz, C[8, l] + dy  # the body's B = [d]x
    b10, b11, b12 = C[9, l] + dz, C[10, l], C[11, l] - dx
    b20, b21, b22 = C[12, l] - dy, C[13, l] + dx, C[14, l]
    c00, c01, c02 = C[15, l] + m, C[16, l], C[17, l]
    c11, c12, c22 = C[18, l] + m, C[19, l], C[20, l] + m
    ex, ey, ez = ek[0, l], ek[1, l], ek[2, l]
    if revolute:  # p = [e; 0]
        u0 = a00 * ex + a01 * ey + a02 * ez
        u1 = a01 * ex + a11 * ey + a12 * ez
        u2 = a02 * ex + a12 * ey + a22 * ez
        u3 = b00 * ex + b10 * ey + b20 * ez
        u4 = b01 * ex + b11 * ey + b21 * ez
        u5 = b02 * ex + b12 * ey + b22 * ez
        D = ex * u0 + ey * u1 + ez * u2 + arm
        trace = a00 + a11 + a22 + arm
        u = tau[l] - (ex * g0 + ey * g1 + ez * g2)
    else:  # p = [0; e]
        u0 = b00 * ex + b01 * ey + b02 * ez
        u1 = b10 * ex + b11 * ey + b12 * ez
        u2 = b20 * ex + b21 * ey + b22 * ez
        u3 = c00 * ex + c01 * ey + c02 * ez
        u4 = c01 * ex + c11 * ey + c12 * ez
        u5 = c02 * ex + c12 * ey + c22 * ez
        D = ex * u3 + ey * u4 + ez * u5 + arm
        trace = c00 + c11 + c22 + arm
        u = tau[l] - (ex * g3 + ey * g4 + ez * g5)
    # a pivot below PIVOT_TOLERANCE times the trace of its block: the GIM is singular here;
    # NaN then runs into every joint's result (joint 1's included), as the caller tests
    if not PIVOT_TOLERANCE * trace < D:
        D = np.nan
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
        G[0, l] = n0 + ry * f2 - rz * f1  # A^T ba: the moment gains r x f
        G[1, l] = n1 + rz * f0 - rx * f2
        G[2, l] = n2 + rx * f1 - ry * f0
        G[3, l], G[4, l], G[5, l] = f0, f1, f2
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
        # (the entries not needed of the symmetric A' are left to the compiler to drop)
        k00, k01, k02 = cross(q00, q01, q02, rx, ry, rz)
        _, k11, k12 = cross(q10, q11, q12, rx, ry, rz)
        _, _, k22 = cross(q20, q21, q22, rx, ry, rz)
        h00, _, _ = cross(b00, b01, b02, rx, ry, rz)
        h10, h11, _ = cross(b10, b11, b12, rx, ry, rz)
        h20, h21, h22 = cross(b20, b21, b22, rx, ry, rz)
        C[0, l], C[1, l], C[2, l] = a00 - k00 - h00, a01 - k01 - h10, a02 - k02 - h20
        C[3, l], C[4, l], C[5, l] = a11 - k11 - h11, a12 - k12 - h21, a22 - k22 - h22
        C[6, l], C[7, l], C[8, l] = q00, q01, q02
        C[9, l], C[10, l], C[11, l] = q10, q11, q12
        C[12, l], C[13, l], C[14, l] = q20, q21, q22
        C[15, l], C[16, l], C[17, l], C[18, l], C[19, l], C[20, l] = c00, c01, c02, c11, c12, c22


@njit(**LANE_JIT)
def _articulate(C, G, Wi, Ji, di, m, Zi, ek, tau, arm, revolute, Ui, Du, rk, shift, w):
    """:func:`_articulate_lane` over the lanes, its branches taken outside the loop (see
    :func:`_outward`): this loop, with the branches inside, ran one lane at a time."""
    if revolute:
        if shift:
            for l in range(w):
                _articulate_lane(C, G, Wi, Ji, di, m, Zi, ek, tau, arm, True, Ui, Du, rk, True, l)
        else:
            for l in range(w):
                _articulate_lane(C, G, Wi, Ji, di, m, Zi, ek, tau, arm, True, Ui, Du, rk, False, l)
    elif shift:
        for l in range(w):
            _articulate_lane(C, G, Wi, Ji, di, m, Zi, ek, tau, arm, False, Ui, Du, rk, True, l)
    else:
        for l in range(w):
            _articulate_lane(C, G, Wi, Ji, di, m, Zi, ek, tau, arm, False, Ui, Du, rk, False, l)


@njit(**LANE_JIT)
def _solve_lane(T, rk, Zi, Ui, Du, ek, revolute, acc, l):
    """Forward pass at joint ``i``, one lane: ``T <- A_{i,i-1} T + Z_i`` (``r_0 = 0``),
    ``qdd_i = (u_i - U_i^T T) / D_i``, then ``T += p_i qdd_i``."""
    t0, t1, t2, t3, t4, t5 = T[0, l], T[1, l], T[2, l], T[3, l], T[4, l], T[5, l]
    sx, sy, sz = cross(t0, t1, t2, rk[0, l], rk[1, l], rk[2, l])  # v gains alpha x r
    t3, t4, t5 = t3 + sx + Zi[3, l], t4 + sy + Zi[4, l], t5 + sz + Zi[5, l]
    t0, t1, t2 = t0 + Zi[0, l], t1 + Zi[1, l], t2 + Zi[2, l]
    s = Ui[0, l] * t0 + Ui[1, l] * t1 + Ui[2, l] * t2 + Ui[3, l] * t3 + Ui[4, l] * t4 + Ui[5, l] * t5
    a = (Du[1, l] - s) / Du[0, l]
    acc[l] = a
    ex, ey, ez = ek[0, l] * a, ek[1, l] * a, ek[2, l] * a
    if revolute:
        t0, t1, t2 = t0 + ex, t1 + ey, t2 + ez
    else:
        t3, t4, t5 = t3 + ex, t4 + ey, t5 + ez
    T[0, l], T[1, l], T[2, l], T[3, l], T[4, l], T[5, l] = t0, t1, t2, t3, t4, t5


@njit(**LANE_JIT)
def _solve_joint(T, rk, Zi, Ui, Du, ek, revolute, acc, w):
    """:func:`_solve_lane` over the lanes (branch outside the loop, see :func:`_outward`)."""
    if revolute:
        for l in range(w):
            _solve_lane(T, rk, Zi, Ui, Du, ek, True, acc, l)
    else:
        for l in range(w):
            _solve_lane(T, rk, Zi, Ui, Du, ek, False, acc, l)


@njit(**CHUNK_JIT)
def _forward_dynamics_chunk(jtype, P, gravity, Q, Qd, Tau, out, s0):
    """Forward dynamics of one chunk, as :func:`forward_dynamics_one`: the
    articulated-body recursion about the ``O_i`` (outward velocity terms, backward articulated
    inertias and biases, each subtree's carried to the parent's origin, outward solve with the
    base accelerating at ``-g``). Only one subtree's articulated inertia is held at a time."""
    n, L = Q.shape[1], LANES
    Lc, w, _, r, e, d, J = chunk_kinematics(jtype, P, Q, s0)
    QdT, TauT, AT = transposed(Qd, s0, Lc), transposed(Tau, s0, Lc), np.empty((n, L))
    Wv, Z, Wk = np.zeros((3, L)), np.empty((n, 6, L)), np.empty((n, 3, L))
    C, G = np.zeros((21, L)), np.zeros((6, L))
    U, Du, T = np.empty((n, 6, L)), np.empty((n, 2, L)), np.zeros((6, L))
    for i in range(n):
        _outward(Wv, r[i], e[i], QdT[i], jtype[i] == 0, Z[i], Wk[i], w)
    for i in range(n - 1, -1, -1):
        _articulate(
            C, G, Wk[i], J[i], d[i], P[i, MASS], Z[i], e[i], TauT[i], P[i, ARMATURE], jtype[i] == 0, U[i], Du[i],
            r[i], i > 0, w,
        )  # fmt: skip
    T[3, :], T[4, :], T[5, :] = -gravity[0], -gravity[1], -gravity[2]
    for i in range(n):
        _solve_joint(T, r[i], Z[i], U[i], Du[i], e[i], jtype[i] == 0, AT[i], w)
    store(AT, out, s0, Lc)


def _forward_dynamics_driver(jtype, P, gravity, Q, Qd, Tau, out):
    """``out[s] = forward_dynamics_one(Q[s], Qd[s], Tau[s])``, one chunk of ``LANES`` states per task."""
    for chunk in prange((Q.shape[0] + LANES - 1) // LANES):
        _forward_dynamics_chunk(jtype, P, gravity, Q, Qd, Tau, out, chunk * LANES)


forward_dynamics_batch, forward_dynamics_serial = parallel_and_serial(_forward_dynamics_driver)
