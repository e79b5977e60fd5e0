# Two rigid bodies beside the subject: a box carried in the right hand while the subject walks
# and turns, and a drone flying a figure eight at 1.9 m, over the subject's head and beside it.
# Each body's markers are its own asymmetric layout; the tracker is given the layouts, never the
# paths. drone_high.yaml flies the drone at the top of the cameras' views.
# Keys: scenarios/README.md (rigid_bodies).
name: prop_and_drone
seed: 1
rig: {cameras: 8, radius_m: 4.0, height_m: 3.0, focal_px: 750, width: 512, height: 512, fps: 262,
      k1_per_px2: 3.9e-8}
subject: {height_m: 1.70, models_dir: ../models, marker_set: ../models/markers.yaml,
          start_xy_m: [0, 0], heading_deg: 0}
motion:
  - {type: walk, duration_s: 2.0, speed: 1.0}
  - {type: turn, duration_s: 1.5}
rigid_bodies:
  - file: bodies/prop_and_drone.yaml
    name: box
    path: {type: carried, segment: hand_r, offset_m: [0, -0.11, -0.14], rotation_deg: [0, 0, 20]}
  - file: bodies/prop_and_drone.yaml
    name: drone
    path: {type: figure_eight, centre_m: [0.5, 0], size_m: [2.4, 1.2], height_m: 1.9, speed_mps: 2.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
thresholds: {}
