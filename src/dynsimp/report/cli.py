"""``dynsimp report MODEL [--tip LINK] [--goal G ...simplify's options] [--out FILE.html] [--force]``.

:func:`report_command` does the work; the Typer application in :mod:`dynsimp.cli` registers it.
The page is written to ``--out`` (default ``MODEL-report.html`` in the current folder, or
``MODEL-GOAL-report.html`` with a goal), never over an existing file unless ``--force``; the
command prints where it is and how long it took. With a goal, every option of ``dynsimp simplify``
applies (``--freedom``, ``--lock``, ``--joints``, ``--payload``, ``--envelope``, ...); without one they
are refused.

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
from typing import Any


def default_output(model: str, goal: str | None) -> Path:
    """``saha3-report.html``, ``saha3-invariant-report.html`` (from the model's file stem)."""
    stem = Path(model).stem or "robot"
    parts = [stem, *(goal.replace(",", "+").split() if goal else [])]
    return Path("-".join(parts) + "-report.html")


#: What a page may be written as.
HTML_SUFFIXES = (".html", ".htm")

#: The command-line flag behind each :func:`dynsimp.simplify` keyword (for "needs --goal").
_FLAGS = {
    "freedom": "--freedom", "lock": "--lock", "best_effort": "--best-effort", "certify": "--no-certify",
    "objective": "--objective", "max_added_mass": "--max-added-mass", "joints": "--joints",
    "elements": "--elements", "payload": "--payload", "envelopes": "--no-envelope",
    "envelope_margin": "--envelope-margin", "envelope_overrides": "--envelope", "keep": "--keep",
    "density": "--density", "kinematics": "--kinematics",
    "max_joint_speed": "--max-joint-speed", "max_joint_accel": "--max-joint-accel",
}
_DEFAULTS = {"freedom": "redistribute", "lock": [], "best_effort": False, "certify": True, "envelopes": True,
             "envelope_margin": 0.0, "envelope_overrides": {}, "max_added_mass": "auto", "keep": 0.5,
             "density": 7850.0}


def report_command(
    model: str,
    tip: str | None,
    goal: str | None,
    *,
    out: str | None = None,
    force: bool = False,
    simplify_options: dict[str, Any] | None = None,
    samples: int | None = None,
) -> int:
    """Build and write the report; returns the exit code. ``simplify_options`` are
    :func:`dynsimp.simplify` keywords (see :func:`dynsimp.cli.simplify_options`), used with a
    ``goal``. The output path is checked before any work (:func:`dynsimp.io.outputs.check_output`).
    Bad input raises :class:`~dynsimp.model.ModelError` or ``ValueError``, which the CLI turns into exit 2."""
    from ..io.outputs import check_output
    from .html import SAMPLES, report

    options = dict(simplify_options or {})
    if goal is None:
        given = [_FLAGS.get(k, k) for k, v in options.items() if v != _DEFAULTS.get(k)]
        if given:
            raise ValueError(f"{', '.join(given)}: {'applies' if len(given) == 1 else 'apply'} to a design; add --goal")
        options = {}
    path = check_output(out if out else default_output(model, goal), force=force, suffixes=HTML_SUFFIXES)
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
