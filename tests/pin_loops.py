"""Pinocchio 4 references for closed-loop arms, built from a ClosedLoopRobot's description only.

The tree goes into Pinocchio depth first (Pinocchio's CRBA is silently wrong otherwise), each
loop becomes a ``RigidConstraintModel`` (3-D point contact between the two links; all our test
loops are planar, where a point closure is a revolute one), and:

* ``reduced_gim``: Pinocchio's CRBA projected on the null space of *its* constraint Jacobian
  (frame Jacobians of the two closure points, with the two axis rows of a revolute closure from
  the links' angular Jacobians), ``G = N N_a^{-1}``;
* ``accelerations``: ``constraintDynamics`` (proximal, ``mu > 0`` because a planar loop's 3-D
  point constraint is rank deficient).
Nothing of dynsimp's kinematics or dynamics is used.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.linalg import null_space

from dynsimp.loops import ClosedLoopRobot


def depth_first(parents: tuple[int, ...]) -> list[int]:
    order, stack = [], [k for k in reversed(range(len(parents))) if parents[k] < 0]
    while stack:
        k = stack.pop()
        order.append(k)
        stack.extend(c for c in reversed(range(len(parents))) if parents[c] == k)
    return order


class PinLoops:
    def __init__(self, robot: ClosedLoopRobot) -> None:
        tree = robot.tree
        self.robot = robot
        model = pin.Model()
        model.gravity = pin.Motion(np.asarray(tree.gravity, dtype=float), np.zeros(3))
        self.order = depth_first(tree.parents)
        self.jid, self.post = {}, {}
        for k in self.order:
            joint, link = tree.joints[k], tree.links[k]
            pre, axis, post = tree.placements[k]
            parent = tree.parents[k]
            previous = tree.base.matrix if parent < 0 else self.post[parent]
            place = previous @ pre
            jm = (pin.JointModelRevoluteUnaligned if joint.is_revolute else pin.JointModelPrismaticUnaligned)(*axis)
            parent_id = 0 if parent < 0 else self.jid[parent]
            jid = model.addJoint(parent_id, jm, pin.SE3(place[:3, :3], place[:3, 3]), joint.name)
            rot = post[:3, :3]
            com = rot @ np.asarray(link.inertial.com, dtype=float) + post[:3, 3]
            inertia = pin.Inertia(link.inertial.mass, com, rot @ link.inertial.tensor @ rot.T)
            model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
            self.jid[k], self.post[k] = jid, post
        model.armature = np.array([tree.joints[k].armature for k in self.order])
        self.model, self.data = model, model.createData()
        # our joint k is Pinocchio's velocity index idx_v of jid[k]
        self.vindex = np.array([model.joints[self.jid[k]].idx_v for k in range(tree.dof)])
        # a loop end on the fixed base is on Pinocchio's universe (joint 0), whose frame is the
        # world: the base link's pose takes its points there
        self.jid[-1], self.post[-1] = 0, tree.base.matrix
        self.constraints = []
        for loop in robot.loops:
            a, b = (tree.link_index(name) for name in (loop.link_a, loop.link_b))
            pa = self.post[a] @ np.r_[loop.point_a, 1.0]
            pb = self.post[b] @ np.r_[loop.point_b, 1.0]
            self.constraints.append((loop, a, b, pa[:3], pb[:3]))
        self.contact_models = pin.StdVec_RigidConstraintModel()
        self.contact_datas = pin.StdVec_RigidConstraintData()
        for _, a, b, pa, pb in self.constraints:
            placement_a, placement_b = pin.SE3(np.eye(3), pa), pin.SE3(np.eye(3), pb)
            cm = pin.RigidConstraintModel(
                pin.ContactType.CONTACT_3D, model, self.jid[a], placement_a, self.jid[b], placement_b,
                pin.ReferenceFrame.LOCAL,
            )
            self.contact_models.append(cm)
            self.contact_datas.append(cm.createData())
        pin.initConstraintDynamics(model, self.data, self.contact_models, self.contact_datas)

    def to_pin(self, x) -> np.ndarray:
        out = np.empty(len(x))
        out[self.vindex] = x
        return out

    def from_pin(self, x) -> np.ndarray:
        return np.asarray(x)[self.vindex]

    def tree_gim(self, q) -> np.ndarray:
        M = pin.crba(self.model, self.data, self.to_pin(q))
        M = np.triu(M) + np.triu(M, 1).T
        return M[np.ix_(self.vindex, self.vindex)]

    def constraint_jacobian(self, q) -> np.ndarray:
        """Rows: the relative velocity of the two closure points; for a revolute loop also the
        relative angular velocity across two directions normal to the closing axis (world)."""
        model, data = self.model, self.data
        pq = self.to_pin(q)
        pin.computeJointJacobians(model, data, pq)
        pin.updateFramePlacements(model, data)
        rows = []

        def point_jacobian(k, local):
            if k < 0:  # the base does not move
                return np.zeros((3, model.nv)), np.zeros((3, model.nv)), np.eye(3)
            J = pin.getJointJacobian(model, data, self.jid[k], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            oMi = data.oMi[self.jid[k]]
            r = oMi.rotation @ local
            return J[:3] - pin.skew(r) @ J[3:], J[3:], oMi.rotation

        for loop, a, b, pa, pb in self.constraints:
            Ja, Wa, Ra = point_jacobian(a, pa)
            Jb, Wb, _ = point_jacobian(b, pb)
            rows.append(Ja - Jb)
            if loop.type == "revolute":
                axis = Ra @ (self.post[a][:3, :3] @ np.asarray(loop.axis) / np.linalg.norm(loop.axis))
                normals = null_space(axis[None, :]).T
                rows.append(normals @ (Wa - Wb))
        return np.vstack(rows)[:, self.vindex]

    def reduced_gim(self, q) -> np.ndarray:
        J = self.constraint_jacobian(q)
        N = null_space(J, rcond=1e-9)
        act = self.robot.active_index
        G = N @ np.linalg.inv(N[act])
        return G.T @ self.tree_gim(q) @ G

    def accelerations(self, q, qd, tau) -> np.ndarray:
        prox = pin.ProximalSettings(1e-14, 1e-9, 200)
        qdd = pin.constraintDynamics(
            self.model, self.data, self.to_pin(q), self.to_pin(qd), self.to_pin(tau),
            self.contact_models, self.contact_datas, prox,
        )
        return self.from_pin(qdd)
