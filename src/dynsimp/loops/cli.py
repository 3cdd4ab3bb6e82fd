"""``dynsimp simplify`` on a closed-loop arm: the body the CLI hands such a model to.

Example:
    >>> from dynsimp import models
    >>> simplify_command(models.fivebar(), "decoupled", "redistribute", [], None, False, as_json=False,
    ...                  configurations=300)  # doctest: +ELLIPSIS
    fivebar (closed loop): goal invariant + decoupled, freedom redistribute
    ...
    0
"""

from __future__ import annotations

from pathlib import Path

from .robot import ClosedLoopRobot

#: Options of ``dynsimp simplify`` that closed-loop arms do not take yet, as the user wrote them.
UNSUPPORTED = {
    "best_effort": "--best-effort",
    "joints": "--joints",
    "elements": "--elements",
    "payload": "--payload",
    "objective_inertia": "--objective inertia",
}


def refuse_unsupported(**given: bool) -> None:
    """Refuse (``ValueError``, exit 2) an option a closed-loop ``simplify`` would otherwise ignore.

    Example:
        >>> refuse_unsupported(payload=True, joints=False)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: --payload is not supported for closed-loop arms yet (they take --goal, --freedom, ...)
    """
    used = [UNSUPPORTED[name] for name, value in given.items() if value]
    if used:
        raise ValueError(
            f"{', '.join(used)} {'is' if len(used) == 1 else 'are'} not supported for closed-loop arms yet (they take "
            "--goal, --freedom, --lock, --objective nearest|mass, --max-added-mass, --envelope*, --no-envelope, --out)"
        )


def simplify_command(
    robot: ClosedLoopRobot,
    goal: str,
    freedom: str,
    lock: list[str],
    out: str | None,
    force: bool,
    as_json: bool,
    configurations: int = 10_000,
    objective: str | None = None,
    max_added_mass: float | None = None,
    envelopes: bool = True,
    envelope_margin: float = 0.0,
    envelope_overrides=None,
) -> int:
    """Run :func:`dynsimp.loops.synthesis.simplify_closed_loop`, print, write ``out``; the exit code."""
    from .synthesis import simplify_closed_loop

    formats = (".yaml", ".yml") + ((".xml", ".mjcf") if getattr(robot.source, "format", None) == "mjcf" else ())
    if out is not None and Path(out).suffix.lower() not in formats:
        raise ValueError(f"{out}: a closed-loop design is written as {' or '.join(formats)} (the input's format)")
    from ..io.outputs import check_outputs, write_outputs
    from ..synthesis.price import price_figure_path, reference_torques_png

    figure = price_figure_path(out) if out is not None else None  # beside the design, as for serial arms
    if out is not None:
        check_outputs([out, figure], force=force)
    result = simplify_closed_loop(
        robot,
        goal,
        freedom=freedom,
        lock=lock,
        configurations=configurations,
        objective=objective,
        max_added_mass=max_added_mass,
        envelopes=envelopes,
        envelope_margin=envelope_margin,
        envelope_overrides=envelope_overrides,
    )
    written = None
    if out is not None and result.feasible and result.modified is not None:
        from ..io import design_content

        files = {out: design_content(result.modified, out)}
        if result.price is not None:
            title = f"{robot.name}: torques of the reference sweep of the actuated joints, before/after"
            files[figure] = reference_torques_png(result.price, title=title)
        write_outputs(files, force=force)  # the design and its figure, both or neither
        written = str(out)
    if as_json:
        from ..cli import print_json  # one standard JSON object (no NaN)

        data = result.to_dict(output=written)
        data["price_figure"] = str(figure) if written else None
        print_json(data)
        return 0
    from rich.console import Console
    from rich.table import Table

    con = Console() if Console().is_terminal else Console(width=120)
    goals = " + ".join(result.goal.names)
    con.print(f"[bold]{robot.name}[/bold] (closed loop): goal {goals}, freedom {result.freedom}")
    if result.conditions:
        con.print("conditions on the barycentric parameters (link frames; h = m c, inertia about the frame origin):")
        for label, equations in result.conditions.items():
            for equation in equations:
                con.print(f"  {label}:  {equation}")
    from ..report.simplify import print_envelopes

    print_envelopes(result, con)  # the same table as for a serial arm, per tree link
    if not result.feasible:
        con.print(f"[bold red]infeasible[/bold red]: {result.reason}")
        return 0
    if result.changes:
        table = Table(title="changes to the inertial data (barycentric, link frames)")
        for name in ("link", "parameter", "from", "to"):
            table.add_column(name)
        for c in result.changes:
            table.add_row(c["link"], c["parameter"], f"{c['from']:.6g}", f"{c['to']:.6g}")
        con.print(table)
    for c in result.counterweights:
        where = ", ".join(f"{x:.4g}" for x in c.position)
        con.print(f"counterweight on {robot.tree.links[c.link - 1].name}: {c.mass:.4g} kg at ({where}) m (its frame)")
    if result.counterweights:
        con.print(f"added mass {result.added_mass:.4g} kg (folded into the links' inertial data of the design)")
    v = result.verification
    con.print(
        f"verified over {v['configurations']} assembled states within {v['spread']} of the reference "
        f"(Coriolis at {v['coriolis_configurations']}): max spread of M_r {v['max_gim_spread']:.3g}, "
        f"max off-diagonal {v['max_offdiagonal']:.3g}, max Coriolis {v['max_coriolis']:.3g}, "
        f"max gravity torque {v['max_gravity']:.3g}"
    )
    if result.price is not None and result.price.reflected_inertia[1] is not None:
        price = result.price
        title = f"price (reflected inertia of M_r over the verified states; {price.duration:g} s reference sweep)"
        table = Table(title=title)
        for name in ("joint", "i_jj before", "i_jj after", "peak torque before", "peak torque after"):
            table.add_column(name, justify="left" if name == "joint" else "right")
        for j, name in enumerate(robot.actuated):
            ranges = [price.reflected_inertia[s][j] for s in (0, 1)]
            ranges = [f"{lo:.4g}" if abs(hi - lo) <= 1e-9 * abs(hi) else f"{lo:.4g}..{hi:.4g}" for lo, hi in ranges]
            table.add_row(name, *ranges, *(f"{price.peak_torque[s][j]:.4g}" for s in (0, 1)))
        con.print(table)
        con.print(f"total mass {price.total_mass[0]:.4g} kg -> {price.total_mass[1]:.4g} kg")
    if written:
        con.print(f"design written to {written}; reference-sweep torques plotted in {figure}")
    return 0
