"""Envelopes: where a link's mass may be (dynsimp.model.Envelope, dynsimp.io.geometry,
dynsimp.synthesis.envelopes, the ``envelopes=`` hook of the design program).

The checks are independent of the code's quadrics: a body is inside an ellipsoid (centre ``c``,
axes ``R``, semi-axes ``a``) exactly when its mean ``mu`` and covariance ``C`` satisfy
``tr(A C) + (mu - c)^T A (mu - c) <= 1`` with ``A = R diag(1/a^2) R^T`` (the expected normalized
squared distance, a statistical statement; Wensing et al. 2018), computed here from Pinocchio's
inertia of the written URDF; geometry is checked against mesh vertices placed by Pinocchio's
collision model.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import trimesh
from typer.testing import CliRunner

import dynsimp
from dynsimp import models
from dynsimp.cli import app
from dynsimp.io.geometry import collision_envelopes, minimum_volume_ellipsoid, parse_envelope_option, resolve_mesh_path
from dynsimp.io.modelfile import parse_model, to_model_text
from dynsimp.io.urdf import parse_urdf
from dynsimp.model import Envelope, ModelError, Origin, rpy_matrix
from dynsimp.synthesis.envelopes import default_envelope, link_envelopes, quadrics
from dynsimp.synthesis.requirements import reach
from no_envelopes import without_limits as simplify
from robot_data import erd_path

pytestmark = pytest.mark.filterwarnings("ignore:Solution may be inaccurate")
CONF = 2000
#: the limits lifted on the command line (tests/test_limits.py is about them)
LIFTED_FLAGS = ("--keep", "0", "--density", "none", "--max-added-mass", "none")


def ellipsoid_distance(mass: float, mean: np.ndarray, covariance: np.ndarray, env: Envelope) -> float:
    """E[|diag(1/a) R^T (x - c)|^2] of a body, from the envelope's own numbers (not its quadrics)."""
    R = rpy_matrix(env.origin.rpy)
    c = np.asarray(env.origin.xyz)
    if env.kind == "sphere":
        a = np.full(3, env.size[0])
    elif env.kind == "ellipsoid":
        a = np.asarray(env.size)
    elif env.kind == "box":  # the box's circumscribed ellipsoid: sqrt(3) times the half sizes
        a = math.sqrt(3.0) * np.asarray(env.size) / 2.0
    else:
        raise AssertionError(env.kind)
    A = R @ np.diag(1.0 / a**2) @ R.T
    d = mean - c
    return float(np.trace(A @ covariance) + d @ A @ d)


