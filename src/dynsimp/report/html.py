"""The self-contained HTML report of one arm, and the HTML pieces notebooks display.

:func:`report` writes ONE file that needs nothing else when opened: styles in a ``<style>``
element, formulas as MathML (rendered natively by browsers, a long sum wrapped between its terms
at the page's width), figures as inline SVG with their text drawn as paths (no fonts) in one
colour per meaning (:data:`dynsimp.report.figures.LEGEND`, shown as a legend), no scripts, no
links to anything outside the page. It holds

* with a goal, first, a summary (:func:`dynsimp.report.design.summary_html`): the verdict, the
  goal's figure over what it targets before and after, the added mass, the worst peak torque
  against its effort limit, and the proved fixes of an infeasible goal;
* the arm: placements (DH table or URDF origins), inertial data, a drawing at the zero
  configuration (:func:`dynsimp.report.figures.arm_svg`);
* every GIM element and gravity torque in the seed's notation, in the shortest of the product
  and sum-of-angles forms (:mod:`dynsimp.report.formulas`), each checked against the engine at
  random configurations; the dependence grid (element x joint);
* for each varying element its range over the sampled configurations (the first of the
  verification's) and its sweeps over the joints it depends on, the other joints at zero and at
  a few sampled states, over that range;
* with a goal, the :func:`dynsimp.simplify` result: conditions, changes, drawings before/after,
  the verification of what the goal targets beside the whole-matrix figures, the price of the
  design, sweeps before/after on the same axes;
* the dynsimp version, the command that produced the page and the SHA-256 of the input file.

Example:
    >>> import dynsimp
    >>> page = report(dynsimp.models.planar2r(), samples=200)
    >>> page.html.startswith("<!DOCTYPE html>"), page.html.count('class="formula"')
    (True, 5)
"""

from __future__ import annotations

import hashlib
import importlib
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import sympy

from ..model import Robot
from . import figures
from .formulas import (
    COMPACT_MAX_TERMS,
    TermPrinter,
    analysis_names,
    compact,
    equation_html,
    formula_html,
    formula_terms,
    mathml,
)
from .page import STYLE, Report, _e, _table, data_identity, file_identity, page_html

__all__ = ["Report", "analysis_html", "report", "result_html"]

#: Random configurations for the element ranges and the check of the typeset formulas.
SAMPLES = 2000
#: Points of each sweep.
SWEEP_POINTS = 81
#: Terms per line of a typeset formula (long sums are broken into aligned lines).
TERMS_PER_LINE = 4

_CONVENTION = {"standard": "standard DH", "modified": "modified DH", "urdf": "URDF origins"}
_LINK_FRAME = {"standard": "distal DH frame k+1", "modified": "proximal DH frame k", "urdf": "child link frame"}


def _g(x: float | None, digits: int = 6) -> str:
    return "–" if x is None else f"{x:.{digits}g}"


def _element_lhs(name: str) -> str:
    """``i_32`` / ``g_2`` / ``i_10,3`` as MathML."""
    letter, index = name.split("_", 1)
    return f"<msub><mi>{letter}</mi><mn>{_e(index)}</mn></msub>"


def _variable_label(robot: Robot, k: int) -> str:
    return f"θ{k}" if robot.joints[k - 1].is_revolute else f"b{k}"


def _variable_mathml(robot: Robot, k: int) -> str:
    letter = "&#952;" if robot.joints[k - 1].is_revolute else "b"
    return f'<math><msub><mi>{letter}</mi><mn>{k}</mn></msub></math>'


def formula_mathml(lhs: str, expr: sympy.Expr, names: dict, terms_per_line: int = TERMS_PER_LINE,
                   printer: TermPrinter | None = None) -> str:
    """``lhs = expr`` as one display ``<math>`` (for a notebook or a document); a long sum is
    broken into aligned lines of ``terms_per_line`` terms. The page uses :func:`formula_html`,
    which the browser wraps to its width."""
    terms = formula_terms(expr, printer or TermPrinter(names))
    lines = ["".join(terms[start : start + terms_per_line]) for start in range(0, len(terms), terms_per_line)]
    if len(lines) == 1:
        return f'<math display="block"><mrow>{lhs}<mo>=</mo>{lines[0]}</mrow></math>'
    rows = []
    for k, line in enumerate(lines):
        left = f"<mrow>{lhs}<mo>=</mo></mrow>" if k == 0 else "<mrow></mrow>"
        right = f'<mtd columnalign="left"><mrow>{line}</mrow></mtd>'
        rows.append(f'<mtr><mtd columnalign="right">{left}</mtd>{right}</mtr>')
    return f'<math display="block"><mtable columnalign="right left">{"".join(rows)}</mtable></math>'


