"""Exact conditions of a goal, and their alternatives, from the symbolic analysis.

After the analysis has written an element as ``sum_b f_b(q) C_b(params)`` over independent
products ``f_b`` of cosines, sines and prismatic displacements, the element is constant exactly
when every ``C_b`` with a non-constant ``f_b`` vanishes, and zero when the constant one does too.
Each ``C_b = 0`` is a condition; with the kinematic parameters symbolic as well, a ``C_b`` that
factors shows the alternatives (``a2 = 0`` *or* a mass centre on an axis). Masses are taken as
positive, so a bare mass factor is divided out.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import sympy

from ..analysis import analyze
from ..analysis.parameters import parameter_table
from ..model import Robot
from .requirements import Goal


@dataclass(frozen=True)
class Condition:
    """``expression = 0``; ``kind`` is ``"inertial"`` or ``"kinematic"``; ``source`` the element."""

    expression: sympy.Expr
    latex: str
    kind: str
    source: str

    def to_dict(self) -> dict:
        """``equation`` is ``Eq(<expression>, 0)``, which ``sympy.sympify`` parses."""
        return {"equation": f"Eq({sympy.sstr(self.expression)}, 0)", "latex": f"{self.latex} = 0", "kind": self.kind}

    @property
    def text(self) -> str:
        return f"{sympy.sstr(self.expression)} = 0"


def _coefficients(analysis, element, goal_kind: str) -> list[sympy.Expr]:
    """The parameter coefficients that must vanish for one element (see the module docstring)."""
    algebra = analysis._derivation.algebra
    nj = algebra.joint_generator_count
    groups: dict[tuple[int, ...], object] = {}
    for monomial, coeff in element.polynomial.items():
        joint_part = monomial[:nj]
        if goal_kind == "constant" and not any(joint_part):
            continue
        rest = (0,) * nj + monomial[nj:]
        part = groups.setdefault(joint_part, element.polynomial.ring.zero.copy())
        part[rest] = coeff
    return [analysis._to_expr(p) for _, p in sorted(groups.items())]


def _is_mass(factor: sympy.Expr, masses: set[sympy.Symbol]) -> bool:
    return factor in masses or (factor.is_Pow and factor.base in masses)


def _strip(expr: sympy.Expr, masses: set[sympy.Symbol]) -> tuple[sympy.Expr, tuple[sympy.Expr, ...]]:
    """``expr`` without numeric and mass factors, and its remaining factors (remembered: the same
    coefficient recurs across elements and terms, a 7-joint arm's gravity has 152 and 21 distinct,
    and factoring is most of the conditions' work)."""
    return _stripped(expr, frozenset(masses))


@functools.lru_cache(maxsize=4096)
def _stripped(expr: sympy.Expr, masses: frozenset[sympy.Symbol]) -> tuple[sympy.Expr, tuple[sympy.Expr, ...]]:
    _, factors = sympy.factor_list(sympy.expand(expr))
    kept = [f for f, _ in factors if f.free_symbols and not _is_mass(f, masses)]
    return sympy.Mul(*kept), tuple(kept)


def _readable(expr: sympy.Expr) -> sympy.Expr:
    """Small exact coefficients stay exact; the huge rationals that arbitrary decimals produce
    become 10-digit decimals scaled so that the largest coefficient is 1."""
    symbols = sorted(expr.free_symbols, key=str)
    if not symbols:
        return expr
    poly = sympy.Poly(expr, *symbols)
    coeffs = [sympy.Rational(c) for c in poly.coeffs()]
    if all(c.q <= 10**4 and abs(c.p) <= 10**6 for c in coeffs):
        return expr
    biggest = max(abs(float(c)) for c in coeffs)
    return sympy.Add(
        *[
            sympy.Float(float(c) / biggest, 10) * sympy.Mul(*[s**e for s, e in zip(symbols, monom, strict=True)])
            for monom, c in zip(poly.monoms(), coeffs, strict=True)
        ]
    )


@functools.lru_cache(maxsize=4096)
def _key(expr: sympy.Expr) -> str:
    """The same text for expressions that differ by a constant factor."""
    symbols = sorted(expr.free_symbols, key=str)
    return sympy.sstr(sympy.Poly(expr, *symbols).monic().as_expr()) if symbols else "0"


def _element_requirements(robot: Robot, goal: Goal, analysis) -> list[tuple[str, list[sympy.Expr]]]:
    """Per element that the goal constrains: its label and the coefficients that must vanish."""
    entries = goal.entries(robot.dof)  # a partial goal: only its part
    asked = {(row, col): kind for kind, row, col in entries if kind != "balanced"}
    balanced = {row for kind, row, _ in entries if kind == "balanced"}
    found = []
    for (i, j), element in analysis.gim.items():
        if (i, j) in asked:
            found.append((element.name, _coefficients(analysis, element, asked[(i, j)])))
    found += [(g.name, _coefficients(analysis, g, "zero")) for k, g in enumerate(analysis.gravity, 1) if k in balanced]
    return [(label, [c for c in coeffs if c != 0]) for label, coeffs in found]


def element_conditions(robot: Robot, goal: Goal, analysis=None) -> dict[str, list[Condition]]:
    """Per constrained element (``"i_32"``, ``"g_2"``), its exact conditions, kinematics kept
    (``analysis``: ``analyze(robot, symbolic="inertial")``, if already derived).

    Example:
        >>> from dynsimp import models
        >>> found = element_conditions(models.planar2r(), Goal.parse("invariant"))
        >>> {label: [c.text for c in conds] for label, conds in found.items()}
        {'i_11': ['c2y = 0', '5*c2x + 2 = 0'], 'i_21': ['c2y = 0', '5*c2x + 2 = 0'], 'i_22': []}
    """
    analysis = analyze(robot, symbolic="inertial") if analysis is None else analysis
    masses = {analysis.symbols[f"m{k}"] for k in range(1, robot.dof + 1)}
    found: dict[str, list[Condition]] = {}
    for label, coefficients in _element_requirements(robot, goal, analysis):
        kept: dict[str, Condition] = {}
        for coefficient in coefficients:
            expr, _ = _strip(coefficient, masses)
            if expr.free_symbols and _key(expr) not in kept:
                readable = _readable(expr)
                kept[_key(expr)] = Condition(readable, analysis._latex(readable), "inertial", label)
        found[label] = list(kept.values())
    return found


def goal_conditions(robot: Robot, goal: Goal, per_element: dict[str, list[Condition]] | None = None) -> list[Condition]:
    """An independent set of exact conditions on the inertial parameters for the whole goal,
    kinematics kept (``per_element``: :func:`element_conditions`, if already computed).

    Example:
        >>> from dynsimp import models
        >>> [c.text for c in goal_conditions(models.planar2r(), Goal.parse("invariant"))]
        ['c2y = 0', '5*c2x + 2 = 0']
    """
    per_element = element_conditions(robot, goal) if per_element is None else per_element
    unique: dict[str, Condition] = {}
    for conditions in per_element.values():
        for c in conditions:
            unique.setdefault(_key(c.expression), c)
    return _independent(robot, list(unique.values()))


def goal_alternatives(robot: Robot, goal: Goal, analysis=None) -> list[list[Condition]]:
    """Where an element's conditions share a factor: the alternative ways to meet them.

    With every kinematic parameter symbolic, an element whose coefficients all contain a common
    factor (say ``a2``) can be met either by that factor vanishing (a kinematic change) or by all
    the cofactors vanishing. Each alternative is a list of conditions that hold together
    (``analysis``: ``analyze(robot, symbolic="all")``, if already derived).

    Example:
        >>> from dynsimp import models
        >>> alts = goal_alternatives(models.planar2r(), Goal.parse("invariant"))
        >>> [[c.text for c in alt] for alt in alts]
        [['a1 = 0'], ['c2y = 0', 'a2 + c2x = 0']]
    """
    analysis = analyze(robot, symbolic="all") if analysis is None else analysis
    table = parameter_table(robot)
    masses = {analysis.symbols[f"m{k}"] for k in range(1, robot.dof + 1)}

    def condition(expr: sympy.Expr, source: str) -> Condition:
        # kinematic only when no inertial parameter can meet it
        names = {str(s) for s in expr.free_symbols}
        kinematic = not any(table[name].is_inertial for name in names if name in table)
        expr = _readable(expr)
        return Condition(expr, analysis._latex(expr), "kinematic" if kinematic else "inertial", source)

    alternatives: list[list[Condition]] = []
    keys: set[tuple[str, ...]] = set()
    for label, coefficients in _element_requirements(robot, goal, analysis):
        coefficients = [c for c in coefficients if c.free_symbols]
        if not coefficients:
            continue
        # the factors all of the element's conditions share: those of the smallest one that
        # divide every other (cheaper than a chain of multivariate gcds)
        symbols = sorted(set().union(*(c.free_symbols for c in coefficients)), key=str)
        polys = [sympy.Poly(c, *symbols) for c in coefficients]
        smallest = min(polys, key=lambda p: len(p.terms()))
        _, candidates = _strip(smallest.as_expr(), masses)
        factors = [
            f for f in candidates if all(p.rem(sympy.Poly(f, *symbols)).is_zero for p in polys if p is not smallest)
        ]
        if not factors:
            continue
        common = sympy.Mul(*factors)
        options = [[condition(f, label)] for f in sorted(factors, key=sympy.default_sort_key)]
        rest: dict[str, Condition] = {}
        for p in polys:
            cofactor, _ = _strip(sympy.cancel(p.as_expr() / common), masses)
            if cofactor.free_symbols:
                rest.setdefault(_key(cofactor), condition(sympy.factor(cofactor), label))
        if rest:
            options.append(list(rest.values()))
        for option in options:
            key = tuple(sorted(sympy.sstr(c.expression) for c in option))
            if key not in keys:
                keys.add(key)
                alternatives.append(option)
    return alternatives


def _independent(robot: Robot, conditions: list[Condition]) -> list[Condition]:
    """Drop conditions implied linearly by earlier ones.

    Each condition is linear in the barycentric parameters (mass, first moment, inertia about
    the link origin), so its coefficient vector is recovered exactly by least squares from its
    values at random parameter sets; a condition whose vector lies in the span of the kept ones
    adds nothing.
    """
    if len(conditions) < 2:
        return conditions
    n = robot.dof
    rng = np.random.default_rng(3)
    samples = 10 * n + 8
    m = rng.uniform(0.5, 2.0, (samples, n))
    c = rng.normal(size=(samples, n, 3))
    inertia = rng.normal(size=(samples, n, 6))
    values: dict[str, np.ndarray] = {}
    phi = np.zeros((samples, n, 10))
    for k in range(n):
        values[f"m{k + 1}"] = m[:, k]
        for a, axis in enumerate("xyz"):
            values[f"c{k + 1}{axis}"] = c[:, k, a]
        for a, comp in enumerate(("xx", "yy", "zz", "xy", "xz", "yz")):
            values[f"I{k + 1}{comp}"] = inertia[:, k, a]
        cc = (c[:, k] ** 2).sum(axis=1)
        phi[:, k, 0] = m[:, k]
        phi[:, k, 1:4] = m[:, k, None] * c[:, k]
        diag = [(0, 0), (1, 1), (2, 2)]
        for a, (p, q) in enumerate(diag):
            phi[:, k, 4 + a] = inertia[:, k, a] + m[:, k] * (cc - c[:, k, p] * c[:, k, q])
        for a, (p, q) in enumerate([(0, 1), (0, 2), (1, 2)]):
            phi[:, k, 7 + a] = inertia[:, k, 3 + a] - m[:, k] * c[:, k, p] * c[:, k, q]
    design = np.hstack([phi.reshape(samples, -1), np.ones((samples, 1))])
    kept: list[Condition] = []
    vectors: list[np.ndarray] = []
    for cond in conditions:
        symbols = sorted(cond.expression.free_symbols, key=str)
        f = sympy.lambdify(symbols, cond.expression, "numpy")
        y = np.broadcast_to(np.asarray(f(*[values[str(s)] for s in symbols]), dtype=float), (samples,))
        vector, *_ = np.linalg.lstsq(design, y, rcond=None)
        vector /= np.linalg.norm(vector) or 1.0
        stacked = np.array([*vectors, vector])
        if np.linalg.matrix_rank(stacked, tol=1e-8) > len(vectors):
            kept.append(cond)
            vectors.append(vector)
    return kept
