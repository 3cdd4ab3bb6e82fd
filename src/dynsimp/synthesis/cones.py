"""A conic program written row by row and handed to Clarabel directly, without cvxpy's modelling:
the design programs of :mod:`dynsimp.synthesis.conic` and the counterweight box fit of
:mod:`dynsimp.synthesis.boxfit` are built on it.

Each constraint is an affine map of the variables ``z`` into a cone, ``s = G z + g``: zero,
nonnegative, second-order, Clarabel's power cone, or a symmetric matrix positive semidefinite
(any size, in Clarabel's triangle: the upper triangle by columns, the off-diagonal entries times
``sqrt(2)``). The objective is Clarabel's ``1/2 z'Pz + q'z``.

Example:
    >>> import numpy as np
    >>> program = ConicProgram(2)                                  # least x + y with [[x, 1], [1, y]] >= 0
    >>> program.psd(np.stack([np.diag([1.0, 0.0]), np.diag([0.0, 1.0])], axis=-1), np.array([[0.0, 1], [1, 0]]))
    >>> answer = program.solve(np.zeros((2, 2)), np.ones(2))
    >>> status(answer), np.round(answer.x, 6).tolist()              # x y >= 1: x = y = 1
    ('optimal', [1.0, 1.0])
"""

from __future__ import annotations

import numpy as np

__all__ = ["TOLERANCES", "ConicProgram", "status"]

#: The tolerances Clarabel is given (as ``program._solve`` gives them through cvxpy).
TOLERANCES = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12, "tol_ktratio": 1e-10}


def _triangle(size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows, columns and scales of a symmetric ``size x size`` matrix in Clarabel's PSD triangle."""
    upper = [(i, j) for j in range(size) for i in range(j + 1)]
    rows = np.array([i for i, _ in upper])
    cols = np.array([j for _, j in upper])
    return rows, cols, np.where(rows == cols, 1.0, np.sqrt(2.0))


class ConicProgram:
    """Affine rows over the variable vector ``z``, grouped by cone (Clarabel: ``A z + s = b``)."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.blocks: list[tuple[np.ndarray, np.ndarray, str, float]] = []  # (G, g, cone, its parameter)

    def add(self, G: np.ndarray, g: np.ndarray, cone: str, parameter: float = 0.0) -> None:
        """``G z + g`` in the cone ``cone`` (``zero``, ``nonneg``, ``soc``, ``power`` with its
        exponent ``parameter``, ``psd`` with the matrix size)."""
        self.blocks.append((np.atleast_2d(G), np.atleast_1d(np.asarray(g, dtype=float)), cone, parameter))

    def zero(self, G, g) -> None:
        """``G z + g = 0``."""
        self.add(G, g, "zero")

    def nonnegative(self, G, g) -> None:
        """``G z + g >= 0``."""
        self.add(G, g, "nonneg")

    def psd(self, M: np.ndarray, M0: np.ndarray) -> None:
        """``M0 + sum_i z_i M[:, :, i]`` positive semidefinite (``M0`` and every ``M[:, :, i]``
        symmetric, of one size)."""
        size = M0.shape[0]
        if size == 1:  # (a 1 x 1 matrix: a nonnegative number)
            self.nonnegative(M[0, 0][None, :], M0[0])
            return
        rows, cols, scale = _triangle(size)
        self.add(M[rows, cols, :] * scale[:, None], M0[rows, cols] * scale, "psd", size)

    def solve(self, P: np.ndarray, q: np.ndarray, extra: list | tuple = (), tolerances: dict | None = None):
        """Clarabel's solution of ``min 1/2 z'Pz + q'z`` over these cones and the blocks ``extra``
        (of another ``ConicProgram`` of the same variables, for this solve only), to
        ``tolerances`` (Clarabel's settings; :data:`TOLERANCES` when not given)."""
        import clarabel
        from scipy import sparse

        make = {
            "zero": lambda rows, _: clarabel.ZeroConeT(rows),
            "nonneg": lambda rows, _: clarabel.NonnegativeConeT(rows),
            "psd": lambda rows, size: clarabel.PSDTriangleConeT(int(size)),
            "soc": lambda rows, _: clarabel.SecondOrderConeT(rows),
            "power": lambda rows, alpha: clarabel.PowerConeT(alpha),
        }
        blocks = [*self.blocks, *extra]
        cones = [make[kind](len(G), parameter) for G, _, kind, parameter in blocks]
        # s = G z + g = b - A z
        A = sparse.csc_matrix(-np.vstack([G for G, _, _, _ in blocks]))
        b = np.concatenate([g for _, g, _, _ in blocks])
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        for name, value in (TOLERANCES if tolerances is None else tolerances).items():
            setattr(settings, name, value)
        solver = clarabel.DefaultSolver(sparse.triu(sparse.csc_matrix(P), format="csc"), q, A, b, cones, settings)
        return solver.solve()


def status(solution) -> str | None:
    """cvxpy's name for Clarabel's outcome; ``None`` for one that cvxpy would treat otherwise
    (an error, a limit)."""
    import clarabel

    names = {
        clarabel.SolverStatus.Solved: "optimal",
        clarabel.SolverStatus.AlmostSolved: "optimal_inaccurate",
        clarabel.SolverStatus.PrimalInfeasible: "infeasible",
        clarabel.SolverStatus.AlmostPrimalInfeasible: "infeasible_inaccurate",
    }
    return names.get(solution.status)
