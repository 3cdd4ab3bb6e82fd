"""The report's summary, targeted verification, sweeps, colours and notebook views (issue 16,
"The report").

Expected numbers come from Pinocchio (the GIM and the inverse dynamics of a model built straight
from the Robot: ``tests/pin_reference.py``; the reduced GIM of a closed loop from its constraint
Jacobian: ``tests/pin_loops.py``) over the same states, drawn here as the synthesis draws them
(uniform in the joint limits, seed 1), never read back from the page's own figures.
"""

from __future__ import annotations

import html
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import dynsimp
from dynsimp.report import figures
from dynsimp.report.html import _sweeps, report, sweep_bases
from no_envelopes import LIFTED

sys.path.insert(0, str(Path(__file__).parent))
from pin_loops import PinLoops
from pin_reference import PinReference

CONFIGURATIONS = 2000
#: saha3, invariant on the joint 2-3 block: i_22, i_32, i_33 (i_11 stays varying).
BLOCK = [(1, 1), (2, 1), (2, 2)]


@pytest.fixture(scope="module")
def block_page(tmp_path_factory):
    out = tmp_path_factory.mktemp("summary") / "saha3-block.html"
    return report("saha3", goal="invariant", joints="2-3", out=out, samples=300, configurations=CONFIGURATIONS,
                  envelopes=False, **LIFTED)


def states(robot, count: int, seed: int = 1) -> np.ndarray:
    """Uniform in each joint's limits (+-pi without them): the verification's draw, written here."""
    lows = [j.limits.lower if j.limits.lower is not None else -np.pi for j in robot.joints]
    highs = [j.limits.upper if j.limits.upper is not None else np.pi for j in robot.joints]
    return np.random.default_rng(seed).uniform(lows, highs, size=(count, robot.dof))


def section(page: str, start: str, end: str = "</section>") -> str:
    return page.split(start, 1)[1].split(end, 1)[0]


def bold_numbers(text: str) -> list[float]:
    return [float(v) for v in re.findall(r"<b>([-+0-9.e]+)</b>", text)]


def test_summary_numbers_are_pinocchios_over_the_same_states(block_page):
    """The opening box: the spread of the targeted block before -> after, the total mass, and
    the worst peak torque against its effort limit, each as Pinocchio computes it."""
    robot, result = block_page.robot, block_page.result
    design = result.modified
    assert result.feasible and design is not None
    Q = states(robot, CONFIGURATIONS)
    before = np.array([PinReference(robot).gim(q) for q in Q])
    after_ref = PinReference(design)
    after = np.array([after_ref.gim(q) for q in Q])
    spread_before = max(np.ptp(before[:, i, j]) for i, j in BLOCK)
    spread_after = max(np.ptp(after[:, i, j]) for i, j in BLOCK)
    page = block_page.html
    summary = section(page, 'id="summary"')
    assert page.index('id="summary"') < page.index("<nav>")  # first on the page
    assert "feasible, verified" in summary and "invariant (joints 2,3)" in summary
    targeted = section(summary, 'data-number="constant">', "</li>")
    assert "the joint 2-3 block" in targeted
    shown_before, shown_after = bold_numbers(targeted)
    assert shown_before == pytest.approx(spread_before, rel=5e-3)
    assert spread_after < 1e-12 and shown_after < 1e-12
    # the whole matrix still varies (i_11 is not targeted): it is shown beside, labelled so
    whole_before, whole_after = np.ptp(before, axis=0).max(), np.ptp(after, axis=0).max()
    assert whole_before > 2 * spread_before and whole_after > 0.1
    whole = section(page, 'data-verification="whole">', "</div>")
    assert "not targeted by the goal" in whole
    assert f"<td>{whole_before:.3g}</td>" in whole and f"<td>{whole_after:.3g}</td>" in whole
    # total mass: the links' masses of the written design
    mass = section(summary, 'data-number="added-mass">', "</li>")
    total = sum(link.inertial.mass for link in design.links)
    assert f"→ {total:.4g} kg" in mass
    # the worst peak torque against its effort limit, by Pinocchio's RNEA along the same motion
    motion = result.price.motion
    limits = np.array([j.limits.effort for j in robot.joints])
    peaks = []
    for arm in (robot, design):
        ref = PinReference(arm)
        tau = np.array([ref.rnea(q, qd, qdd) for q, qd, qdd in zip(motion.q, motion.qd, motion.qdd, strict=True)])
        peaks.append(np.abs(tau).max(axis=0))
    worst = int(np.argmax(peaks[1] / limits))
    peak = section(summary, 'data-number="peak">', "</li>")
    assert f"joint {worst + 1}," in peak
    shown = bold_numbers(peak)
    assert shown == pytest.approx([peaks[0][worst], peaks[1][worst]], rel=5e-3)
    assert f"of {limits[worst]:g}" in peak


