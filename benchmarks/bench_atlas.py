"""Benchmark of the design atlas: CPU time per task before and after, 1 vs 2 local Dask workers,
and the projection for 4 joints.

    .venv/bin/python benchmarks/bench_atlas.py --before /work/main/src   # measure, print, update docs/benchmarks.md
    .venv/bin/python benchmarks/bench_atlas.py --no-write               # print only
    .venv/bin/python benchmarks/bench_atlas.py --atlas3 atlas3.duckdb   # also report a finished 3-joint run

**Per task.** A fixed sample of architectures (seeded) is computed one task at a time, with the
default settings (5 goals x 2 freedoms, 10,000 verification states), in a fresh process for each
source tree: this one, and with ``--before`` an older one (the same sample, the same settings).
The figure is the process's CPU time per task (``time.process_time``: every thread of the
process, so it does not count the time other users' processes hold the cores), after one warm-up
task that loads the compiled engine; its inverse is tasks per second per core. The verdicts of the
two trees are compared and must agree.

**1 vs 2 workers.** The same 3-joint sample on a ``LocalCluster`` of 1 and then of 2 worker
processes (one thread each), each worker warmed by one task; tasks per second of wall time, with
the load average printed: on a shared machine the speed-up says as much about the other users as
about Dask.

**4 joints.** The per-task CPU time grows from 2 to 3 joints by a measured ratio; the 4-joint task
is projected as the 3-joint one times the same ratio, and the atlas (its count after equivalence
removal) over ``--cores`` cores. Only the section between the ``atlas-bench`` markers of
docs/benchmarks.md is rewritten.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

from doc_sections import write_section

ROOT = Path(__file__).resolve().parents[1]

# run in a fresh process with the source tree under test first on the path
_PER_TASK = r"""
import json, sys, time
from dynsimp.atlas.task import Settings, run_task
codes = json.loads(sys.argv[1])
run_task(codes[0], Settings(goals=("invariant",), freedoms=("redistribute",), configurations=200))  # warm-up
out = []
for code in codes:
    start = time.process_time()
    rows = run_task(code, Settings())
    seconds = time.process_time() - start
    verdicts = sorted((r["goal"], r["freedom"], r["feasible"], r["structural"]) for r in rows["results"])
    out.append({"code": code, "cpu": seconds, "verdicts": verdicts, "failures": len(rows["failures"])})
