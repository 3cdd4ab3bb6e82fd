"""What envelopes cost: ``dynsimp.simplify`` with and without them, on the seed arm and on real arms.

Each case runs once with the default envelopes and once with ``envelopes=False`` in the same
process (after a warm-up that compiles the kernels), and the ratio is reported; with envelopes
the time includes reading the collision meshes. Writes the ``envelopes-bench`` section of
docs/benchmarks.md.

Run: ``.venv/bin/python benchmarks/bench_envelopes.py``
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import dynsimp
from dynsimp.io.geometry import parse_envelope_option

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from doc_sections import write_section


def cases():
    from robot_data import _erd_root

    root = _erd_root()
    yield "saha3 --goal invariant", dynsimp.models.saha3(), "invariant", {}
    link, box = parse_envelope_option("2:box:0.96,0.72,0.12:-0.4,0,0")
    yield "saha3 --goal invariant --envelope 2:box:0.96,0.72,0.12:-0.4,0,0", dynsimp.models.saha3(), "invariant", {
        link: box
    }
    if root is not None:
        ur5 = dynsimp.load(root / "ur_description/urdf/ur5_robot.urdf", tip="tool0")
        yield "ur5_robot.urdf --tip tool0 --goal balanced", ur5, "balanced", {}
        panda = dynsimp.load(root / "panda_description/urdf/panda.urdf", tip="panda_link8")
        yield "panda.urdf --tip panda_link8 --goal balanced", panda, "balanced", {}


def verdict(result) -> str:
    if result.feasible:
        return "feasible"
    if result.envelope_growth is not None:
        return f"needs envelopes x{result.envelope_growth['scale']:.3g}"
    return "infeasible"


def main() -> None:
    dynsimp.simplify(dynsimp.models.planar2r(), "invariant", configurations=200)  # compile, warm up
    rows = []
    for label, robot, goal, overrides in cases():
        times, verdicts = [], []
        for on in (False, True):
            start = time.perf_counter()
            result = dynsimp.simplify(robot, goal, envelopes=on, envelope_overrides=overrides)
            times.append(time.perf_counter() - start)
            verdicts.append(verdict(result))
        rows.append((label, *times, times[1] / times[0], *verdicts))
        print(rows[-1], flush=True)
    lines = [
        "## Envelopes: what they cost (`benchmarks/bench_envelopes.py`)",
        "",
        "`dynsimp.simplify` (10,000-configuration verification included) once without and once with the",
        "default envelopes, same process, kernels compiled; with envelopes the time includes reading the",
        "collision meshes. Wall-clock seconds on this machine (shared cores, so expect noise).",
        "",
        "| case | no envelopes (s) | envelopes (s) | ratio | verdict without | verdict with |",
        "|---|---:|---:|---:|---|---|",
    ]
    lines += [f"| `{r[0]}` | {r[1]:.2f} | {r[2]:.2f} | {r[3]:.2f} | {r[4]} | {r[5]} |" for r in rows]
    write_section("envelopes-bench", "\n".join(lines))


if __name__ == "__main__":
    main()
