"""The space of arm architectures and the removal of equivalent ones.

An *architecture* of ``n`` joints gives, for each joint ``k`` (standard DH,
``frame_{k+1} = frame_k Rz(theta_k) Tz(b_k) Tx(a_k) Rx(alpha_k)``, ``theta_k = 0``): its type
(revolute ``R`` or prismatic ``P``), its twist ``alpha_k`` in {0, +90°, -90°}, and whether its
length ``a_k`` and its offset ``b_k`` are zero or not (``LENGTH`` levels; level ``i > 0`` is the
``i``-th of the non-zero lengths). That is ``(2 * 3 * L * L)^n`` architectures with ``L`` length
levels: 13,824 for 3 joints and 331,776 for 4 with one non-zero length.

Two architectures are *equivalent* when they are the same physical arm (same joint axes, same
links, same gravity direction) described differently: the dynamics of one is that of the other
with some joint variables negated or shifted by a constant. They are removed in two steps.

1. **Parameters that change nothing** are set to zero:

   * the first joint's offset ``b_1``: it only lifts the whole arm along the vertical first axis
     (a column on the base, which does not move);
   * a prismatic joint's offset ``b_k``: it only shifts that joint's variable (the atlas places
     each stroke symmetrically about the joint's point);
   * the last twist ``alpha_n``: it only turns the last link's frame, not the link.

2. **Sign conventions and mirror images** (each move maps an architecture to an equivalent one):

   * *mirror*: every twist negated (reflection of the arm in a vertical plane; revolute
     variables change sign, gravity is unchanged);
   * *joint axis reversed* (``Z_k``, ``k >= 2``): turning frame ``k`` half a turn about its
     ``x`` axis negates ``alpha_{k-1}``, ``alpha_k`` (both must be ±90°), ``b_k`` (must be
     zero, or joint ``k`` prismatic) and the variable ``q_k``;
   * *common normal reversed* (``X_k``, ``k >= 2``): turning frame ``k`` half a turn about its
     ``z`` axis negates ``a_{k-1}`` (must be zero) and ``alpha_{k-1}``, and shifts ``theta_{k-1}``
     and ``theta_k`` by half a turn (absorbed by revolute variables; joint ``k - 1`` may also be a
     prismatic first joint, whose half turn turns the whole arm about the vertical).

   The **canonical form** of an architecture is the smallest member of its class under these
   moves, ordered by :meth:`Architecture.key` (per joint: ``R < P``, twist ``0 < +90 < -90``,
   length level, offset level), after step 1.

Flipping the first axis is *not* an equivalence (it turns the arm upside down against gravity),
and nothing else is merged: different link lengths, offsets or joint types are different arms.

Example:
    >>> space = enumerate_space(2)
    >>> space.total, len(space.canonical)
    (576, 48)
    >>> Architecture.parse("R+a P0").canonical().code
    'R+a P0'
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

__all__ = ["TWISTS", "Architecture", "JointSpec", "Space", "enumerate_space"]

#: Twist codes: 0°, +90°, -90° (the order is the canonical order).
TWISTS = (0, 90, -90)
_TWIST_CHAR = {0: "0", 90: "+", -90: "-"}
_CHAR_TWIST = {v: k for k, v in _TWIST_CHAR.items()}
_LEVEL_CHAR = "abcdefghij"


@dataclass(frozen=True, order=True)
class JointSpec:
    """One joint of an architecture: ``type`` ``"R"``/``"P"``, ``twist`` in degrees
    (0, 90, -90), and the levels of its length ``a`` and offset ``b`` (0: zero, ``i``: the
    ``i``-th non-zero length)."""

    type: str
    twist: int
    a: int = 0
    b: int = 0

    def key(self) -> tuple[int, int, int, int]:
        return ("RP".index(self.type), TWISTS.index(self.twist), self.a, self.b)

    @property
    def code(self) -> str:
        """E.g. ``R+a`` (revolute, +90°, non-zero length, zero offset) or ``P0d``; a second
        length level is written ``a2``/``d2``."""
        text = self.type + _TWIST_CHAR[self.twist]
        for letter, level in (("a", self.a), ("d", self.b)):
            if level:
                text += letter + ("" if level == 1 else str(level))
        return text


@dataclass(frozen=True)
class Architecture:
    """A tuple of :class:`JointSpec`; ``code`` is its text form, e.g. ``"R0 R+a P0"``.

    Example:
        >>> arch = Architecture.parse("R0d R-a")
        >>> arch.normalized().code      # b_1 and the last twist change nothing
        'R0 R0a'
    """

    joints: tuple[JointSpec, ...]

    @property
    def dof(self) -> int:
        return len(self.joints)

    @property
    def code(self) -> str:
        return " ".join(j.code for j in self.joints)

    def key(self) -> tuple:
        return tuple(j.key() for j in self.joints)

    @staticmethod
    def parse(code: str) -> Architecture:
        """The architecture of a :attr:`code` (raises ``ValueError`` on bad text)."""
        joints = []
        for part in code.split():
            if len(part) < 2 or part[0] not in "RP" or part[1] not in _CHAR_TWIST:
                raise ValueError(f"bad joint code {part!r} (e.g. R0, R+a, P-d, R0ad)")
            levels, rest = {"a": 0, "d": 0}, part[2:]
            while rest:
                letter, rest = rest[0], rest[1:]
                digits = ""
                while rest and rest[0].isdigit():
                    digits, rest = digits + rest[0], rest[1:]
                if letter not in levels:
                    raise ValueError(f"bad joint code {part!r}: {letter!r} is not a or d")
                levels[letter] = int(digits or 1)
            joints.append(JointSpec(part[0], _CHAR_TWIST[part[1]], levels["a"], levels["d"]))
        if not joints:
            raise ValueError("an empty architecture")
        return Architecture(tuple(joints))

    # -- equivalences ---------------------------------------------------------------------------

    def normalized(self) -> Architecture:
        """Step 1 of the module docstring: ``b_1``, prismatic offsets and ``alpha_n`` set to zero."""
        joints = list(self.joints)
        for k, j in enumerate(joints):
            if k == 0 or j.type == "P":
                joints[k] = replace(joints[k], b=0)
        joints[-1] = replace(joints[-1], twist=0)
        return Architecture(tuple(joints))

    def moves(self) -> list[Architecture]:
        """The architectures one sign-convention move away (step 2; each move is its own inverse)."""
        js, n, out = self.joints, self.dof, []
        out.append(Architecture(tuple(replace(j, twist=-j.twist) for j in js)))  # mirror
        for k in range(1, n):  # frame k+1 in 1-based terms sits between joints k and k+1
            before, here = js[k - 1], js[k]
            last = k == n - 1
            if before.twist and (here.twist or last) and here.b == 0:  # Z: reverse joint k+1's axis
                flipped = list(js)
                flipped[k - 1] = replace(before, twist=-before.twist)
                flipped[k] = replace(here, twist=-here.twist)
                out.append(Architecture(tuple(flipped)))
            if before.a == 0 and (before.type == "R" or k == 1) and here.type == "R":  # X: reverse the normal
                flipped = list(js)
                flipped[k - 1] = replace(before, twist=-before.twist)
                out.append(Architecture(tuple(flipped)))
        return [m.normalized() for m in out]

    def orbit(self) -> list[Architecture]:
        """Every architecture equivalent to this one, normalized (breadth first over the moves)."""
        start = self.normalized()
        seen, queue = {start.key(): start}, [start]
        while queue:
            for nxt in queue.pop().moves():
                if nxt.key() not in seen:
                    seen[nxt.key()] = nxt
                    queue.append(nxt)
        return sorted(seen.values(), key=Architecture.key)

    def canonical(self) -> Architecture:
        """The canonical form: the smallest member of the class (see the module docstring)."""
        return self.orbit()[0]


@dataclass(frozen=True)
class Space:
    """What :func:`enumerate_space` found: ``total`` architectures before removal,
    ``canonical`` ones after (sorted), ``normalized`` after step 1 only, and per canonical
    code the number of architectures it stands for (``members``)."""

    dof: int
    levels: int
    total: int
    normalized: int
    canonical: tuple[Architecture, ...]
    members: dict[str, int]


def all_architectures(dof: int, levels: int = 1, joints: str = "RP"):
    """Every architecture of ``dof`` joints with ``levels`` non-zero lengths, types from ``joints``."""
    per_joint = [
        JointSpec(t, tw, a, b)
        for t in joints
        for tw in TWISTS
        for a in range(levels + 1)
        for b in range(levels + 1)
    ]
    for combo in itertools.product(per_joint, repeat=dof):
        yield Architecture(combo)


def enumerate_space(dof: int, levels: int = 1, joints: str = "RP") -> Space:
    """Enumerate the space and keep one architecture per equivalence class.

    Example:
        >>> s = enumerate_space(3)
        >>> s.total, s.normalized, len(s.canonical)
        (13824, 1296, 600)
    """
    if dof < 1:
        raise ValueError("an architecture needs at least one joint")
    if not joints or set(joints) - set("RP"):
        raise ValueError(f"joint types must be R and/or P, got {joints!r}")
    total, normalized, members = 0, set(), {}
    canon_of: dict[tuple, Architecture] = {}
    for arch in all_architectures(dof, levels, joints):
        total += 1
        norm = arch.normalized()
        nk = norm.key()
        if nk not in canon_of:
            orbit = norm.orbit()
            for member in orbit:
                canon_of[member.key()] = orbit[0]
        normalized.add(nk)
        code = canon_of[nk].code
        members[code] = members.get(code, 0) + 1
    canonical = tuple(sorted({a.key(): a for a in canon_of.values()}.values(), key=Architecture.key))
    return Space(dof, levels, total, len(normalized), canonical, members)
