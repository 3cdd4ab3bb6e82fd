"""Time the reduced GIM of closed-loop arms against Pinocchio's constraint route, in one run.

    .venv/bin/python benchmarks/bench_loops.py              # measure, print, update docs/benchmarks.md
    .venv/bin/python benchmarks/bench_loops.py --no-write --states 2000

For ``fivebar`` and ``palletizer`` over the same random actuated states (within 0.5 rad of the
reference): one ``dynsimp.gim(arm, Qa)`` call on the ``(N, n_a)`` batch — assembly by
continuation included — against Pinocchio 4 in a Python loop over the assembled states: CRBA of
the tree, the constraint Jacobian from its joint Jacobians, its null space (SciPy SVD) and the
projection ``G^T M G`` (tests/pin_loops.py, built from the model's description only). Medians of
``--repeats`` runs; the two results are compared before anything is timed.

It also times ``simplify palletizer --goal decoupled --no-envelope`` (target under 10 s; with the
default envelopes that goal needs mass outside them).

Only the section between the ``loops-bench`` markers of docs/benchmarks.md is rewritten.
"""

from __future__ import annotations

import argparse
import datetime as dt
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from doc_sections import write_section

import dynsimp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from pin_loops import PinLoops  # noqa: E402

TARGET = 5.0


def median_time(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    rows = []
    for name in ("fivebar", "palletizer"):
        arm = dynsimp.models.get(name)
        rng = np.random.default_rng(0)
        Qa = arm.reference_actuated + rng.uniform(-0.5, 0.5, (args.states, arm.dof))
        ref = PinLoops(arm)
        Q = arm.assemble(Qa)
        ours = dynsimp.gim(arm, Qa)
        check = np.abs(ours[:50] - np.stack([ref.reduced_gim(q) for q in Q[:50]])).max()
        assert check < 1e-8 * np.abs(ours).max(), check
        dynsimp.gim(arm, Qa[:10])  # warm the compiled kernels
        t_ours = median_time(lambda arm=arm, Qa=Qa: dynsimp.gim(arm, Qa), args.repeats)
        t_pin = median_time(lambda ref=ref, Q=Q: [ref.reduced_gim(q) for q in Q], args.repeats)
        rows.append((name, arm.dof, arm.tree.dof, t_ours, t_pin, check))
        print(f"{name}: dynsimp {t_ours * 1e3:.1f} ms, Pinocchio {t_pin * 1e3:.1f} ms, ratio {t_pin / t_ours:.1f}x")
    lines = [
        f"### Reduced GIM of closed-loop arms ({args.states:,} states, one batch call vs a Pinocchio loop)",
        "",
        f"Measured {dt.date.today().isoformat()} with `.venv/bin/python benchmarks/bench_loops.py` "
        f"(median of {args.repeats} runs, shared 2-core machine). dynsimp includes the assembly of every "
        "state (Newton continued from the reference); Pinocchio 4 gets the assembled states and does CRBA, "
        "the constraint Jacobian and its null space per state. Target: at least "
        f"{TARGET:g}x.",
        "",
        "| arm | actuated | tree joints | dynsimp batch (ms) | Pinocchio loop (ms) | speed-up | max difference |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, na, n, t_ours, t_pin, check in rows:
        lines.append(
            f"| {name} | {na} | {n} | {t_ours * 1e3:.1f} | {t_pin * 1e3:.1f} | {t_pin / t_ours:.1f}x | {check:.1e} |"
        )
    # the synthesis target: simplify palletizer --goal decoupled (in-process: imports and compiled
    # kernels are warm), including both verifications over 10,000 assembled states
    from dynsimp.synthesis.closed_loop import simplify_closed_loop

    simplify_closed_loop(dynsimp.models.fivebar(), "decoupled", configurations=100)  # warm
    start = time.perf_counter()
    result = simplify_closed_loop(dynsimp.models.palletizer(), "decoupled", envelopes=False)  # as docs/loops.md
    t_simplify = time.perf_counter() - start
    assert result.feasible
    print(f"simplify palletizer --goal decoupled --no-envelope: {t_simplify:.1f} s")
    lines += [
        "",
        f"`simplify palletizer --goal decoupled --no-envelope` (feasible, verified over 10,000 states twice): "
        f"{t_simplify:.1f} s in-process (target < 10 s; the command line adds its start-up).",
    ]
    if not args.no_write:
        write_section("loops-bench", "\n".join(lines))


if __name__ == "__main__":
    main()
