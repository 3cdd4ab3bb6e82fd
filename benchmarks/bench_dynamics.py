"""Time dynsimp's dynamics against Pinocchio's Python API, in one run, and write the table.

    .venv/bin/python benchmarks/bench_dynamics.py            # measure, print, update docs/benchmarks.md
    .venv/bin/python benchmarks/bench_dynamics.py --no-write --repeats 3 --states 2000

For the seed's 3-link arm (``dynsimp.models.saha3()``; Pinocchio reads the URDF dynsimp writes of
it), UR5 and Panda (example-robot-data URDFs; Pinocchio's own parser, the Panda fingers locked at
0 by ``pin.buildReducedModel``, dynsimp's ``load(..., tip="panda_hand")``) it measures

* single-call latency of the GIM (``pin.crba``), inverse (``pin.rnea``) and forward dynamics
  (``pin.aba``): each call timed in a loop of many calls, the loop repeated, the median kept;
* batch throughput over random states: one dynsimp call on an ``(N, n)`` batch against
  Pinocchio called in a Python loop over the same states, as users do.

The machine is shared and noisy: every figure is the median of ``--repeats`` runs. With
``--profile`` it also splits dynsimp's single-call time into the Python wrapper, the Numba
dispatcher and the kernel itself, to show what limits latency.

Only the section between the ``dynamics-bench`` markers of docs/benchmarks.md is rewritten.
"""

from __future__ import annotations

import argparse
import datetime as dt
import glob
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
import pinocchio as pin
from doc_sections import write_section

import dynsimp
from dynsimp.core import forward_dynamics, gim, inverse_dynamics, lanes
from dynsimp.core.packing import packed
from dynsimp.model import Robot

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "benchmarks.md"
# the targets on Panda
BATCH_TARGET = 10.0  # dynsimp batch at least 10x faster than Pinocchio's Python loop
LATENCY_TARGET = 3.0  # dynsimp single call at most 3x slower than Pinocchio's single call
OPERATIONS = ("GIM", "ID", "FD")
PIN_NAMES = {"GIM": "crba", "ID": "rnea", "FD": "aba"}


@dataclass
class Case:
    """One arm in both engines."""

    name: str
    robot: Robot
    model: pin.Model
    source: str

    @property
    def dof(self) -> int:
        return self.robot.dof


def robots_dir() -> Path:
    found = sorted(glob.glob(sys.prefix + "/**/share/example-robot-data/robots", recursive=True))
    if not found:
        sys.exit("example-robot-data is not installed: pip install example-robot-data")
    return Path(found[0])


def saha3_case() -> Case:
    robot = dynsimp.models.saha3()
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / "saha3.urdf"
        dynsimp.save(robot, urdf)
        model = pin.buildModelFromUrdf(str(urdf))
    return Case("saha3 (seed 3-link)", robot, model, "dynsimp.models.saha3(); Pinocchio from dynsimp.save(.urdf)")


def urdf_case(name: str, relpath: str, tip: str | None, locked: tuple[str, ...] = ()) -> Case:
    path = robots_dir() / relpath
    robot = dynsimp.load(path, tip=tip)
    model = pin.buildModelFromUrdf(str(path))
    if locked:
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in locked], pin.neutral(model))
    source = f"example-robot-data {relpath}" + (f", tip={tip}" if tip else "")
    return Case(name, robot, model, source)


def cases() -> list[Case]:
    return [
        saha3_case(),
        urdf_case("UR5", "ur_description/urdf/ur5_robot.urdf", "tool0"),
        urdf_case(
            "Panda", "panda_description/urdf/panda.urdf", "panda_hand", ("panda_finger_joint1", "panda_finger_joint2")
        ),
    ]


