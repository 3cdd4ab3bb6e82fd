"""Dynamics of a closed-loop arm in its actuated coordinates (constraint-Jacobian projection).

With the tree's equations of motion ``M(q) qdd + h(q, qd) = tau + J^T lambda`` (``h`` Coriolis,
gravity and the springs' ``dV/dq``, ``lambda`` the closure forces) and the velocity map
``qd = G qd_a`` of the closure
(:mod:`dynsimp.loops.robot`), ``G^T J^T = 0`` removes the closure forces (d'Alembert: they do
no work on motions that keep the loops closed) and ``qdd = G qdd_a + Gd qd_a``:

    M_r = G^T M G,   g_r = G^T g,   tau_a = G^T ID_tree(q, G qd_a, G qdd_a + Gd qd_a)

``tau_a`` is the actuator torque vector (a torque on a passive joint is zero, and ``G`` has the
identity on the actuated rows, so ``G^T tau = tau_a``). ``Gd qd_a = [0; -J_p^+ Jd qd]`` comes
from differentiating ``J qd = 0``. The Coriolis matrix is built from the Christoffel symbols of
``M_r`` in ``q_a``, as the serial one is, so ``dM_r/dt - 2 C_r`` is skew-symmetric; its
derivatives are ``dM_r/dq_ak = G_k'^T M G + G^T M G_k' + G^T (sum_l dM/dq_l G_lk) G`` with
``G_k' = dG/dq_ak = [0; -J_p^+ Jd(G_k) G]``.

Every tree quantity (``M``, ``g``, ``dM/dq``, inverse dynamics) is the sum of the core's
compiled serial algorithms over the chains covering the tree (:mod:`dynsimp.loops.tree`).

Example:
    >>> import numpy as np, dynsimp
    >>> arm = dynsimp.models.fivebar()
    >>> M = dynsimp.gim(arm, [0.9, 2.6])
    >>> M.shape, bool(np.allclose(M, M.T))
    ((2, 2), True)
"""

from __future__ import annotations

import numpy as np

from ..core.dynamics import states
from .robot import ClosedLoopRobot, _least_squares


def _actuated(robot: ClosedLoopRobot, *arrays, names: tuple[str, ...]) -> tuple[bool, list[np.ndarray]]:
    return states(robot, *arrays, names=names, coordinates=f" actuated coordinates ({', '.join(robot.actuated)})")


class State:
    """An assembled batch: tree configurations ``Q``, closure Jacobian ``J`` and ``G``."""

    def __init__(self, robot: ClosedLoopRobot, Qa: np.ndarray, Q: np.ndarray | None = None) -> None:
        self.robot = robot
        self.Q = robot.assemble(Qa) if Q is None else Q  # Q: already assembled
        self.kin = robot.tree.kinematics(self.Q)
        self.J = robot.closure.jacobian(self.Q, self.kin)
        self.G = robot._velocity_map(self.Q, self.J)

    def bias(self, Qd: np.ndarray) -> np.ndarray:
        """``Gd qd_a`` ``(N, n)``: the tree accelerations when ``qdd_a = 0``, for tree velocities ``Qd``."""
        robot = self.robot
        Jd = robot.closure.jacobian_rate(self.Q, Qd, self.kin)
        rhs = np.einsum("nmi,ni->nm", Jd, Qd)[:, :, None]
        out = np.zeros_like(Qd)
        out[:, robot.passive_index] = -_least_squares(self.J[:, :, robot.passive_index], rhs, robot)[:, :, 0]
        return out

    def map_derivatives(self) -> np.ndarray:
        """``dG/dq_ak`` ``(N, n_a, n, n_a)``."""
        robot = self.robot
        pas = robot.passive_index
        out = np.zeros((self.Q.shape[0], robot.dof, robot.tree.dof, robot.dof))
        Jp = self.J[:, :, pas]
        for k in range(robot.dof):
            Jd = robot.closure.jacobian_rate(self.Q, self.G[:, :, k], self.kin)
            out[:, k][:, pas] = -_least_squares(Jp, Jd @ self.G, robot)
        return out

    def project(self, X: np.ndarray) -> np.ndarray:
        """``G^T X G`` of tree matrices ``(N, n, n)``."""
        return np.einsum("nia,nij,njb->nab", self.G, X, self.G)


def _out(single: bool, x: np.ndarray) -> np.ndarray:
    return x[0] if single else x


def gim(robot: ClosedLoopRobot, q) -> np.ndarray:
    """Reduced GIM ``M_r = G^T M G`` in the actuated coordinates, ``(n_a, n_a)`` or ``(N, n_a, n_a)``."""
    single, (Qa,) = _actuated(robot, q, names=("q",))
    state = State(robot, Qa)
    return _out(single, state.project(robot.tree.mass_matrix(state.Q)))


def gravity_torques(robot: ClosedLoopRobot, q) -> np.ndarray:
    """Actuator torques that hold the arm still against gravity, ``g_r = G^T g``."""
    single, (Qa,) = _actuated(robot, q, names=("q",))
    state = State(robot, Qa)
    return _out(single, np.einsum("nia,ni->na", state.G, robot.tree.gravity_torques(state.Q)))