print(json.dumps(out))
"""


def sample(dof: int, count: int, seed: int) -> list[str]:
    import random

    from dynsimp.atlas.space import enumerate_space

    codes = [a.code for a in enumerate_space(dof).canonical]
    return random.Random(seed).sample(codes, min(count, len(codes)))


def per_task(src: Path, codes: list[str]) -> list[dict]:
    env = {**os.environ, "PYTHONPATH": str(src), "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, "-c", _PER_TASK, json.dumps(codes)], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def on_cluster(workers: int, codes: list[str]) -> dict:
    from distributed import Client, LocalCluster, as_completed

    from dynsimp.atlas.task import Settings, run_task

    for name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS"):
        os.environ.setdefault(name, "1")
    with (
        LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        warm = Settings(goals=("invariant",), freedoms=("redistribute",), configurations=200)
        for address in client.scheduler_info()["workers"]:
            client.submit(run_task, codes[0], warm, "warm-up", workers=[address], pure=False).result()
        load = os.getloadavg()[0]
        start = time.perf_counter()
        futures = [client.submit(run_task, code, Settings(), "bench", pure=False) for code in codes]
        for _ in as_completed(futures):
            pass
        wall = time.perf_counter() - start
    return {"workers": workers, "tasks": len(codes), "wall": wall, "rate": len(codes) / wall, "load": load}


def atlas3_figures(path: Path) -> dict:
    from dynsimp.atlas.store import Store

    with Store(path, read_only=True) as db:
        runs = db.con.execute("SELECT sum(seconds), max(workers), count(*) FROM runs").fetchone()
        tasks = db.con.execute("SELECT avg(seconds), count(*) FROM architectures").fetchone()
    return {"wall": runs[0], "workers": runs[1], "runs": runs[2], "per_task": tasks[0], "tasks": tasks[1]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, default=None, help="an older source tree (its src/)")
    parser.add_argument("--tasks3", type=int, default=16, help="3-joint architectures in the per-task sample")
    parser.add_argument("--tasks2", type=int, default=16, help="2-joint architectures in the per-task sample")
    parser.add_argument("--before-tasks", type=int, default=3, help="how many of the 3-joint sample --before runs")
    parser.add_argument("--cluster-tasks", type=int, default=16, help="3-joint tasks for 1 vs 2 workers")
    parser.add_argument("--atlas3", type=Path, default=None)
    parser.add_argument("--cores", type=int, default=256, help="cluster size for the 4-joint projection")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    from dynsimp.atlas.space import enumerate_space

    here = ROOT / "src"
    codes3, codes2 = sample(3, args.tasks3, 1), sample(2, args.tasks2, 2)
    load0 = os.getloadavg()[0]
    after3, after2 = per_task(here, codes3), per_task(here, codes2)
    before3 = per_task(args.before, codes3[: args.before_tasks]) if args.before else None
    if before3 is not None:
        for a, b in zip(after3, before3, strict=False):
            assert a["verdicts"] == b["verdicts"], (a["code"], a["verdicts"], b["verdicts"])
    cpu3 = sum(r["cpu"] for r in after3) / len(after3)
    cpu2 = sum(r["cpu"] for r in after2) / len(after2)
    ratio = cpu3 / cpu2
    cluster_codes = sample(3, args.cluster_tasks, 3)
    one, two = on_cluster(1, cluster_codes), on_cluster(2, cluster_codes)
    speedup = two["rate"] / one["rate"]
    four = len(enumerate_space(4).canonical)
    cpu4 = cpu3 * ratio
    lines = [
        "## Design atlas (`benchmarks/bench_atlas.py`)",
        "",
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores shared with other developers (load "
        f"average {load0:.1f} at the start). Default settings: 5 goals x 2 freedoms per architecture, 10,000 "
        "verification states, keep 0.5, envelopes of radius 0.1 m.",
        "",
        "**CPU time per task** (one process, one task at a time; `time.process_time`, so other users' load "
        "does not count):",
        "",
        "| sample | source | CPU s per task | tasks/s per core |",
        "|---|---|---:|---:|",
    ]
    if before3 is not None:
        cpu_before = sum(r["cpu"] for r in before3) / len(before3)
        same = sum(r["cpu"] for r in after3[: len(before3)]) / len(before3)
        lines.append(f"| first {len(before3)} of them | before (`{args.before}`: cvxpy modelling, fixes sought) | "
                     f"{cpu_before:.2f} | {1 / cpu_before:.3f} |")
        lines.append(f"| first {len(before3)} of them | this tree | {same:.2f} | {1 / same:.3f} |")
    lines.append(f"| {len(codes3)} of 3 joints | this tree (programs built for Clarabel, no fixes) | {cpu3:.2f} | "
                 f"{1 / cpu3:.3f} |")
    lines.append(f"| {len(codes2)} of 2 joints | this tree | {cpu2:.2f} | {1 / cpu2:.3f} |")
    if before3 is not None:
        named = ", ".join(f"`{r['code']}`" for r in before3)
        lines += ["", f"Speed-up per task on the same architectures: **{cpu_before / same:.1f}x**, the same verdicts "
                  f"on every goal and freedom ({named})."]
    lines += [
        "",
        f"**1 vs 2 local workers** ({len(cluster_codes)} 3-joint tasks, LocalCluster, one thread per worker process, "
        "each worker warmed by one task):",
        "",
        "| workers | tasks | wall (s) | tasks/s | tasks/s per worker | load average at start |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for m in (one, two):
        lines.append(f"| {m['workers']} | {m['tasks']} | {m['wall']:.1f} | {m['rate']:.3f} | "
                     f"{m['rate'] / m['workers']:.3f} | {m['load']:.1f} |")
    lines += [
        "",
        f"Speed-up of 2 workers over 1: **{speedup:.2f}x** (the target is 1.7x; with a load average above the "
        "core count a second worker process does not get a second core).",
        "",
        f"**4 joints, projected.** The CPU time per task grows {ratio:.1f}x from 2 to 3 joints here; at the same "
        f"growth a 4-joint task takes about {cpu4:.2f} CPU s, and the {four} architectures after equivalence "
        f"removal {four * cpu4 / 3600:.1f} core-hours: about {four * cpu4 / args.cores / 60:.1f} min on a cluster "
        f"of {args.cores} cores, {four * cpu4 / 64 / 60:.0f} min on 64, {four * cpu4 / 2 / 3600:.1f} h on this "
        "machine's 2 cores if they were free.",
    ]
    if args.atlas3 is not None:
        f3 = atlas3_figures(args.atlas3)
        lines += [
            "",
            f"The default 3-joint atlas (`{args.atlas3.name}`): {f3['tasks']} architectures in {f3['wall']:.0f} s of "
            f"wall time over {f3['runs']} run(s) on {f3['workers']} local workers ({f3['per_task']:.1f} s of wall time "
            "per task, under the machine's load at the time).",
        ]
    text = "\n".join(lines)
    print(text)
    if not args.no_write:
        write_section("atlas-bench", text)


if __name__ == "__main__":
    main()
