"""The analytic GIM and gravity vector by the DeNOC composite-body recursion, in exact polynomials.

Frames. ``F_k`` is the frame of joint ``k`` right after its motion (origin ``O_k`` on the axis;
``F_0`` is the world frame). A point of link ``k`` with coordinates ``r`` in its link frame sits
at ``post_k r`` in ``F_k``, and ``F_{k-1}`` sees ``F_k`` through
``T_k = post_{k-1} pre_k motion_k(q_k)`` (``post_0`` is the robot's base placement), the
placements of :mod:`dynsimp.model`.

Composite bodies (seed eqs. 8-11). Body ``i`` welded to everything beyond it has mass ``m~_i``,
first moment ``h~_i = d~_i`` and inertia ``I~_i``, both about ``O_i`` and in ``F_i`` -- so they
depend on ``q_{i+1}, ..., q_n`` only. From the tip, ``(m~, h~, I~)_i = body_i + T_{i+1}(m~, h~,
I~)_{i+1}``, where a rigid map ``x -> R x + p`` sends ``(m, h, I)`` to
``(m, R h + m p, R I R^T + 2 (p . R h) 1 - (R h) p^T - p (R h)^T + m (|p|^2 1 - p p^T))`` (the
parallel-axis theorem with the first moment): the 6x6 congruence ``A^T M~ A`` of eq. (8) written
with its 3x3 blocks.

Elements (seed eq. 7). Joint ``j``'s motion is a twist ``(w_j, v_j)`` -- the angular velocity
and the velocity of the frame origin per unit joint rate: ``(e_j, 0)`` for a revolute, ``(0,
e_j)`` for a prismatic joint in its own frame, carried to later frames by ``A`` (eq. 4). With the
composite body's momentum per unit rate of joint ``i``, ``A_i = m~ v_i + w_i x h~`` and
``B_i = I~ w_i + h~ x v_i`` (that is ``M~_i p_i``),

    i_ij = p_j^T A_ji^T M~_i p_i = v_j . A_i + w_j . B_i     (everything in F_i, j <= i)

and the gravity torque is ``g_i = -g . A_i`` (``-e_i . (d~_i x g)`` for a revolute joint,
``-e_i . (m~_i g)`` for a prismatic one). In ``F_i``, ``(w_j, v_j)`` depends on ``q_{j+1}, ...,
q_i`` and the composite on ``q_{i+1}, ..., q_n``, so ``i_ij`` is assembled without any
cancellation of variables that it does not contain.

Example:
    >>> from dynsimp import models
    >>> d = derive(models.planar2r(), ())
    >>> sorted(d.gim)
    [(0, 0), (1, 0), (1, 1)]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from fractions import Fraction

from sympy.polys.rings import PolyElement

from ..model import ModelError, Robot
from . import algebra as alg
from .algebra import Algebra, ExactAngle, Generator, exact_angle, exact_rational
from .parameters import Parameter, parameter_table
from .tolerance import DEFAULT_PRISMATIC_REFERENCE

Vector = list[PolyElement]
Matrix = list[list[PolyElement]]


@dataclass(frozen=True)
class SnappedAngle:
    """An angle of the model taken as an exact multiple of ``pi/12`` (see ``tolerance``).

    ``joint`` is 0-based (``None`` for the base placement), ``field`` is ``"rpy"`` (then
    ``component`` 0, 1, 2 is roll, pitch, yaw), ``"alpha"`` or ``"theta"``.
    """

    where: str
    value: float
    step: int
    joint: int | None = None
    field: str = "rpy"
    component: int = 0

    @property
    def exact(self) -> float:
        return self.step * math.pi / 12

    def __str__(self) -> str:
        return f"{self.where}: {self.value!r} -> {_pi_text(self.step)}"


def _pi_text(step: int) -> str:
    f = Fraction(step, 12)
    if f == 0:
        return "0"
    num = "pi" if abs(f.numerator) == 1 else f"{abs(f.numerator)}*pi"
    sign = "-" if f < 0 else ""
    return f"{sign}{num}" if f.denominator == 1 else f"{sign}{num}/{f.denominator}"


@dataclass
class Derivation:
    """Exact polynomials of one robot: ``gim[(i, j)]`` (0-based, ``i >= j``), ``gravity[i]``,
    the composite masses, and what was made symbolic or snapped."""

    algebra: Algebra
    gim: dict[tuple[int, int], PolyElement]
    gravity: list[PolyElement]
    composite_mass: list[PolyElement]
    parameters: dict[str, Parameter]
    snapped: tuple[SnappedAngle, ...]
    gravity_norm: float
    #: a gravity-only derivation (:func:`derive_gravity`): ``gim`` is empty and this holds, per
    #: joint, an upper bound of the size of the diagonal element ``i_ii`` the full derivation
    #: gives (``None``: the full derivation, the sizes are those of ``gim``)
    diagonal_bound: list[float] | None = None


class _Builder:
    def __init__(self, robot: Robot, symbolic: tuple[str, ...]) -> None:
        self.robot = robot
        table = parameter_table(robot)
        self.table = table
        self.symbolic = {name: table[name] for name in symbolic}
        self.by_role = {(p.joint, p.role, p.component): p for p in table.values()}
        self.snapped: list[SnappedAngle] = []
        self._angles: dict[str, ExactAngle] = {}
        self._collect_angles()
        self.algebra = Algebra(self._generators())

    # --- numbers -------------------------------------------------------------------------

    def _numeric_angles(self) -> list[tuple[str, float, int | None, str, int]]:
        robot, out = self.robot, []
        for i, (axis, value) in enumerate(zip("rpy", robot.base.rpy, strict=True)):
            out.append((f"base.rpy.{axis}", value, None, "rpy", i))
        for k, joint in enumerate(robot.joints):
            label = f"joint {k + 1} ({joint.name})"
            if robot.convention == "urdf":
                if joint.origin is None:
                    raise ModelError("URDF-style joint without an origin", joint=joint.name, field="origin")
                for i, (axis, value) in enumerate(zip(("roll", "pitch", "yaw"), joint.origin.rpy, strict=True)):
                    out.append((f"{label} origin {axis}", value, k, "rpy", i))
            else:
                if joint.dh is None:
                    raise ModelError(f"{robot.convention} DH robot, but the joint has no DH row", joint=joint.name,
                                     field="dh")
                if not self._is_symbolic(k, "alpha"):
                    out.append((f"{label} alpha", joint.dh.alpha, k, "alpha", 0))
                if not self._is_symbolic(k, "theta"):
                    out.append((f"{label} theta", joint.dh.theta, k, "theta", 0))
        return out

    def _collect_angles(self) -> None:
        for where, value, joint, fld, component in self._numeric_angles():
            angle = exact_angle(value)
            self._angles[where] = angle
            if angle.step is not None and float(value) != angle.step * math.pi / 12:
                self.snapped.append(SnappedAngle(where, float(value), angle.step, joint, fld, component))

    def _is_symbolic(self, joint: int, role: str, component: int = 0) -> bool:
        p = self.by_role.get((joint, role, component))
        return p is not None and p.name in self.symbolic

    def _generators(self) -> list[Generator]:
        import sympy

        gens: list[Generator] = []
        for k, joint in enumerate(self.robot.joints):
            q = sympy.Symbol(f"q{k + 1}")
            if joint.is_revolute:
                gens.append(Generator(f"_c{k + 1}", "cos", k, expr=sympy.cos(q)))
                gens.append(Generator(f"_s{k + 1}", "sin", k, partner=f"_c{k + 1}", expr=sympy.sin(q)))
            else:
                lim = joint.limits
                reach = max(abs(v) for v in (lim.lower, lim.upper) if v is not None) if (
                    lim.lower is not None or lim.upper is not None) else 0.0
                gens.append(Generator(f"_q{k + 1}", "disp", k, reference=reach or DEFAULT_PRISMATIC_REFERENCE,
                                      expr=q))
        for name, p in self.symbolic.items():
            symbol = sympy.Symbol(name)
            if p.is_angle:
                gens.append(Generator(f"_pc_{name}", "pcos", p.joint, expr=sympy.cos(symbol)))
                gens.append(Generator(f"_ps_{name}", "psin", p.joint, partner=f"_pc_{name}", expr=sympy.sin(symbol)))
            else:
                gens.append(Generator(name, "param", p.joint, expr=symbol))
        need2 = any(a.cos[1] or a.cos[3] or a.sin[1] or a.sin[3] for a in self._angles.values())
        need3 = any(a.cos[2] or a.cos[3] or a.sin[2] or a.sin[3] for a in self._angles.values())
        if need2:
            gens.append(Generator("_sqrt2", "sqrt", value=2, reference=math.sqrt(2), expr=sympy.sqrt(2)))
        if need3:
            gens.append(Generator("_sqrt3", "sqrt", value=3, reference=math.sqrt(3), expr=sympy.sqrt(3)))
        return gens

    def number(self, joint: int, role: str, component: int, value: float) -> PolyElement:
        p = self.by_role.get((joint, role, component))
        if p is not None and p.name in self.symbolic:
            return self.algebra.gen(p.name)
        return self.algebra.constant(exact_rational(value))

    def angle(self, where: str, joint: int | None = None, role: str | None = None) -> tuple[PolyElement, PolyElement]:
        if joint is not None and role is not None and self._is_symbolic(joint, role):
            name = self.by_role[(joint, role, 0)].name
            return self.algebra.gen(f"_pc_{name}"), self.algebra.gen(f"_ps_{name}")
        a = self._angles[where]
        return self.algebra.radical(a.cos), self.algebra.radical(a.sin)

    # --- transforms ----------------------------------------------------------------------

    def identity(self) -> tuple[Matrix, Vector]:
        z, o = self.algebra.zero, self.algebra.one
        return [[o, z, z], [z, o, z], [z, z, o]], [z, z, z]

    def rot(self, axis: int, cs: tuple[PolyElement, PolyElement]) -> Matrix:
        c, s = cs
        z, o = self.algebra.zero, self.algebra.one
        if axis == 0:
            return [[o, z, z], [z, c, -s], [z, s, c]]
        if axis == 1:
            return [[c, z, s], [z, o, z], [-s, z, c]]
        return [[c, -s, z], [s, c, z], [z, z, o]]

    def placements(self, k: int) -> tuple[tuple[Matrix, Vector], Vector, tuple[Matrix, Vector]]:
        """``pre``, ``axis`` and ``post`` of joint ``k`` (0-based) as exact ring objects."""
        robot, joint, z = self.robot, self.robot.joints[k], self.algebra.zero
        label = f"joint {k + 1} ({joint.name})"
        if robot.convention == "urdf":
            o = joint.origin
            rpy = [self.angle(f"{label} origin {a}") for a in ("roll", "pitch", "yaw")]
            R = alg.matmul(alg.matmul(self.rot(2, rpy[2]), self.rot(1, rpy[1])), self.rot(0, rpy[0]))
            p = [self.number(k, "origin", i, o.xyz[i]) for i in range(3)]
            axis = [self.algebra.constant(exact_rational(v)) for v in joint.axis]
            return (R, p), axis, self.identity()
        row = joint.dh
        axis = [z, z, self.algebra.one]
        rz = self.rot(2, self.angle(f"{label} theta", k, "theta"))
        rx = self.rot(0, self.angle(f"{label} alpha", k, "alpha"))
        b = self.number(k, "b", 0, row.b)
        a = self.number(k, "a", 0, row.a)
        if robot.convention == "standard":
            return (rz, [z, z, b]), axis, (rx, [a, z, z])
        if robot.convention == "modified":
            return compose((rx, [a, z, z]), (rz, [z, z, b])), axis, self.identity()
        raise ModelError(f"unknown convention {robot.convention!r}", field="convention")

    def base(self) -> tuple[Matrix, Vector]:
        rpy = [self.angle(f"base.rpy.{a}") for a in "rpy"]
        R = alg.matmul(alg.matmul(self.rot(2, rpy[2]), self.rot(1, rpy[1])), self.rot(0, rpy[0]))
        return R, [self.algebra.constant(exact_rational(v)) for v in self.robot.base.xyz]

    def motion(self, k: int, axis: Vector) -> tuple[Matrix, Vector]:
        z = self.algebra.zero
        if not self.robot.joints[k].is_revolute:
            q = self.algebra.gen(f"_q{k + 1}")
            return self.identity()[0], [alg._mul(q, u) for u in axis]
        c, s = self.algebra.gen(f"_c{k + 1}"), self.algebra.gen(f"_s{k + 1}")
        one_minus_c = self.algebra.one - c
        ux, uy, uz = axis
        skew = [[z, -uz, uy], [uz, z, -ux], [-uy, ux, z]]
        R = [[alg._mul(c, self.algebra.one if i == j else z) + alg._mul(s, skew[i][j])
              + alg._mul(one_minus_c, alg._mul(axis[i], axis[j])) for j in range(3)] for i in range(3)]
        return R, [z, z, z]

    def body(self, k: int, post: tuple[Matrix, Vector]) -> tuple[PolyElement, Vector, Matrix]:
        """Mass, first moment and inertia about ``O_k`` of link ``k``, in ``F_k``."""
        inertial = self.robot.links[k].inertial
        m = self.number(k, "mass", 0, inertial.mass)
        c = [self.number(k, "com", i, inertial.com[i]) for i in range(3)]
        ixx, iyy, izz, ixy, ixz, iyz = (self.number(k, "inertia", i, v) for i, v in enumerate(inertial.inertia))
        Ic = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
        h = alg.scale(m, c)
        cc = alg.dot(c, c)
        I_origin = [[Ic[i][j] + alg._mul(m, (cc if i == j else self.algebra.zero) - alg._mul(c[i], c[j]))
                     for j in range(3)] for i in range(3)]
        return self.shift(post, (m, h, I_origin))

    def shift(self, transform: tuple[Matrix, Vector], body: tuple[PolyElement, Vector, Matrix]):
        """``(m, h, I)`` seen through the rigid map ``x -> R x + p`` (see the module docstring)."""
        R, p = transform
        m, h, inertia = body
        reduce = self.algebra.reduce
        hy = [reduce(v) for v in alg.matvec(R, h)]
        Iy = alg.sandwich(R, inertia)
        if not any(p):
            return m, hy, [[reduce(v) for v in row] for row in Iy]
        ph2 = alg.dot(p, hy) * 2
        pp = alg.dot(p, p)
        h_new = [reduce(a + alg._mul(m, b)) for a, b in zip(hy, p, strict=True)]
        out = [[None] * 3 for _ in range(3)]
        for i in range(3):
            for j in range(i, 3):
                v = Iy[i][j] - alg._mul(hy[i], p[j]) - alg._mul(p[i], hy[j]) - alg._mul(m, alg._mul(p[i], p[j]))
                if i == j:
                    v = v + ph2 + alg._mul(m, pp)
                out[i][j] = out[j][i] = reduce(v)
        return m, h_new, out

    # --- the recursion -------------------------------------------------------------------

    def run(self, gravity_only: bool = False) -> Derivation:
        robot, n, A = self.robot, self.robot.dof, self.algebra
        previous_post = self.base()
        steps, posts, axes = [], [], []
        for k in range(n):
            pre, axis, post = self.placements(k)
            steps.append(compose(compose(previous_post, pre), self.motion(k, axis)))
            posts.append(post)
            axes.append(axis)
            previous_post = post
        if gravity_only:
            return self._run_gravity(steps, posts, axes)
        # composite bodies from the tip (eq. 8)
        composite: list = [None] * n
        for i in range(n - 1, -1, -1):
            m, h, inertia = self.body(i, posts[i])
            if i < n - 1:
                mc, hc, Ic = self.shift(steps[i + 1], composite[i + 1])
                m = m + mc
                h = alg.add(h, hc)
                inertia = [[inertia[r][c] + Ic[r][c] for c in range(3)] for r in range(3)]
            composite[i] = (m, h, inertia)
        # joint twists carried forward (eq. 4), gravity with them
        gravity = [A.constant(exact_rational(v)) for v in robot.gravity]
        twists: list[tuple[Vector, Vector]] = []
        gim: dict[tuple[int, int], PolyElement] = {}
        torques: list[PolyElement] = []
        z = A.zero
        for i in range(n):
            R, p = steps[i]
            twists = [self._carry(R, p, w, v) for w, v in twists]
            gravity = [A.reduce(x) for x in alg.matTvec(R, gravity)]
            own = (axes[i], [z, z, z]) if robot.joints[i].is_revolute else ([z, z, z], axes[i])
            twists.append(own)
            m, h, inertia = composite[i]
            w_i, v_i = own
            lin = alg.add(alg.scale(m, v_i), alg.cross(w_i, h))  # A_i = m~ v_i + w_i x h~
            ang = alg.add(alg.matvec(inertia, w_i), alg.cross(h, v_i))  # B_i = I~ w_i + h~ x v_i
            for j, (w_j, v_j) in enumerate(twists):
                value = A.reduce(alg.dot(v_j, lin) + alg.dot(w_j, ang))
                if i == j and robot.joints[i].armature:
                    value = value + A.constant(exact_rational(robot.joints[i].armature))
                gim[(i, j)] = value
            torques.append(A.reduce(-alg.dot(gravity, lin)))
        return Derivation(
            algebra=A,
            gim=gim,
            gravity=torques,
            composite_mass=[c[0] for c in composite],
            parameters=self.symbolic,
            snapped=tuple(self.snapped),
            gravity_norm=math.sqrt(sum(float(g) ** 2 for g in robot.gravity)),
        )

    def _run_gravity(self, steps, posts, axes) -> Derivation:
        """The gravity torques alone: composite masses and first moments carried down the chain
        (no second moments), and an upper bound of each diagonal GIM element's size for their
        tolerance scale, the composite inertias carried as bounds of their entries' sizes."""
        robot, n, A = self.robot, self.robot.dof, self.algebra
        bound = _Bounds(A)
        composite: list = [None] * n
        for i in range(n - 1, -1, -1):
            m, h, inertia = self.body(i, posts[i])
            inertia = [[bound.of(v) for v in row] for row in inertia]
            if i < n - 1:
                R, p = steps[i + 1]
                mc, hc, Ic = composite[i + 1]
                hy = [A.reduce(v) for v in alg.matvec(R, hc)]
                Rb = [[bound.of(v) for v in row] for row in R]
                pb, hb, mb = [bound.of(v) for v in p], [bound.of(v) for v in hy], bound.of(mc)
                for r in range(3):
                    for c in range(r, 3):
                        # R I R^T, then the parallel-axis terms of :meth:`shift`
                        v = bound.add(*(bound.mul(bound.mul(Rb[r][a], Ic[a][b]), Rb[c][b])
                                        for a in range(3) for b in range(3)))
                        v = bound.add(v, bound.mul(hb[r], pb[c]), bound.mul(pb[r], hb[c]),
                                      bound.mul(mb, bound.mul(pb[r], pb[c])))
                        if r == c:
                            v = bound.add(v, *(bound.mul(bound.mul(pb[a], hb[a]), (2.0, frozenset()))
                                               for a in range(3)),
                                          *(bound.mul(mb, bound.mul(pb[a], pb[a])) for a in range(3)))
                        inertia[r][c] = bound.add(inertia[r][c], v)
                        if r != c:
                            inertia[c][r] = bound.add(inertia[c][r], v)
                m = m + mc
                h = alg.add(h, [A.reduce(a + alg._mul(mc, b)) for a, b in zip(hy, p, strict=True)])
            composite[i] = (m, h, inertia)
        gravity = [A.constant(exact_rational(v)) for v in robot.gravity]
        torques, diagonal = [], []
        z = A.zero
        for i in range(n):
            R, _ = steps[i]
            gravity = [A.reduce(x) for x in alg.matTvec(R, gravity)]
            w_i, v_i = (axes[i], [z, z, z]) if robot.joints[i].is_revolute else ([z, z, z], axes[i])
            m, h, inertia = composite[i]
            lin = alg.add(alg.scale(m, v_i), alg.cross(w_i, h))
            torques.append(A.reduce(-alg.dot(gravity, lin)))
            # i_ii = v.A + w.(I w + h x v): all exact but the inertia's part, bounded
            exact = A.reduce(alg.dot(v_i, lin) + alg.dot(w_i, alg.cross(h, v_i)))
            wb = [bound.of(x) for x in w_i]
            part = bound.add(bound.of(exact), *(bound.mul(bound.mul(wb[a], inertia[a][b]), wb[b])
                                                for a in range(3) for b in range(3)))
            armature = abs(float(exact_rational(robot.joints[i].armature))) if robot.joints[i].armature else 0.0
            # a margin over the rounding of the float sums (the bound only needs to be one)
            diagonal.append((part[0] + armature) * (1 + 1e-9))
        return Derivation(
            algebra=A,
            gim={},
            gravity=torques,
            composite_mass=[c[0] for c in composite],
            parameters=self.symbolic,
            snapped=tuple(self.snapped),
            gravity_norm=math.sqrt(sum(float(g) ** 2 for g in robot.gravity)),
            diagonal_bound=diagonal,
        )

    def _carry(self, R: Matrix, p: Vector, w: Vector, v: Vector) -> tuple[Vector, Vector]:
        """A twist given in ``F_{i-1}`` expressed in ``F_i`` (``x_{i-1} = R x_i + p``)."""
        reduce = self.algebra.reduce
        w_new = [reduce(x) for x in alg.matTvec(R, w)]
        v_new = [reduce(x) for x in alg.matTvec(R, alg.add(v, alg.cross(w, p)))]
        return w_new, v_new


