"""Exact polynomial arithmetic for the analytic GIM: the ring, exact constants, reduction.

Every quantity of the derivation is a polynomial over the rationals in

* ``c_k, s_k`` -- the cosine and sine of a revolute joint angle ``q_k``,
* ``q_k`` itself for a prismatic joint (its displacement),
* the symbolic parameters (``m3``, ``c3x``, ``a2``, ...), a symbolic angle as its cosine and sine,
* ``sqrt(2)`` and ``sqrt(3)`` when a snapped angle needs them (``cos(pi/4)``, ``cos(pi/6)``, ...).

After every product the polynomial is reduced modulo ``s_k^2 = 1 - c_k^2`` (and
``sqrt(2)^2 = 2``, ...). The reduced monomials ``c_k^a s_k^e`` (``e`` in {0, 1}) are linearly
independent functions of ``q_k``, so a reduced polynomial is zero exactly when the function is,
and "depends on joint k" is decided by looking at the monomials.

Example:
    >>> alg = Algebra([Generator("c1", "cos", 0), Generator("s1", "sin", 0, partner="c1")])
    >>> c, s = alg.gens
    >>> alg.reduce(c * c + s * s)
    1
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import sympy
from sympy.polys.domains import QQ
from sympy.polys.rings import PolyElement, PolyRing

from .tolerance import snapped_step

# cos(k pi/12) for k = 0..6 as (rational, sqrt2, sqrt3, sqrt6) coefficients
_COS_FIRST_QUADRANT = (
    (Fraction(1), Fraction(0), Fraction(0), Fraction(0)),
    (Fraction(0), Fraction(1, 4), Fraction(0), Fraction(1, 4)),
    (Fraction(0), Fraction(0), Fraction(1, 2), Fraction(0)),
    (Fraction(0), Fraction(1, 2), Fraction(0), Fraction(0)),
    (Fraction(1, 2), Fraction(0), Fraction(0), Fraction(0)),
    (Fraction(0), Fraction(-1, 4), Fraction(0), Fraction(1, 4)),
    (Fraction(0), Fraction(0), Fraction(0), Fraction(0)),
)

Radical = tuple[Fraction, Fraction, Fraction, Fraction]
"""An exact number ``a + b sqrt(2) + c sqrt(3) + d sqrt(6)``."""


def exact_rational(value: float) -> Fraction:
    """The exact rational of a float's shortest representation.

    Example:
        >>> exact_rational(0.425), exact_rational(1e-3)
        (Fraction(17, 40), Fraction(1, 1000))
    """
    if isinstance(value, int | Fraction):
        return Fraction(value)
    return Fraction(repr(float(value)))


def cos_multiple(k: int) -> Radical:
    """``cos(k pi/12)`` exactly.

    Example:
        >>> cos_multiple(4)[0], cos_multiple(18)
        (Fraction(1, 2), (Fraction(0, 1), Fraction(0, 1), Fraction(0, 1), Fraction(0, 1)))
    """
    k %= 24
    if k > 12:
        k = 24 - k
    if k > 6:
        return tuple(-v for v in _COS_FIRST_QUADRANT[12 - k])  # type: ignore[return-value]
    return _COS_FIRST_QUADRANT[k]


@dataclass(frozen=True)
class ExactAngle:
    """An angle's exact cosine and sine; ``step`` is ``k`` when it snapped to ``k pi/12``."""

    value: float
    cos: Radical
    sin: Radical
    step: int | None

    @property
    def exact(self) -> sympy.Expr:
        """The angle as SymPy sees it: ``k*pi/12`` if snapped, else the float's rational."""
        if self.step is None:
            return sympy.Rational(repr(float(self.value)))
        return sympy.Rational(self.step, 12) * sympy.pi


