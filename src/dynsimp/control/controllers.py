"""Joint-space controllers: independent-joint PD, PD plus gravity compensation, computed torque.

Each controller maps the measured state ``(q, qd)`` and the reference ``(q_d, qd_d, qdd_d)`` to
joint torques; with the error ``e = q_d - q``:

- ``pd``: ``tau = Kp e + Kd ė``, one fixed gain pair per joint and no model at all;
- ``pd-gravity``: ``tau = Kp e + Kd ė + ĝ(q)``, the model's torques that hold the arm still added
  (gravity, plus the springs' ``dV/dq`` for an arm with springs:
  :func:`~dynsimp.core.dynamics.static_torques`);
- ``computed-torque``: ``tau = Î(q) (qdd_d + Kd ė + Kp e) + Ĉ(q, qd) qd + ĝ(q)``, one inverse
  dynamics of the model with the servo acceleration (seed eq. 1 solved for ``tau``). With a
  perfect model the error obeys ``ë + Kd ė + Kp e = 0`` exactly, at every configuration.

The model (``Î, Ĉ, ĝ``) is a :class:`FullModel` (the arm's dynamics, through the engine) or a
:class:`ConstantModel` (a constant GIM, no convective terms, constant gravity: the model of an
invariant, balanced design, where it is exact).

Tuning rule (:func:`tune_gains`). Joint ``j`` alone, its inertia ``m`` frozen, under PD is
``m ë + Kd ė + Kp e = 0``. The gains put both roots at ``-ω`` (critical damping, ``ζ = 1``) for
the nominal inertia ``m_j``, the middle of the range of the GIM's diagonal element ``i_jj(q)``
over the workspace: ``Kp = m_j ω²``, ``Kd = 2 ζ m_j ω``. For computed torque the gains act on
accelerations (the model supplies the inertia): ``Kp = ω²``, ``Kd = 2 ζ ω``.

Example:
    >>> import numpy as np, dynsimp
    >>> from dynsimp.control.controllers import make_controller
    >>> arm = dynsimp.models.planar2r()
    >>> ct = make_controller("computed-torque", arm, omega=10.0)
    >>> q, qd = np.array([0.1, 0.2]), np.zeros(2)
    >>> tau = ct.torque(q, qd, (q, qd, np.zeros(2)))   # on the reference at rest: hold against gravity
    >>> bool(np.allclose(tau, dynsimp.gravity_torques(arm, q)))
    True
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..analysis.tolerance import RELATIVE_TOLERANCE
from ..core.dynamics import gim, inverse_dynamics, static_torques
from ..model import Robot
from ..motion import joint_ranges
from .trajectory import State

CONTROLLERS = ("pd", "pd-gravity", "computed-torque")
DEFAULT_OMEGA = 20.0  # rad/s: the closed-loop natural frequency the gains are tuned for
WORKSPACE_SAMPLES = 2000  # configurations over which the GIM diagonal's range is measured


def workspace_samples(robot: Robot, count: int = WORKSPACE_SAMPLES, seed: int = 0) -> np.ndarray:
    """``(count, n)`` configurations drawn uniformly within the joint ranges, ``q = 0`` first. A
    closed-loop arm's are actuated coordinates of assembled states near its reference (the region
    its analysis samples, :func:`dynsimp.analysis.closed_loop.samples`), the reference first."""
    from ..loops import ClosedLoopRobot

    if isinstance(robot, ClosedLoopRobot):
        from ..analysis.closed_loop import samples

        Qa, _ = samples(robot, count, seed=seed)
        Qa[0] = robot.reference_actuated
        return Qa
    low, high = joint_ranges(robot).T
    Q = np.random.default_rng(seed).uniform(low, high, size=(count, robot.dof))
    Q[0] = 0.0
    return Q


def diagonal_range(robot: Robot, samples: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Smallest and largest value of each diagonal GIM element ``i_jj(q)`` over the workspace.

    Example:
        >>> import dynsimp
        >>> low, high = diagonal_range(dynsimp.models.planar2r())
        >>> bool(low[1] == high[1]), bool(low[0] < high[0])   # i_22 is constant, i_11 is not
        (True, True)
    """
    Q = workspace_samples(robot) if samples is None else samples
    diagonal = np.diagonal(gim(robot, Q), axis1=1, axis2=2)
    return diagonal.min(axis=0), diagonal.max(axis=0)