class _Bounds:
    """Upper bounds of the size (:meth:`Algebra.size`) of reduced polynomials, with the sines
    they may contain: a pair ``(bound, sines)``. Reduction is a ring map, so the reduced sum or
    product of two polynomials is that of their reduced forms: the size of a sum is at most the
    sum of the sizes, that of a product at most the product of the sizes (a term's size is
    multiplicative), and reducing the product turns ``s^2`` of a sine both factors hold into
    ``1 - c^2``, at most doubling it; a radical's square keeps its size (``sqrt(r)^2 = r``)."""

    def __init__(self, algebra: Algebra) -> None:
        self.algebra = algebra
        self._sines = tuple(i for i, g in enumerate(algebra.generators) if g.kind in ("sin", "psin"))

    def of(self, p: PolyElement) -> tuple[float, frozenset]:
        """The exact size of ``p`` reduced, and its sines."""
        p = self.algebra.reduce(p)
        sines = frozenset(i for i in self._sines if any(m[i] for m in p))
        return self.algebra.size(p), sines

    @staticmethod
    def add(*terms: tuple[float, frozenset]) -> tuple[float, frozenset]:
        return sum(t[0] for t in terms), frozenset().union(*(t[1] for t in terms))

    @staticmethod
    def mul(a: tuple[float, frozenset], b: tuple[float, frozenset]) -> tuple[float, frozenset]:
        if not a[0] or not b[0]:
            return 0.0, frozenset()
        return a[0] * b[0] * 2.0 ** len(a[1] & b[1]), a[1] | b[1]