def test_targeted_table_lists_the_goals_elements_by_pinocchio(block_page):
    Q = states(block_page.robot, CONFIGURATIONS)
    before = np.array([PinReference(block_page.robot).gim(q) for q in Q])
    table = section(block_page.html, 'data-verification="targeted">', "</div>")
    rows = re.findall(r'<tr><td class="text">(i_\d+)</td><td class="text">constant \(spread\)</td><td>([^<]+)</td>',
                      table)
    assert sorted(name for name, _ in rows) == ["i_22", "i_32", "i_33"]
    for name, value in rows:
        i, j = int(name[2]) - 1, int(name[3]) - 1
        assert float(value) == pytest.approx(np.ptp(before[:, i, j]), rel=5e-3, abs=1e-15)
    assert table.count('<span class="ok">meets</span>') == 3
    assert 'data-figure="targeted"' in block_page.html


def test_sweeps_hold_the_other_joints_at_sampled_states():
    """Each sweep, at zero and at the first sampled states, is Pinocchio's GIM along that line."""
    robot = dynsimp.models.saha3()
    Q = states(robot, 10)
    bases = sweep_bases(robot, Q)
    assert np.array_equal(bases[1:], Q[:3]) and not np.any(bases[0])
    x, M, g = _sweeps(robot, {2}, bases)[2]
    ref = PinReference(robot)
    for b, base in enumerate(bases):
        for p in (0, 17, len(x) - 1):
            q = base.copy()
            q[1] = x[p]
            np.testing.assert_allclose(M[b, p], ref.gim(q), atol=1e-12)
            np.testing.assert_allclose(g[b, p], ref.gravity(q), atol=1e-11)


def test_every_figure_colour_has_one_meaning_in_the_legend(block_page):
    """The data colours of every figure are the legend's (original, design, envelopes, limits):
    no joint is told apart by colour, and the legend is on the page."""
    page = block_page.html
    assert "data-legend" in page
    legend = set(re.findall(r'data-colour="(#[0-9a-f]{6})"', page))
    assert legend == {c for c, _ in figures.LEGEND}
    used = set()
    for figure in re.findall(r"<figure.*?</figure>", page, flags=re.S):
        used |= set(re.findall(r"(?:stroke|fill): (#[0-9a-f]{6})", figure))
    greys = {c for c in used if c[1:3] == c[3:5] == c[5:7]}  # axes, grids, text, joint axes
    assert used - greys <= legend
    assert {figures.ORIGINAL, figures.DESIGN} <= used
    sweeps = re.findall(r'<figure data-sweep=.*?</figure>', page, flags=re.S)
    assert sweeps and all(set(re.findall(r"stroke: (#[0-9a-f]{6})", s)) - greys <= {figures.ORIGINAL, figures.DESIGN}
                          for s in sweeps)


def test_wrapped_formula_is_one_math_per_term():
    import sympy

    from dynsimp.report.formulas import formula_html

    q = sympy.symbols("q1:6")
    expr = sum((k + 2) * sympy.cos(v) for k, v in enumerate(q))
    text = formula_html("<mi>x</mi>", expr, {})
    assert text.count("<math>") == 1 + len(q) and text.count("<mo>+</mo>") == len(q) - 1
    assert 'class="terms"' in text and "<mtable" not in text


