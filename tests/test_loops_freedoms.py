"""Closed-loop simplify with --freedom counterweights and partial locks (LINK.mass/.com/.inertia).

References: Pinocchio 4's reduced GIM of each design (tests/pin_loops.py), the five-bar's hand
derived coupling ``i_21 = (m_c l2 c_c - m_f l1 c_f) cos(q1 - q2)`` (test_loops_analysis.py), and
the counterweights' point masses summed here into barycentric parameters by hand (mass, first
moment ``m p``, inertia about the link origin ``m (|p|^2 1 - p p^T)``).
"""

from __future__ import annotations

import json

import numpy as np
from typer.testing import CliRunner

from dynsimp import models
from dynsimp.cli import app
from dynsimp.synthesis.closed_loop import simplify_closed_loop
from pin_loops import PinLoops


def first_moment_and_origin_inertia(inertial) -> tuple[float, np.ndarray, np.ndarray]:
    m, c = inertial.mass, np.asarray(inertial.com, dtype=float)
    return m, m * c, inertial.tensor + m * (c @ c * np.eye(3) - np.outer(c, c))


def assert_decoupled_by_pinocchio(arm) -> None:
    ref = PinLoops(arm)
    Qa = arm.reference_actuated + np.random.default_rng(7).uniform(-0.5, 0.5, (6, arm.dof))
    gims = np.array([ref.reduced_gim(q) for q in arm.assemble(Qa)])
    assert np.abs(gims[:, 1, 0]).max() < 1e-10 * np.abs(gims).max()
    joints = {j.name: j for j in arm.tree.joints}
    l1, l2 = joints["elbow"].origin.xyz[0], joints["knee"].origin.xyz[0]
    link = {lk.name: lk.inertial for lk in arm.tree.links}
    coupling = link["coupler"].mass * l2 * link["coupler"].com[0] - link["forearm"].mass * l1 * link["forearm"].com[0]
    assert abs(coupling) < 1e-9


def test_fivebar_counterweights_add_bodies_only():
    arm = models.fivebar()
    result = simplify_closed_loop(arm, "decoupled", freedom="counterweights", configurations=1000, envelopes=False)
    assert result.feasible, result.reason
    assert result.counterweights and result.added_mass > 0
    assert_decoupled_by_pinocchio(result.modified)
    # each link's design = its original body + the rigid bodies added to it (each its mass at its
    # centre plus its own central inertia: parallel-axis theorem), summed here by hand
    for k, (old, new) in enumerate(zip(arm.tree.links, result.modified.tree.links, strict=True), start=1):
        m0, h0, I0 = first_moment_and_origin_inertia(old.inertial)
        m1, h1, I1 = first_moment_and_origin_inertia(new.inertial)
        added = [c for c in result.counterweights if c.link == k]
        points = [(c.mass, np.asarray(c.position)) for c in added]
        dm = sum(m for m, _ in points)
        dh = sum((m * p for m, p in points), np.zeros(3))
        dI = sum((m * (p @ p * np.eye(3) - np.outer(p, p)) for m, p in points), np.zeros((3, 3)))
        dI = dI + sum((c.inertial.tensor for c in added), np.zeros((3, 3)))
        assert abs(m1 - m0 - dm) < 1e-8 and np.abs(h1 - h0 - dh).max() < 1e-8 and np.abs(I1 - I0 - dI).max() < 1e-8
        assert all(m > 0 for m, _ in points)
    # least added mass by hand: decoupling needs (m_f c_f + mu p) l1 = m_c c_c l2 with the forearm's
    # counterweight mu at distance |p| <= L behind the elbow (the program's bound: one reach, the
    # extent of joint points and mass centres at the reference: x from the knee at 0.2 cos 150deg
    # to the forearm's mass centre at 0.5 cos 60deg + 0.2 cos 30deg, L = 0.25 + 0.4 cos 30deg)
    # A point mass is infinitely dense. The counterweight is written as a uniform box (one body), and
    # no denser than steel (the default) each of its principal central moments is at least
    # c_box mu^(5/3), c_box = rho^(-2/3) / 12 (every side at least (mu / rho)^(1/3)), so
    # tr(Sigma_c) >= 3 c_box mu^(5/3); with its first moment H = mu |p| it needs
    # tr(Sigma) = H^2 / mu + tr(Sigma_c) <= mu L^2: the least mass solves
    # mu L^2 = H^2 / mu + 3 c_box mu^(5/3) (a point mass at L, H / L, without the density)
    from scipy.optimize import brentq

    reach = 0.25 + 0.4 * np.cos(np.radians(30))
    needed = 1.6 * 0.2 - 1.0 * 0.25 * 0.2 / 0.5  # m_f c_f - m_c c_c l2 / l1 (examples/fivebar.yaml)

    def excess(mu: float) -> float:
        return mu * reach**2 - needed**2 / mu - 3 * 7850.0 ** (-2 / 3) / 12 * mu ** (5 / 3)

    least = brentq(excess, needed / reach, 2 * needed / reach, xtol=1e-14)
    assert least > needed / reach * (1 + 1e-4)  # the density costs mass
    assert abs(result.added_mass - least) < 1e-6 * result.added_mass
    original_mass = sum(lk.inertial.mass for lk in arm.tree.links)
    assert abs(result.added_mass - sum(lk.inertial.mass for lk in result.modified.tree.links) + original_mass) < 1e-8
    data = result.to_dict()
    assert data["added_mass"] == result.added_mass
    assert {c["link"] for c in data["counterweights"]} <= set(arm.tree.link_names)


