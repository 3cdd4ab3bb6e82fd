"""Generated C against dynsimp's compiled batch kernels and Pinocchio, and operation counts.

    .venv/bin/python benchmarks/bench_codegen.py             # measure, print, update docs/benchmarks.md
    .venv/bin/python benchmarks/bench_codegen.py --no-write --repeats 3

Speed: ``dynsimp codegen`` C of Panda's GIM and inverse dynamics (example-robot-data URDF,
``tip="panda_hand"``), built with the system compiler, called once on a batch of 10,000 random
states through ctypes, against dynsimp's batch kernels (``dynsimp.gim(robot, Q)``, one call) and
Pinocchio's ``crba``/``rnea`` in a Python loop over the same states, contenders timed in turns,
median of ``--repeats``. Both sides at one thread (Numba limited to one thread; the C built
without OpenMP) and at two threads (Numba's default here; the C built with ``-fopenmp``, timed in
a child process so that the two thread pools do not compete for the cores). Before timing, the C
must agree with dynsimp to 1e-12.

Counts: operations per state of the generated code for the built-in arms, UR5 and Panda, for
designs written by ``simplify``, and for a *generic twin* of each arm (same joint types, every
placement, axis, mass centre and inertia generic, so no product vanishes), which is what a
general recursive Newton-Euler costs in the same program form.

Only the section between the ``codegen-bench`` markers of docs/benchmarks.md is rewritten.
"""

from __future__ import annotations

import argparse
import ctypes
import datetime as dt
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from doc_sections import write_section

import dynsimp
from dynsimp.model import DHRow, Inertial, Joint, Link, Robot

FLAGS = ["-std=c99", "-O3", "-march=native", "-mprefer-vector-width=512", "-ffp-contract=fast"]
TARGET = 2.0  # generated C at least 2x faster than dynsimp's batch kernels (Panda)
PANDA = ("panda_description/urdf/panda.urdf", "panda_hand")
UR5 = ("ur_description/urdf/ur5_robot.urdf", "tool0")


def robots_dir() -> Path:
    import glob

    found = sorted(glob.glob(sys.prefix + "/**/share/example-robot-data/robots", recursive=True))
    if not found:
        sys.exit("example-robot-data is not installed")
    return Path(found[0])


def load(spec: tuple[str, str]) -> Robot:
    return dynsimp.load(robots_dir() / spec[0], tip=spec[1])


def build(robot: Robot, directory: Path, openmp: bool) -> ctypes.CDLL | None:
    """Generate and compile; load the library unless it is the OpenMP one (timed in a child
    process, so that its runtime never shares this process with Numba's threads)."""
    code = dynsimp.codegen(robot, "gim,id", "c", prefix="arm", analytic=False)
    code.write(directory, force=True)
    library = directory / ("libarm_omp.so" if openmp else "libarm.so")
    sources = [str(directory / f) for f in code.files if f.endswith(".c")]
    subprocess.run(["cc", *FLAGS, *(["-fopenmp"] if openmp else []), "-shared", "-fPIC", "-o", str(library),
                    *sources, "-lm"], check=True)
    return None if openmp else ctypes.CDLL(str(library))


def states(n: int, count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, (count, n)), rng.uniform(-2, 2, (count, n)), rng.uniform(-2, 2, (count, n))


def c_calls(lib: ctypes.CDLL, q, qd, x):
    N, n = q.shape
    M, tau = np.empty((N, n, n)), np.empty((N, n))

    def ptr(a):
        return a.ctypes.data_as(ctypes.c_void_p)

    lib.arm_gim_batch.restype = lib.arm_inverse_dynamics_batch.restype = None
    return (
        {"GIM": lambda: lib.arm_gim_batch(ctypes.c_long(N), ptr(q), ptr(M)),
         "ID": lambda: lib.arm_inverse_dynamics_batch(ctypes.c_long(N), ptr(q), ptr(qd), ptr(x), ptr(tau))},
        M,
        tau,
    )


def turns(calls: dict, count: int, repeats: int) -> dict[str, tuple[float, float]]:
    """(median, best) ns per state of each call, the calls timed in turns within every repeat."""
    import time

    times = {k: [] for k in calls}
    for call in calls.values():
        call()
    for _ in range(repeats):
        for key, call in calls.items():
            start = time.perf_counter_ns()
            call()
            times[key].append((time.perf_counter_ns() - start) / count)
    return {k: (statistics.median(v), min(v)) for k, v in times.items()}


