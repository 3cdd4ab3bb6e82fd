"""The terminal summary of a simplification: what varied, the conditions, the changes, and the
verification figures before and after.

Example:
    >>> import io, dynsimp
    >>> from rich.console import Console
    >>> result = dynsimp.simplify(dynsimp.models.planar2r(), "invariant", configurations=500)
    >>> out = Console(file=io.StringIO(), width=120)
    >>> print_summary(result, None, out)
    >>> "verified" in out.file.getvalue()
    True
"""

from __future__ import annotations

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from ..analysis.tolerance import RELATIVE_TOLERANCE


def _figure(value: float) -> str:
    return f"{value:.3g}"


def print_summary(result, written: str | None, console: Console) -> None:
    """Print a short, readable account of a :class:`~dynsimp.synthesis.SimplifyResult`."""
    robot = result.original
    goal = result.goal.label
    carried = "" if result.payload is None else f", payload 0..{result.payload.mass:g} kg"
    console.print(f"[bold]{escape(robot.name)}[/bold]: goal [bold]{goal}[/bold], freedom {result.freedom}{carried}")
    varying = [
        f"{'g' if r.kind == 'balanced' else 'i'}_{r.row}{'' if r.kind == 'balanced' else r.col}"
        for r in _unmet_requirements(result)
    ]
    if varying:
        console.print(f"elements that violate the goal now: {', '.join(varying)}")
    if not result.structural and result.conditions:
        console.print(f"conditions on the inertial parameters ({len(result.conditions)} independent):")
        for c in result.conditions:
            console.print(f"  {_readable(c['equation'])}")
    print_envelopes(result, console)
    if not result.feasible:
        console.print(f"[bold red]infeasible[/bold red]: {escape(result.reason)}")
        if result.certificate:
            console.print(f"certificate: {result.certificate}")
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
    before, after = result.verification_before, result.verification
    table = Table(title=f"verification: {after.configurations} random states, |joint rates| <= 1", min_width=60)
    for name in ("figure", "before", "after"):
        table.add_column(name, justify="left" if name == "figure" else "right")
    table.add_row("max spread of a GIM element", _figure(before.max_gim_spread), _figure(after.max_gim_spread))
    table.add_row("max |Coriolis-matrix entry|", _figure(before.max_coriolis), _figure(after.max_coriolis))
    table.add_row("max |off-diagonal GIM element|", _figure(before.max_offdiagonal), _figure(after.max_offdiagonal))
    table.add_row("max |gravity torque|", _figure(before.max_gravity), _figure(after.max_gravity))
    console.print(table)
    print_price(result, console)
    for check in result.payload_checks:
        verdict = "meets the goal" if check["meets"] else "[bold red]misses the goal[/bold red]"
        console.print(f"with a payload of {check['mass']:g} kg the design {verdict} (verified)")
    if result.feasible:
        console.print(
            f"[bold green]verified[/bold green]: the goal holds within {RELATIVE_TOLERANCE:g} of the GIM scale "
            f"({after.gim_scale:.3g}) and of the arm's weight at reach ({after.gravity_scale:.3g})"
        )
    if written:
        console.print(f"modified design written to {escape(str(written))}")


def _span(pair) -> str:
    low, high = (float(v) for v in pair)
    return _figure(low) if abs(high - low) <= RELATIVE_TOLERANCE * max(abs(high), 1e-300) else f"{low:.3g}..{high:.3g}"


def print_price(result, console: Console) -> None:
    """The price table: mass, each joint's reflected inertia (range over the verified states),
    largest gravity torque, peak and RMS torque along the reference motion, before and after."""
    price = result.price
    has_after = price.total_mass[1] is not None
    table = Table(
        title="the price of the design",
        caption=f"reflected inertia: range over the {result.verification.configurations} verified states; torques: "
        f"the {price.duration:g} s reference motion (docs/synthesis.md), inverse dynamics with gravity",
        min_width=60,
    )
    for name in ("figure", "before", "after"):
        table.add_column(name, justify="left" if name == "figure" else "right")

    def row(name: str, before: str, after) -> None:
        table.add_row(name, before, after if has_after else "-")

    row("total mass (kg)", _figure(price.total_mass[0]), has_after and _figure(price.total_mass[1]))
    if price.added_mass:
        row("added mass (kg)", "0", _figure(price.added_mass))
    row("max |gravity torque|", _figure(price.max_gravity[0]), has_after and _figure(price.max_gravity[1]))
    inertia_before, inertia_after = price.reflected_inertia
    peak_before, peak_after = price.peak_torque
    rms_before, rms_after = price.rms_torque
    for j in range(len(inertia_before)):
        after = has_after and _span(inertia_after[j])
        row(f"joint {j + 1} reflected inertia i_{j + 1}{j + 1}", _span(inertia_before[j]), after)
        after = has_after and f"{peak_after[j]:.3g} | {rms_after[j]:.3g}"
        row(f"joint {j + 1} peak | RMS torque", f"{peak_before[j]:.3g} | {rms_before[j]:.3g}", after)
    console.print(table)


def print_envelopes(result, console: Console) -> None:
    """The envelopes the design was kept in, and how the original and the design sit in them."""
    rows = result.envelope_rows()
    if rows is None:
        console.print("envelopes: off (--no-envelope)")
        return
    if not rows:
        return
    from ..envelope import envelope_from_spec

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
