"""Fixes for an infeasible goal that are tried and proved: each is applied and the goal solved
again within the same envelopes and limits.

**Kinematic alternatives.** The symbolic conditions may share a kinematic factor
(:func:`dynsimp.synthesis.conditions.goal_alternatives`: ``a2 = 0`` for the seed arm's
invariance). :func:`kinematic_candidates` turns every alternative made of kinematic conditions
only into parameter assignments (each condition solved for its one kinematic symbol, the
solution nearest the current value); :func:`kinematic_fixes` applies each
(:func:`dynsimp.synthesis.kinematics.apply_kinematics`), solves again, and keeps the ones whose
design passes the verification, each with its price (added mass, total mass) and what it costs
in workspace (reach and convex-hull volume of the sampled tip positions, before and after).

**Room where it is needed.** :func:`room_fixes` finds, per blocking link and direction, the
smallest box of extra room (:func:`room_envelope`) that admits a design, and confirms the
cheapest few with a full solve using it as an ``--envelope`` override.

Example:
    >>> from dynsimp import models
    >>> from dynsimp.synthesis.conditions import goal_alternatives
    >>> from dynsimp.synthesis.requirements import Goal
    >>> arm = models.planar2r()
    >>> kinematic_candidates(arm, goal_alternatives(arm, Goal.parse("invariant")))
    [(('a1', 0.0),)]
"""

from __future__ import annotations

import math

import numpy as np

from ..model import Origin, Robot
from .kinematics import describe_change, workspace


def kinematic_candidates(robot: Robot, alternatives) -> list[tuple[tuple[str, float], ...]]:
    """Parameter assignments, one tuple per alternative whose conditions are all kinematic and
    each involve one parameter (``alternatives``: lists of
    :class:`~dynsimp.synthesis.conditions.Condition`)."""
    import sympy  # only here: the other fixes (a joint block, a freedom) should not pay its import

    from ..analysis.parameters import parameter_table

    table = parameter_table(robot)
    found: list[tuple[tuple[str, float], ...]] = []
    for option in alternatives:
        if not option or any(c.kind != "kinematic" for c in option):
            continue
        changes = []
        for c in option:
            symbols = list(c.expression.free_symbols)
            if len(symbols) != 1 or str(symbols[0]) not in table:
                break
            symbol = symbols[0]
            current = table[str(symbol)].value
            try:
                roots = [complex(r) for r in sympy.solve(sympy.Eq(c.expression, 0), symbol)]
            except (NotImplementedError, TypeError, ValueError):
                break
            real = [r.real for r in roots if abs(r.imag) < 1e-12 and math.isfinite(r.real)]
            if not real:
                break
            changes.append((str(symbol), min(real, key=lambda v: abs(v - current))))
        else:
            key = tuple(sorted(changes))
            if key not in found:
                found.append(key)
    return found


def kinematic_fixes(robot: Robot, alternatives, solve, limit: int = 4) -> list[dict]:
    """Try each kinematic candidate: ``solve(changes)`` returns the
    :class:`~dynsimp.synthesis.SimplifyResult` with the change applied. Returns one row per
    candidate tried (``feasible`` says whether it was proved by solving again)."""
    rows = []
    before = None
    for changes in kinematic_candidates(robot, alternatives)[:limit]:
        result = solve(changes)
        row = {
            "kind": "kinematics",
            "change": describe_change(changes),
            "option": "--kinematics " + ",".join(f"{name}={value:g}" for name, value in changes),
            "feasible": bool(result.feasible),
            "reason": "" if result.feasible else result.reason,
        }
        # not enough alone: with room where the changed arm needs it (proved by its own solve)
        room = next((fix for fix in result.fixes if fix["kind"] == "room" and fix["feasible"]), None)
        if not result.feasible and room is not None:
            row.update({"feasible": True, "reason": "", "change": f"{row['change']}, and {room['change']}",
                        "option": f"{row['option']} {room['option']}", "room": room})
            row.update({"added_mass": room["added_mass"], "total_mass": room["total_mass"]})
        if row["feasible"]:
            before = before or workspace(robot)
            after = workspace(result.original)
            row.update(
                {
                    "added_mass": row.get("added_mass", result.added_mass),
                    "total_mass": row["total_mass"] if "total_mass" in row else total_mass(result),
                    "redesigned_whole": [k + 1 for k in result.limits.whole] if result.limits else [],
                    "reach": [before["reach"], after["reach"]],
                    "workspace_volume": [before["volume"], after["volume"]],
                }
            )
        rows.append(row)
    return rows


