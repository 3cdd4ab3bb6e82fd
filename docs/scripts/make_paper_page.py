"""Generate ``docs/paper.md``: the seed paper's Section III re-derived with dynsimp (Part I), and
the tool's synthesis on the seed arm set beside the paper's Steps 1-6 (Part II).

Every formula on the page is computed here: the GIM elements of the seed's 3-link arm with its
parameters symbolic (``dynsimp.analysis.analyze``), set beside the paper's printed eqs. (13)-(16)
(typed in below, as printed, only to be compared), with a verdict that this script *checks*
(it stops with an error if a claimed agreement or disagreement no longer holds) and numeric
counterexamples from the numeric engine (``dynsimp.gim``) and from plain forward kinematics.

Part II runs ``dynsimp.simplify`` (goals ``invariant``, ``balanced``, ``decoupled``; the freedom
``counterweights``), solves the conditions with every parameter symbolic, measures designs built
from saha3 with the paper's conditions applied, and draws the figures in ``docs/figures/``.

Run: ``.venv/bin/python docs/scripts/make_paper_page.py`` (writes ``docs/paper.md`` and the
figures; about 8 s). ``build(out, figures_dir)`` does the same into other paths (the test uses it).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import sympy as sp

import dynsimp
from dynsimp.analysis import analyze, parameter_table
from dynsimp.model import Inertial

#: the paper's free redistribution: no structure kept, no density cap, no added-mass bound
LIFTED = {"keep": 0.0, "density": None, "max_added_mass": None, "fixes": False}
OUT = Path(__file__).resolve().parents[1] / "paper.md"
Q = np.array([0.3, 0.7, -0.4])  # the configuration of every numeric check (rad)

q1, q2, q3 = sp.symbols("q1 q2 q3")
TRIG = [sp.cos(q1), sp.sin(q1), sp.cos(q2), sp.sin(q2), sp.cos(q3), sp.sin(q3)]
C1, S1, C2, S2, C3, S3 = TRIG
C23, S23 = sp.cos(q2 + q3), sp.sin(q2 + q3)

# --- symbols in the paper's notation -------------------------------------------------------
m1, m2, m3, a1, a2, a3 = sp.symbols("m1 m2 m3 a1 a2 a3")
I = {f"I{k}{c}": sp.Symbol(f"I{k}{c}") for k in (1, 2, 3) for c in ("xx", "yy", "zz", "xy", "xz", "yz")}
d = {f"d{k}{x}": sp.Symbol(f"d{k}{x}") for k in (1, 2, 3) for x in "xyz"}
d1, d2, d3 = sp.symbols("d1 d2 d3")  # the paper's scalar mass-centre distances

LATEX_NAMES = {q1: r"\theta_1", q2: r"\theta_2", q3: r"\theta_3", d1: "d_1", d2: "d_2", d3: "d_3"}
LATEX_NAMES |= {s: f"I_{{{n[1]}}}^{{{n[2:]}}}" for n, s in I.items()}
LATEX_NAMES |= {s: f"d_{{{n[1]}{n[2]}}}" for n, s in d.items()}
LATEX_NAMES |= {m1: "m_1", m2: "m_2", m3: "m_3", a1: "a_1", a2: "a_2", a3: "a_3"}


def tex(expr: sp.Expr) -> str:
    return sp.latex(expr, symbol_names=LATEX_NAMES, fold_func_brackets=True)


def canonical(expr: sp.Expr) -> sp.Expr:
    """Expanded polynomial in cos/sin with sin^2 -> 1 - cos^2: zero iff the function is zero."""
    e = sp.expand(sp.expand_trig(expr))
    for q in (q1, q2, q3):
        e = sp.expand(e.replace(lambda x, q=q: x.is_Pow and x.base == sp.sin(q) and x.exp >= 2,
                                lambda x, q=q: sp.sin(q) ** (x.exp % 2) * (1 - sp.cos(q) ** 2) ** (x.exp // 2)))
    return e


def collected(expr: sp.Expr) -> sp.Expr:
    """``expr`` collected over the cos/sin products it contains, each coefficient factored."""
    poly = sp.Poly(canonical(expr), *TRIG)
    terms = []
    for monomial, coeff in poly.terms():
        trig = sp.Mul(*[t**e for t, e in zip(TRIG, monomial, strict=True)])
        terms.append(sp.factor(coeff) * trig)
    return sp.Add(*terms)


def same(x: sp.Expr, y: sp.Expr) -> bool:
    return canonical(x - y) == 0


# --- the arm, analysed with its parameters symbolic ----------------------------------------
ARM = dynsimp.models.saha3()
SYMBOLIC = [p.name for p in parameter_table(ARM).values() if p.is_inertial] + ["a1", "a2", "a3", "b1"]
ANALYSIS = analyze(ARM, SYMBOLIC)

# our c_k (mass centre in the distal link frame k+1) -> the seed's d_k (from O_k, the origin on
# the axis of joint k): with b_2 = b_3 = 0 and alpha_2 = alpha_3 = 0, d_k = c_k + (a_k, 0, 0) in
# frame k+1; for link 1 the same holds up to a component along the joint-1 axis, which no GIM
# element sees.
TO_D = {sp.Symbol(f"c{k}{x}"): d[f"d{k}{x}"] - (sp.Symbol(f"a{k}") if x == "x" else 0)
        for k in (1, 2, 3) for x in "xyz"}
# the paper's assumptions: inertia tensors diagonal in their link frames (Steps 3, 5), links 2
# and 3 with their mass centre on their x axis (Fig. 3), link 1's distance from its axis d_1
ASSUME = {I[f"I{k}{c}"]: 0 for k in (1, 2, 3) for c in ("xy", "xz", "yz")}
ASSUME |= {d["d2x"]: d2, d["d2y"]: 0, d["d2z"]: 0, d["d3x"]: d3, d["d3y"]: 0, d["d3z"]: 0}
ASSUME |= {d["d1x"]: d1, d["d1z"]: 0}


def ours(i: int, j: int, *, assume: bool) -> sp.Expr:
    e = ANALYSIS.element(i, j).expression.xreplace(TO_D)
    if assume:
        e = e.xreplace(ASSUME)
    return collected(e)


# --- the paper's printed eqs. (14a-f), transcribed only to be compared ----------------------
PAPER_14 = {
    (3, 3): ("14a", I["I3zz"] + m3 * d3**2),
    (3, 2): ("14b", I["I3zz"] + m3 * (d2**2 + a2 * d3 * C3)),
    (3, 1): ("14c", sp.Integer(0)),
    (2, 2): ("14d", I["I2zz"] + m3 * d3**2 + I["I3zz"] + m3 * (a2**2 + d3**2 + 2 * a2 * d3 * C3)),
    (2, 1): ("14e", sp.Integer(0)),
    (1, 1): ("14f", I["I1yy"] + m1 * d1**2 + I["I2xx"] * S2**2 + I["I2yy"] * C2**2
             + m2 * d2 * (2 * a1 * S2 - d2 * C2**2) + I["I3xx"] * S23**2 + I["I3yy"] * C23**2
             + m3 * a2 * (2 * a1 * S2 - a2 * C2**2)),
}

# the numbers of the built-in arm, in the paper's variables
NUMBERS = {s: sp.nsimplify(v) for s, v in
           [(sp.Symbol(name), p.value) for name, p in parameter_table(ARM).items() if name in SYMBOLIC]}
NUMBERS_D = {**NUMBERS}
for k in (1, 2, 3):
    for x in "xyz":
        NUMBERS_D[d[f"d{k}{x}"]] = NUMBERS[sp.Symbol(f"c{k}{x}")] + (NUMBERS[sp.Symbol(f"a{k}")] if x == "x" else 0)
NUMBERS_D[d1] = sp.sqrt(NUMBERS_D[d["d1x"]] ** 2 + NUMBERS_D[d["d1z"]] ** 2)
NUMBERS_D[d2] = NUMBERS_D[d["d2x"]]
NUMBERS_D[d3] = NUMBERS_D[d["d3x"]]
AT_Q = {q1: Q[0], q2: Q[1], q3: Q[2]}


def _clean(x: float) -> float:
    """Round-off (|x| < 1e-14) shown as 0."""
    return 0.0 if abs(x) < 1e-14 else x


def value(expr: sp.Expr, numbers=NUMBERS_D) -> float:
    return float(expr.xreplace(numbers).xreplace({k: sp.Float(v) for k, v in AT_Q.items()}).evalf())


def check_assumptions_hold_for_the_numbers() -> None:
    for sym, val in ASSUME.items():
        if val == 0:
            assert NUMBERS_D.get(sym, 0) == 0, sym


# --- plain forward kinematics (for eqs. 12, 13 and 15) -------------------------------------


def kinematics(robot, q):
    """World axis e_k, axis point O_k, mass centre C_k and central inertia of every link."""
    pose = robot.base.matrix
    out = []
    for (pre, axis, post), link, qk in zip(robot.placements, robot.links, q, strict=True):
        frame = pose @ pre
        e = frame[:3, :3] @ axis
        origin = frame[:3, 3].copy()
        rot = np.eye(4)
        rot[:3, :3] = _rodrigues(axis, qk)
        pose = frame @ rot @ post
        com = pose[:3, :3] @ np.asarray(link.inertial.com) + pose[:3, 3]
        inertia = pose[:3, :3] @ link.inertial.tensor @ pose[:3, :3].T
        out.append((e, origin, com, inertia, link.inertial.mass, pose[:3, :3]))
    return out


def _rodrigues(axis, angle):
    k = np.asarray(axis, dtype=float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def gim_by_eq12(robot, q, *, printed: bool) -> np.ndarray:
    """Eq. (12) summed over k >= i: printed ``m_k (e_i x d_k).(e_j x rho_ik)`` or the derived
    ``m_k (e_i x rho_ik).(e_j x rho_jk)``."""
    kin = kinematics(robot, q)
    n = len(kin)
    M = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            ei, ej = kin[i][0], kin[j][0]
            total = 0.0
            for k in range(i, n):
                _, Ok, Ck, Ik, mk, _ = kin[k]
                rho_ik, rho_jk, d_k = Ck - kin[i][1], Ck - kin[j][1], Ck - Ok
                if printed:
                    total += ei @ Ik @ ej + mk * np.cross(ei, d_k) @ np.cross(ej, rho_ik)
                else:
                    total += ei @ Ik @ ej + mk * np.cross(ei, rho_ik) @ np.cross(ej, rho_jk)
            M[i, j] = M[j, i] = total
    return M


def composite_element(robot, q, i: int, j: int) -> float:
    """``e_i^T I~_i e_j`` with ``I~_i`` the inertia of links i..n about ``O_i`` (eqs. 11a, 12)."""
    kin = kinematics(robot, q)
    Oi, ei, ej = kin[i - 1][1], kin[i - 1][0], kin[j - 1][0]
    total = np.zeros((3, 3))
    for _, _, Ck, Ik, mk, _ in kin[i - 1:]:
        rho = Ck - Oi
        total += Ik + mk * ((rho @ rho) * np.eye(3) - np.outer(rho, rho))
    return float(ei @ total @ ej)


def i21_by_eq13e(robot, q, *, printed: bool) -> float:
    """Eq. (13e): link 3's term with ``rho_12`` as printed, or ``rho_13`` as derived."""
    kin = kinematics(robot, q)
    (e1, O1, *_), (e2, O2, C2_, I2c, mass2, _), (_, _, C3_, I3c, mass3, _) = kin
    one = np.eye(3)
    rho12, rho23, rho13, dd2 = C2_ - O1, C3_ - O2, C3_ - O1, C2_ - O2
    first = rho12 if printed else rho13
    inner = (I2c + mass2 * ((rho12 @ dd2) * one - np.outer(rho12, dd2))
             + I3c + mass3 * ((first @ rho23) * one - np.outer(first, rho23)))
    return float(e2 @ inner @ e1)