def body_statistics(mass: float, com, central_inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and covariance of a body's mass distribution: C = (tr(I)/2 1 - I) / m."""
    return np.asarray(com, dtype=float), (np.trace(central_inertia) / 2.0 * np.eye(3) - central_inertia) / mass


def slab_distance(mean, covariance, normal, centre, half) -> float:
    n = np.asarray(normal, dtype=float)
    d = n @ (mean - centre)
    return float((n @ covariance @ n + d * d) / half**2)


# ---------------------------------------------------------------------------------------------
# the quadrics


def test_quadrics_agree_with_point_masses_inside_and_outside():
    rng = np.random.default_rng(3)
    for _ in range(20):
        kind = str(rng.choice(["box", "cylinder", "sphere", "ellipsoid"]))
        count = {"box": 3, "cylinder": 2, "sphere": 1, "ellipsoid": 3}[kind]
        place = Origin(tuple(rng.uniform(-0.3, 0.3, 3)), tuple(rng.uniform(-3, 3, 3)))
        env = Envelope(kind, tuple(rng.uniform(0.05, 0.5, count)), place)
        # points sampled in a big box, sorted by the shape's own membership test written here
        local = rng.uniform(-0.6, 0.6, (4000, 3))
        s = np.asarray(env.size)
        if kind == "box":
            inside = np.all(np.abs(local) <= s / 2, axis=1)
        elif kind == "cylinder":
            inside = (np.hypot(local[:, 0], local[:, 1]) <= s[0]) & (np.abs(local[:, 2]) <= s[1] / 2)
        elif kind == "sphere":
            inside = np.linalg.norm(local, axis=1) <= s[0]
        else:
            inside = np.sum((local / s) ** 2, axis=1) <= 1
        points = local @ rpy_matrix(env.origin.rpy).T + np.asarray(env.origin.xyz)
        for chosen, expect_inside in ((points[inside], True), (points[~inside], False)):
            if len(chosen) < 4:
                continue
            pick = chosen[rng.choice(len(chosen), 4, replace=False)]
            masses = rng.uniform(0.1, 2.0, 4)
            lifted = np.column_stack([pick, np.ones(4)])
            J = (lifted * masses[:, None]).T @ lifted
            forms = [float(np.sum(J * Q)) for Q, _ in quadrics(env)]
            if expect_inside:
                assert min(forms) >= -1e-12, (kind, forms)
            elif kind in ("sphere", "ellipsoid"):
                # all four points outside an ellipsoid: the expected normalized distance exceeds 1
                assert forms[0] < 0, (kind, forms)


def test_cylinder_and_box_bounding_ellipsoids_are_the_smallest():
    # closed forms derived by hand: a box's corners at sqrt(3) e; a cylinder's rims minimize
    # a^2 c subject to r^2/a^2 + h^2/c^2 = 1 at a = sqrt(3/2) r, c = sqrt(3) h
    box = Envelope("box", (0.2, 0.4, 0.6))
    assert np.allclose(box.semi_axes, np.sqrt(3) * np.array([0.1, 0.2, 0.3]))
    cyl = Envelope("cylinder", (0.1, 0.8))
    assert np.allclose(cyl.semi_axes, [math.sqrt(1.5) * 0.1, math.sqrt(1.5) * 0.1, math.sqrt(3) * 0.4])
    rim = np.array([[0.1 * math.cos(t), 0.1 * math.sin(t), z] for t in np.linspace(0, 6, 7) for z in (-0.4, 0.4)])
    assert np.allclose(np.sum((rim / cyl.semi_axes) ** 2, axis=1), 1.0)
    # and the same from the general minimum-volume ellipsoid of the 8 box corners
    corners = np.array([[x, y, z] for x in (-0.1, 0.1) for y in (-0.2, 0.2) for z in (-0.3, 0.3)])
    _, _, axes = minimum_volume_ellipsoid(corners)
    assert np.allclose(np.sort(axes), np.sort(box.semi_axes), rtol=1e-3)


def test_default_envelope_segment_and_original_inside():
    arm = models.saha3()
    length = reach(arm)
    env = default_envelope(arm, 1, length)  # link 2: from joint 2 (-a2, 0, 0) to joint 3 (origin)
    a2 = arm.joints[1].dh.a
    assert env.kind == "ellipsoid"
    assert np.allclose(env.origin.xyz, [-a2 / 2, 0, 0])
    r = 0.1 * length
    assert np.allclose(env.size, [a2 / 2 + r, r, r])
    for k, lk in enumerate(arm.links):
        e = default_envelope(arm, k, length)
        i = lk.inertial
        mean, cov = body_statistics(i.mass, i.com, i.tensor)
        assert ellipsoid_distance(i.mass, mean, cov, e) <= 1 + 1e-6  # the original always fits


# ---------------------------------------------------------------------------------------------
# the synthesis inside envelopes


LINK2_BOX = "2:box:0.96,0.72,0.12:-0.4,0,0"  # room behind joint 2 and across the link, for saha3


def test_seed_arm_goal_is_reported_outside_link2_and_growth_is_minimal():
    arm = models.saha3()
    result = simplify(arm, "invariant", configurations=CONF)
    assert not result.feasible
    growth = result.envelope_growth
    assert growth is not None and growth["minimal"]
    assert [row["link"] for row in growth["links"]] == [2]
    assert "link 2" in result.reason and "outside the envelopes" in result.reason
    s = growth["scale"]
    assert 2.0 < s < 20.0
    base = link_envelopes(arm)[1]
    bigger = simplify(arm, "invariant", configurations=CONF, envelope_overrides={2: base.scaled(s * 1.002)})
    assert bigger.feasible, bigger.reason
    smaller = simplify(arm, "invariant", configurations=CONF, envelope_overrides={2: base.scaled(s * 0.99)})
    assert not smaller.feasible and smaller.envelope_growth["scale"] > 1.0
    # without envelopes the same goal is met (today's behaviour)
    assert simplify(arm, "invariant", configurations=CONF, envelopes=False).feasible


def _check_written(result, tmp_path, envelopes) -> None:
    """Pinocchio on the written URDF: GIM constant, and every link's body inside its envelope."""
    path = tmp_path / "design.urdf"
    result.save(path)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    rng = np.random.default_rng(0)
    Ms = []
    for q in rng.uniform(-3, 3, (60, model.njoints - 1)):
        parts = [[math.cos(v), math.sin(v)] if model.joints[k + 1].nq == 2 else [v] for k, v in enumerate(q)]
        qc = np.concatenate(parts)
        Ms.append(pin.crba(model, data, qc).copy())
    Ms = np.array(Ms)
    assert np.ptp(Ms, axis=0).max() < 1e-8 * np.abs(Ms).max()
    robot = result.original
    for k, env in enumerate(envelopes):
        if env is None:
            continue
        inertia = model.inertias[k + 1]
        # Pinocchio's body is in the URDF joint frame; the envelope in dynsimp's link frame:
        # x_link = post^-1 x_joint (standard DH: the distal frame)
        post = robot.placements[k][2]
        back = np.linalg.inv(post)
        com = back[:3, :3] @ inertia.lever + back[:3, 3]
        central = back[:3, :3] @ inertia.inertia @ back[:3, :3].T
        mean, cov = body_statistics(inertia.mass, com, central)
        assert ellipsoid_distance(inertia.mass, mean, cov, env) <= 1 + 1e-6, (k + 1, env)
        if env.kind == "box":
            R = rpy_matrix(env.origin.rpy)
            for axis in range(3):
                assert slab_distance(mean, cov, R[:, axis], np.asarray(env.origin.xyz), env.size[axis] / 2) <= 1 + 1e-6


def test_design_inside_a_box_is_checked_by_pinocchio(tmp_path):
    arm = models.saha3()
    link, box = parse_envelope_option(LINK2_BOX)
    free = simplify(arm, "invariant", configurations=CONF, envelopes=False)
    result = simplify(arm, "invariant", configurations=CONF, envelope_overrides={link: box})
    assert result.feasible, result.reason
    rows = {row["link"]: row for row in result.envelope_rows()}
    assert rows[2]["scale_design"] <= 1 + 1e-6 and rows[3]["scale_design"] <= 1 + 1e-6
    # link 3's default envelope binds: the design found without envelopes makes link 3 a disc
    # wider than it
    i = free.modified.links[2].inertial
    mean, cov = body_statistics(i.mass, i.com, i.tensor)
    assert ellipsoid_distance(i.mass, mean, cov, result.envelopes[2]) > 1.1
    i = result.modified.links[2].inertial
    mean, cov = body_statistics(i.mass, i.com, i.tensor)
    assert ellipsoid_distance(i.mass, mean, cov, result.envelopes[2]) <= 1 + 1e-6
    _check_written(result, tmp_path, result.envelopes)


def test_counterweights_stay_in_their_envelope():
    arm = models.saha3()
    # each counterweight is written as one uniform box, all of it inside the envelope: with link
    # 3's default envelope (a 0.215 m ellipsoid) the boxes the goal needs stick out (issue 15), so
    # link 3 gets room behind joint 3 too
    overrides = dict(parse_envelope_option(text) for text in (LINK2_BOX, "3:ellipsoid:0.6,0.3,0.3:-0.15,0,0"))
    result = simplify(arm, "invariant", freedom="counterweights", configurations=CONF, envelope_overrides=overrides)
    assert result.feasible, result.reason
    assert {c.link for c in result.counterweights} == {2, 3}
    for k in (2, 3):
        [weight] = [c for c in result.counterweights if c.link == k]  # one rigid body per link
        mass, mean = weight.mass, np.asarray(weight.position)
        # its second moment about its centre, from its central inertia: Sigma_c = tr(I)/2 E - I
        tensor = weight.inertial.tensor
        cov = (np.trace(tensor) / 2 * np.eye(3) - tensor) / mass
        env = result.envelopes[k - 1]
        assert ellipsoid_distance(mass, mean, cov, env) <= 1 + 1e-6, k
        R = rpy_matrix(env.origin.rpy)
        # the box written (uniform: half sides sqrt(3 s_i) along the principal axes of cov), corner by corner
        spread, axes = np.linalg.eigh(cov)
        half_sides = np.sqrt(3 * np.clip(spread, 0.0, None))
        for signs in np.array(np.meshgrid(*[[-1.0, 1.0]] * 3)).T.reshape(-1, 3):
            local = R.T @ (mean + axes @ (signs * half_sides) - np.asarray(env.origin.xyz))
            reach = np.abs(local) / (np.asarray(env.size) / 2) if env.kind == "box" else None
            inside = reach.max() if reach is not None else np.linalg.norm(local / np.asarray(env.size))
            assert inside <= 1 + 1e-6, (k, signs, inside)
        for axis in range(3):  # link 2's box: its slabs too
            if env.kind == "box":
                half = env.size[axis] / 2
                assert slab_distance(mean, cov, R[:, axis], np.asarray(env.origin.xyz), half) <= 1 + 1e-6


def test_margin_grows_every_envelope():
    arm = models.saha3()
    plain, grown = link_envelopes(arm), link_envelopes(arm, margin=0.05)
    for a, b in zip(plain, grown, strict=True):
        assert np.allclose(np.asarray(b.size) - np.asarray(a.size), 0.05)


# ---------------------------------------------------------------------------------------------
# collision geometry and meshes


URDF_TEMPLATE = """<robot name="meshy">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="arm">
    <collision><origin xyz="0.1 0 0" rpy="0 0 0.5"/><geometry><mesh filename="{mesh}" {scale}/></geometry></collision>
    <inertial><origin xyz="0.1 0 0"/><mass value="1"/>
      <inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="weld" type="fixed"><parent link="arm"/><child link="tool"/>
    <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/></joint>
  <link name="tool">
    <collision><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision>
  </link>
</robot>"""


@pytest.mark.parametrize("suffix", ["stl", "obj"])
def test_mesh_and_welded_link_union(suffix, tmp_path):
    mesh = trimesh.creation.box(extents=(0.2, 0.1, 0.05))
    pkg = tmp_path / "ws" / "my_pkg"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "urdf").mkdir()
    mesh.export(pkg / "meshes" / f"part.{suffix}")
    text = URDF_TEMPLATE.format(mesh=f"package://my_pkg/meshes/part.{suffix}", scale='scale="2 1 1"')
    (pkg / "urdf" / "r.urdf").write_text(text)
    robot = dynsimp.load(pkg / "urdf" / "r.urdf")
    env = collision_envelopes(robot)[0]
    assert env.kind == "ellipsoid" and env.box is not None
    # the mesh, scaled and placed, and the welded tool's cylinder rims must all be inside
    place = Origin((0.1, 0, 0), (0, 0, 0.5)).matrix
    verts = (mesh.vertices * [2, 1, 1]) @ place[:3, :3].T + place[:3, 3]
    tool = Origin((0.3, 0, 0), (0, math.pi / 2, 0)).matrix
    t = np.linspace(0, 2 * math.pi, 50)
    rim = np.vstack([np.column_stack([0.02 * np.cos(t), 0.02 * np.sin(t), np.full(50, z)]) for z in (-0.05, 0.05)])
    rim = rim @ tool[:3, :3].T + tool[:3, 3]
    points = np.vstack([verts, rim])
    R, c, a = rpy_matrix(env.origin.rpy), np.asarray(env.origin.xyz), np.asarray(env.size)
    assert np.all(np.sum((((points - c) @ R) / a) ** 2, axis=1) <= 1 + 1e-9)
    # and it is tight: some point lies on its surface (a minimum-volume ellipsoid touches its points)
    assert np.max(np.sum((((points - c) @ R) / a) ** 2, axis=1)) > 0.98