def static_torques(robot: ClosedLoopRobot, q) -> np.ndarray:
    """Actuator torques that hold the arm still against gravity and its springs,
    ``G^T (g + dV/dq)`` (the springs' energy ``V`` is a function of the tree joints; by the chain
    rule its gradient in the actuated coordinates is ``G^T dV/dq``).

    Example:
        >>> import numpy as np, dynsimp
        >>> arm = dynsimp.models.fivebar()   # no springs: the gravity torques
        >>> bool(np.allclose(static_torques(arm, [0.9, 2.6]), gravity_torques(arm, [0.9, 2.6])))
        True
    """
    single, (Qa,) = _actuated(robot, q, names=("q",))
    state = State(robot, Qa)
    return _out(single, np.einsum("nia,ni->na", state.G, robot.tree.static_torques(state.Q)))


def inverse_dynamics(robot: ClosedLoopRobot, q, qd, qdd) -> np.ndarray:
    """Actuator torques of a motion of the actuated joints (gravity and springs included).

    Example:
        >>> import numpy as np, dynsimp
        >>> arm = dynsimp.models.fivebar()
        >>> q, qd, qdd = [0.9, 2.6], [0.5, -0.3], [1.0, 2.0]
        >>> tau = dynsimp.inverse_dynamics(arm, q, qd, qdd)
        >>> bool(np.allclose(dynsimp.forward_dynamics(arm, q, qd, tau), qdd))
        True
    """
    single, (Qa, Qda, Qdda) = _actuated(robot, q, qd, qdd, names=("q", "qd", "qdd"))
    state = State(robot, Qa)
    Qd = np.einsum("nij,nj->ni", state.G, Qda)
    Qdd = np.einsum("nij,nj->ni", state.G, Qdda) + state.bias(Qd)
    tau = robot.tree.inverse_dynamics(state.Q, Qd, Qdd)
    return _out(single, np.einsum("nia,ni->na", state.G, tau))


def forward_dynamics(robot: ClosedLoopRobot, q, qd, tau) -> np.ndarray:
    """Actuated accelerations under actuator torques ``tau``: ``M_r qdd_a = tau - G^T h``
    (``h``: Coriolis, gravity and springs)."""
    single, (Qa, Qda, T) = _actuated(robot, q, qd, tau, names=("q", "qd", "tau"))
    state = State(robot, Qa)
    Qd = np.einsum("nij,nj->ni", state.G, Qda)
    h = np.einsum("nia,ni->na", state.G, robot.tree.inverse_dynamics(state.Q, Qd, state.bias(Qd)))
    Mr = state.project(robot.tree.mass_matrix(state.Q))
    return _out(single, np.linalg.solve(Mr, (T - h)[:, :, None])[:, :, 0])


def gim_derivatives(robot: ClosedLoopRobot, q) -> np.ndarray:
    """``D[k, i, j] = d (M_r)_ij / d q_ak``, ``(n_a, n_a, n_a)`` or ``(N, n_a, n_a, n_a)``."""
    single, (Qa,) = _actuated(robot, q, names=("q",))
    return _out(single, _reduced_derivatives(State(robot, Qa)))


def _reduced_derivatives(state: State) -> np.ndarray:
    robot = state.robot
    M = robot.tree.mass_matrix(state.Q)
    dM = robot.tree.gim_derivatives(state.Q)  # (N, l, i, j)
    dG = state.map_derivatives()  # (N, k, i, a)
    G = state.G
    MG = M @ G
    first = np.einsum("nkia,nib->nkab", dG, MG)
    along = np.einsum("nlij,nlk->nkij", dM, G)  # sum_l dM/dq_l G_lk
    return first + first.transpose(0, 1, 3, 2) + np.einsum("nia,nkij,njb->nkab", G, along, G)


def coriolis_matrix(robot: ClosedLoopRobot, q, qd) -> np.ndarray:
    """Convective-inertia matrix of ``M_r`` from its Christoffel symbols:
    ``C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k`` (``dM_r/dt - 2C_r`` skew)."""
    single, (Qa, Qda) = _actuated(robot, q, qd, names=("q", "qd"))
    D = _reduced_derivatives(State(robot, Qa))
    C = 0.5 * (
        np.einsum("nkij,nk->nij", D, Qda) + np.einsum("njik,nk->nij", D, Qda) - np.einsum("nijk,nk->nij", D, Qda)
    )
    return _out(single, C)


def kinetic_energy(robot: ClosedLoopRobot, q, qd) -> np.ndarray | float:
    """Kinetic energy ``qd_a^T M_r qd_a / 2`` (J)."""
    single, (Qa, Qda) = _actuated(robot, q, qd, names=("q", "qd"))
    energy = 0.5 * np.einsum("si,sij,sj->s", Qda, gim(robot, Qa), Qda)
    return float(energy[0]) if single else energy


def potential_energy(robot: ClosedLoopRobot, q) -> np.ndarray | float:
    """Potential energy (J): gravity's (zero at the world origin) plus the springs' elastic energy."""
    single, (Qa,) = _actuated(robot, q, names=("q",))
    energy = robot.tree.potential_energy(robot.assemble(Qa))
    return float(energy[0]) if single else energy