def compose(first: tuple[Matrix, Vector], second: tuple[Matrix, Vector]) -> tuple[Matrix, Vector]:
    """The rigid map ``first o second`` (``x -> R1 (R2 x + p2) + p1``)."""
    R1, p1 = first
    R2, p2 = second
    return alg.matmul(R1, R2), alg.add(alg.matvec(R1, p2), p1)


def snapped_robot(robot: Robot, snapped: tuple[SnappedAngle, ...]) -> Robot:
    """``robot`` with its snapped angles replaced by the floats nearest their exact values: the
    model an analysis describes exactly (for cross-checks with other engines).

    Example:
        >>> from dynsimp.model import DHRow, Joint, Link, Inertial, Robot
        >>> arm = Robot("a", (Joint("j1", "revolute", dh=DHRow(alpha=1.5708)),),
        ...             (Link("l1", Inertial(1.0, (0.1, 0, 0), (0.01, 0.01, 0.01, 0, 0, 0))),), "standard")
        >>> s = _Builder(arm, ()).snapped
        >>> snapped_robot(arm, tuple(s)).joints[0].dh.alpha == math.pi / 2
        True
    """
    joints = list(robot.joints)
    base = robot.base
    for s in snapped:
        exact = s.step * math.pi / 12
        if s.joint is None:
            rpy = list(base.rpy)
            rpy[s.component] = exact
            base = replace(base, rpy=tuple(rpy))
            continue
        joint = joints[s.joint]
        if s.field == "rpy":
            rpy = list(joint.origin.rpy)
            rpy[s.component] = exact
            joints[s.joint] = replace(joint, origin=replace(joint.origin, rpy=tuple(rpy)))
        else:
            joints[s.joint] = replace(joint, dh=replace(joint.dh, **{s.field: exact}))
    return robot.replace(joints=tuple(joints), base=base)


