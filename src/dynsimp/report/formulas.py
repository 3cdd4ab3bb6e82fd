"""Formulas for people: GIM elements compacted into sums of angles and typeset as MathML.

The analysis writes each element as a polynomial in ``cos``/``sin`` of the joint angles (the
product form the terminal prints). Products of trigonometric functions of several joints read
better as functions of sums of angles: ``cos θ2 cos θ3 - sin θ2 sin θ3`` is ``cos(θ2 + θ3)`` and
``cos² θ2`` is ``(1 + cos 2θ2)/2``. :func:`compact` tries SymPy's Fu rewrites -- ``TR8``
(products to sums, then expanded: the Fourier form) and ``TR10i`` (sums of products to functions
of summed angles) -- and keeps whichever prints shortest, after checking numerically that it
equals the product form (it always should: the rewrites are identities).

:func:`mathml` prints an expression as presentation MathML in the seed's notation (``θ_k`` for a
revolute joint's angle, ``b_k`` for a prismatic joint's displacement, ``m_k``, ``I_k^{xx}`` ...
for symbolic parameters), which browsers render natively; numbers rounded to 4 significant
digits, ``cos 2θ₂`` without brackets around a single (multiple of an) angle.

Example:
    >>> import sympy
    >>> q2, q3 = sympy.symbols("q2 q3")
    >>> compact(sympy.cos(q2) * sympy.cos(q3) - sympy.sin(q2) * sympy.sin(q3))
    cos(q2 + q3)
    >>> "<msub><mi>&#952;</mi><mn>2</mn></msub>" in mathml(sympy.cos(2 * q2), {q2: "theta_2"})
    True
"""

from __future__ import annotations

import html.entities
import math
import random
import re

import sympy
from sympy.printing.mathml import MathMLPresentationPrinter
from sympy.simplify.fu import TR8, TR10i

__all__ = ["TermPrinter", "analysis_names", "compact", "equation_html", "formula_html", "formula_terms", "mathml",
           "printed_length"]

#: Significant digits of the numbers typeset in formulas (the JSON output keeps them exact).
DIGITS = 4

#: Elements with more terms than this are shown in product form, and those with more than
#: ``FOURIER_MAX_TERMS`` are not tried in Fourier form: the rewrites grow quickly with the number
#: of terms (measured on PUMA 560: the Fourier form won only on short elements) and the report
#: must stay fast on 6- and 7-joint arms.
COMPACT_MAX_TERMS = 24
FOURIER_MAX_TERMS = 12


def printed_length(expr: sympy.Expr) -> int:
    """How long an expression reads: characters of its string with numbers rounded as typeset."""
    return len(sympy.sstr(_rounded(expr)))


def compact(expr: sympy.Expr) -> sympy.Expr:
    """The shortest of the product form, the sum-of-angles (Fourier) form and the combined form.

    Every candidate is checked against ``expr`` at random values of its symbols; a candidate
    that differs (it cannot, but a check is cheap) is dropped.

    Example:
        >>> import sympy
        >>> q2 = sympy.Symbol("q2")
        >>> compact(sympy.cos(q2) ** 2 - sympy.sin(q2) ** 2)
        cos(2*q2)
        >>> compact(sympy.cos(q2) ** 2 / 2)  # the Fourier form cos(2*q2)/4 + 1/4 is longer
        cos(q2)**2/2
    """
    if not isinstance(expr, sympy.Expr) or not expr.has(sympy.cos, sympy.sin):
        return expr
    if len(sympy.Add.make_args(expr)) > COMPACT_MAX_TERMS:
        return expr
    terms = len(sympy.Add.make_args(expr))
    candidates = [TR10i(expr)]
    if terms <= FOURIER_MAX_TERMS:
        candidates.append(sympy.expand(TR8(expr)))
    best = expr
    for candidate in candidates:
        if printed_length(candidate) < printed_length(best) and _equal(candidate, expr):
            best = candidate
    return best


def _equal(a: sympy.Expr, b: sympy.Expr, points: int = 3) -> bool:
    """Whether two expressions agree at a few random values of their symbols (to 1e-9)."""
    symbols = sorted(a.free_symbols | b.free_symbols, key=str)
    fa, fb = sympy.lambdify(symbols, a, "math"), sympy.lambdify(symbols, b, "math")
    rng = random.Random(7)
    for _ in range(points):
        x = [rng.uniform(-3.0, 3.0) for _ in symbols]
        va, vb = float(fa(*x)), float(fb(*x))
        if not math.isclose(va, vb, rel_tol=1e-9, abs_tol=1e-9 * (1.0 + abs(va))):
            return False
    return True


