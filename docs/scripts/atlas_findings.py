"""Write the findings of atlas databases into docs/atlas.md (between the ``atlas2-findings`` and
``atlas3-findings`` markers): how many architectures admit each goal, the cheapest ones, the
structural reasons, and the classes derived in docs/atlas.md, each asserted on the database.

    .venv/bin/python docs/scripts/atlas_findings.py --dof2 atlas2.duckdb --dof3 atlas3.duckdb [--no-write]

Asserted (a failed assertion stops the script before anything is written):

* every infeasible result has a certificate and a reason, every feasible one was verified on the
  run's number of states, and no task failed;
* 2 joints, default limits: every feasible design is the arm as built (nothing that needs a
  design gets one inside the default limits); 3 joints: likewise (redistribution, and counterweights
  each a whole box inside its envelope), and no arm
  is both decoupled and balanced (each by a structural certificate);
* 3 joints: no all-revolute arm decouples, each by a structural certificate; an all-revolute arm
  with ``alpha_1`` and ``alpha_2`` both +-90 deg is never invariant, by a structural certificate;
  an all-revolute arm with a zero among them is never ruled out by the kinematics for invariance.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))

from doc_sections import write_section  # noqa: E402

from dynsimp.atlas.space import Architecture  # noqa: E402
from dynsimp.atlas.store import Store  # noqa: E402
from dynsimp.atlas.task import Settings, build_robot  # noqa: E402


def _rows(con, sql: str, params=()) -> list[dict]:
    cur = con.execute(sql, list(params))
    names = [d[0] for d in cur.description]
    return [dict(zip(names, r, strict=True)) for r in cur.fetchall()]


def _settings(raw: dict) -> Settings:
    raw = {**raw, "lengths": tuple(raw["lengths"]), "goals": tuple(raw["goals"]), "freedoms": tuple(raw["freedoms"])}
    return Settings(**raw)


def _common_checks(con, settings: dict) -> None:
    for r in _rows(con, "SELECT * FROM results"):
        if r["feasible"]:
            assert r["configurations"] == settings["configurations"], r["code"]
        else:
            assert r["certificate"] and r["reason"], (r["code"], r["goal"], r["freedom"])
    assert con.execute("SELECT count(*) FROM failures").fetchone()[0] == 0


def _unchanged(row: dict, settings: Settings) -> bool:
    robot = build_robot(Architecture.parse(row["code"]), settings)
    design = json.loads(row["design"])
    return all(
        abs(d["mass"] - lk.inertial.mass) <= 1e-12 * lk.inertial.mass
        and max(abs(a - b) for a, b in zip(d["com"] + d["inertia"], [*lk.inertial.com, *lk.inertial.inertia],
                                           strict=True)) <= 1e-12
        for d, lk in zip(design, robot.links, strict=True)
    )


def _limit_binds(reason: str) -> bool:
    """Whether a verdict's reason says a limit binds: appended to another reason ("the limit keep
    binds"), or the whole reason when every requirement holds alone ("no design meets the goal
    within the structure kept (--keep): ... has a design without it (solved again)")."""
    return "bind" in reason or "has a design without" in reason


def _twists(code: str) -> tuple[int, ...]:
    return tuple(j.twist for j in Architecture.parse(code).joints)