def _inner(expr: sympy.Expr, names: dict) -> str:
    text = mathml(expr, names)
    return text[text.index(">") + 1 : -len("</math>")]


def _parameter_names(robot: Robot) -> dict[sympy.Symbol, str]:
    """Condition symbols (``m3``, ``c3x``, ``I3xy``, ``a2``) in the seed's notation."""
    from ..analysis.parameters import parameter_table

    return {
        sympy.Symbol(name): p.latex.replace("\\", "").replace("{", "").replace("}", "")
        for name, p in parameter_table(robot).items()
    }


# --- the arm -----------------------------------------------------------------------------------


def model_html(robot: Robot, drawing: bool = True) -> str:
    """Placements, inertial data and the drawing at the zero configuration."""
    out = [f"<h3>Joints ({_e(_CONVENTION[robot.convention])})</h3>"]
    rows = []
    for k, joint in enumerate(robot.joints, start=1):
        lim = joint.limits
        angular = joint.is_revolute

        def bound(x, angular=angular):
            if x is None:
                return "–"
            return f"{math.degrees(x):.4g}°" if angular else f"{x:.4g} m"

        if robot.convention == "urdf":
            placement = [
                _e("(" + ", ".join(f"{v:.4g}" for v in joint.origin.xyz) + ")"),
                _e("(" + ", ".join(f"{v:.4g}" for v in joint.origin.rpy) + ")"),
                _e("(" + ", ".join(f"{v:.3g}" for v in joint.axis) + ")"),
            ]
        else:
            row = joint.dh
            placement = [_g(row.a), f"{math.degrees(row.alpha):.6g}°", _g(row.b), f"{math.degrees(row.theta):.6g}°"]
        rows.append([str(k), _e(joint.name), joint.type, *placement, f"[{bound(lim.lower)}, {bound(lim.upper)}]"])
    if robot.convention == "urdf":
        head = ["#", "joint", "type", "origin xyz [m]", "origin rpy [rad]", "axis", "limits"]
    else:
        head = ["#", "joint", "type", "a<sub>k</sub> [m]", "α<sub>k</sub>", "b<sub>k</sub> [m]", "θ<sub>k</sub>"]
        head.append("limits")
    out.append(_table(head, rows, text_columns=3))
    out.append(f"<h3>Inertial data (about the mass centre, in the {_e(_LINK_FRAME[robot.convention])})</h3>")
    out.append(_inertial_table(robot))
    out.append(
        f'<p class="note">gravity {_e(tuple(float(v) for v in robot.gravity))} m/s² in the world frame; '
        f"total mass {sum(lk.inertial.mass for lk in robot.links):.6g} kg.</p>"
    )
    if drawing:
        from ..model import ModelError

        try:
            envelopes, unread = figures.drawn_envelopes(robot), ""
        except ModelError as exc:  # the page is still worth having without them
            envelopes, unread = None, f" (the collision geometry could not be read: {_e(exc)})"
        given = sum(e is not None for e in envelopes or ())
        out.append(
            f"<figure>{figures.arm_svg(robot, envelopes=envelopes)}<figcaption>{_e(robot.name)} at its zero "
            "configuration: links (thick), joint axes (dashed, numbered), mass centres (dots) and inertia "
            "ellipsoids (the uniform solid ellipsoid with each link's mass and central inertia); envelopes "
            f"in green where the model gives them ({given} of {robot.dof} links: URDF collision geometry, a "
            f"mesh as its bounding ellipsoid, or the model file's envelope entry){unread}.</figcaption></figure>"
        )
    return "".join(out)


def _inertial_table(robot: Robot) -> str:
    rows = []
    for k, link in enumerate(robot.links, start=1):
        i = link.inertial
        com = "(" + ", ".join(f"{v:.4g}" for v in i.com) + ")"
        rows.append([str(k), _e(link.name), f"{i.mass:.5g}", com, *(f"{v:.4g}" for v in i.inertia)])
    head = ["#", "link", "mass [kg]", "com [m]", "I<sub>xx</sub>", "I<sub>yy</sub>", "I<sub>zz</sub>",
            "I<sub>xy</sub>", "I<sub>xz</sub>", "I<sub>yz</sub>"]
    return _table(head, rows, text_columns=2)


# --- formulas and dependence -----------------------------------------------------------------


@dataclass
class _Formulas:
    """Compact expressions of an analysis's elements, and how they were checked."""

    elements: list  # analysis Elements, GIM then gravity
    compact: dict[str, sympy.Expr]
    max_difference: float = 0.0
    checked_at: int = 0
    scale: float = 1.0


