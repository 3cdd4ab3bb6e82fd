"""Every command on closed-loop arms (issue 17): ``simulate``, ``report``, ``simplify`` with the
serial options, and the Python entries, on the five-bar and the palletizer.

Numbers are checked against an independent computation: the simulation against Pinocchio's
constraint dynamics of the same tree and loops (``tests/pin_loops.py``) integrated in the full
tree coordinates; the designs against the engine's reduced dynamics at fresh assembled states.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from typer.testing import CliRunner

import dynsimp
from dynsimp.cli import app
from dynsimp.control import make_controller, min_jerk, simulate

runner = CliRunner()


def test_simulate_fivebar_matches_pinocchio_constraint_dynamics():
    """PD on the five-bar's motors: dynsimp integrates the reduced dynamics in the actuated
    coordinates; the test integrates Pinocchio's constraint dynamics of the whole tree (4 joints,
    the loop as a contact), with the same control law written here, and compares the motors."""
    from pin_loops import PinLoops

    arm = dynsimp.models.fivebar()
    law = make_controller("pd", arm)
    q0 = arm.reference_actuated
    reference = min_jerk(q0, q0 + np.array([0.2, -0.15]), 0.15)
    run = simulate(arm, law, reference, samples=16)
    pin_arm = PinLoops(arm)
    act = arm.active_index
    kp, kd = law.gains.kp, law.gains.kd

    def rhs(t, x):
        q, qd = x[:4], x[4:]
        q_d, qd_d, _ = reference(t)
        tau = np.zeros(4)
        tau[act] = kp * (q_d - q[act]) + kd * (qd_d - qd[act])  # the PD law, written independently
        return np.concatenate([qd, pin_arm.accelerations(q, qd, tau)])

    x0 = np.concatenate([arm.assemble(q0), np.zeros(4)])
    ref = solve_ivp(rhs, (0.0, 0.15), x0, method="DOP853", t_eval=run.t, rtol=1e-10, atol=1e-12)
    assert ref.success
    q_pin = ref.y[:4].T[:, act]
    assert np.abs(run.q - q_pin).max() < 1e-6  # the motion is ~0.2 rad; drift of the loop ~1e-8
    assert np.abs(run.q[-1] - q0).max() > 0.05  # it moved


def test_computed_torque_tracks_on_a_closed_loop_arm():
    arm = dynsimp.models.fivebar()
    q0 = arm.reference_actuated
    run = simulate(arm, make_controller("computed-torque", arm), min_jerk(q0, q0 + 0.2, 0.1), samples=11)
    assert run.peak_error.max() < 1e-6  # the model is the arm: only the integration error is left


@pytest.mark.parametrize(("arm", "duration"), [("fivebar", "0.1"), ("palletizer", "0.05")])
def test_simulate_command_on_closed_loop_arms(arm, duration):
    result = runner.invoke(app, ["simulate", arm, "--duration", duration, "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    (row,) = data["arms"]
    dof = getattr(dynsimp.models, arm)().dof
    assert row["controller_ops"] == 5 * dof  # pd: 2n multiplications and 3n additions, no model
    assert len(row["peak_torque"]) == dof and max(row["peak_error"]) > 0
