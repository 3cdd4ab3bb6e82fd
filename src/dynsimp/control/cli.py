"""``dynsimp simulate MODEL [--tip LINK] [--controller pd|pd-gravity|computed-torque]
[--trajectory min-jerk|FILE.csv] [--duration S] [--compare DESIGN.urdf] [--rate HZ]
[--saturation/--no-saturation] [--noise SIGMA] [--encoder-bits B] [--model-error KIND=VALUE]...
[--starts N] [--seed N] [--out DIR] [--force] [--json]``.

:func:`simulate_command` does the work; the Typer application registers it. Each arm (the model,
and with ``--compare`` a second arm, say a design written by ``simplify``) gets the same
controller, tuned by the same rule for its own inertia at one configuration (the centre of the
joint ranges), under the same conditions (:class:`~dynsimp.control.sampled.Conditions`: the
controller at ``--rate`` Hz with a zero-order hold, torques clipped at the effort limits,
measurement noise and encoder steps, a plant that differs from the model by ``--model-error``).
Two experiments:

- **tracking**: the reference (minimum jerk across the workspace, or a CSV); per joint the RMS
  and peak tracking error and the peak torque;
- **step responses** (:mod:`dynsimp.control.responses`): a step from ``--starts`` start
  configurations across the workspace; per arm the median and spread of the settling time and
  the overshoot, and the fraction of time a torque was at its limit. With ``--compare``, the
  variants that separate gravity compensation from decoupling, and computed torque with the
  original's full model against the design's constant model (``"separation"``).

Per arm also the closed-loop poles' spread over the workspace and the controller's cost per
cycle. ``--json`` prints exactly::

    {"controller": str, "trajectory": str, "duration": s,
     "conditions": {"rate": Hz, "saturation": bool, "noise": float, "encoder_bits": int | null,
                    "model_error": [str, ...], "seed": int},
     "starts": {"count": int, "step": [..], "duration": s, "seed": int, "tuned_at": [..]},
     "arms": [{"name": str, "rms_error": [..], "peak_error": [..], "peak_torque": [..],
               "tracking_saturated": float, "controller_ops": int, "controller_time_us": float,
               "pole_spread": float,
               "settling_time": {"median", "min", "max", "spread": s | null, "settled": fraction},
               "overshoot": {"median", "min", "max", "spread": fraction of the step},
               "final_error": {"median", "min", "max", "spread": fraction of the step},
               "saturated": fraction}, ...],
     "separation": [{"arm": str, "controller": str, "model": "none" | "full" | "constant",
                     "starts": int, "settling_time": {..}, "overshoot": {..}, "final_error": {..},
                     "saturated": float},
                    ...] | null}

``--out DIR`` writes ``tracking_error`` and ``torque`` figures (PNG and SVG); an existing one is
kept unless ``--force``. Bad input (an unknown controller, a bad CSV, arms of different joint
counts, a duration or rate that is not positive, a model error that does not parse) is a
:class:`~dynsimp.model.ModelError` or ``ValueError``, which the CLI turns into exit status 2.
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
    conditions=None,
    starts: int | None = None,
    seed: int = 0,
) -> int:
    """Run the closed loop on the arm (and the ``compare`` arm), print, write figures."""
    from ..io import load
    from ..io.outputs import check_outputs
    from .controllers import CONTROLLERS
    from .plots import figure_paths, save_figures
    from .responses import DEFAULT_STARTS
    from .sampled import Conditions
    from .simulate import check_duration
    from .trajectory import default_motion, load_csv

    conditions = conditions if conditions is not None else Conditions()
    if controller not in CONTROLLERS:
        raise ValueError(f"--controller must be one of {', '.join(CONTROLLERS)}, got {controller!r}")
    if duration is not None:  # bounded: inf, nan, 1e-300 and 1e9 are refused before any work
        duration = check_duration(duration, "--duration")
    if starts is not None and starts < 1:
        raise ValueError(f"--starts must be at least 1, got {starts}")
    if out is not None:  # refused before the run: an existing figure (without --force), a link
        check_outputs(figure_paths(Path(out)), force=force)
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
    result, runs = compare_arms(
        arms, controller, reference, T, progress=not as_json, conditions=conditions,
        starts=starts or DEFAULT_STARTS, seed=seed, sources=[model, compare],
    )
    written = save_figures(runs, Path(out), force=force) if out is not None else []
    if as_json:
        from ..io.outputs import print_json  # one standard JSON object (no NaN)

        print_json(result)
        return 0
    _print_tables(result, runs, written)
    return 0


def compare_arms(
    arms, controller: str, reference, duration: float, progress: bool = False, conditions=None,
    starts: int = 20, seed: int = 0, separate: bool = True, sources=None,
):
    """Run ``controller`` (tuned for each arm) along ``reference`` on each ``(label, robot)`` of
    ``arms`` and from ``starts`` step starts; return the JSON object of the module docstring
    and the ``(label, run)`` pairs of the tracking runs. ``separate=False`` skips the
    separation runs of two arms (``"separation": null``). ``progress`` is accepted for the
    callers of the continuous simulator and ignored: the sampled runs take seconds. ``sources``
    (the model files, one per arm) name the file in a divergence's message."""
    from .controllers import make_controller, pole_spread
    from .cost import controller_cost
    from .responses import (
        STEP_DURATION,
        separation,
        start_configurations,
        step_responses,
        step_sizes,
        tuning_configuration,
    )
    from .sampled import Conditions, plant_with_error
    from .simulate import TrackingDiverged, simulate_discrete

    conditions = conditions if conditions is not None else Conditions()
    first = arms[0][1]
    Q0 = start_configurations(first, starts, seed)
    split = None
    if len(arms) == 2 and separate:
        split = [
            {"arm": arms[which][0], **row}
            for which, row in separation(first, arms[1][1], conditions, starts, STEP_DURATION, seed)
        ]
    runs, rows = [], []
    for k, (label, arm) in enumerate(arms):
        law = make_controller(controller, arm, tune_at=tuning_configuration(arm))
        plant = plant_with_error(arm, conditions.model_error, conditions.seed)
        try:
            run = simulate_discrete(arm, law, reference, duration, conditions, plant)
        except TrackingDiverged as exc:
            where = sources[k] if sources is not None and k < len(sources) and sources[k] else label
            along = "" if reference.name == "min-jerk" else f" along {reference.name}"
            raise ModelError(f"{controller}{along}: {exc}", file=where) from None
        cost = controller_cost(arm, law)  # a loop without a closed form: no generated code, ops None
        kind = "none" if law.model is None else law.model.kind
        done = [r for r in split or [] if r["arm"] == label and r["controller"] == controller and r["model"] == kind]
        steps = done[0] if done else step_responses(arm, controller, None, conditions, starts, STEP_DURATION, seed, Q0)
        runs.append((label, run))
        rows.append(
            {
                "name": label,
                "rms_error": run.rms_error.tolist(),
                "peak_error": run.peak_error.tolist(),
                "peak_torque": run.peak_torque.tolist(),
                "tracking_saturated": run.saturated,
                "controller_ops": None if cost.ops is None else int(cost.ops),
                "controller_time_us": float(cost.time_us),
                "pole_spread": float(pole_spread(arm, law)),
                "settling_time": steps["settling_time"],
                "overshoot": steps["overshoot"],
                "final_error": steps["final_error"],
                "saturated": steps["saturated"],
            }
        )
    result = {
        "controller": controller,
        "trajectory": reference.name,
        "duration": float(duration),
        "conditions": conditions.to_dict(),
        "starts": {
            "count": int(starts),
            "step": step_sizes(first).tolist(),
            "duration": STEP_DURATION,
            "seed": int(seed),
            "tuned_at": tuning_configuration(first).tolist(),
        },
        "arms": rows,
        "separation": split,
    }
    return result, runs


