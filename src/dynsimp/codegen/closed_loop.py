"""The dynamics of a closed-loop arm in its actuated coordinates as one expression graph.

A :class:`~dynsimp.loops.ClosedLoopRobot` is a spanning tree closed by loops; its generalized
coordinates are the actuated joints ``q_a``. The generated code has three parts, all straight-line
code on one :class:`~dynsimp.codegen.graph.Graph` (so every subexpression is computed once):

1. **Assembly** ``q = q(q_a)``: the closed form of :mod:`dynsimp.loops.closed_form`, loop after
   loop in its order. Each loop is solved in its root link's frame (where a yawing column does not
   turn it): the two pivots ``c_1, c_2`` and the sides ``r_1^2, r_2^2`` from the tree kinematics
   written on the graph, then the triangle's apex on the reference's branch ``sigma``,

       k = (d^2 + r_1^2 - r_2^2) / (2 d^2),   X = c_1 + k b + sigma sqrt(r_1^2 / d^2 - k^2) b_perp

   (``b = c_2 - c_1``, ``d = |b|``: the law of cosines of :func:`~dynsimp.loops.closed_form.
   triangle_apex` with one division and one square root), and the unknown joints turn their pieces
   onto it: ``q_j = q_j^ref + s_j atan2(v x w, v . w)`` from the piece's direction ``v`` at the
   reference angle to ``w`` (``s_j = +-1``: the joint's axis along or against the loop's normal).
2. **Velocity map** ``G = dq/dq_a`` by differentiating the assembly on the graph (forward rules,
   ``d sqrt u = du / (2 sqrt u)``, ``d atan2(y, x) = (x dy - y dx) / (x^2 + y^2)``), and the
   convective acceleration ``Gd qd_a = sum_b d(G qd_a)/dq_ab qd_ab`` by differentiating once more.
   This is the ``G = [1; -J_p^-1 J_a]`` of the closure Jacobians, exactly: the closed form
   satisfies the closure identically, so its derivative does too.
3. **Dynamics** of the tree, the sums of the serial recursions of its covering chains
   (:class:`~dynsimp.codegen.forms.ArmGraph` with the assembled angles as joint values),
   projected: ``M_r = G^T M G``, ``g_r = G^T g``, ``tau_a = G^T ID(q, G qd_a, G qdd_a + Gd qd_a)``
   (Newton-Euler on the tree; the closure forces do no work along ``G``). Forward dynamics and the
   Coriolis matrix follow from ``M_r`` and the bias as for serial arms (LDL^T, Christoffel symbols
   in ``q_a``).

The branch is the reference's, fixed: where the engine's assembly follows a path from the
reference without passing a dead centre the two agree; where a loop cannot close the code gives
NaN. A loop without a closed form (spatial, prismatic, more than two unknown joints) is refused by
name (:func:`require_closed_form`).

Example:
    >>> import numpy as np, dynsimp
    >>> arm = dynsimp.models.fivebar()
    >>> graph = LoopGraph(arm)
    >>> [len(row) for row in graph.gim]
    [2, 2]
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import cached_property

import numpy as np

from ..loops import ClosedLoopRobot
from ..loops.closed_form import ClosedForm
from ..model import ModelError, Robot
from .forms import ArmGraph, _cos_sin, _rot, _rpy, spring_gradient, sum_nodes
from .graph import Graph, Sym


def require_closed_form(robot: ClosedLoopRobot) -> ClosedForm:
    """``robot``'s closed-form assembly, or a :class:`~dynsimp.model.ModelError` naming the loops
    that have none (generated code is straight-line: no Newton iterations).

    Example:
        >>> from dynsimp import models
        >>> [s.branch for s in require_closed_form(models.palletizer()).steps]
        [1]
    """
    solution = robot.closed_form
    if solution is None:
        names = ClosedForm.unsolved(robot) or [lp.name for lp in robot.loops]
        raise ModelError(
            f"loop {', '.join(names)} has no closed form, and generated code is straight-line (no Newton "
            "iterations): codegen needs every loop to be planar, of revolute joints, with two unknown joints once "
            "the loops before it are solved",
            field="loops",
        )
    return solution


def _placement(joint, convention: str):
    """``(pre_R, pre_p, axis, post_R, post_p)`` with the cosines and sines of multiples of 15 deg
    exact, as :class:`~dynsimp.codegen.forms.ArmGraph` takes them (structural zeros)."""
    eye, zero = np.eye(3), np.zeros(3)
    if convention == "urdf":
        axis = np.asarray(joint.axis, dtype=float)
        return _rpy(joint.origin.rpy), np.asarray(joint.origin.xyz, dtype=float), axis / np.linalg.norm(axis), eye, zero
    row, z = joint.dh, np.array([0.0, 0.0, 1.0])
    rz, rx = _rot(2, _cos_sin(row.theta)), _rot(0, _cos_sin(row.alpha))
    if convention == "standard":
        return rz, np.array([0.0, 0.0, row.b]), z, rx, np.array([row.a, 0.0, 0.0])
    return rx @ rz, np.array([row.a, 0.0, 0.0]) + rx @ np.array([0.0, 0.0, row.b]), z, eye, zero


class _Frames:
    """Link and joint frames of the tree relative to one root link (``-1``: the base), written on
    the graph for joint values ``Q`` (nodes or floats)."""

    def __init__(self, owner: LoopGraph, Q: list, root: int) -> None:
        self.owner, self.Q, self.root = owner, Q, root
        self._links: dict[int, tuple] = {}

    def joint(self, k: int) -> tuple:
        """Joint ``k``'s frame (its parent's frame times the placement before the motion)."""
        tree = self.owner.robot.tree
        R, p = self.link(tree.parents[k])
        pre_R, pre_p = self.owner.placements[k][:2]
        return _matmul(R, pre_R), _add(_matvec(R, pre_p), p)

    def link(self, k: int) -> tuple:
        """Link ``k``'s frame ``(R, p)`` in the root's frame (a link at or above the root: identity)."""
        if k == self.root or k < 0:
            return [[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)], [0.0, 0.0, 0.0]
        if k in self._links:
            return self._links[k]
        g, tree = self.owner.g, self.owner.robot.tree
        R, p = self.joint(k)
        _, _, axis, post_R, post_p = self.owner.placements[k]
        q = self.Q[k]
        if tree.revolute[k]:
            c, s = _cos(g, q), _sin(g, q)
            R = _matmul(R, _rotation(axis, c, s))
        else:
            p = _add(p, [_mul(q, x) for x in _matvec(R, axis)])
        out = _matmul(R, post_R), _add(_matvec(R, post_p), p)
        self._links[k] = out
        return out

    def point(self, k: int, local) -> list:
        R, p = self.link(k)
        return _add(_matvec(R, local), p)


class LoopGraph(ArmGraph):
    """The reduced dynamics of a closed-loop arm as graph nodes, in the interface of
    :class:`~dynsimp.codegen.forms.ArmGraph` (inputs ``q``, ``qd``, ``qdd``, ``tau`` of the
    actuated coordinates; ``gim``, ``gravity``, ``inverse_dynamics``, ``forward_dynamics``,
    ``coriolis``)."""

    def __init__(self, robot: ClosedLoopRobot, graph: Graph | None = None, analytic: bool = True) -> None:
        self._inputs(robot, graph, analytic)
        g = self.g
        self.solution = require_closed_form(robot)
        tree = robot.tree
        self.placements = [_placement(j, tree.convention) for j in tree.joints]
        self._linear = linear = linear_assembly(robot)
        self.Q = self._assembly() if linear is None else self._linear_assembly(*linear)
        act = robot.active_index.tolist()
        # G = dq/dq_a: the identity on the actuated rows, the assembly's derivative on the others
        self.G = [[g.const(1.0 if act[a] == j else 0.0) for a in range(self.n)] if j in act
                  else [g.diff(self._node(self.Q[j]), self.q[a]) for a in range(self.n)]
                  for j in range(tree.dof)]
        self.chains = []
        for idx, chain in tree.chains:
            arm = ArmGraph(chain, graph=g, analytic=False)
            arm.q = [self._node(self.Q[j]) for j in idx]  # the assembled angles drive the recursions
            self.chains.append((idx.tolist(), arm))

    def _node(self, x) -> Sym:
        return x if isinstance(x, Sym) else self.g.const(float(x))

    # --- 1. the closed-form assembly -----------------------------------------------------

    def _assembly(self) -> list:
        """Every tree joint's value as a node (actuated: an input; passive: the closed form)."""
        robot, g = self.robot, self.g
        tree, closure = robot.tree, robot.closure
        Q: list = [float(v) for v in robot.reference]
        for a, j in enumerate(robot.active_index.tolist()):
            Q[j] = self.q[a]
        kin = tree.kinematics(np.asarray(robot.reference, dtype=float)[None, :])
        for step in self.solution.steps:
            root = closure.roots[step.loop]
            loop = robot.loops[step.loop]
            a, b = closure.link_index[step.loop]
            n = np.asarray(step.normal, dtype=float)  # in the root's frame
            ex = _perpendicular(n)
            ey = np.cross(n, ex)
            frames = _Frames(self, Q, root)

            def flat(v, ex=ex, ey=ey):
                return [_dot(v, ex), _dot(v, ey)]

            o1, o2 = flat(frames.joint(step.first)[1]), flat(frames.joint(step.second)[1])
            pa, pb = flat(frames.point(a, loop.point_a)), flat(frames.point(b, loop.point_b))
            normal_world = kin.pose(root)[0, :3, :3] @ n
            s1, s2 = (float(np.sign(kin.axes[0, j] @ normal_world)) for j in (step.first, step.second))
            sigma = float(step.branch)
            world = {"o1": kin.points[0, step.first], "o2": kin.points[0, step.second],
                     "pa": kin.point(a, loop.point_a)[0], "pb": kin.point(b, loop.point_b)[0]}

            def side(u, v, joint: int, link: int, ends: tuple[str, str], normal=normal_world, world=world):
                """``|u - v|^2`` in the plane; a number where no joint between ``joint`` and
                ``link`` (on the path to it) can change it, as along a rigid link."""
                if not _strictly_below(tree, joint, link):
                    d = world[ends[0]] - world[ends[1]]
                    d = d - (d @ normal) * normal
                    return float(d @ d)
                w = _sub2(u, v)
                return _dot2(w, w)

            if step.serial:
                tip, target = (pa, pb) if step.end == "a" else (pb, pa)
                tip_link, tip_name = (a, "pa") if step.end == "a" else (b, "pb")
                v = _sub2(o2, o1)
                r1sq = side(o2, o1, step.first, tree.parents[step.second], ("o2", "o1"))
                r2sq = side(tip, o2, step.second, tip_link, (tip_name, "o2"))
                X = _apex(g, o1, target, r1sq, r2sq, sigma)
                w = _sub2(X, o1)
                # the turn of j_1 taking o_2 to X (|o_2 - o_1| = |X - o_1| = r_1), then j_2's
                inv = 1.0 / r1sq if isinstance(r1sq, float) else g.const(1.0) / r1sq
                c, s = _dot2(v, w) * inv, _cross2(v, w) * inv
                t = _sub2(tip, o2)
                turned = [c * t[0] - s * t[1], s * t[0] + c * t[1]]
                d1 = _angle(g, v, w)
                d2 = _angle(g, turned, _sub2(target, X))
            else:
                v1, v2 = _sub2(pa, o1), _sub2(pb, o2)
                r1sq = side(pa, o1, step.first, a, ("pa", "o1"))
                r2sq = side(pb, o2, step.second, b, ("pb", "o2"))
                X = _apex(g, o1, o2, r1sq, r2sq, sigma)
                d1, d2 = _angle(g, v1, _sub2(X, o1)), _angle(g, v2, _sub2(X, o2))
            Q[step.first] = Q[step.first] + d1 * s1
            Q[step.second] = Q[step.second] + d2 * s2
        return Q

    def _linear_assembly(self, G: np.ndarray, offset: np.ndarray) -> list:
        """Every tree joint's value where the closure is linear: ``q_p = offset + G_p q_a``."""
        robot = self.robot
        Q: list = [None] * robot.tree.dof
        for a, j in enumerate(robot.active_index.tolist()):
            Q[j] = self.q[a]
        for row, j in enumerate(robot.passive_index.tolist()):
            Q[j] = self._node(sum_nodes([self.q[a] * float(G[row, a]) for a in range(self.n) if G[row, a]])
                              + float(offset[row]))
        return Q

    # --- 3. the dynamics ----------------------------------------------------------------

    def _tree_sum(self, per_chain) -> list:
        """``sum_c S_c^T v_c`` of one vector per chain."""
        out = [[] for _ in range(self.robot.tree.dof)]
        for idx, arm in self.chains:
            for k, value in zip(idx, per_chain(idx, arm), strict=True):
                out[k].append(value)
        return [self._node(sum_nodes(terms)) for terms in out]

    def _project(self, vector: list) -> list[Sym]:
        """``G^T v``."""
        n_tree = self.robot.tree.dof
        return [self._node(sum_nodes([self.G[j][a] * vector[j] for j in range(n_tree)
                                      if not self.G[j][a].is_zero() and not vector[j].is_zero()]))
                for a in range(self.n)]

    def gim_projected(self) -> list[list[Sym]]:
        """``M_r = G^T M G`` with the tree's GIM from the chains' composite bodies."""
        n_tree = self.robot.tree.dof
        M = [[[] for _ in range(n_tree)] for _ in range(n_tree)]
        for idx, arm in self.chains:
            Mc = arm.gim_recursive()
            for r, i in enumerate(idx):
                for c, j in enumerate(idx):
                    M[i][j].append(Mc[r][c])
        M = [[self._node(sum_nodes(x)) for x in row] for row in M]
        MG = [[self._node(sum_nodes([M[i][j] * self.G[j][b] for j in range(n_tree)
                                     if not M[i][j].is_zero() and not self.G[j][b].is_zero()]))
               for b in range(self.n)] for i in range(n_tree)]
        out = [[None] * self.n for _ in range(self.n)]
        for a in range(self.n):
            column = self._project([MG[i][a] for i in range(n_tree)])
            for b in range(a, self.n):
                out[a][b] = out[b][a] = column[b]
        return out

    @cached_property
    def analysis(self):
        """The symbolic analysis of a linear closure (:mod:`dynsimp.analysis.closed_loop`: ``M_r``
        and ``g_r`` as sums of harmonics of the actuated angles, negligible terms dropped), or
        ``None`` (another closure, or offsets that are not multiples of 15 deg, which the analysis
        would round)."""
        if not self.analytic or self._linear is None or not _exact_offsets(self._linear[1]):
            return None
        from ..analysis.closed_loop import analyze_closed_loop

        try:
            result = analyze_closed_loop(self.robot)
        except (AssertionError, ValueError):  # its own check against the engine failed: not used
            return None
        return result if result.method == "symbolic" else None

    def _harmonic(self, expression) -> Sym:
        return self._node(_from_sympy(self.g, expression, self.q))

    @cached_property
    def gim(self) -> list[list[Sym]]:
        """The cheaper of ``G^T M G`` and the analysis' harmonics."""
        candidates = {"projected": self.gim_projected()}
        if self.analysis is not None:
            n = self.n
            M = [[None] * n for _ in range(n)]
            for (i, j), element in self.analysis.gim.items():
                M[i - 1][j - 1] = M[j - 1][i - 1] = self._harmonic(element.expression)
            candidates["analytic"] = M
        return self.cheapest("gim", candidates, flat=lambda M: [x for row in M for x in row])

    @cached_property
    def gravity(self) -> list[Sym]:
        """The cheaper of ``G^T g`` (the tree's Newton-Euler) and the analysis' harmonics."""
        candidates = {"projected": self._project(self._tree_sum(lambda idx, arm: arm.newton_euler(None, None)))}
        if self.analysis is not None:
            candidates["analytic"] = [self._harmonic(e.expression) for e in self.analysis.gravity]
        return self.cheapest("gravity", candidates)

    @cached_property
    def spring_torques(self) -> list[Sym]:
        """The springs' ``dV/dq_a``: their energy at the assembled tree differentiated in the actuated
        coordinates, ``G^T dV/dq`` by the chain rule. Each spring's ends are taken in the frame of
        the lowest link that carries both (``d^T dd/dq`` is the same in any frame: the joints below
        it drop out)."""
        tree, ends = self.robot.tree, []
        for sp in self.robot.springs:
            a, b = tree.link_index(sp.link_a), tree.link_index(sp.link_b)
            frames = _Frames(self, self.Q, _common_ancestor(tree, a, b))
            ends.append((frames.point(a, sp.point_a), frames.point(b, sp.point_b)))
        return spring_gradient(self.g, self.robot.springs, ends, self.q)

    @property
    def analytic_allowed(self) -> bool:  # the serial analysis' polynomials are not used here
        return False

    def inverse_dynamics(self, qdd: list[Sym] | None = None) -> list[Sym]:
        """The cheaper of ``G^T ID_tree(q, G qd_a, G qdd_a + Gd qd_a)`` and ``M_r qdd + C_r qd + g_r``
        of the chosen ``M_r`` and ``g_r`` (``qdd``: the actuated accelerations)."""
        g, n_tree = self.g, self.robot.tree.dof
        key = "id" if qdd is None else "bias"
        qdd = self.qdd if qdd is None else qdd
        rates = [self._node(sum_nodes([self.G[j][a] * self.qd[a] for a in range(self.n) if not self.G[j][a].is_zero()]))
                 for j in range(n_tree)]
        accelerations = []
        for j in range(n_tree):
            terms = [self.G[j][a] * qdd[a] for a in range(self.n)
                     if not self.G[j][a].is_zero() and not qdd[a].is_zero()]
            terms += [g.diff(rates[j], self.q[b]) * self.qd[b] for b in range(self.n)]  # Gd qd_a
            accelerations.append(self._node(sum_nodes(terms)))
        tau = self._tree_sum(lambda idx, arm: arm.newton_euler([rates[j] for j in idx],
                                                               [accelerations[j] for j in idx]))
        projected = self._project(tau)
        self.forms[key] = "recursive"
        if not self.analytic:
            return projected
        # the Lagrangian in q_a: M_r qdd + (dM_r/dt qd - 1/2 d(qd^T M_r qd)/dq_a) + g_r, exact for any closure
        M, h, gr = self.gim, self.convective(), self.gravity
        assembled = [self._node(sum_nodes([M[i][j] * qdd[j] for j in range(self.n)]) + h[i] + gr[i])
                     for i in range(self.n)]
        return self.cheapest(key, {"recursive": projected, "assembled": assembled})

    def form_of(self, what: str) -> str:
        """How the code of ``what`` was derived, in words (for comments and reports)."""
        base = ("linear closure q_p = offset + G_p q_a, G constant" if self._linear is not None
                else "closed-form assembly, G = dq/dq_a by differentiation")
        gim = {"projected": "G^T M G of the recursive tree GIM",
               "analytic": "the analysis' harmonics of M_r"}[self.forms.get("gim", "projected")]
        gravity = {"projected": "G^T g of the tree's Newton-Euler",
                   "analytic": "the analysis' harmonics of g_r"}[self.forms.get("gravity", "projected")]

        def torques(key: str) -> str:
            if self.forms.get(key, "recursive") == "recursive":
                return "G^T ID(q, G qd, G qdd + Gd qd) by the tree's Newton-Euler"
            return f"M_r qdd + C_r qd + g_r, M_r from {gim}, g_r from {gravity}"

        return {
            "gim": f"{base}; {gim}",
            "gravity": f"{base}; {gravity}",
            "id": f"{base}; {torques('id')}",
            "fd": f"{base}; LDL^T of M_r from {gim}, bias {torques('bias')}",
            "coriolis": f"{base}; Christoffel symbols of M_r from {gim}",
        }[what]


