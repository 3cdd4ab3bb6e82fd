"""Simplification synthesis: what the parameters must satisfy for an invariant, decoupled or
balanced arm, the nearest realizable design that does it, and its numerical verification.

Example:
    >>> import dynsimp
    >>> result = dynsimp.simplify(dynsimp.models.planar2r(), "invariant")
    >>> result.feasible, result.verification.configurations
    (True, 10000)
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
from .conditions import element_conditions, goal_alternatives, goal_conditions
from .design import Counterweight, design_inertials, growth_report, locks, realize_counterweights
from .explain import explain
from .payload import Payload, unit_point_mass, with_payload
from .price import Price, design_price
from .program import FREEDOMS, Design, _fixed_mask, solve_design
from .requirements import Goal, Requirement, parameter_scales, requirements
from .structure import kept_data_obstacles, obstacles
from .verify import Verification, verify

__all__ = ["FREEDOMS", "Goal", "Price", "SimplifyResult", "simplify"]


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
    #: the verification of the design at payload masses 0, mass/2 and mass
    payload_checks: list[dict] = field(default_factory=list)

    @cached_property
    def element_conditions(self) -> dict[str, list[dict]]:
        """Per constrained element, its exact symbolic conditions (computed on first use: the
        symbolic work takes tens of seconds on a 6-joint arm)."""
        return {label: [c.to_dict() for c in conds] for label, conds in self._per_element.items()}

    @cached_property
    def conditions(self) -> list[dict]:
        """An independent set of exact conditions for the whole goal (computed on first use)."""
        return [c.to_dict() for c in goal_conditions(self.original, self.goal, self._per_element)]

    @cached_property
    def alternatives(self) -> list[list[dict]]:
        """Alternative ways to meet the conditions, kinematics symbolic (computed on first use)."""
        return [[c.to_dict() for c in option] for option in goal_alternatives(self.original, self.goal)]

    @cached_property
    def _per_element(self):
        return element_conditions(self.original, self.goal)
    envelopes: tuple | None = field(default=None, repr=False)  # per link Envelope | None; None: off
    envelope_growth: dict | None = None  # when only bigger envelopes admit the goal (see simplify)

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

    @cached_property
    def price(self) -> Price:
        """What the design costs against the original (:mod:`dynsimp.synthesis.price`),
        measured once on first use; its ``after`` figures are ``None`` without a design."""
        return design_price(self.original, self.modified, self.added_mass, self.verification.configurations)

    def save(self, path, overwrite: bool = False) -> None:
        """Write the modified design to a ``.urdf`` or ``.yaml`` file.

        A URDF read from a file is written back into that document: every link and joint kept,
        only the changed inertial data replaced, and each counterweight added as a point-mass
        link on a fixed joint (``<link>_counterweight<i>``). A model file has one body per joint,
        so there the counterweights are folded into their links' data.
        """
        from pathlib import Path

        from ..io import save
        from ..io.urdf import to_urdf

        if self.modified is None:
            raise ValueError("there is no design to write: the goal is infeasible (try best_effort=True)")
        path = Path(path)
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path} exists; pass overwrite=True (CLI: --force) to replace it")
        if path.suffix.lower() != ".urdf" or not self.counterweights:
            save(self._with_envelopes(path), path, overwrite=True)
            return
        extra = []
        for i, cw in enumerate(self.counterweights, start=1):
            name = f"{self.original.links[cw.link - 1].name}_counterweight{i}"
            extra.append((cw.link, name, Inertial(cw.mass, cw.position, (0.0,) * 6)))
        path.write_text(to_urdf(self.original, extra_bodies=tuple(extra)))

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

    def to_dict(self, output: str | None = None) -> dict:
        """The ``dynsimp simplify --json`` object. When the kinematics rules the goal out
        (``structural``), the symbolic conditions are not computed (they cannot be met, and
        they take tens of seconds on a 6-joint arm): ``conditions``, ``alternatives`` and
        ``element_conditions`` are then ``null``; the attributes still compute them."""
        symbolic = not self.structural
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
            "conditions": self.conditions if symbolic else None,
            "alternatives": self.alternatives if symbolic else None,
            "changes": self.changes,
            "added_mass": self.added_mass,
            "counterweights": [
                {"link": c.link, "mass": c.mass, "position": list(c.position)} for c in self.counterweights
            ],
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
    max_added_mass: float | None = None,
    joints: str | None = None,
    elements: str | None = None,
    payload: Payload | str | None = None,
    envelopes: bool = True,
    envelope_margin: float = 0.0,
    envelope_overrides=None,
) -> SimplifyResult:
    """Make the GIM invariant / decoupled, or gravity balanced, by changing inertial data only.

    The conditions come from the linear structure of the GIM in the barycentric parameters
    (see :mod:`dynsimp.synthesis.requirements`); the design from a convex program with
    pseudo-inertia LMIs (:mod:`dynsimp.synthesis.program`); every claim from
    :func:`dynsimp.synthesis.verify.verify` over ``configurations`` random states.

    A goal the architecture rules out (:mod:`dynsimp.synthesis.structure`) is recognized from
    the kinematics first; with ``certify`` each such obstacle is then confirmed by the convex
    program on its own (a feasibility problem), and ``certified`` says whether that happened.
    ``objective`` and ``max_added_mass``: see :func:`~dynsimp.synthesis.program.solve_design`.

    ``joints`` (``"1-3"``) and ``elements`` (``"i11,i21,g2"``) make the goal partial
    (:class:`~dynsimp.synthesis.requirements.Goal`); with ``joints``, the links of the joints
    outside the block keep their data (they are the block's payload). ``payload``
    (:class:`~dynsimp.synthesis.payload.Payload` or ``"MASS@x,y,z"``): the goal must hold for
    every payload mass from 0 to its mass (see :mod:`dynsimp.synthesis.payload`).

    With ``envelopes`` (the default) every designed body, and every counterweight, stays inside
    its link's envelope (:func:`dynsimp.synthesis.envelopes.link_envelopes`: collision geometry,
    model file, or the default ellipsoid; ``envelope_margin`` metres larger;
    ``envelope_overrides`` maps a link number or name to an :class:`~dynsimp.model.Envelope`
    or ``None``). When the goal can be met only with mass outside them, the result is infeasible
    and ``envelope_growth`` says by how much each link's envelope would have to grow.
    """
    goal = goal if isinstance(goal, Goal) else Goal.parse(goal, joints=joints, elements=elements)
    payload = Payload.parse(payload) if isinstance(payload, str) else payload
    if freedom not in FREEDOMS:
        raise ValueError(f"unknown freedom {freedom!r}; use one of {', '.join(FREEDOMS)}")
    locked, partial = locks(robot, lock)
    goal.entries(robot.dof)  # joint numbers in range
    if goal.joints:  # the links outside the block keep their data: the block's payload
        locked = locked | frozenset(k for k in range(robot.dof) if k + 1 not in goal.joints)
    # "inertia": the largest of the diagonal elements the goal makes constant (all when none is)
    constant_diagonal = tuple(r - 1 for kind, r, c in goal.entries(robot.dof) if kind == "constant" and r == c)
    options = {"objective": objective, "max_added_mass": max_added_mass, "inertia_joints": constant_diagonal or None}
    reqs = requirements(robot, goal)
    before = verify(robot, configurations)
    met = before.meets(goal)
    found = [] if met else obstacles(robot, reqs)
    if found and certify:  # each obstacle alone must be infeasible for the program too
        found = [
            (r, text)
            for r, text in found
            if not solve_design(robot, [r], freedom, objective="feasibility").feasible
        ]
    structural, certified = bool(found), bool(found) and certify
    confirmed = "each obstacle confirmed infeasible by the convex program on its own"
    certificate = (
        f"recognized from the kinematics; {confirmed if certify else 'not certified (--no-certify)'}"
        if found
        else "the convex program has no realizable design"
    )
    if not found and not met and (locked or freedom == "redistribute"):  # kept data no design can offset
        fixed = _fixed_mask(robot.dof, locked, barycentric_parameters(robot)[:, 0], freedom)
        kept = [robot.links[k].name for k in sorted(locked)] or ["the masses"]
        found = kept_data_obstacles(robot, reqs, fixed, kept)
        if found:
            structural, certified = True, True
            certificate = "exact: the requirement's linear equations have no solution with the kept data"
    if payload is not None:  # what the payload itself does, no design can undo (linearity: exact)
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
    if met:  # nothing to do: keep every number as it is
        design = Design("already met", barycentric_parameters(robot), None, 0.0)
    elif structural:
        design = Design("structurally infeasible", None, None, float("inf"))
    else:
        design = solve_design(robot, reqs, freedom, locked, partial=partial, envelopes=envs or None, **options)
        certified = True
    reason, blamed = "", []
    infeasible = not design.feasible
    growth = None
    if structural:
        reason, blamed = "; ".join(dict.fromkeys(text for _, text in found)), [r.label for r, _ in found]
    elif infeasible and envs:  # is it only the envelopes? the smallest growth that admits a design
        grown = solve_design(robot, reqs, freedom, locked, partial=partial, envelopes=envs, growth=True, **options)
        if grown.feasible and grown.growth is not None:
            growth = growth_report(robot, envs, grown.growth, freedom)
            reason = growth["reason"]
    if infeasible and not structural and growth is None:
        reason, blamed = explain(robot, reqs, freedom, locked, partial)
        if locked or partial:
            names = [robot.links[k].name for k in sorted(locked)]
            names += [f"the {part} of {robot.links[k].name}" for k, part in partial]
            reason += f" (with {', '.join(names)} locked)"
    if infeasible and best_effort:
        design = solve_design(
            robot, reqs, freedom, locked, best_effort=True, partial=partial, envelopes=envs or None, **options
        )
    modified = None
    if design.status == "already met":
        modified = robot
    elif design.phi is not None:
        modified = robot.with_inertials(design_inertials(robot, design.phi, locked, freedom, partial))
    after = verify(modified, configurations) if modified is not None else before
    feasible = not infeasible and after.meets(goal)
    payload_checks = []
    if payload is not None and modified is not None:
        for mu in (0.0, payload.mass / 2, payload.mass):
            check = verify(with_payload(modified, mu, payload.position), configurations)
            payload_checks.append({"mass": mu, "meets": check.meets(goal), **check.to_dict()})
        feasible = feasible and all(c["meets"] for c in payload_checks)
    if not infeasible and not feasible:
        reason = "the design found did not pass the numerical verification (solver inaccuracy)"
    counterweights = realize_counterweights(design.added) if design.added is not None else []
    return SimplifyResult(
        goal=goal,
        freedom=freedom,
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
    )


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


