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


def _point_mass(inertial, mass: float, point) -> tuple[float, np.ndarray, np.ndarray]:
    """A link's mass, mass centre and central inertia with ``mass`` kg added at ``point``
    (parallel-axis theorem, written here)."""
    m0, c0, I0 = inertial.mass, np.asarray(inertial.com, dtype=float), np.asarray(inertial.tensor, dtype=float)
    p = np.asarray(point, dtype=float)
    m = m0 + mass
    c = (m0 * c0 + mass * p) / m

    def shift(mu, r):
        return mu * (r @ r * np.eye(3) - np.outer(r, r))

    return m, c, I0 + shift(m0, c0 - c) + shift(mass, p - c)


def _carrying(design, mass: float, point):
    from dataclasses import replace

    from dynsimp.model import Inertial

    links = list(design.tree.links)
    m, c, inertia = _point_mass(links[-1].inertial, mass, point)
    tensor = (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2])
    links[-1] = replace(links[-1], inertial=Inertial(m, tuple(c), tensor))
    return type(design)(design.name, replace(design.tree, links=tuple(links)), design.loops,
                        design.actuated, design.reference, design.source)  # fmt: skip


def test_simplify_closed_loop_with_payload_and_a_partial_goal_checked_by_pinocchio():
    """A payload range: the five-bar's coupler carries up to 0.4 kg at its joint (the point moves with motor 2
    only): a design with i21 = 0 for every payload exists; 5 cm along the coupler, the payload
    alone couples the motors and the synthesis says so. Both checked with Pinocchio."""
    from pin_loops import PinLoops

    arm = dynsimp.models.fivebar()
    result = dynsimp.simplify(arm, "decoupled", elements="i21", payload="0..0.4@0,0,0", configurations=500)
    assert result.feasible and result.goal.elements == (("i", 2, 1),)
    assert [c["mass"] for c in result.payload_checks] == [0.0, 0.2, 0.4]
    design = result.modified
    rng = np.random.default_rng(7)
    states = design.reference_actuated + rng.uniform(-0.3, 0.3, (4, 2))
    for mass in (0.0, 0.4):
        pin_arm = PinLoops(_carrying(design, mass, (0.0, 0.0, 0.0)))
        for qa in states:
            M = pin_arm.reduced_gim(design.assemble(qa))
            assert abs(M[1, 0]) <= 1e-8 * abs(M).max(), (mass, M)
    M0 = PinLoops(arm).reduced_gim(arm.assemble(states[0]))  # the original's i21 is not zero
    assert abs(M0[1, 0]) > 1e-3 * abs(M0).max()
    refused = dynsimp.simplify(arm, "decoupled", elements="i21", payload="0..0.4@0.05,0,0", configurations=300)
    assert not refused.feasible and "the payload itself breaks i_21" in refused.reason
    # Pinocchio: the payload's own contribution to i21 (the design's difference with and without it)
    with_it, without = (PinLoops(_carrying(design, m, (0.05, 0.0, 0.0))).reduced_gim(design.assemble(states[0]))
                        for m in (0.4, 0.0))  # fmt: skip
    assert abs(with_it[1, 0] - without[1, 0]) > 1e-4


def test_simplify_closed_loop_inertia_objective_and_best_effort():
    arm = dynsimp.models.fivebar()
    nearest = dynsimp.simplify(arm, "decoupled", configurations=300)
    fastest = dynsimp.simplify(arm, "decoupled", objective="inertia", configurations=300)
    assert nearest.feasible and fastest.feasible
    q = arm.reference_actuated
    largest = [float(np.diagonal(dynsimp.gim(r.modified, q)).max()) for r in (nearest, fastest)]
    assert largest[1] < largest[0] * 0.999
    result = runner.invoke(app, ["simplify", "palletizer", "--goal", "invariant", "--best-effort", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert not data["feasible"] and data["best_effort"]
    assert data["verification"]["max_gim_spread"] < data["verification_before"]["max_gim_spread"]


@pytest.mark.parametrize("arm", ["fivebar", "palletizer"])
def test_report_command_on_closed_loop_arms(arm, tmp_path):
    out = tmp_path / f"{arm}.html"
    result = runner.invoke(app, ["report", arm, "--goal", "decoupled", "--out", str(out)])
    assert result.exit_code == 0, result.output
    page = out.read_text()
    assert page.startswith("<!DOCTYPE html>") and "<script" not in page
    assert not any(f'{attr}="{scheme}' in page for attr in ("href", "src") for scheme in ("http", "//"))
    for heading in ("The arm", "Reduced GIM and gravity torques", "Simplification", "How this page was made"):
        assert heading in page
    assert "loop closures" in page and "mobility" in page


def test_report_page_claims_hold_in_pinocchio():
    """The palletizer's page says i_21 and i_31 are zero and i_22, i_33 constant (its formulas
    checked against the engine on the page); Pinocchio's reduced GIM agrees at fresh states."""
    import re

    from pin_loops import PinLoops

    arm = dynsimp.models.palletizer()
    page = dynsimp.report(arm, samples=200).html
    classes = dict(re.findall(r'<td class="text">(i_\d\d)</td><td class="text">(\w+)</td>', page))
    assert classes["i_21"] == classes["i_31"] == "zero" and classes["i_22"] == classes["i_33"] == "constant"
    checked = re.search(r"formulas differ from the engine's reduced dynamics by at most ([0-9.e+-]+)", page)
    assert checked and float(checked.group(1)) < 1e-9
    pin_arm = PinLoops(arm)
    states = arm.reference_actuated + np.random.default_rng(3).uniform(-0.4, 0.4, (6, 3))
    Ms = np.array([pin_arm.reduced_gim(arm.assemble(qa)) for qa in states])
    scale = np.abs(Ms).max()
    assert np.abs(Ms[:, 1, 0]).max() < 1e-9 * scale and np.abs(Ms[:, 2, 0]).max() < 1e-9 * scale
    assert np.ptp(Ms[:, 1, 1]) < 1e-9 * scale and np.ptp(Ms[:, 2, 2]) < 1e-9 * scale
    assert np.ptp(Ms[:, 0, 0]) > 1e-3 * scale  # i_11 does vary: the check can fail


def test_python_entries_take_closed_loop_arms():
    arm = dynsimp.models.fivebar()
    assert dynsimp.analyze(arm).method == "symbolic"
    assert dynsimp.simplify(arm, "decoupled", configurations=300).feasible
    assert "<math" in dynsimp.report(arm, goal="invariant", samples=100, configurations=300).html
