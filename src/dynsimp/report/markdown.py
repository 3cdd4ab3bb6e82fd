"""Markdown (with LaTeX) of an analysis and of a simplification, for notebooks and text.

The same pieces as the HTML report: the compact formulas of :mod:`dynsimp.report.formulas`, the
classes and dependence of the analysis, the conditions, changes and verification figures of a
:class:`~dynsimp.synthesis.SimplifyResult`.

Example:
    >>> import dynsimp
    >>> text = analysis_markdown(dynsimp.analyze(dynsimp.models.planar2r()))
    >>> print(text.splitlines()[2])
    | element | class | depends on | formula |
"""

from __future__ import annotations

from .formulas import compact


def analysis_markdown(analysis) -> str:
    """A table of every element: class, joints, the compact formula as LaTeX."""
    robot = analysis.robot
    counts = {c: sum(e.classification == c for e in analysis.elements) for c in ("zero", "constant", "varying")}
    lines = [
        f"**{robot.name}**: {len(analysis.elements)} GIM elements ({counts['zero']} zero, {counts['constant']} "
        f"constant, {counts['varying']} varying); Coriolis terms vanish: "
        f"{'yes' if analysis.coriolis_vanishes else 'no'}",
        "",
        "| element | class | depends on | formula |",
        "|---|---|---|---|",
    ]
    for e in [*analysis.elements, *analysis.gravity]:
        deps = ", ".join(
            f"$\\theta_{{{k}}}$" if robot.joints[k - 1].is_revolute else f"$b_{{{k}}}$" for k in e.depends_on
        )
        formula = analysis._latex(compact(e.expression))
        lines.append(f"| ${e.latex_name}$ | {e.classification} | {deps or '–'} | ${formula}$ |")
    return "\n".join(lines) + "\n"


def result_markdown(result) -> str:
    """Goal and outcome, conditions, changes and the verification figures before/after."""
    goal = result.goal.label
    status = "feasible, verified" if result.feasible else f"infeasible: {result.reason}"
    lines = [f"**{result.original.name}**: goal **{goal}**, freedom {result.freedom} — {status}", ""]
    if result.certificate:
        lines += [f"What backs the verdict: {result.certificate}.", ""]
    if result.structural:  # no inertial data meet them: not computed (null in simplify --json)
        lines += ["No conditions on the inertial parameters are listed: no inertial data can meet them.", ""]
    elif result.conditions:
        lines.append(f"Conditions on the inertial parameters ({len(result.conditions)} independent):")
        lines.append("")
        lines += [f"- ${c['latex']}$" for c in result.conditions]
        lines.append("")
    if result.changes:
        lines += ["| link | parameter | from | to |", "|---|---|---:|---:|"]
        lines += [f"| {c['link']} {c['name']} | {c['parameter']} | {c['from']:.6g} | {c['to']:.6g} |"
                  for c in result.changes]
        lines.append("")
    before, after = result.verification_before, result.verification
    lines += [f"Verification over {after.configurations} random states:", "",
              "| figure | original | design |", "|---|---:|---:|"]
    figures = (
        ("max spread of a GIM element", "max_gim_spread"),
        ("max \\|Coriolis entry\\|", "max_coriolis"),
        ("max \\|off-diagonal element\\|", "max_offdiagonal"),
        ("max \\|gravity torque\\|", "max_gravity"),
    )
    for name, key in figures:
        lines.append(f"| {name} | {getattr(before, key):.3g} | {getattr(after, key):.3g} |")
    price = result.price
    if price.total_mass[1] is not None:
        lines += ["", f"Price: total mass {price.total_mass[0]:.4g} → {price.total_mass[1]:.4g} kg; peak torques along "
                  f"the {price.duration:g} s reference motion "
                  + ", ".join(f"{b:.3g} → {a:.3g}" for b, a in zip(*price.peak_torque, strict=True))]
    return "\n".join(lines) + "\n"


__all__ = ["analysis_markdown", "result_markdown"]
