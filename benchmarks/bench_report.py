"""Benchmark of ``dynsimp report``: wall time of the command, beside the terminal commands it
builds on, in the same run.

    .venv/bin/python benchmarks/bench_report.py              # measure, print, update docs/benchmarks.md
    .venv/bin/python benchmarks/bench_report.py --no-write   # print only

Each figure is the median wall time of ``repeats`` runs of the console command as a user types it
(a fresh process: interpreter start, imports, cached Numba kernels, writing the file), so the
ratio column says what the page costs over ``dynsimp analyze`` / ``dynsimp simplify`` of the same
arm. Every written page is opened and its element count checked against ``dynsimp analyze
--json`` before its time is reported. Only the section between the ``report-bench`` markers of
docs/benchmarks.md is rewritten.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from doc_sections import write_section

DYNSIMP = str(Path(sys.executable).with_name("dynsimp"))


def wall(args: list[str], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run([DYNSIMP, *args], check=True, stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-write", action="store_true")
    options = parser.parse_args()
    folder = Path(tempfile.mkdtemp())
    cases = [
        ("saha3", [], ["analyze", "saha3"]),
        ("saha3", ["--goal", "invariant"], ["simplify", "saha3", "--goal", "invariant"]),
        ("puma560", [], ["analyze", "puma560"]),
    ]
    rows = []
    for model, extra, baseline in cases:
        out = folder / f"{model}{''.join(extra)}.html"
        report_args = ["report", model, *extra, "--out", str(out), "--force"]
        seconds = wall(report_args, options.repeats)
        analysis = json.loads(subprocess.run([DYNSIMP, "analyze", model, "--json"], check=True,
                                             capture_output=True, text=True).stdout)
        count = out.read_text().count('class="formula" data-element=')
        expected = len(analysis["gim"]) + len(analysis["gravity"])
        if count != expected:
            raise SystemExit(f"{out}: {count} formulas on the page, analyze has {expected}")
        base = wall(baseline, options.repeats)
        rows.append((f"dynsimp {' '.join(report_args[:2 + len(extra)])}", seconds, f"dynsimp {' '.join(baseline)}",
                     base, out.stat().st_size / 1024))
    lines = [
        "## `dynsimp report`",
        "",
        f"Median wall time of {options.repeats} runs of each command in a fresh process, measured by "
        "`benchmarks/bench_report.py` on "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()} "
        "(a shared machine: absolute times vary with its load; the ratio is to the terminal command of the "
        "same run).",
        "",
        "| command | time [s] | page [KB] | terminal command | time [s] | ratio |",
        "|---|---:|---:|---|---:|---:|",
    ]
    for command, seconds, baseline, base, size in rows:
        lines.append(f"| `{command}` | {seconds:.2f} | {size:.0f} | `{baseline}` | {base:.2f} | {seconds / base:.2f} |")
    text = "\n".join(lines)
    print(text)
    if not options.no_write:
        write_section("report-bench", text)


if __name__ == "__main__":
    main()
