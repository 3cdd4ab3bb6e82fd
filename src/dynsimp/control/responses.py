"""The comparison a controls engineer asks for: one fixed set of gains, a step from many start
configurations across the workspace, and the spread of the responses.

Each arm's controller is tuned once, at the centre of the joint ranges
(:func:`~dynsimp.control.controllers.tune_gains` with ``at``), and then run unchanged from
``count`` start configurations drawn uniformly (seeded) from the joint ranges, each a step of
``step`` (0.2 rad on a revolute, 0.02 m on a prismatic joint, every joint at once) held for
``duration`` seconds, under the :class:`~dynsimp.control.sampled.Conditions` of the run. For
each start, the settling time (2% band) and the overshoot of its worst joint
(:func:`~dynsimp.control.sampled.step_metrics`); over the starts, their median and spread.

A design whose GIM is constant and whose gravity is zero makes the closed loop linear and the
same at every configuration: one response everywhere (spread zero, up to the noise). An arm whose
inertia changes with the configuration responds differently from each start, since its gains
fit the inertia of one configuration only.

:func:`separation` runs the variants that say where a design's gain comes from: plain PD on the
original (gravity and coupling both uncompensated), PD plus gravity on the original (gravity
removed by the model, coupling left), PD on the design (both removed by the mechanics), and
computed torque on the original with its full model against computed torque on the design with
its constant model (:class:`~dynsimp.control.controllers.ConstantModel`), under the same
model error and sampling.

Example:
    >>> import dynsimp
    >>> arm = dynsimp.models.planar2r()
    >>> row = step_responses(arm, "pd-gravity", count=4, duration=0.6)
    >>> sorted(row), row["starts"]
    (['controller', 'final_error', 'model', 'overshoot', 'saturated', 'settling_time', 'starts'], 4)
"""

from __future__ import annotations

import numpy as np

from ..model import Robot
from ..motion import joint_ranges
from .controllers import ConstantModel, make_controller
from .sampled import Conditions, plant_with_error, simulate_sampled, step_metrics, step_reference

DEFAULT_STARTS = 20
STEP_REVOLUTE, STEP_PRISMATIC = 0.2, 0.02  # rad, m
STEP_DURATION = 1.0  # s
START_SEED = 0


def step_sizes(robot: Robot) -> np.ndarray:
    """The step of every joint: 0.2 rad (revolute) or 0.02 m (prismatic); a closed-loop arm's
    actuated joints."""
    from .trajectory import actuated_joints

    return np.array([STEP_REVOLUTE if j.is_revolute else STEP_PRISMATIC for j in actuated_joints(robot)])


def start_configurations(robot: Robot, count: int = DEFAULT_STARTS, seed: int = START_SEED) -> np.ndarray:
    """``(count, n)`` starts drawn uniformly within the joint ranges, leaving room for the step.
    A closed-loop arm's are actuated coordinates of assembled states near its reference
    (:func:`dynsimp.control.controllers.workspace_samples`), the reference first.

    Example:
        >>> import dynsimp
        >>> start_configurations(dynsimp.models.saha3(), 5).shape
        (5, 3)
    """
    if count < 1:
        raise ValueError(f"--starts must be at least 1, got {count}")
    from ..loops import ClosedLoopRobot

    if isinstance(robot, ClosedLoopRobot):
        from .controllers import workspace_samples

        return workspace_samples(robot, count, seed)
    low, high = joint_ranges(robot).T
    high = np.maximum(low, high - step_sizes(robot))
    return np.random.default_rng(seed).uniform(low, high, size=(count, robot.dof))


def tuning_configuration(robot: Robot) -> np.ndarray:
    """Where the gains are tuned: the centre of the joint ranges (a closed-loop arm: its
    reference)."""
    from ..loops import ClosedLoopRobot

    if isinstance(robot, ClosedLoopRobot):
        return np.asarray(robot.reference_actuated, dtype=float).copy()
    return joint_ranges(robot).mean(axis=1)


def step_responses(
    robot: Robot,
    controller: str,
    model=None,
    conditions: Conditions | None = None,
    count: int = DEFAULT_STARTS,
    duration: float = STEP_DURATION,
    seed: int = START_SEED,
    starts: np.ndarray | None = None,
    model_kind: str | None = None,
) -> dict:
    """The step responses of ``controller`` on ``robot`` from ``count`` starts (module
    docstring); the controller's model is ``model`` (default: the arm's full model), the plant
    the arm with the conditions' model error. Returns a JSON-ready row."""
    conditions = conditions or Conditions()
    law = make_controller(controller, robot, model=model, tune_at=tuning_configuration(robot))
    plant = plant_with_error(robot, conditions.model_error, conditions.seed)
    Q0 = start_configurations(robot, count, seed) if starts is None else np.asarray(starts, dtype=float)
    step = step_sizes(robot)
    run = simulate_sampled(plant, law, step_reference(Q0 + step), Q0, duration=duration, conditions=conditions)
    summary = step_metrics(run, step).summary()
    kind = model_kind or ("none" if law.model is None else getattr(law.model, "kind", "custom"))
    return {
        "controller": controller,
        "model": kind,
        "starts": len(Q0),
        **summary,
        "saturated": run.saturated,
    }


def constant_model(robot: Robot) -> ConstantModel | None:
    """The design's constant model, or ``None`` when its GIM varies or gravity does not vanish."""
    try:
        return ConstantModel.of(robot)
    except ValueError:
        return None


def separation(original: Robot, design: Robot, conditions: Conditions, count: int, duration: float, seed: int):
    """The variants of the module docstring: a list of ``(arm, row)`` pairs (``arm`` 0: the
    original, 1: the design)."""
    starts = start_configurations(original, count, seed)

    def run(robot, controller, model=None, kind=None):
        return step_responses(robot, controller, model, conditions, count, duration, seed, starts, kind)

    rows = [
        (0, run(original, "pd")),
        (0, run(original, "pd-gravity")),
        (1, run(design, "pd")),
        (0, run(original, "computed-torque")),
    ]
    constant = constant_model(design)
    if constant is not None:
        rows.append((1, run(design, "computed-torque", constant, "constant")))
    else:
        rows.append((1, run(design, "computed-torque")))
    return rows
