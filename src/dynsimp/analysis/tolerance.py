"""The one tolerance that decides *zero / constant / varying*, shared by analysis and synthesis.

Real robot descriptions round their numbers, so exact arithmetic on them finds couplings nobody
can build or measure (a mass centre 1e-12 m off an axis, a rotation matrix that is orthogonal
only to 16 digits). Two documented rules turn the numbers of a model into exact ones and decide
which terms of a formula count:

* **Angles** (DH twists and offsets, URDF roll-pitch-yaw) within :data:`ANGLE_SNAP_TOLERANCE`
  radians of a multiple of ``pi/12`` (15 degrees) are taken as that exact multiple, so ``1.5708``,
  ``1.570796325`` and ``1.57079`` all become ``pi/2`` and their cosines and sines are exact
  (``0``, ``1``, ``sqrt(2)/2``, ``sqrt(3)/2``, ``(sqrt(6) +- sqrt(2))/4``). Other angles keep their
  cosine and sine as the exact rationals of the floats' shortest representations.
* **Every other number** is the exact rational of its shortest representation
  (``sympy.Rational(repr(x))``: ``0.425`` is ``17/40``, never ``0.42499999999999998...``).
* **Classification**: a term of an expanded element (a product of cosines and sines of joint
  angles and powers of prismatic displacements, times a coefficient) is *negligible* when its
  size is at most :data:`RELATIVE_TOLERANCE` times the element's scale (see :func:`negligible`).
  Negligible terms are dropped from the reported expression and from ``depends_on``, and their
  total size stays available as ``residual``.

The *size* of a term is ``|coefficient|`` times the reference magnitude of each factor: 1 for a
cosine or a sine, for a prismatic displacement the largest of ``|lower|``, ``|upper|`` of the
joint's limits (1 m when the limits are not given), and 1 for a symbolic parameter. The *scale*
of a GIM element ``i_ij`` is ``sqrt(S_ii S_jj)``, with ``S_ii`` the total size of the terms of the
diagonal element ``i_ii``; by Cauchy-Schwarz on the positive semidefinite GIM,
``|i_ij| <= sqrt(i_ii i_jj)``, so this is the natural unit of an element and it has the element's
physical unit. The scale of a gravity torque ``g_i`` is ``|g| sqrt(S_m S_ii)`` with ``S_m`` the
size of the composite mass beyond joint ``i``, which bounds ``|g_i|`` the same way.

Example:
    >>> negligible(1e-12, scale=2.0), negligible(1e-6, scale=2.0)
    (True, False)
"""

from __future__ import annotations

import math

#: Relative size (to the element's scale) at or below which a term counts as absent.
RELATIVE_TOLERANCE = 1e-9

#: Angles within this many radians of a multiple of :data:`ANGLE_SNAP_STEP` are taken as exact.
ANGLE_SNAP_TOLERANCE = 5e-5

#: The exact angles that rounded ones snap to: the multiples of 15 degrees.
ANGLE_SNAP_STEP = math.pi / 12

#: Reference magnitude (m) of a prismatic displacement whose joint has no limits.
DEFAULT_PRISMATIC_REFERENCE = 1.0


def negligible(size: float, scale: float, tolerance: float = RELATIVE_TOLERANCE) -> bool:
    """Whether a term of this ``size`` is absent for an element of this ``scale``.

    Example:
        >>> negligible(0.0, scale=0.0)
        True
    """
    return abs(size) <= tolerance * abs(scale)


def snapped_step(angle: float, tolerance: float = ANGLE_SNAP_TOLERANCE) -> int | None:
    """The ``k`` with ``|angle - k pi/12| <= tolerance``, or ``None`` when there is none.

    Example:
        >>> snapped_step(1.5708), snapped_step(3.14158), snapped_step(-1.8)
        (6, 12, None)
    """
    k = round(angle / ANGLE_SNAP_STEP)
    return int(k) if abs(angle - k * ANGLE_SNAP_STEP) <= tolerance else None
