"""Check the limits of issue 15 on real arms (docs/synthesis.md, "Limits"), and stop with an
error at the first verdict that does not hold.

For each arm, every goal and freedom on the whole arm with dynsimp's defaults (structure kept
0.5, steel, added mass at most the arm's own moving mass, the URDF's collision envelopes), and
then **every fix each infeasible verdict lists as proved, applied** (its option text parsed and
passed to :func:`dynsimp.simplify` again), which is how feasible designs on the real arms arise:

* **infeasible**: the reason names what binds (the kinematics, a limit, or the envelopes), never
  "numerical difficulty"; and at least one fix is listed as proved by solving again, or else the
  fixes tried are listed ("tried, not enough"), and each, applied, gives no design either;
* **feasible** (each applied fix must be): the design is written to URDF and read by Pinocchio's
  own parser; over 200 random configurations the goal's GIM block is constant (``invariant``),
  also diagonal (``decoupled``), or its gravity torques vanish (``balanced``) within 1e-8 of the
  natural size. Then, on Pinocchio's numbers (each link's body moved into dynsimp's link frame):
  every changed link's design minus ``keep`` times the original (the counterweight with
  ``counterweights``) is a physical body (pseudo-inertia ``J >= 0``), inside its envelope
  (``tr(J Q) >= 0`` for quadrics built here from the envelope's own numbers), and no denser than
  the density (``tr(Sigma_c) >= (3/5) m r^2``, the ball of that mass and density, written out
  here); each counterweight is, in the file, one link whose inertia is that of its ``<visual>``
  box (``m (b^2 + c^2) / 12``) and whose mass over the box's volume is within the density, and
  whose eight corners (from its fixed joint's pose and the box's size in the file) are inside
  the envelope (every quadric, built here: for a box or cylinder envelope, the shape itself); and
  the added mass is within the bound.

The closed-loop arm (``palletizer``) is checked the same way on what its writer writes (the model
file, read back): the reduced GIM and gravity by Pinocchio (``tests/pin_loops.py``: CRBA and
generalized gravity on the null space of Pinocchio's own constraint Jacobian) over 60 assembled
states, the limits on the tree links read back, and each counterweight's box (its corners from
the result's position, orientation and sides) inside its tree link's envelope.

Run: ``.venv/bin/python docs/scripts/limits_check.py [ARM ...]`` (minutes per arm; the times are
printed).
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.linalg import null_space

import dynsimp
from dynsimp.io.urdf import to_urdf
from dynsimp.model import rpy_matrix
from dynsimp.synthesis.requirements import sample_configurations

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from real_arm_verdicts import envelope_quadrics, erd, pin_config, pin_model, pseudo_inertia

from fix_options import fix_arguments
from urdf_boxes import written_boxes

ARMS = {
    "saha3": (None, None),
    "UR5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "Panda": ("panda_description/urdf/panda.urdf", "panda_hand"),
    "Kinova": ("kinova_description/robots/kinova.urdf", None),
    "palletizer": (None, None),  # closed loop: checked by tests/pin_loops.py's Pinocchio reference
}
GOALS = ("invariant", "decoupled", "balanced", "invariant,balanced")
FREEDOMS = ("redistribute", "counterweights", "free")
TOL = 1e-8
#: tr(J Q) >= -INSIDE m, J >= -INSIDE m L^2: the program keeps its constraints to the solver's tolerance
INSIDE = 1e-6


def goal_holds(model: pin.Model, robot, goal: str, joints: tuple[int, ...]) -> str:
    """'' when Pinocchio finds the goal met on the block, else what is left."""
    data = model.createData()
    Q = sample_configurations(robot, 200, np.random.default_rng(3))
    Ms = np.array([pin.crba(model, data, pin_config(model, q)) for q in Q])
    Ms = np.triu(Ms) + np.transpose(np.triu(Ms, 1), (0, 2, 1))
    gs = np.array([pin.computeGeneralizedGravity(model, data, pin_config(model, q)) for q in Q])
    block = np.array(joints or range(1, robot.dof + 1)) - 1
    B = Ms[:, block][:, :, block]
    scale = np.abs(np.diagonal(Ms, axis1=1, axis2=2)).max()
    if ("invariant" in goal or "decoupled" in goal) and np.ptp(B, axis=0).max() > TOL * scale:
        return f"the GIM block varies by {np.ptp(B, axis=0).max():.3g}"
    off = B[:, ~np.eye(len(block), dtype=bool)]
    if "decoupled" in goal and off.size and np.abs(off).max() > TOL * scale:
        return "coupling left"
    weight = 9.81 * sum(i.mass for i in model.inertias)
    if "balanced" in goal and np.abs(gs[:, block]).max() > TOL * weight:
        return f"gravity torque {np.abs(gs[:, block]).max():.3g} N m left"
    return ""


def denser_than(J: np.ndarray, density: float) -> bool:
    """The ball bound, written out: tr(Sigma_c) >= (3/5) m r^2, r = (3 m / (4 pi rho))^(1/3)."""
    m = J[3, 3]
    central = np.trace(J[:3, :3]) - J[:3, 3] @ J[:3, 3] / m
    r = (3 * m / (4 * math.pi * density)) ** (1 / 3)
    return central < 0.6 * m * r**2 * (1 - 1e-6)


def counterweight_boxes(path: Path, density: float | None) -> list[str]:
    """Each counterweight link of the file: one body, a uniform box of its visual's size."""
    problems = []
    for link in ET.parse(path).getroot().findall("link"):
        if not link.get("name").endswith("_counterweight"):
            continue
        m = float(link.find("inertial/mass").get("value"))
        a, b, c = (float(v) for v in link.find("visual/geometry/box").get("size").split())
        got = {k: float(v) for k, v in link.find("inertial/inertia").attrib.items()}
        want = {"ixx": m * (b * b + c * c) / 12, "iyy": m * (a * a + c * c) / 12, "izz": m * (a * a + b * b) / 12}
        tol = 1e-6 * max(want.values()) + 1e-12 * m  # a flat box (no density limit): its thin sides' terms
        if any(abs(got[k] - v) > tol for k, v in want.items()) or any(abs(got[k]) > tol for k in ("ixy", "ixz", "iyz")):
            problems.append(f"{link.get('name')}: its inertia is not that of its box")
        if density is not None and m / (a * b * c) > density * (1 + 1e-5):
            problems.append(f"{link.get('name')}: {m:.4g} kg in a {a:.3g} x {b:.3g} x {c:.3g} m box is denser "
                            f"than {density:g}")
    return problems