def states(case: Case, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    shape = (count, case.dof)
    return rng.uniform(-np.pi, np.pi, shape), rng.uniform(-2, 2, shape), rng.uniform(-2, 2, shape)


def check_agreement(case: Case, q, qd, x) -> float:
    """The two engines must compute the same thing, or the timing compares nothing."""
    data = case.model.createData()
    worst = 0.0
    for s in range(min(20, len(q))):
        pairs = [
            (dynsimp.gim(case.robot, q[s]), pin.crba(case.model, data, q[s])),
            (dynsimp.inverse_dynamics(case.robot, q[s], qd[s], x[s]), pin.rnea(case.model, data, q[s], qd[s], x[s])),
            (dynsimp.forward_dynamics(case.robot, q[s], qd[s], x[s]), pin.aba(case.model, data, q[s], qd[s], x[s])),
        ]
        for ours, theirs in pairs:
            if ours.ndim == 2:  # crba fills the upper triangle only
                ours, theirs = np.triu(ours), np.triu(theirs)
            worst = max(worst, float(np.linalg.norm(ours - theirs) / max(np.linalg.norm(theirs), 1e-3)))
    if worst > 1e-9:
        print(f"WARNING: {case.name}: dynsimp and Pinocchio differ by {worst:.2e} (relative)", file=sys.stderr)
    return worst


def loop_length(call: Callable[[], object], budget_s: float = 0.02) -> int:
    """How many calls fill about ``budget_s`` seconds (at least 10)."""
    call()
    number, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < budget_s / 4:
        call()
        number += 1
    return max(4 * number, 10)


def timed_turns(calls: dict[str, Callable[[], object]], per: dict[str, int], repeats: int) -> dict[str, list[float]]:
    """``repeats`` times per unit (ns) of each call, run in turns.

    ``calls[k]()`` does ``per[k]`` units of work (calls or states). Taking turns within every
    repeat makes a burst of load from other processes hit all contenders alike. The order of the
    turns is shuffled in every repeat (a fixed seed), so that no contender always runs right after
    the same one: on a loaded machine a short call right after a long one (Pinocchio's loop) was
    preempted far more often than the same call elsewhere (the busy-core row's *chosen* column,
    always after Pinocchio's loop, had medians 10x those of *one thread*, the same code).
    """
    times: dict[str, list[float]] = {k: [] for k in calls}
    for call in calls.values():  # warm-up: compiled code, thread pool, output pages
        call()
    order, rng = list(calls.items()), np.random.default_rng(20)
    for _ in range(repeats):
        for index in rng.permutation(len(order)):
            key, call = order[index]
            start = time.perf_counter_ns()
            call()
            times[key].append((time.perf_counter_ns() - start) / per[key])
    return times


def interleaved(calls: dict[str, Callable[[], object]], per: dict[str, int], repeats: int) -> dict[str, float]:
    """Median of :func:`timed_turns`."""
    return {k: statistics.median(v) for k, v in timed_turns(calls, per, repeats).items()}


def per_call(calls: dict[str, Callable[[], object]], repeats: int) -> dict[str, float]:
    """Single-call latency (ns): each call in a tight loop of many calls, loops taken in turns."""
    numbers = {k: loop_length(c) for k, c in calls.items()}

    def looped(call: Callable[[], object], number: int) -> Callable[[], None]:
        def run() -> None:
            for _ in range(number):
                call()

        return run

    return interleaved({k: looped(c, numbers[k]) for k, c in calls.items()}, numbers, repeats)


def measure(case: Case, count: int, repeats: int, serial: bool) -> dict:
    robot, model = case.robot, case.model
    data = model.createData()
    q, qd, x = states(case, count)
    agreement = check_agreement(case, q, qd, x)
    q1, qd1, x1 = q[0].copy(), qd[0].copy(), x[0].copy()
    ours_single = {
        "GIM": lambda: dynsimp.gim(robot, q1),
        "ID": lambda: dynsimp.inverse_dynamics(robot, q1, qd1, x1),
        "FD": lambda: dynsimp.forward_dynamics(robot, q1, qd1, x1),
    }
    pin_single = {
        "GIM": lambda: pin.crba(model, data, q1),
        "ID": lambda: pin.rnea(model, data, q1, qd1, x1),
        "FD": lambda: pin.aba(model, data, q1, qd1, x1),
    }
    ours_batch = {
        "GIM": lambda: dynsimp.gim(robot, q),
        "ID": lambda: dynsimp.inverse_dynamics(robot, q, qd, x),
        "FD": lambda: dynsimp.forward_dynamics(robot, q, qd, x),
    }

    def pin_loop(op: str) -> Callable[[], None]:
        # rows of a C-contiguous array, as a user iterating over a batch would pass them
        if op == "GIM":
            return lambda: [pin.crba(model, data, qs) for qs in q]
        if op == "ID":
            return lambda: [pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, x, strict=True)]
        return lambda: [pin.aba(model, data, a, b, c) for a, b, c in zip(q, qd, x, strict=True)]

    result = {"case": case, "agreement": agreement, "single": {}, "batch": {}, "best": {}, "serial": {}}
    for op in OPERATIONS:
        single = per_call({"ours": ours_single[op], "pin": pin_single[op]}, repeats)
        result["single"][op] = (single["ours"], single["pin"])
        batch = timed_turns({"ours": ours_batch[op], "pin": pin_loop(op)}, {"ours": count, "pin": count}, repeats)
        result["batch"][op] = (statistics.median(batch["ours"]), statistics.median(batch["pin"]))
        result["best"][op] = (min(batch["ours"]), min(batch["pin"]))
    if serial:  # the same batch on one thread: how much of the batch gain is parallelism
        threads = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            for op in OPERATIONS:
                result["serial"][op] = interleaved({"ours": ours_batch[op]}, {"ours": count}, repeats)["ours"]
        finally:
            numba.set_num_threads(threads)
    return result


