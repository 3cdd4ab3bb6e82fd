"""Inverse dynamics: the recursive DeNOC Newton-Euler algorithm, one state and a chunk of
states ("lanes").

Forward: twists by seed eq. (4), ``t_i = A_{i,i-1} t_{i-1} + p_i qd_i``, and their rates, with the
base accelerating at ``-g`` so that gravity needs no separate term; each body's Newton-Euler
wrench about ``O_i`` uses its mass matrix of eq. (10). Backward: the wrench at joint ``i`` is
body ``i``'s plus ``A_{i+1,i}^T`` times the next joint's (the transpose of eq. 4, as in eq. 2b),
and ``tau_i = p_i^T w_i``. :func:`inverse_dynamics_one` is the reference;
:func:`_inverse_dynamics_chunk` the same over a chunk (see :mod:`dynsimp.core.lanes`).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .kinematics import body_inertia_about_origin, chunk_kinematics, forward_kinematics_one, scalar_work
from .lanes import CHUNK_JIT, JIT, LANE_JIT, LANES, cross, parallel_and_serial, store, transposed
from .packing import ARMATURE, MASS


@njit(**JIT)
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


@njit(**JIT)
def inverse_dynamics_single(jtype, P, gravity, q, qd, qdd):
    """:func:`inverse_dynamics_one` with its own arrays (no thread launch: lowest latency)."""
    n = q.shape[0]
    tau = np.empty(n)
    inverse_dynamics_one(jtype, P, gravity, q, qd, qdd, tau, *scalar_work(n), np.empty((n, 6)))
    return tau


# ---------------------------------------------------------------------------------------------
# the same over a chunk of states (lanes)


@njit(**LANE_JIT)
def _accelerate_lane(V, rk, ek, qd, qdd, revolute, l):
    """Eq. (4) and its rate, one lane: ``V`` = (w, alpha, acceleration of the origin) of body
    ``i-1`` becomes that of body ``i`` (the origin's acceleration gains ``alpha x r + w x (w x r)``)."""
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


@njit(**LANE_JIT)
def _accelerate(V, rk, ek, qd, qdd, revolute, w):
    """:func:`_accelerate_lane` over the lanes, the joint type tested outside the loop (see
    :mod:`dynsimp.core.lanes`)."""
    if revolute:
        for l in range(w):
            _accelerate_lane(V, rk, ek, qd, qdd, True, l)
    else:
        for l in range(w):
            _accelerate_lane(V, rk, ek, qd, qdd, False, l)


@njit(**LANE_JIT)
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


@njit(**LANE_JIT)
def _gather(F, Wi, rn, ek, off, arm, qdd, tau, w):
    """``F <- A_{i+1,i}^T F + w_i`` (``rn = r_{i+1}``, zero at the tip), ``tau_i = p_i^T F``."""
    for l in range(w):
        nx, ny, nz, fx, fy, fz = F[0, l], F[1, l], F[2, l], F[3, l], F[4, l], F[5, l]
        mx, my, mz = cross(rn[0, l], rn[1, l], rn[2, l], fx, fy, fz)  # the moment gains r x f
        F[0, l], F[1, l], F[2, l] = nx + mx + Wi[0, l], ny + my + Wi[1, l], nz + mz + Wi[2, l]
        F[3, l], F[4, l], F[5, l] = fx + Wi[3, l], fy + Wi[4, l], fz + Wi[5, l]
        tau[l] = ek[0, l] * F[off, l] + ek[1, l] * F[off + 1, l] + ek[2, l] * F[off + 2, l] + arm * qdd[l]


@njit(**CHUNK_JIT)
def _inverse_dynamics_chunk(jtype, P, gravity, Q, Qd, Qdd, out, s0):
    """Inverse dynamics of one chunk, as :func:`inverse_dynamics_one`: twists and their
    rates outwards (eq. 4, the base accelerating at ``-g``), Newton-Euler wrenches about the
    ``O_i``, then wrenches back by the transpose of eq. (4) and ``tau_i = p_i^T w_i``."""
    n, L = Q.shape[1], LANES
    Lc, w, _, r, e, d, J = chunk_kinematics(jtype, P, Q, s0)
    QdT, QddT, TT = transposed(Qd, s0, Lc), transposed(Qdd, s0, Lc), np.empty((n, L))
    V, Wb, F, Z = np.zeros((9, L)), np.empty((n, 6, L)), np.zeros((6, L)), np.zeros((3, L))
    V[6, :], V[7, :], V[8, :] = -gravity[0], -gravity[1], -gravity[2]
    for i in range(n):
        _accelerate(V, r[i], e[i], QdT[i], QddT[i], jtype[i] == 0, w)
        _newton_euler(V, P[i, MASS], d[i], J[i], Wb[i], w)
    for i in range(n - 1, -1, -1):
        rn = r[i + 1] if i < n - 1 else Z
        _gather(F, Wb[i], rn, e[i], 0 if jtype[i] == 0 else 3, P[i, ARMATURE], QddT[i], TT[i], w)
    store(TT, out, s0, Lc)


def _inverse_dynamics_driver(jtype, P, gravity, Q, Qd, Qdd, out):
    """``out[s] = inverse_dynamics_one(Q[s], Qd[s], Qdd[s])``, one chunk of ``LANES`` states per task."""
    for chunk in prange((Q.shape[0] + LANES - 1) // LANES):
        _inverse_dynamics_chunk(jtype, P, gravity, Q, Qd, Qdd, out, chunk * LANES)


inverse_dynamics_batch, inverse_dynamics_serial = parallel_and_serial(_inverse_dynamics_driver)
