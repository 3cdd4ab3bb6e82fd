"""What a controller costs per cycle: the operation count of the code it evaluates and the
measured time of one call.

The count is the control law's own arithmetic plus, for the model-based controllers, the
operation count (multiplications, additions, sin/cos, divisions) of the arm's generated code
(:func:`dynsimp.codegen`) for the model function the law calls:

- ``pd``: ``e = q_d - q``, ``ė = qd_d - qd``, ``Kp e + Kd ė``: ``2n`` multiplications, ``3n``
  additions, no model;
- ``pd-gravity``: the same plus ``n`` additions and the generated ``gravity``;
- ``computed-torque``: the servo acceleration ``qdd_d + Kp e + Kd ė`` (``2n`` multiplications,
  ``4n`` additions) and the generated inverse dynamics ``id`` at it. With a :class:`ConstantModel`
  the model is ``M v + g``: ``n²`` multiplications and ``n(n-1)`` additions (``n`` more when
  ``g`` is not zero).

The generated code of a simplified design drops every term the analysis finds zero, so the count
shows what simplification buys. The time is the median over repeated calls of the controller's
``torque``, its model evaluated by that generated NumPy code (:class:`GeneratedModel`), in
microseconds. A closed-loop arm's generated code is its reduced dynamics in the actuated
coordinates, with the loops' closed-form assembly (:mod:`dynsimp.codegen.closed_loop`); an arm
with a loop that has no closed form has no generated code, and its ops are not counted. (This
module is the one place where control uses code generation.)
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..model import Robot
from .controllers import ConstantModel, Controller, FullModel

MODEL_FUNCTION = {"pd": None, "pd-gravity": "gravity", "computed-torque": "id"}
TIMED_CALLS, TIMED_REPEATS = 2000, 5  # calls per timing, timings (the median is reported)


@dataclass(frozen=True)
class Cost:
    """Per-cycle cost of a controller: operation counts and the measured time of one call."""

    mul: int
    add: int
    trig: int
    div: int
    time_us: float
    counted: bool = True  # False: the model has no generated code (a loop without a closed form), ops unknown

    @property
    def ops(self) -> int | None:
        return self.mul + self.add + self.trig + self.div if self.counted else None


def law_counts(name: str, n: int) -> dict[str, int]:
    """Arithmetic of the control law itself, without the model (see the module docstring).

    Example:
        >>> law_counts("computed-torque", 3)
        {'mul': 6, 'add': 12, 'trig': 0, 'div': 0}
    """
    adds = {"pd": 3 * n, "pd-gravity": 4 * n, "computed-torque": 4 * n}[name]
    return {"mul": 2 * n, "add": adds, "trig": 0, "div": 0}


def model_counts(robot: Robot, controller: Controller) -> dict[str, int]:
    """Operation counts of the model function the controller evaluates (zero for ``pd``)."""
    what = MODEL_FUNCTION[controller.name]
    if what is None:
        return {"mul": 0, "add": 0, "trig": 0, "div": 0}
    n = robot.dof
    if isinstance(controller.model, ConstantModel):
        if what == "gravity":
            return {"mul": 0, "add": 0, "trig": 0, "div": 0}  # a constant: nothing to compute
        extra = n if np.any(controller.model.g) else 0
        return {"mul": n * n, "add": n * (n - 1) + extra, "trig": 0, "div": 0}
    return generated_counts(robot, what)


def generated_counts(robot: Robot, what: str) -> dict[str, int]:
    """Operation counts of the generated code of ``what`` (``gravity`` or ``id``) for ``robot``."""
    from ..codegen import codegen

    count = codegen(robot, what, "python").function(what)
    return {"mul": count.mul, "add": count.add, "trig": count.trig, "div": count.div}


class GeneratedModel:
    """The arm's full model evaluated by its generated NumPy code (``dynsimp.codegen``), the code
    whose operations :func:`generated_counts` counts: what the cost per cycle is timed on.

    Example:
        >>> import numpy as np, dynsimp
        >>> arm = dynsimp.models.planar2r()
        >>> q = np.array([0.1, 0.2])
        >>> bool(np.allclose(GeneratedModel(arm).gravity(q), dynsimp.gravity_torques(arm, q)))
        True
    """

    kind = "generated"

    def __init__(self, robot: Robot) -> None:
        from ..codegen import codegen
        from ..codegen.python import load_module

        code = codegen(robot, "gim,gravity,id", "python")
        (text,) = code.files.values()
        self._functions = vars(load_module(text))  # imported from a private folder, as a user would

    def gim(self, q: np.ndarray) -> np.ndarray:
        return self._functions["gim"](q)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return self._functions["gravity"](q)

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return self._functions["inverse_dynamics"](q, qd, qdd)


def time_per_call(robot: Robot, controller: Controller, calls: int | None = None, repeats: int | None = None) -> float:
    """Median time of one ``controller.torque`` call in microseconds, at random states
    (``calls`` and ``repeats`` default to :data:`TIMED_CALLS` and :data:`TIMED_REPEATS`)."""
    calls, repeats = calls or TIMED_CALLS, repeats or TIMED_REPEATS
    rng = np.random.default_rng(0)
    n = robot.dof
    states = [tuple(np.ascontiguousarray(v) for v in rng.uniform(-1, 1, (5, n))) for _ in range(16)]
    from ..loops import ClosedLoopRobot

    if isinstance(robot, ClosedLoopRobot):  # only states near the reference assemble
        from .controllers import workspace_samples

        Q = workspace_samples(robot, 16)
        states = [(Q[k], *state[1:]) for k, state in enumerate(states)]
    controller.torque(states[0][0], states[0][1], states[0][2:])  # compile and warm the caches
    best = []
    for _ in range(repeats):
        start = time.perf_counter()
        for k in range(calls):
            q, qd, *reference = states[k % 16]
            controller.torque(q, qd, reference)
        best.append((time.perf_counter() - start) / calls)
    return float(np.median(best) * 1e6)


def controller_cost(robot: Robot, controller: Controller) -> Cost:
    """Operation counts (law plus generated model code) and measured time per call, the full
    model evaluated by the generated code those counts describe.

    Example:
        >>> import dynsimp
        >>> from dynsimp.control import make_controller
        >>> arm = dynsimp.models.planar2r()
        >>> controller_cost(arm, make_controller("pd", arm)).ops   # 2n multiplications, 3n additions
        10
    """
    from ..loops import ClosedLoopRobot

    law = law_counts(controller.name, robot.dof)
    if isinstance(robot, ClosedLoopRobot) and controller.name != "pd" and robot.closed_form is None:
        # no generated code without a closed-form assembly: time the engine's, fewer calls (each assembles)
        return Cost(**law, time_us=time_per_call(robot, controller, calls=20, repeats=3), counted=False)
    model = model_counts(robot, controller)
    timed = controller
    if isinstance(controller.model, FullModel):
        timed = Controller(controller.name, controller.gains, GeneratedModel(controller.model.robot))
    return Cost(**{k: law[k] + model[k] for k in law}, time_us=time_per_call(robot, timed))
