"""Kinematic changes as part of a design: a length or offset set to zero, a twist set to 0 or
+-90 degrees, applied to the model and costed in workspace.

A change names a kinematic parameter of :func:`dynsimp.analysis.parameters.parameter_table`
(``a2``, ``alpha3``, ``b1``, ``theta2`` in a DH table; ``r3x`` for a URDF joint origin's
translation) and its new value. :func:`apply_kinematics` returns the changed robot and the links
whose geometry the change alters: a DH row of joint ``k`` in the standard convention places the
far end of link ``k`` (so link ``k``'s body, which spans its two joints, is altered); in the
modified convention and in a URDF it places joint ``k`` in link ``k - 1``. Those links are
redesigned whole (:attr:`dynsimp.synthesis.limits.Limits.whole`), the structure rule applying
to the others.

:func:`workspace` measures what a change costs: the reach (largest distance of the last link's
frame origin from the first joint's point) and the volume of the convex hull of sampled tip
positions (``None`` when the samples span no volume, e.g. a planar arm).

Example:
    >>> from dynsimp import models
    >>> arm, altered = apply_kinematics(models.saha3(), parse_kinematics("a2=0"))
    >>> arm.joints[1].dh.a, altered
    (0.0, (1,))
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..model import ModelError, Origin, Robot

__all__ = ["apply_kinematics", "describe_change", "parse_kinematics", "workspace"]

KINEMATIC_ROLES = ("a", "alpha", "b", "theta", "origin")


def parse_kinematics(text: str) -> tuple[tuple[str, float], ...]:
    """``NAME=VALUE[,NAME=VALUE...]``; a value may end in ``deg`` (degrees, else radians or
    metres).

    Example:
        >>> parse_kinematics("a2=0, alpha3=90deg")
        (('a2', 0.0), ('alpha3', 1.5707963267948966))
    """
    out = []
    for item in (part.strip() for part in str(text).split(",")):
        if not item:
            continue
        name, equals, value_text = item.partition("=")
        value_text = value_text.strip()
        degrees = value_text.lower().endswith("deg")
        try:
            value = float(value_text[:-3] if degrees else value_text)
        except ValueError:
            value = math.nan
        if not equals or not name.strip() or not math.isfinite(value):
            raise ModelError(f"expected NAME=VALUE (e.g. a2=0 or alpha3=90deg), got {item!r}", field="--kinematics")
        out.append((name.strip(), math.radians(value) if degrees else value))
    if not out:
        raise ModelError("expected NAME=VALUE (e.g. a2=0 or alpha3=90deg), got nothing", field="--kinematics")
    return tuple(out)


def describe_change(changes) -> str:
    """``a2 = 0, alpha3 = 90 deg`` (angles in degrees)."""
    parts = []
    for name, value in changes:
        angle = name.startswith(("alpha", "theta"))
        parts.append(f"{name} = {math.degrees(value):g} deg" if angle and value else f"{name} = {value:g}")
    return ", ".join(parts)


def apply_kinematics(robot: Robot, changes) -> tuple[Robot, tuple[int, ...]]:
    """The robot with each ``(name, value)`` set, and the 0-based links whose geometry changed."""
    from ..analysis.parameters import parameter_table

    table = parameter_table(robot)
    joints = list(robot.joints)
    altered = set()
    for name, value in changes:
        parameter = table.get(name)
        if parameter is None or parameter.role not in KINEMATIC_ROLES:
            names = [p for p, entry in table.items() if entry.role in KINEMATIC_ROLES]
            raise ModelError(
                f"{name!r} is no kinematic parameter of {robot.name}; use one of {', '.join(names)}",
                field="--kinematics",
            )
        k = parameter.joint
        joint = joints[k]
        if parameter.role == "origin":
            origin = joint.origin or Origin()
            xyz = list(origin.xyz)
            xyz[parameter.component] = float(value)
            joints[k] = replace(joint, origin=replace(origin, xyz=tuple(xyz)))
        else:
            joints[k] = replace(joint, dh=replace(joint.dh, **{parameter.role: float(value)}))
        link = k if robot.convention == "standard" else k - 1
        if link >= 0:
            altered.add(link)
    return robot.replace(joints=tuple(joints)), tuple(sorted(altered))


def workspace(robot: Robot, samples: int = 4000, seed: int = 3) -> dict:
    """Reach (m) and convex-hull volume (m^3, ``None`` if flat) of sampled tip positions.

    Example:
        >>> from dynsimp import models
        >>> round(workspace(models.planar2r())["reach"], 2)   # the two links stretched: 0.5 + 0.4 m
        0.9
    """
    from ..core.regressor import joint_frames
    from .requirements import sample_configurations

    Q = sample_configurations(robot, samples, np.random.default_rng(seed))
    _, o, _, L = joint_frames(robot, Q)
    tips = L[:, -1]
    reach = float(np.linalg.norm(tips - o[:, 0], axis=1).max())
    volume = None
    try:
        from scipy.spatial import ConvexHull, QhullError

        try:
            hull = ConvexHull(tips)
            if hull.volume > 1e-9 * max(reach, 1e-3) ** 3:
                volume = float(hull.volume)
        except (QhullError, ValueError):
            volume = None
    except ImportError:  # scipy is a dependency of the analysis extras only
        volume = None
    return {"reach": reach, "volume": volume}
