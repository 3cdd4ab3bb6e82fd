# Planar 2R arm in a vertical plane: two uniform solid rods (steel-like, radius 2 cm).
# Numbers are illustrative, chosen for this file:
#   link 1: L = 0.5 m, m = 2 kg;  link 2: L = 0.4 m, m = 1 kg; rods lie along the x axis of
#   their (distal, standard-DH) link frame, mass centre at the middle: com = (-L/2, 0, 0).
#   Solid cylinder of radius r along x: ixx = m r^2 / 2, iyy = izz = m (3 r^2 + L^2) / 12.
# The base frame is turned by 90 deg about world x so that the joint axes are horizontal
# (world -y) and the arm swings in the world x-z plane against gravity -z.
name: planar2r
convention: standard
gravity: [0, 0, -9.81]
base: {xyz: [0, 0, 0], rpy: [90deg, 0, 0]}
base_link: base
joints:
  - name: shoulder
    type: revolute
    dh: {a: 0.5, alpha: 0, b: 0, theta: 0}
    limits: {lower: -180deg, upper: 180deg, velocity: 3.0, effort: 40.0}
    link:
      name: upper_arm
      mass: 2.0
      com: [-0.25, 0, 0]
      inertia: {ixx: 0.0004, iyy: 0.04186666666666667, izz: 0.04186666666666667, ixy: 0, ixz: 0, iyz: 0}
  - name: elbow
    type: revolute
    dh: {a: 0.4, alpha: 0, b: 0, theta: 0}
    limits: {lower: -150deg, upper: 150deg, velocity: 3.0, effort: 20.0}
    link:
      name: forearm
      mass: 1.0
      com: [-0.2, 0, 0]
      inertia: {ixx: 0.0002, iyy: 0.013433333333333334, izz: 0.013433333333333334, ixy: 0, ixz: 0, iyz: 0}
