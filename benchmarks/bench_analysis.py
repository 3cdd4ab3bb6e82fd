"""Benchmark of the analytic GIM (``dynsimp.analysis.analyze``), with Kane's method beside it.

    .venv/bin/python benchmarks/bench_analysis.py              # measure, print, update docs/benchmarks.md
    .venv/bin/python benchmarks/bench_analysis.py --no-write   # print only

Each figure is the wall time of ``analyze(robot, symbolic)`` *and* the building of every
element's compact SymPy expression (so it is the time to a classified, collected formula of the
whole GIM and gravity vector); the first (cold) run and the median of the repeats are reported.
In the same run ``sympy.physics.mechanics.KanesMethod`` builds the mass matrix of the same 3-link
arm with the same symbolic parameters (raw, uncollected, no loads), and that matrix is checked
numerically against ``dynsimp.gim`` first. Only the section between the ``analysis-bench``
markers of docs/benchmarks.md is rewritten.
"""

from __future__ import annotations

import argparse
import glob
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import sympy as sp
from doc_sections import write_section

import dynsimp
from dynsimp.analysis import analyze

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "benchmarks.md"
TARGETS = {"3-link, all symbolic": 0.5, "Panda, numeric": 5.0, "UR5, inertial symbolic": 30.0}


def example_robot(relative: str, tip: str | None = None):
    found = glob.glob(sys.prefix + "/**/share/example-robot-data/robots", recursive=True)
    if not found:
        return None
    from dynsimp.io import load

    return load(str(Path(found[0]) / relative), tip=tip)


def builtin(name: str):
    try:
        return getattr(dynsimp.models, name)()
    except Exception:  # the built-in arms are written in parallel; a missing one is reported
        return None


def cases() -> list[tuple[str, object, object]]:
    saha = builtin("saha3")
    puma = builtin("puma560")
    ur5 = example_robot("ur_description/urdf/ur5_robot.urdf")
    panda = example_robot("panda_description/urdf/panda.urdf", "panda_hand")
    return [
        ("3-link, all symbolic", saha, "all"),
        ("PUMA 560, numeric", puma, None),
        ("PUMA 560, inertial symbolic", puma, "inertial"),
        ("UR5, numeric", ur5, None),
        ("UR5, inertial symbolic", ur5, "inertial"),
        ("Panda, numeric", panda, None),
    ]


def run_analysis(robot, symbolic):
    analysis = analyze(robot, symbolic)
    for e in [*analysis.elements, *analysis.gravity]:
        _ = e.expression
    return analysis


def timed(fn, repeats: int) -> tuple[float, float, object]:
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return times[0], statistics.median(times), result


# --- Kane's method on the same 3-link arm ------------------------------------------------------


def kane_mass_matrix(robot, symbolic_names):
    """The mass matrix of a standard-DH arm by ``KanesMethod``, every named parameter symbolic."""
    from sympy.physics.mechanics import KanesMethod, Point, ReferenceFrame, RigidBody, dynamicsymbols, inertia

    n = robot.dof
    q = dynamicsymbols(f"q1:{n + 1}")
    u = dynamicsymbols(f"u1:{n + 1}")
    names = set(symbolic_names)

    def number(name: str, value: float):
        return sp.Symbol(name) if name in names else sp.nsimplify(value)

    frame, origin = ReferenceFrame("N"), Point("O")
    origin.set_vel(frame, 0)
    world = frame
    bodies = []
    for k, (joint, link) in enumerate(zip(robot.joints, robot.links, strict=True)):
        row, i1 = joint.dh, k + 1
        alpha = sp.pi / 2 if abs(row.alpha - np.pi / 2) < 1e-9 else sp.nsimplify(row.alpha)
        turned = frame.orientnew(f"R{i1}", "Axis", [q[k] + sp.nsimplify(row.theta), frame.z])
        link_frame = turned.orientnew(f"L{i1}", "Axis", [alpha, turned.x])
        b, a = number(f"b{i1}", row.b), number(f"a{i1}", row.a)
        tip = origin.locatenew(f"O{i1 + 1}", b * frame.z + a * turned.x)
        tip.v2pt_theory(origin, world, link_frame)
        inertial = link.inertial
        cx, cy, cz = (number(f"c{i1}{x}", v) for x, v in zip("xyz", inertial.com, strict=True))
        mass = number(f"m{i1}", inertial.mass)
        ixx, iyy, izz, ixy, ixz, iyz = (
            number(f"I{i1}{c}", v) for c, v in zip(("xx", "yy", "zz", "xy", "xz", "yz"), inertial.inertia, strict=True)
        )
        centre = tip.locatenew(f"C{i1}", cx * link_frame.x + cy * link_frame.y + cz * link_frame.z)
        centre.v2pt_theory(tip, world, link_frame)
        dyadic = inertia(link_frame, ixx, iyy, izz, ixy, iyz, ixz)
        bodies.append(RigidBody(f"B{i1}", centre, link_frame, mass, (dyadic, centre)))
        frame, origin = link_frame, tip
    kane = KanesMethod(world, q_ind=q, u_ind=u, kd_eqs=[qi.diff() - ui for qi, ui in zip(q, u, strict=True)])
    kane.kanes_equations(bodies, [])
    return kane.mass_matrix, q