CORNERS = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)])


def moved_body_problems(where: str, k: int, Jd: np.ndarray, Jo: np.ndarray, result, length: float) -> list[str]:
    """What is wrong with link ``k``'s (0-based) moved body, the design's pseudo-inertia ``Jd`` less
    the structure kept of the original's ``Jo`` (all of it with counterweights, none of a link
    redesigned whole): negative mass, not physical, outside the envelope, denser than the
    density. An unchanged link has nothing moved."""
    if np.abs(Jd - Jo).max() <= 1e-12 * max(np.abs(Jo).max(), 1e-300):
        return []
    limits = result.limits
    keep = 1.0 if result.freedom == "counterweights" else (0.0 if k in set(limits.whole) else limits.keep)
    env = result.envelopes[k] if result.envelopes else None
    density = limits.density
    moved = Jd - keep * Jo
    m = moved[3, 3]
    if m < -INSIDE * max(Jo[3, 3], 1.0):
        return [f"{where}: the moved body has negative mass {m:.3g}"]
    if m <= 1e-9 * max(Jo[3, 3], 1.0):
        return []
    problems = []
    D = np.diag([1 / length] * 3 + [1.0])
    if np.linalg.eigvalsh(D @ moved @ D).min() < -INSIDE * max(m, Jo[3, 3]):
        problems.append(f"{where}: the moved body is not physical")
    if env is not None:
        worst = min(float(np.sum(moved * Q)) for Q in envelope_quadrics(env)) / m
        if worst < -INSIDE:
            problems.append(f"{where}: the moved body leaves its envelope (tr(JQ)/m = {worst:.3g})")
    if density is not None and denser_than(moved, density):
        problems.append(f"{where}: the moved body is denser than {density:g}")
    return problems


def corners_outside(corners: np.ndarray, env) -> float:
    """How far the farthest corner lies beyond the envelope, as a fraction of its size: each
    quadric (built here) is ``1 - d(x)^2`` with ``d`` the normalized distance, so the largest
    ``d - 1`` over the corners and quadrics; > 0 means a corner is outside (for a box or cylinder
    envelope: outside the shape itself). Compared with INSIDE, a micrometre per metre."""
    points = np.column_stack([corners, np.ones(len(corners))])
    worst = max(float(np.max(-np.einsum("pi,ij,pj->p", points, Q, points))) for Q in envelope_quadrics(env))
    return math.sqrt(max(1.0 + worst, 0.0)) - 1.0