def profile_single(case: Case, repeats: int) -> dict[str, tuple[float, float, float]]:
    """dynsimp single-call time split: (public function, kernel via its dispatcher, empty dispatch).

    The public function minus the kernel is the Python wrapper (shape checks, packing lookup);
    an empty ``@njit`` function with the same arguments measures Numba's dispatch cost.
    """
    robot = case.robot
    pk = packed(robot)
    q, qd, x = (a[0].copy() for a in states(case, 1))
    out = {}
    for op, public, kernel, args in (
        ("GIM", lambda: dynsimp.gim(robot, q), gim.gim_single, (pk.jtype, pk.P, q)),
        (
            "ID",
            lambda: dynsimp.inverse_dynamics(robot, q, qd, x),
            inverse_dynamics.inverse_dynamics_single,
            (pk.jtype, pk.P, pk.gravity, q, qd, x),
        ),
        (
            "FD",
            lambda: dynsimp.forward_dynamics(robot, q, qd, x),
            forward_dynamics.forward_dynamics_single,
            (pk.jtype, pk.P, pk.gravity, q, qd, x),
        ),
    ):
        empty = _EMPTY[len(args)]
        times = per_call(
            {
                "public": public,
                "kernel": lambda kernel=kernel, args=args: kernel(*args),
                "empty": lambda empty=empty, args=args: empty(*args),
            },
            repeats,
        )
        out[op] = (times["public"], times["kernel"], times["empty"])
    return out


def small_batch(case: Case, repeats: int, count: int = lanes.LANES) -> dict[str, float]:
    """Wall time (µs) of one GIM batch that fits one chunk: the public call, which then runs on
    the calling thread, against the parallel lane kernel on the same states. A call through the
    thread pool can wait for a worker thread to be scheduled (about one scheduler time slice when
    another process holds a core), however little work it has."""
    q = states(case, count)[0]
    pk = packed(case.robot)
    out = np.empty((count, case.dof, case.dof))
    runs = {
        "serial": lambda: dynsimp.gim(case.robot, q),
        "pool": lambda: gim.gim_batch(pk.jtype, pk.P, q, out),
    }
    times = timed_turns(runs, {"serial": 1, "pool": 1}, max(repeats, 15))
    result: dict[str, float] = {"count": count}
    for key, values in times.items():
        result[f"{key} median"], result[f"{key} max"] = statistics.median(values) / 1000, max(values) / 1000
    return result