# --- the page --------------------------------------------------------------------------------


def element_section(i: int, j: int, lines: list[str]) -> None:
    label, printed = PAPER_14[(i, j)]
    general = ours(i, j, assume=False)
    assumed = ours(i, j, assume=True)
    engine = _clean(float(dynsimp.gim(ARM, Q)[i - 1, j - 1]))
    ours_value = value(general)
    paper_value = value(printed)
    assert abs(ours_value - engine) < 1e-12 * max(1.0, abs(engine)), (i, j, ours_value, engine)
    lines.append(f"### $i_{{{i}{j}}}$ — eq. ({label})\n")
    lines.append("dynsimp, every parameter symbolic:\n")
    lines.append(f"$$i_{{{i}{j}}} = {tex(general)}$$\n")
    lines.append("dynsimp, with the paper's assumptions (diagonal inertia tensors, $d_2$, $d_3$ along the links):\n")
    lines.append(f"$$i_{{{i}{j}}} = {tex(assumed)}$$\n")
    lines.append("Printed in the paper:\n")
    lines.append(f"$$i_{{{i}{j}}} = {tex(printed)}$$\n")
    verdict = VERDICTS[(i, j)]
    agrees = same(assumed, printed)
    assert agrees == verdict["agrees"], f"verdict of i_{i}{j} no longer holds"
    if "corrected" in verdict:
        assert same(assumed, verdict["corrected"]), f"the correction of i_{i}{j} is wrong"
    lines.append(f"**Verdict: {verdict['title']}.** {verdict['text']}\n")
    lines.append(
        f"Numbers (the built-in `saha3` arm, $q = ({', '.join(f'{v:g}' for v in Q)})$ rad): "
        f"`dynsimp.gim` gives {engine:.6g} kg m², the dynsimp formula {ours_value:.6g}, "
        f"the printed formula {paper_value:.6g}"
        + (" (the same)." if abs(paper_value - engine) < 1e-9 else f" (off by {paper_value - engine:+.4g}).")
        + "\n"
    )


VERDICTS = {
    (3, 3): {"agrees": True, "title": "agrees",
             "text": "Once $\\mathbf d_3 \\perp \\mathbf e_3$, as the paper assumes from Fig. 3. In general the "
                     "mass-centre term is $m_3(d_{3x}^2 + d_{3y}^2)$, the squared distance from the joint-3 axis, "
                     "not $m_3 \\|\\mathbf d_3\\|^2$."},
    (3, 2): {"agrees": False, "title": "typo",
             "corrected": I["I3zz"] + m3 * (d3**2 + a2 * d3 * C3),
             "text": "The printed $m_3 d_2^2$ must read $m_3 d_3^2$ (link 2's mass centre does not enter "
                     "$i_{32}$ at all). With a mass centre off link 3's $x$ axis a term "
                     "$-a_2 m_3 d_{3y} \\sin\\theta_3$ appears too."},
    (3, 1): {"agrees": True, "title": "agrees under the paper's assumptions",
             "text": "It is zero only because $I_3^{xz} = I_3^{yz} = 0$ and $d_{3z} = 0$ (and $b_2 = b_3 = 0$): "
                     "the general element above is a combination of $\\sin(\\theta_2+\\theta_3)$ and "
                     "$\\cos(\\theta_2+\\theta_3)$ with exactly those coefficients."},
    (2, 2): {"agrees": False, "title": "typo",
             "corrected": I["I2zz"] + m2 * d2**2 + I["I3zz"] + m3 * (a2**2 + d3**2 + 2 * a2 * d3 * C3),
             "text": "The first $m_3 d_3^2$ must read $m_2 d_2^2$ (link 2's own mass-centre term; the printed "
                     "formula counts link 3's twice and link 2's never)."},
    (2, 1): {"agrees": True, "title": "agrees under the paper's assumptions",
             "text": "Zero needs $I_2^{xz} = I_2^{yz} = I_3^{xz} = I_3^{yz} = 0$ and $d_{2z} = d_{3z} = 0$, as the "
                     "general element shows."},
    (1, 1): {"agrees": False, "title": "wrong terms",
             "corrected": I["I1yy"] + m1 * d1**2 + I["I2xx"] * S2**2 + I["I2yy"] * C2**2
             + m2 * (a1 + d2 * C2) ** 2 + I["I3xx"] * S23**2 + I["I3yy"] * C23**2
             + m3 * (a1 + a2 * C2 + d3 * C23) ** 2,
             "text": "The mass-centre terms are the squared distances of $C_2$ and $C_3$ from the joint-1 axis, "
                     "$m_2(a_1 + d_2 C_2)^2 + m_3(a_1 + a_2 C_2 + d_3 C_{23})^2$. The printed "
                     "$m_2 d_2(2 a_1 S_2 - d_2 C_2^2)$ and $m_3 a_2(2 a_1 S_2 - a_2 C_2^2)$ have $S_2$ where the "
                     "paper's own eq. (15b) gives $C_2$, the wrong sign on the squares, no $(m_2 + m_3) a_1^2$, "
                     "and (in the $m_3$ term) none of the $d_3$ terms, which Step 2 only later sets to zero."},
}


def paper_design(corrected: bool):
    """The arm of Steps 1-6 with the built-in arm's lengths: d3 = 0, I2xx = I2yy, I3xx = I3yy,
    m2 d2 = -m3 a2 and d2 = -a2 (so m2 = m3); ``corrected`` instead makes the cos^2(theta2)
    coefficient of i_11 vanish with I2xx - I2yy = m2 d2^2 + m3 a2^2."""
    A2, A3 = ARM.joints[1].dh.a, ARM.joints[2].dh.a
    mass3 = 1.0
    mass2, d2_ = mass3, -A2  # the paper's m2 d2 = -m3 a2 together with d2 = -a2
    i2 = 0.01
    i2xx = i2 + (mass2 * d2_**2 + mass3 * A2**2 if corrected else 0.0)
    link1 = ARM.links[0].inertial
    link2 = Inertial(mass2, (d2_ - A2, 0.0, 0.0), (i2xx, i2, i2xx + i2, 0.0, 0.0, 0.0))
    link3 = Inertial(mass3, (-A3, 0.0, 0.0), (0.004, 0.004, 0.006, 0.0, 0.0, 0.0))
    return ARM.with_inertials([link1, link2, link3]).replace(name="paper-design" + ("-corrected" if corrected else ""))