#: The closure counts as linear when the passive joints are ``offset + G_p q_a`` with an integer
#: ``G_p`` to this (rad, and in ``G``) at every sample: a parallelogram's, where the closed form's
#: square roots and arc tangents give way to sums of joint angles (and ``Gd = 0``).
LINEAR_TOLERANCE = 1e-12


def linear_assembly(robot: ClosedLoopRobot, count: int = 64) -> tuple[np.ndarray, np.ndarray] | None:
    """``(G_p, offset)`` when the closure is linear (:data:`LINEAR_TOLERANCE`) at ``count``
    assembled states near the reference (:func:`dynsimp.analysis.closed_loop.samples`), else ``None``.

    Example:
        >>> import numpy as np
        >>> from dynsimp import models
        >>> G, offset = linear_assembly(models.fivebar())   # elbow = motor2 - motor1 - pi, knee = motor1 - motor2
        >>> G.tolist(), ((offset / np.pi).round(12) + 0.0).tolist()   # offsets in units of pi
        ([[-1.0, 1.0], [1.0, -1.0]], [-1.0, 0.0])
    """
    from ..analysis.closed_loop import samples

    pas = robot.passive_index
    if not robot.tree.revolute[pas].all():
        return None
    Qa, _, Q = samples(robot, count, seed=1, assembled=True)
    G = robot.velocity_map(Q)[:, pas]
    G0 = np.round(G[0])
    if np.abs(G - G0).max() > LINEAR_TOLERANCE:
        return None
    offset = Q[:, pas] - Qa @ G0.T
    spread = (offset - offset[:1] + np.pi) % (2.0 * np.pi) - np.pi
    if np.abs(spread).max() > LINEAR_TOLERANCE:
        return None
    # an offset that is a multiple of 15 deg to the tolerance is taken as it (elbow = motor2 -
    # motor1 - pi, not - pi + 4e-16), as the analysis takes it
    step = math.pi / 12
    exact = np.round(offset[0] / step) * step
    return G0, np.where(np.abs(offset[0] - exact) <= LINEAR_TOLERANCE, exact, offset[0])


