"""Generate the ``price-examples`` section of docs/synthesis.md: the price of three designs along
reference motions within the arms' speed limits, against their effort limits, with the payload
capacity before and after, and the UR5 wrist's torque figure.

Every figure printed is checked here, independently of the code that computed it, and the script
stops with an error if one does not hold:

* the reference motion's peak speeds, by finite differences of its positions, within the
  joints' velocity limits, and one joint at its limit (the fastest such motion);
* peak torques by **Pinocchio's RNEA** on the same motion, on the original and on the design as
  written to URDF and read by Pinocchio's own parser (counterweights are links there); the RMS by
  the trapezoid rule written out here; peak / effort limit against the URDF's effort limits as
  Pinocchio reads them;
* the payload capacity: a point mass of that size attached by Pinocchio at the payload point
  brings some joint exactly to its limit (within 1e-6), and 1% more takes one over it.

Run: ``.venv/bin/python docs/scripts/make_price_section.py`` (about a minute: the UR5 wrist is
designed within its collision envelopes). ``build(doc, figure_dir)`` writes elsewhere (the test).
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

import dynsimp
from dynsimp.synthesis.price import plot_reference_torques

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))
from doc_sections import write_section  # noqa: E402

DOC = ROOT / "docs" / "synthesis.md"
FIGURES = ROOT / "docs" / "figures"
SECTION = "price-examples"


def ur5_path() -> Path:
    roots = [*Path(sys.prefix).glob("lib/python*/site-packages/cmeel.prefix/share/example-robot-data/robots")]
    roots += [Path(sys.prefix) / "share/example-robot-data/robots"]
    for root in roots:
        path = root / "ur_description/urdf/ur5_robot.urdf"
        if path.is_file():
            return path
    raise FileNotFoundError("example-robot-data's UR5 URDF is missing: install the test dependencies")


def pin_config(model: pin.Model, q: np.ndarray) -> np.ndarray:
    out = []
    for joint, qk in zip(list(model.joints)[1:], q, strict=True):
        out += [math.cos(qk), math.sin(qk)] if joint.nq == 2 else [qk]
    return np.array(out)


def pin_torques(model: pin.Model, motion) -> np.ndarray:
    data = model.createData()
    return np.array([pin.rnea(model, data, pin_config(model, q), v, a)
                     for q, v, a in zip(motion.q, motion.qd, motion.qdd, strict=True)])


def urdf_model(robot: dynsimp.Robot, path: Path, armature) -> pin.Model:
    """``robot`` written to ``path`` and read back by Pinocchio (armature is not URDF data)."""
    dynsimp.io.save(robot, path, overwrite=True)
    model = pin.buildModelFromUrdf(str(path))
    model.armature = np.asarray(armature, dtype=float)
    return model


def with_point_mass(model: pin.Model, robot, mass: float, position) -> pin.Model:
    """``model`` with a point mass on the last joint's body at ``position`` in the robot's last
    link frame, placed in the joint's frame through the robot's own placement of that link frame
    (``post``: identity for a URDF link, the distal DH frame for a DH link)."""
    model = pin.Model(model)
    post = robot.placements[-1][2]
    point = post[:3, :3] @ np.asarray(position, dtype=float) + post[:3, 3]
    model.appendBodyToJoint(model.njoints - 1, pin.Inertia(mass, point, np.zeros((3, 3))), pin.SE3.Identity())
    return model


def checked(price, which: int, model: pin.Model, robot) -> None:
    """Assert the ``which`` side (0 before, 1 after) of ``price`` against Pinocchio."""
    motion = price.motion
    tau = pin_torques(model, motion)
    peak = np.abs(tau).max(axis=0)
    scale = peak.max()
    assert np.allclose(price.peak_torque[which], peak, atol=1e-9 * scale), (price.peak_torque[which], peak)
    dt, T = motion.t[1] - motion.t[0], motion.duration
    rms = np.sqrt(((tau**2).sum(axis=0) - 0.5 * (tau[0] ** 2 + tau[-1] ** 2)) * dt / T)
    assert np.allclose(price.rms_torque[which], rms, atol=1e-9 * scale)
    effort = np.array([model.effortLimit[model.joints[k].idx_v] for k in range(1, model.njoints)])
    limited = effort > 0
    ratios = np.array([np.nan if r is None else r for r in price.peak_to_limit(which)])
    assert np.allclose(ratios[limited], peak[limited] / effort[limited], rtol=1e-9)
    capacity = price.payload_capacity[which]
    if capacity is None:
        assert (peak[limited] > effort[limited]).any()
        return

    def worst(mass):
        loaded = pin_torques(with_point_mass(model, robot, mass, price.payload_position), motion)
        return (np.abs(loaded).max(axis=0)[limited] / effort[limited]).max()

    assert worst(0.0) <= 1.0
    assert abs(worst(capacity) - 1.0) < 1e-6, worst(capacity)
    assert worst(1.01 * capacity) > 1.0


def table(price, robot) -> list[str]:
    motion = price.motion
    has_after = price.peak_torque[1] is not None
    rate = np.gradient(motion.q, motion.t[1] - motion.t[0], axis=0)
    limits = [v for v in motion.speed_limit]
    fastest = [abs(rate[:, j]).max() / v for j, v in enumerate(limits) if v]
    assert all(f <= 1 + 1e-4 for f in fastest) and max(fastest) > 1 - 1e-3  # within, and as fast as allowed
    lines = [
        "| joint | speed limit | peak speed | effort limit | peak torque | peak / limit | RMS torque "
        "| peak ratio | RMS ratio |",
        "|---:|---:|---:|---:|---|---|---|---:|---:|",
    ]
    peak_ratio, rms_ratio = price.torque_ratio("peak"), price.torque_ratio("rms")
    for j, joint in enumerate(robot.joints):
        unit = "N·m" if joint.is_revolute else "N"

        def pair(values, digits=3, j=j):
            before = f"{values[0][j]:.{digits}g}"
            return f"{before} → {values[1][j]:.{digits}g}" if has_after else before

        effort = price.effort_limit[j]
        ratio = (price.peak_to_limit(0), price.peak_to_limit(1))
        ratio_text = "–" if effort is None else pair(ratio, 2)
        lines.append(
            f"| {j + 1} | {limits[j]:g} | {motion.peak_speed[j]:.3g} | "
            f"{'–' if effort is None else f'{effort:g} {unit}'} | {pair(price.peak_torque)} | {ratio_text} | "
            f"{pair(price.rms_torque)} | {peak_ratio[j]:.3g} | {rms_ratio[j]:.3g} |"
        )
    capacity = [("–" if c is None else f"{c:.3g} kg") for c in price.payload_capacity]
    within = ["within" if w else "over" for w in (price.within_limits(0), price.within_limits(1))]
    lines += [
        "",
        f"Reference motion {motion.duration:.3g} s; payload capacity at the effort limits {capacity[0]} → "
        f"{capacity[1]} (a point mass at {tuple(price.payload_position)} in the last link's frame); the original is "
        f"{within[0]} its effort limits along it, the design {within[1]}.",
        "",
    ]
    return lines


# (title, command, the arm, its URDF for Pinocchio (None: write the arm), goal, simplify options)
EXAMPLES = (
    ("saha3, invariant (redistribute)", "dynsimp simplify saha3 --goal invariant --no-envelope",
     dynsimp.models.saha3, None, "invariant", {"envelopes": False}),
    ("saha3, invariant and balanced (counterweights)",
     "dynsimp simplify saha3 --goal invariant,balanced --freedom counterweights --no-envelope",
     dynsimp.models.saha3, None, "invariant,balanced", {"freedom": "counterweights", "envelopes": False}),
    ("UR5 wrist, invariant (joints 5-6, a 1 kg tool, within the collision envelopes, links free to change whole)",
     "dynsimp simplify ur5_robot.urdf --tip tool0 --goal invariant --joints 5-6 --payload 1 --keep 0",
     lambda: dynsimp.load(str(ur5_path()), tip="tool0"), ur5_path, "invariant",
     {"joints": "5-6", "payload": "1", "keep": 0.0}),
)


def build(doc: Path = DOC, figure_dir: Path = FIGURES) -> list[str]:
    lines = [
        "Generated by `docs/scripts/make_price_section.py`, which checks every figure against Pinocchio's RNEA "
        "(on the designs as written to URDF) before writing it; speeds in rad/s, torques in N·m.",
        "",
    ]
    prices, models = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for title, command, make, urdf, goal, options in EXAMPLES:
            robot = make()
            result = dynsimp.simplify(robot, goal, **options)
            assert result.feasible, title
            price = result.price
            armature = [j.armature for j in robot.joints]
            if urdf is None:
                before = urdf_model(robot, Path(tmp) / "original.urdf", armature)
            else:
                before = pin.buildModelFromUrdf(str(urdf()))
                before.armature = np.asarray(armature, dtype=float)
            design_path = Path(tmp) / "design.urdf"
            result.save(design_path, overwrite=True)
            after = pin.buildModelFromUrdf(str(design_path))
            after.armature = np.asarray(armature, dtype=float)
            checked(price, 0, before, robot)
            checked(price, 1, after, result.modified)
            prices[title] = price
            models[title] = (before, after)
            lines += [f"**{title}**: `{command}`", "", *table(price, robot)]
    saha = prices[EXAMPLES[0][0]]
    # what the pace does: the same design at the 2 s pace of earlier versions
    fast = dynsimp.simplify(dynsimp.models.saha3(), "invariant", envelopes=False,
                            max_joint_speed=float(saha.motion.peak_speed.max() * saha.duration / 2.0))
    assert abs(fast.price.duration - 2.0) < 1e-9
    slow_gain = saha.peak_torque[0][1] / saha.peak_torque[1][1]
    fast_gain = fast.price.peak_torque[0][1] / fast.price.peak_torque[1][1]
    assert slow_gain > 5 * fast_gain  # the pace changes the conclusion
    # ... because at the arm's own pace joint 2's torque is mostly gravity, which the design removes
    before, after = models[EXAMPLES[0][0]]
    gravity = [np.abs([pin.computeGeneralizedGravity(m, m.createData(), pin_config(m, q))[1]
                       for q in saha.motion.q]).max() for m in (before, after)]
    assert gravity[0] > 0.8 * saha.peak_torque[0][1] and gravity[1] < 1e-9 * gravity[0]
    speed = float(saha.motion.peak_speed.max() * saha.duration / 2.0)
    lines += [
        f"The pace matters: the same saha3 design moved in 2 s (`--max-joint-speed {speed:.3g}`, "
        f"{speed / 2.0:.2g}x the model's 2 rad/s, the pace of earlier versions) "
        + (f"cuts joint 2's peak torque {fast_gain:.2g}x" if fast_gain >= 1 else
           f"raises joint 2's peak torque {1 / fast_gain:.2g}x (the design's larger inertia costs more than its "
           "gravity saves at that pace)")
        + f" ({fast.price.peak_torque[0][1]:.3g} → {fast.price.peak_torque[1][1]:.3g} N·m); "
        f"within the limits {slow_gain:.2g}x ({saha.peak_torque[0][1]:.3g} → {saha.peak_torque[1][1]:.3g} N·m): "
        f"at the arm's own pace joint 2 carries mostly gravity (up to {gravity[0]:.3g} N·m along the motion, by "
        f"Pinocchio), which the design removes (its gravity torque at most {gravity[1]:.1g} N·m).",
    ]
    ur5 = prices[EXAMPLES[2][0]]
    figure_dir.mkdir(parents=True, exist_ok=True)
    plot_reference_torques(ur5, figure_dir / "ur5-wrist-invariant-torques.png",
                           title="UR5 wrist design: reference-motion torques before/after")
    write_section(SECTION, "\n".join(lines), doc)
    return lines


if __name__ == "__main__":
    build()
    print(f"wrote the {SECTION} section of {DOC} and {FIGURES / 'ur5-wrist-invariant-torques.png'}")