def test_single_primitive_is_kept_exactly():
    text = URDF_TEMPLATE.replace('<mesh filename="{mesh}" {scale}/>', '<box size="0.2 0.1 0.05"/>')
    text = text.replace('<geometry><cylinder radius="0.02" length="0.1"/></geometry>', "<geometry/>")
    text = text.replace("<collision><geometry/></collision>", "")
    robot = parse_urdf(text)
    env = collision_envelopes(robot)[0]
    assert env.kind == "box" and env.size == (0.2, 0.1, 0.05)
    assert env.origin.xyz == (0.1, 0.0, 0.0) and env.origin.rpy == (0.0, 0.0, 0.5)


def test_package_paths_next_to_the_file_and_through_ros_package_path(tmp_path, monkeypatch):
    pkg = tmp_path / "ws" / "my_pkg"
    (pkg / "meshes").mkdir(parents=True)
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(pkg / "meshes" / "a.stl")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    found, _ = resolve_mesh_path("package://my_pkg/meshes/a.stl", pkg / "urdf")
    assert found == pkg / "meshes" / "a.stl"
    assert resolve_mesh_path("package://my_pkg/meshes/a.stl", elsewhere)[0] is None
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "ws"))
    assert resolve_mesh_path("package://my_pkg/meshes/a.stl", elsewhere)[0] == pkg / "meshes" / "a.stl"
    # a missing mesh is an error naming the file, the link and the field
    (elsewhere / "r.urdf").write_text(URDF_TEMPLATE.format(mesh="package://my_pkg/meshes/none.stl", scale=""))
    robot = dynsimp.load(elsewhere / "r.urdf")
    with pytest.raises(ModelError) as info:
        collision_envelopes(robot)
    err = info.value
    assert err.file.endswith("r.urdf") and err.link == "arm" and err.field == "collision.geometry.mesh.filename"


