"""One atlas task: an architecture becomes a robot, and each goal and freedom is tried on it.

**The robot.** Standard DH, ``theta_k = 0``, each non-zero length or offset the architecture's
length (:class:`Settings`), gravity ``-z`` along the first joint's axis. Link ``k`` is a straight
tube between its two end points, plus a *motor* at its distal point:

* the end points, in link ``k``'s frame (``Q = (-a_k, 0, 0)`` is where the joint-``k`` axis
  meets the common normal, ``u = (0, sin alpha_k, cos alpha_k)`` that axis): from
  ``P = Q - b_k u`` (the point of joint ``k``) to the frame origin (the point of joint ``k + 1``)
  for a revolute joint; from ``Q - S u`` (the far end of a ram of stroke ``S``) to the frame
  origin for a prismatic one, whose variable ranges over ``[-S/2, S/2]``;
* the tube: ``tube`` kg per metre, a thin wall of radius ``R/2`` (``R`` the envelope radius);
* the motor: a solid ball of ``motor`` kg and radius ``R/2`` at the distal point (the motor of
  joint ``k + 1``; on the last link, a tool flange of the same mass), so every link has a
  positive-definite inertia.

Each link's envelope is a cylinder of radius ``R`` about the segment between its end points,
``R`` longer than it (the motor fits). The task runs :func:`dynsimp.analyze` once and
:func:`dynsimp.simplify` for every goal and freedom, with the same limits as ``dynsimp simplify``
(structure kept, density, added mass, envelopes), and returns plain rows (dicts of numbers and
strings) for :mod:`dynsimp.atlas.store`.

Example:
    >>> from dynsimp.atlas.space import Architecture
    >>> robot = build_robot(Architecture.parse("R+a R0a"), Settings())
    >>> robot.dof, round(robot.links[0].inertial.mass, 3)
    (2, 3.235)
"""

from __future__ import annotations

import json
import math
import os
import time
import traceback
from dataclasses import asdict, dataclass, field

import numpy as np

from ..model import DHRow, Envelope, Inertial, Joint, Limits, Link, Origin, Robot, matrix_rpy
from ..synthesis.limits import KEEP
from .defaults import DEFAULT_FREEDOMS, DEFAULT_GOALS, DEFAULT_MOTOR, DEFAULT_TUBE
from .space import Architecture

__all__ = ["DEFAULT_FREEDOMS", "DEFAULT_GOALS", "Settings", "build_robot", "dh_table", "run_task"]



@dataclass(frozen=True)
class Settings:
    """Everything of a run that changes the answers (stored with the run).

    ``lengths``: the non-zero lengths (m) by level; empty: one level, ``reach`` divided by the
    number of non-zero lengths and offsets (a stroke counts one half). ``envelope_radius``
    ``None``: ``0.1 * reach``. ``keep``: the fraction of each changed link's body that stays
    (:mod:`dynsimp.synthesis.limits`; 0: free redistribution, the classical question).
    """

    reach: float = 1.0
    lengths: tuple[float, ...] = ()
    tube: float = DEFAULT_TUBE
    motor: float = DEFAULT_MOTOR
    envelope_radius: float | None = None
    goals: tuple[str, ...] = DEFAULT_GOALS
    freedoms: tuple[str, ...] = DEFAULT_FREEDOMS
    configurations: int = 10_000
    keep: float = KEEP
    #: test hook: a file whose presence makes the task of ``crash_code`` kill its worker once
    crash_marker: str | None = field(default=None, compare=False)
    crash_code: str | None = field(default=None, compare=False)

    @property
    def radius(self) -> float:
        return 0.1 * self.reach if self.envelope_radius is None else self.envelope_radius

    def to_json(self) -> str:
        data = asdict(self)
        data.pop("crash_marker"), data.pop("crash_code")
        return json.dumps(data, sort_keys=True)


def lengths_of(arch: Architecture, settings: Settings) -> tuple[float, ...]:
    """The non-zero lengths by level (1-based: element ``i - 1`` is level ``i``)."""
    if settings.lengths:
        return settings.lengths
    count = sum(
        (j.a > 0) + (j.b > 0 and k > 0 and j.type == "R") + 0.5 * (j.type == "P") for k, j in enumerate(arch.joints)
    )
    return (settings.reach / count if count else settings.reach,)


def stroke_of(arch: Architecture, settings: Settings) -> float:
    """The stroke of every prismatic joint: the first non-zero length."""
    return lengths_of(arch, settings)[0]