def steps_section(lines: list[str]) -> None:
    lines.append("## Steps 1–6 and eq. (16): the conditions are not sufficient\n")
    general = ours(1, 1, assume=True).xreplace({d3: 0})
    poly = sp.Poly(canonical(general), *TRIG)
    varying = [(sp.Mul(*[t**e for t, e in zip(TRIG, mono, strict=True)]), sp.factor(c))
               for mono, c in poly.terms() if any(mono)]
    lines.append(
        "With $d_3 = 0$ (Step 2) and the paper's other assumptions, dynsimp's $i_{11}$ varies through these "
        "products of $\\cos/\\sin$ only; $i_{11}$ is constant exactly when every coefficient vanishes:\n"
    )
    lines.append("| product | coefficient |\n|---|---|")
    for trig, coeff in varying:
        lines.append(f"| ${tex(trig)}$ | ${tex(coeff)}$ |")
    lines.append("")
    lines.append(
        "So the conditions are $I_3^{xx} = I_3^{yy}$, $m_2 d_2 + m_3 a_2 = 0$ (the paper's, from the "
        "$\\cos\\theta_2$ term) and $I_2^{xx} - I_2^{yy} = m_2 d_2^2 + m_3 a_2^2$. The paper asks "
        "$I_2^{xx} = I_2^{yy}$ and $d_2 = -a_2$ instead, which leaves $(m_2 d_2^2 + m_3 a_2^2)\\cos^2\\theta_2$ "
        "in $i_{11}$: a positive coefficient for any real link, so **a design meeting the printed Steps 1–6 still "
        "has a configuration-dependent GIM**. The corrected condition is realizable: it asks link 2 to be "
        "disc-like about its own $x$ axis ($I_2^{xx}$ large), and the triangle inequality "
        "$I_2^{xx} \\le I_2^{yy} + I_2^{zz}$ then needs $I_2^{zz} \\ge m_2 d_2^2 + m_3 a_2^2$.\n"
    )
    for corrected in (False, True):
        robot = paper_design(corrected)
        analysis = analyze(robot)
        q_a, q_b = np.array([0.0, 0.0, 0.0]), np.array([0.0, math.pi / 2, 0.0])
        M_a, M_b = dynsimp.gim(robot, q_a), dynsimp.gim(robot, q_b)
        e = analysis.element(1, 1)
        name = "corrected design" if corrected else "the paper's design"
        lines.append(
            f"- **{name}** (`saha3` lengths, $m_2 = m_3 = 1$ kg, $d_2 = -a_2$, $d_3 = 0$, "
            f"$I_2^{{xx}} {'- I_2^{yy} = m_2 d_2^2 + m_3 a_2^2' if corrected else '= I_2^{yy}'}$): "
            f"`dynsimp.gim` gives $i_{{11}} = {M_a[0, 0]:.6g}$ at $\\theta_2 = 0$ and ${M_b[0, 0]:.6g}$ at "
            f"$\\theta_2 = \\pi/2$; `analyze` says $i_{{11}}$ is {e.classification}"
            + (f" in $\\theta_{{{', '.join(map(str, e.depends_on))}}}$" if e.depends_on else "")
            + f", coriolis_vanishes = {analysis.coriolis_vanishes}."
        )
        if corrected:
            assert analysis.coriolis_vanishes and abs(M_a[0, 0] - M_b[0, 0]) < 1e-12
            constant = {f"i_{{{i}{j}}}": float(analysis.element(i, j).expression) for (i, j) in analysis.gim}
        else:
            assert not analysis.coriolis_vanishes and e.depends_on == (2,)
    lines.append("")
    lines.append(
        "For the corrected design dynsimp finds the constant GIM "
        + ", ".join(f"${k} = {v:.6g}$" for k, v in constant.items())
        + ". Eq. (16) prints $i_{11} = I_1^{yy} + m_1 d_1^2 + I_2^{xx} + I_3^{xx}$ (it misses "
        "$(m_2 + m_3) a_1^2$ — zero for this arm only if $a_1 = 0$), and "
        "$i_{22} = i_{32} = I_3^{zz} + m_3 d_2^2$, where the derivation above gives "
        "$i_{22} = I_2^{zz} + m_2 d_2^2 + I_3^{zz} + m_3 a_2^2$ and $i_{32} = I_3^{zz}$ once $d_3 = 0$; its "
        "$i_{33} = I_3^{zz} + m_3 d_3^2$ is right.\n"
    )
    symbolic = analyze(ARM, SYMBOLIC)
    i16 = {
        (1, 1): I["I1yy"] + m1 * d1**2 + I["I2xx"] + I["I3xx"],
        (2, 2): I["I3zz"] + m3 * d2**2,
        (3, 2): I["I3zz"] + m3 * d2**2,
        (3, 3): I["I3zz"] + m3 * d3**2,
    }
    del symbolic
    robot = paper_design(True)
    values = {I["I1yy"]: robot.links[0].inertial.inertia[1], m1: robot.links[0].inertial.mass,
              d1: math.hypot(robot.links[0].inertial.com[0] + ARM.joints[0].dh.a, robot.links[0].inertial.com[2]),
              I["I2xx"]: robot.links[1].inertial.inertia[0], I["I3xx"]: robot.links[2].inertial.inertia[0],
              I["I3zz"]: robot.links[2].inertial.inertia[2], m3: robot.links[2].inertial.mass,
              d2: robot.links[1].inertial.com[0] + ARM.joints[1].dh.a, d3: 0.0}
    M = dynsimp.gim(robot, Q)
    lines.append("Eq. (16) evaluated for the corrected design against `dynsimp.gim` at the configuration above:\n")
    lines.append("| element | eq. (16) | dynsimp.gim |\n|---|---|---|")
    for (i, j), expr in i16.items():
        lines.append(f"| $i_{{{i}{j}}}$ | {float(expr.xreplace(values)):.6g} | {M[i - 1, j - 1]:.6g} |")
    lines.append("")


def kinematics_section(lines: list[str]) -> None:
    lines.append("## Eqs. (11), (12), (13e) and (15): typos in the building blocks\n")
    M_engine = dynsimp.gim(ARM, Q)
    M_printed = gim_by_eq12(ARM, Q, printed=True)
    M_derived = gim_by_eq12(ARM, Q, printed=False)
    assert np.allclose(M_derived, M_engine, atol=1e-12)
    assert not np.allclose(M_printed, M_engine, atol=1e-6)
    worst = np.unravel_index(np.abs(M_printed - M_engine).argmax(), M_engine.shape)
    composite_form, composite_32 = (composite_element(ARM, Q, 2, 1), composite_element(ARM, Q, 3, 2))
    lines.append(
        "- **Eq. (12)** prints "
        "$m_k(\\mathbf e_i \\times \\mathbf d_k)^T(\\mathbf e_j \\times \\boldsymbol\\rho_{ik})$; "
        "summing the kinetic energy of link $k$ gives "
        "$m_k(\\mathbf e_i \\times \\boldsymbol\\rho_{ik})^T(\\mathbf e_j \\times \\boldsymbol\\rho_{jk})$ (the "
        "velocity of $C_k$ per unit rate of joint $i$ is $\\mathbf e_i \\times \\boldsymbol\\rho_{ik}$). "
        "Summed over $k \\ge i$ with plain forward kinematics at the configuration above, the derived form "
        f"matches `dynsimp.gim` to {np.abs(M_derived - M_engine).max():.1e}; the printed one is off by "
        f"{M_printed[worst] - M_engine[worst]:+.4g} kg m² in $i_{{{worst[0] + 1}{worst[1] + 1}}}$. "
        "Its left side $\\mathbf e_i^T \\tilde{\\mathbf I}_i \\mathbf e_j$ (the composite inertia about "
        "$O_i$) equals the sum only when $O_i$ can be taken on axis $j$: on this arm it gives "
        f"$i_{{21}} = {_clean(composite_form):.6g}$ where `dynsimp.gim` gives {_clean(M_engine[1, 0]):.6g}, and "
        f"$i_{{32}} = {_clean(composite_32):.6g}$ against {_clean(M_engine[2, 1]):.6g}. Eqs. (13a–f) use the "
        "derived form, except:"
    )
    # on saha3 itself i_21 vanishes whichever rho is used; move the mass centres off the plane of
    # the links (d_2z = 0.05 m, d_3z = 0.03 m) so that the typo shows
    inertials = [lk.inertial for lk in ARM.links]
    moved = [Inertial(x.mass, (x.com[0], x.com[1], dz), x.inertia)
             for x, dz in zip(inertials[1:], (0.05, 0.03), strict=True)]
    offset = ARM.with_inertials([inertials[0], *moved])
    M_offset = dynsimp.gim(offset, Q)
    e_printed = i21_by_eq13e(offset, Q, printed=True)
    e_derived = i21_by_eq13e(offset, Q, printed=False)
    assert abs(e_derived - M_offset[1, 0]) < 1e-12 and abs(e_printed - M_offset[1, 0]) > 1e-6
    lines.append(
        "- **Eq. (13e)**: link 3's term must have $\\boldsymbol\\rho_{13}$ where $\\boldsymbol\\rho_{12}$ is "
        "printed, $m_3(\\boldsymbol\\rho_{13}^T\\boldsymbol\\rho_{23}\\mathbf 1 - "
        "\\boldsymbol\\rho_{13}\\boldsymbol\\rho_{23}^T)$ (as eq. (14e) then uses). On `saha3` both give 0; with "
        "the mass centres of links 2 and 3 moved 0.05 m and 0.03 m along their $z$ axes, at the configuration "
        f"above the printed form gives $i_{{21}} = {e_printed:.6g}$, the corrected one {e_derived:.6g}, "
        f"`dynsimp.gim` {M_offset[1, 0]:.6g}."
    )
    lines.append(
        "- **Eq. (11b)** prints $\\tilde{\\boldsymbol\\delta}_i = \\sum_k m_j \\boldsymbol\\rho_{ij}$; "
        "the index is $k$: "
        "$\\sum_{k=i}^n m_k \\boldsymbol\\rho_{ik}$ (the first moment the engine's gravity torques use)."
    )
    # eq. (15): rotations of the frames in the base, from the model's placements
    kin = kinematics(ARM, Q)
    c1, s1, c2, s2 = math.cos(Q[0]), math.sin(Q[0]), math.cos(Q[1]), math.sin(Q[1])
    c23, s23 = math.cos(Q[1] + Q[2]), math.sin(Q[1] + Q[2])
    q1_printed = np.array([[c1, 0, s1], [s1, 0, -c1], [0, 1, 1]])
    q3_printed = np.array([[c1 * c23, -c1 * s23, s1], [s1 * c23, -s1 * s23, -c1], [s2, c2, 0]])
    q3_derived = q3_printed.copy()
    q3_derived[2] = [s23, c23, 0]
    q1_derived = q1_printed.copy()
    q1_derived[2] = [0, 1, 0]
    assert np.allclose(kin[0][5], q1_derived) and not np.allclose(kin[0][5], q1_printed)
    assert np.allclose(kin[2][5], q3_derived) and not np.allclose(kin[2][5], q3_printed)
    assert np.allclose(kin[1][5], [[c1 * c2, -c1 * s2, s1], [s1 * c2, -s1 * s2, -c1], [s2, c2, 0]])
    lines.append(
        "- **Eq. (15a)**: the last row of $\\mathbf Q_1$ is $[0, 1, 0]$, not $[0, 1, 1]$ (a rotation). "
        "**Eq. (15c)**: the last row of $\\tilde{\\mathbf Q}_3$ is $[S_{23}, C_{23}, 0]$, not $[S_2, C_2, 0]$. "
        "**Eq. (15b)** is right. (Checked against the model's own placements at the configuration above.)\n"
    )


