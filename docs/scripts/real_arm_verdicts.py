"""Generate the real-arm verdict table of docs/synthesis.md (the ``real-arm-verdicts`` section):
every goal on every contiguous joint block of UR5, Panda and Z1 (example-robot-data), with a
1 kg point payload at the last link's frame origin, **within the envelopes of the URDF's collision
geometry** (dynsimp's default), and one verified design per arm written to ``docs/designs/``.

Every verdict is checked here, independently of the code that reached it, and the script stops
with an error if one does not hold:

* **feasible**: the design is written to URDF, read by Pinocchio's own parser, a 1 kg body is
  attached at the payload point, and over 200 random configurations the block's GIM elements are
  constant (``invariant``), also off-diagonal zero (``decoupled``), or the block's gravity
  torques zero (``balanced``), each within 1e-8 of the natural size, at payloads 0 and 1 kg;
  and every designed body (the link's body with ``redistribute``; the added body, Pinocchio's
  lumped body of the design minus that of the original URDF, with ``counterweights``) is inside
  its envelope: its pseudo-inertia ``J`` (from Pinocchio's inertia, moved into dynsimp's link
  frame) meets ``tr(J Q) >= 0`` for the quadric ``Q`` of each ellipsoid and slab, built here from
  the envelope's centre, axes and sizes (not from dynsimp's quadrics);
* **infeasible**: the verdict must be certified (``result.certified``): by the convex program,
  or exactly by linear algebra (kept data, payload); when the envelopes alone stand in the way,
  the growth program's smallest scale is reported in the table.

``decoupled`` implies ``invariant``: a block whose ``invariant`` verdict is certified infeasible
for a reason other than the envelopes is infeasible for ``decoupled`` too, and is not run again.
The robot and its envelopes are read once per arm.

Run: ``.venv/bin/python docs/scripts/real_arm_verdicts.py [ARM ...]`` (about a minute for the three
arms on 2 shared cores; the time is printed).
"""

from __future__ import annotations

import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import dynsimp
from dynsimp.model import rpy_matrix
from dynsimp.synthesis import simplify
from dynsimp.synthesis.envelopes import link_envelopes
from dynsimp.synthesis.requirements import sample_configurations

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))
from doc_sections import write_section  # noqa: E402

DOC = ROOT / "docs" / "synthesis.md"
DESIGNS = ROOT / "docs" / "designs"
ARMS = {
    "UR5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "Panda": ("panda_description/urdf/panda.urdf", "panda_hand"),
    "Z1": ("z1_description/urdf/z1.urdf", None),
}
GOALS = ("invariant", "decoupled", "balanced")
PAYLOAD = 1.0
TOL = 1e-8
INSIDE = 1e-6  # tr(J Q) >= -INSIDE * m: the program keeps its constraints to the solver's tolerance


def erd(relative: str) -> str:
    for found in Path(sys.prefix).glob("lib/python*/site-packages/cmeel.prefix/share/example-robot-data/robots"):
        return str(found / relative)
    raise SystemExit("example-robot-data is not installed")


def pin_config(model: pin.Model, q: np.ndarray) -> np.ndarray:
    out = []
    for joint, qk in zip(list(model.joints)[1:], q, strict=True):
        out += [math.cos(qk), math.sin(qk)] if joint.nq == 2 else [qk]
    return np.array(out)


def pin_model(path: str, robot) -> pin.Model:
    model = pin.buildModelFromUrdf(path)
    if model.njoints - 1 > robot.dof:  # joints beyond the tip (Panda's fingers): fixed at 0, as dynsimp's tip=
        model = pin.buildReducedModel(model, list(range(robot.dof + 1, model.njoints)), pin.neutral(model))
    model.armature = np.array([j.armature for j in robot.joints])
    return model


