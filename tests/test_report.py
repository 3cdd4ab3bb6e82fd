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
from no_envelopes import simplify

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
    page = report("planar2r", goal="invariant", out=tmp_path / "p.html", samples=200, configurations=500).html
    assert "Changes to the inertial data" in page and "design spread" in page
    assert page.count("data-sweep=") == 4  # i_11, i_21, g_1, g_2 vary: one figure each, before and after
    assert "verified" in page


def test_price_is_shown_with_the_results_figures(tmp_path):
    written = report("planar2r", goal="invariant", out=tmp_path / "p.html", samples=200, configurations=500)
    price = written.result.price
    page = written.html
    assert 'id="price"' in page and "reflected inertia" in page
    for j in range(written.robot.dof):
        assert f"{price.peak_torque[0][j]:.4g} | {price.rms_torque[0][j]:.4g}" in page
        assert f"{price.peak_torque[1][j]:.4g} | {price.rms_torque[1][j]:.4g}" in page


def test_envelopes_are_drawn_where_links_have_them():
    """A box envelope is drawn as its 12 edges, between the corners placed by the link pose."""
    from types import SimpleNamespace

    from dynsimp.model import rpy_matrix
    from dynsimp.report.figures import _envelope_lines

    rotation = rpy_matrix((0.3, -0.2, 0.5))
    box = SimpleNamespace(kind="box", size=(0.2, 0.1, 0.4), rotation=rotation, centre=np.array([0.1, 0.0, -0.05]),
                          semi_axes=np.sqrt(3) * np.array([0.1, 0.05, 0.2]))
    pose = np.eye(4)
    pose[:3, :3] = rpy_matrix((0.0, 0.0, 1.0))
    pose[:3, 3] = (1.0, 2.0, 3.0)
    lines = _envelope_lines(SimpleNamespace(envelope=box), pose)
    assert len(lines) == 12
    corners = {tuple(np.round(p, 12)) for line in lines for p in line}
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    expected = {tuple(np.round(pose[:3, :3] @ (box.centre + rotation @ (s * np.array(box.size) / 2)) + pose[:3, 3], 12))
                for s in signs}
    assert corners == expected
    lengths = sorted(float(np.linalg.norm(a - b)) for a, b in lines)
    assert lengths == pytest.approx(sorted(list(box.size) * 4))
    assert _envelope_lines(SimpleNamespace(envelope=None), pose) == []
    assert _envelope_lines(SimpleNamespace(inertial=None), pose) == []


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
