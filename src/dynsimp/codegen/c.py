"""Plain C99 from :class:`~dynsimp.codegen.program.Program` objects: one header, one ``.c`` per
function, double precision, row-major arrays, no dependency beyond ``<math.h>``.

Example:
    >>> from dynsimp.codegen.graph import Graph
    >>> from dynsimp.codegen.program import Program
    >>> g = Graph()
    >>> p = Program("gravity", g, ("q",), "g", (1,), [g.cos(g.input("q", 0)) * 2.0])
    >>> print(c_body(p, "arm", 1).splitlines()[0])
    void arm_gravity(const double *q, double *g)
"""

from __future__ import annotations

import re

from .program import Program


def comment_text(name: str, limit: int = 60) -> str:
    """A robot name as it may appear inside a C ``/* */`` comment: ASCII letters, digits, space
    and ``_ . + -`` kept, every other character (``*``, ``/``, quotes, backslashes, line breaks,
    control and non-ASCII characters) made ``_``, and at most ``limit`` characters, so that no
    name can end the comment, splice a line or form a trigraph.

    Example:
        >>> comment_text('x */ int injected; /* ')
        'x __ int injected_ __ '
    """
    text = re.sub(r"[^A-Za-z0-9 _.+-]", "_", name)
    return text[:limit] + ("..." if len(text) > limit else "")


def literal(value: float) -> str:
    """A C double literal that reads back as exactly ``value``."""
    text = repr(float(value))
    if "e" not in text and "." not in text:
        text += ".0"
    return f"({text})" if text.startswith("-") else text


def signature(program: Program, prefix: str, batch: bool = False) -> str:
    args = ", ".join(f"const double *{a}" for a in program.inputs)
    name = f"{prefix}_{program.function}{'_batch' if batch else ''}"
    if batch:
        return f"void {name}(long N, {args}, double *{program.output})"
    return f"void {name}({args}, double *{program.output})"


def _operand(program: Program, i: int, lanes: bool = False) -> str:
    g = program.graph
    if g.ops[i] == "const":
        return literal(g.values[i])
    if g.ops[i] == "in":
        array, index = g.inputs[i]
        return f"{array}_{index}" if lanes else f"{array}[{index}]"
    if lanes and g.ops[i] in ("sin", "cos"):
        return f"{g.ops[i][0]}{g.args[i][0]}"
    return f"t{i}"


def _statements(program: Program, lanes: bool, prefix: str) -> list[str]:
    """The straight-line body: one ``const double`` per operation. In the lane form a sine and a
    cosine of one argument come together from the branch-free ``PREFIX_cos_sin``."""
    symbol = {"add": "+", "sub": "-", "mul": "*", "div": "/"}
    lines, paired = [], set()
    for i, op, args in program.statements():
        x = [_operand(program, a, lanes) for a in args]
        if op in symbol:
            lines.append(f"const double t{i} = {x[0]} {symbol[op]} {x[1]};")
        elif op == "neg":
            lines.append(f"const double t{i} = -{x[0]};")
        elif op == "ratio":  # a spring's T / l: zero where its ends meet (a select, vectorizable)
            lines.append(f"const double t{i} = {x[1]} > 0.0 ? {x[0]} / {x[1]} : 0.0;")
        elif op in ("sqrt", "atan2"):  # a closed loop's assembly (the C library's, in both forms)
            lines.append(f"const double t{i} = {op}({', '.join(x)});")
        elif not lanes:  # sin, cos
            lines.append(f"const double t{i} = {op}({x[0]});")
        elif args[0] not in paired:
            paired.add(args[0])
            a = args[0]
            lines.append(f"double c{a}, s{a};")
            lines.append(f"{prefix}_cos_sin({x[0]}, &c{a}, &s{a});")
    return lines


def c_body(program: Program, prefix: str, n: int) -> str:
    """The single-state function, its lane form (``LANES`` states at once, for SIMD) and the
    batch entry point (lanes over blocks of states, the single function for the rest)."""
    lines = [signature(program, prefix), "{"]
    used = {a for a, _ in program.used_inputs()}
    lines += [f"    (void){a};" for a in program.inputs if a not in used]
    lines += ["    " + line for line in _statements(program, False, prefix)]
    for k, node in enumerate(program.outputs):
        lines.append(f"    {program.output}[{k}] = {_operand(program, node.id)};")
    lines.append("}")
    size_out = 1
    for d in program.shape:
        size_out *= d
    name = f"{prefix}_{program.function}"
    lanes = f"{prefix.upper()}_LANES"
    args = ", ".join(f"const double *{a}" for a in program.inputs)
    # lane form: inputs transposed to [index][lane], every statement a lane-wide operation
    lines += ["", f"static void {name}_lanes({args}, double *{program.output})", "{"]
    lines += [f"    (void){a};" for a in program.inputs if a not in used]
    for array, index in program.used_inputs():
        lines.append(f"    double {array}T{index}[{lanes}];")
    # each distinct computed output once (a symmetric matrix: its lower triangle), constants at the end
    rows: dict[int, int] = {}
    for node in program.outputs:
        if not node.is_const and node.id not in rows:
            rows[node.id] = len(rows)
    if rows:
        lines.append(f"    double outT[{len(rows)}][{lanes}];")
    lines.append(f"    for (int l = 0; l < {lanes}; ++l) {{")
    for array, index in program.used_inputs():
        lines.append(f"        {array}T{index}[l] = {array}[l * {n} + {index}];")
    lines.append("    }")
    if rows:
        lines.append(f"    for (int l = 0; l < {lanes}; ++l) {{")
        for array, index in program.used_inputs():
            lines.append(f"        const double {array}_{index} = {array}T{index}[l];")
        lines += ["        " + line for line in _statements(program, True, prefix)]
        for node_id, row in rows.items():
            lines.append(f"        outT[{row}][l] = {_operand(program, node_id, True)};")
        lines.append("    }")
    lines.append(f"    for (int l = 0; l < {lanes}; ++l) {{")
    for k, node in enumerate(program.outputs):
        value = _operand(program, node.id) if node.is_const else f"outT[{rows[node.id]}][l]"
        lines.append(f"        {program.output}[l * {size_out} + {k}] = {value};")
    lines.append("    }")
    lines.append("}")
    call = ", ".join(f"{a} + s * {n}" for a in program.inputs)
    block_call = ", ".join(f"{a} + b * {lanes} * {n}" for a in program.inputs)
    trig = program.counts["trig"] > 0
    lines += [
        "",
        signature(program, prefix, batch=True),
        "{",
        f"    const long blocks = N / {lanes};",
        "#ifdef _OPENMP",
        "#pragma omp parallel for schedule(dynamic, 8)",
        "#endif",
        "    for (long b = 0; b < blocks; ++b) {",
    ]
    if trig:
        lines += [
            f"        if ({prefix}_in_range(q + b * {lanes} * {n}, {lanes} * {n})) {{",
            f"            {name}_lanes({block_call}, {program.output} + b * {lanes} * {size_out});",
            "        } else {",
            f"            for (long s = b * {lanes}; s < (b + 1) * {lanes}; ++s)",
            f"                {name}({call}, {program.output} + s * {size_out});",
            "        }",
        ]
    else:
        lines.append(f"        {name}_lanes({block_call}, {program.output} + b * {lanes} * {size_out});")
    lines += [
        "    }",
        f"    for (long s = blocks * {lanes}; s < N; ++s)",
        f"        {name}({call}, {program.output} + s * {size_out});",
        "}",
    ]
    return "\n".join(lines) + "\n"


