"""Tests of the HTML report's content (issue 10): compacted formulas, MathML, drawing geometry,
the page's self-containment, the CLI, notebook display.

Expected values come from Pinocchio (GIM, gravity, joint placements and mass centres of a model
built straight from the Robot: ``tests/pin_reference.py``), closed forms derived here, or the
analysis itself only where the page must agree with it (element counts).
"""

from __future__ import annotations

import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import sympy
from typer.testing import CliRunner

import dynsimp
from dynsimp.analysis import analyze
from dynsimp.cli import app
from dynsimp.report.figures import arm_frames, inertia_ellipsoid
from dynsimp.report.formulas import analysis_names, compact, mathml, printed_length
from dynsimp.report.html import formula_mathml, report
from no_envelopes import LIFTED, simplify

sys.path.insert(0, str(Path(__file__).parent))
from pin_reference import PinReference, pin_model

MATHML = "{http://www.w3.org/1998/Math/MathML}"


@pytest.fixture(scope="module")
def saha3_page(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "saha3.html"
    return report("saha3", out=out, samples=300)


@pytest.mark.parametrize("name", ["saha3", "stanford", "puma560"])
def test_compact_formulas_equal_pinocchio(name):
    """Every compacted element, evaluated exactly, is Pinocchio's GIM entry / gravity torque."""
    robot = dynsimp.models.get(name)
    analysis = analyze(robot)
    reference = PinReference(robot)
    rng = np.random.default_rng(3)
    Q = rng.uniform(-2.5, 2.5, (6, robot.dof))
    variables = list(analysis.variables)
    for e in [*analysis.elements, *analysis.gravity]:
        f = sympy.lambdify(variables, compact(e.expression), "math")
        for q in Q:
            expected = reference.gim(q)[e.row - 1, e.col - 1] if e.kind == "gim" else reference.gravity(q)[e.row - 1]
            assert f(*q) == pytest.approx(expected, abs=1e-9 * (1 + abs(expected)) + e.residual), (e.name, q)


def test_compact_is_never_longer_and_finds_sums_of_angles():
    robot = dynsimp.models.saha3()
    analysis = analyze(robot)
    for e in [*analysis.elements, *analysis.gravity]:
        assert printed_length(compact(e.expression)) <= printed_length(e.expression)
    q2, q3 = sympy.symbols("q2 q3")
    # joint 3's torque: link 3's weight m3 g at the horizontal distance (a3 + c3x) cos(θ2 + θ3)
    # from the joint-3 axis (joints 2 and 3 horizontal and parallel, DH x along the link)
    link3, a3 = robot.links[2].inertial, robot.joints[2].dh.a
    g3 = compact(analysis.gravity[2].expression)
    assert g3.has(sympy.cos(q2 + q3)) and len(sympy.Add.make_args(g3)) == 1
    assert float(g3.subs({q2: 0, q3: 0})) == pytest.approx(link3.mass * 9.81 * (a3 + link3.com[0]))
    # i_11 of the product form has cos²θ2 products; the compact one is a sum of cosines of
    # multiple angles and shorter by a wide margin
    i11 = analysis.element(1, 1)
    assert compact(i11.expression).has(sympy.cos(2 * q2 + 2 * q3))
    assert printed_length(compact(i11.expression)) < 0.7 * printed_length(i11.expression)


def test_mathml_is_well_formed_in_the_seeds_notation():
    robot = dynsimp.models.get("stanford")  # revolute and prismatic joints
    analysis = analyze(robot, symbolic=["m3", "I3"])
    names = analysis_names(analysis)
    for e in [*analysis.elements, *analysis.gravity]:
        text = formula_mathml(f"<mi>{e.name}</mi>", compact(e.expression), names)
        tree = ET.fromstring(text.replace("<math ", f'<math xmlns="{MATHML[1:-1]}" ', 1))
        symbols = {node.text for node in tree.iter(f"{MATHML}mi")}
        assert not any(s and re.fullmatch(r"q\d+", s) for s in symbols)  # no machine names
        if e.depends_on:
            assert symbols & {"θ", "b"}
    prismatic = next(k for k, j in enumerate(robot.joints, 1) if not j.is_revolute)
    b = sympy.Symbol(f"q{prismatic}")
    assert f"<mi>b</mi><mn>{prismatic}</mn>" in mathml(b**2, {b: f"b_{prismatic}"})
    assert "<msubsup><mi>I</mi><mn>3</mn><mi>xx</mi></msubsup>" in mathml(sympy.Symbol("I3xx"),
                                                                        {sympy.Symbol("I3xx"): "I_3^xx"})


def test_long_sums_break_into_aligned_lines():
    q = sympy.symbols("q1:8")
    expr = sum(sympy.cos(v) * (k + 2) for k, v in enumerate(q))
    text = formula_mathml("<mi>x</mi>", expr, {}, terms_per_line=3)
    assert text.count("<mtr>") == 3


@pytest.mark.parametrize("name", ["saha3", "stanford", "scara"])
def test_drawing_geometry_matches_pinocchio(name):
    """Joint points, axes and mass centres of the drawing are Pinocchio's, at random q."""
    robot = dynsimp.models.get(name)
    model = pin_model(robot)
    data = model.createData()
    for q in np.random.default_rng(5).uniform(-2, 2, (4, robot.dof)):
        pin.forwardKinematics(model, data, q)
        _, frames = arm_frames(robot, q)
        for k, ((point, direction, pose), link, (_, axis, _)) in enumerate(
            zip(frames, robot.links, robot.placements, strict=True), start=1
        ):
            oMi = data.oMi[k]
            # Pinocchio's joint frame moves with a prismatic joint's displacement; the drawing
            # marks the axis where the joint's travel starts
            travel = 0.0 if robot.joints[k - 1].is_revolute else q[k - 1]
            np.testing.assert_allclose(point + travel * direction, oMi.translation, atol=1e-12)
            np.testing.assert_allclose(direction, oMi.rotation @ axis / np.linalg.norm(axis), atol=1e-12)
            centre = pose[:3, :3] @ np.asarray(link.inertial.com) + pose[:3, 3]
            np.testing.assert_allclose(centre, oMi.act(model.inertias[k].lever), atol=1e-12)


def test_inertia_ellipsoid_of_a_rotated_box_like_body():
    """A solid ellipsoid's inertia, rotated, gives back its semi-axes and directions."""
    m, semi = 3.0, np.array([0.4, 0.25, 0.1])
    a, b, c = semi
    principal = np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * m / 5
    R = np.linalg.qr(np.random.default_rng(2).normal(size=(3, 3)))[0]
    found, axes = inertia_ellipsoid(m, R @ principal @ R.T)
    order = np.argsort(-found)
    np.testing.assert_allclose(found[order], semi, atol=1e-12)
    for i, j in enumerate(order):
        assert abs(axes[:, j] @ R[:, i]) == pytest.approx(1.0)


def test_page_is_self_contained_and_complete(saha3_page):
    page = saha3_page.html
    analysis = analyze(dynsimp.models.saha3())
    assert page.count('class="formula"') == len(analysis.elements) + len(analysis.gravity)
    for e in [*analysis.elements, *analysis.gravity]:
        assert f'data-element="{e.name}"' in page
    varying = [e for e in [*analysis.elements, *analysis.gravity] if e.classification == "varying"]
    assert page.count("data-sweep=") == len(varying)
    # nothing fetched: no scripts, external styles, fonts or images, no URL anywhere in markup
    assert not re.search(r"<(script|link|img|iframe|object|embed)\b", page)
    assert not re.search(r"\b(src|href)=\"(?!#)", page)
    assert "@import" not in page and "@font-face" not in page
    assert not re.search(r"url\((?!#)", page)  # only references inside an SVG (clip paths)
    assert "<svg" in page and "@media print" in page
    # provenance: version, command, and the SHA-256 of the built-in model file
    import hashlib

    digest = hashlib.sha256(dynsimp.models.path("saha3").read_bytes()).hexdigest()
    assert digest in page and dynsimp.__version__ in page and "dynsimp.report(" in page


def test_page_refuses_to_overwrite(saha3_page, tmp_path):
    target = tmp_path / "page.html"
    target.write_text("mine")
    with pytest.raises(FileExistsError):
        report("planar2r", out=target, samples=50)
    assert target.read_text() == "mine"


def test_cli_report_writes_once_and_needs_force(tmp_path):
    runner = CliRunner()
    out = tmp_path / "arm.html"
    result = runner.invoke(app, ["report", "planar2r", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.exists() and "report written to" in result.output
    again = runner.invoke(app, ["report", "planar2r", "--out", str(out)])
    assert again.exit_code == 2 and "--force" in again.output
    bad = runner.invoke(app, ["report", str(tmp_path / "missing.urdf")])
    assert bad.exit_code == 2 and "missing.urdf" in bad.output


def test_notebook_display_uses_the_report_pieces():
    robot = dynsimp.models.planar2r()
    analysis = analyze(robot)
    html = analysis._repr_html_()
    assert html.count('class="formula"') == len(analysis.elements) + len(analysis.gravity)
    assert "<math" in html and 'class="grid"' in html
    markdown = analysis._repr_markdown_()
    assert markdown.count("\n| $") == len(analysis.elements) + len(analysis.gravity)
    result = simplify(robot, "invariant", configurations=300)
    assert "verified" in result._repr_html_() and "<svg" in result._repr_html_()
    assert "c_{2y}" in result._repr_latex_() and "| 2 forearm | com.x |" in result._repr_markdown_()


def test_report_with_a_goal_shows_the_design(tmp_path):
    page = report("planar2r", goal="invariant", out=tmp_path / "p.html", samples=200, configurations=500, **LIFTED).html
    assert "Changes to the inertial data" in page and "design spread" in page
    assert page.count("data-sweep=") == 4  # i_11, i_21, g_1, g_2 vary: one figure each, before and after
    assert "verified" in page


def test_price_is_shown_with_the_results_figures(tmp_path):
    written = report("planar2r", goal="invariant", out=tmp_path / "p.html", samples=200, configurations=500, **LIFTED)
    price = written.result.price
    page = written.html
    assert 'id="price"' in page and "reflected inertia" in page
    for j in range(written.robot.dof):
        assert f"{price.peak_torque[0][j]:.4g} | {price.rms_torque[0][j]:.4g}" in page
        assert f"{price.peak_torque[1][j]:.4g} | {price.rms_torque[1][j]:.4g}" in page


def test_envelopes_are_drawn_where_links_have_them():
    """A box envelope is drawn as its 12 edges, between the corners placed by the link pose."""
    from dynsimp.model import Envelope, Origin, rpy_matrix
    from dynsimp.report.figures import _envelope_lines

    centre, rpy = np.array([0.1, 0.0, -0.05]), (0.3, -0.2, 0.5)
    box = Envelope("box", (0.2, 0.1, 0.4), Origin(tuple(centre), rpy))
    rotation = rpy_matrix(rpy)
    pose = np.eye(4)
    pose[:3, :3] = rpy_matrix((0.0, 0.0, 1.0))
    pose[:3, 3] = (1.0, 2.0, 3.0)
    lines = _envelope_lines(box, pose)
    assert len(lines) == 12
    corners = {tuple(np.round(p, 12)) for line in lines for p in line}
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    expected = {tuple(np.round(pose[:3, :3] @ (centre + rotation @ (s * np.array(box.size) / 2)) + pose[:3, 3], 12))
                for s in signs}
    assert corners == expected
    lengths = sorted(float(np.linalg.norm(a - b)) for a, b in lines)
    assert lengths == pytest.approx(sorted(list(box.size) * 4))
    assert _envelope_lines(None, pose) == []


def test_fast_term_printer_writes_what_sympys_printer_writes():
    """Term by term, the cached-factor printer and SymPy's whole-term printer give the same
    symbols, numbers and operators (compared as multisets of MathML leaves)."""
    from dynsimp.report.formulas import TermPrinter

    analysis = analyze(dynsimp.models.get("stanford"), symbolic=["m3"])
    printer = TermPrinter(analysis_names(analysis))

    def leaves(text: str) -> list[str]:
        tree = ET.fromstring(f'<math xmlns="{MATHML[1:-1]}">{text}</math>')
        return sorted((node.tag, (node.text or "").strip()) for node in tree.iter()
                      if node.tag.split("}")[1] in ("mi", "mn") and (node.text or "").strip())

    for e in [*analysis.elements, *analysis.gravity]:
        for term in sympy.Add.make_args(e.expression):
            negative, fast = printer.term(term)
            assert negative == term.could_extract_minus_sign()
            assert leaves(fast) == leaves(printer.whole(-term if negative else term)), term


@pytest.mark.parametrize("name", ["saha3", "stanford", "scara"])
def test_report_samples_as_the_verification_does(name):
    import numpy as np

    from dynsimp.report.html import sample_configurations
    from dynsimp.synthesis.requirements import sample_configurations as verification_sampler

    robot = dynsimp.models.get(name)
    mine = sample_configurations(robot, 50, np.random.default_rng(4))
    np.testing.assert_array_equal(mine, verification_sampler(robot, 50, np.random.default_rng(4)))


# --- the simplify options, envelopes and verdicts on the page (issue 10, second part) ---------


def test_cli_report_takes_simplify_options(tmp_path):
    """--joints, --payload and --envelope reach the design: the page shows the partial goal's
    label, the payload checks, and the command-line envelope with the scale the original needs
    (closed form for a sphere: s^2 = (|c - o|^2 + tr(I) / (2 m)) / R^2)."""
    robot = dynsimp.models.planar2r()
    a2 = robot.joints[1].dh.a
    out = tmp_path / "p.html"
    args = ["report", "planar2r", "--goal", "invariant", "--joints", "1-2", "--payload", f"0..0.5@{-a2},0,0",
            "--envelope", "2:sphere:0.5:-0.2,0,0", "--objective", "nearest", "--out", str(out),
            "--keep", "0", "--density", "none"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    page = out.read_text()
    assert "Goal <b>invariant (joints 1,2)</b>" in page
    assert "payload <b>0 to 0.5 kg</b>" in page and 'id="payload"' in page
    for mass in ("0", "0.25", "0.5"):
        assert f"<td class=\"text\">{mass}</td><td class=\"text\"><span class=\"ok\">meets</span>" in page
    link = robot.links[1].inertial
    spread = (np.sum((np.asarray(link.com) - (-0.2, 0.0, 0.0)) ** 2) + sum(link.inertia[:3]) / (2 * link.mass))
    scale = np.sqrt(spread) / 0.5
    assert '<td class="text">command line</td><td class="text">sphere 0.5 m at (-0.2, 0, 0)</td>' in page
    assert f"<td>{scale:.3g}</td>" in page
    assert "feasible, verified" in page


def test_cli_report_checks_its_options_before_working(tmp_path):
    runner = CliRunner()
    wrong = runner.invoke(app, ["report", "planar2r", "--out", str(tmp_path / "p.pdf")])
    assert wrong.exit_code == 2 and "unknown file type '.pdf'" in wrong.output
    assert not (tmp_path / "p.pdf").exists()
    lonely = runner.invoke(app, ["report", "planar2r", "--joints", "1", "--no-envelope", "--out", str(tmp_path / "a")])
    assert lonely.exit_code == 2 and "--joints, --no-envelope: apply to a design; add --goal" in lonely.output
    (tmp_path / "d.html").mkdir()
    folder = runner.invoke(app, ["report", "planar2r", "--out", str(tmp_path / "d.html")])
    assert folder.exit_code == 2 and "existing directory" in folder.output


def test_report_says_the_goal_needs_bigger_envelopes(tmp_path):
    """saha3 invariant inside the default envelopes is infeasible: the page says which envelope
    must grow and draws it; the grown envelope it names does admit the goal."""
    written = report("saha3", goal="invariant", out=tmp_path / "p.html", samples=200, configurations=2000, **LIFTED)
    page, growth = written.html, written.result.envelope_growth
    assert growth is not None and [row["link"] for row in growth["links"]] == [2]
    assert 'id="envelope-growth"' in page and "The goal needs mass outside the envelopes" in page
    scale = growth["links"][0]["scale"]
    assert f"<b>{scale:.3g}×</b>" in page and scale > 5
    from dynsimp.report.figures import NEEDED

    # the drawing has a panel of the grown envelopes, in their colour (text is drawn as paths)
    assert "<!-- envelopes the goal needs -->" in page and f"stroke: {NEEDED}" in page
    assert "design (none)" in page and "What backs the verdict" in page
    # independent of the page: the needed envelope (0.2 % larger) as an override makes it feasible
    from dynsimp.io.geometry import envelope_from_spec

    needed = envelope_from_spec(growth["links"][0]["envelope"]).scaled(scale * 1.002)
    again = dynsimp.simplify(written.robot, "invariant", configurations=2000, envelope_overrides={"2": needed},
                             **LIFTED)
    assert again.feasible, again.reason


def test_structural_verdict_displays_without_computing_conditions():
    """A goal the kinematics rules out (parallel axes cannot be decoupled) shows its verdict and
    certificate in a notebook; the symbolic conditions (null in --json) are not computed."""
    result = simplify(dynsimp.models.planar2r(), "decoupled", configurations=300)
    assert result.structural and not result.feasible
    html = result._repr_html_()
    assert "infeasible" in html and result.certificate in html and "No conditions" in html
    assert result.certificate in result._repr_markdown_() and "infeasible" in result._repr_latex_()
    assert "conditions" not in vars(result) and "alternatives" not in vars(result)
    assert result.to_dict()["conditions"] is None


MODEL_WITH_ENVELOPES = """
name: enveloped
convention: standard
joints:
  - name: j1
    type: revolute
    dh: {a: 0.5, alpha: 90deg, b: 0.2}
    link:
      name: box_link
      mass: 2.0
      com: [-0.25, 0, 0]
      inertia: {ixx: 0.002, iyy: 0.04, izz: 0.04}
      envelope: {type: box, size: [0.6, 0.1, 0.08], origin: {xyz: [-0.25, 0, 0], rpy: [0.1, 0, 0.2]}}
  - name: j2
    type: revolute
    dh: {a: 0.4}
    link:
      name: rod
      mass: 1.0
      com: [-0.2, 0, 0]
      inertia: {ixx: 0.0004, iyy: 0.014, izz: 0.014}
      envelope: {type: cylinder, radius: 0.05, length: 0.5, origin: {xyz: [-0.2, 0, 0], rpy: [0, 90deg, 0]}}
  - name: j3
    type: revolute
    dh: {a: 0.1}
    link:
      name: ball
      mass: 0.5
      com: [-0.05, 0, 0]
      inertia: {ixx: 0.0005, iyy: 0.0005, izz: 0.0005}
      envelope: {type: sphere, radius: 0.09, origin: {xyz: [-0.05, 0, 0]}}
"""


def _drawn_in_link_frames(robot, envelopes):
    """Draw the arm (at its zero configuration) on a real 3-D axes, one envelope at a time; each
    envelope line's points mapped back into its link's frame by Pinocchio's placement of that
    link's joint (not the drawing's) and the model's fixed joint-to-link placement."""
    from matplotlib.figure import Figure

    from dynsimp.report import figures

    model = pin_model(robot)
    data = model.createData()
    pin.forwardKinematics(model, data, np.zeros(robot.dof))
    frames_of = {}
    for k in range(len(envelopes)):
        ax = Figure().add_subplot(projection="3d")
        only = tuple(e if i == k else None for i, e in enumerate(envelopes))
        figures._draw_arm(ax, robot, "#000000", None, envelopes=only)
        lines = [np.column_stack(line.get_data_3d()) for line in ax.lines if line.get_color() == figures.ENVELOPE]
        post = robot.placements[k][2]  # Pinocchio's joint frame -> the link frame (DH: the distal frame)
        inverse = (data.oMi[k + 1] * pin.SE3(post[:3, :3], post[:3, 3])).inverse()
        frames_of[k] = [np.array([inverse.act(p) for p in line]) for line in lines]
    return frames_of


def _in_shape_frame(envelope, points):
    return (points - np.asarray(envelope.centre)) @ np.asarray(envelope.rotation)


def test_envelope_drawing_of_a_model_files_entries():
    """A model file's box, cylinder and sphere: every drawn point, back in the shape's own frame
    (through Pinocchio's link placement), is on the shape's boundary as its closed form says."""
    from dynsimp.io.modelfile import parse_model
    from dynsimp.report.figures import drawn_envelopes

    robot = parse_model(MODEL_WITH_ENVELOPES)
    envelopes = drawn_envelopes(robot)
    assert [e.kind for e in envelopes] == ["box", "cylinder", "sphere"]
    drawn = _drawn_in_link_frames(robot, envelopes)
    box, cylinder, sphere = envelopes
    edges = [_in_shape_frame(box, line) for line in drawn[0]]
    assert len(edges) == 12
    half = np.array(box.size) / 2
    for edge in edges:  # an edge joins two corners (+-half) that differ along one axis only
        np.testing.assert_allclose(np.abs(edge), np.tile(half, (len(edge), 1)), atol=1e-9)
        step = np.abs(edge[-1] - edge[0])
        moved = np.flatnonzero(step > 1e-9)
        assert len(moved) == 1 and step[moved[0]] == pytest.approx(2 * half[moved[0]])
    assert sorted(np.flatnonzero(np.abs(e[-1] - e[0]) > 1e-9)[0] for e in edges) == [0] * 4 + [1] * 4 + [2] * 4
    radius, length = cylinder.size
    lines = [_in_shape_frame(cylinder, line) for line in drawn[1]]
    assert len(lines) == 6  # two rims and four generators
    for line in lines:
        np.testing.assert_allclose(np.hypot(line[:, 0], line[:, 1]), radius, atol=1e-9)
    rims = [line for line in lines if np.ptp(line[:, 2]) < 1e-9]
    assert sorted(float(line[0, 2]) for line in rims) == pytest.approx([-length / 2, length / 2])
    rings = [_in_shape_frame(sphere, line) for line in drawn[2]]
    assert len(rings) == 3
    for ring in rings:
        np.testing.assert_allclose(np.linalg.norm(ring, axis=1), sphere.size[0], atol=1e-9)


def test_envelope_drawing_of_ur5_collision_meshes():
    """UR5's collision meshes (example-robot-data) as the synthesis reads them: each drawn ring
    lies on the mesh's bounding ellipsoid and reaches its semi-axes, and every mesh vertex is
    inside it; the report's drawing of the arm shows these same envelopes."""
    import trimesh

    from dynsimp.report.figures import drawn_envelopes
    from dynsimp.synthesis.envelopes import link_envelopes
    from robot_data import erd_path

    urdf = erd_path("ur_description/urdf/ur5_robot.urdf")
    robot = dynsimp.load(urdf, tip="tool0")
    envelopes = link_envelopes(robot)
    assert all(e is not None and e.source.startswith("collision") for e in envelopes)
    assert drawn_envelopes(robot) == envelopes
    drawn = _drawn_in_link_frames(robot, envelopes)
    for k, envelope in enumerate(envelopes):
        semi = np.asarray(envelope.size)
        rings = [_in_shape_frame(envelope, line) for line in drawn[k]]
        assert len(rings) == 3
        for ring in rings:
            np.testing.assert_allclose(np.sum((ring / semi) ** 2, axis=1), 1.0, atol=1e-9)
        reached = np.max([np.abs(ring).max(axis=0) for ring in rings], axis=0)
        np.testing.assert_allclose(reached, semi, rtol=1e-3)
    # the upper arm's collision mesh, placed in its link frame by the URDF, is inside its ellipsoid
    import xml.etree.ElementTree as XML

    from dynsimp.model import Origin

    link = XML.parse(urdf).getroot().find("link[@name='upper_arm_link']")
    collision = link.find("collision")
    mesh = collision.find("geometry/mesh").get("filename")  # package://example-robot-data/robots/...
    mesh_path = urdf.parents[2] / mesh.split("/robots/", 1)[1]
    origin = collision.find("origin")
    xyz, rpy = ([float(v) for v in origin.get(key, "0 0 0").split()] if origin is not None else [0.0] * 3
                for key in ("xyz", "rpy"))
    place = Origin(tuple(xyz), tuple(rpy)).matrix
    vertices = np.asarray(trimesh.load(str(mesh_path), force="mesh").vertices)
    points = vertices @ place[:3, :3].T + place[:3, 3]
    upper = envelopes[1]
    assert np.sum((_in_shape_frame(upper, points) / np.asarray(upper.size)) ** 2, axis=1).max() <= 1 + 1e-6