#: Lengths of extra room tried, as fractions of the arm's reach (the largest first, then a
#: bisection towards the smallest that still admits a design).
ROOM_LENGTHS = (0.1, 0.2, 0.35, 0.5, 0.7, 1.0, 1.5, 2.0)
#: At most this many room fixes are confirmed and reported.
ROOM_REPORTED = 2
#: Room is sought for at most this many blocking links (the one that needs the most growth): each
#: costs a few solves of the convex program per direction.
ROOM_LINKS = 1


def _segment_frame(robot: Robot, k: int, envelope, segment=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Link ``k``'s segment: the point of joint ``k``, a rotation whose x axis runs from it
    towards joint ``k+1`` (or the envelope's centre for the last link), and the envelope's
    extent ``(3, 2)`` along those axes (its bounding ellipsoid: ``c.d -+ |diag(s) R^T d|``).
    ``segment``: the two points ``(a, b or None)`` in link ``k``'s frame instead of the serial
    joints' (a closed-loop tree link's)."""
    from .envelopes import _frame_along, joint_points

    a, b = joint_points(robot, k) if segment is None else segment
    towards = (b if b is not None else envelope.centre) - a
    if np.linalg.norm(towards) < 1e-9:
        towards = envelope.rotation[:, 0]
    frame = _frame_along(towards / np.linalg.norm(towards))
    extent = np.empty((3, 2))
    for i in range(3):
        d = frame[:, i]
        half = float(np.linalg.norm(envelope.semi_axes * (envelope.rotation.T @ d)))
        centre = float((envelope.centre - a) @ d)
        extent[i] = (centre - half, centre + half)
    return a, frame, extent


def room_envelope(robot: Robot, k: int, envelope, direction: str, length: float, segment=None):
    """The box that holds link ``k``'s envelope and ``length`` metres more room ``behind``
    joint ``k`` (away from the far joint), ``past`` the far joint, or across the segment on
    either side: ``aside`` (towards the segment frame's y axis, :func:`side_direction`) or
    ``opposite`` (away from it); ``segment`` as for :func:`_segment_frame`."""
    from ..model import Envelope, matrix_rpy

    a, frame, extent = _segment_frame(robot, k, envelope, segment)
    extent = extent.copy()
    if direction in ("behind", "past"):
        if direction == "behind":
            extent[0, 0] = min(extent[0, 0], 0.0) - length
        else:
            extent[0, 1] += length
        # room for a counterweight across the segment too (a T, not only a rod): as wide as long
        for i in (1, 2):
            middle = extent[i].mean()
            extent[i] = (min(extent[i, 0], middle - length / 2), max(extent[i, 1], middle + length / 2))
    elif direction == "aside":
        extent[1, 1] += length
    elif direction == "opposite":
        extent[1, 0] -= length
    else:
        raise ValueError(f"unknown direction {direction!r}; use one of {', '.join(DIRECTIONS)}")
    size = tuple(float(v) for v in extent[:, 1] - extent[:, 0])
    centre = a + frame @ extent.mean(axis=1)
    return Envelope("box", size, Origin(tuple(float(v) for v in centre), matrix_rpy(frame)), source="room")


def envelope_option(k: int, envelope) -> str:
    """The ``--envelope`` text of a box override of link ``k`` (0-based), to paste."""
    xyz = ",".join(f"{v + 0.0:.4g}" for v in envelope.origin.xyz)  # + 0.0: no "-0"
    rpy = ",".join(f"{v + 0.0:.4g}" for v in envelope.origin.rpy)
    return f"--envelope {k + 1}:box:{','.join(f'{v:.4g}' for v in envelope.size)}:{xyz}:{rpy}"


#: Where extra room is tried: along the segment before its joint and past its far joint, and
#: across it on both sides.
DIRECTIONS = ("behind", "past", "aside", "opposite")
WHERE = {"behind": "behind joint {j}", "past": "past joint {next}", "aside": "beside link {link}, towards {side}",
         "opposite": "beside link {link}, towards {side}"}


def side_direction(robot: Robot, k: int, envelope, direction: str, segment=None) -> np.ndarray:
    """The unit vector (link ``k``'s frame) ``aside`` or ``opposite`` room grows towards
    (``segment`` as for :func:`_segment_frame`)."""
    frame = _segment_frame(robot, k, envelope, segment)[1]
    return frame[:, 1] if direction == "aside" else -frame[:, 1]


def room_fixes(robot: Robot, envelopes, blocking, feasible, confirm, segments=None, scale=None) -> list[dict]:
    """The smallest directed room that admits a design, per blocking link (0-based indices)
    and direction: ``feasible(envelopes)`` answers the convex program with changed envelopes;
    the cheapest few are confirmed by ``confirm(k, envelope)`` (a full, verified
    :func:`~dynsimp.synthesis.simplify` with the pasted ``--envelope``). A closed-loop arm's
    stand-in gives ``segments`` (per link, its two points: :func:`_segment_frame`) and ``scale``
    (its reach), which its own kinematics do not."""
    from .requirements import reach

    scale = reach(robot) if scale is None else float(scale)
    found = []
    for k in blocking:
        if envelopes[k] is None:
            continue
        segment = None if segments is None else segments[k]
        last = k == robot.dof - 1 if segment is None else segment[1] is None
        for direction in DIRECTIONS:
            if direction == "past" and last:
                continue
            def admits(fraction: float, k=k, direction=direction, segment=segment):
                candidate = room_envelope(robot, k, envelopes[k], direction, fraction * scale, segment)
                trial = tuple(candidate if i == k else e for i, e in enumerate(envelopes))
                return candidate if feasible(trial) else None

            # more room never hurts: bisect the lengths (largest first, then the smallest that works)
            lengths = sorted(ROOM_LENGTHS)
            best = admits(lengths[-1])
            smallest = None if best is None else (lengths[-1] * scale, best)
            low, high = 0, len(lengths) - 1
            while smallest is not None and low < high:
                middle = (low + high) // 2
                candidate = admits(lengths[middle])
                if candidate is None:
                    low = middle + 1
                else:
                    high, smallest = middle, (lengths[middle] * scale, candidate)
            if smallest is not None:
                found.append((smallest[0], k, direction, smallest[1]))
    found.sort(key=lambda row: (row[0], float(np.prod(row[3].size))))
    rows = []
    for length, k, direction, candidate in found[:ROOM_REPORTED]:
        result = confirm(k, candidate)
        side = ""
        if direction in ("aside", "opposite"):
            u = side_direction(robot, k, envelopes[k], direction, None if segments is None else segments[k])
            side = "(" + ", ".join(f"{v + 0.0:.3g}" for v in u) + ") in its frame"
        where = WHERE[direction].format(j=k + 1, next=k + 2, link=k + 1, side=side)
        if segments is not None and direction == "past":  # a tree link's far end need not be joint k + 2
            where = "past its far end"
        sizes = " x ".join(f"{v:.3g}" for v in candidate.size)
        rows.append(
            {
                "kind": "room",
                "link": k + 1,
                "direction": direction,
                "length": float(length),
                "change": f"link {k + 1} ({robot.links[k].name}) gets {length:.3g} m of room {where} "
                f"(a {sizes} m box)",
                "option": envelope_option(k, candidate),
                "envelope": candidate.to_spec(),
                "volume": float(np.prod(candidate.size)),
                "feasible": bool(result.feasible),
                "reason": "" if result.feasible else result.reason,
                "added_mass": result.added_mass if result.feasible else None,
                "total_mass": total_mass(result) if result.feasible else None,
            }
        )
    return rows


def total_mass(result) -> float | None:
    """The design's total mass (kg), without the price's reference motion (seconds of inverse
    dynamics that a fix's row does not need)."""
    if result.modified is None:
        return None
    design = getattr(result.modified, "tree", result.modified)  # a closed-loop arm: its tree's links
    return float(sum(lk.inertial.mass for lk in design.links))


#: At most this many joint blocks are reported for a goal the kinematics rules out, of at most
#: ``BLOCKS_TRIED`` tried (largest first): each is a full, verified solve.
BLOCKS_REPORTED = 1
BLOCKS_TRIED = 2


def free_blocks(joints: tuple[int, ...], obstacles) -> list[tuple[int, int]]:
    """The largest contiguous blocks ``(first, last)`` (1-based) of ``joints`` that hold none of
    the ``obstacles`` (requirements the kinematics rules out: an element ``i_rc`` needs both
    joints ``r`` and ``c`` in the block, a torque ``g_r`` joint ``r``), largest first.

    Example:
        >>> from types import SimpleNamespace as R
        >>> free_blocks((1, 2, 3, 4), [R(kind="constant", row=3, col=2)])
        [(3, 4), (1, 2)]
        >>> free_blocks((1, 2, 3, 4), [R(kind="constant", row=4, col=1)])   # the distal block first
        [(2, 4), (1, 3)]
    """
    bad = [{r.row} if r.kind == "balanced" else {r.row, r.col} for r in obstacles]
    blocks = []
    for first in joints:
        for last in joints:
            if last < first:
                continue
            inside = set(range(first, last + 1))
            if not any(need <= inside for need in bad):
                blocks.append((first, last))
    maximal = [b for b in blocks if not any(o != b and o[0] <= b[0] and b[1] <= o[1] for o in blocks)]
    # a block that ends at the last joint carries no kept links beyond it (they act on the block as
    # a fixed payload, which often rules it out): those first, then the largest
    last = max(joints, default=0)
    return sorted(maximal, key=lambda b: (b[1] != last, b[0] - b[1], -b[0]))


def block_fixes(joints: tuple[int, ...], obstacles, confirm) -> list[dict]:
    """For a goal the kinematics rules out, no inertial change helps; what does is asking less:
    the goal on the joint blocks free of the obstacles (:func:`free_blocks`: distal, then largest), each
    confirmed by ``confirm("first-last")`` (a full, verified simplify with ``--joints``)."""
    rows = []
    for first, last in free_blocks(joints, obstacles)[:BLOCKS_TRIED]:
        if len(rows) == BLOCKS_REPORTED:
            break
        text = f"{first}-{last}" if last > first else f"{first}"
        result = confirm(text)
        row = {
            "kind": "joints",
            "change": f"the goal on joints {text} only (the kinematics rules out the rest)",
            "option": f"--joints {text}",
            "feasible": True,
            "reason": "",
        }
        if result.feasible:
            row.update({"added_mass": result.added_mass, "total_mass": total_mass(result)})
        else:  # the block needs a fix of its own (proved by its own solve): both together
            inner = next((fix for fix in result.fixes if fix["feasible"]), None)
            if inner is None:
                continue
            row.update({"change": f"{row['change']}, and {inner['change']}",
                        "option": f"{row['option']} {inner['option']}",
                        "added_mass": inner.get("added_mass"), "total_mass": inner.get("total_mass")})
        rows.append(row)
    return rows


def freedom_fixes(freedom: str, confirm, exists=None, first: bool = False) -> list[dict]:
    """With the masses kept (``redistribute``) a goal may need mass added, and a free design may be
    held by the structure it keeps (``--keep``) where counterweights, which keep it whole, are not: each other freedom,
    confirmed by ``confirm(freedom, lifted)`` (a full, verified simplify; ``lifted``: limit
    names relaxed), and when it binds on a limit, with that limit lifted too (its price says
    what that costs). ``exists(freedom, lifted)`` (optional) answers first, by the convex
    program alone, whether a design exists and if not which limits bind (``(bool, names)``):
    a freedom it rules out costs no full solve. Without it, the full solve's result decides. A
    freedom that gives no verified design is a row too (``feasible`` false, with what stood in
    the way: the full solve's reason, or the convex program's "no design exists"). With
    ``first``, the rows end at the first proved fix."""
    from .limits import LIFT_OPTIONS as flags

    rows = []
    for other in ("counterweights", "free"):
        if other == freedom or (first and any(row["feasible"] for row in rows)):
            continue
        found, binding = exists(other, ()) if exists is not None else (True, ())
        result = confirm(other, ()) if found else None
        if result is not None:
            binding = () if result.limits is None else tuple(result.limits.binding)
        lifted: tuple[str, ...] = ()
        if (result is None or not result.feasible) and binding:  # the price says what lifting them costs
            lifted = binding
            found = exists(other, lifted)[0] if exists is not None else True
            result = confirm(other, lifted) if found else None
        option = " ".join([f"--freedom {other}", *(flags[name] for name in lifted)])
        also = f", with {' and '.join(lifted)} lifted" if lifted else ""
        # from a free design, counterweights change nothing of a link's own body
        what = "keep every link's body whole and add counterweights" if freedom == "free" else "let the masses change"
        row = {"kind": "freedom", "change": f"{what} ({other}{also})", "option": option}
        if result is None or not result.feasible:  # tried: what stood in the way
            reason = result.reason if result is not None else "no design exists (the convex program)"
            rows.append({**row, "feasible": False, "reason": reason})
            continue
        rows.append({**row, "feasible": True, "reason": "", "added_mass": result.added_mass,
                     "total_mass": total_mass(result)})  # fmt: skip
    return rows