@numba.njit(cache=True)
def _empty3(a, b, c):
    return None


@numba.njit(cache=True)
def _empty6(a, b, c, d, e, f):
    return None


_EMPTY = {3: _empty3, 6: _empty6}


# ---------------------------------------------------------------------------------------------
# report


def us(ns: float) -> str:
    return f"{ns / 1000:.2f}"


def machine_info() -> list[str]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    lines = [
        f"- CPU: {cpu}; `nproc` = {os.cpu_count()}; Numba threads = {numba.get_num_threads()} "
        f"(threading layer: {numba.threading_layer()})",
        f"- Python {platform.python_version()}, NumPy {np.__version__}, Numba {numba.__version__}, "
        f"Pinocchio {pin.__version__}, dynsimp {dynsimp.__version__}",
    ]
    blas = {k: os.environ[k] for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE") if k in os.environ}
    if blas:  # they slow NumPy's BLAS only; neither the Numba kernels nor Pinocchio (Eigen) use BLAS
        lines.append(f"- set in the environment: {blas} (no effect on these timings: no BLAS call is timed)")
    return lines


def report(
    results: list[dict], profile: dict | None, small: dict | None, args: argparse.Namespace, command: str
) -> str:
    threads = numba.get_num_threads()
    out = [
        "## Dynamics: dynsimp vs Pinocchio (Python API)",
        "",
        f"Measured {dt.datetime.now().astimezone():%Y-%m-%d %H:%M %Z} with `{command}`.",
        "",
        *machine_info(),
        f"- every figure is the median of {args.repeats} repeats, contenders timed in turns; batch: {args.states} "
        f"random states; 1-minute load average {args.load_before:.2f} before, {os.getloadavg()[0]:.2f} after "
        "(other processes share the cores)",
        "",
        "### Single-call latency (µs per call; lower is better)",
        "",
        "Ratio = dynsimp / Pinocchio; target on Panda: at most "
        f"{LATENCY_TARGET:g}x. Pinocchio's `crba` fills only the upper triangle, dynsimp returns the full GIM.",
        "",
        "| arm | n | GIM dynsimp | GIM pin | ratio | ID dynsimp | ID pin | ratio | FD dynsimp | FD pin | ratio |",
        "| --- | -: | -: | -: | -: | -: | -: | -: | -: | -: | -: |",
    ]
    for r in results:
        cells = [r["case"].name, str(r["case"].dof)]
        for op in OPERATIONS:
            ours, theirs = r["single"][op]
            cells += [us(ours), us(theirs), f"{ours / theirs:.2f}x"]
        out.append("| " + " | ".join(cells) + " |")
    out += [
        "",
        f"### Batch throughput over {args.states} states (µs per state; higher speed-up is better)",
        "",
        f"dynsimp: one call on the `(N, n)` batch ({threads} threads); Pinocchio: its Python API in a Python "
        f"loop. Speed-up = Pinocchio / dynsimp; target on Panda: at least {BATCH_TARGET:g}x, judged on the medians. "
        '"Best" is the fastest repeat of each: what the code does when no other process wants the cores.',
        "",
    ]
    has_serial = any(r["serial"] for r in results)
    header = "| arm | op | dynsimp batch | pin loop | speed-up | best: dynsimp / pin | best speed-up |"
    rule = "| --- | --- | -: | -: | -: | -: | -: |"
    if has_serial:
        header += " dynsimp 1 thread | speed-up 1 thread |"
        rule += " -: | -: |"
    out += [header, rule]
    for r in results:
        for op in OPERATIONS:
            ours, theirs = r["batch"][op]
            best_ours, best_theirs = r["best"][op]
            row = (
                f"| {r['case'].name} | {op} (`{PIN_NAMES[op]}`) | {us(ours)} | {us(theirs)} | {theirs / ours:.1f}x "
                f"| {us(best_ours)} / {us(best_theirs)} | {best_theirs / best_ours:.1f}x |"
            )
            if has_serial:
                serial = r["serial"][op]
                row += f" {us(serial)} | {theirs / serial:.1f}x |"
            out.append(row)
    panda = next((r for r in results if r["case"].name == "Panda"), None)
    if panda is not None:
        out += ["", "### Targets on Panda", ""]
        for op in OPERATIONS:
            ours, theirs = panda["batch"][op]
            mark = "met" if theirs / ours >= BATCH_TARGET else "**missed**"
            out.append(f"- {op} batch: {theirs / ours:.1f}x Pinocchio's loop (target >= {BATCH_TARGET:g}x): {mark}")
        for op in OPERATIONS:
            ours, theirs = panda["single"][op]
            mark = "met" if ours / theirs <= LATENCY_TARGET else "**missed**"
            out.append(f"- {op} single call: {ours / theirs:.2f}x Pinocchio's (target <= {LATENCY_TARGET:g}x): {mark}")
    if profile:
        out += [
            "",
            "### Where dynsimp's single-call time goes (Panda, µs)",
            "",
            "Public function = Python wrapper + Numba dispatch + kernel; the kernel's own work is the "
            "kernel call less an empty `@njit` call with the same arguments.",
            "",
            "| op | public function | kernel via dispatcher | empty njit call | wrapper | kernel work |",
            "| --- | -: | -: | -: | -: | -: |",
        ]
        for op, (public, kernel, empty) in profile.items():
            out.append(
                f"| {op} | {us(public)} | {us(kernel)} | {us(empty)} | {us(public - kernel)} | {us(kernel - empty)} |"
            )
    if small:
        out += [
            "",
            f"### A small batch ({small['count']} states, one chunk: Panda GIM, ms per call)",
            "",
            "A batch that fits one chunk runs on the calling thread. Through the thread pool the same work "
            "can wait for a worker thread to be scheduled (about one scheduler time slice when another "
            "process holds a core), however little work there is.",
            "",
            "| path | median | worst |",
            "| --- | -: | -: |",
            f"| `dynsimp.gim` (calling thread) | {small['serial median'] / 1000:.3f} "
            f"| {small['serial max'] / 1000:.3f} |",
            f"| parallel lane kernel, {threads} threads | {small['pool median'] / 1000:.3f} "
            f"| {small['pool max'] / 1000:.3f} |",
        ]
    out += ["", "Sources: " + "; ".join(f"{r['case'].name}: {r['case'].source}" for r in results) + "."]
    worst = max(r["agreement"] for r in results)
    out.append(f"Both engines agree on these arms to {worst:.1e} (relative) before timing.")
    return "\n".join(out)


BUSY_LOOP = "while True:\n    pass\n"


def busy_core(case: Case, count: int, repeats: int) -> dict[str, dict[str, float]]:
    """The batch of ``count`` states with one other process spinning on one core, beside
    Pinocchio's loop in the same run: the thread count dynsimp picks per batch
    (:mod:`dynsimp.core.threads`), and every thread numba has (the choice switched off).
    Per operation, the median ns per state of each."""
    from dynsimp.core import threads

    robot, model = case.robot, case.model
    data = model.createData()
    q, qd, x = states(case, count)
    ours = {
        "GIM": lambda: dynsimp.gim(robot, q),
        "ID": lambda: dynsimp.inverse_dynamics(robot, q, qd, x),
        "FD": lambda: dynsimp.forward_dynamics(robot, q, qd, x),
    }
    loops = {
        "GIM": lambda: [pin.crba(model, data, a) for a in q],
        "ID": lambda: [pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, x, strict=True)],
        "FD": lambda: [pin.aba(model, data, a, b, c) for a, b, c in zip(q, qd, x, strict=True)],
    }
    every = str(numba.get_num_threads())

    def fixed(call: Callable[[], object], count: str) -> Callable[[], object]:
        def run() -> object:
            saved, threads.FIXED = threads.FIXED, count
            try:
                return call()
            finally:
                threads.FIXED = saved

        return run

    busy = subprocess.Popen([sys.executable, "-c", BUSY_LOOP])
    try:
        time.sleep(0.5)  # let it start spinning
        out = {}
        for op in OPERATIONS:
            calls = {"chosen": ours[op], "all threads": fixed(ours[op], every), "one thread": fixed(ours[op], "1"),
                     "pin": loops[op]}
            times = timed_turns(calls, dict.fromkeys(calls, count), repeats)
            out[op] = {k: statistics.median(v) for k, v in times.items()}
            # the fastest turn of each: the moments when little but the spinning process ran
            out[op].update({f"best {k}": min(v) for k, v in times.items()})
            out[op]["threads chosen"] = float(threads.batch_threads())
    finally:
        busy.kill()
        busy.wait()
    return out