class FullModel:
    """The arm's own dynamics, evaluated by the engine every cycle."""

    kind = "full"

    def __init__(self, robot: Robot) -> None:
        self.robot = robot

    def gim(self, q: np.ndarray) -> np.ndarray:
        return gim(self.robot, q)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """The torques that hold the arm still at ``q``: gravity, and the springs' if it has any."""
        if np.ndim(q) == 1:
            return static_torques(self.robot, q)
        # A batch (many starts at once): the inverse dynamics at rest is g(q) too, and its batch
        # path runs in SIMD lanes, where the batched gravity kernel starts threads, which on a
        # small batch costs more (measured on 20 rows of saha3, 2 shared cores: 3-4x after the
        # core's split into one module per algorithm, 800x before it).
        zero = np.zeros_like(q)
        return inverse_dynamics(self.robot, q, zero, zero)

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return inverse_dynamics(self.robot, q, qd, qdd)


@dataclass(frozen=True)
class ConstantModel:
    """A constant GIM ``M`` and constant static torques ``g`` (gravity and springs); no convective terms.

    :meth:`of` builds it from an invariant design, after measuring that the design's GIM is
    constant (and, unless ``g`` is kept, its gravity zero) over the workspace.
    """

    M: np.ndarray
    g: np.ndarray
    kind: str = field(default="constant", init=False)

    def gim(self, q: np.ndarray) -> np.ndarray:
        return self.M

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return self.g

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return qdd @ self.M.T + self.g  # (n,) or a batch (S, n)

    @staticmethod
    def of(robot: Robot, tolerance: float = RELATIVE_TOLERANCE * 10) -> ConstantModel:
        """The constant model of an invariant (and balanced) design, checked over the workspace.

        Raises ``ValueError`` when the GIM varies or the static torques (gravity, and springs
        for an arm with springs) do not vanish by more than ``tolerance`` times the largest
        diagonal element (the arm's weight at its reach).

        Example:
            >>> import dynsimp
            >>> ConstantModel.of(dynsimp.models.planar2r())  # doctest: +ELLIPSIS
            Traceback (most recent call last):
            ValueError: planar2r's GIM is not constant: ...
        """
        from ..synthesis.requirements import weight_at_reach

        Q = workspace_samples(robot)
        Ms = gim(robot, Q)
        scale = float(np.abs(np.diagonal(Ms, axis1=1, axis2=2)).max())
        spread = float(np.abs(Ms - Ms[0]).max())
        if spread > tolerance * scale:
            raise ValueError(
                f"{robot.name}'s GIM is not constant: its elements change by up to {spread:.3g} "
                f"over {len(Q)} configurations (largest diagonal element {scale:.3g})"
            )
        G = static_torques(robot, Q)  # balanced: gravity and springs hold each other still
        gravity_scale = max(_weight_at_reach(robot, weight_at_reach), 1e-300)
        if float(np.abs(G).max()) > tolerance * gravity_scale:
            raise ValueError(
                f"{robot.name} is not balanced: static torques (gravity and springs) up to {np.abs(G).max():.3g} "
                f"over {len(Q)} configurations"
            )
        return ConstantModel(0.5 * (Ms[0] + Ms[0].T), np.zeros(robot.dof))


def _weight_at_reach(robot, serial) -> float:
    """The arm's weight at its reach: ``serial(robot)`` for a serial arm, ``|g| m L`` over the
    tree's links for a closed-loop one (as its synthesis scales gravity)."""
    from ..loops import ClosedLoopRobot

    if isinstance(robot, ClosedLoopRobot):
        mass = sum(link.inertial.mass for link in robot.tree.links)
        return float(np.linalg.norm(robot.gravity)) * mass * robot.length
    return serial(robot)


@dataclass(frozen=True)
class Gains:
    """Per-joint proportional and derivative gains, and the rule they came from."""

    kp: np.ndarray
    kd: np.ndarray
    omega: float
    zeta: float
    nominal_inertia: np.ndarray


