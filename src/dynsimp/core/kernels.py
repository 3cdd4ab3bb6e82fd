"""Compiled (Numba) DeNOC recursions over batches of configurations.

Everything here works in the world frame with *point-based* twists, as the DeNOC formulation
does: the twist of body ``i`` is ``t_i = [w_i; v_i]`` with ``v_i`` the velocity of its origin
``O_i`` (a point on the joint-``i`` axis fixed to body ``i``), and a wrench is ``[n; f]`` with the
moment about ``O_i``. The twist-propagation matrix (seed eq. 5a) shifts a twist from ``O_j`` to
``O_i`` along ``r = O_i - O_j``::

    A_ij = [[1, 0], [-[r]x, 1]]          p_i = [e_i; 0] (revolute), [0; e_i] (prismatic)

and its transpose carries wrenches back. Because every vector is in one frame, ``A_ij`` holds only
a translation, so each shift costs a few cross products.

The robot arrives packed (see :mod:`dynsimp.core.packing`): ``jtype[k]`` is 0 (revolute) or 1
(prismatic) and ``P[k]`` holds the fixed placement (whose local ``z`` is the joint axis) and the
inertial data of joint and body ``k``; ``gravity`` is the 3-vector in the world frame. Functions named ``*_one`` handle one
configuration with caller-provided work arrays; ``*_batch`` loop over rows in parallel chunks.
These are the reference recursions: the public batch paths of the GIM and the inverse and forward
dynamics run :mod:`dynsimp.core.lanes`, the same equations over a chunk of states at once.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

# column layout of the packed parameter matrix P (one row per joint); the joint axis is the
# local z of the frame the placement ends in
ROT, POS, MASS, COM, INERTIA, ARMATURE = 0, 9, 12, 13, 16, 22
WIDTH = 23
CHUNK = 64  # configurations per parallel task: amortizes work-array allocation
#: The forward dynamics refuse a state whose GIM pivot ``D_i`` (the articulated inertia about, or
#: mass along, joint ``i``'s axis, armature included) is at most this fraction of the trace of the
#: 3x3 block it comes from (``D_i <= trace`` always): the GIM is singular or not positive
#: definite there, and a solve would return round-off divided by round-off.
PIVOT_TOLERANCE = 1e-10

_opts = {"cache": True, "nogil": True, "error_model": "numpy"}


@njit(**_opts)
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


@njit(**_opts)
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


@njit(**_opts)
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


@njit(**_opts)
def gravity_one(jtype, P, gravity, q, tau, Rw, O, e, c, Ic):
    """Gravity torques ``g(q)``: joint ``i`` holds composite body ``i`` against its weight.

    With ``m~_i`` and first moment ``d~_i`` about ``O_i`` (eq. 11b), ``g_i = -e_i . (d~_i x g)``
    (revolute) or ``-e_i . (m~_i g)`` (prismatic).
    """
    n = q.shape[0]
    forward_kinematics_one(jtype, P, q, Rw, O, e, c, Ic)
    gx, gy, gz = gravity[0], gravity[1], gravity[2]
    mt, dx, dy, dz = 0.0, 0.0, 0.0, 0.0
    for i in range(n - 1, -1, -1):
        if i < n - 1:
            dx += mt * (O[i + 1, 0] - O[i, 0])
            dy += mt * (O[i + 1, 1] - O[i, 1])
            dz += mt * (O[i + 1, 2] - O[i, 2])
        m = P[i, MASS]
        mt += m
        dx, dy, dz = dx + m * c[i, 0], dy + m * c[i, 1], dz + m * c[i, 2]
        if jtype[i] == 0:
            tx, ty, tz = dy * gz - dz * gy, dz * gx - dx * gz, dx * gy - dy * gx
        else:
            tx, ty, tz = mt * gx, mt * gy, mt * gz
        tau[i] = -(e[i, 0] * tx + e[i, 1] * ty + e[i, 2] * tz)


@njit(**_opts)
def inverse_dynamics_one(jtype, P, gravity, q, qd, qdd, tau, Rw, O, e, c, Ic, W):
    """Recursive DeNOC inverse dynamics (Newton-Euler about ``O_i``) for one state.

    Forward: twists by eq. (4), ``t_i = A_{i,i-1} t_{i-1} + p_i qd_i``, and their rates, with the
    base accelerating at ``-g`` so that gravity needs no separate term. Backward: the wrench at
    joint ``i`` is body ``i``'s Newton-Euler wrench plus ``A_{i+1,i}^T`` times the next joint's
    (the transpose of eq. 4), and ``tau_i = p_i^T w_i``. ``W`` is an ``(n, 6)`` work array.
    """
    n = q.shape[0]
    forward_kinematics_one(jtype, P, q, Rw, O, e, c, Ic)
    wx, wy, wz = 0.0, 0.0, 0.0  # angular velocity of the previous body
    ax_, ay_, az_ = 0.0, 0.0, 0.0  # its angular acceleration
    lx, ly, lz = -gravity[0], -gravity[1], -gravity[2]  # acceleration of its origin
    px, py, pz = 0.0, 0.0, 0.0
    if n > 0:
        px, py, pz = O[0, 0], O[0, 1], O[0, 2]  # the base origin's offset does not matter
    for i in range(n):
        rx, ry, rz = O[i, 0] - px, O[i, 1] - py, O[i, 2] - pz
        # acceleration of O_i as a point of the previous body: l + alpha x r + w x (w x r)
        wrx, wry, wrz = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
        lx += ay_ * rz - az_ * ry + wy * wrz - wz * wry
        ly += az_ * rx - ax_ * rz + wz * wrx - wx * wrz
        lz += ax_ * ry - ay_ * rx + wx * wry - wy * wrx
        ex, ey, ez = e[i, 0], e[i, 1], e[i, 2]
        if jtype[i] == 0:
            ax_ += ex * qdd[i] + (wy * ez - wz * ey) * qd[i]
            ay_ += ey * qdd[i] + (wz * ex - wx * ez) * qd[i]
            az_ += ez * qdd[i] + (wx * ey - wy * ex) * qd[i]
            wx, wy, wz = wx + ex * qd[i], wy + ey * qd[i], wz + ez * qd[i]
        else:
            lx += ex * qdd[i] + 2.0 * (wy * ez - wz * ey) * qd[i]
            ly += ey * qdd[i] + 2.0 * (wz * ex - wx * ez) * qd[i]
            lz += ez * qdd[i] + 2.0 * (wx * ey - wy * ex) * qd[i]
        px, py, pz = O[i, 0], O[i, 1], O[i, 2]
        # Newton-Euler of body i about O_i: n = I_O alpha + w x I_O w + d x l, f = m l + alpha x d + w x (w x d)
        j00, j01, j02, j11, j12, j22 = body_inertia_about_origin(i, P, c, Ic)
        m = P[i, MASS]
        dx, dy, dz = m * c[i, 0], m * c[i, 1], m * c[i, 2]
        hx = j00 * wx + j01 * wy + j02 * wz
        hy = j01 * wx + j11 * wy + j12 * wz
        hz = j02 * wx + j12 * wy + j22 * wz
        W[i, 0] = j00 * ax_ + j01 * ay_ + j02 * az_ + wy * hz - wz * hy + dy * lz - dz * ly
        W[i, 1] = j01 * ax_ + j11 * ay_ + j12 * az_ + wz * hx - wx * hz + dz * lx - dx * lz
        W[i, 2] = j02 * ax_ + j12 * ay_ + j22 * az_ + wx * hy - wy * hx + dx * ly - dy * lx
        wdx, wdy, wdz = wy * dz - wz * dy, wz * dx - wx * dz, wx * dy - wy * dx
        W[i, 3] = m * lx + ay_ * dz - az_ * dy + wy * wdz - wz * wdy
        W[i, 4] = m * ly + az_ * dx - ax_ * dz + wz * wdx - wx * wdz
        W[i, 5] = m * lz + ax_ * dy - ay_ * dx + wx * wdy - wy * wdx
    nx, ny, nz, fx, fy, fz = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for i in range(n - 1, -1, -1):
        if i < n - 1:  # A_{i+1,i}^T: carry the next joint's wrench from O_{i+1} to O_i
            rx, ry, rz = O[i + 1, 0] - O[i, 0], O[i + 1, 1] - O[i, 1], O[i + 1, 2] - O[i, 2]
            nx += ry * fz - rz * fy
            ny += rz * fx - rx * fz
            nz += rx * fy - ry * fx
        nx, ny, nz = nx + W[i, 0], ny + W[i, 1], nz + W[i, 2]
        fx, fy, fz = fx + W[i, 3], fy + W[i, 4], fz + W[i, 5]
        if jtype[i] == 0:
            tau[i] = e[i, 0] * nx + e[i, 1] * ny + e[i, 2] * nz
        else:
            tau[i] = e[i, 0] * fx + e[i, 1] * fy + e[i, 2] * fz
        tau[i] += P[i, ARMATURE] * qdd[i]


@njit(**_opts)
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


@njit(**_opts)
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


# ---------------------------------------------------------------------------------------------
# batches (GIM, inverse and forward dynamics batch in SIMD lanes: see :mod:`dynsimp.core.lanes`)


@njit(parallel=True, **_opts)
def gravity_batch(jtype, P, gravity, Q, out):
    n, N = Q.shape[1], Q.shape[0]
    for chunk in prange((N + CHUNK - 1) // CHUNK):
        Rw, O, e, c, Ic = _work(n)
        for s in range(chunk * CHUNK, min(N, (chunk + 1) * CHUNK)):
            gravity_one(jtype, P, gravity, Q[s], out[s], Rw, O, e, c, Ic)


@njit(**_opts)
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


@njit(**_opts)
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


@njit(**_opts)
def _cross_motion(a, b, out):
    """Twist cross product ``a x b = [wa x wb; wa x vb + va x wb]``."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    out[3] = a[1] * b[5] - a[2] * b[4] + a[4] * b[2] - a[5] * b[1]
    out[4] = a[2] * b[3] - a[0] * b[5] + a[5] * b[0] - a[3] * b[2]
    out[5] = a[0] * b[4] - a[1] * b[3] + a[3] * b[1] - a[4] * b[0]


