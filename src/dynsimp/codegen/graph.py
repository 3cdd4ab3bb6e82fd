"""A hash-consed expression graph: the straight-line program that the emitters print.

Every arithmetic result is a node ``(op, args)``; building the same node twice returns the first
one (value numbering), so every common subexpression is computed once -- the job SymPy's ``cse``
does afterwards, done here as the expressions are built, which scales to 7-joint arms. While a
node is built the rules that make generated code specialized are applied:

* constants fold (``2.0 * 0.5`` is ``1.0``), products with a zero vanish, ``1 * x`` is ``x``,
  ``x + 0`` is ``x``, ``-1 * x`` is ``-x``, ``c1 * (c2 * x)`` is ``(c1 c2) * x``;
* a negation moves into a subtraction (``a + (-b)`` is ``a - b``) or a constant factor, so that
  few sign changes remain; those left are not counted as operations (as in SYMORO's counts).

:meth:`Graph.diff` differentiates a node with respect to an input (forward rules on the graph,
memoized), which gives the Christoffel symbols of a generated GIM. :meth:`Graph.count` counts the
operations needed for a set of outputs (only the nodes they reach).

Example:
    >>> g = Graph()
    >>> x, y = g.input("q", 0), g.input("q", 1)
    >>> e = (x * y + 0.0) * 1.0 + x * y * 2.0
    >>> g.count([e])
    {'mul': 2, 'add': 1, 'trig': 0, 'div': 0}
"""

from __future__ import annotations

import math
from collections.abc import Iterable

Number = int | float


class Sym:
    """A node of a :class:`Graph`, with Python's arithmetic operators (floats mix in freely)."""

    __slots__ = ("graph", "id")

    def __init__(self, graph: Graph, ident: int) -> None:
        self.graph = graph
        self.id = ident

    def _other(self, other: Sym | Number) -> Sym:
        return other if isinstance(other, Sym) else self.graph.const(float(other))

    def __add__(self, other):
        return self.graph.add(self, self._other(other))

    __radd__ = __add__

    def __sub__(self, other):
        return self.graph.sub(self, self._other(other))

    def __rsub__(self, other):
        return self.graph.sub(self._other(other), self)

    def __mul__(self, other):
        return self.graph.mul(self, self._other(other))

    __rmul__ = __mul__

    def __truediv__(self, other):
        return self.graph.div(self, self._other(other))

    def __rtruediv__(self, other):
        return self.graph.div(self._other(other), self)

    def __neg__(self):
        return self.graph.neg(self)

    @property
    def op(self) -> str:
        return self.graph.ops[self.id]

    @property
    def is_const(self) -> bool:
        return self.graph.ops[self.id] == "const"

    @property
    def value(self) -> float:
        """The number of a constant node."""
        return self.graph.values[self.id]

    def is_zero(self) -> bool:
        return self.is_const and self.value == 0.0

    def __repr__(self) -> str:
        return f"<node {self.id}: {self.op}{' ' + repr(self.value) if self.is_const else ''}>"