# =============================================================================================
# Part II: the tool's synthesis on the seed arm (issue 4, "The paper, reproduced and corrected")
# =============================================================================================

FIGURES = OUT.parent / "figures"
SWEEP_CONFIGURATIONS = 10_000  # random configurations for every numeric spread below
ELEMENTS = [(1, 1), (2, 1), (2, 2), (3, 1), (3, 2), (3, 3)]
A1, A2, A3 = (float(ARM.joints[k].dh.a) for k in range(3))
MASS = [lk.inertial.mass for lk in ARM.links]
LIMITS_DEG = [(math.degrees(j.limits.lower), math.degrees(j.limits.upper)) for j in ARM.joints]
# the 12 parameters the invariant conditions fix (paper notation: d_k from O_k, central inertia)
UNKNOWNS = [d["d3x"], d["d3y"], d["d2y"], d["d2x"], I["I3xx"], I["I2xx"], I["I3xy"], I["I2xy"],
            I["I3xz"], I["I3yz"], I["I2yz"], I["I2xz"]]
C = {f"c{k}{x}": sp.Symbol(f"c{k}{x}") for k in (1, 2, 3) for x in "xyz"}
D_TO_C = {d[f"d{k}{x}"]: C[f"c{k}{x}"] + (sp.Symbol(f"a{k}") if x == "x" else 0) for k in (1, 2, 3) for x in "xyz"}
SAHA_NUMBERS = {sp.Symbol(f"a{k}"): sp.nsimplify(ARM.joints[k - 1].dh.a) for k in (1, 2, 3)}


def _equation(entry: dict) -> sp.Expr:
    """The left side of one of the tool's ``"Eq(<expr>, 0)"`` condition strings."""
    equation = sp.sympify(entry["equation"], locals={str(s): s for s in (*C.values(), *I.values(), m1, m2, m3)})
    assert isinstance(equation, sp.Eq) and equation.rhs == 0, entry
    return equation.lhs


def varying_coefficients(expr: sp.Expr, *, constant_too: bool = False) -> list[sp.Expr]:
    """The coefficients of the non-constant cos/sin products of ``expr`` (and of the constant
    term when ``constant_too``): the element is constant (zero) exactly when they all vanish."""
    poly = sp.Poly(canonical(expr), *TRIG)
    return [sp.factor(c) for mono, c in poly.terms() if any(mono) or constant_too]


def sampled(robot, count: int = SWEEP_CONFIGURATIONS, seed: int = 2) -> np.ndarray:
    rng = np.random.default_rng(seed)
    low = [j.limits.lower for j in robot.joints]
    high = [j.limits.upper for j in robot.joints]
    return rng.uniform(low, high, size=(count, robot.dof))


def spreads(robot) -> tuple[dict[tuple[int, int], float], float]:
    """max - min of every GIM element over the random configurations (``dynsimp.gim``), and the
    largest diagonal element (the GIM's natural size)."""
    M = dynsimp.gim(robot, sampled(robot))
    out = {(i, j): float(np.ptp(M[:, i - 1, j - 1])) for i, j in ELEMENTS}
    return out, float(np.abs(np.diagonal(M, axis1=1, axis2=2)).max())


def is_invariant(robot) -> bool:
    s, size = spreads(robot)
    return max(s.values()) <= 1e-9 * size


# --- the conditions, with every parameter symbolic --------------------------------------------

def invariant_solution() -> dict[sp.Symbol, sp.Expr]:
    """Every varying coefficient of every element (Part I's formulas) set to zero, solved."""
    coefficients = [c for i, j in ELEMENTS for c in varying_coefficients(ours(i, j, assume=False))]
    solutions = sp.solve(coefficients, UNKNOWNS, dict=True)
    assert len(solutions) == 1, solutions
    return solutions[0]


# the readable statement of that solution, in the paper's notation: (lhs, rhs, meaning)
READABLE = [
    (d["d3x"], sp.Integer(0), "mass centre of link 3 on the joint-3 axis ($c_{3x} = -a_3$, $c_{3y} = 0$)"),
    (d["d3y"], sp.Integer(0), None),
    (d["d2y"], sp.Integer(0), "mass centre of links 2 + 3 together on the joint-2 axis"),
    (m2 * d["d2x"] + m3 * a2, sp.Integer(0), None),
    (I["I3xx"] - I["I3yy"], sp.Integer(0), "link 3's inertia the same about every axis in its plane of motion"),
    (I["I3xy"], sp.Integer(0), None),
    (I["I3xz"], sp.Integer(0), None),
    (I["I3yz"], sp.Integer(0), None),
    (I["I2xx"] - I["I2yy"], m2 * d["d2x"] ** 2 + m3 * a2**2,
     "links 2 + 3 with equal second moments along and across link 2 in the plane of motion"),
    (I["I2xy"], sp.Integer(0), None),
    (I["I2yz"], sp.Integer(0), None),
    (I["I2xz"], m2 * d["d2x"] * d["d2z"] + m3 * a2 * d["d3z"],
     "only a product of inertia that the mass centres' offsets along the axes need"),
]


def check_readable(solution: dict) -> None:
    """The readable set is the solution: it holds on it, and solving it gives it back."""
    equations = [lhs - rhs for lhs, rhs, _ in READABLE]
    for eq in equations:
        assert sp.simplify(eq.xreplace(solution)) == 0, eq
    back = sp.solve(equations, UNKNOWNS, dict=True)
    assert len(back) == 1 and all(sp.simplify(back[0][k] - v) == 0 for k, v in solution.items())


def check_tool_agrees(conditions: list[dict], solution: dict) -> None:
    """The tool's conditions (kinematics numeric, c-parameters) have the same unique solution as
    Part I's formulas with saha3's lengths."""
    eqs = [_equation(c) for c in conditions]
    unknowns = [C[f"c{u.name[1:]}"] if u.name.startswith("d") else u for u in UNKNOWNS]
    found = sp.solve(eqs, unknowns, dict=True)
    assert len(found) == 1, found
    for u, cu in zip(UNKNOWNS, unknowns, strict=True):
        ours_value = solution[u].xreplace(D_TO_C).xreplace(SAHA_NUMBERS)
        if u.name.startswith("d") and u.name.endswith("x"):
            ours_value -= SAHA_NUMBERS[sp.Symbol(f"a{u.name[1]}")]
        assert sp.simplify(found[0][cu] - ours_value) == 0, (u, found[0][cu], ours_value)


def balanced_solution() -> dict:
    coefficients = [c for g in ANALYSIS.gravity
                    for c in varying_coefficients(g.expression.xreplace(TO_D), constant_too=True)]
    solutions = sp.solve(coefficients, [d["d3x"], d["d3y"], d["d2y"], d["d2x"]], dict=True)
    assert len(solutions) == 1, solutions
    assert canonical(ANALYSIS.gravity[0].expression) == 0  # joint 1 vertical: never any torque
    return solutions[0]


# --- designs built from saha3 ------------------------------------------------------------------

def saha3_with(link2: dict, link3: dict, name: str):
    """saha3 with some numbers of links 2 and 3 replaced (mass, com, inertia as 6-tuple)."""
    inertials = [lk.inertial for lk in ARM.links]
    for k, change in ((1, link2), (2, link3)):
        x = inertials[k]
        inertials[k] = Inertial(change.get("mass", x.mass), tuple(change.get("com", x.com)),
                                tuple(change.get("inertia", x.inertia)))
    return ARM.with_inertials(inertials).replace(name=name)


def paper_designs() -> dict[str, tuple]:
    """saha3 with the printed Steps 1-6 applied (as few changes as they allow), and variants."""
    i3 = ARM.links[2].inertial.inertia
    i3_round = ((i3[0] + i3[1]) / 2, (i3[0] + i3[1]) / 2, i3[2], 0.0, 0.0, 0.0)
    i2 = ARM.links[1].inertial.inertia
    mass3 = ARM.links[2].inertial.mass
    mass2 = mass3  # Step 6's m2 d2 = -m3 a2 together with d2 = -a2 forces m2 = m3
    d2x = -A2
    link3 = {"com": (-A3, 0.0, 0.0), "inertia": i3_round}  # Step 2: d3 = 0; Step 6: I3xx = I3yy
    printed = saha3_with({"mass": mass2, "com": (d2x - A2, 0.0, 0.0), "inertia": (i2[1], i2[1], i2[2], 0, 0, 0)},
                         link3, "printed")
    extra = mass2 * d2x**2 + mass3 * A2**2
    i2_fixed = (i2[1] + extra, i2[1], i2[1] + extra, 0.0, 0.0, 0.0)  # I2zz raised for the triangle inequality
    fixed = saha3_with({"mass": mass2, "com": (d2x - A2, 0.0, 0.0), "inertia": i2_fixed}, link3, "corrected")
    off_y = saha3_with({"mass": mass2, "com": (d2x - A2, 0.02, 0.0), "inertia": i2_fixed}, link3, "d2y")
    off_z = saha3_with({"mass": mass2, "com": (d2x - A2, 0.0, 0.03), "inertia": i2_fixed}, link3, "d2z")
    i2xz = mass2 * d2x * 0.03 + mass3 * A2 * 0.0  # dynsimp's I2xz = m2 d2x d2z + m3 a2 d3z
    off_z_fixed = saha3_with({"mass": mass2, "com": (d2x - A2, 0.0, 0.03),
                              "inertia": (*i2_fixed[:4], i2xz, 0.0)}, link3, "d2z, I2xz")
    both_z = saha3_with({"mass": mass2, "com": (d2x - A2, 0.0, 0.05), "inertia": i2_fixed},
                        {**link3, "com": (-A3, 0.0, 0.05)}, "d2z = d3z")
    return {
        "D0": (printed, "the printed Steps 1–6: $d_3 = 0$, diagonal inertias, $I_2^{xx} = I_2^{yy}$, "
                        "$I_3^{xx} = I_3^{yy}$, $m_2 d_2 = -m_3 a_2$, $d_2 = -a_2$ (so $m_2 = m_3$ = "
                        f"{mass3:g} kg), mass centres on the link lines", False),
        "D1": (fixed, "D0 with Step 6 corrected: $I_2^{xx} - I_2^{yy} = m_2 d_2^2 + m_3 a_2^2$ "
                      f"(= {extra:.4g} kg m²; $I_2^{{zz}}$ raised to {i2_fixed[2]:.4g} for the triangle inequality)",
               True),
        "D2": (off_y, "D1 with link 2's mass centre 0.02 m off the link line, across it "
                      "($d_{2y} = 0.02$ m; the printed list never asks $d_{2y} = 0$)", False),
        "D3": (off_z, "D1 with link 2's mass centre 0.03 m along the joint axes ($d_{2z} = 0.03$ m), "
                      "inertia still diagonal", False),
        "D4": (off_z_fixed, "D3 with the product of inertia dynsimp asks: "
                            f"$I_2^{{xz}} = m_2 d_{{2x}} d_{{2z}} + m_3 a_2 d_{{3z}}$ = {i2xz:.4g} kg m²", True),
        "D5": (both_z, "D1 with both mass centres 0.05 m along the joint axes ($d_{2z} = d_{3z} = 0.05$ m, "
                       "so $\\mathbf d_3 \\ne \\mathbf 0$)", True),
    }