def _pin_collision_points(urdf: Path, robot) -> list[np.ndarray]:
    """Per dynsimp chain link, the collision mesh vertices in its link frame, placed by Pinocchio."""
    root = urdf.parents[3]  # .../share/example-robot-data: package://example-robot-data/...
    model, collision, _ = pin.buildModelsFromUrdf(str(urdf), package_dirs=[str(root.parent)])
    data, gdata = model.createData(), collision.createData()
    q = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, collision, gdata, q)
    chain = list(robot.joint_names)
    frames = [data.oMf[model.getFrameId(name)] for name in robot.link_names]
    out = [[] for _ in chain]
    for g, placement in zip(collision.geometryObjects, gdata.oMg, strict=True):
        joint = model.names[g.parentJoint]
        if joint == "universe":
            continue
        body = chain.index(joint) if joint in chain else len(chain) - 1  # locked fingers: the last body
        if g.meshPath == "BOX":  # a primitive: its corners, from coal's half sizes
            half = np.asarray(g.geometry.halfSide)
            verts = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
        else:
            verts = np.asarray(trimesh.load(g.meshPath, force="mesh").vertices) * g.meshScale
        world = verts @ placement.rotation.T + placement.translation
        local = (world - frames[body].translation) @ frames[body].rotation
        out[body].append(local)
    return [np.vstack(p) if p else np.zeros((0, 3)) for p in out]


