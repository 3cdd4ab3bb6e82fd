# A SCARA arm (RRPR): two horizontal links turning about vertical axes, a vertical quill (joint 3,
# prismatic, moving down) and a tool roll (joint 4), in standard (distal) DH. The architecture is
# the usual one (compare Corke's mdl_cobra600.m, petercorke/robotics-toolbox-matlab,
# models/mdl_cobra600.m: a, alpha = pi on joint 2, a prismatic joint 3, a revolute joint 4); the
# numbers are ILLUSTRATIVE, chosen for this file (a typical 0.4 m + 0.3 m SCARA), and every one
# is derived here.
#
# Frames are numbered as in Corke's toolbox: frame 0 is the base (z0 up, gravity -z0), frame k is
# fixed to link k at its distal end, joint k moves about/along z_{k-1}, and
# frame_k = frame_{k-1} Rz(theta_k) Tz(b_k) Tx(a_k) Rx(alpha_k).
#   joint  type  a [m]  alpha  b [m]  limits
#   1      R     0.4    0      0.4    -130 .. 130 deg   (b1: column height of the arm plane)
#   2      R     0.3    180    0      -145 .. 145 deg   (alpha2 = 180 deg turns z2 downwards)
#   3      P     0      0      q3     0 .. 0.2 m        (q3: depth of the quill's lower end)
#   4      R     0      0      0.02   -360 .. 360 deg   (b4: thickness of the tool flange)
# Link frames (where com and inertia are expressed) are the distal frames: link 1 in frame 1 (on
# the joint-2 axis, x1 along link 1), link 2 in frame 2 (on the joint-3 axis, x2 along link 2,
# z2 down), link 3 in frame 3 (the quill's lower end), link 4 in frame 4 (the flange face).
#
# Shapes (uniform density), inertia about the mass centre:
#   cuboid of mass m, length L along x, width w along y, height h along z:
#     ixx = m (w^2 + h^2)/12, iyy = m (L^2 + h^2)/12, izz = m (L^2 + w^2)/12;
#   solid cylinder of mass m, radius r, length L along z:
#     izz = m r^2/2, ixx = iyy = m (3 r^2 + L^2)/12.
#   link 1 (inner arm, carries the joint-2 motor): cuboid m = 6 kg, L = 0.4, w = 0.12, h = 0.08,
#     from the joint-1 axis to frame 1: com (-0.2, 0, 0);
#     ixx = 6*(0.12^2 + 0.08^2)/12 = 0.0104, iyy = 6*(0.4^2 + 0.08^2)/12 = 0.0832,
#     izz = 6*(0.4^2 + 0.12^2)/12 = 0.0872.
#   link 2 (outer arm with the quill drive): cuboid m = 4 kg, L = 0.3, w = 0.1, h = 0.08, from the
#     joint-2 axis to frame 2: com (-0.15, 0, 0); ixx = 4*(0.1^2 + 0.08^2)/12 = 0.00546666666666667,
#     iyy = 4*(0.3^2 + 0.08^2)/12 = 0.0321333333333333, izz = 4*(0.3^2 + 0.1^2)/12
#     = 0.0333333333333333 (the signs of y2, z2 flipped by alpha2 do not change these).
#   link 3 (quill, a spline shaft): cylinder m = 1 kg, r = 0.01, L = 0.3 along z3, rising from its
#     lower end (frame 3) upwards, i.e. along -z3: com (0, 0, -0.15); izz = 1*0.01^2/2 = 5e-5,
#     ixx = iyy = 1*(3*0.01^2 + 0.3^2)/12 = 0.007525.
#   link 4 (tool flange): cylinder (disc) m = 0.5 kg, r = 0.04, L = 0.02, between the quill end
#     and frame 4 (b4 = 0.02 below it): com (0, 0, -0.01); izz = 0.5*0.04^2/2 = 0.0004,
#     ixx = iyy = 0.5*(3*0.04^2 + 0.02^2)/12 = 0.000216666666666667.
# No armature, velocity or effort limits: not part of this illustration.
name: scara
convention: standard
gravity: [0, 0, -9.81]
base_link: base
joints:
  - name: joint1
    type: revolute
    dh: {a: 0.4, alpha: 0, b: 0.4, theta: 0}
    limits: {lower: -130deg, upper: 130deg}
    link:
      name: inner_arm
      mass: 6.0
      com: [-0.2, 0, 0]
      inertia: {ixx: 0.0104, iyy: 0.0832, izz: 0.0872, ixy: 0, ixz: 0, iyz: 0}
  - name: joint2
    type: revolute
    dh: {a: 0.3, alpha: 180deg, b: 0, theta: 0}
    limits: {lower: -145deg, upper: 145deg}
    link:
      name: outer_arm
      mass: 4.0
      com: [-0.15, 0, 0]
      inertia: {ixx: 0.00546666666666667, iyy: 0.0321333333333333, izz: 0.0333333333333333, ixy: 0, ixz: 0, iyz: 0}
  - name: joint3
    type: prismatic
    dh: {a: 0, alpha: 0, b: 0, theta: 0}
    limits: {lower: 0, upper: 0.2}
    link:
      name: quill
      mass: 1.0
      com: [0, 0, -0.15]
      inertia: {ixx: 0.007525, iyy: 0.007525, izz: 5.0e-5, ixy: 0, ixz: 0, iyz: 0}
  - name: joint4
    type: revolute
    dh: {a: 0, alpha: 0, b: 0.02, theta: 0}
    limits: {lower: -360deg, upper: 360deg}
    link:
      name: flange
      mass: 0.5
      com: [0, 0, -0.01]
      inertia: {ixx: 0.000216666666666667, iyy: 0.000216666666666667, izz: 0.0004, ixy: 0, ixz: 0, iyz: 0}
