# The rigid bodies of scenarios/prop_and_drone.yaml: a box and a drone, 25 mm markers (the
# format: io/rigid_body_file.h; `mocap body define` writes such files; `mocap live --bodies`
# and scenarios' rigid_bodies read them).
format: mocap-rigid-bodies
version: 1
bodies:
  - name: box
    diameter_m: 0.025
    pivot_m: [0, 0, 0]
    markers: [[0.07, 0.05, 0.06], [-0.08, 0.06, 0.04], [0.06, -0.07, 0.07], [-0.05, -0.06, -0.07], [0.09, 0.01, -0.05]]
  - name: drone
    diameter_m: 0.025
    pivot_m: [0, 0, 0]
    markers: [[0.14, 0.02, 0.01], [-0.10, 0.12, 0.0], [-0.08, -0.13, 0.03], [0.03, 0.0, 0.08]]
