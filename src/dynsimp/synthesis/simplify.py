"""Simplification synthesis: what the parameters must satisfy for an invariant, decoupled or
balanced arm, the nearest realizable design that does it, and its numerical verification.

Example:
    >>> import dynsimp
    >>> result = dynsimp.simplify(dynsimp.models.planar2r(), "invariant", freedom="counterweights",
    ...                           envelope_margin=0.1)    # room for a steel counterweight
    >>> result.feasible, result.verification.configurations
    (True, 10000)
    >>> result.limits.keep, result.limits.density     # half of each link kept, no denser than steel
    (0.5, 7850.0)
    >>> dynsimp.simplify(dynsimp.models.planar2r(), "decoupled").reason  # doctest: +ELLIPSIS
    'joints 1 and 2 have parallel axes: ...'
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..analysis.tolerance import RELATIVE_TOLERANCE
from ..core.regressor import barycentric_parameters
from ..model import INERTIA_KEYS, Inertial, Robot
from .boxfit import OUTSIDE
from .design import Counterweight, design_inertials, growth_report, locks, realize_counterweights
from .explain import explain
from .limits import (
    DENSITY,
    KEEP,
    Limits,
    binding_limits,
    binding_reason,
    default_added_mass,
    lifted,
    limit_fixes,
    violations,
)
from .parts import locked_parameters, own_bodies
from .payload import Payload, carried_bodies, unit_point_mass, verify_carrying, with_payload
from .price import Price, design_price
from .price import motion_limits as reference_limits
from .program import FREEDOMS, SOLVES, Design, _fixed_mask, solve_design
from .requirements import Goal, Requirement, parameter_scales, reach, requirements
from .springs import SPRING_FREEDOMS
from .structure import kept_data_obstacles, obstacles
from .verify import MEMO, Verification, verify

__all__ = ["FREEDOMS", "SPRING_FREEDOMS", "Goal", "Price", "SimplifyResult", "simplify"]


@dataclass(frozen=True)
class SimplifyResult:
    """What :func:`simplify` found. ``modified`` is ``None`` when the goal is infeasible and no
    best effort was asked for; ``verification`` then measures the original robot."""

    goal: Goal
    freedom: str
    feasible: bool
    reason: str
    original: Robot
    modified: Robot | None
    changes: list[dict]
    counterweights: list[Counterweight]
    verification: Verification
    verification_before: Verification
    blamed: list[str] = field(default_factory=list)
    best_effort: bool = False
    requirements: list[Requirement] = field(default_factory=list, repr=False)
    #: the verdict "infeasible" was recognized from the kinematics (:mod:`.structure`)
    structural: bool = False
    #: the verdict was confirmed by the convex program (infeasible) or the verification (feasible)
    certified: bool = True
    #: what backs an infeasible verdict, in words (empty when feasible)
    certificate: str = ""
    payload: Payload | None = None
    #: the verification of the design at the payload's masses (:attr:`Payload.masses`)
    payload_checks: list[dict] = field(default_factory=list)
    #: the limits the design respects, and the binding ones when infeasible (:mod:`.limits`)
    limits: Limits | None = None
    #: fixes tried for an infeasible goal, each proved (or not) by solving again (:mod:`.fixes`)
    fixes: list[dict] = field(default_factory=list)
    #: the kinematic change applied (``kinematics=``): changes, links redesigned whole, workspace
    kinematics: dict | None = None
    #: with a spring freedom: the springs' free length and how far the design's balance is off
    #: (``residual``: its largest static torque over the verification states, N m)
    spring_balance: dict | None = None

    @cached_property
    def element_conditions(self) -> dict[str, list[dict]]:
        """Per constrained element, its exact symbolic conditions (computed on first use: the
        symbolic work takes seconds on a 6-joint arm)."""
        return {label: [c.to_dict() for c in conds] for label, conds in self._per_element.items()}

    @cached_property
    def conditions(self) -> list[dict]:
        """An independent set of exact conditions for the whole goal (computed on first use)."""
        from .conditions import goal_conditions  # sympy: only when the conditions are asked for

        return [c.to_dict() for c in goal_conditions(self.original, self.goal, self._per_element)]

    @cached_property
    def alternatives(self) -> list[list[dict]]:
        """Alternative ways to meet the conditions, kinematics symbolic (computed on first use)."""
        return [[c.to_dict() for c in option] for option in self._alternatives]

    @cached_property
    def _alternatives(self):
        from .conditions import goal_alternatives

        return goal_alternatives(self.original, self.goal, self._alternatives_analysis)

    @property
    def _gravity_goal(self) -> bool:
        """Whether the goal constrains the gravity torques alone (``balanced``): its conditions
        then need the symbolic gravity torques only, not the GIM."""
        return all(kind == "balanced" for kind, _, _ in self.goal.entries(self.original.dof))

    @cached_property
    def _alternatives_analysis(self):
        """The alternatives' analysis: every parameter symbolic; for a goal on the gravity
        torques alone, those torques only (the same polynomials: :func:`analyze_gravity`)."""
        from ..analysis import analyze_gravity

        if self._gravity_goal and "_every_symbolic" not in vars(self):
            return analyze_gravity(self.original, "all")
        return self._every_symbolic

    @cached_property
    def _every_symbolic(self):
        """The analysis with every parameter symbolic, kinematic ones too (the alternatives')."""
        from ..analysis import analyze

        return analyze(self.original, symbolic="all")

    @cached_property
    def symbolic_analysis(self):
        """The analysis with the inertial parameters symbolic behind the conditions, derived once
        (:func:`dynsimp.analysis.with_values` gives the numeric one from it); from the
        alternatives' analysis when that one is already derived (its kinematic parameters put
        back as numbers: the same polynomials, no second derivation)."""
        from ..analysis import analyze, with_values

        if "_every_symbolic" in vars(self):
            return with_values(self._every_symbolic, "inertial")
        return analyze(self.original, symbolic="inertial")

    @cached_property
    def _per_element(self):
        from .conditions import element_conditions

        if self._gravity_goal and "symbolic_analysis" not in vars(self):
            from ..analysis import analyze_gravity  # the gravity torques' conditions need no GIM

            return element_conditions(self.original, self.goal, analyze_gravity(self.original, "inertial"))
        return element_conditions(self.original, self.goal, self.symbolic_analysis)

    envelopes: tuple | None = field(default=None, repr=False)  # per link Envelope | None; None: off
    envelope_growth: dict | None = None  # when only bigger envelopes admit the goal (see simplify)
    #: the reference motion's speed and acceleration limits given by the caller (``None``: the model's)
    motion_limits: tuple = (None, None)

    @property
    def reduction(self) -> dict[str, float]:
        """How much the design reduced each figure the goal cares about, as a fraction of the
        original (1 = removed entirely): what ``best_effort`` reports."""
        before, after = self.verification_before, self.verification
        pairs = []
        if self.goal.invariant:
            pairs += [("max_gim_spread", before.max_gim_spread, after.max_gim_spread)]
        if self.goal.decoupled:
            pairs += [("max_offdiagonal", before.max_offdiagonal, after.max_offdiagonal)]
        if self.goal.balanced:
            pairs += [("max_gravity", before.max_gravity, after.max_gravity)]
        return {name: (1.0 - a / b) if b > 0 else 0.0 for name, b, a in pairs}

    @property
    def added_mass(self) -> float:
        return float(sum(c.mass for c in self.counterweights))

    @property
    def springs(self) -> tuple:
        """The springs the design added (:class:`~dynsimp.model.Spring`; none without a spring freedom)."""
        if self.modified is None:
            return ()
        return self.modified.springs[len(self.original.springs) :]

    @cached_property
    def spring_rows(self) -> list[dict]:
        """Each added spring: ends, stiffness, free length, peak tension along the price's
        reference motion (:func:`dynsimp.synthesis.springs.spring_rows`)."""
        if not self.springs:
            return []
        from ..core.springs import spring_tensions
        from .price import reference_motion
        from .springs import spring_rows

        max_speed, max_accel = self.motion_limits
        motion = reference_motion(self.original, max_speed=max_speed, max_accel=max_accel)
        only = self.modified.replace(springs=self.springs)
        return spring_rows(self.springs, np.atleast_2d(spring_tensions(only, motion.q)))

    @cached_property
    def price(self) -> Price:
        """What the design costs against the original (:mod:`dynsimp.synthesis.price`),
        measured once on first use; its ``after`` figures are ``None`` without a design."""
        max_speed, max_accel = self.motion_limits
        position = self.payload.position if self.payload is not None else (0.0, 0.0, 0.0)
        return design_price(
            self.original, self.modified, self.added_mass, self.verification.configurations,
            max_speed=max_speed, max_accel=max_accel, payload_position=position,
        )

    def save(self, path, overwrite: bool = False) -> None:
        """Write the modified design to a ``.urdf`` or ``.yaml`` file (atomically; a symbolic
        link at ``path`` is refused: :func:`dynsimp.io.outputs.write_output`).

        A URDF read from a file is written back into that document: every link and joint kept,
        only the changed inertial data replaced, and each counterweight added as a point-mass
        link on a fixed joint (``<link>_counterweight``): one rigid body, the uniform box of its mass and
        inertia (a ``<visual>`` box; :class:`~dynsimp.synthesis.design.Counterweight`), its frame at
        its mass centre along its principal axes. A model file has one body per joint,
        so there the counterweights are folded into their links' data.
        """
        from pathlib import Path

        from ..io.outputs import write_output

        path = Path(path)
        content = self.design_content(path)
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path} exists; pass overwrite=True (CLI: --force) to replace it")
        write_output(path, content, force=overwrite)

    def design_content(self, path):
        """What :meth:`save` writes to ``path`` (see :func:`dynsimp.io.design_content`)."""
        from pathlib import Path

        from ..io import design_content
        from ..io.urdf import to_urdf

        if self.modified is None:
            raise ValueError("there is no design to write: the goal is infeasible (try best_effort=True)")
        path = Path(path)
        if self.modified.springs and path.suffix.lower() == ".urdf":
            raise ValueError(
                f"{path}: URDF has no springs; write a design with springs as a model file (.yaml) or MJCF (.xml)"
            )
        if path.suffix.lower() != ".urdf" or not self.counterweights:
            return design_content(self._with_envelopes(path), path)
        return to_urdf(self.original, extra_bodies=counterweight_bodies(self.original, self.counterweights))

    def _repr_latex_(self) -> str:
        """The conditions as an ``aligned`` block (none for a structural verdict: not computed)."""
        if self.structural:
            because = self.certificate.replace("$", "")
            return f"$$\\text{{infeasible ({because}): no inertial data meet the conditions}}$$"
        rows = " \\\\\n".join(c["latex"].replace(" = ", " &= ", 1) for c in self.conditions)
        rows = rows or "\\text{no conditions}"
        return "$$\\begin{aligned}\n" + rows + "\n\\end{aligned}$$"

    def _with_envelopes(self, path) -> Robot:
        """The design to write; a model file also gets the envelopes that came from the URDF or
        the command line as ``envelope:`` entries (a URDF keeps its own collision geometry)."""
        from dataclasses import replace

        if not self.envelopes or path.suffix.lower() not in (".yaml", ".yml"):
            return self.modified
        links = tuple(
            replace(lk, envelope=e) if e is not None and not e.source.startswith("default") else lk
            for lk, e in zip(self.modified.links, self.envelopes, strict=True)
        )
        return self.modified.replace(links=links)

    def to_dict(self, output: str | None = None, conditions: str = "goal") -> dict:
        """The ``dynsimp simplify --json`` object. When the kinematics rules the goal out
        (``structural``), the symbolic conditions are not computed (they cannot be met, and
        they take seconds on a 6-joint arm): ``conditions``, ``alternatives`` and
        ``element_conditions`` are then ``null``; the attributes still compute them.

        ``conditions="goal"`` (the default, what the terminal shows too): ``conditions`` and
        ``element_conditions`` come from one symbolic analysis, the goal's elements only;
        ``alternatives`` is ``null`` unless already derived (for the kinematic fixes;
        ``conditions_scope`` says which). ``"full"`` adds the alternatives, which need every
        kinematic parameter symbolic as well; that analysis then gives the conditions too (one
        derivation, 2-3 times the symbolic work of the goal's alone)."""
        symbolic = not self.structural
        full = conditions == "full" or "_alternatives" in vars(self)
        # the alternatives first: their analysis, kinematics symbolic, then gives the conditions' one
        alternatives = self.alternatives if symbolic and full else None
        return {
            "goal": self.goal.names,
            "freedom": self.freedom,
            "feasible": self.feasible,
            "reason": self.reason,
            "structural": self.structural,
            "certified": self.certified,
            "certificate": self.certificate,
            "joints": list(self.goal.joints) or None,
            "elements": [f"{k}{r}{c}" if k == "i" else f"g{r}" for k, r, c in self.goal.elements] or None,
            "payload": None if self.payload is None else {**self.payload.to_dict(), "checks": self.payload_checks},
            "limits": None if self.limits is None else self.limits.to_dict(),
            "fixes": self.fixes,
            "kinematics": self.kinematics,
            "conditions": self.conditions if symbolic else None,
            "alternatives": alternatives,
            "conditions_scope": "full" if full else "goal",
            "changes": self.changes,
            "added_mass": self.added_mass,
            "counterweights": [
                {"link": c.link, "mass": c.mass, "position": list(c.position)} for c in self.counterweights
            ],
            "springs": self.spring_rows,
            "spring_balance": self.spring_balance,
            "verification": self.verification.to_dict(),
            "verification_before": self.verification_before.to_dict(),
            "reduction": self.reduction,
            "price": self.price.to_dict(),
            "element_conditions": self.element_conditions if symbolic else None,
            "envelopes": self.envelope_rows(),
            "envelope_growth": self.envelope_growth,
            "output": output,
        }

    def envelope_rows(self) -> list[dict] | None:
        """The envelopes used (``None`` with envelopes off), per link: source, shape, whether its
        constraints are exact, and the scale the original and the design need (``<= 1``: inside,
        from ``tr(J Q)`` of the pseudo-inertia; see :mod:`dynsimp.synthesis.envelopes`)."""
        if not self.envelopes:
            return None if self.envelopes is None else []
        from .envelopes import envelope_report

        return envelope_report(self.original, self.envelopes, self.modified)