def described_loop_model(robot: ClosedLoopRobot) -> ClosedLoopRobot:
    """``robot`` with the tree's angles that the code takes as multiples of ``pi/12`` made exact
    (as :func:`dynsimp.codegen.codegen.described_model` does for a serial arm): the model the
    generated code computes, to rounding."""
    from ..analysis.derive import snapped_angles, snapped_robot

    tree = robot.tree
    serial = Robot(tree.name, tree.joints, tree.links, tree.convention, tree.gravity, tree.base, tree.base_link)
    snapped = snapped_angles(serial)
    if not snapped:
        return robot
    exact = snapped_robot(serial, snapped)
    return replace(robot, tree=replace(tree, joints=exact.joints, base=exact.base))


# ---------------------------------------------------------------------------------------------
# small helpers on nodes and floats


def _exact_offsets(offset: np.ndarray) -> bool:
    """Whether every offset is a multiple of 15 deg to :data:`LINEAR_TOLERANCE`."""
    steps = np.asarray(offset) / (math.pi / 12)
    return bool(np.all(np.abs(steps - np.round(steps)) * (math.pi / 12) <= LINEAR_TOLERANCE))


def _from_sympy(g: Graph, expression, q: list[Sym]):
    """A sum of harmonics of the analysis (numbers, ``q1``.., sums, products, integer powers,
    ``cos``, ``sin``) as a graph node."""
    import sympy

    e = expression
    if e.is_Number:
        return g.const(float(e))
    if e.is_Symbol:
        return q[int(e.name[1:]) - 1]
    if e.is_Add or e.is_Mul:
        parts = [_from_sympy(g, a, q) for a in e.args]
        out = parts[0]
        for p in parts[1:]:
            out = out + p if e.is_Add else out * p
        return out
    if e.is_Pow and e.exp.is_Integer and e.exp > 0:
        base = _from_sympy(g, e.base, q)
        out = base
        for _ in range(int(e.exp) - 1):
            out = out * base
        return out
    if isinstance(e, sympy.cos | sympy.sin):
        argument = _from_sympy(g, e.args[0], q)
        argument = argument if isinstance(argument, Sym) else g.const(float(argument))
        return g.cos(argument) if isinstance(e, sympy.cos) else g.sin(argument)
    raise ValueError(f"unexpected term {e} in the analysis of a closed loop")


