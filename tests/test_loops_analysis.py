"""Analysis of closed-loop arms: symbolic for parallelograms, sampled for four-bar drives.

References: Pinocchio 4's reduced GIM (CRBA on the null space of its constraint Jacobian) at
random states, and the five-bar's coupling derived by hand below from its kinetic energy.
"""

from __future__ import annotations

import json
import math

import numpy as np
import sympy
from typer.testing import CliRunner

import dynsimp
from dynsimp import models
from dynsimp.cli import app
from loop_robots import random_loop_arm
from pin_loops import PinLoops


def formulas_match_pinocchio(arm, analysis, count=5, seed=0):
    qa = sympy.symbols(f"q1:{arm.dof + 1}")
    ref = PinLoops(arm)
    rng = np.random.default_rng(seed)
    Qa = arm.reference_actuated + rng.uniform(-0.4, 0.4, (count, arm.dof))
    for q, full in zip(Qa, arm.assemble(Qa), strict=True):
        expected = ref.reduced_gim(full)
        subs = dict(zip(qa, q, strict=True))
        for (i, j), e in analysis.gim.items():
            assert abs(float(e.expression.subs(subs)) - expected[i - 1, j - 1]) <= 1e-8 * max(e.scale, 1e-9), e.name


def test_fivebar_coupling_is_the_hand_derived_one():
    """Kinetic energy of the parallelogram arm, by hand: the upper arm (angle q1) and the coupler
    (parallel to it, hung at the crank tip) turn with q1; the crank and the forearm (whose rear
    extension is parallel to the crank, so its angle is q2 - pi) turn with q2. The only cross terms
    in q1' q2' come from a mass centre carried by a link of the other group:
    forearm: m_f l1 c_f cos(q1 - (q2 - pi)), coupler: m_c l2 c_c cos(q2 - q1), so
    i_21 = (m_c l2 c_c - m_f l1 c_f) cos(q1 - q2) and i_11, i_22 are constant."""
    arm = models.fivebar()
    links = {lk.name: lk.inertial for lk in arm.tree.links}
    joints = {j.name: j for j in arm.tree.joints}
    l1, l2 = joints["elbow"].origin.xyz[0], joints["knee"].origin.xyz[0]
    coupler, forearm = links["coupler"], links["forearm"]
    coefficient = coupler.mass * l2 * coupler.com[0] - forearm.mass * l1 * forearm.com[0]
    analysis = dynsimp.analyze(arm)
    assert analysis.method == "symbolic"
    q1, q2 = sympy.symbols("q1 q2")
    i21 = analysis.element(2, 1)
    assert i21.classification == "varying" and i21.depends_on == (1, 2)
    harmonic = sympy.cos(q1 - q2)
    assert math.isclose(float(i21.expression.coeff(harmonic)), coefficient, rel_tol=1e-12)
    assert sympy.expand(i21.expression - i21.expression.coeff(harmonic) * harmonic) == 0
    assert analysis.element(1, 1).classification == "constant"
    assert analysis.element(2, 2).classification == "constant"
    formulas_match_pinocchio(arm, analysis)


def test_palletizer_formulas_match_pinocchio():
    arm = models.palletizer()
    analysis = dynsimp.analyze(arm)
    assert analysis.method == "symbolic"
    # the yaw axis is perpendicular to the arm plane's axes: no coupling, no gravity torque
    assert analysis.element(2, 1).classification == "zero"
    assert analysis.gravity[0].classification == "zero"
    formulas_match_pinocchio(arm, analysis)


def test_random_parallelograms_are_symbolic_and_match_pinocchio():
    rng = np.random.default_rng(21)
    for _ in range(2):
        arm = random_loop_arm(rng, parallelogram=True)
        analysis = dynsimp.analyze(arm)
        assert analysis.method == "symbolic"
        formulas_match_pinocchio(arm, analysis)


def test_fourbar_is_sampled_and_its_transmission_makes_the_crank_inertia_vary():
    """A four-bar drive's passive angles are not linear in the actuated ones, so the forearm's
    inertia reflected to the crank motor changes with the configuration."""
    arm = random_loop_arm(np.random.default_rng(5), parallelogram=False, column=False)
    analysis = dynsimp.analyze(arm)
    assert analysis.method == "sampled"
    crank = 2
    assert analysis.element(crank, crank).classification == "varying"
    # independent look: Pinocchio's reduced GIM at two states differs in that element
    ref = PinLoops(arm)
    Q = arm.assemble(arm.reference_actuated + np.array([[0.0, -0.2], [0.0, 0.2]]))
    values = [ref.reduced_gim(q)[crank - 1, crank - 1] for q in Q]
    assert abs(values[0] - values[1]) > 1e-6 * abs(values[0])
    assert "expression" not in analysis.to_dict()["gim"][0]


def test_cli_analyze_and_refusals():
    runner = CliRunner()
    result = runner.invoke(app, ["analyze", "fivebar", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["method"] == "symbolic" and data["closed_loop"] is True
    assert [e["class"] for e in data["gim"]] == ["constant", "varying", "constant"]
    result = runner.invoke(app, ["gim", "fivebar", "--q", "1.0,2.5", "--json"])
    assert result.exit_code == 0
    assert np.allclose(json.loads(result.output)["gim"], dynsimp.gim(models.fivebar(), [1.0, 2.5]))
    refused = (["gim", "fivebar", "--q", "1,0.4"], ["simplify", "fivebar", "--goal", "x"])
    for args in refused:
        result = runner.invoke(app, args)
        assert result.exit_code == 2, (args, result.output)