def snapped_angles(robot: Robot) -> tuple[SnappedAngle, ...]:
    """The angles of ``robot`` the derivation makes exact multiples of ``pi/12`` (no symbols kept).

    Example:
        >>> from dynsimp import models
        >>> snapped_angles(models.planar2r())
        ()
    """
    return tuple(_Builder(robot, ()).snapped)


def derive(robot: Robot, symbolic: tuple[str, ...]) -> Derivation:
    """Exact polynomials of the GIM and the gravity torques of ``robot``, keeping the resolved
    parameter names ``symbolic`` (see :func:`dynsimp.analysis.parameters.resolve_symbolic`)."""
    return _Builder(robot, symbolic).run()


def derive_gravity(robot: Robot, symbolic: tuple[str, ...]) -> Derivation:
    """The gravity torques of ``robot`` alone, the same polynomials :func:`derive` gives, without
    the GIM (no second moments carried: a fraction of the work with every parameter symbolic).
    ``gim`` is empty; ``diagonal_bound`` bounds the size of each diagonal GIM element from above,
    so a gravity term larger than the tolerance times the scale it gives is kept by
    :func:`derive`'s scale too (see :func:`dynsimp.analysis.analyze_gravity`).

    Example:
        >>> from dynsimp import models
        >>> arm = models.saha3()
        >>> derive_gravity(arm, ("m2", "a2")).gravity == derive(arm, ("m2", "a2")).gravity
        True
    """
    return _Builder(robot, symbolic).run(gravity_only=True)