def exact_angle(angle: float) -> ExactAngle:
    """Cosine and sine of an angle from a model file, exact after snapping (see ``tolerance``).

    Example:
        >>> a = exact_angle(1.5708)
        >>> a.step, a.cos[0], a.sin[0]
        (6, Fraction(0, 1), Fraction(1, 1))
        >>> exact_angle(0.3).step is None
        True
    """
    step = snapped_step(float(angle))
    if step is not None:
        return ExactAngle(float(angle), cos_multiple(step), cos_multiple(6 - step), step)
    zero = Fraction(0)
    return ExactAngle(
        float(angle),
        (exact_rational(math.cos(angle)), zero, zero, zero),
        (exact_rational(math.sin(angle)), zero, zero, zero),
        None,
    )


def rational_radical(value: Fraction) -> Radical:
    zero = Fraction(0)
    return (Fraction(value), zero, zero, zero)


@dataclass(frozen=True)
class Generator:
    """One variable of the ring.

    ``kind`` is ``"cos"``/``"sin"`` (of joint ``joint``'s angle), ``"disp"`` (a prismatic
    displacement), ``"param"`` (a symbolic parameter), ``"pcos"``/``"psin"`` (of a symbolic angle
    parameter) or ``"sqrt"`` (``value`` is the square); a sine names its cosine as ``partner``.
    ``reference`` is the magnitude used for term sizes (see :mod:`dynsimp.analysis.tolerance`).
    """

    name: str
    kind: str
    joint: int | None = None
    value: int = 0
    reference: float = 1.0
    partner: str | None = None
    expr: sympy.Expr | None = field(default=None, compare=False)

    @property
    def is_joint_variable(self) -> bool:
        return self.kind in ("cos", "sin", "disp")


