"""The DeNOC matrices of the seed's eqs. (2)-(5), built explicitly for teaching and inspection.

The compiled recursions never form these ``6n x 6n`` matrices; this module does, so that a
student can see ``I = T_d^T T_l^T M T_l T_d`` (eq. 2) hold with their own eyes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Robot
from .kinematics import kinematics_single
from .packing import MASS, packed


def cross_matrix(v) -> np.ndarray:
    """The cross-product tensor ``[v]x`` with ``[v]x @ x == v x x``.

    Example:
        >>> cross_matrix([0, 0, 1]) @ [1, 0, 0]
        array([0., 1., 0.])
    """
    x, y, z = (float(c) for c in v)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def twist_propagation(r) -> np.ndarray:
    """``A = [[1, O], [-[r]x, 1]]`` (eq. 5a): carries a twist from a point to one ``r`` further.

    Example:
        >>> A = twist_propagation([1.0, 0, 0])      # spin about z at the first point ...
        >>> (A @ [0, 0, 1, 0, 0, 0])[3:].tolist()   # ... moves the second point along +y
        [0.0, 1.0, 0.0]
    """
    A = np.eye(6)
    A[3:, :3] = -cross_matrix(r)
    return A


def joint_motion_propagation(axis, revolute: bool) -> np.ndarray:
    """``p_i = [e_i; 0]`` for a revolute joint, ``[0; e_i]`` for a prismatic one (eq. 5b)."""
    p = np.zeros(6)
    p[(0 if revolute else 3) : (3 if revolute else 6)] = axis
    return p


def body_mass_matrix(mass: float, first_moment, inertia_about_origin) -> np.ndarray:
    """``M_i = [[I_O, [d]x], [-[d]x, m 1]]`` about the body origin ``O_i`` (the form of eq. 10)."""
    D = cross_matrix(first_moment)
    return np.block([[np.asarray(inertia_about_origin, dtype=float), D], [-D, mass * np.eye(3)]])


@dataclass(frozen=True)
class DeNOCMatrices:
    """DeNOC matrices of one configuration, world frame, twists at the body origins ``O_i``.

    ``A[i, j]`` is the twist-propagation matrix ``A_ij`` (identity for ``i == j``, zero above the
    diagonal), ``p[i]`` the joint-motion propagation vector, ``T_l``/``T_d`` the matrices of
    eq. (3), ``M`` the block-diagonal body mass matrix, ``origins``/``axes`` the points ``O_i``
    and unit vectors ``e_i``. ``N = T_l @ T_d`` maps joint rates to the stacked twists.
    """

    A: np.ndarray
    p: np.ndarray
    T_l: np.ndarray
    T_d: np.ndarray
    M: np.ndarray
    origins: np.ndarray
    axes: np.ndarray

    @property
    def N(self) -> np.ndarray:
        return self.T_l @ self.T_d

    def gim(self) -> np.ndarray:
        """``T_d^T T_l^T M T_l T_d`` (eq. 2), without armature."""
        return self.N.T @ self.M @ self.N


def denoc_matrices(robot: Robot, q) -> DeNOCMatrices:
    """The DeNOC matrices of eqs. (2)-(5) at one configuration.

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.saha3()
        >>> D = dynsimp.denoc_matrices(arm, [0.1, 0.2, 0.3])
        >>> D.T_l.shape, D.T_d.shape
        ((18, 18), (18, 3))
        >>> bool(np.allclose(D.gim(), dynsimp.gim(arm, [0.1, 0.2, 0.3])))
        True
    """
    pk = packed(robot)
    q = np.asarray(q, dtype=np.float64)
    if q.shape != (robot.dof,):
        raise ValueError(f"q has shape {q.shape}; expected ({robot.dof},)")
    _, O, e, c, Ic = kinematics_single(pk.jtype, pk.P, np.ascontiguousarray(q))
    n = robot.dof
    A = np.zeros((n, n, 6, 6))
    T_l, T_d, M = np.zeros((6 * n, 6 * n)), np.zeros((6 * n, n)), np.zeros((6 * n, 6 * n))
    p = np.array([joint_motion_propagation(e[i], pk.jtype[i] == 0) for i in range(n)])
    for i in range(n):
        for j in range(i + 1):
            A[i, j] = twist_propagation(O[i] - O[j])
            T_l[6 * i : 6 * i + 6, 6 * j : 6 * j + 6] = A[i, j]
        T_d[6 * i : 6 * i + 6, i] = p[i]
        m = pk.P[i, MASS]
        inertia_o = Ic[i] + m * (c[i] @ c[i] * np.eye(3) - np.outer(c[i], c[i]))
        M[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] = body_mass_matrix(m, m * c[i], inertia_o)
    return DeNOCMatrices(A, p, T_l, T_d, M, O.copy(), e.copy())