def _compact_formulas(analysis) -> _Formulas:
    elements = [*analysis.elements, *analysis.gravity]
    return _Formulas(elements, {e.name: compact(e.expression) for e in elements})


def _check_formulas(robot: Robot, formulas: _Formulas, Q: np.ndarray, M: np.ndarray, g: np.ndarray,
                    product_form_points: int = 20) -> None:
    """Evaluate every typeset formula and compare with the engine's GIM ``M`` and gravity
    torques ``g`` at the configurations ``Q``; the largest difference is printed on the page.
    A rewritten (sum-of-angles) form is evaluated at every configuration; a formula left in the
    analysis's product form by its polynomial at the first ``product_form_points``."""
    variables = [sympy.Symbol(f"q{k + 1}") for k in range(robot.dof)]
    worst = 0.0
    for e in formulas.elements:
        expr = formulas.compact[e.name]
        engine = M[:, e.row - 1, e.col - 1] if e.kind == "gim" else g[:, e.row - 1]
        if expr is e.expression:
            points = Q[:product_form_points]
            values = np.array([e.evaluate(q) for q in points])
            engine = engine[: len(points)]
        else:
            f = sympy.lambdify(variables, expr, "numpy")
            values = np.broadcast_to(np.asarray(f(*Q.T), dtype=float), (len(Q),))
        worst = max(worst, float(np.abs(values - engine).max()))
    formulas.max_difference = worst
    formulas.checked_at = len(Q)
    formulas.scale = float(np.abs(np.diagonal(M, axis1=1, axis2=2)).max())


def formulas_html(analysis, formulas: _Formulas | None = None) -> str:
    """Every element as typeset mathematics, with its class and dependence."""
    formulas = formulas or _compact_formulas(analysis)
    names = analysis_names(analysis)
    printer = TermPrinter(names)
    out = []
    for kind, title in (("gim", "GIM elements"), ("gravity", "Gravity torques")):
        out.append(f"<h3>{title}</h3>")
        for e in formulas.elements:
            if e.kind != kind:
                continue
            deps = ", ".join(_variable_label(analysis.robot, k) for k in e.depends_on)
            tag = f'<span class="tag {e.classification}">{e.classification}{" in " + deps if deps else ""}</span>'
            out.append(
                f'<div class="formula" data-element="{_e(e.name)}" data-class="{e.classification}">'
                f"{tag}{formula_html(_element_lhs(e.name), formulas.compact[e.name], names, printer=printer)}</div>"
            )
    return "".join(out)


def dependence_grid_html(analysis) -> str:
    """The dependence matrix as a coloured grid: one row per element, one column per joint."""
    robot = analysis.robot
    head = ["element", "class", *(_variable_mathml(robot, k) for k in range(1, robot.dof + 1))]
    rows = []
    for e in [*analysis.elements, *analysis.gravity]:
        tag = f'<span class="tag {e.classification}">{e.classification}</span>'
        cells = [f"<math>{_element_lhs(e.name)}</math>", tag]
        for k in range(1, robot.dof + 1):
            if k in e.depends_on:
                cells.append(f'<td class="dep" title="{_e(e.name)} depends on joint {k}">●</td>')
            else:
                residual = e.residual_by_joint.get(k)
                title = f" (terms below the tolerance: {residual:.2g})" if residual else ""
                cells.append(f'<td class="nodep" title="independent of joint {k}{_e(title)}">·</td>')
        rows.append(cells)
    out = ['<table class="grid"><thead><tr>']
    out += [f'<th class="text">{h}</th>' if i < 2 else f"<th>{h}</th>" for i, h in enumerate(head)]
    out.append("</tr></thead><tbody>")
    for cells in rows:
        out.append(f'<tr><td class="text">{cells[0]}</td><td class="text">{cells[1]}</td>{"".join(cells[2:])}</tr>')
    out.append("</tbody></table>")
    return "".join(out)


# --- variation: ranges and sweeps --------------------------------------------------------------


def _joint_range(joint) -> tuple[float, float]:
    """The range :func:`dynsimp.synthesis.requirements.sample_configurations` samples."""
    default = math.pi if joint.is_revolute else 1.0
    low = joint.limits.lower if joint.limits.lower is not None else -default
    high = joint.limits.upper if joint.limits.upper is not None else default
    return (low, high) if high > low else (-default, default)


def sample_configurations(robot: Robot, count: int, rng: np.random.Generator) -> np.ndarray:
    """Random configurations within the joint limits, drawn as
    :func:`dynsimp.synthesis.requirements.sample_configurations` draws them (the same numbers
    for the same generator; a test holds them equal), without importing the synthesis and its
    convex solver when the page has no goal."""
    lows, highs = zip(*map(_joint_range, robot.joints), strict=True)
    return rng.uniform(lows, highs, size=(count, robot.dof))