def child(directory: str, count: int, repeats: int) -> None:
    """Time the OpenMP build alone in this process; print JSON."""
    robot = load(PANDA)
    lib = ctypes.CDLL(str(Path(directory) / "libarm_omp.so"))
    q, qd, x = states(robot.dof, count)
    calls, _, _ = c_calls(lib, q, qd, x)
    print(json.dumps(turns(calls, count, repeats)))  # keys GIM, ID


def speed(count: int, repeats: int) -> dict:
    import numba
    import pinocchio as pin

    robot = load(PANDA)
    path = robots_dir() / PANDA[0]
    model = pin.buildModelFromUrdf(str(path))
    model = pin.buildReducedModel(model, [model.getJointId(j) for j in ("panda_finger_joint1", "panda_finger_joint2")],
                                  pin.neutral(model))
    data = model.createData()
    q, qd, x = states(robot.dof, count)
    out: dict = {"threads": numba.get_num_threads(), "load_before": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory() as tmp:
        lib = build(robot, Path(tmp), openmp=False)
        build(robot, Path(tmp), openmp=True)
        calls, M, tau = c_calls(lib, q, qd, x)
        for call in calls.values():
            call()
        M_ref, tau_ref = dynsimp.gim(robot, q), dynsimp.inverse_dynamics(robot, q, qd, x)
        out["agreement"] = max(float(np.abs(M - M_ref).max() / np.abs(M_ref).max()),
                               float(np.abs(tau - tau_ref).max() / np.abs(tau_ref).max()))
        if out["agreement"] > 1e-12:
            sys.exit(f"generated C and dynsimp differ by {out['agreement']:.2e}")
        rows = [q[s] for s in range(count)]

        def pin_loop(op):
            if op == "GIM":
                return lambda: [pin.crba(model, data, r) for r in rows]
            return lambda: [pin.rnea(model, data, q[s], qd[s], x[s]) for s in range(count)]

        contenders = {
            ("GIM", "c1"): calls["GIM"], ("ID", "c1"): calls["ID"],
            ("GIM", "dynsimp"): lambda: dynsimp.gim(robot, q),
            ("ID", "dynsimp"): lambda: dynsimp.inverse_dynamics(robot, q, qd, x),
            ("GIM", "pin"): pin_loop("GIM"), ("ID", "pin"): pin_loop("ID"),
        }
        timed = turns(contenders, count, repeats)
        # one thread: the same lane kernels on the calling thread, as dynsimp runs a one-chunk batch
        from dynsimp.core.gim import gim_serial
        from dynsimp.core.inverse_dynamics import inverse_dynamics_serial
        from dynsimp.core.packing import packed

        pk = packed(robot)
        M1, tau1 = np.empty_like(M), np.empty_like(tau)
        serial = {("GIM", "dynsimp1"): lambda: gim_serial(pk.jtype, pk.P, q, M1),
                  ("ID", "dynsimp1"): lambda: inverse_dynamics_serial(pk.jtype, pk.P, pk.gravity, q, qd, x, tau1)}
        timed1 = turns({**serial, ("GIM", "c1"): calls["GIM"], ("ID", "c1"): calls["ID"]}, count, repeats)
        if not (np.allclose(M1, M_ref, rtol=0, atol=1e-12 * np.abs(M_ref).max())
                and np.allclose(tau1, tau_ref, rtol=0, atol=1e-12 * np.abs(tau_ref).max())):
            sys.exit("dynsimp's serial lane kernels disagree with dynsimp.gim / inverse_dynamics")
        # passive waiting: on a shared machine a spinning OpenMP thread only takes a core from the other
        env = {**os.environ, "OMP_NUM_THREADS": str(out["threads"]), "OMP_WAIT_POLICY": "passive"}
        result = subprocess.run([sys.executable, __file__, "--child", tmp, "--states", str(count),
                                 "--repeats", str(repeats)], check=True, capture_output=True, text=True, env=env)
        omp = json.loads(result.stdout.strip().splitlines()[-1])
    out["load_after"] = os.getloadavg()[0]
    for op in ("GIM", "ID"):
        # the one-thread C is timed in both rounds; the round beside the serial kernels is used
        out[op] = {"c1": timed1[(op, "c1")], "c2": omp[op], "dynsimp": timed[(op, "dynsimp")],
                   "dynsimp1": timed1[(op, "dynsimp1")], "pin": timed[(op, "pin")]}
    return out


def generic_twin(robot: Robot, seed: int = 1) -> Robot:
    """The same joint types in standard DH with every number generic (twist, length, offset, joint
    angle offset, mass centre, a full inertia tensor): no product vanishes and nothing is
    constant, as a general recursion sees an arm (any serial chain has a DH description)."""
    rng = np.random.default_rng(seed)
    joints, links = [], []
    for k, joint in enumerate(robot.joints):
        row = DHRow(a=rng.uniform(0.05, 0.4), alpha=rng.uniform(0.3, 1.2), b=rng.uniform(0.05, 0.3),
                    theta=rng.uniform(0.3, 1.2))
        joints.append(Joint(f"j{k + 1}", joint.type, dh=row))
        rotation = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        inertia = rotation @ np.diag(rng.uniform(0.01, 0.02, 3)) @ rotation.T
        links.append(Link(f"l{k + 1}", Inertial.from_tensor(rng.uniform(1, 3), rng.uniform(0.02, 0.2, 3), inertia)))
    return Robot(f"{robot.name}-generic", tuple(joints), tuple(links), "standard")


def counts() -> list[dict]:
    arms = [(name, getattr(dynsimp.models, name)()) for name in dynsimp.models.names()]
    arms += [("UR5", load(UR5)), ("Panda", load(PANDA))]
    designs = [("planar2r", "invariant,balanced", "counterweights"), ("saha3", "invariant", "redistribute"),
               ("saha3", "invariant,balanced", "counterweights")]
    rows = []
    for name, robot in arms:
        rows.append(_row(name, "original", robot))
        for design_of, goal, freedom in designs:
            if design_of == name:
                result = dynsimp.simplify(robot, goal, freedom=freedom, envelopes=False)
                if result.feasible:
                    rows.append(_row(name, f"simplified: {goal} ({freedom})", result.modified))
        rows.append(_row(name, "generic twin (general recursion)", generic_twin(robot), analytic=False))
    return rows


def _row(name: str, variant: str, robot: Robot, analytic: bool = True) -> dict:
    import time

    start = time.perf_counter()
    code = dynsimp.codegen(robot, "gim,gravity,id,fd,coriolis", "c", analytic=analytic)
    seconds = time.perf_counter() - start
    deviation = max(code.verify(states=50).values())
    if deviation > 1e-9:
        sys.exit(f"{name} {variant}: generated code deviates by {deviation:.2e}")
    return {"arm": name, "n": robot.dof, "variant": variant, "deviation": deviation, "seconds": seconds,
            **{f.what: (f.mul, f.add, f.trig, f.div) for f in code.functions}}


def render(speed_data: dict, rows: list[dict], repeats: int, count: int) -> str:
    import pinocchio as pin

    now = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "## Generated code: speed (Panda) and operation counts",
        "",
        f"Measured {now} with `.venv/bin/python benchmarks/bench_codegen.py`.",
        "",
        f"- CPU: {_cpu()}; `nproc` = {os.cpu_count()}; C built with `cc {' '.join(FLAGS)}` "
        f"({_cc_version()}); Python {platform.python_version()}, Pinocchio {pin.__version__}",
        f"- one call on a batch of {count} random Panda states (µs per state, median of {repeats} repeats, "
        "contenders in turns); the generated C agrees with dynsimp to "
        f"{speed_data['agreement']:.1e} (relative) on these states before timing; 1-minute load average "
        f"{speed_data['load_before']:.2f} before, {speed_data['load_after']:.2f} after (other processes share the "
        "cores: at two threads a contender waits for whichever thread is descheduled)",
        "",
        "µs per state, median of the repeats (in brackets: the fastest repeat, what the code does when no other "
        "process wants the cores). Speed-up = dynsimp's batch kernels / generated C, from the medians (in brackets: "
        "from the fastest repeats). dynsimp at one thread is its lane kernels on the calling thread "
        "(`gim_serial`, `inverse_dynamics_serial` of `dynsimp.core`: what `dynsimp.gim` runs for a one-chunk batch), "
        "timed in turns with the one-thread C; at two threads it is `dynsimp.gim(robot, Q)` as a user calls it, "
        "timed in turns with Pinocchio.",
        "",
        f"| op | generated C, 1 thread | generated C, {speed_data['threads']} threads (OpenMP) | dynsimp batch, "
        f"1 thread | dynsimp batch, {speed_data['threads']} threads | Pinocchio Python loop | speed-up, 1 thread "
        f"each | speed-up, {speed_data['threads']} threads each | C 1 thread vs dynsimp {speed_data['threads']} "
        "threads | C vs Pinocchio |",
        "| --- | -: | -: | -: | -: | -: | -: | -: | -: | -: |",
    ]
    verdicts = []
    for op in ("GIM", "ID"):
        med = {k: v[0] / 1000 for k, v in speed_data[op].items()}
        best = {k: v[1] / 1000 for k, v in speed_data[op].items()}
        one, two, cross = med["dynsimp1"] / med["c1"], med["dynsimp"] / med["c2"], med["dynsimp"] / med["c1"]
        one_b, two_b = best["dynsimp1"] / best["c1"], best["dynsimp"] / best["c2"]
        cross_b = best["dynsimp"] / best["c1"]
        fastest_c = min(med["c1"], med["c2"])
        cells = " | ".join(f"{med[k]:.3f} ({best[k]:.3f})" for k in ("c1", "c2", "dynsimp1", "dynsimp", "pin"))
        lines.append(f"| {op} | {cells} | {one:.1f}x ({one_b:.1f}x) | {two:.1f}x ({two_b:.1f}x) | "
                     f"{cross:.1f}x ({cross_b:.1f}x) | {med['pin'] / fastest_c:.0f}x |")
        verdicts.append(f"- {op}: generated C {one:.1f}x (fastest repeats: {one_b:.1f}x) faster than dynsimp's batch "
                        f"kernels at one thread each, {two:.1f}x ({two_b:.1f}x) at {speed_data['threads']} threads "
                        f"each (target >= {TARGET:g}x): **{_verdict(min(one, one_b), min(two, two_b))}**")
    lines += ["", *verdicts, ""]
    cores = os.cpu_count() or 1
    if max(speed_data["load_before"], speed_data["load_after"]) > cores:
        lines += [f"The machine was oversubscribed during this run (load average above {cores} on {cores} cores): the "
                  "two-thread figures of both contenders mostly measure waiting for a descheduled thread, so judge "
                  "by the one-thread columns (the section *Dynamics: dynsimp vs Pinocchio* above shows dynsimp's "
                  "batch kernels on a quieter machine).", ""]
    lines += [
        "### Operations per state (mul / add / sin+cos / div)",
        "",
        "Counted on the generated code (sign changes are free); flops per joint = (mul + add + div) / n. The "
        "generic twin has the arm's joint types in standard DH with every twist, length, offset and angle "
        "offset generic, mass centres off every axis and full inertia tensors, so nothing vanishes: it is what "
        "the same recursive Newton-Euler costs without the arm's structure, to compare with the general "
        "recursion's textbook figure of about 10^2 flops per joint. Simplified designs are written by "
        "`dynsimp.simplify` from the arm above them. Khalil and Kleinfinger's customized symbolic "
        "Newton-Euler (SYMORO) computes PUMA 560's full inverse dynamics in on the order of a few hundred "
        "multiplications and additions; the `puma560` rows are ours for that arm (dynsimp's built-in "
        "PUMA 560 data, see docs/models.md). Every program was checked against dynsimp's engine on 50 random "
        "states (largest deviation, relative to the batch's GIM, torque or acceleration scale); the last column "
        "is the time `dynsimp.codegen` took for all five functions (the analysis included when it is tried).",
        "",
        "| arm | n | variant | GIM | gravity | inverse dynamics | ID flops per joint | forward dynamics | Coriolis "
        "matrix | deviation | generated in |",
        "| --- | -: | --- | --- | --- | --- | -: | --- | --- | -: | -: |",
    ]

    def cell(c):
        return " / ".join(str(v) for v in c)

    for r in rows:
        ident = r["id"]
        per_joint = (ident[0] + ident[1] + ident[3]) / r["n"]
        lines.append(f"| {r['arm']} | {r['n']} | {r['variant']} | {cell(r['gim'])} | {cell(r['gravity'])} | "
                     f"{cell(ident)} | {per_joint:.0f} | {cell(r['fd'])} | {cell(r['coriolis'])} | "
                     f"{r['deviation']:.0e} | {r['seconds']:.2f} s |")
    return "\n".join(lines)


def _verdict(one: float, two: float) -> str:
    if min(one, two) >= TARGET:
        return "met"
    return "met at one thread, missed at two" if one >= TARGET else "missed"


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _cc_version() -> str:
    try:
        return subprocess.run(["cc", "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        return "cc"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--no-write", action="store_true")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.child, args.states, args.repeats)
        return
    speed_data = speed(args.states, args.repeats)
    rows = counts()
    text = render(speed_data, rows, args.repeats, args.states)
    print(text)
    if not args.no_write:
        write_section("codegen-bench", text)


if __name__ == "__main__":
    main()
