"""The price of a design (dynsimp.synthesis.price), checked against Pinocchio.

* peak and RMS torques: Pinocchio's RNEA on the same reference motion, for the original (a
  model built by tests/pin_reference.py) and the design (the written URDF read by Pinocchio's
  own parser, counterweight links included);
* the reference motion: its velocities and accelerations against finite differences of its
  positions, its end points against 10% and 90% of each joint's range;
* reflected inertia: Pinocchio's CRBA diagonal over the same sampled configurations;
* masses: summed from the written URDF's links by Pinocchio.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest
from typer.testing import CliRunner

from dynsimp import models
from dynsimp.cli import app
from dynsimp.synthesis.price import REFERENCE_DURATION, design_price, reference_motion
from dynsimp.synthesis.requirements import sample_configurations
from no_envelopes import simplify
from pin_reference import PinReference, pin_config

CONF = 300
pytestmark = pytest.mark.filterwarnings("ignore:Solution may be inaccurate")


def pin_torques(model: pin.Model, motion) -> np.ndarray:
    data = model.createData()
    states = zip(motion.q, motion.qd, motion.qdd, strict=True)
    return np.array([pin.rnea(model, data, pin_config(model, q), v, a) for q, v, a in states])


def test_reference_motion_is_consistent_and_documented():
    arm = models.puma560()
    motion = reference_motion(arm, samples=2001)
    assert motion.duration == pytest.approx(REFERENCE_DURATION)
    dt = motion.t[1] - motion.t[0]
    # derivatives by central differences of the positions (second order in dt); the jerk
    # changes sign at the turn (sample 1000), where the difference is only first order
    inner = np.r_[1:999, 1002:2000]
    for x, dx in ((motion.q, motion.qd), (motion.qd, motion.qdd)):
        assert np.allclose(np.gradient(x, dt, axis=0)[inner], dx[inner], atol=1e-4 * np.abs(dx).max())
    for k, joint in enumerate(arm.joints):
        low = joint.limits.lower if joint.limits.lower is not None else -math.pi
        high = joint.limits.upper if joint.limits.upper is not None else math.pi
        assert motion.q[0, k] == pytest.approx(low + 0.1 * (high - low))
        assert motion.q[:, k].max() == pytest.approx(low + 0.9 * (high - low))
        assert motion.q[-1, k] == pytest.approx(motion.q[0, k])
    assert np.allclose(motion.qd[[0, 1000, -1]], 0.0) and np.allclose(motion.qdd[[0, 1000, -1]], 0.0)


@pytest.mark.parametrize(("name", "goal", "freedom"), [("saha3", "invariant", "redistribute"),
                                                       ("puma560", "balanced", "counterweights")])
def test_price_matches_pinocchio(name, goal, freedom, tmp_path):
    arm = getattr(models, name)()
    result = simplify(arm, goal, freedom=freedom, configurations=CONF)
    assert result.feasible
    price = result.price
    assert price is result.price  # computed once
    path = tmp_path / "design.urdf"
    result.save(path)
    design = pin.buildModelFromUrdf(str(path))
    design.armature = np.array([j.armature for j in arm.joints])  # URDF has no armature (puma560 has)
    motion = reference_motion(arm)
    before = pin_torques(PinReference(arm).model, motion)
    after = pin_torques(design, motion)
    for tau, peak, rms in ((before, *(p[0] for p in (price.peak_torque, price.rms_torque))),
                           (after, *(p[1] for p in (price.peak_torque, price.rms_torque)))):
        size = np.abs(tau).max()
        assert np.allclose(peak, np.abs(tau).max(axis=0), atol=1e-9 * size)
        assert np.allclose(rms, np.sqrt((tau**2).mean(axis=0)), atol=1e-9 * size)
    # the design really changed the torques (the comparison above can tell them apart)
    assert np.abs(before - after).max() > 1e-3 * np.abs(before).max()
    # masses from the written URDF (counterweights are links of their own there)
    design_mass = sum(inertia.mass for inertia in design.inertias)
    assert price.total_mass[1] == pytest.approx(design_mass, rel=1e-9)
    assert price.total_mass[0] == pytest.approx(sum(lk.inertial.mass for lk in arm.links), rel=1e-12)
    assert price.added_mass == pytest.approx(design_mass - price.total_mass[0], abs=1e-9 * design_mass)
    if freedom == "counterweights":
        assert price.added_mass > 0


def test_reflected_inertia_and_gravity_match_pinocchio(tmp_path):
    arm = models.saha3()
    result = simplify(arm, "invariant", configurations=CONF)
    path = tmp_path / "design.urdf"
    result.save(path)
    design = pin.buildModelFromUrdf(str(path))
    design.armature = np.array([j.armature for j in arm.joints])
    Q = sample_configurations(arm, CONF, np.random.default_rng(1))  # the verification's states
    for model, ranges, gravity in ((PinReference(arm).model, *(p[0] for p in (result.price.reflected_inertia,
                                                                              result.price.max_gravity))),
                                   (design, *(p[1] for p in (result.price.reflected_inertia,
                                                             result.price.max_gravity)))):
        data = model.createData()
        diag = np.array([np.diag(pin.crba(model, data, pin_config(model, q))) for q in Q])
        g = np.array([pin.computeGeneralizedGravity(model, data, pin_config(model, q)) for q in Q])
        assert np.allclose(ranges[:, 0], diag.min(axis=0), rtol=1e-10)
        assert np.allclose(ranges[:, 1], diag.max(axis=0), rtol=1e-10)
        assert gravity == pytest.approx(np.abs(g).max(), rel=1e-10)
    after = result.price.reflected_inertia[1]
    assert np.allclose(after[:, 0], after[:, 1], rtol=1e-8)  # an invariant design: constant i_jj
    before = result.price.reflected_inertia[0]
    assert (before[:, 1] - before[:, 0]).max() > 1e-3 * before.max()


def test_price_without_a_design():
    result = simplify(models.planar2r(), "decoupled", configurations=CONF)
    assert not result.feasible and result.modified is None
    data = result.to_dict()["price"]
    assert data["total_mass"][1] is None and data["reflected_inertia"]["after"] is None
    assert data["reference_motion"]["peak_torque"]["after"] is None
    assert len(data["reference_motion"]["peak_torque"]["before"]) == 2


def test_price_json_schema_and_figure(tmp_path):
    out = tmp_path / "saha3.urdf"
    res = CliRunner().invoke(
        app, ["simplify", "saha3", "--goal", "invariant", "--no-envelope", "--out", str(out), "--json"]
    )
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    price = data["price"]
    assert set(price) == {"total_mass", "added_mass", "reflected_inertia", "max_gravity", "reference_motion"}
    assert set(price["reference_motion"]) == {"duration", "peak_torque", "rms_torque"}
    assert len(price["reflected_inertia"]["before"]) == 3 and len(price["reflected_inertia"]["after"][0]) == 2
    assert price["reference_motion"]["duration"] == REFERENCE_DURATION
    figure = tmp_path / "saha3-torques.png"
    assert data["price_figure"] == str(figure)
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # a second run does not overwrite the figure without --force
    out.unlink()
    res = CliRunner().invoke(app, ["simplify", "saha3", "--goal", "invariant", "--no-envelope", "--out", str(out)])
    assert res.exit_code == 2 and "torques.png exists" in res.output
    table = CliRunner().invoke(app, ["simplify", "saha3", "--goal", "invariant", "--no-envelope"])
    assert "the price" in table.output and "peak | RMS torque" in table.output


def test_design_price_is_the_same_for_the_same_robot():
    arm = models.saha3()
    price = design_price(arm, arm, configurations=50)
    assert np.array_equal(price.peak_torque[0], price.peak_torque[1])
    assert price.added_mass == 0.0
