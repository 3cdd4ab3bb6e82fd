"""Gravity torques ``g(q)`` by the composite bodies (seed eqs. 10-11).

Joint ``i`` holds composite body ``i`` (bodies ``i..n`` welded) against its weight: with its mass
``m~_i`` and first moment ``d~_i`` about ``O_i`` (the blocks of eq. 10, eq. 11b),
``g_i = -e_i . (d~_i x g)`` for a revolute joint and ``-e_i . (m~_i g)`` for a prismatic one.
The batch runs the reference recursion per state, chunks in parallel (no lane form: it costs
O(n) per state and is called far less often than the GIM).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .kinematics import forward_kinematics_one, scalar_work
from .lanes import CHUNK, JIT
from .packing import MASS


@njit(**JIT)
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


@njit(**JIT)
def gravity_single(jtype, P, gravity, q):
    """:func:`gravity_one` with its own arrays (no thread launch: lowest latency)."""
    tau = np.empty(q.shape[0])
    gravity_one(jtype, P, gravity, q, tau, *scalar_work(q.shape[0]))
    return tau


@njit(parallel=True, **JIT)
def gravity_batch(jtype, P, gravity, Q, out):
    """``out[s] = gravity_one(Q[s])``, chunks of ``CHUNK`` states in parallel."""
    n, N = Q.shape[1], Q.shape[0]
    for chunk in prange((N + CHUNK - 1) // CHUNK):
        work = scalar_work(n)
        for s in range(chunk * CHUNK, min(N, (chunk + 1) * CHUNK)):
            gravity_one(jtype, P, gravity, Q[s], out[s], *work)
