"""Closed-loop simplify with the serial limits, a fixed tool, and the price within the arm's limits.

References, each independent of the engine:

* the limits: each design's moved body ``design - keep * original`` summed here from the inertial
  data, its pseudo-inertia's eigenvalues and its density bound (the steel ball of its mass, the
  bathtub principle) evaluated by hand;
* the fixed tool: Pinocchio 4's reduced GIM (CRBA on the null space of its constraint Jacobian,
  ``tests/pin_loops.py``) of the design with the tool added as a point mass by hand;
* the price: the duration and peak speed of the minimum-jerk sweep in closed form, the peak torque
  of a decoupled design without gravity in closed form (``i_jj`` from Pinocchio times the profile's
  peak acceleration ``10 S / (sqrt(3) h^2)``), and the torques along the motion by Pinocchio's
  constraint dynamics (the actuated torques that give the motion's accelerations, solved from
  ``constraintDynamics`` with unit torques), with and without the payload at its capacity.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import null_space
from typer.testing import CliRunner

from dynsimp import models
from dynsimp.cli import app
from dynsimp.loops import ClosedLoopRobot
from dynsimp.synthesis.closed_loop import simplify_closed_loop
from pin_loops import PinLoops
from test_loops_commands import _carrying

runner = CliRunner()
CONF = 400


def parameters(inertial) -> np.ndarray:
    """(m, h, I about the link origin) by hand: I = I_c + m (|c|^2 1 - c c^T)."""
    m, c = inertial.mass, np.asarray(inertial.com, dtype=float)
    origin = inertial.tensor + m * (c @ c * np.eye(3) - np.outer(c, c))
    return m, m * c, origin


def assert_physical_and_no_denser_than(m: float, h: np.ndarray, origin: np.ndarray, density: float) -> None:
    """A body given by its mass, first moment and inertia about a point: its second moments
    ``Sigma = tr(I)/2 1 - I`` with ``h`` and ``m`` form a PSD pseudo-inertia, and its polar second
    moment about its own centre is at least that of the ball of its mass and ``density``."""
    sigma = np.trace(origin) / 2 * np.eye(3) - origin
    J = np.block([[sigma, h[:, None]], [h[None, :], np.array([[m]])]])
    assert np.linalg.eigvalsh(J).min() >= -1e-9 * max(m, 1.0)
    if m > 1e-12:
        ball = (3 * m / (4 * np.pi * density)) ** (1 / 3)
        assert np.trace(sigma) - h @ h / m >= 0.6 * m * ball**2 * (1 - 1e-6)


def pin_velocity_map(ref: PinLoops, arm: ClosedLoopRobot, q) -> np.ndarray:
    N = null_space(ref.constraint_jacobian(q), rcond=1e-9)
    return N @ np.linalg.inv(N[arm.active_index])


def pin_actuated_torques(arm: ClosedLoopRobot, motion, kinematics=None) -> np.ndarray:
    """The actuated torques Pinocchio's constraint dynamics needs for ``motion``'s accelerations:
    ``qdd_a`` is affine in ``tau_a``, so ``n_a + 1`` calls of ``constraintDynamics`` per sample.
    ``kinematics``: the assembled states and tree velocities (the same for every inertial data)."""
    ref = PinLoops(arm)
    act = arm.active_index
    if kinematics is None:
        kinematics = assembled_motion(arm, motion)
    out = []
    for (q, v), qdda in zip(kinematics, motion.qdd, strict=True):
        tau = np.zeros(arm.tree.dof)
        free = ref.accelerations(q, v, tau)[act]
        A = np.empty((arm.dof, arm.dof))
        for j in range(arm.dof):
            tau = np.zeros(arm.tree.dof)
            tau[act[j]] = 1.0
            A[:, j] = ref.accelerations(q, v, tau)[act] - free
        out.append(np.linalg.solve(A, qdda - free))
    return np.array(out)


def assembled_motion(arm: ClosedLoopRobot, motion) -> list:
    """Each sample's tree state and tree velocity (from Pinocchio's constraint Jacobian)."""
    ref = PinLoops(arm)
    return [(q, pin_velocity_map(ref, arm, q) @ qda) for q, qda in zip(arm.assemble(motion.q), motion.qd, strict=True)]


def test_limits_hold_on_every_changed_link_and_the_json_says_them():
    arm = models.fivebar()
    result = simplify_closed_loop(arm, "decoupled", freedom="free", configurations=CONF)
    assert result.feasible, result.reason
    limits = result.to_dict()["limits"]
    assert (limits["keep"], limits["density"], limits["binding"]) == (0.5, 7850.0, [])
    assert limits["max_added_mass"] == pytest.approx(sum(lk.inertial.mass for lk in arm.tree.links))
    changed = 0
    for old, new in zip(arm.tree.links, result.modified.tree.links, strict=True):
        if old.inertial == new.inertial:
            continue
        changed += 1
        (m0, h0, I0), (m1, h1, I1) = parameters(old.inertial), parameters(new.inertial)
        assert_physical_and_no_denser_than(m1 - 0.5 * m0, h1 - 0.5 * h0, I1 - 0.5 * I0, 7850.0)
    assert changed >= 2
    # a tighter density than the design's moved bodies need: solved again, a design that obeys it
    light = simplify_closed_loop(arm, "decoupled", freedom="free", configurations=CONF, density=500.0, keep=0.8)
    assert light.feasible, light.reason
    for old, new in zip(arm.tree.links, light.modified.tree.links, strict=True):
        (m0, h0, I0), (m1, h1, I1) = parameters(old.inertial), parameters(new.inertial)
        if old.inertial != new.inertial:
            assert_physical_and_no_denser_than(m1 - 0.8 * m0, h1 - 0.8 * h0, I1 - 0.8 * I0, 500.0)


def test_a_fixed_tool_is_designed_for_and_verified_with_by_pinocchio():
    """0.5 kg 10 cm along the coupler: the design decouples the motors with it attached (the tool's
    own first moment enters the condition), not without it; +-50% is reported as a sensitivity."""
    arm = models.fivebar()
    result = simplify_closed_loop(arm, "decoupled", payload="0.5@0.1,0,0", configurations=CONF)
    assert result.feasible, result.reason
    assert result.payload.fixed and [c["mass"] for c in result.payload_checks] == [0.25, 0.5, 0.75]
    assert [c["meets"] for c in result.payload_checks] == [False, True, False]
    design = result.modified
    states = design.reference_actuated + np.random.default_rng(3).uniform(-0.4, 0.4, (4, 2))
    couplings = {}
    for mass in (0.0, 0.5):
        ref = PinLoops(_carrying(design, mass, (0.1, 0.0, 0.0)))
        gims = np.array([ref.reduced_gim(q) for q in design.assemble(states)])
        couplings[mass] = np.abs(gims[:, 1, 0]).max() / np.abs(gims).max()
    assert couplings[0.5] < 1e-9 and couplings[0.0] > 1e-3
    data = result.to_dict()
    assert data["payload"]["fixed"] is True and data["payload"]["link"] == "coupler"
    # the range form keeps its meaning: 0.5..1 kg there is broken by the payload itself
    ranged = simplify_closed_loop(arm, "decoupled", payload="0.5..1@0.1,0,0", configurations=CONF)
    assert not ranged.feasible and "from 0.5 to 1 kg" in ranged.reason


def test_price_within_the_speed_limits_closed_form_without_gravity():
    """Gravity off, a decoupled design: M_r is constant and diagonal and C_r vanishes, so each motor's
    torque is i_jj qdd_j and its peak is i_jj 10 S / (sqrt(3) h^2) for the stroke S in the half h."""
    arm = models.fivebar()
    arm = ClosedLoopRobot(arm.name, replace(arm.tree, gravity=(0.0, 0.0, 0.0)), arm.loops, arm.actuated,
                          arm.reference)  # fmt: skip
    result = simplify_closed_loop(arm, "decoupled", configurations=CONF)
    assert result.feasible, result.reason
    price = result.price
    stroke, speed = 2 * 0.8 * 0.5, 4.0  # 80% of the sampled +-0.5 rad around the reference; 4 rad/s
    half = 15 / 8 * stroke / speed
    assert price.duration == pytest.approx(2 * half, rel=1e-12)
    assert price.motion.peak_speed == pytest.approx([speed, speed], rel=1e-9)
    inertia = np.diag(PinLoops(result.modified).reduced_gim(result.modified.assemble(arm.reference_actuated)))
    peak = inertia * 10 * stroke / (np.sqrt(3) * half**2)
    assert price.peak_torque[1] == pytest.approx(peak, rel=1e-4)  # the 401 samples straddle the peak
    slower = simplify_closed_loop(arm, "decoupled", configurations=CONF, max_joint_speed=2.0, max_joint_accel=[50, 5])
    half = max(15 / 8 * stroke / 2.0, np.sqrt(10 / np.sqrt(3) * stroke / 5))  # motor2's 5 rad/s^2 binds
    assert slower.price.duration == pytest.approx(2 * half, rel=1e-12)


def test_price_effort_limits_and_capacity_against_pinocchio_constraint_dynamics():
    arm = models.fivebar()
    result = simplify_closed_loop(arm, "decoupled", freedom="counterweights", configurations=CONF, envelopes=False)
    price = result.price
    assert price.effort_limit == (60.0, 40.0)
    motion = price.motion
    kinematics = assembled_motion(arm, motion)  # the designs share the kinematics
    for design, torques in ((arm, price.torques[0]), (result.modified, price.torques[1])):
        expected = pin_actuated_torques(design, motion, kinematics)
        assert np.abs(torques - expected).max() <= 1e-6 * np.abs(expected).max()
    ratios = price.to_dict()["peak_to_limit"]
    assert ratios["before"] == pytest.approx((np.abs(price.torques[0]).max(axis=0) / [60, 40]).tolist(), rel=1e-12)
    assert price.to_dict()["within_limits"] == {"before": True, "after": True}
    # the capacity: a point mass on the coupler's frame origin that brings one motor exactly to its
    # limit somewhere along the motion (Pinocchio's torques with the mass added by hand)
    for which, design in ((0, arm), (1, result.modified)):
        capacity = price.payload_capacity[which]
        assert capacity is not None and 0 < capacity < np.inf

        def worst(mass, design=design):
            tau = pin_actuated_torques(_carrying(design, mass, (0.0, 0.0, 0.0)), motion, kinematics)
            return float((np.abs(tau) / [60.0, 40.0]).max())

        assert worst(capacity) == pytest.approx(1.0, rel=1e-6)
        assert worst(capacity * 1.01) > 1.0
    rms = price.to_dict()["torque_ratio"]["rms"]
    assert rms == pytest.approx((price.rms_torque[1] / price.rms_torque[0]).tolist(), rel=1e-12)


def test_keep_and_envelope_blocking_together_get_a_proved_combined_fix():
    """The forearm locked, default keep and envelopes: neither lifting keep alone nor growing the
    envelopes alone admits a design; the fix offered lifts keep and gives the coupler room. Pasted
    back, it gives a design inside that box (the envelope's own numbers) decoupled by Pinocchio."""
    from dynsimp.io.geometry import parse_envelope_option
    from test_loops_envelopes import assert_inside
    from test_loops_freedoms import assert_decoupled_by_pinocchio

    arm = models.fivebar()
    result = simplify_closed_loop(arm, "decoupled", lock="forearm", configurations=CONF)
    assert not result.feasible and result.limits.binding == () and result.envelope_growth is None
    assert "with the limit keep lifted, the goal needs mass outside the envelopes: link 4 (coupler)" in result.reason
    fix = next(fix for fix in result.fixes if fix["feasible"])
    assert fix["option"].startswith("--keep 0 --envelope ") and fix["lifted"] == "keep"
    name, box = parse_envelope_option(fix["option"].removeprefix("--keep 0 --envelope "))
    again = simplify_closed_loop(arm, "decoupled", lock="forearm", keep=0.0, configurations=CONF,
                                 envelope_overrides={name: box})  # fmt: skip
    assert again.feasible, again.reason
    assert_inside(again.modified, again.envelopes)
    assert_decoupled_by_pinocchio(again.modified)


def test_cli_limits_flags_fixes_and_the_kinematics_refusal():
    base = ["simplify", "fivebar", "--goal", "decoupled", "--json"]
    flags = ["--keep", "0.3", "--density", "2700", "--max-joint-speed", "2"]
    data = json.loads(runner.invoke(app, [*base, *flags]).stdout)
    assert data["feasible"] and (data["limits"]["keep"], data["limits"]["density"]) == (0.3, 2700.0)
    assert data["price"]["reference_motion"]["duration"] == pytest.approx(2 * 15 / 8 * 0.8 / 2.0)
    assert data["price"]["within_limits"]["after"] is True
    # the forearm locked, the structure kept binds; the fix offered lifts it (proved by solving again)
    stuck = runner.invoke(app, ["simplify", "fivebar", "--goal", "decoupled", "--lock", "forearm", "--no-envelope"])
    assert stuck.exit_code == 0, stuck.output
    text = " ".join(stuck.output.split())
    assert "limits: keep 0.5 of each changed link, density <= 7850 kg/m^3" in text
    assert "binding limits: keep" in text and "--keep 0" in text and "infeasible" in text
    refused = runner.invoke(app, ["simplify", "fivebar", "--goal", "decoupled", "--kinematics", "a1=0"])
    assert refused.exit_code == 2 and len(refused.output.strip().splitlines()) == 1
    assert "--kinematics" in refused.output and "closed-loop" in refused.output


def test_a_design_breaking_a_limit_is_never_verified(monkeypatch):
    """A solver that ignored the structure limit: its design decouples the arm (the verification
    passes) but the coupler's moved part, design - 0.5 original, is not a physical body (1.35 m
    out), so the verdict is not "verified"."""
    from dynsimp.synthesis import closed_loop

    real = closed_loop.solve_design

    def careless(*args, **options):
        return real(*args, **{**options, "keep": 0.0})

    monkeypatch.setattr(closed_loop, "solve_design", careless)
    arm = models.fivebar()
    result = simplify_closed_loop(arm, "decoupled", lock="forearm", envelopes=False, configurations=CONF)
    assert result.verification["max_offdiagonal"] <= 1e-9 * result.verification["gim_scale"]
    assert not result.feasible and result.reason.startswith("the design found breaks the limits: link 4"), result.reason
    old, new = parameters(arm.tree.links[3].inertial), parameters(result.modified.tree.links[3].inertial)
    m, h, origin = (b - 0.5 * a for a, b in zip(old, new, strict=True))
    sigma = np.trace(origin) / 2 * np.eye(3) - origin
    assert np.linalg.eigvalsh(np.block([[sigma, h[:, None]], [h[None, :], np.array([[m]])]])).min() < 0
