"""The dynamics of one arm as nodes of a :class:`~dynsimp.codegen.graph.Graph`, numbers folded in.

Two derivations of each quantity are built and the one with fewer operations is kept:

* **recursive** -- the DeNOC recursions with the arm's numbers as constants: the composite-body
  GIM ``i_ij = p_i^T M~_i A_ij p_j`` (seed eqs. 7-11, composite bodies from the tip by eq. 8, the
  momentum of composite body ``i`` per unit rate of joint ``i`` carried to frame ``j`` by
  ``A_ij^T``), and the recursive Newton-Euler inverse dynamics (twists forward by eq. 4,
  wrenches back by its transpose, the base accelerated by ``-g`` for gravity). Structural zeros
  (DH twists of 0 or +-90 deg, zero offsets, zero products of inertia, massless links) vanish
  from every product as the graph is built.
* **analytic** -- the exact expanded polynomials of :func:`dynsimp.analysis.analyze` (as sums
  of shared products, or in multivariate Horner form), with the terms the analysis classes as
  negligible (``RELATIVE_TOLERANCE``) dropped: an element it finds constant is a constant, so
  the code of a design written by ``simplify`` shows the simplification. Inverse dynamics is
  then ``I qdd + C qd + g`` with the convective terms from the Christoffel symbols of this GIM,
  which vanish for an invariant GIM. A *mixed* GIM takes the analysis' constant elements and the
  recursion's varying ones.

Frames are those of :mod:`dynsimp.analysis.derive`: ``F_k`` is joint ``k``'s frame after its
motion, ``F_0`` the world; ``x_{k-1} = L_k(motion_k(q_k) x_k)`` with ``L_k`` the constant part
``post_{k-1} pre_k``. Angles are snapped to multiples of ``pi/12`` exactly as the analysis does
(:mod:`dynsimp.analysis.tolerance`), so the code describes the model the analysis describes.

Example:
    >>> from dynsimp import models
    >>> arm = ArmGraph(models.planar2r())
    >>> [len(row) for row in arm.gim_recursive()]
    [2, 2]
"""

from __future__ import annotations

import math
from fractions import Fraction
from functools import cached_property

import numpy as np

from ..analysis.algebra import exact_angle
from ..model import ModelError, Robot
from .graph import Graph, Sym, total

Vec = list  # three nodes or floats
Mat = list  # 3x3 nodes or floats


def _cos_sin(angle: float) -> tuple[float, float]:
    """Cosine and sine of a model angle, exact (0, 1, 1/2, ...) when it snaps to ``k pi/12``."""
    a = exact_angle(float(angle))
    if a.step is None:
        return math.cos(angle), math.sin(angle)

    def value(r) -> float:
        return float(r[0]) + float(r[1]) * math.sqrt(2) + float(r[2]) * math.sqrt(3) + float(r[3]) * math.sqrt(6)

    return value(a.cos), value(a.sin)


def _rot(axis: int, cs: tuple[float, float]) -> np.ndarray:
    c, s = cs
    if axis == 0:
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    if axis == 1:
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rpy(rpy) -> np.ndarray:
    return _rot(2, _cos_sin(rpy[2])) @ _rot(1, _cos_sin(rpy[1])) @ _rot(0, _cos_sin(rpy[0]))


class _Joint:
    """Joint ``k``: ``x_{k-1} = R_left (motion(q) x) + p_left`` and the unit axis (in ``F_k``)."""

    def __init__(self, R_left: np.ndarray, p_left: np.ndarray, axis: np.ndarray, revolute: bool,
                 angle_offset: float, armature: float) -> None:
        self.R_left, self.p_left, self.axis = R_left, p_left, axis
        self.revolute, self.angle_offset, self.armature = revolute, angle_offset, armature