def _common_ancestor(tree, a: int, b: int) -> int:
    """The lowest tree link at or below which both links ``a`` and ``b`` hang (``-1``: the base):
    the last link on both paths (a link comes after its parent, as ``tree.ancestors`` needs)."""
    common = np.flatnonzero(tree.path(a) & tree.path(b))
    return int(common[-1]) if common.size else -1


def _strictly_below(tree, joint: int, link: int) -> list[int]:
    """The joints on the path to ``link`` below ``joint`` (not ``joint`` itself)."""
    A = tree.ancestors
    return [i for i in range(tree.dof) if link >= 0 and i != joint and A[i, link] and A[joint, i]]


def _zero(x) -> bool:
    return x.is_zero() if isinstance(x, Sym) else x == 0.0


def _cos(g: Graph, q):
    return g.cos(q) if isinstance(q, Sym) else math.cos(q)


def _sin(g: Graph, q):
    return g.sin(q) if isinstance(q, Sym) else math.sin(q)


def _mul(a, b):
    if _zero(a) or _zero(b):
        return 0.0
    return a * b


def _sum(terms):
    return sum_nodes([t for t in terms if not _zero(t)])


def _dot(u, v) -> object:
    return _sum([_mul(a, b) for a, b in zip(u, v, strict=True)])


