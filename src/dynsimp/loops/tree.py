"""A spanning tree of joints, computed with the serial algorithms of the core.

A closed-loop arm is a *spanning tree* (joints whose parent links form a tree) plus loop
closures. :class:`Tree` holds the tree: joint ``k`` moves link ``k`` and hangs from link
``parents[k]`` (``-1``: the fixed base), parents listed before their children.

The core's recursions are written for serial chains. A tree needs no new recursion, because
every dynamic quantity is a sum over bodies: body ``k``'s velocity depends only on the joints on
its path to the base, so its kinetic energy is that of the serial chain along the path, and the
same holds for its weight. The tree is therefore *covered* by serial :class:`~dynsimp.model.Robot`
chains, one per leaf, each body carrying its mass in exactly one chain (massless copies
elsewhere, as the ``tool0`` links the core already accepts), and::

    M_tree(q) = sum_c  S_c^T M_c(q_c) S_c        (S_c selects the joints of chain c)

and likewise for gravity, inverse dynamics and the GIM derivatives: the equations of motion are
linear in the Lagrangian, which is linear in the bodies. Every serial algorithm stays exactly as
it is and is reused, compiled, as it is.

Example:
    >>> from dynsimp.loops.tree import Tree
    >>> from dynsimp.model import Joint, Link, Inertial, Origin
    >>> j = lambda name, x: Joint(name, "revolute", origin=Origin((x, 0, 0)))
    >>> rod = Inertial(1.0, (0.5, 0, 0), (1e-4, 0.08, 0.08, 0, 0, 0))
    >>> tree = Tree("vee", (j("a", 0), j("b", 0), j("c", 1)),
    ...             (Link("A", rod), Link("B", rod), Link("C", rod)), parents=(-1, -1, 0))
    >>> [idx.tolist() for idx, _ in tree.chains]   # one chain per leaf (links B and C)
    [[1], [0, 2]]
    >>> tree.mass_matrix([[0.0, 0.0, 0.0]]).shape
    (1, 3, 3)
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from ..core import dynamics as serial
from ..core import springs as elastic  # the formulas of a set of springs
from ..model import (
    DEFAULT_GRAVITY,
    Convention,
    Inertial,
    Joint,
    Link,
    ModelError,
    Origin,
    Robot,
    Spring,
    check_robot,
    check_springs,
    check_unique_names,
    joint_placement,
)


@dataclass(frozen=True)
class Tree:
    """An immutable spanning tree: ``joints[k]`` moves ``links[k]`` and hangs from link
    ``parents[k]`` (an index, ``-1`` for the base); every parent comes before its children.

    Placement conventions are those of :class:`~dynsimp.model.Robot`: a joint is placed from
    its parent's link frame. ``springs`` (:class:`~dynsimp.model.Spring`) join points of two
    tree links or of a link and the base (``base_link``), given in those links' frames; the
    tree's inverse dynamics and potential energy include them, its gravity torques do not.
    """

    name: str
    joints: tuple[Joint, ...]
    links: tuple[Link, ...]
    parents: tuple[int, ...]
    convention: Convention = "urdf"
    gravity: tuple[float, float, float] = DEFAULT_GRAVITY
    base: Origin = field(default_factory=Origin)
    base_link: str = "base"
    springs: tuple[Spring, ...] = ()

    def __post_init__(self) -> None:
        if not (len(self.joints) == len(self.links) == len(self.parents)):
            raise ModelError(
                f"{len(self.joints)} joints, {len(self.links)} links and {len(self.parents)} parents", field="joints"
            )
        for k, parent in enumerate(self.parents):
            if not -1 <= parent < k:
                raise ModelError(
                    "a joint's parent link must come before it (or be the base)",
                    joint=self.joints[k].name,
                    field="parent",
                )
        check_unique_names(self.joint_names, self.link_names)

    @property
    def dof(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def link_names(self) -> tuple[str, ...]:
        return tuple(lk.name for lk in self.links)

    def link_index(self, name: str) -> int | None:
        """Index of the tree link ``name``; ``-1`` for the fixed base (its name, ``base_link``, or
        ``"base"`` when no tree link is called so); ``None`` for no such link.

        Example:
            >>> from dynsimp import models
            >>> tree = models.fivebar().tree
            >>> tree.link_index("forearm"), tree.link_index("base"), tree.link_index("nowhere")
            (1, -1, None)
        """
        if name in self.link_names:
            return self.link_names.index(name)
        return -1 if name in (self.base_link, "base") else None

    def path(self, link: int) -> np.ndarray:
        """``(n,)`` bool: the joints on the path from the base to ``link`` (none for the base, -1)."""
        return self.ancestors[:, link] if link >= 0 else np.zeros(self.dof, dtype=bool)

    @cached_property
    def ancestors(self) -> np.ndarray:
        """``A[j, k]``: joint ``j`` lies on the path from the base to link ``k`` (``j == k`` too)."""
        n = self.dof
        A = np.zeros((n, n), dtype=bool)
        for k, parent in enumerate(self.parents):
            if parent >= 0:
                A[:, k] = A[:, parent]
            A[k, k] = True
        return A

    @cached_property
    def revolute(self) -> np.ndarray:
        return np.array([j.is_revolute for j in self.joints])

    @cached_property
    def placements(self) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]:
        """Per joint ``(pre, axis, post)`` as in :attr:`dynsimp.model.Robot.placements`."""
        return tuple(joint_placement(j, self.convention) for j in self.joints)

    @cached_property
    def chains(self) -> tuple[tuple[np.ndarray, Robot], ...]:
        """The covering serial chains: ``(joint indices, Robot)`` per leaf, root first.

        A body (and a joint's armature) counts in the first chain that reaches it; in later
        chains its copy is massless, so each body is summed once.
        """
        leaves = [k for k in range(self.dof) if k not in self.parents]
        counted: set[int] = set()
        chains = []
        for leaf in leaves:
            path = [int(j) for j in np.flatnonzero(self.ancestors[:, leaf])]  # parents precede children
            joints, links = [], []
            for k in path:
                own = k not in counted
                counted.add(k)
                joints.append(self.joints[k] if own else replace(self.joints[k], armature=0.0))
                links.append(self.links[k] if own else replace(self.links[k], inertial=Inertial()))
            robot = Robot(
                name=f"{self.name}[{self.links[leaf].name}]",
                joints=tuple(joints),
                links=tuple(links),
                convention=self.convention,
                gravity=self.gravity,
                base=self.base,
                base_link=self.base_link,
            )
            chains.append((np.array(path), robot))
        return tuple(chains)

    def check(self, file: str | None = None) -> Tree:
        """Validate every joint and link as :func:`dynsimp.model.check_robot` does; returns the tree."""
        for _, chain in self.chains:
            check_robot(chain, file)
        check_springs(self, file)  # type: ignore[arg-type]  # it reads base_link, link_names, springs
        return self

    def with_inertials(self, inertials) -> Tree:
        """A copy whose links carry ``inertials`` (one :class:`~dynsimp.model.Inertial` per link)."""
        links = tuple(replace(lk, inertial=i) for lk, i in zip(self.links, inertials, strict=True))
        return replace(self, links=links)

    # -----------------------------------------------------------------------------------------
    # dynamics of the tree (batches): sums of the serial chains

    def _scatter(self, function, Q, *more) -> np.ndarray:
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        more = [np.atleast_2d(np.asarray(x, dtype=float)) for x in more]
        out = None
        for idx, chain in self.chains:
            part = function(chain, Q[:, idx], *(x[:, idx] for x in more))
            if out is None:
                out = np.zeros((Q.shape[0], *(self.dof,) * (part.ndim - 1)))
            out[(slice(None), *np.ix_(*(idx,) * (part.ndim - 1)))] += part
        return out

    def mass_matrix(self, Q) -> np.ndarray:
        """Tree GIM ``(N, n, n)`` of configurations ``Q`` ``(N, n)``."""
        return self._scatter(serial.gim, Q)

    def gravity_torques(self, Q) -> np.ndarray:
        """Tree gravity torques ``(N, n)``."""
        return self._scatter(serial.gravity_torques, Q)

    def inverse_dynamics(self, Q, Qd, Qdd) -> np.ndarray:
        """Tree joint torques ``(N, n)`` of a motion (gravity and springs included)."""
        tau = self._scatter(serial.inverse_dynamics, Q, Qd, Qdd)
        return tau + self.spring_torques(Q) if self.springs else tau

    def static_torques(self, Q) -> np.ndarray:
        """Tree joint torques ``(N, n)`` that hold the tree still: gravity plus springs.

        Example:
            >>> from dynsimp import models
            >>> tree = models.fivebar().tree   # no springs: gravity alone
            >>> bool(np.allclose(tree.static_torques([[0.3, 0, 1, 0]]), tree.gravity_torques([[0.3, 0, 1, 0]])))
            True
        """
        held = self.gravity_torques(Q)
        return held + self.spring_torques(Q) if self.springs else held

    def gim_derivatives(self, Q) -> np.ndarray:
        """``D[s, k, i, j] = d M_ij / d q_k`` of the tree, ``(N, n, n, n)``."""
        return self._scatter(serial.gim_derivatives, Q)

    def potential_energy(self, Q) -> np.ndarray:
        """Gravitational potential energy ``(N,)`` (J), zero at the world origin."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        energy = sum(np.atleast_1d(serial.potential_energy(chain, Q[:, idx])) for idx, chain in self.chains)
        return energy + self.spring_energy(Q) if self.springs else energy

    # -----------------------------------------------------------------------------------------
    # springs (numpy, batched): the formulas of dynsimp.core.springs at the tree's own kinematics

    def _spring_ends(self, kin: Kinematics) -> list[tuple[Spring, int, int, np.ndarray, np.ndarray]]:
        """Per spring: its two bodies (tree link indices, ``-1`` the base) and end positions ``(N, 3)``."""
        out = []
        for spring in self.springs:
            a, b = self.link_index(spring.link_a), self.link_index(spring.link_b)
            if a is None or b is None:
                check_springs(self)  # type: ignore[arg-type]  # names the spring and the field
            out.append((spring, a, b, kin.point(a, spring.point_a), kin.point(b, spring.point_b)))
        return out

    def spring_lengths(self, Q) -> np.ndarray:
        """Length of each spring (m), ``(N, s)``.

        Example:
            >>> from dynsimp import models
            >>> models.fivebar().tree.spring_lengths([[0.0, 0.0, 0.0, 0.0]]).shape   # no springs
            (1, 0)
        """
        kin = self.kinematics(Q)
        N = kin.poses.shape[0]
        ends = self._spring_ends(kin)
        return np.array([np.linalg.norm(xa - xb, axis=1) for _, _, _, xa, xb in ends]).T.reshape(N, len(ends))

    def spring_tensions(self, Q) -> np.ndarray:
        """Tension ``k (l - l_0)`` of each spring (N; negative: compressed), ``(N, s)``.

        Example:
            >>> from dataclasses import replace
            >>> from dynsimp import models
            >>> from dynsimp.model import Spring
            >>> tree = models.fivebar().tree
            >>> spring = Spring("s", "base", (0, 0, 0.3), tree.link_names[0], (0, 0, 0), 50.0, 0.1)
            >>> tree = replace(tree, springs=(spring,))
            >>> tree.spring_tensions([[0.0, 0.0, 0.0, 0.0]]).round(9).tolist()   # 50 N/m x (0.3 - 0.1) m
            [[10.0]]
        """
        return elastic.tensions(self.springs, self.spring_lengths(Q))

    def spring_energy(self, Q) -> np.ndarray:
        """Elastic energy ``sum k (l - l_0)^2 / 2`` of the springs (J), ``(N,)``.

        Example:
            >>> from dynsimp import models
            >>> models.fivebar().tree.spring_energy([[0.0, 0.0, 0.0, 0.0]]).tolist()   # no springs
            [0.0]
        """
        return elastic.energy(self.springs, self.spring_lengths(Q))

    def spring_forces(self, Q) -> np.ndarray:
        """The force ``T u`` ``(N, s, 3)`` (world, N) each spring exerts on its ``b`` end, with
        ``u = (x_a - x_b) / l`` and ``T`` its tension (on its ``a`` end: the opposite force).

        Example:
            >>> from dataclasses import replace
            >>> from dynsimp import models
            >>> from dynsimp.model import Spring
            >>> tree = models.fivebar().tree
            >>> tree = replace(tree, springs=(Spring("s", "base", (0, 0, 0.3), tree.link_names[0], (0, 0, 0), 50.0),))
            >>> force = tree.spring_forces([[0.0, 0.0, 0.0, 0.0]])   # the link's origin is the base's
            >>> force.shape, round(float(np.linalg.norm(force)), 9)   # 50 N/m x 0.3 m
            ((1, 1, 3), 15.0)
        """
        kin = self.kinematics(Q)
        out = np.zeros((kin.poses.shape[0], len(self.springs), 3))
        for s, (spring, _, _, xa, xb) in enumerate(self._spring_ends(kin)):
            out[:, s] = elastic.end_force(spring, xa, xb)
        return out

    def spring_torques(self, Q) -> np.ndarray:
        """Tree joint torques ``dV/dq`` ``(N, n)`` that hold the tree against its springs:
        ``T u^T (J_a - J_b)`` per spring, with the point Jacobians of its two ends (column ``j``:
        ``e_j x (x - o_j)`` for a revolute joint on the body's path, ``e_j`` for a prismatic).

        Example:
            >>> import numpy as np
            >>> from dataclasses import replace
            >>> from dynsimp import models
            >>> from dynsimp.model import Spring
            >>> tree = models.fivebar().tree
            >>> tree = replace(tree, springs=(Spring("s", "base", (0, 0.3, 0), tree.link_names[0], (0.1, 0, 0), 50.0),))
            >>> q, h = np.array([[0.4, 0.1, 2.0, -0.5]]), 1e-6
            >>> step = np.array([[h, 0.0, 0.0, 0.0]])
            >>> numeric = (tree.spring_energy(q + step) - tree.spring_energy(q - step)) / (2 * h)
            >>> bool(abs(tree.spring_torques(q)[0, 0] - numeric[0]) < 1e-6)
            True
        """
        kin = self.kinematics(Q)
        out = np.zeros((kin.poses.shape[0], self.dof))
        for spring, a, b, xa, xb in self._spring_ends(kin):
            ends = ((xa, np.flatnonzero(self.path(a))), (xb, np.flatnonzero(self.path(b))))
            elastic.add_end_torques(out, elastic.end_force(spring, xa, xb), ends, kin.points, kin.axes, self.revolute)
        return out

    # -----------------------------------------------------------------------------------------
    # kinematics (numpy, batched)

    def kinematics(self, Q) -> Kinematics:
        """World link poses, joint axes and points on them for configurations ``Q`` ``(N, n)``."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        N, n = Q.shape
        poses = np.empty((N, n, 4, 4))
        axes = np.empty((N, n, 3))
        points = np.empty((N, n, 3))
        base = self.base.matrix
        for k, (pre, axis, post) in enumerate(self.placements):
            parent = base if self.parents[k] < 0 else poses[:, self.parents[k]]
            frame = parent @ pre  # (N, 4, 4) or (4, 4)
            frame = np.broadcast_to(frame, (N, 4, 4))
            motion = np.broadcast_to(np.eye(4), (N, 4, 4)).copy()
            u = axis / np.linalg.norm(axis)
            if self.joints[k].is_revolute:
                K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
                s, c = np.sin(Q[:, k]), np.cos(Q[:, k])
                motion[:, :3, :3] += s[:, None, None] * K + (1.0 - c)[:, None, None] * (K @ K)
            else:
                motion[:, :3, 3] = Q[:, k, None] * u
            poses[:, k] = frame @ motion @ post
            axes[:, k] = frame[:, :3, :3] @ u
            points[:, k] = frame[:, :3, 3]
        return Kinematics(poses, axes, points, base)


@dataclass(frozen=True)
class Kinematics:
    """Batched world kinematics: link poses ``(N, n, 4, 4)``, joint axes ``e`` and points
    ``o`` on the joint axes ``(N, n, 3)``, and the fixed base's pose (link ``-1``)."""

    poses: np.ndarray
    axes: np.ndarray
    points: np.ndarray
    base: np.ndarray = field(default_factory=lambda: np.eye(4))

    def pose(self, link: int) -> np.ndarray:
        """World pose ``(N, 4, 4)`` of a link; link ``-1`` is the fixed base."""
        if link < 0:  # a negative index would silently pick the last link
            return np.broadcast_to(self.base, (self.poses.shape[0], 4, 4))
        return self.poses[:, link]

    def point(self, link: int, local) -> np.ndarray:
        """World position ``(N, 3)`` of a point given in a link's frame (``-1``: the base's)."""
        T = self.pose(link)
        return T[:, :3, :3] @ np.asarray(local, dtype=float) + T[:, :3, 3]

    def direction(self, link: int, local) -> np.ndarray:
        """World direction ``(N, 3)`` of a vector given in a link's frame (``-1``: the base's)."""
        return self.pose(link)[:, :3, :3] @ np.asarray(local, dtype=float)
