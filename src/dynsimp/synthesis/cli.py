"""``dynsimp simplify``: the command body for serial and closed-loop arms, and its terminal summary.

The top-level CLI parses the options and hands them here; :func:`simplify_command` dispatches on
the arm's type (:class:`~dynsimp.loops.ClosedLoopRobot` or a serial :class:`~dynsimp.model.Robot`).

Example:
    >>> import io, dynsimp
    >>> from rich.console import Console
    >>> result = dynsimp.simplify(dynsimp.models.planar2r(), "invariant", freedom="counterweights",
    ...                           configurations=500, envelope_margin=0.1)
    >>> out = Console(file=io.StringIO(), width=120)
    >>> print_summary(result, None, out)
    >>> "verified" in out.file.getvalue()
    True
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rich.console import Console
from rich.markup import escape  # names and paths are text, not Rich markup
from rich.table import Table

from ..analysis.tolerance import RELATIVE_TOLERANCE
from ..io.outputs import check_outputs, print_json, write_outputs  # print_json: standard JSON (no NaN)
from ..loops import ClosedLoopRobot
from .price import price_figure_path, reference_torques_png
from .summary import print_fixes, print_limits, print_payload

#: Why the alternatives are left out by default, in the terminal and the JSON alike.
ALTERNATIVES_NOTE = "every parameter symbolic, 2-3 times the symbolic work: --conditions full"


def console() -> Console:
    """A Rich console; when printing to a file or pipe it is 120 columns wide, not 80."""
    con = Console()
    return con if con.is_terminal else Console(width=120)


def simplify_command(
    robot,
    goal: str,
    options: dict[str, Any],
    out: str | None,
    force: bool,
    as_json: bool,
    model: str | None = None,
    conditions: str = "goal",
) -> int:
    """Simplify ``robot`` with the command line's ``options`` (:func:`dynsimp.cli.simplify_options`),
    print the result, write ``out``; the exit code (``conditions``: ``"goal"`` or ``"full"``, see
    :meth:`dynsimp.synthesis.SimplifyResult.to_dict`). A closed-loop arm goes to
    :func:`closed_loop_command` (the same options, refusing a kinematic change:
    :data:`dynsimp.synthesis.closed_loop.SERIAL_ONLY`). ``model``: the file
    read, named in an error about its data found late (a link no envelope can hold).

    Example:
        >>> from dynsimp import models
        >>> from dynsimp.cli import simplify_options
        >>> options = simplify_options(payload="1@0,0,0", joints="1")
        >>> simplify_command(models.fivebar(), "invariant", options, None, False, False)  # doctest: +ELLIPSIS
        fivebar (closed loop): goal invariant (joints 1), freedom redistribute, a 1 kg tool at (0, 0, 0) m on ...
        0
    """
    if isinstance(robot, ClosedLoopRobot):
        from .closed_loop import refuse_serial_only

        options = dict(options)
        refuse_serial_only(robot, options)  # one list of what a closed-loop arm refuses
        options.pop("certify", None)  # closed-loop goals have no structural obstacles to certify
        freedom, lock = options.pop("freedom"), options.pop("lock")
        return closed_loop_command(robot, goal, freedom, lock, out, force, as_json, **options)
    # a serial arm: dynsimp.simplify; the terminal and the JSON show the same conditions from the
    # same analysis, the goal's, and with conditions="full" the alternatives as well
    from .. import synthesis  # looked up on use: the one dispatching entry (tests replace it)
    from ..model import ModelError

    figure = price_figure_path(out) if out is not None else None
    sprung = str(options.get("freedom", "")).startswith("springs")
    if out is not None and sprung and Path(out).suffix.lower() == ".urdf":  # before the work, as --out is
        raise ValueError(f"{out}: URDF has no springs; write a design with springs as a model file (.yaml) or MJCF")
    if figure is not None:  # refused before the computation, as --out is
        check_outputs([figure], force=force)
    try:
        result = synthesis.simplify(robot, goal, **options)
    except ModelError as exc:  # a problem of the model's data found late: name the file too
        if exc.file is not None or model is None or not Path(model).is_file():
            raise
        raise ModelError(exc.message, file=model, link=exc.link, joint=exc.joint, field=exc.field) from None
    written = None
    if out is not None and result.modified is not None and (result.feasible or options["best_effort"]):
        png = reference_torques_png(result.price, title=f"{robot.name}: reference-motion torques before/after")
        write_outputs({out: result.design_content(out), figure: png}, force=force)  # both or neither
        written = str(out)
    if as_json:
        data = result.to_dict(output=written, conditions=conditions)
        data["price_figure"] = str(figure) if written else None
        print_json(data)
    else:
        print_summary(result, written, console(), conditions=conditions)
        if written:
            console().print(f"reference-motion torques before/after plotted in {escape(str(figure))}")
    return 0


def closed_loop_command(
    robot: ClosedLoopRobot,
    goal: str,
    freedom: str,
    lock: list[str],
    out: str | None,
    force: bool,
    as_json: bool,
    configurations: int = 10_000,
    **options: Any,
) -> int:
    """Run :func:`dynsimp.synthesis.closed_loop.simplify_closed_loop` (``options``: its keywords),
    print, write ``out``; the exit code.

    Example:
        >>> from dynsimp import models
        >>> closed_loop_command(models.fivebar(), "decoupled", "redistribute", [], None, False, as_json=False,
        ...                     configurations=300)  # doctest: +ELLIPSIS
        fivebar (closed loop): goal invariant + decoupled, freedom redistribute
        ...
        0
    """
    from .closed_loop import simplify_closed_loop

    formats = (".yaml", ".yml") + ((".xml", ".mjcf") if getattr(robot.source, "format", None) == "mjcf" else ())
    if out is not None and Path(out).suffix.lower() not in formats:
        raise ValueError(f"{out}: a closed-loop design is written as {' or '.join(formats)} (the input's format)")
    figure = price_figure_path(out) if out is not None else None  # beside the design, as for serial arms
    if out is not None:  # refused before the work: an existing file (without --force), a link
        check_outputs([out, figure], force=force)
    result = simplify_closed_loop(robot, goal, freedom=freedom, lock=lock, configurations=configurations, **options)
    written = None
    if out is not None and (result.feasible or result.best_effort) and result.modified is not None:
        from ..io import design_content

        files = {out: design_content(result.modified, out)}
        if result.price is not None:
            title = f"{robot.name}: torques of the reference sweep of the actuated joints, before/after"
            files[figure] = reference_torques_png(result.price, title=title)
        write_outputs(files, force=force)  # the design and its figure, both or neither
        written = str(out)
    if as_json:
        data = result.to_dict(output=written)
        data["price_figure"] = str(figure) if written else None
        print_json(data)
        return 0
    con = console()
    carried = ""
    if result.payload is not None:
        carried = f", {result.payload.describe()} on {escape(robot.tree.links[-1].name)}"
    con.print(
        f"[bold]{escape(robot.name)}[/bold] (closed loop): goal {escape(result.goal.label)}, freedom {result.freedom}"
        f"{carried}"
    )
    if result.conditions:
        con.print("conditions on the barycentric parameters (link frames; h = m c, inertia about the frame origin):")
        for label, equations in result.conditions.items():
            for equation in equations:
                con.print(escape(f"  {label}:  {equation}"))
    print_envelopes(result, con)  # the same table as for a serial arm, per tree link
    print_limits(result, con)
    if not result.feasible:
        con.print(f"[bold red]infeasible[/bold red]: {escape(result.reason)}")
        print_fixes(result, con)
        if not result.best_effort:
            print_price(result, con)
            return 0
        con.print("best effort: the closest realizable design (least squares of the requirements), figures below")
    if result.changes:
        table = Table(title="changes to the inertial data (barycentric, link frames)")
        for name in ("link", "parameter", "from", "to"):
            table.add_column(name)
        for c in result.changes:
            table.add_row(escape(c["link"]), escape(c["parameter"]), f"{c['from']:.6g}", f"{c['to']:.6g}")
        con.print(table)
    for c in result.counterweights:
        where = ", ".join(f"{x:.4g}" for x in c.position)
        link = escape(robot.tree.links[c.link - 1].name)
        con.print(f"counterweight on {link}: {c.mass:.4g} kg at ({where}) m (its frame)")
    if result.counterweights:
        con.print(f"added mass {result.added_mass:.4g} kg (folded into the links' inertial data of the design)")
    print_springs(result.spring_rows, result.spring_balance, con)
    v = result.verification
    con.print(
        f"verified over {v['configurations']} assembled states within {v['spread']} of the reference "
        f"(Coriolis at {v['coriolis_configurations']}): max spread of M_r {v['max_gim_spread']:.3g}, "
        f"max off-diagonal {v['max_offdiagonal']:.3g}, max Coriolis {v['max_coriolis']:.3g}, "
        f"max {'static torque (gravity + springs)' if result.springs else 'gravity torque'} {v['max_gravity']:.3g}"
    )
    print_price(result, con)
    print_payload(result, con)
    if result.feasible:
        con.print(
            f"[bold green]verified[/bold green]: the goal holds within {RELATIVE_TOLERANCE:g} of the scale of M_r "
            f"({v['gim_scale']:.3g}) and of the arm's weight at reach ({v['gravity_scale']:.3g})"
        )
    if written:
        con.print(escape(f"design written to {written}; reference-sweep torques plotted in {figure}"))
    return 0


# ---------------------------------------------------------------------------------------------
# the terminal summary of a serial simplification


def _figure(value: float) -> str:
    return f"{value:.3g}"


def print_summary(result, written: str | None, console: Console, conditions: str = "goal") -> None:
    """Print a short, readable account of a :class:`~dynsimp.synthesis.SimplifyResult`
    (``conditions="full"``: with the alternatives, kinematics symbolic)."""
    robot = result.original
    goal = result.goal.label
    carried = "" if result.payload is None else f", {result.payload.describe()}"
    console.print(f"[bold]{escape(robot.name)}[/bold]: goal [bold]{goal}[/bold], freedom {result.freedom}{carried}")
    varying = [
        f"{'g' if r.kind == 'balanced' else 'i'}_{r.row}{'' if r.kind == 'balanced' else r.col}"
        for r in _unmet_requirements(result)
    ]
    if varying:
        console.print(f"elements that violate the goal now: {', '.join(varying)}")
    # the alternatives when asked for, or already derived for the fixes (as the JSON does); first,
    # so that the conditions come from their analysis rather than a second derivation
    full = not result.structural and (conditions == "full" or "_alternatives" in vars(result))
    alternatives = result.alternatives if full else None
    if not result.structural and result.conditions:
        console.print(f"conditions on the inertial parameters ({len(result.conditions)} independent):")
        for c in result.conditions:
            console.print(f"  {_readable(c['equation'])}")
        if result.freedom.startswith("springs"):  # the design meets the energy requirement instead
            console.print("  (for mass alone: with springs, the energy of gravity and springs is kept constant)")
    if full and not alternatives:  # no element's conditions share a factor
        console.print("alternatives with the kinematics symbolic: none")
    elif full:
        console.print(f"alternatives, kinematics symbolic ({len(alternatives)}; each a set that holds together):")
        for option in alternatives:
            console.print(f"  {' and '.join(_readable(c['equation']) for c in option)}")
    elif not result.structural:
        console.print(f"alternatives with the kinematics symbolic: not derived ({ALTERNATIVES_NOTE})")
    print_envelopes(result, console)
    print_limits(result, console)
    if not result.feasible:
        console.print(f"[bold red]infeasible[/bold red]: {escape(result.reason)}")
        if result.certificate:
            console.print(f"certificate: {result.certificate}")
        print_fixes(result, console)
        if not result.best_effort:
            return
        reduced = ", ".join(f"{name} by {100 * value:.1f}%" for name, value in result.reduction.items())
        console.print(f"best effort: the closest realizable design reduces {reduced} (figures below)")
    if result.changes:
        table = Table(title="changes to the inertial data (link frames)")
        for name in ("link", "parameter", "from", "to"):
            table.add_column(name, justify="right" if name in ("from", "to") else "left")
        for c in result.changes:
            table.add_row(escape(f"{c['link']} {c['name']}"), c["parameter"], f"{c['from']:.6g}", f"{c['to']:.6g}")
        console.print(table)
    if result.counterweights:
        console.print(f"counterweights: {result.added_mass:.6g} kg in all")
        for cw in result.counterweights:
            pos = ", ".join(f"{v:.4g}" for v in cw.position)
            console.print(f"  link {cw.link}: {cw.mass:.4g} kg at ({pos}) m")
    print_springs(result.spring_rows, result.spring_balance, console)
    before, after = result.verification_before, result.verification
    table = Table(title=f"verification: {after.configurations} random states, |joint rates| <= 1", min_width=60)
    for name in ("figure", "before", "after"):
        table.add_column(name, justify="left" if name == "figure" else "right")
    table.add_row("max spread of a GIM element", _figure(before.max_gim_spread), _figure(after.max_gim_spread))
    table.add_row("max |Coriolis-matrix entry|", _figure(before.max_coriolis), _figure(after.max_coriolis))
    table.add_row("max |off-diagonal GIM element|", _figure(before.max_offdiagonal), _figure(after.max_offdiagonal))
    held = "max |static torque| (gravity + springs)" if result.modified is not None and result.modified.springs else (
        "max |gravity torque|"
    )
    table.add_row(held, _figure(before.max_gravity), _figure(after.max_gravity))
    console.print(table)
    print_price(result, console)
    print_payload(result, console)
    if result.feasible:
        console.print(
            f"[bold green]verified[/bold green]: the goal holds within {RELATIVE_TOLERANCE:g} of the GIM scale "
            f"({after.gim_scale:.3g}) and of the arm's weight at reach ({after.gravity_scale:.3g})"
        )
    if written:
        console.print(f"modified design written to {escape(str(written))}")


def print_springs(rows: list[dict], balance: dict | None, console: Console) -> None:
    """The design's springs (:mod:`dynsimp.synthesis.springs`): each one's ends (points in the
    bodies' link frames), stiffness and peak tension along the reference motion; then, with a
    free length, how far the balance is off.

    Example:
        >>> import io
        >>> out = Console(file=io.StringIO(), width=120)
        >>> rows = [{"name": "arm_spring1", "link_a": "base", "point_a": [0, 0, 0.5], "link_b": "arm",
        ...          "point_b": [0.2, 0, 0], "stiffness": 300.0, "free_length": 0.0, "peak_tension": 150.0}]
        >>> print_springs(rows, None, out)
        >>> "300 N/m" in out.file.getvalue()
        True
    """
    if not rows:
        return
    table = Table(title="springs (zero free length)" if not balance or not balance["free_length"] else
                  f"springs (free length {balance['free_length']:g} m)")  # fmt: skip
    for name in ("spring", "from (its frame, m)", "to (its frame, m)", "stiffness", "peak tension"):
        table.add_column(name, justify="right" if name in ("stiffness", "peak tension") else "left")
    for row in rows:
        ends = [f"{row[f'link_{e}']} ({', '.join(f'{v:.4g}' for v in row[f'point_{e}'])})" for e in "ab"]
        table.add_row(escape(row["name"]), *(escape(e) for e in ends), f"{row['stiffness']:.4g} N/m",
                      f"{row['peak_tension']:.4g} N")  # fmt: skip
    console.print(table)
    if balance and balance["free_length"]:
        console.print(
            f"with free length {balance['free_length']:g} m the balance is approximate: largest static torque "
            f"{balance['residual']:.3g} N m over the verification states ({100 * balance['relative']:.3g}% of the "
            f"arm's weight at reach; {balance['zero_free_length_residual']:.3g} N m with zero free length)"
        )


def _span(pair) -> str:
    low, high = (float(v) for v in pair)
    return _figure(low) if abs(high - low) <= RELATIVE_TOLERANCE * max(abs(high), 1e-300) else f"{low:.3g}..{high:.3g}"


def _spring_rows(price, row) -> None:
    """Rows of the springs' peak loads (N), for the arms that have springs."""
    loads = price.springs
    if loads[0] is None and loads[1] is None:
        return

    def each(which: int, pick) -> str:
        return "-" if loads[which] is None else pick(loads[which])

    names = list(dict.fromkeys([*(loads[0].springs if loads[0] else ()), *(loads[1].springs if loads[1] else ())]))
    for name in names:
        def tension(sl, name=name) -> str:
            return _figure(sl.peak_tension[sl.springs.index(name)]) if name in sl.springs else "-"

        row(f"spring {escape(name)}: peak tension = load on each attachment (N)", each(0, tension), each(1, tension))
    joints = [sl for sl in loads if sl is not None and sl.joint_force is not None]
    if joints:
        for j in range(len(joints[0].joint_force)):
            def through(sl, j=j) -> str:
                return _figure(sl.joint_force[j]) if sl.joint_force else "-"

            row(f"joint {j + 1}: peak spring force through its bearing (N)", each(0, through), each(1, through))


def print_price(result, console: Console) -> None:
    """The price table: mass, each joint's reflected inertia (range over the verified states),
    largest gravity torque, peak and RMS torque along the reference motion and peak / effort
    limit, the payload capacity, before and after; then a line for an arm over its limits."""
    price = result.price
    has_after = price.total_mass[1] is not None
    speeds = ", ".join(f"{v:.3g}" for v in price.motion.peak_speed)
    limited = any(v is not None for v in (*price.motion.speed_limit, *price.motion.accel_limit))
    pace = "within the joints' speed limits" if limited else "(no speed limits: the default duration)"
    loop = isinstance(result.original, ClosedLoopRobot)
    verified = result.verification["configurations"] if loop else result.verification.configurations
    motion = "sweep of the actuated joints around the reference" if loop else "motion"
    dynamics = "the reduced inverse dynamics" if loop else "inverse dynamics"
    tip = f"on {result.original.tree.links[-1].name}" if loop else "at the tip"
    table = Table(
        title="the price of the design",
        caption=f"reflected inertia: range over the {verified} verified states; torques: "
        f"the {price.duration:.3g} s reference {motion} {pace} (peak speeds {speeds}; "
        f"docs/{'loops' if loop else 'synthesis'}.md), {dynamics} with gravity; RMS weighted by time; payload "
        f"capacity: the largest point mass {tip} with every joint within its effort limit along that motion",
        min_width=60,
    )
    for name in ("figure", "before", "after"):
        table.add_column(name, justify="left" if name == "figure" else "right")

    def row(name: str, before: str, after) -> None:
        table.add_row(name, before, after if has_after else "-")

    def ratio(value) -> str:
        if value is None:
            return "no limit"
        text = f"{value:.3g}"
        return f"[bold red]{text} over[/bold red]" if value > 1 else text

    row("total mass (kg)", _figure(price.total_mass[0]), has_after and _figure(price.total_mass[1]))
    if price.added_mass:
        row("added mass (kg)", "0", _figure(price.added_mass))
    held = "max |gravity + spring torque|" if any(price.springs) else "max |gravity torque|"
    row(held, _figure(price.max_gravity[0]), has_after and _figure(price.max_gravity[1]))
    _spring_rows(price, row)
    inertia_before, inertia_after = price.reflected_inertia
    peak_before, peak_after = price.peak_torque
    rms_before, rms_after = price.rms_torque
    limit_before, limit_after = price.peak_to_limit(0), price.peak_to_limit(1)
    for j in range(len(inertia_before)):
        after = has_after and _span(inertia_after[j])
        row(f"joint {j + 1} reflected inertia i_{j + 1}{j + 1}", _span(inertia_before[j]), after)
        after = has_after and f"{peak_after[j]:.3g} | {rms_after[j]:.3g}"
        row(f"joint {j + 1} peak | RMS torque", f"{peak_before[j]:.3g} | {rms_before[j]:.3g}", after)
        if price.effort_limit[j] is not None:
            row(f"joint {j + 1} peak / effort limit {price.effort_limit[j]:g}", ratio(limit_before[j]),
                has_after and ratio(limit_after[j]))
    if any(e is not None for e in price.effort_limit):
        row("payload capacity (kg)", _capacity(price.payload_capacity[0]),
            has_after and _capacity(price.payload_capacity[1]))
    console.print(table)
    for which, name in ((0, "the original"), (1, "the design")):
        if price.within_limits(which) is False:
            ratios = price.peak_to_limit(which)
            over = ", ".join(f"joint {j + 1} at {r:.2f}x" for j, r in enumerate(ratios) if r is not None and r > 1)
            console.print(f"[bold red]over its effort limits[/bold red]: {name} along the reference motion ({over})")


def _capacity(value) -> str:
    if value is None:
        return "none (over a limit unloaded)"
    return "unbounded" if value == float("inf") else f"{value:.3g}"


def print_envelopes(result, console: Console) -> None:
    """The envelopes the design was kept in, and how the original and the design sit in them."""
    rows = result.envelope_rows()
    if rows is None:
        console.print("envelopes: off (--no-envelope)")
        return
    if not rows:
        return
    from ..io.geometry import envelope_from_spec

    table = Table(title="envelopes (link frames): where each link's mass may be", min_width=60)
    for name in ("link", "from", "shape", "constraints", "original", "design"):
        table.add_column(name, justify="right" if name in ("original", "design") else "left")
    for row in rows:
        shape = envelope_from_spec(row["envelope"]).describe()
        design = f"{row['scale_design']:.3g}" if "scale_design" in row else "-"
        exact = "exact" if row["exact"] else "necessary"
        original = f"{row['scale_original']:.3g}"
        table.add_row(escape(f"{row['link']} {row['name']}"), escape(row["source"]), shape, exact, original, design)
    table.caption = (
        "original, design: the smallest scale of the envelope that admits the body, from tr(J Q) (<= 1: inside)"
    )
    console.print(table)


def _readable(equation: str) -> str:
    """``Eq(lhs, 0)`` as ``lhs = 0``."""
    import sympy

    eq = sympy.sympify(equation)
    return f"{sympy.sstr(eq.lhs)} = {sympy.sstr(eq.rhs)}"


def _unmet_requirements(result):
    """Requirements the original robot does not meet (its data break the equations)."""
    import numpy as np

    from ..core.regressor import barycentric_parameters

    phi = barycentric_parameters(result.original).ravel()
    return [r for r in result.requirements if len(r.rows) and np.abs(r.rows @ phi).max() > RELATIVE_TOLERANCE]