class ArmGraph:
    """The arm's dynamics as graph nodes; inputs are ``q``, ``qd``, ``qdd``, ``tau`` arrays."""

    def __init__(self, robot: Robot, graph: Graph | None = None, analytic: bool = True) -> None:
        self._inputs(robot, graph, analytic)
        self.joints, self.bodies = self._geometry()
        self._motion: dict[int, Mat] = {}

    def _inputs(self, robot, graph: Graph | None, analytic: bool) -> None:
        """What every arm graph holds (a closed-loop arm's too): the arm, the graph, the input
        nodes of its ``n`` coordinates and the forms chosen so far."""
        self.robot = robot
        self.analytic = analytic  # False: the recursive forms only (no symbolic analysis)
        self.n = robot.dof
        self.g = graph or Graph()
        self.q = [self.g.input("q", k) for k in range(self.n)]
        self.qd = [self.g.input("qd", k) for k in range(self.n)]
        self.qdd = [self.g.input("qdd", k) for k in range(self.n)]
        self.tau = [self.g.input("tau", k) for k in range(self.n)]
        self.forms: dict[str, str] = {}
        self._products: dict[tuple[int, ...], Sym] = {}

    # --- numbers of the model ------------------------------------------------------------

    def _geometry(self):
        robot = self.robot
        previous_R, previous_p = _rpy(robot.base.rpy), np.asarray(robot.base.xyz, dtype=float)
        joints, bodies = [], []
        self._posts = []  # each link frame in its joint's frame F_k (where springs' points are given)
        for joint, link in zip(robot.joints, robot.links, strict=True):
            offset = 0.0
            if robot.convention == "urdf":
                if joint.origin is None:
                    raise ModelError("URDF-style joint without an origin", joint=joint.name, field="origin")
                pre_R, pre_p = _rpy(joint.origin.rpy), np.asarray(joint.origin.xyz, dtype=float)
                post_R, post_p = np.eye(3), np.zeros(3)
                axis = np.asarray(joint.axis, dtype=float)
            else:
                row = joint.dh
                if row is None:
                    raise ModelError(f"{robot.convention} DH robot, but the joint has no DH row",
                                     joint=joint.name, field="dh")
                theta_step = exact_angle(row.theta).step
                if joint.is_revolute and (theta_step is None or theta_step % 6):
                    # cos(q + theta) is cheaper than a full constant rotation after the motion
                    rz = np.eye(3)
                    offset = float(row.theta) if theta_step is None else theta_step * math.pi / 12
                else:
                    rz = _rot(2, _cos_sin(row.theta))
                rx = _rot(0, _cos_sin(row.alpha))
                axis = np.array([0.0, 0.0, 1.0])
                if robot.convention == "standard":
                    pre_R, pre_p = rz, np.array([0.0, 0.0, row.b])
                    post_R, post_p = rx, np.array([row.a, 0.0, 0.0])
                elif robot.convention == "modified":
                    pre_R, pre_p = rx @ rz, np.array([row.a, 0.0, 0.0]) + rx @ np.array([0.0, 0.0, row.b])
                    post_R, post_p = np.eye(3), np.zeros(3)
                else:
                    raise ModelError(f"unknown convention {robot.convention!r}", field="convention")
            joints.append(_Joint(previous_R @ pre_R, previous_R @ pre_p + previous_p, axis, joint.is_revolute,
                                 offset, float(joint.armature)))
            inertial = link.inertial
            m = float(inertial.mass)
            com = post_R @ np.asarray(inertial.com, dtype=float) + post_p
            inertia_c = post_R @ inertial.tensor @ post_R.T
            inertia_o = inertia_c + m * (com @ com * np.eye(3) - np.outer(com, com))
            bodies.append((m, m * com, inertia_o))
            self._posts.append((post_R, post_p))
            previous_R, previous_p = post_R, post_p
        return joints, bodies

    # --- elementary maps -----------------------------------------------------------------

    def motion(self, k: int) -> Mat:
        """Rotation of revolute joint ``k`` about its axis by ``q_k`` (plus a DH offset)."""
        if k in self._motion:
            return self._motion[k]
        g, joint = self.g, self.joints[k]
        angle = self.q[k] + joint.angle_offset if joint.angle_offset else self.q[k]
        c, s = g.cos(angle), g.sin(angle)
        u = joint.axis
        nonzero = np.flatnonzero(u)
        if len(nonzero) == 1 and abs(u[nonzero[0]]) == 1.0:
            a, sign = int(nonzero[0]), float(u[nonzero[0]])
            R = [[g.const(1.0 if i == j else 0.0) for j in range(3)] for i in range(3)]
            b, d = (a + 1) % 3, (a + 2) % 3
            R[b][b], R[d][d] = c, c
            R[b][d], R[d][b] = -(s * sign), s * sign
        else:  # Rodrigues: c 1 + s [u]x + (1 - c) u u^T
            one_c = 1.0 - c
            skew = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]]
            R = [[(c if i == j else 0.0) + s * skew[i][j] + one_c * (u[i] * u[j]) for j in range(3)] for i in range(3)]
            R = [[x if isinstance(x, Sym) else g.const(x) for x in row] for row in R]
        self._motion[k] = R
        return R

    def to_parent(self, k: int, v: Vec) -> Vec:
        """A free vector of ``F_k`` in ``F_{k-1}``: ``R_left motion v``."""
        joint = self.joints[k]
        if joint.revolute:
            v = matvec(self.motion(k), v)
        return matvec(joint.R_left, v)

    def to_child(self, k: int, v: Vec) -> Vec:
        """A free vector of ``F_{k-1}`` in ``F_k``."""
        joint = self.joints[k]
        v = matTvec(joint.R_left, v)
        if joint.revolute:
            v = matTvec(self.motion(k), v)
        return v

    def origin(self, k: int) -> Vec:
        """``O_k`` in ``F_{k-1}``."""
        joint = self.joints[k]
        if joint.revolute:
            return [self.g.const(x) for x in joint.p_left]
        slide = joint.R_left @ joint.axis
        return [self.g.const(p) + self.q[k] * float(d) for p, d in zip(joint.p_left, slide, strict=True)]

    def rotate_inertia(self, k: int, inertia: Mat) -> Mat:
        """``R I R^T`` for ``R = R_left motion`` (a symmetric ``I`` of ``F_k`` seen in ``F_{k-1}``)."""
        joint = self.joints[k]
        if joint.revolute:
            plane = self._rotation_plane(k)
            inertia = self._turn_symmetric(k, plane, inertia) if plane else sandwich(self.motion(k), inertia)
        return sandwich(joint.R_left, inertia)

    def _rotation_plane(self, k: int) -> tuple[int, int, float] | None:
        """``(b, d, sign)`` when joint ``k`` turns about the signed coordinate axis ``sign e_a``
        (the plane ``e_b, e_d`` with ``(a, b, d)`` cyclic), else ``None``."""
        u = self.joints[k].axis
        nonzero = np.flatnonzero(u)
        if len(nonzero) != 1 or abs(u[nonzero[0]]) != 1.0:
            return None
        a = int(nonzero[0])
        return (a + 1) % 3, (a + 2) % 3, float(u[a])

    def _turn_symmetric(self, k: int, plane: tuple[int, int, float], inertia: Mat) -> Mat:
        """``R I R^T`` for a turn about a coordinate axis, by the double angle: the in-plane block
        is ``a 1 + [[b, x], [x, -b]]`` rotated by ``2q`` (``a``, ``b`` its mean and half difference),
        the out-of-plane column turns by ``q``."""
        b, d, _ = plane
        R = self.motion(k)
        c, s = R[b][b], R[d][b]  # s carries the axis' sign
        c2 = c * c - s * s
        s2 = (c * s) * 2.0
        mean = (inertia[b][b] + inertia[d][d]) * 0.5
        half = (inertia[b][b] - inertia[d][d]) * 0.5
        x = inertia[b][d]
        a_axis = 3 - b - d
        out = [[None] * 3 for _ in range(3)]
        out[a_axis][a_axis] = inertia[a_axis][a_axis]
        turned = half * c2 - x * s2
        out[b][b] = mean + turned
        out[d][d] = mean - turned
        out[b][d] = out[d][b] = half * s2 + x * c2
        out[b][a_axis] = out[a_axis][b] = c * inertia[b][a_axis] - s * inertia[d][a_axis]
        out[d][a_axis] = out[a_axis][d] = s * inertia[b][a_axis] + c * inertia[d][a_axis]
        return out

    # --- the recursions ------------------------------------------------------------------

    def gim_recursive(self) -> list[list[Sym]]:
        """The GIM by composite bodies (seed eqs. 7-11), lower and upper triangle."""
        g, n = self.g, self.n
        composite: list = [None] * n
        for i in range(n - 1, -1, -1):
            m, h, inertia = self.bodies[i]
            h = [g.const(x) for x in h]
            inertia = [[g.const(x) for x in row] for row in inertia]
            if i < n - 1:
                mc, hc, Ic = self.shift(i + 1, composite[i + 1])
                m, h = m + mc, add(h, hc)
                inertia = [[inertia[r][c] + Ic[r][c] for c in range(3)] for r in range(3)]
            composite[i] = (m, h, inertia)
        M = [[g.const(0.0)] * n for _ in range(n)]
        for i in range(n):
            m, h, inertia = composite[i]
            u = self.joints[i].axis
            if self.joints[i].revolute:  # momentum per unit rate: (u x h, I u)
                force, moment = cross(u, h), matvec(inertia, u)
            else:  # (m u, h x u)
                force, moment = [g.const(m * x) for x in u], cross(h, u)
            for j in range(i, -1, -1):
                uj = self.joints[j].axis
                M[i][j] = dot(uj, moment if self.joints[j].revolute else force)
                if j:
                    force, moment = self.wrench_to_parent(j, force, moment)
            M[i][i] = M[i][i] + self.joints[i].armature
            for j in range(i):
                M[j][i] = M[i][j]
        return M

    def shift(self, k: int, body):
        """A composite body ``(m, h, I)`` of ``F_k`` about ``O_{k-1}`` in ``F_{k-1}``."""
        m, h, inertia = body
        hy = self.to_parent(k, h)
        Iy = self.rotate_inertia(k, inertia)
        p = self.origin(k)
        if all(x.is_zero() for x in p):
            return m, hy, Iy
        ph2 = dot(p, hy) * 2.0
        pp = dot(p, p)
        h_new = [a + b * m for a, b in zip(hy, p, strict=True)]
        out = [[None] * 3 for _ in range(3)]
        for r in range(3):
            for c in range(r, 3):
                v = Iy[r][c] - hy[r] * p[c] - p[r] * hy[c] - (p[r] * p[c]) * m
                if r == c:
                    v = v + ph2 + pp * m
                out[r][c] = out[c][r] = v
        return m, h_new, out

    def wrench_to_parent(self, k: int, force: Vec, moment: Vec) -> tuple[Vec, Vec]:
        """A wrench at ``O_k`` in ``F_k`` as a wrench at ``O_{k-1}`` in ``F_{k-1}`` (eq. 4 transposed)."""
        f = self.to_parent(k, force)
        return f, add(self.to_parent(k, moment), cross(self.origin(k), f))

    def newton_euler(self, qd: list[Sym] | None, qdd: list[Sym] | None) -> list[Sym]:
        """Inverse dynamics by the recursive Newton-Euler algorithm (``None``: zero rates)."""
        g, n = self.g, self.n
        zero = g.const(0.0)
        qd = qd or [zero] * n
        qdd = qdd or [zero] * n
        w = [zero] * 3
        wd = [zero] * 3
        a = [g.const(-x) for x in self.robot.gravity]  # the base accelerates up: gravity
        forces, moments = [], []
        for k in range(n):
            joint = self.joints[k]
            u = [g.const(x) for x in joint.axis]
            p = self.origin(k)
            a = self.to_child(k, add(a, add(cross(wd, p), cross(w, cross(w, p)))))
            w_in = self.to_child(k, w)
            wd = self.to_child(k, wd)
            if joint.revolute:
                w = add(w_in, scale(qd[k], u))
                wd = add(wd, add(scale(qdd[k], u), cross(w_in, scale(qd[k], u))))
            else:
                w = w_in
                a = add(a, add(scale(qdd[k], u), scale(qd[k] * 2.0, cross(w, u))))
            m, h, inertia = self.bodies[k]
            h = [g.const(x) for x in h]
            inertia = [[g.const(x) for x in row] for row in inertia]
            f = add(add(scale(g.const(m), a), cross(wd, h)), cross(w, cross(w, h)))
            Iw = matvec(inertia, w)
            moment = add(add(matvec(inertia, wd), cross(w, Iw)), cross(h, a))
            forces.append(f)
            moments.append(moment)
        tau = [zero] * n
        for k in range(n - 1, -1, -1):
            joint = self.joints[k]
            tau[k] = dot(joint.axis, moments[k] if joint.revolute else forces[k]) + qdd[k] * joint.armature
            if k:
                f, mo = self.wrench_to_parent(k, forces[k], moments[k])
                forces[k - 1] = add(forces[k - 1], f)
                moments[k - 1] = add(moments[k - 1], mo)
        return tau

    # --- springs ------------------------------------------------------------------------

    def point(self, link: str, local, frame: int = -1) -> Vec:
        """A point ``local`` of the link ``link`` (its link frame; the base link too) in the frame
        ``F_{frame + 1}`` of link ``frame`` (``-1``: the world ``F_0``), ``link`` at or above it."""
        robot = self.robot
        if link == robot.base_link:
            return [self.g.const(x) for x in _rpy(robot.base.rpy) @ np.asarray(local, dtype=float)
                    + np.asarray(robot.base.xyz, dtype=float)]
        k = robot.link_names.index(link)
        post_R, post_p = self._posts[k]
        v = [self.g.const(x) for x in post_R @ np.asarray(local, dtype=float) + post_p]
        for j in range(k, frame, -1):
            v = add(self.to_parent(j, v), self.origin(j))
        return v

    @cached_property
    def spring_torques(self) -> list[Sym]:
        """The springs' ``dV/dq`` (:mod:`dynsimp.core.springs`), zeros without springs. Each spring's
        ends are taken in the frame of its lower body: ``d^T dd/dq = d|d|^2/dq / 2`` is the same in
        any frame, and the joints below both bodies drop out of the code (they do no work on it)."""
        robot, ends = self.robot, []
        for sp in robot.springs:
            lower = min(-1 if x == robot.base_link else robot.link_names.index(x) for x in (sp.link_a, sp.link_b))
            ends.append((self.point(sp.link_a, sp.point_a, lower), self.point(sp.link_b, sp.point_b, lower)))
        return spring_gradient(self.g, robot.springs, ends, self.q)

    def with_springs(self, torques: list[Sym]) -> list[Sym]:
        """``torques + dV/dq``: what holds or moves the arm against its springs too."""
        return [t + s for t, s in zip(torques, self.spring_torques, strict=True)]

    @property
    def static_torques(self) -> list[Sym]:
        """Gravity plus springs: the torques that hold the arm still."""
        return self.with_springs(self.gravity)

    # --- the analytic form ---------------------------------------------------------------

    @cached_property
    def analysis(self):
        from ..analysis import analyze

        return analyze(self.robot)

    @cached_property
    def _generator_values(self) -> list[Sym | float]:
        """Each generator of the analysis' ring as a node (joint variables) or a number (radicals)."""
        values: list[Sym | float] = []
        for gen in self.analysis._derivation.algebra.generators:
            if gen.kind == "cos":
                values.append(self.g.cos(self.q[gen.joint]))
            elif gen.kind == "sin":
                values.append(self.g.sin(self.q[gen.joint]))
            elif gen.kind == "disp":
                values.append(self.q[gen.joint])
            elif gen.kind == "sqrt":
                values.append(math.sqrt(gen.value))
            else:  # pragma: no cover - the analysis of a numeric arm has no parameters
                raise ValueError(f"symbolic parameter {gen.name} in generated code")
        return values

    def _terms(self, polynomial) -> dict[tuple[int, ...], float]:
        """``{exponents of the joint variables: coefficient}``, radicals multiplied in."""
        values = self._generator_values
        terms: dict[tuple[int, ...], float] = {}
        for monomial, coeff in polynomial.items():
            c = float(Fraction(int(coeff.numerator), int(coeff.denominator)))
            key = []
            for v, e in zip(values, monomial, strict=True):
                if isinstance(v, float):
                    c *= v**e
                    key.append(0)
                else:
                    key.append(e)
            terms[tuple(key)] = terms.get(tuple(key), 0.0) + c
        return terms

    def polynomial(self, polynomial, horner: bool = False) -> Sym:
        """An expanded polynomial of the analysis (the terms above the tolerance) as a node: a sum
        of coefficient times product (products shared between terms and elements), or with
        ``horner`` nested by the most frequent variable first (multivariate Horner)."""
        terms = self._terms(polynomial)
        return self._horner(terms) if horner else self._monomials(terms)

    def _monomials(self, terms: dict[tuple[int, ...], float]) -> Sym:
        g, values = self.g, self._generator_values
        out = g.const(0.0)
        for monomial, c in sorted(terms.items()):
            term = g.const(1.0)
            key: tuple[int, ...] = ()
            for i, e in enumerate(monomial):
                for _ in range(e):
                    key = (*key, i)
                    if key not in self._products:
                        self._products[key] = term * values[i]
                    term = self._products[key]
            out = out + term * c
        return out

    def _horner(self, terms: dict[tuple[int, ...], float]) -> Sym:
        g, values = self.g, self._generator_values
        if not terms:
            return g.const(0.0)
        width = len(next(iter(terms)))
        counts = [sum(1 for m in terms if m[i]) for i in range(width)]
        best = max(range(width), key=counts.__getitem__)
        if counts[best] == 0:
            return g.const(sum(terms.values()))
        inner: dict[tuple[int, ...], float] = {}
        rest: dict[tuple[int, ...], float] = {}
        for m, c in terms.items():
            if m[best]:
                lower = (*m[:best], m[best] - 1, *m[best + 1:])
                inner[lower] = inner.get(lower, 0.0) + c
            else:
                rest[m] = c
        return self._horner(rest) + values[best] * self._horner(inner)

    def cos_of(self, k: int) -> Sym:
        return self.g.cos(self.q[k])

    def sin_of(self, k: int) -> Sym:
        return self.g.sin(self.q[k])

    def gim_analytic(self, horner: bool = False) -> list[list[Sym]]:
        n = self.n
        M = [[None] * n for _ in range(n)]
        for (i, j), element in self.analysis.gim.items():
            M[i - 1][j - 1] = M[j - 1][i - 1] = self.polynomial(element.polynomial, horner)
        return M

    def gravity_analytic(self, horner: bool = False) -> list[Sym]:
        return [self.polynomial(e.polynomial, horner) for e in self.analysis.gravity]

    # --- choices -------------------------------------------------------------------------

    @cached_property
    def gim(self) -> list[list[Sym]]:
        """The cheapest of the recursive, analytic and mixed GIM (analytic constants, recursive
        varying elements)."""
        recursive = self.gim_recursive()
        self.forms["gim"] = "recursive"
        if not self.analytic_allowed:
            return recursive
        analytic = self.gim_analytic()
        constant = {(i - 1, j - 1) for (i, j), e in self.analysis.gim.items() if e.classification != "varying"}
        mixed = [[analytic[i][j] if (max(i, j), min(i, j)) in constant else recursive[i][j]
                  for j in range(self.n)] for i in range(self.n)]
        candidates = {"recursive": recursive, "analytic": analytic, "analytic (Horner)": self.gim_analytic(True),
                      "mixed": mixed}
        return self.cheapest("gim", candidates, flat=lambda M: [x for row in M for x in row])

    @cached_property
    def gravity(self) -> list[Sym]:
        recursive = self.newton_euler(None, None)
        self.forms["gravity"] = "recursive"
        if not self.analytic_allowed:
            return recursive
        return self.cheapest("gravity", {"recursive": recursive, "analytic": self.gravity_analytic(),
                                         "analytic (Horner)": self.gravity_analytic(True)})

    @cached_property
    def analytic_allowed(self) -> bool:
        """Whether to try the analysis' expanded polynomials. Their size grows fast with ``n``,
        and fastest when angles are generic (no cosine or sine is 0 or 1): beyond 3 joints they
        are tried only when every angle of the model is a multiple of 15 degrees."""
        if not self.analytic or self.n > ANALYTIC_MAX_DOF:
            return False
        return self.n <= 3 or all(exact_angle(a).step is not None for a in model_angles(self.robot))

    def convective(self) -> list[Sym]:
        """``C(q, qd) qd`` from the chosen GIM: ``dI/dt qd - 1/2 d(qd^T I qd)/dq``."""
        n, qd = self.n, self.qd
        dM = self.gim_partials()
        Mdot = [[sum_nodes([dM[k][i][j] * qd[k] for k in range(n)]) for j in range(n)] for i in range(n)]
        out = []
        for i in range(n):
            quadratic = sum_nodes([dM[i][j][k] * (qd[j] * qd[k]) * (1.0 if j == k else 2.0)
                                   for j in range(n) for k in range(j, n)])
            out.append(sum_nodes([Mdot[i][j] * qd[j] for j in range(n)]) - quadratic * 0.5)
        return out

    def gim_partials(self) -> list[list[list[Sym]]]:
        """``dM[k][i][j] = d i_ij / d q_k`` of the chosen GIM (by differentiation of the graph)."""
        M, n = self.gim, self.n
        dM = [[[None] * n for _ in range(n)] for _ in range(n)]
        for k in range(n):
            for i in range(n):
                for j in range(i + 1):
                    dM[k][i][j] = dM[k][j][i] = self.g.diff(M[i][j], self.q[k])
        return dM

    def coriolis(self) -> list[list[Sym]]:
        """Christoffel symbols of the first kind of the chosen GIM times ``qd``:
        ``C_ij = sum_k 1/2 (d_k I_ij + d_j I_ik - d_i I_jk) qd_k``."""
        n, qd = self.n, self.qd
        dM = self.gim_partials()
        return [[sum_nodes([(dM[k][i][j] + dM[j][i][k] - dM[i][j][k]) * qd[k] for k in range(n)]) * 0.5
                 for j in range(n)] for i in range(n)]

    def inverse_dynamics(self, qdd: list[Sym] | None = None) -> list[Sym]:
        """The cheaper of the recursive Newton-Euler and ``I qdd + C qd + g`` (the latter only
        when the analytic forms are tried)."""
        key = "id" if qdd is None else "bias"
        qdd = self.qdd if qdd is None else qdd
        recursive = self.newton_euler(self.qd, qdd)
        self.forms[key] = "recursive"
        if not self.analytic_allowed:
            return recursive
        M, h, gr = self.gim, self.convective(), self.gravity
        assembled = [sum_nodes([M[i][j] * qdd[j] for j in range(self.n)]) + h[i] + gr[i] for i in range(self.n)]
        return self.cheapest(key, {"recursive": recursive, "assembled": assembled})

    def bias(self) -> list[Sym]:
        """``C qd + g + dV/dq``: the torques at zero acceleration."""
        zero = self.g.const(0.0)
        return self.with_springs(self.inverse_dynamics([zero] * self.n))

    def forward_dynamics(self) -> list[Sym]:
        """``qdd = I^{-1} (tau - C qd - g)`` by a generated LDL^T factorization of ``I``."""
        M, n = self.gim, self.n
        rhs = [t - b for t, b in zip(self.tau, self.bias(), strict=True)]
        L = [[None] * n for _ in range(n)]
        E = [[None] * n for _ in range(n)]  # E_ik = L_ik D_k
        inv_d = [None] * n
        for i in range(n):
            for j in range(i):
                s = M[i][j] - sum_nodes([E[i][k] * L[j][k] for k in range(j)])
                E[i][j] = s
                L[i][j] = s * inv_d[j]
            d = M[i][i] - sum_nodes([E[i][k] * L[i][k] for k in range(i)])
            if d.is_zero():
                raise ModelError("the joint moves only massless links (and has no armature), so its "
                                 "acceleration is undetermined", joint=self.robot.joint_names[i], field="inertial")
            inv_d[i] = 1.0 / d
        y = [None] * n
        for i in range(n):
            y[i] = rhs[i] - sum_nodes([L[i][k] * y[k] for k in range(i)])
        x = [None] * n
        for i in range(n - 1, -1, -1):
            x[i] = y[i] * inv_d[i] - sum_nodes([L[k][i] * x[k] for k in range(i + 1, n)])
        return x

    def cheapest(self, key: str, candidates: dict, flat=lambda xs: xs):
        """The candidate with the fewest operations; its name is kept in ``forms[key]``."""
        name = min(candidates, key=lambda c: total(self.g.count(flat(candidates[c]))))
        self.forms[key] = name
        return candidates[name]

    def form_of(self, what: str) -> str:
        """How the code of ``what`` was derived, in words (for comments and reports)."""
        gim_form = self.forms.get("gim", "recursive")
        if what == "gim":
            return f"{gim_form} GIM"
        if what == "gravity":
            return f"{self.forms.get('gravity', 'recursive')} gravity"
        if what == "id":
            return {"recursive": "recursive Newton-Euler"}.get(self.forms["id"], f"I qdd + C qd + g, {gim_form} GIM")
        if what == "fd":
            bias = {"recursive": "recursive Newton-Euler"}.get(self.forms["bias"], f"C qd + g of the {gim_form} GIM")
            return f"LDL^T of the {gim_form} GIM, bias by {bias}"
        return f"Christoffel symbols of the {gim_form} GIM"