#: Sampled states the sweeps also hold the other joints at, besides the zero configuration (the
#: first of the page's states, which are the first of the verification's).
SWEEP_STATES = 3


def sweep_bases(robot: Robot, Q: np.ndarray) -> np.ndarray:
    """The configurations a sweep holds the other joints at: zero (clipped into the limits),
    then the first :data:`SWEEP_STATES` of the sampled states ``Q``."""
    rest = np.array([min(max(0.0, lo), hi) for lo, hi in map(_joint_range, robot.joints)])
    return np.vstack([rest, Q[:SWEEP_STATES]])


def _sweeps(robot: Robot, joints: set[int], bases: np.ndarray) -> dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """For each joint k: its grid, and the GIM ``(b, p, n, n)`` and gravity torques ``(b, p, n)``
    with joint k swept over its range and the other joints at each of the ``bases``."""
    from ..core.dynamics import gim, gravity_torques

    out = {}
    for k in sorted(joints):
        lo, hi = _joint_range(robot.joints[k - 1])
        x = np.linspace(lo, hi, SWEEP_POINTS)
        Q = np.repeat(bases, SWEEP_POINTS, axis=0)
        Q[:, k - 1] = np.tile(x, len(bases))
        M, g = gim(robot, Q), gravity_torques(robot, Q)
        out[k] = (x, M.reshape(len(bases), SWEEP_POINTS, *M.shape[1:]), g.reshape(len(bases), SWEEP_POINTS, -1))
    return out


def _element_values(e, M: np.ndarray, g: np.ndarray) -> np.ndarray:
    return M[..., e.row - 1, e.col - 1] if e.kind == "gim" else g[..., e.row - 1]


def variation_html(robot: Robot, analysis, Q: np.ndarray, M: np.ndarray, g: np.ndarray,
                   design: Robot | None = None, design_samples: tuple | None = None) -> str:
    """Range of each varying element over the sampled configurations ``Q`` (engine values ``M``,
    ``g``) and its one-joint sweeps, the other joints at zero and at a few of the sampled states
    (:func:`sweep_bases`), over the range shaded; with ``design``, the design's on the same axes."""
    from .design import legend_html

    varying = [e for e in [*analysis.elements, *analysis.gravity] if e.classification == "varying"]
    if not varying:
        return '<p class="note">No element varies: the GIM is constant and there is nothing to sweep.</p>'
    rows = []
    for e in varying:
        v = _element_values(e, M, g)
        row = [f"<math>{_element_lhs(e.name)}</math>", ", ".join(_variable_label(robot, k) for k in e.depends_on),
               f"{v.min():.4g}", f"{v.max():.4g}", f"{np.ptp(v):.4g}"]
        if design_samples is not None:
            w = _element_values(e, *design_samples)
            row += [f"{w.min():.4g}", f"{w.max():.4g}", f"{np.ptp(w):.4g}"]
        rows.append(row)
    head = ["element", "depends on", "min", "max", "spread"]
    if design_samples is not None:
        head += ["design min", "design max", "design spread"]
    out = [_table(head, rows, text_columns=2)]
    out.append(
        f'<p class="note">Engine values at {len(Q)} random configurations within the joint limits, drawn with the '
        "synthesis verification's sampler and seed (the same states, in the same order). Units: GIM elements in kg·m² "
        "(revolute–revolute), kg·m (mixed), kg (prismatic–prismatic); gravity torques in N·m (revolute) or N "
        "(prismatic).</p>"
    )
    bases = sweep_bases(robot, Q)
    joints = {k for e in varying for k in e.depends_on}
    before = _sweeps(robot, joints, bases)
    after = _sweeps(design, joints, bases) if design is not None else None
    states = "; ".join(f"{'ABC'[i]} = ({', '.join(f'{v:.3g}' for v in q)})" for i, q in enumerate(bases[1:]))
    out.append(legend_html(styles=True))
    out.append('<div class="sweeps">')
    for e in varying:
        band = _element_values(e, M, g)
        bands = [{"low": float(band.min()), "high": float(band.max()), "design": False}]
        if design_samples is not None:
            w = _element_values(e, *design_samples)
            bands.append({"low": float(w.min()), "high": float(w.max()), "design": True})
        panels = []
        for k in e.depends_on:
            x, Ms, gs = before[k]
            curves = [{"y": y, "design": False, "style": b} for b, y in enumerate(_element_values(e, Ms, gs))]
            if after is not None:
                _, Md, gd = after[k]
                curves += [{"y": y, "design": True, "style": b} for b, y in enumerate(_element_values(e, Md, gd))]
            unit_k = "rad" if robot.joints[k - 1].is_revolute else "m"
            label = f"{_variable_label(robot, k)} [{unit_k}]"
            panels.append({"label": label, "x": x, "curves": curves, "bands": bands})
        unit = "GIM element" if e.kind == "gim" else "torque"
        letter, index = e.name.split("_", 1)
        svg = figures.sweeps_svg(f"${letter}_{{{index}}}$", panels, unit)
        out.append(f'<figure data-sweep="{_e(e.name)}">{svg}</figure>')
    out.append("</div>")
    out.append(
        '<p class="note">Each panel moves one joint the element depends on over its range, the other joints held at '
        f"zero (clipped into their limits; solid) and at the first sampled states ({_e(states)}; dashed, dotted, "
        "dash-dotted); the shaded band is the element's range over all the sampled states. Values from the engine."
        + (" Original and design (the legend's colours) on the same axes." if after else "")
        + "</p>"
    )
    return "".join(out)