def test_panda_collision_meshes_inside_their_envelopes():
    urdf = erd_path("panda_description/urdf/panda.urdf")
    robot = dynsimp.load(urdf, tip="panda_link8")
    envs = collision_envelopes(robot)
    for env, points in zip(envs, _pin_collision_points(urdf, robot), strict=True):
        assert env is not None and len(points)
        R, c, a = rpy_matrix(env.origin.rpy), np.asarray(env.origin.xyz), np.asarray(env.size)
        distance = np.sum((((points - c) @ R) / a) ** 2, axis=1)
        assert distance.max() <= 1 + 1e-6 and distance.max() > 0.95


def test_dae_mesh_from_example_robot_data(tmp_path):
    dae = erd_path("panda_description/meshes/visual/link2.dae")
    text = URDF_TEMPLATE.format(mesh=str(dae), scale="")
    (tmp_path / "r.urdf").write_text(text)
    env = collision_envelopes(dynsimp.load(tmp_path / "r.urdf"))[0]
    verts = np.asarray(trimesh.load(str(dae), force="mesh").vertices)
    place = Origin((0.1, 0, 0), (0, 0, 0.5)).matrix
    points = verts @ place[:3, :3].T + place[:3, 3]
    R, c, a = rpy_matrix(env.origin.rpy), np.asarray(env.origin.xyz), np.asarray(env.size)
    assert np.sum((((points - c) @ R) / a) ** 2, axis=1).max() <= 1 + 1e-6


def test_ur5_collision_envelopes_and_balance_outside_them():
    urdf = erd_path("ur_description/urdf/ur5_robot.urdf")
    robot = dynsimp.load(urdf, tip="tool0")
    envs = link_envelopes(robot)
    massive = [e for e, lk in zip(envs, robot.links, strict=True) if lk.inertial.mass > 0]
    assert massive and all(e is not None and e.source.startswith("collision") for e in massive)
    result = simplify(robot, "balanced", configurations=CONF)
    # balancing joints 2 and 3 puts the mass centres of links 2..6 and 3..6 on their axes: the
    # upper arm and the forearm must carry mass behind their joints, outside their meshes
    assert not result.feasible and result.envelope_growth is not None, result.reason
    assert {"upper_arm_link", "forearm_link"} <= {row["name"] for row in result.envelope_growth["links"]}
    assert "upper_arm_link" in result.reason


# ---------------------------------------------------------------------------------------------
# the model file and the command line


