"""The atlas database: DuckDB, one table per kind of row, written as each task finishes.

Tables (the schema is in ``docs/atlas.md``):

* ``runs``: one row per run (``run_id``, start and end times, the settings as JSON, the
  space's counts, workers, scheduler, tasks done and failed);
* ``architectures``: one row per computed architecture (``code`` the key, its DH table as
  JSON, mass, the analysis's varying elements, ...);
* ``results``: one row per architecture, goal and freedom (verdict, certificate, price, design);
* ``failures``: one row per task or goal that raised (its error and traceback); a task failure
  has ``goal`` ``NULL``.

One task's rows go in one transaction, so a run killed at any moment leaves whole tasks only,
and ``--resume`` computes the architectures that have no ``architectures`` row (a task that
failed is tried again).

Example:
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "a.duckdb"
    >>> with Store(path) as db:
    ...     db.done()
    set()
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

__all__ = ["SCHEMA", "TABLES", "Store"]

SCHEMA = {
    "runs": """
        run_id VARCHAR PRIMARY KEY, started TIMESTAMP, finished TIMESTAMP, settings VARCHAR,
        dof INTEGER, joints VARCHAR, total BIGINT, normalized BIGINT, canonical BIGINT,
        workers INTEGER, scheduler VARCHAR, tasks_done BIGINT, tasks_failed BIGINT, seconds DOUBLE""",
    "architectures": """
        code VARCHAR PRIMARY KEY, dof INTEGER, types VARCHAR, members INTEGER, dh VARCHAR, mass DOUBLE,
        length DOUBLE, varying VARCHAR, coriolis_vanishes BOOLEAN, diagonal BOOLEAN, run_id VARCHAR,
        seconds DOUBLE""",
    "results": """
        code VARCHAR, goal VARCHAR, freedom VARCHAR, feasible BOOLEAN, structural BOOLEAN, certified BOOLEAN,
        certificate VARCHAR, reason VARCHAR, added_mass DOUBLE, total_mass DOUBLE, inertia_min VARCHAR,
        inertia_max VARCHAR, inertia_ratio DOUBLE, peak_torque_before VARCHAR, peak_torque VARCHAR,
        peak_torque_sum DOUBLE, max_gim_spread DOUBLE, max_offdiagonal DOUBLE, max_gravity DOUBLE,
        configurations INTEGER, design VARCHAR, counterweights VARCHAR, run_id VARCHAR, seconds DOUBLE,
        PRIMARY KEY (code, goal, freedom)""",
    "failures": """
        code VARCHAR, goal VARCHAR, freedom VARCHAR, error VARCHAR, trace VARCHAR, run_id VARCHAR""",
}
TABLES = tuple(SCHEMA)
#: Columns that differ between two runs of the same atlas (a comparison ignores them).
TIMING_COLUMNS = ("run_id", "seconds", "started", "finished")


def _columns(table: str) -> list[str]:
    body = SCHEMA[table].split("PRIMARY KEY (")[0]
    parts = [p.split() for p in body.replace("\n", " ").split(",")]
    return [p[0] for p in parts if p]


class Store:
    """An atlas database file, opened for reading and writing (a context manager)."""

    def __init__(self, path, read_only: bool = False) -> None:
        import duckdb

        self.path = Path(path)
        self.con = duckdb.connect(str(self.path), read_only=read_only)
        if not read_only:
            for table, columns in SCHEMA.items():
                self.con.execute(f"CREATE TABLE IF NOT EXISTS {table} ({columns})")

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.con.close()

    # -- writing --------------------------------------------------------------------------------

    def _insert(self, table: str, rows: list[dict]) -> None:
        if not rows:
            return
        cols = _columns(table)
        marks = ", ".join("?" for _ in cols)
        self.con.executemany(
            f"INSERT OR REPLACE INTO {table} ({', '.join(cols)}) VALUES ({marks})"
            if table in ("architectures", "results", "runs")
            else f"INSERT INTO {table} ({', '.join(cols)}) VALUES ({marks})",
            [[row.get(c) for c in cols] for row in rows],
        )

    def write_task(self, output: dict, members: int) -> None:
        """One task's rows, in one transaction."""
        self.con.execute("BEGIN TRANSACTION")
        try:
            self._insert("architectures", [{**output["architecture"], "members": members}])
            self._insert("results", output["results"])
            self._insert("failures", output["failures"])
            self.con.execute("COMMIT")
        except BaseException:
            self.con.execute("ROLLBACK")
            raise

    def write_failure(self, row: dict) -> None:
        self._insert("failures", [row])

    def write_run(self, row: dict) -> None:
        self._insert("runs", [row])

    # -- reading --------------------------------------------------------------------------------

    def done(self) -> set[str]:
        """Codes of the architectures already computed."""
        return {r[0] for r in self.con.execute("SELECT code FROM architectures").fetchall()}

    def settings(self) -> dict | None:
        """The settings of the first run (a resumed run must use the same)."""
        row = self.con.execute("SELECT settings FROM runs ORDER BY started LIMIT 1").fetchone()
        return None if row is None else json.loads(row[0])

    def rows(self, table: str, ignore=TIMING_COLUMNS) -> list[tuple]:
        """Every row of ``table`` without the ``ignore`` columns, sorted (for comparisons)."""
        cols = [c for c in _columns(table) if c not in ignore]
        return sorted(self.con.execute(f"SELECT {', '.join(cols)} FROM {table}").fetchall(), key=repr)

    def export_parquet(self, directory) -> list[Path]:
        """Write each table to ``directory/<table>.parquet`` (each file atomically)."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        written = []
        for table in TABLES:
            final = directory / f"{table}.parquet"
            fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{table}.", suffix=".parquet")
            os.close(fd)
            try:
                quoted = tmp.replace("'", "''")
                self.con.execute(f"COPY {table} TO '{quoted}' (FORMAT PARQUET)")
                os.replace(tmp, final)
            finally:
                if os.path.exists(tmp):
                    os.remove(tmp)
            written.append(final)
        return written
