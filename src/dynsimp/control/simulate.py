"""Closed-loop simulation: the arm's forward dynamics under a controller, integrated by SciPy.

The state is ``x = (q, qd)`` and ``dx/dt = (qd, FD(q, qd, tau))`` with ``FD`` the engine's
:func:`~dynsimp.forward_dynamics` and ``tau`` the controller's torque at ``(t, q, qd)``. The
integrator is ``solve_ivp``'s DOP853 (explicit Runge-Kutta of order 8) with the relative and
absolute tolerances given (default ``rtol = 1e-10``, ``atol = 1e-12``); the controllers are
memoryless state feedback, so the torques reported at the output times are re-evaluated there
exactly. The arm starts on the reference (``q = q_d(0)``, ``qd = qd_d(0)``) unless told otherwise.

Example:
    >>> import dynsimp
    >>> from dynsimp.control import make_controller, min_jerk, simulate
    >>> arm = dynsimp.models.planar2r()
    >>> run = simulate(arm, make_controller("computed-torque", arm), min_jerk([0, 0], [0.5, 0.5], 0.5))
    >>> bool(run.peak_error.max() < 1e-7)     # a perfect model tracks to the integration tolerance
    True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.dynamics import forward_dynamics
from ..model import Robot
from .controllers import Controller
from .sampled import DIVERGED, TrackingDiverged
from .trajectory import MAX_DURATION, MIN_DURATION, Trajectory

RTOL = 1e-10
ATOL = 1e-12
#: A closed-loop arm's forward dynamics carry the assembly's Newton error (its tolerance, about
#: 1e-10 of the arm's size): tighter integration tolerances would only chase that noise.
LOOP_RTOL = 1e-8
LOOP_ATOL = 1e-10
#: Output times per second by default, and the most output times of one run.
SAMPLES_PER_SECOND = 500
MAX_SAMPLES = int(SAMPLES_PER_SECOND * MAX_DURATION) + 1


def check_duration(duration: float, what: str = "the duration") -> float:
    """``duration`` as a float, refused unless ``MIN_DURATION <= duration <= MAX_DURATION``.

    Example:
        >>> check_duration(1e5)
        Traceback (most recent call last):
        ...
        ValueError: the duration must be between 0.001 and 600 s, got 100000
    """
    try:
        T = float(duration)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number of seconds, got {duration!r}") from None
    if not MIN_DURATION <= T <= MAX_DURATION:  # also refuses nan and inf
        raise ValueError(f"{what} must be between {MIN_DURATION:g} and {MAX_DURATION:g} s, got {T:g}")
    return T


@dataclass(frozen=True)
class SimulationResult:
    """One closed-loop run: output times ``t`` (N,), and (N, n) arrays of the state, the
    reference and the torques."""

    robot: Robot
    controller: Controller
    trajectory: Trajectory
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    evaluations: int
    #: fraction of the control ticks at which a torque was clipped at its limit (sampled runs)
    saturated: float = 0.0


    @property
    def error(self) -> np.ndarray:
        """Tracking error ``q_d - q`` at the output times."""
        return self.q_ref - self.q

    @property
    def rms_error(self) -> np.ndarray:
        """Per-joint root-mean-square tracking error over the run (output times equally spaced)."""
        return np.sqrt(np.mean(self.error**2, axis=0))

    @property
    def peak_error(self) -> np.ndarray:
        return np.abs(self.error).max(axis=0)

    @property
    def peak_torque(self) -> np.ndarray:
        return np.abs(self.tau).max(axis=0)


def simulate(
    robot: Robot,
    controller: Controller,
    trajectory: Trajectory,
    duration: float | None = None,
    q0=None,
    qd0=None,
    rtol: float | None = None,
    atol: float | None = None,
    samples: int | None = None,
    progress: bool = False,
) -> SimulationResult:
    """Integrate the closed loop for ``duration`` seconds (default: the trajectory's).

    ``samples`` output times, equally spaced (default 500 per second, at least 201, at most
    :data:`MAX_SAMPLES`); the duration is bounded by :data:`MIN_DURATION` and
    :data:`MAX_DURATION`. ``progress=True`` shows a Rich progress bar on stderr (for long runs).
    ``rtol``, ``atol``: the integrator's tolerances (default :data:`RTOL`, :data:`ATOL`; for a
    closed-loop arm, whose state is its actuated coordinates and the dynamics its reduced ones,
    :data:`LOOP_RTOL`, :data:`LOOP_ATOL`). A run whose state leaves every sensible range (a joint
    beyond :data:`DIVERGED` rad or m, or not finite) raises :class:`TrackingDiverged`.
    """
    import warnings

    from scipy.integrate import solve_ivp

    rtol, atol = tolerances(robot, rtol, atol)
    T = check_duration(trajectory.duration if duration is None else duration)
    if samples is not None and not (isinstance(samples, int) and 2 <= samples <= MAX_SAMPLES):
        raise ValueError(f"samples must be an integer from 2 to {MAX_SAMPLES}, got {samples!r}")
    n = robot.dof
    q_start, qd_start, _ = trajectory(0.0)
    q_start = np.asarray(q_start if q0 is None else q0, dtype=float)
    qd_start = np.asarray(qd_start if qd0 is None else qd0, dtype=float)
    evaluations = 0
    bar = _progress(T) if progress else None

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        nonlocal evaluations
        evaluations += 1
        q, qd = np.ascontiguousarray(x[:n]), np.ascontiguousarray(x[n:])
        if not np.all(np.abs(x) <= DIVERGED):  # also NaN: not a singular GIM, a lost loop
            raise TrackingDiverged(
                f"the tracking diverged at t = {t:.4g} s (|q| or |qd| reached {np.abs(x).max():.3g}): "
                "the controller cannot follow this reference on this arm"
            )
        tau = np.ascontiguousarray(controller.torque(q, qd, trajectory(t)), dtype=float)
        if bar is not None and evaluations % 50 == 0:
            bar[0].update(bar[1], completed=min(t, T))
        return np.concatenate([qd, forward_dynamics(robot, q, qd, tau)])

    count = samples if samples is not None else max(201, int(SAMPLES_PER_SECOND * T) + 1)
    times = np.linspace(0.0, T, count)
    try:
        if bar is not None:
            bar[0].start()
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            # overflow on the way to a divergence is reported as such, not as NumPy's warnings
            warnings.simplefilter("ignore", RuntimeWarning)
            solution = solve_ivp(
                rhs, (0.0, T), np.concatenate([q_start, qd_start]), method="DOP853", t_eval=times, rtol=rtol,
                atol=atol,
            )
    finally:
        if bar is not None:
            bar[0].update(bar[1], completed=T)
            bar[0].stop()
    if not solution.success:
        reached = f"{solution.t[-1]:.4g}" if len(solution.t) else "0"
        raise TrackingDiverged(f"the integration stopped at t = {reached} s: {solution.message}")
    q, qd = solution.y[:n].T.copy(), solution.y[n:].T.copy()
    q_ref, _, _ = trajectory.sample(times)
    tau = np.array([controller.torque(q[k], qd[k], trajectory(t)) for k, t in enumerate(times)])
    return SimulationResult(robot, controller, trajectory, times, q, qd, q_ref, tau, evaluations)


def tolerances(robot, rtol: float | None = None, atol: float | None = None) -> tuple[float, float]:
    """The integrator's ``(rtol, atol)`` for ``robot``: those given, else the defaults for its kind.

    Example:
        >>> import dynsimp
        >>> tolerances(dynsimp.models.planar2r()), tolerances(dynsimp.models.fivebar())
        ((1e-10, 1e-12), (1e-08, 1e-10))
    """
    from ..loops import ClosedLoopRobot

    loop = isinstance(robot, ClosedLoopRobot)
    return (rtol if rtol is not None else LOOP_RTOL if loop else RTOL,
            atol if atol is not None else LOOP_ATOL if loop else ATOL)  # fmt: skip


def _progress(total: float):
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(stderr=True)
    bar = Progress(
        TextColumn("simulating"),
        BarColumn(),
        TextColumn("{task.completed:.2f} / {task.total:.2f} s"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
        disable=not console.is_terminal,
    )
    return bar, bar.add_task("simulate", total=total)


def simulate_discrete(
    robot: Robot,
    controller: Controller,
    trajectory: Trajectory,
    duration: float | None = None,
    conditions=None,
    plant: Robot | None = None,
) -> SimulationResult:
    """One run of :func:`dynsimp.control.sampled.simulate_sampled` (a discrete-time controller
    under ``conditions``; the plant ``plant``, default the arm) from the trajectory's start, as a
    :class:`SimulationResult` with the samples at the controller's ticks.

    Example:
        >>> import dynsimp
        >>> from dynsimp.control import make_controller, min_jerk
        >>> arm = dynsimp.models.planar2r()
        >>> run = simulate_discrete(arm, make_controller("computed-torque", arm), min_jerk([0, 0], [0.5, 0.5], 1.0))
        >>> len(run.t), bool(run.peak_error.max() < 1e-3)    # 1 kHz, zero-order hold: no longer exact
        (1001, True)
    """
    from .sampled import simulate_sampled

    T = float(trajectory.duration if duration is None else duration)
    q0, qd0, _ = trajectory(0.0)
    run = simulate_sampled(
        plant if plant is not None else robot, controller, trajectory, q0[None, :], qd0[None, :], T, conditions
    )
    return SimulationResult(
        robot, controller, trajectory, run.t, run.q[:, 0], run.qd[:, 0], run.q_ref[:, 0], run.tau[:, 0],
        4 * (len(run.t) - 1), run.saturated,
    )