# --- the figures -----------------------------------------------------------------------------

def sweep_path(count: int = 241) -> tuple[np.ndarray, np.ndarray]:
    """q1 = 0; q2 and q3 from their lower to their upper limits together."""
    s = np.linspace(0.0, 1.0, count)
    lo = np.array([j.limits.lower for j in ARM.joints])
    hi = np.array([j.limits.upper for j in ARM.joints])
    Q = lo + s[:, None] * (hi - lo)
    Q[:, 0] = 0.0
    return s, Q


def _sweep_axis(ax, show_labels: bool) -> None:
    lo = [math.degrees(j.limits.lower) for j in ARM.joints]
    hi = [math.degrees(j.limits.upper) for j in ARM.joints]
    ticks = np.linspace(0.0, 1.0, 5)
    ax.set_xticks(ticks)
    if show_labels:
        ax.set_xticklabels([f"{lo[1] + t * (hi[1] - lo[1]):.0f}°\n{lo[2] + t * (hi[2] - lo[2]):.0f}°" for t in ticks],
                           fontsize=8)
        ax.set_xlabel("$q_2$ (top) and $q_3$ (bottom), swept together; $q_1 = 0$", fontsize=8)
    else:
        ax.set_xticklabels([])
    ax.grid(alpha=0.3)


def _zeroed(y: np.ndarray) -> np.ndarray:
    """Round-off (below 1e-12 of the unit) drawn as the zero it is."""
    return np.where(np.abs(y) < 1e-12, 0.0, y)


def _zero_axis(ax, yb: np.ndarray, ya: np.ndarray, unit: str, span: float) -> None:
    ax.set_ylabel(unit, fontsize=8)
    ax.tick_params(labelsize=8)
    if not yb.any() and not ya.any():  # identically zero in both: say so instead of a blank scale
        ax.set_ylim(-span, span)
        ax.set_yticks([-span, 0.0, span])
        ax.text(0.5, 0.62, "zero in both", transform=ax.transAxes, ha="center", fontsize=9, color="0.3")


def make_figures(before, after, designs: dict, folder: Path) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    s, Q = sweep_path()
    Mb, Ma = dynsimp.gim(before, Q), dynsimp.gim(after, Q)
    assert np.ptp(Ma, axis=0).max() < 1e-12 and min(np.ptp(Mb[:, i, j]) for i, j in [(0, 0), (1, 1), (2, 1)]) > 0.1
    files = {}

    fig, axes = plt.subplots(2, 3, figsize=(11, 6.4), sharex=True, constrained_layout=True)
    layout = [(1, 1), (2, 2), (3, 3), (2, 1), (3, 1), (3, 2)]  # diagonal on top, couplings below
    for ax, (i, j) in zip(axes.ravel(), layout, strict=True):
        yb, ya = _zeroed(Mb[:, i - 1, j - 1]), _zeroed(Ma[:, i - 1, j - 1])
        ax.plot(s, yb, color="tab:blue", lw=1.8, label="saha3 as built")
        ax.plot(s, ya, color="tab:orange", lw=1.8, ls="--", label="dynsimp invariant design")
        _zero_axis(ax, yb, ya, "kg m²", 0.1)
        ax.set_title(f"$i_{{{i}{j}}}$", fontsize=11)
        _sweep_axis(ax, show_labels=ax in axes[1])
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=9)
    fig.suptitle("GIM elements of the seed arm along a sweep of $q_2$, $q_3$ through their limits", fontsize=11)
    files["gim"] = "saha3_gim_sweep.png"
    fig.savefig(folder / files["gim"], dpi=110)
    plt.close(fig)

    gb, ga = dynsimp.gravity_torques(before, Q), dynsimp.gravity_torques(after, Q)
    assert np.abs(ga).max() < 1e-12 and np.abs(gb[:, 0]).max() < 1e-12 and np.abs(gb[:, 1:]).max() > 1.0
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4), constrained_layout=True)
    for k, ax in enumerate(axes):
        yb, ya = _zeroed(gb[:, k]), _zeroed(ga[:, k])
        ax.plot(s, yb, color="tab:blue", lw=1.8, label="saha3 as built")
        ax.plot(s, ya, color="tab:orange", lw=1.8, ls="--", label="dynsimp invariant design")
        _zero_axis(ax, yb, ya, "N m", 1.0)
        ax.set_title(f"gravity torque $g_{k + 1}$", fontsize=11)
        _sweep_axis(ax, show_labels=True)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=9)
    fig.suptitle("Gravity torques of the seed arm along the same sweep", fontsize=11)
    files["gravity"] = "saha3_gravity_sweep.png"
    fig.savefig(folder / files["gravity"], dpi=110)
    plt.close(fig)

    q2 = np.linspace(ARM.joints[1].limits.lower, ARM.joints[1].limits.upper, 241)
    Q2 = np.column_stack([np.zeros_like(q2), q2, np.full_like(q2, 0.5)])
    fig, ax = plt.subplots(figsize=(6.4, 3.8), constrained_layout=True)
    curves = [(before, "saha3 as built", "tab:blue", "-"),
              (designs["D0"][0], "D0: the paper's printed Steps 1–6", "tab:red", "-"),
              (designs["D1"][0], "D1: Step 6 corrected", "tab:green", "--"),
              (after, "dynsimp invariant design", "tab:orange", ":")]
    for robot, label, color, style in curves:
        i11 = dynsimp.gim(robot, Q2)[:, 0, 0]
        assert (np.ptp(i11) > 0.1) == (robot in (before, designs["D0"][0]))  # the caption's claim
        ax.plot(np.degrees(q2), i11, color=color, ls=style, lw=1.8, label=label)
    ax.set_xticks(np.arange(-120, 121, 30))
    ax.set_xlabel("$q_2$ (°); $q_1 = 0$, $q_3 = 0.5$ rad (irrelevant once $d_3 = 0$)", fontsize=9)
    ax.set_ylabel("$i_{11}$ (kg m²)", fontsize=9)
    ax.set_title("$i_{11}$: the printed conditions leave it varying", fontsize=11)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    files["i11"] = "paper_i11.png"
    fig.savefig(folder / files["i11"], dpi=110)
    plt.close(fig)
    return files


# --- the page, part II ------------------------------------------------------------------------

def _fmt(x: float) -> str:
    return f"{x:.3g}"


def verification_table(results: list[tuple[str, object]], lines: list[str]) -> None:
    header = "| figure | " + " | ".join(name for name, _ in results) + " |"
    lines += [header, "|---|" + "---|" * len(results)]
    rows = [("configurations", "configurations", "{:d}"), ("max spread of a GIM element (kg m²)", "max_gim_spread", ""),
            ("max \\|Coriolis-matrix entry\\| (kg m²/s, rates ≤ 1 rad/s)", "max_coriolis", ""),
            ("max \\|off-diagonal GIM element\\| (kg m²)", "max_offdiagonal", ""),
            ("max \\|gravity torque\\| (N m)", "max_gravity", ""),
            ("smallest GIM eigenvalue (kg m²)", "min_gim_eigenvalue", "")]
    for label, attr, form in rows:
        cells = [form.format(getattr(v, attr)) if form else _fmt(getattr(v, attr)) for _, v in results]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines.append("")