def _header(con, db: Path) -> tuple[list[str], dict]:
    run = con.execute(
        "SELECT dof, joints, total, normalized, canonical, settings FROM runs ORDER BY started LIMIT 1"
    ).fetchone()
    dof, joints, total, normalized, canonical, settings = run
    settings = json.loads(settings)
    computed = con.execute("SELECT count(*) FROM architectures").fetchone()[0]
    assert computed == canonical, f"{db}: {computed} of {canonical} architectures computed (resume it)"
    cpu = con.execute("SELECT sum(seconds) FROM architectures").fetchone()[0]
    failures = con.execute("SELECT count(*) FROM failures").fetchone()[0]
    lines = [
        f"## Findings: {dof} joints ({joints}), `{db.name}`",
        "",
        f"{total} architectures, {normalized} after step 1, {canonical} after step 2, all computed (goals "
        f"{', '.join(settings['goals'])}; freedoms {', '.join(settings['freedoms'])}; keep {settings['keep']}; "
        f"{settings['configurations']} verification states; reach {settings['reach']} m); "
        f"{cpu:.0f} s of task time in all; {failures} failures.",
        "",
        "| goal | freedom | feasible | of which already as built | infeasible, structural | "
        "infeasible, only the envelopes | infeasible, a limit binds | infeasible, the convex program | of |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    typed = _settings(settings)
    for (goal, freedom), rows in _grouped(con).items():
        ok = [r for r in rows if r["feasible"]]
        already = sum(_unchanged(r, typed) for r in ok)
        structural = sum(1 for r in rows if not r["feasible"] and r["structural"])
        envelopes = sum(1 for r in rows if not r["feasible"] and not r["structural"] and
                        r["reason"].startswith("the goal needs mass outside the envelopes"))
        limits = sum(1 for r in rows if not r["feasible"] and not r["structural"] and _limit_binds(r["reason"]) and
                     not r["reason"].startswith("the goal needs mass outside the envelopes"))
        other = len(rows) - len(ok) - structural - envelopes - limits
        lines.append(f"| {goal} | {freedom} | {len(ok)} | {already} | {structural} | {envelopes} | {limits} | "
                     f"{other} | {len(rows)} |")
    return lines, settings


def _grouped(con) -> dict:
    out: dict = {}
    for r in _rows(con, "SELECT * FROM results ORDER BY goal, freedom, code"):
        out.setdefault((r["goal"], r["freedom"]), []).append(r)
    return out


def _reaches(code: str) -> bool:
    """Whether the arm has a non-zero length or offset (else all joints at one point: a wrist
    that carries motor balls, cheapest of all and reaching nothing)."""
    return any(j.a or (j.b and k > 0) or j.type == "P" for k, j in enumerate(Architecture.parse(code).joints))


def _cheapest(con, top: int, settings: Settings) -> list[str]:
    """Per goal and freedom, the cheapest arms that reach (none of them already simplified as
    built, which cost nothing) and the cheapest that needed a design."""
    lines = []
    for goal, freedom in _grouped(con):
        rows = _rows(con, "SELECT * FROM results WHERE feasible AND goal = ? AND freedom = ? "
                     "ORDER BY added_mass, peak_torque_sum, code", [goal, freedom])
        rows = [r for r in rows if _reaches(r["code"])]
        if not rows:
            continue
        built = [r for r in rows if _unchanged(r, settings)]
        designed = [r for r in rows if not _unchanged(r, settings)]
        said = ", ".join(f"`{r['code']}` ({r['peak_torque_sum']:.3g})" for r in built[:top])
        lines += ["", f"**{goal}** by {freedom}: {len(built)} arms that reach meet it as built, lowest sum of peak "
                  f"torques first: {said or 'none'}."]
        if designed:
            said = ", ".join(f"`{r['code']}` ({r['added_mass']:.3g} kg, {r['peak_torque_sum']:.3g})"
                             for r in designed[:top])
            lines[-1] += f" {len(designed)} need a design; the cheapest (added mass, sum of peak torques): {said}."
    return lines


def _reasons(con) -> list[str]:
    reasons = con.execute(
        "SELECT split_part(reason, ':', 1) AS why, count(*) FROM results WHERE structural GROUP BY why "
        "ORDER BY count(*) DESC, why LIMIT 8"
    ).fetchall()
    if not reasons:
        return []
    return ["", "Structural reasons found (first clause, how often):", ""] + [f"- {why} ({n})" for why, n in reasons]


def findings2(db: Path, top: int = 5) -> str:
    with Store(db, read_only=True) as store:
        con = store.con
        lines, settings = _header(con, db)
        _common_checks(con, settings)
        typed = _settings(settings)
        feasible = _rows(con, "SELECT * FROM results WHERE feasible")
        if typed.keep > 0:  # the docs' claim: inside the default limits, only arms already simplified
            assert all(_unchanged(r, typed) for r in feasible), "a 2-joint design was found inside the limits"
        lines += _cheapest(con, top, _settings(settings)) + _reasons(con)
    return "\n".join(lines)


def findings3(db: Path, top: int = 5) -> str:
    with Store(db, read_only=True) as store:
        con = store.con
        lines, settings = _header(con, db)
        _common_checks(con, settings)
        results = _rows(con, "SELECT r.*, a.types FROM results r JOIN architectures a USING (code)")
        typed = _settings(settings)
        for r in results:
            if r["feasible"] and typed.keep > 0:  # redistribution, and counterweights whose boxes fit whole
                assert _unchanged(r, typed), (f"a {r['freedom']} design in the default limits", r["code"], r["goal"])
            if r["goal"] == "decoupled+balanced":
                assert not r["feasible"] and r["structural"], r["code"]
        revolute = [r for r in results if r["types"] == "RRR"]
        for r in revolute:
            twists = _twists(r["code"])
            if r["goal"] == "decoupled":
                assert not r["feasible"] and r["structural"], r["code"]
            if r["goal"] == "invariant" and twists[0] and twists[1]:
                assert not r["feasible"] and r["structural"], r["code"]
            if r["goal"] == "invariant" and not (twists[0] and twists[1]):
                assert not r["structural"], (r["code"], r["reason"])
        archs = {r["code"] for r in revolute}
        crossed = {c for c in archs if all(_twists(c)[:2])}
        inv = [r for r in revolute if r["goal"] == "invariant"]
        open_ = [r for r in inv if r["code"] not in crossed]
        lines += [
            "",
            f"All-revolute arms: {len(archs)}. Decoupled: none, every one with a structural certificate. "
            f"Invariant: the {len(crossed)} with alpha_1 and alpha_2 both +-90 deg are ruled out by the kinematics "
            f"(each with a structural certificate); of the other {len(archs) - len(crossed)}, per freedom: "
            + "; ".join(
                f"{freedom} {sum(r['feasible'] for r in open_ if r['freedom'] == freedom)} feasible, "
                f"{sum(not r['feasible'] and r['reason'].startswith('the goal needs mass outside the envelopes') for r in open_ if r['freedom'] == freedom)} "  # noqa: E501
                "only by the envelopes, "
                f"{sum(not r['feasible'] and not r['reason'].startswith('the goal needs mass outside the envelopes') for r in open_ if r['freedom'] == freedom)} "  # noqa: E501
                "by a limit or the convex program"
                for freedom in settings["freedoms"]
            )
            + ".",
        ]
        lines += _cheapest(con, top, _settings(settings)) + _reasons(con)
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--dof2", type=Path)
    parser.add_argument("--dof3", type=Path)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    for db, make, marker in ((args.dof2, findings2, "atlas2-findings"), (args.dof3, findings3, "atlas3-findings")):
        if db is None:
            continue
        text = make(db)
        print(text)
        if not args.no_write:
            write_section(marker, text, ROOT / "docs" / "atlas.md")


if __name__ == "__main__":
    main()
