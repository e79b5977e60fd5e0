# A subject who walks in later: S1 is labeled from the start pose at its mark and walks in a
# circle; S2 waits behind the north wall (no camera sees past it), walks in at 1.5 m/s once S1 is
# being tracked, stops in the start pose in the volume, and turns. The operator has not marked
# where S2 will stand (mark_xy_m: none): it is labeled wherever it stands in the start pose,
# among the markers S1 does not hold. Eight cameras on a 4 m ring at two heights.
# Keys: scenarios/README.md (subjects). library_test.cc checks S2's labels frame by frame.
name: late_entry
seed: 12
rig:
  fps: 262
  camera_list:
    - {name: n, position_m: [0.0, 4.0, 2.8], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 560}
    - {name: ne, position_m: [2.83, 2.83, 2.0], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 560}
    - {name: e, position_m: [4.0, 0.0, 2.8], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 560}
    - {name: se, position_m: [2.83, -2.83, 2.0], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 560}
    - {name: s, position_m: [0.0, -4.0, 2.8], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 560}
    - {name: sw, position_m: [-2.83, -2.83, 2.0], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 560}
    - {name: w, position_m: [-4.0, 0.0, 2.8], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 560}
    - {name: nw, position_m: [-2.83, 2.83, 2.0], look_at_m: [0, 0, 0.9], width: 640, height: 640, focal_px: 560}
subject: {models_dir: ../models, marker_set: ../models/markers.yaml}
subjects:
  - {name: S1, height_m: 1.75, start_xy_m: [-0.5, -0.9], heading_deg: 0,
     motion: [{type: walk, duration_s: 5.0, speed: 0.8}]}
  - {name: S2, height_m: 1.65, start_xy_m: [0.4, 5.8], heading_deg: 270, mark_xy_m: none,
     motion: [{type: walk_line, duration_s: 2.5, speed: 1.5}, {type: tpose, duration_s: 1.5},
              {type: turn, duration_s: 1.0}]}
props:
  - {name: north_wall, shape: box, position_m: [0, 5.0, 1.5], size_m: [8.0, 0.05, 1.5]}
sim: {mode: physics, substeps: 4}
render: {backend: auto, supersampling: 4, gl_scale: 0.4, psf_sigma_px: 0.6, exposure_s: 0.001}
noise: {enabled: true, read_noise_dn: 1.0, shot_noise_dn2_per_dn: 0.02, black_level_dn: 6}
observation: {path: analytic}
thresholds:
  labeling.cross_subject_swaps_max: 0
  subjects.S1.labeling.accuracy_min: 0.999
  subjects.S1.labeling.swaps_max: 0
  subjects.S1.joints.rmse_deg_mean_max: 1.0
  subjects.S2.labeling.swaps_max: 0
  subjects.S2.joints.rmse_deg_mean_max: 1.0
