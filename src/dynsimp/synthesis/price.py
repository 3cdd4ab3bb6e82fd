"""What a design costs: mass, reflected inertia, gravity load and the torques of a fixed
reference motion, before and after.

The figures are measured with the engine on the original and on the modified robot:

- **total mass** (kg) of the moving links, and the mass the design adds (counterweights);
- **reflected inertia** of each joint: the range ``[min, max]`` of the diagonal GIM element
  ``i_jj`` over the same random configurations the verification uses
  (:func:`~dynsimp.synthesis.requirements.sample_configurations`, same seed and count), so
  ``after`` is one value twice when the design makes it constant;
- **largest gravity torque** ``max |g_j(q)|`` over those configurations (N m or N); for an arm
  with springs the largest static torque, gravity and springs together;
- **peak and RMS torque** of each joint along the :func:`reference_motion`, by the engine's
  inverse dynamics (:func:`dynsimp.core.dynamics.inverse_dynamics`, gravity included). The RMS
  is time-weighted: ``sqrt((1/T) ∫ tau² dt)``, the integral by the trapezoid rule over the
  samples;
- **peak torque / effort limit** of each joint (the model's ``effort``), and whether every joint
  stays within its limit (``within_limits``);
- **springs** (an arm with springs): each spring's peak tension, the load on its two attachments,
  and the spring force on each body and, for a serial arm, through each joint's bearing, over the
  sampled configurations and the reference motion (:mod:`dynsimp.synthesis.spring_loads`);
- **payload capacity**: the largest point mass at the tip (the last link's frame origin, or the
  ``--payload`` position) the arm can carry along the reference motion with every joint within
  its effort limit (see :func:`payload_capacity`), and the peak and RMS torque ratios
  (after / before) that say how the motors' size changes.

The reference motion moves every joint at once, from 10% to 90% of its range and back, each
half a minimum-jerk (quintic) profile of ``duration / 2``; a joint with no limits uses the
sampler's default range (a full turn ``+-pi`` for revolute, ``+-1 m`` for prismatic joints).
Velocity and acceleration are zero at the start, the turn and the end. Its duration is the
shortest that keeps every joint within its velocity limit (the model's ``velocity``, or
``max_speed``) and acceleration limit (``max_accel``; URDF and the model files have none): the
minimum-jerk half of stroke ``S`` in time ``h`` peaks at ``15 S / (8 h)`` in speed and at
``10 S / (sqrt(3) h²)`` in acceleration. Without any limit it is 2 s.

Example:
    >>> from dynsimp import models
    >>> arm = models.planar2r()
    >>> cost = design_price(arm, arm, configurations=200)
    >>> cost.total_mass[0] == cost.total_mass[1], len(cost.peak_torque[0])
    (True, 2)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.dynamics import gim, inverse_dynamics, static_torques
from ..loops.robot import ClosedLoopRobot
from ..model import Robot
from ..motion import joint_ranges, min_jerk_profile
from .payload import with_payload
from .requirements import sample_configurations, total_mass

#: Length of the reference motion (s), out and back, for an arm without velocity limits.
REFERENCE_DURATION = 2.0
#: Peak speed and peak acceleration of the minimum-jerk profile s(u), in units of the stroke
#: per unit time: s'(1/2) = 15/8, and |s''| peaks at u = (3 -+ sqrt 3)/6 with 10/sqrt(3).
MIN_JERK_PEAK_SPEED = 15.0 / 8.0
MIN_JERK_PEAK_ACCEL = 10.0 / np.sqrt(3.0)
#: Fraction of each joint's range the reference motion sweeps (centred in the range).
REFERENCE_FRACTION = 0.8
#: Time samples of the reference motion (the peak is taken over these).
REFERENCE_SAMPLES = 401


@dataclass(frozen=True)
class ReferenceMotion:
    """Sampled joint trajectory: times ``t (k,)`` and ``q, qd, qdd (k, n)``."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    #: the velocity and acceleration limit each joint was kept within (``None``: none)
    speed_limit: tuple = ()
    accel_limit: tuple = ()

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def peak_speed(self) -> np.ndarray:
        """Each joint's largest ``|qd|`` over the samples."""
        return np.abs(self.qd).max(axis=0)


