"""``dynsimp atlas [OPTIONS]`` (compute) and ``dynsimp atlas show DB`` (read).

The Typer group :data:`atlas_app` is registered by the top-level CLI; the work is in
:func:`atlas_command` and :func:`show_command`, which return exit codes. Bad input is one
``dynsimp: error:`` line and exit code 2.

Example:
    >>> parse_links("tube:1.5,motor:0.5")
    (1.5, 0.5)
    >>> parse_goals("invariant,decoupled+balanced")
    ('invariant', 'decoupled+balanced')
"""

from __future__ import annotations

import functools
import json
import math
from typing import Annotated

import typer

from .defaults import DEFAULT_FREEDOMS, DEFAULT_GOALS, DEFAULT_KEEP, DEFAULT_MOTOR, DEFAULT_TUBE
from .query import counts, ranked

__all__ = ["atlas_app", "atlas_command", "parse_goals", "parse_links", "show_command"]

atlas_app = typer.Typer(
    name="atlas",
    help="The design atlas: which arm architectures admit an invariant, decoupled or balanced design, "
    "and at what price (Dask distributed, results in DuckDB).",
    invoke_without_command=True,
    no_args_is_help=False,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _fail(message: str) -> None:
    typer.echo(f"dynsimp: error: {message}", err=True)
    raise typer.Exit(2)


def _bad_input(command):
    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        import duckdb

        from ..model import ModelError

        try:
            return command(*args, **kwargs)
        except KeyboardInterrupt:
            typer.echo("dynsimp: interrupted: the finished tasks are in the database; --resume continues", err=True)
            raise typer.Exit(130) from None
        except duckdb.Error as exc:  # not a DuckDB file, or one another process holds
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            _fail(f"the atlas database: {first}")
        except KeyError as exc:
            _fail(str(exc.args[0] if exc.args else exc))
        except (ModelError, ValueError, FileExistsError, FileNotFoundError) as exc:
            _fail(str(exc))
        except OSError as exc:
            where = f"{exc.filename}: " if exc.filename else ""
            _fail(f"{where}{exc.strerror or exc}")

    return wrapper


def parse_links(text: str) -> tuple[float, float]:
    """``tube:KG_PER_M[,motor:KG]`` -> ``(tube, motor)`` (a missing motor: the default)."""
    values = {"tube": None, "motor": DEFAULT_MOTOR}
    for part in text.split(","):
        name, sep, value = part.strip().partition(":")
        if not sep or name not in values:
            raise ValueError(f"--links: expected tube:KG_PER_M[,motor:KG], got {text!r}")
        try:
            number = float(value)
        except ValueError:
            raise ValueError(f"--links: {name} must be a number, got {value!r}") from None
        if not math.isfinite(number) or number < 0:
            raise ValueError(f"--links: {name} must be a non-negative number, got {value!r}")
        values[name] = number
    if values["tube"] is None:
        raise ValueError(f"--links: the tube mass per metre is missing in {text!r}")
    if values["tube"] == 0 and values["motor"] == 0:
        raise ValueError("--links: the links would be massless (tube and motor both 0)")
    return values["tube"], values["motor"]


def parse_goals(text: str) -> tuple[str, ...]:
    """Comma-separated goals; ``+`` joins goals into one (``invariant+balanced``)."""
    from ..synthesis import Goal

    goals = tuple(g.strip() for g in text.split(",") if g.strip())
    if not goals:
        raise ValueError("--goals: no goal given")
    for goal in goals:
        try:
            Goal.parse(goal.replace("+", ","))
        except ValueError as exc:
            raise ValueError(f"--goals: {exc}") from None
    return goals


def parse_keep(value: float) -> float:
    """``--keep``: the fraction of each changed link's body kept (:mod:`dynsimp.synthesis.limits`).

    Example:
        >>> parse_keep(0.25)
        0.25
    """
    if not math.isfinite(value) or not 0.0 <= value <= 1.0:
        raise ValueError(f"--keep: must be a fraction from 0 to 1, got {value!r}")
    return float(value)


def _positive(value: float, name: str) -> float:
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a positive number, got {value!r}")
    return value


def atlas_command(
    dof: int,
    joints: str,
    goals: str,
    freedoms: str,
    out: str,
    scheduler: str | None,
    workers: int | None,
    resume: bool,
    force: bool,
    reach: float,
    lengths: str | None,
    links: str,
    envelope_radius: float | None,
    configurations: int,
    parquet: str | None,
    progress: bool,
    as_json: bool,
    keep: float = DEFAULT_KEEP,
) -> int:
    """Compute an atlas (see :func:`dynsimp.atlas.atlas.run_atlas`); returns the exit code."""
    from ..synthesis import FREEDOMS
    from .atlas import run_atlas
    from .task import Settings

    if dof < 1:
        raise ValueError(f"--dof must be at least 1, got {dof}")
    kinds = "".join(dict.fromkeys(j.strip().upper() for j in joints.split(",") if j.strip()))
    if not kinds or set(kinds) - set("RP"):
        raise ValueError(f"--joints: use R, P or R,P, got {joints!r}")
    chosen = tuple(f.strip() for f in freedoms.split(",") if f.strip())
    bad = [f for f in chosen if f not in FREEDOMS]
    if bad or not chosen:
        raise ValueError(f"--freedoms: unknown {', '.join(bad) or repr(freedoms)}; use {', '.join(FREEDOMS)}")
    if workers is not None and workers < 1:
        raise ValueError(f"--workers must be at least 1, got {workers}")
    if configurations < 100:
        raise ValueError(f"--configurations must be at least 100, got {configurations}")
    values = ()
    if lengths:
        try:
            values = tuple(_positive(float(v), "--lengths") for v in lengths.split(","))
        except ValueError as exc:
            raise ValueError(f"--lengths: comma-separated positive lengths in metres ({exc})") from None
    tube, motor = parse_links(links)
    settings = Settings(
        reach=_positive(reach, "--reach"),
        lengths=values,
        tube=tube,
        motor=motor,
        envelope_radius=None if envelope_radius is None else _positive(envelope_radius, "--envelope-radius"),
        goals=parse_goals(goals),
        freedoms=chosen,
        configurations=configurations,
        keep=parse_keep(keep),
    )
    summary = run_atlas(
        dof, settings, out, joints=kinds, resume=resume, force=force, workers=workers, scheduler=scheduler,
        progress=progress and not as_json,
    )
    if parquet:
        from .store import Store

        with Store(out) as store:
            summary["parquet"] = [str(p) for p in store.export_parquet(parquet)]
    if as_json:
        typer.echo(json.dumps(summary))
    else:
        typer.echo(
            f"{summary['total']} architectures, {summary['normalized']} after removing parameters that change "
            f"nothing, {summary['canonical']} after removing mirror images and sign conventions; "
            f"{summary['already']} already in {out}, {summary['computed']} computed, {summary['failed']} with "
            f"failures, in {summary['seconds']:.1f} s"
        )
    return 0


def write_page(db: str, path: str, force: bool) -> None:
    """Write the atlas page (:mod:`dynsimp.atlas.html`) atomically; an existing file needs ``force``."""
    import os
    import tempfile
    from pathlib import Path

    from .html import atlas_page

    target = Path(path)
    if target.exists() and not force:
        raise FileExistsError(f"{target} exists; pass --force to replace it")
    text = atlas_page(db)
    fd, tmp = tempfile.mkstemp(dir=target.parent if str(target.parent) else ".", prefix=f".{target.name}.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a page is for sharing
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def show_command(
    db: str, goal: str | None, freedom: str | None, top: int, as_json: bool, page: str | None = None,
    force: bool = False,
) -> int:
    """Print the architectures that admit a goal, ranked by price, with their DH tables."""
    if top < 1:
        raise ValueError(f"--top must be at least 1, got {top}")
    if goal:
        parse_goals(goal)
    rows = ranked(db, goal, freedom, top)
    if page:
        write_page(db, page, force)
    if as_json:
        typer.echo(json.dumps({"counts": counts(db), "ranked": rows}))
        return 0
    from rich.console import Console
    from rich.table import Table

    console = Console()
    summary = Table(title=f"{db}: architectures admitting each goal")
    for col in ("goal", "freedom", "feasible", "of"):
        summary.add_column(col)
    for c in counts(db):
        summary.add_row(c["goal"], c["freedom"], str(c["feasible"]), str(c["architectures"]))
    console.print(summary)
    if not rows:
        console.print("no architecture admits the goal" + (f" {goal}" if goal else ""))
        return 0
    for rank, row in enumerate(rows, start=1):
        table = Table(
            title=f"{rank}. {row['code']}  {row['goal']} by {row['freedom']}: added {row['added_mass']:.3g} kg, "
            f"peak torques {', '.join(f'{v:.3g}' for v in row['peak_torque'])} (sum {row['peak_torque_sum']:.3g}), "
            f"reflected inertia max/min {row['inertia_ratio']:.3g}",
            title_justify="left",
        )
        for col in ("joint", "type", "a (m)", "alpha (deg)", "b (m)"):
            table.add_column(col, justify="right")
        for d in row["dh"]:
            b = d["b"] if isinstance(d["b"], str) else f"{d['b']:.4g}"
            table.add_row(str(d["joint"]), d["type"], f"{d['a']:.4g}", str(d["alpha_deg"]), b)
        console.print(table)
    return 0


def near_command(
    model: str,
    goal: str,
    top: int,
    out: str,
    scheduler: str | None,
    workers: int | None,
    joints: str,
    freedoms: str,
    lengths: str | None,
    links: str,
    envelope_radius: float | None,
    configurations: int,
    progress: bool,
    as_json: bool,
    keep: float = DEFAULT_KEEP,
) -> int:
    """Compute (or resume) the atlas at ``model``'s joint count and reach for ``goal`` into
    ``out``, then list the architectures that reach it, nearest to the model first."""
    from pathlib import Path

    from ..io import load
    from .near import atlas_reach, near_rows

    if top < 1:
        raise ValueError(f"--top must be at least 1, got {top}")
    if "," in goal:
        raise ValueError("--goal: one goal (join goals with +)")
    (goal,) = parse_goals(goal)
    robot = load(model)
    reach = atlas_reach(robot)
    if reach <= 0:
        raise ValueError(f"{model}: the arm has no non-zero length, so no reach to compare at")
    kinds = "".join(dict.fromkeys(j.strip().upper() for j in joints.split(",") if j.strip()))
    if not kinds or set(kinds) - set("RP"):
        raise ValueError(f"--joints: use R, P or R,P, got {joints!r}")
    from .atlas import run_atlas
    from .task import Settings

    tube, motor = parse_links(links)
    settings = Settings(
        reach=reach,
        lengths=tuple(_positive(float(v), "--lengths") for v in lengths.split(",")) if lengths else (),
        tube=tube,
        motor=motor,
        envelope_radius=None if envelope_radius is None else _positive(envelope_radius, "--envelope-radius"),
        goals=(goal,),
        freedoms=tuple(f.strip() for f in freedoms.split(",") if f.strip()),
        configurations=configurations,
        keep=parse_keep(keep),
    )
    run_atlas(robot.dof, settings, out, joints=kinds, resume=Path(out).exists(), workers=workers,
              scheduler=scheduler, progress=progress and not as_json)
    own, rows = near_rows(out, robot, goal, top)
    if as_json:
        typer.echo(json.dumps({"model": robot.name, "architecture": own.code if own else None, "reach": reach,
                               "joint_types": kinds, "goal": goal, "ranked": rows}))
        return 0
    from rich.console import Console
    from rich.table import Table

    said = own.code if own else "none (its twists are not 0 or ±90°, or theta is not 0)"
    table = Table(title=f"{robot.name}: architecture {said}, reach {reach:.4g} m; architectures reaching {goal}")
    for col in ("architecture", "joint changes", "freedom", "added mass (kg)", "peak torques", "max/min inertia"):
        table.add_column(col)
    for row in rows:
        mark = " (the model's)" if row["is_model"] else ""
        table.add_row(
            row["code"] + mark,
            "?" if row["changes"] is None else str(row["changes"]),
            row["freedom"],
            f"{row['added_mass']:.3g}",
            ", ".join(f"{v:.3g}" for v in row["peak_torque"]),
            f"{row['inertia_ratio']:.3g}",
        )
    Console().print(table)
    if not rows:
        Console().print(f"no architecture of {robot.dof} joints reaches {goal}")
    return 0


@atlas_app.callback()
@_bad_input
def atlas(
    ctx: typer.Context,
    dof: Annotated[int, typer.Option("--dof", help="Number of joints.")] = 2,
    joints: Annotated[str, typer.Option("--joints", help="Joint types: R, P or R,P.")] = "R,P",
    goals: Annotated[
        str, typer.Option("--goals", help="Comma-separated; + joins goals (invariant+balanced).")
    ] = ",".join(DEFAULT_GOALS),
    freedoms: Annotated[str, typer.Option("--freedoms", help="Comma-separated freedoms.")] = ",".join(DEFAULT_FREEDOMS),
    out: Annotated[str, typer.Option("--out", help="The DuckDB file.")] = "atlas.duckdb",
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="An existing Dask scheduler, tcp://host:8786.")
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", help="Local worker processes (default: the core count).")
    ] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Continue --out: compute only what is missing.")] = False,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing --out.")] = False,
    reach: Annotated[float, typer.Option("--reach", help="Reach (m) the default lengths are scaled to.")] = 1.0,
    lengths: Annotated[
        str | None, typer.Option("--lengths", help="The non-zero lengths (m), comma-separated (default: from --reach).")
    ] = None,
    links: Annotated[
        str, typer.Option("--links", help="Mass model tube:KG_PER_M[,motor:KG].")
    ] = f"tube:{DEFAULT_TUBE},motor:{DEFAULT_MOTOR}",
    envelope_radius: Annotated[
        float | None, typer.Option("--envelope-radius", help="Envelope cylinder radius (m; default 0.1 x reach).")
    ] = None,
    configurations: Annotated[
        int, typer.Option("--configurations", help="Random states each design is verified on.")
    ] = 10_000,
    keep: Annotated[
        float,
        typer.Option(
            "--keep", help="Fraction of each changed link's body kept as it is (0: free redistribution, 1: frozen)."
        ),
    ] = DEFAULT_KEEP,
    parquet: Annotated[str | None, typer.Option("--parquet", help="Also export every table to this directory.")] = None,
    progress: Annotated[bool, typer.Option("--progress/--no-progress", help="Show a progress bar.")] = True,
    as_json: Annotated[bool, typer.Option("--json", help="Print the run's summary as one JSON object.")] = False,
    near: Annotated[
        str | None,
        typer.Option("--near", help="A model: the architectures of its joint count and reach that reach --goal."),
    ] = None,
    goal: Annotated[str, typer.Option("--goal", help="With --near: the goal.")] = "invariant",
    top: Annotated[int, typer.Option("--top", help="With --near: how many architectures.")] = 20,
) -> None:
    """Compute the atlas of --dof joints (subcommand show: read one)."""
    if ctx.invoked_subcommand is not None:
        return
    if near is not None:
        code = near_command(
            near, goal, top, out, scheduler, workers, joints, freedoms, lengths, links, envelope_radius, configurations,
            progress, as_json, keep,
        )
        raise typer.Exit(code)
    code = atlas_command(
        dof, joints, goals, freedoms, out, scheduler, workers, resume, force, reach, lengths, links,
        envelope_radius, configurations, parquet, progress, as_json, keep,
    )
    if code:
        raise typer.Exit(code)


@atlas_app.command("show")
@_bad_input
def show(
    db: Annotated[str, typer.Argument(help="An atlas DuckDB file.")],
    goal: Annotated[str | None, typer.Option("--goal", help="Only this goal (e.g. decoupled).")] = None,
    freedom: Annotated[str | None, typer.Option("--freedom", help="Only this freedom.")] = None,
    top: Annotated[int, typer.Option("--top", help="How many architectures.")] = 20,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON object.")] = False,
    page: Annotated[
        str | None, typer.Option("--html", help="Also write a self-contained page of the whole atlas here.")
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing --html file.")] = False,
) -> None:
    """The architectures that admit a goal, ranked by price, with their DH tables."""
    code = show_command(db, goal, freedom, top, as_json, page, force)
    if code:
        raise typer.Exit(code)
