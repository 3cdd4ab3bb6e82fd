"""Public numeric dynamics: GIM, inverse and forward dynamics, Coriolis matrix, gravity, energy.

Every function takes ``q`` of shape ``(n,)`` for one configuration or ``(N, n)`` for a batch
(and ``qd``, ``qdd``, ``tau`` shaped alike) and returns ``(n, n)`` / ``(N, n, n)`` matrices or
``(n,)`` / ``(N, n)`` vectors, in float64. The work is done by the compiled DeNOC recursions, one
module per algorithm (:mod:`~dynsimp.core.kinematics`, :mod:`~dynsimp.core.gim`,
:mod:`~dynsimp.core.gravity`, :mod:`~dynsimp.core.inverse_dynamics`,
:mod:`~dynsimp.core.forward_dynamics`, :mod:`~dynsimp.core.coriolis`); a batch runs in parallel
over configurations. Batches of the GIM and the inverse and forward dynamics run the lane form of
their recursion (the same equations over a chunk of states at once, see
:mod:`dynsimp.core.lanes`), on the calling thread when they fit in one chunk.

The equation of motion is ``I(q) qdd + C(q, qd) qd + g(q) = tau`` (seed eq. 1, with gravity
written apart), joint torques in N·m for revolute and forces in N for prismatic joints.

A model that is not a serial :class:`~dynsimp.model.Robot` (a closed-loop arm of
:mod:`dynsimp.loops`) brings its own algorithms as ``robot.reduced_dynamics``, a namespace with
these same functions; each function here hands such a model over to it in its first line, so the
core never imports the layers built on it and the serial path pays one class test.
"""

from __future__ import annotations

import numpy as np

from ..model import ModelError, Robot
from . import coriolis as C
from . import forward_dynamics as FD
from . import gim as G
from . import gravity as GR
from . import inverse_dynamics as ID
from .kinematics import kinematics_single
from .lanes import LANES
from .packing import MASS, PIVOT_TOLERANCE, packed
from .threads import run_batch  # threads = the free cores, per batch

_F64 = np.dtype(np.float64)
def _one(x, shape: tuple[int]) -> bool:
    """Whether ``x`` already is one contiguous float64 configuration (the fast path). The dtype
    test is by identity: another float64 dtype object (say, byte-swapped) takes the slow path."""
    return x.__class__ is np.ndarray and x.dtype is _F64 and x.shape == shape and x.flags.c_contiguous


def states(robot, *arrays, names: tuple[str, ...], coordinates: str = "") -> tuple[bool, list[np.ndarray]]:
    """Check shapes; return whether the input was one configuration and 2-D float64 arrays.
    ``coordinates`` says what the ``robot.dof`` numbers are, for the error message (a
    closed-loop arm's actuated coordinates)."""
    n = robot.dof
    first = np.asarray(arrays[0], dtype=np.float64)
    single = first.ndim == 1
    out = []
    for name, a in zip(names, arrays, strict=True):
        x = np.asarray(a, dtype=np.float64)
        if x.shape != first.shape or x.shape[-1:] != (n,) or x.ndim not in (1, 2):
            raise ValueError(
                f"{name} has shape {x.shape}; expected ({n},) or (N, {n}){coordinates} for {robot.name} "
                f"(and the same shape as {names[0]})"
            )
        out.append(np.ascontiguousarray(x[None, :] if single else x))
    return single, out


