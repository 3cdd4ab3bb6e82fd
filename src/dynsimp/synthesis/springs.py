"""Springs as a design freedom: gravity balanced by zero-free-length springs, as a convex program.

A zero-free-length spring of stiffness ``k`` from a fixed point ``a`` of body ``A`` (the base or a
link) to a point ``r`` of link ``B`` (``r`` in ``B``'s link frame) stores

    V_s = k/2 |x_a - o_B - R_B r|^2 = k/2 |x_a - o_B|^2 - (k r) . R_B^T (x_a - o_B) + k/2 |r|^2,

with ``x_a`` the world position of ``a`` and ``(o_B, R_B)`` the pose of ``B``. The last term does
not depend on the configuration, so up to a constant ``V_s`` is *linear* in ``(k, w = k r)``, as
gravity's ``V_g = -g . sum_B (m_B o_B + R_B h_B)`` is linear in the barycentric parameters
``(m, h = m c)``. "Gravity plus springs store the same energy in every configuration" is then a
set of linear equations in the links' parameters and the springs' ``(k, w)``, sampled over
configurations (an analytic identity on an open set of them holds everywhere): the requirement
:func:`energy_requirement` adds to the serial program (:func:`dynsimp.synthesis.program.solve_design`),
with ``0 <= k <= max_stiffness`` and ``r = w / k`` inside link ``B``'s envelope, the perspective of a
convex set (``|F (w - k c)| <= k`` for each quadric ``1 - (r - c)^T F^T F (r - c) >= 0``), plus
``|w| <= k L`` (``L`` the arm's reach).

Which ends are tried (:func:`candidates`): for each moving link ``B``, springs from

- its parent body ``A`` (for a link of a serial chain: the previous link), at the point of
  ``B``'s joint and at ``SPRING_ARM`` times the reach above it (up: against gravity at the
  reference configuration, across the joint's axis: the classical balancer above a shoulder);
- the fixed base, at the point of the deepest joint on ``B``'s path whose point never moves (the
  shoulder of an arm on a yawing column) and at the same distance above it.

A spring whose fixed end is on the joint point stores ``k/2 |r - c|^2`` relative to that joint
plus terms in the joints above: the program uses such springs to cancel what the distance
between two links' points does to the energy. Springs between the same two bodies with the
same moving end (or the same fixed end) are one spring (their energy is the same function):
:func:`realize` merges them.

Left out: ends on other bodies (a grandparent, a sibling: the program can still combine
several springs, and a parallelogram gives the same as a spring to a grandparent on arms built
with one), fixed ends anywhere else on the parent (its envelope is not consulted), real springs
in the design itself (a free length makes the energy non-quadratic: the design is made with
zero free length and then the free length is put in, the balance becoming approximate; the
verification measures how far), and springs on a goal that names single elements or joints
(the energy is the whole arm's).

Example:
    >>> import dynsimp
    >>> result = dynsimp.simplify(dynsimp.models.saha3(), "balanced", freedom="springs", configurations=500)
    >>> result.feasible, result.added_mass, len(result.modified.springs) > 0
    (True, 0.0, True)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model import Robot, Spring
from .requirements import Requirement, row_space

#: The freedoms with springs, and the mass freedom each adds the springs to.
SPRING_FREEDOMS = {"springs": "redistribute", "springs+counterweights": "counterweights"}

#: Distance of a spring's fixed end from its joint, as a fraction of the arm's reach.
SPRING_ARM = 0.25

#: A spring this much softer than the stiffest (relative) is none.
NEGLIGIBLE = 1e-5

#: Weight of the springs' total stiffness (natural units) in the program's objective: a tie-break
#: that picks the softest springs among designs otherwise equal.
STIFFNESS_WEIGHT = 1e-6


def base_freedom(freedom: str) -> str:
    """The mass freedom under ``freedom`` (``springs`` -> ``redistribute``).

    Example:
        >>> base_freedom("springs+counterweights"), base_freedom("free")
        ('counterweights', 'free')
    """
    return SPRING_FREEDOMS.get(freedom, freedom)


@dataclass(frozen=True)
class Bodies:
    """What the spring synthesis needs of an arm: its links (names, parents, joint placements in
    the parent's frame) and a way to pose them. ``poses(Q)`` gives ``(N, n + 1, 4, 4)``: index 0
    the base, ``k + 1`` link ``k``'s frame (the frame its inertial data and springs use)."""

    names: tuple[str, ...]
    base_name: str
    parents: tuple[int, ...]
    joint_points: np.ndarray  # (n, 3) joint k's point, parent frame
    joint_axes: np.ndarray  # (n, 3) unit, parent frame
    poses: Callable[[np.ndarray], np.ndarray]
    reference: np.ndarray
    gravity: np.ndarray
    length: float

    def ancestors(self, k: int) -> list[int]:
        """Links on the path from the base to link ``k`` (itself included), base side first."""
        path = []
        while k >= 0:
            path.append(k)
            k = self.parents[k]
        return path[::-1]


def serial_bodies(robot: Robot, length: float) -> Bodies:
    """:class:`Bodies` of a serial arm (poses by :func:`dynsimp.core.springs.link_frames`).

    Example:
        >>> from dynsimp import models
        >>> bodies = serial_bodies(models.planar2r(), 1.0)
        >>> bodies.parents, bodies.poses(np.zeros((3, 2))).shape
        ((-1, 0), (3, 3, 4, 4))
    """
    from ..core.springs import link_frames

    pre = [p for p, _, _ in robot.placements]
    return Bodies(
        robot.link_names, robot.base_link, tuple(range(-1, robot.dof - 1)),
        np.array([p[:3, 3] for p in pre]),
        np.array([p[:3, :3] @ (a / np.linalg.norm(a)) for p, (_, a, _) in zip(pre, robot.placements, strict=True)]),
        lambda Q: link_frames(robot, np.atleast_2d(Q))[0],
        np.zeros(robot.dof), np.asarray(robot.gravity, dtype=float), float(length),
    )  # fmt: skip


def tree_bodies(robot, length: float) -> Bodies:
    """:class:`Bodies` of a closed-loop arm's tree (configurations: full tree states, assembled).

    Example:
        >>> from dynsimp import models
        >>> bodies = tree_bodies(models.palletizer(), 3.0)
        >>> bodies.parents
        (-1, 0, 1, 0, 3)
    """
    tree = robot.tree

    def poses(Q):
        kin = tree.kinematics(np.atleast_2d(Q))
        return np.stack([kin.pose(k) for k in range(-1, tree.dof)], axis=1)

    placements = tree.placements
    return Bodies(
        tree.link_names, tree.base_link, tuple(int(p) for p in tree.parents),
        np.array([pre[:3, 3] for pre, _, _ in placements]),
        np.array([pre[:3, :3] @ (a / np.linalg.norm(a)) for pre, a, _ in placements]),
        poses, np.asarray(robot.reference, dtype=float), np.asarray(tree.gravity, dtype=float), float(length),
    )  # fmt: skip


@dataclass(frozen=True)
class Candidate:
    """A spring the program may use: its fixed end at ``point`` of body ``fixed`` (``-1``: the
    base; its frame), its other end anywhere in link ``moving``'s envelope (0-based links)."""

    fixed: int
    point: tuple[float, float, float]
    moving: int


def _offsets(axis: np.ndarray, up: np.ndarray) -> list[np.ndarray]:
    """Where a fixed end goes from its joint's point: the point itself, and up across the axis."""
    u = up - (up @ axis) * axis
    if np.linalg.norm(u) < 1e-9:  # a vertical axis: any direction across it will do
        u = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    return [np.zeros(3), u / np.linalg.norm(u)]


def candidates(bodies: Bodies, Q: np.ndarray) -> list[Candidate]:
    """The springs the program may use (see the module docstring), ``Q``: sampled configurations
    that show which joint points never move.

    Example:
        >>> from dynsimp import models
        >>> arm = models.planar2r()
        >>> found = candidates(serial_bodies(arm, 1.0), np.random.default_rng(0).uniform(-3, 3, (20, 2)))
        >>> len(found), sorted({c.fixed for c in found})   # 2 from the base to each link, 2 from link 1 to link 2
        (6, [-1, 0])
    """
    n = len(bodies.names)
    poses = bodies.poses(np.vstack([bodies.reference, Q]))
    at_reference = poses[0]
    g = np.linalg.norm(bodies.gravity)
    up_world = -bodies.gravity / g if g > 0 else np.array([0.0, 0.0, 1.0])
    arm = SPRING_ARM * bodies.length
    # joint k's point in the world over the samples: fixed when it never moves
    world = np.array(
        [poses[:, bodies.parents[k] + 1, :3, :3] @ bodies.joint_points[k] + poses[:, bodies.parents[k] + 1, :3, 3]
         for k in range(n)]
    )  # fmt: skip
    still = [float(np.ptp(world[k], axis=0).max()) <= 1e-9 * bodies.length for k in range(n)]
    out: list[Candidate] = []
    for k in range(n):
        parent = bodies.parents[k]
        sources = []
        fixed_joints = [j for j in bodies.ancestors(k) if still[j]]
        if fixed_joints:  # from the base, at the deepest joint point that never moves
            j = fixed_joints[-1]
            R0 = at_reference[0, :3, :3]
            base_point = R0.T @ (world[j, 0] - at_reference[0, :3, 3])
            axis = R0.T @ at_reference[bodies.parents[j] + 1, :3, :3] @ bodies.joint_axes[j]
            sources.append((-1, base_point, axis, R0.T @ up_world))
        if parent >= 0:  # from the parent, at this joint's point
            Rp = at_reference[parent + 1, :3, :3]
            sources.append((parent, bodies.joint_points[k], bodies.joint_axes[k], Rp.T @ up_world))
        for body, point, axis, up in sources:
            for d in _offsets(axis / np.linalg.norm(axis), up):
                out.append(Candidate(body, tuple(float(v) for v in point + arm * d), k))
    return out


def energy_columns(bodies: Bodies, found: list[Candidate], Q: np.ndarray) -> np.ndarray:
    """``(N, 10 n + 4 s)``: the potential energy's coefficients (J) at each configuration, per
    link ``(m, h_x, h_y, h_z, 0 * 6)`` for gravity and per candidate spring ``(k, w_x, w_y, w_z)``,
    up to a constant (see the module docstring).

    Example:
        >>> from dynsimp import models
        >>> arm = models.planar2r()
        >>> bodies = serial_bodies(arm, 1.0)
        >>> E = energy_columns(bodies, [], np.zeros((1, 2)))
        >>> phi = np.concatenate([[lk.inertial.mass, *np.multiply(lk.inertial.mass, lk.inertial.com), *[0.0] * 6]
        ...                       for lk in arm.links])
        >>> from dynsimp.core.dynamics import potential_energy
        >>> bool(np.isclose(E[0] @ phi, potential_energy(arm, [0.0, 0.0])))
        True
    """
    n = len(bodies.names)
    P = bodies.poses(Q)
    N = len(P)
    out = np.zeros((N, 10 * n + 4 * len(found)))
    g = bodies.gravity
    for k in range(n):
        o, R = P[:, k + 1, :3, 3], P[:, k + 1, :3, :3]
        out[:, 10 * k] = -(o @ g)
        out[:, 10 * k + 1 : 10 * k + 4] = -np.einsum("nij,i->nj", R, g)
    for s, c in enumerate(found):
        A = P[:, c.fixed + 1]
        xa = A[:, :3, :3] @ np.asarray(c.point) + A[:, :3, 3]
        o, R = P[:, c.moving + 1, :3, 3], P[:, c.moving + 1, :3, :3]
        d = xa - o
        out[:, 10 * n + 4 * s] = 0.5 * np.einsum("ni,ni->n", d, d)
        out[:, 10 * n + 4 * s + 1 : 10 * n + 4 * s + 4] = -np.einsum("nij,ni->nj", R, d)
    return out


def spring_scales(found: list[Candidate], weight: float, length: float) -> np.ndarray:
    """Natural sizes of each candidate's ``(k, w)``: ``weight / L`` (N/m) and ``weight`` (N),
    ``weight`` a link's natural weight (N)."""
    return np.tile([weight / length, weight, weight, weight], len(found))


def energy_requirement(
    bodies: Bodies, found: list[Candidate], Q: np.ndarray, scales: np.ndarray, scale: float
) -> Requirement:
    """"The potential energy is the same at every configuration of ``Q`` as at its first", as
    orthonormal rows on ``(phi, k, w)`` (``scales``: natural sizes of all of them; ``scale``: the
    energy's, J)."""
    E = energy_columns(bodies, found, Q)
    return Requirement("energy", 0, 0, row_space((E[1:] - E[0]) * scales, scale, scales), scale)


@dataclass(frozen=True)
class SpringProgram:
    """The spring part of the convex program: candidates, their natural scales, the envelope of
    each candidate's moving link (``None``: only ``|r| <= length``), the stiffness bound."""

    found: tuple[Candidate, ...]
    scales: np.ndarray
    envelopes: tuple
    length: float
    max_stiffness: float | None = None

    @property
    def size(self) -> int:
        return 4 * len(self.found)

    def constraints(self, z, cp) -> list:
        """``0 <= k <= max``, ``|w| <= k L``, ``r = w / k`` inside the envelope (perspective)."""
        from .envelopes import quadrics

        out = []
        for s, c in enumerate(self.found):
            k = z[4 * s] * self.scales[4 * s]
            w = z[4 * s + 1 : 4 * s + 4] * self.scales[4 * s + 1]
            out += [k >= 0, cp.norm(w / self.length) <= k]
            if self.max_stiffness is not None:
                out.append(k <= self.max_stiffness)
            envelope = self.envelopes[c.moving] if self.envelopes is not None else None
            for Q, _ in quadrics(envelope) if envelope is not None else []:
                A = -Q[:3, :3]
                value, vectors = np.linalg.eigh(0.5 * (A + A.T))
                F = (np.sqrt(np.clip(value, 0.0, None))[:, None] * vectors.T) * self.length
                centre = np.linalg.pinv(A) @ Q[:3, 3]
                out.append(cp.norm(F @ (w - k * centre) / self.length) <= k)
        return out

    def cost(self, z, cp, weights=None):
        """The softest springs: ``STIFFNESS_WEIGHT`` times the total stiffness (natural units),
        each spring's weighted by ``weights`` when given (the reweighting that makes few springs)."""
        if weights is None:
            return STIFFNESS_WEIGHT * cp.sum(z[0::4])
        return STIFFNESS_WEIGHT * (np.asarray(weights) @ z[0::4])

    def infeasible_reason(self, freedom: str) -> str:
        """Why the program found nothing, in words."""
        bound = f", each at most {self.max_stiffness:g} N/m" if self.max_stiffness is not None else ""
        masses = "counterweights" if freedom == "counterweights" else "mass redistribution"
        return (
            f"no zero-free-length springs among the {len(self.found)} candidates (fixed ends on the base or the "
            f"parent link, moving ends inside the links' envelopes{bound}), with {masses} where the goal needs it, "
            "keep the potential energy constant (the convex program is infeasible)"
        )

    def used(self, z: np.ndarray) -> np.ndarray:
        """Per candidate, whether the program gave it a stiffness that counts (more than
        ``NEGLIGIBLE`` of the stiffest: below, solver noise; the projection then balances the
        arm with the others)."""
        k = z[0::4]
        return k > NEGLIGIBLE * max(float(k.max(initial=0.0)), 1e-300)


def realize(bodies: Bodies, found, springs: np.ndarray, free_length: float = 0.0) -> tuple[Spring, ...]:
    """The :class:`~dynsimp.model.Spring` s of a solved program (``springs (s, 4)``: ``k, w``, SI),
    the negligible ones left out, named ``<moving link>_spring<i>``.

    Example:
        >>> from dynsimp import models
        >>> bodies = serial_bodies(models.planar2r(), 1.0)
        >>> c = Candidate(-1, (0.0, 0.25, 0.0), 0)
        >>> [(s.link_a, s.point_b, s.stiffness) for s in realize(bodies, [c], np.array([[100.0, 10.0, 0.0, 0.0]]))]
        [('base', (0.1, 0.0, 0.0), 100.0)]
    """
    k = springs[:, 0]
    keep = k > NEGLIGIBLE * max(float(k.max(initial=0.0)), 1e-300)
    ends = [(c.fixed, np.asarray(c.point, dtype=float), c.moving, row[0], row[1:] / row[0])
            for c, row, kept in zip(found, springs, keep, strict=True) if kept]  # fmt: skip
    ends = _merged(ends, bodies.length)
    out, count = [], {}
    for fixed_body, point_a, moving_body, stiffness, point_b in ends:
        moving = bodies.names[moving_body]
        count[moving] = count.get(moving, 0) + 1
        fixed = bodies.base_name if fixed_body < 0 else bodies.names[fixed_body]
        out.append(Spring(f"{moving}_spring{count[moving]}", fixed, tuple(float(v) for v in point_a), moving,
                          tuple(float(v) for v in point_b), float(stiffness), free_length))  # fmt: skip
    return tuple(out)


def _merged(ends: list, length: float) -> list:
    """Springs between the same two bodies that share an end as one: with zero free length,
    ``sum k_i |a_i - x_b|^2 = K |a - x_b|^2 + const`` for ``K = sum k_i``, ``a = sum k_i a_i / K``
    (and the same with the ends' roles swapped)."""
    out: list = []
    for fixed, a, moving, k, r in ends:
        for i, (f2, a2, m2, k2, r2) in enumerate(out):
            if (f2, m2) != (fixed, moving):
                continue
            if np.abs(r - r2).max() <= 1e-9 * length:
                out[i] = (fixed, (k * a + k2 * a2) / (k + k2), moving, k + k2, r2)
                break
            if np.abs(a - a2).max() <= 1e-9 * length:
                out[i] = (fixed, a2, moving, k + k2, (k * r + k2 * r2) / (k + k2))
                break
        else:
            out.append((fixed, a, moving, k, r))
    return out


def spring_rows(springs, tensions: np.ndarray) -> list[dict]:
    """The JSON / terminal rows of a design's springs: ends, stiffness, free length and peak
    tension along the reference motion (``tensions (k, s)``, N).

    Example:
        >>> s = Spring("a_spring1", "base", (0, 0, 0.5), "a", (0.2, 0, 0), 300.0)
        >>> spring_rows([s], np.array([[10.0], [-12.0]]))[0]["peak_tension"]
        12.0
    """
    peaks = np.abs(tensions).max(axis=0) if len(tensions) else np.zeros(len(springs))
    return [
        {"name": s.name, "link_a": s.link_a, "point_a": list(s.point_a), "link_b": s.link_b,
         "point_b": list(s.point_b), "stiffness": s.stiffness, "free_length": s.free_length,
         "peak_tension": float(peak)}
        for s, peak in zip(springs, peaks, strict=True)
    ]  # fmt: skip


def check_spring_options(robot, goal, max_stiffness: float | None, free_length: float) -> None:
    """Refuse (``ValueError``) what the spring freedom does not do: a goal without ``balanced``,
    a partial goal, an arm that has springs already, a bad stiffness bound or free length.

    Example:
        >>> from dynsimp import models
        >>> from dynsimp.synthesis.requirements import Goal
        >>> check_spring_options(models.saha3(), Goal.parse("invariant"), None, 0.0)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: --freedom springs balances gravity: the goal must include balanced ...
    """
    import math

    if not goal.balanced:
        raise ValueError("--freedom springs balances gravity: the goal must include balanced (e.g. --goal balanced)")
    if goal.partial:
        raise ValueError(
            "--freedom springs balances the whole arm's potential energy: it does not take --joints or --elements"
        )
    if robot.springs:
        names = ", ".join(sp.name for sp in robot.springs)
        raise ValueError(f"{robot.name} has springs already ({names}); --freedom springs designs them from none")
    if max_stiffness is not None and not (math.isfinite(max_stiffness) and max_stiffness > 0):
        raise ValueError(f"--max-stiffness must be a positive number (N/m), got {max_stiffness!r}")
    if not (math.isfinite(free_length) and free_length >= 0):
        raise ValueError(f"--spring-free-length must be a length >= 0 (m), got {free_length!r}")


def spring_requirements(
    bodies: Bodies, Q: np.ndarray, reqs: list[Requirement], phi_scales: np.ndarray, weight: float,
    energy_scale: float, max_stiffness: float | None,
) -> tuple[SpringProgram, list[Requirement]]:
    """The candidates found on ``Q`` (its first row the reference), and ``reqs`` with the gravity
    ones replaced by the energy requirement over ``Q`` (``weight``, N, and ``energy_scale``, J:
    the natural sizes of a link's weight and of the energy)."""
    found = candidates(bodies, Q[1:])
    z_scales = spring_scales(found, weight, bodies.length)
    energy = energy_requirement(bodies, found, Q, np.concatenate([phi_scales, z_scales]), energy_scale)
    program = SpringProgram(tuple(found), z_scales, None, bodies.length, max_stiffness)
    return program, [r for r in reqs if r.kind != "balanced"] + [energy]


def serial_program(robot: Robot, reqs: list[Requirement], max_stiffness: float | None = None,
                   count: int | None = None) -> tuple[SpringProgram, list[Requirement]]:
    """The spring part of a serial arm's program, and its requirements: ``reqs`` with the
    gravity ones replaced by "gravity + spring energy constant" over sampled configurations
    (the envelopes are set by the caller, once it has them).

    Example:
        >>> from dynsimp import models
        >>> from dynsimp.synthesis.requirements import Goal, requirements
        >>> arm = models.saha3()
        >>> program, reqs = serial_program(arm, requirements(arm, Goal.parse("balanced")))
        >>> [r.label for r in reqs], program.size == 4 * len(program.found)
        (['gravity + spring energy constant'], True)
    """
    from .requirements import parameter_scales, reach, sample_configurations, total_mass, weight_at_reach

    length = reach(robot)
    n = robot.dof
    Q = np.vstack([np.zeros(n), sample_configurations(robot, count or max(60, 40 * n), np.random.default_rng(7))])
    bodies = serial_bodies(robot, length)
    weight = max(float(np.linalg.norm(robot.gravity)), 1.0) * total_mass(robot) / n
    energy = weight_at_reach(robot) or weight * length
    return spring_requirements(bodies, Q, reqs, parameter_scales(robot).ravel(), weight, energy, max_stiffness)


def balance(verification_max: float, scale: float, free_length: float, ideal_max: float) -> dict:
    """The ``spring_balance`` entry: free length, the design's largest static torque over the
    verification states (``residual``, N m), that relative to the arm's weight at its reach, and
    the same design's with zero free length."""
    return {"free_length": free_length, "residual": verification_max,
            "relative": verification_max / max(scale, 1e-300), "zero_free_length_residual": ideal_max}  # fmt: skip