# --- the simplification ------------------------------------------------------------------------


def _condition_mathml(equation: str, names: dict) -> str:
    eq = sympy.sympify(equation)
    lhs, rhs = (eq.lhs, eq.rhs) if isinstance(eq, sympy.Equality) else (eq, sympy.Integer(0))
    return f'<math display="block"><mrow>{_inner(lhs, names)}<mo>=</mo>{_inner(rhs, names)}</mrow></math>'


def _condition_html(equation: str, names: dict) -> str:
    """A condition ``sum = rhs`` wrapped between the terms of its sum (:func:`equation_html`)."""
    eq = sympy.sympify(equation)
    lhs, rhs = (eq.lhs, eq.rhs) if isinstance(eq, sympy.Equality) else (eq, sympy.Integer(0))
    return equation_html("", formula_terms(lhs, TermPrinter(names)), _inner(rhs, names))


def envelopes_html(result) -> str:
    """The envelopes the design was kept in (:meth:`~dynsimp.synthesis.SimplifyResult.envelope_rows`),
    and, when the goal needs mass outside them, how much each must grow (``envelope_growth``)."""
    from ..io.geometry import envelope_from_spec

    rows = result.envelope_rows()
    if rows is None:
        return '<p class="note">Envelopes: off (--no-envelope): the design\'s mass may go anywhere.</p>'
    out = []
    if rows:
        out.append("<h3>Envelopes: where each link's mass may be (link frames)</h3>")
        table = []
        for row in rows:
            design = f"{row['scale_design']:.3g}" if "scale_design" in row else "–"
            table.append([f"{row['link']} {_e(row['name'])}", _e(row["source"]),
                          _e(envelope_from_spec(row["envelope"]).describe()),
                          "exact" if row["exact"] else "necessary", f"{row['scale_original']:.3g}", design])
        out.append(_table(["link", "from", "shape", "constraints", "original", "design"], table, text_columns=4))
        out.append('<p class="note">original, design: the smallest scale of the envelope about its centre that '
                   "admits the link's body, from tr(J Q) of its pseudo-inertia J and each constraint quadric Q "
                   "(≤ 1: inside). Exact: every body meeting the constraints fits (ellipsoids); necessary: a box "
                   "or cylinder by its bounding ellipsoid and slabs.</p>")
    growth = result.envelope_growth
    if growth:
        out.append('<h3 id="envelope-growth">The goal needs mass outside the envelopes</h3>')
        table = [[f"{row['link']} {_e(row['name'])}", _e(envelope_from_spec(row["envelope"]).describe()),
                  _e(envelope_from_spec(row["envelope_needed"]).describe()), f"<b>{row['scale']:.3g}×</b>"]
                 for row in growth["links"]]
        out.append(_table(["link", "envelope", "envelope needed", "scale"], table, text_columns=3))
        smallest = ("the smallest growth there is (freedom redistribute: the masses are fixed)" if growth["minimal"]
                    else f"the growth the design found needs (freedom {_e(result.freedom)}: not necessarily the "
                    "smallest)")
        out.append(f'<p class="bad">No design keeps every link\'s mass inside its envelope. The convex program '
                   "with the envelopes allowed to grow about their centres finds a design with them grown as in "
                   f"the table (at most {growth['scale']:.3g}×): {smallest}.</p>"
                   '<p class="note">To accept a bigger envelope: --envelope LINK:SHAPE:SIZES (or the model '
                   "file's envelope entry), --envelope-margin M, or --no-envelope.</p>")
    return "".join(out)


