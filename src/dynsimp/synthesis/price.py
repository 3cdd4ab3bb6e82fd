"""What a design costs: mass, reflected inertia, gravity load and the torques of a fixed
reference motion, before and after.

The figures are measured with the engine on the original and on the modified robot:

- **total mass** (kg) of the moving links, and the mass the design adds (counterweights);
- **reflected inertia** of each joint: the range ``[min, max]`` of the diagonal GIM element
  ``i_jj`` over the same random configurations the verification uses
  (:func:`~dynsimp.synthesis.requirements.sample_configurations`, same seed and count), so
  ``after`` is one value twice when the design makes it constant;
- **largest gravity torque** ``max |g_j(q)|`` over those configurations (N m or N);
- **peak and RMS torque** of each joint along the :func:`reference_motion`, by the engine's
  inverse dynamics (:func:`dynsimp.core.dynamics.inverse_dynamics`, gravity included).

The reference motion moves every joint at once, from 10% to 90% of its range and back, each
half a minimum-jerk (quintic) profile of ``duration / 2`` (2 s in all by default); a joint with
no limits uses the sampler's default range (a full turn ``+-pi`` for revolute, ``+-1 m`` for
prismatic joints). Velocity and acceleration are zero at the start, the turn and the end.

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

from ..core.dynamics import gim, gravity_torques, inverse_dynamics
from ..loops.robot import ClosedLoopRobot
from ..model import Robot
from ..motion import joint_ranges, min_jerk_profile
from .requirements import sample_configurations, total_mass

#: Length of the reference motion (s): out and back.
REFERENCE_DURATION = 2.0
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

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])


def reference_motion(
    robot: Robot,
    duration: float = REFERENCE_DURATION,
    fraction: float = REFERENCE_FRACTION,
    samples: int = REFERENCE_SAMPLES,
) -> ReferenceMotion:
    """Every joint across ``fraction`` of its range and back in ``duration`` seconds.

    Each half is the minimum-jerk profile ``s(u) = 10u^3 - 15u^4 + 6u^5`` (``u`` the fraction
    of the half elapsed), so the motion starts and ends at rest and turns at rest.

    Example:
        >>> from dynsimp import models
        >>> motion = reference_motion(models.planar2r(), samples=5)
        >>> motion.t.tolist(), bool(np.allclose(motion.q[0], motion.q[-1]))
        ([0.0, 0.5, 1.0, 1.5, 2.0], True)
        >>> bool(np.allclose(motion.qd[[0, 2, 4]], 0.0))   # at rest at start, turn and end
        True
    """
    if duration <= 0 or not 0 < fraction <= 1 or samples < 3:
        raise ValueError("reference motion: need duration > 0, 0 < fraction <= 1 and at least 3 samples")
    ranges = joint_ranges(robot)
    centre, half_span = ranges.mean(axis=1), fraction * (ranges[:, 1] - ranges[:, 0]) / 2
    return sweep_motion(centre - half_span, 2 * half_span, duration, samples)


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


@dataclass(frozen=True)
class Price:
    """The price of a design; every pair is ``(before, after)``, ``after`` is ``None`` when
    there is no design. Per-joint arrays are in joint order 1..n."""

    total_mass: tuple[float, float | None]
    added_mass: float
    reflected_inertia: tuple[np.ndarray, np.ndarray | None]  # each (n, 2): [min, max] of i_jj
    max_gravity: tuple[float, float | None]
    duration: float
    peak_torque: tuple[np.ndarray, np.ndarray | None]
    rms_torque: tuple[np.ndarray, np.ndarray | None]
    torques: tuple[np.ndarray, np.ndarray | None]  # (k, n) along the reference motion
    motion: ReferenceMotion

    def to_dict(self) -> dict:
        """The ``"price"`` object of ``dynsimp simplify --json``."""

        def listed(pair):
            before, after = pair
            after = None if after is None else np.asarray(after).tolist()
            return {"before": np.asarray(before).tolist(), "after": after}

        return {
            "total_mass": list(self.total_mass),
            "added_mass": self.added_mass,
            "reflected_inertia": listed(self.reflected_inertia),
            "max_gravity": list(self.max_gravity),
            "reference_motion": {
                "duration": self.duration,
                "peak_torque": listed(self.peak_torque),
                "rms_torque": listed(self.rms_torque),
            },
        }


def _measure(robot, Q: np.ndarray, motion: ReferenceMotion, mass: float):
    diagonal = np.diagonal(gim(robot, Q), axis1=1, axis2=2)
    reflected = np.column_stack([diagonal.min(axis=0), diagonal.max(axis=0)])
    gravity = float(np.abs(gravity_torques(robot, Q)).max())
    tau = reference_torques(robot, motion)
    return (mass, reflected, gravity, tau, np.abs(tau).max(axis=0), np.sqrt(np.mean(tau**2, axis=0)))


def price_over(original, modified, Q: np.ndarray, motion: ReferenceMotion, added_mass: float, mass) -> Price:
    """The price of ``modified`` against ``original`` over the states ``Q`` and along ``motion``,
    through the public dynamics functions (a serial or a closed-loop arm); ``mass(robot)`` is an
    arm's total mass."""
    before = _measure(original, Q, motion, mass(original))
    after = _measure(modified, Q, motion, mass(modified)) if modified is not None else (None,) * 6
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
    )