def check_design(result, relative: str | None, out: Path) -> list[str]:
    """Write the design, read it with Pinocchio, check the goal and every limit on its numbers."""
    robot = result.original  # the arm designed (its kinematics changed when a fix said so)
    design_path, original_path = out / "design.urdf", out / "original.urdf"
    result.save(design_path, overwrite=True)
    original_path.write_text(to_urdf(robot))
    design, original = pin_model(str(design_path), robot), pin_model(str(original_path), robot)
    problems = []
    left = goal_holds(design, robot, "+".join(result.goal.names), result.goal.joints)
    if left:
        problems.append(f"Pinocchio: {left}")
    limits = result.limits
    length = dynsimp.synthesis.requirements.reach(robot)
    for k in range(robot.dof):
        post = robot.placements[k][2]
        Jd = pseudo_inertia(design.inertias[k + 1], post)
        Jo = pseudo_inertia(original.inertias[k + 1], post)
        problems += moved_body_problems(f"link {k + 1} ({robot.links[k].name})", k, Jd, Jo, result, length)
    problems += counterweight_boxes(design_path, limits.density)
    for k, corners in written_boxes(design_path, robot).items():
        env = result.envelopes[k] if result.envelopes else None
        if env is not None and corners_outside(corners, env) > INSIDE:
            problems.append(f"link {k + 1}: a corner of its counterweight box is outside its envelope")
    added = sum(i.mass for i in design.inertias) - sum(i.mass for i in original.inertias)
    if limits.max_added_mass is not None and added > limits.max_added_mass * (1 + 1e-6) + 1e-9:
        problems.append(f"adds {added:.4g} kg, more than the bound {limits.max_added_mass:.4g}")
    return problems


def body_J(inertial) -> np.ndarray:
    """J = sum m [x;1][x;1]^T of a body given by its mass, mass centre and central inertia."""
    m, c = inertial.mass, np.asarray(inertial.com, dtype=float)
    sigma = (np.trace(inertial.tensor) / 2.0) * np.eye(3) - inertial.tensor + m * np.outer(c, c)
    return np.block([[sigma, (m * c)[:, None]], [(m * c)[None, :], np.array([[m]])]])


def check_loop_design(result, out: Path) -> list[str]:
    """A closed-loop design: written (the model file), read back, its reduced GIM and gravity by
    Pinocchio (tests/pin_loops.py: CRBA and generalized gravity on the null space of Pinocchio's
    constraint Jacobian), then the limits on the numbers read back."""
    from pin_loops import PinLoops

    path = out / "design.yaml"
    result.save(path, overwrite=True)
    arm, original = dynsimp.load(path), result.original
    ref = PinLoops(arm)
    Qa = arm.reference_actuated + np.random.default_rng(3).uniform(-0.3, 0.3, (60, arm.dof))
    Ms, gs = [], []
    for q in arm.assemble(Qa):
        J = ref.constraint_jacobian(q)
        N = null_space(J, rcond=1e-9)
        G = N @ np.linalg.inv(N[arm.active_index])
        Ms.append(G.T @ ref.tree_gim(q) @ G)
        gs.append(G.T @ ref.from_pin(pin.computeGeneralizedGravity(ref.model, ref.data, ref.to_pin(q))))
    Ms, gs = np.array(Ms), np.array(gs)
    problems = []
    block = np.array(result.goal.joints or range(1, arm.dof + 1)) - 1
    B = Ms[:, block][:, :, block]
    scale = np.abs(np.diagonal(Ms, axis1=1, axis2=2)).max()
    goal = "+".join(result.goal.names)
    if ("invariant" in goal or "decoupled" in goal) and np.ptp(B, axis=0).max() > TOL * scale:
        problems.append(f"Pinocchio: the reduced GIM block varies by {np.ptp(B, axis=0).max():.3g}")
    off = B[:, ~np.eye(len(block), dtype=bool)]
    if "decoupled" in goal and off.size and np.abs(off).max() > TOL * scale:
        problems.append("Pinocchio: coupling left")
    weight = 9.81 * sum(lk.inertial.mass for lk in arm.tree.links)
    if "balanced" in goal and np.abs(gs[:, block]).max() > TOL * weight:
        problems.append(f"Pinocchio: gravity torque {np.abs(gs[:, block]).max():.3g} N m left")
    limits, length = result.limits, max(np.linalg.norm(j.origin.xyz) for j in arm.tree.joints) * arm.tree.dof
    for k, (old, new) in enumerate(zip(original.tree.links, arm.tree.links, strict=True)):
        problems += moved_body_problems(f"tree link {k + 1} ({new.name})", k, body_J(new.inertial),
                                        body_J(old.inertial), result, length)
    for c in result.counterweights:  # each one uniform box: its corners, its density
        corners = np.asarray(c.position) + (CORNERS * np.asarray(c.size)) @ rpy_matrix(c.rpy).T
        env = result.envelopes[c.link - 1] if result.envelopes else None
        if env is not None and corners_outside(corners, env) > INSIDE:
            problems.append(f"tree link {c.link}: a corner of its counterweight box is outside its envelope")
        if limits.density is not None and c.mass / np.prod(c.size) > limits.density * (1 + 1e-5):
            problems.append(f"tree link {c.link}: its counterweight box is denser than {limits.density:g}")
    added = sum(lk.inertial.mass for lk in arm.tree.links) - sum(lk.inertial.mass for lk in original.tree.links)
    if limits.max_added_mass is not None and added > limits.max_added_mass * (1 + 1e-6) + 1e-9:
        problems.append(f"adds {added:.4g} kg, more than the bound {limits.max_added_mass:.4g}")
    return problems


