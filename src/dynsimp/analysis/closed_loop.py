"""Analysis of a closed-loop arm: every element of ``M_r`` and of ``g_r``, classified, with the
actuated joints it depends on.

Two methods, and the result says which (``"method"`` in the JSON):

* ``"symbolic"`` where the closure has a closed form that keeps the formulas trigonometric: the
  passive angles are *linear* in the actuated ones with integer coefficients (parallelograms:
  ``elbow = motor2 - motor1 - pi``), checked on samples. Then ``G`` is constant, every chain of the
  tree is derived exactly by :func:`dynsimp.analysis.analyze`, the passive variables are
  substituted, ``M_r = G^T M G`` and ``g_r = G^T g`` are formed and written as sums of cosines and
  sines of combinations of the actuated angles (products turned into sums, so that equal
  harmonics collect). Terms at or below the shared tolerance
  (:data:`dynsimp.analysis.tolerance.RELATIVE_TOLERANCE` times the element's scale
  ``sqrt(S_ii S_jj)``) are dropped. The formulas are then checked against the numeric reduced
  dynamics on the samples.
* ``"sampled"`` otherwise (four-bar drives, whose transmission ratio changes with the
  configuration): ``M_r``, its analytic derivatives ``dM_r/dq_a`` and ``g_r`` (with central
  differences of ``g_r``) over random states within ``spread`` of the reference; an element
  depends on ``q_k`` when ``max |d e / d q_k| * spread`` exceeds the tolerance times its scale,
  is zero when ``max |e|`` is at or below it. The dependence holds for the sampled region.

Example:
    >>> from dynsimp import models
    >>> result = analyze_closed_loop(models.fivebar())
    >>> result.method, result.element(2, 1).classification, result.element(2, 1).depends_on
    ('symbolic', 'varying', (1, 2))
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy
from sympy.simplify.fu import TR8

from ..core import dynamics
from ..loops.robot import ClosedLoopRobot
from ..model import ModelError
from .derive import derive
from .result import Analysis, ClassifiedGIM
from .tolerance import RELATIVE_TOLERANCE, snapped_step

#: Actuated coordinates are sampled within this many rad (or m) of the reference.
SPREAD = 0.5
SAMPLES = 128


@dataclass(frozen=True)
class LoopElement:
    """One element ``i_ij`` of ``M_r`` (``kind == "gim"``) or ``g_i`` of ``g_r`` (``"gravity"``),
    1-based over the actuated coordinates; ``expression`` only for the symbolic method."""

    kind: str
    index: tuple[int, ...]
    classification: str
    depends_on: tuple[int, ...]
    scale: float
    expression: sympy.Expr | None = None

    @property
    def name(self) -> str:
        return f"i_{self.index[0]}{self.index[1]}" if self.kind == "gim" else f"g_{self.index[0]}"

    def to_dict(self) -> dict[str, Any]:
        head = {"row": self.index[0], "col": self.index[1]} if self.kind == "gim" else {"joint": self.index[0]}
        out = {**head, "class": self.classification, "depends_on": list(self.depends_on)}
        if self.expression is not None:
            out["expression"] = str(self.expression)
            out["latex"] = sympy.latex(self.expression)
        return out


class LoopAnalysis(ClassifiedGIM):
    """The classified elements of ``M_r`` and ``g_r`` of a closed-loop arm."""

    def __init__(self, robot: ClosedLoopRobot, method: str, gim: dict, gravity: list, check: dict) -> None:
        self.robot, self.method, self.gim, self.gravity, self.verification = robot, method, gim, gravity, check

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``dynsimp analyze --json`` for a closed-loop arm."""
        tree = self.robot.tree
        return {
            "robot": self.robot.name,
            "dof": self.dof,
            "closed_loop": True,
            "method": self.method,
            "joints": [
                {"index": k + 1, "type": tree.joints[t].type, "name": tree.joints[t].name}
                for k, t in enumerate(self.robot.active_index)
            ],
            "loops": [lp.name for lp in self.robot.loops],
            "gim": [e.to_dict() for e in self.gim.values()],
            "gravity": [g.to_dict() for g in self.gravity],
            "coriolis_vanishes": self.coriolis_vanishes,
            "verification": self.verification,
        }

    def to_latex(self) -> str:
        lines = []
        for e in [*self.gim.values(), *self.gravity]:
            name = f"i_{{{e.index[0]}{e.index[1]}}}" if e.kind == "gim" else f"g_{{{e.index[0]}}}"
            body = sympy.latex(e.expression) if e.expression is not None else r"\text{(sampled)}"
            lines.append(f"{name} &= {body} && \\text{{{_describe(e)}}}")
        return "\\begin{aligned}\n" + " \\\\\n".join(lines) + "\n\\end{aligned}"

    def to_table(self, max_chars: int = 240):
        from rich.markup import escape  # model names are text, not markup
        from rich.table import Table

        joints = escape(", ".join(f"q{k + 1} = {a}" for k, a in enumerate(self.robot.actuated)))
        table = Table(
            title=f"{escape(self.robot.name)} (closed loop, {self.method}): reduced GIM and gravity in {joints}",
            caption=self._caption(),
        )
        for column in ("element", "class", "depends on", "expression"):
            table.add_column(column, overflow="fold")
        colours = {"zero": "green", "constant": "cyan", "varying": "yellow"}
        for e in [*self.gim.values(), *self.gravity]:
            text = "(sampled)" if e.expression is None else str(_decimals(e.expression))
            if len(text) > max_chars:
                text = text[:max_chars] + " ..."
            deps = ", ".join(f"q{k}" for k in e.depends_on) or "-"
            table.add_row(e.name, f"[{colours[e.classification]}]{e.classification}[/]", deps, text)
        return table

    def _caption(self) -> str:
        v = self.verification
        how = (
            f"formulas checked against the numeric reduced dynamics at {v['samples']} states "
            f"(largest relative difference {v['max_relative_error']:.1e})"
            if self.method == "symbolic"
            else f"classes from {v['samples']} states within {v['spread']} of the reference"
        )
        return f"Coriolis/centrifugal terms vanish: {'yes' if self.coriolis_vanishes else 'no'}. {how}"

    def __repr__(self) -> str:
        counts = {c: sum(e.classification == c for e in self.gim.values()) for c in ("zero", "constant", "varying")}
        return (
            f"<LoopAnalysis of {self.robot.name} ({self.method}): "
            + ", ".join(f"{v} {k}" for k, v in counts.items())
            + ">"
        )


