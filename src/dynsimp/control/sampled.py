"""Control under real conditions: a discrete-time controller with a zero-order hold, torque
saturation, encoder quantization and measurement noise, and a plant that differs from the
controller's model; many start configurations simulated at once.

The controller runs every ``1 / rate`` seconds. At each tick it reads the measured position
(the true one rounded to the encoder step, plus Gaussian noise of standard deviation ``noise``,
seeded) and a velocity: the true one when the measurement is ideal, else the backward difference
of the last two measured positions (what a drive computes from an encoder). Its torque is
clipped to each joint's effort limit (``saturation``, where the model gives one) and held
constant until the next tick (zero-order hold); meanwhile the plant's forward dynamics is
integrated by classical fourth-order Runge-Kutta, ``substeps`` steps per tick. Under a constant
torque the plant is smooth within a tick, so at 1 kHz and ``ω = 20`` rad/s the integration error
per tick is of order ``(ω dt)^5``: far below the effects simulated.

Every state is an ``(S, n)`` array, one row per start configuration; the engine's dynamics and
the controllers take such batches, so 20 starts cost little more than one.

The plant (:func:`plant_with_error`) is the arm with a model error: ``payload=M[@x,y,z]`` adds a
point mass on the last link the controller does not know of; ``mass=±P%`` scales each link
(mass, first and second moments together, so it stays a physical body) by a factor drawn
uniformly in ``[1 - P/100, 1 + P/100]`` (seeded, the same factors for every arm of a run);
``mass=+P%`` or ``mass=-P%`` scales every link by ``1 ± P/100``.

Example:
    >>> import numpy as np, dynsimp
    >>> from dynsimp.control import make_controller
    >>> arm = dynsimp.models.planar2r()
    >>> law = make_controller("pd-gravity", arm)
    >>> start = np.zeros((2, 2)); target = start + 0.1
    >>> run = simulate_sampled(arm, law, step_reference(target), start, duration=1.0)
    >>> run.q.shape, bool(np.abs(run.q[-1] - target).max() < 1e-3)
    ((1001, 2, 2), True)
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.dynamics import forward_dynamics
from ..model import Robot
from .controllers import Controller

#: A joint position or rate (rad, m, rad/s, m/s) beyond which a closed loop has diverged.
DIVERGED = 1e6


class TrackingDiverged(RuntimeError):
    """The closed loop left every sensible state: the controller cannot track the reference."""

DEFAULT_RATE = 1000.0  # Hz
#: Reference ``t -> (q_d, qd_d, qdd_d)``, each broadcastable to ``(S, n)``.
Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Conditions:
    """What separates a simulation from the ideal loop (:func:`dynsimp.control.simulate`, a
    continuous-time controller). ``rate`` in Hz; ``noise`` the standard
    deviation of the position measurement (rad or m); ``encoder_bits`` the encoder resolution
    (a step of ``2π / 2^bits`` rad, or ``1 / 2^bits`` m for a prismatic joint); ``model_error``
    the texts of :func:`plant_with_error`."""

    rate: float = DEFAULT_RATE
    saturation: bool = True
    noise: float = 0.0
    encoder_bits: int | None = None
    model_error: tuple[str, ...] = ()
    seed: int = 0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"--rate must be a positive number of Hz, got {self.rate}")
        if not (math.isfinite(self.noise) and self.noise >= 0):
            raise ValueError(f"--noise must be a standard deviation >= 0, got {self.noise}")
        if self.encoder_bits is not None and not 1 <= self.encoder_bits <= 64:
            raise ValueError(f"--encoder-bits must be between 1 and 64, got {self.encoder_bits}")
        for text in self.model_error:
            parse_model_error(text)

    @property
    def ideal_measurement(self) -> bool:
        return self.noise == 0 and self.encoder_bits is None

    def to_dict(self) -> dict:
        return {
            "rate": self.rate,
            "saturation": self.saturation,
            "noise": self.noise,
            "encoder_bits": self.encoder_bits,
            "model_error": list(self.model_error),
            "seed": self.seed,
        }


_MASS = re.compile(r"^([+-]|±|\+-)?\s*(\d+(?:\.\d*)?|\.\d+)\s*%$")


def parse_model_error(text: str) -> tuple[str, object]:
    """``payload=M[@x,y,z]`` or ``mass=±P%`` / ``mass=+P%`` / ``mass=-P%`` as ``(kind, value)``.

    Example:
        >>> parse_model_error("payload=0.5")
        ('payload', Payload(mass=0.5, position=(0.0, 0.0, 0.0), low=None))
        >>> parse_model_error("mass=±10%"), parse_model_error("mass=-5%")
        (('mass', ('±', 0.1)), ('mass', ('-', 0.05)))
    """
    from ..synthesis.payload import Payload

    kind, sep, value = text.partition("=")
    kind, value = kind.strip(), value.strip()
    if not sep or kind not in ("payload", "mass"):
        raise ValueError(f"--model-error must be payload=MASS[@x,y,z] or mass=±P%, got {text!r}")
    if kind == "payload":
        try:
            return kind, Payload.parse(value)
        except ValueError as exc:
            raise ValueError(f"--model-error {text!r}: {str(exc).replace('--payload ', '')}") from None
    match = _MASS.match(value)
    if match is None:
        raise ValueError(f"--model-error mass must be ±P%, +P% or -P% (e.g. mass=±10%), got {value!r}")
    sign = {"+-": "±", None: "±"}.get(match.group(1), match.group(1))
    fraction = float(match.group(2)) / 100
    if fraction >= 1 and sign != "+":
        raise ValueError(f"--model-error mass: a change of {match.group(2)}% leaves no mass, got {value!r}")
    return kind, (sign, fraction)


def plant_with_error(robot: Robot, model_error=(), seed: int = 0) -> Robot:
    """The arm the controller drives when its model is ``robot`` (see the module docstring).

    Example:
        >>> import dynsimp
        >>> arm = dynsimp.models.planar2r()
        >>> heavier = plant_with_error(arm, ["mass=+10%", "payload=1"])
        >>> def mass(robot):
        ...     return float(sum(lk.inertial.mass for lk in robot.links))
        >>> round(mass(heavier) - 1.1 * mass(arm), 9)
        1.0
    """
    from ..model import Inertial
    from ..synthesis.payload import with_payload

    if model_error:
        from ..loops import refuse_closed_loop

        refuse_closed_loop(robot, "--model-error")
    plant = robot
    for text in model_error:
        kind, value = parse_model_error(text)
        if kind == "payload":
            plant = with_payload(plant, value.mass, value.position)
            continue
        sign, fraction = value
        if sign == "±":
            factors = 1 + np.random.default_rng(seed).uniform(-fraction, fraction, robot.dof)
        else:
            factors = np.full(robot.dof, 1 + fraction if sign == "+" else 1 - fraction)
        plant = plant.with_inertials(
            [
                Inertial(lk.inertial.mass * f, lk.inertial.com, tuple(v * f for v in lk.inertial.inertia))
                for lk, f in zip(plant.links, factors, strict=True)
            ]
        )
    return plant


def effort_vector(robot: Robot) -> np.ndarray:
    """Each joint's effort limit, ``inf`` where the model gives none (a closed-loop arm: its
    actuated joints')."""
    from .trajectory import actuated_joints

    return np.array(
        [j.limits.effort if j.limits.effort is not None and j.limits.effort > 0 else np.inf
         for j in actuated_joints(robot)]
    )