def _add(u, v) -> list:
    return [_sum([a, b]) for a, b in zip(u, v, strict=True)]


def _matvec(R, v) -> list:
    return [_dot(row, [float(x) for x in v]) for row in R]


def _matmul(A, B) -> list:
    return [[_dot(A[i], [B[0][j], B[1][j], B[2][j]]) for j in range(3)] for i in range(3)]


def _rotation(axis: np.ndarray, c, s) -> list:
    """The rotation by the angle of cosine ``c`` and sine ``s`` about the unit ``axis`` (Rodrigues;
    a coordinate axis gives the structural zeros)."""
    skew = [[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]]
    one_c = 1.0 - c
    return [[_sum([c if i == j else 0.0, _mul(s, float(skew[i][j])), _mul(one_c, float(axis[i] * axis[j]))])
             for j in range(3)] for i in range(3)]


def _perpendicular(n: np.ndarray) -> np.ndarray:
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    v = np.cross(n, helper)
    return v / np.linalg.norm(v)


def _sub2(u, v) -> list:
    return [_sum([a, _mul(b, -1.0)]) for a, b in zip(u, v, strict=True)]


def _dot2(u, v):
    return _sum([_mul(u[0], v[0]), _mul(u[1], v[1])])


def _cross2(u, v):
    return _sum([_mul(u[0], v[1]), _mul(_mul(u[1], v[0]), -1.0)])


def _as_node(g: Graph, x) -> Sym:
    return x if isinstance(x, Sym) else g.const(float(x))


def _angle(g: Graph, v, w) -> Sym:
    """The signed angle from 2-D vector ``v`` to ``w`` (counter-clockwise)."""
    return g.atan2(_as_node(g, _cross2(v, w)), _as_node(g, _dot2(v, w)))


def _apex(g: Graph, c1, c2, r1sq, r2sq, sigma: float) -> list:
    """The apex of the triangle on base ``c1 -> c2`` with squared sides ``r1sq`` (from ``c1``)
    and ``r2sq``, left of the base for ``sigma = +1``: the law of cosines with one division and
    one square root (NaN where the triangle does not exist)."""
    base = [_as_node(g, x) for x in _sub2(c2, c1)]
    dsq = _as_node(g, _dot2(base, base))
    inv = g.const(1.0) / dsq
    k = (dsq + r1sq - r2sq) * inv * 0.5
    h = g.sqrt(_as_node(g, r1sq) * inv - k * k) * sigma
    perp = [-base[1], base[0]]  # the base turned +90 deg: its left
    return [c1[i] + k * base[i] + h * perp[i] for i in range(2)]
