"""``dynsimp simulate MODEL [--tip LINK] [--controller pd|pd-gravity|computed-torque]
[--trajectory min-jerk|FILE.csv] [--duration S] [--compare DESIGN.urdf] [--out DIR] [--force] [--json]``.

:func:`simulate_command` does the work; the Typer application registers it. Each arm (the model,
and with ``--compare`` a second arm, say a design written by ``simplify``) gets the same
controller, tuned by the same rule for its own inertia, and the same reference; the command
reports per joint the RMS and peak tracking error and the peak torque, and per arm the
closed-loop poles' spread over the workspace and the controller's cost per cycle. ``--json``
prints exactly::

    {"controller": str, "trajectory": str, "duration": s,
     "arms": [{"name": str, "rms_error": [..], "peak_error": [..], "peak_torque": [..],
               "controller_ops": int, "controller_time_us": float, "pole_spread": float}, ...]}

``--out DIR`` writes ``tracking_error`` and ``torque`` figures (PNG and SVG); an existing one is
kept unless ``--force``. Bad input (an unknown controller, a bad CSV, arms of different joint
counts, a duration that is not positive) is a :class:`~dynsimp.model.ModelError` or
``ValueError``, which the CLI turns into exit status 2.
"""

from __future__ import annotations

from pathlib import Path

from ..model import ModelError

DEFAULT_DURATION = 2.0  # s, for the minimum-jerk reference


def simulate_command(
    model: str,
    tip: str | None = None,
    controller: str = "pd",
    trajectory: str = "min-jerk",
    duration: float | None = None,
    compare: str | None = None,
    out: str | None = None,
    force: bool = False,
    as_json: bool = False,
) -> int:
    """Run the closed loop on the arm (and the ``compare`` arm), print, write figures."""
    from ..io import load
    from .controllers import CONTROLLERS
    from .plots import figure_paths, save_figures
    from .simulate import tolerances
    from .trajectory import default_motion, load_csv

    if controller not in CONTROLLERS:
        raise ValueError(f"--controller must be one of {', '.join(CONTROLLERS)}, got {controller!r}")
    if duration is not None and not duration > 0:
        raise ValueError(f"--duration must be positive, got {duration}")
    if out is not None and not force:
        existing = [str(p) for p in figure_paths(Path(out)) if p.exists()]
        if existing:
            raise FileExistsError(f"{existing[0]} exists; add --force to overwrite it")
    robot = load(model, tip=tip)
    arms = [(robot.name, robot)]
    if compare is not None:
        design = load(compare, tip=tip)
        from ..loops import ClosedLoopRobot

        kinds = {True: "a closed-loop arm", False: "a serial arm"}
        looped = isinstance(design, ClosedLoopRobot), isinstance(robot, ClosedLoopRobot)
        if looped[0] != looped[1]:
            raise ModelError(
                f"the design is {kinds[looped[0]]}, the arm {kinds[looped[1]]}: compare a design with the arm it was "
                "made from",
                file=compare,
            )
        if design.dof != robot.dof:
            raise ModelError(
                f"the design has {design.dof} joints, the arm {robot.dof}: they cannot follow one reference",
                file=compare,
            )
        label = design.name if design.name != robot.name else f"{design.name} ({Path(compare).name})"
        arms.append((label, design))
    if trajectory == "min-jerk":
        reference = default_motion(robot, duration or DEFAULT_DURATION)
    else:
        reference = load_csv(trajectory, robot)
    T = duration or reference.duration
    result, runs = compare_arms(arms, controller, reference, T, progress=not as_json)
    written = save_figures(runs, Path(out)) if out is not None else []
    if as_json:
        from ..io.outputs import print_json  # one standard JSON object (no NaN)

        print_json(result)
        return 0
    _print_tables(result, runs, *tolerances(robot), written)
    return 0


def compare_arms(arms, controller: str, reference, duration: float, progress: bool = False):
    """Run ``controller`` (tuned for each arm) along ``reference`` on each ``(label, robot)`` of
    ``arms``; return the JSON object of the module docstring and the ``(label, run)`` pairs."""
    from .controllers import make_controller, pole_spread
    from .cost import controller_cost
    from .simulate import simulate

    runs, rows = [], []
    for label, arm in arms:
        law = make_controller(controller, arm)
        run = simulate(arm, law, reference, duration=duration, progress=progress)
        cost = controller_cost(arm, law)  # a closed-loop arm: no generated code, ops None
        runs.append((label, run))
        rows.append(
            {
                "name": label,
                "rms_error": run.rms_error.tolist(),
                "peak_error": run.peak_error.tolist(),
                "peak_torque": run.peak_torque.tolist(),
                "controller_ops": None if cost.ops is None else int(cost.ops),
                "controller_time_us": float(cost.time_us),
                "pole_spread": float(pole_spread(arm, law)),
            }
        )
    result = {"controller": controller, "trajectory": reference.name, "duration": float(duration), "arms": rows}
    return result, runs


def _print_tables(result: dict, runs, rtol: float, atol: float, written) -> None:
    from rich.console import Console
    from rich.table import Table

    from .trajectory import actuated_joints

    console = Console() if Console().is_terminal else Console(width=120)
    first = runs[0][1]
    gains = first.controller.gains
    console.print(
        f"[bold]{result['controller']}[/bold] on a {result['trajectory']} reference for {result['duration']:g} s; "
        f"gains tuned for ω = {gains.omega:g} rad/s, ζ = {gains.zeta:g} at each arm's nominal inertia"
    )
    table = Table(title="tracking per joint")
    for column in ("arm", "joint", "RMS error", "peak error", "peak torque"):
        table.add_column(column, justify="left" if column == "arm" else "right")
    for arm, (_, run) in zip(result["arms"], runs, strict=True):
        for k, joint in enumerate(actuated_joints(run.robot)):
            unit, torque_unit = ("rad", "N·m") if joint.is_revolute else ("m", "N")
            table.add_row(
                arm["name"] if k == 0 else "",
                str(k + 1),
                f"{arm['rms_error'][k]:.3e} {unit}",
                f"{arm['peak_error'][k]:.3e} {unit}",
                f"{arm['peak_torque'][k]:.4g} {torque_unit}",
            )
    console.print(table)
    summary = Table(title="per arm")
    for column in ("arm", "controller ops / cycle", "time / call", "pole spread"):
        summary.add_column(column, justify="left" if column == "arm" else "right")
    for arm in result["arms"]:
        ops = "–" if arm["controller_ops"] is None else str(arm["controller_ops"])
        summary.add_row(arm["name"], ops, f"{arm['controller_time_us']:.2f} µs", f"{arm['pole_spread']:.3g}")
    console.print(summary)
    console.print(
        f"How measured: solve_ivp DOP853 (rtol {rtol:g}, atol {atol:g}) on the engine's forward dynamics, "
        f"errors at {len(first.t)} equally spaced times; ops = the control law plus the generated code of the model "
        "it evaluates (dynsimp.codegen); time = median of 5×2000 calls, the model run as that generated NumPy code; "
        "pole spread = the largest diameter of a "
        "joint's PD poles over the GIM diagonal's range (2000 configurations), in units of ω."
    )
    if any(arm["controller_ops"] is None for arm in result["arms"]):
        console.print(
            "A closed-loop arm has no generated code yet (dynsimp codegen refuses it): its ops are not counted, and "
            "its time is that of the engine's reduced dynamics (median of 3×20 calls); the state is its actuated "
            "coordinates."
        )
    for path in written:
        console.print(f"wrote {path}")