def design_price(
    original: Robot,
    modified: Robot | None,
    added_mass: float = 0.0,
    configurations: int = 10_000,
    seed: int = 1,
) -> Price:
    """Measure the price of ``modified`` against ``original`` (see the module docstring).

    ``configurations`` and ``seed`` default to those of
    :func:`~dynsimp.synthesis.verify.verify`, so the ranges are over the verified states.
    """
    Q = sample_configurations(original, configurations, np.random.default_rng(seed))
    return price_over(original, modified, Q, reference_motion(original), added_mass, total_mass)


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
    """Write a PNG of every joint's torque along the reference motion, before and after.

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
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.grid(alpha=0.3)
        if j % columns == 0:
            ax.set_ylabel("torque (N m / N)")
        if j // columns == rows - 1:
            ax.set_xlabel("time (s)")
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title or f"reference motion ({price.duration:g} s), inverse dynamics with gravity", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

# --- Closed-loop arms -----------------------------------------------------------------------------
# The price of a closed-loop design: mass, reflected inertia of ``M_r``, gravity load and the
# torques of a reference motion of the actuated coordinates, before and after.
#
# The figures of :mod:`dynsimp.synthesis.price`, measured on the reduced dynamics:
#
# - **reflected inertia** of each actuated joint: the range ``[min, max]`` of the diagonal of
#   ``M_r`` over the assembled states the verification uses (:func:`verify_closed_loop`: same
#   sampler, seed and count, within ``spread`` of the reference);
# - **largest gravity torque** ``max |g_r|`` over those states;
# - **peak and RMS torque** of each actuated joint along the reference motion by the reduced
#   inverse dynamics ``tau_a = G^T ID_tree(q, G qd_a, G qdd_a + Gd qd_a)``. A closed-loop arm's
#   joint ranges are not its workspace (the loops close only on the reference's branch), so the
#   motion sweeps every actuated coordinate from ``reference - 0.8 spread`` to ``reference + 0.8
#   spread`` and back (minimum jerk, 2 s, :func:`dynsimp.synthesis.price.sweep_motion`), inside
#   the verified region.


def loop_reference_motion(robot: ClosedLoopRobot, spread: float) -> ReferenceMotion:
    """Every actuated coordinate from ``reference - 0.8 spread`` to ``+ 0.8 spread`` and back."""
    half_span = REFERENCE_FRACTION * spread
    return sweep_motion(robot.reference_actuated - half_span, np.full(robot.dof, 2 * half_span))


def closed_loop_price(
    original: ClosedLoopRobot,
    modified: ClosedLoopRobot | None,
    added_mass: float = 0.0,
    configurations: int = 10_000,
    seed: int = 1,
) -> Price:
    """Measure ``modified`` against ``original`` (see the comment above); the designs share
    the kinematics, so the same assembled states and motion serve both.

    Example:
        >>> from dynsimp import models
        >>> arm = models.fivebar()
        >>> cost = closed_loop_price(arm, arm, configurations=200)
        >>> cost.total_mass[0] == cost.total_mass[1], cost.reflected_inertia[0].shape
        (True, (2, 2))
    """
    from ..analysis.closed_loop import samples  # analysis sits below synthesis; imported on use

    Qa, spread = samples(original, configurations, seed=seed)
    motion = loop_reference_motion(original, spread)
    return price_over(original, modified, Qa, motion, added_mass, _tree_mass)


def _tree_mass(robot: ClosedLoopRobot) -> float:
    return float(sum(lk.inertial.mass for lk in robot.tree.links))