def simplify(
    robot: Robot,
    goal: str | Goal,
    freedom: str = "redistribute",
    lock=(),
    best_effort: bool = False,
    configurations: int = 10_000,
    certify: bool = True,
    objective: str | None = None,
    max_added_mass: float | str | None = "auto",
    joints: str | None = None,
    elements: str | None = None,
    payload: Payload | str | None = None,
    envelopes: bool = True,
    envelope_margin: float = 0.0,
    envelope_overrides=None,
    max_joint_speed=None,
    max_joint_accel=None,
    keep: float = KEEP,
    density: float | None = DENSITY,
    redesign_whole: tuple[int, ...] = (),
    kinematics=None,
    fixes: bool | str = True,
    max_stiffness: float | None = None,
    spring_free_length: float = 0.0,
) -> SimplifyResult:
    """Make the GIM invariant / decoupled, or gravity balanced, by changing inertial data only.

    The conditions come from the linear structure of the GIM in the barycentric parameters
    (see :mod:`dynsimp.synthesis.requirements`); the design from a convex program with
    pseudo-inertia LMIs (:mod:`dynsimp.synthesis.program`); every claim from
    :func:`dynsimp.synthesis.verify.verify` over ``configurations`` random states.

    A goal the architecture rules out (:mod:`dynsimp.synthesis.structure`) is recognized from
    the kinematics first; with ``certify`` each such obstacle is then confirmed by the convex
    program on its own (a feasibility problem), and ``certified`` says whether that happened.
    ``objective``: see :func:`~dynsimp.synthesis.program.solve_design`.

    The limits (:mod:`dynsimp.synthesis.limits`): every changed link keeps the fraction ``keep``
    of its body; moved mass and counterweights are no denser than ``density`` (kg/m^3, ``None``:
    no cap); the design adds at most ``max_added_mass`` kg (``"auto"``: the arm's own moving
    mass; ``None``: no bound). A design that breaks one is never called feasible; when the goal
    is infeasible, ``limits.binding`` names the limits whose relaxation makes it feasible.

    ``joints`` (``"1-3"``) and ``elements`` (``"i11,i21,g2"``) make the goal partial
    (:class:`~dynsimp.synthesis.requirements.Goal`); with ``joints``, the links of the joints
    outside the block keep their data (they are the block's payload). ``payload``
    (:class:`~dynsimp.synthesis.payload.Payload`, ``"MASS@x,y,z"`` for a fixed tool or
    ``"LO..HI@x,y,z"`` for a range; see :mod:`dynsimp.synthesis.payload`).

    With ``envelopes`` (the default) every designed body, and every counterweight, stays inside
    its link's envelope (:func:`dynsimp.synthesis.envelopes.link_envelopes`: collision geometry,
    model file, or the default ellipsoid; ``envelope_margin`` metres larger;
    ``envelope_overrides`` maps a link number or name to an :class:`~dynsimp.model.Envelope`
    or ``None``). When the goal can be met only with mass outside them, the result is infeasible
    and ``envelope_growth`` says by how much each link's envelope would have to grow.

    ``max_joint_speed`` and ``max_joint_accel`` (one value, or one per joint) set the limits of
    the price's reference motion (:func:`dynsimp.synthesis.price.motion_limits`).

    ``kinematics`` (``"a2=0,alpha3=90deg"`` or ``(name, value)`` pairs) changes the kinematics
    first (:mod:`dynsimp.synthesis.kinematics`): the design is of the changed arm, the links the
    change alters are redesigned whole (``redesign_whole``, 0-based), and ``kinematics`` in the
    result says what changed and what it costs in workspace. With ``fixes`` an infeasible goal
    tries the smallest directed room per blocking link, the kinematic alternatives the
    conditions admit, the goal on the joint blocks the kinematics leaves possible, and (masses
    kept) the other freedoms (``"room"``: the room only; ``"inner"``: no blocks or kinematic
    alternatives; ``"first"``: those of ``"inner"``, in the same order, none sought once one is
    proved feasible (a joint block's confirmation takes that one); ``"probe"``: none, and an
    infeasible verdict is not explained), each proved by solving again (:mod:`dynsimp.synthesis.fixes`).

    ``freedom="springs"`` (or ``"springs+counterweights"``) balances gravity with zero-free-length
    springs (:mod:`dynsimp.synthesis.springs`): the goal must include ``balanced`` (whole, not
    partial); with ``balanced`` alone the links keep their inertial data (the springs do it all,
    with counterweights where springs cannot), with ``invariant``/``decoupled`` too mass is also
    redistributed (or counterweights added) for the GIM. ``max_stiffness`` (N/m) bounds each spring;
    ``spring_free_length`` (m) makes them real springs, put in after the design: the balance is then
    approximate, and ``spring_balance`` says by how much.
    """
    arguments = dict(locals())  # the call as given, for solving again with a kinematic change
    if fixes and (MEMO.get() is None or SOLVES.get() is None):
        # the fixes solve again, each a simplify of its own: the arm as given is verified once,
        # and a program asked twice (a limit relaxed, then a fix with it lifted) is solved once
        tokens = (MEMO.set(MEMO.get() if MEMO.get() is not None else {}),
                  SOLVES.set(SOLVES.get() if SOLVES.get() is not None else {}))
        try:
            return simplify(**arguments)
        finally:
            SOLVES.reset(tokens[1])
            MEMO.reset(tokens[0])
    reference_limits(robot, max_joint_speed, max_joint_accel)  # bad values fail before the work
    if kinematics:
        return _with_kinematics(arguments)
    goal = goal if isinstance(goal, Goal) else Goal.parse(goal, joints=joints, elements=elements)
    payload = Payload.parse(payload) if isinstance(payload, str) else payload
    named = freedom  # as asked; below, the mass freedom the program works with
    if freedom not in FREEDOMS and freedom not in SPRING_FREEDOMS:
        raise ValueError(f"unknown freedom {freedom!r}; use one of {', '.join((*FREEDOMS, *SPRING_FREEDOMS))}")
    if freedom in SPRING_FREEDOMS:
        from .springs import base_freedom, check_spring_options

        check_spring_options(robot, goal, max_stiffness, spring_free_length)
        freedom = base_freedom(freedom)
    if max_added_mass == "auto":
        max_added_mass = default_added_mass(robot) if freedom != "redistribute" else None
    limits = Limits(keep=keep, density=density, max_added_mass=max_added_mass, whole=tuple(redesign_whole))
    carried, carried_range = carried_bodies(robot, payload)
    # parts behind locked joints stay as they are when written: the program designs the rest
    parts = locked_parameters(robot)
    program = robot if parts is None else own_bodies(robot, parts)
    if parts is not None:
        carried = parts if carried is None else carried + parts
        carried_range = None if carried_range is None else carried_range + parts
    locked, partial = locks(robot, lock)
    goal.entries(robot.dof)  # joint numbers in range
    if goal.joints:  # the links outside the block keep their data: the block's payload
        locked = locked | frozenset(k for k in range(robot.dof) if k + 1 not in goal.joints)
    # "inertia": the largest of the diagonal elements the goal makes constant (all when none is)
    constant_diagonal = tuple(r - 1 for kind, r, c in goal.entries(robot.dof) if kind == "constant" and r == c)
    options = {"objective": objective, "inertia_joints": constant_diagonal or None,
               **limits.program_options(robot.dof)}
    options["carried"] = carried
    reqs = requirements(robot, goal)
    solved_reqs, mass_reqs = reqs, reqs  # what the program meets; what mass alone must meet
    spring_program = None
    if named in SPRING_FREEDOMS:
        from .springs import serial_program

        spring_program, solved_reqs = serial_program(robot, reqs, max_stiffness)
        mass_reqs = [r for r in reqs if r.kind != "balanced"]
        if not mass_reqs and named == "springs":  # gravity alone: the springs do it, the links keep their data
            locked = locked | frozenset(range(robot.dof))
    before = verify_carrying(robot, payload, configurations)
    met = before.meets(goal)
    found = [] if met else obstacles(robot, mass_reqs)
    if found and certify:  # each obstacle alone must be infeasible for the program too
        from .certify import confirm_infeasible  # the same program, built without cvxpy

        found = [(r, text) for r, text in found if confirm_infeasible(robot, r, freedom)]
    structural, certified = bool(found), bool(found) and certify
    kept_data = False  # the obstacles are of the data kept (locked links, kept masses), not the kinematics
    confirmed = "each obstacle confirmed infeasible by the convex program on its own"
    certificate = (
        f"recognized from the kinematics; {confirmed if certify else 'not certified (--no-certify)'}"
        if found
        else "the convex program has no realizable design"
    )
    if not found and not met and (locked or freedom == "redistribute"):  # kept data no design can offset
        fixed = _fixed_mask(robot.dof, locked, barycentric_parameters(robot)[:, 0], freedom)
        kept = [robot.links[k].name for k in sorted(locked)] or ["the masses"]
        found = kept_data_obstacles(robot, mass_reqs, fixed, kept)
        if found:
            structural, certified, kept_data = True, True, True
            certificate = "exact: the requirement's linear equations have no solution with the kept data"
    if payload is not None and not payload.fixed:  # what a range does, no design can undo (linearity: exact)
        carried = payload.mass * unit_point_mass(robot, payload.position).ravel()
        broken = [r for r in reqs if len(r.rows) and np.abs(r.rows @ carried).max() > RELATIVE_TOLERANCE]
        if broken:
            found = [(r, _payload_reason(r, payload)) for r in broken]
            met, structural, certified = False, True, True
            certificate = "exact: each element is linear in the payload mass, and the payload alone changes it"
    envs = None  # envelopes off; () on, but no design sought (reading meshes takes a while)
    if envelopes:
        from .envelopes import link_envelopes

        sought = not met and (not structural or best_effort)
        envs = link_envelopes(robot, envelope_margin, envelope_overrides) if sought else ()
    if spring_program is not None:  # each spring's moving end inside its link's envelope
        from dataclasses import replace as replaced

        spring_program = replaced(spring_program, envelopes=envs or None)
        options["springs"] = spring_program
    if met:  # nothing to do: keep every number as it is
        design = Design("already met", barycentric_parameters(robot), None, 0.0)
    elif structural:
        design = Design("structurally infeasible", None, None, float("inf"))
    else:
        design = None
        if spring_program is not None and named == "springs+counterweights" and not mass_reqs:
            # springs alone add no mass: when they balance the arm, that is the least added mass
            alone = locked | frozenset(range(robot.dof))
            # (solved as the springs freedom is: no counterweight can move, the program is the same)
            first = solve_design(program, solved_reqs, "redistribute", alone, partial=partial, envelopes=envs or None,
                                 **{**options, "objective": None})  # fmt: skip
            design, locked = (first, alone) if first.feasible else (None, locked)
        if design is None:
            design = solve_design(program, solved_reqs, freedom, locked, partial=partial, envelopes=envs or None,
                                  **options)  # fmt: skip
        certified = True
    reason, blamed = "", []
    infeasible = not design.feasible
    if design.status == OUTSIDE:  # a convex relaxation admits a design: no certificate of infeasibility
        certificate = "none: no counterweight box was found inside its envelope (a sufficient condition, not necessary)"
    growth = None
    lifted_fixes: list[dict] = []
    if structural:
        reason, blamed = "; ".join(dict.fromkeys(text for _, text in found)), [r.label for r, _ in found]
    if infeasible and not structural and limits.active(freedom):  # which limit binds: solve again without it
        def solvable(relaxed: Limits) -> bool:
            again = {**options, **relaxed.program_options(robot.dof), "objective": "feasibility"}
            return solve_design(program, solved_reqs, freedom, locked, partial=partial, envelopes=envs or None,
                                **again).feasible

        limits = binding_limits(solvable, limits, freedom)
        lifted_fixes = limit_fixes(limits)
    probe = fixes == "probe"  # a fix being tried: whether a design exists, and the binding limits
    # is it only the envelopes? the smallest growth that admits a design
    if infeasible and envs and not structural and not probe:
        grown = solve_design(program, solved_reqs, freedom, locked, partial=partial, envelopes=envs, growth=True,
                             **options)  # fmt: skip
        if grown.feasible and grown.growth is not None:
            growth = growth_report(robot, envs, grown.growth, freedom)
            reason = growth["reason"]
    if infeasible and not structural and growth is None and probe:
        reason = "infeasible (a fix tried: not explained)"
    elif infeasible and not structural and growth is None and spring_program is not None:
        reason = spring_program.infeasible_reason(freedom)
    elif infeasible and not structural and growth is None:
        reason, blamed = explain(robot, reqs, freedom, locked, partial)
        if locked or partial:
            names = [robot.links[k].name for k in sorted(locked)]
            names += [f"the {part} of {robot.links[k].name}" for k, part in partial]
            reason += f" (with {', '.join(names)} locked)"
    if infeasible and not structural and growth is None and not blamed and not probe and spring_program is None:
        # every requirement holds alone without the limits and envelopes (explain's programs drop
        # them): what the verdict rests on is the full program's own answer
        reason = _limits_reason(design.status, limits, freedom, bool(envs))
    elif infeasible and limits.binding:
        reason += binding_reason(limits)
    if infeasible and best_effort:
        design = solve_design(
            program, solved_reqs, freedom, locked, best_effort=True, partial=partial, envelopes=envs or None,
            **options, carried_range=carried_range,
        )
    if parts is not None and design.phi is not None and design.status != "already met":
        from dataclasses import replace as replaced

        design = replaced(design, phi=design.phi + parts)  # the link as written: its design and its parts
    modified = None
    if design.status == "already met":
        modified = robot
    elif design.phi is not None:
        modified = robot.with_inertials(design_inertials(robot, design.phi, locked, freedom, partial))
    spring_balance = None
    if spring_program is not None and modified is not None and design.springs is not None:
        from .springs import realize, serial_bodies

        added = realize(serial_bodies(robot, reach(robot)), spring_program.found, design.springs, spring_free_length)
        modified = modified.replace(springs=robot.springs + added)
    after = verify_carrying(modified, payload, configurations) if modified is not None else before
    feasible = not infeasible and after.meets(goal)
    if spring_program is not None and modified is not None and spring_free_length > 0:
        # real springs: the design is the zero-free-length one, put in with the free length; its
        # balance is judged as what it is, approximate (the zero-length design must be exact)
        from dataclasses import replace as replaced

        ideal = modified.replace(springs=tuple(replaced(sp, free_length=0.0) for sp in modified.springs))
        exact = verify_carrying(ideal, payload, configurations)
        feasible = not infeasible and exact.meets(goal)
        spring_balance = {"free_length": spring_free_length, "residual": after.max_gravity,
                          "relative": after.max_gravity / max(after.gravity_scale, 1e-300),
                          "zero_free_length_residual": exact.max_gravity}  # fmt: skip
    elif spring_program is not None and modified is not None:
        spring_balance = {"free_length": 0.0, "residual": after.max_gravity,
                          "relative": after.max_gravity / max(after.gravity_scale, 1e-300),
                          "zero_free_length_residual": after.max_gravity}  # fmt: skip
    payload_checks = []
    if payload is not None and modified is not None:
        for mu in payload.masses:
            check = verify(with_payload(modified, mu, payload.position), configurations)
            payload_checks.append({"mass": mu, "meets": check.meets(goal), **check.to_dict(),
                                   "targeted": _targeted(check, goal, robot.dof)})
        if not payload.fixed:  # a fixed tool's +-50% is a sensitivity, not a requirement
            feasible = feasible and all(c["meets"] for c in payload_checks)
    broken = []
    if modified is not None and design.status != "already met":
        phi0, phi = barycentric_parameters(robot), barycentric_parameters(modified)
        if parts is not None:  # the limits are of what was designed: the links less their parts
            phi0, phi = phi0 - parts, phi - parts
        designed = np.abs(phi - phi0).max(axis=1) > 1e-12 * np.abs(phi0).max(axis=1).clip(1e-300)
        broken = violations(phi0, phi, design.added, designed, envs or None, limits, reach(robot))
    if not infeasible and feasible and broken:
        feasible = False
        reason = "the design found breaks the limits: " + "; ".join(broken)
    elif not infeasible and not feasible:
        reason = "the design found did not pass the numerical verification (solver inaccuracy)"
    counterweights = realize_counterweights(design.added) if design.added is not None else []
    result = SimplifyResult(
        goal=goal,
        freedom=named,
        feasible=feasible,
        reason=reason,
        original=robot,
        modified=modified,
        changes=_changes(robot, modified) if modified is not None else [],
        counterweights=counterweights,
        verification=after,
        verification_before=before,
        blamed=blamed,
        best_effort=best_effort and infeasible,
        requirements=reqs,
        structural=structural,
        certified=certified,
        payload=payload,
        payload_checks=payload_checks,
        certificate=certificate if not feasible else "",
        envelopes=envs,
        envelope_growth=growth,
        motion_limits=(max_joint_speed, max_joint_accel),
        limits=limits,
        spring_balance=spring_balance,
    )

    def settled() -> bool:
        """With ``fixes="first"``: a fix is proved feasible already, so the later ones are not sought."""
        return fixes == "first" and any(fix["feasible"] for fix in result.fixes)

    if limits.binding and fixes and not probe:
        # each lifted limit is proved by the full program solved again without it, its design
        # verified (the feasibility program alone may admit a design the full solve cannot give)
        groups = [limits.binding] if limits.jointly else [(name,) for name in limits.binding]
        for names, fix in zip(groups, lifted_fixes, strict=True):
            if settled():
                break
            again = simplify(**{**arguments, **lifted(names), "fixes": "probe", "best_effort": False})
            tried = {"feasible": False, "reason": again.reason, "proof": ""}
            result.fixes.append({**fix, **({} if again.feasible else tried)})
    if not feasible and not structural and fixes and growth and design.status != "already met" and not settled():
        from .fixes import ROOM_LINKS, room_fixes

        # room where the envelopes are what blocks (the growth program found a design with them
        # grown): the links that need the most growth first
        blocking = [row["link"] - 1 for row in growth["links"]][:ROOM_LINKS]

        def admits(trial) -> bool:
            again = {**options, "objective": "feasibility"}
            found = solve_design(program, solved_reqs, freedom, locked, partial=partial, envelopes=trial, **again)
            return found.feasible

        def confirm(k: int, envelope) -> SimplifyResult:
            overrides = {**dict(envelope_overrides or {}), k + 1: envelope}
            again = {"envelope_overrides": overrides, "fixes": False, "best_effort": False, "envelopes": True}
            return simplify(**{**arguments, **again})

        result.fixes.extend(room_fixes(robot, envs, blocking, admits, confirm))
    kinematic_obstacles = structural and (payload is None or payload.fixed) and not goal.elements
    if not feasible and kinematic_obstacles and fixes is True and design.status != "already met":
        from dataclasses import replace as replaced

        from .envelopes import resolve_link
        from .fixes import block_fixes

        def on_block(text: str) -> SimplifyResult:
            block = replaced(goal, joints=tuple(Goal.parse("invariant", joints=text).joints))
            # the block's own fixes too (room, freedom, limits), not blocks again; verified on at
            # most 2,000 states (the verdict with the fix applied has the full count)
            states = min(configurations, BLOCK_CONFIGURATIONS)
            # with the masses kept, whether a design exists is the question (one solve; the nearest
            # one, re-linearized up to four times, is what the user gets with the fix applied)
            aim = "feasibility" if freedom == "redistribute" and objective in (None, "nearest") else objective
            # the links outside the block keep their data: their envelopes (meshes) are not needed
            inside = set(block.joints)
            given = dict(envelope_overrides or {})
            named = {resolve_link(robot, str(key)) for key in given}
            skipped = {k + 1: None for k in range(robot.dof) if k + 1 not in inside and k not in named}
            # (the block's first feasible fix is all block_fixes takes: "first" stops there)
            return simplify(**{**arguments, "goal": block, "joints": None, "fixes": "first", "best_effort": False,
                               "configurations": states, "objective": aim,
                               "envelope_overrides": {**given, **skipped}})

        result.fixes.extend(block_fixes(goal.joints or tuple(range(1, robot.dof + 1)), [r for r, _ in found],
                                        on_block))
    # with the masses kept, counterweights that do not fit (a box with the goal's inertia, inside
    # its envelope), or a free design held by the structure it keeps: another freedom may do it
    if not feasible and freedom in ("redistribute", "counterweights", "free") and (kept_data or not structural) \
            and fixes in (True, "inner", "first") and design.status != "already met" and not settled():
        from .fixes import freedom_fixes

        def with_freedom(other: str, names: tuple[str, ...]) -> SimplifyResult:
            """The design the user gets with ``--freedom other`` and the limits ``names`` lifted."""
            return simplify(**{**arguments, "freedom": other, "best_effort": False, **lifted(names), "fixes": "probe"})

        def exists(other: str, names: tuple[str, ...]) -> tuple[bool, tuple[str, ...]]:
            """Whether the program has a design with ``--freedom other`` (the limits ``names``
            lifted), and if not, the limits that bind: feasibility solves only, of the program
            ``with_freedom``'s simplify would solve (same requirements, locks, envelopes)."""
            mass = arguments["max_added_mass"]
            mass = default_added_mass(robot) if mass == "auto" else mass
            theirs = Limits(keep=keep, density=density, max_added_mass=mass, whole=tuple(redesign_whole))
            theirs = Limits(**{**theirs.program_options(), **lifted(names)}, whole=theirs.whole)

            def solvable(limited: Limits) -> bool:
                again = {**options, **limited.program_options(robot.dof), "objective": "feasibility"}
                return solve_design(program, solved_reqs, other, locked, partial=partial, envelopes=envs or None,
                                    **again).feasible

            if solvable(theirs):
                return True, ()
            if names or not theirs.active(other):
                return False, ()
            return False, binding_limits(solvable, theirs, other).binding

        # the cheap probes stand for simplify's own program only without springs (a spring
        # freedom's requirements and locks are not the other freedom's)
        result.fixes.extend(freedom_fixes(freedom, with_freedom, exists if spring_program is None else None,
                                          first=fixes == "first"))
    if not feasible and not structural and fixes is True and not goal.partial and payload is None:
        from .fixes import kinematic_fixes

        # the result's own (sympy: only when fixes are sought): its conditions then come from the
        # same derivation
        options_now = result._alternatives

        def solve(changes):
            return simplify(**{**arguments, "kinematics": changes, "fixes": "room", "best_effort": False})

        result.fixes.extend(kinematic_fixes(robot, options_now, solve))
    return result