def payload_html(result) -> str:
    """The design verified at payload masses 0, half and all of the payload."""
    if result.payload is None or not result.payload_checks:
        return ""
    rows = [[f"{c['mass']:g}", '<span class="ok">meets</span>' if c["meets"] else '<span class="bad">misses</span>',
             f"{c['max_gim_spread']:.3g}", f"{c['max_offdiagonal']:.3g}", f"{c['max_gravity']:.3g}"]
            for c in result.payload_checks]
    head = ["payload [kg]", "the goal", "max spread of a GIM element", "max |off-diagonal GIM element|",
            "max |gravity torque|"]
    return ('<h3 id="payload">With the payload</h3>' + _table(head, rows, text_columns=2)
            + f'<p class="note">The design with a point mass of each of these masses at the payload\'s position, '
            f"verified with the engine at {result.verification.configurations} random states.</p>")


def _needed_envelopes(result) -> tuple | None:
    """Per link, the grown envelope the goal needs (``None`` where it needs none), from
    ``envelope_growth``; ``None`` when the goal needs no growth."""
    from ..io.geometry import envelope_from_spec

    growth = result.envelope_growth
    if not growth or not growth["links"]:
        return None
    needed = [None] * result.original.dof
    for row in growth["links"]:
        needed[row["link"] - 1] = envelope_from_spec(row["envelope_needed"])
    return tuple(needed)


def result_html(result, sweeps: bool = True, samples: tuple | None = None, analysis=None) -> str:
    """A :class:`~dynsimp.synthesis.SimplifyResult` as HTML: the verdict and what backs it,
    conditions, changes, envelopes (and the growth a goal needs), drawings, verification, payload
    checks, price, and (``sweeps``) the sweeps before/after. A structural verdict (the
    kinematics, the kept data or the payload rule the goal out) lists no conditions: they are not
    computed, as in ``simplify --json`` where they are null."""
    from .design import changes_html, legend_html, price_html, verdict_html, verification_html

    robot = result.original
    names = _parameter_names(robot)
    out = [verdict_html(result)]
    conditions = None if result.structural else result.conditions
    if conditions:
        out.append(f"<h3>Conditions on the inertial parameters ({len(conditions)} independent)</h3>")
        out += [f'<div class="formula condition">{_condition_html(c["equation"], names)}</div>'
                for c in conditions]
        out.append('<p class="note">Parameters of link k: mass m<sub>k</sub>, mass centre c<sub>k</sub> and central '
                   "inertia I<sub>k</sub> in its link frame; the equations are exact in the model's numbers.</p>")
    elif result.structural:
        out.append('<p class="note">No conditions on the inertial parameters are listed: no inertial data can meet '
                   "them (the verdict above), so they are not computed.</p>")
    alternatives = None if result.structural else result.alternatives
    if alternatives:
        out.append("<h3>Kinematic alternatives</h3><p>Each of these options (all its equations) would also remove "
                   "a dependence:</p><ol>")
        for option in alternatives:
            eqs = " and ".join(_condition_mathml(c["equation"], names).replace(' display="block"', "") for c in option)
            out.append(f"<li>{eqs}</li>")
        out.append("</ol>")
    if result.best_effort and result.reduction:
        reduced = ", ".join(f"{_e(k.replace('_', ' '))} by {100 * v:.1f}%" for k, v in result.reduction.items())
        out.append(f"<p>Best effort: the closest realizable design reduces {reduced}.</p>")
    out.append(changes_html(result))
    out.append(legend_html())  # the colours of the drawings, the verification and the torques below
    out.append(envelopes_html(result))
    needed = _needed_envelopes(result)
    if result.modified is not None or needed is not None:
        envelopes = result.envelopes or (None,) * robot.dof
        svg = figures.arm_svg(robot, result.modified, result.counterweights, envelopes=envelopes, needed=needed)
        panels = "Before and after" if result.modified is not None else "The original"
        grown = (", and on the last panel the grown envelopes the goal needs (red, dashed)" if needed is not None
                 else "")
        out.append(f"<figure>{svg}<figcaption>{panels}, at the zero configuration, on the same axes limits: mass "
                   "centres, inertia ellipsoids, counterweights (squares) and the envelopes a design must keep the "
                   f"mass in (green){grown}.</figcaption></figure>")
    out.append(verification_html(result))
    out.append(payload_html(result))
    out.append(price_html(result.price, result.verification.configurations))
    if sweeps and result.modified is not None and samples is not None:
        from ..analysis import analyze
        from ..core.dynamics import gim, gravity_torques

        analysis = analysis if analysis is not None else analyze(robot)

        Q = samples[0]
        design_samples = (gim(result.modified, Q), gravity_torques(result.modified, Q))
        out.append("<h3>Before and after</h3>")
        out.append(variation_html(robot, analysis, *samples, design=result.modified, design_samples=design_samples))
    return "".join(out)


# --- the page ----------------------------------------------------------------------------------