def model_angles(robot: Robot) -> list[float]:
    """Every constant angle of the model: base and URDF roll-pitch-yaw, DH twists and offsets."""
    angles = list(robot.base.rpy)
    for joint in robot.joints:
        if joint.origin is not None:
            angles += list(joint.origin.rpy)
        if joint.dh is not None:
            angles += [joint.dh.alpha, joint.dh.theta]
    return angles


#: The analytic (expanded) forms are tried up to this many joints; beyond, the recursions win.
ANALYTIC_MAX_DOF = 7


def spring_gradient(g: Graph, springs, ends: list[tuple[Vec, Vec]], q: list[Sym]) -> list[Sym]:
    """``dV/dq`` of ``springs`` with ends at ``ends`` (``(x_a, x_b)`` per spring: nodes or floats in
    one frame, as functions of ``q``): ``sum_s (T_s / l_s) d_s^T dd_s/dq`` with ``d = x_a - x_b``.
    A zero free length makes ``T / l`` the stiffness (the energy ``k |d|^2 / 2`` is a polynomial:
    no square root); otherwise ``T / l = k (l - l_0) / l`` is zero where the ends meet, as
    :func:`dynsimp.core.springs.end_force` has it.

    Example:
        >>> from dynsimp.model import Spring
        >>> g = Graph()
        >>> x = g.input("q", 0)
        >>> spring = Spring("s", "base", (0, 0, 0), "l", (0, 0, 0), 10.0)
        >>> [t.op for t in spring_gradient(g, [spring], [([x, 0.0, 0.0], [0.0, 0.0, 0.0])], [x])]   # 10 x
        ['mul']
    """
    out: list[list[Sym]] = [[] for _ in q]
    for spring, (xa, xb) in zip(springs, ends, strict=True):
        d = [x if isinstance(x, Sym) else g.const(x) for x in (a - b for a, b in zip(xa, xb, strict=True))]
        if spring.free_length == 0.0:
            per_length: Sym | float = float(spring.stiffness)
        else:
            length = g.sqrt(sum_nodes([x * x for x in d]))
            per_length = g.ratio((length - float(spring.free_length)) * float(spring.stiffness), length)
        for j, qj in enumerate(q):
            stretch = sum_nodes([x * g.diff(x, qj) for x in d if not x.is_const])
            if isinstance(stretch, Sym) and not stretch.is_zero():
                out[j].append(stretch * per_length)
    return [sum_nodes(terms) if terms else g.const(0.0) for terms in out]