def with_values(derivation: Derivation, robot: Robot, keep: tuple[str, ...] = ()) -> Derivation | None:
    """``derivation`` with its symbolic parameters but ``keep`` replaced by the model's numbers:
    exactly what ``derive(robot, keep)`` gives, without deriving again (a command that shows the
    conditions on the inertial parameters, their alternatives with the kinematics symbolic and
    the numeric formulas needs one derivation, not three).

    The derivation is exact polynomial arithmetic, and a parameter enters it only through
    :meth:`_Builder.number` (its exact rational, or its generator) or, for an angle, through
    :meth:`_Builder.angle` (its exact cosine and sine, or the generators ``cos``/``sin`` of it).
    Sending each generator to its value is a ring map that respects the square rules
    (``s^2 = 1 - c^2``, ``sqrt(r)^2 = r``: the value of a symbolic angle's cosine and sine is an
    exact cosine and sine), so applied to every result and reduced again it gives the same
    polynomials the derivation with those numbers from the start gives (the reduced form is
    unique: at most the first power of each sine and radical). ``None`` when the generators do
    not match (``keep`` not among the symbolic parameters).

    Example:
        >>> from dynsimp import models
        >>> arm = models.planar2r()
        >>> numeric = with_values(derive(arm, ("m2", "c2x")), arm)
        >>> numeric.gim == derive(arm, ()).gim, numeric.parameters
        (True, {})
        >>> every = derive(arm, ("m2", "c2x", "a1", "alpha1"))   # a length and an angle evaluated
        >>> with_values(every, arm, ("m2", "c2x")).gim == derive(arm, ("m2", "c2x")).gim
        True
    """
    if any(name not in derivation.parameters for name in keep):
        return None
    target = _Builder(robot, tuple(keep))
    old, new = derivation.algebra, target.algebra
    images: list[PolyElement] = []
    for g in old.generators:
        if g.name in new.index:  # a joint variable, a radical, a parameter kept
            images.append(new.gen(g.name))
        elif g.kind == "param" and g.name in derivation.parameters:
            p = derivation.parameters[g.name]
            images.append(target.number(p.joint, p.role, p.component, p.value))
        elif g.kind in ("pcos", "psin") and g.name[4:] in derivation.parameters:
            p = derivation.parameters[g.name[4:]]
            where = f"joint {p.joint + 1} ({robot.joints[p.joint].name}) {p.role}"
            images.append(target.angle(where)[0 if g.kind == "pcos" else 1])
        else:
            return None  # not the same generators but for the parameters: derive again
    evaluate = _ring_map(images, new)
    return replace(
        derivation,
        algebra=new,
        gim={key: evaluate(p) for key, p in derivation.gim.items()},
        gravity=[evaluate(p) for p in derivation.gravity],
        composite_mass=[evaluate(p) for p in derivation.composite_mass],
        parameters=dict(target.symbolic),
        snapped=tuple(target.snapped),
    )


