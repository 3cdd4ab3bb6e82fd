"""What a buildable design respects: the structure it keeps, a material density, and the added mass.

**Structure kept.** A changed link keeps the fraction ``keep`` of its original body as it is and
moves only the rest: ``phi = keep * phi_0 + phi_moved``. A scaled copy of a physical body is
physical (its pseudo-inertia is ``keep * J_0``) and still joins the link's joints, so the link
stays a link; ``phi_moved`` must itself be a physical body (``J(phi_moved) >= 0``) inside the
link's envelope (``tr(J(phi_moved) Q) >= 0``). Both are linear matrix inequalities in ``phi``:
the program stays convex. ``keep = 0`` is free redistribution; ``keep = 1`` freezes the link
(with the masses kept, the moved body has no mass, hence no first or second moment).

**Density.** A body of mass ``m`` whose density nowhere exceeds ``rho`` has a polar second
moment about its own mass centre ``tr(Sigma_c) = integral |x - c|^2 dm`` at least that of the
ball of the same mass and density (the bathtub principle: with the density capped, the mass
closest to ``c`` fills the ball of radius ``r = (3 m / (4 pi rho))^(1/3)`` at full density, and
any other placement moves mass further out). For the ball, ``integral |x|^2 dm = (3/5) m r^2``, so

    ``tr(Sigma_c) >= (3/5) m r^2 = c_rho m^(5/3)``,  ``c_rho = (3/5) (3 / (4 pi rho))^(2/3)``.

With ``Sigma_c = Sigma - h h^T / m``: ``tr(Sigma) - |h|^2 / m >= c_rho m^(5/3)``. ``|h|^2 / m`` is
a quadratic-over-linear (second-order cone) and ``m^(5/3)`` a power cone, both convex, so the
constraint is ``tr(Sigma) >= s + t, s >= |h|^2 / m, t >= c_rho m^(5/3)``: convex even when the
mass is a variable. It is a necessary condition (a body meeting it may still be too thin in one
direction); a uniform ellipsoid whose semi-axes all reach ``r`` meets it with room.

**Counterweights** are written as one rigid body each, the uniform box of their mass, mass centre
and inertia (:func:`dynsimp.synthesis.design.box_of`: sides ``a_i = sqrt(12 s_i / m)`` from the
principal central second moments ``s_i``). For that box to be no denser than ``rho`` every side
must be at least ``(m / rho)^(1/3)``, i.e. every ``s_i >= c_box m^(5/3)`` with
``c_box = rho^(-2/3) / 12`` (:func:`box_coefficient`): ``Sigma_c >= c_box m^(5/3) I``, by Schur's
complement the LMI ``J - diag(t, t, t, 0) >= 0`` with ``t >= c_box m^(5/3)`` (a power cone). It is
sufficient (the body written exists and obeys the limit) and stronger than the trace bound.

**Added mass.** By default a design adds at most the arm's own moving mass
(:func:`default_added_mass`).

Example:
    >>> rho = 7850.0
    >>> m, r = 2.0, (3 * 2.0 / (4 * np.pi * rho)) ** (1 / 3)
    >>> ball = np.array([m, 0, 0, 0, *(2 / 5 * m * r**2,) * 3, 0, 0, 0])   # a uniform steel ball
    >>> round(density_margin(ball, rho), 12)
    0.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.regressor import pseudo_inertia
from ..loops import ClosedLoopRobot
from ..model import ModelError, Robot

#: Default fraction of each changed link's original body kept as it is.
KEEP = 0.5
#: Default material density (kg/m^3): steel.
DENSITY = 7850.0

__all__ = [
    "DENSITY", "KEEP", "Limits", "box_coefficient", "default_added_mass", "density_coefficient", "density_margin",
]


def density_coefficient(density: float) -> float:
    """``c_rho = (3/5) (3 / (4 pi rho))^(2/3)``: a body of mass ``m`` no denser than ``rho`` has
    ``tr(Sigma_c) >= c_rho m^(5/3)`` (see the module docstring).

    Example:
        >>> round(density_coefficient(7850.0), 7)
        0.0005846
    """
    return 0.6 * (3.0 / (4.0 * math.pi * density)) ** (2.0 / 3.0)


def box_coefficient(density: float) -> float:
    """``c_box = rho^(-2/3) / 12``: a uniform box of mass ``m`` whose central second moments
    ``s_i = m a_i^2 / 12`` are all at least ``c_box m^(5/3)`` has every side ``a_i`` at least
    ``(m / rho)^(1/3)``, hence a volume at least ``m / rho``: it is no denser than ``rho``.
    The counterweights, written as such boxes, obey it.

    Example:
        >>> m, rho = 3.0, 7850.0
        >>> a = math.sqrt(12 * box_coefficient(rho) * m ** (5 / 3) / m)   # the side it allows
        >>> round(m / a**3, 6)                                            # that cube's density
        7850.0
    """
    return density ** (-2.0 / 3.0) / 12.0


def density_margin(phi, density: float) -> float:
    """``tr(Sigma_c) - c_rho m^(5/3)`` of a body with barycentric parameters ``phi`` (kg m^2):
    negative means the body is denser somewhere than ``density``; zero for a uniform ball.

    Example:
        >>> density_margin([1.0, 0, 0, 0, 0, 0, 0, 0, 0, 0], 7850.0) < 0   # a point mass
        True
    """
    phi = np.asarray(phi, dtype=float)
    m = float(phi[0])
    if m <= 0:
        return 0.0
    J = pseudo_inertia(phi)
    central = np.trace(J[:3, :3]) - float(J[:3, 3] @ J[:3, 3]) / m
    return float(central - density_coefficient(density) * m ** (5.0 / 3.0))


def default_added_mass(robot: Robot | ClosedLoopRobot) -> float:
    """The default bound on the added mass: the arm's own moving mass (kg; of every tree link
    for a closed-loop arm)."""
    links = robot.tree.links if isinstance(robot, ClosedLoopRobot) else robot.links
    return float(sum(max(lk.inertial.mass, 0.0) for lk in links))


@dataclass(frozen=True)
class Limits:
    """The limits a design respects. ``keep``: the fraction of each changed link's body kept
    (0..1); ``density`` (kg/m^3) caps moved mass and counterweights (``None``: no cap);
    ``max_added_mass`` (kg, ``None``: no bound). ``binding``: when the goal is infeasible,
    the limits whose relaxation alone (solving again) makes it feasible."""

    keep: float = KEEP
    density: float | None = DENSITY
    max_added_mass: float | None = None
    binding: tuple[str, ...] = field(default=())
    #: the binding limits only bind together (no single relaxation is enough)
    jointly: bool = False
    #: 0-based links redesigned whole (a kinematic change altered their geometry): keep 0 there
    whole: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if not (isinstance(self.keep, int | float) and 0.0 <= self.keep <= 1.0):
            raise ModelError(f"must be a fraction from 0 to 1, got {self.keep!r}", field="--keep")
        if self.density is not None and not (math.isfinite(self.density) and self.density > 0):
            raise ModelError(f"must be a positive density in kg/m^3 or none, got {self.density!r}", field="--density")
        if self.max_added_mass is not None and not (
            math.isfinite(self.max_added_mass) and self.max_added_mass >= 0
        ):
            raise ModelError(
                f"must be a non-negative number of kg or none, got {self.max_added_mass!r}", field="--max-added-mass"
            )

    def keeps(self, n: int) -> tuple[float, ...]:
        """The fraction kept of each of ``n`` links (0 for those redesigned whole)."""
        return tuple(0.0 if k in self.whole else float(self.keep) for k in range(n))

    def program_options(self, n: int | None = None) -> dict:
        """The :func:`~dynsimp.synthesis.program.solve_design` keywords of these limits (with
        ``n``, the links redesigned whole get keep 0)."""
        keep = self.keeps(n) if n is not None and self.whole else self.keep
        return {"keep": keep, "density": self.density, "max_added_mass": self.max_added_mass}

    def relaxed(self, name: str) -> Limits:
        """These limits with ``name`` (``keep``, ``density``, ``max_added_mass``) lifted."""
        return Limits(**{**self.program_options(), **lifted((name,))}, whole=self.whole)

    def active(self, freedom: str) -> tuple[str, ...]:
        """The limits that constrain a design with this freedom at all."""
        names = []
        if self.keep > 0 and freedom != "counterweights":  # counterweights keep the whole body
            names.append("keep")
        if self.density is not None:
            names.append("density")
        if self.max_added_mass is not None and freedom != "redistribute":
            names.append("max_added_mass")
        return tuple(names)

    def to_dict(self) -> dict:
        return {
            "keep": self.keep,
            "density": self.density,
            "max_added_mass": self.max_added_mass,
            "binding": list(self.binding),
            "jointly": self.jointly,
            "redesigned_whole": [k + 1 for k in self.whole],
        }


def parse_limit(text: str | float | None, what: str) -> float | None:
    """``none`` (no limit) or a number, from the command line.

    Example:
        >>> parse_limit("none", "--density"), parse_limit("2700", "--density")
        (None, 2700.0)
    """
    if text is None or isinstance(text, int | float):
        return None if text is None else float(text)
    if text.strip().lower() == "none":
        return None
    try:
        return float(text)
    except ValueError:
        raise ModelError(f"must be a number or none, got {text!r}", field=what) from None


def violations(
    original: np.ndarray,
    design: np.ndarray,
    added: np.ndarray | None,
    designed: np.ndarray,
    envelopes,
    limits: Limits,
    length: float,
) -> list[str]:
    """What a design (``design``: its ``(n, 10)`` parameters; ``added``: the counterweights'
    or ``None``; ``designed``: ``(n,)`` whether each link was changed) breaks of ``limits``
    and the envelopes, measured on the numbers, in words (empty: none).

    Tolerances are relative: ``1e-7`` of each body's mass times the reach squared.
    """
    from .envelopes import needed_scale

    found = []
    for k in range(len(design)):
        if not designed[k]:
            continue
        kept = 0.0 if k in limits.whole else limits.keep
        body = added[k] if added is not None else design[k] - kept * original[k]
        m = float(body[0])
        scale = max(abs(float(original[k, 0])), abs(m), 1e-12)
        tol = 1e-7 * scale * length**2
        if m < -1e-9 * scale:
            found.append(f"link {k + 1}: the moved body has negative mass {m:.3g} kg")
            continue
        if m <= 1e-9 * scale:
            continue
        if np.linalg.eigvalsh(pseudo_inertia(body)).min() < -tol:
            what = "counterweight" if added is not None else f"part moved beyond the kept {limits.keep:g}"
            found.append(f"link {k + 1}: the {what} is not a physical body")
        if envelopes is not None and envelopes[k] is not None and needed_scale(body, envelopes[k]) > 1.0 + 1e-5:
            found.append(f"link {k + 1}: the moved body leaves the envelope")
        elif envelopes is not None and envelopes[k] is not None and added is not None:
            from .boxfit import CORNER_TOLERANCE, corner_scale

            scale = corner_scale(body, envelopes[k])
            if scale > 1.0 + CORNER_TOLERANCE:  # written as one uniform box: all of it must be inside (boxfit.fits)
                found.append(f"link {k + 1}: the counterweight's box sticks out of its envelope (a corner at "
                             f"{scale:.4g} times the envelope's size)")
        if limits.density is not None and added is not None:  # written as one uniform box
            from .design import box_of

            sides = box_of(body)[0]
            volume = float(np.prod(sides))
            if volume <= 0 or m / volume > limits.density * (1 + 1e-5):
                box = " x ".join(f"{v:.3g}" for v in sides)
                found.append(f"link {k + 1}: the counterweight (a uniform {box} m box) is denser than "
                             f"{limits.density:g} kg/m^3")
        elif limits.density is not None and density_margin(body, limits.density) < -tol:
            found.append(f"link {k + 1}: the moved body is denser than {limits.density:g} kg/m^3")
    if limits.max_added_mass is not None:
        grown = float(design[:, 0].sum() - original[:, 0].sum())
        if grown > limits.max_added_mass * (1 + 1e-6) + 1e-9:
            found.append(f"the design adds {grown:.4g} kg, more than the bound {limits.max_added_mass:.4g} kg")
    return found


def binding_limits(solve, limits: Limits, freedom: str) -> Limits:
    """Which limits make an infeasible goal infeasible: each active one relaxed alone, solving
    again (``solve(limits)`` returns whether a design exists); when none alone is enough but all
    relaxed together are, they bind jointly. Returns ``limits`` with ``binding`` filled in."""
    from dataclasses import replace

    active = limits.active(freedom)
    alone = tuple(name for name in active if solve(limits.relaxed(name)))
    if alone or len(active) < 2:
        return replace(limits, binding=alone)
    together = Limits(keep=0.0, density=None, max_added_mass=None, whole=limits.whole)
    if solve(together):
        return replace(limits, binding=active, jointly=True)
    return limits


#: The command-line option that lifts each limit.
def lifted(names) -> dict:
    """The :func:`~dynsimp.synthesis.simplify.simplify` (and ``solve_design``) keywords that lift
    the limits ``names``: keep 0, no density, no added-mass bound.

    Example:
        >>> lifted(("keep", "density"))
        {'keep': 0.0, 'density': None}
    """
    return {name: {"keep": 0.0, "density": None, "max_added_mass": None}[name] for name in names}


LIFT_OPTIONS = {"keep": "--keep 0", "density": "--density none", "max_added_mass": "--max-added-mass none"}


def binding_reason(limits: Limits) -> str:
    """The words an infeasible verdict ends with when ``limits.binding`` is filled (empty when not).

    Example:
        >>> binding_reason(Limits(binding=("keep",)))
        '; the limit keep binds (without it a design exists)'
    """
    if not limits.binding:
        return ""
    joined = " and ".join(limits.binding)
    verb = "bind together" if limits.jointly else "binds" if len(limits.binding) == 1 else "each bind"
    without = "them" if len(limits.binding) > 1 else "it"
    return f"; the limit{'s' if len(limits.binding) > 1 else ''} {joined} {verb} (without {without} a design exists)"


def limit_fixes(limits: Limits) -> list[dict]:
    """The fixes ``binding`` suggests: each binding limit lifted (or all together when they bind
    only jointly). :func:`binding_limits` shows the feasibility program has a design without
    it; the caller proves each by the full solve without it, its design verified (the fix a user
    types), and marks it ``feasible`` only then.

    Example:
        >>> [fix["option"] for fix in limit_fixes(Limits(binding=("keep", "density")))]
        ['--keep 0', '--density none']
    """
    groups = [limits.binding] if limits.jointly else [(name,) for name in limits.binding]
    return [
        {"kind": "limit", "change": f"lift the limit{'s' if len(names) > 1 else ''} {' and '.join(names)}",
         "option": " ".join(LIFT_OPTIONS[name] for name in names), "feasible": True,
         "proof": "the full program, solved again without it, its design verified"}
        for names in groups
    ]
