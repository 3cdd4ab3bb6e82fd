"""Generate the real-arm verdict table of docs/synthesis.md (the ``real-arm-verdicts`` section):
every goal on every contiguous joint block of UR5, Panda and Z1 (example-robot-data), with a
1 kg point payload at the last link's frame origin, without envelopes.

Every verdict is checked here, independently of the code that reached it, and the script stops
with an error if one does not hold:

* **feasible**: the design is written to URDF, read by Pinocchio's own parser, a 1 kg body is
  attached at the payload point, and over 200 random configurations the block's GIM elements are
  constant (``invariant``), also off-diagonal zero (``decoupled``), or the block's gravity
  torques zero (``balanced``), each within 1e-8 of the natural size, at payloads 0 and 1 kg;
* **infeasible**: the verdict must be certified (``result.certified``): by the convex program,
  or exactly by linear algebra (kept data, payload).

Run: ``.venv/bin/python docs/scripts/real_arm_verdicts.py [ARM ...]`` (several minutes).
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

import dynsimp
from dynsimp.synthesis import simplify
from dynsimp.synthesis.requirements import sample_configurations

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from doc_sections import write_section

DOC = Path(__file__).resolve().parents[1] / "synthesis.md"
ARMS = {
    "UR5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "Panda": ("panda_description/urdf/panda.urdf", "panda_hand"),
    "Z1": ("z1_description/urdf/z1.urdf", None),
}
GOALS = ("invariant", "decoupled", "balanced")
PAYLOAD = 1.0
TOL = 1e-8


def erd(relative: str) -> str:
    for found in Path(sys.prefix).glob("lib/python*/site-packages/cmeel.prefix/share/example-robot-data/robots"):
        return str(found / relative)
    raise SystemExit("example-robot-data is not installed")


def pin_config(model: pin.Model, q: np.ndarray) -> np.ndarray:
    out = []
    for joint, qk in zip(list(model.joints)[1:], q, strict=True):
        out += [math.cos(qk), math.sin(qk)] if joint.nq == 2 else [qk]
    return np.array(out)


def check_design(result, robot, first: int, last: int, goal: str) -> None:
    """Pinocchio on the written URDF, with the payload at 0 and PAYLOAD kg."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "design.urdf"
        result.save(path)
        model = pin.buildModelFromUrdf(str(path))
    if model.njoints - 1 > robot.dof:  # joints beyond the tip (Panda's fingers): fixed at 0, as dynsimp's tip=
        model = pin.buildReducedModel(model, list(range(robot.dof + 1, model.njoints)), pin.neutral(model))
    model.armature = np.array([j.armature for j in robot.joints])
    post = robot.placements[-1][2]  # link frame of the last link, from its joint frame
    point = post[:3, 3]
    carried = model.copy()
    carried.appendBodyToJoint(model.njoints - 1, pin.Inertia(PAYLOAD, point, np.zeros((3, 3))), pin.SE3.Identity())
    rng = np.random.default_rng(3)
    Q = sample_configurations(robot, 200, rng)
    block = slice(first - 1, last)
    for m in (model, carried):
        data = m.createData()
        Ms = np.array([pin.crba(m, data, pin_config(m, q)) for q in Q])
        Ms = np.triu(Ms) + np.transpose(np.triu(Ms, 1), (0, 2, 1))
        gs = np.array([pin.computeGeneralizedGravity(m, data, pin_config(m, q)) for q in Q])
        scale = np.abs(np.diagonal(Ms, axis1=1, axis2=2)).max()
        B = Ms[:, block, block]
        if goal in ("invariant", "decoupled") and np.ptp(B, axis=0).max() > TOL * scale:
            raise SystemExit(f"{robot.name} {goal} joints {first}-{last}: the block varies (Pinocchio)")
        if goal == "decoupled":
            off = B[:, ~np.eye(last - first + 1, dtype=bool)]
            if off.size and np.abs(off).max() > TOL * scale:
                raise SystemExit(f"{robot.name} decoupled joints {first}-{last}: coupling left (Pinocchio)")
        weight = 9.81 * sum(i.mass for i in m.inertias) * 1.0
        if goal == "balanced" and np.abs(gs[:, block]).max() > TOL * weight:
            raise SystemExit(f"{robot.name} balanced joints {first}-{last}: gravity torque left (Pinocchio)")


def main(names: list[str]) -> None:
    rows = []
    for name in names:
        relative, tip = ARMS[name]
        robot = dynsimp.load(erd(relative), tip=tip)
        n = robot.dof
        for goal in GOALS:
            freedom = "counterweights" if goal == "balanced" else "redistribute"
            cells = []
            for first in range(1, n + 1):
                for last in range(first, n + 1):
                    result = simplify(robot, goal, freedom=freedom, joints=f"{first}-{last}", payload=f"{PAYLOAD}",
                                      configurations=2000)
                    if result.feasible:
                        check_design(result, robot, first, last, goal)
                        cells.append(f"**{first}-{last}**")
                    elif not result.certified:
                        raise SystemExit(f"{name} {goal} {first}-{last}: infeasible but not certified")
                    print(name, goal, first, last, result.feasible, flush=True)
            feasible = ", ".join(cells) or "none"
            rows.append(f"| {name} ({n} joints) | {goal} ({freedom}) | {feasible} |")
    text = "\n".join(
        [
            "### Real arms: which joint blocks can meet which goal",
            "",
            f"Every contiguous joint block of each arm, a {PAYLOAD:g} kg point payload at the last link's frame "
            "origin (mass 0..1 kg), links outside the block kept, no envelopes (that part of the issue is separate). "
            "Listed: the blocks found **feasible**, each design checked by Pinocchio on the written URDF at payloads "
            "0 and 1 kg; every other block is infeasible with a certified verdict. Generated and checked by "
            "`docs/scripts/real_arm_verdicts.py`.",
            "",
            "| arm | goal (freedom) | feasible joint blocks |",
            "|---|---|---|",
            *rows,
        ]
    )
    write_section("real-arm-verdicts", text, doc=DOC)


if __name__ == "__main__":
    main(sys.argv[1:] or list(ARMS))