def counterweight_bodies(robot: Robot, counterweights) -> tuple:
    """The ``extra_bodies`` of :func:`dynsimp.io.urdf.to_urdf` for ``counterweights``: one body
    per counterweight, its frame at its mass centre along its box's axes (principal inertia)."""
    from ..model import rpy_matrix

    bodies = []
    for cw in counterweights:
        R = rpy_matrix(cw.rpy)
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = R, cw.position
        principal = R.T @ cw.inertial.tensor @ R
        name = f"{robot.links[cw.link - 1].name}_counterweight"
        bodies.append((cw.link, name, Inertial.from_tensor(cw.mass, (0.0, 0.0, 0.0), principal), pose, cw.size))
    return tuple(bodies)


def _with_kinematics(arguments: dict) -> SimplifyResult:
    """:func:`simplify` of the arm with its kinematics changed (``arguments["kinematics"]``)."""
    from dataclasses import replace

    from .kinematics import apply_kinematics, describe_change, parse_kinematics, workspace

    robot, given = arguments["robot"], arguments["kinematics"]
    changes = parse_kinematics(given) if isinstance(given, str) else tuple((str(n), float(v)) for n, v in given)
    changed, altered = apply_kinematics(robot, changes)
    whole = tuple(sorted(set(arguments["redesign_whole"]) | set(altered)))
    result = simplify(**{**arguments, "robot": changed, "kinematics": None, "redesign_whole": whole})
    before, after = workspace(robot), workspace(changed)
    info = {
        "changes": [{"parameter": name, "value": value} for name, value in changes],
        "said": describe_change(changes),
        "redesigned_whole": [k + 1 for k in altered],
        "reach": [before["reach"], after["reach"]],
        "workspace_volume": [before["volume"], after["volume"]],
    }
    return replace(result, kinematics=info)