def _rounded(expr: sympy.Expr) -> sympy.Expr:
    """Non-integer numbers as decimals of :data:`DIGITS` significant digits."""
    swap = {}
    for r in expr.atoms(sympy.Rational, sympy.Float):
        if isinstance(r, sympy.Integer):
            continue
        swap[r] = sympy.Float(float(f"{float(r):.{DIGITS}g}"), DIGITS + 2)
    return expr.xreplace(swap) if swap else expr


def analysis_names(analysis) -> dict[sympy.Symbol, str]:
    """Names in the seed's notation for an analysis's symbols: ``theta_2``, ``b_3``, ``I_3^xx``.

    These are SymPy symbol names, which the MathML printer splits into sub- and superscripts.
    """
    names: dict[sympy.Symbol, str] = {}
    for k, (q, joint) in enumerate(zip(analysis.variables, analysis.robot.joints, strict=True), start=1):
        names[q] = f"theta_{k}" if joint.is_revolute else f"b_{k}"
    for name, parameter in analysis.parameters.items():
        latex = parameter.latex.replace("\\", "").replace("{", "").replace("}", "")
        names[analysis.symbols[name]] = latex
    return names


class _Printer(MathMLPresentationPrinter):
    """SymPy's presentation printer with rounded numbers and ``cos 2θ`` for simple arguments."""

    def _print_Float(self, expr):
        mn = self.dom.createElement("mn")
        mn.appendChild(self.dom.createTextNode(f"{float(expr):.{DIGITS}g}"))
        return mn

    def _print_Symbol(self, sym, style="plain"):
        # subscripts are numbers (link and joint indices): <mn>, which MathML sets upright
        element = super()._print_Symbol(sym, style)
        for node in element.getElementsByTagName("mi")[1:]:
            text = node.firstChild.data if node.firstChild is not None else ""
            if text.isdigit():
                node.tagName = node.nodeName = "mn"
        return element

    def _thin_space(self):
        space = self.dom.createElement("mspace")
        space.setAttribute("width", "0.17em")
        return space

    def _name(self, function):
        name = self.dom.createElement("mi")
        name.appendChild(self.dom.createTextNode(type(function).__name__))
        return name

    def _applied(self, head, argument):
        """``head`` (a function's name, or its power) applied to ``argument``, set as in print."""
        row = self.dom.createElement("mrow")
        apply = self.dom.createElement("mo")
        apply.appendChild(self.dom.createTextNode("\u2061"))  # function application
        row.appendChild(head)
        row.appendChild(apply)
        row.appendChild(self._thin_space())
        row.appendChild(self._print(argument))
        return row

    def _print_Function(self, e):
        if isinstance(e, (sympy.cos, sympy.sin)) and _simple_argument(e.args[0]):
            return self._applied(self._name(e), e.args[0])
        return super()._print_Function(e)

    def _print_Pow(self, e):
        # cos²θ: the exponent on the function name, as in print
        base = e.base
        trig = isinstance(base, (sympy.cos, sympy.sin))
        if trig and e.exp.is_Integer and e.exp > 0 and _simple_argument(base.args[0]):
            sup = self.dom.createElement("msup")
            sup.appendChild(self._name(base))
            sup.appendChild(self._print(e.exp))
            return self._applied(sup, base.args[0])
        return super()._print_Pow(e)


def _simple_argument(arg: sympy.Expr) -> bool:
    """A symbol or an integer multiple of one: printed without brackets (``cos 2θ₂``)."""
    if arg.is_Symbol:
        return True
    return bool(arg.is_Mul and len(arg.args) == 2 and arg.args[0].is_Integer and arg.args[1].is_Symbol)


_NAMED_ENTITY = re.compile(r"&([A-Za-z][A-Za-z0-9]*);")
_XML_ENTITIES = {"amp", "lt", "gt", "quot", "apos"}


def _character(match: re.Match) -> str:
    """A named HTML entity (``&InvisibleTimes;``) as its character, so the MathML is also XML."""
    name = match.group(1)
    if name in _XML_ENTITIES:
        return match.group(0)
    return html.entities.html5.get(name + ";", match.group(0))


def mathml(expr: sympy.Expr, names: dict[sympy.Symbol, str] | None = None, display: bool = False) -> str:
    """``expr`` as one ``<math>`` element of presentation MathML (numbers rounded).

    ``names`` renames symbols (SymPy-style names: ``theta_2``, ``I_3^xx``); ``display`` sets it as
    a block.
    """
    expr = sympy.sympify(expr)
    if names:
        expr = expr.xreplace({s: sympy.Symbol(n) for s, n in names.items() if s in expr.free_symbols})
    body = _NAMED_ENTITY.sub(_character, _Printer().doprint(_rounded(expr)))
    mode = ' display="block"' if display else ""
    return f'<math xmlns="http://www.w3.org/1998/Math/MathML"{mode}>{body}</math>'


