"""Linearity of the GIM and the gravity vector in the links' barycentric parameters (GUIDE §2).

For fixed kinematics every GIM element is ``i_ij(q) = sum_k Y_ij,k(q) . phi_k`` with, per link
``k``, the ten barycentric parameters in its link frame::

    phi_k = (m, h_x, h_y, h_z, I_xx, I_yy, I_zz, I_xy, I_xz, I_yz)

``h = m c`` the first moment and ``I`` the inertia about the *link-frame origin* (not the mass
centre), products of inertia with the URDF sign. It follows from eq. (7) written body by body:
``i_ij = sum_{k >= i} S_i^T M_k S_j`` where ``S_i = A_ki p_i`` is joint ``i``'s unit twist seen at
link ``k`` and ``M_k`` the body mass matrix of eq. (10), itself linear in ``phi_k``. The same
holds for the gravity torques. Armature is a constant on the diagonal and is left out.
"""

from __future__ import annotations

import numpy as np

from ..model import Inertial, Robot

PARAMETER_NAMES = ("m", "hx", "hy", "hz", "ixx", "iyy", "izz", "ixy", "ixz", "iyz")


def barycentric_parameters(robot: Robot) -> np.ndarray:
    """``(n, 10)`` barycentric parameters of the links, in their link frames.

    Example:
        >>> from dynsimp import models
        >>> barycentric_parameters(models.planar2r())[1, :4].tolist()   # m, m*c of the forearm
        [1.0, -0.2, 0.0, 0.0]
    """
    rows = []
    for link in robot.links:
        i = link.inertial
        c = np.asarray(i.com, dtype=float)
        about_origin = i.tensor + i.mass * (c @ c * np.eye(3) - np.outer(c, c))
        t = about_origin
        rows.append([i.mass, *(i.mass * c), t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2]])
    return np.array(rows, dtype=float)


def inertial_from_barycentric(phi) -> Inertial:
    """The :class:`Inertial` (mass, mass centre, inertia about it) of ten barycentric parameters.

    A zero mass gives a massless link (first moment and inertia must then be zero too).

    Example:
        >>> from dynsimp import models
        >>> arm = models.planar2r()
        >>> back = inertial_from_barycentric(barycentric_parameters(arm)[0])
        >>> bool(np.allclose(back.inertia, arm.links[0].inertial.inertia))
        True
    """
    m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in phi)
    if m == 0.0:
        return Inertial(0.0, (0.0, 0.0, 0.0), (ixx, iyy, izz, ixy, ixz, iyz))
    c = np.array([hx, hy, hz]) / m
    about_origin = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    central = about_origin - m * (c @ c * np.eye(3) - np.outer(c, c))
    return Inertial.from_tensor(m, c, central)