class Graph:
    """The nodes of one generated program (see the module docstring)."""

    def __init__(self) -> None:
        self.ops: list[str] = []
        self.args: list[tuple[int, ...]] = []
        self.values: list[float] = []  # constants' values (0.0 for other nodes)
        self.inputs: list[tuple[str, int] | None] = []
        self._table: dict[tuple, int] = {}
        self._diff: dict[tuple[int, int], Sym] = {}

    # --- building ------------------------------------------------------------------------

    def _node(self, op: str, args: tuple[int, ...] = (), value: float = 0.0,
              source: tuple[str, int] | None = None) -> Sym:
        key = (op, args, value, source)
        found = self._table.get(key)
        if found is None:
            found = len(self.ops)
            self.ops.append(op)
            self.args.append(args)
            self.values.append(value)
            self.inputs.append(source)
            self._table[key] = found
        return Sym(self, found)

    def const(self, value: float) -> Sym:
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"non-finite constant {value!r} in generated code")
        return self._node("const", value=value + 0.0)  # -0.0 and 0.0 are one constant

    def input(self, array: str, index: int) -> Sym:
        """Element ``index`` of the input array ``array`` (``q``, ``qd``, ``qdd``, ``tau``)."""
        return self._node("in", source=(array, index))

    def add(self, a: Sym, b: Sym) -> Sym:
        if a.is_const and b.is_const:
            return self.const(a.value + b.value)
        if a.is_zero():
            return b
        if b.is_zero():
            return a
        if b.op == "neg":
            return self.sub(a, Sym(self, self.args[b.id][0]))
        if a.op == "neg":
            return self.sub(b, Sym(self, self.args[a.id][0]))
        if a.id > b.id:
            a, b = b, a
        return self._node("add", (a.id, b.id))

    def sub(self, a: Sym, b: Sym) -> Sym:
        if a.is_const and b.is_const:
            return self.const(a.value - b.value)
        if b.is_zero():
            return a
        if a.is_zero():
            return self.neg(b)
        if a.id == b.id:
            return self.const(0.0)
        if b.op == "neg":
            return self.add(a, Sym(self, self.args[b.id][0]))
        if b.is_const and b.value < 0:
            return self.add(a, self.const(-b.value))
        if a.op == "neg":  # -x - b = -(x + b)
            return self.neg(self.add(Sym(self, self.args[a.id][0]), b))
        return self._node("sub", (a.id, b.id))

    def neg(self, a: Sym) -> Sym:
        if a.is_const:
            return self.const(-a.value)
        if a.op == "neg":
            return Sym(self, self.args[a.id][0])
        if a.op == "mul":
            x, y = self.args[a.id]
            if self.ops[x] == "const":
                return self.mul(self.const(-self.values[x]), Sym(self, y))
        if a.op == "sub":
            x, y = self.args[a.id]
            return self._node("sub", (y, x))
        return self._node("neg", (a.id,))

    def mul(self, a: Sym, b: Sym) -> Sym:
        if b.is_const and not a.is_const:
            a, b = b, a
        if a.is_const:
            if b.is_const:
                return self.const(a.value * b.value)
            c = a.value
            if c == 0.0:
                return self.const(0.0)
            if c == 1.0:
                return b
            if c == -1.0:
                return self.neg(b)
            if b.op == "neg":
                return self.mul(self.const(-c), Sym(self, self.args[b.id][0]))
            if b.op == "mul" and self.ops[self.args[b.id][0]] == "const":
                inner_c, rest = self.args[b.id]
                return self.mul(self.const(c * self.values[inner_c]), Sym(self, rest))
            return self._node("mul", (a.id, b.id))
        if a.op == "neg":
            return self.neg(self.mul(Sym(self, self.args[a.id][0]), b))
        if b.op == "neg":
            return self.neg(self.mul(a, Sym(self, self.args[b.id][0])))
        if a.id > b.id:
            a, b = b, a
        return self._node("mul", (a.id, b.id))

    def div(self, a: Sym, b: Sym) -> Sym:
        if b.is_const:
            if b.value == 0.0:
                raise ZeroDivisionError("division by a structural zero in generated code")
            return self.mul(self.const(1.0 / b.value), a) if b.value != 1.0 else a
        if a.is_zero():
            return a
        return self._node("div", (a.id, b.id))

    def ratio(self, a: Sym, b: Sym) -> Sym:
        """``a / b`` where ``b > 0``, else 0: a spring's tension per unit length ``T / l``, which
        pushes in no direction when its ends meet (``l = 0``), as :mod:`dynsimp.core.springs` has it."""
        if b.is_const:
            return self.mul(self.const(1.0 / b.value), a) if b.value > 0.0 else self.const(0.0)
        if a.is_zero():
            return a
        return self._node("ratio", (a.id, b.id))

    def sin(self, a: Sym) -> Sym:
        return self.const(math.sin(a.value)) if a.is_const else self._node("sin", (a.id,))

    def cos(self, a: Sym) -> Sym:
        return self.const(math.cos(a.value)) if a.is_const else self._node("cos", (a.id,))

    def sqrt(self, a: Sym) -> Sym:
        """``sqrt(a)`` (NaN in the generated code where ``a < 0``: a closed loop that cannot close)."""
        if a.is_const:
            if a.value < 0.0:
                raise ValueError(f"square root of the negative constant {a.value!r} in generated code")
            return self.const(math.sqrt(a.value))
        return self._node("sqrt", (a.id,))

    def atan2(self, y: Sym, x: Sym) -> Sym:
        """The angle of the vector ``(x, y)``, in ``[-pi, pi]``."""
        if y.is_const and x.is_const:
            return self.const(math.atan2(y.value, x.value))
        return self._node("atan2", (y.id, x.id))

    # --- calculus ------------------------------------------------------------------------

    def diff(self, node: Sym, wrt: Sym) -> Sym:
        """``d node / d wrt`` for an input node ``wrt``, as a node of this graph."""
        if wrt.op != "in":
            raise ValueError("can differentiate only with respect to an input")
        return self._d(node.id, wrt.id)

    def _d(self, i: int, w: int) -> Sym:
        key = (i, w)
        if key in self._diff:
            return self._diff[key]
        op, args = self.ops[i], self.args[i]
        zero = self.const(0.0)
        if op == "const":
            out = zero
        elif op == "in":
            out = self.const(1.0) if i == w else zero
        else:
            # iterative for deep chains: make sure the arguments' derivatives exist first
            for a in args:
                if (a, w) not in self._diff:
                    self._d(a, w)
            da = [self._diff[(a, w)] for a in args]
            x = [Sym(self, a) for a in args]
            if op == "add":
                out = da[0] + da[1]
            elif op == "sub":
                out = da[0] - da[1]
            elif op == "neg":
                out = -da[0]
            elif op == "mul":
                out = da[0] * x[1] + x[0] * da[1]
            elif op == "div":
                out = (da[0] * x[1] - x[0] * da[1]) / (x[1] * x[1])
            elif op == "ratio":  # the quotient rule, guarded as the quotient is
                out = self.ratio(da[0] * x[1] - x[0] * da[1], x[1] * x[1])
            elif op == "sin":
                out = self.cos(x[0]) * da[0]
            elif op == "cos":
                out = -(self.sin(x[0]) * da[0])
            elif op == "sqrt":
                out = da[0] * 0.5 / Sym(self, i)
            elif op == "atan2":  # d atan2(y, x) = (x dy - y dx) / (x^2 + y^2)
                out = (x[1] * da[0] - x[0] * da[1]) / (x[0] * x[0] + x[1] * x[1])
            else:  # pragma: no cover - every op is listed above
                raise ValueError(op)
        self._diff[key] = out
        return out

    # --- reading -------------------------------------------------------------------------

    def reached(self, outputs: Iterable[Sym]) -> list[int]:
        """The ids of the non-constant nodes the outputs need, in an order that computes each
        node after its arguments (creation order)."""
        seen: set[int] = set()
        stack = [o.id for o in outputs]
        while stack:
            i = stack.pop()
            if i in seen:
                continue
            seen.add(i)
            stack.extend(self.args[i])
        return sorted(i for i in seen if self.ops[i] != "const")

    def count(self, outputs: Iterable[Sym]) -> dict[str, int]:
        """Operations to compute ``outputs``: multiplications, additions and subtractions,
        sines, cosines and arc tangents (``trig``), divisions (guarded ones too) and square roots
        (``div``: about the same cost in hardware); sign changes are free, as in the counts of SYMORO."""
        tally = {"mul": 0, "add": 0, "trig": 0, "div": 0}
        kind = {"mul": "mul", "add": "add", "sub": "add", "sin": "trig", "cos": "trig", "atan2": "trig",
                "div": "div", "sqrt": "div", "ratio": "div"}
        for i in self.reached(outputs):
            k = kind.get(self.ops[i])
            if k:
                tally[k] += 1
        return tally


def total(counts: dict[str, int]) -> int:
    """One number to choose between equivalent programs: every operation counts once, except
    a sine, cosine or arc tangent (about 10) and a division or square root (about 4)."""
    return counts["mul"] + counts["add"] + 10 * counts["trig"] + 4 * counts["div"]
