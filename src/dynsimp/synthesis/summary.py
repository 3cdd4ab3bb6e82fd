"""The terminal lines (``dynsimp simplify``) of a simplification's limits, fixed tool, kinematic change and fixes.

Example:
    >>> import io, dynsimp
    >>> from rich.console import Console
    >>> result = dynsimp.simplify(dynsimp.models.planar2r(), "invariant", keep=0.0, configurations=500)
    >>> out = Console(file=io.StringIO(), width=120)
    >>> print_limits(result, out)
    >>> "keep 0" in out.file.getvalue()
    True
"""

from __future__ import annotations

from rich.console import Console


def limits_lines(result) -> list[str]:
    """The limits a design respects (and which bind, when infeasible) and the kinematic change
    applied, one sentence each: the words the terminal and the report both use.

    Example:
        >>> import dynsimp
        >>> result = dynsimp.simplify(dynsimp.models.planar2r(), "invariant", keep=0.0, configurations=500)
        >>> limits_lines(result)[0].startswith("limits: keep 0 of each changed link")
        True
    """
    lines = []
    limits = getattr(result, "limits", None)
    if limits is not None:
        density = "no density cap" if limits.density is None else f"density <= {limits.density:g} kg/m^3"
        added = "no added-mass bound" if limits.max_added_mass is None else (
            f"added mass <= {limits.max_added_mass:.4g} kg")
        whole = ""
        if limits.whole:
            whole = f" (link{'s' if len(limits.whole) > 1 else ''} {', '.join(str(k + 1) for k in limits.whole)} " \
                    "redesigned whole: the kinematic change alters them)"
        lines.append(f"limits: keep {limits.keep:g} of each changed link{whole}, {density}, {added}")
        if limits.binding:
            together = " (together)" if limits.jointly else ""
            lines.append(f"binding limits{together}: {', '.join(limits.binding)} (solved again without each)")
    info = getattr(result, "kinematics", None)
    if info:
        reach = info["reach"]
        volume = info["workspace_volume"]
        said = f"kinematics changed: {info['said']}; reach {reach[0]:.3g} -> {reach[1]:.3g} m"
        if volume[0] and volume[1]:
            said += f", workspace volume {volume[0]:.3g} -> {volume[1]:.3g} m^3"
        lines.append(said)
    return lines


def print_limits(result, console: Console) -> None:
    """Print :func:`limits_lines` (markup in them is text: a name from a model is data)."""
    for line in limits_lines(result):
        console.print(line, markup=False)


def print_payload(result, console: Console) -> None:
    """Whether the design meets the goal at each payload it was verified with, then a fixed
    tool's sensitivity (the goal's figures at 0.5 and 1.5 times its mass)."""
    for check in result.payload_checks:
        verdict = "meets the goal" if check["meets"] else "[bold red]misses the goal[/bold red]"
        console.print(f"with a payload of {check['mass']:g} kg the design {verdict} (verified)")
    payload = result.payload
    if payload is None or not payload.fixed or not result.payload_checks:
        return
    for check in result.payload_checks:
        if check["mass"] == payload.mass:
            continue
        targeted = check.get("targeted") or {}
        if not result.goal.partial or not targeted:  # a whole-arm goal: its three figures
            said = (f"max GIM spread {check['max_gim_spread']:.3g}, max |off-diagonal| {check['max_offdiagonal']:.3g}, "
                    f"max |gravity torque| {check['max_gravity']:.3g}")
        else:  # each element the goal targets
            said = ", ".join(f"{name} {value:.3g}" for name, value in targeted.items())
        console.print(f"tool off by {100 * (check['mass'] / payload.mass - 1):+.0f}% ({check['mass']:g} kg): {said}")


def proved_fixes(result) -> list[dict]:
    """The fixes proved by solving again, cheapest first (added mass); lifting a limit, which
    has no design of its own, last.

    Example:
        >>> from types import SimpleNamespace
        >>> fixes = [{"kind": "limit", "feasible": True}, {"kind": "room", "feasible": True, "added_mass": 0.5},
        ...          {"kind": "room", "feasible": False}]
        >>> [f["kind"] for f in proved_fixes(SimpleNamespace(fixes=fixes))]
        ['room', 'limit']
    """
    proved = [fix for fix in getattr(result, "fixes", None) or [] if fix["feasible"]]
    return sorted(proved, key=lambda fix: (fix["kind"] == "limit", fix.get("added_mass") or 0.0))


def fix_price(fix: dict, arrow: str = "->") -> str:
    """What a proved fix costs, in words (empty when it has no design of its own).

    Example:
        >>> fix_price({"total_mass": 7.5, "added_mass": 0.5, "reach": (0.8, 0.4)})
        ' (total mass 7.5 kg, added 0.5 kg, reach 0.8 -> 0.4 m)'
    """
    if fix.get("total_mass") is None:
        return ""
    price = f" (total mass {fix['total_mass']:.4g} kg, added {fix.get('added_mass') or 0:.4g} kg"
    if fix.get("reach"):
        price += f", reach {fix['reach'][0]:.3g} {arrow} {fix['reach'][1]:.3g} m"
    return price + ")"


def print_fixes(result, console: Console) -> None:
    """The fixes tried for an infeasible goal: those proved by solving again, then the others."""
    proved = proved_fixes(result)
    if not result.fixes:
        if not result.feasible and result.modified is None:
            console.print("no fix proved: none of the fixes dynsimp tries applies here (see docs/synthesis.md, "
                          "\"Fixes that are tried and proved\")")
        return
    if proved:
        console.print("fixes proved by solving again:")
    elif not result.feasible:
        console.print("no fix proved: each fix tried was solved again, and none gives a verified design")
    for fix in proved:  # the words of a fix may hold a model's names: text, not markup
        console.print(f"  {fix['change']}{fix_price(fix)}: {fix['option']}", markup=False)
    for fix in result.fixes:
        if not fix["feasible"]:
            console.print(f"  tried, not enough: {fix['change']}", markup=False)