def test_fivebar_partial_locks_keep_their_part():
    arm = models.fivebar()
    old = {lk.name: lk.inertial for lk in arm.tree.links}
    lock = ["forearm.mass,coupler.com"]  # comma-separated, as on the command line
    result = simplify_closed_loop(arm, "decoupled", freedom="free", lock=lock, configurations=1000)
    assert result.feasible, result.reason
    new = {lk.name: lk.inertial for lk in result.modified.tree.links}
    assert new["forearm"].mass == old["forearm"].mass and new["coupler"].com == old["coupler"].com
    assert_decoupled_by_pinocchio(result.modified)
    result = simplify_closed_loop(arm, "decoupled", lock=["coupler.inertia", "crank"], configurations=1000)
    new = {lk.name: lk.inertial for lk in result.modified.tree.links}
    assert new["coupler"] == old["coupler"] and new["crank"] == old["crank"]
    assert_decoupled_by_pinocchio(result.modified)
    # locking every body the condition involves leaves nothing to change: infeasible, with a reason
    stuck = simplify_closed_loop(arm, "decoupled", lock=["forearm.com", "coupler.com"], configurations=500)
    assert not stuck.feasible and stuck.modified is None
    assert stuck.reason.endswith("with the com of forearm, the com of coupler kept as locked"), stuck.reason
    # the forearm locked, the coupler alone must take h_x = m_f c_f l1 / l2 = 0.8 kg m: with half of it
    # kept at 0.25 m, the moved half sits 1.35 m out, beyond the program's distance bound (twice the
    # reach, 1.19 m): the structure kept binds, and without it (the fix offered) a design exists
    whole = simplify_closed_loop(arm, "decoupled", lock="forearm", configurations=500, envelopes=False)  # one name
    assert not whole.feasible and whole.limits.binding == ("keep",), whole.reason
    assert "the limit keep binds" in whole.reason
    # the limit lifted, then (proved by a full solve each) the other freedoms
    assert [fix["option"] for fix in whole.fixes if fix["kind"] == "limit"] == ["--keep 0"]
    assert all(fix["kind"] in ("limit", "freedom") and fix["feasible"] for fix in whole.fixes)
    whole = simplify_closed_loop(arm, "decoupled", lock="forearm", configurations=500, envelopes=False, keep=0.0)
    assert whole.feasible and whole.modified.tree.links[1] == arm.tree.links[1]