def gim(robot: Robot, q) -> np.ndarray:
    """Generalized Inertia Matrix by the composite-body recursion (seed eqs. 7-11), O(n^2).

    ``i_ij = p_i^T M~_i A_ij p_j`` for ``i >= j``, with ``M~_i`` the mass matrix of composite body
    ``i`` (bodies ``i..n`` welded together) about ``O_i``; the armature is added to the diagonal.

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.planar2r()
        >>> M = dynsimp.gim(arm, [0.0, 0.5])
        >>> M.shape, bool(np.allclose(M, M.T))
        ((2, 2), True)
    """
    if robot.__class__ is not Robot:  # a closed-loop arm: its own algorithms
        return robot.reduced_dynamics.gim(robot, q)
    jtype, P, _, shape, _ = packed(robot)
    if _one(q, shape):
        return G.gim_single(jtype, P, q)
    single, (Q,) = states(robot, q, names=("q",))
    if single:
        return G.gim_single(jtype, P, Q[0])
    out = np.empty((Q.shape[0], robot.dof, robot.dof))
    if Q.shape[0] <= LANES:
        G.gim_serial(jtype, P, Q, out)
    else:
        run_batch(G.gim_batch, G.gim_serial, jtype, P, Q, out)
    return out


def gravity_torques(robot: Robot, q) -> np.ndarray:
    """Joint torques that hold the arm still against gravity, ``g(q)``.

    Joint ``i`` carries composite body ``i``: ``g_i = -e_i . (d~_i x g)`` for a revolute joint
    with ``d~_i`` its first moment about ``O_i`` (eq. 11b), ``-e_i . (m~_i g)`` for a prismatic.

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.planar2r()
        >>> dynsimp.gravity_torques(arm, [0.0, 0.0]).shape
        (2,)
    """
    if robot.__class__ is not Robot:  # a closed-loop arm: its own algorithms
        return robot.reduced_dynamics.gravity_torques(robot, q)
    pk = packed(robot)
    single, (Q,) = states(robot, q, names=("q",))
    if single:
        return GR.gravity_single(pk.jtype, pk.P, pk.gravity, Q[0])
    out = np.empty_like(Q)
    GR.gravity_batch(pk.jtype, pk.P, pk.gravity, Q, out)
    return out


def inverse_dynamics(robot: Robot, q, qd, qdd) -> np.ndarray:
    """Joint torques for a motion: recursive O(n) DeNOC Newton-Euler, gravity included.

    Twists propagate by seed eq. (4), wrenches return by its transpose, ``tau_i = p_i^T w_i``.

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.planar2r()
        >>> q, qd, qdd = [0.1, 0.2], [0.3, -0.1], [1.0, 0.5]
        >>> tau = dynsimp.inverse_dynamics(arm, q, qd, qdd)
        >>> bool(np.allclose(tau, dynsimp.gim(arm, q) @ qdd
        ...      + dynsimp.coriolis_matrix(arm, q, qd) @ qd + dynsimp.gravity_torques(arm, q)))
        True
    """
    if robot.__class__ is not Robot:  # a closed-loop arm: its own algorithms
        return robot.reduced_dynamics.inverse_dynamics(robot, q, qd, qdd)
    jtype, P, gravity, shape, _ = packed(robot)
    if _one(q, shape) and _one(qd, shape) and _one(qdd, shape):
        return ID.inverse_dynamics_single(jtype, P, gravity, q, qd, qdd)
    single, (Q, Qd, Qdd) = states(robot, q, qd, qdd, names=("q", "qd", "qdd"))
    if single:
        return ID.inverse_dynamics_single(jtype, P, gravity, Q[0], Qd[0], Qdd[0])
    out = np.empty_like(Q)
    if Q.shape[0] <= LANES:
        ID.inverse_dynamics_serial(jtype, P, gravity, Q, Qd, Qdd, out)
    else:
        run_batch(ID.inverse_dynamics_batch, ID.inverse_dynamics_serial, jtype, P, gravity, Q, Qd, Qdd, out)
    return out