def conditions_section(invariant, lines: list[str]) -> dict:
    from dynsimp.synthesis.conditions import goal_alternatives
    from dynsimp.synthesis.requirements import Goal

    lines.append("## The tool's conditions next to the paper's Steps 1–6\n")
    lines.append(
        f"`dynsimp.simplify(saha3, \"invariant\")` reports these {len(invariant.conditions)} independent conditions "
        f"(kinematics numeric — saha3's $a_1 = {A1:g}$, $a_2 = {A2:g}$, $a_3 = {A3:g}$ m — and the inertial parameters "
        "symbolic: `c3x` is link 3's mass centre in its link frame, `I3xx` its central inertia; products of "
        "inertia are the tensor entries, $I^{xy} = -\\int xy\\,dm$):\n"
    )
    for c in invariant.conditions:
        lines.append(f"- ${c['latex']}$ ({c['kind']})")
    lines.append("")
    solution = invariant_solution()
    check_readable(solution)
    check_tool_agrees(invariant.conditions, solution)
    lines.append(
        "With **every** parameter symbolic, Part I's elements give the same conditions in general: setting the "
        "coefficient of every varying $\\cos/\\sin$ product of $i_{11} \\ldots i_{33}$ to zero and solving "
        "(for $a_1, a_2 \\ne 0$) gives exactly the set below, in the paper's notation ($d_k$ from $O_k$, "
        "$d_{kx} = c_{kx} + a_k$). The script checks that this set and the solution coincide, and that with "
        f"saha3's lengths it is the unique solution of the tool's {len(invariant.conditions)} conditions above.\n"
    )
    lines.append("| condition | what it means |\n|---|---|")
    # a row with a meaning starts a group of rows
    groups: list[tuple[list[str], str]] = []
    for (lhs, rhs, meaning) in READABLE:
        cell = f"${tex(lhs)} = {tex(rhs)}$"
        if meaning is not None:
            groups.append(([cell], meaning))
        else:
            groups[-1][0].append(cell)
    for cells, meaning in groups:
        lines.append(f"| {', '.join(cells)} | {meaning} |")
    lines.append("")
    extra = sp.factor(solution[I["I2xx"]] - I["I2yy"])
    lines.append(
        f"Substituting $d_{{2x}} = {tex(solution[d['d2x']])}$, link 2's anisotropy is "
        f"$I_2^{{xx}} - I_2^{{yy}} = {tex(extra)}$; for saha3's masses ($m_2 = {MASS[1]:g}$, $m_3 = {MASS[2]:g}$ kg) "
        f"{float(extra.xreplace({a2: A2, m2: MASS[1], m3: MASS[2]})):.4g} kg m². "
        "Nothing fixes link 1 (it turns about joint 1 only), $I_2^{zz}$, $I_3^{zz}$, $d_{2z}$ or $d_{3z}$ (the last "
        "two only set $I_2^{xz}$).\n"
    )
    # alternatives, kinematics symbolic
    alternatives = goal_alternatives(ARM, Goal.parse("invariant"))
    text = [" and ".join(f"${c.latex} = 0$ ({c.kind})" for c in option) for option in alternatives]
    assert any(len(o) == 1 and str(o[0].expression) == "a2" for o in alternatives)
    coefficients = [c for i, j in ELEMENTS for c in varying_coefficients(ours(i, j, assume=False).xreplace({a2: 0}))]
    no_a2 = sp.solve(coefficients, [u for u in UNKNOWNS if u not in (d["d2x"],)] + [d["d2x"]], dict=True)
    assert len(no_a2) == 1 and no_a2[0][d["d3x"]] == 0 and no_a2[0][d["d3y"]] == 0
    # with a1 = 0 as well, d3x is free (the rest can compensate)
    coefficients = [c for i, j in ELEMENTS
                    for c in varying_coefficients(ours(i, j, assume=False).xreplace({a1: 0, a2: 0}))]
    rest = [u for u in UNKNOWNS if u not in (d["d3x"], d["d2x"])]
    assert len(sp.solve(coefficients, rest, dict=True)) == 1
    for i, j in [(2, 2), (3, 2)]:  # every varying term of these carries a2
        assert all(sp.rem(sp.Poly(c, a2), sp.Poly(a2, a2)).is_zero
                   for c in varying_coefficients(ours(i, j, assume=False)))
    lines.append(
        "`synthesis.conditions.goal_alternatives` (every kinematic parameter symbolic) finds where an "
        "element's conditions share a factor: " + "; **or** ".join(text) + " — from $i_{22}$ and $i_{32}$, "
        "whose varying terms all carry $a_2$. That is the paper's choice in Step 2 ($a_2 = 0$ or $d_3 = 0$). "
        "The alternative is per element: with $a_2 = 0$ the element $i_{11}$ still needs $d_{3x} = d_{3y} = 0$ "
        "(its terms $2 a_1 m_3 d_{3x} \\cos(\\theta_2+\\theta_3)$ and the like), unless $a_1 = 0$ too (both checked "
        "by solving the coefficients with $a_2 = 0$, and with $a_1 = a_2 = 0$).\n"
    )
    return solution


def verdicts_section(solution: dict, invariant, lines: list[str]) -> dict:
    designs = paper_designs()
    measured = {}
    for key, (robot, _, expect) in designs.items():
        s, size = spreads(robot)
        worst = max(s, key=s.get)
        analysis = analyze(robot)
        invariant_now = max(s.values()) <= 1e-9 * size
        assert invariant_now == expect == analysis.coriolis_vanishes, (key, s)
        measured[key] = (s, size, worst, analysis)
    tool_design = invariant.modified
    tool_d2 = tool_design.links[1].inertial.com[0] + A2
    assert is_invariant(tool_design) and abs(tool_d2 + A2) > 0.1  # d2 = -a2 not needed
    assert tool_design.links[1].inertial.mass != tool_design.links[2].inertial.mass
    # the symbolic facts each verdict rests on
    assert solution[d["d3x"]] == 0 and solution[d["d3y"]] == 0 and d["d3z"] not in solution
    assert sp.simplify(solution[I["I3xx"]] - I["I3yy"]) == 0
    assert sp.simplify(solution[d["d2x"]] + m3 * a2 / m2) == 0
    assert sp.simplify(solution[I["I2xx"]] - I["I2yy"]) != 0
    assert solution[d["d2y"]] == 0
    assert solution[I["I2xz"]] != 0 and all(solution[I[k]] == 0 for k in ("I2xy", "I2yz", "I3xy", "I3xz", "I3yz"))
    assert not varying_coefficients(ours(3, 3, assume=False))  # Step 1: i_33 asks nothing
    assert not varying_coefficients(ours(2, 2, assume=False).xreplace({d["d3x"]: 0, d["d3y"]: 0}))  # Step 4
    assert solution[I["I2xz"]].xreplace({d["d2z"]: 0, d["d3z"]: 0}) == 0  # in-plane mass centres: diagonal

    def spread_text(key: str) -> str:
        s, size, worst, analysis = measured[key]
        if max(s.values()) <= 1e-9 * size:
            return f"every element constant (largest spread {max(s.values()):.1e} kg m²)"
        e = analysis.element(*worst)
        return (f"$i_{{{worst[0]}{worst[1]}}}$ spreads over {s[worst]:.4g} kg m² (varying in "
                f"$\\theta_{{{', '.join(map(str, e.depends_on))}}}$)")

    lines.append("### Step by step\n")
    lines.append(
        "Each verdict below is checked by the script, symbolically (on the solved set above) and numerically: the "
        f"designs D0–D5, all built from saha3, are measured with `dynsimp.gim` at {SWEEP_CONFIGURATIONS:,} random "
        "configurations within the joint limits (spread = max − min of an element), and `analyze` classifies "
        "their elements.\n"
    )
    lines.append("| step | the paper asks | dynsimp asks | verdict |\n|---|---|---|---|")
    rows = [
        ("1 ($i_{33}$)", "nothing", "nothing", "**agree**"),
        ("2 ($i_{32}$, $i_{22}$)", "$d_3 = 0$: $C_3$ at $O_3$ (or $a_2 = 0$)",
         "$d_{3x} = d_{3y} = 0$: $C_3$ anywhere on the joint-3 axis (or $a_2 = 0$ for these two elements)",
         "**dynsimp weaker**: $d_{3z} \\ne 0$ is allowed (D5: " + spread_text("D5") + ")"),
        ("3, 5 ($i_{31}$, $i_{21}$)", "$\\mathbf I_2^C$, $\\mathbf I_3^C$ diagonal",
         "$I_3^{xy} = I_3^{xz} = I_3^{yz} = I_2^{xy} = I_2^{yz} = 0$, "
         "$I_2^{xz} = m_2 d_{2x} d_{2z} + m_3 a_2 d_{3z}$",
         "**agree** when the mass centres lie in the plane of the links, as Fig. 3 draws them; otherwise "
         "**differ**: diagonal is not sufficient (D3: " + spread_text("D3") + ") nor necessary (D4: "
         + spread_text("D4") + ")"),
        ("4 ($i_{22}$)", "nothing beyond Step 2", "nothing beyond Step 2", "**agree**"),
        ("6 ($i_{11}$)", "$I_3^{xx} = I_3^{yy}$", "$I_3^{xx} = I_3^{yy}$", "**agree**"),
        ("6", "$m_2 d_2 = -m_3 a_2$", "$m_2 d_{2x} + m_3 a_2 = 0$", "**agree**"),
        ("6", "$d_2 = -a_2$ (with the above, $m_2 = m_3$)", "nothing",
         f"**dynsimp weaker**: the tool's own design has $d_2 = {tool_d2:.3g}$ m, $m_2 \\ne m_3$, and is invariant"),
        ("6", "$I_2^{xx} = I_2^{yy}$", "$I_2^{xx} - I_2^{yy} = m_2 d_{2x}^2 + m_3 a_2^2$",
         "**differ**: the printed condition is not sufficient (D0: " + spread_text("D0") + "; D1, corrected: "
         + spread_text("D1") + ")"),
        ("Fig. 3 only", "(draws $C_2$ on the link line)", "$d_{2y} = 0$",
         "**dynsimp stronger**: the printed list omits it and it is needed (D2: " + spread_text("D2") + ")"),
    ]
    for row in rows:
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    lines.append("The designs (saha3's link 1 and lengths throughout):\n")
    lines.append("| design | what it satisfies | measured | `analyze`: Coriolis vanishes |\n|---|---|---|---|")
    for key, (_, text, _) in designs.items():
        lines.append(f"| {key} | {text} | {spread_text(key)} | {measured[key][3].coriolis_vanishes} |")
    lines.append("")
    s0 = measured["D0"][0]
    lines.append(
        "So the printed conditions are not sufficient in two places: Step 6's $I_2^{xx} = I_2^{yy}$ (D0 keeps a "
        f"$i_{{11}}$ that swings by {s0[(1, 1)]:.4g} kg m², {100 * s0[(1, 1)] / measured['D0'][1]:.0f} % of the "
        "largest diagonal element; Part I shows the term left over, $(m_2 d_2^2 + m_3 a_2^2)\\cos^2\\theta_2$), and "
        "the unstated $d_{2y} = 0$ (and, for Steps 3/5, $d_{2z} = d_{3z}$ when the inertia is kept diagonal). Two "
        "are stronger than needed: $d_2 = -a_2$ and $\\mathbf d_3 = \\mathbf 0$ (only its components across the "
        "joint-3 axis must vanish).\n"
    )
    return designs