def _ring_map(images: list[PolyElement], new: Algebra):
    """The map sending generator ``i`` of a polynomial's ring to ``images[i]`` (of ``new``'s
    ring), reduced there. A generator whose image is one term (itself, a number) moves its
    exponent over in one matrix product; the rare image of several terms (``cos 15 deg``, a sum
    of radicals) is multiplied out for the terms that contain it."""
    import numpy as np

    ring = new.ring
    count = len(images)
    shift = np.zeros((count, ring.ngens), dtype=np.int64)  # old exponents -> new exponents
    values: dict[int, object] = {}  # generators that go to a number times a monomial: the number
    vanish, several = [], []
    for i, image in enumerate(images):
        if not image:
            vanish.append(i)
        elif len(image) == 1:
            ((monomial, coeff),) = image.items()
            shift[i] = monomial
            if coeff != 1:
                values[i] = coeff
        else:
            several.append(i)
    scaled = sorted(values)

    def evaluate(p: PolyElement) -> PolyElement:
        if not p:
            return ring.zero
        monomials, coeffs = list(p.keys()), list(p.values())
        exponents = np.array(monomials, dtype=np.int64).reshape(len(monomials), count)
        moved = (exponents @ shift).tolist()
        dead = exponents[:, vanish].any(axis=1).tolist() if vanish else [False] * len(monomials)
        spread = exponents[:, several].any(axis=1).tolist() if several else [False] * len(monomials)
        powers = exponents[:, scaled].tolist() if scaled else None
        factors: dict[tuple, object] = {}
        out = ring.zero.copy()
        extra = []
        zero = ring.domain.zero
        for r, coeff in enumerate(coeffs):
            if dead[r]:
                continue
            if powers is not None:
                key = tuple(powers[r])
                factor = factors.get(key)
                if factor is None:
                    factor = ring.domain.one
                    for i, e in zip(scaled, key, strict=True):
                        if e:
                            factor = factor * values[i] ** e
                    factors[key] = factor
                coeff = coeff * factor
            target = tuple(moved[r])
            if not spread[r]:
                out[target] = out.get(target, zero) + coeff
                continue
            term = ring.zero.copy()
            term[target] = coeff
            for i in several:
                if monomials[r][i]:
                    term = term * images[i] ** monomials[r][i]
            extra.append(term)
        out.strip_zero()
        return new.reduce(out + sum(extra, ring.zero) if extra else out)

    return evaluate