def forward_dynamics(robot: Robot, q, qd, tau) -> np.ndarray:
    """Joint accelerations under torques ``tau``: a recursive O(n) algorithm, no dense solve.

    It is the DeNOC forward recursion in articulated-body form (see
    :func:`dynsimp.core.forward_dynamics.forward_dynamics_one`), gravity included.

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.planar2r()
        >>> q, qd, tau = [0.1, 0.2], [0.3, -0.1], [1.0, 0.5]
        >>> qdd = dynsimp.forward_dynamics(arm, q, qd, tau)
        >>> bool(np.allclose(dynsimp.inverse_dynamics(arm, q, qd, qdd), tau))
        True
    """
    if robot.__class__ is not Robot:  # a closed-loop arm: its own algorithms
        return robot.reduced_dynamics.forward_dynamics(robot, q, qd, tau)
    jtype, P, gravity, shape, massless = packed(robot)
    if massless is not None:
        raise ModelError(
            "the joint can never carry inertia about its axis (no mass or inertia beyond it off the axis, "
            "and no armature), so its acceleration is undetermined",
            joint=massless,
            field="inertial",
        )
    if _one(q, shape) and _one(qd, shape) and _one(tau, shape):
        qdd = FD.forward_dynamics_single(jtype, P, gravity, q, qd, tau)
        if qdd[0] != qdd[0]:  # NaN: a failed pivot reaches joint 1 (see packing.PIVOT_TOLERANCE)
            _refuse_singular(robot, q[None, :], qd[None, :], tau[None, :])
        return qdd
    single, (Q, Qd, T) = states(robot, q, qd, tau, names=("q", "qd", "tau"))
    if single:
        out = FD.forward_dynamics_single(jtype, P, gravity, Q[0], Qd[0], T[0])[None, :]
    else:
        out = np.empty_like(Q)
        if Q.shape[0] <= LANES:
            FD.forward_dynamics_serial(jtype, P, gravity, Q, Qd, T, out)
        else:
            run_batch(FD.forward_dynamics_batch, FD.forward_dynamics_serial, jtype, P, gravity, Q, Qd, T, out)
    if np.isnan(out[:, 0]).any():
        _refuse_singular(robot, Q, Qd, T)
    return out[0] if single else out


def _refuse_singular(robot: Robot, Q: np.ndarray, Qd: np.ndarray, T: np.ndarray) -> None:
    """Say why the forward dynamics gave NaN at some state: input that is not finite, or a GIM
    that is singular there, naming the joint with the smallest pivot relative to its diagonal
    (the pivots of ``M = U D U^T`` eliminated from the tip, which the recursion computes)."""
    for name, X in (("q", Q), ("qd", Qd), ("tau", T)):
        if not np.isfinite(X).all():
            raise ValueError(f"{name} holds values that are not finite numbers")
    pk = packed(robot)
    for s in range(Q.shape[0]):
        if not np.isnan(FD.forward_dynamics_single(pk.jtype, pk.P, pk.gravity, Q[s], Qd[s], T[s])[0]):
            continue
        M = G.gim_single(pk.jtype, pk.P, Q[s])
        diagonal = np.diag(M).copy()
        pivots = np.empty(robot.dof)
        for i in range(robot.dof - 1, -1, -1):  # Schur complements from the tip
            pivots[i] = M[i, i]
            if pivots[i] > 0:
                M[:i, :i] -= np.outer(M[:i, i], M[:i, i]) / pivots[i]
        ratio = pivots / np.maximum(np.abs(diagonal), 1e-300)
        k = int(np.argmin(ratio))
        shown = ", ".join(f"{v:g}" for v in Q[s])
        raise ModelError(
            f"the GIM is singular (or not positive definite) at q = [{shown}]: this joint's pivot is "
            f"{pivots[k]:.3g}, at most {PIVOT_TOLERANCE:g} of the inertia it moves; its acceleration is undetermined",
            joint=robot.joints[k].name,
            field="inertial",
        )
    raise ValueError("the forward dynamics gave NaN")  # unreachable: a NaN state was found above


