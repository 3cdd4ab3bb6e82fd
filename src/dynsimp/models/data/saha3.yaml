# The seed paper's 3-link all-revolute spatial arm (Fig. 3; "Dynamic Model Simplification of
# Serial Manipulators"). The paper fixes only the architecture: its eq. (15a-c) give
# alpha_1 = 90 deg and alpha_2 = alpha_3 = 0 in Saha's (standard, distal) DH convention, so joint
# 1 is vertical and joints 2 and 3 are parallel and horizontal. It gives no numbers; these are
# illustrative values chosen for this file (every one of them is derived here):
#   b1 = 0.4 m  height of the shoulder above the base;  a1 = 0.1 m  shoulder offset;
#   a2 = 0.4 m  upper arm;  a3 = 0.3 m  forearm.
#   link 1: a column on the joint-1 axis, solid cylinder of radius 0.05 m and length b1, 4 kg.
#     In its link frame (frame 2: x along a1, y along the joint-1 axis) the column's centre is
#     at (-a1, -b1/2, 0); about its own axis (y) m r^2/2 = 0.005, across m(3r^2+L^2)/12.
#   link 2: uniform rod along x of frame 3, radius 0.03 m, length a2, 2 kg, centre (-a2/2, 0, 0).
#   link 3: uniform rod along x of frame 4, radius 0.02 m, length a3, 1 kg, centre (-a3/2, 0, 0).
#   rod about its axis: m r^2/2; across: m(3 r^2 + L^2)/12.
name: saha3
convention: standard
gravity: [0, 0, -9.81]
base_link: base
joints:
  - name: joint1
    type: revolute
    dh: {a: 0.1, alpha: 90deg, b: 0.4, theta: 0}
    limits: {lower: -170deg, upper: 170deg, velocity: 2.0, effort: 60.0}
    link:
      name: link1
      mass: 4.0
      com: [-0.1, -0.2, 0]
      inertia: {ixx: 0.05583333333333333, iyy: 0.005, izz: 0.05583333333333333, ixy: 0, ixz: 0, iyz: 0}
  - name: joint2
    type: revolute
    dh: {a: 0.4, alpha: 0, b: 0, theta: 0}
    limits: {lower: -120deg, upper: 120deg, velocity: 2.0, effort: 60.0}
    link:
      name: link2
      mass: 2.0
      com: [-0.2, 0, 0]
      inertia: {ixx: 0.0009, iyy: 0.027116666666666667, izz: 0.027116666666666667, ixy: 0, ixz: 0, iyz: 0}
  - name: joint3
    type: revolute
    dh: {a: 0.3, alpha: 0, b: 0, theta: 0}
    limits: {lower: -150deg, upper: 150deg, velocity: 2.0, effort: 30.0}
    link:
      name: link3
      mass: 1.0
      com: [-0.15, 0, 0]
      inertia: {ixx: 0.0002, iyy: 0.0076, izz: 0.0076, ixy: 0, ixz: 0, iyz: 0}