def check_kane(robot, symbolic_names, M, q) -> float:
    values = {
        sp.Symbol(p.name): p.value
        for p in dynsimp.analysis.parameter_table(robot).values()
        if p.name in set(symbolic_names)
    }
    config = np.array([0.3, -0.8, 1.1])
    numeric = np.array(M.xreplace(values).xreplace(dict(zip(q, config, strict=True))).evalf(), dtype=float)
    return float(np.abs(numeric - dynsimp.gim(robot, config)).max())


# --- report ------------------------------------------------------------------------------------


def report(rows, kane, args, command: str) -> str:
    out = [
        "## Analytic GIM (`dynsimp analyze`)",
        "",
        f"Measured with `{command}` on {platform.machine()} / Python {platform.python_version()} / "
        f"SymPy {sp.__version__}, {args.repeats} repeats (median) after a cold first run. A figure is "
        "`analyze(robot, symbolic)` plus building every element's compact, classified SymPy expression.",
        "",
        "| case | dof | symbols | terms | cold (s) | median (s) | target |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        if row.get("missing"):
            out.append(f"| {row['name']} | - | - | - | - | - | not measured: {row['missing']} |")
            continue
        target = TARGETS.get(row["name"])
        verdict = "" if target is None else f"< {target:g} s: {'met' if row['median'] < target else 'MISSED'}"
        out.append(
            f"| {row['name']} | {row['dof']} | {row['symbols']} | {row['terms']} | {row['cold']:.3f} | "
            f"{row['median']:.3f} | {verdict} |"
        )
    out.append("")
    if kane is not None:
        ours = next(r for r in rows if r["name"] == "3-link, all symbolic")
        ratio = kane["median"] / ours["median"]
        out.append(
            f"Kane's method (`sympy.physics.mechanics.KanesMethod`, raw mass matrix, no loads) on the same 3-link "
            f"arm with the same {ours['symbols']} symbols: cold {kane['cold']:.3f} s, median {kane['median']:.3f} s "
            f"— **{ratio:.0f}x** the time of the analysis (target >= 5x: {'met' if ratio >= 5 else 'MISSED'}). "
            f"Its matrix agrees with `dynsimp.gim` to {kane['error']:.1e} at a test configuration."
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="repeats per figure; medians are reported")
    parser.add_argument("--kane-repeats", type=int, default=3, help="repeats of Kane's method")
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/benchmarks.md alone")
    args = parser.parse_args(argv)
    command = " ".join(["python", "benchmarks/bench_analysis.py", *(argv if argv is not None else sys.argv[1:])])
    rows = []
    for name, robot, symbolic in cases():
        if robot is None:
            rows.append({"name": name, "missing": "model not available in this checkout"})
            continue
        print(f"timing {name} ...", file=sys.stderr, flush=True)
        cold, median, analysis = timed(lambda r=robot, s=symbolic: run_analysis(r, s), args.repeats)
        terms = sum(len(e.polynomial) for e in [*analysis.elements, *analysis.gravity])
        rows.append(
            {
                "name": name,
                "dof": robot.dof,
                "symbols": len(analysis.symbolic),
                "terms": terms,
                "cold": cold,
                "median": median,
            }
        )
    kane = None
    saha = builtin("saha3")
    if saha is not None:
        print("timing Kane's method ...", file=sys.stderr, flush=True)
        names = dynsimp.analysis.resolve_symbolic(saha, "all")
        cold, median, (M, q) = timed(lambda: kane_mass_matrix(saha, names), args.kane_repeats)
        kane = {"cold": cold, "median": median, "error": check_kane(saha, names, M, q)}
    text = report(rows, kane, args, command)
    print(text)
    if not args.no_write:
        write_section("analysis-bench", text)
        print(f"\nwrote the analysis section of {DOC.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
