# A Plug-in-Gait-style lower-body marker set on our figure: the labels Vicon Nexus writes for
# Plug-in-Gait lower body (io/testdata/c3d-samples/sample03_gait-pig-nz.c3d), placed on the
# 1.70 m reference figure's segments (same conventions as models/markers.yaml: offsets in the
# segment's frame, metres; X forward, Y left, Z up in the start pose).
#
# The chest, head and arms carry no marker: `mocap solve` leaves them unsolved (zero pose) and
# names them. Plug-in-Gait lower body has no heel marker, and our two-hinge ankle needs two
# points on the foot: besides the toe marker, the foot's proximal axis point that Nexus writes
# with the markers (LFOP/RFOP, fixed to its foot segment: 162 mm from the toe and 59 mm from the
# ankle centre in that file, constant to the millimetre over the trial).
version: 1
set: plug_in_gait_lower
diameter_m: 0.014
markers:
  - {name: LASI, body: pelvis, offset: [0.100, 0.100, 0.090]}
  - {name: RASI, body: pelvis, offset: [0.100, -0.100, 0.090]}
  - {name: SACR, body: pelvis, offset: [-0.100, 0.000, 0.090]}
  - {name: LTHI, body: thigh_l, offset: [0.000, 0.090, -0.210]}
  - {name: LKNE, body: thigh_l, offset: [0.000, 0.077, -0.420]}
  - {name: LTIB, body: shank_l, offset: [0.000, 0.070, -0.200]}
  - {name: LANK, body: shank_l, offset: [0.000, 0.058, -0.400]}
  - {name: LTOE, body: foot_l, offset: [0.130, 0.000, -0.008]}
  - {name: LFOP, body: foot_l, offset: [-0.025, 0.000, 0.053]}
  - {name: RTHI, body: thigh_r, offset: [0.000, -0.090, -0.210]}
  - {name: RKNE, body: thigh_r, offset: [0.000, -0.077, -0.420]}
  - {name: RTIB, body: shank_r, offset: [0.000, -0.070, -0.200]}
  - {name: RANK, body: shank_r, offset: [0.000, -0.058, -0.400]}
  - {name: RTOE, body: foot_r, offset: [0.130, 0.000, -0.008]}
  - {name: RFOP, body: foot_r, offset: [-0.025, 0.000, 0.053]}