#: States a joint-block fix is verified on (a kinematic verdict stays within twice its time)
BLOCK_CONFIGURATIONS = 2_000

#: what each limit is, in the verdict's words
LIMIT_WORDS = {"keep": "the structure kept (--keep)", "density": "the density (--density)",
               "max_added_mass": "the added-mass bound (--max-added-mass)"}


def _limits_reason(status: str, limits: Limits, freedom: str, envelopes: bool) -> str:
    """Why a goal every requirement of which holds alone (without the limits) is infeasible: the
    binding limits when relaxing them proves it; else what the solver certified."""
    if limits.binding:
        names = [LIMIT_WORDS[name] for name in limits.binding]
        together = " together" if limits.jointly else ""
        return (f"no design meets the goal within {' and '.join(names)}{together}: the convex program is "
                f"infeasible with {'them' if len(names) > 1 else 'it'} and has a design without "
                f"{'them' if len(names) > 1 else 'it'} (solved again)")
    within = [LIMIT_WORDS[name] for name in limits.active(freedom)] + (["the envelopes"] if envelopes else [])
    if status == OUTSIDE:
        return ("no design found with every counterweight's box inside its envelope, within " +
                ", ".join(within) + " (the corner condition is sufficient, not necessary: docs/synthesis.md)")
    if status in ("infeasible", "infeasible_inaccurate"):
        return ("no design meets the goal within " + ", ".join(within or ["the realizability of the bodies"]) +
                " (the solver's certificate of infeasibility); each requirement alone, without them, has one")
    return f"the solver could not decide (status {status!r}: numerical difficulty, not a certificate)"


