"""The price of a closed-loop design: mass, reflected inertia of ``M_r``, gravity load and the
torques of a reference motion of the actuated coordinates, before and after.

The figures of :mod:`dynsimp.synthesis.price`, measured on the reduced dynamics:

- **reflected inertia** of each actuated joint: the range ``[min, max]`` of the diagonal of
  ``M_r`` over the assembled states the verification uses (:func:`verify_closed_loop`: same
  sampler, seed and count, within ``spread`` of the reference);
- **largest gravity torque** ``max |g_r|`` over those states;
- **peak and RMS torque** of each actuated joint along the reference motion by the reduced
  inverse dynamics ``tau_a = G^T ID_tree(q, G qd_a, G qdd_a + Gd qd_a)``. A closed-loop arm's
  joint ranges are not its workspace (the loops close only on the reference's branch), so the
  motion sweeps every actuated coordinate from ``reference - 0.8 spread`` to ``reference + 0.8
  spread`` and back (minimum jerk, 2 s, :func:`dynsimp.synthesis.price.sweep_motion`), inside
  the verified region.

Example:
    >>> from dynsimp import models
    >>> arm = models.fivebar()
    >>> cost = closed_loop_price(arm, arm, configurations=200)
    >>> cost.total_mass[0] == cost.total_mass[1], cost.reflected_inertia[0].shape
    (True, (2, 2))
"""

from __future__ import annotations

import numpy as np

from ..synthesis.price import REFERENCE_FRACTION, Price, ReferenceMotion, price_over, sweep_motion
from .analysis import samples
from .robot import ClosedLoopRobot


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
    """Measure ``modified`` against ``original`` (see the module docstring); the designs share
    the kinematics, so the same assembled states and motion serve both."""
    Qa, spread = samples(original, configurations, seed=seed)
    motion = loop_reference_motion(original, spread)
    return price_over(original, modified, Qa, motion, added_mass, _tree_mass)


def _tree_mass(robot: ClosedLoopRobot) -> float:
    return float(sum(lk.inertial.mass for lk in robot.tree.links))
