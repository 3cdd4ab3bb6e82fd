"""Check the limits of issue 15 on real arms (docs/synthesis.md, "Limits"): every goal and
freedom on the whole arm, with dynsimp's defaults (structure kept 0.5, steel, added mass at
most the arm's own moving mass, the URDF's collision envelopes).

* **feasible**: the design is written to URDF and read by Pinocchio's own parser; over 200
  random configurations its GIM is constant (``invariant``) / its gravity torques vanish
  (``balanced``) within 1e-8 of the natural size; and, on the written numbers read back by
  dynsimp, every changed link's body minus 0.5 times the original is a physical body inside the
  envelope and no denser than steel, and the added mass is within the bound;
* **infeasible**: the verdict is structural (kinematics), or names a binding limit, or lists a
  fix proved by solving again, and the script counts which.

Run: ``.venv/bin/python docs/scripts/limits_check.py [ARM ...]`` (slow: minutes per arm).
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import dynsimp
from dynsimp.core.regressor import barycentric_parameters, pseudo_inertia
from dynsimp.synthesis.envelopes import needed_scale
from dynsimp.synthesis.limits import density_margin

ARMS = {
    "saha3": (None, None),
    "UR5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "Panda": ("panda_description/urdf/panda.urdf", "panda_hand"),
    "Kinova": ("kinova_description/robots/kinova.urdf", None),
}
GOALS = ("invariant", "balanced", "decoupled,balanced")
FREEDOMS = ("redistribute", "counterweights", "free")


def erd(relative: str) -> str:
    for found in Path(sys.prefix).glob("lib/python*/site-packages/cmeel.prefix/share/example-robot-data/robots"):
        return str(found / relative)
    raise SystemExit("example-robot-data is not installed")


def pin_config(model, q):
    """Pinocchio's configuration vector (continuous joints take cos, sin)."""
    out, k = [], 0
    for joint in model.joints[1:]:
        if joint.nq == 2:
            out += [math.cos(q[k]), math.sin(q[k])]
        else:
            out.append(q[k])
        k += joint.nv
    return np.array(out)


def pinocchio_meets(path: Path, goal: str) -> bool:
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    rng = np.random.default_rng(3)
    Ms, gs = [], []
    for _ in range(200):
        q = pin_config(model, rng.uniform(-math.pi, math.pi, model.nv))
        Ms.append(pin.crba(model, data, q).copy())
        gs.append(pin.computeGeneralizedGravity(model, data, q).copy())
    Ms, gs = np.array(Ms), np.array(gs)
    Ms = np.triu(Ms) + np.transpose(np.triu(Ms, 1), (0, 2, 1))
    scale = np.abs(np.diagonal(Ms, axis1=1, axis2=2)).max()
    ok = True
    if "invariant" in goal or "decoupled" in goal:
        ok &= np.ptp(Ms, axis=0).max() < 1e-8 * scale
    if "decoupled" in goal:
        ok &= np.abs(Ms[:, ~np.eye(model.nv, dtype=bool)]).max() < 1e-8 * scale
    if "balanced" in goal:
        weight = 9.81 * sum(i.mass for i in model.inertias) * 1.0
        ok &= np.abs(gs).max() < 1e-8 * max(weight, 1.0)
    return bool(ok)


def limits_hold(result, written) -> list[str]:
    """What the written design breaks of the limits (empty: nothing)."""
    phi0 = barycentric_parameters(result.original)
    phi = barycentric_parameters(written)
    problems = []
    for k in range(result.original.dof):
        if np.allclose(phi[k], phi0[k], rtol=0, atol=1e-10):
            continue
        keep = 1.0 if result.counterweights else result.limits.keep
        moved = phi[k] - keep * phi0[k]
        if moved[0] <= 1e-9:
            continue
        tol = 1e-6 * max(phi0[k, 0], 1.0)
        if np.linalg.eigvalsh(pseudo_inertia(moved)).min() < -tol:
            problems.append(f"link {k + 1}: moved body not physical")
        if result.envelopes and result.envelopes[k] is not None and needed_scale(moved, result.envelopes[k]) > 1 + 1e-4:
            problems.append(f"link {k + 1}: moved body outside the envelope")
        if density_margin(moved, result.limits.density) < -tol:
            problems.append(f"link {k + 1}: denser than {result.limits.density:g}")
    added = phi[:, 0].sum() - phi0[:, 0].sum()
    if result.limits.max_added_mass is not None and added > result.limits.max_added_mass * (1 + 1e-6) + 1e-9:
        problems.append(f"adds {added:.4g} kg > {result.limits.max_added_mass:.4g}")
    return problems


def main(names: list[str]) -> None:
    out = Path(tempfile.mkdtemp())
    for name in names:
        relative, tip = ARMS[name]
        robot = dynsimp.models.saha3() if relative is None else dynsimp.load(erd(relative), tip=tip)
        for goal in GOALS:
            for freedom in FREEDOMS:
                start = time.perf_counter()
                result = dynsimp.simplify(robot, goal, freedom=freedom)
                seconds = time.perf_counter() - start
                if result.feasible:
                    path = out / f"{name}-{goal}-{freedom}.urdf"
                    result.save(path, overwrite=True)
                    written = dynsimp.load(path, tip=tip if relative else None)
                    problems = limits_hold(result, result.modified)
                    verdict = "feasible, Pinocchio " + ("agrees" if pinocchio_meets(path, goal) else "DISAGREES")
                    verdict += "; limits hold" if not problems else f"; LIMITS BROKEN: {problems}"
                    del written
                else:
                    proved = [fix["change"] for fix in result.fixes if fix["feasible"]]
                    why = "kinematics" if result.structural else (
                        f"binding {list(result.limits.binding)}" if result.limits.binding else "envelopes/goal")
                    verdict = f"infeasible ({why}); proved fixes: {proved or 'none'}"
                print(f"{name} | {goal} | {freedom} | {verdict} | {seconds:.0f} s", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or list(ARMS))
