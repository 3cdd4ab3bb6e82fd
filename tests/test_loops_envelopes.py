"""Envelopes for closed-loop ``simplify`` (dynsimp.synthesis.closed_loop.loop_envelopes and the
``envelopes=`` hook of the design program fed with the tree's links).

Independent checks: whether a designed link lies in its envelope is computed from the
envelope's own numbers (centre, axes, semi-axes; tests/test_envelopes.py ``ellipsoid_distance``)
and the link's mean and covariance of mass, not from the code's quadrics; the decoupling is
Pinocchio's reduced GIM of the design (tests/pin_loops.py); the default ellipsoid's end points
are the five-bar's joint origins and loop points as written in ``models.fivebar``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import dynsimp
from dynsimp import models
from dynsimp.cli import app
from dynsimp.io.geometry import parse_envelope_option
from dynsimp.synthesis.closed_loop import simplify_closed_loop
from test_envelopes import body_statistics, ellipsoid_distance
from test_loops_freedoms import assert_decoupled_by_pinocchio

pytestmark = pytest.mark.filterwarnings("ignore:Solution may be inaccurate")
CONF = 300
runner = CliRunner()


def assert_inside(arm, envelopes, tolerance=1e-6) -> None:
    for link, env in zip(arm.tree.links, envelopes, strict=True):
        if env is None:
            continue
        i = link.inertial
        mean, cov = body_statistics(i.mass, i.com, i.tensor)
        assert ellipsoid_distance(i.mass, mean, cov, env) <= 1.0 + tolerance, link.name


def test_default_envelopes_follow_the_tree_and_the_design_stays_inside():
    arm = models.fivebar()
    result = simplify_closed_loop(arm, "decoupled", configurations=CONF)
    assert result.feasible
    envs = dict(zip(arm.tree.link_names, result.envelopes, strict=True))
    # upper_arm: from its joint (its frame origin) to the elbow's origin; coupler: to its loop point
    joints = {j.name: j for j in arm.tree.joints}
    elbow = np.asarray(joints["elbow"].origin.xyz)
    assert np.allclose(envs["upper_arm"].origin.xyz, elbow / 2)
    loop = arm.loops[0]
    point = np.asarray(loop.point_a if loop.link_a == "coupler" else loop.point_b)
    assert np.allclose(envs["coupler"].origin.xyz, point / 2)
    assert_inside(arm, result.envelopes)  # the original is admitted
    assert_inside(result.modified, result.envelopes)
    assert_decoupled_by_pinocchio(result.modified)


def test_a_binding_envelope_keeps_the_coupler_inside_and_decoupled():
    arm = models.fivebar()
    free = simplify_closed_loop(arm, "decoupled", configurations=CONF, envelopes=False)
    coupler = free.modified.tree.links[3].inertial
    mean, cov = body_statistics(coupler.mass, coupler.com, coupler.tensor)
    name, tight = parse_envelope_option("coupler:sphere:0.34")
    assert ellipsoid_distance(coupler.mass, mean, cov, tight) > 1.0  # the free design would leave it
    result = simplify_closed_loop(arm, "decoupled", configurations=CONF, envelope_overrides={name: tight})
    assert result.feasible, result.reason
    assert result.envelopes[3] == tight
    assert_inside(result.modified, result.envelopes)
    assert_decoupled_by_pinocchio(result.modified)


def test_tight_envelope_blames_the_coupler_and_its_growth_admits_the_goal():
    arm = models.fivebar()
    name, tight = parse_envelope_option("coupler:sphere:0.3")
    result = simplify_closed_loop(
        arm, "decoupled", configurations=CONF, lock=["forearm"], keep=0.0, envelope_overrides={name: tight}
    )
    assert not result.feasible and result.modified is None
    growth = result.envelope_growth
    assert [row["name"] for row in growth["links"]] == ["coupler"]
    assert "coupler" in result.reason and "outside the envelopes" in result.reason
    # with the forearm locked, decoupling needs h_x(coupler) = m_f c_f l1 / l2 (hand derived): a
    # coupler of that first moment has E|x|^2 = (h_x / m_c)^2 + tr(Sigma_c) / m_c, and no denser
    # than steel tr(Sigma_c) >= (3/5) m_c r_b^2 (the steel ball of its mass, radius r_b), so the
    # sphere needs the radius sqrt((h_x / m_c)^2 + (3/5) r_b^2)
    joints = {j.name: j for j in arm.tree.joints}
    l1, l2 = joints["elbow"].origin.xyz[0], joints["knee"].origin.xyz[0]
    forearm, coupler = arm.tree.links[1].inertial, arm.tree.links[3].inertial
    ball = (3 * coupler.mass / (4 * np.pi * 7850.0)) ** (1 / 3)
    radius = np.hypot(forearm.mass * forearm.com[0] * l1 / l2 / coupler.mass, np.sqrt(0.6) * ball)
    assert growth["scale"] == pytest.approx(radius / 0.3, rel=1e-5)
    # an override slightly larger than the growth found admits a design inside it
    name, grown = parse_envelope_option(f"coupler:sphere:{0.3 * growth['scale'] * 1.01}")
    ok = simplify_closed_loop(
        arm, "decoupled", configurations=CONF, lock=["forearm"], keep=0.0, envelope_overrides={name: grown}
    )
    assert ok.feasible, ok.reason
    assert_inside(ok.modified, ok.envelopes)
    assert_decoupled_by_pinocchio(ok.modified)


def test_cli_margin_from_the_growth_and_no_envelope():
    # --keep 0: the hand-derived first moment below moves the whole coupler (a structure kept binds)
    base = ["simplify", "fivebar", "--goal", "decoupled", "--lock", "forearm", "--keep", "0", "--json"]
    on = runner.invoke(app, base)
    assert on.exit_code == 0, on.output
    data = json.loads(on.stdout)
    assert data["feasible"] is False
    assert [row["name"] for row in data["envelope_growth"]["links"]] == ["coupler"]
    assert [row["name"] for row in data["envelopes"]] == ["upper_arm", "forearm", "crank", "coupler"]
    # a margin covering the scaled ellipsoid (semi-axes s a <= a + (s - 1) max a) admits it
    row = data["envelope_growth"]["links"][0]
    margin = (row["scale"] - 1.0) * max(row["envelope"]["semi_axes"]) * 1.01
    grown = json.loads(runner.invoke(app, [*base, "--envelope-margin", f"{margin:.6g}"]).stdout)
    assert grown["feasible"] is True and grown["envelope_growth"] is None
    assert max(r["scale_design"] for r in grown["envelopes"]) <= 1.0 + 1e-6
    off = json.loads(runner.invoke(app, [*base, "--no-envelope"]).stdout)
    assert off["feasible"] is True and off["envelopes"] is None and off["envelope_growth"] is None
    # unconstrained, the coupler takes exactly the hand-derived first moment m_f c_f l1 / l2
    arm = models.fivebar()
    joints = {j.name: j for j in arm.tree.joints}
    forearm = arm.tree.links[1].inertial
    hx = next(c["to"] for c in off["changes"] if (c["link"], c["parameter"]) == ("coupler", "hx"))
    l1, l2 = joints["elbow"].origin.xyz[0], joints["knee"].origin.xyz[0]
    assert hx == pytest.approx(forearm.mass * forearm.com[0] * l1 / l2)
    old = simplify_closed_loop(models.fivebar(), "decoupled", lock=["forearm"], keep=0.0, envelopes=False)
    assert [(c["link"], c["parameter"]) for c in off["changes"]] == [(c["link"], c["parameter"]) for c in old.changes]
    assert np.allclose([c["to"] for c in off["changes"]], [c["to"] for c in old.changes], rtol=1e-6, atol=1e-9)


def test_urdf_tree_collision_geometry_is_the_envelope(tmp_path):
    from test_loops_urdf import fivebar_urdf, model_text, write

    box = '<collision><origin xyz="0.25 0 0"/><geometry><box size="0.6 0.05 0.05"/></geometry></collision>'
    text = fivebar_urdf().replace('<link name="coupler">', f'<link name="coupler">{box}')
    arm = dynsimp.load(write(tmp_path, text, model_text()))
    result = simplify_closed_loop(arm, "decoupled", configurations=CONF, lock=["forearm"], keep=0.0)
    coupler = result.envelopes[arm.tree.link_names.index("coupler")]
    assert coupler.kind == "box" and np.allclose(coupler.size, (0.6, 0.05, 0.05))
    assert np.allclose(coupler.origin.xyz, (0.25, 0, 0)) and "collision" in coupler.source
    # the box ends at x = 0.55 m: a coupler with h_x = m_f c_f l1 / l2 = 0.8 kg m cannot be in it
    assert not result.feasible and [row["name"] for row in result.envelope_growth["links"]] == ["coupler"]


def test_model_file_envelope_entry_is_used():
    import yaml

    from dynsimp.io.modelfile import parse_loop_model, to_loop_model_text

    data = yaml.safe_load(to_loop_model_text(models.fivebar()))
    for spec in data["joints"]:
        if spec["link"]["name"] == "coupler":
            spec["link"]["envelope"] = {"type": "sphere", "radius": 0.3}
    arm = parse_loop_model(data)
    result = simplify_closed_loop(arm, "decoupled", configurations=CONF, lock=["forearm"], keep=0.0)
    envelope = result.envelopes[3]
    assert envelope.kind == "sphere" and envelope.size == (0.3,) and envelope.source == "model file"
    assert not result.feasible and [row["name"] for row in result.envelope_growth["links"]] == ["coupler"]