def _targeted(check: Verification, goal: Goal, n: int) -> dict[str, float]:
    """What the goal asks of each of its elements, measured: the spread of a constant ``i_rc``,
    the largest ``|i_rc|`` of a zero one, the largest ``|g_r|`` (the sensitivity of a fixed tool)."""
    out = {}
    for kind, row, col in goal.entries(n):
        if kind == "constant":
            out[f"spread i_{row}{col}"] = float(check.element_spread[row - 1, col - 1])
        elif kind == "zero":
            out[f"max |i_{row}{col}|"] = float(check.element_max[row - 1, col - 1])
        else:
            out[f"max |g_{row}|"] = float(check.gravity_max[row - 1])
    return out


def _payload_reason(requirement: Requirement, payload: Payload) -> str:
    return (
        f"the payload itself breaks {requirement.label}: its contribution is linear in its mass, so no design of the "
        f"links cancels it for every payload mass from 0 to {payload.mass:g} kg"
    )


def _changes(original: Robot, modified: Robot) -> list[dict]:
    """Every inertial number that moved by more than the tolerance (1-based links)."""
    scales = parameter_scales(original)[0]
    rows = []
    for k, (a, b) in enumerate(zip(original.links, modified.links, strict=True), start=1):
        ia, ib = a.inertial, b.inertial
        fields = [("mass", ia.mass, ib.mass, scales[0])]
        fields += [(f"com.{ax}", ia.com[i], ib.com[i], scales[1] / scales[0]) for i, ax in enumerate("xyz")]
        fields += [(f"inertia.{key}", ia.inertia[i], ib.inertia[i], scales[4]) for i, key in enumerate(INERTIA_KEYS)]
        for name, old, new, unit in fields:
            if abs(new - old) > RELATIVE_TOLERANCE * 1e3 * unit:
                rows.append({"link": k, "name": a.name, "parameter": name, "from": float(old), "to": float(new)})
    return rows


