"""The analysis object: classified, compact formulas of every GIM element and gravity torque.

Example:
    >>> from dynsimp import models
    >>> from dynsimp.analysis import analyze
    >>> a = analyze(models.planar2r())
    >>> a.element(2, 1).classification, a.element(2, 1).depends_on
    ('varying', (2,))
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Any

import sympy
from sympy.polys.rings import PolyElement

from ..model import Robot
from .derive import Derivation, SnappedAngle
from .parameters import Parameter
from .tolerance import RELATIVE_TOLERANCE

CLASSES = ("zero", "constant", "varying")


class Element:
    """One GIM element ``i_ij`` (``kind == "gim"``) or gravity torque ``g_i`` (``"gravity"``).

    ``classification`` is ``"zero"``, ``"constant"`` or ``"varying"`` and ``depends_on`` the
    sorted 1-based joints whose variable appears; both count only terms above the tolerance
    (:mod:`dynsimp.analysis.tolerance`). The dropped terms' total size is ``residual`` (in the
    element's unit; ``residual_by_joint[k]`` for those containing joint ``k``'s variable), their
    formula stays in :attr:`full_expression`. ``expression`` and ``latex`` are compact: expanded
    over the products of ``cos``/``sin`` of the joint angles and powers of prismatic displacements
    that occur, with the coefficient of each collected.
    """

    def __init__(self, analysis: Analysis, kind: str, index: tuple[int, ...], polynomial: PolyElement,
                 scale: float) -> None:
        self._analysis = analysis
        self.kind = kind
        self.index = index
        self.scale = scale
        self.full_polynomial = polynomial
        algebra = analysis._derivation.algebra
        threshold = RELATIVE_TOLERANCE * scale
        kept = polynomial.ring.zero.copy()
        residual, by_joint = 0.0, {}
        joints_seen: set[int] = set()
        nj = algebra.joint_generator_count
        gens = algebra.generators
        for monomial, coeff in polynomial.items():
            joints = {gens[g].joint + 1 for g in range(nj) if monomial[g]}
            size = algebra.term_size(monomial, coeff)
            if size > threshold:
                kept[monomial] = coeff
                joints_seen |= joints
            else:
                residual += size
                for k in joints:
                    by_joint[k] = by_joint.get(k, 0.0) + size
        self.polynomial = kept
        self.depends_on: tuple[int, ...] = tuple(sorted(joints_seen))
        self.residual = residual
        self.residual_by_joint: dict[int, float] = dict(sorted(by_joint.items()))
        if not kept:
            self.classification = "zero"
        elif not self.depends_on:
            self.classification = "constant"
        else:
            self.classification = "varying"

    @property
    def row(self) -> int:
        return self.index[0]

    @property
    def col(self) -> int:
        return self.index[-1]

    @property
    def name(self) -> str:
        """``i_32`` or ``g_2`` (1-based)."""
        if self.kind == "gim":
            return f"i_{self.index[0]}{self.index[1]}" if max(self.index) < 10 else f"i_{self.index[0]},{self.index[1]}"
        return f"g_{self.index[0]}"

    @property
    def latex_name(self) -> str:
        if self.kind == "gim":
            sep = "" if max(self.index) < 10 else ","
            return f"i_{{{self.index[0]}{sep}{self.index[1]}}}"
        return f"g_{{{self.index[0]}}}"

    @cached_property
    def expression(self) -> sympy.Expr:
        """The element as a SymPy expression in ``q1..qn`` and the symbolic parameters."""
        return self._analysis._to_expr(self.polynomial)

    @cached_property
    def full_expression(self) -> sympy.Expr:
        """Like :attr:`expression` but with the terms below the tolerance kept."""
        return self._analysis._to_expr(self.full_polynomial)

    @cached_property
    def latex(self) -> str:
        """LaTeX in the seed's notation (``\\theta_k``, ``b_k``, ``m_k``, ``I_k^{xx}``, ``a_k``, ...)."""
        return self._analysis._latex(self.expression)

    def evaluate(self, q, **parameters: float) -> float:
        """The element's value at configuration ``q`` (and numbers for symbolic parameters)."""
        return float(self._analysis._evaluate(self.polynomial, q, parameters))

    def to_dict(self) -> dict[str, Any]:
        head = {"row": self.index[0], "col": self.index[1]} if self.kind == "gim" else {"joint": self.index[0]}
        return {
            **head,
            "class": self.classification,
            "depends_on": list(self.depends_on),
            "expression": str(self.expression),
            "latex": self.latex,
        }

    def __repr__(self) -> str:
        deps = ", ".join(map(str, self.depends_on))
        return f"<{self.name}: {self.classification}{f' in q{deps}' if deps else ''}, {len(self.polynomial)} terms>"


