"""Reference motions for the closed loop: a minimum-jerk move (the default) or a CSV file.

A :class:`Trajectory` gives the desired joint positions, rates and accelerations at any time
``t``; after its last time it holds the last position at rest.

The minimum-jerk move from ``q0`` to ``q1`` in time ``T`` minimises ``∫ (d³q/dt³)² dt`` with rest
at both ends (zero rate and acceleration). Its Euler-Lagrange equation ``d⁶q/dt⁶ = 0`` makes it a
quintic, and the six boundary conditions fix it as ``q0 + (q1 - q0) s(τ)``, ``τ = t/T``, with
``s(τ) = 10τ³ - 15τ⁴ + 6τ⁵`` (``s(0) = 0``, ``s(1) = 1``, ``s'`` and ``s''`` zero at both ends).

CSV format (one header line, then one row per time sample, comma-separated)::

    t,q1,q2,q3          # or the joint names instead of q1..qn, in the arm's joint order
    0.0,0.0,0.1,0.2
    0.5,0.1,0.2,0.3
    ...

``t`` in seconds, starting at 0 and strictly increasing; one position column per joint (rad or
m). Lines starting with ``#`` and blank lines are skipped. Rates and accelerations come from a
cubic spline through the samples with zero end rates (``bc_type="clamped"``), so the reference
starts and ends at rest and its acceleration is continuous. Anything else (a missing or extra
column, a value that is not a finite decimal number (``0_1``, ``nan``, ``0x1``), a last time
beyond :data:`MAX_DURATION`, a time that does not increase, a position outside
the joint's limits) is a :class:`~dynsimp.model.ModelError` naming the file, the line and the
field.

Example:
    >>> import dynsimp
    >>> from dynsimp.control.trajectory import min_jerk
    >>> ref = min_jerk([0.0, 0.0], [1.0, -2.0], duration=2.0)
    >>> q, qd, qdd = ref(1.0)          # half-way: half the move, the peak rate 15/8 * Δq / T
    >>> q.tolist(), qd.tolist()
    ([0.5, -1.0], [0.9375, -1.875])
"""

from __future__ import annotations

import csv
import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..io.strict import strict_number
from ..model import ModelError, Robot
from ..motion import joint_range, joint_ranges, min_jerk_profile

State = tuple[np.ndarray, np.ndarray, np.ndarray]

#: Longest run (s). Ten simulated minutes take seconds to minutes to integrate; beyond, a typo
#: (``1e5``) would run for hours and hold gigabytes of samples.
MAX_DURATION = 600.0
#: Shortest run (s): below a millisecond the reference's accelerations (``Δq / T²``) overflow.
MIN_DURATION = 1e-3


@dataclass(frozen=True)
class Trajectory:
    """A reference motion: ``trajectory(t) -> (q, qd, qdd)``, each ``(n,)``.

    ``name`` is what reports call it (``"min-jerk"`` or the CSV path), ``duration`` its length (s).
    """

    name: str
    duration: float
    evaluate: Callable[[float], State]

    def __call__(self, t: float) -> State:
        t = float(t)
        if t <= self.duration:
            return self.evaluate(max(t, 0.0))
        q, qd, _ = self.evaluate(self.duration)  # after the end: at rest where it ended
        return q, np.zeros_like(qd), np.zeros_like(qd)

    def sample(self, times) -> State:
        """Positions, rates and accelerations at each of ``times``: three ``(N, n)`` arrays."""
        states = [self(t) for t in np.asarray(times, dtype=float)]
        return tuple(np.array([s[i] for s in states]) for i in range(3))


def min_jerk(q0, q1, duration: float) -> Trajectory:
    """The minimum-jerk move from rest at ``q0`` to rest at ``q1`` in ``duration`` seconds."""
    start, delta = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float) - np.asarray(q0, dtype=float)
    T = float(duration)
    if not T > 0:
        raise ValueError(f"the duration must be positive, got {duration}")

    def evaluate(t: float) -> State:
        shape, rate, accel = min_jerk_profile(t / T)
        return start + delta * shape, delta * rate / T, delta * accel / T**2

    return Trajectory("min-jerk", T, evaluate)


def hold(q, duration: float, name: str = "hold") -> Trajectory:
    """A constant reference (a step when the arm starts elsewhere)."""
    target = np.asarray(q, dtype=float)
    zero = np.zeros_like(target)
    return Trajectory(name, float(duration), lambda t: (target.copy(), zero.copy(), zero.copy()))


def actuated_joints(robot) -> list:
    """The joints the controller drives: a serial arm's joints, a closed-loop arm's actuated
    tree joints (in the order of its actuated coordinates).

    Example:
        >>> import dynsimp
        >>> [j.name for j in actuated_joints(dynsimp.models.fivebar())]
        ['motor1', 'motor2']
    """
    from ..loops import ClosedLoopRobot

    if isinstance(robot, ClosedLoopRobot):
        return [robot.tree.joints[int(k)] for k in robot.active_index]
    return list(robot.joints)