def busy_report(case: Case, rows: dict[str, dict[str, float]], count: int) -> str:
    lines = [
        f"### One core busy: batch of {count:,} {case.name} states beside Pinocchio's loop, same run",
        "",
        "A second process spins on one core throughout (`python -c 'while True: pass'`). *chosen*: the",
        "thread count dynsimp picks per batch from the free cores (`dynsimp.core.threads`); *all threads*:",
        f"the choice switched off (Numba's static split on {numba.get_num_threads()} threads, as before issue 20);",
        "*one thread*: the one-thread driver (`DYNSIMP_THREADS=1`).",
        f"Threading layer: {numba.threading_layer()}.",
        "",
        "Medians of the repeats, taken in turns:",
        "",
        "| operation | chosen (us/state) | all threads (us/state) | one thread (us/state) "
        "| Pinocchio loop (us/state) | speed-up chosen | speed-up all threads | speed-up one thread |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for prefix in ("", "best "):
        if prefix:
            header = lines[-len(rows) - 2 : -len(rows)]
            lines += ["", "The fastest of the repeats of each (the moments when little but the spinning process ran):",
                      "", *header]
        for op, r in rows.items():
            c, a, o, p = (r[prefix + k] for k in ("chosen", "all threads", "one thread", "pin"))
            lines.append(
                f"| {op} | {c / 1e3:.3f} | {a / 1e3:.3f} | {o / 1e3:.3f} | {p / 1e3:.3f} "
                f"| {p / c:.1f}x | {p / a:.1f}x | {p / o:.1f}x |"
            )
    return "\n".join(lines)


def one_thread_cpu(case: Case, count: int, repeats: int) -> dict[str, dict[str, float]]:
    """The batch of ``count`` states on one thread (``DYNSIMP_THREADS=1``) beside Pinocchio's loop,
    timed in CPU seconds of this process (``time.process_time``), in turns: time the process
    waits while other processes hold the cores does not count, so on a loaded machine this gives
    the ratio one core gives when it is free. Per operation: median and fastest ns per state."""
    from dynsimp.core import threads

    robot, model = case.robot, case.model
    data = model.createData()
    q, qd, x = states(case, count)
    calls = {
        "GIM": (lambda: dynsimp.gim(robot, q), lambda: [pin.crba(model, data, a) for a in q]),
        "ID": (
            lambda: dynsimp.inverse_dynamics(robot, q, qd, x),
            lambda: [pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, x, strict=True)],
        ),
        "FD": (
            lambda: dynsimp.forward_dynamics(robot, q, qd, x),
            lambda: [pin.aba(model, data, a, b, c) for a, b, c in zip(q, qd, x, strict=True)],
        ),
    }
    saved, threads.FIXED = threads.FIXED, "1"
    out: dict[str, dict[str, float]] = {}
    try:
        for op, (ours, theirs) in calls.items():
            ours(), theirs()  # warm-up
            times: dict[str, list[float]] = {"ours": [], "pin": []}
            for _ in range(repeats):
                for key, call in (("ours", ours), ("pin", theirs)):
                    start = time.process_time_ns()
                    call()
                    times[key].append((time.process_time_ns() - start) / count)
            out[op] = {f"{k} median": statistics.median(v) for k, v in times.items()}
            out[op].update({f"{k} best": min(v) for k, v in times.items()})
    finally:
        threads.FIXED = saved
    return out


