# prop_and_drone with the drone flying at 2.3 m: at the top of the ring's views (they reach 2.45 m
# over the centre), where for stretches only two cameras see three of its markers and none sees
# all four. tests/rigid_bodies_cli_test.cc keeps the prop targets for it (disabled: 94.9 %
# tracked, rotation 0.31 deg).
# Keys: scenarios/README.md (rigid_bodies).
name: drone_high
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
    path: {type: figure_eight, centre_m: [0.5, 0], size_m: [2.4, 1.2], height_m: 2.3, speed_mps: 2.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
thresholds: {}