# ---------------------------------------------------------------------------------------------
# small linear algebra on nodes and floats (a float times a node folds zeros and ones)


def _mul(a, b):
    return a * b


def dot(u, v):
    terms = [_mul(a, b) for a, b in zip(u, v, strict=True) if not _is_zero(a) and not _is_zero(b)]
    return sum_nodes(terms) if terms else _zero_like(u, v)


def _is_zero(x) -> bool:
    return x.is_zero() if isinstance(x, Sym) else x == 0.0


def _zero_like(u, v):
    for x in [*u, *v]:
        if isinstance(x, Sym):
            return x.graph.const(0.0)
    return 0.0


def sum_nodes(terms):
    """Sum of a list of nodes, left to right (zeros fold away; an empty sum is 0.0)."""
    if not terms:
        return 0.0
    out = terms[0]
    for t in terms[1:]:
        out = out + t
    return out


def matvec(R, v):
    return [dot(row, v) for row in R]


def matTvec(R, v):
    return [dot([R[0][i], R[1][i], R[2][i]], v) for i in range(3)]


def cross(u, v):
    return [
        _sub(_mul2(u[1], v[2]), _mul2(u[2], v[1])),
        _sub(_mul2(u[2], v[0]), _mul2(u[0], v[2])),
        _sub(_mul2(u[0], v[1]), _mul2(u[1], v[0])),
    ]


def _mul2(a, b):
    if _is_zero(a) or _is_zero(b):
        return 0.0
    return a * b


def _sub(a, b):
    if isinstance(a, float) and a == 0.0:
        return -b
    if isinstance(b, float) and b == 0.0:
        return a
    return a - b


def add(u, v):
    return [a + b for a, b in zip(u, v, strict=True)]


def scale(c, v):
    return [c * x for x in v]


def sandwich(R, S):
    """``R S R^T`` for a symmetric ``S`` (upper triangle computed once)."""
    RS = [[dot(R[i], [S[0][j], S[1][j], S[2][j]]) for j in range(3)] for i in range(3)]
    out = [[None] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i, 3):
            out[i][j] = out[j][i] = dot(RS[i], R[j])
    return out


__all__ = ["ANALYTIC_MAX_DOF", "ArmGraph", "spring_gradient"]
