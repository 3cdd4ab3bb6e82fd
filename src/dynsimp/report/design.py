"""The design part of a page, shared by serial arms (:mod:`dynsimp.report.html`) and closed-loop
arms (:mod:`dynsimp.report.loop_html`): the summary that opens the page, the verdict, the
changes, the verification of what the goal targets beside the whole matrix, and the price.

A serial :class:`~dynsimp.synthesis.SimplifyResult` measures its states in a
:class:`~dynsimp.synthesis.verify.Verification` (with per-element arrays), a closed-loop
:class:`~dynsimp.synthesis.closed_loop.LoopSimplifyResult` in a dict (per-element figures for a
partial goal); :func:`targeted` and :func:`whole` read either.

Example:
    >>> import dynsimp
    >>> result = dynsimp.simplify(dynsimp.models.planar2r(), "invariant", elements="i22", keep=0.0,
    ...                           envelopes=False, configurations=300)
    >>> [row.label for row in targeted(result)]
    ['i_22']
    >>> 'data-summary' in summary_html(result)
    True
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from . import figures
from .page import _e, _table

#: What each kind of requirement is judged by, as the summary and the tables say it.
KIND_FIGURE = {"constant": "spread", "zero": "largest |value|", "balanced": "largest |torque|"}
#: The summary line of each kind of requirement.
KIND_SUMMARY = {"constant": "spread of the targeted elements", "zero": "largest targeted off-diagonal element",
                "balanced": "largest targeted gravity torque"}


def _get(v: Any, name: str, default: Any = None) -> Any:
    """A figure of a verification: an attribute (serial) or a key (closed loop)."""
    if isinstance(v, dict):
        return v.get(name, default)
    return getattr(v, name, default)


@dataclass(frozen=True)
class Target:
    """One requirement of the goal and its figure before and after (``after`` ``None``: no design)."""

    label: str  # i_21, g_2, or a whole-matrix figure of a closed-loop arm
    kind: str  # constant, zero, balanced
    before: float
    after: float | None
    tolerance: float  # absolute: the shared relative tolerance times the natural size

    @property
    def meets(self) -> bool | None:
        return None if self.after is None else self.after <= self.tolerance


def _element_label(kind: str, row: int, col: int) -> str:
    if kind == "balanced":
        return f"g_{row}"
    return f"i_{row}{col}" if max(row, col) < 10 else f"i_{row},{col}"


def targeted(result) -> list[Target]:
    """The figures of every element the goal targets (:meth:`~dynsimp.synthesis.requirements.Goal.entries`),
    before and after. A closed-loop arm measures single elements only for a partial goal; for a
    whole goal its rows are the whole-matrix figures (which then are what it targets)."""
    from ..analysis.tolerance import RELATIVE_TOLERANCE

    before, after = result.verification_before, result.verification
    design = result.modified is not None
    reference = after if design else before
    gim_tol = RELATIVE_TOLERANCE * float(_get(reference, "gim_scale", 0.0) or 0.0)
    gravity_tol = RELATIVE_TOLERANCE * float(_get(reference, "gravity_scale", 0.0) or 0.0)
    goal = result.goal
    rows: list[Target] = []
    if isinstance(before, dict):  # closed loop
        if goal.partial:
            after_rows = {(e["kind"], e["row"], e["col"]): e["spread"] for e in _get(after, "elements", [])}
            for e in before.get("elements", []):
                key = (e["kind"], e["row"], e["col"])
                tol = gravity_tol if e["kind"] == "balanced" else gim_tol
                rows.append(Target(_element_label(*key), e["kind"], float(e["spread"]),
                                   after_rows.get(key) if design else None, tol))
            return rows
        for kind, label, key, tol in (("constant", "every element of M_r", "max_gim_spread", gim_tol),
                                      ("zero", "every off-diagonal of M_r", "max_offdiagonal", gim_tol),
                                      ("balanced", "every g_r", "max_gravity", gravity_tol)):
            wanted = {"constant": goal.invariant, "zero": goal.decoupled, "balanced": goal.balanced}[kind]
            if wanted and key in before:
                rows.append(Target(label, kind, float(before[key]), float(after[key]) if design else None, tol))
        return rows
    n = result.original.dof
    for kind, row, col in goal.entries(n):
        i, j = row - 1, col - 1

        def figure(v, kind=kind, i=i, j=j):
            if kind == "constant":
                return float(v.element_spread[i, j])
            if kind == "zero":
                return float(v.element_max[i, j])
            return float(v.gravity_max[i])

        tol = gravity_tol if kind == "balanced" else gim_tol
        rows.append(Target(_element_label(kind, row, col), kind, figure(before), figure(after) if design else None,
                           tol))
    return rows


def what_is_targeted(goal, n: int) -> str:
    """``the joint 5-6 block`` / ``the elements i_21, g_2`` / ``the whole GIM``, in words."""
    if goal.joints:
        joints = list(goal.joints)
        span = (f"{joints[0]}-{joints[-1]}" if joints == list(range(joints[0], joints[-1] + 1)) and len(joints) > 1
                else ",".join(map(str, joints)))
        return f"the joint {span} block"
    if goal.elements:
        return "the elements " + ", ".join(_element_label("balanced" if k == "g" else "constant", r, c)
                                           for k, r, c in goal.elements)
    return "the whole GIM" + (" and gravity vector" if goal.balanced else "")


#: Figures of the whole matrix, in the order the tables show them: (label, attribute or key).
WHOLE = (("max spread of a GIM element", "max_gim_spread"), ("max |Coriolis-matrix entry|", "max_coriolis"),
         ("max |off-diagonal GIM element|", "max_offdiagonal"), ("max |gravity torque|", "max_gravity"),
         ("min GIM eigenvalue", "min_gim_eigenvalue"))


def whole(result) -> list[tuple[str, float, float | None]]:
    """The whole-matrix figures before and after (those the verification measured)."""
    before, after = result.verification_before, result.verification
    design = result.modified is not None
    rows = []
    for label, key in WHOLE:
        b = _get(before, key)
        if b is None:
            continue
        a = _get(after, key) if design else None
        rows.append((label, float(b), None if a is None else float(a)))
    return rows


def _n(x: float | None, digits: int = 3) -> str:
    return "–" if x is None else f"{x:.{digits}g}"


def _arrow(before: float | None, after: float | None, digits: int = 3, unit: str = "") -> str:
    unit = f" {unit}" if unit else ""
    if after is None:
        return f"<b>{_n(before, digits)}</b>{unit} (no design)"
    return f"<b>{_n(before, digits)}</b> → <b>{_n(after, digits)}</b>{unit}"


def worst_peak(price) -> dict | None:
    """The joint whose peak torque comes nearest its effort limit (of the design, or of the
    original without one): ``{"joint", "before", "after", "limit", "ratio_before", "ratio_after"}``;
    without effort limits the joint of the largest peak, ``limit`` ``None``; ``None`` without a price."""
    if price is None:
        return None
    peak_before, peak_after = price.peak_torque
    limits = list(price.effort_limit) or [None] * len(peak_before)
    which = 1 if peak_after is not None else 0
    peaks = price.peak_torque[which]
    ratios = [None if e is None else float(p / e) for p, e in zip(peaks, limits, strict=True)]
    if any(r is not None for r in ratios):
        j = max((k for k, r in enumerate(ratios) if r is not None), key=lambda k: ratios[k])
    else:
        j = int(max(range(len(peaks)), key=lambda k: peaks[k]))
    limit = limits[j]
    after = None if peak_after is None else float(peak_after[j])
    return {"joint": j + 1, "before": float(peak_before[j]), "after": after, "limit": limit,
            "ratio_before": None if limit is None else float(peak_before[j]) / limit,
            "ratio_after": None if limit is None or after is None else after / limit}


def goal_html(result, where: str = "in the last link's frame") -> str:
    """``Goal <b>invariant</b>, freedom <b>redistribute</b>[, payload ...]`` (``where``: the
    frame the payload's position is given in)."""
    goal = f"Goal <b>{_e(result.goal.label)}</b>, freedom <b>{_e(result.freedom)}</b>"
    if result.payload is not None:
        at = ", ".join(f"{v:g}" for v in result.payload.position)
        low = result.payload.low
        if isinstance(result.verification, dict):  # a closed-loop design is verified from 0 kg up
            low = low or 0.0
        amount = (f"tool <b>{result.payload.mass:g} kg</b>" if low is None
                  else f"payload <b>{low:g} to {result.payload.mass:g} kg</b>")
        goal += f", {amount} at ({at}) m {_e(where)}"
    return goal


def _why(result) -> str:
    out = []
    certificate = getattr(result, "certificate", "")
    if certificate:
        out.append(f'<p class="note">What backs the verdict: {_e(certificate)}.</p>')
    if result.best_effort:
        out.append("<p>Best effort: the closest realizable design (least squares of the requirements).</p>")
    return "".join(out)


def verdict_html(result, where: str = "in the last link's frame") -> str:
    """The goal, the verdict and what backs it; ``where`` the payload's position is given."""
    goal = goal_html(result, where)
    if result.feasible:
        return f'<p class="verdict">{goal}: <span class="ok">feasible, verified</span></p>'
    return f'<p class="verdict">{goal}: <span class="bad">infeasible</span>: {_e(result.reason)}</p>' + _why(result)


def fixes_html(result) -> str:
    """The fixes of an infeasible goal proved by solving again (each with what to type), then
    those tried that were not enough; the envelope growth the goal needs when there is one."""
    from ..synthesis.summary import fix_price, proved_fixes  # the terminal's order and words

    fixes = getattr(result, "fixes", None) or []
    items = [f"<li>{_e(fix['change'])}{_e(fix_price(fix, '→'))}: <code>{_e(fix['option'])}</code></li>"
             for fix in proved_fixes(result)]
    growth = getattr(result, "envelope_growth", None)
    if growth and growth.get("links"):
        links = ", ".join(f"link {row['link']} ×{row['scale']:.3g}" for row in growth["links"])
        items.append(f"<li>grow the envelopes ({_e(links)}): the convex program admits a design within them "
                     '(<a href="#envelope-growth">the envelopes the goal needs</a>)</li>')
    out = []
    if items:
        out.append(f'<p class="fixes-head">Fixes proved by solving again:</p><ul class="fixes">{"".join(items)}</ul>')
    tried = [f for f in fixes if not f["feasible"]]
    if tried:
        out.append('<p class="note">Tried, not enough: ' + "; ".join(_e(f["change"]) for f in tried) + ".</p>")
    if not out and not result.feasible:
        out.append('<p class="note">No fix was proved (none tried, or none was enough).</p>')
    return "".join(out)


def summary_html(result, where: str = "in the last link's frame") -> str:
    """The page's opening box: verdict and goal, the three numbers that matter (the goal's
    figure over what it targets, the added mass, the worst peak torque against its effort
    limit) and, for an infeasible goal, the proved fixes."""
    rows = targeted(result)
    n = result.original.dof
    numbers = []
    for kind in ("constant", "zero", "balanced"):
        mine = [r for r in rows if r.kind == kind]
        if not mine:
            continue
        before = max(r.before for r in mine)
        after = None if mine[0].after is None else max(r.after for r in mine)
        numbers.append(f'<li data-number="{kind}">{KIND_SUMMARY[kind]} ({_e(what_is_targeted(result.goal, n))}): '
                       f"{_arrow(before, after)}</li>")
    price = result.price
    total = price.total_mass if price is not None else (None, None)
    total_text = ("" if total[0] is None else f" (total mass {_n(total[0], 4)} kg)" if total[1] is None
                  else f" (total mass {_n(total[0], 4)} → {_n(total[1], 4)} kg)")
    numbers.append(f'<li data-number="added-mass">added mass: <b>{result.added_mass:.4g} kg</b>{total_text}</li>')
    peak = worst_peak(price)
    if peak is not None:
        j = peak["joint"]
        if peak["limit"] is not None:
            over = [r for r in (peak["ratio_before"], peak["ratio_after"]) if r is not None and r > 1]
            flag = ' <span class="bad">over its effort limit</span>' if over else ""
            ratio = (_n(peak["ratio_before"]) if peak["after"] is None
                     else f"{_n(peak['ratio_before'])} → {_n(peak['ratio_after'])}")
            text = (f"worst peak torque vs effort limit: joint {j}, {_arrow(peak['before'], peak['after'])} of "
                    f"{peak['limit']:g} ({ratio} of the limit){flag}")
        else:
            text = (f"worst peak torque: joint {j}, {_arrow(peak['before'], peak['after'])} "
                    "(the model gives no effort limits)")
        numbers.append(f'<li data-number="peak">{text}</li>')
    # the verdict and the numbers first; the reason (which may run long) after them
    verdict = ('<span class="ok">feasible, verified</span>' if result.feasible
               else '<span class="bad">infeasible</span>')
    body = [f'<p class="verdict">{goal_html(result, where)}: {verdict}</p>',
            f'<ul class="numbers">{"".join(numbers)}</ul>']
    from ..synthesis.summary import limits_lines  # the terminal's words

    said = limits_lines(result)
    if said:  # what the design respects, and a kinematic change applied: the arm is not the one above
        body.append('<p class="note" data-limits>' + "<br>".join(_e(line) for line in said) + "</p>")
    if not result.feasible:
        body.append(f'<p class="reason">Why: {_e(result.reason)}</p>{_why(result)}')
        body.append(fixes_html(result))
    body.append('<p class="note">Details: <a href="#verification">verification</a>, <a href="#price">price</a>, '
                '<a href="#design">the design</a>.</p>')
    return f'<section id="summary" class="summary" data-summary>{"".join(body)}</section>'


def legend_html(styles: bool = False) -> str:
    """The colours every figure uses (:data:`dynsimp.report.figures.LEGEND`), and with
    ``styles`` the line styles of the configurations a sweep holds the other joints at."""
    items = [f'<span class="key" data-colour="{c}"><i style="background:{c}"></i>{_e(m)}</span>'
             for c, m in figures.LEGEND]
    if styles:
        dashes = ("", "6,3", "1.5,2.5", "6,2.5,1.5,2.5")
        names = ("others at zero", "others at sampled state A", "state B", "state C")
        for dash, name in zip(dashes, names, strict=True):
            items.append(f'<span class="key"><svg width="28" height="8" viewBox="0 0 28 8"><line x1="1" y1="4" x2="27" '
                         f'y2="4" stroke="#495057" stroke-width="1.6" stroke-dasharray="{dash}"/></svg>{name}</span>')
    return f'<div class="legend" data-legend>{"".join(items)}</div>'


def verification_html(result) -> str:
    """What the goal targets, element by element (table and figure), beside the whole-matrix
    figures (labelled as such: a partial goal does not ask them to change)."""
    from ..analysis.tolerance import RELATIVE_TOLERANCE

    after = result.verification
    design = result.modified is not None
    count = _get(after, "configurations")
    spread = _get(after, "spread")
    states = (f"{count} assembled states within {spread} of the reference" if spread is not None
              else f"{count} random states, |joint rates| ≤ 1")
    rows = targeted(result)
    scope = what_is_targeted(result.goal, result.original.dof)
    out = [f'<h3 id="verification">Verification ({_e(states)})</h3>', '<div class="beside">']
    table_rows = []
    for r in rows:
        verdict = "–" if r.meets is None else ('<span class="ok">meets</span>' if r.meets
                                              else '<span class="bad">misses</span>')
        table_rows.append([f"{_e(r.label)}", f"{r.kind} ({KIND_FIGURE[r.kind]})", f"{r.before:.3g}",
                           _n(r.after), f"{r.tolerance:.2g}", verdict])
    out.append(f'<div data-verification="targeted"><p><b>What the goal targets</b>: {_e(scope)}</p>')
    out.append(_table(["element", "required", "original", "design", "tolerance", "the goal"], table_rows,
                      text_columns=2))
    out.append("</div>")
    whole_rows = [[label, f"{b:.3g}", _n(a)] for label, b, a in whole(result)]
    label = (f"not targeted by the goal, which asks only of {_e(scope)}" if result.goal.partial
             else "what the goal targets")
    out.append(f'<div data-verification="whole"><p><b>Whole matrix</b><br><span class="note">{label}</span></p>')
    out.append(_table(["figure", "original", "design" if design else "design (none)"], whole_rows))
    out.append("</div></div>")
    if rows:
        tolerance = max(r.tolerance for r in rows) or 1e-300
        labels = [re.sub(r"^([ig])_([\d,]+)$", r"$\1_{\2}$", r.label) for r in rows]  # i_21 as mathtext
        svg = figures.targeted_svg(labels, [r.before for r in rows],
                                   [r.after for r in rows] if design else None, tolerance)
        out.append(f'<figure data-figure="targeted">{svg}<figcaption>What the goal targets ({_e(scope)}), per '
                   "element: its figure on the original and on the design (log scale; below 1e-17 drawn at 1e-17) "
                   f"against the tolerance (dashed: {RELATIVE_TOLERANCE:g} of the natural size).</figcaption></figure>")
    if result.feasible:
        scale_g, scale_w = _get(after, "gim_scale"), _get(after, "gravity_scale")
        out.append(f'<p><span class="ok">verified</span>: every element the goal targets ({_e(scope)}) meets it within '
                   f"{RELATIVE_TOLERANCE:g} of the GIM scale ({_n(scale_g)}) and of the arm's weight at reach "
                   f"({_n(scale_w)}), measured with the engine at every one of these states.</p>")
    return "".join(out)


def _span(pair) -> str:
    """``[min, max]`` of a reflected inertia: one number when it is constant."""
    from ..analysis.tolerance import RELATIVE_TOLERANCE

    low, high = (float(v) for v in pair)
    return f"{low:.4g}" if abs(high - low) <= RELATIVE_TOLERANCE * max(abs(high), 1e-300) else f"{low:.4g} … {high:.4g}"


def price_table(price, joint_names: list[str] | None = None) -> str:
    """The price (:class:`~dynsimp.synthesis.price.Price`) as a table: mass, each joint's
    reflected inertia, the largest gravity torque, peak and RMS torques, peak / effort limit and
    the payload capacity, before and after."""
    has_after = price.total_mass[1] is not None
    n = len(price.reflected_inertia[0])
    names = joint_names or [f"joint {j + 1}" for j in range(n)]

    def after(text) -> str:
        return text if has_after else "–"

    rows = [["total mass [kg]", f"{price.total_mass[0]:.5g}", after(has_after and f"{price.total_mass[1]:.5g}")]]
    if price.added_mass:
        rows.append(["added mass [kg]", "0", after(f"{price.added_mass:.5g}")])
    gravity = price.max_gravity
    held = "max |gravity + spring torque|" if any(price.springs) else "max |gravity torque|"
    rows.append([held, f"{gravity[0]:.4g}", after(has_after and f"{gravity[1]:.4g}")])
    inertia, peak, rms = price.reflected_inertia, price.peak_torque, price.rms_torque
    limits = list(price.effort_limit) or [None] * n
    ratios = [price.peak_to_limit(0), price.peak_to_limit(1)] if price.effort_limit else [None, None]
    for j in range(n):
        name = _e(names[j])
        rows.append([f"{name}: reflected inertia i<sub>{j + 1}{j + 1}</sub>", _span(inertia[0][j]),
                     after(has_after and _span(inertia[1][j]))])
        rows.append([f"{name}: peak | RMS torque", f"{peak[0][j]:.4g} | {rms[0][j]:.4g}",
                     after(has_after and f"{peak[1][j]:.4g} | {rms[1][j]:.4g}")])
        if limits[j] is not None:
            cells = [f"{r[j]:.3g}" + (" <b>over</b>" if r[j] > 1 else "") if r else "–" for r in ratios]
            rows.append([f"{name}: peak / effort limit {limits[j]:g}", cells[0], after(cells[1])])
    if any(e is not None for e in limits):
        capacity = ["–" if c is None else ("unbounded" if c == float("inf") else f"{c:.4g}")
                    for c in price.payload_capacity]
        rows.append(["payload capacity at the effort limits [kg]", capacity[0], after(capacity[1])])
    return _table(["figure", "original", "design"], rows, text_columns=1)


def price_html(price, configurations: int | None, joint_names: list[str] | None = None, motion: str = "") -> str:
    """The price section: :func:`price_table` and the figure of the torques along the reference
    motion (``motion``: how that motion is described; ``configurations``: the states the
    reflected inertia ranges over)."""
    if price is None:
        return ""
    svg = figures.torques_svg(price.motion.t, *price.torques, limits=price.effort_limit or None)
    motion = motion or ("every joint from 10% to 90% of its range and back, minimum-jerk, as fast as the joints' "
                        "speed limits allow")
    states = f"the {configurations} verified states" if configurations else "the verified states"
    return ('<h3 id="price">The price of the design</h3>' + price_table(price, joint_names)
            + f"<figure>{svg}<figcaption>Joint torques (N·m or N) along the {price.duration:.3g} s reference motion — "
            f"{motion} — by the engine's inverse dynamics with gravity: the original and the design (colours of the "
            "legend; the effort limit dashed where a curve comes within half of it). RMS: weighted by time. Payload "
            "capacity: the largest point mass at the tip with every joint within its effort limit along that motion. "
            f"Reflected inertia: the range of i<sub>jj</sub> over {states}.</figcaption></figure>")


def changes_html(result) -> str:
    """The changed inertial numbers and the counterweights."""
    out = []
    if result.changes:
        rows = [[_e(f"{c['link']} {c['name']}" if "name" in c else c["link"]), _e(c["parameter"]),
                 f"{c['from']:.6g}", f"{c['to']:.6g}"] for c in result.changes]
        out.append("<h3>Changes to the inertial data (link frames)</h3>")
        out.append(_table(["link", "parameter", "from", "to"], rows, text_columns=2))
    elif result.modified is not None:
        out.append("<p>No inertial number changes: the arm already meets the goal.</p>")
    if result.counterweights:
        out.append(f"<h3>Counterweights ({result.added_mass:.6g} kg in all)</h3>")
        names = getattr(getattr(result.original, "tree", None), "links", None)
        rows = [[_e(names[cw.link - 1].name) if names is not None else str(cw.link), f"{cw.mass:.4g}",
                 "(" + ", ".join(f"{v:.4g}" for v in cw.position) + ")"] for cw in result.counterweights]
        out.append(_table(["link", "mass [kg]", "position in the link frame [m]"], rows, text_columns=1))
    return "".join(out)