def tune_gains(
    robot: Robot, omega: float = DEFAULT_OMEGA, zeta: float = 1.0, acceleration: bool = False, at=None
) -> Gains:
    """Gains by the tuning rule of the module docstring: roots of ``m_j s² + Kd s + Kp`` at the
    damping ``zeta`` and natural frequency ``omega`` for the nominal inertia ``m_j``
    (``acceleration=True``: ``m_j = 1``, for computed torque). With ``at`` (a configuration)
    the nominal inertia is the GIM diagonal there: gains tuned at one configuration.

    Example:
        >>> import dynsimp
        >>> g = tune_gains(dynsimp.models.planar2r(), omega=10.0)
        >>> bool(np.allclose(g.kd**2, 4 * g.kp * g.nominal_inertia))   # critically damped
        True
    """
    if acceleration:
        nominal = np.ones(robot.dof)
    elif at is not None:
        nominal = np.diagonal(gim(robot, np.asarray(at, dtype=float))).copy()
    else:
        low, high = diagonal_range(robot)
        nominal = 0.5 * (low + high)
    return Gains(nominal * omega**2, 2.0 * zeta * nominal * omega, float(omega), float(zeta), nominal)


@dataclass
class Controller:
    """One of :data:`CONTROLLERS` with its gains and (for the model-based ones) its model."""

    name: str
    gains: Gains
    model: FullModel | ConstantModel | None = None

    def torque(self, q: np.ndarray, qd: np.ndarray, reference: State) -> np.ndarray:
        """Joint torques for the measured ``q, qd`` and the reference ``(q_d, qd_d, qdd_d)``."""
        q_d, qd_d, qdd_d = reference
        e, e_dot = q_d - q, qd_d - qd
        if self.name == "computed-torque":
            return self.model.inverse_dynamics(q, qd, qdd_d + self.gains.kd * e_dot + self.gains.kp * e)
        tau = self.gains.kp * e + self.gains.kd * e_dot
        if self.name == "pd-gravity":
            tau = tau + self.model.gravity(q)
        return tau


def make_controller(
    name: str,
    robot: Robot,
    model: FullModel | ConstantModel | None = None,
    omega: float = DEFAULT_OMEGA,
    zeta: float = 1.0,
    tune_at=None,
) -> Controller:
    """A controller for ``robot``, tuned by :func:`tune_gains` (at the configuration ``tune_at``
    when given); ``model`` defaults to the arm's full model (``pd`` uses none)."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
    gains = tune_gains(robot, omega, zeta, acceleration=name == "computed-torque", at=tune_at)
    if name != "pd" and model is None:
        model = FullModel(robot)
    return Controller(name, gains, None if name == "pd" else model)


def pole_spread(robot: Robot, controller: Controller, samples: np.ndarray | None = None) -> float:
    """How far the closed-loop poles move over the workspace, relative to the design frequency.

    Each joint is taken alone with its inertia frozen (exact for a decoupled design): under PD
    its poles are the roots of ``i_jj s² + Kd s + Kp``, with ``i_jj`` anywhere in the GIM
    diagonal's range; under computed torque the model divides the inertia out, the roots of
    ``(i_jj / î_jj) s² + Kd s + Kp`` (``î_jj`` the model's element at the same configuration).
    The spread is the largest, over joints, diameter of the set of poles divided by ``ω``:
    0 when the poles stay put, 2 when a double pole at ``-ω`` splits to ``-ω/2 ± ...``.

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.planar2r()
        >>> pole_spread(arm, make_controller("computed-torque", arm))   # perfect model: 0
        0.0
        >>> pole_spread(arm, make_controller("pd", arm)) > 0.1          # i_11 varies with q2
        True
    """
    Q = workspace_samples(robot) if samples is None else samples
    diagonal = np.diagonal(gim(robot, Q), axis1=1, axis2=2)
    if controller.name == "computed-torque":
        if isinstance(controller.model, FullModel) and controller.model.robot == robot:
            diagonal = np.ones_like(diagonal)  # the model is the arm: the inertia divides out exactly
        else:
            modelled = np.array([np.diagonal(controller.model.gim(q)) for q in Q])
            diagonal = diagonal / modelled
    spread = 0.0
    for j in range(robot.dof):
        low, high = float(diagonal[:, j].min()), float(diagonal[:, j].max())
        if high - low <= 1e-12 * high:
            continue
        inertias = np.linspace(low, high, 401)
        disc = np.sqrt((controller.gains.kd[j] ** 2 - 4 * inertias * controller.gains.kp[j]).astype(complex))
        kd = controller.gains.kd[j]
        poles = np.concatenate([(-kd + disc) / (2 * inertias), (-kd - disc) / (2 * inertias)])
        poles = np.concatenate([poles, poles.conj()])
        diameter = float(np.abs(poles[:, None] - poles[None, :]).max())
        spread = max(spread, diameter / controller.gains.omega)
    return spread
