"""Benchmark of the design atlas on Dask: tasks per second per core, 1 vs 2 local workers.

    .venv/bin/python benchmarks/bench_atlas.py                       # measure, print, update docs/benchmarks.md
    .venv/bin/python benchmarks/bench_atlas.py --no-write            # print only
    .venv/bin/python benchmarks/bench_atlas.py --atlas3 atlas3.duckdb  # also report a 3-joint run and project 4

The same small atlas (``--dof``/``--joints``/``--goals``, freedom ``redistribute``,
``--configurations`` states) is computed on a ``LocalCluster`` of 1 and then of 2 worker
processes (one thread each). Each worker first runs one task outside the timing (its first task
loads the compiled engine), so the figures are the steady rate. The load average is printed:
on a shared machine the speed-up says as much about the other users as about Dask.

With ``--atlas3`` the wall time and per-task seconds of a finished 3-joint database are reported,
and the 4-joint atlas projected: its number of tasks after equivalence removal times the
per-task time, grown by the measured 2 -> 3 joint ratio, over ``N`` cores. Only the section between
the ``atlas-bench`` markers of docs/benchmarks.md is rewritten.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

from doc_sections import write_section

from dynsimp.atlas.atlas import run_atlas
from dynsimp.atlas.space import enumerate_space
from dynsimp.atlas.store import Store
from dynsimp.atlas.task import Settings, run_task


def measure(workers: int, dof: int, joints: str, settings: Settings) -> dict:
    from distributed import Client, LocalCluster

    for name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS"):
        os.environ.setdefault(name, "1")
    with (
        LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        warm = enumerate_space(dof, 1, joints).canonical[0].code
        for address in client.scheduler_info()["workers"]:
            client.submit(run_task, warm, settings, "warm-up", workers=[address], pure=False).result()
        load = os.getloadavg()[0]
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            summary = run_atlas(
                dof, settings, Path(tmp) / "bench.duckdb", joints=joints, scheduler=cluster.scheduler_address,
                progress=False,
            )
            wall = time.perf_counter() - start
    tasks = summary["computed"]
    return {"workers": workers, "tasks": tasks, "wall": wall, "rate": tasks / wall, "load": load}


def atlas3_figures(path: Path) -> dict:
    with Store(path, read_only=True) as db:
        runs = db.con.execute("SELECT sum(seconds), max(workers) FROM runs").fetchone()
        per_task = db.con.execute("SELECT avg(seconds), count(*) FROM architectures").fetchone()
        settings = db.settings()
    return {"wall": runs[0], "workers": runs[1], "per_task": per_task[0], "tasks": per_task[1], "settings": settings}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dof", type=int, default=2)
    parser.add_argument("--joints", default="R")
    parser.add_argument("--goals", default="invariant,decoupled,balanced")
    parser.add_argument("--configurations", type=int, default=1000)
    parser.add_argument("--atlas3", type=Path, default=None)
    parser.add_argument("--cores", type=int, default=256, help="cluster size for the 4-joint projection")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    settings = Settings(
        goals=tuple(args.goals.split(",")), freedoms=("redistribute",), configurations=args.configurations
    )
    one = measure(1, args.dof, args.joints, settings)
    two = measure(2, args.dof, args.joints, settings)
    speedup = two["rate"] / one["rate"]
    lines = [
        "## Design atlas on Dask (`benchmarks/bench_atlas.py`)",
        "",
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores (shared); atlas of {args.dof} joints "
        f"({args.joints}), goals {args.goals}, freedom redistribute, {args.configurations} verification states; "
        "LocalCluster, 1 thread per worker process, each worker warmed by one task first.",
        "",
        "| workers | tasks | wall (s) | tasks/s | tasks/s per worker | load average at start |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for m in (one, two):
        lines.append(
            f"| {m['workers']} | {m['tasks']} | {m['wall']:.1f} | {m['rate']:.3f} | {m['rate'] / m['workers']:.3f} "
            f"| {m['load']:.1f} |"
        )
    lines += ["", f"Speed-up of 2 workers over 1: **{speedup:.2f}x**."]
    if args.atlas3 is not None:
        f3 = atlas3_figures(args.atlas3)
        combos3 = len(f3["settings"]["goals"]) * len(f3["settings"]["freedoms"])
        per_goal3 = f3["per_task"] / combos3
        per_goal2 = one["wall"] / one["tasks"] / len(settings.goals)  # one worker: wall = CPU time
        ratio = per_goal3 / per_goal2
        four = len(enumerate_space(4).canonical)
        per4 = per_goal3 * ratio * 10  # the default 5 goals x 2 freedoms
        hours = four * per4 / args.cores / 3600
        lines += [
            "",
            f"3-joint atlas ({args.atlas3.name}, {combos3} goal/freedom pairs per architecture): {f3['tasks']} "
            f"architectures, wall {f3['wall']:.0f} s on {f3['workers']} local workers, {f3['per_task']:.1f} s per "
            f"task ({per_goal3:.2f} s per goal and freedom; 2 joints here: {per_goal2:.2f} s, ratio {ratio:.1f}).",
            f"Projection for 4 joints (R and P, default goals and freedoms): {four} architectures after equivalence "
            f"removal, about {per4:.0f} s per task (the 3-joint time per goal grown by the same ratio, times 10), "
            f"so about {hours:.1f} h on a cluster of {args.cores} cores ({four * per4 / 3600:.0f} core-hours).",
            "The 3-joint time is the database's own, measured under whatever load that run had; on a shared "
            "machine the ratio and the projection carry that load.",
        ]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        write_section("atlas-bench", text)


if __name__ == "__main__":
    main()