def _input_identity(model, robot: Robot) -> tuple[str, str]:
    """What the page was made from, and its SHA-256."""
    identity = file_identity(model)
    if identity is not None:
        return identity
    if robot.source is not None:
        return f"{robot.source.file} (as read)", hashlib.sha256(robot.source.text.encode()).hexdigest()
    from ..io.modelfile import model_dict

    return data_identity(model_dict(robot))


def report(
    model: Robot | str | Path,
    tip: str | None = None,
    goal: str | None = None,
    *,
    out: str | Path | None = None,
    overwrite: bool = False,
    command: str | None = None,
    samples: int = SAMPLES,
    **simplify_options: Any,
) -> Report:
    """Build the self-contained HTML report of an arm (see the module docstring).

    ``model`` is a :class:`~dynsimp.model.Robot`, a ``.urdf``/``.yaml`` path or a built-in
    name; ``goal`` (and ``simplify_options``: any keyword of :func:`dynsimp.simplify`, e.g.
    ``freedom``, ``lock``, ``joints``, ``payload``, ``envelope_overrides``, ``configurations``) adds
    the :func:`dynsimp.simplify` part. With ``out`` the page is written there (an existing file
    only with ``overwrite=True``). ``command`` is printed on the page as what produced it.
    """
    from ..analysis import analyze, with_values
    from ..core.dynamics import gim, gravity_torques
    from ..io import load

    if out is not None and Path(out).exists() and not overwrite:
        raise FileExistsError(f"{out} exists; pass overwrite=True (CLI: --force) to replace it")
    seconds: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        seconds[name] = now - clock
        clock = now

    from ..loops import ClosedLoopRobot

    robot = model if isinstance(model, Robot | ClosedLoopRobot) else load(model, tip=tip)
    if isinstance(robot, ClosedLoopRobot):  # the page in the actuated coordinates
        from .loop_html import report_closed_loop

        return report_closed_loop(robot, goal, model=model, out=out, overwrite=overwrite, command=command,
                                  samples=samples, **simplify_options)  # fmt: skip
    source = _input_identity(model, robot)
    if command is None:
        args = [repr(model if not isinstance(model, Robot) else robot.name)]
        args += [f"{k}={v!r}" for k, v in (("tip", tip), ("goal", goal)) if v is not None]
        args += [f"{k}={v!r}" for k, v in simplify_options.items()]
        command = f"dynsimp.report({', '.join(args)})"
    result = None
    if goal is not None:
        from ..synthesis import simplify

        result = simplify(robot, goal, **simplify_options)
        lap("simplify")
    # one derivation: the numeric formulas from the conditions' symbolic analysis when the page
    # shows conditions (not for a structural verdict, which has none, nor a changed kinematics)
    symbolic = result is not None and not result.structural and result.original is robot
    if symbolic:  # the page shows the alternatives: their analysis (all symbolic) gives the other two
        result.alternatives  # noqa: B018
    analysis = with_values(result.symbolic_analysis) if symbolic else analyze(robot)
    lap("analysis")
    formulas = _compact_formulas(analysis)
    lap("compact formulas")
    rng = np.random.default_rng(1)
    Q = sample_configurations(robot, samples, rng)
    M, g = gim(robot, Q), gravity_torques(robot, Q)
    _check_formulas(robot, formulas, Q, M, g)
    lap("formula check")

    sections: list[tuple[str, str, str]] = []
    sections.append(("arm", "The arm", model_html(robot)))
    counts = {c: sum(e.classification == c for e in analysis.elements) for c in ("zero", "constant", "varying")}
    summary = (
        f"<p>{robot.dof}×{robot.dof} GIM: {len(analysis.elements)} lower-triangle elements "
        f"({counts['zero']} zero, {counts['constant']} constant, {counts['varying']} varying) and "
        f"{len(analysis.gravity)} gravity torques. Coriolis and centrifugal terms vanish: "
        f"<b>{'yes' if analysis.coriolis_vanishes else 'no'}</b>.</p>"
    )
    check = (
        f'<p class="note">Each formula is the shortest of the product form and the sum-of-angles forms (SymPy Fu '
        f"rewrites TR8, TR10i; elements of more than {COMPACT_MAX_TERMS} terms stay in product form); numbers "
        f"are rounded to 4 significant digits for reading. Checked: the exact formulas, evaluated at "
        f"{formulas.checked_at} random configurations (product forms at the first 20), differ from the engine's "
        f"GIM and gravity torques by at most {formulas.max_difference:.2g} (largest diagonal element "
        f"{formulas.scale:.3g}).</p>"
    )
    sections.append(("formulas", "GIM elements and gravity torques",
                     summary + check + formulas_html(analysis, formulas)))
    sections.append(("dependence", "Dependence on the joints",
                     '<p class="note">A filled cell: the element contains that joint\'s variable (terms above '
                     "the shared relative tolerance).</p>" + dependence_grid_html(analysis)))
    lap("arm, formulas, grid")
    design = result.modified if result is not None else None
    if result is not None:
        link = ('<p class="note">The ranges and sweeps of the design, on the same axes as the original\'s, are in '
                '<a href="#variation">How the elements vary</a>.</p>' if design is not None else "")
        sections.append(("design", f"Simplification: {result.goal.label}",
                         result_html(result, sweeps=False) + link))
        lap("design section")
    if design is None:
        sections.append(("variation", "How the elements vary", variation_html(robot, analysis, Q, M, g)))
    else:  # one set of sweeps: the original and the design on the same axes
        design_samples = (gim(design, Q), gravity_torques(design, Q))
        sections.append(("variation", "How the elements vary: original and design",
                         variation_html(robot, analysis, Q, M, g, design=design, design_samples=design_samples)))
    lap("sweeps")
    from .design import summary_html

    kinds = "".join("R" if j.is_revolute else "P" for j in robot.joints)
    page = page_html(
        sections, name=robot.name, note=f"{robot.dof} joints ({_e(kinds)}), {_e(_CONVENTION[robot.convention])}",
        goal=result.goal.label if result is not None else None,
        opening=summary_html(result) if result is not None else "", command=command, source=source,
    )
    lap("page")
    written = Report(page, robot, analysis, result, None, seconds)
    if out is not None:
        written.save(out, overwrite=overwrite)
    return written


