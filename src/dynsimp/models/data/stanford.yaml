# The Stanford arm (Victor Scheinman, 1969-73): RRPRRR, spherical wrist, standard (distal) DH.
#
# KINEMATICS, joint limits, masses and armature: published, as transcribed in Peter Corke's
# Robotics Toolbox model "mdl_stanford", read in
#   - petercorke/robotics-toolbox-matlab, models/mdl_stanford.m (commit 45e5a0b4544bf24b),
# and cross-checked against the older Python port petercorke/robotics-toolbox-python,
# robotics-toolbox-python/robot/stanford.py (same DH table). The toolbox cites:
#   - kinematics: "Modelling, trajectory calculation and servoing of a computer controlled arm",
#     Stanford AI Memo AIM-177, Figure 2.3;
#   - masses and reflected armature inertias: R. P. Paul, "Robot Manipulators: Mathematics,
#     Programming, and Control", MIT Press, 1981, Tables 6.5, 6.6;
#   - joint limits and rack length: B. Dobrotin and V. Scheinman, "Design of a computer
#     controlled manipulator for robot research", IJCAI 1973 (rack 38 in; the 12 in minimum
#     stroke is the toolbox's estimate from a photograph).
# The current Python port (roboticstoolbox/models/DH/Stanford.py, commit 1bfad9de) differs in two
# kinematic numbers, a3 = 0.0203 (the PUMA's a3) and d6 = 0; both are NOT used here: they
# disagree with mdl_stanford.m and with the older port.
#
# Frames are numbered as in the toolbox: frame 0 is the base (z0 up, gravity -z0), frame k is
# fixed to link k at its distal end, joint k moves about/along z_{k-1}, and
# frame_k = frame_{k-1} Rz(theta_k) Tz(b_k) Tx(a_k) Rx(alpha_k) (the toolbox's d is our b).
#   joint  type  a  alpha   b [m]     theta   limits
#   1      R     0  -90     0.412     0       -170 .. 170 deg
#   2      R     0  +90     0.154     0       -170 .. 170 deg
#   3      P     0   0      q3        -90     12 .. 50 in = 0.3048 .. 1.27 m
#   4      R     0  -90     0         0       -170 .. 170 deg
#   5      R     0  +90     0         0        -90 ..  90 deg
#   6      R     0   0      0.263     0       -170 .. 170 deg
# The wrist axes 4, 5, 6 meet at the origin of frames 3, 4, 5 (the wrist centre, at the front end
# of the boom); frame 6 is on the tool flange, 0.263 m along the joint-6 axis.
#
# INERTIAL DATA: the masses are Paul's (1981) as in mdl_stanford.m's L(k).m: 9.29, 5.01, 4.25,
# 1.08, 0.630, 0.51 kg. The published mass centres and inertias are NOT used: the toolbox's mass
# centre offsets (e.g. link 2 r = (0, -1.054, 0), link 3 r = (0, 0, -6.447), link 6
# r = (0, 0, 1.554)) cannot be metres on an arm whose links are 0.15-0.97 m long (they look like
# inches or centimetres, and differ between the toolbox's versions: the older port has link 5
# r = (0, 0, 0.566), I = (0.003, 0.003, 0.0004), mdl_stanford.m r = (0, 0.566, 0.003),
# I = (0.003, 0.0004, 0)), and link 5's I = (0.003, 0.0004, 0) breaks the triangle inequality.
# Instead each link is a uniform solid cylinder of the published mass, sized to the kinematics
# (our own illustrative choice, every number derived here):
#   solid cylinder of mass m, radius r, length L: about its axis m r^2/2, across m (3 r^2 + L^2)/12.
#   link 1, column on the joint-1 axis from the base (z0 = 0) to frame 1 (z0 = 0.412):
#     r = 0.075, L = 0.412. alpha1 = -90 deg makes y1 = -z0, so the column spans y1 = 0 .. 0.412:
#     com (0, 0.206, 0); axis along y1: iyy = 9.29*0.075^2/2 = 0.026128125,
#     ixx = izz = 9.29*(3*0.075^2 + 0.412^2)/12 = 0.144474209166667.
#   link 2, shoulder housing along the joint-2 axis from frame 1 to frame 2 (b2 = 0.154):
#     r = 0.06, L = 0.154. alpha2 = +90 deg makes y2 = z1, so it spans y2 = -0.154 .. 0:
#     com (0, -0.077, 0); iyy = 5.01*0.06^2/2 = 0.009018, ixx = izz = 5.01*(3*0.06^2 + 0.154^2)/12
#     = 0.01441043.
#   link 3, the boom (rack, 38 in = 0.9652 m) along z2 = z3, ending at the wrist centre (frame 3):
#     r = 0.025, spans z3 = -0.9652 .. 0: com (0, 0, -0.4826); izz = 4.25*0.025^2/2 = 0.001328125,
#     ixx = iyy = 4.25*(3*0.025^2 + 0.9652^2)/12 = 0.330609639166667.
#   link 4, wrist sleeve on the joint-4 axis (z3), 0.1 m long behind the wrist centre: r = 0.04.
#     alpha4 = -90 deg makes y4 = -z3, so it spans y4 = 0 .. 0.1: com (0, 0.05, 0);
#     iyy = 1.08*0.04^2/2 = 0.000864, ixx = izz = 1.08*(3*0.04^2 + 0.1^2)/12 = 0.001332.
#   link 5, wrist body on the joint-6 axis (z5), 0.1 m in front of the wrist centre: r = 0.035,
#     spans z5 = 0 .. 0.1: com (0, 0, 0.05); izz = 0.63*0.035^2/2 = 0.000385875,
#     ixx = iyy = 0.63*(3*0.035^2 + 0.1^2)/12 = 0.0007179375.
#   link 6, hand from the end of link 5 (z5 = 0.1) to the flange (z5 = 0.263): r = 0.03,
#     L = 0.163, spans z6 = -0.163 .. 0: com (0, 0, -0.0815); izz = 0.51*0.03^2/2 = 0.0002295,
#     ixx = iyy = 0.51*(3*0.03^2 + 0.163^2)/12 = 0.0012439325.
#
# ARMATURE: mdl_stanford.m gives the reflected armature inertias as Jm with gear ratio G = 1
# ("gear ratios not currently known, though reflected armature inertia is known"), so
# armature = Jm G^2 = Jm: 0.953, 2.193 kg m^2 (joints 1, 2), 0.782 kg (joint 3, prismatic: a
# reflected mass), 0.106, 0.097, 0.020 kg m^2 (joints 4-6).
name: stanford
convention: standard
gravity: [0, 0, -9.81]
base_link: base
joints:
  - name: joint1
    type: revolute
    dh: {a: 0, alpha: -90deg, b: 0.412, theta: 0}
    limits: {lower: -170deg, upper: 170deg}
    armature: 0.953
    link:
      name: link1
      mass: 9.29
      com: [0, 0.206, 0]
      inertia: {ixx: 0.144474209166667, iyy: 0.026128125, izz: 0.144474209166667, ixy: 0, ixz: 0, iyz: 0}
  - name: joint2
    type: revolute
    dh: {a: 0, alpha: 90deg, b: 0.154, theta: 0}
    limits: {lower: -170deg, upper: 170deg}
    armature: 2.193
    link:
      name: link2
      mass: 5.01
      com: [0, -0.077, 0]
      inertia: {ixx: 0.01441043, iyy: 0.009018, izz: 0.01441043, ixy: 0, ixz: 0, iyz: 0}
  - name: joint3
    type: prismatic
    dh: {a: 0, alpha: 0, b: 0, theta: -90deg}
    limits: {lower: 0.3048, upper: 1.27}
    armature: 0.782
    link:
      name: boom
      mass: 4.25
      com: [0, 0, -0.4826]
      inertia: {ixx: 0.330609639166667, iyy: 0.330609639166667, izz: 0.001328125, ixy: 0, ixz: 0, iyz: 0}
  - name: joint4
    type: revolute
    dh: {a: 0, alpha: -90deg, b: 0, theta: 0}
    limits: {lower: -170deg, upper: 170deg}
    armature: 0.106
    link:
      name: link4
      mass: 1.08
      com: [0, 0.05, 0]
      inertia: {ixx: 0.001332, iyy: 0.000864, izz: 0.001332, ixy: 0, ixz: 0, iyz: 0}
  - name: joint5
    type: revolute
    dh: {a: 0, alpha: 90deg, b: 0, theta: 0}
    limits: {lower: -90deg, upper: 90deg}
    armature: 0.097
    link:
      name: link5
      mass: 0.63
      com: [0, 0, 0.05]
      inertia: {ixx: 0.0007179375, iyy: 0.0007179375, izz: 0.000385875, ixy: 0, ixz: 0, iyz: 0}
  - name: joint6
    type: revolute
    dh: {a: 0, alpha: 0, b: 0.263, theta: 0}
    limits: {lower: -170deg, upper: 170deg}
    armature: 0.020
    link:
      name: link6
      mass: 0.51
      com: [0, 0, -0.0815]
      inertia: {ixx: 0.0012439325, iyy: 0.0012439325, izz: 0.0002295, ixy: 0, ixz: 0, iyz: 0}