def _tube_inertia(mass: float, radius: float, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Inertia about its centre of a thin-walled tube from ``start`` to ``end``."""
    axis = end - start
    length = float(np.linalg.norm(axis))
    u = axis / length
    axial, transverse = mass * radius**2, mass * (radius**2 / 2 + length**2 / 12)
    return transverse * np.eye(3) + (axial - transverse) * np.outer(u, u)


def _combine(bodies) -> Inertial:
    """One inertial from ``(mass, centre, inertia about the centre)`` parts (parallel axes)."""
    mass = sum(m for m, _, _ in bodies)
    com = sum(m * c for m, c, _ in bodies) / mass
    tensor = np.zeros((3, 3))
    for m, c, inertia in bodies:
        d = c - com
        tensor += inertia + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return Inertial.from_tensor(mass, com, tensor)


def _cylinder(start: np.ndarray, end: np.ndarray, radius: float, axis_hint: np.ndarray) -> Envelope:
    axis = end - start
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 1e-12 else axis_hint
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    rotation = np.column_stack([x, np.cross(z, x), z])
    origin = Origin(tuple(float(v) for v in (start + end) / 2), matrix_rpy(rotation))
    return Envelope("cylinder", (radius, length + radius), origin, source="atlas cylinder")


def link_ends(arch: Architecture, settings: Settings, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(start, end, u)``: link ``k``'s (0-based) end points and its joint axis, link frame."""
    levels = lengths_of(arch, settings)
    j = arch.joints[k]
    a = levels[j.a - 1] if j.a else 0.0
    b = levels[j.b - 1] if j.b else 0.0
    alpha = math.radians(j.twist)
    u = np.array([0.0, math.sin(alpha), math.cos(alpha)])
    Q = np.array([-a, 0.0, 0.0])
    # a revolute link starts at joint k's point; the first link at Q (b_1 is a column of the base)
    start = Q - stroke_of(arch, settings) * u if j.type == "P" else Q - (0.0 if k == 0 else b) * u
    return start, np.zeros(3), u


def build_robot(arch: Architecture, settings: Settings) -> Robot:
    """The robot of an architecture under the mass model of the module docstring."""
    levels = lengths_of(arch, settings)
    radius = settings.radius
    joints, links = [], []
    for k, j in enumerate(arch.joints):
        a = levels[j.a - 1] if j.a else 0.0
        b = levels[j.b - 1] if j.b else 0.0
        start, end, u = link_ends(arch, settings, k)
        bodies = [(settings.motor, end, 0.4 * settings.motor * (radius / 2) ** 2 * np.eye(3))]
        length = float(np.linalg.norm(end - start))
        if length > 1e-12 and settings.tube > 0:
            mass = settings.tube * length
            bodies.append((mass, (start + end) / 2, _tube_inertia(mass, radius / 2, start, end)))
        half = stroke_of(arch, settings) / 2
        limits = Limits(-half, half) if j.type == "P" else Limits()
        kind = "revolute" if j.type == "R" else "prismatic"
        joints.append(Joint(f"j{k + 1}", kind, dh=DHRow(a=a, alpha=math.radians(j.twist), b=b), limits=limits))
        links.append(Link(f"link{k + 1}", _combine(bodies), _cylinder(start, end, radius, u)))
    return Robot(arch.code, tuple(joints), tuple(links), convention="standard")


def dh_table(arch: Architecture, settings: Settings) -> list[dict]:
    """Rows ``{joint, type, a, alpha_deg, b}`` (``b`` of a prismatic joint: ``q``)."""
    robot = build_robot(arch, settings)
    return [
        {"joint": k + 1, "type": j.type, "a": jt.dh.a, "alpha_deg": spec.twist, "b": "q" if j.type == "P" else jt.dh.b}
        for k, (j, jt, spec) in enumerate(zip(arch.joints, robot.joints, arch.joints, strict=True))
    ]


def _maybe_crash(code: str, settings: Settings) -> None:
    """Test hook: kill this worker process the first time the marker file exists."""
    marker = settings.crash_marker
    if marker and code == settings.crash_code and os.path.exists(marker):
        os.remove(marker)
        os._exit(17)


def run_task(code: str, settings: Settings, run_id: str = "") -> dict:
    """Compute one architecture: ``{"architecture": row, "results": [rows], "failures": [rows]}``.

    A goal that raises is one failure row (with its error), not the end of the task.

    Example:
        >>> settings = Settings(goals=("decoupled",), freedoms=("redistribute",), configurations=500, keep=0.0)
        >>> out = run_task("R+ R0a", settings)
        >>> [(r["goal"], r["feasible"]) for r in out["results"]]
        [('decoupled', True)]
    """
    from ..analysis import analyze
    from .conic import shared_verifications

    _maybe_crash(code, settings)
    started = time.perf_counter()
    arch = Architecture.parse(code)
    robot = build_robot(arch, settings)
    analysis = analyze(robot)
    n = robot.dof
    varying = [e.name for e in analysis.elements if e.classification == "varying"]
    arch_row = {
        "code": code,
        "dof": n,
        "types": "".join(j.type for j in arch.joints),
        "dh": json.dumps(dh_table(arch, settings)),
        "mass": float(sum(lk.inertial.mass for lk in robot.links)),
        "length": lengths_of(arch, settings)[0],
        "varying": " ".join(varying),
        "coriolis_vanishes": bool(analysis.coriolis_vanishes),
        "diagonal": bool(analysis.is_diagonal),
        "run_id": run_id,
        "seconds": 0.0,
    }
    results, failures = [], []
    with shared_verifications():  # the arm as built is measured once, not once per goal and freedom
        _run_goals(robot, code, settings, run_id, results, failures)
    arch_row["seconds"] = time.perf_counter() - started
    return {"architecture": arch_row, "results": results, "failures": failures}


def _run_goals(robot: Robot, code: str, settings: Settings, run_id: str, results: list, failures: list) -> None:
    from ..synthesis import simplify
    from .conic import direct_programs

    for goal in settings.goals:
        for freedom in settings.freedoms:
            t0 = time.perf_counter()
            try:
                # the programs built for Clarabel directly (the same programs, a thirtieth of the
                # time: :mod:`.conic`); no fixes sought (the atlas stores none, and they never
                # change the verdict)
                with direct_programs():
                    result = simplify(
                        robot, goal.replace("+", ","), freedom=freedom, configurations=settings.configurations,
                        keep=settings.keep, fixes=False,
                    )
                results.append(_result_row(code, goal, freedom, result, time.perf_counter() - t0, run_id))
            except Exception as error:  # recorded, and the other goals still run
                failures.append(
                    {
                        "code": code,
                        "goal": goal,
                        "freedom": freedom,
                        "error": f"{type(error).__name__}: {error}",
                        "trace": traceback.format_exc(limit=8),
                        "run_id": run_id,
                    }
                )


def _result_row(code: str, goal: str, freedom: str, result, seconds: float, run_id: str) -> dict:
    price = result.price
    verification = result.verification
    before_peak = np.asarray(price.peak_torque[0], dtype=float)
    after_peak = None if price.peak_torque[1] is None else np.asarray(price.peak_torque[1], dtype=float)
    reflected = None if price.reflected_inertia[1] is None else np.asarray(price.reflected_inertia[1], dtype=float)
    design = None
    if result.feasible and result.modified is not None:
        design = [
            {"link": k + 1, "mass": i.mass, "com": list(i.com), "inertia": list(i.inertia)}
            for k, i in enumerate(lk.inertial for lk in result.modified.links)
        ]
    certificate = result.certificate if not result.feasible else "verified numerically"
    return {
        "code": code,
        "goal": goal,
        "freedom": freedom,
        "feasible": bool(result.feasible),
        "structural": bool(result.structural),
        "certified": bool(result.certified),
        "certificate": certificate,
        "reason": result.reason,
        "added_mass": float(result.added_mass),
        "total_mass": float(price.total_mass[1]) if price.total_mass[1] is not None else None,
        "inertia_min": json.dumps(None if reflected is None else reflected[:, 0].tolist()),
        "inertia_max": json.dumps(None if reflected is None else reflected[:, 1].tolist()),
        "inertia_ratio": None if reflected is None else float((reflected[:, 1] / reflected[:, 0]).max()),
        "peak_torque_before": json.dumps(before_peak.tolist()),
        "peak_torque": json.dumps(None if after_peak is None else after_peak.tolist()),
        "peak_torque_sum": None if after_peak is None else float(after_peak.sum()),
        "max_gim_spread": float(verification.max_gim_spread),
        "max_offdiagonal": float(verification.max_offdiagonal),
        "max_gravity": float(verification.max_gravity),
        "configurations": int(verification.configurations),
        "design": json.dumps(design),
        "counterweights": json.dumps(
            [{"link": c.link, "mass": c.mass, "position": list(c.position)} for c in result.counterweights]
        ),
        "run_id": run_id,
        "seconds": float(seconds),
    }