def test_cli_counterweights_and_bad_lock(tmp_path):
    runner = CliRunner()
    out = tmp_path / "design.yaml"
    args = ["simplify", "fivebar", "--goal", "decoupled", "--freedom", "counterweights", "--out", str(out), "--json"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["feasible"] and data["added_mass"] > 0 and out.exists()
    figure = tmp_path / "design-torques.png"
    assert data["price_figure"] == str(figure) and figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    again = runner.invoke(app, args)  # the design exists: kept without --force
    assert again.exit_code == 2 and "--force" in again.output
    bad = runner.invoke(app, ["simplify", "fivebar", "--goal", "decoupled", "--lock", "elbow.mass"])
    assert bad.exit_code == 2 and "cannot lock 'elbow.mass'" in bad.output


def test_price_of_a_closed_loop_design_against_pinocchio():
    from dynsimp.analysis.closed_loop import samples

    arm = models.fivebar()
    result = simplify_closed_loop(arm, "decoupled", freedom="counterweights", configurations=200)
    price = result.price
    assert price is not None and abs(price.added_mass - result.added_mass) < 1e-12
    Qa, _ = samples(arm, 200, seed=1)  # the verified states the price ranges over
    for design, reflected in ((arm, price.reflected_inertia[0]), (result.modified, price.reflected_inertia[1])):
        ref = PinLoops(design)
        diagonal = np.array([np.diag(ref.reduced_gim(q)) for q in design.assemble(Qa)])
        assert np.allclose(reflected, np.column_stack([diagonal.min(axis=0), diagonal.max(axis=0)]), rtol=1e-8)
    # the reference-motion torques drive Pinocchio's constrained dynamics along the motion
    motion = price.motion
    for design, torques in ((arm, price.torques[0]), (result.modified, price.torques[1])):
        ref = PinLoops(design)
        for k in (40, 130, 250, 330):
            q = design.assemble(motion.q[k])
            tau = np.zeros(design.tree.dof)
            tau[design.active_index] = torques[k]
            qdd = ref.accelerations(q, design.velocity_map(q) @ motion.qd[k], tau)[design.active_index]
            assert np.abs(qdd - motion.qdd[k]).max() <= 1e-5 * max(1.0, np.abs(motion.qdd[k]).max())
    assert result.to_dict()["price"]["reference_motion"]["peak_torque"]["after"] is not None


def test_cli_refuses_bad_partial_goals_and_bounds_added_mass():
    runner = CliRunner()
    for extra, said in ((["--joints", "3"], "joint 3 does not exist"), (["--payload", "-1"], "--payload mass")):
        result = runner.invoke(app, ["simplify", "fivebar", "--goal", "decoupled", *extra])
        assert result.exit_code == 2 and said in result.output and len(result.output.strip().splitlines()) == 1, (
            extra, result.output)
    # the least added mass is about 0.369 kg (test above): a bound below it is infeasible, above it is not
    base = ["simplify", "fivebar", "--goal", "decoupled", "--freedom", "counterweights", "--json", "--no-envelope"]
    tight = json.loads(runner.invoke(app, [*base, "--max-added-mass", "0.3"]).output)
    loose = json.loads(runner.invoke(app, [*base, "--max-added-mass", "0.5"]).output)
    assert not tight["feasible"] and loose["feasible"] and loose["added_mass"] <= 0.5
    assert tight["reason"].endswith("the limit max_added_mass binds (without it a design exists)")
    assert tight["limits"]["binding"] == ["max_added_mass"] and tight["limits"]["max_added_mass"] == 0.3
    assert [fix["option"] for fix in tight["fixes"] if fix["kind"] == "limit"] == ["--max-added-mass none"]
    assert all(fix["kind"] in ("limit", "freedom") and fix["feasible"] for fix in tight["fixes"])