def analysis_html(analysis) -> str:
    """An :class:`~dynsimp.analysis.Analysis` for a notebook: summary, dependence grid and the
    typeset elements (the report's pieces, with their styles)."""
    counts = {c: sum(e.classification == c for e in analysis.elements) for c in ("zero", "constant", "varying")}
    head = (
        f"<p><b>{_e(analysis.robot.name)}</b>: {len(analysis.elements)} GIM elements ({counts['zero']} zero, "
        f"{counts['constant']} constant, {counts['varying']} varying); Coriolis terms vanish: "
        f"{'yes' if analysis.coriolis_vanishes else 'no'}</p>"
    )
    return (f'<div class="dynsimp"><style>{STYLE}</style>{head}{dependence_grid_html(analysis)}'
            f"{formulas_html(analysis)}</div>")


def result_fragment(result) -> str:
    """A :class:`~dynsimp.synthesis.SimplifyResult` for a notebook (no sweeps: they need samples)."""
    from .design import summary_html

    return f'<div class="dynsimp"><style>{STYLE}</style>{summary_html(result)}{result_html(result, sweeps=False)}</div>'


def robot_fragment(robot) -> str:
    """A :class:`~dynsimp.model.Robot` (or a closed-loop arm) for a notebook: its placements,
    inertial data and drawing (the page's section "The arm")."""
    from ..loops import ClosedLoopRobot

    if isinstance(robot, ClosedLoopRobot):
        from .loop_html import robot_fragment as loop_fragment

        return loop_fragment(robot)
    kinds = "".join("R" if j.is_revolute else "P" for j in robot.joints)
    head = f"<p><b>{_e(robot.name)}</b>: {robot.dof} joints ({kinds}), {_e(_CONVENTION[robot.convention])}</p>"
    return f'<div class="dynsimp"><style>{STYLE}</style>{head}{model_html(robot)}</div>'


def price_fragment(price) -> str:
    """A :class:`~dynsimp.synthesis.price.Price` for a notebook: the page's price table and
    torque figure (not its raw arrays)."""
    from .design import legend_html, price_html

    return f'<div class="dynsimp"><style>{STYLE}</style>{legend_html()}{price_html(price, None)}</div>'


def attach_views() -> None:
    """Give every class of :data:`dynsimp.report.notebook.VIEWS` (analyses, designs, arms and
    prices, serial and closed-loop) its ``_repr_html_`` / ``_repr_markdown_`` (done when this
    module is imported; under IPython :func:`dynsimp.report.notebook.register_ipython` registers
    the same views by class name).

    Example:
        >>> import dynsimp
        >>> "<math" in dynsimp.analyze(dynsimp.models.planar2r())._repr_html_()
        True
        >>> "<table" in dynsimp.models.planar2r()._repr_html_()
        True
    """
    from . import notebook

    for module, name, kind, target in notebook.VIEWS:
        cls = getattr(importlib.import_module(module), name)
        setattr(cls, notebook.METHOD[kind], notebook.view(target))


attach_views()  # the renderer registers itself on the results: they never import it
