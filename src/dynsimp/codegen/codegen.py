"""``dynsimp.codegen(robot, what, lang)``: straight-line dynamics code specialized to one arm.

The result is stable API (other features, such as the controllers of ``dynsimp simulate``, read
their operation counts from it; keep these names):

* ``Generated.functions`` -- one :class:`FunctionCount` per generated function, in the order
  asked, each with ``name`` (the C or Python function name), ``what`` (``gim``, ``gravity``,
  ``id``, ``fd``, ``coriolis``), ``mul``, ``add``, ``trig`` (sines and cosines), ``div``
  (operations per state of the single-state function; sign changes are free), ``total`` (their
  sum) and ``form`` (which derivation was cheapest: see :mod:`dynsimp.codegen.forms`);
* ``Generated.function(what)`` -- the count of one of them; ``Generated.files`` -- ``{file name:
  text}``; ``Generated.write(directory, force=False)``; ``Generated.to_dict()`` -- the JSON of
  ``dynsimp codegen --json``; ``Generated.model`` -- the robot the code describes exactly (the
  input with its angles snapped as the analysis snaps them); ``Generated.verify()`` -- the
  generated expressions against the engine on random states.

Example:
    >>> import dynsimp
    >>> code = dynsimp.codegen(dynsimp.models.planar2r(), "gim,id", "python")
    >>> [(f.name, f.what) for f in code.functions]
    [('gim', 'gim'), ('inverse_dynamics', 'id')]
    >>> code.function("gim").trig   # cos(q2), as the analysis says i_11, i_21 depend on q2 only
    1
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ..model import ModelError, Robot
from .c import c_files
from .forms import ArmGraph
from .program import FUNCTIONS, SPRUNG_DESCRIPTIONS, Program
from .python import load_module, python_module

if TYPE_CHECKING:
    from ..loops import ClosedLoopRobot

WHATS = tuple(FUNCTIONS)
LANGS = ("c", "python")


@dataclass(frozen=True)
class FunctionCount:
    """Operations of one generated function per state (sign changes are free)."""

    name: str
    what: str
    mul: int
    add: int
    trig: int
    div: int
    form: str = "recursive"

    @property
    def total(self) -> int:
        """``mul + add + trig + div``."""
        return self.mul + self.add + self.trig + self.div

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("form")
        return d


@dataclass
class Generated:
    """Generated code and its operation counts (see the module docstring)."""

    robot: str
    lang: str
    prefix: str
    files: dict[str, str]
    functions: list[FunctionCount]
    model: Robot | ClosedLoopRobot
    programs: list[Program] = field(default_factory=list, repr=False)

    def function(self, what: str) -> FunctionCount:
        for f in self.functions:
            if f.what == what:
                return f
        raise KeyError(f"{what!r} was not generated (generated: {', '.join(f.what for f in self.functions)})")

    def write(self, directory: str | Path, force: bool = False) -> list[Path]:
        """Write the files into ``directory``, all of them or none (see
        :func:`dynsimp.io.outputs.write_outputs`); an existing file is kept unless ``force``,
        and a file name there that is a symbolic link is refused."""
        from ..io.outputs import write_outputs

        out = Path(directory)
        return write_outputs({out / name: text for name, text in self.files.items()}, force=force)

    def verify(self, states: int = 100, seed: int = 0) -> dict[str, float]:
        """Largest deviation, per ``what``, of the generated expressions (run as the generated
        NumPy code) from dynsimp's engine on :attr:`model` over random states (of a closed-loop
        arm: actuated coordinates of assembled states near its reference), relative to the
        batch's scale of that quantity: the largest GIM entry for ``gim``, the largest
        inverse-dynamics torque at the same states for ``gravity``, ``id`` (and divided by the
        largest rate for ``coriolis``), the largest acceleration for ``fd``.

        Example:
            >>> import dynsimp
            >>> code = dynsimp.codegen(dynsimp.models.planar2r(), "id", "c")
            >>> code.verify()["id"] < 1e-12
            True
        """
        import numpy as np

        from ..core import dynamics as D
        from ..loops import ClosedLoopRobot

        namespace = vars(load_module(python_module(self.programs, self.robot, self.model.dof)))
        rng = np.random.default_rng(seed)
        q, qd, x = rng.uniform(-np.pi, np.pi, (3, states, self.model.dof))
        m = self.model
        if isinstance(m, ClosedLoopRobot):  # assembled states near the reference
            from ..analysis.closed_loop import samples

            q = samples(m, states, seed=seed)[0]
        torque = np.abs(D.inverse_dynamics(m, q, qd, x)).max()
        engine = {
            "gim": lambda: (namespace["gim"](q), D.gim(m, q), None),
            "gravity": lambda: (namespace["gravity"](q), D.static_torques(m, q), torque),
            "id": lambda: (namespace["inverse_dynamics"](q, qd, x), D.inverse_dynamics(m, q, qd, x), torque),
            "fd": lambda: (namespace["forward_dynamics"](q, qd, x), D.forward_dynamics(m, q, qd, x), None),
            "coriolis": lambda: (namespace["coriolis"](q, qd), D.coriolis_matrix(m, q, qd), torque / np.pi),
        }
        out = {}
        for p in self.programs:
            ours, reference, scale = engine[p.what]()
            scale = np.abs(reference).max() if scale is None else scale
            out[p.what] = float(np.abs(ours - reference).max() / max(scale, 1e-300))
        return out

    def to_dict(self, files: list[str] | None = None) -> dict:
        """``{"robot", "lang", "files", "functions": [{"name", "what", "mul", "add", "trig", "div"}]}``."""
        return {
            "robot": self.robot,
            "lang": self.lang,
            "files": list(self.files) if files is None else files,
            "functions": [f.to_dict() for f in self.functions],
        }


def parse_what(what: str | list[str] | tuple[str, ...]) -> list[str]:
    """Validated ``what`` names in the order given (a comma-separated string or a list)."""
    items = [w.strip().lower() for w in (what.split(",") if isinstance(what, str) else what)]
    items = [w for w in items if w]
    bad = [w for w in items if w not in FUNCTIONS]
    if bad or not items:
        raise ValueError(f"--what: unknown {', '.join(map(repr, bad)) or 'empty list'}; choose from "
                         f"{', '.join(WHATS)}")
    return list(dict.fromkeys(items))


def c_identifier(name: str) -> str:
    """A robot name made a C identifier.

    Example:
        >>> c_identifier("ur5-robot 2"), c_identifier("7dof")
        ('ur5_robot_2', 'arm_7dof')
    """
    text = re.sub(r"\W", "_", name, flags=re.ASCII).strip("_") or "arm"
    return f"arm_{text}" if text[0].isdigit() or text in C_KEYWORDS else text


#: C's keywords (C11, C17 and C23, with C23's alternative spellings): not a prefix.
C_KEYWORDS = frozenset({
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else", "enum", "extern",
    "float", "for", "goto", "if", "inline", "int", "long", "register", "restrict", "return", "short", "signed",
    "sizeof", "static", "struct", "switch", "typedef", "union", "unsigned", "void", "volatile", "while", "_Alignas",
    "_Alignof", "_Atomic", "_Bool", "_Complex", "_Generic", "_Imaginary", "_Noreturn", "_Static_assert",
    "_Thread_local", "alignas", "alignof", "bool", "constexpr", "false", "nullptr", "static_assert", "thread_local",
    "true", "typeof", "typeof_unqual", "_BitInt", "_Decimal32", "_Decimal64", "_Decimal128",
})


def check_prefix(prefix: str) -> str:
    """``prefix`` if it can start C names: a C identifier (ASCII letters, digits, ``_``; not
    a digit first), not a C keyword, and not reserved: an identifier with a leading underscore
    is the C library's at file scope, and its upper case would make the header guard
    (``_MATH`` -> ``_MATH_H``, glibc's guard of ``<math.h>``) and macros of the implementation.

    Example:
        >>> check_prefix("ur5"), check_prefix("class")   # `class` is C++'s keyword, not C's
        ('ur5', 'class')
        >>> check_prefix("_MATH")
        Traceback (most recent call last):
        ...
        ValueError: --prefix: '_MATH' starts with an underscore: such names are reserved for the C implementation
    """
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", prefix):
        raise ValueError(f"--prefix: {prefix!r} is not a C identifier (ASCII letters, digits and _, "
                         "not starting with a digit)")
    if prefix in C_KEYWORDS:
        raise ValueError(f"--prefix: {prefix!r} is a C keyword")
    if prefix.startswith("_"):
        raise ValueError(f"--prefix: {prefix!r} starts with an underscore: such names are reserved for the C "
                         "implementation")
    return prefix


def codegen(robot: Robot | ClosedLoopRobot, what: str | list[str] | tuple[str, ...] = WHATS, lang: str = "c",
            prefix: str | None = None, *, analytic: bool = True) -> Generated:
    """Generate straight-line code of ``what`` (``gim``, ``gravity``, ``id``, ``fd``,
    ``coriolis``) for ``robot`` in ``lang`` (``"c"`` or ``"python"``).

    The arm's numbers are folded in, products with structural zeros dropped and common
    subexpressions shared; terms the analysis classes as negligible are dropped (see
    :mod:`dynsimp.codegen.forms`). ``prefix`` (C only) starts every C name; default: the
    robot's name made a C identifier. ``analytic=False`` uses the recursions only (no analysis,
    no negligible terms dropped); by default the analysis' formulas are also tried for arms of up
    to ``ANALYTIC_MAX_DOF`` joints and the cheaper program kept. A
    :class:`~dynsimp.loops.ClosedLoopRobot` gives its reduced dynamics in the actuated
    coordinates, the loops' assembly written out (:mod:`dynsimp.codegen.closed_loop`; a loop
    without a closed form is a :class:`~dynsimp.model.ModelError` naming it). An arm with springs
    gets their ``dV/dq`` in ``gravity`` (then the static torques, as
    :func:`dynsimp.static_torques`), ``id`` and ``fd`` (:func:`~dynsimp.codegen.forms.spring_gradient`).

    Example:
        >>> import dynsimp
        >>> code = dynsimp.codegen(dynsimp.models.saha3(), ["gravity"], "c", prefix="saha")
        >>> sorted(code.files)
        ['saha.h', 'saha_gravity.c']
    """
    from ..loops import ClosedLoopRobot

    items = parse_what(what)
    if lang not in LANGS:
        raise ValueError(f"--lang: unknown {lang!r}; choose from {', '.join(LANGS)}")
    prefix = check_prefix(c_identifier(robot.name) if prefix is None else prefix)
    if isinstance(robot, ClosedLoopRobot):  # the reduced dynamics in the actuated coordinates
        from .closed_loop import LoopGraph, described_loop_model

        model = described_loop_model(robot)
        arm = LoopGraph(model, analytic=analytic)
    else:
        model = described_model(robot)
        arm = ArmGraph(robot, analytic=analytic)
    programs = [_program(arm, w) for w in items]
    n = robot.dof
    if lang == "c":
        files = c_files(programs, prefix, robot.name, n)
        names = [f"{prefix}_{p.function}" for p in programs]
    else:
        files = {f"{prefix}.py": python_module(programs, robot.name, n)}
        names = [p.function for p in programs]
    functions = [FunctionCount(name, p.what, **p.counts, form=p.form) for name, p in zip(names, programs, strict=True)]
    return Generated(robot.name, lang, prefix, files, functions, model, programs)


def _program(arm: ArmGraph, what: str) -> Program:
    program = _rigid_or_sprung(arm, what)
    if arm.robot.springs:
        program.description = SPRUNG_DESCRIPTIONS.get(what, "")
    return program


def _rigid_or_sprung(arm: ArmGraph, what: str) -> Program:
    """The program of ``what``; gravity, inverse and forward dynamics with the springs' ``dV/dq``
    (the GIM and the Coriolis matrix do not see springs)."""
    n, g = arm.n, arm.g
    if what == "gim":
        M = arm.gim
        return Program(what, g, ("q",), "M", (n, n), [x for row in M for x in row], arm.form_of("gim"))
    if what == "gravity":
        return Program(what, g, ("q",), "g", (n,), arm.static_torques, arm.form_of("gravity"))
    if what == "id":
        tau = arm.with_springs(arm.inverse_dynamics())
        return Program(what, g, ("q", "qd", "qdd"), "tau", (n,), tau, arm.form_of("id"))
    if what == "fd":
        try:
            qdd = arm.forward_dynamics()
        except ModelError as exc:
            raise (exc.located(arm.robot.source.file) if arm.robot.source else exc) from None
        return Program(what, g, ("q", "qd", "tau"), "qdd", (n,), qdd, arm.form_of("fd"))
    C = arm.coriolis()
    return Program(what, g, ("q", "qd"), "C", (n, n), [x for row in C for x in row], arm.form_of("coriolis"))


def described_model(robot: Robot) -> Robot:
    """``robot`` with the angles the analysis snaps to multiples of ``pi/12`` made exact: the
    model that the generated code computes (to rounding)."""
    from ..analysis.derive import snapped_angles, snapped_robot

    snapped = snapped_angles(robot)
    return snapped_robot(robot, snapped) if snapped else robot
