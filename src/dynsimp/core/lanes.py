"""The lane toolkit: what every batch ("lane") kernel of the core shares.

Each algorithm module (:mod:`~dynsimp.core.kinematics`, :mod:`~dynsimp.core.gim`,
:mod:`~dynsimp.core.inverse_dynamics`, :mod:`~dynsimp.core.forward_dynamics`) holds its reference
recursion, which walks the chain for one state, and beside it the same recursion over a chunk of
up to ``LANES`` states at once. A chunk is transposed so that each quantity of the recursion is
a row of ``LANES`` numbers, one per state, and every step is a small loop over the lanes with no
data-dependent branch inside: LLVM turns those loops into SIMD code. The equations and their
order are the reference ones (seed eqs. 4-11 and the articulated-body form of the DeNOC forward
algorithm); what differs is only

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

A loop over the lanes holds no branch: LLVM vectorizes a loop with a branch inside only if it
can first split it into one loop per way (loop unswitching), which it does not do for a large
body; such a loop runs one lane at a time, several times slower (the forward dynamics' backward
pass did, and its batch took three times as long as now). So a lane kernel that depends on the joint
type, or on being at the tip, tests that outside the loop and runs a loop per case over a lane
body inlined with a constant flag (``*_lane`` functions), which the compiler folds away; a choice
between two values inside the loop is written as a select (``a if flag else b``), not a store
in a branch.

The lane code is compiled with ``fastmath={"contract"}``: multiplies and adds may fuse into FMA
instructions (one rounding instead of two); no other fast-math assumption is made, so NaN and
infinity propagate as usual. So the results equal the reference kernels' up to rounding (~1e-15
relative). Every chunk driver is written once and compiled twice by :func:`parallel_and_serial`:
``*_batch`` runs the chunks in parallel, ``*_serial`` runs them on the calling thread, for
batches too small to be worth waking the thread pool.

Lane arrays are laid out ``[body, component, lane]``: ``r``, ``e``, ``d`` are ``(n, 3, L)``
(offset, axis, first moment ``m_k c_k``) and ``J`` is ``(n, 6, L)`` holding the inertia about
``O_k`` as ``(xx, yy, zz, xy, xz, yz)``.
"""

from __future__ import annotations

import types
from collections.abc import Callable

import numpy as np
from numba import njit

CHUNK = 64  # configurations per parallel task: amortizes work-array allocation
LANES = CHUNK  # states a lane kernel computes at once
#: Options of the reference (one-state) kernels.
JIT = {"cache": True, "nogil": True, "error_model": "numpy"}
#: Options of the functions that allocate a chunk's lane arrays, and of the chunk drivers.
CHUNK_JIT = {**JIT, "fastmath": {"contract"}}
#: Options of the small loops over the lanes: they are inlined (Numba IR) into the chunk functions
#: that allocate the lane arrays, where LLVM sees constant strides and distinct arrays and
#: vectorizes every loop.
LANE_JIT = {"cache": True, "error_model": "numpy", "inline": "always", "fastmath": {"contract"}}

# Cody-Waite split of pi/2 and the minimax polynomials of fdlibm's __kernel_sin / __kernel_cos
_P1, _P2, _P3 = 1.57079632673412561417e00, 6.07710050630396597660e-11, 2.02226624871116645580e-21
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
_BIG = 1e5  # beyond this the three-part reduction loses digits: use the library functions


@njit(**LANE_JIT)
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


@njit(**LANE_JIT)
def transpose_in(X, s0, Lc, XT):
    """``XT[k, l] = X[s0 + l, k]``; lanes past ``Lc`` are zero (they are computed, never stored)."""
    XT[:, :] = 0.0
    for l in range(Lc):
        for k in range(X.shape[1]):
            XT[k, l] = X[s0 + l, k]


@njit(**LANE_JIT)
def cos_sin_lanes(x, CS, w):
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


@njit(**CHUNK_JIT)
def lane_width(N, s0):
    """States in the chunk at ``s0`` and the lane count to compute: that many rounded up to a
    multiple of 8 (the lanes past the states hold zeros and are never stored)."""
    Lc = min(N, s0 + LANES) - s0
    return Lc, min(LANES, (Lc + 7) // 8 * 8)


@njit(**LANE_JIT)
def cross(ax, ay, az, bx, by, bz):
    """``a x b`` of two 3-vectors given by their components (inlined into the lane loops)."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(**LANE_JIT)
def transposed(X, s0, Lc):
    """A new ``(X.shape[1], LANES)`` lane array holding rows ``s0 .. s0 + Lc - 1`` of ``X``
    (see :func:`transpose_in`); inlined, so the allocation stays in the chunk function."""
    XT = np.empty((X.shape[1], LANES))
    transpose_in(X, s0, Lc, XT)
    return XT


@njit(**LANE_JIT)
def store(XT, out, s0, Lc):
    """The end of a chunk: ``out[s0 + l, k] = XT[k, l]`` for the ``Lc`` states of the chunk."""
    for l in range(Lc):
        for k in range(XT.shape[0]):
            out[s0 + l, k] = XT[k, l]


def parallel_and_serial(driver: Callable) -> tuple[Callable, Callable]:
    """Compile a chunk driver (a plain function looping over chunks with ``prange``) twice: with
    ``parallel=True`` (chunks run in the thread pool) and without (in a non-parallel function
    ``prange`` is ``range``: the chunks run on the calling thread).

    Numba's on-disk cache keys a function by its name and bytecode, not by the compile options,
    so the serial twin is a copy of the function under its own name, with its own cache entry.

    Example:
        >>> from dynsimp import models
        >>> from dynsimp.core import gim, packing
        >>> pk = packing.pack(models.planar2r())
        >>> Q, (A, B) = np.zeros((3, 2)), np.empty((2, 3, 2, 2))
        >>> gim.gim_batch(pk.jtype, pk.P, Q, A); gim.gim_serial(pk.jtype, pk.P, Q, B)
        >>> bool((A == B).all())
        True
    """
    twin = types.FunctionType(driver.__code__, driver.__globals__, driver.__name__ + "_serial", driver.__defaults__)
    twin.__qualname__ = driver.__qualname__ + "_serial"
    twin.__doc__ = driver.__doc__
    return njit(parallel=True, **CHUNK_JIT)(driver), njit(**CHUNK_JIT)(twin)
