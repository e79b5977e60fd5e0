# Four people in a room-sized volume (4 m x 4 m of floor): each labeled from the start pose at
# its own mark in a corner of the floor, they walk round the square one behind the other, 2.8 m
# apart, then turn where they stand; S2 carries a box in its right hand, and a drone flies a
# figure eight over the middle at 1.9 m. Twelve cameras on the walls of an 8 m x 8 m room at two
# heights. Labels S1:MARKER .. S4:MARKER in every output, metrics per subject under `subjects`.
# Keys: scenarios/README.md (subjects).
name: four_subjects
seed: 4
rig:
  fps: 262
  camera_list:
    - {name: ne, position_m: [3.8, 3.8, 2.8], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 520}
    - {name: nw, position_m: [-3.8, 3.8, 2.8], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 520}
    - {name: sw, position_m: [-3.8, -3.8, 2.8], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 520}
    - {name: se, position_m: [3.8, -3.8, 2.8], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 520}
    - {name: n_w, position_m: [-1.5, 3.9, 2.0], look_at_m: [-0.5, 0, 0.9], width: 640, height: 640, focal_px: 480}
    - {name: n_e, position_m: [1.5, 3.9, 2.0], look_at_m: [0.5, 0, 0.9], width: 640, height: 640, focal_px: 480}
    - {name: s_w, position_m: [-1.5, -3.9, 2.0], look_at_m: [-0.5, 0, 0.9], width: 640, height: 640, focal_px: 480}
    - {name: s_e, position_m: [1.5, -3.9, 2.0], look_at_m: [0.5, 0, 0.9], width: 640, height: 640, focal_px: 480}
    - {name: e_n, position_m: [3.9, 1.5, 2.0], look_at_m: [0, 0.5, 0.9], width: 640, height: 640, focal_px: 480}
    - {name: e_s, position_m: [3.9, -1.5, 2.0], look_at_m: [0, -0.5, 0.9], width: 640, height: 640, focal_px: 480}
    - {name: w_n, position_m: [-3.9, 1.5, 2.0], look_at_m: [0, 0.5, 0.9], width: 640, height: 640, focal_px: 480}
    - {name: w_s, position_m: [-3.9, -1.5, 2.0], look_at_m: [0, -0.5, 0.9], width: 640, height: 640, focal_px: 480}
subject: {models_dir: ../models, marker_set: ../models/markers.yaml}
subjects:
  - {name: S1, height_m: 1.65, start_xy_m: [-1.4, -1.4], heading_deg: 0,
     motion: [{type: walk_line, duration_s: 2.5, speed: 1.0}, {type: turn, duration_s: 1.5}]}
  - {name: S2, height_m: 1.80, start_xy_m: [1.4, -1.4], heading_deg: 90,
     motion: [{type: walk_line, duration_s: 2.5, speed: 1.0}, {type: turn, duration_s: 1.5}]}
  - {name: S3, height_m: 1.55, start_xy_m: [1.4, 1.4], heading_deg: 180,
     motion: [{type: walk_line, duration_s: 2.5, speed: 1.0}, {type: turn, duration_s: 1.5}]}
  - {name: S4, height_m: 1.95, start_xy_m: [-1.4, 1.4], heading_deg: 270,
     motion: [{type: walk_line, duration_s: 2.5, speed: 1.0}, {type: turn, duration_s: 1.5}]}
rigid_bodies:
  - file: bodies/prop_and_drone.yaml
    name: box
    path: {type: carried, subject: S2, segment: hand_r, offset_m: [0, -0.11, -0.14], rotation_deg: [0, 0, 20]}
  - file: bodies/prop_and_drone.yaml
    name: drone
    path: {type: figure_eight, centre_m: [0, 0], size_m: [2.4, 1.2], height_m: 1.9, speed_mps: 2.0}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
thresholds:
  rigid_bodies.box.position_rmse_mm_max: 0.5
  rigid_bodies.box.rotation_rmse_deg_max: 0.2
  rigid_bodies.box.tracked_share_min: 0.995
  rigid_bodies.box.swaps_max: 0
  rigid_bodies.drone.position_rmse_mm_max: 0.5
  rigid_bodies.drone.rotation_rmse_deg_max: 0.2
  rigid_bodies.drone.tracked_share_min: 0.995
  rigid_bodies.drone.swaps_max: 0
  labeling.cross_subject_swaps_max: 0
  labeling.swaps_max: 0
  marker3d.recall_min: 0.999
  subjects.S1.labeling.accuracy_min: 0.999
  subjects.S1.labeling.swaps_max: 0
  subjects.S1.joints.rmse_deg_mean_max: 1.0
  subjects.S2.labeling.accuracy_min: 0.999
  subjects.S2.labeling.swaps_max: 0
  subjects.S2.joints.rmse_deg_mean_max: 1.0
  subjects.S3.labeling.accuracy_min: 0.999
  subjects.S3.labeling.swaps_max: 0
  subjects.S3.joints.rmse_deg_mean_max: 1.0
  subjects.S4.labeling.accuracy_min: 0.999
  subjects.S4.labeling.swaps_max: 0
  subjects.S4.joints.rmse_deg_mean_max: 1.0
