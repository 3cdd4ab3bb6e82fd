"""Loop closures ("cut joints"), their equations, Jacobian and Jacobian rate.

A loop closes the spanning tree between a point of ``link_a`` and a point of ``link_b``; either
end may be the fixed base (its name, the tree's ``base_link``, or ``base``), as a four-bar drawn
with its ground pivots is:

* ``point``: the two points coincide, ``p_a(q) - p_b(q) = 0`` (3 equations);
* ``revolute``: they coincide and the closing joint's axis, ``u`` in ``link_a``'s frame, stays
  the same line in both links: with ``v_1, v_2`` perpendicular to ``u`` in ``link_a`` and ``w_b``
  the axis fixed in ``link_b`` (its direction there at the reference configuration),
  ``L (R_a v_i) . (R_b w_b) = 0`` (2 more equations, scaled by the arm's length ``L`` so that
  every row is in metres).

For a point ``p`` on link ``b`` the Jacobian column of joint ``j`` on its path is ``e_j x (p -
o_j)`` (revolute) or ``e_j`` (prismatic); for the axis rows it is ``(R_a v_i x R_b w_b) . (e_j^a
- e_j^b)`` (the relative angular velocity of the links). The rate ``dJ/dt`` along a velocity
``qd`` follows from ``de_j/dt = w_parent(j) x e_j`` and is what the reduced Coriolis terms need.

Example:
    >>> Loop("L1", "point", "coupler", (0.3, 0, 0), "forearm", (-0.1, 0, 0)).rows
    3
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..model import ModelError
from .tree import Kinematics, Tree

LoopType = Literal["revolute", "point"]


@dataclass(frozen=True)
class Loop:
    """One loop closure: ``point_a`` on ``link_a`` meets ``point_b`` on ``link_b`` (each in its
    link's frame); a ``revolute`` closure also keeps ``axis`` (in ``link_a``'s frame) common."""

    name: str
    type: LoopType
    link_a: str
    point_a: tuple[float, float, float]
    link_b: str
    point_b: tuple[float, float, float]
    axis: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        where = f"loop {self.name}"
        if self.type not in ("revolute", "point"):
            raise ModelError(f"{where}: unknown type {self.type!r}; use revolute or point", field="type")
        if self.type == "revolute":
            if self.axis is None:
                raise ModelError(f"{where}: a revolute closure needs the axis (in link_a's frame)", field="axis")
            a = np.asarray(self.axis, dtype=float)
            if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) < 1e-12:
                raise ModelError(f"{where}: axis {self.axis} is not a direction", field="axis")
        for fld in ("point_a", "point_b"):
            v = np.asarray(getattr(self, fld), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ModelError(f"{where}: expected 3 finite numbers", field=fld)

    @property
    def rows(self) -> int:
        """Number of closure equations."""
        return 5 if self.type == "revolute" else 3


def _perpendiculars(axis) -> tuple[np.ndarray, np.ndarray]:
    u = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    helper = np.eye(3)[int(np.argmin(np.abs(u)))]
    v1 = np.cross(u, helper)
    v1 /= np.linalg.norm(v1)
    return v1, np.cross(u, v1)


class Closure:
    """The closure equations of a set of loops on a tree, evaluated in batches.

    ``axis_b`` fixes, per revolute loop, the closing axis in ``link_b``'s frame (taken from the
    reference configuration); ``length`` scales the axis rows to metres.
    """

    def __init__(self, tree: Tree, loops: tuple[Loop, ...], reference: np.ndarray, length: float) -> None:
        self.tree, self.loops, self.length = tree, loops, float(length)
        names = tree.link_names
        self.link_index = []
        for loop in loops:
            pair = []
            for fld in ("link_a", "link_b"):
                link = getattr(loop, fld)
                index = tree.link_index(link)
                if index is None:
                    raise ModelError(
                        f"loop {loop.name}: no link named {link!r} in the tree (links: {', '.join(names)}; "
                        f"the fixed base: {tree.base_link})",
                        field=fld,
                    )
                pair.append(index)
            if pair[0] < 0 and pair[1] < 0:
                raise ModelError(f"loop {loop.name}: both ends are on the fixed base", field="link_b")
            self.link_index.append(tuple(pair))
        # per loop: the link both branches leave from (deepest common ancestor, -1 the base); the
        # loop's point rows are expressed in its frame for tests that must not depend on where
        # the loop stands
        self.roots = []
        for a, b in self.link_index:
            common = np.flatnonzero(tree.path(a) & tree.path(b))
            self.roots.append(int(common[-1]) if common.size else -1)
        self.rows = sum(loop.rows for loop in loops)
        kin = tree.kinematics(np.asarray(reference, dtype=float)[None, :])
        self.frames = []  # per revolute loop: (v1, v2) in link_a, axis in link_b
        for loop, (a, b) in zip(loops, self.link_index, strict=True):
            if loop.type == "revolute":
                v1, v2 = _perpendiculars(loop.axis)
                u = np.asarray(loop.axis, dtype=float) / np.linalg.norm(loop.axis)
                world = kin.direction(a, u)[0]
                self.frames.append((v1, v2, kin.pose(b)[0, :3, :3].T @ world))
            else:
                self.frames.append(None)

    # -----------------------------------------------------------------------------------------

    def _columns(self, kin: Kinematics, link: int, p: np.ndarray) -> np.ndarray:
        """Point Jacobian ``(N, 3, n)`` of world point ``p`` ``(N, 3)`` fixed to ``link``."""
        tree = self.tree
        rev = tree.revolute
        cols = np.where(rev[None, None, :], np.cross(kin.axes, p[:, None, :] - kin.points).transpose(0, 2, 1),
                        kin.axes.transpose(0, 2, 1))
        return cols * tree.path(link)[None, None, :]

    def _axis_columns(self, kin: Kinematics, link: int) -> np.ndarray:
        """``(N, 3, n)``: ``e_j`` for the revolute joints on the path to ``link``."""
        mask = self.tree.path(link) & self.tree.revolute
        return kin.axes.transpose(0, 2, 1) * mask[None, None, :]

    def residual(self, Q, kin: Kinematics | None = None) -> np.ndarray:
        """Closure equations ``(N, m)`` (metres); zero where every loop is closed."""
        kin = kin or self.tree.kinematics(Q)
        out = []
        for loop, (a, b), frame in zip(self.loops, self.link_index, self.frames, strict=True):
            out.append(kin.point(a, loop.point_a) - kin.point(b, loop.point_b))
            if frame is not None:
                v1, v2, wb = frame
                axis_b = kin.direction(b, wb)
                rows = [np.einsum("nc,nc->n", kin.direction(a, v), axis_b) for v in (v1, v2)]
                out.append(self.length * np.stack(rows, 1))
        return np.concatenate(out, axis=1)

    def jacobian(self, Q, kin: Kinematics | None = None) -> np.ndarray:
        """``d residual / d q``, ``(N, m, n)``."""
        kin = kin or self.tree.kinematics(Q)
        out = []
        for loop, (a, b), frame in zip(self.loops, self.link_index, self.frames, strict=True):
            pa, pb = kin.point(a, loop.point_a), kin.point(b, loop.point_b)
            out.append(self._columns(kin, a, pa) - self._columns(kin, b, pb))
            if frame is not None:
                v1, v2, wb = frame
                axis_b = kin.direction(b, wb)
                E = self._axis_columns(kin, a) - self._axis_columns(kin, b)
                for v in (v1, v2):
                    s = np.cross(kin.direction(a, v), axis_b)
                    out.append(self.length * np.einsum("nc,ncj->nj", s, E)[:, None, :])
        return np.concatenate(out, axis=1)

    def in_loop_frames(self, J: np.ndarray, kin: Kinematics) -> np.ndarray:
        """Closure rows ``(N, m, k)`` with each loop's point rows turned into its root link's frame.

        The point rows are world vectors (the points' relative velocity), so a rigid motion of a
        loop (its root link turning, e.g. a yawing column) turns them; in the root's frame they
        do not change. The axis rows are dot products, already invariant.
        """
        out = np.array(J, dtype=float, copy=True)
        offset = 0
        for loop, root in zip(self.loops, self.roots, strict=True):
            R = kin.pose(root)[:, :3, :3]
            out[:, offset : offset + 3] = np.einsum("nca,ncj->naj", R, J[:, offset : offset + 3])
            offset += loop.rows
        return out

    def jacobian_rate(self, Q, Qd, kin: Kinematics | None = None) -> np.ndarray:
        """``dJ/dt`` ``(N, m, n)`` along joint velocities ``Qd`` ``(N, n)``."""
        tree = self.tree
        kin = kin or tree.kinematics(Q)
        Qd = np.atleast_2d(np.asarray(Qd, dtype=float))
        A, rev = tree.ancestors, tree.revolute
        # angular velocity of each link, and of each joint's parent link
        spin = kin.axes * (Qd * rev)[:, :, None]  # (N, n, 3): e_j qd_j of the revolute joints
        omega = np.einsum("jk,njc->nkc", A.astype(float), spin)
        omega_parent = omega - spin

        def spin_of(link: int) -> np.ndarray:  # the base does not turn
            return omega[:, link] if link >= 0 else np.zeros_like(omega[:, 0])
        axis_rate = np.cross(omega_parent, kin.axes)  # de_j/dt, (N, n, 3)

        def point_rate(link: int, p: np.ndarray) -> np.ndarray:
            cols = self._columns(kin, link, p)  # (N, 3, n)
            on_path = tree.path(link)
            # u_j = sum over joints i from j to the link of col_i qd_i: velocity of p relative to parent(j)
            distal = (A & on_path[None, :]).astype(float)  # [j, i]: j ancestor-or-equal of i, i on the path
            u = np.einsum("ji,nci->ncj", distal, cols * Qd[:, None, :])
            # d(e_j x r)/dt with dr/dt = w_parent x r + u_j: the column turns with the parent
            # link (Jacobi identity) and gains e_j x u_j; a prismatic column only turns
            turned = np.cross(omega_parent, cols.transpose(0, 2, 1))
            rate = np.where(rev[None, :, None], turned + np.cross(kin.axes, u.transpose(0, 2, 1)), turned)
            return rate.transpose(0, 2, 1) * on_path[None, None, :]

        def axis_cols_rate(link: int) -> np.ndarray:
            mask = tree.path(link) & rev
            return axis_rate.transpose(0, 2, 1) * mask[None, None, :]

        out = []
        for loop, (a, b), frame in zip(self.loops, self.link_index, self.frames, strict=True):
            pa, pb = kin.point(a, loop.point_a), kin.point(b, loop.point_b)
            out.append(point_rate(a, pa) - point_rate(b, pb))
            if frame is not None:
                v1, v2, wb = frame
                wb_world = kin.direction(b, wb)
                wb_rate = np.cross(spin_of(b), wb_world)
                E = self._axis_columns(kin, a) - self._axis_columns(kin, b)
                E_rate = axis_cols_rate(a) - axis_cols_rate(b)
                for v in (v1, v2):
                    wa = kin.direction(a, v)
                    wa_rate = np.cross(spin_of(a), wa)
                    s = np.cross(wa, wb_world)
                    s_rate = np.cross(wa_rate, wb_world) + np.cross(wa, wb_rate)
                    row = np.einsum("nc,ncj->nj", s_rate, E) + np.einsum("nc,ncj->nj", s, E_rate)
                    out.append(self.length * row[:, None, :])
        return np.concatenate(out, axis=1)