def encoder_steps(robot: Robot, bits: int | None) -> np.ndarray | None:
    """Each joint's measurement step for a ``bits``-bit encoder (``None``: exact)."""
    if bits is None:
        return None
    from .trajectory import actuated_joints

    return np.array([(2 * np.pi if j.is_revolute else 1.0) / 2.0**bits for j in actuated_joints(robot)])


@dataclass(frozen=True)
class SampledRun:
    """A batch of runs: times ``t (N,)`` (the controller's ticks and the end), true positions
    and rates ``q, qd (N, S, n)``, reference ``q_ref (N, S, n)``, applied torques
    ``tau (N, S, n)`` (the last one repeats the hold), and ``at_limit (N, S)``: whether some
    joint's commanded torque was clipped at that tick."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    at_limit: np.ndarray

    @property
    def error(self) -> np.ndarray:
        return self.q_ref - self.q

    @property
    def saturated(self) -> float:
        """Fraction of the control ticks, over all starts, at which a torque was clipped."""
        return float(self.at_limit[:-1].mean()) if len(self.t) > 1 else 0.0


def step_reference(target) -> Reference:
    """A constant reference at ``target`` (``(S, n)``: one per start), at rest."""
    target = np.asarray(target, dtype=float)
    zero = np.zeros_like(target)
    return lambda t: (target, zero, zero)


def simulate_sampled(
    plant: Robot,
    controller: Controller,
    reference: Reference,
    q0,
    qd0=None,
    duration: float = 1.0,
    conditions: Conditions | None = None,
    substeps: int = 1,
) -> SampledRun:
    """Run ``controller`` on ``plant`` from each row of ``q0`` (``(S, n)``) for ``duration``
    seconds under ``conditions`` (default: 1 kHz, saturation, ideal measurement). See the
    module docstring for what each tick does."""
    conditions = conditions or Conditions()
    rate = conditions.rate
    q = np.array(q0, dtype=float, ndmin=2)
    qd = np.zeros_like(q) if qd0 is None else np.broadcast_to(np.asarray(qd0, dtype=float), q.shape).copy()
    if not duration > 0:
        raise ValueError(f"the duration must be positive, got {duration}")
    dt = 1.0 / rate
    ticks = max(1, round(duration * rate))
    h = dt / substeps
    limit = effort_vector(plant) if conditions.saturation else np.full(plant.dof, np.inf)
    step = encoder_steps(plant, conditions.encoder_bits)
    rng = np.random.default_rng(conditions.seed)
    shape = (ticks + 1, *q.shape)
    Q, QD, REF, TAU = (np.empty(shape) for _ in range(4))
    at_limit = np.zeros((ticks + 1, q.shape[0]), dtype=bool)
    previous = None

    def measure(q: np.ndarray) -> np.ndarray:
        measured = q if step is None else np.round(q / step) * step
        if conditions.noise:
            measured = measured + rng.normal(0.0, conditions.noise, q.shape)
        return measured

    def accel(q, qd, tau):
        return forward_dynamics(plant, q, qd, tau)

    tau = np.zeros_like(q)
    for k in range(ticks + 1):
        t = k * dt
        q_ref, qd_ref, qdd_ref = (np.broadcast_to(x, q.shape) for x in reference(t))
        if conditions.ideal_measurement:
            q_meas, qd_meas = q, qd
        else:
            q_meas = measure(q)
            # the first tick has no previous reading: the true rate (the runs start at rest)
            qd_meas = qd if previous is None else (q_meas - previous) / dt
            previous = q_meas
        command = np.asarray(controller.torque(q_meas, qd_meas, (q_ref, qd_ref, qdd_ref)), dtype=float)
        command = np.broadcast_to(command, q.shape)
        tau = np.clip(command, -limit, limit)
        at_limit[k] = (np.abs(command) > limit).any(axis=1)
        Q[k], QD[k], REF[k], TAU[k] = q, qd, q_ref, tau
        if not ((np.abs(q) < DIVERGED).all() and (np.abs(qd) < DIVERGED).all()):  # NaN counts too
            raise TrackingDiverged(
                f"the tracking diverged at t = {t:.4g} s (|q| or |qd| beyond {DIVERGED:g}): the controller "
                "does not hold this arm on this reference"
            )
        if k == ticks:
            break
        for _ in range(substeps):  # classical RK4 under the held torque
            k1q, k1v = qd, accel(q, qd, tau)
            k2q, k2v = qd + 0.5 * h * k1v, accel(q + 0.5 * h * k1q, qd + 0.5 * h * k1v, tau)
            k3q, k3v = qd + 0.5 * h * k2v, accel(q + 0.5 * h * k2q, qd + 0.5 * h * k2v, tau)
            k4q, k4v = qd + h * k3v, accel(q + h * k3q, qd + h * k3v, tau)
            q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
            qd = qd + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    times = np.arange(ticks + 1) * dt
    return SampledRun(times, Q, QD, REF, TAU, at_limit)


@dataclass(frozen=True)
class StepMetrics:
    """Per start (the worst joint): settling time (s; ``inf`` when it never settles within the
    run), overshoot and the error left at the end (fractions of the step)."""

    settling_time: np.ndarray
    overshoot: np.ndarray
    final_error: np.ndarray

    def summary(self) -> dict:
        """Median and spread (max - min) over the starts, and the fraction that settled;
        ``null`` figures when no start settled."""
        settled = np.isfinite(self.settling_time)
        times = self.settling_time[settled]

        def stats(values: np.ndarray) -> dict:
            if not len(values):
                return {"median": None, "min": None, "max": None, "spread": None}
            low, high = float(values.min()), float(values.max())
            return {"median": float(np.median(values)), "min": low, "max": high, "spread": high - low}

        return {
            "settling_time": {**stats(times), "settled": float(settled.mean())},
            "overshoot": stats(self.overshoot),
            "final_error": stats(self.final_error),
        }


SETTLING_BAND = 0.02  # of the step


def step_metrics(run: SampledRun, step, band: float = SETTLING_BAND) -> StepMetrics:
    """Settling time and overshoot of a step response from each start.

    Joint ``j`` has settled at the first time after which ``|e_j| <= band |Δ_j|`` to the end
    of the run; it overshoots by ``max(0, max_t -e_j / Δ_j)`` (``e = q_d - q`` starts at
    ``Δ``, the step); its final error is ``|e_j(T) / Δ_j|``. A start's figure is its worst
    joint's; joints with ``Δ_j = 0`` are left out.

    Example:
        >>> t = np.linspace(0, 1, 101)
        >>> e = (1 + 20 * t) * np.exp(-20 * t)                 # critically damped, no overshoot
        >>> run = SampledRun(t, -e[:, None, None], 0 * e[:, None, None], 0 * e[:, None, None],
        ...                  0 * e[:, None, None], np.zeros((101, 1), bool))
        >>> m = step_metrics(run, [1.0])
        >>> float(m.settling_time[0]), float(m.overshoot[0])  # (1 + 20 t) e^(-20 t) = 0.02 near t = 0.29
        (0.3, 0.0)
    """
    step = np.asarray(step, dtype=float)
    moving = np.abs(step) > 0
    error = run.error[:, :, moving]  # (N, S, m)
    delta = step[moving]
    outside = np.abs(error) > band * np.abs(delta)
    last = np.where(outside.any(axis=0), len(run.t) - 1 - np.argmax(outside[::-1], axis=0), -1)  # (S, m)
    times = np.append(run.t, np.inf)
    settle = np.where(last == len(run.t) - 1, np.inf, times[last + 1])
    overshoot = np.maximum(0.0, (-error / delta).max(axis=0))
    final = np.abs(error[-1] / delta)
    return StepMetrics(settle.max(axis=1), overshoot.max(axis=1), final.max(axis=1))
