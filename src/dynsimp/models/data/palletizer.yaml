# Palletizer: a base yaw axis plus a shoulder and an elbow driven through a parallelogram, the
# layout of industrial four-axis palletizing robots (both arm motors sit on the turning column:
# one turns the upper arm, the other a crank whose tie rod drives the forearm's rear extension,
# so the elbow motor's mass does not ride on the arm). The wrist axis and the second
# parallelogram that keeps the flange level on such robots are left out.
# Numbers are illustrative, chosen for this file at the size of a 3 m reach palletizer:
#   column     solid cylinder R = 0.3 m, H = 0.8 m, m = 120 kg, com 0.4 m above the yaw joint:
#              ixx = iyy = m (3 R^2 + H^2) / 12, izz = m R^2 / 2
#   upper_arm  L = 1.2 m (shoulder -> elbow), m = 45 kg, rod radius 8 cm, com at L/2
#   forearm    -0.35 m (rear pivot) .. +1.4 m (flange), m = 35 kg, radius 7 cm, com at +0.525 m
#   crank      L = 0.35 m, m = 15 kg, radius 6 cm, com at L/2
#   tie_rod    L = 1.2 m, m = 12 kg, radius 4 cm, com at L/2
#   rod of length L along x: ixx = m r^2 / 2, iyy = izz = m (3 r^2 + L^2) / 12.
# The shoulder and the crank motor share one horizontal axis 0.25 m in front of the yaw axis and
# 0.7 m up (the column frame's y axis; the joint frame is turned 90 deg about x so its z is it).
# Loop closure: the tie rod's far end (1.2, 0, 0) meets the forearm's rear pivot (-0.35, 0, 0),
# revolute about z. Reference: upper arm at 70 deg, crank at 160 deg, so elbow = crank - shoulder
# - 180 deg and knee = shoulder - crank.
name: palletizer
convention: urdf
gravity: [0, 0, -9.81]
base_link: base
joints:
  - name: yaw
    type: revolute
    origin: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
    axis: [0, 0, 1]
    limits: {lower: -180deg, upper: 180deg, velocity: 2.0, effort: 3000.0}
    link:
      name: column
      mass: 120.0
      com: [0, 0, 0.4]
      inertia: {ixx: 9.1, iyy: 9.1, izz: 5.4, ixy: 0, ixz: 0, iyz: 0}
  - name: shoulder
    type: revolute
    origin: {xyz: [0.25, 0, 0.7], rpy: [90deg, 0, 0]}
    axis: [0, 0, 1]
    limits: {lower: -45deg, upper: 135deg, velocity: 2.0, effort: 5000.0}
    link:
      name: upper_arm
      mass: 45.0
      com: [0.6, 0, 0]
      inertia: {ixx: 0.144, iyy: 5.472, izz: 5.472, ixy: 0, ixz: 0, iyz: 0}
  - name: elbow
    type: revolute
    origin: {xyz: [1.2, 0, 0], rpy: [0, 0, 0]}
    axis: [0, 0, 1]
    link:
      name: forearm
      mass: 35.0
      com: [0.525, 0, 0]
      inertia: {ixx: 0.08575, iyy: 8.975166666666667, izz: 8.975166666666667, ixy: 0, ixz: 0, iyz: 0}
  - name: crank_motor
    parent: column
    type: revolute
    origin: {xyz: [0.25, 0, 0.7], rpy: [90deg, 0, 0]}
    axis: [0, 0, 1]
    limits: {lower: 60deg, upper: 260deg, velocity: 2.0, effort: 3000.0}
    link:
      name: crank
      mass: 15.0
      com: [0.175, 0, 0]
      inertia: {ixx: 0.027, iyy: 0.166625, izz: 0.166625, ixy: 0, ixz: 0, iyz: 0}
  - name: knee
    type: revolute
    origin: {xyz: [0.35, 0, 0], rpy: [0, 0, 0]}
    axis: [0, 0, 1]
    link:
      name: tie_rod
      mass: 12.0
      com: [0.6, 0, 0]
      inertia: {ixx: 0.0096, iyy: 1.4448, izz: 1.4448, ixy: 0, ixz: 0, iyz: 0}
loops:
  - name: parallelogram
    type: revolute
    link_a: tie_rod
    point_a: [1.2, 0, 0]
    link_b: forearm
    point_b: [-0.35, 0, 0]
    axis: [0, 0, 1]
actuated: [yaw, shoulder, crank_motor]
reference: {yaw: 0, shoulder: 70deg, elbow: -90deg, crank_motor: 160deg, knee: -90deg}
