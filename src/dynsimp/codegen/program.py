"""One generated function: its inputs, its outputs as graph nodes, and its operation count.

Example:
    >>> from dynsimp.codegen.graph import Graph
    >>> g = Graph()
    >>> q = g.input("q", 0)
    >>> p = Program("gravity", g, ("q",), "g", (1,), [g.cos(q) * 2.0])
    >>> p.counts
    {'mul': 1, 'add': 0, 'trig': 1, 'div': 0}
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .graph import Graph, Sym

#: ``what`` names, the C/Python function each becomes, its inputs and its output.
FUNCTIONS: dict[str, tuple[str, tuple[str, ...], str]] = {
    "gim": ("gim", ("q",), "M"),
    "gravity": ("gravity", ("q",), "g"),
    "id": ("inverse_dynamics", ("q", "qd", "qdd"), "tau"),
    "fd": ("forward_dynamics", ("q", "qd", "tau"), "qdd"),
    "coriolis": ("coriolis", ("q", "qd"), "C"),
}

DESCRIPTIONS = {
    "gim": "generalized inertia matrix I(q)",
    "gravity": "gravity torques g(q)",
    "id": "inverse dynamics tau = I qdd + C qd + g",
    "fd": "forward dynamics qdd = I^-1 (tau - C qd - g)",
    "coriolis": "Coriolis matrix C(q, qd)",
}

#: What the functions of an arm with springs compute (``dV/dq``: the springs' torques).
SPRUNG_DESCRIPTIONS = {
    "gravity": "static torques g(q) + dV/dq (gravity and springs)",
    "id": "inverse dynamics tau = I qdd + C qd + g + dV/dq (springs included)",
    "fd": "forward dynamics qdd = I^-1 (tau - C qd - g - dV/dq) (springs included)",
}


@dataclass
class Program:
    """A straight-line function: ``outputs`` (row-major) of the arrays ``inputs``."""

    what: str
    graph: Graph
    inputs: tuple[str, ...]
    output: str
    shape: tuple[int, ...]
    outputs: list[Sym]
    form: str = "recursive"
    description: str = ""  # instead of DESCRIPTIONS[what] (an arm with springs)
    counts: dict[str, int] = field(init=False)

    def __post_init__(self) -> None:
        self.outputs = [o if isinstance(o, Sym) else self.graph.const(float(o)) for o in self.outputs]
        self.counts = self.graph.count(self.outputs)

    @property
    def title(self) -> str:
        """What the function computes, in words."""
        return self.description or DESCRIPTIONS[self.what]

    @property
    def function(self) -> str:
        return FUNCTIONS[self.what][0]

    def used_inputs(self) -> list[tuple[str, int]]:
        """The input elements the code reads, in order."""
        g = self.graph
        return sorted({g.inputs[i] for i in g.reached(self.outputs) if g.ops[i] == "in"},
                      key=lambda s: (self.inputs.index(s[0]), s[1]))

    def statements(self) -> list[tuple[int, str, tuple[int, ...]]]:
        """``(node, op, args)`` of every operation to emit, arguments first."""
        g = self.graph
        return [(i, g.ops[i], g.args[i]) for i in g.reached(self.outputs) if g.ops[i] != "in"]

    def comment(self) -> str:
        c = self.counts
        return f"operations: {c['mul']} mul, {c['add']} add, {c['trig']} trig (sin/cos), {c['div']} div"
