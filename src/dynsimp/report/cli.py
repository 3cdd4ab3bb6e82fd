"""``dynsimp report MODEL [--tip LINK] [--goal G ...] [--out FILE.html] [--force]``.

:func:`report_command` does the work; the Typer application in :mod:`dynsimp.cli` registers it.
The page is written to ``--out`` (default ``MODEL-report.html`` in the current folder, or
``MODEL-GOAL-report.html`` with a goal), never over an existing file unless ``--force``; the
command prints where it is and how long it took.

Example:
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "arm.html"
    >>> report_command("planar2r", None, None, out=str(out), samples=200)  # doctest: +ELLIPSIS
    report written to .../arm.html (... KB, ... s)
    0
"""

from __future__ import annotations

import shlex
import sys
import time
from pathlib import Path


def default_output(model: str, goal: str | None) -> Path:
    """``saha3-report.html``, ``saha3-invariant-report.html`` (from the model's file stem)."""
    stem = Path(model).stem or "robot"
    parts = [stem, *(goal.replace(",", "+").split() if goal else [])]
    return Path("-".join(parts) + "-report.html")


def report_command(
    model: str,
    tip: str | None,
    goal: str | None,
    *,
    out: str | None = None,
    force: bool = False,
    freedom: str = "redistribute",
    lock: list[str] | None = None,
    best_effort: bool = False,
    envelope: list[str] | None = None,
    no_envelope: bool = False,
    samples: int | None = None,
) -> int:
    """Build and write the report; returns the exit code. Bad input raises
    :class:`~dynsimp.model.ModelError` / ``FileExistsError``, which the CLI turns into exit 2."""
    from .html import SAMPLES, report

    path = Path(out) if out else default_output(model, goal)
    if path.exists() and not force:
        raise FileExistsError(f"{path} exists; add --force to overwrite it")
    options = {}
    if goal is not None:
        from ..envelope import parse_envelope_option

        options = {"freedom": freedom, "lock": [i for entry in lock or [] for i in entry.split(",") if i],
                   "best_effort": best_effort, "envelopes": not no_envelope,
                   "envelope_overrides": dict(parse_envelope_option(text) for text in envelope or [])}
    command = "dynsimp " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == ["report"] else None
    if command is None:  # called from Python: say what the equivalent command line is
        command = f"dynsimp report {shlex.quote(model)}" + (f" --goal {shlex.quote(goal)}" if goal else "")
    start = time.perf_counter()
    page = report(model, tip, goal, out=path, overwrite=force, command=command,
                  samples=samples or SAMPLES, **options)
    seconds = time.perf_counter() - start
    size = path.stat().st_size / 1024
    sys.stdout.write(f"report written to {page.path.resolve()} ({size:.0f} KB, {seconds:.1f} s)\n")
    return 0
