"""``dynsimp codegen MODEL [--tip LINK] --what LIST --lang c|python [--prefix P] [--out DIR]
[--force] [--json] [--count-only]``.

:func:`codegen_command` does the work; the Typer application registers it. Files go to
``--out`` (default: the current directory) and an existing file is never overwritten without
``--force``. The table output also says how far the generated expressions are from dynsimp's
engine on 100 random states (run as the generated NumPy code, which prints the same expression
graph as the C). ``--json`` prints exactly ``{"robot", "lang", "files", "functions"}``;
``--count-only`` writes nothing and prints only the operation counts.

Example:
    >>> codegen_command("planar2r", None, "gim", "c", None, None, False, False, True)  # doctest: +NORMALIZE_WHITESPACE
    planar2r_gim: 2 mul, 2 add, 1 trig, 0 div
    0
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..io.outputs import print_json  # one standard JSON object (no NaN)


def codegen_command(model_path: str, tip: str | None, what: str, lang: str, prefix: str | None, out: str | None,
                    force: bool, as_json: bool, count_only: bool) -> int:
    """Load, generate, write (unless ``count_only``) and print. Returns the exit code; bad
    input raises ``ValueError``/``ModelError``/``FileExistsError`` (exit 2 in the CLI)."""
    from ..io import load
    from .codegen import LANGS, codegen, parse_what

    parse_what(what)  # reject bad names before loading anything
    if lang not in LANGS:
        raise ValueError(f"--lang: unknown {lang!r}; choose from {', '.join(LANGS)}")
    robot = load(model_path, tip=tip)
    code = codegen(robot, what, lang, prefix=prefix)
    if count_only:
        if as_json:
            print_json(code.to_dict(files=[]))
        else:
            for f in code.functions:
                sys.stdout.write(f"{f.name}: {f.mul} mul, {f.add} add, {f.trig} trig, {f.div} div\n")
        return 0
    paths = code.write(Path(out or "."), force=force)
    if as_json:
        print_json(code.to_dict(files=[str(p) for p in paths]))
        return 0
    _print_table(code, paths)
    return 0


def _print_table(code, paths) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    deviation = code.verify()
    table = Table(title=f"{escape(code.robot)}: generated {code.lang} ({code.model.dof} joints), operations per state")
    for column in ("function", "mul", "add", "trig", "div", "derived as", "max rel. deviation"):
        table.add_column(column, justify="right" if column in ("mul", "add", "trig", "div") else "left")
    for f in code.functions:
        table.add_row(f.name, str(f.mul), str(f.add), str(f.trig), str(f.div), f.form, f"{deviation[f.what]:.1e}")
    table.caption = ("deviation: the generated expressions (run as NumPy code) against dynsimp's engine on 100 random "
                     "states (of a closed-loop arm: assembled near its reference), relative to the largest GIM entry, "
                     "torque or acceleration of the batch. Wrote: "
                     + escape(", ".join(map(str, paths))))
    con = Console()
    (con if con.is_terminal else Console(width=120)).print(table)