class Algebra:
    """The polynomial ring of one analysis, with reduction modulo the trigonometric identities.

    Joint-variable generators must come first, so that the leading part of a monomial says which
    joint variables a term contains.
    """

    def __init__(self, generators: list[Generator]) -> None:
        self.generators = tuple(generators)
        names = [g.name for g in generators] or ["_unused"]
        self.ring = PolyRing(names, QQ)
        self.gens: tuple[PolyElement, ...] = tuple(self.ring.gens) if generators else ()
        self.zero = self.ring.zero
        self.one = self.ring.one
        self.index = {g.name: i for i, g in enumerate(generators)}
        self.joint_generator_count = sum(1 for g in generators if g.is_joint_variable)
        if any(g.is_joint_variable for g in generators[self.joint_generator_count :]):
            raise ValueError("joint-variable generators must come first")
        # square rules: generator index -> polynomial its square equals
        self._square_rules: dict[int, PolyElement] = {}
        by_name = self.index
        for i, g in enumerate(generators):
            if g.kind in ("sin", "psin"):
                c = self.gens[by_name[g.partner]]
                self._square_rules[i] = self.one - c * c
            elif g.kind == "sqrt":
                self._square_rules[i] = self.one * g.value
        self._rule_indices = tuple(self._square_rules)
        self._reduction_factors: dict[tuple, tuple] = {}
        self.references = tuple(float(g.reference) for g in generators)
        self._sized = tuple((i, r) for i, r in enumerate(self.references) if r != 1.0)
        self._radicals = {g.value: self.gens[i] for i, g in enumerate(generators) if g.kind == "sqrt"}

    def gen(self, name: str) -> PolyElement:
        return self.gens[self.index[name]]

    def constant(self, value: Fraction | int | float) -> PolyElement:
        """A rational constant (a float is taken at its shortest representation)."""
        if isinstance(value, float):
            value = exact_rational(value)
        value = Fraction(value)
        return self.ring.ground_new(QQ(value.numerator, value.denominator))

    def radical(self, value: Radical) -> PolyElement:
        """``a + b sqrt(2) + c sqrt(3) + d sqrt(6)`` as a ring element."""
        a, b, c, d = value
        out = self.constant(a)
        if b or d:
            r2 = self._radicals[2]
            out = out + r2 * self.constant(b)
        if c or d:
            r3 = self._radicals[3]
            out = out + r3 * self.constant(c)
        if d:
            out = out + self._radicals[2] * self._radicals[3] * self.constant(d)
        return out

    def reduce(self, p: PolyElement) -> PolyElement:
        """``p`` modulo ``s_k^2 = 1 - c_k^2`` and ``sqrt(r)^2 = r`` (one pass suffices: the
        replacements contain no reducible generator)."""
        rules = self._rule_indices
        if not rules or not p:
            return p
        if not any(m[i] > 1 for m in p for i in rules):
            return p
        kept = self.ring.zero.copy()
        zero = self.ring.domain.zero
        square_rules = self._square_rules
        factors = self._reduction_factors
        for m, coeff in p.items():
            high = tuple((i, m[i]) for i in rules if m[i] > 1)
            if not high:
                kept[m] = kept.get(m, zero) + coeff
                continue
            # the product of the rules' powers, as (monomial, coefficient) terms: remembered, the
            # same powers recur in every term
            factor = factors.get(high)
            if factor is None:
                poly = self.ring.one
                for i, e in high:
                    poly = poly * square_rules[i] ** (e // 2)
                factor = factors[high] = tuple(poly.items())
            low = list(m)
            for i, e in high:
                low[i] = e % 2
            for fm, fc in factor:  # low * factor, added in place (no intermediate polynomials)
                key = tuple(a + b for a, b in zip(low, fm, strict=True))
                kept[key] = kept.get(key, zero) + coeff * fc
        kept.strip_zero()
        return kept

    def size(self, p: PolyElement) -> float:
        """Total size of the terms of ``p`` (see :mod:`dynsimp.analysis.tolerance`), summed exactly
        and rounded once: the same float whatever the order of the terms (the derivation and the
        evaluation of a more symbolic one give the same polynomials, not the same order)."""
        return math.fsum(self.term_size(m, c) for m, c in p.items())

    def term_size(self, monomial: tuple[int, ...], coeff) -> float:
        size = abs(coeff.numerator / coeff.denominator)
        # only the generators whose reference is not 1 (a factor 1.0 changes no bit of the product)
        for i, r in self._sized:
            e = monomial[i] if i < len(monomial) else 0
            if e:
                size *= r**e
        return size


# ---------------------------------------------------------------------------------------------
# small dense linear algebra over the ring, skipping zeros and constants where it pays


def _mul(a: PolyElement, b: PolyElement) -> PolyElement:
    if not a or not b:
        return a.ring.zero
    if a.is_ground:
        return b.mul_ground(a.LC) if a.LC != 1 else b
    if b.is_ground:
        return a.mul_ground(b.LC) if b.LC != 1 else a
    return a * b


def dot(u, v) -> PolyElement:
    out = u[0].ring.zero
    for a, b in zip(u, v, strict=True):
        if a and b:
            out = out + _mul(a, b)
    return out


def matvec(R, v) -> list[PolyElement]:
    return [dot(row, v) for row in R]


def matTvec(R, v) -> list[PolyElement]:
    return [dot([R[0][i], R[1][i], R[2][i]], v) for i in range(3)]


def matmul(A, B) -> list[list[PolyElement]]:
    cols = [[B[0][j], B[1][j], B[2][j]] for j in range(3)]
    return [[dot(A[i], cols[j]) for j in range(3)] for i in range(3)]


def cross(u, v) -> list[PolyElement]:
    return [
        _mul(u[1], v[2]) - _mul(u[2], v[1]),
        _mul(u[2], v[0]) - _mul(u[0], v[2]),
        _mul(u[0], v[1]) - _mul(u[1], v[0]),
    ]


def add(u, v) -> list[PolyElement]:
    return [a + b for a, b in zip(u, v, strict=True)]


def scale(c: PolyElement, v) -> list[PolyElement]:
    return [_mul(c, a) for a in v]


def sandwich(R, S) -> list[list[PolyElement]]:
    """``R S R^T`` for a symmetric ``S`` (only the upper triangle is computed)."""
    RS = matmul(R, S)
    out = [[None] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i, 3):
            v = dot(RS[i], R[j])
            out[i][j] = v
            out[j][i] = v
    return out
