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
import sympy

from ..model import Origin, Robot
from .kinematics import describe_change, workspace


def kinematic_candidates(robot: Robot, alternatives) -> list[tuple[tuple[str, float], ...]]:
    """Parameter assignments, one tuple per alternative whose conditions are all kinematic and
    each involve one parameter (``alternatives``: lists of
    :class:`~dynsimp.synthesis.conditions.Condition`)."""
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
                    "total_mass": row.get("total_mass", result.price.total_mass[1]),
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
    joint ``k`` (away from the far joint), ``past`` the far joint, or ``aside`` (across the
    segment, on the side of the segment frame's y axis); ``segment`` as for :func:`_segment_frame`."""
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
    else:
        extent[1, 1] += length
    size = tuple(float(v) for v in extent[:, 1] - extent[:, 0])
    centre = a + frame @ extent.mean(axis=1)
    return Envelope("box", size, Origin(tuple(float(v) for v in centre), matrix_rpy(frame)), source="room")


def envelope_option(k: int, envelope) -> str:
    """The ``--envelope`` text of a box override of link ``k`` (0-based), to paste."""
    xyz = ",".join(f"{v + 0.0:.4g}" for v in envelope.origin.xyz)  # + 0.0: no "-0"
    rpy = ",".join(f"{v + 0.0:.4g}" for v in envelope.origin.rpy)
    return f"--envelope {k + 1}:box:{','.join(f'{v:.4g}' for v in envelope.size)}:{xyz}:{rpy}"


WHERE = {"behind": "behind joint {j}", "past": "past joint {next}", "aside": "beside link {link}"}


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
        for direction in ("behind", "past", "aside"):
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
        where = WHERE[direction].format(j=k + 1, next=k + 2, link=k + 1)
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
                "total_mass": result.price.total_mass[1] if result.feasible else None,
            }
        )
    return rows