def _per_joint(value, n: int, name: str) -> list[float | None]:
    """A scalar (every joint) or ``n`` values, each positive or ``None``."""
    if value is None:
        return [None] * n
    values = [value] * n if np.isscalar(value) else list(value)
    if len(values) != n:
        raise ValueError(f"{name}: give one value or one per joint ({n}), got {len(values)}")
    for v in values:
        if v is not None and not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be positive, got {v}")
    return [None if v is None else float(v) for v in values]


def driven_joints(robot) -> tuple:
    """The joints the reference motion drives and whose limits count: a serial arm's joints, a
    closed-loop arm's actuated joints (in coordinate order).

    Example:
        >>> from dynsimp import models
        >>> [j.name for j in driven_joints(models.fivebar())]
        ['motor1', 'motor2']
    """
    if isinstance(robot, ClosedLoopRobot):
        return tuple(robot.tree.joints[k] for k in robot.active_index)
    return tuple(robot.joints)


def motion_limits(robot, max_speed=None, max_accel=None) -> tuple[list, list]:
    """Each joint's velocity and acceleration limit for the reference motion: ``max_speed`` /
    ``max_accel`` (one value for every joint, or one per joint) where given, else the model's
    velocity limit (and no acceleration limit: the model has none). A closed-loop arm: its
    actuated joints (:func:`driven_joints`).

    Example:
        >>> from dynsimp import models
        >>> motion_limits(models.saha3())
        ([2.0, 2.0, 2.0], [None, None, None])
        >>> motion_limits(models.saha3(), max_speed=1.0, max_accel=[5, None, 5])[1]
        [5.0, None, 5.0]
    """
    joints = driven_joints(robot)
    n = len(joints)
    speeds = _per_joint(max_speed, n, "max joint speed")
    accels = _per_joint(max_accel, n, "max joint acceleration")
    for k, joint in enumerate(joints):
        velocity = joint.limits.velocity
        if speeds[k] is None and velocity is not None and velocity > 0:
            speeds[k] = float(velocity)
    return speeds, accels


def limited_duration(strokes, speed_limit, accel_limit) -> float | None:
    """The shortest out-and-back minimum-jerk duration (s) that keeps each coordinate, moving
    by ``strokes``, within its limits; ``None`` when no coordinate has a limit.

    Example:
        >>> limited_duration([4.0], [2.0], [None])   # 2 x 15/8 x 4 / 2
        7.5
    """
    halves = []
    for stroke, v, a in zip(np.abs(np.asarray(strokes, dtype=float)), speed_limit, accel_limit, strict=True):
        if v is not None:
            halves.append(MIN_JERK_PEAK_SPEED * stroke / v)
        if a is not None:
            halves.append(float(np.sqrt(MIN_JERK_PEAK_ACCEL * stroke / a)))
    if not halves:
        return None
    return float(2.0 * max(max(halves), 1e-9))