def _spread(stat: dict, unit: str = " s", scale: float = 1.0) -> str:
    if stat.get("median") is None:
        return "never settles"
    return f"{stat['median'] * scale:.3g}{unit} [{stat['min'] * scale:.3g}..{stat['max'] * scale:.3g}]"


def _print_tables(result: dict, runs, written) -> None:
    from rich.console import Console
    from rich.markup import escape  # names and paths are text, not Rich markup
    from rich.table import Table

    from .trajectory import actuated_joints

    console = Console() if Console().is_terminal else Console(width=120)
    first = runs[0][1]
    gains = first.controller.gains
    conditions = result["conditions"]
    errors = ", ".join(conditions["model_error"]) or "none"
    console.print(
        f"[bold]{result['controller']}[/bold] on a {escape(result['trajectory'])} reference for "
        f"{result['duration']:g} s; "
        f"gains tuned for ω = {gains.omega:g} rad/s, ζ = {gains.zeta:g} at each arm's inertia at the centre of the "
        f"joint ranges; controller at {conditions['rate']:g} Hz (zero-order hold), torque saturation "
        f"{'on' if conditions['saturation'] else 'off'}, noise {conditions['noise']:g}, encoder "
        f"{conditions['encoder_bits'] or 'exact'}{' bits' if conditions['encoder_bits'] else ''}, model error {errors}"
    )
    table = Table(title="tracking per joint")
    for column in ("arm", "joint", "RMS error", "peak error", "peak torque"):
        table.add_column(column, justify="left" if column == "arm" else "right")
    for arm, (_, run) in zip(result["arms"], runs, strict=True):
        for k, joint in enumerate(actuated_joints(run.robot)):
            unit, torque_unit = ("rad", "N·m") if joint.is_revolute else ("m", "N")
            table.add_row(
                escape(arm["name"]) if k == 0 else "",
                str(k + 1),
                f"{arm['rms_error'][k]:.3e} {unit}",
                f"{arm['peak_error'][k]:.3e} {unit}",
                f"{arm['peak_torque'][k]:.4g} {torque_unit}",
            )
    console.print(table)
    summary = Table(title="per arm")
    for column in ("arm", "controller ops / cycle", "time / call", "pole spread", "torque at a limit"):
        summary.add_column(column, justify="left" if column == "arm" else "right")
    for arm in result["arms"]:
        ops = "–" if arm["controller_ops"] is None else str(arm["controller_ops"])
        summary.add_row(
            escape(arm["name"]), ops, f"{arm['controller_time_us']:.2f} µs", f"{arm['pole_spread']:.3g}",
            f"{100 * arm['tracking_saturated']:.3g}% of the ticks",
        )
    console.print(summary)
    starts = result["starts"]
    steps = Table(title=f"step responses from {starts['count']} starts across the workspace (one set of gains)")
    for column in ("arm", "controller", "model", "settling time: median [min..max]", "overshoot", "settled",
                   "final error", "at a limit"):
        steps.add_column(column, justify="left" if column in ("arm", "controller", "model") else "right")
    rows = [({"arm": a["name"], "controller": result["controller"], "model": "-"}, a) for a in result["arms"]]
    if result["separation"]:
        rows = [(r, r) for r in result["separation"]]
    for label, row in rows:
        steps.add_row(
            escape(label["arm"]), label["controller"], label["model"], _spread(row["settling_time"]),
            _spread(row["overshoot"], "%", 100.0) if row["overshoot"]["median"] is not None else "-",
            f"{100 * row['settling_time']['settled']:.0f}%", f"{100 * row['final_error']['median']:.3g}%",
            f"{100 * row['saturated']:.3g}%",
        )
    console.print(steps)
    if result["separation"]:
        console.print(_separation_sentence(result["separation"]))
    console.print(
        f"How measured: the controller runs every {1 / conditions['rate'] * 1e3:g} ms and holds its torque "
        "(clipped at the effort limits when saturation is on); the plant, the engine's forward dynamics, is "
        "integrated by fourth-order Runge-Kutta, one step per tick. Step: "
        f"{', '.join(f'{v:g}' for v in starts['step'])} (rad or m) on every joint from each start, "
        f"{starts['duration']:g} s; settled = within 2% of the step to the end; final error = the median over the "
        "starts of |e(end)| as a fraction of the step; a start's figure is its worst joint's. ops = the control "
        "law plus the generated code of the model it evaluates (dynsimp.codegen); "
        "time = median of 5×2000 calls, the model run as that generated NumPy code; pole spread = the largest "
        "diameter of a joint's PD poles over the GIM diagonal's range (2000 configurations), in units of ω."
    )
    if any(arm["controller_ops"] is None for arm in result["arms"]):
        console.print(
            "A closed-loop arm with a loop that has no closed form has no generated model "
            "code (dynsimp codegen refuses it): its ops are not counted, and its time is that of the engine's "
            "dynamics (a closed loop's: its reduced dynamics, median of 3×20 calls, the state its actuated "
            "coordinates)."
        )
    for path in written:
        console.print(f"wrote {escape(str(path))}")


def _separation_sentence(rows: list[dict]) -> str:
    """Which part of the gain comes from gravity compensation and which from the design."""

    def find(arm_index: int, controller: str) -> dict:
        arms = list(dict.fromkeys(r["arm"] for r in rows))
        return next(r for r in rows if r["arm"] == arms[arm_index] and r["controller"] == controller)

    def spread(row: dict) -> str:
        stat = row["settling_time"]
        if stat["median"] is None:
            return "never settles"
        return f"{stat['median']:.3g} s median, spread {stat['spread']:.3g} s ({100 * stat['settled']:.0f}% settled)"

    plain, gravity, design = find(0, "pd"), find(0, "pd-gravity"), find(1, "pd")
    ct_full, ct_design = find(0, "computed-torque"), find(1, "computed-torque")
    return (
        f"Where the gain comes from: PD on the original {spread(plain)}; adding the model's gravity (PD+gravity) "
        f"{spread(gravity)} — that is gravity compensation; PD on the design, no model at all, {spread(design)} — "
        f"what remains of the difference is the design's invariant inertia. Computed torque: the original with its "
        f"full model {spread(ct_full)}, the design with its {ct_design['model']} model {spread(ct_design)}."
    )