def default_motion(robot: Robot, duration: float) -> Trajectory:
    """The default reference: a minimum-jerk move of every joint from a quarter to three quarters
    of its range (half the range, centred), so that the arm crosses its workspace. A closed-loop
    arm moves its actuated coordinates from ``-s/2`` to ``+s/2`` about the reference, ``s`` the
    spread within which its analysis samples assembled states
    (:func:`dynsimp.analysis.closed_loop.samples`): the whole move stays on the reference's
    assembly branch, where the reduced dynamics are defined.

    Example:
        >>> import dynsimp
        >>> ref = default_motion(dynsimp.models.planar2r(), 1.0)
        >>> ref.name, ref.duration
        ('min-jerk', 1.0)
    """
    from ..loops import ClosedLoopRobot

    if isinstance(robot, ClosedLoopRobot):
        from ..analysis.closed_loop import samples

        _, spread = samples(robot, 64)
        reference = robot.reference_actuated
        return min_jerk(reference - spread / 2, reference + spread / 2, duration)
    low, high = joint_ranges(robot).T
    return min_jerk(low + 0.25 * (high - low), low + 0.75 * (high - low), duration)


def load_csv(path, robot: Robot) -> Trajectory:
    """A reference read from a CSV file (format in the module docstring)."""
    from scipy.interpolate import CubicSpline

    file = str(path)
    names = [f"q{k}" for k in range(1, robot.dof + 1)]
    joints = actuated_joints(robot)
    joint_names = [j.name for j in joints]
    from ..io.strict import decode_yaml, read_bytes

    # a regular file of at most 32 MiB (a FIFO or /dev/zero is refused at once), UTF-8 or with a BOM
    text = decode_yaml(read_bytes(path, what=" the trajectory"), file=file)
    rows = [
        (number, row)
        for number, row in enumerate(csv.reader(text.splitlines()), start=1)
        if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")
    ]
    if not rows:
        raise ModelError("the trajectory file is empty; expected a header line t,q1,...,qn", file=file)
    header_line, header = rows[0]
    header = [c.strip() for c in header]
    if header not in (["t", *names], ["t", *joint_names]):
        raise ModelError(
            f"line {header_line}: the header must be t,{','.join(names)} (or t and the joint names "
            f"{','.join(joint_names)}), got {','.join(header)}",
            file=file,
            field="header",
        )
    low, high = np.array([joint_range(j) for j in joints]).reshape(robot.dof, 2).T
    limited = [j.limits.lower is not None or j.limits.upper is not None for j in joints]
    samples = []
    for number, row in rows[1:]:
        if len(row) != robot.dof + 1:
            raise ModelError(
                f"line {number}: {len(row)} values, expected {robot.dof + 1} (t and one per joint)",
                file=file,
                field="row",
            )
        values = []
        for column, cell in zip(header, row, strict=True):
            try:  # strictly decimal: float() reads "0_1" as 1.0 and accepts "nan" and "inf"
                value = strict_number(cell)
            except ValueError:
                raise ModelError(
                    f"line {number}: {cell.strip()[:40]!r} is not a finite decimal number", file=file, field=column
                ) from None
            values.append(value)
        samples.append((number, values))
    if len(samples) < 2:
        raise ModelError("the trajectory needs at least two time samples", file=file, field="t")
    first_line, first = samples[0]
    if first[0] != 0.0:
        raise ModelError(f"line {first_line}: the first time must be 0, got {first[0]:g}", file=file, field="t")
    for (_, before), (number, after) in itertools.pairwise(samples):
        if not after[0] > before[0]:
            raise ModelError(
                f"line {number}: time {after[0]:g} does not increase (previous {before[0]:g})", file=file, field="t"
            )
    last_line, last = samples[-1]
    if not MIN_DURATION <= last[0] <= MAX_DURATION:
        raise ModelError(
            f"line {last_line}: the last time {last[0]:g} s is not between {MIN_DURATION:g} and "
            f"{MAX_DURATION:g} s (the bounds of a run)",
            file=file,
            field="t",
        )
    for number, values in samples:
        for k, value in enumerate(values[1:]):
            if limited[k] and not low[k] - 1e-12 <= value <= high[k] + 1e-12:
                raise ModelError(
                    f"line {number}: {value:g} is outside the joint's limits [{low[k]:g}, {high[k]:g}]",
                    file=file,
                    joint=joint_names[k],
                    field=header[k + 1],
                )
    table = np.array([values for _, values in samples])
    spline = CubicSpline(table[:, 0], table[:, 1:], bc_type="clamped")
    rate, accel = spline.derivative(1), spline.derivative(2)

    def evaluate(t: float) -> State:
        return spline(t), rate(t), accel(t)

    return Trajectory(file, float(table[-1, 0]), evaluate)
