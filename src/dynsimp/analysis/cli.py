"""``dynsimp analyze MODEL [--tip LINK] [--symbolic LIST|all] [--json] [--latex]``.

:func:`analyze_command` does the work; the Typer application registers it. Without flags it
prints a table of the elements and their dependence; ``--json`` prints exactly one JSON object
(see :meth:`dynsimp.analysis.Analysis.to_dict`), ``--latex`` an ``aligned`` block. A bad model
or an unknown parameter name raises :class:`~dynsimp.model.ModelError`, which the CLI turns into
exit status 2.

Example:
    >>> analyze_command("planar2r", None, None, as_json=False, as_latex=True)  # doctest: +ELLIPSIS
    \\begin{aligned}
    i_{11} &= ...
    0
"""

from __future__ import annotations

import sys


def _load(model_path: str, tip: str | None):
    try:
        from ..io import load
    except ImportError:  # pragma: no cover - the model-file reader is always there in a release
        from ..io.urdf import load_urdf as load
    return load(model_path, tip=tip)


def analyze_command(model_path: str, tip: str | None, symbolic: str | None, as_json: bool, as_latex: bool) -> int:
    """Load ``model_path`` (a URDF, a model file or a built-in model name), analyze it, print.

    ``symbolic`` is a comma- or space-separated list of parameter names or ``all`` /
    ``inertial`` / ``kinematic`` (see :mod:`dynsimp.analysis.parameters`). Returns the exit code.
    """
    from . import analyze

    robot = _load(model_path, tip)
    analysis = analyze(robot, symbolic or None)
    if as_json:
        from ..io.outputs import print_json  # one standard JSON object (no NaN)

        print_json(analysis.to_dict())
        return 0
    if as_latex:
        sys.stdout.write(analysis.to_latex() + "\n")
        return 0
    from rich.console import Console

    Console().print(analysis.to_table())
    return 0
