"""Control in simulation: independent-joint PD, PD plus gravity compensation and computed
torque on the full or the simplified model, minimum-jerk or CSV references, and a closed-loop
simulator on the engine's forward dynamics (``dynsimp simulate``).

Example:
    >>> import dynsimp
    >>> from dynsimp.control import make_controller, default_motion, simulate
    >>> arm = dynsimp.models.planar2r()
    >>> run = simulate(arm, make_controller("pd-gravity", arm), default_motion(arm, 0.5))
    >>> run.rms_error.shape, run.peak_torque.shape
    ((2,), (2,))
"""

from .controllers import (
    CONTROLLERS,
    ConstantModel,
    Controller,
    FullModel,
    Gains,
    diagonal_range,
    make_controller,
    pole_spread,
    tune_gains,
)
from .simulate import SimulationResult, simulate
from .trajectory import Trajectory, default_motion, hold, load_csv, min_jerk

__all__ = [
    "CONTROLLERS",
    "ConstantModel",
    "Controller",
    "FullModel",
    "Gains",
    "SimulationResult",
    "Trajectory",
    "default_motion",
    "diagonal_range",
    "hold",
    "load_csv",
    "make_controller",
    "min_jerk",
    "pole_spread",
    "simulate",
    "tune_gains",
]