def applied(robot, goal: str, freedom: str, fix: dict):
    """The verdict with a listed fix's options, as the user would type them."""
    return dynsimp.simplify(robot, goal, **{"freedom": freedom, **fix_arguments(fix["option"])}, configurations=2000,
                            fixes=False)


def main(names: list[str]) -> None:
    out = Path(tempfile.mkdtemp())
    failures, counts = [], {"feasible": 0, "infeasible": 0, "fixes applied": 0, "tried fixes applied": 0}
    for name in names:
        start = time.perf_counter()
        relative, tip = ARMS[name]
        robot = (getattr(dynsimp.models, name)() if relative is None else dynsimp.load(erd(relative), tip=tip))
        loop = not isinstance(robot, dynsimp.Robot)
        for goal in GOALS:
            for freedom in FREEDOMS:
                case = f"{name} | {goal} | {freedom}"
                result = dynsimp.simplify(robot, goal, freedom=freedom, configurations=2000)
                if result.feasible:
                    counts["feasible"] += 1
                    problems = check_loop_design(result, out) if loop else check_design(result, relative, out)
                    print(f"{case} | feasible; {problems or 'checked'}", flush=True)
                    failures += [f"{case}: {p}" for p in problems]
                    continue
                counts["infeasible"] += 1
                proved = [fix for fix in result.fixes if fix["feasible"]]
                structural = getattr(result, "structural", False)
                why = ("kinematics" if structural else f"binding {list(result.limits.binding)}"
                       if result.limits.binding else "envelopes" if result.envelope_growth else
                       "counterweight box" if "counterweight's box" in result.reason else
                       "limits and envelopes together" if "certificate of infeasibility" in result.reason
                       or "the program is infeasible" in result.reason else "?")
                print(f"{case} | infeasible ({why}): {result.reason[:140]}", flush=True)
                if "numerical" in result.reason or why == "?":
                    failures.append(f"{case}: the reason names nothing that binds: {result.reason}")
                tried = [fix for fix in result.fixes if not fix["feasible"] and fix.get("option")]
                if not proved and not tried:
                    failures.append(f"{case}: no fix proved, none listed as tried")
                for fix in tried if not proved else ():  # each as the user would type it: none may work
                    again = applied(robot, goal, freedom, fix)
                    counts["tried fixes applied"] += 1
                    print(f"    tried {fix['option']}: {'infeasible, as listed' if not again.feasible else 'FEASIBLE'}",
                          flush=True)
                    if again.feasible:
                        failures.append(f"{case}: {fix['option']} is listed as tried, not enough, but gives a design")
                for fix in proved:
                    again = applied(robot, goal, freedom, fix)
                    counts["fixes applied"] += 1
                    problems = ["the fix does not give a feasible design: " + again.reason] if not again.feasible \
                        else check_loop_design(again, out) if loop else check_design(again, relative, out)
                    print(f"    fix {fix['option']}: {problems or 'checked'}", flush=True)
                    failures += [f"{case} with {fix['option']}: {p}" for p in problems]
        print(f"{name}: {time.perf_counter() - start:.0f} s", flush=True)
    print(counts)
    if failures:
        raise SystemExit("limits check failed:\n" + "\n".join(failures))


if __name__ == "__main__":
    main(sys.argv[1:] or list(ARMS))
