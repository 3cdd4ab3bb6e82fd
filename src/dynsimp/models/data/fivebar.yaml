# Five-bar parallel-drive arm (parallelogram arm) in a vertical plane, with two coaxial base
# motors: the layout of the five-bar parallelogram arm of Spong, Hutchinson and Vidyasagar,
# "Robot Modeling and Control" (Wiley, 2006), Sec. 7.4 ("five-bar linkage"), and of the
# direct-drive parallel arms of Asada and Youcef-Toumi, "Direct-Drive Robots" (MIT Press, 1987).
# motor1 turns the upper arm; motor2, on the same axis, turns a short crank whose coupler drives
# the forearm's rear extension. Crank + coupler + forearm rear + upper arm form a parallelogram.
# Numbers are illustrative, chosen for this file (uniform aluminium-like rods, radius r = 2 cm):
#   upper_arm  L = 0.5 m (base -> elbow),             m = 2.0 kg, com at L/2
#   forearm    -0.2 m (rear pivot) .. +0.6 m (tool),  m = 1.6 kg, com at +0.2 m
#   crank      L = 0.2 m (base -> knee),              m = 0.8 kg, com at L/2
#   coupler    L = 0.5 m (knee -> forearm rear),      m = 1.0 kg, com at L/2
#   rod of length L along x: ixx = m r^2 / 2, iyy = izz = m (3 r^2 + L^2) / 12 (about its centre).
# The base frame is turned by 90 deg about world x so that the joint axes (local z) are
# horizontal and the arm swings in the world x-z plane against gravity -z.
# Loop closure: the coupler's far end (0.5, 0, 0) meets the forearm's rear pivot (-0.2, 0, 0),
# a revolute joint about z. Reference: upper arm at 60 deg, crank at 150 deg; then the parallelogram
# gives elbow = motor2 - motor1 - 180 deg and knee = motor1 - motor2.
name: fivebar
convention: urdf
gravity: [0, 0, -9.81]
base: {xyz: [0, 0, 0], rpy: [90deg, 0, 0]}
base_link: base
joints:
  - name: motor1
    type: revolute
    origin: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
    axis: [0, 0, 1]
    limits: {lower: -180deg, upper: 180deg, velocity: 4.0, effort: 60.0}
    link:
      name: upper_arm
      mass: 2.0
      com: [0.25, 0, 0]
      inertia: {ixx: 0.0004, iyy: 0.04186666666666666, izz: 0.04186666666666666, ixy: 0, ixz: 0, iyz: 0}
  - name: elbow
    type: revolute
    origin: {xyz: [0.5, 0, 0], rpy: [0, 0, 0]}
    axis: [0, 0, 1]
    link:
      name: forearm
      mass: 1.6
      com: [0.2, 0, 0]
      inertia: {ixx: 0.00032, iyy: 0.08549333333333335, izz: 0.08549333333333335, ixy: 0, ixz: 0, iyz: 0}
  - name: motor2
    parent: base
    type: revolute
    origin: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
    axis: [0, 0, 1]
    limits: {lower: -180deg, upper: 180deg, velocity: 4.0, effort: 40.0}
    link:
      name: crank
      mass: 0.8
      com: [0.1, 0, 0]
      inertia: {ixx: 0.00016, iyy: 0.0027466666666666677, izz: 0.0027466666666666677, ixy: 0, ixz: 0, iyz: 0}
  - name: knee
    type: revolute
    origin: {xyz: [0.2, 0, 0], rpy: [0, 0, 0]}
    axis: [0, 0, 1]
    link:
      name: coupler
      mass: 1.0
      com: [0.25, 0, 0]
      inertia: {ixx: 0.0002, iyy: 0.02093333333333333, izz: 0.02093333333333333, ixy: 0, ixz: 0, iyz: 0}
loops:
  - name: parallelogram
    type: revolute
    link_a: coupler
    point_a: [0.5, 0, 0]
    link_b: forearm
    point_b: [-0.2, 0, 0]
    axis: [0, 0, 1]
actuated: [motor1, motor2]
reference: {motor1: 60deg, elbow: -90deg, motor2: 150deg, knee: -90deg}