def other_goals_section(invariant, balanced, decoupled, best, lines: list[str]) -> None:
    lines.append("### The goals `balanced` and `decoupled`\n")
    solution_b = balanced_solution()
    eqs = [_equation(c) for c in balanced.conditions]
    assert len(eqs) == 4 and balanced.feasible
    inv_eqs = [_equation(c) for c in invariant.conditions]
    inv_solution = sp.solve(inv_eqs, [C["c3x"], C["c3y"], C["c2y"], C["c2x"], I["I3xx"], I["I2xx"], I["I3xy"],
                                      I["I2xy"], I["I3xz"], I["I3yz"], I["I2yz"], I["I2xz"]], dict=True)[0]
    assert all(sp.simplify(e.xreplace(inv_solution)) == 0 for e in eqs)  # balanced follows from invariant
    lines.append(
        f"`balanced` (zero gravity torque everywhere) gives {len(eqs)} conditions: "
        + ", ".join(f"${c['latex']}$" for c in balanced.conditions)
        + ". With every parameter symbolic (Part I's gravity torques): "
        + ", ".join(f"${tex(k)} = {tex(v)}$" for k, v in solution_b.items())
        + " — the mass centre of link 3 on the joint-3 axis and that of links 2 + 3 on the joint-2 axis; "
        "joint 1 is vertical and never carries a gravity torque. All four follow from the invariant conditions, "
        "so on this arm **an invariant design is also statically balanced** (the verification below shows its "
        f"largest gravity torque, {invariant.verification.max_gravity:.1e} N m). The paper does not treat gravity.\n"
    )
    assert invariant.verification.max_gravity <= 1e-9 * invariant.verification.gravity_scale
    extra = [c for c in decoupled.conditions if c["equation"] not in {x["equation"] for x in invariant.conditions}]
    assert len(extra) == 1 and not decoupled.feasible and decoupled.modified is None
    target = I["I3zz"] + m3 * ((C["c3x"] + A3) ** 2 + C["c3y"] ** 2)
    ratio = sp.simplify(_equation(extra[0]) / sp.nsimplify(target))
    assert ratio.is_number and ratio > 0
    assert "parallel" in decoupled.reason and decoupled.blamed == ["i_32 = 0"]
    lines.append(
        f"`decoupled` adds one condition, ${extra[0]['latex']}$, i.e. "
        "$I_3^{zz} + m_3 (d_{3x}^2 + d_{3y}^2) = 0$: $i_{32}$'s constant part is link 3's moment of inertia about "
        "the joint-3 axis, a sum of non-negative terms, zero only for a body that is a line "
        "on the axis. The convex program (with its realizability margin) is infeasible and the tool says why:\n"
    )
    lines.append(f"> {decoupled.reason}\n")
    lines.append(
        "This is the paper's own remark in Section III (parallel axes give an element that is never zero) and "
        "why its eq. (16) keeps $i_{23} \\ne 0$: on this arm decoupling is impossible, invariance is the best "
        "there is.\n"
    )
    v0, v1 = best.verification_before, best.verification
    assert best.modified is not None and v1.max_offdiagonal < 1e-4 * v0.max_offdiagonal
    assert v1.min_gim_eigenvalue < 1e-3 * v0.min_gim_eigenvalue
    i3zz = best.modified.links[2].inertial.inertia[2]
    assert i3zz < 1e-3 * ARM.links[2].inertial.inertia[2]
    lines.append(
        f"With `best_effort=True` the program minimizes the coupling instead: the largest off-diagonal element "
        f"falls from {v0.max_offdiagonal:.3g} to {v1.max_offdiagonal:.2g} kg m², by shrinking $I_3^{{zz}}$ to "
        f"{i3zz:.2g} kg m² — link 3 squeezed onto its axis — and the smallest GIM eigenvalue falls with it, from "
        f"{v0.min_gim_eigenvalue:.3g} to {v1.min_gim_eigenvalue:.2g} kg m²: a nearly singular arm.\n"
    )


def design_section(invariant, counter, figures: dict[str, str], lines: list[str]) -> None:
    lines.append("## The verified modified arm\n")
    assert invariant.feasible and invariant.verification.configurations >= 10_000
    before, after = invariant.verification_before, invariant.verification
    assert after.max_gim_spread <= 1e-9 * after.gim_scale and after.max_coriolis <= 1e-9 * after.gim_scale
    lines.append(
        "`dynsimp.simplify(saha3, \"invariant\", envelopes=False)` (freedom `redistribute`: link masses kept, "
        "mass centres and inertia tensors free, no envelopes) changes these numbers (link frames; inertia about the "
        "mass centre):\n"
    )
    lines.append("| link | parameter | from | to |\n|---|---|---|---|")
    for c in invariant.changes:
        lines.append(f"| {c['link']} | `{c['parameter']}` | {c['from']:.6g} | {c['to']:.6g} |")
    lines.append("")
    lines.append(f"Verification, {after.configurations:,} random configurations (the tool's own figures):\n")
    verification_table([("saha3 as built", before), ("invariant design", after)], lines)
    new = [lk.inertial for lk in invariant.modified.links]
    old = [lk.inertial for lk in ARM.links]
    assert all(a.mass == b.mass for a, b in zip(old, new, strict=True))
    link1_moved = max(abs(x - y) for x, y in zip((*new[0].com, *new[0].inertia), (*old[0].com, *old[0].inertia),
                                                 strict=True))
    assert link1_moved < 1e-6 and new[0].mass == old[0].mass
    c2, c3 = new[1].com, new[2].com
    m2_, m3_ = new[1].mass, new[2].mass
    d2_ = c2[0] + A2
    assert abs(c3[0] + A3) < 1e-9 and abs(c3[1]) < 1e-9 and abs(c2[1]) < 1e-9
    assert abs(m2_ * d2_ + m3_ * A2) < 1e-9
    i2, i3 = new[1].inertia, new[2].inertia
    anisotropy = m2_ * d2_**2 + m3_ * A2**2
    assert abs((i2[0] - i2[1]) - anisotropy) < 1e-9 and abs(i3[0] - i3[1]) < 1e-9
    # central second moments of link 2 (integrals of x^2, y^2, z^2 dm) from its principal moments
    second = [(i2[1] + i2[2] - i2[0]) / 2, (i2[0] + i2[2] - i2[1]) / 2, (i2[0] + i2[1] - i2[2]) / 2]
    assert second[1] > 1e3 * max(second[0], second[2])
    from dynsimp.synthesis.program import REALIZABILITY_MARGIN
    from dynsimp.synthesis.requirements import reach as arm_reach

    reach = arm_reach(ARM)
    assert min(second) < 10 * REALIZABILITY_MARGIN * m2_ * reach**2  # on the realizability margin
    bar = math.sqrt(12 * second[1] / m2_)
    M = dynsimp.gim(invariant.modified, Q)
    lines.append("What the design means:\n")
    lines.append(
        f"- **Link 3**: mass centre moved from $c_{{3x}} = {old[2].com[0]:g}$ to ${c3[0]:.6g}$ m $= -a_3$: "
        "$C_3$ on the joint-3 axis, $d_3 = 0$ (Step 2). Its inertia made the same about every axis in the plane "
        f"of motion, $I_3^{{xx}} = I_3^{{yy}} = {i3[0]:.6g}$ kg m² (the rod had {old[2].inertia[0]:g} and "
        f"{old[2].inertia[1]:g}): the forearm turns like a disc about joint 3, so its inertia about the "
        "vertical axis no longer depends on $\\theta_2 + \\theta_3$."
    )
    izz_moved = abs(i3[2] - old[2].inertia[2])
    if izz_moved > 1e-9:
        lines[-1] += (f" ($I_3^{{zz}}$ moved by {izz_moved:.1e} kg m² although no condition asks it: the SDP "
                      "solver's tolerance, not a requirement.)")
    lines.append(
        f"- **Link 2**: mass centre moved from $c_{{2x}} = {old[1].com[0]:g}$ to ${c2[0]:.6g}$ m, i.e. "
        f"$d_2 = {d2_:.3g}$ m — **behind** joint 2: the link extends past its joint as a counterweight, so that "
        f"$m_2 d_2 + m_3 a_2 = {m2_:g} \\cdot ({d2_:.3g}) + {m3_:g} \\cdot {A2:g} = 0$ and links 2 + 3 have their "
        "common mass centre on the joint-2 axis (also what static balance needs)."
    )
    lines.append(
        f"- **Link 2's inertia** made anisotropic: $I_2^{{xx}} - I_2^{{yy}} = {i2[0] - i2[1]:.6g}$ kg m² "
        f"$= m_2 d_2^2 + m_3 a_2^2$ ({m2_ * d2_**2:.4g} + {m3_ * A2**2:.4g}), the corrected Step 6. Along the "
        "link, links 2 + 3 reach out by $m_2 d_2^2 + m_3 a_2^2$ (as point masses); link 2 must spread the same "
        "second moment *across* itself, in the plane of motion, so that the pair looks the same to the vertical "
        "joint-1 axis whatever $\\theta_2$. The nearest such body, in the tool's metric, has central second "
        f"moments $\\int x^2 dm, \\int y^2 dm, \\int z^2 dm$ = {second[0]:.2g}, {second[1]:.4g}, {second[2]:.2g} "
        "kg m²: all of link 2's mass on a thin bar across the link (along its $y$ axis), as long as a uniform "
        f"bar of {bar:.2f} m, centred {abs(d2_):.2g} m behind joint 2 — a body on the realizability margin. "
        "A designer would rather add mass than move it: see the `counterweights` variant below."
    )
    lines.append(
        "- **Link 1** is unchanged — no condition touches it — up to the solver's round-off "
        f"(its numbers move by at most {link1_moved:.1e}, below the tool's change threshold, so not listed)."
    )
    lines.append("")
    constant = {(i, j): float(M[i - 1, j - 1]) for i, j in ELEMENTS}
    lines.append(
        "The constant GIM of the design: " + ", ".join(f"$i_{{{i}{j}}} = {_clean(v):.6g}$"
                                                     for (i, j), v in constant.items())
        + " kg m² (at any configuration); the Coriolis matrix vanishes. Joints 2 and 3 stay coupled by the "
        "constant $i_{32} = I_3^{zz}$, and joint 1 is decoupled from both.\n"
    )
    assert abs(constant[(2, 1)]) < 1e-12 and abs(constant[(3, 1)]) < 1e-12
    assert abs(constant[(3, 2)] - i3[2]) < 1e-12
    lines.append(f"![GIM elements along a sweep, before and after](figures/{figures['gim']})\n")
    lines.append(
        f"Each GIM element along a sweep of $q_2$ from {LIMITS_DEG[1][0]:.0f}° to {LIMITS_DEG[1][1]:.0f}° together "
        f"with $q_3$ from {LIMITS_DEG[2][0]:.0f}° to {LIMITS_DEG[2][1]:.0f}° "
        "($q_1$ does not enter the GIM): saha3 as built (solid) and the invariant design (dashed, flat).\n"
    )
    lines.append(f"![Gravity torques along the sweep, before and after](figures/{figures['gravity']})\n")
    lines.append(
        "Gravity torques along the same sweep: the invariant design is statically balanced as well (joint 1 is "
        "vertical and carries none in either).\n"
    )
    lines.append(f"![i11 of the paper's designs over q2](figures/{figures['i11']})\n")
    lines.append(
        "$i_{11}$ over $q_2$ for saha3, the printed Steps 1–6 applied to it (D0), the same with Step 6 corrected "
        "(D1) and the tool's design.\n"
    )
    # counterweights
    cv0, cv = counter.verification_before, counter.verification
    assert counter.feasible and counter.added_mass > 0 and cv.max_gim_spread <= 1e-9 * cv.gim_scale
    per_link: dict[int, float] = {}
    for w in counter.counterweights:
        per_link[w.link] = per_link.get(w.link, 0.0) + w.mass
    for k, added in per_link.items():
        assert abs(counter.modified.links[k - 1].inertial.mass - ARM.links[k - 1].inertial.mass - added) < 1e-9
    # each counterweight is one rigid body: its mean square distance from the link origin is
    # |c|^2 + tr(Sigma_c) / m, with tr(Sigma_c) = tr(I_c) / 2 (parallel axes)
    far = max(float(np.linalg.norm(w.position)) for w in counter.counterweights)
    rms = {k: math.sqrt(sum(w.mass * float(np.dot(w.position, w.position)) + np.trace(w.inertial.tensor) / 2
                            for w in counter.counterweights if w.link == k) / m) for k, m in per_link.items()}
    assert all(abs(r - reach) <= 1e-3 * reach for r in rms.values())  # "at the bound"
    for w in counter.counterweights:  # behind the link's joint, spread across the link, in the plane
        assert w.position[0] < -float(ARM.joints[w.link - 1].dh.a) and abs(w.position[2]) < 1e-4
    assert all(max(w.size) > 0.5 for w in counter.counterweights)  # a long box across the link
    total = sum(lk.inertial.mass for lk in ARM.links)
    lines.append("### With counterweights\n")
    lines.append(
        "`dynsimp.simplify(saha3, \"invariant\", freedom=\"counterweights\", envelopes=False)` keeps every link as "
        "it is and adds rigid bodies, minimizing the total added mass; each added body is one rigid body, written "
        "as the uniform box of its mass and inertia (link frame, to 0.1 mm). "
        f"It adds **{counter.added_mass:.4g} kg** to the {total:g} kg arm: "
        + ", ".join(f"{m:.4g} kg to link {k}" for k, m in sorted(per_link.items())) + ".\n"
    )
    lines.append("| link | mass (kg) | mass centre in the link frame (m) | box sides (m) |\n|---|---|---|---|")
    for w in counter.counterweights:
        position = ", ".join(f"{v + 0.0:.4f}" for v in np.round(w.position, 4))  # to 0.1 mm; no "-0.0000"
        sides = " x ".join(f"{v:.3g}" for v in w.size)
        lines.append(f"| {w.link} | {w.mass:.4g} | ({position}) | {sides} |")
    lines.append("")
    lines.append(
        f"The bound the program uses keeps each link's added mass within one reach ({reach:g} m) of the link "
        "origin *in the root-mean-square sense* (here "
        + ", ".join(f"{r:.3g} m on link {k}" for k, r in sorted(rms.items()))
        + f", at the bound); a body's mass centre lies nearer (the farthest here, {far:.2f} m). All of them sit "
        "behind their link's joint (link 3's behind joint 3, link 2's behind joint 2), spread across the link "
        "in the plane of motion. Verification:\n"
    )
    verification_table([("saha3 as built", cv0), ("with counterweights", cv)], lines)


