# The 27-marker set of the paper's figure: the single source every stage reads (the twin adds a
# sphere geom per marker; reconstruction, labeling and IK read names and segments from here).
#
#   name:   label, unique
#   body:   segment (MuJoCo body name of models/humanoid.xml) the marker is fixed to
#   offset: marker centre in that body's frame, metres, for the 1.70 m reference figure
#           (scaled with the subject's height). Body frames sit at joint centres, axes parallel
#           to the world in the start pose (X forward, Y left, Z up).
#
# Placement follows the closed-form IK: 4 markers fix the pelvis frame and 4 the thorax, 3 the
# head; per limb, a marker on each hinge (elbow, knee) near its axis, a pair across the wrist,
# one on the hand, and ankle, heel and toe on each leg.
version: 1
set: mocap27
diameter_m: 0.025   # retro-reflective sphere; spans >= 3 px at the far side of the capture volume
markers:
  - {name: LASI, body: pelvis, offset: [0.100, 0.100, 0.090]}
  - {name: RASI, body: pelvis, offset: [0.100, -0.100, 0.090]}
  - {name: LPSI, body: pelvis, offset: [-0.095, 0.050, 0.090]}
  - {name: RPSI, body: pelvis, offset: [-0.095, -0.050, 0.090]}
  - {name: C7, body: chest, offset: [-0.070, 0.000, 0.380]}
  - {name: CLAV, body: chest, offset: [0.085, 0.000, 0.340]}
  - {name: LSHO, body: chest, offset: [-0.010, 0.185, 0.425]}
  - {name: RSHO, body: chest, offset: [-0.010, -0.185, 0.425]}
  - {name: LFHD, body: head, offset: [0.089, 0.051, 0.222]}
  - {name: RFHD, body: head, offset: [0.089, -0.051, 0.222]}
  - {name: BHD, body: head, offset: [-0.097, 0.000, 0.194]}
  - {name: LELB, body: upperarm_l, offset: [0.000, 0.285, 0.058]}
  - {name: LWRA, body: forearm_l, offset: [0.048, 0.240, 0.000]}
  - {name: LWRB, body: forearm_l, offset: [-0.048, 0.240, 0.000]}
  - {name: LFIN, body: hand_l, offset: [0.000, 0.090, 0.028]}
  - {name: RELB, body: upperarm_r, offset: [0.000, -0.285, 0.058]}
  - {name: RWRA, body: forearm_r, offset: [0.048, -0.240, 0.000]}
  - {name: RWRB, body: forearm_r, offset: [-0.048, -0.240, 0.000]}
  - {name: RFIN, body: hand_r, offset: [0.000, -0.090, 0.028]}
  - {name: LKNE, body: thigh_l, offset: [0.000, 0.077, -0.420]}
  - {name: LANK, body: shank_l, offset: [0.000, 0.058, -0.400]}
  - {name: LHEE, body: foot_l, offset: [-0.092, 0.000, -0.045]}
  - {name: LTOE, body: foot_l, offset: [0.130, 0.000, -0.008]}
  - {name: RKNE, body: thigh_r, offset: [0.000, -0.077, -0.420]}
  - {name: RANK, body: shank_r, offset: [0.000, -0.058, -0.400]}
  - {name: RHEE, body: foot_r, offset: [-0.092, 0.000, -0.045]}
  - {name: RTOE, body: foot_r, offset: [0.130, 0.000, -0.008]}