def reference_motion(
    robot: Robot,
    duration: float | None = None,
    fraction: float = REFERENCE_FRACTION,
    samples: int = REFERENCE_SAMPLES,
    max_speed=None,
    max_accel=None,
) -> ReferenceMotion:
    """Every joint across ``fraction`` of its range and back, within the arm's limits.

    Each half is the minimum-jerk profile ``s(u) = 10u^3 - 15u^4 + 6u^5`` (``u`` the fraction
    of the half elapsed), so the motion starts and ends at rest and turns at rest. Its duration
    is the shortest within the limits of :func:`motion_limits` (module docstring), 2 s when
    there are none, or ``duration`` when given.

    Example:
        >>> from dynsimp import models
        >>> motion = reference_motion(models.puma560(), samples=5)   # no velocity limits: 2 s
        >>> motion.t.tolist(), bool(np.allclose(motion.q[0], motion.q[-1]))
        ([0.0, 0.5, 1.0, 1.5, 2.0], True)
        >>> bool(np.allclose(motion.qd[[0, 2, 4]], 0.0))   # at rest at start, turn and end
        True
        >>> saha = reference_motion(models.saha3())             # 2 rad/s on every joint
        >>> round(saha.duration, 3), round(float(saha.peak_speed.max()), 6)
        (8.901, 2.0)
    """
    if (duration is not None and duration <= 0) or not 0 < fraction <= 1 or samples < 3:
        raise ValueError("reference motion: need duration > 0, 0 < fraction <= 1 and at least 3 samples")
    ranges = joint_ranges(robot)
    centre, half_span = ranges.mean(axis=1), fraction * (ranges[:, 1] - ranges[:, 0]) / 2
    speeds, accels = motion_limits(robot, max_speed, max_accel)
    if duration is None:
        duration = limited_duration(2 * half_span, speeds, accels) or REFERENCE_DURATION
    motion = sweep_motion(centre - half_span, 2 * half_span, duration, samples)
    return ReferenceMotion(motion.t, motion.q, motion.qd, motion.qdd, tuple(speeds), tuple(accels))


def sweep_motion(
    start, stroke, duration: float = REFERENCE_DURATION, samples: int = REFERENCE_SAMPLES
) -> ReferenceMotion:
    """From ``start`` by ``stroke`` (per coordinate) and back in ``duration`` seconds, each half a
    minimum-jerk profile (the motion of :func:`reference_motion`; closed-loop arms sweep their
    actuated coordinates around the reference with it).

    Example:
        >>> sweep_motion(np.array([0.0]), np.array([1.0]), samples=3).q.ravel().tolist()
        [0.0, 1.0, 0.0]
    """
    start, stroke = np.asarray(start, dtype=float), np.asarray(stroke, dtype=float)
    t = np.linspace(0.0, duration, samples)
    half = duration / 2
    outward = t <= half
    u = np.where(outward, t / half, (t - half) / half)
    s, ds, dds = min_jerk_profile(u)
    ds, dds = ds / half, dds / half**2
    sign = np.where(outward, 1.0, -1.0)
    position = np.where(outward, s, 1.0 - s)  # fraction of the stroke covered
    q = start + np.outer(position, stroke)
    qd = np.outer(sign * ds, stroke)
    qdd = np.outer(sign * dds, stroke)
    return ReferenceMotion(t, q, qd, qdd)


def reference_torques(robot: Robot, motion: ReferenceMotion | None = None) -> np.ndarray:
    """Joint torques ``(k, n)`` along ``motion`` (default: :func:`reference_motion`), by the
    engine's inverse dynamics with gravity.

    Example:
        >>> from dynsimp import models
        >>> reference_torques(models.planar2r()).shape
        (401, 2)
    """
    motion = motion if motion is not None else reference_motion(robot)
    return inverse_dynamics(robot, motion.q, motion.qd, motion.qdd)