def part_two(lines: list[str], figures_dir: Path) -> None:
    # the paper puts no bound on where mass may go: no envelopes (docs/synthesis.md, "Envelopes")
    invariant = dynsimp.simplify(ARM, "invariant", envelopes=False, **LIFTED)
    balanced = dynsimp.simplify(ARM, "balanced", envelopes=False, **LIFTED)
    decoupled = dynsimp.simplify(ARM, "decoupled", envelopes=False, **LIFTED)
    best = dynsimp.simplify(ARM, "decoupled", best_effort=True, envelopes=False, **LIFTED)
    counter = dynsimp.simplify(ARM, "invariant", freedom="counterweights", envelopes=False, **LIFTED)
    lines.append("---\n")
    lines.append("# Part II — the tool's synthesis on the seed arm\n")
    lines.append(
        "Part I checked the paper's formulas; this part runs `dynsimp.simplify` on the same arm, sets its "
        "conditions beside the paper's Steps 1–6, shows with numbers where the printed conditions are not "
        "sufficient, and presents the verified modified arm. See [synthesis.md](synthesis.md) for the method.\n"
    )
    solution = conditions_section(invariant, lines)
    designs = verdicts_section(solution, invariant, lines)
    other_goals_section(invariant, balanced, decoupled, best, lines)
    files = make_figures(ARM, invariant.modified, designs, figures_dir)
    design_section(invariant, counter, files, lines)


def build(out: Path = OUT, figures_dir: Path = FIGURES) -> list[str]:
    """Write the page to ``out`` and its figures into ``figures_dir``; every verdict is asserted."""
    check_assumptions_hold_for_the_numbers()
    lines = [
        "# The seed paper, reproduced",
        "",
        "<!-- generated by docs/scripts/make_paper_page.py; do not edit by hand -->",
        "",
        "This page re-derives Section III of the seed paper (*Dynamic Model Simplification of Serial "
        "Manipulators*) with `dynsimp.analysis.analyze`: every element of the 3-link arm's GIM, eqs. (13a–f) "
        "and (14a–f), with the parameters symbolic, beside the paper's printed version. The script that writes "
        "it checks every verdict (it fails if one stops holding) and takes every number from `dynsimp.gim` or "
        "from plain forward kinematics of the model. Part II, at the end, runs the tool's synthesis on the same "
        "arm: its conditions beside the paper's Steps 1–6, with numbers wherever the printed conditions are not "
        "sufficient, and the verified modified arm, with figures.",
        "",
        "## The arm and the notation",
        "",
        "The built-in `saha3` arm: three revolute joints, standard (distal) DH, $\\alpha_1 = 90°$, "
        "$\\alpha_2 = \\alpha_3 = 0$ (eq. 15), lengths $a_1, a_2, a_3$ and shoulder height $b_1$ "
        f"(symbolic here: {', '.join(f'`{n}`' for n in SYMBOLIC)}). dynsimp's parameters are the mass centre "
        "`c3x c3y c3z` in the link frame — for standard DH the distal frame $k+1$ — and the inertia about the "
        "mass centre `I3xx ... I3yz` in the same frame. The paper's $\\mathbf d_k$ runs from $O_k$ on the "
        "joint-$k$ axis, so in frame $k+1$ (with $b_2 = b_3 = 0$, $\\alpha_2 = \\alpha_3 = 0$) "
        "$\\mathbf d_k = \\mathbf c_k + (a_k, 0, 0)$; the formulas below are written in $d_{kx}, d_{ky}, d_{kz}$. "
        "The paper further takes the inertia tensors diagonal and $\\mathbf d_2$, $\\mathbf d_3$ along the links "
        "($d_2 = d_{2x}$, $d_3 = d_{3x}$), and writes $d_1$ for link 1's distance from its axis. "
        "$C_k = \\cos\\theta_k$, $S_k = \\sin\\theta_k$, $C_{23} = \\cos(\\theta_2 + \\theta_3)$.",
        "",
        "| element | verdict |",
        "|---|---|",
    ]
    for key in [(3, 3), (3, 2), (3, 1), (2, 2), (2, 1), (1, 1)]:
        lines.append(f"| $i_{{{key[0]}{key[1]}}}$, eq. ({PAPER_14[key][0]}) | {VERDICTS[key]['title']} |")
    lines.append("")
    lines.append("## The elements, eqs. (13) and (14)\n")
    for key in [(3, 3), (3, 2), (3, 1), (2, 2), (2, 1), (1, 1)]:
        element_section(*key, lines)
    steps_section(lines)
    kinematics_section(lines)
    part_two(lines, figures_dir)
    lines.append("Regenerate with `.venv/bin/python docs/scripts/make_paper_page.py`.")
    out.write_text("\n".join(lines) + "\n")
    return lines


def main() -> None:
    build()
    print(f"wrote {OUT} and its figures in {FIGURES}")


if __name__ == "__main__":
    main()
