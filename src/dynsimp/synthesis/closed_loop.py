"""``simplify`` for closed-loop arms: the serial convex program fed with *reduced* regressors.

``G = dq/dq_a`` depends on the kinematics only, so ``M_r = G^T M G`` and ``g_r = G^T g`` are
linear in the links' barycentric parameters ``phi`` (all links of the tree) with the regressors

    Y_r(q_a) = G^T Y_tree(q) G,     Yg_r(q_a) = G^T Yg_tree(q),

``Y_tree`` summed from the covering chains (each link's columns from the chain that counts its
mass). The requirements (an element constant / zero, a torque zero) are then the same linear
equations as for a serial arm (:mod:`dynsimp.synthesis.requirements`), sampled at assembled
states within ``SPREAD`` of the reference: ``M_r`` is analytic on the assembly branch, so an
identity on an open set of it holds on the whole branch. The design is
:func:`dynsimp.synthesis.program.solve_design` on a serial stand-in that carries the tree's links
(the program reads only their inertial data and the arm's size), and every claim is verified
numerically on 10,000 assembled states.

Conditions are printed as equations between named barycentric parameters (reduced row-echelon
form of each requirement's rows): for the five-bar, decoupling is
``h_x(forearm) = (l2 / l1) h_x(coupler)``, i.e. ``m_f c_f l1 = m_c c_c l2``. When the program is
infeasible and a loop's passive joints are not linear in the actuated ones, the reason says that
the transmission ratio of that loop changes with the configuration, with the measured spread of
its ``G`` entries.

Example:
    >>> from dynsimp import models
    >>> result = simplify_closed_loop(models.fivebar(), "decoupled", configurations=500)
    >>> result.feasible, result.verification["max_offdiagonal"] < 1e-9
    (True, True)
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..analysis.closed_loop import samples
from ..analysis.tolerance import RELATIVE_TOLERANCE
from ..core import dynamics
from ..core.regressor import (
    PARAMETER_NAMES,
    barycentric_parameters,
    gim_regressor,
    gravity_regressor,
)
from ..loops.reduced import State
from ..loops.robot import ClosedLoopRobot
from ..model import Robot
from .boxfit import OUTSIDE
from .design import Counterweight, design_inertials, growth_report, locks, realize_counterweights
from .limits import (
    DENSITY,
    KEEP,
    LIFT_OPTIONS,
    Limits,
    binding_limits,
    binding_reason,
    default_added_mass,
    lifted,
    limit_fixes,
    violations,
)
from .payload import Payload, carried_bodies, unit_point_mass, with_payload
from .price import Price, closed_loop_price, motion_limits
from .program import FREEDOMS, solve_design
from .requirements import Goal, Requirement, parameter_scales, row_space
from .springs import SPRING_FREEDOMS, SpringProgram, spring_requirements, tree_bodies


def stand_in(robot: ClosedLoopRobot) -> Robot:
    """A serial :class:`~dynsimp.model.Robot` with the tree's joints and links, for the program's
    bookkeeping of link parameters (its kinematics are not the arm's)."""
    t = robot.tree
    return Robot(t.name, t.joints, t.links, t.convention, t.gravity, t.base, t.base_link)


def tree_reach(robot: ClosedLoopRobot) -> float:
    """The arm's characteristic length (m, at least 1 mm) for the program (its scaling and the
    counterweights' distance bound): the extent of the joint points and mass centres at the
    reference, as :func:`dynsimp.synthesis.requirements.reach` measures a serial arm (the
    stand-in's own kinematics are not the arm's).

    Example:
        >>> from dynsimp import models
        >>> round(tree_reach(models.fivebar()), 6)   # 0.25 + 0.4 cos 30deg (x extent at the reference)
        0.59641
    """
    kin = robot.tree.kinematics(np.asarray(robot.reference, dtype=float)[None, :])
    centres = [kin.point(k, lk.inertial.com)[0] for k, lk in enumerate(robot.tree.links)]
    points = np.vstack([kin.points[0], *centres])
    return max(float(np.ptp(points, axis=0).max()), 1e-3)


def tree_ends(robot: ClosedLoopRobot) -> list[list[np.ndarray]]:
    """Per tree link, the points (its frame) its default envelope reaches to: the origins of its
    child joints and the points where loops close on it (a link with neither: its frame origin
    and mass centre, as for a serial arm's last link; :func:`dynsimp.synthesis.envelopes.default_envelope`).

    Example:
        >>> from dynsimp import models
        >>> arm = models.fivebar()
        >>> [len(points) for points in tree_ends(arm)]   # each link: one child joint or one loop point
        [1, 1, 1, 1]
    """
    tree = robot.tree
    ends: list[list[np.ndarray]] = [[] for _ in range(tree.dof)]
    for k, parent in enumerate(tree.parents):
        if parent >= 0:
            ends[parent].append(tree.placements[k][0][:3, 3].copy())
    for loop, pair in zip(robot.loops, robot.closure.link_index, strict=True):
        for link, point in zip(pair, (loop.point_a, loop.point_b), strict=True):
            if link >= 0:  # an end on the fixed base needs no envelope
                ends[link].append(np.asarray(point, dtype=float))
    return ends


def loop_envelopes(robot: ClosedLoopRobot, margin: float = 0.0, overrides=None) -> tuple:
    """Every tree link's envelope, as :func:`dynsimp.synthesis.envelopes.link_envelopes` chooses it
    for a serial arm (override, URDF collision geometry, model-file ``envelope:``, default
    ellipsoid), the default built on :func:`tree_ends` and :func:`tree_reach`."""
    from .envelopes import link_envelopes

    source = robot.source if getattr(robot.source, "format", None) == "urdf" else None
    serial = replace(stand_in(robot), source=source)  # the URDF's collision geometry, per tree body
    return link_envelopes(serial, margin, overrides, length=tree_reach(robot), ends=tree_ends(robot))


def reduced_regressors(robot: ClosedLoopRobot, Qa: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``Y_r (S, n_a, n_a, n_links * 10)`` and ``Yg_r (S, n_a, n_links * 10)``."""
    tree = robot.tree
    Q = robot.assemble(Qa)
    G = robot.velocity_map(Q)
    S, n = Q.shape
    Y = np.zeros((S, n, n, n, 10))
    Yg = np.zeros((S, n, n, 10))
    counted: set[int] = set()
    for idx, chain in tree.chains:
        own = [k for k, t in enumerate(idx) if int(t) not in counted]
        counted |= {int(idx[k]) for k in own}
        Yc = gim_regressor(chain, Q[:, idx])  # (S, i, j, k, p), chain-local
        Ygc = gravity_regressor(chain, Q[:, idx])
        for k in own:
            Y[:, idx[:, None], idx[None, :], idx[k]] += Yc[:, :, :, k]
            Yg[:, idx, idx[k]] += Ygc[:, :, k]
    Yr = np.einsum("sia,sijq,sjb->sabq", G, Y.reshape(S, n, n, n * 10), G)
    Ygr = np.einsum("sia,siq->saq", G, Yg.reshape(S, n, n * 10))
    return Yr, Ygr


def reduced_requirements(robot: ClosedLoopRobot, goal: Goal, count: int | None = None) -> list[Requirement]:
    """The goal's linear conditions on the tree's parameters (as for a serial arm), for the
    elements :meth:`~dynsimp.synthesis.requirements.Goal.entries` names (a partial goal: its
    block of actuated coordinates, or its elements)."""
    na, nl = robot.dof, robot.tree.dof
    entries = goal.entries(na)  # joint numbers in range, before any sampling
    Qa, _ = samples(robot, count or max(60, 40 * nl), seed=3)
    Qa = np.vstack([robot.reference_actuated, Qa])
    scales = parameter_scales(stand_in(robot)).ravel()
    Yr, Ygr = reduced_regressors(robot, Qa)
    Y = Yr * scales
    diag = np.array([np.abs(Y[:, i, i]).sum(axis=1).max() for i in range(na)])
    Yg = Ygr * scales
    mass = sum(lk.inertial.mass for lk in robot.tree.links)
    gravity_scale = float(np.linalg.norm(robot.gravity)) * mass * robot.length
    found = []
    for kind, row, col in entries:
        i, j = row - 1, col - 1
        if kind == "balanced":
            found.append(Requirement("balanced", row, row, row_space(Yg[:, i], gravity_scale, scales), gravity_scale))
            continue
        scale = float(np.sqrt(diag[i] * diag[j]))
        rows = Y[:, i, j] if kind == "zero" else Y[1:, i, j] - Y[0, i, j]
        found.append(Requirement(kind, row, col, row_space(rows, scale, scales), scale))
    return found


def reference_gim_regressor(robot: ClosedLoopRobot) -> np.ndarray:
    """``(n_a, n_a, 10 n)``: the regressor of ``M_r`` at the reference, for the ``inertia``
    objective (the largest diagonal element of ``M_r`` there)."""
    Yr, _ = reduced_regressors(robot, robot.reference_actuated[None, :])
    return Yr[0]


def condition_equations(robot: ClosedLoopRobot, requirement: Requirement, digits: int = 6) -> list[str]:
    """A requirement as equations between named parameters (reduced row-echelon form).

    ``h_x(forearm)`` is the forearm's first moment ``m c_x`` in its link frame, ``ixx(...)`` its
    inertia about the link-frame origin, ``m(...)`` its mass.
    """
    rows = requirement.rows.copy()
    if not len(rows):
        return []
    names = [
        f"{'h_' + p[1] if p.startswith('h') else p}({link.name})" for link in robot.tree.links for p in PARAMETER_NAMES
    ]
    # reduced row-echelon form with pivoting on the largest entry: one leading parameter per equation
    R = rows / np.abs(rows).max(axis=1, keepdims=True)
    pivots = []
    for r in range(len(R)):
        free = [c for c in range(R.shape[1]) if c not in pivots]
        c = max(free, key=lambda col: abs(R[r, col]))
        R[r] /= R[r, c]
        for other in range(len(R)):
            if other != r:
                R[other] -= R[other, c] * R[r]
        pivots.append(c)
    out = []
    for r, c in enumerate(pivots):
        terms = [(-R[r, k], names[k]) for k in range(R.shape[1]) if k != c and abs(R[r, k]) > 1e-9]
        rhs = " + ".join(f"{v:.{digits}g} {name}" for v, name in terms).replace("+ -", "- ") or "0"
        out.append(f"{names[c]} = {rhs}")
    return out


def springs_program(robot, reqs: list[Requirement], max_stiffness: float | None = None,
                 count: int | None = None) -> tuple[SpringProgram, list[Requirement]]:
    """The spring part of a closed-loop arm's program
    (:func:`dynsimp.synthesis.springs.serial_program` for its tree, over
    assembled states near the reference: the energy is then constant on the assembly branch).

    Example:
        >>> from dynsimp import models
        >>> from dynsimp.synthesis.requirements import Goal
        >>> arm = models.palletizer()
        >>> program, reqs = springs_program(arm, reduced_requirements(arm, Goal.parse("balanced")), count=40)
        >>> [r.label for r in reqs]
        ['gravity + spring energy constant']
    """
    length = tree_reach(robot)
    n = robot.tree.dof
    Qa, _ = samples(robot, count or max(60, 40 * n), seed=3)
    Q = robot.assemble(np.vstack([robot.reference_actuated, Qa]))
    mass = max(sum(lk.inertial.mass for lk in robot.tree.links), 1e-12)
    g = max(float(np.linalg.norm(robot.gravity)), 1.0)
    weight = g * mass / n
    scales = parameter_scales(stand_in(robot)).ravel()
    bodies = tree_bodies(robot, length)
    return spring_requirements(bodies, Q, reqs, scales, weight, g * mass * robot.length, max_stiffness)


@dataclass
class LoopSimplifyResult:
    """What ``simplify`` found for a closed-loop arm (conditions, design, verification, reason)."""

    goal: Goal
    freedom: str
    feasible: bool
    reason: str
    conditions: dict[str, list[str]]
    original: ClosedLoopRobot
    modified: ClosedLoopRobot | None
    changes: list[dict] = field(default_factory=list)
    verification: dict = field(default_factory=dict)
    verification_before: dict = field(default_factory=dict)
    counterweights: list[Counterweight] = field(default_factory=list)  # link: 1-based tree index
    price: Price | None = None  # dynsimp.synthesis.price.closed_loop_price: before / after
    envelopes: tuple | None = field(default=None, repr=False)  # per tree link Envelope | None; None: off
    envelope_growth: dict | None = None  # when only bigger envelopes admit the goal
    best_effort: bool = False  # True: infeasible, and ``modified`` is the least-squares best effort
    payload: Payload | None = None  # on the tree's last link (its frame)
    payload_checks: list[dict] = field(default_factory=list)  # the design verified at Payload.masses
    limits: Limits | None = None  # the limits the design respects, the binding ones when infeasible
    fixes: list[dict] = field(default_factory=list)  # fixes tried, each proved (or not) by solving again
    kinematics: None = None  # no kinematic change on a closed-loop arm (the serial result's field)
    spring_balance: dict | None = None  # with a spring freedom (as for a serial arm)

    @property
    def springs(self) -> tuple:
        """The springs the design added (:class:`~dynsimp.model.Spring`, between tree links or the base)."""
        return () if self.modified is None else self.modified.springs[len(self.original.springs) :]

    @property
    def spring_rows(self) -> list[dict]:
        """Each added spring: ends, stiffness, free length, peak tension along the price's
        reference sweep (:func:`dynsimp.synthesis.springs.spring_rows`)."""
        if not self.springs:
            return []
        from .price import loop_reference_motion
        from .springs import spring_rows

        motion = loop_reference_motion(self.original, self.verification["spread"])
        only = self.modified.with_springs(self.springs)
        return spring_rows(self.springs, only.tree.spring_tensions(self.modified.assemble(motion.q)))

    @property
    def added_mass(self) -> float:
        """Total mass of the counterweights (kg)."""
        return float(sum(c.mass for c in self.counterweights))

    def to_dict(self, output: str | None = None) -> dict[str, Any]:
        return {
            "robot": self.original.name,
            "closed_loop": True,
            "goal": self.goal.names,
            "freedom": self.freedom,
            "feasible": self.feasible,
            "reason": self.reason,
            "conditions": self.conditions,
            "changes": self.changes,
            "added_mass": self.added_mass,
            "counterweights": [
                {"link": self.original.tree.links[c.link - 1].name, "mass": c.mass, "position": list(c.position)}
                for c in self.counterweights
            ],
            "springs": self.spring_rows,
            "spring_balance": self.spring_balance,
            "price": None if self.price is None else self.price.to_dict(),
            "envelopes": self.envelope_rows(),
            "envelope_growth": self.envelope_growth,
            "joints": list(self.goal.joints) or None,
            "elements": [f"{k}{r}{c}" if k == "i" else f"g{r}" for k, r, c in self.goal.elements] or None,
            "best_effort": self.best_effort,
            "limits": None if self.limits is None else self.limits.to_dict(),
            "fixes": self.fixes,
            "payload": None
            if self.payload is None
            else {**self.payload.to_dict(), "link": self.original.tree.links[-1].name, "checks": self.payload_checks},
            "verification_before": self.verification_before,
            "verification": self.verification,
            "output": output,
        }

    def envelope_rows(self) -> list[dict] | None:
        """The envelopes used (``None`` with envelopes off), per tree link, as for a serial arm
        (:func:`dynsimp.synthesis.envelopes.envelope_report`)."""
        if self.envelopes is None:
            return None
        from .envelopes import envelope_report

        designed = None if self.modified is None else stand_in(self.modified)
        return envelope_report(stand_in(self.original), self.envelopes, designed)

    def save(self, path, *, overwrite: bool = False) -> None:
        """Write the modified design in the input's format (a closed-loop model file)."""
        from ..io import save

        if self.modified is None:
            raise ValueError("no design to write")
        save(self.modified, path, overwrite=overwrite)


def verify_closed_loop(
    robot: ClosedLoopRobot, configurations: int = 10_000, seed: int = 1, goal: Goal | None = None
) -> dict:
    """Measured figures over assembled states within the sampled region of the reference; with a
    partial ``goal``, also each of its elements' figure (``elements``: the spread of an element
    made constant, the largest value of one made zero or of a balanced torque)."""
    Qa, spread, Q = samples(robot, configurations, seed=seed, assembled=True)
    rng = np.random.default_rng(seed)
    Qd = rng.uniform(-1.0, 1.0, Qa.shape)
    state = State(robot, Qa, Q)  # assembled once for M_r and g_r
    M = state.project(robot.tree.mass_matrix(state.Q))
    # gravity and the springs' dV/dq (tree coordinates), reduced: what holds the arm still
    g = np.einsum("nia,ni->na", state.G, robot.tree.static_torques(state.Q))
    C = dynamics.coriolis_matrix(robot, Qa[:500], Qd[:500])
    n = robot.dof
    off = M[:, ~np.eye(n, dtype=bool)] if n > 1 else np.zeros((len(Qa), 1))
    elements = []
    for kind, row, col in goal.entries(n) if goal is not None and goal.partial else []:
        values = g[:, row - 1] if kind == "balanced" else M[:, row - 1, col - 1]
        figure = np.ptp(values) if kind == "constant" else np.abs(values).max()
        elements.append({"kind": kind, "row": row, "col": col, "spread": float(figure)})
    return {
        "elements": elements,
        "configurations": len(Qa),
        "spread": spread,
        "coriolis_configurations": len(C),
        "max_gim_spread": float(np.ptp(M, axis=0).max()),
        "max_coriolis": float(np.abs(C).max()),
        "max_offdiagonal": float(np.abs(off).max()),
        "max_gravity": float(np.abs(g).max()),
        "gim_scale": float(np.abs(np.diagonal(M, axis1=1, axis2=2)).max()),
        "gravity_scale": float(np.linalg.norm(robot.gravity)) * _mass(robot) * robot.length,
    }


def _mass(robot: ClosedLoopRobot) -> float:
    return sum(lk.inertial.mass for lk in robot.tree.links)


def meets(v: dict, goal: Goal, tolerance: float = RELATIVE_TOLERANCE) -> bool:
    """Whether the measured figures ``v`` (:func:`verify_closed_loop`) meet ``goal``; a partial
    goal is judged on its own elements (``v["elements"]``, measured when the goal is partial)."""
    if goal.partial:
        return all(e["spread"] <= tolerance * v["gim_scale"] if e["kind"] != "balanced" else
                   e["spread"] <= tolerance * v["gravity_scale"] for e in v["elements"])  # fmt: skip
    ok = True
    if goal.invariant:
        ok &= v["max_gim_spread"] <= tolerance * v["gim_scale"] and v["max_coriolis"] <= tolerance * v["gim_scale"]
    if goal.decoupled:
        ok &= v["max_offdiagonal"] <= tolerance * v["gim_scale"]
    if goal.balanced:
        ok &= v["max_gravity"] <= tolerance * v["gravity_scale"]
    return bool(ok)


def varying_transmissions(robot: ClosedLoopRobot) -> list[tuple[str, float]]:
    """Loops whose passive joints are not linear in the actuated ones: ``(loop, spread of the
    loop's rows of G over the samples)``."""
    Qa, _ = samples(robot, 64, seed=5)
    G = robot.velocity_map(robot.assemble(Qa))
    tree = robot.tree
    out = []
    for loop, (a, b) in zip(robot.loops, robot.closure.link_index, strict=True):
        in_loop = [k for k in robot.passive_index if tree.path(a)[k] != tree.path(b)[k]]
        spread = float(np.ptp(G[:, in_loop], axis=0).max()) if in_loop else 0.0
        if spread > 1e-9:
            out.append((loop.name, spread))
    return out


#: Keywords of the serial synthesis a closed-loop arm refuses, each with its serial default and
#: the command-line option that sets it (``None``: none). The one list ``dynsimp.simplify`` and
#: ``dynsimp simplify`` refuse by.
SERIAL_ONLY = {
    "kinematics": (None, "--kinematics"),
    "redesign_whole": ((), None),
}


def refuse_serial_only(robot: ClosedLoopRobot, options: dict) -> None:
    """Refuse (:class:`~dynsimp.model.ModelError`, one line and exit 2 on the command line) a
    keyword of :data:`SERIAL_ONLY` set away from its default, naming its option; drop the others.

    Example:
        >>> from dynsimp import models
        >>> refuse_serial_only(models.fivebar(), {"kinematics": "a1=0"})  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: --kinematics: not supported for closed-loop arms: ...
    """
    from ..model import ModelError

    for name, (default, option) in SERIAL_ONLY.items():
        value = options.pop(name, default)
        if value is not None and value != default and not (isinstance(value, tuple | list) and not value):
            raise ModelError(
                "not supported for closed-loop arms: a changed tree need not close its loops on the same branch "
                "(simplify changes their inertial data only)",
                field=option or name,
            )


def simplify_closed_loop(
    robot: ClosedLoopRobot,
    goal: str | Goal,
    freedom: str = "redistribute",
    lock=(),
    configurations: int = 10_000,
    objective: str | None = None,
    max_added_mass: float | str | None = "auto",
    envelopes: bool = True,
    envelope_margin: float = 0.0,
    envelope_overrides=None,
    best_effort: bool = False,
    joints: str | None = None,
    elements: str | None = None,
    payload: Payload | str | None = None,
    keep: float = KEEP,
    density: float | None = DENSITY,
    fixes: bool | str = True,
    max_joint_speed=None,
    max_joint_accel=None,
    max_stiffness: float | None = None,
    spring_free_length: float = 0.0,
) -> LoopSimplifyResult:
    """Make ``M_r`` invariant / decoupled or ``g_r`` balanced by changing inertial data only.

    ``freedom``: ``redistribute`` (masses stay), ``free`` or ``counterweights`` (a rigid body of
    any realizable shape added to each unlocked tree link, least added mass; realized as point
    masses, :attr:`LoopSimplifyResult.counterweights`, and folded into the links' data of the
    design). ``lock``: tree links (name or 1-based tree index) that keep their data, or
    ``LINK.mass``, ``LINK.com``, ``LINK.inertia`` that keep one part (as for serial arms,
    :func:`dynsimp.synthesis.simplify`). ``objective`` (``nearest`` or ``mass``) as for
    :func:`dynsimp.synthesis.program.solve_design`; ``inertia`` minimises the largest diagonal
    element of ``M_r`` at the reference. ``joints`` (``"1-2"``, actuated coordinates) and
    ``elements`` (``"i11,i21,g2"``) make the goal partial, as for a serial arm (every tree link
    stays free: a tree link does not belong to one actuated coordinate).

    The limits, as for a serial arm (:mod:`dynsimp.synthesis.limits`): each changed tree link
    keeps the fraction ``keep`` of its body, moved mass and counterweights are no denser than
    ``density`` (kg/m^3, ``None``: no cap), the design adds at most ``max_added_mass`` kg
    (``"auto"``: the tree's own mass, ``None``: no bound). A design breaking one is never
    feasible; when the goal is infeasible ``limits.binding`` names the limits whose relaxation
    makes it feasible, and with ``fixes`` each binding limit lifted and the smallest directed
    room for the link whose envelope blocks most (:func:`dynsimp.synthesis.fixes.room_fixes`)
    are reported, each proved by solving again.

    ``payload`` (on the tree's last link, its frame; :mod:`dynsimp.synthesis.payload`):
    ``"MASS@x,y,z"`` a fixed tool (designed and verified with it attached; the goal's figures
    at 0.5 and 1.5 times its mass are the sensitivity), ``"LO..HI@x,y,z"`` every mass in the
    range (verified at both ends and the middle). ``best_effort``: when the goal is infeasible,
    the least-squares best design is returned (``modified``, ``best_effort=True``; ``feasible``
    stays false). ``envelopes``, ``envelope_margin`` and ``envelope_overrides`` as for a serial
    arm: every designed tree link (and counterweight) stays in its link's envelope
    (:func:`loop_envelopes`); when only larger envelopes admit the goal, ``envelope_growth`` says
    by how much each would have to grow. ``max_joint_speed``, ``max_joint_accel``: the limits of
    the price's reference motion (actuated joints; :func:`dynsimp.synthesis.price.loop_reference_motion`).
    ``freedom="springs"`` / ``"springs+counterweights"``, ``max_stiffness`` and
    ``spring_free_length``: springs between tree links or the base, as for a serial arm
    (:func:`dynsimp.synthesis.simplify`, :mod:`dynsimp.synthesis.springs`).
    """
    arguments = dict(locals())  # the call as given, for solving again with a fix
    motion_limits(robot, max_joint_speed, max_joint_accel)  # bad values fail before the work
    goal = goal if isinstance(goal, Goal) else Goal.parse(goal, joints=joints, elements=elements)
    payload = Payload.parse(payload) if isinstance(payload, str) else payload
    named = freedom
    if freedom not in FREEDOMS and freedom not in SPRING_FREEDOMS:
        raise ValueError(f"unknown freedom {freedom!r}; use one of {', '.join((*FREEDOMS, *SPRING_FREEDOMS))}")
    if freedom in SPRING_FREEDOMS:
        from .springs import base_freedom, check_spring_options

        check_spring_options(robot, goal, max_stiffness, spring_free_length)
        freedom = base_freedom(freedom)
    if objective not in (None, "nearest", "mass", "inertia"):
        raise ValueError(f"unknown objective {objective!r}; use nearest, mass or inertia")
    if max_added_mass == "auto":  # the default bound: the arm's own moving mass, as for a serial arm
        max_added_mass = default_added_mass(robot) if freedom != "redistribute" else None
    limits = Limits(keep=keep, density=density, max_added_mass=max_added_mass)
    serial = stand_in(robot)
    carried, carried_range = carried_bodies(serial, payload)
    lock = [lock] if isinstance(lock, str) else list(lock)
    locked, partial = locks(serial, [item for entry in lock for item in str(entry).split(",") if item])
    reqs = reduced_requirements(robot, goal)
    conditions = {r.label: condition_equations(robot, r) for r in reqs if len(r.rows)}
    envs = loop_envelopes(robot, envelope_margin, envelope_overrides) if envelopes else None
    spring_program, solved = None, reqs
    if named in SPRING_FREEDOMS:  # gravity and springs together: the energy constant
        spring_program, solved = springs_program(robot, reqs, max_stiffness)
        spring_program = replace(spring_program, envelopes=envs or None)
        if named == "springs" and all(r.kind == "energy" for r in solved):  # gravity alone: springs only
            locked = locked | frozenset(range(serial.dof))
    before = verify_carrying_loop(robot, payload, configurations, goal)
    price_options = {"max_speed": max_joint_speed, "max_accel": max_joint_accel,
                     "payload_position": (0.0, 0.0, 0.0) if payload is None else payload.position}

    def finish(feasible, reason, modified, changes, after, counterweights=(), growth=None, effort=False,
               checks=(), fixes_found=(), spring_balance=None):
        added = float(sum(c.mass for c in counterweights))
        price = closed_loop_price(robot, modified, added, configurations, **price_options)
        return LoopSimplifyResult(
            goal, named, feasible, reason, conditions, robot, modified, list(changes), after, before,
            list(counterweights), price, envs, growth, effort, payload, list(checks), limits, list(fixes_found),
            spring_balance=spring_balance,
        )  # fmt: skip

    broken = []
    if payload is not None and not payload.fixed:  # what a range does, no design can undo (linearity: exact)
        unit = payload.mass * unit_point_mass(serial, payload.position).ravel()
        broken = [r for r in reqs if len(r.rows) and np.abs(r.rows @ unit).max() > RELATIVE_TOLERANCE]
    if broken:
        reason = "; ".join(
            f"the payload itself breaks {r.label}: its contribution is linear in its mass, so no design of the links "
            f"cancels it for every payload mass from {payload.low:g} to {payload.mass:g} kg"
            for r in broken
        )
        return finish(False, reason, None, [], before)
    if meets(before, goal):  # nothing to do: keep every number as it is
        return finish(True, "", robot, [], before, checks=payload_checks(robot, payload, configurations, goal))
    options = {"partial": partial, "objective": objective, "length": tree_reach(robot), "carried": carried,
               **limits.program_options()}
    if spring_program is not None:
        options["springs"] = spring_program
    if objective == "inertia":  # the largest diagonal element of M_r at the reference, over the goal's block
        constant = tuple(r - 1 for kind, r, c in goal.entries(robot.dof) if kind == "constant" and r == c)
        options["inertia_regressor"] = reference_gim_regressor(robot)
        options["inertia_joints"] = constant or None
    design = None
    if spring_program is not None and named == "springs+counterweights" and all(r.kind == "energy" for r in solved):
        # springs alone add no mass: when they balance the arm, that is the least added mass
        alone = locked | frozenset(range(serial.dof))
        springs_only = {**options, "objective": None}  # solved as the springs freedom is (nothing else moves)
        first = solve_design(serial, solved, "redistribute", alone, envelopes=envs or None, **springs_only)
        design, locked = (first, alone) if first.feasible else (None, locked)
    if design is None:
        design = solve_design(serial, solved, freedom, locked, envelopes=envs or None, **options)
    infeasible = not design.feasible
    lift_fixes: list[dict] = []
    if infeasible and limits.active(freedom):  # which limit binds: solve again without it

        def solvable(relaxed: Limits) -> bool:
            again = {**options, **relaxed.program_options(), "objective": "feasibility"}
            return solve_design(serial, solved, freedom, locked, envelopes=envs or None, **again).feasible

        limits = binding_limits(solvable, limits, freedom)
        lift_fixes = limit_fixes(limits)
    growth = None
    if infeasible and envs:  # is it only the envelopes? the smallest growth that admits a design
        grown = solve_design(serial, solved, freedom, locked, envelopes=envs, growth=True, **options)
        if grown.feasible and grown.growth is not None:
            growth = growth_report(serial, envs, grown.growth, freedom)
    reason, modified, changes, after = "", None, [], before
    counterweights: list = []
    effort = infeasible and best_effort
    if effort:  # the requirements as the objective: the closest the realizable designs come
        design = solve_design(serial, solved, freedom, locked, envelopes=envs or None, best_effort=True,
                              **options, carried_range=carried_range)  # fmt: skip
    if design.phi is not None and (design.feasible or effort):
        inertials = design_inertials(serial, design.phi, locked, freedom, partial)
        modified = ClosedLoopRobot(
            robot.name, robot.tree.with_inertials(inertials), robot.loops, robot.actuated, robot.reference, robot.source
        )
        if spring_program is not None and design.springs is not None:
            from .springs import realize

            bodies = tree_bodies(robot, tree_reach(robot))
            added = realize(bodies, spring_program.found, design.springs, spring_free_length)
            modified = modified.with_springs(robot.springs + added)
        after = verify_carrying_loop(modified, payload, configurations, goal)
        changes = _changes(robot, modified)
        counterweights = realize_counterweights(design.added) if design.added is not None else []
    feasible = modified is not None and not effort and meets(after, goal)
    spring_balance = None
    if spring_program is not None and modified is not None:
        from .springs import balance

        ideal = after
        if spring_free_length > 0:  # real springs: the balance is approximate; the zero-length design must be exact
            zero = modified.with_springs(replace(sp, free_length=0.0) for sp in modified.springs)
            ideal = verify_carrying_loop(zero, payload, configurations, goal)
            feasible = modified is not None and not effort and meets(ideal, goal)
        spring_balance = balance(after["max_gravity"], after["gravity_scale"], spring_free_length, ideal["max_gravity"])
    checks = payload_checks(modified, payload, configurations, goal) if modified is not None else []
    if payload is not None and not payload.fixed:  # a fixed tool's +-50% is a sensitivity, not a requirement
        feasible = feasible and all(c["meets"] for c in checks)
    violated = []
    if modified is not None:
        phi0 = barycentric_parameters(serial)
        phi = barycentric_parameters(stand_in(modified))
        designed = np.abs(phi - phi0).max(axis=1) > 1e-12 * np.abs(phi0).max(axis=1).clip(1e-300)
        violated = violations(phi0, phi, design.added, designed, envs or None, limits, tree_reach(robot))
    if feasible and violated:
        feasible = False
        reason = "the design found breaks the limits: " + "; ".join(violated)
    elif not feasible:
        varying = varying_transmissions(robot)
        if modified is not None and not effort:
            reason = "the design found did not pass the numerical verification (solver inaccuracy)"
        elif growth is not None:
            reason = growth["reason"]
        elif spring_program is not None and modified is None:
            reason = spring_program.infeasible_reason(freedom)
        elif varying and (goal.invariant or goal.decoupled):
            reason = "; ".join(
                f"the transmission ratio of loop {name} changes with the configuration (its entries of "
                f"dq/dq_a vary by {spread:.3g} over the samples), and no realizable mass distribution makes "
                "the inertia it reflects constant (the convex program is infeasible)"
                for name, spread in varying
            )
        elif design.status == OUTSIDE:
            reason = ("no design found with every counterweight's box inside its envelope (the corner "
                      "condition is sufficient, not necessary: docs/synthesis.md)")
        else:
            reason = "no physically realizable mass distribution meets these equations (the program is infeasible)"
            kept = [robot.tree.links[k].name for k in sorted(locked)]
            kept += [f"the {part} of {robot.tree.links[k].name}" for k, part in partial]
            if kept and infeasible:
                reason += f" with {', '.join(kept)} kept as locked"
        if infeasible:
            reason += binding_reason(limits)
    found = []
    if fixes:
        # each lifted limit is proved by the full program solved again without it, its design
        # verified (the feasibility program alone may admit a design the full solve cannot give)
        groups = [limits.binding] if limits.jointly else [(name,) for name in limits.binding]
        for names, fix in zip(groups, lift_fixes, strict=True):
            again = simplify_closed_loop(**{**arguments, **lifted(names), "fixes": False, "best_effort": False})
            tried = {"feasible": False, "reason": again.reason, "proof": ""}
            found.append({**fix, **({} if again.feasible else tried)})
    attempts = []  # (the limit lifted too or None, the growth that admits a design, the program's limits)
    if not feasible and infeasible and fixes and envs:
        if growth:
            attempts.append((None, growth, limits.program_options()))
        elif not limits.binding:  # the limits and the envelopes block together: room once one limit is lifted
            for name in limits.active(freedom):
                relaxed = limits.relaxed(name).program_options()
                grown = solve_design(serial, solved, freedom, locked, envelopes=envs, growth=True,
                                     **{**options, **relaxed})  # fmt: skip
                if grown.feasible and grown.growth is not None:
                    report = growth_report(serial, envs, grown.growth, freedom)
                    attempts.append((name, report, relaxed))
                    reason += f"; with the limit {name} lifted, {report['reason']}"
                    break
    for name, report, relaxed in attempts:  # room where the envelopes block: the worst link first
        from .fixes import ROOM_LINKS, room_fixes

        blocking = [row["link"] - 1 for row in report["links"]][:ROOM_LINKS]

        def admits(trial, relaxed=relaxed) -> bool:
            again = {**options, **relaxed, "objective": "feasibility"}
            return solve_design(serial, solved, freedom, locked, envelopes=trial, **again).feasible

        def confirm(k: int, envelope, name=name) -> LoopSimplifyResult:
            overrides = {**dict(envelope_overrides or {}), k + 1: envelope}
            again = {"envelope_overrides": overrides, "fixes": False, "best_effort": False, "envelopes": True}
            if name is not None:
                again.update(lifted((name,)))
            return simplify_closed_loop(**{**arguments, **again})

        rows = room_fixes(serial, envs, blocking, admits, confirm, segments=tree_segments(robot),
                          scale=tree_reach(robot))  # fmt: skip
        for row in rows if name is not None else []:
            row.update({"change": f"lift the limit {name}, and {row['change']}",
                        "option": f"{LIFT_OPTIONS[name]} {row['option']}", "lifted": name})  # fmt: skip
        found += rows
    other_freedom = freedom in ("redistribute", "counterweights") and spring_program is None
    if not feasible and infeasible and fixes and other_freedom:  # another freedom, verified in full
        from .fixes import freedom_fixes

        def with_freedom(other: str, names: tuple[str, ...]) -> LoopSimplifyResult:
            """Another freedom (the limits ``names`` lifted), solved and verified in full."""
            again = {"freedom": other, "fixes": False, "best_effort": False, **lifted(names)}
            return simplify_closed_loop(**{**arguments, **again})

        found += freedom_fixes(freedom, with_freedom)
    return finish(feasible, reason, modified, changes, after, counterweights, growth, effort, checks, found,
                  spring_balance)  # fmt: skip


def tree_segments(robot: ClosedLoopRobot) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """Per tree link, the segment its default envelope is built around (its frame): its joint's
    point and the farthest of :func:`tree_ends` (``None`` without any), for the room fixes.

    Example:
        >>> from dynsimp import models
        >>> [None if b is None else b.round(3).tolist() for _, b in tree_segments(models.fivebar())]
        [[0.5, 0.0, 0.0], [-0.2, 0.0, 0.0], [0.2, 0.0, 0.0], [0.5, 0.0, 0.0]]
    """
    out = []
    for (_, _, post), ends in zip(robot.tree.placements, tree_ends(robot), strict=True):
        a = np.linalg.solve(post, np.array([0.0, 0.0, 0.0, 1.0]))[:3]  # link frame = joint frame . post
        b = max(ends, key=lambda p: float(np.linalg.norm(p - a))) if ends else None
        out.append((a, b))
    return out


def verify_carrying_loop(robot: ClosedLoopRobot, payload: Payload | None, configurations: int, goal: Goal) -> dict:
    """The verification a verdict rests on: the arm with the tool attached (fixed), the worse of
    the range's two ends (range), or the arm alone (:func:`verify_closed_loop`)."""
    if payload is None:
        return verify_closed_loop(robot, configurations, goal=goal)
    if payload.fixed:
        return verify_closed_loop(with_payload(robot, payload.mass, payload.position), configurations, goal=goal)
    ends = [verify_closed_loop(with_payload(robot, mu, payload.position), configurations, goal=goal)
            for mu in (payload.low, payload.mass)]  # fmt: skip
    worst = dict(ends[0])
    for name in ("max_gim_spread", "max_coriolis", "max_offdiagonal", "max_gravity"):
        worst[name] = max(v[name] for v in ends)
    for name in ("gim_scale", "gravity_scale"):
        worst[name] = min(v[name] for v in ends)
    pairs = zip(*(v["elements"] for v in ends), strict=True)
    worst["elements"] = [max(pair, key=lambda e: e["spread"]) for pair in pairs]
    return worst


def payload_checks(robot: ClosedLoopRobot, payload: Payload | None, configurations: int, goal: Goal) -> list[dict]:
    """The design verified at the payload's masses (:attr:`~dynsimp.synthesis.payload.Payload.masses`:
    a fixed tool and +-50%, or a range's ends and middle)."""
    if payload is None:
        return []
    checks = []
    for mu in payload.masses:
        check = verify_closed_loop(with_payload(robot, mu, payload.position), configurations, goal=goal)
        checks.append({"mass": mu, "meets": meets(check, goal), **check})
    return checks


def _changes(original: ClosedLoopRobot, modified: ClosedLoopRobot) -> list[dict]:
    before = barycentric_parameters(stand_in(original))
    after = barycentric_parameters(stand_in(modified))
    scales = parameter_scales(stand_in(original))
    rows = []
    for k, link in enumerate(original.tree.links):
        for p, name in enumerate(PARAMETER_NAMES):
            if abs(after[k, p] - before[k, p]) > RELATIVE_TOLERANCE * 1e3 * scales[k, p]:
                change = {"from": float(before[k, p]), "to": float(after[k, p])}
                rows.append({"link": link.name, "parameter": name, **change})
    return rows
