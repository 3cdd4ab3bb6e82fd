"""The self-contained HTML report of a closed-loop arm (:class:`~dynsimp.loops.ClosedLoopRobot`).

The same page as for a serial arm (:mod:`dynsimp.report.html`), in the actuated coordinates:

* the arm: the spanning tree (joints, parents, placements, actuated or passive, reference), the
  links' inertial data, the loop closures and the closure check at the reference
  (:func:`dynsimp.report.tables.loop_info_tables`);
* every element of the reduced GIM ``M_r`` and gravity vector ``g_r``
  (:func:`dynsimp.analysis.closed_loop.analyze_closed_loop`): formulas where the closure is linear
  (parallelograms), checked here against the engine's reduced dynamics at the page's sample
  states; otherwise the sampled classes and the actuated coordinates each element depends on;
* with a goal, the closed-loop :func:`dynsimp.simplify` result: conditions, changes,
  counterweights, the verification before and after, and the price (mass, reflected inertia,
  peak and RMS torques along the reference sweep, with their figure);
* the dynsimp version, the command and the SHA-256 of the input.

Example:
    >>> import dynsimp
    >>> page = report_closed_loop(dynsimp.models.fivebar(), samples=100)
    >>> page.html.startswith("<!DOCTYPE html>"), page.html.count('class="formula"')
    (True, 5)
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import sympy
from rich.text import Text

from ..loops import ClosedLoopRobot
from .formulas import TermPrinter, formula_html
from .page import STYLE, Report, _e, _table, data_identity, file_identity, page_html

__all__ = ["report_closed_loop"]


def rich_table_html(table) -> str:
    """A Rich :class:`~rich.table.Table` (the terminal's tables of :mod:`dynsimp.report.tables`)
    as an HTML table: its title as a caption, its markup dropped, every cell escaped.

    Example:
        >>> from rich.table import Table
        >>> t = Table(title="t"); t.add_column("a"); t.add_row("[bold]x<y[/bold]")
        >>> rich_table_html(t).split("<tbody>")[1]
        '<tr><td class="text">x&lt;y</td></tr></tbody></table>'
    """

    def plain(cell: Any) -> str:
        return _e(Text.from_markup(cell).plain if isinstance(cell, str) else str(cell))

    columns = list(table.columns)
    rows = [list(r) for r in zip(*(list(c.cells) for c in columns), strict=True)] if columns else []
    head = [plain(c.header) for c in columns] if table.show_header else None
    title = f'<p class="note">{plain(table.title)}</p>' if table.title else ""
    return title + _table(head, [[plain(c) for c in row] for row in rows], text_columns=len(columns))


def _names(robot: ClosedLoopRobot) -> dict[sympy.Symbol, str]:
    """``q_k`` of the analysis as ``theta_k`` (revolute) or ``b_k`` (prismatic actuated joints)."""
    out = {}
    for k, t in enumerate(robot.active_index, start=1):
        out[sympy.Symbol(f"q{k}")] = f"theta_{k}" if robot.tree.joints[int(t)].is_revolute else f"b_{k}"
    return out


def analysis_section(robot: ClosedLoopRobot, analysis, Qa: np.ndarray, M: np.ndarray, g: np.ndarray) -> str:
    """The reduced GIM and gravity: one row per element (formula or sampled class), and for the
    formulas their largest difference from the engine at the states ``Qa``."""
    names = _names(robot)
    printer = TermPrinter(names)
    variables = [sympy.Symbol(f"q{k + 1}") for k in range(robot.dof)]
    worst, scale = 0.0, float(np.abs(np.diagonal(M, axis1=1, axis2=2)).max())
    rows = []
    for e in [*analysis.gim.values(), *analysis.gravity]:
        deps = ", ".join(f"q{k}" for k in e.depends_on) or "–"
        lhs = f"<msub><mi>{e.name[0]}</mi><mn>{_e(e.name.split('_', 1)[1])}</mn></msub>"
        if e.expression is None:
            formula = "(sampled)"
        else:
            formula = f'<div class="formula">{formula_html(lhs, e.expression, names, printer)}</div>'
            engine = M[:, e.index[0] - 1, e.index[1] - 1] if e.kind == "gim" else g[:, e.index[0] - 1]
            f = sympy.lambdify(variables, e.expression, "numpy")
            values = np.broadcast_to(np.asarray(f(*Qa.T), dtype=float), (len(Qa),))
            worst = max(worst, float(np.abs(values - engine).max()))
        rows.append([_e(e.name), _e(e.classification), _e(deps), formula])
    joints = ", ".join(f"q{k + 1} = {a}" for k, a in enumerate(robot.actuated))
    if analysis.method == "symbolic":
        how = (
            f"Method <b>symbolic</b>: the passive joints are linear in the actuated ones, so every element is a "
            f"formula. Checked on this page: evaluated at {len(Qa)} assembled states near the reference, the "
            f"formulas differ from the engine's reduced dynamics by at most {worst:.2g} (largest diagonal element "
            f"{scale:.3g})."
        )
    else:
        v = analysis.verification
        how = (
            f"Method <b>sampled</b>: the transmission ratio of a loop changes with the configuration, so the classes "
            f"come from {v['samples']} assembled states within {v['spread']} of the reference (they hold for that "
            f"region)."
        )
    summary = (
        f"<p>Reduced dynamics in the actuated coordinates {_e(joints)}. Coriolis and centrifugal terms vanish: "
        f"<b>{'yes' if analysis.coriolis_vanishes else 'no'}</b>.</p><p class=\"note\">{how}</p>"
    )
    return summary + _table(["element", "class", "depends on", "formula"], rows, text_columns=3)


def design_section(robot: ClosedLoopRobot, result) -> str:
    """The closed-loop simplification: verdict, conditions, changes, verification and price
    (the pieces of the serial page, :mod:`dynsimp.report.design`)."""
    from .design import changes_html, legend_html, price_html, verdict_html, verification_html

    out = [verdict_html(result, where=f"on {robot.tree.links[-1].name}")]
    equations = [[_e(label), f"<code>{_e(eq)}</code>"] for label, eqs in result.conditions.items() for eq in eqs]
    if equations:
        out.append('<h3>Conditions</h3><p class="note">On the barycentric parameters of the tree\'s links (link '
                   "frames; h = m c, inertia about the frame origin).</p>")
        out.append(_table(["requirement", "equation"], equations, text_columns=2))
    out.append(changes_html(result))
    out.append(legend_html())  # the colours of the verification and the torques below
    out.append(verification_html(result))
    for check in result.payload_checks:
        verdict = "meets the goal" if check["meets"] else "misses the goal"
        out.append(f"<p>With a payload of {check['mass']:g} kg the design {verdict} (verified).</p>")
    if result.price is not None and result.price.total_mass[1] is not None:
        motion = "a sweep of the actuated coordinates about the reference, minimum-jerk"
        out.append(price_html(result.price, result.verification.get("configurations"), list(robot.actuated), motion))
    return "".join(out)


def robot_fragment(robot: ClosedLoopRobot) -> str:
    """A closed-loop arm for a notebook: the page's tables of the tree, links and loops."""
    body = "".join(rich_table_html(t) for t in _info_tables(robot))
    return f'<div class="dynsimp"><style>{STYLE}</style><p><b>{_e(robot.name)}</b> (closed loop)</p>{body}</div>'


def _info_tables(robot: ClosedLoopRobot):
    from .tables import loop_info_tables

    return loop_info_tables(robot)


def analysis_fragment(analysis, samples: int = 100) -> str:
    """A :class:`~dynsimp.analysis.closed_loop.LoopAnalysis` for a notebook: the page's table
    of the reduced elements, the formulas checked at ``samples`` fresh assembled states."""
    from ..analysis.closed_loop import samples as loop_samples
    from ..core.dynamics import gim, gravity_torques

    robot = analysis.robot
    Qa, _ = loop_samples(robot, samples, seed=11)
    body = analysis_section(robot, analysis, Qa, gim(robot, Qa), gravity_torques(robot, Qa))
    return f'<div class="dynsimp"><style>{STYLE}</style><p><b>{_e(robot.name)}</b> (closed loop)</p>{body}</div>'


def result_fragment(result) -> str:
    """A :class:`~dynsimp.synthesis.closed_loop.LoopSimplifyResult` for a notebook: the page's
    summary and design section."""
    from .design import summary_html

    robot = result.original
    where = f"on {robot.tree.links[-1].name}"
    body = summary_html(result, where) + design_section(robot, result)
    return f'<div class="dynsimp"><style>{STYLE}</style>{body}</div>'


def report_closed_loop(
    robot: ClosedLoopRobot,
    goal: str | None = None,
    *,
    model: Any = None,
    out: str | Path | None = None,
    overwrite: bool = False,
    command: str | None = None,
    samples: int = 2000,
    **simplify_options: Any,
) -> Report:
    """Build the page of a closed-loop arm (see the module docstring); ``model`` is what the
    arm was loaded from (for the page's provenance), the other arguments as for
    :func:`dynsimp.report.html.report`, which hands a closed-loop arm here."""
    from ..analysis import analyze
    from ..analysis.closed_loop import samples as loop_samples
    from ..core.dynamics import gim, gravity_torques
    from .tables import loop_info_tables

    if out is not None and Path(out).exists() and not overwrite:
        raise FileExistsError(f"{out} exists; pass overwrite=True (CLI: --force) to replace it")
    seconds: dict[str, float] = {}
    clock = time.perf_counter()
    analysis = analyze(robot)
    Qa, _ = loop_samples(robot, min(samples, 500), seed=11)  # fresh states, not the analysis's
    M, g = gim(robot, Qa), gravity_torques(robot, Qa)
    seconds["analysis"] = time.perf_counter() - clock
    result = None
    if goal is not None:
        from ..synthesis import simplify

        result = simplify(robot, goal, **simplify_options)
        seconds["simplify"] = time.perf_counter() - clock - seconds["analysis"]
    command = command or f"dynsimp.report({robot.name!r}" + (f", goal={goal!r})" if goal else ")")
    sections = [("arm", "The arm", "".join(rich_table_html(t) for t in loop_info_tables(robot)))]
    sections.append(("formulas", "Reduced GIM and gravity torques", analysis_section(robot, analysis, Qa, M, g)))
    if result is not None:
        sections.append(("design", f"Simplification: {result.goal.label}", design_section(robot, result)))
    from ..io.modelfile import loop_model_dict
    from .design import summary_html

    loops = ", ".join(lp.name for lp in robot.loops)
    note = (f"closed loop: {robot.dof} actuated coordinates ({_e(', '.join(robot.actuated))}), {robot.tree.dof} "
            f"tree joints, loops {_e(loops)}")
    source = file_identity(model if model is not None else robot.name) or data_identity(loop_model_dict(robot))
    page = page_html(
        sections, name=robot.name, note=note, goal=result.goal.label if result is not None else None,
        opening=summary_html(result, where=f"on {robot.tree.links[-1].name}") if result is not None else "",
        command=command, source=source,
    )
    written = Report(page, robot, analysis, result, None, seconds)
    if out is not None:
        written.save(out, overwrite=overwrite)
    return written