def one_thread_report(case: Case, rows: dict[str, dict[str, float]], count: int, command: str) -> str:
    lines = [
        f"### One thread, CPU time: batch of {count:,} {case.name} states beside Pinocchio's loop",
        "",
        "| operation | dynsimp median (us/state) | Pinocchio median | speed-up | dynsimp best | Pinocchio best "
        "| speed-up best |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for op, r in rows.items():
        a, b, c, d = r["ours median"], r["pin median"], r["ours best"], r["pin best"]
        us_a, us_b, us_c, us_d = (f"{v / 1e3:.3f}" for v in (a, b, c, d))
        cells = (op, us_a, us_b, f"{b / a:.1f}x", us_c, us_d, f"{d / c:.1f}x")
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"Load average {os.getloadavg()[0]:.1f} at the end ({os.cpu_count()} cores). Command: `{command}`."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=9, help="repeats per figure; medians are reported")
    parser.add_argument("--states", type=int, default=10_000, help="states in the batch")
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/benchmarks.md alone")
    parser.add_argument("--no-serial", action="store_true", help="skip the one-thread batch timings")
    parser.add_argument("--no-profile", action="store_true", help="skip the single-call breakdown")
    parser.add_argument("--busy-only", action="store_true", help="only the one-core-busy row (Panda), printed")
    parser.add_argument(
        "--one-thread-cpu",
        action="store_true",
        help="only Panda's batches on one thread against Pinocchio's loop in CPU time (for a loaded machine), printed",
    )
    args = parser.parse_args(argv)
    if args.one_thread_cpu:
        panda = cases()[-1]
        again = " ".join([Path(sys.executable).name, "benchmarks/bench_dynamics.py", *(argv or sys.argv[1:])])
        print(one_thread_report(panda, one_thread_cpu(panda, args.states, args.repeats), args.states, again))
        return 0
    if args.busy_only:
        panda = cases()[-1]
        busy = busy_report(panda, busy_core(panda, args.states, args.repeats), args.states)
        again = " ".join([Path(sys.executable).name, "benchmarks/bench_dynamics.py", *(argv or sys.argv[1:])])
        busy += f"\n\nLoad average {os.getloadavg()[0]:.1f} at the end ({os.cpu_count()} cores). Regenerate: `{again}`."
        print(busy)
        if not args.no_write:
            write_section("dynamics-busy-bench", busy)
        return 0
    args.load_before = os.getloadavg()[0]
    python = Path(sys.executable)
    if python.is_relative_to(ROOT):  # the project's venv: say it as typed from the repository root
        python = python.relative_to(ROOT)
    command = " ".join([str(python), "benchmarks/bench_dynamics.py", *(argv if argv is not None else sys.argv[1:])])
    results = []
    for case in cases():
        print(f"timing {case.name} (n={case.dof}) ...", file=sys.stderr, flush=True)
        results.append(measure(case, args.states, args.repeats, serial=not args.no_serial))
    profile = small = None
    if not args.no_profile:
        panda = next(r["case"] for r in results if r["case"].name == "Panda")
        profile = profile_single(panda, args.repeats)
        small = small_batch(panda, args.repeats)
    text = report(results, profile, small, args, command)
    panda = next(r["case"] for r in results if r["case"].name == "Panda")
    busy = busy_report(panda, busy_core(panda, args.states, args.repeats), args.states)
    print(busy)
    if not args.no_write:
        write_section("dynamics-busy-bench", busy + f"\n\nRegenerate: `{command}`.")
    print(text)
    if not args.no_write:
        write_section("dynamics-bench", text)
        print(f"\nwrote the dynamics section of {DOC.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
