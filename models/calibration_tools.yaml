# The calibration tools, as a marker set (the same format as markers.yaml; the twin adds a sphere
# per marker, and the calibration reads the tools' geometry from here and nowhere else).
#
#   wand:   three markers on one line, along the wand body's +X. Spacing is asymmetric
#           (0, 180, 500 mm) so every camera can tell the ends apart: the middle marker sits
#           nearer W0. The distance W0-W2 is the wand length that sets the scale.
#   lframe: the L-frame laid on the floor. Its body frame IS the world frame the calibration
#           delivers: L0 at the corner, L1 and L2 on the long arm (+X), L3 on the short arm
#           (+Y); centres 30 mm above the floor. All six distances between them differ.
version: 1
set: calibration-tools
diameter_m: 0.025
markers:
  - {name: W0, body: wand, offset: [0.000, 0, 0]}
  - {name: W1, body: wand, offset: [0.180, 0, 0]}
  - {name: W2, body: wand, offset: [0.500, 0, 0]}
  - {name: L0, body: lframe, offset: [0.000, 0.000, 0.030]}
  - {name: L1, body: lframe, offset: [0.350, 0.000, 0.030]}
  - {name: L2, body: lframe, offset: [0.800, 0.000, 0.030]}
  - {name: L3, body: lframe, offset: [0.000, 0.500, 0.030]}