class ClassifiedGIM:
    """What an analysis answers from its ``robot`` and its classified lower-triangle elements
    ``gim`` (keyed ``(i, j)``, 1-based, ``i >= j``): shared by serial and closed-loop analyses."""

    robot: Any
    gim: dict

    @property
    def dof(self) -> int:
        return self.robot.dof

    def element(self, i: int, j: int) -> Any:
        """GIM element ``i_ij`` (1-based; ``i_ij = i_ji``)."""
        i, j = max(i, j), min(i, j)
        if not 1 <= j <= i <= self.dof:
            raise IndexError(f"no element i_{i}{j} in a {self.dof}x{self.dof} GIM")
        return self.gim[(i, j)]

    @property
    def elements(self) -> list:
        """The lower-triangle GIM elements, row by row."""
        return list(self.gim.values())

    @property
    def coriolis_vanishes(self) -> bool:
        """True exactly when the whole GIM is constant, so the convective-inertia terms vanish."""
        return all(e.classification != "varying" for e in self.gim.values())

    @property
    def is_diagonal(self) -> bool:
        """True when every off-diagonal element is zero."""
        return all(e.classification == "zero" for (i, j), e in self.gim.items() if i != j)


class Analysis(ClassifiedGIM):
    """Every lower-triangle GIM element and every gravity torque of a robot, classified.

    Elements are addressed 1-based as in the paper: ``analysis.element(3, 2)`` is ``i_32`` (and
    ``element(2, 3)`` the same one), ``analysis.gravity[0]`` is ``g_1``. ``coriolis_vanishes`` is
    true exactly when no GIM element varies. Renders as LaTeX in a notebook; see also
    :meth:`to_dict`, :meth:`to_latex`, :meth:`to_table`.
    """

    def __init__(self, robot: Robot, derivation: Derivation) -> None:
        self.robot = robot
        self._derivation = derivation
        n = robot.dof
        self.variables: tuple[sympy.Symbol, ...] = tuple(sympy.Symbol(f"q{k + 1}") for k in range(n))
        self.parameters: dict[str, Parameter] = dict(derivation.parameters)
        self.symbols: dict[str, sympy.Symbol] = {name: sympy.Symbol(name) for name in self.parameters}
        self.snapped: tuple[SnappedAngle, ...] = derivation.snapped
        algebra = derivation.algebra
        # a gravity-only derivation: bounds of the diagonal's sizes (see analyze_gravity)
        diag_size = derivation.diagonal_bound or [algebra.size(derivation.gim[(i, i)]) for i in range(n)]
        self.gim: dict[tuple[int, int], Element] = {}
        for (i, j), poly in sorted(derivation.gim.items()):
            scale = math.sqrt(diag_size[i] * diag_size[j])
            self.gim[(i + 1, j + 1)] = Element(self, "gim", (i + 1, j + 1), poly, scale)
        self.gravity: list[Element] = []
        for i, poly in enumerate(derivation.gravity):
            scale = derivation.gravity_norm * math.sqrt(algebra.size(derivation.composite_mass[i]) * diag_size[i])
            self.gravity.append(Element(self, "gravity", (i + 1,), poly, scale))

    # --- access --------------------------------------------------------------------------

    @property
    def symbolic(self) -> tuple[str, ...]:
        """The parameter names kept symbolic."""
        return tuple(self.parameters)

    @property
    def values(self) -> dict[str, float]:
        """The model's numbers for the symbolic parameters (to substitute back)."""
        return {name: p.value for name, p in self.parameters.items()}


    def gim_matrix(self) -> sympy.Matrix:
        """The symmetric GIM as a SymPy matrix."""
        n = self.dof
        return sympy.Matrix(n, n, lambda r, c: self.element(r + 1, c + 1).expression)

    def gravity_vector(self) -> sympy.Matrix:
        return sympy.Matrix([g.expression for g in self.gravity])

    # --- conversion ----------------------------------------------------------------------

    @cached_property
    def _generator_exprs(self) -> list[sympy.Expr]:
        return [g.expr for g in self._derivation.algebra.generators]

    def _to_expr(self, polynomial: PolyElement) -> sympy.Expr:
        algebra = self._derivation.algebra
        nj = algebra.joint_generator_count
        exprs = self._generator_exprs
        groups: dict[tuple[int, ...], list[tuple[tuple[int, ...], object]]] = {}
        for monomial, coeff in polynomial.items():
            groups.setdefault(monomial[:nj], []).append((monomial[nj:], coeff))

        def power(g: int, e: int) -> sympy.Expr:
            return exprs[g] ** e if e > 1 else exprs[g]

        terms = []
        for joint_part, members in sorted(groups.items(), key=lambda kv: (sum(kv[0]), kv[0])):
            # collect the coefficient of this product of cos/sin/displacements; pull out the
            # parameters common to all its terms, and a simple common number
            common = [min(m[g] for m, _ in members) for g in range(len(members[0][0]))] if len(members) > 1 else None
            inner = []
            for rest, coeff in members:
                if common is not None:
                    rest = tuple(e - c for e, c in zip(rest, common, strict=True))
                factor = sympy.Rational(int(coeff.numerator), int(coeff.denominator))
                inner.append(sympy.Mul(factor, *[power(g + nj, e) for g, e in enumerate(rest) if e]))
            coefficient = sympy.Add(*inner)
            if common is not None:
                if all(sympy.Rational(int(c.numerator), int(c.denominator)).q <= 12 for _, c in members):
                    coefficient = sympy.factor_terms(coefficient)
                coefficient = sympy.Mul(*[power(g + nj, e) for g, e in enumerate(common) if e], coefficient)
            trig = [power(g, e) for g, e in enumerate(joint_part) if e]
            terms.append(sympy.Mul(coefficient, *trig))
        return sympy.Add(*terms)

    @cached_property
    def _latex_names(self) -> dict[sympy.Symbol, str]:
        names: dict[sympy.Symbol, str] = {}
        for k, (q, joint) in enumerate(zip(self.variables, self.robot.joints, strict=True)):
            names[q] = f"\\theta_{{{k + 1}}}" if joint.is_revolute else f"b_{{{k + 1}}}"
        for name, p in self.parameters.items():
            names[self.symbols[name]] = p.latex
        return names

    def _latex(self, expr: sympy.Expr) -> str:
        return sympy.latex(_decimals(expr), symbol_names=self._latex_names, fold_func_brackets=True)

    def _evaluate(self, polynomial: PolyElement, q, parameters: dict[str, float]) -> float:
        algebra = self._derivation.algebra
        missing = [name for name in self.parameters if name not in parameters]
        values = {**{n: self.values[n] for n in missing}, **parameters}
        point = []
        for g in algebra.generators:
            if g.kind == "cos":
                point.append(math.cos(q[g.joint]))
            elif g.kind == "sin":
                point.append(math.sin(q[g.joint]))
            elif g.kind == "disp":
                point.append(float(q[g.joint]))
            elif g.kind == "param":
                point.append(float(values[g.name]))
            elif g.kind == "pcos":
                point.append(math.cos(values[g.name[4:]]))
            elif g.kind == "psin":
                point.append(math.sin(values[g.name[4:]]))
            else:
                point.append(math.sqrt(g.value))
        total = 0.0
        for monomial, coeff in polynomial.items():
            term = coeff.numerator / coeff.denominator
            for v, e in zip(point, monomial, strict=True):
                if e:
                    term *= v**e
            total += term
        return total

    # --- rendering -----------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``dynsimp analyze --json`` (issue 3's schema).

        Example:
            >>> from dynsimp import models
            >>> from dynsimp.analysis import analyze
            >>> d = analyze(models.planar2r()).to_dict()
            >>> sorted(d), [e["class"] for e in d["gim"]]
            (['coriolis_vanishes', 'dof', 'gim', 'gravity', 'joints', 'robot'], ['varying', 'varying', 'constant'])
        """
        return {
            "robot": self.robot.name,
            "dof": self.dof,
            "joints": [
                {"index": k + 1, "type": j.type, "name": j.name} for k, j in enumerate(self.robot.joints)
            ],
            "gim": [e.to_dict() for e in self.gim.values()],
            "gravity": [g.to_dict() for g in self.gravity],
            "coriolis_vanishes": self.coriolis_vanishes,
        }

    def to_latex(self) -> str:
        """An ``aligned`` block with every element and torque and its dependence."""
        lines = []
        for e in [*self.gim.values(), *self.gravity]:
            lines.append(f"{e.latex_name} &= {e.latex} && \\text{{{_describe(e, self.robot)}}}")
        return "\\begin{aligned}\n" + " \\\\\n".join(lines) + "\n\\end{aligned}"

    def _repr_latex_(self) -> str:
        return "$$" + self.to_latex() + "$$"

    def to_table(self, max_chars: int = 240):
        """A Rich table: element, class, joints it depends on, compact expression."""
        from rich.markup import escape  # model names are text, not markup
        from rich.table import Table

        title = f"{escape(self.robot.name)}: GIM elements and gravity torques"
        if self.parameters:
            title += f" (symbolic: {escape(', '.join(self.parameters))})"
        table = Table(title=title, caption=self._caption())
        table.add_column("element", style="bold")
        table.add_column("class")
        table.add_column("depends on")
        table.add_column("expression", overflow="fold")
        colours = {"zero": "green", "constant": "cyan", "varying": "yellow"}
        for e in [*self.gim.values(), *self.gravity]:
            text = str(_decimals(e.expression))
            if len(text) > max_chars:
                text = text[:max_chars] + f" ... ({len(e.polynomial)} terms)"
            deps = ", ".join(f"q{k}" for k in e.depends_on) or "-"
            table.add_row(e.name, f"[{colours[e.classification]}]{e.classification}[/]", deps, text)
        return table

    def _caption(self) -> str:
        parts = [f"Coriolis/centrifugal terms vanish: {'yes' if self.coriolis_vanishes else 'no'}"]
        if self.snapped:
            parts.append("snapped angles: " + "; ".join(map(str, self.snapped)))
        return ". ".join(parts)

    def __repr__(self) -> str:
        counts = {c: sum(e.classification == c for e in self.gim.values()) for c in CLASSES}
        return (
            f"<Analysis of {self.robot.name}: {self.dof}x{self.dof} GIM, "
            + ", ".join(f"{v} {k}" for k, v in counts.items())
            + f"; coriolis_vanishes={self.coriolis_vanishes}>"
        )


def _describe(e: Element, robot: Robot) -> str:
    if e.classification != "varying":
        return e.classification
    names = ", ".join(f"$\\theta_{{{k}}}$" if robot.joints[k - 1].is_revolute else f"$b_{{{k}}}$" for k in e.depends_on)
    return f"varying in {names}"


def _decimals(expr: sympy.Expr, digits: int = 6) -> sympy.Expr:
    """Rationals with large denominators (decimals from a file) shown as rounded decimals."""
    swap = {r: sympy.Float(r, digits) for r in expr.atoms(sympy.Rational) if r.q > 12}
    return expr.xreplace(swap) if swap else expr

