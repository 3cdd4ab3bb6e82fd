"""An independent reference: build a Pinocchio model straight from a dynsimp Robot.

It uses only the Robot's placements and inertial data and Pinocchio's own joint models, so
nothing of dynsimp's engine (packing, kernels) is involved.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from dynsimp.model import Robot


def pin_model(robot: Robot) -> pin.Model:
    """A Pinocchio model with one unaligned revolute/prismatic joint per dynsimp joint."""
    model = pin.Model()
    model.gravity = pin.Motion(np.asarray(robot.gravity, dtype=float), np.zeros(3))
    parent, previous_post = 0, robot.base.matrix
    armature = []
    for joint, link, (pre, axis, post) in zip(robot.joints, robot.links, robot.placements, strict=True):
        place = previous_post @ pre
        placement = pin.SE3(place[:3, :3], place[:3, 3])
        if joint.is_revolute:
            jm = pin.JointModelRevoluteUnaligned(*np.asarray(axis, dtype=float))
        else:
            jm = pin.JointModelPrismaticUnaligned(*np.asarray(axis, dtype=float))
        jid = model.addJoint(parent, jm, placement, joint.name)
        rot = post[:3, :3]
        com = rot @ np.asarray(link.inertial.com, dtype=float) + post[:3, 3]
        inertia = rot @ link.inertial.tensor @ rot.T
        model.appendBodyToJoint(jid, pin.Inertia(link.inertial.mass, com, inertia), pin.SE3.Identity())
        armature.append(joint.armature)
        parent, previous_post = jid, post
    model.armature = np.asarray(armature, dtype=float)
    return model


def pin_config(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Pinocchio configuration vector: a URDF ``continuous`` joint is (cos q, sin q)."""
    out = []
    for joint, qk in zip(list(model.joints)[1:], q, strict=True):
        out += [math.cos(qk), math.sin(qk)] if joint.nq == 2 else [qk]
    return np.array(out)


class PinReference:
    """Pinocchio's answers for one robot: GIM, RNEA, ABA, nonlinear terms, gravity, dM/dt."""

    def __init__(self, robot: Robot) -> None:
        self.model = pin_model(robot)
        self.data = self.model.createData()

    def gim(self, q):
        M = pin.crba(self.model, self.data, np.asarray(q, dtype=float)).copy()
        return np.triu(M) + np.triu(M, 1).T

    def rnea(self, q, qd, qdd):
        return pin.rnea(self.model, self.data, *(np.asarray(x, dtype=float) for x in (q, qd, qdd))).copy()

    def aba(self, q, qd, tau):
        return pin.aba(self.model, self.data, *(np.asarray(x, dtype=float) for x in (q, qd, tau))).copy()

    def gravity(self, q):
        return pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, dtype=float)).copy()

    def coriolis_torques(self, q, qd):
        """``C(q, qd) qd``: the nonlinear effects less gravity."""
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        return pin.nonLinearEffects(self.model, self.data, q, qd) - self.gravity(q)

    def gim_rate(self, q, qd):
        """``dM/dt`` by Pinocchio's own Coriolis matrix, for which ``dM/dt = C + C^T``."""
        C = pin.computeCoriolisMatrix(self.model, self.data, np.asarray(q, dtype=float), np.asarray(qd, dtype=float))
        return C + C.T