class TermPrinter:
    """Presentation MathML of the terms of a sum, fast on sums of hundreds of terms.

    SymPy's printer builds a DOM per call (a few milliseconds per term: 3 s for the 805 terms
    of Panda's ``i_11``). The terms here are products of a number and a few factors (``cos θ2``,
    ``sin² θ3``, ``b_3``, ``m_3``) that recur from term to term, so each distinct factor is
    printed once by the SymPy printer above and the products are joined with invisible times;
    any other term is printed whole by SymPy.

    Example:
        >>> import sympy
        >>> q2 = sympy.Symbol("q2")
        >>> printer = TermPrinter({q2: "theta_2"})
        >>> negative, text = printer.term(-3 * sympy.cos(q2) ** 2)
        >>> negative, text.count("<mn>3</mn>"), len(printer.cache)
        (True, 1, 1)
    """

    def __init__(self, names: dict[sympy.Symbol, str] | None = None) -> None:
        self.names = names or {}
        self.cache: dict[sympy.Expr, str] = {}

    def whole(self, expr: sympy.Expr) -> str:
        """Any expression, by SymPy's printer, without the ``<math>`` wrapper."""
        text = mathml(expr, self.names)
        return text[text.index(">") + 1 : -len("</math>")]

    def factor(self, f: sympy.Expr) -> str:
        if f not in self.cache:
            self.cache[f] = self.whole(f)
        return self.cache[f]

    def term(self, term: sympy.Expr) -> tuple[bool, str]:
        """``(negative, mathml of |term|)``."""
        coeff, rest = term.as_coeff_Mul()
        negative = bool(coeff < 0)
        coeff = -coeff if negative else coeff
        factors = [] if rest == 1 else list(sympy.Mul.make_args(rest))
        simple = all(f.is_Symbol or isinstance(f, (sympy.cos, sympy.sin))
                     or (f.is_Pow and f.exp.is_Integer and f.exp > 0) for f in factors)
        if not simple:
            return negative, self.whole(-term if negative else term)
        parts = [] if coeff == 1 and factors else [f"<mn>{_number(coeff)}</mn>"]
        parts += [self.factor(f) for f in sorted(factors, key=sympy.default_sort_key)]
        return negative, "<mrow>" + "<mo>\u2062</mo>".join(parts) + "</mrow>"


def _number(x: sympy.Expr) -> str:
    return str(int(x)) if x.is_Integer else f"{float(x):.{DIGITS}g}"


def formula_terms(expr: sympy.Expr, printer: TermPrinter) -> list[str]:
    """The terms of ``expr`` as MathML, each with its sign (``<mo>−</mo>``, or ``<mo>+</mo>``
    after the first)."""
    terms = expr.as_ordered_terms() if isinstance(expr, sympy.Add) else [expr]
    out = []
    for i, term in enumerate(terms):
        negative, text = printer.term(term)
        sign = "<mo>−</mo>" if negative else "<mo>+</mo>" if i > 0 else ""
        out.append(sign + text)
    return out


def equation_html(lhs: str, terms: list[str], rhs: str | None = None) -> str:
    """``lhs = term term ...`` laid out by the browser: the left side, then every term (with its
    sign) as its own ``<math>``, in a box that wraps between terms at any page width (MathML has
    no automatic line breaking in browsers), continuation lines aligned after the ``=``.
    ``rhs`` (MathML) ends the line as ``= rhs`` (an equation with the sum on the left)."""
    if rhs is None:
        head, tail = f"<math><mrow>{lhs}<mo>=</mo></mrow></math>", ""
    else:
        head, tail = "", f"<math><mrow><mo>=</mo>{rhs}</mrow></math>"
        terms = [lhs + terms[0], *terms[1:]] if terms else [lhs]
    chunks = "".join(f"<math><mrow>{t}</mrow></math>" for t in terms) + tail
    left = f'<span class="lhs">{head}</span>' if head else ""
    return f'<span class="equation">{left}<span class="terms">{chunks}</span></span>'


def formula_html(lhs: str, expr: sympy.Expr, names: dict, printer: TermPrinter | None = None) -> str:
    """``lhs = expr`` as :func:`equation_html` (``printer``, a
    :class:`~dynsimp.report.formulas.TermPrinter`, may be shared between formulas).

    Example:
        >>> q1, q2 = sympy.symbols("q1 q2")
        >>> formula_html("<mi>x</mi>", 2 * sympy.cos(q1) - sympy.sin(q2), {}).count("<math>")   # x =, 2 cos, - sin
        3
    """
    return equation_html(lhs, formula_terms(expr, printer or TermPrinter(names)))
