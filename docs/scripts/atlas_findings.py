"""Write the findings of an atlas database into docs/atlas.md (between the ``atlas3-findings``
markers): how many architectures admit each goal, the cheapest ones, the structural reasons.

    .venv/bin/python docs/scripts/atlas_findings.py atlas3.duckdb [--no-write]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))

from doc_sections import write_section  # noqa: E402

from dynsimp.atlas.store import Store  # noqa: E402


def findings(db: Path, top: int = 5) -> str:
    with Store(db, read_only=True) as store:
        con = store.con
        run = con.execute(
            "SELECT dof, joints, total, normalized, canonical, settings FROM runs ORDER BY started LIMIT 1"
        ).fetchone()
        dof, joints, total, normalized, canonical, settings = run
        settings = json.loads(settings)
        computed = con.execute("SELECT count(*) FROM architectures").fetchone()[0]
        wall = con.execute("SELECT sum(seconds), max(workers) FROM runs").fetchone()
        counts = con.execute(
            "SELECT goal, freedom, count(*) FILTER (WHERE feasible), count(*) FILTER (WHERE NOT feasible AND "
            "structural), count(*) FROM results GROUP BY ALL ORDER BY ALL"
        ).fetchall()
        failures = con.execute("SELECT count(*) FROM failures").fetchone()[0]
        lines = [
            f"## Findings: {dof} joints ({joints}), `{db.name}`",
            "",
            f"{total} architectures, {normalized} after step 1, {canonical} after step 2; {computed} computed "
            f"(goals {', '.join(settings['goals'])}; freedoms {', '.join(settings['freedoms'])}; "
            f"{settings['configurations']} verification states; reach {settings['reach']} m) in "
            f"{wall[0]:.0f} s on {wall[1]} local workers; {failures} failures.",
            "",
            "| goal | freedom | feasible | infeasible, structural | infeasible, convex certificate | of |",
            "|---|---|---:|---:|---:|---:|",
        ]
        for goal, freedom, ok, structural, n in counts:
            lines.append(f"| {goal} | {freedom} | {ok} | {structural} | {n - ok - structural} | {n} |")
        for goal, freedom, *_ in counts:
            best = con.execute(
                "SELECT code, added_mass, peak_torque_sum, inertia_ratio FROM results WHERE feasible AND goal = ? "
                "AND freedom = ? ORDER BY added_mass, peak_torque_sum, code LIMIT ?",
                [goal, freedom, top],
            ).fetchall()
            if best:
                ranked = ", ".join(f"`{c}` ({m:.3g}, {p:.3g})" for c, m, p, _ in best)
                lines += ["", f"Cheapest for **{goal}** by {freedom} (added kg, sum of peak torques): {ranked}."]
        reasons = con.execute(
            "SELECT split_part(reason, ':', 1) AS why, count(*) FROM results WHERE structural GROUP BY why "
            "ORDER BY count(*) DESC LIMIT 8"
        ).fetchall()
        if reasons:
            lines += ["", "Structural reasons found (first clause, how often):", ""]
            lines += [f"- {why} ({n})" for why, n in reasons]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("db", type=Path)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    text = findings(args.db)
    print(text)
    if not args.no_write:
        write_section("atlas3-findings", text, ROOT / "docs" / "atlas.md")


if __name__ == "__main__":
    main()
