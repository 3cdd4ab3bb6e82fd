"""simplify on closed-loop arms: reduced regressors, conditions, designs verified by Pinocchio.

References: Pinocchio 4's reduced GIM (CRBA on the null space of its constraint Jacobian) of the
designs, and the five-bar's decoupling condition derived by hand in test_loops_analysis.py
(``i_21 = (m_c l2 c_c - m_f l1 c_f) cos(q1 - q2)`` for mass centres on the links' x axes).
"""

from __future__ import annotations

import json

import numpy as np
from typer.testing import CliRunner

import dynsimp
from dynsimp import models
from dynsimp.cli import app
from dynsimp.core.regressor import barycentric_parameters
from dynsimp.loops import ClosedLoopRobot
from dynsimp.synthesis.closed_loop import reduced_regressors, simplify_closed_loop, stand_in
from loop_robots import random_loop_arm
from pin_loops import PinLoops


def test_reduced_regressors_reproduce_pinocchio():
    for arm in (models.fivebar(), random_loop_arm(np.random.default_rng(3), parallelogram=False, column=True)):
        Qa = arm.reference_actuated + np.random.default_rng(0).uniform(-0.3, 0.3, (4, arm.dof))
        Yr, Ygr = reduced_regressors(arm, Qa)
        phi = barycentric_parameters(stand_in(arm)).ravel()
        ref = PinLoops(arm)
        for s, q in enumerate(arm.assemble(Qa)):
            expected = ref.reduced_gim(q)
            assert np.abs(Yr[s] @ phi - expected).max() <= 1e-9 * np.abs(expected).max()
        assert np.allclose(Ygr @ phi, dynsimp.gravity_torques(arm, Qa), rtol=1e-10, atol=1e-10)


def test_fivebar_decoupled_design_meets_the_derived_condition_and_pinocchio_agrees():
    arm = models.fivebar()
    result = simplify_closed_loop(arm, "decoupled", configurations=2000)
    assert result.feasible, result.reason
    joints = {j.name: j for j in arm.tree.joints}
    ratio = joints["knee"].origin.xyz[0] / joints["elbow"].origin.xyz[0]  # l2 / l1
    assert f"h_x(forearm) = {ratio:.6g} h_x(coupler)" in result.conditions["i_21 = 0"]
    new = {lk.name: lk.inertial for lk in result.modified.tree.links}
    old = {lk.name: lk.inertial for lk in arm.tree.links}
    assert all(new[k].mass == old[k].mass for k in old)  # redistribute keeps the masses
    l1, l2 = joints["elbow"].origin.xyz[0], joints["knee"].origin.xyz[0]
    coupling = new["coupler"].mass * l2 * new["coupler"].com[0] - new["forearm"].mass * l1 * new["forearm"].com[0]
    assert abs(coupling) < 1e-9
    ref = PinLoops(result.modified)
    Qa = arm.reference_actuated + np.random.default_rng(1).uniform(-0.5, 0.5, (6, 2))
    gims = np.array([ref.reduced_gim(q) for q in result.modified.assemble(Qa)])
    assert np.abs(gims[:, 1, 0]).max() < 1e-10
    assert np.ptp(gims, axis=0).max() < 1e-10
    assert "closed_loop" in result.to_dict()


def test_fourbar_decoupling_is_impossible_with_the_transmission_reason():
    arm = random_loop_arm(np.random.default_rng(5), parallelogram=False, column=False)
    result = simplify_closed_loop(arm, "decoupled", configurations=500)
    assert not result.feasible and result.modified is None
    assert "the transmission ratio of loop L1 changes with the configuration" in result.reason
    # and it does: Pinocchio's reduced GIM of the crank motor varies
    ref = PinLoops(arm)
    Q = arm.assemble(arm.reference_actuated + np.array([[0.0, -0.2], [0.0, 0.2]]))
    assert abs(ref.reduced_gim(Q[0])[1, 1] - ref.reduced_gim(Q[1])[1, 1]) > 1e-6


def test_cli_simplify_writes_a_closed_loop_model_file(tmp_path):
    runner = CliRunner()
    out = tmp_path / "five.yaml"
    result = runner.invoke(app, ["simplify", "fivebar", "--goal", "decoupled", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["feasible"] and data["output"] == str(out)
    design = dynsimp.load(out)
    assert isinstance(design, ClosedLoopRobot)
    assert abs(dynsimp.gim(design, [0.7, 2.9])[1, 0]) < 1e-10
    again = runner.invoke(app, ["simplify", "fivebar", "--goal", "decoupled", "--out", str(out)])
    assert again.exit_code == 2 and "exists" in again.output
    urdf = runner.invoke(app, ["simplify", "fivebar", "--goal", "decoupled", "--out", str(tmp_path / "x.urdf")])
    assert urdf.exit_code == 2