@njit(**_opts)
def _inertia_quadratic(mt, d, It, k, a, b):
    """``a^T M~_k b`` for the composite mass matrix of eq. (10) about ``O_k``."""
    hx = It[k, 0, 0] * b[0] + It[k, 0, 1] * b[1] + It[k, 0, 2] * b[2] + d[k, 1] * b[5] - d[k, 2] * b[4]
    hy = It[k, 1, 0] * b[0] + It[k, 1, 1] * b[1] + It[k, 1, 2] * b[2] + d[k, 2] * b[3] - d[k, 0] * b[5]
    hz = It[k, 2, 0] * b[0] + It[k, 2, 1] * b[1] + It[k, 2, 2] * b[2] + d[k, 0] * b[4] - d[k, 1] * b[3]
    lx = mt[k] * b[3] - (d[k, 1] * b[2] - d[k, 2] * b[1])
    ly = mt[k] * b[4] - (d[k, 2] * b[0] - d[k, 0] * b[2])
    lz = mt[k] * b[5] - (d[k, 0] * b[1] - d[k, 1] * b[0])
    return a[0] * hx + a[1] * hy + a[2] * hz + a[3] * lx + a[4] * ly + a[5] * lz


@njit(**_opts)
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


@njit(**_opts)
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


@njit(parallel=True, **_opts)
def coriolis_batch(jtype, P, Q, Qd, out):
    n, N = Q.shape[1], Q.shape[0]
    for chunk in prange((N + CHUNK - 1) // CHUNK):
        Rw, O, e, c, Ic = _work(n)
        dM = np.empty((n, n, n))
        for s in range(chunk * CHUNK, min(N, (chunk + 1) * CHUNK)):
            coriolis_one(jtype, P, Q[s], Qd[s], out[s], Rw, O, e, c, Ic, dM)


@njit(parallel=True, **_opts)
def gim_derivatives_batch(jtype, P, Q, out):
    n, N = Q.shape[1], Q.shape[0]
    for chunk in prange((N + CHUNK - 1) // CHUNK):
        Rw, O, e, c, Ic = _work(n)
        for s in range(chunk * CHUNK, min(N, (chunk + 1) * CHUNK)):
            gim_derivatives_one(jtype, P, Q[s], out[s], Rw, O, e, c, Ic)


# ---------------------------------------------------------------------------------------------
# single configurations (no thread launch: lowest latency)


@njit(**_opts)
def _work(n):
    return np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3, 3))