def _describe(e: LoopElement) -> str:
    if e.classification != "varying":
        return e.classification
    return "varying in " + ", ".join(f"$q_{{{k}}}$" for k in e.depends_on)


def _decimals(expr: sympy.Expr, digits: int = 6) -> sympy.Expr:
    swap = {r: sympy.Float(r, digits) for r in expr.atoms(sympy.Rational) if r.q > 12}
    return expr.xreplace(swap) if swap else expr


# ---------------------------------------------------------------------------------------------


def samples(robot: ClosedLoopRobot, count: int = SAMPLES, spread: float = SPREAD, seed: int = 0, *, assembled=False):
    """Random actuated states within ``spread`` of the reference that assemble (the spread is
    halved until they do); returns ``(Qa, spread)``, and the assembled ``Q`` with ``assembled``."""
    rng = np.random.default_rng(seed)
    for _ in range(6):
        Qa = robot.reference_actuated + rng.uniform(-spread, spread, (count, robot.dof))
        try:
            Q = robot.assemble(Qa)
            return (Qa, spread, Q) if assembled else (Qa, spread)
        except ModelError:
            spread /= 2
    raise ModelError("no assembled states near the reference to analyze", field="reference")


def linear_closure(robot: ClosedLoopRobot, Qa: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``(G, offset)`` with integer ``G`` when the passive joints are ``offset + G_p q_a`` on the
    samples (every joint revolute), else ``None``."""
    if not robot.tree.revolute.all():
        return None
    Q = robot.assemble(Qa)
    G = robot.velocity_map(Q)
    G0 = np.round(G[0])
    if np.abs(G - G0).max() > 1e-9:
        return None
    pas = robot.passive_index
    offset = Q[:, pas] - Qa @ G0[pas].T
    if np.abs(offset - offset[0]).max() > 1e-9:
        return None
    return G0, offset[0]


def analyze_closed_loop(robot: ClosedLoopRobot, count: int = SAMPLES, spread: float = SPREAD) -> LoopAnalysis:
    """Classify every element of ``M_r`` and ``g_r`` (see the module docstring)."""
    Qa, spread = samples(robot, count, spread)
    closed = linear_closure(robot, Qa)
    if closed is not None:
        return _symbolic(robot, Qa, *closed)
    return _sampled(robot, Qa, spread)


def _exact(value: float) -> sympy.Expr:
    step = snapped_step(value)
    return sympy.pi * sympy.Rational(step, 12) if step is not None else sympy.Rational(repr(float(value)))


def _symbolic(robot: ClosedLoopRobot, Qa: np.ndarray, G: np.ndarray, offset: np.ndarray) -> LoopAnalysis:
    tree, n, na = robot.tree, robot.tree.dof, robot.dof
    qa = sympy.symbols(f"q1:{na + 1}")
    value: list[sympy.Expr] = [sympy.Integer(0)] * n
    for k, t in enumerate(robot.active_index):
        value[t] = qa[k]
    for p, t in enumerate(robot.passive_index):
        value[t] = sum((int(G[t, k]) * qa[k] for k in range(na)), _exact(offset[p]))
    M = sympy.zeros(n, n)
    g = sympy.zeros(n, 1)
    for idx, chain in tree.chains:
        part = Analysis(chain, derive(chain, ()))  # the serial derivation itself, numbers only
        local = {sympy.Symbol(f"q{k + 1}"): value[t] for k, t in enumerate(idx)}
        for (i, j), e in part.gim.items():
            x = e.full_expression.xreplace(local)
            M[idx[i - 1], idx[j - 1]] += x
            if i != j:
                M[idx[j - 1], idx[i - 1]] += x
        for i, e in enumerate(part.gravity):
            g[idx[i]] += e.full_expression.xreplace(local)
    Gs = sympy.Matrix(G.astype(int).tolist())
    Mr, gr = Gs.T * M * Gs, Gs.T * g
    harmonic = [[_harmonics(Mr[i, j]) for j in range(na)] for i in range(na)]
    gravity_h = [_harmonics(gr[i]) for i in range(na)]
    diag = [sum(abs(c) for c in harmonic[i][i].values()) for i in range(na)]
    gim = {}
    for i in range(na):
        for j in range(i + 1):
            gim[(i + 1, j + 1)] = _element("gim", (i + 1, j + 1), harmonic[i][j], math.sqrt(diag[i] * diag[j]), qa)
    mass = sum(lk.inertial.mass for lk in tree.links)
    gnorm = float(np.linalg.norm(tree.gravity))
    gravity = [_element("gravity", (i + 1,), gravity_h[i], gnorm * math.sqrt(mass * diag[i]), qa) for i in range(na)]
    # the formulas against the numeric reduced dynamics
    f_m = sympy.lambdify(qa, sympy.Matrix(na, na, lambda i, j: gim[(max(i, j) + 1, min(i, j) + 1)].expression), "numpy")
    f_g = sympy.lambdify(qa, sympy.Matrix([e.expression for e in gravity]), "numpy")
    Mn, gn = dynamics.gim(robot, Qa), dynamics.gravity_torques(robot, Qa)
    worst = 0.0
    for s, q in enumerate(Qa):
        Ms, gs = np.asarray(f_m(*q), dtype=float), np.asarray(f_g(*q), dtype=float).reshape(-1)
        worst = max(worst, np.abs(Ms - Mn[s]).max() / max(diag), np.abs(gs - gn[s]).max() / max(1e-300, gnorm * mass))
    if worst > 1e-7:
        raise AssertionError(f"symbolic reduced dynamics of {robot.name} disagree with the numeric ones ({worst:.2e})")
    return LoopAnalysis(robot, "symbolic", gim, gravity, {"samples": len(Qa), "max_relative_error": float(worst)})


def _harmonics(expr: sympy.Expr) -> dict[sympy.Expr, float]:
    """``expr`` as ``{harmonic: coefficient}`` over 1, cos(.) and sin(.) of integer combinations."""
    expanded = sympy.expand(TR8(sympy.expand(expr)))
    out: dict[sympy.Expr, sympy.Expr] = {}
    for term in sympy.Add.make_args(expanded):
        coeff, rest = term.as_independent(*term.free_symbols) if term.free_symbols else (term, sympy.Integer(1))
        out[rest] = out.get(rest, 0) + coeff
    return {h: c for h, c in out.items() if c != 0}


def _element(kind, index, harmonics: dict, scale: float, qa) -> LoopElement:
    kept = {h: c for h, c in harmonics.items() if abs(float(c)) > RELATIVE_TOLERANCE * scale}
    expr = sum((c * h for h, c in kept.items()), sympy.Integer(0))
    joints = sorted({qa.index(s) + 1 for h in kept for s in h.free_symbols if s in qa})
    cls = "zero" if not kept else "constant" if not joints else "varying"
    return LoopElement(kind, index, cls, tuple(joints), float(scale), expr)


def _sampled(robot: ClosedLoopRobot, Qa: np.ndarray, spread: float) -> LoopAnalysis:
    na = robot.dof
    M = dynamics.gim(robot, Qa)
    D = dynamics.gim_derivatives(robot, Qa)  # (N, k, i, j)
    g = dynamics.gravity_torques(robot, Qa)
    h = 1e-5
    steps = h * np.eye(na)
    gravity_at = lambda X: dynamics.gravity_torques(robot, X)  # noqa: E731
    # (N, k, i): zeros, up to rounding, where g_r does not depend on q_k
    Dg = np.stack([(gravity_at(Qa + d) - gravity_at(Qa - d)) / (2 * h) for d in steps], 1)
    diag = [np.abs(M[:, i, i]).max() for i in range(na)]
    mass = sum(lk.inertial.mass for lk in robot.tree.links)
    gnorm = float(np.linalg.norm(robot.gravity))

    def classify(kind, index, values, slopes, scale):
        threshold = RELATIVE_TOLERANCE * scale
        joints = tuple(k + 1 for k in range(na) if np.abs(slopes[:, k]).max() * spread > threshold)
        cls = "zero" if np.abs(values).max() <= threshold else "constant" if not joints else "varying"
        return LoopElement(kind, index, cls, joints if cls == "varying" else (), float(scale))

    gim = {}
    for i in range(na):
        for j in range(i + 1):
            scale = math.sqrt(diag[i] * diag[j])
            gim[(i + 1, j + 1)] = classify("gim", (i + 1, j + 1), M[:, i, j], D[:, :, i, j], scale)
    gravity = [
        classify("gravity", (i + 1,), g[:, i], Dg[:, :, i], gnorm * math.sqrt(mass * diag[i])) for i in range(na)
    ]
    return LoopAnalysis(robot, "sampled", gim, gravity, {"samples": len(Qa), "spread": spread})
