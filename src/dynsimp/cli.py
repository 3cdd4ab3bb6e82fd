"""The ``dynsimp`` command line. Heavy modules are imported inside the commands, so that
``dynsimp --help`` answers at once.

Exit codes: 0 success, 2 bad input (a one-line message on stderr), 1 an unexpected failure.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Annotated, Any

import typer
from typer.core import TyperGroup


class _Group(TyperGroup):
    """The top command group, with a help flag that needs no validator.

    Typer builds a pydantic validator for every option it processes whose value is not a plain
    ``bool``; the group's ``--help`` is ``None`` when not given (``dynsimp simplify --help`` asks
    the subcommand), so every command paid pydantic's import (a sixth of a second) for it. A
    flag's ``None`` passes through unchanged either way, so it gets the pass-through instead."""

    def get_help_option(self, ctx):  # typer's signature
        option = super().get_help_option(ctx)
        if option is not None and getattr(option, "_runtime_param", False) is None:
            try:
                from typer._coercion import PassThroughRuntimeParam

                option._runtime_param = PassThroughRuntimeParam(
                    parameter_info=option.type_descriptor.parameter_info, annotation=bool
                )
            except (ImportError, AttributeError, TypeError):  # another typer: its own way, only slower
                pass
        return option


app = typer.Typer(
    name="dynsimp",
    cls=_Group,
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


def handles_bad_input(command: Callable[..., Any]) -> Callable[..., Any]:
    """Turn the errors a user can cause into a one-line message and exit code 2; warnings (a
    non-physical link no chain uses, ...) are one line each on stderr, shown when the command
    ends well: a refused input is exactly one ``dynsimp: error:`` line, with no NumPy
    ``RuntimeWarning`` (an overflow on the way to the error) before it."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        import warnings

        from .io.outputs import NonFiniteOutput
        from .model import ModelError, ModelWarning

        held: list[tuple] = []

        def hold(message, category, *rest, **kwargs) -> None:
            held.append((message, category, rest, kwargs))

        def show_held() -> None:
            for message, category, rest, extra in held:
                if issubclass(category, ModelWarning):
                    typer.echo(f"dynsimp: warning: {message}", err=True)
                else:  # other libraries' warnings as Python shows them
                    original(message, category, *rest, **extra)

        original = warnings.showwarning
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("always", ModelWarning)
                warnings.showwarning = hold
                try:
                    result = command(*args, **kwargs)
                except typer.Exit as done:  # a command's own exit status; a refusal (2) stands alone
                    if done.exit_code != 2:
                        show_held()
                    raise
            show_held()
            return result
        except ModelError as exc:  # about the model when it names no other file (an assembly, a codegen)
            model = kwargs.get("model")
            fail(str(exc.located(model) if isinstance(model, str) else exc))
        except (ValueError, FileExistsError, KeyError) as exc:
            fail(str(exc).strip("'\""))
        except OSError as exc:  # a write that failed after all (disk full, ...)
            where = f"{exc.filename}: " if exc.filename else ""
            fail(f"{where}{exc.strerror or exc}")
        except NonFiniteOutput as exc:
            typer.echo(f"dynsimp: internal error: {exc}", err=True)
            raise typer.Exit(1) from None

    return wrapper


def load_robot(model: str, tip: str | None, *, closed_loop: bool = False):
    """Load a model; a closed-loop arm (dynsimp.loops) only where the command handles one."""
    from .io import load
    from .model import Robot

    robot = load(model, tip=tip)
    if not closed_loop and not isinstance(robot, Robot):
        raise ValueError(f"{model}: {robot.name} is a closed-loop arm; this command handles serial chains only so far")
    return robot


def checked_out(out: str | None, force: bool, suffixes: tuple[str, ...] | None = None) -> str | None:
    """``--out``, checked before the computation starts (see :func:`dynsimp.io.outputs.check_output`);
    ``suffixes`` default to those of a design (URDF and model files)."""
    if out is None:
        return None
    from .io import MODEL_SUFFIXES, URDF_SUFFIXES
    from .io.outputs import check_output

    check_output(out, force=force, suffixes=suffixes or (*URDF_SUFFIXES, *MODEL_SUFFIXES, ".mjcf"))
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


@app.command()
@handles_bad_input
def info(model: ModelArg, tip: TipOpt = None, as_json: JsonOpt = False) -> None:
    """Print the model: joints, placements (DH or origins), limits and inertial data."""
    from .io.outputs import print_json
    from .report.tables import info_dict, info_tables

    robot = load_robot(model, tip, closed_loop=True)  # serial or closed loop: report.tables dispatches
    if as_json:
        print_json(info_dict(robot))
        return
    out = console()
    for table in info_tables(robot):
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
    from .io.outputs import print_json

    robot = load_robot(model, tip, closed_loop=True)
    start = getattr(robot, "reference_actuated", np.zeros(robot.dof))  # a closed-loop arm: its reference
    qv = np.asarray(start, dtype=float) if q is None else parse_vector(q, robot.dof, "q")
    M = compute_gim(robot, qv)
    if as_json:
        print_json({"robot": robot.name, "dof": robot.dof, "q": qv.tolist(), "gim": M.tolist()})
        return
    from rich.markup import escape  # the name is text, not markup

    from .report.tables import matrix_table

    console().print(matrix_table(M, title=f"GIM of {escape(robot.name)} at q = [{', '.join(f'{v:g}' for v in qv)}]"))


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


# --- the options of a simplification, shared by `simplify` and `report` (defined once) ---------

FreedomOpt = Annotated[
    str,
    typer.Option(
        "--freedom",
        help="redistribute (keep masses), counterweights, free; for balanced also springs or "
        "springs+counterweights (zero-free-length springs balance gravity).",
    ),
]
MaxStiffnessOpt = Annotated[
    str | None,
    typer.Option("--max-stiffness", help="With --freedom springs: the stiffest spring allowed (N/m); default none."),
]
SpringFreeLengthOpt = Annotated[
    float,
    typer.Option(
        "--spring-free-length",
        help="With --freedom springs: give the springs this free length (m); the balance is then approximate "
        "and its residual is reported.",
        metavar="L",
    ),
]
LockOpt = Annotated[
    list[str] | None,
    typer.Option("--lock", help="Keep a link's data (number or name), or a part: LINK.mass, LINK.com, LINK.inertia."),
]
BestEffortOpt = Annotated[
    bool, typer.Option("--best-effort", help="When infeasible, reduce the dependence as far as possible.")
]
EnvelopeMarginOpt = Annotated[
    float, typer.Option("--envelope-margin", help="Grow every link's envelope by M metres.", metavar="M")
]
EnvelopeOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--envelope",
        help="Override a link's envelope: LINK:box:X,Y,Z | LINK:cylinder:R,LENGTH | LINK:sphere:R | "
        "LINK:ellipsoid:A,B,C, then optionally :X,Y,Z (centre) and :ROLL,PITCH,YAW; or LINK:none.",
    ),
]
NoEnvelopeOpt = Annotated[bool, typer.Option("--no-envelope", help="Let mass go anywhere (no envelopes).")]
CertifyOpt = Annotated[
    bool,
    typer.Option(
        "--certify/--no-certify",
        help="Confirm a goal the kinematics rules out with the convex program (default) or skip it.",
    ),
]
ObjectiveOpt = Annotated[
    str | None,
    typer.Option(
        "--objective",
        help="nearest (closest design), inertia (smallest largest diagonal GIM element), mass (least added "
        "mass). Default: nearest; mass with counterweights.",
    ),
]
MaxAddedMassOpt = Annotated[
    str | None,
    typer.Option(
        "--max-added-mass",
        help="Upper bound on the added mass (kg); default the arm's own moving mass; none lifts it.",
    ),
]
KeepOpt = Annotated[
    float,
    typer.Option(
        "--keep",
        help="Fraction of each changed link's body kept as it is (0: free redistribution, 1: frozen).",
    ),
]
DensityOpt = Annotated[
    str,
    typer.Option("--density", help="Densest material for moved mass and counterweights (kg/m^3), or none."),
]
KinematicsOpt = Annotated[
    str | None,
    typer.Option(
        "--kinematics",
        help="Change the kinematics too, e.g. a2=0 or a2=0,alpha3=90deg (written with the design).",
    ),
]
JointsOpt = Annotated[
    str | None, typer.Option("--joints", help="Apply the goal to this block of joints only, e.g. 1-3 or 1,2,3.")
]
ElementsOpt = Annotated[
    str | None, typer.Option("--elements", help="Apply the goal to these elements only, e.g. i11,i22,i21,g2.")
]
PayloadOpt = Annotated[
    str | None,
    typer.Option(
        "--payload",
        help="MASS[@x,y,z]: a fixed tool on the last link (its frame); LO..HI[@x,y,z]: any mass in the range.",
    ),
]
ForceOpt = Annotated[bool, typer.Option("--force", help="Overwrite an existing --out file.")]
MaxSpeedOpt = Annotated[
    str | None,
    typer.Option(
        "--max-joint-speed",
        help="The price's reference motion: each joint's speed limit (rad/s or m/s), one value or one per "
        "joint (comma-separated). Default: the model's velocity limits.",
    ),
]
MaxAccelOpt = Annotated[
    str | None,
    typer.Option(
        "--max-joint-accel",
        help="The price's reference motion: each joint's acceleration limit (rad/s² or m/s²), one value or "
        "one per joint. Default: none.",
    ),
]


def joint_values(text: str | None, option: str):
    """``"2"`` (every joint) or ``"2,2,1.5"`` (one per joint) as a float or a list; ``None`` stays.

    Example:
        >>> joint_values("2", "--max-joint-speed"), joint_values("1,2.5", "--max-joint-speed")
        (2.0, [1.0, 2.5])
    """
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"{option} must be a number or comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise ValueError(f"{option} must be positive, got {text!r}")
    return values[0] if len(values) == 1 else values


def simplify_options(
    freedom: str = "redistribute",
    lock: list[str] | None = None,
    best_effort: bool = False,
    envelope_margin: float = 0.0,
    envelope: list[str] | None = None,
    no_envelope: bool = False,
    certify: bool = True,
    objective: str | None = None,
    max_added_mass: str | None = None,
    joints: str | None = None,
    elements: str | None = None,
    payload: str | None = None,
    max_joint_speed: str | None = None,
    max_joint_accel: str | None = None,
    keep: float = 0.5,
    density: str = "7850",
    kinematics: str | None = None,
    max_stiffness: str | None = None,
    spring_free_length: float = 0.0,
) -> dict[str, Any]:
    """The command line's simplification options as :func:`dynsimp.simplify` keywords (``--lock``
    entries split at commas, ``--envelope`` texts parsed); the defaults are the options' defaults.

    Example:
        >>> simplify_options(lock=["1,elbow"], envelope=["2:none"])["lock"]
        ['1', 'elbow']
    """
    from .io.geometry import parse_envelope_option
    from .synthesis.limits import parse_limit

    springs = {}
    if max_stiffness is not None or spring_free_length:  # only what was given: other syntheses take no such keyword
        if not freedom.startswith("springs"):
            raise ValueError(
                "--max-stiffness and --spring-free-length go with --freedom springs or springs+counterweights"
            )
        springs = {"max_stiffness": None if max_stiffness is None else parse_limit(max_stiffness, "--max-stiffness"),
                   "spring_free_length": spring_free_length}  # fmt: skip
    return {
        **springs,
        "freedom": freedom,
        "lock": [item for entry in lock or [] for item in entry.split(",") if item],
        "best_effort": best_effort,
        "certify": certify,
        "objective": objective,
        "max_added_mass": "auto" if max_added_mass is None else parse_limit(max_added_mass, "--max-added-mass"),
        "keep": keep,
        "density": parse_limit(density, "--density"),
        "kinematics": kinematics,
        "joints": joints,
        "elements": elements,
        "payload": payload,
        "envelopes": not no_envelope,
        "envelope_margin": envelope_margin,
        "envelope_overrides": dict(parse_envelope_option(text) for text in envelope or []),
        "max_joint_speed": joint_values(max_joint_speed, "--max-joint-speed"),
        "max_joint_accel": joint_values(max_joint_accel, "--max-joint-accel"),
    }


#: What ``simplify --conditions`` derives (see :meth:`dynsimp.synthesis.SimplifyResult.to_dict`).
CONDITION_SCOPES = ("goal", "full")


@app.command()
@handles_bad_input
def simplify(
    model: ModelArg,
    goal: Annotated[str, typer.Option("--goal", help="invariant, decoupled, balanced, or a comma-separated mix.")],
    tip: TipOpt = None,
    freedom: FreedomOpt = "redistribute",
    lock: LockOpt = None,
    best_effort: BestEffortOpt = False,
    out: Annotated[
        str | None,
        typer.Option("--out", help="Write the modified design (.urdf, .yaml or .mjcf; with springs not .urdf)."),
    ] = None,
    force: ForceOpt = False,
    envelope_margin: EnvelopeMarginOpt = 0.0,
    envelope: EnvelopeOpt = None,
    no_envelope: NoEnvelopeOpt = False,
    as_json: JsonOpt = False,
    certify: CertifyOpt = True,
    objective: ObjectiveOpt = None,
    max_added_mass: MaxAddedMassOpt = None,
    joints: JointsOpt = None,
    elements: ElementsOpt = None,
    payload: PayloadOpt = None,
    max_joint_speed: MaxSpeedOpt = None,
    max_joint_accel: MaxAccelOpt = None,
    keep: KeepOpt = 0.5,
    density: DensityOpt = "7850",
    kinematics: KinematicsOpt = None,
    max_stiffness: MaxStiffnessOpt = None,
    spring_free_length: SpringFreeLengthOpt = 0.0,
    conditions: Annotated[
        str,
        typer.Option(
            "--conditions",
            help="goal: the exact conditions of the goal (one symbolic analysis); full: also the alternatives "
            "with the kinematics symbolic (every parameter symbolic: 2-3 times the symbolic work).",
        ),
    ] = "goal",
) -> None:
    """Find and verify the nearest realizable design with an invariant, decoupled or balanced GIM."""
    from .synthesis.cli import simplify_command

    out = checked_out(out, force)
    robot = load_robot(model, tip, closed_loop=True)
    options = simplify_options(
        freedom, lock, best_effort, envelope_margin, envelope, no_envelope, certify, objective, max_added_mass,
        joints, elements, payload, max_joint_speed, max_joint_accel, keep, density, kinematics,
        max_stiffness, spring_free_length,
    )
    if conditions not in CONDITION_SCOPES:
        raise ValueError(f"--conditions: unknown scope {conditions!r}; use {' or '.join(CONDITION_SCOPES)}")
    code = simplify_command(robot, goal, options, out, force, as_json, model=model, conditions=conditions)
    if code:
        raise typer.Exit(code)


@app.command()
@handles_bad_input
def report(
    model: ModelArg,
    tip: TipOpt = None,
    goal: Annotated[
        str | None, typer.Option("--goal", help="Add a simplification: invariant, decoupled, balanced or a mix.")
    ] = None,
    freedom: FreedomOpt = "redistribute",
    lock: LockOpt = None,
    best_effort: BestEffortOpt = False,
    envelope_margin: EnvelopeMarginOpt = 0.0,
    envelope: EnvelopeOpt = None,
    no_envelope: NoEnvelopeOpt = False,
    certify: CertifyOpt = True,
    objective: ObjectiveOpt = None,
    max_added_mass: MaxAddedMassOpt = None,
    joints: JointsOpt = None,
    elements: ElementsOpt = None,
    payload: PayloadOpt = None,
    max_joint_speed: MaxSpeedOpt = None,
    max_joint_accel: MaxAccelOpt = None,
    keep: KeepOpt = 0.5,
    density: DensityOpt = "7850",
    kinematics: KinematicsOpt = None,
    out: Annotated[
        str | None, typer.Option("--out", help="The HTML file to write. Default: MODEL[-GOAL]-report.html.")
    ] = None,
    force: ForceOpt = False,
) -> None:
    """Write one self-contained HTML page: the arm, its formulas, their dependence and sweeps, and the design.

    With --goal, every option of `simplify` applies (--freedom, --lock, --joints, --payload, --envelope, ...).
    """
    from .report.cli import report_command

    options = simplify_options(
        freedom, lock, best_effort, envelope_margin, envelope, no_envelope, certify, objective, max_added_mass,
        joints, elements, payload, max_joint_speed, max_joint_accel, keep, density, kinematics,
    )
    code = report_command(model, tip, goal, out=out, force=force, simplify_options=options)
    if code:
        raise typer.Exit(code)


@app.command()
@handles_bad_input
def simulate(
    model: ModelArg,
    tip: TipOpt = None,
    controller: Annotated[
        str, typer.Option("--controller", help="pd, pd-gravity or computed-torque.")
    ] = "pd",
    trajectory: Annotated[
        str, typer.Option("--trajectory", help="min-jerk, or a CSV file with columns t,q1,...,qn.")
    ] = "min-jerk",
    duration: Annotated[
        float | None, typer.Option("--duration", help="Seconds (default: 2 for min-jerk, the CSV's last time).")
    ] = None,
    compare: Annotated[
        str | None, typer.Option("--compare", help="A second arm (e.g. a design written by simplify).")
    ] = None,
    out: Annotated[str | None, typer.Option("--out", help="Write tracking-error and torque plots here.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite existing plots in --out.")] = False,
    rate: Annotated[
        float, typer.Option("--rate", help="Controller rate (Hz); the torque is held between ticks.", metavar="HZ")
    ] = 1000.0,
    saturation: Annotated[
        bool,
        typer.Option("--saturation/--no-saturation", help="Clip torques at the effort limits (default: on)."),
    ] = True,
    noise: Annotated[
        float, typer.Option("--noise", help="Std. deviation of the position measurement (rad or m).", metavar="SIGMA")
    ] = 0.0,
    encoder_bits: Annotated[
        int | None, typer.Option("--encoder-bits", help="Encoder resolution: a step of 2π/2^B rad (1/2^B m).")
    ] = None,
    model_error: Annotated[
        list[str] | None,
        typer.Option(
            "--model-error",
            help="The plant differs from the controller's model: payload=MASS[@x,y,z] (kg on the last link) or "
            "mass=±P% (each link scaled by a random factor within P%; +P% or -P%: all). Repeatable.",
        ),
    ] = None,
    starts: Annotated[
        int, typer.Option("--starts", help="Start configurations for the step responses (default 20).")
    ] = 20,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the starts, the noise and the mass errors.")] = 0,
    as_json: JsonOpt = False,
) -> None:
    """Track a reference and step from many starts under a sampled, saturated controller; compare with a design."""
    from .control.cli import simulate_command
    from .control.sampled import Conditions

    conditions = Conditions(rate, saturation, noise, encoder_bits, tuple(model_error or ()), seed)
    code = simulate_command(
        model, tip, controller, trajectory, duration, compare, out, force, as_json, conditions, starts, seed
    )
    if code:
        raise typer.Exit(code)


@app.command()
@handles_bad_input
def codegen(
    model: ModelArg,
    what: Annotated[
        str, typer.Option("--what", help="Comma-separated: gim, gravity, id, fd, coriolis.")
    ] = "gim,gravity,id,fd,coriolis",
    lang: Annotated[str, typer.Option("--lang", help="c or python.")] = "c",
    tip: TipOpt = None,
    prefix: Annotated[
        str | None, typer.Option("--prefix", help="C name prefix. Default: the robot's name as a C identifier.")
    ] = None,
    out: Annotated[str | None, typer.Option("--out", help="Directory for the files. Default: here.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite existing files.")] = False,
    as_json: JsonOpt = False,
    count_only: Annotated[
        bool, typer.Option("--count-only", help="Write nothing; print only the operation counts.")
    ] = False,
) -> None:
    """Straight-line C or Python dynamics specialized to the arm, with operation counts."""
    from .codegen.cli import codegen_command

    code = codegen_command(model, tip, what, lang, prefix, out, force, as_json, count_only)
    if code:
        raise typer.Exit(code)


from .atlas.cli import atlas_app  # noqa: E402  (the design atlas; its heavy imports are in its commands)

app.add_typer(atlas_app, name="atlas")


def main() -> None:
    """Console-script entry point."""
    import os

    # the dense linear algebra here is on small matrices (SVDs of 200 x 70), where BLAS threads
    # only cost: 50x slower on a busy 2-core machine. Set before NumPy loads; a user's setting wins.
    for name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(name, "1")
    app()


if __name__ == "__main__":
    main()
