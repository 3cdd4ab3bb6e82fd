# Unimation PUMA 560: the classic kinematic and inertial parameter set in standard (distal) DH,
# as published in Peter Corke's Robotics Toolbox, model "mdl_puma560" ("params of 8/95").
#
# Source files read for this file (numbers checked against both, they agree):
#   - petercorke/robotics-toolbox-matlab, models/mdl_puma560.m (commit 0ed9a00977b8f3d2), the
#     MATLAB toolbox's model: kinematics, masses, mass centres, inertias, Jm, G and qlim below.
#   - petercorke/robotics-toolbox-python, roboticstoolbox/models/DH/Puma560.py (commits 078064de
#     and fe8aa9eb), the Python port: the same inertial data, Jm and G. Differences of the port,
#     NOT used here: it puts the base frame on the mounting surface (d1 = 26.45 in = 0.67183 m,
#     "includes the pedestal"), where mdl_puma560.m has d1 = 0 (base frame at the shoulder), and
#     its newer commit changes qlim of joints 2, 3, 4 to +-110, +-135, +-266 deg. Neither changes
#     a joint torque: d1 only translates the whole arm along the vertical joint-1 axis.
# Literature the toolbox cites for these numbers:
#   - P. Corke and B. Armstrong-Helouvry, "A search for consensus among model parameters reported
#     for the PUMA 560 robot", Proc. IEEE ICRA, San Diego, 1994, pp. 1608-1613 (kinematic and
#     dynamic parameters; the consensus set built mainly on the next reference);
#   - B. Armstrong, O. Khatib and J. Burdick, "The explicit dynamic model and inertial parameters
#     of the PUMA 560 arm", Proc. IEEE ICRA, 1986 (measured masses, mass centres, inertias,
#     motor inertias);
#   - Wang & Chen, "A combined optimization method for solving the inverse kinematics problem",
#     IEEE Trans. Robotics and Automation 7(4), 1991, p. 489 (joint angle limits, qlim);
#   - the toolbox's notes: twists alpha are Paul's signs (as in ARCL), d3 = 150.05 mm "closer to
#     data from Lee, AKB86 and Tarn" (change of 2/8/95). The standard PUMA DH table is the one of
#     R. Paul and H. Zhang, IJRR 5(2), 1986, pp. 32-44 (cited so in Puma560.py, for its inverse
#     kinematics).
#
# Frames are numbered as in the toolbox: frame 0 is the base, frame k is fixed to link k at its
# distal end, joint k turns about z_{k-1}, and frame_k = frame_{k-1} Rz(theta_k) Tz(b_k) Tx(a_k)
# Rx(alpha_k) (Saha's numbering, used in dynsimp's docstrings, is the same shifted by one).
# Kinematics (standard DH; the toolbox's d is our b; all theta offsets are 0):
#   joint  a [m]    alpha    b [m]     qlim [deg]
#   1      0        +90      0         -160 .. 160
#   2      0.4318   0        0         -45  .. 225
#   3      0.0203   -90      0.15005   -225 .. 45
#   4      0        +90      0.4318    -110 .. 170
#   5      0        -90      0         -100 .. 100
#   6      0        0        0         -266 .. 266
# Base frame: z0 up along joint 1 (gravity -z0), origin at the shoulder (d1 = 0, as in
# mdl_puma560.m). Velocity and effort limits are not in the source and are left out.
#
# Inertial data: in the toolbox, r (mass centre) and I (inertia about the mass centre) are given
# in the link's own DH frame, i.e. the DISTAL frame k+1 of link k -- the same frame dynsimp uses
# for standard DH, so the numbers are copied unchanged (r -> com). The toolbox orders I as
# [Ixx Iyy Izz Ixy Iyz Ixz]; every product of inertia in the set is 0, so the order of the
# products does not matter.
#
# Armature (reflected rotor inertia, added to the GIM diagonal) = Jm G^2, with the toolbox's
# motor inertia Jm [kg m^2] and gear ratio G (the sign of G, a direction, drops out in G^2):
#   joint 1: 200e-6 * 62.6111^2 = 200e-6 * 3920.14984321 = 0.784029968642
#   joint 2: 200e-6 * 107.815^2 = 200e-6 * 11624.074225  = 2.324814845
#   joint 3: 200e-6 * 53.7063^2 = 200e-6 * 2884.36665969 = 0.576873331938
#   joint 4:  33e-6 * 76.0364^2 =  33e-6 * 5781.53412496 = 0.19079062612368
#   joint 5:  33e-6 * 71.923^2  =  33e-6 * 5172.917929   = 0.170706291657
#   joint 6:  33e-6 * 76.686^2  =  33e-6 * 5880.742596   = 0.194064505668
# Friction (the toolbox's B and Tc) is not part of a dynsimp model.
#
# CORRECTIONS to the published set (the only two; everything else is copied as published):
#   1. Link 1: published m = 0, r = (0, 0, 0), I = (0, 0.35, 0). An inertia without mass is not a
#      physical body (the validator rejects it), and I = (0, 0.35, 0) also breaks the triangle
#      inequality (0.35 > 0 + 0). Armstrong et al. measured no mass for link 1 (toolbox note:
#      "it does not appear in the equation for tau1"). Here: m = 1 kg (a placeholder), mass centre
#      at the frame-1 origin, which lies ON the joint-1 axis, and I = (0.175, 0.35, 0.175): the
#      moment about y1 -- the joint-1 axis, since alpha1 = +90 deg turns y1 onto z0 -- stays the
#      published 0.35, and 0.175 + 0.175 = 0.35 meets the triangle inequality (a flat disc
#      perpendicular to the axis, the least inertia that does). These added numbers change NO
#      joint torque: link 1 only turns about the fixed joint-1 axis, so its mass centre, being on
#      that axis, never moves (no kinetic or potential energy from m1, whatever its value), and
#      its angular velocity q1' y1 is along a principal axis, so its kinetic energy is
#      1/2 * 0.35 * q1'^2 whatever Ixx and Izz are (gyroscopic torque w x I w = 0). Links 2-6 do
#      not see link 1's inertia. Only the bearing reactions of joint 1 change, never the torque.
#   2. Link 3: published I = (0.066, 0.086, 0.0125) breaks the triangle inequality
#      (0.086 > 0.066 + 0.0125 = 0.0785). Izz is raised to the smallest value satisfying it:
#      0.086 - 0.066 = 0.020 (was 0.0125). Unlike correction 1 this does change the dynamics a
#      little: izz is link 3's moment about the z3 direction, the direction of the joint-4 axis,
#      so it enters the GIM elements of joints 1-3 through link 3's inertia. Note: the
#      toolbox's Armstrong-Khatib-Burdick model in modified DH (mdl_puma560akb.m) gives link 3
#      I = (0.066, 0.0125, 0.066), which after the y/z swap the toolbox notes for links 3-5 would
#      read (0.066, 0.066, 0.0125) and is consistent; the standard set's 0.086 differs from it.
name: puma560
convention: standard
gravity: [0, 0, -9.81]
base_link: base
joints:
  - name: joint1
    type: revolute
    dh: {a: 0, alpha: 90deg, b: 0, theta: 0}
    limits: {lower: -160deg, upper: 160deg}
    armature: 0.784029968642
    link:
      name: link1
      mass: 1.0                  # CORRECTED (published 0): placeholder, no effect on any torque
      com: [0, 0, 0]             # on the joint-1 axis
      inertia: {ixx: 0.175, iyy: 0.35, izz: 0.175, ixy: 0, ixz: 0, iyz: 0}  # CORRECTED ixx, izz (published 0)
  - name: joint2
    type: revolute
    dh: {a: 0.4318, alpha: 0, b: 0, theta: 0}
    limits: {lower: -45deg, upper: 225deg}
    armature: 2.324814845
    link:
      name: link2
      mass: 17.4
      com: [-0.3638, 0.006, 0.2275]
      inertia: {ixx: 0.13, iyy: 0.524, izz: 0.539, ixy: 0, ixz: 0, iyz: 0}
  - name: joint3
    type: revolute
    dh: {a: 0.0203, alpha: -90deg, b: 0.15005, theta: 0}
    limits: {lower: -225deg, upper: 45deg}
    armature: 0.576873331938
    link:
      name: link3
      mass: 4.8
      com: [-0.0203, -0.0141, 0.070]
      inertia: {ixx: 0.066, iyy: 0.086, izz: 0.020, ixy: 0, ixz: 0, iyz: 0}  # CORRECTED izz (published 0.0125)
  - name: joint4
    type: revolute
    dh: {a: 0, alpha: 90deg, b: 0.4318, theta: 0}
    limits: {lower: -110deg, upper: 170deg}
    armature: 0.19079062612368
    link:
      name: link4
      mass: 0.82
      com: [0, 0.019, 0]
      inertia: {ixx: 1.8e-3, iyy: 1.3e-3, izz: 1.8e-3, ixy: 0, ixz: 0, iyz: 0}
  - name: joint5
    type: revolute
    dh: {a: 0, alpha: -90deg, b: 0, theta: 0}
    limits: {lower: -100deg, upper: 100deg}
    armature: 0.170706291657
    link:
      name: link5
      mass: 0.34
      com: [0, 0, 0]
      inertia: {ixx: 0.3e-3, iyy: 0.4e-3, izz: 0.3e-3, ixy: 0, ixz: 0, iyz: 0}
  - name: joint6
    type: revolute
    dh: {a: 0, alpha: 0, b: 0, theta: 0}
    limits: {lower: -266deg, upper: 266deg}
    armature: 0.194064505668
    link:
      name: link6
      mass: 0.09
      com: [0, 0, 0.032]
      inertia: {ixx: 0.15e-3, iyy: 0.15e-3, izz: 0.04e-3, ixy: 0, ixz: 0, iyz: 0}