def trig_helpers(prefix: str) -> str:
    """Branch-free ``cos``/``sin`` for the lane form: Cody-Waite reduction by the nearest multiple
    of pi/2 and fdlibm's minimax kernels on [-pi/4, pi/4] (the polynomials of
    :func:`dynsimp.core.lanes.cos_sin`, within about 1e-16 of the C library), for
    ``|x| <= 1e5``; blocks with larger angles go through the C library's ``cos``/``sin``."""
    return f"""static int {prefix}_in_range(const double *q, int count)
{{
    int ok = 1;
    for (int i = 0; i < count; ++i)
        ok &= fabs(q[i]) <= 1e5;
    return ok;
}}

static inline void {prefix}_cos_sin(double x, double *c, double *s)
{{
    const double k = rint(x * 0.636619772367581343076); /* the nearest multiple of pi/2 */
    const double r = ((x - k * 1.57079632673412561417e00) - k * 6.07710050630396597660e-11)
                     - k * 2.02226624871116645580e-21;
    const double z = r * r;
    const double sr = r + r * z * (-1.66666666666666324348e-01 + z * (8.33333333332248946124e-03
                     + z * (-1.98412698298579493134e-04 + z * (2.75573137070700676789e-06
                     + z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
    const double hz = 0.5 * z;
    const double w = 1.0 - hz;
    const double cr = w + (((1.0 - w) - hz) + z * z * (4.16666666666666019037e-02
                     + z * (-1.38888888888741095749e-03 + z * (2.48015872894767294178e-05
                     + z * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09
                     + z * -1.13596475577881948265e-11))))));
    const int quadrant = (int)(k == k ? k : 0.0) & 3; /* NaN (a loop that cannot close) stays NaN, defined */
    const double sn = (quadrant & 1) ? cr : sr;
    const double cs = (quadrant & 1) ? sr : cr;
    *c = cs * (1.0 - (double)((quadrant + 1) & 2));
    *s = sn * (1.0 - (double)(quadrant & 2));
}}
"""


def c_files(programs: list[Program], prefix: str, robot_name: str, n: int) -> dict[str, str]:
    """``{file name: text}``: ``PREFIX.h`` and ``PREFIX_<function>.c`` for each program."""
    guard = f"{prefix.upper()}_H"
    label = comment_text(robot_name)  # the model's text, made harmless in a comment
    head = [
        f"/* {prefix}.h: dynamics of the arm '{label}' ({n} joints), generated by dynsimp codegen.",
        "   Row-major double arrays: q, qd, qdd, tau of length n; M and C n x n; batch functions",
        "   take N states stacked (N x n inputs, N x n or N x n x n outputs). */",
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        f"#define {prefix.upper()}_DOF {n}",
        "/* states per block of the batch functions' SIMD-friendly lane form */",
        f"#ifndef {prefix.upper()}_LANES",
        f"#define {prefix.upper()}_LANES 16",
        "#endif",
        "",
    ]
    for p in programs:
        head += [f"/* {p.title}: {p.comment()} */", signature(p, prefix) + ";",
                 signature(p, prefix, batch=True) + ";", ""]
    head.append(f"#endif /* {guard} */")
    files = {f"{prefix}.h": "\n".join(head) + "\n"}
    for p in programs:
        text = [
            f"/* {prefix}_{p.function}: {p.title} of the arm '{label}' ({n} joints),",
            f"   generated by dynsimp codegen from the {p.form}.",
            f"   {p.comment()} per state. */",
            "#include <math.h>",
            f'#include "{prefix}.h"',
            "",
            c_body(p, prefix, n),
        ]
        if p.counts["trig"]:
            text.insert(5, trig_helpers(prefix))
        files[f"{prefix}_{p.function}.c"] = "\n".join(text)
    return files