def test_notebook_views_of_arms_loops_and_the_price():
    """Robot, ClosedLoopRobot, LoopAnalysis, LoopSimplifyResult and Price display as HTML
    tables and figures, not raw arrays."""
    import dynsimp.report.html

    arm = dynsimp.models.saha3()
    shown = arm._repr_html_()
    assert "<table" in shown and "<svg" in shown
    for link in arm.links:
        assert f"<td>{link.inertial.mass:.5g}</td>" in shown
    result = dynsimp.simplify(arm, "invariant", configurations=300, envelopes=False, **LIFTED)
    price = result.price._repr_html_()
    assert "array(" not in price and "<svg" in price
    for j in range(arm.dof):
        assert f"{price_peak(result.price, 0, j)} | " in price
    five = dynsimp.models.fivebar()
    assert all(name in five._repr_html_() for name in [lp.name for lp in five.loops])
    analysis = dynsimp.analyze(five)
    view = analysis._repr_html_()
    for e in [*analysis.gim.values(), *analysis.gravity]:
        assert f'<td class="text">{e.name}</td>' in view
    loop_result = dynsimp.simplify(five, "invariant", joints="1", configurations=300)
    view = loop_result._repr_html_()
    assert "data-summary" in view and 'data-verification="targeted"' in view


def price_peak(price, which: int, j: int) -> str:
    return f"{price.peak_torque[which][j]:.4g}"


def test_closed_loop_summary_targets_the_element_by_pinocchio(tmp_path):
    """fivebar, invariant on joint 1 only: the summary's spread is that of i_11 of the reduced
    GIM, by Pinocchio's constraint Jacobian at the same assembled states."""
    from dynsimp.analysis.closed_loop import samples

    robot = dynsimp.models.fivebar()
    written = report(robot, goal="invariant", joints="1", out=tmp_path / "five.html", samples=100,
                     configurations=300)
    _, _, Q = samples(robot, 300, seed=1, assembled=True)
    ref = PinLoops(robot)
    values = np.array([ref.reduced_gim(q)[0, 0] for q in Q])
    summary = section(written.html, 'id="summary"')
    targeted = section(summary, 'data-number="constant">', "</li>")
    assert bold_numbers(targeted)[0] == pytest.approx(np.ptp(values), rel=5e-3)
    assert "the joint 1 block" in targeted
    assert written.html.index('id="summary"') < written.html.index("<nav>")


def test_ipython_registers_every_view_by_class_name(monkeypatch):
    """Under IPython the views are registered by (module, class name), so nothing is imported
    until a result is shown; every class named exists there and its view renders it."""
    import importlib
    import types

    from dynsimp.report import notebook

    registered: dict[tuple[str, str, str], object] = {}

    class Formatter:
        def __init__(self, kind: str) -> None:
            self.kind = kind

        def for_type_by_name(self, module: str, name: str, function) -> None:
            registered[(module, name, self.kind)] = function

    shell = types.SimpleNamespace(display_formatter=types.SimpleNamespace(
        formatters={kind: Formatter(kind) for kind in ("text/html", "text/markdown")}))
    monkeypatch.setitem(sys.modules, "IPython", types.SimpleNamespace(get_ipython=lambda: shell, version_info=(9, 0)))
    assert notebook.register_ipython()
    for module, name in (("dynsimp.model", "Robot"), ("dynsimp.loops.robot", "ClosedLoopRobot"),
                         ("dynsimp.analysis.closed_loop", "LoopAnalysis"),
                         ("dynsimp.synthesis.closed_loop", "LoopSimplifyResult"),
                         ("dynsimp.synthesis.price", "Price")):
        assert (module, name, "text/html") in registered
        assert hasattr(importlib.import_module(module), name)
    view = registered[("dynsimp.model", "Robot", "text/html")]
    assert "<table" in view(dynsimp.models.planar2r())


def test_summary_says_the_limits_and_a_kinematic_change():
    """A design of a changed arm says so in the opening box (the arm tables above it show the
    original), with the limits it respects; the lines are the terminal's."""
    from dynsimp.report.design import summary_html
    from dynsimp.synthesis.summary import limits_lines

    result = dynsimp.simplify(dynsimp.models.saha3(), "invariant", kinematics="a2=0", keep=0.0, envelopes=False,
                              configurations=500, fixes=False)  # fmt: skip
    assert result.feasible
    box = summary_html(result)
    lines = limits_lines(result)
    assert any(line.startswith("kinematics changed: a2 = 0") for line in lines), lines
    assert all(html.escape(line) in box for line in lines)
    joint = result.modified.joints[1]
    assert joint.dh.a == 0.0  # the written arm carries the change the box names
