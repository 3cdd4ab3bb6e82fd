"""Generate ``docs/paper.md``: the seed paper's Section III re-derived with dynsimp.

Every formula on the page is computed here: the GIM elements of the seed's 3-link arm with its
parameters symbolic (``dynsimp.analysis.analyze``), set beside the paper's printed eqs. (13)-(16)
(typed in below, as printed, only to be compared), with a verdict that this script *checks*
(it stops with an error if a claimed agreement or disagreement no longer holds) and numeric
counterexamples from the numeric engine (``dynsimp.gim``) and from plain forward kinematics.

Run: ``python docs/scripts/make_paper_page.py`` (writes ``docs/paper.md``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import sympy as sp

import dynsimp
from dynsimp.analysis import analyze, parameter_table
from dynsimp.model import Inertial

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


def main() -> None:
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
        "from plain forward kinematics of the model.",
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
    lines.append("Regenerate with `python docs/scripts/make_paper_page.py`.")
    OUT.write_text("\n".join(lines) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