def pseudo_inertia(inertia: pin.Inertia, post: np.ndarray) -> np.ndarray:
    """J = sum m [x;1][x;1]^T of Pinocchio's body (joint frame), moved into dynsimp's link frame."""
    m, c, central = inertia.mass, inertia.lever, inertia.inertia
    sigma = (np.trace(central) / 2.0) * np.eye(3) - central + m * np.outer(c, c)
    J = np.block([[sigma, (m * c)[:, None]], [(m * c)[None, :], np.array([[m]])]])
    back = np.linalg.inv(post)  # x_link = post^-1 x_joint
    return back @ J @ back.T


def quadric(A: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Q with [x;1]^T Q [x;1] = 1 - (x - c)^T A (x - c): >= 0 inside."""
    Ac = A @ centre
    return np.block([[-A, Ac[:, None]], [Ac[None, :], np.array([[1.0 - centre @ Ac]])]])


def envelope_quadrics(env) -> list[np.ndarray]:
    """The envelope's bounding ellipsoid and slabs, from its own numbers (independent of its code)."""
    R, c, size = rpy_matrix(env.origin.rpy), np.asarray(env.origin.xyz, dtype=float), np.asarray(env.size, dtype=float)
    forms = []  # (A, centre) of each 1 - (x - c)^T A (x - c) >= 0
    if env.kind in ("ellipsoid", "sphere"):
        semi = size if env.kind == "ellipsoid" else np.full(3, size[0])
    elif env.kind == "box":  # through the corners, and one slab per axis
        semi = math.sqrt(3.0) * size / 2.0
        forms += [(np.outer(R[:, i], R[:, i]) / (size[i] / 2.0) ** 2, c) for i in range(3)]
    else:  # cylinder (r, length) along z: through both rims, the radius and the axial slab
        r, length = size
        semi = np.array([math.sqrt(1.5) * r, math.sqrt(1.5) * r, math.sqrt(3.0) * length / 2.0])
        forms += [(R[:, :2] @ R[:, :2].T / r**2, c), (np.outer(R[:, 2], R[:, 2]) / (length / 2.0) ** 2, c)]
    forms.insert(0, (R @ np.diag(1.0 / semi**2) @ R.T, c))
    if env.box is not None:  # a mesh's oriented bounding box
        origin, sizes = env.box
        Rb, cb = rpy_matrix(origin.rpy), np.asarray(origin.xyz, dtype=float)
        forms += [(np.outer(Rb[:, i], Rb[:, i]) / (sizes[i] / 2.0) ** 2, cb) for i in range(3)]
    return [quadric(A, centre) for A, centre in forms]


def check_envelopes(name: str, result, robot, original: pin.Model, design: pin.Model) -> list[str]:
    """Every designed body inside its envelope; returns the links checked."""
    checked = []
    for k, env in enumerate(result.envelopes or ()):
        if env is None:
            continue
        post = robot.placements[k][2]
        J = pseudo_inertia(design.inertias[k + 1], post)
        if result.freedom == "counterweights":
            if k + 1 not in {c.link for c in result.counterweights}:
                continue  # nothing added to this link
            J = J - pseudo_inertia(original.inertias[k + 1], post)
        elif result.modified.links[k].inertial == robot.links[k].inertial:
            continue  # kept: "a link the goal does not involve keeps its data whatever its envelope says"
        else:  # the structure kept: only the moved part, design - keep * original, must fit
            keep = 0.0 if k in result.limits.whole else result.limits.keep
            J = J - keep * pseudo_inertia(original.inertias[k + 1], post)
        mass = J[3, 3]
        if np.linalg.eigvalsh(J).min() < -INSIDE * max(mass, 1.0):
            raise SystemExit(f"{name}: link {k + 1} ({robot.links[k].name}): the moved body is not physical")
        if mass <= 1e-12:
            continue
        worst = min(float(np.sum(J * Q)) for Q in envelope_quadrics(env)) / mass
        if worst < -INSIDE:
            where = f"link {k + 1} ({robot.links[k].name})"
            raise SystemExit(f"{name}: {where} is outside its envelope (tr(JQ)/m = {worst:.3g})")
        checked.append(robot.links[k].name)
    return checked


def check_design(name: str, result, robot, urdf: str, first: int, last: int, goal: str, written: Path | None = None):
    """Pinocchio on the written URDF, with the payload at 0 and PAYLOAD kg; the envelopes."""
    with tempfile.TemporaryDirectory() as tmp:
        path = written or Path(tmp) / "design.urdf"
        if written is None:
            result.save(path)
        model = pin_model(str(path), robot)
    original = pin_model(urdf, robot)
    post = robot.placements[-1][2]  # link frame of the last link, from its joint frame
    point = post[:3, 3]
    carried = model.copy()
    carried.appendBodyToJoint(model.njoints - 1, pin.Inertia(PAYLOAD, point, np.zeros((3, 3))), pin.SE3.Identity())
    rng = np.random.default_rng(3)
    Q = sample_configurations(robot, 200, rng)
    block = slice(first - 1, last)
    where = f"{name} {goal} joints {first}-{last}"
    for m in (model, carried):
        data = m.createData()
        Ms = np.array([pin.crba(m, data, pin_config(m, q)) for q in Q])
        Ms = np.triu(Ms) + np.transpose(np.triu(Ms, 1), (0, 2, 1))
        gs = np.array([pin.computeGeneralizedGravity(m, data, pin_config(m, q)) for q in Q])
        scale = np.abs(np.diagonal(Ms, axis1=1, axis2=2)).max()
        B = Ms[:, block, block]
        if goal in ("invariant", "decoupled") and np.ptp(B, axis=0).max() > TOL * scale:
            raise SystemExit(f"{where}: the block varies (Pinocchio)")
        if goal == "decoupled":
            off = B[:, ~np.eye(last - first + 1, dtype=bool)]
            if off.size and np.abs(off).max() > TOL * scale:
                raise SystemExit(f"{where}: coupling left (Pinocchio)")
        weight = 9.81 * sum(i.mass for i in m.inertias) * 1.0
        if goal == "balanced" and np.abs(gs[:, block]).max() > TOL * weight:
            raise SystemExit(f"{where}: gravity torque left (Pinocchio)")
    return check_envelopes(where, result, robot, original, model)


def growth_text(result) -> str:
    g = result.envelope_growth
    links = ", ".join(row["name"] for row in g["links"])
    return f"x{g['scale']:.3g} ({links})"


def write_design(name: str, relative: str, tip: str | None, case: tuple[str, str, int, int], robot) -> str:
    """Write one design with the CLI itself (default options), check it, return the command."""
    goal, freedom, first, last = case
    DESIGNS.mkdir(exist_ok=True)
    out = DESIGNS / f"{name.lower()}-{goal}-joints{first}-{last}.urdf"
    args = ["--goal", goal, "--joints", f"{first}-{last}", "--payload", f"0..{PAYLOAD:g}"]
    args += ["--tip", tip] if tip else []
    args += ["--freedom", freedom] if freedom != "redistribute" else []
    shown = f"dynsimp simplify $ERD/{relative} " + " ".join(args) + f" --out docs/designs/{out.name}"
    subprocess.run(
        [str(Path(sys.prefix) / "bin" / "dynsimp"), "simplify", erd(relative), *args, "--out", str(out), "--force"],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    out.with_name(f"{out.stem}-torques.png").unlink()  # the price figure: not kept beside the design
    result = simplify(robot, goal, freedom=freedom, joints=f"{first}-{last}", payload=f"0..{PAYLOAD}", fixes=False)
    assert result.feasible, result.reason
    checked = check_design(name, result, robot, erd(relative), first, last, goal, written=out)
    return f"| {name} | `{shown}` | {', '.join(checked) or 'none changed'} |"


def main(names: list[str]) -> None:
    rows, designs, times = [], [], []
    for name in names:
        start = time.perf_counter()
        relative, tip = ARMS[name]
        robot = dynsimp.load(erd(relative), tip=tip)
        envelopes = {k + 1: e for k, e in enumerate(link_envelopes(robot))}  # read the meshes once
        n = robot.dof
        cells = {goal: [] for goal in GOALS}
        chosen = None
        for first in range(1, n + 1):
            for last in range(first, n + 1):
                invariant_ruled_out = False
                for goal in GOALS:
                    if goal == "decoupled" and invariant_ruled_out:
                        continue
                    freedom = "counterweights" if goal == "balanced" else "redistribute"
                    result = simplify(robot, goal, freedom=freedom, joints=f"{first}-{last}", payload=f"0..{PAYLOAD}",
                                      configurations=2000, envelope_overrides=envelopes, fixes=False)
                    if result.feasible:
                        checked = check_design(name, result, robot, erd(relative), first, last, goal)
                        print("  inside their envelopes:", ", ".join(checked) or "nothing changed", flush=True)
                        as_is = not result.changes and not result.counterweights
                        cells[goal].append(f"**{first}-{last}**" + (" (as is)" if as_is else ""))
                        if result.changes and (chosen is None or last - first > chosen[3] - chosen[2]):
                            chosen = (goal, freedom, first, last)
                    elif not result.certified:
                        raise SystemExit(f"{name} {goal} {first}-{last}: infeasible but not certified")
                    elif result.envelope_growth is not None or result.limits.binding:
                        binds = ", ".join(result.limits.binding)
                        grown = result.envelope_growth is not None and result.envelope_growth["links"]
                        parts = [growth_text(result)] if grown else []
                        parts += [f"{binds} bind{'s' if len(result.limits.binding) == 1 else ''}"] if binds else []
                        cells[goal].append(f"{first}-{last} ({'; '.join(parts)})")
                    elif goal == "invariant":
                        invariant_ruled_out = True
                    print(name, goal, first, last, result.feasible, flush=True)
        for goal in GOALS:
            freedom = "counterweights" if goal == "balanced" else "redistribute"
            rows.append(f"| {name} ({n} joints) | {goal} ({freedom}) | {', '.join(cells[goal]) or 'none'} |")
        if chosen is not None:
            designs.append(write_design(name, relative, tip, chosen, robot))
        times.append(f"{name} {time.perf_counter() - start:.0f} s")
    text = "\n".join(
        [
            "### Real arms: which joint blocks can meet which goal",
            "",
            f"Every contiguous joint block of each arm, a {PAYLOAD:g} kg point payload at the last link's frame "
            "origin (mass 0..1 kg), links outside the block kept, **within the envelopes of the URDF's collision "
            "geometry** (the default). Listed: the blocks found **feasible**, each design checked by Pinocchio on "
            "the written URDF at payloads 0 and 1 kg and each designed body checked inside its envelope "
            "(its pseudo-inertia against the envelope's quadrics, built independently; \"as is\": the arm meets the "
            "goal already, nothing changed by more than 1e-6 of its natural unit); then, not bold, the blocks "
            "feasible only with larger envelopes (the smallest scale the growth program found and the links "
            "that need it) or without a limit (the binding ones: each lifted alone, solved again). The limits are "
            "dynsimp's defaults: each changed link keeps half its body (the moved half is what is checked "
            "inside the envelope, physical and no denser than steel), counterweights no denser than steel, "
            "added mass at most the arm's own. Every other block is infeasible with a certified verdict. "
            "Generated and checked by "
            f"`docs/scripts/real_arm_verdicts.py` ({', '.join(times)} on 2 shared cores).",
            "",
            "| arm | goal (freedom) | feasible joint blocks |",
            "|---|---|---|",
            *rows,
            "",
            "One verified design per arm (the largest feasible block that changes the arm), written by the "
            "command shown (`$ERD` is example-robot-data's `robots` directory) and checked again by the script: "
            "Pinocchio on the file, payloads 0 and 1 kg, and the bodies it changes inside their envelopes.",
            "",
            "| arm | command | bodies changed, checked inside their envelopes |",
            "|---|---|---|",
            *designs,
        ]
    )
    write_section("real-arm-verdicts", text, doc=DOC)
    print(", ".join(times))


if __name__ == "__main__":
    main(sys.argv[1:] or list(ARMS))
