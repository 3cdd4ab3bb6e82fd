"""Reading an atlas database: the ranked feasible results and the counts per goal.

Example:
    >>> import tempfile, pathlib
    >>> from dynsimp.atlas.store import Store
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "empty.duckdb"
    >>> Store(path).close()
    >>> ranked(str(path), "decoupled", None, 5), counts(str(path))
    ([], [])
"""

from __future__ import annotations

import json

__all__ = ["counts", "ranked"]


def ranked(db: str, goal: str | None, freedom: str | None, top: int) -> list[dict]:
    """The feasible results (of ``goal``/``freedom`` when given), cheapest first: least added mass,
    then the smallest sum of the peak torques on the reference motion."""
    from pathlib import Path

    from .store import Store

    if not Path(db).exists():
        raise FileNotFoundError(f"{db}: no such atlas database")
    where, params = ["r.feasible"], []
    if goal:
        where.append("r.goal = ?")
        params.append(goal)
    if freedom:
        where.append("r.freedom = ?")
        params.append(freedom)
    with Store(db, read_only=True) as store:
        cursor = store.con.execute(
            "SELECT r.code, r.goal, r.freedom, r.added_mass, r.total_mass, r.inertia_ratio, r.peak_torque_sum, "
            "r.peak_torque, r.certificate, a.dh, a.mass, a.members FROM results r JOIN architectures a USING (code) "
            f"WHERE {' AND '.join(where)} ORDER BY r.added_mass, r.peak_torque_sum, r.code, r.goal, r.freedom "
            "LIMIT ?",
            [*params, top],
        )
        names = [d[0] for d in cursor.description]
        rows = [dict(zip(names, row, strict=True)) for row in cursor.fetchall()]
    for row in rows:
        row["dh"] = json.loads(row["dh"])
        row["peak_torque"] = json.loads(row["peak_torque"])
    return rows


def counts(db: str) -> list[dict]:
    """Per goal and freedom: how many architectures were computed and how many admit it."""
    from .store import Store

    with Store(db, read_only=True) as store:
        rows = store.con.execute(
            "SELECT goal, freedom, count(*), count(*) FILTER (WHERE feasible) FROM results "
            "GROUP BY goal, freedom ORDER BY goal, freedom"
        ).fetchall()
    return [{"goal": g, "freedom": f, "architectures": n, "feasible": k} for g, f, n, k in rows]
