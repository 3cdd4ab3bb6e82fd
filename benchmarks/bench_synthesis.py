"""Time `dynsimp simplify` verdicts on real arms, as a user runs them (the CLI, one process per
case, start-up included), before and after a change, and write the `synthesis-bench` section of
docs/benchmarks.md.

Each case runs twice per repeat, in turns: with the source tree given by ``--before`` first on
``PYTHONPATH`` (e.g. ``/work/main/src``, the code before the change), and with this
repository's ``src``. Both report wall time and CPU time of the process (user + system): the
machine may be shared, and the CPU time is what an idle machine's wall time would be close to.
The ratio before/after of the same run is the figure to compare across machines. Every case
checks that both give the same verdict (``feasible``, ``structural``, ``certified``,
``certificate``, ``reason``, and the blamed elements); a case without ``--json`` compares the
verdict line of the terminal output.

The envelopes of collision meshes are kept on disk between runs (:mod:`dynsimp.io.envelope_cache`),
in a folder of the benchmark's own (``DYNSIMP_CACHE_DIR``, never the user's): ``--cache warm`` (the
default) times a run after one untimed run of the same case (the meshes read before, as on any
later run on that arm), ``--cache cold`` gives every run an empty cache (a first run).

Run: ``.venv/bin/python benchmarks/bench_synthesis.py --before /path/to/old/src``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from doc_sections import write_section

ROOT = Path(__file__).resolve().parents[1]
DYNSIMP = str(Path(sys.executable).with_name("dynsimp"))
#: What must be the same before and after.
VERDICT = ("feasible", "structural", "certified", "certificate", "reason")


def erd(relative: str) -> str:
    for found in Path(sys.prefix).glob("lib/python*/site-packages/cmeel.prefix/share/example-robot-data/robots"):
        return str(found / relative)
    raise SystemExit("example-robot-data is not installed")


def cases() -> list[tuple[str, list[str]]]:
    panda = [erd("panda_description/urdf/panda.urdf"), "--tip", "panda_link7"]
    xarm = [erd("xarm_description/urdf/xarm7.urdf"), "--tip", "link_eef"]
    baxter = [erd("baxter_description/urdf/baxter.urdf"), "--tip", "left_gripper"]
    ur5 = [erd("ur_description/urdf/ur5_robot.urdf"), "--tip", "tool0"]
    kinova = [erd("kinova_description/robots/kinova.urdf")]
    so101 = [erd("so_arm_description/urdf/so101.urdf"), "--tip", "gripper_link"]
    # Each arm's verdict with and without --json (the JSON derives the conditions and alternatives too).
    arms = [
        ("Panda", panda, ("invariant", "balanced")),
        ("xArm7", xarm, ("invariant", "balanced")),
        ("Baxter left arm", baxter, ("invariant",)),
        ("UR5", ur5, ("invariant",)),
        ("Kinova", kinova, ("invariant",)),
        ("PUMA 560", ["puma560"], ("invariant",)),
        ("so101", so101, ("invariant",)),
    ]
    return [
        (f"{name} {goal}{suffix}", [*model, "--goal", goal, *flags])
        for name, model, goals in arms
        for goal in goals
        for suffix, flags in (("", []), (" --json", ["--json"]))
    ]


def run(source: str, arguments: list[str], cache: str | None = None) -> tuple[float, float, dict]:
    env = {**os.environ, "PYTHONPATH": source}
    if cache is not None:
        env["DYNSIMP_CACHE_DIR"] = cache
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([DYNSIMP, "simplify", *arguments], capture_output=True, text=True, timeout=1800, env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if done.returncode != 0:
        return wall, cpu, {"error": done.stderr.strip().splitlines()[-1:]}
    if "--json" in arguments:
        data = json.loads(done.stdout)
        verdict = {key: data[key] for key in VERDICT}
    else:
        lines = [line for line in done.stdout.splitlines() if line.startswith(("infeasible", "verified", "certif"))]
        verdict = {"terminal": lines}
    return wall, cpu, verdict


def describe(verdict: dict) -> str:
    if "error" in verdict:
        return f"error: {verdict['error']}"
    if "terminal" in verdict:
        return "infeasible" if any(v.startswith("infeasible") for v in verdict["terminal"]) else "feasible"
    how = "kinematics" if verdict["structural"] else "program"
    certified = ", certified" if verdict["certified"] else ""
    return f"{'feasible' if verdict['feasible'] else 'infeasible'} ({how}{certified})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--before", required=True, help="the src directory of the code to compare with")
    parser.add_argument("--repeats", type=int, default=1, help="runs of each version per case (medians)")
    parser.add_argument("--only", help="run only the cases whose name contains this")
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/benchmarks.md alone")
    parser.add_argument("--cache", choices=("warm", "cold"), default="warm",
                        help="the envelopes kept on disk: after one untimed run (warm) or none (cold)")
    args = parser.parse_args(argv)
    folder = tempfile.mkdtemp(prefix="bench-synthesis-cache-")
    after_src = str(ROOT / "src")
    rows, same = [], True
    load_start = os.getloadavg()[0]
    for name, arguments in cases():
        if args.only and args.only not in name:
            continue
        times: dict[str, list[tuple[float, float]]] = {"before": [], "after": []}
        verdicts = {}
        cache = os.path.join(folder, name.replace(" ", "_"))
        if args.cache == "warm":
            run(after_src, arguments, cache)
        for _ in range(args.repeats):
            for label, source in (("before", args.before), ("after", after_src)):
                if args.cache == "cold":
                    shutil.rmtree(cache, ignore_errors=True)
                wall, cpu, verdict = run(source, arguments, cache)
                times[label].append((wall, cpu))
                verdicts[label] = verdict
        equal = verdicts["before"] == verdicts["after"]
        same = same and equal
        wb, cb = (statistics.median(t[i] for t in times["before"]) for i in (0, 1))
        wa, ca = (statistics.median(t[i] for t in times["after"]) for i in (0, 1))
        rows.append(
            f"| {name} | {describe(verdicts['after'])} | {'yes' if equal else '**no**'} | {wb:.1f} | {cb:.1f} "
            f"| {wa:.1f} | {ca:.1f} | {wb / wa:.1f}x | {cb / ca:.1f}x |"
        )
        print(rows[-1], flush=True)
    load_end = os.getloadavg()[0]
    shutil.rmtree(folder, ignore_errors=True)
    command = f"{Path(sys.executable).name} benchmarks/bench_synthesis.py --before {args.before}"
    if args.repeats != 1:
        command += f" --repeats {args.repeats}"
    if args.cache != "warm":
        command += f" --cache {args.cache}"
    caching = ("the collision meshes' envelopes read from the disk cache, filled by one untimed run before"
               if args.cache == "warm" else "an empty envelope cache for every run (the meshes read each time)")
    text = "\n".join(
        [
            "## Synthesis verdicts (`dynsimp simplify`, one CLI process per case)",
            "",
            "Wall and CPU (user + system) seconds of the whole command, start-up included; *before*: the code "
            f"of `--before` ({args.before}), *after*: this tree, each case run in turns. Machine: "
            f"{os.cpu_count()} cores, load average {load_start:.1f} at the start and {load_end:.1f} at the end of "
            "the run (shared with other work), so the CPU time is the better guide to an idle machine's wall time "
            "and the before/after ratio of the same run the figure to compare. *same verdict*: feasible, "
            "structural, certified, certificate and reason identical (the terminal's verdict lines without "
            f"`--json`). After: {caching}. Regenerate: `{command}`.",
            "",
            "| case | verdict (after) | same verdict | wall before (s) | CPU before (s) | wall after (s) "
            "| CPU after (s) | wall ratio | CPU ratio |",
            "|---|---|---|---:|---:|---:|---:|---:|---:|",
            *rows,
        ]
    )
    print(text)
    if not args.no_write and not args.only:
        write_section("synthesis-bench", text)
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
