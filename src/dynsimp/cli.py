"""The ``dynsimp`` command line. Heavy modules are imported inside the commands, so that
``dynsimp --help`` answers at once.

Exit codes: 0 success, 2 bad input (a one-line message on stderr), 1 an unexpected failure.
"""

from __future__ import annotations

import functools
import json
import sys
from collections.abc import Callable
from typing import Annotated, Any

import typer

app = typer.Typer(
    name="dynsimp",
    help="Dynamics of serial manipulators (DeNOC) and dynamic-model simplification.\n\n"
    "MODEL is a .urdf file, a dynsimp model file (.yaml) or a built-in name (saha3, puma560, ...).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

ModelArg = Annotated[str, typer.Argument(help="A .urdf file, a .yaml model file or a built-in model name.")]
TipOpt = Annotated[str | None, typer.Option("--tip", help="For a URDF tree: the link that ends the chain.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object instead of tables.")]


def fail(message: str) -> None:
    """Bad input: one line on stderr, exit code 2."""
    typer.echo(f"dynsimp: error: {message}", err=True)
    raise typer.Exit(2)


class NonFiniteOutput(RuntimeError):
    """A result holds NaN or an infinity: not standard JSON, and a sign of a bug (exit 1)."""


def handles_bad_input(command: Callable[..., Any]) -> Callable[..., Any]:
    """Turn the errors a user can cause into a one-line message and exit code 2; warnings (a
    non-physical link no chain uses, ...) are one line each on stderr."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        import warnings

        from .model import ModelError, ModelWarning

        def show(message, category, *rest, **kwargs) -> None:
            if issubclass(category, ModelWarning):
                typer.echo(f"dynsimp: warning: {message}", err=True)
            else:  # other libraries' warnings as Python shows them
                original(message, category, *rest, **kwargs)

        try:
            with warnings.catch_warnings():
                original = warnings.showwarning
                warnings.simplefilter("always", ModelWarning)
                warnings.showwarning = show
                return command(*args, **kwargs)
        except (ModelError, ValueError, FileExistsError, KeyError) as exc:
            fail(str(exc).strip("'\""))
        except OSError as exc:  # a write that failed after all (disk full, ...)
            where = f"{exc.filename}: " if exc.filename else ""
            fail(f"{where}{exc.strerror or exc}")
        except NonFiniteOutput as exc:
            typer.echo(f"dynsimp: internal error: {exc}", err=True)
            raise typer.Exit(1) from None

    return wrapper


def load_robot(model: str, tip: str | None):
    from .io import load

    return load(model, tip=tip)


def checked_out(out: str | None, force: bool) -> str | None:
    """``--out``, checked before the computation starts (see :func:`dynsimp.io.outputs.check_output`)."""
    if out is None:
        return None
    from .io import MODEL_SUFFIXES, URDF_SUFFIXES
    from .io.outputs import check_output

    check_output(out, force=force, suffixes=URDF_SUFFIXES + MODEL_SUFFIXES)
    return out


def parse_vector(text: str, n: int, what: str):
    import numpy as np

    from .io.strict import strict_number

    try:  # strict: finite decimal numbers only (no nan, inf, 1e400, 1_0)
        values = [strict_number(v) for v in text.replace(" ", "").split(",") if v != ""]
    except ValueError as exc:
        fail(f"--{what} must be {n} comma-separated finite numbers, got {text!r} ({exc})")
    if len(values) != n:
        fail(f"--{what} needs {n} values (one per joint), got {len(values)}")
    return np.array(values)


def console():
    """A Rich console; when printing to a file or pipe it is 120 columns wide, not 80."""
    from rich.console import Console

    con = Console()
    return con if con.is_terminal else Console(width=120)


def print_json(data: Any) -> None:
    """One standard JSON object on stdout (NaN and infinities are refused, not printed)."""
    try:
        text = json.dumps(data, indent=2, allow_nan=False)
    except ValueError:
        raise NonFiniteOutput("the result holds NaN or an infinity, which JSON cannot carry") from None
    sys.stdout.write(text + "\n")


@app.command()
@handles_bad_input
def info(model: ModelArg, tip: TipOpt = None, as_json: JsonOpt = False) -> None:
    """Print the model: joints, placements (DH or origins), limits and inertial data."""
    from .report.tables import model_dict, model_tables

    robot = load_robot(model, tip)
    if as_json:
        print_json(model_dict(robot))
        return
    out = console()
    for table in model_tables(robot):
        out.print(table)


@app.command()
@handles_bad_input
def gim(
    model: ModelArg,
    q: Annotated[
        str | None, typer.Option("--q", help="Joint values, comma-separated (rad, m). Default: zeros.")
    ] = None,
    tip: TipOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Print the Generalized Inertia Matrix at one configuration."""
    import numpy as np

    from .core.dynamics import gim as compute_gim

    robot = load_robot(model, tip)
    qv = np.zeros(robot.dof) if q is None else parse_vector(q, robot.dof, "q")
    M = compute_gim(robot, qv)
    if as_json:
        print_json({"robot": robot.name, "dof": robot.dof, "q": qv.tolist(), "gim": M.tolist()})
        return
    from .report.tables import matrix_table

    console().print(matrix_table(M, title=f"GIM of {robot.name} at q = [{', '.join(f'{v:g}' for v in qv)}]"))


@app.command()
@handles_bad_input
def analyze(
    model: ModelArg,
    tip: TipOpt = None,
    symbolic: Annotated[
        str | None, typer.Option("--symbolic", help="Parameters kept symbolic: a comma-separated list, or 'all'.")
    ] = None,
    as_json: JsonOpt = False,
    latex: Annotated[bool, typer.Option("--latex", help="Print the elements as LaTeX.")] = False,
) -> None:
    """Every GIM element and gravity torque as a formula, with the joints it depends on."""
    from .analysis.cli import analyze_command

    code = analyze_command(model, tip, symbolic, as_json, latex)
    if code:
        raise typer.Exit(code)


@app.command()
@handles_bad_input
def simplify(
    model: ModelArg,
    goal: Annotated[str, typer.Option("--goal", help="invariant, decoupled, balanced, or a comma-separated mix.")],
    tip: TipOpt = None,
    freedom: Annotated[
        str, typer.Option("--freedom", help="redistribute (keep masses), counterweights, or free.")
    ] = "redistribute",
    lock: Annotated[
        list[str] | None,
        typer.Option(
            "--lock", help="Keep a link's data (number or name), or a part: LINK.mass, LINK.com, LINK.inertia."
        ),
    ] = None,
    best_effort: Annotated[
        bool, typer.Option("--best-effort", help="When infeasible, reduce the dependence as far as possible.")
    ] = False,
    out: Annotated[str | None, typer.Option("--out", help="Write the modified design (.urdf or .yaml).")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing --out file.")] = False,
    as_json: JsonOpt = False,
) -> None:
    """Find and verify the nearest realizable design with an invariant, decoupled or balanced GIM."""
    from pathlib import Path

    from .report.simplify import print_summary
    from .synthesis import simplify as run

    out = checked_out(out, force)
    robot = load_robot(model, tip)
    locked = [item for entry in lock or [] for item in entry.split(",") if item]
    result = run(robot, goal, freedom=freedom, lock=locked, best_effort=best_effort)
    written = None
    if out is not None and result.modified is not None and (result.feasible or best_effort):
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        result.save(out, overwrite=force)
        written = str(out)
    if as_json:
        print_json(result.to_dict(output=written))
    else:
        print_summary(result, written, console())


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
