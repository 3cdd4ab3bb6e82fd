"""Time `dynsimp simplify` verdicts on real arms, as a user runs them (the CLI, one process per
case), and write the `synthesis-bench` section of docs/benchmarks.md.

Each case reports the wall time and the CPU time of the process (user + system): the machine
this runs on may be shared, and the CPU time is what an idle machine's wall time would be close
to. Synthesis has no Pinocchio counterpart, so there is no ratio; the targets are the issue's.

Run: ``.venv/bin/python benchmarks/bench_synthesis.py``
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

from doc_sections import write_section

ROOT = Path(__file__).resolve().parents[1]
DYNSIMP = str(Path(sys.executable).with_name("dynsimp"))


def erd(relative: str) -> str:
    for found in Path(sys.prefix).glob("lib/python*/site-packages/cmeel.prefix/share/example-robot-data/robots"):
        return str(found / relative)
    raise SystemExit("example-robot-data is not installed")


def cases() -> list[tuple[str, list[str], float]]:
    ur5 = [erd("ur_description/urdf/ur5_robot.urdf"), "--tip", "tool0"]
    panda = [erd("panda_description/urdf/panda.urdf"), "--tip", "panda_hand"]
    xarm = [erd("xarm_description/urdf/xarm7.urdf")]
    baxter = [erd("baxter_description/urdf/baxter.urdf"), "--tip", "right_gripper"]
    kinova = [erd("kinova_description/robots/kinova.urdf")]
    z1 = [erd("z1_description/urdf/z1.urdf")]
    return [
        ("puma560 invariant", ["puma560", "--goal", "invariant"], 3.0),
        ("puma560 invariant --no-certify", ["puma560", "--goal", "invariant", "--no-certify"], 3.0),
        ("UR5 invariant", [*ur5, "--goal", "invariant"], 5.0),
        ("Panda invariant", [*panda, "--goal", "invariant"], 5.0),
        ("Panda decoupled", [*panda, "--goal", "decoupled"], 5.0),
        ("xArm7 invariant", [*xarm, "--goal", "invariant"], 5.0),
        ("Baxter right arm invariant", [*baxter, "--goal", "invariant"], 5.0),
        ("Kinova invariant", [*kinova, "--goal", "invariant"], 5.0),
        ("Z1 invariant", [*z1, "--goal", "invariant"], 5.0),
        ("Panda balanced --payload 0..1", [*panda, "--goal", "balanced", "--payload", "0..1"], 15.0),
        ("Panda invariant --joints 1-2", [*panda, "--goal", "invariant", "--joints", "1-2"], 15.0),
        ("UR5 invariant --joints 5-6 --payload 0..1",
         [*ur5, "--goal", "invariant", "--joints", "5-6", "--payload", "0..1"], 15.0),
        ("puma560 invariant --best-effort", ["puma560", "--goal", "invariant", "--best-effort"], 15.0),
    ]


def run(arguments: list[str]) -> tuple[float, float, dict]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([DYNSIMP, "simplify", *arguments, "--json"], capture_output=True, text=True, timeout=900)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, json.loads(done.stdout) if done.returncode == 0 else {"error": done.stderr.strip()}


def main() -> None:
    rows = []
    for name, arguments, target in cases():
        wall, cpu, data = run(arguments)
        verdict = data.get("error") or ("feasible" if data["feasible"] else "infeasible")
        how = "" if "error" in data else ("kinematics" if data["structural"] else "program")
        certified = "" if "error" in data else ("yes" if data["certified"] else "no")
        rows.append(f"| {name} | {verdict} | {how} | {certified} | {wall:.1f} | {cpu:.1f} | {target:g} |")
        print(rows[-1], flush=True)
    load = os.getloadavg()[0]
    text = "\n".join(
        [
            "## Synthesis verdicts (`dynsimp simplify`, one CLI process per case)",
            "",
            "Wall and CPU (user + system) seconds of the whole command, import included, `--json` output. "
            f"Machine: {os.cpu_count()} cores, load average {load:.1f} at the end of the run (shared), so the CPU "
            "time is the better guide to an idle machine's wall time. `how`: the verdict came from the kinematics "
            "(synthesis/structure.py) or the convex program; `certified`: the convex program confirmed it. No "
            "Pinocchio counterpart exists for synthesis, so no ratio. Regenerate: "
            "`.venv/bin/python benchmarks/bench_synthesis.py`.",
            "",
            "| case | verdict | how | certified | wall (s) | CPU (s) | target (s) |",
            "|---|---|---|---|---:|---:|---:|",
            *rows,
        ]
    )
    write_section("synthesis-bench", text)


if __name__ == "__main__":
    main()