def coriolis_matrix(robot: Robot, q, qd) -> np.ndarray:
    """Convective-inertia matrix ``C(q, qd)`` from Christoffel symbols of the first kind.

    ``C @ qd`` are the Coriolis and centrifugal torques and ``dI/dt - 2C`` is skew-symmetric.
    The partial derivatives of the GIM come analytically from the composite bodies, eq. (8).

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.planar2r()
        >>> C = dynsimp.coriolis_matrix(arm, [0.0, 0.7], [1.0, 0.0])
        >>> round(float(C[0, 0]), 12)
        0.0
    """
    if robot.__class__ is not Robot:  # a closed-loop arm: its own algorithms
        return robot.reduced_dynamics.coriolis_matrix(robot, q, qd)
    pk = packed(robot)
    single, (Q, Qd) = states(robot, q, qd, names=("q", "qd"))
    if single:
        return C.coriolis_single(pk.jtype, pk.P, Q[0], Qd[0])
    out = np.empty((Q.shape[0], robot.dof, robot.dof))
    C.coriolis_batch(pk.jtype, pk.P, Q, Qd, out)
    return out


def gim_derivatives(robot: Robot, q) -> np.ndarray:
    """Partial derivatives ``D[k, i, j] = d i_ij / d q_k`` of the GIM, shape ``(n, n, n)``
    (or ``(N, n, n, n)``).

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.planar2r()
        >>> float(dynsimp.gim_derivatives(arm, [0.0, 0.3])[0].max())  # nothing depends on q1
        0.0
    """
    if robot.__class__ is not Robot:  # a closed-loop arm: its own algorithms
        return robot.reduced_dynamics.gim_derivatives(robot, q)
    pk = packed(robot)
    single, (Q,) = states(robot, q, names=("q",))
    out = np.empty((Q.shape[0], robot.dof, robot.dof, robot.dof))
    C.gim_derivatives_batch(pk.jtype, pk.P, Q, out)
    return out[0] if single else out


def kinetic_energy(robot: Robot, q, qd) -> np.ndarray | float:
    """Kinetic energy ``qd^T I(q) qd / 2`` (J).

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.planar2r()
        >>> dynsimp.kinetic_energy(arm, [0.0, 0.0], [0.0, 0.0])
        0.0
    """
    if robot.__class__ is not Robot:  # a closed-loop arm: its own algorithms
        return robot.reduced_dynamics.kinetic_energy(robot, q, qd)
    single, (Q, Qd) = states(robot, q, qd, names=("q", "qd"))
    energy = 0.5 * np.einsum("si,sij,sj->s", Qd, gim(robot, Q), Qd)
    return float(energy[0]) if single else energy


def potential_energy(robot: Robot, q) -> np.ndarray | float:
    """Gravitational potential energy ``-sum_k m_k g . c_k`` (J), zero at the world origin.

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.planar2r()   # moves in a vertical plane
        >>> bool(dynsimp.potential_energy(arm, [1.5708, 0.0]) > dynsimp.potential_energy(arm, [0.0, 0.0]))
        True
    """
    if robot.__class__ is not Robot:  # a closed-loop arm: its own algorithms
        return robot.reduced_dynamics.potential_energy(robot, q)
    pk = packed(robot)
    single, (Q,) = states(robot, q, names=("q",))
    masses = pk.P[:, MASS]
    energy = np.empty(Q.shape[0])
    for s, qs in enumerate(Q):
        _, O, _, c, _ = kinematics_single(pk.jtype, pk.P, qs)
        energy[s] = -float(masses @ ((O + c) @ pk.gravity))
    return float(energy[0]) if single else energy


def mass_centres(robot: Robot, q) -> np.ndarray:
    """World positions of the links' mass centres, shape ``(n, 3)`` for one configuration.

    Example:
        >>> import dynsimp
        >>> dynsimp.core.dynamics.mass_centres(dynsimp.models.planar2r(), [0.0, 0.0]).shape
        (2, 3)
    """
    pk = packed(robot)
    _, (Q,) = states(robot, q, names=("q",))
    _, O, _, c, _ = kinematics_single(pk.jtype, pk.P, Q[0])
    return O + c
