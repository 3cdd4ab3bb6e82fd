"""The limits a design respects (structure kept, density, added mass), the fixed tool, and the
fixes that are proved by solving again (docs/synthesis.md, "Limits" and "Fixes").

Expected values come from closed forms written here (a uniform ball's and box's second
moments) and from Pinocchio on the written files.
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np
import pinocchio as pin
import pytest
from typer.testing import CliRunner

import dynsimp
from dynsimp import models
from dynsimp.cli import app
from dynsimp.core.regressor import barycentric_parameters, pseudo_inertia
from dynsimp.io.geometry import envelope_from_spec
from dynsimp.synthesis.envelopes import needed_scale
from dynsimp.synthesis.limits import density_coefficient, density_margin
from dynsimp.synthesis.payload import Payload
from dynsimp.synthesis.program import _dense_enough, _solve
from pin_reference import pin_config

CONF = 1000
STEEL = 7850.0
runner = CliRunner()


def body(mass: float, com, central: np.ndarray) -> np.ndarray:
    """Barycentric parameters (about the frame origin) of a body from its central inertia."""
    c = np.asarray(com, dtype=float)
    about = central + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([mass, *(mass * c), about[0, 0], about[1, 1], about[2, 2], about[0, 1], about[0, 2], about[1, 2]])


def ball(mass: float, density: float, com=(0.0, 0.0, 0.0)) -> np.ndarray:
    r = (3 * mass / (4 * math.pi * density)) ** (1 / 3)
    return body(mass, com, 0.4 * mass * r**2 * np.eye(3))  # uniform ball: I = (2/5) m r^2


def box(sizes, density: float, com=(0.0, 0.0, 0.0)) -> np.ndarray:
    a, b, c = sizes
    mass = density * a * b * c
    return body(mass, com, mass / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b]))


def test_density_bound_on_bodies_of_known_density():
    # a uniform ball meets the bound with equality, wherever it sits
    for m in (0.1, 2.0, 50.0):
        assert abs(density_margin(ball(m, STEEL, (0.3, -0.1, 0.2)), STEEL)) < 1e-12 * max(1.0, m)
    # a uniform steel box (cube, plate, rod) passes; a ball twice as dense, and a point mass, fail
    for sizes in ((0.1, 0.1, 0.1), (0.3, 0.2, 0.02), (0.5, 0.03, 0.03)):
        assert density_margin(box(sizes, STEEL, (0.1, 0.0, 0.0)), STEEL) > 0
    assert density_margin(ball(2.0, 2 * STEEL), STEEL) < 0
    assert density_margin(body(1.0, (0.2, 0.0, 0.0), np.zeros((3, 3))), STEEL) < 0
    # aluminium passes a steel cap; steel fails an aluminium one
    assert density_margin(box((0.1, 0.1, 0.1), 2700.0), STEEL) > 0
    assert density_margin(box((0.1, 0.1, 0.1), STEEL), 2700.0) < 0
    # the coefficient: (3/5) m r^2 with r the radius of a ball of that mass and density
    m = 3.0
    r = (3 * m / (4 * math.pi * STEEL)) ** (1 / 3)
    assert math.isclose(density_coefficient(STEEL) * m ** (5 / 3), 0.6 * m * r * r, rel_tol=1e-12)


@pytest.mark.parametrize("factor, feasible", [(1.01, True), (0.99, False)])
def test_density_cone_accepts_exactly_the_bodies_the_bound_accepts(factor, feasible):
    # the convex constraint of the program, on a body pinned to a ball's parameters with its
    # second moments scaled: just above the ball's is admitted, just below is not
    target = ball(2.0, STEEL, (0.1, 0.05, 0.0))
    centre = target[1:4] / target[0]
    pinned = body(2.0, centre, factor * 0.4 * 2.0 * ((3 * 2.0 / (4 * math.pi * STEEL)) ** (1 / 3)) ** 2 * np.eye(3))
    x = cp.Variable(10)
    problem = cp.Problem(cp.Minimize(0), [x == pinned, *_dense_enough(x, STEEL, 0.5)])
    status = _solve(problem)  # the program's own solver chain (Clarabel, then SCS)
    assert status.startswith("optimal") is feasible, status


def structure_kept(result, keep: float) -> None:
    """design - keep * original is a physical body inside the envelope, no denser than steel;
    the added mass is within the bound (checked on the numbers, not the program's word)."""
    phi0 = barycentric_parameters(result.original)
    phi = barycentric_parameters(result.modified)
    for k in range(result.original.dof):
        if np.allclose(phi[k], phi0[k], rtol=0, atol=1e-12):
            continue
        moved = phi[k] - (keep * phi0[k] if not result.counterweights else phi0[k])
        if moved[0] <= 1e-9:
            continue
        scale = max(phi0[k, 0], 1.0) * 1e-7
        assert np.linalg.eigvalsh(pseudo_inertia(moved)).min() > -scale, k
        if result.envelopes:
            assert needed_scale(moved, result.envelopes[k]) <= 1 + 1e-5, k
        assert density_margin(moved, STEEL) > -scale, k
    assert result.added_mass <= sum(lk.inertial.mass for lk in result.original.links) * (1 + 1e-6)


def pin_gim_spread(path, q_samples: int = 200, robot=None) -> tuple[float, float]:
    """Pinocchio, on the written file: the largest spread of a GIM element, and the GIM scale
    (configurations over a full turn, or within ``robot``'s joint limits)."""
    from dynsimp.synthesis.requirements import sample_configurations

    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    rng = np.random.default_rng(5)
    Q = (rng.uniform(-math.pi, math.pi, (q_samples, model.nv)) if robot is None
         else sample_configurations(robot, q_samples, rng))
    Ms = []
    for q in Q:
        Ms.append(pin.crba(model, data, pin_config(model, q)).copy())
    Ms = np.array(Ms)
    Ms = np.triu(Ms) + np.transpose(np.triu(Ms, 1), (0, 2, 1))
    return float(np.ptp(Ms, axis=0).max()), float(np.abs(np.diagonal(Ms, axis1=1, axis2=2)).max())


def test_counterweight_is_one_box_no_denser_than_steel_and_pinocchio_agrees(tmp_path):
    arm = models.planar2r()
    # the default forearm envelope is 14 cm thick: 10 cm more lets a steel box do it, all of the box
    # inside the envelope (2 cm more was enough for its moments only: its corners stuck out)
    result = dynsimp.simplify(arm, "invariant", freedom="counterweights", configurations=CONF, envelope_margin=0.1,
                              fixes=False)
    assert result.feasible, result.reason
    assert result.limits.keep == 0.5 and result.limits.density == STEEL
    assert result.limits.max_added_mass == pytest.approx(sum(lk.inertial.mass for lk in arm.links))
    structure_kept(result, 0.5)
    out = tmp_path / "cw.urdf"
    result.save(out)
    spread, scale = pin_gim_spread(out)
    assert spread < 1e-6 * scale
    # written as one rigid body: its inertial is that of a uniform box of the visual's size (closed
    # form m (b^2 + c^2) / 12 about its own axes), and that box is no denser than steel
    import xml.etree.ElementTree as ET

    [link] = [lk for lk in ET.parse(out).getroot().findall("link") if lk.get("name").endswith("_counterweight")]
    m = float(link.find("inertial/mass").get("value"))
    a, b, c = (float(v) for v in link.find("visual/geometry/box").get("size").split())
    inertia = {k: float(v) for k, v in link.find("inertial/inertia").attrib.items()}
    expected = {"ixx": m * (b * b + c * c) / 12, "iyy": m * (a * a + c * c) / 12, "izz": m * (a * a + b * b) / 12}
    for key, value in expected.items():
        assert inertia[key] == pytest.approx(value, rel=1e-6, abs=1e-12)
    assert max(abs(inertia[k]) for k in ("ixy", "ixz", "iyz")) < 1e-9 * max(expected.values())
    assert m == pytest.approx(result.added_mass, rel=1e-9) and m > 0.1
    assert m / (a * b * c) <= STEEL * (1 + 1e-6)
    data = result.to_dict()
    assert data["limits"]["keep"] == 0.5 and data["limits"]["binding"] == []


def test_counterweight_box_bound_names_density_and_a_proved_room_fix():
    # in the default envelope, a steel box that does it does not fit: density binds (with the added
    # mass: lifting the density alone leaves only a point mass at the 3 kg bound at the envelope's
    # very tip, which the corner condition does not admit), and room behind joint 2 is proved by
    # solving again
    result = dynsimp.simplify(models.planar2r(), "invariant", freedom="counterweights", configurations=CONF,
                              fixes="room")
    assert not result.feasible and result.limits.binding == ("density", "max_added_mass") and result.limits.jointly
    assert "density" in result.reason and "numerical" not in result.reason
    proved = [f for f in result.fixes if f["feasible"]]
    assert {f["kind"] for f in proved} == {"limit", "room"}
    room = next(f for f in proved if f["kind"] == "room")
    again = dynsimp.simplify(models.planar2r(), "invariant", freedom="counterweights", configurations=CONF,
                             envelope_overrides={2: envelope_from_spec(room["envelope"])}, fixes=False)
    assert again.feasible and all(cw.density <= STEEL * (1 + 1e-6) for cw in again.counterweights)


def test_seed_counterweights_no_longer_add_a_ton():
    # 1,719 kg without the limits (inside the envelopes' moment bound); with them: infeasible, and
    # with the limits lifted too, since the box of such a counterweight does not fit in the
    # envelopes (its moments did); without envelopes a design exists
    result = dynsimp.simplify(models.saha3(), "invariant", freedom="counterweights", configurations=CONF, fixes=False)
    assert not result.feasible
    assert "envelope" in result.reason and "numerical" not in result.reason
    lifted = dynsimp.simplify(models.saha3(), "invariant", freedom="counterweights", configurations=CONF,
                              density=None, max_added_mass=None, fixes=False)
    assert not lifted.feasible and "envelope" in lifted.reason
    unbounded = dynsimp.simplify(models.saha3(), "invariant", freedom="counterweights", configurations=CONF,
                                 density=None, max_added_mass=None, envelopes=False, fixes=False)
    assert unbounded.feasible  # (6.5 kg at the program's distance bound, one reach)


def test_keep_one_freezes_and_keep_zero_is_free_redistribution():
    arm = models.planar2r()
    free = dynsimp.simplify(arm, "invariant", keep=0.0, density=None, configurations=CONF, fixes=False)
    assert free.feasible
    frozen = dynsimp.simplify(arm, "invariant", keep=1.0, configurations=CONF, fixes=False)
    assert not frozen.feasible and frozen.modified is None
    half = dynsimp.simplify(arm, "invariant", configurations=CONF, fixes=False)
    assert not half.feasible and "keep" in half.limits.binding


def test_bad_limits_are_one_line_errors():
    for args, words in (
        (["--keep", "1.5"], "--keep"),
        (["--density", "heavy"], "--density"),
        (["--density", "-3"], "--density"),
        (["--max-added-mass", "lots"], "--max-added-mass"),
        (["--kinematics", "a9=0"], "--kinematics"),
        (["--kinematics", "a2"], "--kinematics"),
    ):
        done = runner.invoke(app, ["simplify", "planar2r", "--goal", "invariant", *args])
        assert done.exit_code == 2, (args, done.output)
        assert done.stderr.startswith("dynsimp: error:") and words in done.stderr and "Traceback" not in done.output


def test_fixed_tool_is_designed_and_verified_with_the_tool(tmp_path):
    # planar2r invariant with a 1 kg tool at the tip: the range 0..1 is impossible (the tool's own
    # contribution varies), the fixed tool is not: the design carries it, Pinocchio agrees
    arm = models.planar2r()
    where = (0.0, 0.0, 0.0)
    ranged = dynsimp.simplify(arm, "invariant", payload="0..1@0,0,0", configurations=CONF, keep=0.0, density=None)
    assert not ranged.feasible and ranged.structural
    fixed = dynsimp.simplify(arm, "invariant", payload="1@0,0,0", configurations=CONF, keep=0.0, density=None,
                             fixes=False, envelopes=False)  # balancing the tool needs room behind joint 2
    assert fixed.feasible, fixed.reason
    assert [c["mass"] for c in fixed.payload_checks] == [0.5, 1.0, 1.5]
    assert [c["meets"] for c in fixed.payload_checks] == [False, True, False]
    # Pinocchio on the written design with a 1 kg point mass at the tip frame: GIM constant
    out = tmp_path / "tool.urdf"
    from dynsimp.synthesis.payload import with_payload

    with_tool = fixed.modified.with_inertials(
        [lk.inertial for lk in with_payload(fixed.modified, 1.0, where).links]
    )
    from dynsimp.io.urdf import to_urdf

    out.write_text(to_urdf(with_tool))
    spread, scale = pin_gim_spread(out)
    assert spread < 1e-6 * scale
    # and without the tool it is not constant (the design depends on the tool)
    bare = tmp_path / "bare.urdf"
    bare.write_text(to_urdf(fixed.modified))
    spread_bare, _ = pin_gim_spread(bare)
    assert spread_bare > 1e-3 * scale
    assert Payload.parse("1@0,0,0").fixed and not Payload.parse("0..1@0,0,0").fixed


def test_seed_invariant_lists_a2_zero_among_proved_fixes():
    result = dynsimp.simplify(models.saha3(), "invariant", configurations=CONF)
    assert not result.feasible
    proved = [fix for fix in result.fixes if fix["feasible"]]
    assert any(fix["change"].startswith("a2 = 0") for fix in proved), result.fixes
    fix = next(fix for fix in proved if fix["change"].startswith("a2 = 0"))
    assert fix["option"].startswith("--kinematics a2=0")
    assert fix["reach"][1] < fix["reach"][0]  # the arm is shorter: the price in workspace


def test_kinematics_a2_zero_writes_a_design_pinocchio_finds_constant(tmp_path):
    # with a2 = 0, link 2 is redesigned whole; link 3 keeps half its body and needs room behind
    # joint 3 (the fix the seed's verdict lists); written as URDF, checked by Pinocchio's parser
    seed = dynsimp.simplify(models.saha3(), "invariant", configurations=CONF)
    fix = next(f for f in seed.fixes if f["feasible"] and f["change"].startswith("a2 = 0"))
    out = tmp_path / "a2.urdf"
    args = ["simplify", "saha3", "--goal", "invariant", *fix["option"].split(), "--out", str(out), "--json"]
    done = runner.invoke(app, args)
    assert done.exit_code == 0, done.output
    import json

    data = json.loads(done.stdout)
    assert data["feasible"] and data["kinematics"]["redesigned_whole"] == [2]
    assert data["limits"]["redesigned_whole"] == [2]
    spread, scale = pin_gim_spread(out)
    assert spread < 1e-6 * scale
    model = pin.buildModelFromUrdf(str(out))
    # the written kinematics: joint 3 now sits on joint 2's axis (a2 = 0)
    data_pin = model.createData()
    pin.forwardKinematics(model, data_pin, pin_config(model, np.array([0.0, 0.7, -0.4])))
    ids = [model.getJointId(name) for name in model.names[1:]]
    assert np.allclose(data_pin.oMi[ids[1]].translation, data_pin.oMi[ids[2]].translation, atol=1e-9)


def test_subnormal_mass_names_file_and_link(tmp_path):
    from pathlib import Path

    source = (Path(__file__).resolve().parents[1] / "examples" / "saha3.yaml").read_text()
    assert source.count("mass: 2.0") == 1  # link 2's
    path = tmp_path / "tiny.yaml"
    path.write_text(source.replace("mass: 2.0", "mass: 1.0e-320"))
    done = runner.invoke(app, ["simplify", str(path), "--goal", "invariant"])
    assert done.exit_code == 2, done.output
    assert str(path) in done.stderr and "link2" in done.stderr and "Traceback" not in done.output


URDF_HUGE_LIMITS = """<robot name="r2">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><origin xyz="0.2 0 0"/>
    <inertia ixx="0.001" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/><origin xyz="0.15 0 0"/>
    <inertia ixx="0.001" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-1e308" upper="1e308" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-1e308" upper="1e308" effort="1" velocity="1"/></joint>
</robot>
"""


def test_huge_revolute_limits_are_a_full_turn(tmp_path):
    path = tmp_path / "huge.urdf"
    path.write_text(URDF_HUGE_LIMITS)
    done = runner.invoke(app, ["simplify", str(path), "--goal", "invariant", "--json"])
    assert done.exit_code == 0, done.output
    assert "Traceback" not in done.output


def test_envelope_overrides_of_the_wrong_type_are_a_type_error():
    with pytest.raises(TypeError, match="envelope_overrides must map"):
        dynsimp.simplify(models.saha3(), "invariant", envelope_overrides="2:sphere:0.3", configurations=CONF)
    with pytest.raises(TypeError, match="must be an Envelope"):
        dynsimp.simplify(models.saha3(), "invariant", envelope_overrides={2: "sphere"}, configurations=CONF)


def test_best_effort_with_a_range_reports_the_reduction_with_the_payload(tmp_path):
    # planar2r invariant for any payload 0..1 kg at the tip cannot hold; the best effort's figures
    # are those of the worse end of the range, never better than Pinocchio finds with 1 kg on
    from dynsimp.io.urdf import to_urdf
    from dynsimp.synthesis.payload import with_payload

    arm = models.planar2r()
    result = dynsimp.simplify(arm, "invariant", payload="0..1@0,0,0", best_effort=True, configurations=CONF,
                              envelopes=False, fixes=False)
    assert not result.feasible and result.modified is not None
    loaded = tmp_path / "loaded.urdf"
    loaded.write_text(to_urdf(with_payload(result.modified, 1.0, (0.0, 0.0, 0.0))))
    spread_loaded, _ = pin_gim_spread(loaded, robot=arm)
    bare = tmp_path / "bare.urdf"
    bare.write_text(to_urdf(result.modified))
    spread_bare, _ = pin_gim_spread(bare, robot=arm)
    worst = max(spread_loaded, spread_bare)
    assert result.verification.max_gim_spread >= 0.95 * worst
    original_loaded = tmp_path / "original.urdf"
    original_loaded.write_text(to_urdf(with_payload(arm, 1.0, (0.0, 0.0, 0.0))))
    spread_original, _ = pin_gim_spread(original_loaded, robot=arm)
    # the reduction reported is no better than the one Pinocchio measures at the worse end
    assert result.reduction["max_gim_spread"] <= 1 - worst / (1.05 * spread_original)


def test_parts_behind_locked_joints_are_fixed_bodies_so_the_design_can_be_written(tmp_path):
    # so101 ends at the gripper; its jaw hangs behind a locked joint and is written back as it
    # is, so the program designs the gripper's own body with the jaw as a fixed, known body
    import xml.etree.ElementTree as ET

    from robot_data import erd_path

    urdf = erd_path("so_arm_description/urdf/so101.urdf")
    robot = dynsimp.load(urdf, tip="gripper_frame_link")
    result = dynsimp.simplify(robot, "balanced", envelopes=False, keep=0.0, density=None, configurations=CONF,
                              fixes=False)
    assert result.feasible, result.reason
    out = tmp_path / "so101-balanced.urdf"
    result.save(out)  # refused before: "what is left for this link is not physical"
    jaw = "moving_jaw_so101_v1_link"
    before = ET.parse(urdf).getroot().find(f"link[@name='{jaw}']/inertial")
    after = ET.parse(out).getroot().find(f"link[@name='{jaw}']/inertial")
    assert ET.tostring(before) == ET.tostring(after)  # the jaw kept as it is
    model = pin.buildModelFromUrdf(str(out))
    model = pin.buildReducedModel(model, list(range(robot.dof + 1, model.njoints)), pin.neutral(model))
    data = model.createData()
    rng = np.random.default_rng(2)
    weight = 9.81 * sum(lk.inertial.mass for lk in robot.links)
    for _ in range(50):
        q = pin_config(model, rng.uniform(-1.5, 1.5, model.nv))
        assert np.abs(pin.computeGeneralizedGravity(model, data, q)).max() < 1e-8 * weight


def test_room_beside_a_link_is_tried_on_both_sides():
    from dynsimp.synthesis.envelopes import link_envelopes
    from dynsimp.synthesis.fixes import DIRECTIONS, room_envelope, side_direction

    arm = models.planar2r()
    env = link_envelopes(arm)[1]
    assert {"aside", "opposite"} <= set(DIRECTIONS)
    u = side_direction(arm, 1, env, "aside")
    assert np.allclose(side_direction(arm, 1, env, "opposite"), -u)
    # the envelope's own extent along u, from its semi-axes (closed form of an ellipsoid's support)
    R = env.rotation
    half = float(np.linalg.norm(env.semi_axes * (R.T @ u)))
    lo, hi = float(env.centre @ u) - half, float(env.centre @ u) + half
    for direction, sign in (("aside", 1.0), ("opposite", -1.0)):
        grown = room_envelope(arm, 1, env, direction, 0.1)
        corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
        points = (corners * np.array(grown.size)) @ grown.rotation.T + grown.centre
        reach = points @ u
        # 0.1 m more on its own side, nothing more on the other
        assert (reach.max() if sign > 0 else -reach.min()) == pytest.approx((hi if sign > 0 else -lo) + 0.1)
        assert (reach.min() if sign > 0 else -reach.max()) == pytest.approx(lo if sign > 0 else -hi)


def test_a_limit_that_binds_is_named_not_numerical_difficulty():
    # every requirement holds alone without the limits: the verdict names the one that binds
    frozen = dynsimp.simplify(models.planar2r(), "invariant", keep=1.0, configurations=CONF, fixes=False)
    assert not frozen.feasible and frozen.limits.binding == ("keep",)
    assert "--keep" in frozen.reason and "numerical" not in frozen.reason


def test_masses_kept_offer_the_other_freedoms_proved(tmp_path):
    arm = models.planar2r()
    result = dynsimp.simplify(arm, "invariant", configurations=CONF)
    free = next(f for f in result.fixes if f["kind"] == "freedom" and f["option"] == "--freedom free")
    assert free["feasible"]
    again = dynsimp.simplify(arm, "invariant", freedom="free", configurations=CONF, fixes=False)
    assert again.feasible
    structure_kept(again, 0.5)
    again.save(tmp_path / "free.urdf")
    spread, scale = pin_gim_spread(tmp_path / "free.urdf")
    assert spread < 1e-8 * scale


def test_a_kinematic_obstacle_on_a_real_arm_offers_the_joint_block_it_leaves(tmp_path):
    # UR5: the wrist axes' angles change, so no inertia makes the whole GIM constant; the largest
    # block the kinematics leaves is proved by solving again, and Pinocchio agrees on the file
    from robot_data import erd_path

    urdf = erd_path("ur_description/urdf/ur5_robot.urdf")
    ur5 = dynsimp.load(urdf, tip="tool0")
    result = dynsimp.simplify(ur5, "invariant", freedom="free", configurations=CONF)
    assert not result.feasible and result.structural
    block = next(f for f in result.fixes if f["kind"] == "joints")
    assert block["feasible"] and block["option"].startswith("--joints ")
    joints = block["option"].split()[1]
    again = dynsimp.simplify(ur5, "invariant", freedom="free", joints=joints, configurations=CONF, fixes=False)
    assert again.feasible and again.changes
    structure_kept(again, 0.5)
    out = tmp_path / "ur5.urdf"
    again.save(out)
    model = pin.buildModelFromUrdf(str(out))
    data = model.createData()
    first, _, last = joints.partition("-")
    first, last = int(first), int(last or first)
    rng = np.random.default_rng(5)
    Ms = np.array([pin.crba(model, data, pin_config(model, rng.uniform(-3, 3, model.nv))) for _ in range(100)])
    Ms = np.triu(Ms) + np.transpose(np.triu(Ms, 1), (0, 2, 1))
    B = Ms[:, first - 1:last, first - 1:last]
    assert np.ptp(B, axis=0).max() < 1e-8 * np.abs(np.diagonal(Ms, axis1=1, axis2=2)).max()