@njit(**_opts)
def gim_single(jtype, P, q):
    n = q.shape[0]
    M = np.empty((n, n))
    Rw, O, e, c, Ic = _work(n)
    gim_one(jtype, P, q, M, Rw, O, e, c, Ic)
    return M


@njit(**_opts)
def gravity_single(jtype, P, gravity, q):
    n = q.shape[0]
    tau = np.empty(n)
    Rw, O, e, c, Ic = _work(n)
    gravity_one(jtype, P, gravity, q, tau, Rw, O, e, c, Ic)
    return tau


@njit(**_opts)
def inverse_dynamics_single(jtype, P, gravity, q, qd, qdd):
    n = q.shape[0]
    tau = np.empty(n)
    Rw, O, e, c, Ic = _work(n)
    inverse_dynamics_one(jtype, P, gravity, q, qd, qdd, tau, Rw, O, e, c, Ic, np.empty((n, 6)))
    return tau


@njit(**_opts)
def forward_dynamics_single(jtype, P, gravity, q, qd, tau):
    n = q.shape[0]
    qdd = np.empty(n)
    Rw, O, e, c, Ic = _work(n)
    IA, bA, U, Z, Wk = np.empty((n, 6, 6)), np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 3))
    forward_dynamics_one(jtype, P, gravity, q, qd, tau, qdd, Rw, O, e, c, Ic, IA, bA, U, Z, Wk, np.empty((3, 6, 6)))
    return qdd


@njit(**_opts)
def coriolis_single(jtype, P, q, qd):
    n = q.shape[0]
    C = np.empty((n, n))
    Rw, O, e, c, Ic = _work(n)
    coriolis_one(jtype, P, q, qd, C, Rw, O, e, c, Ic, np.empty((n, n, n)))
    return C


@njit(**_opts)
def kinematics_single(jtype, P, q):
    """World rotation, origin ``O_k``, axis ``e_k``, mass-centre offset and central inertia."""
    Rw, O, e, c, Ic = _work(q.shape[0])
    forward_kinematics_one(jtype, P, q, Rw, O, e, c, Ic)
    return Rw, O, e, c, Ic