MODEL = """
name: rod
convention: standard
joints:
  - name: j1
    type: revolute
    dh: {a: 0.5}
    link:
      name: rod
      mass: 2.0
      com: [-0.25, 0, 0]
      inertia: {ixx: 0.0004, iyy: 0.0418, izz: 0.0418}
      envelope: {type: cylinder, radius: 0.05, length: 0.6, origin: {xyz: [-0.25, 0, 0], rpy: [0, 90deg, 0]}}
"""


def test_model_file_envelope_round_trip_and_use(tmp_path):
    robot = parse_model(MODEL)
    env = robot.links[0].envelope
    assert env.kind == "cylinder" and env.size == (0.05, 0.6)
    assert math.isclose(env.origin.rpy[1], math.pi / 2)
    again = parse_model(to_model_text(robot))
    assert again == robot and again.links[0].envelope == env
    assert link_envelopes(robot)[0].source == "model file"
    # the writer keeps it through a design
    path = tmp_path / "out.yaml"
    result = simplify(robot, "balanced", configurations=CONF, envelopes=False)
    if result.modified is not None:
        result.save(path)
        assert dynsimp.load(path).links[0].envelope == env


runner = CliRunner()


def _bad(args, *words):
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    text = result.output
    assert "\n" not in text.strip()
    for w in words:
        assert w in text, text


@pytest.mark.parametrize(
    ("replacement", "words"),
    [
        ("{type: cone, radius: 0.05}", ["bad.yaml", "link rod", "envelope.type"]),
        ("{type: sphere, radius: -1}", ["bad.yaml", "link rod", "envelope.radius"]),
        ("{type: box, size: [1, 2]}", ["bad.yaml", "link rod", "envelope.size"]),
        ("{type: ellipsoid}", ["bad.yaml", "link rod", "envelope.semi_axes"]),
        ("{type: sphere, radius: 0.1, colour: red}", ["bad.yaml", "link rod", "envelope"]),
    ],
)
def test_bad_model_file_envelope(replacement, words, tmp_path):
    text = MODEL.replace(
        "{type: cylinder, radius: 0.05, length: 0.6, origin: {xyz: [-0.25, 0, 0], rpy: [0, 90deg, 0]}}", replacement
    )
    (tmp_path / "bad.yaml").write_text(text)
    _bad(["info", str(tmp_path / "bad.yaml")], *words)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--envelope", "9:sphere:0.1"], ["--envelope", "'9'"]),
        (["--envelope", "2:box:0.4,0.1"], ["--envelope", "box needs 3"]),
        (["--envelope", "2:cone:0.1"], ["--envelope", "cone"]),
        (["--envelope", "2:sphere:-0.1"], ["--envelope", "positive"]),
        (["--envelope", "2:sphere:0.1:1,2"], ["--envelope", "3 numbers"]),
        (["--envelope-margin", "-1"], ["--envelope-margin"]),
    ],
)
def test_bad_envelope_options(args, words):
    _bad(["simplify", "saha3", "--goal", "invariant", *args], *words)


def test_cli_json_envelopes_and_no_envelope(tmp_path):
    on = runner.invoke(app, ["simplify", "saha3", "--goal", "invariant", *LIFTED_FLAGS, "--json"])
    assert on.exit_code == 0, on.output
    data = json.loads(on.stdout)
    assert data["feasible"] is False and data["envelope_growth"]["links"][0]["link"] == 2
    assert [row["link"] for row in data["envelopes"]] == [1, 2, 3]
    out = tmp_path / "boxed.yaml"
    args = ["simplify", "saha3", "--goal", "invariant", *LIFTED_FLAGS, "--json", "--envelope", LINK2_BOX,
            "--out", str(out)]
    grown = runner.invoke(app, args)
    data = json.loads(grown.stdout)
    assert data["feasible"] is True and data["envelopes"][1]["source"] == "command line"
    # the model file written keeps the command-line envelope of link 2, not the defaults
    written = dynsimp.load(out)
    assert written.links[1].envelope == parse_envelope_option(LINK2_BOX)[1]
    assert written.links[0].envelope is None and written.links[2].envelope is None
    off = runner.invoke(app, ["simplify", "saha3", "--goal", "invariant", *LIFTED_FLAGS, "--json", "--no-envelope"])
    data = json.loads(off.stdout)
    assert data["feasible"] is True and data["envelopes"] is None and data["envelope_growth"] is None
