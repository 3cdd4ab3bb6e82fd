"""The counterweight boxes a URDF file holds, read from the file alone (its fixed joints' poses
and its visuals' sizes, the rotation written here): shared by tests/test_boxfit.py and
docs/scripts/limits_check.py, independent of dynsimp's own box code."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

#: the eight corners of a box of sides 2 (half sides 1)
SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def written_boxes(path, robot) -> dict[int, np.ndarray]:
    """The eight corners (dynsimp's link frame) of each counterweight box in a URDF file."""
    root = ET.parse(path).getroot()
    links = {lk.get("name"): lk for lk in root.findall("link")}
    out = {}
    for joint in root.findall("joint"):
        child = joint.find("child").get("link")
        if not child.endswith("_counterweight"):
            continue
        k = robot.link_names.index(joint.find("parent").get("link"))
        xyz = np.array([float(v) for v in joint.find("origin").get("xyz").split()])
        R = rotation(*(float(v) for v in joint.find("origin").get("rpy").split()))
        size = np.array([float(v) for v in links[child].find("visual/geometry/box").get("size").split()])
        in_joint = xyz + (SIGNS * size / 2) @ R.T
        back = np.linalg.inv(robot.placements[k][2])  # the URDF (joint) frame -> dynsimp's link frame
        out[k] = (np.column_stack([in_joint, np.ones(8)]) @ back.T)[:, :3]
    return out
