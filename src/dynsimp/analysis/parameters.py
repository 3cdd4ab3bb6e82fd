"""Names of the parameters that an analysis can keep symbolic.

Joint and link ``k`` are numbered 1..n, as everywhere a user reads. For every link ``k``:

=================================  ==========================================================
name                               meaning
=================================  ==========================================================
``m3``                             mass of link 3 (kg)
``c3x``, ``c3y``, ``c3z``          its mass centre in its link frame (m); ``c3`` = all three
``I3xx`` ... ``I3yz``              its inertia tensor about the mass centre, in the link frame
                                   (``I3xx I3yy I3zz I3xy I3xz I3yz``, the tensor entries as
                                   in URDF); ``I3`` = all six
=================================  ==========================================================

The link frame is the one :mod:`dynsimp.model` documents: for standard DH the *distal* frame
``k+1`` (origin on the axis of joint ``k+1``), for modified DH the proximal frame ``k``, for URDF
the joint's child frame. (So ``c3`` is not the seed's ``d_3``, which runs from ``O_3`` on the
joint-3 axis; for standard DH ``d_3`` is ``c3`` plus the link's DH offset ``(a_3, 0, 0)`` when
written in the same frame.)

Kinematic parameters, by the robot's convention:

* standard DH: ``a3`` (link length), ``alpha3`` (twist), and for a revolute joint ``b3`` (joint
  offset) or for a prismatic joint ``theta3`` (joint angle) -- the row field that is *not* the
  joint variable (the variable's constant offset is only a shift of ``q3`` and stays numeric);
* modified DH: as standard, but the length and twist of the row of joint ``k`` are Craig's
  ``a_{k-1}``, ``alpha_{k-1}``, so they are named ``a2``, ``alpha2`` for joint 3 (``a0`` exists);
* URDF: ``r3x``, ``r3y``, ``r3z``, the position of joint 3's origin in the frame of link 2
  (``r3`` = all three).

Keywords: ``"inertial"`` (all 10 inertial parameters of every link), ``"kinematic"`` (every
link length and offset: DH ``a`` and ``b``, or URDF ``r``; twist angles only by name) and
``"all"`` (both). A string may list several names separated by commas or spaces.

Example:
    >>> from dynsimp import models
    >>> resolve_symbolic(models.saha3(), ["m3", "c3", "a2"])
    ('a2', 'm3', 'c3x', 'c3y', 'c3z')
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..model import ModelError, Robot

INERTIA_COMPONENTS = ("xx", "yy", "zz", "xy", "xz", "yz")
AXES = ("x", "y", "z")
KEYWORDS = ("all", "inertial", "kinematic")


@dataclass(frozen=True)
class Parameter:
    """One model number that can be kept symbolic.

    ``joint`` is 0-based (Python) and ``role`` says what the number is: ``"mass"``, ``"com"``,
    ``"inertia"`` (then ``component`` is an index into ``com`` or ``inertia``), ``"a"``,
    ``"alpha"``, ``"b"``, ``"theta"`` (DH row fields) or ``"origin"`` (URDF translation
    component ``component``).
    """

    name: str
    joint: int
    role: str
    component: int
    value: float
    latex: str

    @property
    def is_inertial(self) -> bool:
        return self.role in ("mass", "com", "inertia")

    @property
    def is_angle(self) -> bool:
        return self.role in ("alpha", "theta")


def parameter_table(robot: Robot) -> dict[str, Parameter]:
    """Every nameable parameter of ``robot`` in a stable order (per joint: inertial, kinematic).

    Example:
        >>> from dynsimp import models
        >>> list(parameter_table(models.planar2r()))[:4]
        ['m1', 'c1x', 'c1y', 'c1z']
    """
    table: dict[str, Parameter] = {}

    def add(name: str, joint: int, role: str, component: int, value: float, latex: str) -> None:
        table[name] = Parameter(name, joint, role, component, float(value), latex)

    for k, (joint, link) in enumerate(zip(robot.joints, robot.links, strict=True)):
        n1 = k + 1
        inertial = link.inertial
        add(f"m{n1}", k, "mass", 0, inertial.mass, f"m_{{{n1}}}")
        for a, axis in enumerate(AXES):
            add(f"c{n1}{axis}", k, "com", a, inertial.com[a], f"c_{{{n1}{axis}}}")
        for a, comp in enumerate(INERTIA_COMPONENTS):
            add(f"I{n1}{comp}", k, "inertia", a, inertial.inertia[a], f"I_{{{n1}}}^{{{comp}}}")
        if robot.convention == "urdf":
            origin = joint.origin
            for a, axis in enumerate(AXES):
                value = origin.xyz[a] if origin is not None else 0.0
                add(f"r{n1}{axis}", k, "origin", a, value, f"r_{{{n1}{axis}}}")
        elif joint.dh is not None:
            row = joint.dh
            index = n1 if robot.convention == "standard" else n1 - 1
            add(f"a{index}", k, "a", 0, row.a, f"a_{{{index}}}")
            add(f"alpha{index}", k, "alpha", 0, row.alpha, f"\\alpha_{{{index}}}")
            if joint.is_revolute:
                add(f"b{n1}", k, "b", 0, row.b, f"b_{{{n1}}}")
            else:
                add(f"theta{n1}", k, "theta", 0, row.theta, f"\\theta_{{{n1}}}")
    return table


def resolve_symbolic(robot: Robot, symbolic: str | list[str] | tuple[str, ...] | None) -> tuple[str, ...]:
    """The parameter names that ``symbolic`` asks for, expanded and in table order.

    ``symbolic`` is ``None`` (none), a keyword (``"all"``, ``"inertial"``, ``"kinematic"``), a
    string of names separated by commas or spaces, or a list of names; a vector or tensor name
    (``c3``, ``I3``, ``r3``) means all its components. An unknown name raises
    :class:`~dynsimp.model.ModelError` listing what is available.

    Example:
        >>> from dynsimp import models
        >>> len(resolve_symbolic(models.saha3(), "all"))
        36
        >>> resolve_symbolic(models.saha3(), "I2, m1")
        ('m1', 'I2xx', 'I2yy', 'I2zz', 'I2xy', 'I2xz', 'I2yz')
    """
    if symbolic is None:
        return ()
    table = parameter_table(robot)
    if isinstance(symbolic, str):
        words = [w for w in re.split(r"[\s,]+", symbolic.strip()) if w]
    else:
        words = [str(w).strip() for w in symbolic]
    wanted: set[str] = set()
    for word in words:
        wanted.update(_expand(word, table, robot))
    return tuple(name for name in table if name in wanted)


def _expand(word: str, table: dict[str, Parameter], robot: Robot) -> list[str]:
    if word == "all":
        return [p.name for p in table.values() if p.is_inertial or p.role in ("a", "b", "origin")]
    if word == "inertial":
        return [p.name for p in table.values() if p.is_inertial]
    if word == "kinematic":
        return [p.name for p in table.values() if p.role in ("a", "b", "origin")]
    if word in table:
        return [word]
    vector = re.fullmatch(r"([cr])(\d+)", word)
    if vector and f"{word}x" in table:
        return [f"{word}{axis}" for axis in AXES]
    tensor = re.fullmatch(r"I(\d+)", word)
    if tensor and f"{word}xx" in table:
        return [f"{word}{comp}" for comp in INERTIA_COMPONENTS]
    kinematic = sorted({re.sub(r"\d+", "<k>", p.name) for p in table.values() if not p.is_inertial})
    raise ModelError(
        f"unknown symbolic parameter {word!r} for this {robot.convention} robot with {robot.dof} joints; "
        f"names are m<k>, c<k> (c<k>x/y/z), I<k> (I<k>xx/yy/zz/xy/xz/yz), {', '.join(kinematic)}, "
        f"or one of {', '.join(KEYWORDS)}, with <k> from 1 to {robot.dof}",
        field="symbolic",
    )