def time_rms(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Time-weighted RMS of each column of ``values (k, n)`` sampled at times ``t (k,)``:
    ``sqrt((1/T) ∫ v² dt)`` with the integral by the trapezoid rule.

    Example:
        >>> t = np.array([0.0, 1.0, 3.0])           # uneven samples: weighted by time
        >>> float(time_rms(t, np.array([[0.0], [2.0], [2.0]]))[0] ** 2)   # (2 + 8) / 3
        3.3333333333333335
    """
    integral = np.trapezoid(np.asarray(values, dtype=float) ** 2, t, axis=0)
    return np.sqrt(integral / float(t[-1] - t[0]))


def payload_capacity(torques: np.ndarray, unit_torques: np.ndarray, effort) -> float | None:
    """The largest payload mass ``mu >= 0`` with ``|tau + mu d| <= E`` at every sample and joint.

    Inverse dynamics is linear in the barycentric parameters, and a point mass ``mu`` adds
    ``mu`` times fixed parameters to the last link, so along a fixed motion the torques are
    affine in ``mu``: ``tau(mu) = tau + mu d`` with ``d = tau(1 kg) - tau(0)`` (``unit_torques``).
    Each sample and joint with a limit ``E`` allows ``mu <= (E - tau) / d`` when ``d > 0`` and
    ``mu <= (E + tau) / |d|`` when ``d < 0``; ``|tau + mu d|`` is convex in ``mu``, so with
    the unloaded arm within its limits every mass up to the smallest bound is within them too.
    Returns ``None`` when no joint has a limit or the unloaded arm already exceeds one, and
    ``inf`` when the payload changes no limited torque.

    Example:
        >>> tau, d = np.array([[1.0], [-2.0]]), np.array([[0.5], [1.0]])
        >>> payload_capacity(tau, d, [3.0])        # 1 + 0.5 mu <= 3 and -2 + mu <= 3
        4.0
    """
    limits = np.array([np.inf if e is None else float(e) for e in effort])
    limited = np.isfinite(limits)
    if not limited.any():
        return None
    tau, d, E = torques[:, limited], unit_torques[:, limited], limits[limited]
    if (np.abs(tau) > E).any():
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(d > 0, (E - tau) / d, np.where(d < 0, (E + tau) / -d, np.inf))
    return float(bound.min())


@dataclass(frozen=True)
class Price:
    """The price of a design; every pair is ``(before, after)``, ``after`` is ``None`` when
    there is no design. Per-joint arrays are in joint order 1..n; ``effort_limit`` holds
    ``None`` for a joint without one, and the payload figures are ``None`` when they do not
    apply (no effort limit, or an arm over its limits unloaded)."""

    total_mass: tuple[float, float | None]
    added_mass: float
    reflected_inertia: tuple[np.ndarray, np.ndarray | None]  # each (n, 2): [min, max] of i_jj
    max_gravity: tuple[float, float | None]
    duration: float
    peak_torque: tuple[np.ndarray, np.ndarray | None]
    rms_torque: tuple[np.ndarray, np.ndarray | None]  # time-weighted (trapezoid rule)
    torques: tuple[np.ndarray, np.ndarray | None]  # (k, n) along the reference motion
    motion: ReferenceMotion
    effort_limit: tuple = ()
    payload_capacity: tuple[float | None, float | None] = (None, None)
    payload_position: tuple[float, float, float] | None = None
    #: the springs' peak loads (:class:`~dynsimp.synthesis.spring_loads.SpringLoads`), ``None``: no springs
    springs: tuple = (None, None)

    def peak_to_limit(self, which: int) -> list[float | None] | None:
        """Peak torque / effort limit per joint (``which`` 0: before, 1: after)."""
        peak = self.peak_torque[which]
        if peak is None:
            return None
        return [None if e is None else float(p / e) for p, e in zip(peak, self.effort_limit, strict=True)]

    def within_limits(self, which: int) -> bool | None:
        """Whether every joint with an effort limit stays within it (``None``: no limits, or
        no design)."""
        ratios = self.peak_to_limit(which)
        if ratios is None or all(r is None for r in ratios):
            return None
        return all(r is None or r <= 1.0 for r in ratios)

    def torque_ratio(self, kind: str) -> list[float | None] | None:
        """After / before per joint of the ``"peak"`` or ``"rms"`` torque (``None`` without a
        design, or where the original's is zero): the motor-size change."""
        before, after = self.peak_torque if kind == "peak" else self.rms_torque
        if after is None:
            return None
        return [float(a / b) if b > 0 else None for a, b in zip(after, before, strict=True)]

    def to_dict(self) -> dict:
        """The ``"price"`` object of ``dynsimp simplify --json``."""

        def listed(pair):
            before, after = pair
            after = None if after is None else np.asarray(after).tolist()
            return {"before": np.asarray(before).tolist(), "after": after}

        def finite(value):
            return None if value is None or not np.isfinite(value) else float(value)

        motion = self.motion
        return {
            "total_mass": list(self.total_mass),
            "added_mass": self.added_mass,
            "reflected_inertia": listed(self.reflected_inertia),
            "max_gravity": list(self.max_gravity),
            "reference_motion": {
                "duration": self.duration,
                "peak_speed": motion.peak_speed.tolist(),
                "speed_limit": list(motion.speed_limit) or None,
                "accel_limit": list(motion.accel_limit) or None,
                "peak_torque": listed(self.peak_torque),
                "rms_torque": listed(self.rms_torque),
            },
            "effort_limit": list(self.effort_limit),
            "peak_to_limit": {"before": self.peak_to_limit(0), "after": self.peak_to_limit(1)},
            "within_limits": {"before": self.within_limits(0), "after": self.within_limits(1)},
            "payload_capacity": {
                "before": finite(self.payload_capacity[0]),
                "after": finite(self.payload_capacity[1]),
                "position": None if self.payload_position is None else list(self.payload_position),
            },
            "torque_ratio": {"peak": self.torque_ratio("peak"), "rms": self.torque_ratio("rms")},
            "springs": {"before": None if self.springs[0] is None else self.springs[0].to_dict(),
                        "after": None if self.springs[1] is None else self.springs[1].to_dict()},
        }


def _measure(robot, Q: np.ndarray, motion: ReferenceMotion, mass: float, effort, position):
    diagonal = np.diagonal(gim(robot, Q), axis1=1, axis2=2)
    reflected = np.column_stack([diagonal.min(axis=0), diagonal.max(axis=0)])
    gravity = float(np.abs(static_torques(robot, Q)).max())  # with springs: gravity + springs
    tau = reference_torques(robot, motion)
    capacity = None
    if position is not None:
        unit = reference_torques(with_payload(robot, 1.0, position), motion) - tau
        capacity = payload_capacity(tau, unit, effort)
    return (mass, reflected, gravity, tau, np.abs(tau).max(axis=0), time_rms(motion.t, tau), capacity)


def price_over(
    original, modified, Q: np.ndarray, motion: ReferenceMotion, added_mass: float, mass, effort=None, position=None
) -> Price:
    """The price of ``modified`` against ``original`` over the states ``Q`` and along ``motion``,
    through the public dynamics functions (a serial or a closed-loop arm); ``mass(robot)`` is an
    arm's total mass, ``effort`` the effort limit per joint (``None``: none), ``position`` where
    on the last link the payload capacity is measured (``None``: not measured)."""
    effort = tuple(effort) if effort is not None else (None,) * len(motion.q[0])
    before = _measure(original, Q, motion, mass(original), effort, position)
    after = _measure(modified, Q, motion, mass(modified), effort, position) if modified is not None else (None,) * 7
    return Price(
        total_mass=(before[0], after[0]),
        added_mass=float(added_mass),
        reflected_inertia=(before[1], after[1]),
        max_gravity=(before[2], after[2]),
        duration=motion.duration,
        peak_torque=(before[4], after[4]),
        rms_torque=(before[5], after[5]),
        torques=(before[3], after[3]),
        motion=motion,
        effort_limit=effort,
        payload_capacity=(before[6], after[6]),
        payload_position=None if position is None else tuple(float(v) for v in position),
        springs=(_springs(original, Q, motion), None if modified is None else _springs(modified, Q, motion)),
    )


def _springs(robot, Q: np.ndarray, motion: ReferenceMotion):
    """The springs' peak loads over the states and the reference motion (``None``: no springs)."""
    from .spring_loads import spring_loads

    return spring_loads(robot, np.vstack([Q, motion.q])) if robot.springs else None


def effort_limits(robot) -> tuple[float | None, ...]:
    """Each joint's effort limit (N m or N), ``None`` where the model gives none (or zero); a
    closed-loop arm's actuated joints (:func:`driven_joints`).

    Example:
        >>> from dynsimp import models
        >>> effort_limits(models.saha3())
        (60.0, 60.0, 30.0)
    """
    return tuple(
        float(j.limits.effort) if j.limits.effort is not None and j.limits.effort > 0 else None
        for j in driven_joints(robot)
    )


def design_price(
    original: Robot,
    modified: Robot | None,
    added_mass: float = 0.0,
    configurations: int = 10_000,
    seed: int = 1,
    max_speed=None,
    max_accel=None,
    payload_position=(0.0, 0.0, 0.0),
) -> Price:
    """Measure the price of ``modified`` against ``original`` (see the module docstring).

    ``configurations`` and ``seed`` default to those of
    :func:`~dynsimp.synthesis.verify.verify`, so the ranges are over the verified states;
    ``max_speed`` and ``max_accel`` override the reference motion's limits
    (:func:`motion_limits`); the payload capacity is that of a point mass at
    ``payload_position`` in the last link's frame.
    """
    Q = sample_configurations(original, configurations, np.random.default_rng(seed))
    motion = reference_motion(original, max_speed=max_speed, max_accel=max_accel)
    return price_over(
        original, modified, Q, motion, added_mass, total_mass, effort_limits(original), payload_position
    )


def price_figure_path(design_path) -> Path:
    """Where the torque figure of a design written to ``design_path`` goes: beside it,
    ``<stem>-torques.png``.

    Example:
        >>> price_figure_path("out/saha3-invariant.urdf").as_posix()
        'out/saha3-invariant-torques.png'
    """
    design_path = Path(design_path)
    return design_path.with_name(f"{design_path.stem}-torques.png")


def plot_reference_torques(price: Price, path, title: str = "") -> None:
    """Write a PNG of every joint's torque along the reference motion, before and after
    (atomically, replacing a file there; see :func:`reference_torques_png`).

    Example:
        >>> import tempfile, pathlib
        >>> from dynsimp import models
        >>> arm = models.planar2r()
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     png = pathlib.Path(tmp) / "torques.png"
        ...     plot_reference_torques(design_price(arm, arm, configurations=50), png)
        ...     png.stat().st_size > 0
        True
    """
    from ..io.outputs import write_output

    write_output(path, reference_torques_png(price, title), force=True)


def reference_torques_png(price: Price, title: str = "") -> bytes:
    """The PNG of :func:`plot_reference_torques`, made in memory.

    Example:
        >>> from dynsimp import models
        >>> arm = models.planar2r()
        >>> reference_torques_png(design_price(arm, arm, configurations=50))[:4]
        b'\\x89PNG'
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    before, after = price.torques
    n = before.shape[1]
    columns = min(n, 3)
    rows = -(-n // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 2.8 * rows), squeeze=False, sharex=True)
    t = price.motion.t
    for j in range(rows * columns):
        ax = axes[j // columns][j % columns]
        if j >= n:
            ax.set_visible(False)
            continue
        ax.plot(t, before[:, j], color="0.45", label="before")
        if after is not None:
            ax.plot(t, after[:, j], color="tab:blue", label="after")
        limit = price.effort_limit[j] if j < len(price.effort_limit) else None
        if limit is not None:  # the effort limit, where the curves can reach it
            top = max(np.abs(before[:, j]).max(), 0.0 if after is None else np.abs(after[:, j]).max())
            if top >= 0.5 * limit:
                for sign in (1, -1):
                    ax.axhline(sign * limit, color="tab:red", linestyle="--", linewidth=0.8)
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.grid(alpha=0.3)
        if j % columns == 0:
            ax.set_ylabel("torque (N m / N)")
        if j // columns == rows - 1:
            ax.set_xlabel("time (s)")
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title or f"reference motion ({price.duration:g} s), inverse dynamics with gravity", fontsize=10)
    fig.tight_layout()
    from ..io.outputs import figure_bytes

    try:
        return figure_bytes(fig, format="png", dpi=110)
    finally:
        plt.close(fig)

# --- Closed-loop arms -----------------------------------------------------------------------------
# The price of a closed-loop design: the figures above, measured on the reduced dynamics.
#
# - **reflected inertia** of each actuated joint: the range ``[min, max]`` of the diagonal of
#   ``M_r`` over the assembled states the verification uses (:func:`verify_closed_loop`: same
#   sampler, seed and count, within ``spread`` of the reference);
# - **largest gravity torque** ``max |g_r|`` over those states (with springs: ``G^T (g + dV/dq)``);
# - **peak and RMS torque** (time-weighted) of each actuated joint along the reference motion by
#   the reduced inverse dynamics ``tau_a = G^T ID_tree(q, G qd_a, G qdd_a + Gd qd_a)``, against
#   the actuated joints' effort limits; **payload capacity**: a point mass on the tree's last
#   link (where ``--payload`` puts it), the same affine bound as for a serial arm (the reduced
#   torques are linear in the tree's parameters too). A closed-loop arm's joint ranges are not
#   its workspace (the loops close only on the reference's branch), so the motion sweeps every
#   actuated coordinate from ``reference - 0.8 spread`` to ``reference + 0.8 spread`` and back
#   (minimum jerk, :func:`dynsimp.synthesis.price.sweep_motion`), inside the verified region, in
#   the shortest time within the actuated joints' velocity (and acceleration) limits, 2 s
#   without limits (:func:`limited_duration`).


def loop_reference_motion(robot: ClosedLoopRobot, spread: float, max_speed=None, max_accel=None) -> ReferenceMotion:
    """Every actuated coordinate from ``reference - 0.8 spread`` to ``+ 0.8 spread`` and back,
    within the actuated joints' limits (:func:`motion_limits`; ``max_speed``, ``max_accel``
    override them).

    Example:
        >>> from dynsimp import models
        >>> motion = loop_reference_motion(models.fivebar(), 0.5)   # 0.8 rad strokes at 4 rad/s
        >>> round(motion.duration, 6), round(float(motion.peak_speed.max()), 6)   # 2 x 15/8 x 0.8 / 4
        (0.75, 4.0)
    """
    half_span = REFERENCE_FRACTION * spread
    strokes = np.full(robot.dof, 2 * half_span)
    speeds, accels = motion_limits(robot, max_speed, max_accel)
    duration = limited_duration(strokes, speeds, accels) or REFERENCE_DURATION
    motion = sweep_motion(robot.reference_actuated - half_span, strokes, duration)
    return ReferenceMotion(motion.t, motion.q, motion.qd, motion.qdd, tuple(speeds), tuple(accels))


def closed_loop_price(
    original: ClosedLoopRobot,
    modified: ClosedLoopRobot | None,
    added_mass: float = 0.0,
    configurations: int = 10_000,
    seed: int = 1,
    max_speed=None,
    max_accel=None,
    payload_position=(0.0, 0.0, 0.0),
) -> Price:
    """Measure ``modified`` against ``original`` (see the comment above); the designs share
    the kinematics, so the same assembled states and motion serve both. ``payload_position``:
    where on the tree's last link (its frame) the payload capacity is measured.

    Example:
        >>> from dynsimp import models
        >>> arm = models.fivebar()
        >>> cost = closed_loop_price(arm, arm, configurations=200)
        >>> cost.total_mass[0] == cost.total_mass[1], cost.reflected_inertia[0].shape, cost.effort_limit
        (True, (2, 2), (60.0, 40.0))
    """
    from ..analysis.closed_loop import samples  # analysis sits below synthesis; imported on use

    Qa, spread = samples(original, configurations, seed=seed)
    motion = loop_reference_motion(original, spread, max_speed, max_accel)
    return price_over(
        original, modified, Qa, motion, added_mass, _tree_mass, effort_limits(original), payload_position
    )


def _tree_mass(robot: ClosedLoopRobot) -> float:
    return float(sum(lk.inertial.mass for lk in robot.tree.links))