def pseudo_inertia(phi) -> np.ndarray:
    """The 4x4 pseudo-inertia ``J = [[Sigma, h], [h^T, m]]``, ``Sigma = tr(I)/2 1 - I``: a
    parameter vector is physically realizable iff ``J`` is positive semidefinite (Wensing,
    Kim, Slotine 2017).

    Example:
        >>> from dynsimp import models
        >>> phi = barycentric_parameters(models.saha3())[2]
        >>> bool(np.linalg.eigvalsh(pseudo_inertia(phi)).min() > 0)
        True
    """
    m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in phi)
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    J = np.empty((4, 4))
    J[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    J[:3, 3] = J[3, :3] = (hx, hy, hz)
    J[3, 3] = m
    return J


def _axis_rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rodrigues rotations about one unit axis by many angles, ``(S, 3, 3)``."""
    x, y, z = axis
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def joint_frames(robot: Robot, Q) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """World kinematics over samples ``Q (S, n)``: joint axes ``e (S, n, 3)``, points on them
    ``o (S, n, 3)``, and link-frame rotations ``R (S, n, 3, 3)`` and origins ``L (S, n, 3)``.

    Computed from the model's placements with plain 4x4 algebra, independently of the kernels.
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    S, n = Q.shape
    T = np.broadcast_to(robot.base.matrix, (S, 4, 4)).copy()
    e, o = np.empty((S, n, 3)), np.empty((S, n, 3))
    R, L = np.empty((S, n, 3, 3)), np.empty((S, n, 3))
    for k, ((pre, axis, post), joint) in enumerate(zip(robot.placements, robot.joints, strict=True)):
        T = T @ pre
        u = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
        e[:, k] = T[:, :3, :3] @ u
        o[:, k] = T[:, :3, 3]
        motion = np.broadcast_to(np.eye(4), (S, 4, 4)).copy()
        if joint.is_revolute:
            motion[:, :3, :3] = _axis_rotations(u, Q[:, k])
        else:
            motion[:, :3, 3] = u * Q[:, k, None]
        T = T @ motion @ post
        R[:, k], L[:, k] = T[:, :3, :3], T[:, :3, 3]
    return e, o, R, L


def _unit_twists_in_link(robot: Robot, Q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``w[s, k, i]``, ``v[s, k, i]``: joint ``i``'s unit twist at link ``k``'s origin, in link
    ``k``'s frame (zero for ``i > k``); and the link rotations ``R``."""
    e, o, R, L = joint_frames(robot, Q)
    S, n = e.shape[:2]
    w = np.zeros((S, n, n, 3))
    v = np.zeros((S, n, n, 3))
    revolute = np.array([j.is_revolute for j in robot.joints])
    for k in range(n):
        Rt = np.swapaxes(R[:, k], 1, 2)
        for i in range(k + 1):
            if revolute[i]:
                w_world = e[:, i]
                v_world = np.cross(w_world, L[:, k] - o[:, i])
                w[:, k, i] = np.einsum("sab,sb->sa", Rt, w_world)
            else:
                v_world = e[:, i]
            v[:, k, i] = np.einsum("sab,sb->sa", Rt, v_world)
    return w, v, R


def gim_regressor(robot: Robot, Q) -> np.ndarray:
    """``Y (S, n, n, n, 10)`` with ``gim(q_s)[i, j] = sum_{k,p} Y[s, i, j, k, p] phi[k, p]``
    (plus armature on the diagonal).

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.saha3()
        >>> q = np.array([[0.1, 0.2, 0.3]])
        >>> Y = gim_regressor(arm, q)
        >>> bool(np.allclose(np.einsum("sijkp,kp->sij", Y, barycentric_parameters(arm)), dynsimp.gim(arm, q)))
        True
    """
    w, v, _ = _unit_twists_in_link(robot, Q)
    S, n = w.shape[:2]
    Y = np.zeros((S, n, n, n, 10))
    # S_i^T M_k S_j = m v_i.v_j + h.(v_j x w_i + v_i x w_j) + w_i^T I w_j
    Y[..., 0] = np.einsum("skia,skja->sijk", v, v)
    cross = np.cross(v[:, :, None, :, :], w[:, :, :, None, :])  # [s, k, i, j] = v_j x w_i
    Y[..., 1:4] = np.einsum("skija->sijka", cross + np.swapaxes(cross, 2, 3))
    ww = np.einsum("skia,skjb->sijkab", w, w)
    Y[..., 4], Y[..., 5], Y[..., 6] = ww[..., 0, 0], ww[..., 1, 1], ww[..., 2, 2]
    Y[..., 7] = ww[..., 0, 1] + ww[..., 1, 0]
    Y[..., 8] = ww[..., 0, 2] + ww[..., 2, 0]
    Y[..., 9] = ww[..., 1, 2] + ww[..., 2, 1]
    return Y


def gravity_regressor(robot: Robot, Q) -> np.ndarray:
    """``Yg (S, n, n, 10)`` with ``gravity_torques(q_s)[i] = sum_{k,p} Yg[s, i, k, p] phi[k, p]``.

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.saha3()
        >>> q = np.array([[0.1, 0.2, 0.3]])
        >>> Yg = gravity_regressor(arm, q)
        >>> tau = np.einsum("sikp,kp->si", Yg, barycentric_parameters(arm))
        >>> bool(np.allclose(tau, dynsimp.gravity_torques(arm, q)))
        True
    """
    w, v, R = _unit_twists_in_link(robot, Q)
    S, n = w.shape[:2]
    g_link = np.einsum("skba,b->ska", R, np.asarray(robot.gravity, dtype=float))  # R^T g
    Yg = np.zeros((S, n, n, 10))
    # holding torque: -(m v_i.g + h.(g x w_i))
    Yg[..., 0] = -np.einsum("skia,ska->sik", v, g_link)
    Yg[..., 1:4] = -np.swapaxes(np.cross(g_link[:, :, None, :], w), 1, 2)
    return Yg
